"""Classic problems with endpoint conditions: the double integrator and the brachistochrone.

``double-integrator``
    x' = v, v' = u from rest at x = 0 to rest at x = 1 on [0, T]: terminal constraints
    x(T) = x_T, v(T) = 0.  Cost ∫ (w/2)(x − x_T)² + (α/2) u² dt.  With w = 0 (the default) it is
    the minimum-energy transfer, whose solution is the cubic x = 3t² − 2t³, u = 6 − 12t on T = 1
    (`double_integrator_exact`, any w = 0, x_T, T); with w > 0 it tracks x_T and the oscillation
    onset in α can be compared with the free-endpoint problem (``final=free``).
``min-time-double-integrator``
    The same dynamics from x(0) = x_0, v(0) = 0 to rest at the origin in minimum time, |u| ≤ 1:
    a free final time T in [T_min, T_max], cost T.  The control enters the Hamiltonian linearly
    (bang-bang: u = −1, then +1, T* = 2 √x_0), so only the direct method solves it; the option
    ``regularised=true`` adds (ε/2) u² for the indirect method, whose solution converges to the
    bang-bang one as ε → 0.
``brachistochrone``
    The curve of fastest descent in the statement of OptimalControlProblems.jl: states (x, y, v),
    control θ, x' = v sin θ, y' = −v cos θ, v' = g cos θ, g = 9.80665, from (0, 10) with v = 0 to
    (10, 5), |θ| ≤ π, minimum final time (free T).  Its continuous optimum is a cycloid
    (`brachistochrone_time`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import casadi as ca
import numpy as np

from ..errors import ModelError
from ..problem import Problem

__all__ = [
    "brachistochrone",
    "brachistochrone_time",
    "double_integrator",
    "double_integrator_exact",
    "min_time_double_integrator",
]


def double_integrator_exact(t: np.ndarray, values: Mapping[str, float]) -> dict[str, np.ndarray]:
    """The minimum-energy rest-to-rest transfer (w = 0): the cubic through (0, 0) and (T, x_T).

    With s = t/T: x = x_T (3s² − 2s³), v = 6 x_T (s − s²)/T, u = 6 x_T (1 − 2s)/T², and the costates of
    H = (α/2)u² + λ_x v + λ_v u: λ_v = −α u, λ_x = 12 α x_T/T³ (constant).
    """
    if float(values.get("w", 0.0)) != 0.0:
        raise ModelError("the closed form of 'double-integrator' holds for w = 0 only (the minimum-energy transfer)")
    t = np.asarray(t, dtype=float)
    T, xT, a = float(values["T"]), float(values["x_T"]), float(values["alpha"])
    s = t / T
    x = xT * (3 * s**2 - 2 * s**3)
    v = 6 * xT * (s - s**2) / T
    u = 6 * xT * (1 - 2 * s) / T**2
    lam = np.column_stack([np.full_like(t, -12 * a * xT / T**3), -a * u])
    return {"x": np.column_stack([x, v]), "u": u[:, None], "lam": lam}


def double_integrator(final: str = "fixed") -> Problem:
    """The double integrator from rest to rest (``final=fixed``) or with a free final state (``final=free``).

    Parameters
    ----------
    final : {"fixed", "free"}
        ``fixed``: x(T) = x_T and v(T) = 0 (terminal constraints); ``free``: x(T), v(T) free (λ(T) = 0).
    """
    if final not in ("fixed", "free"):
        raise ModelError(f"option `final` of 'double-integrator' must be 'fixed' or 'free', got {final!r}")
    x, v, u = ca.SX.sym("x"), ca.SX.sym("v"), ca.SX.sym("u")
    alpha, w, xT = ca.SX.sym("alpha"), ca.SX.sym("w"), ca.SX.sym("x_T")
    fixed = final == "fixed"
    return Problem.define(
        name="double-integrator",
        description="x'' = u, from rest at 0 to x_T" + (" and rest at T" if fixed else " (free end)"),
        states=ca.vertcat(x, v),
        controls=u,
        parameters=[
            (alpha, 1.0, "control weight", True),
            (w, 0.0, "weight of the tracking term (w/2)(x - x_T)^2"),
            (xT, 1.0, "target position"),
        ],
        dynamics=ca.vertcat(v, u),
        running_cost=w / 2 * (x - xT) ** 2 + alpha / 2 * u**2,
        initial_state=[0.0, 0.0],
        horizon=1.0,
        final_state={"x": xT, "v": 0.0} if fixed else None,
        exact=double_integrator_exact if fixed else None,
    )


def min_time_double_integrator(regularised: bool = False) -> Problem:
    """Minimum-time transfer of the double integrator to rest at the origin, |u| ≤ 1 (see the module notes).

    Parameters
    ----------
    regularised : bool
        Add (ε/2) u² to the cost (ε a parameter, the control weight, default 0.01), which makes the
        Hamiltonian strictly convex in u so that the indirect method applies.
    """
    x, v, u = ca.SX.sym("x"), ca.SX.sym("v"), ca.SX.sym("u")
    eps, x0, T = ca.SX.sym("eps"), ca.SX.sym("x0"), ca.SX.sym("T")
    parameters = [(x0, 1.0, "initial position"), (T, 2.5, "final time (free; this is its initial guess)", True)]
    if regularised:
        parameters.insert(0, (eps, 0.01, "weight of the regularising term (eps/2) u^2", True))
    return Problem.define(
        name="min-time-double-integrator",
        description="x'' = u, |u| <= 1, from (x0, 0) to rest at 0 in minimum time T"
        + (" (+ eps/2 u^2)" if regularised else " (bang-bang)"),
        states=ca.vertcat(x, v),
        controls=u,
        parameters=parameters,
        control_weight="eps" if regularised else None,
        dynamics=ca.vertcat(v, u),
        running_cost=eps / 2 * u**2 if regularised else 0,
        terminal_cost=T,
        initial_state=ca.vertcat(x0, 0.0),
        final_state={"x": 0.0, "v": 0.0},
        control_bounds={"u": (-1.0, 1.0)},
        final_time=(0.1, 20.0),
    )


def brachistochrone() -> Problem:
    """The brachistochrone of OptimalControlProblems.jl (see the module notes)."""
    x, y, v, theta = ca.SX.sym("x"), ca.SX.sym("y"), ca.SX.sym("v"), ca.SX.sym("theta")
    g, xf, yf, T = ca.SX.sym("g"), ca.SX.sym("xf"), ca.SX.sym("yf"), ca.SX.sym("T")
    return Problem.define(
        name="brachistochrone",
        description="fastest descent from (0, 10) to (xf, yf) under gravity g (free final time)",
        states=ca.vertcat(x, y, v),
        controls=theta,
        parameters=[
            (g, 9.80665, "gravity", True),
            (xf, 10.0, "final x"),
            (yf, 5.0, "final y"),
            (T, 2.0, "final time (free; this is its initial guess)", True),
        ],
        control_weight=None,
        dynamics=ca.vertcat(v * ca.sin(theta), -v * ca.cos(theta), g * ca.cos(theta)),
        running_cost=0,
        terminal_cost=T,
        initial_state=[0.0, 10.0, 0.0],
        final_state={"x": xf, "y": yf},
        control_bounds={"theta": (-math.pi, math.pi)},
        final_time=(0.1, 10.0),
    )


def brachistochrone_time(dx: float, dy: float, g: float = 9.80665) -> float:
    """The continuous minimum time of the brachistochrone over a horizontal distance dx and a drop dy > 0.

    The cycloid x = r(φ − sin φ), y = −r(1 − cos φ) through (dx, −dy) from rest: φ* solves
    (φ − sin φ)/(1 − cos φ) = dx/dy, then r = dy/(1 − cos φ*) and T* = φ* √(r/g).
    """
    from scipy.optimize import brentq  # a test and docs dependency: the closed form's one root

    ratio = dx / dy
    phi = brentq(lambda p: (p - math.sin(p)) / (1 - math.cos(p)) - ratio, 1e-3, 2 * math.pi - 1e-3, xtol=1e-15)
    r = dy / (1 - math.cos(phi))
    return phi * math.sqrt(r / g)
