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
from typing import Any

import casadi as ca
import numpy as np

from ._define import check_free, expression
from ._format import json_bounds, json_float, json_optional_array
from .errors import InputError, ModelError

__all__ = [
    "ENDPOINT_KEYS",
    "EndpointViews",
    "Endpoints",
    "direct_endpoint",
    "endpoint_from_dict",
    "endpoints",
    "result_endpoint",
]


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


class EndpointViews:
    """The endpoint conditions of a `ocpstab.Problem` as it reads them (a base of the Problem class)."""

    @property
    def free_time(self) -> bool:
        """True when the final time T is an unknown in `final_time` (T_min, T_max)."""
        return self.ends is not None and self.ends.final_time is not None

    @property
    def final_time(self) -> tuple[float, float] | None:
        """(T_min, T_max) of a free final time, None for a fixed horizon."""
        return None if self.ends is None else self.ends.final_time

    @property
    def n_terminal(self) -> int:
        """Number of terminal equality constraints ψ(x(T), p) = 0."""
        return 0 if self.ends is None else self.ends.n_psi

    @property
    def free_initial(self) -> tuple[int, ...]:
        """Indices of the states whose initial value is free."""
        return () if self.ends is None else self.ends.free_initial

    @property
    def final_bounded(self) -> bool:
        """True when some final state has a finite bound."""
        return self.ends is not None and self.ends.final_bounded

    @property
    def has_endpoint_conditions(self) -> bool:
        """True when the problem has any endpoint condition beyond x(0) = x0(p) and a free x(T) at a fixed T."""
        return bool(self.n_terminal or self.free_initial or self.final_bounded or self.free_time)

    def final_state_bounds(self, values: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """Numeric (lower, upper) bounds of the final state at parameter values `values`, each (nx,).

        Raises
        ------
        InputError
            When a bound is NaN or a lower bound exceeds its upper bound at these values.
        """
        lb, ub = (
            np.asarray(v, dtype=float).ravel() for v in self.functions["final_bounds"](self.parameter_vector(values))
        )
        for i, name in enumerate(self.state_names):
            if math.isnan(lb[i]) or math.isnan(ub[i]):
                raise InputError(f"`final_state_bounds` of state '{name}' are NaN at these parameter values")
            if lb[i] > ub[i]:
                raise InputError(
                    f"`final_state_bounds` of state '{name}': lower {lb[i]:g} > upper {ub[i]:g} "
                    "at these parameter values"
                )
        return lb, ub


#: Keys `Result.endpoint` may hold, written by `Result.to_dict` after ``stages``.
ENDPOINT_KEYS = (
    "terminal_constraints", "terminal_multipliers", "free_initial_state", "final_state_bounds",
    "final_bound_multipliers", "T", "final_time_bounds", "time_multiplier",
)  # fmt: skip


def endpoint_from_dict(data: Mapping[str, Any]) -> dict[str, Any] | None:
    """`Result.endpoint` from the keys of a serialised result (None when it has none of them)."""
    if not any(k in data for k in ENDPOINT_KEYS):
        return None
    out: dict[str, Any] = {}
    for key in ENDPOINT_KEYS:
        if key not in data:
            continue
        value = data[key]
        if key in ("terminal_multipliers", "final_bound_multipliers"):
            out[key] = json_optional_array(value)
        elif key == "final_time_bounds":  # an unbounded T_max is written as null
            out[key] = (
                None
                if value is None
                else np.array([json_float(value[0]), math.inf if value[1] is None else json_float(value[1])])
            )
        elif key == "final_state_bounds":
            out[key] = None if value is None else dict(zip(("lower", "upper"), json_bounds(value)))
        elif key in ("T", "time_multiplier"):
            out[key] = None if value is None else json_float(value)
        else:
            out[key] = None if value is None else [str(v) for v in value]
    return out


def result_endpoint(problem: Any, values: Mapping[str, float], got: Mapping[str, Any] | None) -> dict[str, Any] | None:
    """`Result.endpoint`: the endpoint conditions in force and their multipliers (see `ocpstab.Result`)."""
    if not problem.has_endpoint_conditions:
        return None
    got = got or {}
    ends = problem.ends
    endpoint: dict[str, Any] = {}
    if problem.n_terminal:
        endpoint["terminal_constraints"] = list(ends.psi_labels)
        nu = got.get("terminal_multipliers")
        endpoint["terminal_multipliers"] = np.full(problem.n_terminal, np.nan) if nu is None else np.asarray(nu)
    if problem.free_initial:
        endpoint["free_initial_state"] = [problem.state_names[i] for i in problem.free_initial]
    if problem.final_bounded:
        lo, hi = problem.final_state_bounds(values)
        endpoint["final_state_bounds"] = {"lower": lo, "upper": hi}
        mult = got.get("final_bound_multipliers")
        endpoint["final_bound_multipliers"] = np.full(problem.nx, np.nan) if mult is None else np.asarray(mult)
    endpoint["T"] = float(values["T"])
    if problem.free_time:
        endpoint["final_time_bounds"] = np.array(problem.final_time, dtype=float)
        endpoint["time_multiplier"] = got.get("time_multiplier", math.nan)
    return endpoint


def direct_endpoint(problem: Any, last: int, w: np.ndarray, lam_g: np.ndarray, lam_x: np.ndarray) -> dict | None:
    """The endpoint outputs of a direct solve (`ocpstab.methods.base.Outcome.endpoint`), None without conditions.

    ν = λ_g of the ψ rows (the last ones); the final state's bound multipliers λ_x[x_N] (`last` the index of x_N
    in w); T the last decision variable and its bound multiplier λ_x[T] = −∂ℒ/∂T.
    """
    if not problem.has_endpoint_conditions:
        return None
    npsi = problem.n_terminal
    out: dict[str, Any] = {
        "terminal_multipliers": lam_g[lam_g.size - npsi :].copy(),
        "final_time": float(w[-1]) if problem.free_time else None,
    }
    if problem.final_bounded:
        out["final_bound_multipliers"] = lam_x[last : last + problem.nx].copy()
    if problem.free_time:
        out["time_multiplier"] = float(lam_x[-1])
    return out
