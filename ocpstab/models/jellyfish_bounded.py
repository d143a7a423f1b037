"""The jellyfish with a thrust bound |u| ≤ u_max, and its continuous solution.

m v̇ = −b v + u − m a, v(0) = v_o, |u| ≤ u_max; minimise ∫₀ᵀ ½ (v − v_t)² + α/2 u² dt.

At small α the unbounded optimum starts with a large push (u(0) ≈ 200 at α = 1e-2), so the bound
is active on an initial arc [0, t_s]; after it the control is free.  The arc is at +u_max when the
target is above the velocity the jellyfish keeps, at −u_max when below it (v_t = −20, or v_o = 30).
"""

from __future__ import annotations

from collections.abc import Mapping

import casadi as ca
import numpy as np

from ..errors import InputError
from ..problem import Problem
from .jellyfish import jellyfish_exact

__all__ = ["jellyfish_bounded", "jellyfish_bounded_exact", "saturated_arc", "switching_time"]


def _saturated_velocity(t: np.ndarray, values: Mapping[str, float], sign: float = 1.0) -> np.ndarray:
    """v on the saturated arc u = σ u_max (σ = `sign`): v̇ = −β v + (σ u_max/m − a), v(0) = v_o."""
    m, b, a, vo, umax = values["m"], values["b"], values["a"], values["vo"], values["u_max"]
    beta = b / m
    v_inf = (sign * umax - a * m) / b
    return v_inf + (vo - v_inf) * np.exp(-beta * t)


def _free_start_control(ts: float, values: Mapping[str, float], sign: float = 1.0) -> float:
    """u at the start of the free arc [t_s, T] entered with v(t_s) from the saturated arc at σ u_max."""
    free = {**values, "vo": float(_saturated_velocity(np.asarray(ts), values, sign)), "T": values["T"] - ts}
    return float(jellyfish_exact(np.zeros(1), free)["u"][0, 0])


def saturated_arc(values: Mapping[str, float]) -> tuple[float, float]:
    """The initial saturated arc: its end t_s (0 when the bound is never active) and its side σ = ±1.

    σ is the sign of the unbounded optimum's first control: +1 when it pushes beyond +u_max (v_t above the
    velocity the jellyfish would keep), −1 beyond −u_max (v_t below it, e.g. v_t = −20, or v_o = 30).  The
    control is continuous at t_s (H is strictly convex in u), so t_s solves the scalar equation
    u_free(t_s) = σ u_max, u_free the unbounded optimum on [t_s, T] entered with the saturated arc's
    v(t_s).  It is found by bisection on [0, T] to machine precision.

    Raises
    ------
    InputError
        When b ≤ 0 (the closed form assumes drag), or the optimum is not of this one-arc form.
    """
    if values["b"] <= 0:
        raise InputError("the bounded jellyfish's closed form needs drag b > 0")
    T, umax = values["T"], values["u_max"]
    first = _free_start_control(0.0, values)
    if abs(first) <= umax:
        return 0.0, 1.0
    sign = 1.0 if first > 0 else -1.0
    g = lambda ts: sign * _free_start_control(ts, values, sign) - umax  # noqa: E731
    lo, hi = 0.0, T * (1 - 1e-12)
    if g(hi) > 0.0:
        raise InputError("the bounded jellyfish's closed form covers one initial saturated arc; here u_max binds to T")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if g(mid) > 0.0:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 4 * np.finfo(float).eps * max(1.0, hi):
            break
    return 0.5 * (lo + hi), sign


def switching_time(values: Mapping[str, float]) -> float:
    """The end t_s of the initial saturated arc, at +u_max or −u_max (0 when the bound is never active).

    See `saturated_arc`, which gives the arc's side too.

    Raises
    ------
    InputError
        When b ≤ 0 (the closed form assumes drag), or the optimum is not of this one-arc form.
    """
    return saturated_arc(values)[0]


def jellyfish_bounded_exact(t: np.ndarray, values: Mapping[str, float]) -> dict[str, np.ndarray]:
    """The continuous optimal v, λ, u of the bounded jellyfish: a saturated arc, then the free one.

    Parameters
    ----------
    t : array_like
        Times in [0, T].
    values : mapping
        m, b, a, vo, vt, T, alpha, u_max.

    Returns
    -------
    dict
        ``x``, ``lam``, ``u``, each (len(t), 1).

    Notes
    -----
    With β = b/m and σ = ±1 the side of the saturated arc (`saturated_arc`).  On [0, t_s]: u = σ u_max,
    v = v_∞ + (v_o − v_∞) e^{−βt}, v_∞ = (σ u_max − a m)/b, and the costate solves λ̇ = βλ − (v − v_t)
    backwards from λ(t_s) = −α m σ u_max (the free arc's u = −λ/(α m) meets σ u_max there):

        λ(t) = e^{β(t−t_s)} λ(t_s) − (v_∞ − v_t)(e^{β(t−t_s)} − 1)/β − (v_o − v_∞)(e^{β(t−2t_s)} − e^{−βt})/(2β).

    On [t_s, T] the solution is the unbounded jellyfish's closed form on the shifted horizon T − t_s,
    entered with v(t_s); t_s from `saturated_arc`.  The form is checked: the control of the free
    arc stays within ±u_max and the saturated arc's σ(−λ/(α m)) stays at or above u_max (an InputError
    says so otherwise).
    """
    t = np.asarray(t, dtype=float).ravel()
    m, b, vt, alpha, umax = values["m"], values["b"], values["vt"], values["alpha"], values["u_max"]
    beta = b / m
    ts, sign = saturated_arc(values)
    free = {**values, "vo": float(_saturated_velocity(np.asarray(ts), values, sign)), "T": values["T"] - ts}
    after = t >= ts
    out = {k: np.empty((t.size, 1)) for k in ("x", "lam", "u")}
    if np.any(after):
        f = jellyfish_exact(t[after] - ts, free)
        for k in out:
            out[k][after] = f[k]
        if np.any(np.abs(f["u"]) > umax * (1 + 1e-9)):
            raise InputError(
                "the bounded jellyfish's closed form covers one initial saturated arc; u_max binds again on the "
                "free arc after it"
            )
    before = ~after
    if np.any(before):
        tb = t[before]
        v_inf = (sign * umax - values["a"] * m) / b
        e = np.exp(beta * (tb - ts))
        lam = (
            e * (-alpha * m * sign * umax)
            - (v_inf - vt) * (e - 1) / beta
            - (values["vo"] - v_inf) * (np.exp(beta * (tb - 2 * ts)) - np.exp(-beta * tb)) / (2 * beta)
        )
        if np.any(sign * (-lam / (alpha * m)) < umax * (1 - 1e-9)):
            raise InputError("the bounded jellyfish's closed form is inconsistent: the saturated arc is not optimal")
        out["x"][before, 0] = _saturated_velocity(tb, values, sign)
        out["lam"][before, 0] = lam
        out["u"][before, 0] = sign * umax
    return out


def jellyfish_bounded() -> Problem:
    """The jellyfish with the thrust bound |u| ≤ u_max (u_max = 50 by default: active on an initial arc)."""
    v, u = ca.SX.sym("v"), ca.SX.sym("u")
    m, b, a, vo, vt, alpha, T, umax = (ca.SX.sym(n) for n in ("m", "b", "a", "vo", "vt", "alpha", "T", "u_max"))
    return Problem.define(
        name="jellyfish-bounded",
        states=v,
        controls=u,
        parameters=[
            (m, 1.0, "mass", True),
            (b, 1.0, "drag coefficient (f_d = b v)", True),
            (a, 1.0, "gravitational acceleration along -y"),
            (vo, 0.0, "initial velocity v(0)"),
            (vt, 20.0, "target velocity"),
            (alpha, 1e-2, "control weight", True),
            (T, 10.0, "final time", True),
            (umax, 50.0, "thrust bound |u| <= u_max", True),
        ],
        dynamics=-b / m * v + u / m - a,
        running_cost=0.5 * (v - vt) ** 2 + 0.5 * alpha * u**2,
        initial_state=vo,
        control_bounds={"u": (-umax, umax)},
        description="the jellyfish with a thrust bound |u| <= u_max (saturated initial arc)",
        exact=jellyfish_bounded_exact,
    )
