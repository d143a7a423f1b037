"""What a solve refuses, a sweep, an onset search and a comparison refuse before their first solve; a sweep's files.

Each refusal is checked on the command line (exit 2, one line, nothing written: not even the --out folder)
and through the API (an InputError), with the solver and the theory replaced by functions that record
being called, so that "before the first point" is a fact of the test, not of a clock.
"""

from __future__ import annotations

import os
import stat

import pytest

import ocpstab
import ocpstab.compare as compare_module
import ocpstab.onset._observed as observed_module
import ocpstab.sweep._output as output_module
import ocpstab.sweep._point as point_module
from ocpstab import InputError
from ocpstab.cli import main
from ocpstab.models import load_model
from ocpstab.pipeline import memory_estimate
from ocpstab.sweep import run_sweep

#: A model whose control bounds are parameters, so that --set can give lower > upper.
BOX_MODEL = """
import casadi as ca
from ocpstab import Problem

def make():
    x, u, alpha, lo, hi = (ca.SX.sym(n) for n in ("x", "u", "alpha", "u_lo", "u_hi"))
    return Problem.define(name="box", states=x, controls=u,
                          parameters=[(alpha, 0.1, "control weight", True), (lo, -1.0), (hi, 1.0)],
                          dynamics=-x + u, running_cost=0.5 * (x - 1) ** 2 + 0.5 * alpha * u ** 2,
                          initial_state=0.0, horizon=1.0, control_bounds={"u": (lo, hi)})
"""

#: A control entering linearly (∂²H/∂u² ≡ 0): the indirect method cannot determine it.
SINGULAR_MODEL = """
import casadi as ca
from ocpstab import Problem

def make():
    x, u, alpha = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("alpha")
    return Problem.define(name="singular", states=x, controls=u, parameters=[(alpha, 1e-2)], dynamics=u,
                          running_cost=x**2 + alpha * u, initial_state=1.0, horizon=1.0)
"""

GRID = ["--alpha", "1e-3:1e-2:2", "--dt", "0.1:0.2:2", "--jobs", "1", "--no-progress"]


@pytest.fixture
def nothing_runs(monkeypatch):
    """Every solve of a sweep point, every theory curve and onset, recorded instead of run."""
    calls: list[str] = []

    def refuse(name):
        def record(*args, **kwargs):
            calls.append(name)
            raise AssertionError(f"{name} called before the refusal")

        return record

    monkeypatch.setattr(point_module, "_solve", refuse("sweep solve"))
    monkeypatch.setattr(output_module, "theory_curves", refuse("theory curves"))
    monkeypatch.setattr(observed_module, "theoretical_onset", refuse("theoretical onset"))
    monkeypatch.setattr(observed_module, "run_solve", refuse("onset solve"))
    monkeypatch.setattr(compare_module, "solve", refuse("compare solve"))
    return calls


def _box(tmp_path) -> str:
    (tmp_path / "box.py").write_text(BOX_MODEL)
    return f"{tmp_path / 'box.py'}:make"


def _singular(tmp_path) -> str:
    (tmp_path / "singular.py").write_text(SINGULAR_MODEL)
    return f"{tmp_path / 'singular.py'}:make"


#: (environment, arguments after `phase`, text of the one error line)
PHASE_CASES = {
    "memory cap 1K": ({"OCPSTAB_MEMORY_CAP": "1K"}, ["jellyfish"], "above the cap"),
    "memory cap garbage": ({"OCPSTAB_MEMORY_CAP": "garbage"}, ["jellyfish"], "OCPSTAB_MEMORY_CAP must be"),
    "above the cap": ({}, ["heat:nx=500", "--dt", "1e-4:2e-4:2"], "above the cap of 4 GiB"),
    "bounds lo > hi": ({}, ["{box}", "--set", "u_lo=2"], "lower 2 > upper 1"),
    "direct refuses the pairing": (
        {},
        ["jellyfish", "--method", "direct", "--scheme", "gauss2/trapezoidal"],
        "pairs the costates with its adjoint",
    ),
    "indirect needs a regular control": ({}, ["{singular}"], "needs ∂²H/∂u² to be invertible"),
}


def _phase_argv(case_args, tmp_path):
    argv = [a.format(box=_box(tmp_path), singular=_singular(tmp_path)) for a in case_args]
    grid = list(GRID)
    if "--dt" in argv:  # the case gives its own dt range
        i = grid.index("--dt")
        del grid[i : i + 2]
    return ["phase", *argv, *grid, "--out", str(tmp_path / "out")]


@pytest.mark.parametrize("case", list(PHASE_CASES))
def test_phase_refuses_before_the_first_point(tmp_path, capsys, monkeypatch, nothing_runs, case):
    env, args, expected = PHASE_CASES[case]
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    assert main(_phase_argv(args, tmp_path)) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and err.startswith("ocpstab: error:") and expected in err, err
    assert nothing_runs == []
    assert not (tmp_path / "out").exists()  # refused before the folder was made


def _api_case(case, tmp_path):
    env = PHASE_CASES[case][0]
    kwargs: dict = {"alpha": (1e-3, 1e-2, 2), "dt": (0.1, 0.2, 2), "jobs": 1, "out": tmp_path / "out"}
    if case == "above the cap":
        problem, kwargs["dt"] = load_model("heat:nx=500"), (1e-4, 2e-4, 2)
    elif case == "bounds lo > hi":
        problem, kwargs["overrides"] = load_model(_box(tmp_path)), {"u_lo": 2.0}
    elif case == "indirect needs a regular control":
        problem = load_model(_singular(tmp_path))
    elif case == "direct refuses the pairing":
        problem, kwargs["methods"], kwargs["taus"] = load_model("jellyfish"), ("direct",), ("gauss2/trapezoidal",)
    else:
        problem = load_model("jellyfish")
    return env, problem, kwargs


@pytest.mark.parametrize("case", list(PHASE_CASES))
def test_run_sweep_refuses_before_the_first_point(tmp_path, monkeypatch, nothing_runs, case):
    env, problem, kwargs = _api_case(case, tmp_path)
    for key, value in env.items():
        monkeypatch.setenv(key, value)
    with pytest.raises(InputError, match=PHASE_CASES[case][2]):
        run_sweep(problem, **kwargs)
    assert nothing_runs == []
    assert not (tmp_path / "out").exists()


def test_onset_refuses_above_the_cap_before_the_theory(capsys, nothing_runs):
    # the transfer matrices of heat:nx=500 at dt = 1e-4 take many seconds: the cap is checked first
    assert main(["onset", "heat:nx=500", "--tau", "MP", "--dt", "1e-4"]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "above the cap" in err and "N = 10000" in err
    with pytest.raises(InputError, match="above the cap"):
        ocpstab.onset.observed_onset(load_model("heat:nx=500"), 1e-4, scheme="MP")
    assert nothing_runs == []


@pytest.mark.parametrize("env", ["1K", "garbage"])
def test_onset_and_compare_refuse_a_bad_cap_before_solving(monkeypatch, capsys, nothing_runs, env):
    monkeypatch.setenv("OCPSTAB_MEMORY_CAP", env)
    for argv in (["onset", "jellyfish", "--tau", "MP", "--dt", "0.1"], ["compare", "jellyfish", "--tau", "MP"]):
        extra = ["--alpha", "1e-2", "--dt", "0.1"] if argv[0] == "compare" else []
        assert main([*argv, *extra]) == 2
        err = capsys.readouterr().err
        assert len(err.splitlines()) == 1 and "OCPSTAB_MEMORY_CAP" in err, err
    assert nothing_runs == []


def test_compare_refuses_the_direct_side_before_the_indirect_solve(monkeypatch, nothing_runs):
    problem = load_model("heat:nx=200")
    N = 1000
    indirect = memory_estimate(problem, ocpstab.Indirect(), N, ocpstab.MP)
    direct = memory_estimate(problem, ocpstab.Direct(), N, ocpstab.MP)
    assert indirect is not None and direct is not None and indirect != direct
    cap = int((indirect + direct) / 2)
    monkeypatch.setenv("OCPSTAB_MEMORY_CAP", str(cap))
    refused = "direct" if direct > indirect else "indirect"
    with pytest.raises(InputError, match=f"the {refused} solve .* above the cap"):
        compare_module.compare(problem, problem.values()["T"] / N, "MP", {"alpha": 1e-2})
    assert nothing_runs == []


# ---------------------------------------------------------------------- files
@pytest.mark.parametrize("name", ["phase.csv", "phase.json", "phase.png"])
@pytest.mark.parametrize("resume", [False, True], ids=["force", "resume"])
def test_a_read_only_output_is_refused_before_the_first_point(tmp_path, capsys, monkeypatch, name, resume):
    out = tmp_path / "out"
    argv = ["phase", "jellyfish", *GRID, "--out", str(out)]
    if resume:  # a finished sweep to resume, whose table is made read-only
        assert main(argv) == 0
        (out / "phase.jsonl").write_text("\n".join((out / "phase.jsonl").read_text().splitlines()[:2]) + "\n")
    else:
        out.mkdir()
        (out / "phase.csv").write_text("an earlier table\n")
    target = out / name
    if not target.exists():
        target.write_text("old\n")
    before = target.read_bytes()
    jsonl = (out / "phase.jsonl").read_bytes() if resume else None
    target.chmod(0o444)
    capsys.readouterr()
    solved: list[object] = []
    real = point_module._solve
    monkeypatch.setattr(point_module, "_solve", lambda *a, **k: solved.append(a) or real(*a, **k))
    status = main([*argv, "--resume" if resume else "--force"])
    err = capsys.readouterr().err
    assert status == 2, err
    assert len(err.splitlines()) == 1 and str(target) in err and "read-only" in err, err
    assert solved == []  # found before the first point
    assert target.read_bytes() == before and stat.S_IMODE(target.stat().st_mode) == 0o444
    if resume:
        assert (out / "phase.jsonl").read_bytes() == jsonl  # nothing appended
    assert not (out / ".phase.lock").exists()


@pytest.mark.parametrize("kind", ["symbolic link", "dangling symbolic link", "hard link", "fifo"])
def test_the_lock_file_never_acts_on_another_file(tmp_path, capsys, kind):
    out = tmp_path / "out"
    out.mkdir()
    precious = tmp_path / "precious.txt"
    precious.write_text("do not truncate\n")
    lock = out / ".phase.lock"
    if kind == "symbolic link":
        lock.symlink_to(precious)
    elif kind == "dangling symbolic link":
        lock.symlink_to(tmp_path / "nowhere")
    elif kind == "hard link":
        os.link(precious, lock)
    else:
        os.mkfifo(lock)
    status = main(["phase", "jellyfish", *GRID, "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 2 and len(err.splitlines()) == 1 and ".phase.lock" in err, err
    assert precious.read_text() == "do not truncate\n"
    assert not (tmp_path / "nowhere").exists()
    assert sorted(p.name for p in out.iterdir()) == [".phase.lock"]  # nothing else written
