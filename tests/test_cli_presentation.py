"""What a user reads on the command line: help, human lines, numbers, quiet, progress, short options.

Each human line is checked against the JSON the same command writes (the numbers a line shows are the
JSON's, in the one format of `ocpstab._format`), and behaviour against an independent reference where
there is one (the direct method is the indirect partitioned scheme (tau, 1 - tau)).
"""

from __future__ import annotations

import argparse
import io
import json
import re
import sys

import pytest

from ocpstab._format import fmt_complex, fmt_error, fmt_seconds, fmt_value
from ocpstab.cli import build_parser, main
from ocpstab.oscillation import THRESHOLD

JELLY = ["jellyfish", "--tau", "MP", "--alpha", "1e-2", "--dt", "0.1"]
MINE = ("solve", "compare", "stability", "onset", "models")
#: A small sweep, in this process.
PHASE = ["phase", "jellyfish", "--alpha", "1e-2:1e-1:2", "--dt", "0.1:0.2:2", "--jobs", "1"]
#: A number as it stands in a human line (not a part of a word such as "x1" or "fig3").
NUMBER = re.compile(r"(?<![\w.])[-+]?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?(?![\w.])")


def _run(capsys, argv: list[str]) -> tuple[int, str, str]:
    status = main(argv)
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def _json(capsys, argv: list[str]) -> dict:
    status, out, _ = _run(capsys, [*argv, "--json", "-"])
    assert status in (0, 1)
    return json.loads(out)


def _significant(token: str) -> int:
    mantissa = token.lower().lstrip("+-").split("e")[0].replace(".", "").lstrip("0")
    return len(mantissa)


def _commands() -> dict[str, argparse.ArgumentParser]:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


# ---------------------------------------------------------------------- help
@pytest.mark.parametrize("name", MINE)
def test_every_option_states_its_default(capsys, name):
    with pytest.raises(SystemExit) as exit_:
        main([name, "--help"])
    assert exit_.value.code == 0
    text = capsys.readouterr().out
    parser = _commands()[name]
    formatter = parser._get_formatter()
    checked = 0
    for action in parser._actions:
        if not action.option_strings or isinstance(action, argparse._HelpAction):
            continue
        shown = formatter._expand_help(action)
        assert "(default: " in shown or "(required)" in shown, f"{name} {action.option_strings}: {shown!r}"
        assert shown.count("(required)") <= 1 and shown.count("(default") <= 1, f"{name}: said twice in {shown!r}"
        assert " ".join(shown.split()[-3:]) in " ".join(text.split()), f"{name}: the help does not show {shown!r}"
        checked += 1
    assert checked >= (1 if name == "models" else 6)


def test_the_defaults_the_help_states_are_the_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["onset", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "(default: indirect)" in text and "(default: 1e-6:10)" in text and "(default: 0.001)" in text
    assert "--tau TAU tau in [0, 1], or iE (0), MP (0.5), eE (1) (required)" in text
    with pytest.raises(SystemExit):
        main(["solve", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "(default: newton)" in text and "-q, --quiet" in text and "-o FILE, --json FILE" in text


@pytest.mark.parametrize("name", [None, *MINE])
def test_help_speaks_of_alpha_tau_and_dt_in_one_spelling(capsys, name):
    with pytest.raises(SystemExit):
        main([name, "--help"] if name else ["--help"])
    text = capsys.readouterr().out
    assert not set("ατΔλ") & set(text), [c for c in "ατΔλ" if c in text]
    assert "alpha" in text or name == "models"


def test_models_help_has_a_description(capsys):
    with pytest.raises(SystemExit):
        main(["models", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "List the built-in models, or the one given" in text


def test_every_command_has_quiet(capsys):
    for name, parser in _commands().items():
        assert "--quiet" in parser._option_string_actions, name


# ---------------------------------------------------------------------- one number format
def test_solve_line_shows_the_json_numbers_in_the_one_format(capsys):
    data = _json(capsys, ["solve", *JELLY])
    status, out, err = _run(capsys, ["solve", *JELLY])
    assert status == 0 and err == "" and out.count("\n") == 1
    expected = (
        f"jellyfish indirect MP alpha=0.01 dt=0.1: success, cost {fmt_value(data['cost'])}, "
        f"residual {fmt_error(data['residual'])}, {data['iterations']} "
        f"iteration{'' if data['iterations'] == 1 else 's'}, "
    )
    assert out.startswith(expected), out
    assert re.fullmatch(r"\d(\.\d+)?(e-\d+)? s", out[len(expected) :].strip()), out


def test_a_failed_solve_prints_its_message(capsys):
    argv = ["solve", "jellyfish", "--tau", "iE", "--alpha", "1e-3", "--dt", "0.1"]  # iE has lost the dichotomy
    data = _json(capsys, argv)
    status, out, _ = _run(capsys, argv)
    assert status == 1 and data["success"] is False and data["status"] == "dichotomy_lost"
    assert out.startswith("jellyfish indirect iE alpha=0.001 dt=0.1: dichotomy_lost, cost ")
    assert out.rstrip("\n").endswith(f"; {data['message']}") and "Reduce dt" in out


def test_compare_shows_a_small_oscillation_index_and_says_oscillatory(capsys):
    """At alpha = 0.00249, just below the onset, the index is 2.6e-6 > 1e-6: not 0.000."""
    argv = ["compare", "jellyfish", "--tau", "MP", "--alpha", "0.00249", "--dt", "0.1"]
    data = _json(capsys, argv)
    status, out, _ = _run(capsys, argv)
    assert status == 0
    for method in ("indirect", "direct"):
        index = data["oscillation"][method]
        assert THRESHOLD < index < 1e-5
        assert f"{method} MP alpha=0.00249 dt=0.1: success, cost {fmt_value(data[method]['cost'])}, " in out
        assert f"oscillation {fmt_error(index)} (oscillatory)" in out
    assert "oscillation 2.64e-06 (oscillatory)" in out and "0.000" not in out
    diff = ", ".join(f"{k} {fmt_error(v)}" for k, v in data["diff"].items())
    assert f"max |indirect - direct|: {diff}\n" in out


def test_compare_says_smooth(capsys):
    status, out, _ = _run(capsys, ["compare", *JELLY])
    assert status == 0 and out.count("oscillation 0 (smooth)") == 2


def test_stability_line_shows_the_json_numbers_in_the_one_format(capsys):
    argv = ["stability", "jellyfish", "--tau", "iE", "--alpha", "1e-3", "--dt", "0.1"]
    data = _json(capsys, argv)
    status, out, _ = _run(capsys, argv)
    assert status == 0
    eig = ", ".join(fmt_complex(pair) for pair in data["eigenvalues"])
    assert out == (
        f"jellyfish indirect iE alpha=0.001 dt=0.1: eigenvalues [{eig}], spectral radius "
        f"{fmt_value(data['spectral_radius'])}, oscillatory, dichotomy lost, alpha_threshold "
        f"{fmt_value(data['alpha_threshold'])}\n"
    )
    assert "alpha_threshold 0.0101010101\n" in out  # 1/99 (the paper's iE threshold at dt = 0.1), not its repr


def test_onset_line_shows_the_json_numbers_in_the_one_format(capsys):
    argv = ["onset", "jellyfish", "--tau", "MP", "--dt", "0.1", "--alpha-range", "1e-3:1e-2", "--rtol", "1e-2"]
    data = _json(capsys, argv)
    status, out, _ = _run(capsys, argv)
    assert status == 0 and data["method"] == "indirect"  # --method defaults to indirect, as for solve
    lo, hi = data["bracket"]
    assert out == (
        f"jellyfish indirect MP dt=0.1: observed onset {fmt_value(data['observed_alpha'])}, theory "
        f"{fmt_value(data['theory_alpha'])}, bracket [{fmt_value(lo)}, {fmt_value(hi)}] ({data['note']})\n"
    )


def test_no_human_line_shows_more_than_ten_significant_digits(capsys):
    lines = []
    for argv in (
        ["solve", *JELLY],
        ["solve", "jellyfish", "--tau", "iE", "--alpha", "1e-3", "--dt", "0.1"],
        ["compare", *JELLY],
        ["stability", "jellyfish", "--tau", "0.3", "--alpha", "1e-3", "--dt", "0.1"],
        ["onset", "jellyfish", "--tau", "MP", "--dt", "0.1", "--alpha-range", "1e-3:1e-2"],
        ["models"],
    ):
        lines += _run(capsys, argv)[1].splitlines()
    tokens = [t for line in lines for t in NUMBER.findall(line)]
    assert len(tokens) > 60
    too_long = [t for t in tokens if _significant(t) > 10]
    assert not too_long, too_long


def test_the_formatter():
    assert fmt_value(0.010101010101008022) == "0.0101010101"
    assert fmt_value(1.559756417e65) == "1.559756417e+65"
    assert fmt_error(2.6364997431368874e-06) == "2.64e-06" and fmt_error(0.0) == "0"
    assert fmt_value(None) == "none" and fmt_value(float("nan")) == "nan" and fmt_error(float("-inf")) == "-inf"
    assert fmt_complex([0.5, -0.25]) == "0.5-0.25j" and fmt_complex(-0.4621374477) == "-0.4621374477"
    assert fmt_seconds(0.00123456) == "0.00123 s" and fmt_value(7) == "7"


# ---------------------------------------------------------------------- dt that does not divide T
def test_a_dt_that_does_not_divide_T_names_the_nearest_valid_ones(capsys):
    status, out, err = _run(capsys, ["solve", "jellyfish", "--tau", "MP", "--alpha", "1e-2", "--dt", "0.3"])
    assert status == 2 and out == ""
    assert err.endswith("(T/dt = 33.3333333333); nearest: 0.303030303 (N = 33) or 0.2941176471 (N = 34)\n"), err
    for dt, n in (("0.303030303", 33), ("0.2941176471", 34)):  # each is accepted as printed
        data = _json(capsys, ["solve", "jellyfish", "--tau", "MP", "--alpha", "1e-2", "--dt", dt])
        assert data["success"] and data["N"] == n and data["dt"] == 10.0 / n


# ---------------------------------------------------------------------- quiet
def test_quiet_prints_nothing(capsys, tmp_path):
    assert _run(capsys, ["solve", *JELLY, "-q"]) == (0, "", "")
    assert _run(capsys, ["compare", *JELLY, "--quiet"]) == (0, "", "")
    assert _run(capsys, ["models", "-q"]) == (0, "", "")
    # also a command that prints notes and a summary of its own: the sweep rounds dt = 0.3 to divide T
    assert _run(capsys, [*PHASE[:5], "0.3:0.4:2", *PHASE[6:], "--out", str(tmp_path / "p"), "-q"]) == (0, "", "")
    assert (tmp_path / "p" / "phase.json").is_file()
    status, out, err = _run(capsys, [*PHASE[:5], "0.3:0.4:2", *PHASE[6:], "--out", str(tmp_path / "q")])
    assert status == 0 and "points in" in out and err.startswith("note: ")  # the control


def test_quiet_still_writes_the_json_asked_for(capsys, tmp_path):
    status, out, err = _run(capsys, ["solve", *JELLY, "-q", "--json", "-"])
    assert status == 0 and err == "" and json.loads(out)["success"] is True
    path = tmp_path / "s.json"
    assert _run(capsys, ["stability", *JELLY, "-q", "-o", str(path)]) == (0, "", "")
    assert json.loads(path.read_text())["model"] == "jellyfish"


def test_quiet_keeps_errors_and_failures(capsys):
    status, out, err = _run(capsys, ["solve", *JELLY[:-1], "0.3", "-q"])
    assert status == 2 and out == "" and err.startswith("ocpstab: error: `dt` = 0.3 must divide")
    # a solve that ran and failed is not an error: the exit status says it, and the JSON asked for is written
    failing = ["solve", "jellyfish", "--tau", "iE", "--alpha", "1e-3", "--dt", "0.1", "-q"]
    assert _run(capsys, failing) == (1, "", "")
    status, out, err = _run(capsys, [*failing, "-o", "-"])
    assert status == 1 and err == "" and json.loads(out)["status"] == "dichotomy_lost"


def test_quiet_silences_warnings(capsys, tmp_path):
    (tmp_path / "m.py").write_text(
        "import casadi as ca\nfrom ocpstab import Problem\n"
        "x, u, a = ca.SX.sym('x'), ca.SX.sym('u'), ca.SX.sym('alpha')\n"
        "def raises(t, v):\n    raise RuntimeError('no closed form')\n"
        "P = Problem.define(name='mine', states=x, controls=u, parameters=[(a, 0.1, 'w', True)], dynamics=-x + u,\n"
        "    running_cost=0.5 * (x - 1) ** 2 + 0.5 * a * u ** 2, initial_state=0.0, horizon=1.0, exact=raises)\n"
    )
    argv = ["solve", f"{tmp_path}/m.py:P", "--tau", "MP", "--alpha", "0.1", "--dt", "0.1"]
    status, _, err = _run(capsys, argv)
    assert status == 0 and err.startswith("ocpstab: warning: no comparison with the closed form")
    assert _run(capsys, [*argv, "-q"]) == (0, "", "")


# ---------------------------------------------------------------------- progress only on a terminal
class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_progress_bar_only_on_a_terminal(tmp_path, monkeypatch, capsys):
    status, _, err = _run(capsys, [*PHASE, "--out", str(tmp_path / "a")])  # standard error is not a tty here
    assert status == 0 and "pt/s" not in err and "sweep:" not in err
    terminal = _Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    assert main([*PHASE, "--out", str(tmp_path / "b")]) == 0
    assert "4/4" in terminal.getvalue() and "pt/s" in terminal.getvalue()  # the control: a bar on a terminal
    for flag in ("--no-progress", "--quiet"):
        terminal = _Terminal()
        monkeypatch.setattr(sys, "stderr", terminal)
        assert main([*PHASE, "--out", str(tmp_path / flag.strip("-")), flag]) == 0
        assert "pt/s" not in terminal.getvalue(), flag


# ---------------------------------------------------------------------- short options
@pytest.mark.parametrize("command", ["solve", "compare", "stability", "onset"])
def test_o_is_json(tmp_path, capsys, command):
    argv = [command, *JELLY] if command != "onset" else ["onset", "jellyfish", "--tau", "MP", "--dt", "0.1",
                                                           "--alpha-range", "1e-3:1e-2", "--rtol", "0.1"]  # fmt: skip
    assert main([*argv, "-o", str(tmp_path / "short.json")]) in (0, 1)
    assert main([*argv, "--json", str(tmp_path / "long.json")]) in (0, 1)
    capsys.readouterr()
    short, long = (json.loads((tmp_path / f"{n}.json").read_text()) for n in ("short", "long"))
    for d in (short, long):
        for part in [d] if command != "compare" else [d["indirect"], d["direct"]]:
            part.pop("timing", None)
            part.get("stats", {}).pop("build_cached", None)
    assert short == long


def test_a_short_option_error_names_the_long_option(capsys):
    status, _, err = _run(capsys, ["solve", *JELLY, "-o", ""])
    assert status == 2 and err.startswith("ocpstab solve: error: argument --json: expected a file name")


# ---------------------------------------------------------------------- the partitioned schemes
def test_tau_costate_solves_the_partitioned_scheme(capsys):
    data = _json(
        capsys, ["solve", "jellyfish", "--tau", "0.3", "--tau-costate", "0.7", "--alpha", "1e-2", "--dt", "0.1"]
    )
    assert data["success"] and data["tau"] == 0.3 and data["tau_costate"] == 0.7 and data["scheme"] == "tau=(0.3, 0.7)"
    direct = _json(
        capsys, ["solve", "jellyfish", "--method", "direct", "--tau", "0.3", "--alpha", "1e-2", "--dt", "0.1"]
    )
    # the direct transcription with state tau is the indirect partitioned scheme (tau, 1 - tau)
    assert abs(data["cost"] - direct["cost"]) < 1e-9 * abs(direct["cost"])
    assert max(abs(a[0] - b[0]) for a, b in zip(data["x"], direct["x"])) < 1e-9
    again = _json(capsys, ["solve", "jellyfish", "--method", "direct", "--tau", "0.3", "--tau-costate", "0.7",
                           "--alpha", "1e-2", "--dt", "0.1"])  # fmt: skip
    assert again["x"] == direct["x"] and again["scheme"] == "tau=0.3"  # the one value direct accepts


@pytest.mark.parametrize("command", ["solve", "stability", "onset"])
def test_direct_refuses_another_costate_tau(capsys, command):
    point = ["--alpha", "1e-2", "--dt", "0.1"] if command != "onset" else ["--dt", "0.1"]
    status, out, err = _run(capsys, [command, "jellyfish", "--method", "direct", "--tau", "0.3", "--tau-costate",
                                     "0.5", *point])  # fmt: skip
    assert status == 2 and out == "" and err.count("\n") == 1
    assert err.startswith("ocpstab: error: `--tau-costate` = 0.5 cannot be used with --method direct")
    assert "pairs the costates at 1 - tau = 0.7" in err


def test_tau_costate_out_of_range(capsys):
    status, _, err = _run(capsys, ["solve", *JELLY, "--tau-costate", "1.5"])
    assert status == 2 and "`--tau-costate` must be a number in [0, 1], got 1.5" in err


def test_stability_of_the_partitioned_scheme_is_the_direct_pairing(capsys):
    base = ["stability", "jellyfish", "--tau", "0.3", "--alpha", "1e-3", "--dt", "0.1"]
    partitioned = _json(capsys, [*base, "--tau-costate", "0.7"])
    direct = _json(capsys, [*base, "--method", "direct"])
    assert partitioned["scheme"] == direct["scheme"] == {"tau": 0.3, "tau_costate": 0.7, "name": "tau=(0.3, 0.7)"}
    assert partitioned["eigenvalues"] == direct["eigenvalues"]
    plain = _json(capsys, base)
    assert plain["eigenvalues"] != partitioned["eigenvalues"]  # Eq. 6 at tau = 0.3 is another scheme


def test_compare_applies_tau_costate_to_the_indirect_solve(capsys):
    data = _json(
        capsys, ["compare", "jellyfish", "--tau", "0.3", "--tau-costate", "0.7", "--alpha", "1e-2", "--dt", "0.1"]
    )
    assert data["indirect"]["scheme"] == "tau=(0.3, 0.7)" and data["direct"]["scheme"] == "tau=0.3"
    assert data["diff"]["x"] < 1e-9  # the same discrete equations


def test_onset_of_a_partitioned_scheme(capsys):
    argv = ["onset", "jellyfish", "--tau", "0.5", "--tau-costate", "0.5", "--dt", "0.1", "--alpha-range", "1e-3:1e-2"]
    data = _json(capsys, argv)
    assert data["scheme"]["name"] == "MP" and data["observed_alpha"] == pytest.approx(2.4957e-3, rel=2e-3)


# ---------------------------------------------------------------------- one prefix
def test_an_error_prefix_is_never_doubled(capsys, monkeypatch):
    from ocpstab import commands
    from ocpstab.errors import InputError, OcpstabError

    def refuses(args):
        raise InputError("ocpstab: error: `x` must be positive")

    monkeypatch.setattr(commands.models, "run", refuses)
    assert _run(capsys, ["models"]) == (2, "", "ocpstab: error: `x` must be positive\n")

    def fails(args):
        raise OcpstabError("error: the thing failed")

    monkeypatch.setattr(commands.models, "run", fails)
    assert _run(capsys, ["models"]) == (1, "", "ocpstab: error: the thing failed\n")
