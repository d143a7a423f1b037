"""``ocpstab stability``: eigenvalues, spectral radius, oscillation and dichotomy at one point."""

from __future__ import annotations

import argparse
import warnings
from typing import Any

from .._format import fmt_complex, fmt_flag, fmt_value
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
    extreme_input,
    quiet_stdout,
    resolve_point,
    say,
)

__all__ = ["METHODS", "register", "run", "stability_line", "stability_payload"]


#: Eigenvalues printed on the summary line (the largest by modulus).
SHOWN = 8


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "stability",
        help="linear stability of the discrete Hamiltonian system at one point",
        description="Transfer-matrix eigenvalues, spectral radius, oscillation and dichotomy at one point. "
        "A linear-quadratic model is analysed at the parameter point; a nonlinear one is solved there "
        "(indirectly) and linearised around the solution step by step. The direct method is analysed "
        "through its partitioned pairing Scheme(tau, 1 - tau). The toolkit warns on the dichotomy.",
    )
    add_model_argument(p)
    add_point_arguments(p)
    add_method_argument(p)
    add_json_argument(p, "the analysis")
    p.set_defaults(run=run)


def stability_payload(problem, values, scheme, dt: float, method: str) -> tuple[dict[str, Any], bool]:
    """The JSON of ``ocpstab stability`` and whether the analysis could be made."""
    from ..methods import method_for
    from ..pipeline import solve_indirect
    from ..stability import analyse, analyse_result, theoretical_onset

    analysed = method_for(method).pairing(scheme)
    if method == "direct" and not problem.control_regular:
        problem.require_regular_control(
            f"stability --method direct analyses the indirect scheme the direct solution satisfies (its pairing "
            f"{analysed.name}); the indirect method"
        )
    head = {"model": problem.name, "method": method, "scheme": analysed, "warns_on": "dichotomy_preserved"}
    if problem.is_linear_quadratic:
        rep = analyse(problem, dt, analysed, values)
        onset = theoretical_onset(problem, dt, analysed, values)
        out = {**head, **rep.to_dict(), "alpha_threshold": onset.alpha, "alpha_threshold_kind": onset.kind}
        out["linearised"] = False
        return out, True
    result = solve_indirect(problem, dt, analysed, values)
    solve = {"success": result.success, "status": result.status.value, "message": result.message}
    if not result.success and result.status.value != "dichotomy_lost":
        return {**head, "linearised": True, "solve": solve, "alpha_threshold": None}, False
    step = analyse_result(problem, result)
    out = {**head, **step.to_dict(), "alpha_threshold": None, "linearised": True, "solve": solve}
    out["params"] = dict(values)
    return out, True


#: numpy's warnings of a floating-point overflow, invalid operation or division by zero.
_FLOATING_POINT = ("overflow", "invalid value", "divide by zero", "underflow")


def _checked(args: argparse.Namespace, compute):
    """Run `compute()`; refuse its result if floating point broke down in it (the numbers would be made up)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        payload, ok = compute()
    broke = [
        w
        for w in caught
        if issubclass(w.category, RuntimeWarning) and any(k in str(w.message) for k in _FLOATING_POINT)
    ]
    if ok and broke:
        culprit = extreme_input(args)
        hint = (
            f"the most extreme is {culprit}: give values of moderate size"
            if culprit
            else "the inputs --alpha, --dt and --set"
        )
        raise InputError(f"the analysis cannot be made in floating point at these inputs ({broke[0].message}); {hint}")
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return payload, ok


def stability_line(payload: dict[str, Any], method: str, alpha: float, dt: float) -> str:
    """The human line of ``ocpstab stability``."""
    values = payload["eigenvalues"]
    eig = ", ".join(fmt_complex(pair) for pair in values[:SHOWN])
    if len(values) > SHOWN:  # a discretised PDE has thousands: the largest few, the rest in --json
        eig += f", … ({len(values)} in all, by decreasing modulus; --json has every one)"
    return (
        f"{payload['model']} {method} {payload['scheme'].name} alpha={fmt_value(alpha)} dt={fmt_value(dt)}: "
        f"eigenvalues [{eig}], spectral radius {fmt_value(payload['spectral_radius'])}, "
        f"{fmt_flag(payload['oscillatory'], 'oscillatory', 'not oscillatory')}, "
        f"{fmt_flag(payload['dichotomy_preserved'], 'dichotomy preserved', 'dichotomy lost')}, "
        f"alpha_threshold {fmt_value(payload['alpha_threshold'])}"
    )


def run(args: argparse.Namespace) -> int:
    point = resolve_point(args)
    check_outputs(args)
    scheme = direct_scheme(args, point.scheme) if args.method == "direct" else point.scheme
    with quiet_stdout():
        payload, ok = _checked(
            args, lambda: stability_payload(point.problem, point.values, scheme, point.dt, args.method)
        )
    if args.json is not None:
        write_files([(args.json, render_json(payload), "--json")])
    elif not ok:
        say(args, f"{point.problem.name}: the solve to linearise around failed: {payload['solve']['message']}")
    else:
        weight = point.problem.control_weight
        say(args, stability_line(payload, args.method, point.values.get(weight, float("nan")), point.dt))
    return 0 if ok else 1
