"""The τ-scheme's step: its one stage x_{n−τ} written through the nodes, the local block the control alone."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..problem import Problem
from ..scheme import tau_point
from ._layout import Layout, StepFunctions, cached_step, direct_tail, indirect_tail

#: Number of leading entries of P that belong to the scheme and the step: Δt, τ, τ_λ.
N_SCHEME_PARAMETERS = 3


def split_parameters(P):
    """(Δt, τ, τ_λ, p) of a symbolic or numeric P of a τ-scheme."""
    return P[0], P[1], P[2], P[N_SCHEME_PARAMETERS:]


def multipliers_from_nodal(lam: np.ndarray, tau: float) -> np.ndarray:
    """Direct multipliers μ_n = λ_{n−(1−τ)} = (1 − τ) λ_{n−1} + τ λ_n from nodal costates (N+1, nx) → (N, nx)."""
    lam = np.asarray(lam, dtype=float)
    return tau_point(lam[:-1], lam[1:], 1.0 - tau)


def _build(problem: Problem) -> StepFunctions:
    nx, nu, npar = problem.nx, problem.nu, problem.p.numel()
    P = ca.SX.sym("P", N_SCHEME_PARAMETERS + npar)
    dt, tau, tau_lam, p = split_parameters(P)

    def dynamics(xp, u, xn):
        """The state τ-point and f there: the one place the scheme meets the dynamics."""
        xm = tau_point(xp, xn, tau)
        return xm, problem.functions["f"](xm, u, p)

    zd = ca.SX.sym("window", 2 * nx + nu)
    xp, u, xn = zd[:nx], zd[nx : nx + nu], zd[nx + nu :]
    xm, f = dynamics(xp, u, xn)
    g = xn - xp - dt * f
    state = ca.Function("step_state", [zd, P], [g, dt * problem.functions["L"](xm, u, p)], ["window", "P"], ["g", "l"])

    mu = ca.SX.sym("mu", nx)
    _, hx_mu, _, _ = problem.functions["ham"](xm, u, mu, p)
    nodal = ca.Function("step_nodal", [zd, mu, P], [mu + tau * dt * hx_mu], ["window", "mu", "P"], ["lam_prev"])

    zi = ca.SX.sym("window", 4 * nx + nu)
    zp, ui, zn = zi[: 2 * nx], zi[2 * nx : 2 * nx + nu], zi[2 * nx + nu :]
    xmi, fi = dynamics(zp[:nx], ui, zn[:nx])
    lm = tau_point(zp[nx:], zn[nx:], tau_lam)
    _, hx, hu, _ = problem.functions["ham"](xmi, ui, lm, p)
    if problem.has_bounds:
        # the discrete minimum principle on the box: u_n = proj_[lb, ub](u_n − ∇ᵤH), a semismooth
        # equation (min/max complementarity) that is ∇ᵤH = 0 where no bound is active
        lb, ub = problem.functions["bounds"](p)
        control = ui - ca.fmin(ca.fmax(ui - hu, lb), ub)
    else:
        control = hu
    # rows (adjoint, control, state): row block k of a step pairs with column block k of its unknowns
    # (λ_{n−1}, u_n, x_n), so the diagonal of the whole Jacobian is structurally nonzero (see `Layout`)
    r = ca.vertcat((zp[nx:] - zn[nx:]) / dt - hx, control, (zn[:nx] - zp[:nx]) / dt - fi)
    euler_lagrange = ca.Function("step_euler_lagrange", [zi, P], [r], ["window", "P"], ["r"])
    control_gradient = ca.Function("step_control_gradient", [zi, P], [hu], ["window", "P"], ["hu"])
    running = ca.Function(
        "step_running_cost", [zi, P], [dt * problem.functions["L"](xmi, ui, p)], ["window", "P"], ["l"]
    )
    point = ca.Function("step_point", [zi, P], [xmi, ui, lm], ["window", "P"], ["x", "u", "lam"])
    *_, h = problem.functions["ham"](xmi, ui, lm, p)
    lagrangian = ca.Function("step_lagrangian", [zi, P], [dt * h], ["window", "P"], ["l"])
    return StepFunctions(state, euler_lagrange, nodal, control_gradient, running, point, lagrangian)


def step_functions(problem: Problem) -> StepFunctions:
    """The τ-scheme's per-step Functions of `problem`, built on first use and kept while the problem lives."""
    return cached_step(problem, ("tau",), lambda: _build(problem))


@dataclass(frozen=True)
class TauStep:
    """The step of every τ-scheme: node (x, λ) or x, local block u_n (nu), P = [Δt, τ, τ_λ, p]."""

    stages: int = 1

    #: The controls are the steps' local unknowns (`NodeStep` shares them at the nodes).
    shared_controls = False

    @property
    def key(self) -> tuple:
        """Identifies the build (one per problem and N serves every τ)."""
        return ("tau",)

    def functions(self, problem: Problem) -> StepFunctions:
        """The per-step Functions (`step_functions`)."""
        return step_functions(problem)

    def indirect_layout(self, problem: Problem, N: int) -> Layout:
        """w = [z_0, u_1, z_1, …, u_N, z_N], z = (x, λ)."""
        return Layout(2 * problem.nx, problem.nu, N, indirect_tail(problem))

    def direct_layout(self, problem: Problem, N: int) -> Layout:
        """w = [x_0, u_1, x_1, …, u_N, x_N]."""
        return Layout(problem.nx, problem.nu, N, direct_tail(problem))

    def n_constraints(self, problem: Problem) -> int:
        """Constraints per step of the direct transcription: g_n (nx)."""
        return problem.nx

    def indirect_local(self, problem: Problem, P: np.ndarray, x, lam, u) -> np.ndarray:
        """The local blocks of an initial point: the controls."""
        return u

    def direct_local(self, problem: Problem, P: np.ndarray, x, u) -> np.ndarray:
        """The local blocks of an initial point: the controls."""
        return u

    def indirect_parts(self, problem: Problem, local: np.ndarray) -> tuple[np.ndarray, dict | None]:
        """(controls (N, nu), None): no stage values beyond the nodes."""
        return local, None

    def direct_parts(self, problem: Problem, local: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """(controls (N, nu), None)."""
        return local, None

    def control_offsets(self, problem: Problem) -> np.ndarray:
        """Position of each control in the direct window, (1, nu)."""
        return problem.nx + np.arange(problem.nu)[None, :]

    def control_weights(self, P: np.ndarray, N: int) -> float:
        """The factor of ∇ᵤH in the direct Lagrangian's control gradient: Δt (every step alike)."""
        return float(P[0])

    def warm_multipliers(self, problem: Problem, P: np.ndarray, lam: np.ndarray, mu) -> np.ndarray:
        """The step multipliers μ_n (N, nx) of a warm start: the given ones, or from the nodal costates."""
        return mu if mu is not None else multipliers_from_nodal(lam, float(P[1]))

    def stage_costates(self, problem: Problem, P: np.ndarray, mu: np.ndarray) -> np.ndarray:
        """The reported multipliers of a direct solve: μ_n (N, nx) itself, the stage costate λ_{n−(1−τ)}."""
        return mu
