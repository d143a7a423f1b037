"""The direct method: the τ-scheme NLP, its Ipopt solve, and costates from its multipliers.

Discretise, then optimise.  With y_{n−τ} := τ y_{n−1} + (1 − τ) y_n the NLP is

    min  Σ_{n=1}^{N} Δt L(x_{n−τ}, u_n, p) + φ(x_N, p)
    s.t. g_0 = x_0 − x0(p) = 0,
         g_n = x_n − x_{n−1} − Δt f(x_{n−τ}, u_n, p) = 0,   n = 1 … N,

over w = [x_0, u_1, x_1, …, u_N, x_N] (interleaved per step, so that the KKT matrix is
banded), with the NLP parameters P = [Δt, τ, τ_λ, p] of `ocpstab._step` (τ_λ unused):
one build per N serves every α, Δt, τ and model constant.  The per-step constraint and cost are the one SX Function of
`ocpstab._step`, mapped over the N steps in MX.

Multipliers, sign and scale
---------------------------
CasADi's ``nlpsol`` (and Ipopt) use the Lagrangian ℒ = J + λ_gᵀ g, i.e. at a solution
∇J + ∇g λ_g = 0.  ocpstab reports the costates

    μ_n = −λ_g[g_n]                (n = 1 … N, no Δt factor),
    λ_0 = −λ_g[g_0],

so that ℒ = J + Σ μ_nᵀ (Δt f_n − x_n + x_{n−1}) + λ_0ᵀ (x0 − x_0).  Because g_n is
written without dividing by Δt, μ_n is O(1) as Δt → 0: it is the costate itself, not a
costate times Δt.  Stationarity of ℒ gives (H = L + μᵀf, evaluated at step n's point
(x_{n−τ}, u_n, μ_n))

    ∇ᵤH_n = 0,
    (μ_k − μ_{k+1})/Δt = (1 − τ)∇ₓH_k + τ∇ₓH_{k+1},     k = 1 … N−1,
    μ_N − (1 − τ)Δt ∇ₓH_N = ∇φ(x_N),
    λ_0 = μ_1 + τΔt ∇ₓH_1.

μ_n belongs to the costate τ-point of step n: μ_n = λ_{n−(1−τ)} = (1−τ)λ_{n−1} + τλ_n,
at the time t_n − (1 − τ)Δt.  ``Result.multipliers`` of a direct solve holds μ (N, nx) and
``Result.t_multipliers`` those times (the mid-points for τ = ½, t_{n−1} for τ = 0, t_n
for τ = 1).

Nodal costates
--------------
The nodal costates λ_0 … λ_N follow from the μ's without any recursion:

    λ_N = ∇φ(x_N),     λ_{n−1} = μ_n + τΔt ∇ₓH(x_{n−τ}, u_n, μ_n),   n = 1 … N

(see `nodal_costates`; the τ = 1 case is λ_n = μ_n and τ = 0 is λ_{n−1} = μ_n).
By the KKT conditions above these satisfy μ_n = (1−τ)λ_{n−1} + τλ_n exactly and
λ_0 = −λ_g[g_0].  (The naive backward recursion λ_{n−1} = (μ_n − τλ_n)/(1−τ) amplifies
errors by τ/(1−τ) per step and is unusable for τ > ½.)  With them (x, λ, u) solves the
indirect *partitioned* scheme (τ for the states, 1−τ for the costates,
``Scheme(tau, 1 - tau)``) exactly: its adjoint equation is
(λ_{n−1} − λ_n)/Δt = ∇ₓH(x_{n−τ}, u_n, λ_{n−(1−τ)}) with λ_{n−(1−τ)} = μ_n, and its state
and control equations are the direct ones.  This holds for any smooth problem and any
τ, linear-quadratic or not (the tests check it on a nonlinear pendulum at τ = ¼, ½, ¾).
``Result.lam`` holds them, at the node times ``Result.t_lam`` = ``Result.t``, as for the
indirect method (and, for compatibility, ``Result.stats["lam_nodal"]``); ``Result.pairing``
records the indirect scheme they solve.

Node controls
-------------
With ``RKScheme(..., controls="nodes")`` (`ocpstab._step._nodes.NodeStep`) the node is (x_n, u_n): the
control at a node is one unknown shared by the two steps that meet there.  The constraints, their
multipliers and the nodal and stage costates are those of the stage controls; the node's control
minimises H at the b-weighted mean of its two stage costates (docs/theory-rk.md).

Building and solving
--------------------
The per-step Function is mapped over blocks of `BLOCK` steps (expanded to SX
inside a block) and the blocks are mapped in MX, which amortises the cost of a mapped
call.  Ipopt's gradient, constraint Jacobian and Hessian of the Lagrangian are handed
to ``nlpsol`` ready-made (`ocpstab.methods._derivatives`: per-step SX derivatives,
mapped, scattered by one constant sparse matrix); letting ``nlpsol`` differentiate the
mapped graph, or ``expand`` it, was slower to build (measured in
``benchmarks/bench_direct.py``: at N = 1e4, 0.13 s structured vs 0.86 s with nlpsol's
AD and 3.7 s expanded).  After each solve the constraints and the gradient of the
Lagrangian are recomputed with CasADi's reverse-mode AD of the NLP graph — independent
of the derivatives Ipopt used — and a result is a success only if both are small.
"""

from __future__ import annotations

import contextlib
import io
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .._endpoints import direct_endpoint
from .._step import (
    TAU_STEP,
    Layout,
    Step,
    flat,
    free_time_parameters,
    map_blocks,
    model_parameters,
    parameter_vector,
    time_index,
)
from ..errors import InputError
from ..problem import Problem
from ..scheme import RKScheme, Scheme, as_scheme
from ._derivatives import derivative_functions
from ._interrupt import solver_call
from ._ipopt import DEFAULT_IPOPT_OPTIONS, WARM_START_OPTIONS, validate_ipopt_options
from ._polish import POLISH_MAX_ITER, bound_residual, per_control, polish, polish_budget, polish_final
from .base import Method, Outcome, Start, check_tol

__all__ = ["DEFAULT_IPOPT_OPTIONS", "POLISH_MAX_ITER", "Direct", "DirectTranscription"]

#: Whether nlpsol expands the MX graph to SX (then nlpsol's own AD is used).  Measured in
#: benchmarks/bench_direct.py: expanding costs far more at build time (3.7 s at N = 1e4,
#: tens of seconds at 1e5) than it saves per solve; kept as a switch for the benchmark.
EXPAND = False

#: Hand Ipopt the per-step derivatives of `ocpstab.methods._derivatives` instead of
#: letting nlpsol differentiate the mapped graph (faster to build at large N).
STRUCTURED = True


@dataclass(frozen=True, eq=False)
class DirectTranscription:
    """The direct NLP of one problem at one N with one set of Ipopt options.

    Attributes
    ----------
    problem : Problem
    N : int
        Number of steps.
    layout : Layout
        The decision variables w = [x_0, local_1, x_1, …, local_N, x_N], local = u_n for a τ-scheme
        and the stages [X_1 … X_s, U_1 … U_s] for an s-stage one.
    nlp : dict
        ``{"x": w, "p": P, "f": J, "g": g}`` (MX).
    solver : casadi.Function
        ``casadi.nlpsol`` with Ipopt: inputs x0, p (= P), lam_g0, lbg, ubg.
    constraints : casadi.Function
        ``(w, P) -> g``, g = [g_0; g_1; …; g_N].
    kkt : casadi.Function
        ``(w, lam_g, lam_x, P) -> (g, ∇_w ℒ)``: the residuals checked after each solve, by CasADi's
        reverse-mode AD of the NLP graph, independent of the derivatives handed to Ipopt
        (ℒ = J + λ_gᵀ g + λ_xᵀ w, λ_x the multipliers of the control bounds).
    nodal : casadi.Function
        ``(w, lam_g, P) -> λ`` of shape (nx, N+1), the nodal costates.
    objective : casadi.Function
        ``(w, P) -> J``.
    ipopt_options : dict
        The Ipopt options in force (ocpstab's defaults merged with the caller's).
    control_index : ndarray of int, shape (N s, nu)
        Position in w of each control (the bounded variables).
    step : TauStep or RKStep
        The step the transcription is built for (`ocpstab._step.step_for`).
    """

    problem: Problem
    N: int
    layout: Layout
    nlp: dict
    solver: ca.Function
    constraints: ca.Function
    kkt: ca.Function
    nodal: ca.Function
    objective: ca.Function
    ipopt_options: dict
    control_index: np.ndarray
    derivatives: tuple | None = field(repr=False)
    step: Step = TAU_STEP
    _warm: dict = field(default_factory=dict, repr=False)

    @property
    def size(self) -> int:
        """Number of decision variables, (N + 1) nx + N n_local."""
        return self.layout.size

    def parameters(self, dt: float, scheme: Scheme | RKScheme | float | str, values: Mapping[str, float]) -> np.ndarray:
        """The numeric parameter vector P of `scheme` (its costate coefficients unused)."""
        return parameter_vector(self.problem, dt, as_scheme(scheme), values)

    @property
    def n_constraints(self) -> int:
        """Number of equality constraints: the fixed initial states, N × (constraints per step), the ψ's."""
        p = self.problem
        return len(fixed_initial(p)) + self.N * self.step.n_constraints(p) + p.n_terminal

    def bounds(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
        """(lbx, ubx) of the decision variables at P (controls, final state, free T), None where nothing is bounded."""
        problem = self.problem
        if not (problem.has_bounds or problem.final_bounded or problem.free_time):
            return None
        p = np.asarray(model_parameters(problem, np.asarray(P, dtype=float)), dtype=float)
        lbx, ubx = np.full(self.size, -np.inf), np.full(self.size, np.inf)
        if problem.has_bounds:
            bounds = problem.functions["bounds"](p)
            lbx[self.control_index], ubx[self.control_index] = (np.asarray(b, dtype=float).ravel() for b in bounds)
        if problem.final_bounded:
            last = self.layout.last_node
            lo, hi = (np.asarray(b, dtype=float).ravel() for b in problem.functions["final_bounds"](p))
            lbx[last : last + problem.nx], ubx[last : last + problem.nx] = lo, hi
        if problem.free_time:
            lbx[-1], ubx[-1] = problem.final_time
        return lbx, ubx

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Split the decision variables into x (N+1, nx) and u (N s, nu)."""
        return self.parts(w)[:2]

    def parts(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """x (N+1, nx), u (N s, nu, one row per stage) and the stage states (N s, nx; None for a τ-scheme)."""
        nodes, local = self.layout.unpack(w)
        if self.step.shared_controls:
            return self.step.direct_split(self.problem, nodes, local)
        u, stage_x = self.step.direct_parts(self.problem, local)
        return nodes, u, stage_x

    def pack(self, x: np.ndarray, local: np.ndarray, tail: np.ndarray | None = None) -> np.ndarray:
        """w from the nodes (nodal x; (x, u) with node controls), the local blocks (N, n_local) and a free T."""
        return self.layout.pack(x, local, tail)

    def polish_solver(self, max_iter: int) -> ca.Function:
        """The warm-started NLP with Ipopt's iterations capped at `max_iter` (built once, on first use)."""
        hit = self._warm.get(("polish", max_iter))
        if hit is None:
            options = {**WARM_START_OPTIONS, **self.ipopt_options, "max_iter": max_iter}
            hit = _nlpsol(self.nlp, self.derivatives, options)
            self._warm[("polish", max_iter)] = hit
        return hit

    def warm_solver(self) -> ca.Function:
        """The same NLP with Ipopt's warm-start options added (built once, on first use)."""
        hit = self._warm.get("solver")
        if hit is None:
            hit = _nlpsol(self.nlp, self.derivatives, {**WARM_START_OPTIONS, **self.ipopt_options})
            self._warm["solver"] = hit
        return hit


def _nlpsol(nlp: dict, derivatives: tuple | None, ipopt: Mapping[str, Any]) -> ca.Function:
    opts = {
        "ipopt": dict(ipopt),
        "print_time": False,
        "expand": EXPAND,
        "error_on_fail": False,
        "show_eval_warnings": False,  # NaN/Inf is reported by the result's status
        # the multipliers of P are not used; computing them costs a reverse sweep per solve and, after a
        # failed one, a "Failed to calculate multipliers" warning on standard error
        "calc_lam_p": False,
    }
    if STRUCTURED and not EXPAND and derivatives is not None:
        grad_f, jac_g, hess_lag = derivatives
        opts.update({"grad_f": grad_f, "jac_g": jac_g})
        if ipopt.get("hessian_approximation", "exact") == "exact":
            opts["hess_lag"] = hess_lag
    with contextlib.redirect_stdout(io.StringIO()):
        return ca.nlpsol("direct", "ipopt", nlp, opts)


def _transcribe(problem: Problem, N: int, ipopt_options: dict, step: Step = TAU_STEP) -> DirectTranscription:
    nx, npsi = problem.nx, problem.n_terminal
    fixed = fixed_initial(problem)
    layout = step.direct_layout(problem, N)
    steps = step.functions(problem)
    nc = step.n_constraints(problem)
    w = ca.MX.sym("w", layout.size)
    P = ca.MX.sym("P", steps.state.size1_in(1))
    # a free final time is the last decision variable: Δt = T/N and the parameter T are replaced by it
    Pe = free_time_parameters(problem, P, w[layout.size - 1], N) if problem.free_time else P
    p = model_parameters(problem, Pe)
    Z = layout.windows(w)
    G, Lrow = map_blocks(steps.state, N, [Z], [Pe])
    last = layout.last_node
    x0, xN = w[:nx], w[last : last + nx]  # the last node is (x_N, …)
    target = problem.functions["x0"](p)
    head = x0 - target if len(fixed) == nx else x0[fixed] - target[fixed]
    _, psi, _ = problem.functions["terminal"](xN, ca.MX.zeros(npsi), p)
    g = ca.vertcat(*([head] if fixed else []), flat(G), *([psi] if npsi else []))
    phi0, _ = problem.functions["initial"](x0, p)
    J = phi0 + ca.sum2(Lrow) + problem.functions["phi"](xN, p)
    derivatives = derivative_functions(problem, layout, w, P, step)
    lam_g = ca.MX.sym("lam_g", g.numel())
    lam_x = ca.MX.sym("lam_x", layout.size)
    # ∇ℒ by CasADi's reverse-mode AD of the NLP graph, independent of the assembled derivatives Ipopt uses
    # (and quicker to evaluate than them)
    grad = ca.gradient(J + ca.dot(lam_g, g) + ca.dot(lam_x, w), w)
    kkt = ca.Function("kkt", [w, lam_g, lam_x, P], [g, grad], ["w", "lam_g", "lam_x", "P"], ["g", "grad_lagrangian"])
    n0 = len(fixed)
    mu = -ca.reshape(lam_g[n0 : n0 + N * nc], nc, N)
    (lam_prev,) = map_blocks(steps.nodal, N, [Z, mu], [Pe])
    # λ_N = ∇ₓΦ(x_N, ν) + the multiplier of the final state's bounds (ν = λ_g of ψ, in CasADi's sign)
    nu = lam_g[n0 + N * nc :] if npsi else ca.MX(0, 1)
    dPhi, _, _ = problem.functions["terminal"](xN, nu, p)
    lam_N = dPhi + lam_x[last : last + nx]
    nodal = ca.Function("nodal_costates", [w, lam_g, lam_x, P], [ca.horzcat(lam_prev, lam_N)])
    nlp = {"x": w, "p": P, "f": J, "g": g}
    return DirectTranscription(
        problem=problem,
        N=N,
        layout=layout,
        nlp=nlp,
        solver=_nlpsol(nlp, derivatives, ipopt_options),
        constraints=ca.Function("g", [w, P], [g], ["w", "P"], ["g"]),
        kkt=kkt,
        nodal=nodal,
        objective=ca.Function("objective", [w, P], [J]),
        ipopt_options=ipopt_options,
        control_index=_control_index(problem, layout, step),
        derivatives=derivatives,
        step=step,
    )


def fixed_initial(problem: Problem) -> list[int]:
    """Indices of the states whose initial value is fixed (the rows of g_0)."""
    free = set(problem.free_initial)
    return [i for i in range(problem.nx) if i not in free]


@dataclass(frozen=True)
class Direct(Method):
    """The direct method: the τ-scheme NLP solved by Ipopt, costates from its multipliers.

    Parameters
    ----------
    ipopt_options : mapping, optional
        Ipopt options (names with or without the ``ipopt.`` prefix), merged over
        `DEFAULT_IPOPT_OPTIONS` and each checked with Ipopt when the method is made.
    warm_start : bool
        When the guess carries costates, start Ipopt from them with its warm-start options
        (`WARM_START_OPTIONS`).  False: the guess is only the primal start.
    tol : float
        Accepted max-norm of the constraints and of the gradient of the Lagrangian, relative to
        max(1, ‖w‖∞, ‖λ_g‖∞), checked independently of Ipopt.
    polish : bool
        With control bounds: after Ipopt, fix the controls its solution puts at a bound (the
        estimate u + ν beyond the bound) and solve again from the solution with only those fixed
        (an active-set polish, 1–2 Ipopt iterations).  An interior point leaves a bound and its
        multiplier both about sqrt(μ) where complementarity is nearly degenerate; the polished
        point satisfies complementarity exactly.  It is kept only if the free controls stay within
        their bounds and the fixed ones have multipliers of the right sign.  Bounded: at most
        `POLISH_MAX_ITER` Ipopt iterations a re-solve, and no re-solve started once it has spent
        `polish_budget` of the main solve's time (a control entering the Hamiltonian linearly makes a
        re-solve with its freed controls stop at that cap).  Its time is part of the solve's time, kept
        or not; ``stats["polish"]`` reports its outcome, re-solves, iterations and seconds.
    """

    ipopt_options: Any = field(default=None, metadata={"build": True})
    warm_start: bool = True
    tol: float = 1e-8
    polish: bool = True

    name = "direct"
    multistage = True
    failure_advice = (
        "Try an initial guess (`guess`, e.g. a solution at a nearby alpha) "
        "or other `ipopt_options` (e.g. a larger max_iter)."
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "ipopt_options", validate_ipopt_options(self.ipopt_options))
        if not isinstance(self.warm_start, bool):
            raise InputError(f"`warm_start` must be True or False, got {self.warm_start!r}")
        if not isinstance(self.polish, bool):
            raise InputError(f"`polish` must be True or False, got {self.polish!r}")
        object.__setattr__(self, "tol", check_tol(self.tol))

    def check_scheme(self, scheme: Scheme | RKScheme) -> Scheme | RKScheme:
        return scheme.direct_scheme()

    def pairing(self, scheme: Scheme | RKScheme) -> Scheme | RKScheme:
        return scheme.direct_pairing()

    def transcribe(self, problem: Problem, N: int) -> DirectTranscription:
        return self.build(problem, N, TAU_STEP)

    def build(self, problem: Problem, N: int, step: Step = TAU_STEP) -> DirectTranscription:
        return _transcribe(problem, N, dict(self.ipopt_options), step)

    def _start(self, tr: DirectTranscription, start: Start, P: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        if start.vector is not None:
            if start.vector.size != tr.size:
                raise InputError(f"`guess` vector must have {tr.size} entries for N = {tr.N}, got {start.vector.size}")
            return start.vector, None
        problem = tr.problem
        tail = [float(P[time_index(problem, P)])] if problem.free_time else None  # the horizon: T's guess
        if tr.step.shared_controls:
            w0 = tr.pack(*tr.step.direct_start(problem, P, start.x, start.u), tail)
        else:
            w0 = tr.pack(start.x, tr.step.direct_local(problem, P, start.x, start.u), tail)
        if start.lam is None:
            return w0, None
        mu = tr.step.warm_multipliers(problem, P, start.lam, start.multipliers)
        nu = np.zeros(problem.n_terminal) if start.terminal_multipliers is None else start.terminal_multipliers
        lam_g = np.concatenate([-start.lam[0][fixed_initial(problem)], -np.ravel(mu), np.ravel(nu)])
        return w0, (lam_g if np.all(np.isfinite(lam_g)) else None)

    def run(self, tr: DirectTranscription, P: np.ndarray, start: Start, scheme: Scheme | RKScheme) -> Outcome:
        nx, N = tr.problem.nx, tr.N
        w0, lam_g0 = self._start(tr, start, P)
        use_warm = self.warm_start and lam_g0 is not None
        solver = tr.warm_solver() if use_warm else tr.solver
        args: dict[str, Any] = {"x0": w0, "p": P, "lbg": 0.0, "ubg": 0.0}
        problem = tr.problem
        box = tr.bounds(P)
        bounded = box is not None
        if bounded:
            lbx, ubx = box
            args.update(lbx=lbx, ubx=ubx)
            # a start outside the box is moved into it (Ipopt would push it anyway)
            args["x0"] = np.clip(w0, lbx, ubx)
        if use_warm:
            args["lam_g0"] = lam_g0
        begin = time.perf_counter()
        out = solver_call(solver, **args)  # a Ctrl-C while Ipopt iterates is raised, not read as its status
        seconds = time.perf_counter() - begin
        st = solver.stats()
        return_status = str(st.get("return_status", "unknown"))
        if return_status == "Invalid_Option":
            raise InputError(f"`ipopt_options`: Ipopt reported Invalid_Option for {tr.ipopt_options!r}")
        w = np.asarray(out["x"]).ravel()
        lam_g = np.asarray(out["lam_g"]).ravel()
        lam_x = np.asarray(out["lam_x"]).ravel() if bounded else np.zeros(tr.size)
        ipopt_ok = bool(st.get("success", False))
        polished, report = False, {"outcome": "not tried", "rounds": 0, "iterations": 0, "seconds": 0.0}
        if problem.has_bounds and ipopt_ok and self.polish:
            # bounded in iterations and time rather than skipped for a control entering H linearly: a re-solve
            # of a bang-bang step set is kept in an iteration (catalyst mixing, Jackson's problem with radau3)
            better, report = polish(tr, P, w, lam_g, lam_x, lbx, ubx, budget=polish_budget(seconds))
            if better is not None:
                out, (w, lam_g, lam_x), polished = better[0], better[1:], True
        if problem.final_bounded and ipopt_ok and self.polish:  # the final state's bounds, held exactly
            out, w, lam_g, lam_x = polish_final(tr, P, out, w, lam_g, lam_x, lbx, ubx)
        seconds = time.perf_counter() - begin  # the main solve and the polish, whether kept or not
        # Ipopt's f can be stale after a failure: evaluate the objective at the returned point
        cost = float(out["f"]) if ipopt_ok else float(tr.objective(w, P))
        finite = bool(
            np.all(np.isfinite(w)) and np.all(np.isfinite(lam_g)) and np.all(np.isfinite(lam_x)) and math.isfinite(cost)
        )
        if finite:
            g, grad = tr.kkt(w, lam_g, lam_x, P)
            viol = float(np.max(np.abs(np.asarray(g)), initial=0.0))
            dual = float(np.max(np.abs(np.asarray(grad)), initial=0.0))
            if bounded:
                viol = max(viol, bound_residual(w, lam_x, lbx, ubx))
            lam = np.asarray(tr.nodal(w, lam_g, lam_x, P)).T.reshape(N + 1, nx)
            scale = max(1.0, float(np.max(np.abs(w), initial=0.0)), float(np.max(np.abs(lam_g), initial=0.0)))
        else:
            viol = dual = math.inf
            lam = np.full((N + 1, nx), np.nan)
            scale = 1.0
        x, u, stage_x = tr.parts(w)
        fixed = fixed_initial(problem)
        mult = -lam_g[len(fixed) : lam_g.size - problem.n_terminal].reshape(N, -1)
        lam0_multiplier = lam[0].copy()  # −λ_g of g_0 on the fixed states; the nodal λ_0 on the free ones
        lam0_multiplier[fixed] = -lam_g[: len(fixed)]
        endpoint = direct_endpoint(problem, tr.layout.last_node, w, lam_g, lam_x)
        nu_bound = None
        if problem.has_bounds:
            # ν = λ_x[u]/(Δt b_i) = −∇ᵤH at the control (no Δt factor; b = 1 for a τ-scheme)
            nu_bound = per_control(lam_x[tr.control_index], tr.step.control_weights(P, N), N)
        stats = {
            "solver": "ipopt",
            "solver_status": return_status,
            "outcome": return_status,
            "decided_by": "solver",
            "constraint_violation": viol,
            "lagrangian_gradient": dual,
            "lam_nodal": lam,
            "lam0_multiplier": lam0_multiplier,
            "equivalent_indirect_scheme": self.pairing(scheme).name,
            "warm_start": use_warm,
            "active_set_polish": polished,
            "polish": report,
            "unknowns": tr.size,
        }
        return Outcome(
            endpoint=endpoint,
            bound_multipliers=nu_bound,
            x=x,
            u=u,
            lam=lam,
            multipliers=tr.step.stage_costates(problem, P, mult),
            stages=None if stage_x is None else {"x": stage_x, "lam": tr.step.stage_costates(problem, P, mult)},
            cost=cost if finite else math.nan,
            solver_ok=ipopt_ok,
            solver_message=f"ipopt: {return_status}",
            iterations=int(st.get("iter_count", 0) or 0),
            residual=max(viol, dual),
            residual_limit=self.tol * scale,
            seconds=seconds,
            residual_detail=f"constraint violation {viol:.3e}, Lagrangian gradient {dual:.3e}",
            stats=stats,
        )


def _control_index(problem: Problem, layout: Layout, step: Step) -> np.ndarray:
    """Position in w of each control, (N s, nu), one row per stage (a shared node control twice)."""
    if step.shared_controls:
        return step.control_index(problem, layout)
    return (layout.window_offsets()[:, None, None] + step.control_offsets(problem)[None]).reshape(-1, problem.nu)
