"""Arguments and helpers shared by the sub-commands."""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._format import fmt_value
from .._io import check_output, render_json, write_files
from ..errors import InputError, did_you_mean
from ..models import load_model
from ..plots import check_figure_output, render_figure
from ..problem import Problem
from ..scheme import NODES_SUFFIX, RK_SCHEME_NAMES, RKScheme, Scheme, as_tau_scheme
from ._extreme import EXTREME as EXTREME
from ._extreme import extreme_input as extreme_input

__all__ = [
    "METHODS",
    "Point",
    "add_json_argument",
    "add_method_argument",
    "add_model_argument",
    "add_plot_argument",
    "add_point_arguments",
    "check_outputs",
    "direct_scheme",
    "extreme_input",
    "figure_bytes",
    "figure_file",
    "finite_float",
    "load_quietly",
    "nonempty",
    "output_file",
    "parse_sets",
    "quiet_stdout",
    "resolve_point",
    "say",
    "show_progress",
    "warn",
]


#: The methods of --method.
METHODS = ("indirect", "direct")


def finite_float(text: str) -> float:
    """argparse type: a finite float."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def nonempty(what: str) -> Callable[[str], str]:
    """argparse type: a string that is not empty or blank; `what` says what was expected."""

    def _check(text: str) -> str:
        if not text.strip():
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}")
        return text

    return _check


#: argparse type of --json: a file name or '-'.
output_file = nonempty("a file name ('-' for standard output)")
#: argparse type of --plot: a file name.
figure_file = nonempty("a file name with a figure suffix (.png, .pdf, .svg, ...)")


def add_model_argument(parser: argparse.ArgumentParser) -> None:
    """MODEL and --set."""
    parser.add_argument(
        "model", metavar="MODEL", help="built-in model name (see `ocpstab models`) or path/to/file.py:NAME"
    )
    parser.add_argument(
        "--set",
        dest="sets",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override a model parameter, repeatable, each parameter once (default: the model's defaults, "
        "see `ocpstab models MODEL`)",
    )


def add_point_arguments(parser: argparse.ArgumentParser, *, alpha: bool = True) -> None:
    """--tau or --scheme, --tau-costate or --costate, --alpha and --dt."""
    parser.add_argument(
        "--tau",
        default=None,
        help="tau in [0, 1], or iE (0), MP (0.5), eE (1) (required) unless --scheme gives a Runge-Kutta scheme",
    )
    parser.add_argument(
        "--scheme",
        default=None,
        metavar="NAME",
        help=f"a Runge-Kutta scheme instead of --tau: {', '.join(RK_SCHEME_NAMES)} (default: none, --tau)",
    )
    parser.add_argument(
        "--costate",
        default=None,
        metavar="NAME",
        help="with --scheme: the indirect scheme's costate tableau, 'adjoint' (the direct transcription's pairing) "
        "or a scheme name with as many stages; the direct method accepts only 'adjoint' (default: the --scheme "
        "tableau itself)",
    )
    parser.add_argument(
        "--controls",
        default=None,
        choices=("stages", "nodes"),
        help="with --scheme: 'stages' (one control per stage and step) or 'nodes' (the controls at the nodes shared by "
        "the two steps that meet there, the interior stages' kept: trapezoidal and hermite-simpson as many codes "
        "transcribe them; direct method only; a scheme name NAME-nodes says the same) (default: stages)",
    )
    parser.add_argument(
        "--tau-costate",
        type=finite_float,
        default=None,
        metavar="TAU_COSTATE",
        help="the indirect scheme's costate tau in [0, 1], for a partitioned scheme (TAU, TAU_COSTATE); the direct "
        "method pairs the costates at 1 - tau and accepts only that value (default: tau, the scheme of Eq. 6)",
    )
    if alpha:
        parser.add_argument(
            "--alpha",
            type=finite_float,
            default=None,
            help="the model's control weight (its parameter alpha, or the one the model names, see `ocpstab models "
            "MODEL`) (default: the model's default)",
        )
    parser.add_argument(
        "--dt",
        type=finite_float,
        default=None,
        help="time step dt > 0 dividing T; give it or --steps (default: none, --steps)",
    )
    parser.add_argument(
        "--steps",
        type=int,
        default=None,
        metavar="N",
        help="the number of steps N instead of --dt (dt = T/N); required for a model with a free final time, whose "
        "step is an unknown (default: none, --dt)",
    )


def add_method_argument(parser: argparse.ArgumentParser) -> None:
    """--method: indirect (the default) or direct."""
    parser.add_argument(
        "--method",
        choices=METHODS,
        default="indirect",
        help="indirect (the discrete Euler-Lagrange equations, a rootfinder) or direct (the NLP, Ipopt)",
    )


def add_json_argument(parser: argparse.ArgumentParser, what: str = "the result") -> None:
    """-o/--json FILE."""
    parser.add_argument(
        "-o",
        "--json",
        metavar="FILE",
        type=output_file,
        help=f"write {what} as JSON, '-' for standard output (default: none, a summary is printed instead)",
    )


def add_plot_argument(parser: argparse.ArgumentParser, what: str) -> None:
    """--plot FILE."""
    parser.add_argument(
        "--plot",
        metavar="FILE",
        type=figure_file,
        help=f"write a figure of {what}; its format from the suffix: .png, .pdf, .svg, ... (default: no figure)",
    )


def say(args: argparse.Namespace, line: str) -> None:
    """Print a human line on standard output, unless ``--quiet``."""
    if not getattr(args, "quiet", False):
        print(line)


def warn(args: argparse.Namespace, line: str) -> None:
    """Print ``ocpstab: warning: LINE`` on standard error, unless ``--quiet``."""
    if not getattr(args, "quiet", False):
        print(f"ocpstab: warning: {line}", file=sys.stderr)


def show_progress(args: argparse.Namespace) -> bool:
    """Whether to draw a progress bar: only on a terminal (a tty standard error), without --quiet and --no-progress."""
    if getattr(args, "quiet", False) or getattr(args, "no_progress", False):
        return False
    isatty = getattr(sys.stderr, "isatty", None)
    return bool(isatty and isatty())


def parse_sets(items: Sequence[str], *, swept: Mapping[str, str] | None = None) -> dict[str, float]:
    """Parse ``NAME=VALUE`` overrides.

    Parameters
    ----------
    items : sequence of str
        The ``--set`` arguments.
    swept : mapping of str to str, optional
        Parameters the command varies itself, each with the option that gives its
        range (``{"alpha": "--alpha-range"}`` for onset): refused.

    Raises
    ------
    InputError
        For a malformed item, a value that is not a finite number, a parameter given
        twice or one in `swept`.
    """
    out: dict[str, float] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name or not text.strip():
            raise InputError(f"`--set` expects NAME=VALUE, got {item!r}")
        try:
            value = float(text)
        except ValueError:
            raise InputError(f"`--set {name}` expects a number, got {text!r}") from None
        if not math.isfinite(value):
            raise InputError(f"`--set {name}` must be finite, got {text!r}")
        if swept and name in swept:
            raise InputError(f"`--set {name}`: this command varies {name} itself; give its range with {swept[name]}")
        if name in out:
            raise InputError(
                f"`--set {name}` is given twice ({fmt_value(out[name])} and {fmt_value(value)}); "
                "give each parameter once"
            )
        out[name] = value
    return out


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """What a user's model code prints goes to standard error, so that ``--json -`` stays valid JSON."""
    with contextlib.redirect_stdout(sys.stderr):
        yield


def load_quietly(spec: str) -> Problem:
    """`load_model`, with anything the model file prints sent to standard error."""
    with quiet_stdout():
        return load_model(spec)


def figure_bytes(fig: Any, path: str, **kwargs: Any) -> bytes:
    """The figure in the format of `path`'s suffix (for ``--plot``); the figure is closed."""
    import matplotlib.pyplot as plt

    try:
        return render_figure(fig, path, "--plot", **kwargs)
    finally:
        plt.close(fig)


def write_outputs(args: argparse.Namespace, document: Mapping[str, Any], figure: Callable[[], Any]) -> None:
    """Write ``--json`` (`document`) and ``--plot`` (`figure()`, made only when asked) together, or neither."""
    outputs = []
    if args.json is not None:
        outputs.append((args.json, render_json(document), "--json"))
    if args.plot is not None:
        with quiet_stdout():
            fig = figure()
        outputs.append((args.plot, figure_bytes(fig, args.plot, dpi=120), "--plot"))
    write_files(outputs)


def _check_names(problem: Problem, overrides: dict[str, float]) -> None:
    known = problem.values()
    for name in overrides:
        if name not in known:
            where = f" (the model of {problem.source})" if problem.source and problem.source != problem.name else ""
            raise InputError(
                f"`--set {name}`: unknown parameter `{name}` for model '{problem.name}'; "
                f"known: {', '.join(known)}{where}{did_you_mean(name, list(known))}"
            )


@dataclass(frozen=True)
class Point:
    """A model at one parameter point, as the command line resolved it."""

    problem: Problem
    values: dict[str, float]
    scheme: Scheme | None
    dt: float | None
    steps: int | None = None


def resolve_point(
    args: argparse.Namespace, *, swept: Mapping[str, str] | None = None, free_time: bool = False
) -> Point:
    """Load the model and validate --set, --alpha, --tau or --scheme and --dt or --steps together.

    A model with a free final time is refused unless `free_time` (the commands that solve it: ``solve``).
    """
    overrides = parse_sets(args.sets, swept=swept)
    problem = load_quietly(args.model)
    if problem.free_time and not free_time:
        raise InputError(
            f"model '{problem.name}' has a free final time; `ocpstab {args.command}` takes a fixed horizon: solve it "
            f"with `ocpstab solve {args.model} --steps N` (each method), which reports T and its multiplier"
        )
    _check_names(problem, overrides)
    if getattr(args, "alpha", None) is not None:
        weight = problem.control_weight
        if weight is None:
            raise InputError(
                f"model '{problem.name}' has no control weight, so --alpha does not apply; set its parameters with "
                f"--set NAME=VALUE ({', '.join(problem.parameter_names)})"
            )
        if weight in overrides:
            raise InputError(f"give {weight} once: either --alpha or --set {weight}=...")
        overrides[weight] = args.alpha
    values = problem.values(overrides)
    scheme = _scheme(args)
    dt, steps = getattr(args, "dt", None), getattr(args, "steps", None)
    if hasattr(args, "steps"):
        from ..pipeline import grid

        _, snapped = grid(problem, values, dt, steps)  # one of --dt and --steps, and --steps for a free final time
        if dt is None and not problem.free_time:
            dt = snapped
    elif dt is not None:
        problem.steps(values, dt)
    return Point(problem, values, scheme, dt, steps)


def _scheme(args: argparse.Namespace) -> Scheme | RKScheme | None:
    """--tau with --tau-costate, or --scheme with --costate."""
    tau, name = getattr(args, "tau", None), getattr(args, "scheme", None)
    costate_name = getattr(args, "costate", None)
    if tau is not None and name is not None:
        raise InputError("give the scheme once: either --tau (a tau-scheme) or --scheme (a Runge-Kutta scheme)")
    if name is not None:
        if getattr(args, "tau_costate", None) is not None:
            raise InputError("`--tau-costate` applies to --tau; with --scheme give the costate tableau as --costate")
        return _rk_scheme(name, costate_name, getattr(args, "controls", None))
    if getattr(args, "controls", None) is not None:
        raise InputError("`--controls` applies to --scheme (a Runge-Kutta scheme), not to --tau")
    if costate_name is not None:
        raise InputError("`--costate` applies to --scheme; with --tau give the costate tau as --tau-costate")
    if tau is None:
        if hasattr(args, "scheme"):
            raise InputError(
                f"give the scheme: --tau TAU (a number in [0, 1], iE, MP, eE) or --scheme NAME "
                f"({', '.join(RK_SCHEME_NAMES)})"
            )
        return None
    scheme = as_tau_scheme(tau)
    costate = getattr(args, "tau_costate", None)
    if costate is None:
        return scheme
    if not 0.0 <= costate <= 1.0:
        raise InputError(f"`--tau-costate` must be a number in [0, 1], got {fmt_value(costate)}")
    return Scheme(scheme.tau_x, costate)


def _rk_scheme(name: str, costate: str | None, controls: str | None = None) -> RKScheme:
    """--scheme NAME (or NAME-nodes) with --costate NAME|adjoint and --controls stages|nodes."""
    base = name.strip()
    named = "stages"
    if base.lower().endswith(NODES_SUFFIX):
        base, named = base[: -len(NODES_SUFFIX)], "nodes"
    if controls is not None and named == "nodes" and controls != "nodes":
        raise InputError(f"`--controls {controls}` contradicts --scheme {name} (a NAME-nodes scheme has node controls)")
    try:
        scheme = RKScheme(base)
    except InputError:
        raise InputError(
            f"`--scheme` must be one of {', '.join(RK_SCHEME_NAMES)} (or NAME-nodes), got {name!r}"
        ) from None
    controls = controls or named
    if controls == "nodes":
        try:
            scheme = RKScheme(scheme.tableau, controls="nodes")
        except InputError as exc:
            raise InputError(f"`--controls nodes` cannot be used with --scheme {name}: {exc}") from None
    if costate is None:
        return scheme
    key = costate.strip()
    try:
        other = "adjoint" if key.lower() == "adjoint" else RKScheme(key).tableau
        return RKScheme(scheme.tableau, other, scheme.controls)
    except InputError as exc:
        if "`costate`" in str(exc):  # the pair does not exist: another number of stages or other weights
            why = str(exc).partition(": ")[2]
            raise InputError(f"`--costate {costate}` cannot pair with --scheme {name}: {why}") from None
        raise InputError(
            f"`--costate` must be 'adjoint' or one of {', '.join(RK_SCHEME_NAMES)}, got {costate!r}"
        ) from None


def direct_scheme(args: argparse.Namespace, scheme: Scheme | RKScheme) -> Scheme | RKScheme:
    """The scheme of a direct solve: `scheme`'s state tau (or tableau); another costate pairing is refused.

    Raises
    ------
    InputError
        Naming ``--tau-costate`` (``--costate``) and the one value the direct method accepts.
    """
    if isinstance(scheme, RKScheme):
        pairing = scheme.direct_pairing()
        if scheme.is_partitioned and scheme.costate != pairing.costate:
            raise InputError(
                f"`--costate` = {args.costate} cannot be used with --method direct: the direct transcription pairs "
                f"{scheme.tableau.name} with its adjoint tableau; give --costate adjoint or leave it out (or use "
                "--method indirect for another pairing)"
            )
        if getattr(args, "costate", None) is not None and scheme.costate is None and pairing.costate is not None:
            # --costate NAME of the state tableau itself: the indirect default, not the direct pairing
            warn(
                args,
                f"`--costate {args.costate}` does not apply to --method direct: the direct transcription pairs "
                f"{scheme.tableau.name} with its adjoint tableau; solved as {pairing.name} (the result's pairing)",
            )
        return scheme.state_scheme()
    costate = getattr(args, "tau_costate", None)
    pairs = 1.0 - scheme.tau_x
    if costate is not None and not math.isclose(costate, pairs, rel_tol=0.0, abs_tol=1e-12):
        raise InputError(
            f"`--tau-costate` = {fmt_value(costate)} cannot be used with --method direct: the direct method "
            f"pairs the costates at 1 - tau = {fmt_value(pairs)}; give --tau-costate {fmt_value(pairs)} or "
            "leave it out (or use --method indirect for a partitioned scheme)"
        )
    return Scheme(scheme.tau_x)


def _model_file(args: argparse.Namespace) -> str | None:
    spec = getattr(args, "model", None)
    if not isinstance(spec, str) or ":" not in spec:
        return None
    path = os.path.expanduser(spec.rpartition(":")[0])
    return path if os.path.isfile(path) else None


def _same(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist yet
        return Path(os.path.realpath(a)) == Path(os.path.realpath(b))


def check_outputs(args: argparse.Namespace) -> None:
    """Check ``--json`` and ``--plot`` before any work, so a bad path costs no solve and writes nothing.

    Besides `check_output`'s checks: the two must not name the same file, and neither
    may name the model file.
    """
    json_path = getattr(args, "json", None)
    plot_path = getattr(args, "plot", None)
    targets: list[tuple[str, Path]] = []
    if json_path is not None and json_path != "-":
        targets.append(("--json", check_output(json_path, "--json")))
    if plot_path is not None:
        targets.append(("--plot", check_figure_output(plot_path, "--plot")))
    if len(targets) == 2 and _same(targets[0][1], targets[1][1]):
        raise InputError(f"`--json` and `--plot` name the same file {json_path!r}")
    model_file = _model_file(args)
    for argument, target in targets:
        if model_file is not None and _same(target, Path(model_file)):
            raise InputError(f"`{argument}` names the model file `{model_file}`; choose another name")
