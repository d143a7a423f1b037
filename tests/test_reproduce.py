"""`ocpstab reproduce`: every figure, its data and REPORT.md, written safely."""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ocpstab.cli import main
from ocpstab.models.jellyfish import alpha_threshold

ROOT = Path(__file__).resolve().parents[1]
FIGURES = (
    "fig1_spectrum",
    "fig2_velocity",
    "fig3_phase",
    "fig4_pendulum",
    "fig4_onset",
    "fig5_bounds",
    "rk_phase",
    "heat_ringing",
    "heat_phase",
)


#: The data file of each figure.
DATA = {
    "fig1_spectrum": ("json",),
    "fig2_velocity": ("json",),
    "fig3_phase": ("csv", "json"),
    "fig4_pendulum": ("json",),
    "fig4_onset": ("json",),
    "fig5_bounds": ("json",),
    "rk_phase": ("json",),
    "heat_ringing": ("json",),  # the data of the whole heat section
    "heat_phase": (),
}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    keep = out / "notes.txt"
    keep.write_text("mine")
    stale = out / "REPORT.md"
    stale.write_text("old report")
    code = main(["reproduce", "--out", str(out), "--jobs", "2", "--quick"])  # every stage and file, coarse grids
    return code, out


@pytest.mark.slow
def test_reproduce_writes_every_figure_with_its_data(run):
    code, out = run
    assert code == 0
    for stem in FIGURES:
        assert (out / f"{stem}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", stem
        assert (out / f"{stem}.pdf").read_bytes()[:5] == b"%PDF-", stem
        for ext in DATA[stem]:
            text = (out / f"{stem}.{ext}").read_text()
            if ext == "json":
                assert isinstance(json.loads(text), dict) and json.loads(text), stem
            else:
                header, *rows = text.splitlines()
                assert "alpha" in header.split(",") and rows, stem
    data = json.loads((out / "fig3_phase.json").read_text())
    assert "spec" in data and "mismatches" in data
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary file left


@pytest.mark.slow
def test_report_lays_the_papers_numbers_beside_ours(run):
    _, out = run
    text = (out / "REPORT.md").read_text()
    assert "old report" not in text
    assert "| α_th,MP (Eq. aMP) | 2.5E-3 |" in text and "| α_th,iE (Eq. aiE) | 1.01E-2 |" in text
    assert f"{alpha_threshold(0.5, 0.1):.6g}" in text and f"{alpha_threshold(0.0, 0.1):.6g}" in text
    for section in (
        "Findings beyond the paper",
        "dichotomy",
        "Convergence orders",
        "pendulum",
        "Corrections",
        "Control bounds",
        "Runge–Kutta and collocation schemes",
        "The heat equation",
        "CFL-like bound",
    ):
        assert section in text


@pytest.mark.slow
def test_files_it_does_not_make_are_left_alone(run):
    _, out = run
    assert (out / "notes.txt").read_text() == "mine"


def test_unwritable_output_is_refused_before_any_work(tmp_path):
    blocker = tmp_path / "file.txt"
    blocker.write_text("x")
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "ocpstab", "reproduce", "--out", str(blocker / "out")],
        capture_output=True,
        text=True,
        env=env,
    )
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and "--out" in proc.stderr
    assert "Traceback" not in proc.stderr and time.perf_counter() - start < 15
