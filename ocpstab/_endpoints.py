"""The endpoint conditions of `Problem.define`, checked one by one: a partly free initial state and its cost,
terminal equality constraints (and their shorthand, fixed final states), bounds on the final state, a free
final time.

Every condition is a CasADi SX expression of the state symbols and the declared parameters, so that a sweep
varies a fixed final value or a bound with ``--set`` as it varies any other parameter.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ._define import check_free, expression
from .errors import ModelError

__all__ = ["Endpoints", "endpoints"]


@dataclass(frozen=True, eq=False)
class Endpoints:
    """The endpoint conditions of a problem, as SX expressions of the states x and the parameters p.

    Attributes
    ----------
    free_initial : tuple of int
        Indices of the states whose initial value is free (an unknown with the natural condition
        λ(0) = −∇φ₀ there); the others are fixed at x0(p).
    initial_cost : casadi.SX
        φ₀(x(0), p), scalar (zero when not given).
    psi : casadi.SX
        ψ(x(T), p), the terminal equality constraints ψ = 0, a column of n_psi ≤ nx entries
        (0 × 1 when there are none).
    psi_labels : tuple of str
        One line per constraint, for `ocpstab models` and results: ``"v(T) = vt"`` or ``"psi[0]"``.
    lbxN, ubxN : casadi.SX
        Bounds of the final state, (nx, 1), ±inf where none.
    final_time : tuple of float or None
        (T_min, T_max) of a free final time, None for a fixed horizon T.
    """

    free_initial: tuple[int, ...]
    initial_cost: ca.SX
    psi: ca.SX
    psi_labels: tuple[str, ...]
    lbxN: ca.SX
    ubxN: ca.SX
    final_time: tuple[float, float] | None

    @property
    def n_psi(self) -> int:
        """Number of terminal equality constraints."""
        return int(self.psi.numel())

    @property
    def final_bounded(self) -> bool:
        """True when some final state has a bound that is not ±∞."""
        return _any_finite(self.lbxN, self.ubxN)


def _any_finite(lo: ca.SX, hi: ca.SX) -> bool:
    return any(not (e.is_constant() and math.isinf(float(e))) for e in ca.vertsplit(ca.vertcat(lo, hi)))


def _names(value: object, argument: str, states: Sequence[str]) -> list[str]:
    if value is None:
        return []
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, Sequence) or not all(isinstance(v, str) for v in value):
        raise ModelError(f"`{argument}` must be a sequence of state names, got {value!r}")
    unknown = sorted(set(value) - set(states))
    if unknown:
        raise ModelError(f"`{argument}` names {unknown}, which are not states; states: {', '.join(states)}")
    if len(set(value)) != len(value):
        raise ModelError(f"`{argument}` names a state twice: {list(value)}")
    return list(value)


def _value(value: object, where: str, p: ca.SX, allow_inf: bool = False) -> ca.SX:
    """A number or an SX expression of the parameters, scalar."""
    if isinstance(value, ca.MX):
        raise ModelError(f"{where} must be a number or a casadi.SX expression of the parameters, got casadi.MX")
    if isinstance(value, ca.SX):
        if value.numel() != 1:
            raise ModelError(f"{where} must be a scalar, got shape {value.shape}")
        check_free(value, [p], where.strip("`"), "the declared parameters")
        return value
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ModelError(f"{where} must be a number or a parameter expression, got {value!r}")
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise ModelError(f"{where} must be finite{' or ±inf' if allow_inf else ''}, got {value!r}")
    return ca.SX(v)


def _at_defaults(expr: ca.SX, p: ca.SX, p_default: list[float]) -> np.ndarray:
    return np.asarray(ca.Function("e", [p], [expr])(p_default), dtype=float).ravel()


def endpoints(
    *,
    x: ca.SX,
    p: ca.SX,
    p_default: list[float],
    state_names: Sequence[str],
    free_initial_state: object = None,
    initial_cost: object = None,
    final_state: object = None,
    terminal_constraints: object = None,
    final_state_bounds: object = None,
    final_time: object = None,
    horizon_default: float,
) -> Endpoints:
    """Check the endpoint arguments of `Problem.define` and return them as one `Endpoints`.

    Raises
    ------
    ModelError
        Naming the argument: a name that is not a state, more terminal constraints than states, a
        constraint that depends on no final state, a fixed value outside its bounds, a bound with lo > hi or
        NaN, a final-time range with T_min > T_max or T_min ≤ 0, or a horizon outside it.
    """
    nx = x.numel()
    names = list(state_names)
    free = [names.index(n) for n in _names(free_initial_state, "free_initial_state", names)]
    phi0 = expression(0.0 if initial_cost is None else initial_cost, "initial_cost", (1, 1))
    check_free(phi0, [x, p], "initial_cost", "the states (their initial values) and declared parameters")
    if ca.depends_on(phi0, x):
        fixed = [names[i] for i in range(nx) if i not in free and ca.depends_on(phi0, x[i])]
        if fixed:
            raise ModelError(
                f"`initial_cost` depends on the initial value of {fixed}, which are fixed by `initial_state`; "
                f"declare them in `free_initial_state` or drop them from the cost"
            )

    psi_rows: list[ca.SX] = []
    labels: list[str] = []
    if final_state is not None:
        if not isinstance(final_state, Mapping):
            raise ModelError(f"`final_state` must be a mapping {{state name: value}}, got {final_state!r}")
        unknown = sorted(str(k) for k in final_state if k not in names)
        if unknown:
            raise ModelError(f"`final_state` names {unknown}, which are not states; states: {', '.join(names)}")
        for key, value in final_state.items():
            target = _value(value, f"`final_state` value of '{key}'", p)
            psi_rows.append(x[names.index(key)] - target)
            labels.append(f"{key}(T) = {target}")
    if terminal_constraints is not None:
        extra = terminal_constraints
        if isinstance(extra, (list, tuple)):
            if not extra:
                raise ModelError("`terminal_constraints` must not be empty (omit it for none)")
            extra = expression(extra, "terminal_constraints", (len(extra), 1))
        if not isinstance(extra, ca.SX):
            raise ModelError(
                "`terminal_constraints` must be a casadi.SX column ψ(x, p) (ψ = 0 at t = T), "
                f"got {type(extra).__name__}"
            )
        extra = ca.vec(extra)
        check_free(extra, [x, p], "terminal_constraints", "the states (their final values) and declared parameters")
        for i, row in enumerate(ca.vertsplit(extra)):
            if not ca.depends_on(row, x):
                raise ModelError(f"`terminal_constraints[{i}]` depends on no state: it constrains nothing at t = T")
            psi_rows.append(row)
            labels.append(f"psi[{i}]: {row} = 0")
    psi = ca.vertcat(*psi_rows) if psi_rows else ca.SX(0, 1)
    if psi.numel() > nx:
        raise ModelError(
            f"the terminal constraints (`final_state` and `terminal_constraints`) number {psi.numel()}, more than "
            f"the {nx} states: at most {nx} final conditions can hold"
        )
    if psi.numel() and ca.sprank(ca.jacobian(psi, x).sparsity()) < psi.numel():
        raise ModelError(
            "the terminal constraints are structurally dependent (their Jacobian in the final state has rank "
            f"below {psi.numel()}): a final state fixed twice, or a constraint that repeats another"
        )

    lo = [ca.SX(-math.inf)] * nx
    hi = [ca.SX(math.inf)] * nx
    if final_state_bounds is not None:
        if not isinstance(final_state_bounds, Mapping):
            raise ModelError(
                f"`final_state_bounds` must be a mapping {{state name: (lo, hi)}}, got {final_state_bounds!r}"
            )
        unknown = sorted(str(k) for k in final_state_bounds if k not in names)
        if unknown:
            raise ModelError(f"`final_state_bounds` names {unknown}, which are not states; states: {', '.join(names)}")
        for key, pair in final_state_bounds.items():
            if not (isinstance(pair, Sequence) and not isinstance(pair, (str, bytes)) and len(pair) == 2):
                raise ModelError(f"`final_state_bounds` of '{key}' must be a pair (lo, hi), got {pair!r}")
            i = names.index(key)
            lo[i] = _value(pair[0], f"`final_state_bounds` lower bound of '{key}'", p, allow_inf=True)
            hi[i] = _value(pair[1], f"`final_state_bounds` upper bound of '{key}'", p, allow_inf=True)
    lbxN, ubxN = ca.vertcat(*lo), ca.vertcat(*hi)
    lb, ub = _at_defaults(lbxN, p, p_default), _at_defaults(ubxN, p, p_default)
    for i, name in enumerate(names):
        if lb[i] > ub[i]:
            raise ModelError(f"`final_state_bounds` of '{name}': lower {lb[i]:g} > upper {ub[i]:g} at the defaults")
        if lb[i] == math.inf or ub[i] == -math.inf:
            raise ModelError(f"`final_state_bounds` of '{name}' leave no admissible value")
    if final_state is not None and final_state_bounds is not None:
        for key in set(final_state) & set(final_state_bounds):
            i = names.index(key)
            v = float(_at_defaults(_value(final_state[key], "", p), p, p_default)[0])
            if not lb[i] <= v <= ub[i]:
                raise ModelError(
                    f"`final_state` fixes '{key}' at {v:g}, outside its `final_state_bounds` [{lb[i]:g}, {ub[i]:g}]"
                )

    times = None
    if final_time is not None:
        if not (isinstance(final_time, Sequence) and not isinstance(final_time, (str, bytes)) and len(final_time) == 2):
            raise ModelError(f"`final_time` must be a pair (T_min, T_max) of a free final time, got {final_time!r}")
        try:
            if any(isinstance(v, bool) for v in final_time):
                raise TypeError
            t_min, t_max = (float(v) for v in final_time)
        except (TypeError, ValueError):
            raise ModelError(f"`final_time` must be two numbers (T_min, T_max), got {final_time!r}") from None
        if math.isnan(t_min) or math.isnan(t_max) or not 0.0 < t_min <= t_max or math.isinf(t_min):
            raise ModelError(
                f"`final_time` must satisfy 0 < T_min ≤ T_max (T_max may be inf), got ({t_min:g}, {t_max:g})"
            )
        if not t_min <= horizon_default <= t_max:
            raise ModelError(
                f"the horizon T = {horizon_default:g} (the free final time's initial guess) must lie in `final_time` "
                f"[{t_min:g}, {t_max:g}]"
            )
        times = (t_min, t_max)
    return Endpoints(tuple(free), phi0, psi, tuple(labels), lbxN, ubxN, times)
