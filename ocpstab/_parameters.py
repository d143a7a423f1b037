"""The parameters of `Problem.define` (named scalar symbols with defaults, checked one by one), the paper's
quadratic cost, and the check of a time step."""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ._format import fmt_value
from .errors import InputError, ModelError

__all__ = [
    "MAX_STEPS",
    "Parameter",
    "check_default",
    "check_dt",
    "grid",
    "nearest_steps",
    "parse_parameters",
    "quadratic_cost",
]

#: Largest number of steps N = T/Δt a transcription accepts.
MAX_STEPS = 10_000_000


@dataclass(frozen=True)
class Parameter:
    """A named model parameter with its default value.

    Parameters
    ----------
    name : str
        Name used by ``--set NAME=VALUE`` and in results.
    default : float
        Value used when the caller gives none.
    description : str
        What the parameter means, shown by ``ocpstab models``.
    positive : bool
        If true, values ≤ 0 are rejected.
    """

    name: str
    default: float
    description: str = ""
    positive: bool = False

    def check(self, value: object, model: str) -> float:
        """Validate one value of this parameter and return it as a float."""
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise InputError(f"parameter `{self.name}` of model '{model}' must be a real number, got {value!r}")
        v = float(value)
        if not math.isfinite(v):
            raise InputError(f"parameter `{self.name}` of model '{model}' must be finite, got {value!r}")
        if self.positive and v <= 0.0:
            raise InputError(f"parameter `{self.name}` of model '{model}' must be > 0, got {v:g}")
        return v


def parse_parameters(parameters: object, name: str) -> tuple[list[ca.SX], list[Parameter]]:
    """The symbols and `Parameter` records of `Problem.define`'s ``parameters`` (each default checked)."""
    symbols: list[ca.SX] = []
    params: list[Parameter] = []
    if isinstance(parameters, (str, bytes)) or not isinstance(parameters, Sequence):
        raise ModelError("`parameters` must be a sequence of (symbol, default[, description]) tuples")
    for i, entry in enumerate(parameters):
        if isinstance(entry, tuple) and 2 <= len(entry) <= 4 and isinstance(entry[0], ca.SX):
            sym = entry[0]
            if not (sym.numel() == 1 and sym.is_valid_input()):
                raise ModelError(f"`parameters[{i}]`: the symbol must be one scalar casadi.SX.sym")
            pname = sym.name()
            rest = entry[1:]
            try:
                if isinstance(rest[0], bool):
                    raise TypeError
                default = float(rest[0])
            except (TypeError, ValueError):
                raise ModelError(f"`parameters[{i}]` ({pname}): default must be a number, got {rest[0]!r}") from None
            desc = str(rest[1]) if len(rest) > 1 else ""
            positive = bool(rest[2]) if len(rest) > 2 else False
            par = Parameter(pname, default, desc, positive)
        else:
            raise ModelError(
                f"`parameters[{i}]` must be a tuple (casadi.SX.sym symbol, default[, description"
                f"[, positive]]), got {entry!r}"
            )
        check_default(par, name)
        symbols.append(sym)
        params.append(par)
    return symbols, params


def check_default(par: Parameter, model: str) -> None:
    """Raise ModelError when the default of `par` is not a valid value of it."""
    try:
        par.check(par.default, model)
    except InputError as exc:
        raise ModelError(f"default of {exc}") from None


def quadratic_cost(x: ca.SX, u: ca.SX, R: Any, Q: Any, x_target: Any, alpha: ca.SX | float) -> ca.SX:
    """The running cost of the paper's Eq. 2: ½ (x − x_t)ᵀ R (x − x_t) + α/2 uᵀ Q u.

    Parameters
    ----------
    x, u : casadi.SX
        State and control symbols (column vectors).
    R, Q : array_like
        Output and input weight matrices, shapes (nx, nx) and (nu, nu).
    x_target : array_like or casadi.SX
        Target state x_t, shape (nx,).
    alpha : casadi.SX or float
        Control weight α.
    """
    R = ca.DM(R) if not isinstance(R, (ca.SX, ca.MX)) else R
    Q = ca.DM(Q) if not isinstance(Q, (ca.SX, ca.MX)) else Q
    if R.shape != (x.numel(), x.numel()):
        raise ModelError(f"`R` must have shape ({x.numel()}, {x.numel()}), got {R.shape}")
    if Q.shape != (u.numel(), u.numel()):
        raise ModelError(f"`Q` must have shape ({u.numel()}, {u.numel()}), got {Q.shape}")
    e = x - ca.vec(ca.SX(x_target) if not isinstance(x_target, ca.SX) else x_target)
    return 0.5 * ca.mtimes([e.T, R, e]) + 0.5 * alpha * ca.mtimes([u.T, Q, u])


def nearest_steps(T: float, ratio: float) -> str:
    """The time steps T/N nearest to T/ratio, as ``"0.3030303030 (N = 33) or 0.2941176471 (N = 34)"``.

    Each is written with 10 significant digits, which divide T to within 5e-10 relative (inside
    the 1e-9 `Problem.steps` accepts), so it can be given back as it is printed.
    """
    counts = sorted({max(1, math.floor(ratio)), max(1, math.ceil(ratio))})
    return " or ".join(f"{fmt_value(T / n)} (N = {n})" for n in counts)


def check_dt(dt: object) -> float:
    """Validate a time step Δt > 0 and return it as a float."""
    if isinstance(dt, bool) or not isinstance(dt, numbers.Real):
        raise InputError(f"`dt` must be a positive number, got {dt!r}")
    value = float(dt)
    if not math.isfinite(value) or value <= 0.0:
        raise InputError(f"`dt` must be a positive finite number, got {dt!r}")
    return value


def grid(problem: Any, values: Mapping[str, float], dt: float | None, steps: int | None) -> tuple[int, float]:
    """(N, Δt) of a solve from `dt` or `steps` (validated; Δt snapped to T/N, T the horizon or its guess).

    Raises
    ------
    InputError
        When both or neither are given, when a problem with a free final time is given `dt`, or
        when either is invalid.
    """
    if steps is not None:
        if dt is not None:
            raise InputError("give either `dt` (--dt) or `steps` (--steps), not both")
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or not 1 <= steps <= MAX_STEPS:
            raise InputError(f"`steps` (--steps) must be an integer N ≥ 1 (at most {MAX_STEPS:.0e}), got {steps!r}")
        return int(steps), float(values["T"]) / int(steps)
    if problem.free_time:
        lo, hi = problem.final_time
        raise InputError(
            f"model '{problem.name}' has a free final time T in [{lo:g}, {hi:g}]: its step Δt = T/N is an "
            f"unknown, so give the number of steps `steps` (--steps N) instead of `dt` (--dt)"
            if dt is not None
            else f"model '{problem.name}' has a free final time: give the number of steps `steps` (--steps N)"
        )
    if dt is None:
        raise InputError("give the time step `dt` (--dt) or the number of steps `steps` (--steps)")
    N = problem.steps(values, dt)
    return N, values["T"] / N  # accepted to 1e-9 relative; snapped so that t_N = T exactly
