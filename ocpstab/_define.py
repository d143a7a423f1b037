"""The parts of `Problem.define` checked one by one: symbols, expressions and their free symbols, control bounds."""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence

import casadi as ca
import numpy as np

from .errors import InputError, ModelError

__all__ = ["check_bound_values", "check_free", "column_of_symbols", "control_bounds", "expression"]


def column_of_symbols(value: object, argument: str) -> ca.SX:
    if not isinstance(value, ca.SX):
        raise ModelError(f"`{argument}` must be a casadi.SX column of symbols, got {type(value).__name__}")
    if value.numel() == 0:
        raise ModelError(f"`{argument}` must have at least one element")
    col = ca.vec(value)
    if not col.is_valid_input():
        raise ModelError(f"`{argument}` must consist of purely symbolic elements (casadi.SX.sym)")
    return col


def expression(value: object, argument: str, shape: tuple[int, int]) -> ca.SX:
    if isinstance(value, ca.MX):
        raise ModelError(f"`{argument}` must be a casadi.SX expression, got casadi.MX")
    if isinstance(value, (list, tuple)) and any(isinstance(v, ca.SX) for v in value):
        if any(isinstance(v, ca.MX) for v in value):
            raise ModelError(f"`{argument}` must be made of casadi.SX expressions, got casadi.MX")
        try:  # a list of scalar expressions, e.g. [v, -k * x + u]: stack it as a column
            value = ca.vertcat(*[v if isinstance(v, ca.SX) else ca.SX(float(v)) for v in value])
        except (TypeError, ValueError, RuntimeError):
            raise ModelError(f"`{argument}` must be a list of scalar expressions or numbers") from None
    try:
        expr = value if isinstance(value, ca.SX) else ca.SX(np.asarray(value, dtype=float))
    except (TypeError, ValueError, NotImplementedError):
        raise ModelError(
            f"`{argument}` must be a casadi.SX expression of shape {shape}, got {type(value).__name__}"
        ) from None
    if expr.shape == (shape[1], shape[0]) and shape[1] == 1:
        expr = expr.T
    if expr.shape != shape:
        raise ModelError(f"`{argument}` must have shape {shape}, got {expr.shape}")
    return expr


def check_free(expr: ca.SX, allowed: Sequence[ca.SX], argument: str, allowed_text: str) -> None:
    try:
        ca.Function("check", list(allowed), [expr])
    except RuntimeError:
        free = [str(s) for s in ca.symvar(expr)]
        known = {str(s) for a in allowed for s in ca.symvar(a)}
        unknown = sorted(set(free) - known)
        raise ModelError(
            f"`{argument}` depends on undeclared symbols {unknown}; it may use only {allowed_text}"
        ) from None


def check_bound_symbols(value: ca.SX, p: ca.SX, where: str, declared: Mapping[str, ca.SX]) -> None:
    """A bound may use the parameters only; a state or a control in it is named as such, not as undeclared."""
    used = {str(s) for s in ca.symvar(value)} - {str(s) for s in ca.symvar(p)}
    for kind, symbols in declared.items():
        hit = sorted(used & {str(s) for s in ca.symvar(symbols)})
        if hit:
            raise ModelError(
                f"`control_bounds` {where} depends on the {kind}(s) {hit}: control bounds may depend only on the "
                "parameters (numbers or parameter expressions, which --set and sweeps reach; for a bound the states "
                "and controls are undeclared symbols); a bound that depends on the state is a path constraint, "
                "which control_bounds does not express"
            )
    check_free(value, [p], f"control_bounds {where}", "the declared parameters")


def _bound_expression(value: object, where: str, p: ca.SX, declared: Mapping[str, ca.SX]) -> ca.SX:
    if isinstance(value, ca.MX):
        raise ModelError(f"`control_bounds` {where} must be a number or a casadi.SX expression, got casadi.MX")
    if isinstance(value, ca.SX):
        if value.numel() != 1:
            raise ModelError(f"`control_bounds` {where} must be a scalar, got shape {value.shape}")
        check_bound_symbols(value, p, where, declared)
        return value
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ModelError(
            f"`control_bounds` {where} must be a number (±inf allowed) or a parameter expression, got {value!r}"
        )
    if math.isnan(float(value)):
        raise ModelError(f"`control_bounds` {where} must not be NaN")
    return ca.SX(float(value))


def control_bounds(
    spec: object, u: ca.SX, p: ca.SX, p_default: list[float], x: ca.SX | None = None
) -> tuple[ca.SX, ca.SX]:
    """Lower and upper bound columns (nu, 1) of the controls from a problem's `control_bounds` (of p only)."""
    declared = {"control": u} if x is None else {"state": x, "control": u}
    names = [str(s) for s in ca.vertsplit(u)]
    nu = len(names)
    lo = [ca.SX(-math.inf)] * nu
    hi = [ca.SX(math.inf)] * nu
    if spec is None:
        return ca.vertcat(*lo), ca.vertcat(*hi)
    if isinstance(spec, Mapping):
        unknown = sorted(str(k) for k in spec if k not in names)
        if unknown:
            raise ModelError(f"`control_bounds` names {unknown}, which are not controls; controls: {', '.join(names)}")
        pairs = [(names.index(k), v) for k, v in spec.items()]
    elif isinstance(spec, Sequence) and not isinstance(spec, (str, bytes)):
        if len(spec) != nu:
            raise ModelError(f"`control_bounds` must have one (lo, hi) pair per control ({nu}), got {len(spec)}")
        pairs = list(enumerate(spec))
    else:
        raise ModelError(
            f"`control_bounds` must be a mapping {{control: (lo, hi)}} or a sequence of pairs, got {spec!r}"
        )
    for i, pair in pairs:
        if not (isinstance(pair, Sequence) and not isinstance(pair, (str, bytes)) and len(pair) == 2):
            raise ModelError(f"`control_bounds` of control '{names[i]}' must be a pair (lo, hi), got {pair!r}")
        lo[i] = _bound_expression(pair[0], f"lower bound of '{names[i]}'", p, declared)
        hi[i] = _bound_expression(pair[1], f"upper bound of '{names[i]}'", p, declared)
    lbu, ubu = ca.vertcat(*lo), ca.vertcat(*hi)
    lb, ub = (np.asarray(v, dtype=float).ravel() for v in ca.Function("b", [p], [lbu, ubu])(p_default))
    try:
        check_bound_values(lb, ub, tuple(names), "at the default parameters")
    except InputError as exc:
        raise ModelError(str(exc)) from None
    return lbu, ubu


def check_bound_values(lb: np.ndarray, ub: np.ndarray, names: Sequence[str], where: str) -> None:
    for i, name in enumerate(names):
        if math.isnan(lb[i]) or math.isnan(ub[i]):
            raise InputError(f"`control_bounds` of control '{name}' are NaN {where}")
        if lb[i] > ub[i]:
            raise InputError(f"`control_bounds` of control '{name}': lower {lb[i]:g} > upper {ub[i]:g} {where}")
        if lb[i] == math.inf or ub[i] == -math.inf:
            raise InputError(f"`control_bounds` of control '{name}' leave no admissible value {where}")
