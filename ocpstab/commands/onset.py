"""``ocpstab onset``: the observed oscillation onset in α (bisection) against the theory."""

from __future__ import annotations

import argparse
import math

from .._format import fmt_value, fmt_values
from .._io import render_json, write_files
from ..errors import InputError
from ._common import (
    METHODS,
    add_json_argument,
    add_method_argument,
    add_model_argument,
    add_point_arguments,
    check_outputs,
    direct_scheme,
    finite_float,
    quiet_stdout,
    resolve_point,
    say,
)

__all__ = ["METHODS", "parse_alpha_range", "register", "run"]


def parse_alpha_range(text: str) -> tuple[float, float]:
    """Parse ``LO:HI`` with 0 < LO < HI.

    Raises
    ------
    InputError
        Naming ``--alpha-range`` and what was expected.
    """
    lo_text, sep, hi_text = text.partition(":")
    try:
        lo, hi = float(lo_text), float(hi_text)
    except ValueError:
        raise InputError(f"`--alpha-range` expects LO:HI with two numbers, got {text!r}") from None
    if not sep or not (math.isfinite(lo) and math.isfinite(hi)) or not 0 < lo < hi:
        raise InputError(f"`--alpha-range` expects LO:HI with 0 < LO < HI, got {text!r}")
    return lo, hi


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "onset",
        help="observed oscillation onset in alpha (bisection) against the theory",
        description="Scan alpha down, then bisect in log alpha, for the alpha below which the oscillation "
        "index calls the computed solution oscillatory; report it beside the transfer matrix's onset.",
    )
    add_model_argument(p)
    add_method_argument(p)
    add_point_arguments(p, alpha=False)
    p.add_argument(
        "--alpha-range",
        default="1e-6:10",
        metavar="LO:HI",
        help="the alpha interval searched, 0 < LO < HI (default: %(default)s)",
    )
    p.add_argument(
        "--parameter",
        default=None,
        metavar="NAME",
        help="the parameter searched instead of the control weight: any parameter of the model but T, positive "
        "over --alpha-range (default: the model's control weight, alpha)",
    )
    p.add_argument(
        "--rtol",
        type=finite_float,
        default=1e-3,
        help="relative width hi/lo - 1 of the final bracket (default: %(default)s)",
    )
    add_json_argument(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..oscillation import observed_onset

    point = resolve_point(args, swept={args.parameter or "alpha": "--alpha-range LO:HI"}, free_time=True)
    check_outputs(args)
    lo, hi = parse_alpha_range(args.alpha_range)
    scheme = direct_scheme(args, point.scheme) if args.method == "direct" else point.scheme
    with quiet_stdout():
        onset = observed_onset(
            point.problem,
            point.dt,
            method=args.method,
            scheme=scheme,
            params=point.values,
            alpha_range=(lo, hi),
            rtol=args.rtol,
            parameter=args.parameter,
            steps=point.steps if point.problem.free_time else None,
        )
    params = {k: v for k, v in point.values.items() if k != onset.parameter}
    payload = {"model": point.problem.name, **onset.to_dict(), "params": params}
    if args.json is not None:
        write_files([(args.json, render_json(payload), "--json")])
    else:
        say(
            args,
            f"{point.problem.name} {args.method} {scheme.name} dt={fmt_value(onset.dt)}: observed onset "
            f"{'' if onset.parameter == 'alpha' else f'in {onset.parameter} '}"
            f"{fmt_value(onset.observed_alpha)}, theory {fmt_value(onset.theory_alpha)}, "
            f"bracket {fmt_values(onset.bracket)} ({onset.note})",
        )
    return 0
