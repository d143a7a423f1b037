"""Arguments and helpers shared by the sub-commands."""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from .._io import check_output
from ..errors import InputError
from ..models import load_model
from ..problem import Problem
from ..scheme import Scheme, as_scheme

__all__ = [
    "Point",
    "add_model_argument",
    "add_point_arguments",
    "check_outputs",
    "finite_float",
    "parse_sets",
    "resolve_point",
]


def finite_float(text: str) -> float:
    """argparse type: a finite float."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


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
        help="override a model parameter (repeatable)",
    )


def add_point_arguments(parser: argparse.ArgumentParser, *, alpha: bool = True) -> None:
    """--tau, --alpha and --dt."""
    parser.add_argument("--tau", required=True, help="τ in [0, 1], or iE, MP, eE")
    if alpha:
        parser.add_argument("--alpha", type=finite_float, required=True, help="control weight α > 0")
    parser.add_argument("--dt", type=finite_float, required=True, help="time step Δt > 0 dividing T")


def parse_sets(items: Sequence[str]) -> dict[str, float]:
    """Parse ``NAME=VALUE`` overrides.

    Raises
    ------
    InputError
        For a malformed item or a value that is not a finite number.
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
        out[name] = value
    return out


@dataclass(frozen=True)
class Point:
    """A model at one parameter point, as the command line resolved it."""

    problem: Problem
    values: dict[str, float]
    scheme: Scheme | None
    dt: float | None


def resolve_point(args: argparse.Namespace) -> Point:
    """Load the model and validate --set, --alpha, --tau and --dt together."""
    problem = load_model(args.model)
    overrides = parse_sets(args.sets)
    if getattr(args, "alpha", None) is not None:
        if "alpha" in overrides:
            raise InputError("give alpha once: either --alpha or --set alpha=...")
        overrides["alpha"] = args.alpha
    values = problem.values(overrides)
    scheme = as_scheme(args.tau) if getattr(args, "tau", None) is not None else None
    dt = getattr(args, "dt", None)
    if dt is not None:
        problem.steps(values, dt)
    return Point(problem, values, scheme, dt)


def check_outputs(args: argparse.Namespace) -> None:
    """Check ``--json`` and ``--plot`` before any work, so a bad path costs no solve and writes nothing."""
    json_path = getattr(args, "json", None)
    plot_path = getattr(args, "plot", None)
    if json_path and json_path != "-":
        check_output(json_path, "--json")
    if plot_path:
        check_output(plot_path, "--plot", figure=True)
    if json_path and plot_path and json_path != "-" and Path(json_path).resolve() == Path(plot_path).resolve():
        raise InputError(f"`--json` and `--plot` name the same file {json_path!r}")
