"""The step of an s-stage scheme with controls at the nodes: the first and last stage share the node's control.

For a tableau with c_1 = 0 and c_s = 1 (trapezoidal, Hermite–Simpson, every Lobatto tableau) the control
of the first stage of step n + 1 and that of the last stage of step n sit at the same time t_n.  With
node controls they are one unknown u_n, shared by the two steps (U_{n,s} = U_{n+1,1} = u_n); the interior
stages keep a control per step (Hermite–Simpson's midpoint control).  The shared control is a per-node
unknown of the interleaved layout (`ocpstab._step._layout.Layout`): the node is (x_n, u_n),

    w = [x_0, u_0, local_1, x_1, u_1, …, local_N, x_N, u_N],   local_n = [X_1 … X_s, U_2 … U_{s−1}],

so step n's window [x_{n−1}, u_{n−1}, local_n, x_n, u_n] is contiguous, as for every other step.

The equations of a step are those of `ocpstab._step._rk` (direct) with U_1 = u_{n−1}, U_s = u_n, on the
same parameter vector P = [Δt, vec A, b, vec Ā, p]; the constraints and their multipliers ξ_{n,i}, μ_n
are the same, so are the maps to the nodal and stage costates.  What changes is the control's
stationarity: at an inner node it sums the two steps,

    b_s ∇ᵤH(X_{n,s}, u_n, Λ_{n,s}) + b_1 ∇ᵤH(X_{n+1,1}, u_n, Λ_{n+1,1}) = 0

(docs/theory-rk.md, "Controls at the nodes").  That couples two steps through the control, so there is
no one-step indirect scheme on the nodes (x, λ): the step refuses the indirect layout, and with it the
indirect method and the one-step linearisation.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import InputError
from ..problem import Problem
from ._layout import Layout, cached_step, direct_tail
from ._rk import RKStep, _combination, n_scheme_parameters, split, tableau_of


@dataclass(frozen=True, eq=False)
class NodeFunctions:
    """The per-step SX Functions of the direct node-control step (see `ocpstab._step.StepFunctions`).

    Attributes
    ----------
    state : casadi.Function
        ``(window, P) -> (g, l)`` on [x_{n−1}, u_{n−1}, X_1 … X_s, U_2 … U_{s−1}, x_n, u_n]: the
        constraints G_1 … G_s, g_n and the running cost Δt Σ b_i L_i.
    nodal : casadi.Function
        ``(window, mu, P) -> λ_{n−1} = μ_n + Σ_i ξ_{n,i}``.
    """

    state: ca.Function
    nodal: ca.Function


def _build(problem: Problem, s: int) -> NodeFunctions:
    nx, nu, npar = problem.nx, problem.nu, problem.p.numel()
    P = ca.SX.sym("P", n_scheme_parameters(s) + npar)
    dt, A, b, _, p = split(P, s)
    fun, cost = problem.functions["f"], problem.functions["L"]
    n_local = s * nx + (s - 2) * nu
    z = ca.SX.sym("window", 2 * (nx + nu) + n_local)
    xp, up = z[:nx], z[nx : nx + nu]
    o = nx + nu
    X = [z[o + i * nx : o + (i + 1) * nx] for i in range(s)]
    o += s * nx
    inner = [z[o + i * nu : o + (i + 1) * nu] for i in range(s - 2)]
    o += (s - 2) * nu
    xn, un = z[o : o + nx], z[o + nx :]
    U = [up, *inner, un]
    f = [fun(X[i], U[i], p) for i in range(s)]
    G = [X[i] - xp - dt * _combination(A[i], f) for i in range(s)]
    g = xn - xp - dt * _combination(b, f)
    running = dt * _combination(b, [cost(X[i], U[i], p) for i in range(s)])
    state = ca.Function("node_step_state", [z, P], [ca.vertcat(*G, g), running], ["window", "P"], ["g", "l"])
    mu = ca.SX.sym("mu", (s + 1) * nx)
    lam_prev = mu[s * nx :] + _combination([1.0] * s, [mu[i * nx : (i + 1) * nx] for i in range(s)])
    nodal = ca.Function("node_step_nodal", [z, mu, P], [lam_prev], ["window", "mu", "P"], ["lam_prev"])
    return NodeFunctions(state, nodal)


@dataclass(frozen=True)
class NodeStep:
    """The direct step of every s-stage scheme with node controls (see the module's notes for the layout)."""

    stages: int

    #: The controls at the nodes are node unknowns (`ocpstab.methods.direct` reads them from the nodes).
    shared_controls = True

    @property
    def key(self) -> tuple:
        """Identifies the build: one per problem, N and s serves every s-stage tableau with c_1 = 0, c_s = 1."""
        return ("rk-nodes", self.stages)

    def functions(self, problem: Problem) -> NodeFunctions:
        """The per-step Functions, built once per problem and s."""
        return cached_step(problem, self.key, lambda: _build(problem, self.stages))

    def indirect_layout(self, problem: Problem, N: int) -> Layout:
        """Refused: the shared control couples two steps, there is no one-step scheme on (x, λ)."""
        raise InputError(
            f"`scheme`: node controls ({self.stages}-stage, controls='nodes') are a direct transcription only: "
            "the stationarity of a node's control sums the two steps that share it, so there is no one-step "
            "indirect scheme on (x, lambda) for the indirect method or the one-step linearisation (use "
            "method='direct'; the jellyfish theory is ocpstab.tableau.node_control_eigenvalues)"
        )

    def direct_layout(self, problem: Problem, N: int) -> Layout:
        """Node (x, u), local [X_1 … X_s, U_2 … U_{s−1}]."""
        return Layout(
            problem.nx + problem.nu, self.stages * problem.nx + (self.stages - 2) * problem.nu, N, direct_tail(problem)
        )

    def n_constraints(self, problem: Problem) -> int:
        """Constraints per step: G_1 … G_s, g_n."""
        return (self.stages + 1) * problem.nx

    def direct_start(self, problem: Problem, P: np.ndarray, x, u) -> tuple[np.ndarray, np.ndarray]:
        """(nodes (N + 1, nx + nu), local (N, n_local)) of an initial point from nodal x and stage controls u (N s, nu).

        A node's control starts from the mean of the stage controls at its time (one at the ends).
        """
        s, nu = self.stages, problem.nu
        x = np.asarray(x, dtype=float)
        N = x.shape[0] - 1
        U = np.asarray(u, dtype=float).reshape(N, s, nu)
        node_u = np.empty((N + 1, nu))
        node_u[0], node_u[N] = U[0, 0], U[N - 1, s - 1]
        node_u[1:N] = 0.5 * (U[:-1, s - 1] + U[1:, 0])
        A, _, _ = tableau_of(P, s)
        X = RKStep(s)._stage_guess(x, A.sum(axis=1))
        return np.hstack([x, node_u]), np.hstack([X, U[:, 1 : s - 1].reshape(N, -1)])

    def direct_split(self, problem: Problem, nodes: np.ndarray, local: np.ndarray):
        """(x (N + 1, nx), u (N s, nu) one row per stage, stage states (N s, nx)) of the nodes and local blocks.

        The rows of u keep the stage layout of every s-stage scheme: the last stage of step n and the first
        of step n + 1 hold the same u_n.
        """
        s, nx, nu = self.stages, problem.nx, problem.nu
        N = local.shape[0]
        node_u = nodes[:, nx:]
        U = np.empty((N, s, nu))
        U[:, 0], U[:, s - 1] = node_u[:-1], node_u[1:]
        U[:, 1 : s - 1] = local[:, s * nx :].reshape(N, s - 2, nu)
        return nodes[:, :nx].copy(), U.reshape(N * s, nu), local[:, : s * nx].reshape(N * s, nx)

    def control_index(self, problem: Problem, layout: Layout) -> np.ndarray:
        """Position in w of each stage's control, (N s, nu): the shared node controls appear twice."""
        s, nx, nu, N = self.stages, problem.nx, problem.nu, layout.N
        start = layout.window_offsets()[:, None, None]
        first = nx + np.arange(nu)
        inner = nx + nu + s * nx + np.arange((s - 2) * nu).reshape(s - 2, nu)
        last = layout.n_window - nu + np.arange(nu)
        return (start + np.vstack([first[None], inner, last[None]])[None]).reshape(N * s, nu)

    def control_weights(self, P: np.ndarray, N: int) -> np.ndarray:
        """The factor of ∇ᵤH in the direct Lagrangian's gradient in each stage's control, (N, s, 1).

        Δt b_i at an interior stage; a node's control u_n carries both steps' stages there, Δt (b_s + b_1)
        inside (Δt b_1 at u_0, Δt b_s at u_N), so its bound multiplier λ_x/weight is −(b_s ∇ᵤH_{n,s} +
        b_1 ∇ᵤH_{n+1,1})/(b_s + b_1): minus the b-weighted mean of the two stages' ∇ᵤH, given at both rows.
        """
        _, b, _ = tableau_of(P, self.stages)
        weights = np.tile(float(P[0]) * b, (N, 1))
        shared = float(P[0]) * (b[0] + b[-1])
        weights[1:, 0] = shared  # u_{n−1} of step n ≥ 2: also the last stage of step n − 1
        weights[:-1, -1] = shared  # u_n of step n < N: also the first stage of step n + 1
        return weights[:, :, None]

    def warm_multipliers(self, problem: Problem, P: np.ndarray, lam: np.ndarray, mu) -> np.ndarray:
        """Step multipliers [ξ_1 … ξ_s, μ] of a warm start (as for stage controls: the constraints are theirs)."""
        return RKStep(self.stages).warm_multipliers(problem, P, lam, mu)

    def stage_costates(self, problem: Problem, P: np.ndarray, mu: np.ndarray) -> np.ndarray:
        """Λ_{n,i} = μ_n + Σ_j (a_ji / b_i) ξ_{n,j} (as for stage controls), (N s, nx)."""
        return RKStep(self.stages).stage_costates(problem, P, mu)
