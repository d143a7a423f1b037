"""Sweeps: resume after a kill, corrupt resume files, Dask, bad ranges."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ocpstab.errors import InputError
from ocpstab.sweep import FIELDS, parse_range, records_equal, run_sweep

ROOT = Path(__file__).resolve().parents[1]
SMALL = {"methods": ("indirect",), "taus": (0.5, 0.0), "alpha": (1e-4, 1e-1, 5), "dt": (0.05, 0.2, 3)}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref")
    return run_sweep("jellyfish", **SMALL, out=out, jobs=1)


def test_uninterrupted_sweep_writes_all_outputs(reference):
    folder = reference.folder
    assert len(reference.records) == 2 * 5 * 3
    for name in ("phase.csv", "phase.json", "phase.png", "phase.jsonl"):
        assert (folder / name).stat().st_size > 0
    header = (folder / "phase.csv").read_text().splitlines()[0].split(",")
    assert tuple(header) == FIELDS
    data = json.loads((folder / "phase.json").read_text())
    assert len(data["records"]) == 30 and data["spec"]["model"] == "jellyfish"


def test_parallel_pool_gives_the_same_table(reference, tmp_path):
    par = run_sweep("jellyfish", **SMALL, out=tmp_path, jobs=2)
    assert records_equal(par.records, reference.records)


def test_interrupted_then_resumed_equals_uninterrupted(reference, tmp_path):
    seen = []

    def stop_after_seven(rec):
        seen.append(rec)
        if len(seen) == 7:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep("jellyfish", **SMALL, out=tmp_path, jobs=1, on_record=stop_after_seven)
    lines = (tmp_path / "phase.jsonl").read_text().splitlines()
    assert len(lines) == 1 + 7  # header + every finished point, nothing lost
    with pytest.raises(InputError, match="--resume"):
        run_sweep("jellyfish", **SMALL, out=tmp_path, jobs=1)
    resumed = run_sweep("jellyfish", **SMALL, out=tmp_path, jobs=1, resume=True, on_record=lambda r: seen.append(r))
    assert len(seen) == 30  # the 23 missing points only were computed
    assert records_equal(resumed.records, reference.records)


def test_sigkilled_cli_sweep_resumes_to_the_same_table(reference, tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    args = [
        sys.executable,
        "-m",
        "ocpstab",
        "phase",
        "jellyfish",
        "--method",
        "indirect",
        "--tau",
        "MP,iE",
        "--alpha",
        "1e-4:1e-1:5",
        "--dt",
        "0.05:0.2:3",
        "--out",
        str(tmp_path),
        "--jobs",
        "1",
        "--no-progress",
    ]
    proc = subprocess.Popen(args, env=env, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    resume_file = tmp_path / "phase.jsonl"
    deadline = time.time() + 60
    while time.time() < deadline and proc.poll() is None:
        if resume_file.exists() and len(resume_file.read_bytes().splitlines()) >= 4:
            proc.send_signal(signal.SIGKILL)
            break
        time.sleep(0.005)
    proc.wait()
    killed = proc.returncode == -signal.SIGKILL
    written = len(resume_file.read_bytes().splitlines())
    assert killed and 2 <= written < 31  # killed part way: header + some points, not all 30
    done = subprocess.run([*args, "--resume"], env=env, cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    data = json.loads((tmp_path / "phase.json").read_text())
    assert records_equal(data["records"], json.loads(json.dumps(list(reference.records))))


def test_corrupt_resume_file_is_refused_naming_the_line_and_left_untouched(tmp_path):
    run_sweep("jellyfish", **SMALL, out=tmp_path, jobs=1)
    path = tmp_path / "phase.jsonl"
    lines = path.read_text().splitlines(keepends=True)
    lines[3] = '{"method": "indirect", "tau": 0.5, oops\n'
    path.write_text("".join(lines))
    before = path.read_bytes()
    with pytest.raises(InputError, match="line 4"):
        run_sweep("jellyfish", **SMALL, out=tmp_path, jobs=1, resume=True)
    assert path.read_bytes() == before


def test_resume_file_of_another_sweep_is_refused(tmp_path):
    run_sweep("jellyfish", **SMALL, out=tmp_path, jobs=1)
    other = {**SMALL, "alpha": (1e-4, 1e-1, 6)}
    with pytest.raises(InputError, match="different sweep"):
        run_sweep("jellyfish", **other, out=tmp_path, jobs=1, resume=True)


def test_dask_local_cluster_gives_the_same_table(reference, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        sweep = run_sweep("jellyfish", **SMALL, out=tmp_path, scheduler=cluster.scheduler_address)
    assert records_equal(sweep.records, reference.records)


def test_unreachable_scheduler_is_a_clear_error_within_seconds(tmp_path):
    pytest.importorskip("distributed")
    start = time.perf_counter()
    with pytest.raises(InputError, match=r"tcp://127\.0\.0\.1:9"):
        run_sweep("jellyfish", **SMALL, out=tmp_path, scheduler="tcp://127.0.0.1:9")
    assert time.perf_counter() - start < 20
    assert not (tmp_path / "phase.jsonl").exists()  # nothing written: a later run needs no --resume


@pytest.mark.parametrize(
    "text", ["1:0.1:5", "0.1:0.1:5", "1e-3:1e-1:1", "a:b:c", "1e-3:1e-1", "-1:1:3", "0:1:3", "nan:1:3"]
)
def test_bad_ranges(text):
    with pytest.raises(InputError, match="alpha"):
        parse_range(text, "alpha")


def test_dt_that_does_not_divide_T_is_rounded_and_said(tmp_path):
    sweep = run_sweep("jellyfish", methods=("indirect",), taus=(0.5,), alpha=(1e-2, 1e-1, 2), dt=(0.03, 0.3, 2), jobs=1)
    assert any("does not divide" in n for n in sweep.notes)
    for r in sweep.records:
        assert abs(10.0 / r["dt"] - round(10.0 / r["dt"])) < 1e-9
