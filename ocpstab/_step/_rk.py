"""The step of an s-stage Runge–Kutta scheme: the stages are unknowns of the step's local block.

Parameters
----------
P = [Δt, vec A, b, vec Ā, p] (A and Ā row by row, s² entries each; the costate tableau Ā shares the
weights b): one build per (problem, N, s) serves every s-stage tableau and every costate tableau.

Direct window [x_{n−1}, X_1 … X_s, U_1 … U_s, x_n] (stage i at t_{n−1} + c_i Δt, f_i = f(X_i, U_i, p)):

    G_i = X_i − x_{n−1} − Δt Σ_j a_ij f_j   (i = 1 … s),     g_n = x_n − x_{n−1} − Δt Σ_i b_i f_i,
    l_n = Δt Σ_i b_i L(X_i, U_i, p).

With the multipliers ξ_{n,i} = −λ_g[G_{n,i}], μ_n = −λ_g[g_n] the nodal costates are
λ_{n−1} = μ_n + Σ_i ξ_{n,i} (and λ_N = ∇φ(x_N) = μ_N), and the stage costates
Λ_{n,i} = μ_n + Σ_j (a_ji / b_i) ξ_{n,j} (docs/theory-rk.md).

Indirect window [z_{n−1}, X_1 … X_s, Λ_1 … Λ_s, U_1 … U_s, z_n], z = (x, λ), H_i = H(X_i, U_i, Λ_i), rows in
this order:

    (λ_{n−1} − λ_n)/Δt − Σ_i b_i ∇ₓH_i,
    (X_i − x_{n−1})/Δt − Σ_j a_ij f_j,      (λ_{n−1} − Λ_i)/Δt − Σ_j ā_ij ∇ₓH_j,      ∇ᵤH_i   (every stage),
    (x_n − x_{n−1})/Δt − Σ_i b_i f_i;

with control bounds each stage's control row is U_i − proj_[lb, ub](U_i − ∇ᵤH_i), as for the τ-scheme.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..problem import Problem
from ._layout import Layout, StepFunctions, cached_step, direct_tail, indirect_tail


def n_scheme_parameters(s: int) -> int:
    """Entries of P before the model parameters: Δt, A (s²), b (s), Ā (s²)."""
    return 1 + 2 * s * s + s


def split(P, s: int):
    """(Δt, A, b, Ā, p) of a symbolic or numeric P; A, Ā as lists of rows, b a list."""
    dt = P[0]
    A = [[P[1 + i * s + j] for j in range(s)] for i in range(s)]
    b = [P[1 + s * s + i] for i in range(s)]
    k = 1 + s * s + s
    Abar = [[P[k + i * s + j] for j in range(s)] for i in range(s)]
    return dt, A, b, Abar, P[n_scheme_parameters(s) :]


def tableau_of(P: np.ndarray, s: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, b, Ā) of a numeric P."""
    P = np.asarray(P, dtype=float)
    A = P[1 : 1 + s * s].reshape(s, s)
    b = P[1 + s * s : 1 + s * s + s]
    Abar = P[1 + s * s + s : n_scheme_parameters(s)].reshape(s, s)
    return A, b, Abar


def _combination(weights, values):
    out = weights[0] * values[0]
    for w, v in zip(weights[1:], values[1:]):
        out = out + w * v
    return out


def _build(problem: Problem, s: int) -> StepFunctions:
    nx, nu, npar = problem.nx, problem.nu, problem.p.numel()
    P = ca.SX.sym("P", n_scheme_parameters(s) + npar)
    dt, A, b, Abar, p = split(P, s)
    fun, cost, ham = problem.functions["f"], problem.functions["L"], problem.functions["ham"]

    # direct window [x_{n-1}, X_1..X_s, U_1..U_s, x_n]
    zd = ca.SX.sym("window", 2 * nx + s * (nx + nu))
    xp, xn = zd[:nx], zd[nx + s * (nx + nu) :]
    X = [zd[nx + i * nx : nx + (i + 1) * nx] for i in range(s)]
    U = [zd[nx + s * nx + i * nu : nx + s * nx + (i + 1) * nu] for i in range(s)]
    f = [fun(X[i], U[i], p) for i in range(s)]
    G = [X[i] - xp - dt * _combination(A[i], f) for i in range(s)]
    g = xn - xp - dt * _combination(b, f)
    running = dt * _combination(b, [cost(X[i], U[i], p) for i in range(s)])
    state = ca.Function("step_state", [zd, P], [ca.vertcat(*G, g), running], ["window", "P"], ["g", "l"])
    mu = ca.SX.sym("mu", (s + 1) * nx)
    lam_prev = mu[s * nx :] + _combination([1.0] * s, [mu[i * nx : (i + 1) * nx] for i in range(s)])
    nodal = ca.Function("step_nodal", [zd, mu, P], [lam_prev], ["window", "mu", "P"], ["lam_prev"])

    # indirect window [x_{n-1}, λ_{n-1}, X, Λ, U, x_n, λ_n]
    zi = ca.SX.sym("window", 4 * nx + s * (2 * nx + nu))
    xp, lp = zi[:nx], zi[nx : 2 * nx]
    o = 2 * nx
    X = [zi[o + i * nx : o + (i + 1) * nx] for i in range(s)]
    Lam = [zi[o + s * nx + i * nx : o + s * nx + (i + 1) * nx] for i in range(s)]
    U = [zi[o + 2 * s * nx + i * nu : o + 2 * s * nx + (i + 1) * nu] for i in range(s)]
    e = o + s * (2 * nx + nu)
    xn, ln = zi[e : e + nx], zi[e + nx :]
    parts = [ham(X[i], U[i], Lam[i], p) for i in range(s)]
    f = [q[0] for q in parts]
    hx = [q[1] for q in parts]
    hu = [q[2] for q in parts]
    if problem.has_bounds:
        lb, ub = problem.functions["bounds"](p)
        control = [U[i] - ca.fmin(ca.fmax(U[i] - hu[i], lb), ub) for i in range(s)]
    else:
        control = hu
    # rows in the order of the unknowns they pair with on the diagonal, (λ_{n−1}, X, Λ, U, x_n): the nodal
    # adjoint, the stage states, the stage adjoints, the controls, the nodal state (see `Layout`)
    r = ca.vertcat(
        (lp - ln) / dt - _combination(b, hx),
        *[(X[i] - xp) / dt - _combination(A[i], f) for i in range(s)],
        *[(lp - Lam[i]) / dt - _combination(Abar[i], hx) for i in range(s)],
        *control,
        (xn - xp) / dt - _combination(b, f),
    )
    euler_lagrange = ca.Function("step_euler_lagrange", [zi, P], [r], ["window", "P"], ["r"])
    control_gradient = ca.Function("step_control_gradient", [zi, P], [ca.vertcat(*hu)], ["window", "P"], ["hu"])
    running = dt * _combination(b, [cost(X[i], U[i], p) for i in range(s)])
    running_cost = ca.Function("step_running_cost", [zi, P], [running], ["window", "P"], ["l"])
    point = ca.Function(
        "step_point", [zi, P], [_combination(b, X), _combination(b, U), _combination(b, Lam)], ["window", "P"],
        ["x", "u", "lam"],
    )  # fmt: skip
    h = dt * _combination(b, [q[3] for q in parts])
    lagrangian = ca.Function("step_lagrangian", [zi, P], [h], ["window", "P"], ["l"])
    return StepFunctions(state, euler_lagrange, nodal, control_gradient, running_cost, point, lagrangian)


@dataclass(frozen=True)
class RKStep:
    """The step of every s-stage Runge–Kutta scheme (see the module's notes for the layout)."""

    stages: int

    #: The stage controls are the steps' local unknowns (`NodeStep` shares them at the nodes).
    shared_controls = False

    @property
    def key(self) -> tuple:
        """Identifies the build: one per problem, N and s serves every s-stage tableau pair."""
        return ("rk", self.stages)

    def functions(self, problem: Problem) -> StepFunctions:
        """The per-step Functions, built once per problem and s."""
        return cached_step(problem, self.key, lambda: _build(problem, self.stages))

    def indirect_layout(self, problem: Problem, N: int) -> Layout:
        """Node (x, λ), local [X_1 … X_s, Λ_1 … Λ_s, U_1 … U_s]."""
        return Layout(2 * problem.nx, self.stages * (2 * problem.nx + problem.nu), N, indirect_tail(problem))

    def direct_layout(self, problem: Problem, N: int) -> Layout:
        """Node x, local [X_1 … X_s, U_1 … U_s]."""
        return Layout(problem.nx, self.stages * (problem.nx + problem.nu), N, direct_tail(problem))

    def n_constraints(self, problem: Problem) -> int:
        """Constraints per step of the direct transcription: G_1 … G_s, g_n."""
        return (self.stages + 1) * problem.nx

    def _stage_guess(self, nodes: np.ndarray, c: np.ndarray) -> np.ndarray:
        """(N, s·n): the nodal values interpolated linearly to the stage times t_{n−1} + c_i Δt."""
        nodes = np.asarray(nodes, dtype=float)
        prev, nxt = nodes[:-1, None, :], nodes[1:, None, :]
        return ((1.0 - c)[None, :, None] * prev + c[None, :, None] * nxt).reshape(nodes.shape[0] - 1, -1)

    def indirect_local(self, problem: Problem, P: np.ndarray, x, lam, u) -> np.ndarray:
        """Local blocks of an initial point: stage states and costates interpolated from the nodes, the controls."""
        A, _, Abar = tableau_of(P, self.stages)
        N = np.asarray(x).shape[0] - 1
        X = self._stage_guess(x, A.sum(axis=1))
        Lam = self._stage_guess(lam, Abar.sum(axis=1))
        return np.hstack([X, Lam, np.asarray(u, dtype=float).reshape(N, -1)])

    def direct_local(self, problem: Problem, P: np.ndarray, x, u) -> np.ndarray:
        """Local blocks of an initial point: stage states interpolated from the nodes, the controls."""
        A, _, _ = tableau_of(P, self.stages)
        N = np.asarray(x).shape[0] - 1
        return np.hstack([self._stage_guess(x, A.sum(axis=1)), np.asarray(u, dtype=float).reshape(N, -1)])

    def indirect_parts(self, problem: Problem, local: np.ndarray) -> tuple[np.ndarray, dict | None]:
        """(controls (N s, nu), {"x": X (N s, nx), "lam": Λ (N s, nx)}) of the local blocks."""
        s, nx, nu = self.stages, problem.nx, problem.nu
        N = local.shape[0]
        X = local[:, : s * nx].reshape(N * s, nx)
        Lam = local[:, s * nx : 2 * s * nx].reshape(N * s, nx)
        return local[:, 2 * s * nx :].reshape(N * s, nu), {"x": X, "lam": Lam}

    def direct_parts(self, problem: Problem, local: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """(controls (N s, nu), stage states (N s, nx)) of the local blocks."""
        s, nx, nu = self.stages, problem.nx, problem.nu
        N = local.shape[0]
        return local[:, s * nx :].reshape(N * s, nu), local[:, : s * nx].reshape(N * s, nx)

    def control_offsets(self, problem: Problem) -> np.ndarray:
        """Position of each stage control in the direct window, (s, nu)."""
        s, nx, nu = self.stages, problem.nx, problem.nu
        return nx + s * nx + np.arange(s * nu).reshape(s, nu)

    def control_weights(self, P: np.ndarray, N: int) -> np.ndarray:
        """The factors Δt b_i of ∇ᵤH_i in the direct Lagrangian's gradient in U_i, (s, 1) (every step alike)."""
        _, b, _ = tableau_of(P, self.stages)
        return (float(P[0]) * b)[:, None]

    def warm_multipliers(self, problem: Problem, P: np.ndarray, lam: np.ndarray, mu) -> np.ndarray:
        """Step multipliers [ξ_1 … ξ_s, μ] (N, (s+1) nx) of a warm start from nodal costates.

        μ_n = λ_n and ξ_{n,i} = b_i (λ_{n−1} − λ_n), the first-order estimate of Δt b_i ∇ₓH_i (their sum
        is exact: λ_{n−1} = μ_n + Σ_i ξ_{n,i}).
        """
        _, b, _ = tableau_of(P, self.stages)
        lam = np.asarray(lam, dtype=float)
        xi = b[None, :, None] * (lam[:-1] - lam[1:])[:, None, :]
        return np.hstack([xi.reshape(lam.shape[0] - 1, -1), lam[1:]])

    def stage_costates(self, problem: Problem, P: np.ndarray, mu: np.ndarray) -> np.ndarray:
        """Λ_{n,i} = μ_n + Σ_j (a_ji / b_i) ξ_{n,j} from the step multipliers (N, (s+1) nx) → (N s, nx)."""
        s, nx = self.stages, problem.nx
        A, b, _ = tableau_of(P, s)
        N = mu.shape[0]
        xi = mu[:, : s * nx].reshape(N, s, nx)
        stage = mu[:, None, s * nx :] + np.einsum("ji,njk->nik", A / b[:, None].T, xi)
        return stage.reshape(N * s, nx)
