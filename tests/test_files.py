"""Output files: never lost, clobbered or widened, and never a temporary file left behind.

Regular files are replaced by rename and keep their mode and owner; a symbolic link is
written through (it stays a link); a FIFO or a character device is written directly;
``-`` is standard output; a block device, a socket, a read-only file, a folder and an
empty name are refused before any work.  A KeyboardInterrupt, a SIGTERM or an error
while writing leaves the old file and no temporary one.  A reader that closes
standard output early makes the command end with status 1 and one line.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from ocpstab import _io
from ocpstab._io import TEMP_PREFIX, OutputError, atomic_write, check_output, write_files, write_json
from ocpstab.cli import main
from ocpstab.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
SOLVE = ["solve", "jellyfish", "--tau", "0.5", "--alpha", "1e-2", "--dt", "0.1"]


def _listing(folder: Path) -> list[str]:
    return sorted(os.listdir(folder))  # hidden files too: a leftover temporary file shows


def _solve_json(tmp_path: Path, target, capsys) -> dict:
    assert main([*SOLVE, "--json", str(target)]) == 0, capsys.readouterr().err
    assert capsys.readouterr().err == ""
    return json.loads(Path(os.path.realpath(target)).read_text())


def _env() -> dict[str, str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    env.pop("OCPSTAB_TRACEBACK", None)
    return env


# ---------------------------------------------------------------------- modes, owners, links
@pytest.mark.parametrize("mode", [0o600, 0o640, 0o604, 0o755])
def test_existing_file_keeps_its_mode(tmp_path, capsys, mode):
    target = tmp_path / "out.json"
    target.write_text("old\n")
    os.chmod(target, mode)
    payload = _solve_json(tmp_path, target, capsys)
    assert payload["model"] == "jellyfish" and payload["success"] is True
    assert stat.S_IMODE(target.stat().st_mode) == mode
    assert _listing(tmp_path) == ["out.json"]


@pytest.mark.parametrize(("umask", "expected"), [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_new_file_gets_the_users_usual_mode(tmp_path, capsys, umask, expected):
    old = os.umask(umask)
    try:
        _solve_json(tmp_path, tmp_path / "new.json", capsys)
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "new.json").stat().st_mode) == expected


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="changing a file's owner needs root")
def test_existing_file_keeps_its_owner(tmp_path, capsys):
    target = tmp_path / "theirs.json"
    target.write_text("old\n")
    os.chown(target, 12345, 23456)
    os.chmod(target, 0o640)
    _solve_json(tmp_path, target, capsys)
    st = target.stat()
    assert (st.st_uid, st.st_gid, stat.S_IMODE(st.st_mode)) == (12345, 23456, 0o640)


def test_symlink_is_written_through_and_stays_a_link(tmp_path, capsys):
    data = tmp_path / "data"
    data.mkdir()
    real = data / "real.json"
    real.write_text("old\n")
    os.chmod(real, 0o600)
    link = tmp_path / "link.json"
    link.symlink_to(Path("data") / "real.json")  # relative, into another folder
    payload = _solve_json(tmp_path, link, capsys)
    assert link.is_symlink() and os.readlink(link) == str(Path("data") / "real.json")
    assert json.loads(real.read_text()) == payload
    assert stat.S_IMODE(real.stat().st_mode) == 0o600
    assert _listing(tmp_path) == ["data", "link.json"] and _listing(data) == ["real.json"]


def test_dangling_symlink_creates_its_target(tmp_path, capsys):
    link = tmp_path / "link.json"
    link.symlink_to("made.json")
    _solve_json(tmp_path, link, capsys)
    assert link.is_symlink() and (tmp_path / "made.json").is_file()
    assert _listing(tmp_path) == ["link.json", "made.json"]


def test_symlink_loop_is_refused(tmp_path, capsys):
    (tmp_path / "a").symlink_to("b")
    (tmp_path / "b").symlink_to("a")
    assert main([*SOLVE, "--json", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "`--json`" in err and "symbolic links" in err
    assert _listing(tmp_path) == ["a", "b"]


def test_figure_through_a_symlink(tmp_path, capsys):
    (tmp_path / "fig.png").write_bytes(b"old")
    (tmp_path / "link.png").symlink_to("fig.png")
    assert main([*SOLVE, "--plot", str(tmp_path / "link.png")]) == 0
    capsys.readouterr()
    assert (tmp_path / "link.png").is_symlink()
    assert (tmp_path / "fig.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert _listing(tmp_path) == ["fig.png", "link.png"]


# ---------------------------------------------------------------------- FIFOs, devices, sockets, stdout
def test_fifo_is_written_directly(tmp_path, capsys):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    received: list[bytes] = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()), daemon=True)
    reader.start()
    assert main([*SOLVE, "--json", str(fifo)]) == 0
    reader.join(timeout=30)
    capsys.readouterr()
    assert stat.S_ISFIFO(fifo.lstat().st_mode)
    assert json.loads(received[0])["model"] == "jellyfish"
    assert _listing(tmp_path) == ["pipe"]


def test_character_device_stays_a_device(tmp_path, capsys):
    node = tmp_path / "null"
    try:
        os.mknod(node, stat.S_IFCHR | 0o666, os.makedev(1, 3))  # the null device, made in a scratch folder
    except (PermissionError, OSError) as exc:
        pytest.skip(f"cannot make a device node here: {exc}")
    assert main([*SOLVE, "--json", str(node)]) == 0
    capsys.readouterr()
    assert stat.S_ISCHR(node.lstat().st_mode) and node.lstat().st_rdev == os.makedev(1, 3)
    assert _listing(tmp_path) == ["null"]


def test_socket_is_refused(tmp_path, capsys):
    path = tmp_path / "sock"
    server = socket.socket(socket.AF_UNIX)
    try:
        server.bind(str(path))
        assert main([*SOLVE, "--json", str(path)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "`--json`" in err and "socket" in err
        assert stat.S_ISSOCK(path.lstat().st_mode)
    finally:
        server.close()


def test_block_device_is_refused_before_it_is_opened(tmp_path, monkeypatch):
    name = str(tmp_path / "disk")
    real_stat = os.stat
    fake = os.stat_result((stat.S_IFBLK | 0o660, 0, 0, 1, 0, 0, 0, 0, 0, 0))
    monkeypatch.setattr(_io.os, "stat", lambda p, *a, **k: fake if os.fspath(p) == name else real_stat(p, *a, **k))
    with pytest.raises(InputError, match=r"`--json` cannot write .*: it is a block device"):
        check_output(name, "--json")
    assert _listing(tmp_path) == []


def test_dash_is_standard_output(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([*SOLVE, "--json", "-"]) == 0
    out = capsys.readouterr().out
    assert json.loads(out)["model"] == "jellyfish"
    assert _listing(tmp_path) == []  # no file named '-'


def test_dev_stdout_is_written_into_the_open_pipe(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "ocpstab", *SOLVE, "--json", "/dev/stdout"],
        cwd=tmp_path,
        env=_env(),
        capture_output=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["model"] == "jellyfish"


# ---------------------------------------------------------------------- refusals write nothing
def test_read_only_file_is_refused_and_untouched(tmp_path, capsys):
    target = tmp_path / "keep.json"
    target.write_text("precious\n")
    os.chmod(target, 0o444)
    assert main([*SOLVE, "--json", str(target)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "`--json`" in err and "read-only (mode 0444)" in err
    assert target.read_text() == "precious\n" and stat.S_IMODE(target.stat().st_mode) == 0o444


def test_refused_plot_costs_no_solve_and_writes_no_json(tmp_path, capsys, monkeypatch):
    import ocpstab.commands.solve as solve_command

    def must_not_run(*args, **kwargs):
        raise AssertionError("solved before the outputs were checked")

    monkeypatch.setattr(solve_command, "solve_point", must_not_run)
    (tmp_path / "file.txt").write_text("x")
    status = main([*SOLVE, "--json", str(tmp_path / "r.json"), "--plot", str(tmp_path / "file.txt" / "f.png")])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and "`--plot`" in err
    assert _listing(tmp_path) == ["file.txt"]


def test_json_may_not_overwrite_the_model_file(tmp_path, capsys):
    model = tmp_path / "model.py"
    model.write_text(
        "import casadi as ca\nfrom ocpstab import Problem\n"
        "x, u, a = ca.SX.sym('x'), ca.SX.sym('u'), ca.SX.sym('alpha')\n"
        "P = Problem.define(name='m', states=x, controls=u, parameters=[(a, 0.1)], dynamics=-x + u,\n"
        "                   running_cost=x**2 + a*u**2, initial_state=1.0, horizon=1.0)\n"
    )
    before = model.read_text()
    (tmp_path / "alias.py").symlink_to("model.py")
    for target in ("model.py", "alias.py"):
        argv = [
            "solve",
            f"{model}:P",
            "--tau",
            "0.5",
            "--alpha",
            "0.1",
            "--dt",
            "0.1",
            "--json",
            str(tmp_path / target),
        ]
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "`--json` names the model file" in err
    assert model.read_text() == before


# ---------------------------------------------------------------------- interrupted writes
def test_keyboard_interrupt_while_writing_leaves_the_old_file(tmp_path, capsys, monkeypatch):
    target = tmp_path / "out.json"
    target.write_text("old\n")
    names: list[str] = []

    def interrupted(fd):
        names.extend(n for n in os.listdir(tmp_path) if n.startswith(TEMP_PREFIX))
        raise KeyboardInterrupt

    monkeypatch.setattr(_io.os, "fsync", interrupted)
    assert main([*SOLVE, "--json", str(target)]) == 130
    assert capsys.readouterr().err == "ocpstab: interrupted\n"
    assert target.read_text() == "old\n"
    assert names and names[0].startswith(f"{TEMP_PREFIX}out.json.")  # a recognisable name while it existed
    assert _listing(tmp_path) == ["out.json"]


def test_sigterm_while_writing_removes_the_temporary_file(tmp_path):
    target = tmp_path / "out.json"
    target.write_text("old\n")
    script = (
        "import os, signal, sys\n"
        "from ocpstab import _io\n"
        "from ocpstab.cli import main\n"
        "_io.os.fsync = lambda fd: os.kill(os.getpid(), signal.SIGTERM)\n"
        f"sys.exit(main({[*SOLVE, '--json', str(target)]!r}))\n"
    )
    proc = subprocess.run([sys.executable, "-c", script], env=_env(), capture_output=True, text=True, timeout=120)
    assert proc.returncode == -signal.SIGTERM, proc.stderr  # ended by the signal, as without the handler
    assert "Traceback" not in proc.stderr
    assert target.read_text() == "old\n"
    assert _listing(tmp_path) == ["out.json"]


def test_error_while_writing_leaves_the_old_file(tmp_path):
    target = tmp_path / "data.json"
    target.write_text("old\n")

    def half_then_fail(tmp):
        Path(tmp).write_text('{"half": ')
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError, match="No space"):
        atomic_write(target, half_then_fail)
    assert target.read_text() == "old\n" and _listing(tmp_path) == ["data.json"]


def test_outputs_are_written_all_or_none(tmp_path, monkeypatch):
    first, second = tmp_path / "a.json", tmp_path / "b.json"
    first.write_text("old a\n")
    real_stage = _io._stage
    calls: list[int] = []

    def stage_then_fail(plan, writer):
        calls.append(1)
        if len(calls) == 2:
            raise OSError(28, "No space left on device", str(plan.path))
        return real_stage(plan, writer)

    monkeypatch.setattr(_io, "_stage", stage_then_fail)
    with pytest.raises(OutputError, match="No space left on device"):
        write_files([(first, "new a\n", "--json"), (second, "new b\n", "--plot")])
    assert first.read_text() == "old a\n" and not second.exists()
    assert _listing(tmp_path) == ["a.json"]


def test_api_writers_keep_modes_too(tmp_path):
    target = tmp_path / "phase.json"
    target.write_text("{}\n")
    os.chmod(target, 0o600)
    assert write_json(target, {"a": [1.0, float("nan")]}) == target
    assert json.loads(target.read_text()) == {"a": [1.0, None]}
    assert stat.S_IMODE(target.stat().st_mode) == 0o600
    with pytest.raises(InputError, match="expects a file name"):
        write_json("", {})
    with pytest.raises(InputError, match=r"`out` \(--out\) expects a folder name"):
        _io.ensure_writable_dir("")


# ---------------------------------------------------------------------- closed standard output
def _closed_stdout_run(*argv: str) -> subprocess.CompletedProcess:
    """Run the command line with standard output a pipe whose reader has already gone."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        return subprocess.run(
            [sys.executable, "-m", "ocpstab", *argv],
            stdout=write_end,
            stderr=subprocess.PIPE,
            env=_env(),
            text=True,
            timeout=120,
        )
    finally:
        os.close(write_end)


@pytest.mark.parametrize(
    "argv",
    [[*SOLVE, "--json", "-"], SOLVE, ["models"]],
    ids=["json to stdout", "summary line", "models listing"],
)
def test_broken_pipe_ends_quietly(argv):
    """A reader that has gone (``| head``): status 0 and nothing on standard error, as `cat` does."""
    proc = _closed_stdout_run(*argv)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""


def test_reader_that_stops_early_ends_quietly(tmp_path):
    """``ocpstab solve ... --json - | head -c 10``: 2.3 MB cannot all fit in the pipe; the reader had what it wanted."""
    with subprocess.Popen(
        [sys.executable, "-m", "ocpstab", *SOLVE[:-1], "0.001", "--json", "-"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={**_env(), "PYTHONUNBUFFERED": "1"},  # the raw layer's short writes must not be dropped
        cwd=tmp_path,
    ) as proc:
        assert proc.stdout is not None and proc.stderr is not None
        head = proc.stdout.read(10)
        proc.stdout.close()
        err = proc.stderr.read().decode()
        assert proc.wait(timeout=120) == 0, err
    assert head == b'{\n "model"'
    assert err == ""
