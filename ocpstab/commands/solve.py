"""``ocpstab solve``: one solve, indirect or direct, to JSON and a plot."""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping
from typing import Any

from .._format import fmt_count, fmt_error, fmt_seconds, fmt_value
from ..errors import InputError
from ..problem import Problem
from ..result import Result
from ..scheme import Scheme
from ._common import (
    METHODS,
    add_json_argument,
    add_method_argument,
    add_model_argument,
    add_plot_argument,
    add_point_arguments,
    check_outputs,
    direct_scheme,
    nonempty,
    quiet_stdout,
    resolve_point,
    say,
    warn,
    write_outputs,
)

__all__ = ["METHODS", "register", "result_line", "result_payload", "run", "solve_point", "warn_exact"]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "solve",
        help="solve one discretised OCP",
        description="Solve one discretised OCP with the indirect tau-scheme (a rootfinder on the discrete "
        "Euler-Lagrange equations) or the direct one (the NLP, Ipopt). Exit status 0 when the solve "
        "succeeded, 1 when it did not (its JSON is still written, with success false and the message).",
    )
    add_model_argument(p)
    add_method_argument(p)
    add_point_arguments(p)
    p.add_argument(
        "--solver",
        default=None,
        type=nonempty("a solver name: newton, fast_newton, kinsol or ipopt"),
        help="indirect only: newton, fast_newton, kinsol or ipopt (default: newton)",
    )
    add_json_argument(p)
    add_plot_argument(p, "the states, controls and costates (and the closed form where there is one)")
    p.set_defaults(run=run)


def solve_point(
    method: str,
    problem: Problem,
    dt: float | None,
    scheme: Scheme,
    values,
    solver: str | None = None,
    args=None,
    steps: int | None = None,
) -> Result:
    """Solve with the named method (shared by solve and compare).

    Raises
    ------
    InputError
        If `solver` is given with the direct method (it always uses Ipopt), or (with `args`) a
        ``--tau-costate`` the direct method cannot use.
    """
    from ..methods import Indirect, method_for
    from ..pipeline import solve

    if method == "indirect":
        with quiet_stdout():
            return solve(problem, dt, scheme, values, method=Indirect(solver=solver or "newton"), steps=steps)
    if solver is not None:
        raise InputError(f"`--solver` applies to --method indirect only (direct always uses Ipopt), got {solver!r}")
    if args is not None:
        scheme = direct_scheme(args, scheme)
    with quiet_stdout():
        return solve(problem, dt, scheme, values, method=method_for(method), steps=steps)


def result_payload(result: Result, problem: Problem | None = None) -> dict[str, Any]:
    """The JSON of one solve: `ocpstab.Result.to_dict` (the closed form is already in the result).

    Kept for callers of the command layer; `problem` is not needed any more.
    """
    return result.to_dict()


def warn_exact(args: argparse.Namespace, *payloads: Mapping[str, Any]) -> None:
    """One warning line for each distinct reason a closed form was left out."""
    for reason in dict.fromkeys(p["exact_error"] for p in payloads if "exact_error" in p):
        warn(args, f"no comparison with the closed form: {reason}")


def result_line(result: Result) -> str:
    """The human line of a result: the point, the status, cost, residual, iterations, time; a failure's message."""
    weight = "" if result.control_weight is None else f"{result.control_weight}={fmt_value(result.alpha)} "
    free_T = (result.endpoint or {}).get("final_time_bounds") is not None
    horizon = f"T={fmt_value(result.t[-1])} (free) N={result.N} " if free_T else ""
    line = (
        f"{result.model} {result.method} {result.scheme.name} {weight}{horizon}"
        f"dt={fmt_value(result.dt)}: {result.status.value}, cost {fmt_value(result.cost)}, "
        f"residual {fmt_error(result.residual)}, {fmt_count(result.iterations, 'iteration')}, "
        f"{fmt_seconds(result.total_s if math.isfinite(result.total_s) else result.solve_s)}"
    )
    return line if result.success else f"{line}; {result.message}"


def run(args: argparse.Namespace) -> int:
    point = resolve_point(args, free_time=True)
    check_outputs(args)
    result = solve_point(
        args.method, point.problem, point.dt, point.scheme, point.values, args.solver, args, steps=point.steps
    )
    payload = result.to_dict()
    write_outputs(args, payload, lambda: result.plot(point.problem))
    warn_exact(args, payload)
    if args.json is None:
        say(args, result_line(result))
    return 0 if result.success else 1
