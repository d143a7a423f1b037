"""Terminal habits: examples in every --help, the help for a bare command, "did you mean", a quiet closed pipe,
counts in the right number, notes before the bars, the reproduction's stages on a bar, shell completion."""

from __future__ import annotations

import os
import pty
import shlex
import subprocess
import sys

import pytest

from ocpstab._format import fmt_count
from ocpstab.cli import build_parser, main
from ocpstab.commands._examples import EXAMPLES, HEADING

ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
JELLY = ["jellyfish", "--tau", "MP", "--alpha", "1e-2", "--dt", "0.1"]


def _subparsers():
    parser = build_parser()
    return next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction").choices


# ---------------------------------------------------------------------- examples in --help
def test_every_command_has_examples_in_its_help(capsys):
    commands = _subparsers()
    assert {"ocpstab", *commands} == set(EXAMPLES)
    for name in ("ocpstab", *commands):
        with pytest.raises(SystemExit) as stop:
            main(["--help"] if name == "ocpstab" else [name, "--help"])
        assert stop.value.code == 0
        out = capsys.readouterr().out
        tail = out[out.index(HEADING) :].splitlines()
        assert tail[0] == HEADING
        assert [line.strip() for line in tail[1:]] == list(EXAMPLES[name])  # as written, not re-wrapped


@pytest.mark.parametrize("line", [e for lines in EXAMPLES.values() for e in lines])
def test_every_example_parses(line):
    if line.startswith("eval "):
        line = line[len('eval "$(') : -len(')"')]
    words = shlex.split(line.split(" > ")[0])
    assert words[0] == "ocpstab"
    if "--help" in words:
        with pytest.raises(SystemExit) as stop:
            build_parser().parse_args(words[1:])
        assert stop.value.code == 0
        return
    args = build_parser().parse_args(words[1:])  # a usage error would raise SystemExit
    assert args.command == words[1]


# ---------------------------------------------------------------------- bare ocpstab
def _on_a_terminal(*argv: str) -> tuple[int, str]:
    """Run the command line with standard output a terminal (a pseudo-terminal); its status and output."""
    leader, follower = pty.openpty()
    try:
        proc = subprocess.run([sys.executable, "-m", "ocpstab", *argv], stdout=follower, stderr=subprocess.PIPE,
                              env=ENV, timeout=120)  # fmt: skip
        os.close(follower)
        chunks = []
        while True:
            try:
                chunk = os.read(leader, 65536)
            except OSError:  # the terminal's other end has closed
                break
            if not chunk:
                break
            chunks.append(chunk)
        return proc.returncode, b"".join(chunks).decode().replace("\r\n", "\n") + proc.stderr.decode()
    finally:
        os.close(leader)


def test_bare_ocpstab_on_a_terminal_prints_the_help():
    status, text = _on_a_terminal()
    assert status == 2
    assert text.startswith("usage: ocpstab") and "COMMAND" in text
    for command in _subparsers():
        assert f"    {command}" in text


def test_bare_ocpstab_in_a_script_keeps_the_one_line(capsys):
    assert main([]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err == (
        "ocpstab: error: the following arguments are required: COMMAND; see 'ocpstab --help'\n"
    )  # fmt: skip


# ---------------------------------------------------------------------- did you mean
@pytest.mark.parametrize(
    ("argv", "hint"),
    [
        (["sovle", *JELLY], "did you mean 'solve'?"),
        (["stabilty", *JELLY], "did you mean 'stability'?"),
        (["solve", *JELLY, "--method", "drect"], "did you mean 'direct'?"),
        (["solve", *JELLY, "--jsn", "out.json"], "did you mean '--json'?"),
        (["solve", *JELLY, "--plott=f.png"], "did you mean '--plot'?"),
        (["solve", "jellyfsh", *JELLY[1:]], "or give path/to/file.py:NAME; did you mean 'jellyfish'?"),
        (["models", "pendlum"], "; did you mean 'pendulum'?"),
        (["models", "heat:nxx=5"], "its options: nx, target; did you mean 'nx'?"),
    ],
)
def test_a_near_miss_is_named(capsys, monkeypatch, tmp_path, argv, hint):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and hint in err, err


def test_no_suggestion_for_a_far_miss(capsys):
    assert main(["zzzz"]) == 2
    assert "did you mean" not in capsys.readouterr().err


# ---------------------------------------------------------------------- counts
def test_counts_read_in_the_right_number():
    assert fmt_count(1, "iteration") == "1 iteration"
    assert fmt_count(0, "point") == "0 points"
    assert fmt_count(2, "iteration") == "2 iterations"
    assert fmt_count(None, "iteration") == "no count of iterations"
    assert fmt_count(1, "matrix", "matrices") == "1 matrix"


def test_a_one_iteration_solve_says_iteration(capsys):
    assert main(["solve", *JELLY, "--method", "direct"]) == 0  # Ipopt converges in one iteration on an LQ problem
    out = capsys.readouterr().out
    assert ", 1 iteration, " in out and "1 iterations" not in out


# ---------------------------------------------------------------------- notes before bars
class _Bar:
    """A stand-in for tqdm that says on standard error when it is made."""

    def __init__(self, *args, **kwargs):
        self.n, self.total = kwargs.get("initial", 0), kwargs.get("total")
        print("BAR STARTS", file=sys.stderr)

    def update(self, n=1):
        self.n += n

    def set_description_str(self, text):
        print(f"BAR {text}", file=sys.stderr)

    def write(self, text, file=None):
        print(text, file=file or sys.stderr)

    def close(self):
        print(f"BAR ENDS at {self.n}", file=sys.stderr)


def test_phase_notes_come_before_its_bar(capsys, tmp_path, monkeypatch):
    import tqdm.auto

    import ocpstab.commands._common as common

    monkeypatch.setattr(tqdm.auto, "tqdm", _Bar)
    monkeypatch.setattr(common, "show_progress", lambda args: True)  # as on a terminal
    argv = ["phase", "jellyfish", "--alpha", "1e-2:1e-1:2", "--dt", "0.03:0.3:2", "--out", str(tmp_path / "p"),
            "--jobs", "1"]  # fmt: skip
    assert main(argv) == 0
    err = capsys.readouterr().err.splitlines()
    notes = [i for i, line in enumerate(err) if line.startswith("note: ") and "does not divide T" in line]
    assert notes and err.index("BAR STARTS") > max(notes), err


def test_reproduce_bar_counts_the_stages():
    import tqdm.auto

    from ocpstab.commands.reproduce import _StageBar

    saved, tqdm.auto.tqdm = tqdm.auto.tqdm, _Bar
    try:
        with _StageBar(True) as stages:
            stages.started("first", 1, 10)
            assert stages.bar.n == 0
            stages.line("first (1.0 s)")
            stages.started("second", 2, 10)
            assert stages.bar.n == 1
        assert stages.bar.n == 10
        with _StageBar(False) as lines:
            lines.started("first", 1, 10)
            assert lines.bar is None
    finally:
        tqdm.auto.tqdm = saved


@pytest.mark.slow
def test_reproduce_announces_each_stage_before_it_runs(tmp_path):
    from ocpstab.paper import reproduce
    from ocpstab.paper.run import STAGES

    events = []
    reproduce(tmp_path / "r", progress=lambda line: events.append(("done", line)), jobs=1, quick=True,
              started=lambda name, k, n: events.append(("start", name, k, n)))  # fmt: skip
    starts = [e for e in events if e[0] == "start"]
    assert [(k, n) for _, _, k, n in starts] == [(k, STAGES) for k in range(1, STAGES + 1)]
    for _, name, k, _ in starts:  # each stage is announced, then reported done, before the next begins
        i = events.index(("start", name, k, STAGES))
        assert events[i + 1][0] == "done" and events[i + 1][1].startswith(name)


# ---------------------------------------------------------------------- completion
@pytest.mark.parametrize("shell", ["bash", "zsh"])
def test_completion_script_knows_the_commands_and_options(capsys, shell):
    assert main(["completion", shell]) == 0
    out = capsys.readouterr().out
    for word in ("solve", "phase", "reproduce", "--alpha", "--json", "--scheme"):
        assert word in out, word


def test_completion_without_shtab_says_how_to_install_it(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "shtab", None)
    assert main(["completion", "bash"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install 'ocpstab[completion]'" in err
