"""Classic bang-bang and singular problems from the optimal control benchmark collections, as test models.

Both have a control that enters the Hamiltonian linearly (∂²H/∂u² ≡ 0): the control weight α is an L1
weight α u on a control held in [0, 1] (α |u|), small by default, so the problems are the classic ones to
within α T.

- Catalyst mixing (Gunn & Thomas 1965; COPS, GPOPS and mintOC): in a tubular reactor A ⇌ B → C, mix two
  catalysts (u the fraction of the first) to maximise the yield of C, 1 − x₁(1) − x₂(1).  Published
  optimum J* = −0.048055 (COPS: 0.048055 maximised).
- Jackson's problem (Jackson 1968; Bocop, OptimalControlProblems.jl): A ⇌ B → C with k₁ = 1, k₂ = 10,
  k₃ = 1 over T = 4, maximise x₃(4).  Optimum x₃(4) ≈ 0.1918, checked in the tests against an independent
  scipy solve (a control parametrisation integrated by LSODA); the 0.4236 sometimes quoted belongs to
  another formulation.

Use them as ``tests/classic_models.py:catalyst_mixing`` on the command line.
"""

from __future__ import annotations

import casadi as ca

from ocpstab import Problem

#: The published optimum of catalyst mixing (COPS), as a cost to minimise.
CATALYST_MIXING_OPTIMUM = -0.048055


def catalyst_mixing() -> Problem:
    """Catalyst mixing: x₁' = u(10x₂ − x₁), x₂' = u(x₁ − 10x₂) − (1 − u)x₂, 0 ≤ u ≤ 1, min −(1 − x₁(1) − x₂(1))."""
    x1, x2, u, alpha = ca.SX.sym("x1"), ca.SX.sym("x2"), ca.SX.sym("u"), ca.SX.sym("alpha")
    return Problem.define(
        name="catalyst_mixing",
        states=ca.vertcat(x1, x2),
        controls=u,
        parameters=[(alpha, 1e-9, "L1 control weight (alpha u, u >= 0)")],
        dynamics=ca.vertcat(u * (10 * x2 - x1), u * (x1 - 10 * x2) - (1 - u) * x2),
        running_cost=alpha * u,
        terminal_cost=-(1 - x1 - x2),
        initial_state=ca.vertcat(1.0, 0.0),
        horizon=1.0,
        control_bounds={"u": (0.0, 1.0)},
        description="catalyst mixing (Gunn and Thomas): bang, singular arc, bang",
    )


def jackson_rates(x, u):
    """The right-hand side of Jackson's problem (k₁ = 1, k₂ = 10, k₃ = 1), for CasADi symbols or numbers."""
    r = x[0] - 10 * x[1]
    return [-u * r, u * r - (1 - u) * x[1], (1 - u) * x[1]]


def jackson() -> Problem:
    """Jackson's problem: A ⇌ B → C with a mixed catalyst, 0 ≤ u ≤ 1, T = 4, min −x₃(4)."""
    x, u, alpha = ca.SX.sym("x", 3), ca.SX.sym("u"), ca.SX.sym("alpha")
    return Problem.define(
        name="jackson",
        states=x,
        controls=u,
        parameters=[(alpha, 1e-9, "L1 control weight (alpha u, u >= 0)")],
        dynamics=ca.vertcat(*jackson_rates(x, u)),
        running_cost=alpha * u,
        terminal_cost=-x[2],
        initial_state=ca.vertcat(1.0, 0.0, 0.0),
        horizon=4.0,
        control_bounds={"u": (0.0, 1.0)},
        description="Jackson's mixed catalyst problem: bang, singular arc, bang",
    )


def catalyst_mixing_regularised() -> Problem:
    """Catalyst mixing with a quadratic control weight α/2 u² (∂²H/∂u² = α > 0, regular but tiny)."""
    x1, x2, u, alpha = ca.SX.sym("x1"), ca.SX.sym("x2"), ca.SX.sym("u"), ca.SX.sym("alpha")
    return Problem.define(
        name="catalyst_mixing_regularised",
        states=ca.vertcat(x1, x2),
        controls=u,
        parameters=[(alpha, 1e-6, "control weight")],
        dynamics=ca.vertcat(u * (10 * x2 - x1), u * (x1 - 10 * x2) - (1 - u) * x2),
        running_cost=0.5 * alpha * u**2,
        terminal_cost=-(1 - x1 - x2),
        initial_state=ca.vertcat(1.0, 0.0),
        horizon=1.0,
        control_bounds={"u": (0.0, 1.0)},
        description="catalyst mixing with a small quadratic control weight",
    )
