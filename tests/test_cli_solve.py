"""`ocpstab solve` end to end: the JSON contract and the error contract."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ocpstab.cli import main

ROOT = Path(__file__).resolve().parents[1]
KEYS = {"t", "x", "u", "t_u", "lam", "t_lam", "cost", "success", "status", "message", "method", "tau", "alpha", "dt"}


def run_cli(*args):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "ocpstab", *args], capture_output=True, text=True, env=env, cwd=ROOT)


def test_solve_json_to_stdout_has_the_contract_keys(jelly):
    proc = run_cli(
        "solve", "jellyfish", "--method", "indirect", "--tau", "0.5", "--alpha", "1e-2", "--dt", "0.1", "--json", "-"
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert KEYS | {"params", "timing", "exact", "error_vs_exact"} <= set(out)
    assert out["success"] is True and out["method"] == "indirect" and out["tau"] == 0.5
    assert set(out["timing"]) >= {"build_s", "solve_s"}
    assert set(out["exact"]) == {"x", "u", "lam"} and set(out["error_vs_exact"]) == {"x", "u", "lam"}
    x = np.array(out["x"])
    assert x.shape == (101, 1) and np.array(out["u"]).shape == (100, 1) and np.array(out["lam"]).shape == (101, 1)
    # error_vs_exact is the max abs difference against the closed form evaluated independently here
    ex = jelly.exact(np.array(out["t"]), out["params"])["x"]
    assert out["error_vs_exact"]["x"] == pytest.approx(np.abs(x - ex).max(), rel=1e-12)


def test_solve_writes_json_file_and_plot(tmp_path):
    js, png = tmp_path / "r.json", tmp_path / "r.png"
    code = main(
        ["solve", "jellyfish", "--tau", "iE", "--alpha", "0.1", "--dt", "0.05", "--json", str(js), "--plot", str(png)]
    )
    assert code == 0
    data = json.loads(js.read_text())
    assert data["tau"] == 0.0 and data["params"]["alpha"] == 0.1
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary files left


def test_set_overrides_a_parameter(tmp_path):
    js = tmp_path / "r.json"
    assert (
        main(
            [
                "solve",
                "jellyfish",
                "--tau",
                "0.5",
                "--alpha",
                "0.1",
                "--dt",
                "0.1",
                "--set",
                "vt=5",
                "--set",
                "T=5",
                "--json",
                str(js),
            ]
        )
        == 0
    )
    data = json.loads(js.read_text())
    assert data["params"]["vt"] == 5.0 and data["params"]["T"] == 5.0 and len(data["t"]) == 51


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--alpha", "0", "--dt", "0.1", "--tau", "0.5"], "alpha"),
        (["--alpha", "-1e-3", "--dt", "0.1", "--tau", "0.5"], "alpha"),
        (["--alpha", "1e-2", "--dt", "0", "--tau", "0.5"], "dt"),
        (["--alpha", "1e-2", "--dt", "0.3", "--tau", "0.5"], "dt"),
        (["--alpha", "1e-2", "--dt", "0.1", "--tau", "1.5"], "tau"),
        (["--alpha", "nan", "--dt", "0.1", "--tau", "0.5"], "alpha"),
        (["--alpha", "1e-2", "--dt", "inf", "--tau", "0.5"], "dt"),
        (["--alpha", "1e-2", "--dt", "0.1", "--tau", "0.5", "--set", "nope=1"], "nope"),
        (["--alpha", "1e-2", "--dt", "0.1", "--tau", "0.5", "--set", "vt"], "NAME=VALUE"),
        (["--alpha", "1e-2", "--dt", "0.1", "--tau", "0.5", "--set", "vt=abc"], "vt"),
        (["--alpha", "1e-2", "--dt", "0.1", "--tau", "0.5", "--set", "m=nan"], "m"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, needle):
    proc = run_cli("solve", "jellyfish", *args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    assert needle in lines[0]
    assert proc.stdout == ""


def test_written_files_get_the_usual_mode_not_mkstemps_0600(tmp_path):
    from ocpstab._io import write_text

    old = os.umask(0o022)
    try:
        path = write_text(tmp_path / "a.txt", "x")
    finally:
        os.umask(old)
    assert (path.stat().st_mode & 0o777) == 0o644
