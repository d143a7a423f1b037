"""``ocpstab compare``: indirect and direct solutions of one problem, side by side."""

from __future__ import annotations

import argparse

from .._format import fmt_error, fmt_value
from ._common import (
    add_json_argument,
    add_model_argument,
    add_plot_argument,
    add_point_arguments,
    check_outputs,
    quiet_stdout,
    resolve_point,
    say,
    warn,
    write_outputs,
)
from .solve import warn_exact


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "compare",
        help="solve one discretised OCP indirectly and directly and compare",
        description="Solve one discretised OCP with the indirect tau-scheme (rootfinder) and the direct one (Ipopt) "
        "and report the max differences of x, u, lam and the cost. --tau-costate applies to the indirect "
        "solve (the direct one pairs the costates at 1 - tau). Exit status 0 when the direct solve "
        "succeeded (the indirect status is reported: at small alpha it may fail or oscillate, which is what "
        "the comparison shows), 1 when the direct solve failed.",
    )
    add_model_argument(p)
    add_point_arguments(p)
    add_json_argument(p, "indirect, direct and diff")
    add_plot_argument(p, "both solutions (and the closed form where there is one)")
    p.add_argument(
        "--cross-start",
        action="store_true",
        help="when the methods find different solutions, solve each again from the other's solution and keep "
        "the lower cost of each (a local optimum of one is replaced by the better one the other found)",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..compare import compare, oscillation_text

    point = resolve_point(args)
    check_outputs(args)
    with quiet_stdout():
        c = compare(point.problem, point.dt, point.scheme, point.values, cross_start=args.cross_start)
    document = c.to_dict()
    write_outputs(args, document, lambda: c.plot(point.problem))
    warn_exact(args, document["indirect"], document["direct"])
    if args.json is None:
        for r in (c.indirect, c.direct):
            line = (
                f"{r.model} {r.method} {r.scheme.name} alpha={fmt_value(r.alpha)} dt={fmt_value(r.dt)}: "
                f"{r.status.value}, cost {fmt_value(r.cost)}, oscillation {oscillation_text(c.oscillation[r.method])}"
            )
            say(args, line if r.success else f"{line}; {r.message}")
        diff = ", ".join(f"{k} {fmt_error(v)}" for k, v in c.diff.items())
        say(args, f"max |indirect - direct|: {diff}")
    if c.agreement.get("distinct"):
        advice = "" if args.cross_start else "; --cross-start solves each method again from the other's solution"
        note = f"{c.agreement['message']}{advice}"
        say(args, f"note: {note}") if args.json is None else warn(args, note)
    return 0 if c.direct.success else 1
