"""Ctrl-C while a solver iterates: exit 130, one line, nothing made up on disk, and a sweep resumes the point.

The signal is sent once the child has spent a given CPU time (read from /proc/PID/stat, so the load of
the machine does not move it), chosen in the middle of a solver call that lasts a few CPU seconds:
the Newton rootfinder of the indirect pendulum at N = 4000 (its first call runs from about 1.7 to 5 s),
Ipopt on the bounded pendulum at N = 4000 (from about 1.6 to 8 s).  CasADi swallows a SIGINT that
arrives there (`ocpstab.methods._interrupt`), which is what these tests hold against.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc to read CPU time")

#: CPU seconds the child may spend after the signal: the interrupted call returns within a fraction of a
#: second, while a solve that goes on (a retry, a continuation) takes many seconds more.
AFTER = 1.5
#: One BLAS and OpenMP thread: spinning helper threads would add CPU time that depends on the load.
ENV = {**os.environ, "OCPSTAB_TRACEBACK": "", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


def _cpu(pid: int) -> float:
    """User + system CPU seconds of process `pid` (fields 14 and 15 of /proc/PID/stat)."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _interrupt(argv: list[str], cwd: Path, at: float) -> tuple[int, str, str, float]:
    """Run ``ocpstab ARGV``, send SIGINT once it has used `at` CPU seconds; (status, out, err, CPU after)."""
    child = subprocess.Popen(
        [sys.executable, "-m", "ocpstab", *argv],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=ENV,
    )
    try:
        while child.poll() is None and _cpu(child.pid) < at:
            time.sleep(0.01)
        assert child.poll() is None, f"ended before {at} CPU s: {child.communicate()}"
        sent = _cpu(child.pid)
        child.send_signal(signal.SIGINT)
        # the CPU time of the ended child is read from its resource usage
        _, status, usage = os.wait4(child.pid, 0)
        child.returncode = os.waitstatus_to_exitcode(status)
        out, err = child.stdout.read(), child.stderr.read()
    finally:
        if child.poll() is None:
            child.kill()
        child.stdout.close()
        child.stderr.close()
    return child.returncode, out, err, usage.ru_utime + usage.ru_stime - sent


def _assert_interrupted(status: int, out: str, err: str, after: float) -> None:
    assert status == 130, (status, out, err)
    assert err.splitlines() == ["ocpstab: interrupted"], err
    assert out == ""
    assert after < AFTER, f"the command went on for {after:.1f} CPU s after the interrupt"


INDIRECT = ["pendulum", "--tau", "MP", "--alpha", "1e-4", "--dt", "0.001"]
DIRECT = ["pendulum-bounded", "--method", "direct", "--tau", "MP", "--alpha", "1e-5", "--dt", "0.001"]


@pytest.mark.parametrize(
    ("argv", "at"),
    [(["solve", *INDIRECT], 3.0), (["solve", *DIRECT], 3.5), (["compare", *INDIRECT], 3.0)],
    ids=["solve-indirect", "solve-direct", "compare"],
)
def test_interrupt_inside_a_solve_writes_nothing(tmp_path, argv, at):
    status, out, err, after = _interrupt([*argv, "--json", "r.json", "--plot", "r.png"], tmp_path, at)
    _assert_interrupted(status, out, err, after)
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_interrupt_inside_an_onset_probe_writes_nothing(tmp_path):
    argv = ["onset", "pendulum", "--tau", "MP", "--dt", "0.001", "--alpha-range", "1e-4:1.2e-4", "--json", "o.json"]
    status, out, err, after = _interrupt(argv, tmp_path, 2.5)  # the first probe's rootfinder: 1.6 to 3.4 CPU s
    _assert_interrupted(status, out, err, after)
    assert list(tmp_path.iterdir()) == []


def _records(path: Path) -> list[dict]:
    lines = path.read_text().splitlines()
    return [json.loads(line) for line in lines[1:]]


def test_interrupt_inside_a_serial_sweep_point_then_resume(tmp_path):
    # columns N = 8000 (alpha 1e-3, then 1e-4 warm-started) and N = 40; the signal lands in the second
    # point's rootfinder (about 5.3 to 12.8 CPU s on a quiet machine), after the first point was recorded
    argv = ["phase", "pendulum", "--tau", "MP", "--alpha", "1e-4:1e-3:2", "--dt", "0.0005:0.1:2", "--jobs", "1"]
    argv += ["--out", "ph", "--no-progress"]
    status, out, err, after = _interrupt(argv, tmp_path, 8.5)
    _assert_interrupted(status, out, err, after)
    folder = tmp_path / "ph"
    assert sorted(p.name for p in folder.iterdir()) == ["phase.jsonl"]  # no table, no figure, no lock
    done = _records(folder / "phase.jsonl")
    assert [(r["N"], r["alpha"]) for r in done] == [(8000, pytest.approx(1e-3))]
    assert done[0]["status"] == "success"

    resumed = subprocess.run(
        [sys.executable, "-m", "ocpstab", *argv, "--resume"], cwd=tmp_path, capture_output=True, text=True, env=ENV
    )
    assert resumed.returncode == 0, resumed.stderr
    records = _records(folder / "phase.jsonl")
    assert len(records) == 4 and records[0] == done[0]  # the finished point kept, the others computed once
    keys = sorted((r["N"], r["alpha"]) for r in records)
    assert keys == sorted({(r["N"], r["alpha"]) for r in records})
    interrupted = [r for r in records if r["N"] == 8000 and r["alpha"] == pytest.approx(1e-4)]
    assert len(interrupted) == 1 and interrupted[0]["status"] == "success"
    table = json.loads((folder / "phase.json").read_text())["records"]
    assert len(table) == 4 and all(r["status"] == "success" for r in table)


# ---------------------------------------------------------------------- the errors CasADi makes of an interrupt
def _casadi_swallowed() -> RuntimeError:
    return RuntimeError(
        "Error in Function::call for 'indirect' [Newton] at .../casadi/core/function.cpp:514:\nKeyboardInterrupt"
    )


def _exception_set() -> SystemError:
    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as ki:
            raise SystemError("<function DM.__array__> returned a result with an exception set") from ki
    except SystemError as exc:
        return exc


@pytest.mark.parametrize("make", [_casadi_swallowed, _exception_set], ids=["RuntimeError", "SystemError"])
def test_an_error_made_of_an_interrupt_ends_the_command_with_130(monkeypatch, capsys, make):
    import ocpstab.commands.solve as solve_command
    from ocpstab.cli import main

    def interrupted(*args, **kwargs):
        raise make()

    monkeypatch.setattr(solve_command, "solve_point", interrupted)
    assert main(["solve", "jellyfish", "--tau", "MP", "--alpha", "1e-2", "--dt", "0.1"]) == 130
    captured = capsys.readouterr()
    assert captured.err.splitlines() == ["ocpstab: interrupted"] and captured.out == ""


@pytest.mark.parametrize("make", [_casadi_swallowed, _exception_set], ids=["RuntimeError", "SystemError"])
def test_an_error_made_of_an_interrupt_is_not_a_sweep_point(tmp_path, monkeypatch, make):
    import ocpstab.sweep._point as point_module
    from ocpstab.models import load_model
    from ocpstab.sweep import run_sweep

    real, calls = point_module._solve, []

    def second_interrupted(*args, **kwargs):
        calls.append(args)
        if len(calls) == 2:
            raise make()
        return real(*args, **kwargs)

    monkeypatch.setattr(point_module, "_solve", second_interrupted)
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(load_model("jellyfish"), alpha=(1e-3, 1e-2, 2), dt=(0.1, 0.2, 2), jobs=1, out=out)
    records = _records(out / "phase.jsonl")
    assert len(records) == 1 and records[0]["status"] == "success"  # the first point kept, the second not made up
    assert sorted(p.name for p in out.iterdir()) == ["phase.jsonl"]
