"""Sweeps: tables on every executor, resume after an interruption, the folder's files, bad arguments.

The resume file's validation has its own tests (test_sweep_resume.py), and so have kills
(test_sweep_kill.py).
"""

import ast
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ocpstab.cli import main
from ocpstab.errors import InputError
from ocpstab.models import load_model
from ocpstab.sweep import FIELDS, Grid, SweepSpec, parse_range, records_equal, run_sweep
from ocpstab.sweep._executors import effective_jobs
from ocpstab.sweep._lock import FolderLock

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
JELLY = load_model("jellyfish")
SMALL = {"methods": ("indirect",), "taus": (0.5, 0.0), "alpha": (1e-4, 1e-1, 5), "dt": (0.05, 0.2, 3)}
CLI = ["phase", "jellyfish", "--method", "indirect", "--tau", "MP,iE", "--alpha", "1e-4:1e-1:5", "--dt", "0.05:0.2:3"]


def _one_line_error(capsys, *needles: str) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("ocpstab: error: "), err
    for needle in needles:
        assert needle in err, err
    return err


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref")
    return run_sweep(JELLY, **SMALL, out=out, jobs=1)


# ---------------------------------------------------------------------- tables
def test_uninterrupted_sweep_writes_its_files(reference):
    folder = reference.folder
    assert len(reference.records) == 2 * 5 * 3
    for name in ("phase.csv", "phase.json", "phase.jsonl"):
        assert (folder / name).stat().st_size > 0
    assert not (folder / "phase.png").exists()  # no `plot` given: the figure is the caller's
    assert not (folder / ".phase.lock").exists()  # the lock is gone with the run
    header = (folder / "phase.csv").read_text().splitlines()[0].split(",")
    assert tuple(header) == FIELDS
    data = json.loads((folder / "phase.json").read_text())
    assert len(data["records"]) == 30 and data["spec"]["model"] == "jellyfish"
    assert set(data) == {"spec", "notes", "seconds", "theory", "records"}
    assert [c["method"] for c in data["theory"]] == ["indirect", "indirect"]


def test_iE_is_unstable_where_the_dichotomy_is_lost(reference):
    """Indirect iE loses the dichotomy for γΔt > 2 (γ = 1/√α for the jellyfish): independent check of the classes."""
    for r in reference.records:
        if r["tau"] == 0.0:
            gamma_dt = r["dt"] / r["alpha"] ** 0.5
            if gamma_dt > 2.05:
                assert r["theory_class"] == "unstable" and r["observed_class"] == "unstable"
            elif gamma_dt < 1.95:
                assert r["dichotomy_preserved"]


def test_parallel_pool_gives_the_same_table(reference, tmp_path):
    par = run_sweep(JELLY, **SMALL, out=tmp_path, jobs=2)
    assert records_equal(par.records, reference.records)


def test_command_line_writes_the_figure_and_keeps_its_keys(reference, tmp_path, capsys):
    assert main([*CLI, "--out", str(tmp_path), "--jobs", "2", "--no-progress"]) == 0
    assert capsys.readouterr().out.startswith("30 points in ")
    assert (tmp_path / "phase.png").stat().st_size > 0
    data = json.loads((tmp_path / "phase.json").read_text())
    assert records_equal(data["records"], json.loads(json.dumps(list(reference.records))))


def test_interrupted_then_resumed_equals_uninterrupted(reference, tmp_path):
    seen = []

    def stop_after_seven(rec):
        seen.append(rec)
        if len(seen) == 7:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(JELLY, **SMALL, out=tmp_path, jobs=1, on_record=stop_after_seven)
    lines = (tmp_path / "phase.jsonl").read_text().splitlines()
    assert len(lines) == 1 + 7  # header + every finished point, nothing lost
    assert not (tmp_path / ".phase.lock").exists()
    with pytest.raises(InputError, match="--resume"):
        run_sweep(JELLY, **SMALL, out=tmp_path, jobs=1)
    resumed = run_sweep(JELLY, **SMALL, out=tmp_path, jobs=1, resume=True, on_record=seen.append)
    assert len(seen) == 30  # the 23 missing points only were computed
    assert records_equal(resumed.records, reference.records)


def test_interrupted_pool_run_stops_its_workers(reference, tmp_path):
    def stop(rec):
        raise KeyboardInterrupt

    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        run_sweep(JELLY, **SMALL, out=tmp_path, jobs=2, on_record=stop)
    assert time.perf_counter() - start < 30
    assert [c for c in _children(os.getpid()) if _state(c) not in ("Z", None)] == []
    resumed = run_sweep(JELLY, **SMALL, out=tmp_path, jobs=2, resume=True)
    assert records_equal(resumed.records, reference.records)


def _children(pid):
    if not Path("/proc/self/stat").exists():
        return []
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                text = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            if int(text[text.rindex(")") + 2 :].split()[1]) == pid:
                out.append(int(entry))
    return out


def _state(pid):
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text[text.rindex(")") + 2]


def test_dask_local_cluster_gives_the_same_table(reference, tmp_path):
    distributed = pytest.importorskip("distributed")
    import functools

    factory = functools.partial(load_model, "jellyfish")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        sweep = run_sweep(JELLY, **SMALL, out=tmp_path, scheduler=cluster.scheduler_address, factory=factory)
    assert records_equal(sweep.records, reference.records)


def test_dask_needs_a_factory(tmp_path):
    pytest.importorskip("distributed")
    with pytest.raises(InputError, match="`factory` is needed"):
        run_sweep(JELLY, **SMALL, out=tmp_path, scheduler="tcp://127.0.0.1:9")
    assert not (tmp_path / "phase.jsonl").exists()


def test_unreachable_scheduler_is_a_clear_error_within_seconds(tmp_path):
    pytest.importorskip("distributed")
    start = time.perf_counter()
    with pytest.raises(InputError, match=r"tcp://127\.0\.0\.1:9"):
        run_sweep(JELLY, **SMALL, out=tmp_path, scheduler="tcp://127.0.0.1:9", factory=lambda: JELLY)
    assert time.perf_counter() - start < 20
    assert list(tmp_path.iterdir()) == []  # nothing written: a later run needs no --resume


@pytest.mark.parametrize(
    ("address", "expected"),
    [
        ("garbage!!", "not a valid address"),
        ("tcp://host", "not a valid address"),
        ("tcp://127.0.0.1:99999", "port 99999"),
        ("foo://1.2.3.4:5", "unknown protocol 'foo'"),
        ("tcp://a b:1", "not a valid address"),
        ("", "expects an address"),
    ],
)
def test_malformed_scheduler_is_one_line_and_prompt(tmp_path, address, expected):
    pytest.importorskip("distributed")
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "ocpstab", *CLI, "--out", "p", "--scheduler", address],
        env=ENV, cwd=tmp_path, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    seconds = time.perf_counter() - start
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and expected in proc.stderr and "--scheduler" in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr
    assert seconds < 8, f"took {seconds:.1f} s"  # no 10 s wait for a half-made client
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------- layering
SWEEP_DIR = ROOT / "ocpstab" / "sweep"


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = "." * node.level + (node.module or "")
            names.add(base)
            names.update(f"{base}.{a.name}" for a in node.names)
    return names


def test_the_sweep_looks_up_no_model_and_draws_nothing():
    for path in SWEEP_DIR.glob("*.py"):
        for name in _imports(path):
            if (path.name, name) == ("_views.py", "...plots"):
                continue  # Sweep.plot imports the plots when called, as Result.plot does (checked below: not on import)
            assert "models" not in name and "matplotlib" not in name and "plots" not in name, (path.name, name)
    code = (
        "import sys; import ocpstab.sweep as s; from ocpstab.problem import Problem; "
        "print('ocpstab.models' in sys.modules, 'matplotlib' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], env=ENV, capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


def test_every_solve_goes_through_one_call():
    calls = []
    for path in SWEEP_DIR.glob("*.py"):
        tree = ast.parse(path.read_text())
        for fn in ast.walk(tree):
            if isinstance(fn, ast.FunctionDef):
                for node in ast.walk(fn):
                    if isinstance(node, ast.Name) and node.id in (
                        "solve",
                        "solver_for",
                        "solve_indirect",
                        "solve_direct",
                    ):
                        calls.append((path.name, fn.name, node.id))
    assert {(f, fn) for f, fn, _ in calls} == {("_point.py", "_solve")}


# ---------------------------------------------------------------------- arguments
def test_a_model_name_is_refused_with_the_way_to_pass_it():
    with pytest.raises(InputError, match=r"load_model\('jellyfish'\).*functools\.partial"):
        run_sweep("jellyfish", **SMALL)


def test_alpha_cannot_be_overridden():
    with pytest.raises(InputError, match="alpha: it is swept"):
        run_sweep(JELLY, **SMALL, overrides={"alpha": 0.01})
    with pytest.raises(InputError, match="unknown parameter `gamma`"):
        run_sweep(JELLY, **SMALL, overrides={"gamma": 1.0})
    with pytest.raises(InputError, match="`overrides` must be a mapping"):
        run_sweep(JELLY, **SMALL, overrides=[("b", 1.0)])


def test_overrides_enter_the_spec():
    sweep = run_sweep(JELLY, **{**SMALL, "taus": (0.5,)}, overrides={"b": 2.0}, jobs=1)
    assert dict(sweep.spec.overrides) == {"b": 2.0}
    assert sweep.records != run_sweep(JELLY, **{**SMALL, "taus": (0.5,)}, jobs=1).records


@pytest.mark.parametrize(
    ("sets", "expected"), [(["alpha=0.01"], "alpha is swept"), (["gamma=1"], "unknown parameter `gamma`")]
)
def test_cli_set_of_alpha_or_an_unknown_name_is_refused(tmp_path, capsys, sets, expected):
    argv = [*CLI, "--out", str(tmp_path / "p")]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 2
    _one_line_error(capsys, expected)
    assert not (tmp_path / "p").exists()


@pytest.mark.parametrize("jobs", [0, -1, True, 1.5, "2"])
def test_bad_jobs(jobs):
    with pytest.raises(InputError, match="`jobs` must be an integer"):
        run_sweep(JELLY, **SMALL, jobs=jobs)


def test_jobs_are_capped_by_the_work_and_the_cpus():
    cpus = os.cpu_count() or 1
    assert effective_jobs(64, 3) == min(3, cpus)
    assert effective_jobs(None, 1000) == cpus
    assert effective_jobs(1, 1000) == 1
    assert effective_jobs(64, 0) == 1
    sweep = run_sweep(JELLY, **{**SMALL, "taus": (0.5,), "dt": (0.1, 0.2, 2)}, jobs=64)  # 2 columns
    assert any(f"jobs = 64 capped at {min(2, cpus)}" in n for n in sweep.notes)


def test_empty_out_is_refused(capsys, tmp_path, monkeypatch):
    with pytest.raises(InputError, match=r"`out` \(--out\) must name a folder"):
        run_sweep(JELLY, **SMALL, out="")
    monkeypatch.chdir(tmp_path)
    assert main([*CLI, "--out", ""]) == 2
    _one_line_error(capsys, "--out")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("text", ["1:0.1:5", "0.1:0.1:5", "1e-3:1e-1:1", "a:b:c", "1e-3:1e-1", "-1:1:3", "0:1:3"])
def test_bad_ranges(text):
    with pytest.raises(InputError, match="alpha"):
        parse_range(text, "alpha")


def test_dt_that_does_not_divide_T_is_rounded_and_said():
    sweep = run_sweep(JELLY, methods=("indirect",), taus=(0.5,), alpha=(1e-2, 1e-1, 2), dt=(0.03, 0.3, 2), jobs=1)
    assert any("does not divide" in n for n in sweep.notes)
    for r in sweep.records:
        assert abs(10.0 / r["dt"] - round(10.0 / r["dt"])) < 1e-9


def test_spec_json_keys():
    spec = SweepSpec("m", ("indirect",), (0.5,), Grid((1.0, 2.0), (0.1,)), {"b": 1.0})
    assert set(spec.to_json()) == {"model", "methods", "taus", "alphas", "dts", "overrides"}


# ---------------------------------------------------------------------- the folder's files
def test_second_run_on_a_locked_folder_is_refused(tmp_path, capsys):
    with FolderLock(tmp_path):
        assert main([*CLI, "--out", str(tmp_path), "--no-progress"]) == 2
        _one_line_error(capsys, "in use by another sweep", f"process {os.getpid()}")
        with pytest.raises(InputError, match="in use by another sweep"):
            run_sweep(JELLY, **SMALL, out=tmp_path, jobs=1)
        assert sorted(p.name for p in tmp_path.iterdir()) == [".phase.lock"]
    assert list(tmp_path.iterdir()) == []
    assert main([*CLI, "--out", str(tmp_path), "--no-progress"]) == 0  # free again


def test_outputs_of_another_run_are_not_overwritten_without_force(tmp_path, capsys):
    (tmp_path / "phase.csv").write_text("mine\n")
    (tmp_path / "phase.json").write_text('{"mine": true}\n')
    argv = [*CLI, "--out", str(tmp_path), "--no-progress"]
    assert main(argv) == 2
    _one_line_error(capsys, "phase.csv, phase.json", "--force")
    assert (tmp_path / "phase.csv").read_text() == "mine\n" and not (tmp_path / "phase.jsonl").exists()
    assert main([*argv, "--resume"]) == 2  # nothing to resume: the same refusal
    capsys.readouterr()
    assert main([*argv, "--force"]) == 0
    assert (tmp_path / "phase.csv").read_text().startswith("method,tau,alpha")


def test_force_never_overwrites_a_resume_file(reference, tmp_path, capsys):
    data = (reference.folder / "phase.jsonl").read_bytes()
    (tmp_path / "phase.jsonl").write_bytes(data)
    assert main([*CLI, "--out", str(tmp_path), "--force", "--no-progress"]) == 2
    _one_line_error(capsys, "holds a sweep already", "--resume")
    assert (tmp_path / "phase.jsonl").read_bytes() == data


def test_a_folder_in_place_of_the_resume_file(tmp_path, capsys):
    (tmp_path / "phase.jsonl").mkdir()
    assert main([*CLI, "--out", str(tmp_path), "--resume", "--no-progress"]) == 2
    _one_line_error(capsys, str(tmp_path / "phase.jsonl"), "is a folder")
    (tmp_path / "phase.jsonl").rmdir()
    (tmp_path / "phase.csv").mkdir()
    assert main([*CLI, "--out", str(tmp_path), "--no-progress"]) == 2
    _one_line_error(capsys, str(tmp_path / "phase.csv"), "is a folder")


def _deny(path: Path, what: str):
    """Make `path` read-only or unreadable for a subprocess; returns (subprocess arguments, undo)."""
    if os.geteuid() != 0:
        path.chmod(0o444 if what == "write" else 0o000)
        return {}, lambda: path.chmod(0o644)
    if what == "write":  # root ignores permission bits, not the immutable attribute
        if subprocess.run(["chattr", "+i", str(path)], capture_output=True).returncode != 0:
            pytest.skip("running as root on a file system without chattr +i")
        return {}, lambda: subprocess.run(["chattr", "-i", str(path)], check=True)
    try:  # unreadable: run the command as `nobody`, for whom permissions apply
        import pwd

        nobody = pwd.getpwnam("nobody")
        kwargs = {"user": nobody.pw_uid, "group": nobody.pw_gid, "extra_groups": []}
        subprocess.run([sys.executable, "-c", "import ocpstab"], env=ENV, check=True, capture_output=True, **kwargs)
    except (ImportError, KeyError, OSError, subprocess.CalledProcessError):
        pytest.skip("running as root, and `nobody` cannot run this interpreter: unreadable files cannot be made")
    path.chmod(0o000)
    return kwargs, lambda: path.chmod(0o644)


@pytest.mark.parametrize(("what", "expected"), [("write", "cannot write"), ("read", "cannot read")])
def test_read_only_or_unreadable_resume_file(reference, what, expected):
    import tempfile

    data = (reference.folder / "phase.jsonl").read_bytes()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        folder.chmod(0o777)  # the folder is writable; only the file is not
        path = folder / "phase.jsonl"
        path.write_bytes(data)
        kwargs, undo = _deny(path, what)
        try:
            env = {**ENV, "MPLCONFIGDIR": str(folder / ".mpl"), "HOME": str(folder)}
            proc = subprocess.run(
                [sys.executable, "-m", "ocpstab", *CLI, "--out", str(folder), "--resume", "--no-progress"],
                env=env, cwd=folder, capture_output=True, text=True, timeout=120, **kwargs,
            )  # fmt: skip
        finally:
            undo()
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.count("\n") == 1 and expected in proc.stderr and str(path) in proc.stderr, proc.stderr
        assert path.read_bytes() == data
        assert sorted(p.name for p in folder.iterdir() if p.name != ".mpl") == ["phase.jsonl"]


def test_read_error_of_the_resume_file_is_one_line_naming_it(reference, tmp_path, monkeypatch, capsys):
    """The same refusal where permissions cannot be used (as root): the read itself fails."""
    path = tmp_path / "phase.jsonl"
    path.write_bytes((reference.folder / "phase.jsonl").read_bytes())
    real = Path.read_bytes

    def denied(self):
        if self == path:
            raise PermissionError(13, "Permission denied", str(self))
        return real(self)

    monkeypatch.setattr(Path, "read_bytes", denied)
    assert main([*CLI, "--out", str(tmp_path), "--resume", "--no-progress"]) == 2
    _one_line_error(capsys, "cannot read", str(path), "Permission denied")


def test_pool_workers_run_blas_on_one_thread():
    """Each of the pool's processes shares the cores with the others: its BLAS gets one thread (threadpoolctl)."""
    script = (
        "import concurrent.futures as cf, multiprocessing as mp, os, threadpoolctl\n"
        "from ocpstab.sweep._executors import limit_blas_threads\n"
        "def threads():\n"
        "    return [i['num_threads'] for i in threadpoolctl.threadpool_info() if i['user_api'] == 'blas']\n"
        "if __name__ == '__main__':\n"
        "    ctx = mp.get_context('fork')\n"
        "    with cf.ProcessPoolExecutor(1, mp_context=ctx, initializer=limit_blas_threads) as ex:\n"
        "        print(threads(), ex.submit(threads).result())\n"
    )
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "2", "OMP_NUM_THREADS": "2"}
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stderr
    parent, worker = (ast.literal_eval(part + "]") for part in proc.stdout.strip().rstrip("]").split("] "))
    assert parent and all(n == 2 for n in parent)  # the parent's BLAS as it was set
    assert worker and all(n == 1 for n in worker)


def test_tau_values_and_scheme_names_with_costate_pairings_mix_in_one_sweep(tmp_path):
    """τ values, preset names and NAME/COSTATE pairings (as strings or RKScheme objects) in one sweep and its resume."""
    from ocpstab import RKScheme
    from ocpstab.pipeline import solve

    taus = (RKScheme("radau2", "adjoint"), 0.5, "lobatto3/adjoint", 0.0)
    grid = {"alpha": (1e-3, 1e-1, 2), "dt": (0.1, 0.2, 2)}
    sweep = run_sweep(JELLY, methods=("indirect",), taus=taus, **grid, out=tmp_path, jobs=1)
    assert [r["tau"] for r in sweep.records[::4]] == [0.0, 0.5, "lobatto3/adjoint", "radau2/adjoint"]
    # each point is the solve of its scheme
    for r in sweep.records:
        scheme = RKScheme("radau2", "adjoint") if r["tau"] == "radau2/adjoint" else r["tau"]
        if r["tau"] == "lobatto3/adjoint":
            scheme = RKScheme("lobatto3", "lobatto-iiib3")
        alone = solve(JELLY, r["dt"], scheme, {"alpha": r["alpha"]})
        assert alone.status.value == r["status"]
    again = run_sweep(JELLY, methods=("indirect",), taus=taus, **grid, out=tmp_path, jobs=1, resume=True)
    assert records_equal(again.records, sweep.records)
