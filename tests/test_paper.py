"""The paper reproduction package: public API only, the quick run, MANIFEST.json, and a results folder that
survives a killed run; and the figures it draws through `ocpstab.plots`."""

from __future__ import annotations

import ast
import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import ocpstab
from ocpstab import MP, solve_direct, solve_indirect
from ocpstab.cli import main
from ocpstab.models import jellyfish
from ocpstab.paper import reproduce, verify
from ocpstab.paper.output import MANIFEST, Staging, recover
from ocpstab.paper.run import STEMS

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "ocpstab" / "paper"
FILES = sorted(
    [f"{stem}.{ext}" for stem in STEMS[:6] for ext in ("png", "pdf", "json")]
    + ["fig5_phase_bounded.png", "fig5_phase_bounded.pdf", "fig3_phase.csv", "REPORT.md"]
    + ["rk_phase.png", "rk_phase.pdf", "rk_phase.json"]
    + ["heat_ringing.png", "heat_ringing.pdf", "heat_ringing.json", "heat_phase.png", "heat_phase.pdf"]
)


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _snapshot(folder: Path) -> dict[str, str]:
    return {p.name: _sha(p) for p in sorted(folder.iterdir())}


def _leftovers(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if "ocpstab-reproduce" in p.name)


def _check_manifest(folder: Path) -> dict:
    """MANIFEST.json lists exactly the other files, each with its true size and SHA-256 and the run id."""
    manifest = json.loads((folder / MANIFEST).read_text())
    listed = {f["name"]: f for f in manifest["files"]}
    assert sorted(listed) == sorted(p.name for p in folder.iterdir() if p.name not in (MANIFEST,))
    for name, entry in listed.items():
        data = (folder / name).read_bytes()
        assert entry["bytes"] == len(data), name
        assert entry["sha256"] == hashlib.sha256(data).hexdigest(), name
        assert entry["run_id"] == manifest["run_id"], name
    assert manifest["ocpstab_version"] == ocpstab.__version__
    return manifest


# ---------------------------------------------------------------------- the package's imports
def _imports(path: Path) -> list[tuple[str, list[str], int]]:
    """(module, names, level) of every import in a file, function-level ones included."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out += [(a.name, [], 0) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            out.append((node.module or "", [a.name for a in node.names], node.level))
    return out


ALLOWED = {
    "ocpstab",
    "ocpstab.models",
    "ocpstab.models.jellyfish",
    "ocpstab.models.pendulum",
    "ocpstab._io",
    "ocpstab.plots",
    "ocpstab.sweep",
    "ocpstab.oscillation",
    "ocpstab.onset",
    "ocpstab.models.jellyfish_bounded",
    "ocpstab.tableau",
    "ocpstab.models.heat",
    "ocpstab.models.classic",
}


@pytest.mark.parametrize("path", sorted(PAPER.glob("*.py")), ids=lambda p: p.name)
def test_the_reproduction_uses_the_public_api_only(path):
    for module, names, level in _imports(path):
        if level:  # its own modules
            assert level == 1 and (module or "") in {"", *[p.stem for p in PAPER.glob("*.py")]}, module
            continue
        if module.split(".")[0] != "ocpstab":
            continue
        assert module in ALLOWED, f"{path.name} imports {module}"
        private = [n for n in names if n.startswith("_")]
        assert not private, f"{path.name} imports private {private} from {module}"


def test_plots_looks_nothing_up_by_name_and_the_core_does_not_import_the_paper():
    for path in (ROOT / "ocpstab" / "plots").glob("*.py"):
        assert not [m for m, _, _ in _imports(path) if "models" in m], path
    core = [p for p in (ROOT / "ocpstab").rglob("*.py") if PAPER not in p.parents and "commands" not in p.parts]
    for path in core:
        assert not [m for m, names, _ in _imports(path) if "paper" in m or "paper" in names], path


# ---------------------------------------------------------------------- the quick run
@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("quick") / "results"
    lines: list[str] = []
    start = time.perf_counter()
    folder = reproduce(out, progress=lines.append, quick=True)
    return folder, lines, time.perf_counter() - start


def test_quick_run_makes_every_file_and_a_true_manifest(quick):
    folder, lines, _ = quick
    assert sorted(p.name for p in folder.iterdir()) == sorted([*FILES, MANIFEST])
    manifest = _check_manifest(folder)
    assert manifest["plan"] == "quick"
    assert f"Run `{manifest['run_id']}` (quick plan)" in (folder / "REPORT.md").read_text()
    assert [ln.split(":")[0] for ln in lines[:4]] == ["Fig. 1", "Fig. 2", "Fig. 3", "Fig. 4"]
    assert _leftovers(folder.parent) == []
    assert verify(folder) == []


def test_verify_names_a_file_that_is_not_the_one_the_run_wrote(quick, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(quick[0], copy)
    (copy / "fig4_onset.json").write_text("{}")
    (copy / "fig2_velocity.pdf").unlink()
    problems = verify(copy)
    assert len(problems) == 2 and "fig2_velocity.pdf: missing" in problems
    assert any(p.startswith("fig4_onset.json: differs") for p in problems)
    (copy / MANIFEST).unlink()
    assert "incomplete" in verify(copy)[0]


def test_each_figure_carries_the_run_id(quick):
    from PIL import Image

    folder, _, _ = quick
    run_id = json.loads((folder / MANIFEST).read_text())["run_id"]
    for stem in STEMS[:5]:
        with Image.open(folder / f"{stem}.png") as png:
            assert run_id in png.text["Description"], stem
        assert run_id.encode() in (folder / f"{stem}.pdf").read_bytes(), stem


def test_quick_report_states_its_grids_and_numbers_near_the_closed_form(quick):
    folder, _, _ = quick
    text = (folder / "REPORT.md").read_text()
    assert "**Quick run**" in text and "`ocpstab reproduce --quick`" in text
    assert "128 solves on a 8 × 4 (α, Δt) grid" in text
    assert "Δt = 0.05 … 0.0125:" in text and "bisected to 10 %" in text
    # indirect MP at Δt = 0.1: the observed onset against the paper's α_th,MP = (Δt/2)² / (1 − (Δt/2)²)
    row = next(ln for ln in text.splitlines() if ln.startswith("| 0.1 | indirect | MP |"))
    observed = float(row.split("|")[4])
    h = 0.1 / 2
    assert observed == pytest.approx(h**2 / (1 - h**2), rel=0.03)
    orders = {ln.split("|")[1].strip(): float(ln.split("|")[2]) for ln in text.splitlines() if "| direct MP |" in ln}
    assert orders["direct MP"] == pytest.approx(2.0, abs=0.1)


def test_quick_report_lays_every_runge_kutta_preset_beside_its_theory(quick):
    from ocpstab.tableau import PRESETS, alpha_threshold, dichotomy_loss_intervals, direct_alpha_threshold

    folder, _, _ = quick
    text = (folder / "REPORT.md").read_text()
    section = text[text.index("### 7. Runge–Kutta and collocation schemes") : text.index("## Run")]
    table = section[section.index("| scheme | s | order |") :].split("\n\n")[0].splitlines()[2:]
    rows = {ln.split("|")[1].strip(): [c.strip() for c in ln.split("|")[2:-1]] for ln in table}
    assert len(rows) == len(PRESETS)
    for name, tableau in PRESETS.items():
        cells = rows[name]  # s, order, slopes, onset γΔt, α_th indirect, observed, α_th direct, observed, lost, checked
        assert cells[0] == str(tableau.stages) and cells[1] == str(tableau.order)
        assert abs(float(cells[2]) - tableau.order) < 0.35 and abs(float(cells[3]) - tableau.order) < 0.35, cells
        for theory, observed, th in (
            (cells[5], cells[6], alpha_threshold(tableau, 0.1)),
            (cells[7], cells[8], direct_alpha_threshold(tableau, 0.1)),
        ):
            if th == 0.0:
                assert theory == "none" and observed == "none", (name, cells)
            else:  # below the theory by the index's shortfall (< 6 %), within the quick bracket (2 %)
                assert float(theory) == pytest.approx(th, rel=1e-3)
                assert 0.92 * th < float(observed) < 1.01 * th, (name, cells)
        lost = dichotomy_loss_intervals(tableau)
        assert cells[9] == "never" if not lost else cells[9].startswith(f"({lost[0][0]:.4g}, ")
        assert cells[10] == "yes", (name, cells)
    assert "**Which collocation scheme for a small-α problem: Gauss2.**" in section
    data = json.loads((folder / "rk_phase.json").read_text())
    for model, grid in data["phase"]["grids"].items():
        records = data["phase"]["records"][model]
        assert len(records) == 4 * 2 * grid["alpha"][2] * grid["dt"][2]
        assert {r["tau"] for r in records} == {"gauss2", "radau2", "lobatto3", "lobatto2"}
    # the closed form never oscillates for gauss2: no jellyfish point of it is oscillatory, observed or in theory
    gauss2 = [r for r in data["phase"]["records"]["jellyfish"] if r["tau"] == "gauss2"]
    assert gauss2 and all(r["observed_class"] == r["theory_class"] == "smooth" for r in gauss2)


# ---------------------------------------------------------------------- a killed run
def test_a_killed_run_leaves_the_previous_results_and_the_next_run_cleans_up(quick, tmp_path):
    previous = tmp_path / "results"
    shutil.copytree(quick[0], previous)
    before = _snapshot(previous)
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "ocpstab", "reproduce", "--quick", "--out", str(previous)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        for line in proc.stderr:
            if line.startswith("[ocpstab] Fig. 1"):
                proc.send_signal(signal.SIGKILL)
                break
        else:
            pytest.fail("the run ended before its first stage was reported")
    finally:
        proc.wait(timeout=60)
        proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL
    stale = _leftovers(tmp_path)
    assert len(stale) == 1 and stale[0].startswith(".results.ocpstab-reproduce.") and stale[0].endswith(".staging")
    assert any((tmp_path / stale[0]).iterdir())  # the killed run had written Fig. 1 there
    assert _snapshot(previous) == before  # the previous set, intact and complete
    old_id = _check_manifest(previous)["run_id"]

    (previous / ".fig1_spectrum.k3x_9aq0.png").write_bytes(b"")  # as versions before MANIFEST.json left them
    (previous / ".REPORT.a1b2c3d4.md").write_bytes(b"")
    lines: list[str] = []
    reproduce(previous, progress=lines.append, quick=True)
    assert _leftovers(tmp_path) == []
    assert sorted(p.name for p in previous.iterdir()) == sorted([*FILES, MANIFEST])  # temporaries gone
    assert _check_manifest(previous)["run_id"] != old_id
    assert any("left by an interrupted run" in ln for ln in lines)


# ---------------------------------------------------------------------- installing a set
def _stage(out: Path, files: dict[str, str]) -> Staging:
    staging = Staging.create(out, STEMS)
    for name, text in files.items():
        (staging.path / name).write_text(text)
    staging.write_manifest(plan="test")
    return staging


def test_a_folder_of_earlier_results_is_replaced_whole(tmp_path):
    out = tmp_path / "results"
    out.mkdir()
    (out / "REPORT.md").write_text("old")
    (out / "fig1_spectrum.png").write_text("old")
    staging = _stage(out, {"REPORT.md": "new", "fig2_velocity.json": "new"})
    assert staging.install() in ("exchanged", "renamed")
    staging.close()
    assert sorted(p.name for p in out.iterdir()) == ["MANIFEST.json", "REPORT.md", "fig2_velocity.json"]
    assert (out / "REPORT.md").read_text() == "new"
    _check_manifest(out)
    assert _leftovers(tmp_path) == []


def test_files_of_the_users_are_kept_and_the_set_is_moved_in(tmp_path):
    out = tmp_path / "results"
    out.mkdir()
    (out / "REPORT.md").write_text("old")
    (out / "notes.txt").write_text("mine")
    (out / ".hidden").write_text("mine too")
    staging = _stage(out, {"REPORT.md": "new"})
    assert staging.install() == "moved in"
    staging.close()
    assert (out / "notes.txt").read_text() == "mine" and (out / ".hidden").read_text() == "mine too"
    assert (out / "REPORT.md").read_text() == "new"
    assert _leftovers(tmp_path) == [] and not (out / ".installing").exists()


def test_the_working_folder_is_never_renamed(tmp_path, monkeypatch):
    out = tmp_path / "results"
    out.mkdir()
    (out / "REPORT.md").write_text("old")
    monkeypatch.chdir(out)
    staging = _stage(Path("."), {"REPORT.md": "new"})
    assert staging.install() == "moved in"
    staging.close()
    assert Path.cwd() == out and (out / "REPORT.md").read_text() == "new"


def test_a_move_interrupted_midway_is_marked_incomplete_and_finished_by_the_next_run(tmp_path, monkeypatch):
    import ocpstab.paper.output as output

    out = tmp_path / "results"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    first = _stage(out, {"REPORT.md": "one", "fig1_spectrum.json": "one"})
    first.install()
    first.close()
    staging = _stage(out, {"REPORT.md": "two", "fig1_spectrum.json": "two"})
    moved = []
    real_move = output._move

    def dying_move(src, dst):
        if moved:
            raise KeyboardInterrupt  # interrupted after the first file
        moved.append(src.name)
        real_move(src, dst)

    monkeypatch.setattr(output, "_move", dying_move)
    with pytest.raises(KeyboardInterrupt):
        staging.install()
    staging.close()
    monkeypatch.setattr(output, "_move", real_move)
    assert not (out / MANIFEST).exists()  # a mixed set has no MANIFEST.json
    notes = recover(out, STEMS)
    assert any("finished installing" in n for n in notes)
    assert (out / "REPORT.md").read_text() == "two" and (out / "fig1_spectrum.json").read_text() == "two"
    assert (out / "notes.txt").read_text() == "mine"
    assert _leftovers(tmp_path) == []
    manifest = json.loads((out / MANIFEST).read_text())
    assert {f["name"] for f in manifest["files"]} == {"REPORT.md", "fig1_spectrum.json"}


def test_an_old_set_renamed_aside_is_restored_when_the_folder_is_missing(tmp_path):
    aside = tmp_path / ".results.ocpstab-reproduce.20250101T000000Z-abcdef.1.old"
    aside.mkdir()
    (aside / "REPORT.md").write_text("previous")
    notes = recover(tmp_path / "results", STEMS)
    assert (tmp_path / "results" / "REPORT.md").read_text() == "previous" and len(notes) == 1


def test_the_folders_of_a_run_in_progress_are_left_alone(tmp_path):
    fcntl = pytest.importorskip("fcntl")
    live = tmp_path / ".results.ocpstab-reproduce.20250101T000000Z-abcdef.1.staging"
    live.mkdir()
    (live / "REPORT.md").write_text("being written")
    fd = os.open(live, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        assert recover(tmp_path / "results", STEMS) == []
        assert (live / "REPORT.md").read_text() == "being written"
    finally:
        os.close(fd)
    recover(tmp_path / "results", STEMS)
    assert not live.exists()


def test_unknown_files_in_a_stale_folder_are_not_removed(tmp_path):
    stale = tmp_path / ".results.ocpstab-reproduce.20250101T000000Z-abcdef.1.staging"
    stale.mkdir()
    (stale / "REPORT.md").write_text("ours")
    (stale / "someone-elses.txt").write_text("theirs")
    notes = recover(tmp_path / "results", STEMS)
    assert (stale / "someone-elses.txt").read_text() == "theirs" and not (stale / "REPORT.md").exists()
    assert any("does not make" in n for n in notes)


# ---------------------------------------------------------------------- the figures
@pytest.fixture(scope="module")
def pair():
    problem = jellyfish()
    values = {"alpha": 3e-3}
    return problem, solve_indirect(problem, 0.2, MP, values), solve_direct(problem, 0.2, MP, values)


def test_solutions_plot_shows_both_methods_nodal_costates_and_a_difference_panel(pair):
    from ocpstab.plots import plot_solutions, plt

    problem, ind, dr = pair
    fig = plot_solutions([ind, dr], problem=problem)
    try:
        axes = fig.axes
        assert len(axes) == 4  # v, u, λ and |indirect − direct|
        lam_lines = [ln for ln in axes[2].lines if ln.get_label() in ("indirect MP", "direct MP")]
        assert len(lam_lines) == 2
        for line, r in zip(lam_lines, (ind, dr)):
            np.testing.assert_array_equal(line.get_xdata(), r.t)  # nodal costates, at the nodes
            np.testing.assert_array_equal(line.get_ydata(), r.lam[:, 0])
        direct_v = next(ln for ln in axes[0].lines if ln.get_label() == "direct MP")
        assert direct_v.get_linestyle() == "None" and direct_v.get_marker() == "o"  # markers over the line
        assert "indirect MP" in fig.get_suptitle() and "direct MP" in fig.get_suptitle()
        diff = next(ln for ln in axes[3].lines if ln.get_label() == "x")
        np.testing.assert_allclose(
            diff.get_ydata(), np.maximum(np.abs(ind.x - dr.x)[:, 0], diff.get_ydata().min()), rtol=0
        )
    finally:
        plt.close(fig)


def test_solutions_plot_draws_the_closed_form_it_is_given_and_none_by_name(pair):
    from ocpstab.plots import plot_solutions, plt

    _, ind, _ = pair
    calls = []

    def exact(t, values):
        calls.append(values["alpha"])
        return {"x": np.full((t.size, 1), 7.0), "u": np.zeros((t.size, 1)), "lam": np.zeros((t.size, 1))}

    fig = plot_solutions([ind], exact=exact)
    closed = [ln for ln in fig.axes[0].lines if ln.get_label() == "closed form"]
    assert calls == [3e-3] and len(closed) == 1 and np.all(closed[0].get_ydata() == 7.0)
    assert "indirect MP" in fig.get_suptitle()
    plt.close(fig)
    fig = plot_solutions([ind])  # no problem, no closed form: nothing looked up by the name "jellyfish"
    assert not [ln for ax in fig.axes for ln in ax.lines if ln.get_label() == "closed form"]
    plt.close(fig)


USER_JELLYFISH = '''
import casadi as ca
from ocpstab import Problem


def model():
    """A user model that happens to be called jellyfish: two states, no closed form."""
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u")
    alpha, T = ca.SX.sym("alpha"), ca.SX.sym("T")
    return Problem.define(
        name="jellyfish",
        states=x,
        controls=u,
        parameters=[(alpha, 1e-2, "control weight", True), (T, 2.0, "final time", True)],
        dynamics=ca.vertcat(x[1], -x[0] + u),
        running_cost=0.5 * (x[0] - 1) ** 2 + 0.5 * alpha * u**2,
        initial_state=ca.vertcat(0.0, 0.0),
    )
'''


def test_compare_plot_of_a_user_model_named_like_a_built_in(tmp_path):
    model = tmp_path / "mine.py"
    model.write_text(USER_JELLYFISH)
    png = tmp_path / "compare.png"
    code = main(["compare", f"{model}:model", "--tau", "0.5", "--alpha", "1e-2", "--dt", "0.1", "--plot", str(png)])
    assert code == 0 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_phase_plot_reads_plainly_and_marks_the_oscillatory_side():
    from ocpstab.plots import plot_phase, plt

    records = [
        {"method": m, "tau": 0.5, "alpha": a, "dt": d, "observed_class": "smooth", "dichotomy_preserved": True}
        for m in ("indirect", "direct")
        for a in (1e-4, 1e-3, 1e-2)
        for d in (0.02, 0.1, 0.4)
    ]
    curves = [
        {"method": "indirect", "tau": 0.5, "dt": [0.02, 0.1, 0.4], "alpha": [1e-4, 2.5e-3, 4e-2]},
        {"method": "direct", "tau": 0.5, "dt": [0.02, 0.1, 0.4], "alpha": [None, None, None]},
    ]
    fig = plot_phase(records, curves)
    try:
        fig.canvas.draw()
        for ax in fig.axes:
            assert ax.get_legend() is None  # one legend, below the panels
            labels = [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
            assert labels and all(re.fullmatch(r"\d+(\.\d+)?", s) for s in labels), labels  # 0.2, not 2×10⁻¹
        lo, hi = fig.axes[0].get_ylim()
        shown = [t.get_text() for t in fig.axes[0].get_yticklabels() if lo <= t.get_position()[1] <= hi]
        assert shown == ["0.02", "0.05", "0.1", "0.2"]
        texts = [t.get_text() for t in fig.axes[0].texts]
        assert "← oscillatory" in texts and "smooth →" in texts
        assert "no oscillatory onset" in fig.axes[1].get_title()
        legend_texts = [t.get_text() for t in fig.legends[0].get_texts()]
        assert "theory: oscillatory side (α below the onset)" in legend_texts
    finally:
        plt.close(fig)
