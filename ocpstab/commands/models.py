"""``ocpstab models``: the built-in models with their parameters."""

from __future__ import annotations

import argparse
import math
import re

from .._format import fmt_value
from ..models import MODELS
from ._common import load_quietly, nonempty, say


def control_bounds_text(problem) -> str:
    """The control bounds as declared (parameter expressions) and their values at the defaults."""
    lb, ub = problem.control_bounds(problem.defaults)
    parts = []
    for i, name in enumerate(problem.control_names):
        lo, hi = (str(e).removeprefix("(").removesuffix(")") for e in (problem.lbu[i], problem.ubu[i]))
        parts.append(f"{lo} <= {name} <= {hi} (at the defaults {fmt_value(lb[i])} .. {fmt_value(ub[i])})")
    return "; ".join(parts)


#: Consecutive names from which `name_list` writes a run as its first and last name.
RUN = 4


def endpoint_lines(problem) -> list[str]:
    """The endpoint conditions and the control weight, one line each (none for a model with only x(0) fixed)."""
    lines = []
    weight = problem.control_weight
    lines.append(
        f"  control weight: {weight}" if weight is not None else "  control weight: none (--alpha does not apply)"
    )
    ends = problem.ends
    if problem.free_initial:
        free = name_list([problem.state_names[i] for i in problem.free_initial])
        lines.append(f"  free initial state: {free} (lambda(0) = -d phi0/dx there)")
    if problem.n_terminal:
        lines.append(f"  terminal constraints: {'; '.join(ends.psi_labels)}")
    if problem.final_bounded:
        lo, hi = problem.final_state_bounds(problem.defaults)
        parts = [
            f"{fmt_value(lo[i])} <= {n}(T) <= {fmt_value(hi[i])}"
            for i, n in enumerate(problem.state_names)
            if math.isfinite(lo[i]) or math.isfinite(hi[i])
        ]
        lines.append(f"  final state bounds: {'; '.join(parts)}")
    if problem.free_time:
        lo, hi = problem.final_time
        lines.append(
            f"  final time: free in [{fmt_value(lo)}, {fmt_value(hi)}] (give --steps N; the parameter T is its guess)"
        )
    return lines


def name_list(names: list[str]) -> str:
    """The names joined by commas, each run of indexed names (y_0, y_1, …, y_49) written as ``y_0 … y_49 (50)``.

    A run is at least `RUN` names with the same stem and consecutive integer suffixes; other names
    are listed as they are.
    """
    parts: list[str] = []
    i = 0
    while i < len(names):
        hit = re.fullmatch(r"(.*?)(\d+)(\W*)", names[i])
        j = i + 1
        if hit is not None:
            stem, first, tail = hit.group(1), int(hit.group(2)), hit.group(3)
            while j < len(names) and names[j] == f"{stem}{first + j - i}{tail}":
                j += 1
        if j - i >= RUN:
            parts.append(f"{names[i]} … {names[j - 1]} ({j - i})")
        else:
            j = i + 1
            parts.append(names[i])
        i = j
    return ", ".join(parts)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "models",
        help="list the built-in models and their parameters",
        description="List the built-in models, or the one given (which may be path/to/file.py:NAME, a model "
        "of your own, so that this also checks that it loads), with their states, controls, and each "
        "parameter's default and meaning; any parameter can be changed with --set NAME=VALUE.",
    )
    p.add_argument(
        "model",
        nargs="?",
        metavar="MODEL",
        type=nonempty("a model name or path/to/file.py:NAME"),
        help="show only this model, a built-in name or path/to/file.py:NAME (default: every built-in model)",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    names = [args.model] if args.model is not None else sorted(MODELS)
    for name in names:
        problem = load_quietly(name)
        lines = [
            f"{problem.name}: {problem.description}",
            f"  states {name_list(problem.state_names)}; controls {name_list(problem.control_names)}",
        ]
        if problem.has_bounds:
            lines.append(f"  control bounds: {control_bounds_text(problem)}")
        lines.extend(endpoint_lines(problem))
        width = max(len(q.name) for q in problem.parameters)
        for q in problem.parameters:
            must = " (must be > 0)" if q.positive else ""
            lines.append(f"  {q.name:<{width}}  default {fmt_value(q.default):<8} {q.description}{must}")
        say(args, "\n".join(lines) + "\n")
    return 0
