"""The indirect method: the discrete Euler–Lagrange equations of the τ-scheme (Eq. 6), by ``casadi.rootfinder``.

Optimise, then discretise.  For n = 1 … N, with y_{n−τ} := τ y_{n−1} + (1 − τ) y_n,

    (λ_{n−1} − λ_n)/Δt = ∇ₓH(x_{n−τ}, u_n, λ_{n−τ_λ})        (adjoint)
    (x_n − x_{n−1})/Δt = f(x_{n−τ}, u_n)                        (state)
    0                  = ∇ᵤH(x_{n−τ}, u_n, λ_{n−τ_λ})           (control)
    x_0 = x0(p),  λ_N = ∇φ(x_N)

with H = L + λᵀf differentiated by CasADi.  τ_λ = τ is the paper's Eq. 6; τ_λ ≠ τ is the partitioned
scheme (τ_λ = 1 − τ is the direct transcription's pairing).

The per-step residual (`ocpstab._step`) is one SX Function mapped over the N steps in MX; Δt, τ,
τ_λ and every model parameter are inputs, so one build per N serves all of them.  Unknowns are
interleaved per step, w = [x_0, λ_0, u_1, x_1, λ_1, …, u_N, x_N, λ_N], and each step's equations are
ordered like them, which keeps the sparse LU's fill-in banded; a model with many unknowns per step
(the heat model) is factorised in an AMD order instead (``ordering``, `ocpstab.methods._indirect_system`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .._step import TAU_STEP, Layout, Step, parameter_vector, split_parameters, time_index
from ..errors import InputError
from ..linear.dichotomy import free_arc_dichotomy
from ..problem import Problem
from ..scheme import RKScheme, Scheme, as_scheme
from ._cache import cached_transcription
from ._indirect_system import residual_and_jacobian as _residual_and_jacobian  # noqa: F401 (tests, benchmarks)
from ._indirect_system import system as _system
from ._interrupt import is_interrupt, watch_interrupts
from ._rootfinders import ABSTOL_SOLVERS, ORDERINGS, ROOT_ABSTOL, ROOTFINDERS, make_rootfinder, uses_amd
from .base import Method, Outcome, Start, check_options, check_tol

__all__ = ["Indirect", "IndirectTranscription", "continuation_path"]


@dataclass(frozen=True, eq=False)
class IndirectTranscription:
    """The discrete Euler–Lagrange system of one problem at one N, ready to solve.

    Attributes
    ----------
    problem : Problem
    N : int
        Number of steps.
    layout : Layout
        The unknowns w = [z_0, local_1, z_1, …, local_N, z_N], z = (x, λ), local = u_n for a
        τ-scheme and the stages [X, Λ, U] for an s-stage one.
    residual : casadi.Function
        ``G(w, P) -> g`` with P = [Δt, τ, τ_λ, p] or [Δt, vec A, b, vec Ā, p].
    rootfinder : casadi.Function
        ``casadi.rootfinder`` of `residual`: ``(w_guess, P) -> w``, the unknowns (and the equations) in
        the order `order` (``w[order]``) when that is given.
    cost : casadi.Function
        ``(w, P) -> discrete cost``.
    control_gradient : casadi.Function
        ``(w, P) -> ∇ᵤH`` (s nu, N) at the control points.
    solver : str
        Plugin name (see `ocpstab.methods._rootfinders.ROOTFINDERS`).
    step : TauStep or RKStep
        The step the transcription is built for (`ocpstab._step.step_for`).
    order : ndarray of int or None
        The rootfinder's fill-reducing permutation of the unknowns and equations (None: the natural,
        interleaved order; see `Indirect`'s ``ordering``).
    newton_calls : int
        Rootfinder calls an attempt may make, each from the last point: 1, or on a linear-quadratic
        problem the one Newton step per call that the residual check accepts (up to 5 calls).
    """

    problem: Problem
    N: int
    layout: Layout
    residual: ca.Function
    rootfinder: ca.Function
    cost: ca.Function
    control_gradient: ca.Function
    solver: str
    step: Step = TAU_STEP
    order: np.ndarray | None = None
    newton_calls: int = 1
    time_gradient: ca.Function | None = None

    @property
    def size(self) -> int:
        """Number of unknowns."""
        return self.layout.size

    def parameters(self, dt: float, scheme: Scheme | RKScheme | float | str, values: Mapping[str, float]) -> np.ndarray:
        """The numeric parameter vector P of `scheme` (see `ocpstab._step`)."""
        return parameter_vector(self.problem, dt, as_scheme(scheme), values)

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Split the unknowns into x (N+1, nx), λ (N+1, nx), u (N s, nu)."""
        x, lam, u, _ = self.unpack_all(w)
        return x, lam, u

    def unpack_all(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict | None]:
        """x, λ, u as `unpack`, and the stage states and costates (``{"x", "lam"}``, None for a τ-scheme)."""
        nodes, local = self.layout.unpack(w)
        nx = self.problem.nx
        u, stages = self.step.indirect_parts(self.problem, local)
        return nodes[:, :nx].copy(), nodes[:, nx:].copy(), u, stages

    def pack(self, x: np.ndarray, lam: np.ndarray, local: np.ndarray, tail: np.ndarray | None = None) -> np.ndarray:
        """w from nodal x, λ, the local blocks (N, n_local; the controls u for a τ-scheme) and the tail [ν, T]."""
        return self.layout.pack(np.hstack([x, lam]), local, tail)

    def endpoint(self, w: np.ndarray) -> tuple[np.ndarray, float | None]:
        """The terminal multipliers ν (n_psi,) and the free final time T (None when T is fixed) of w."""
        tail = np.asarray(self.layout.tail(np.asarray(w, dtype=float).ravel()), dtype=float)
        npsi = self.problem.n_terminal
        return tail[:npsi].copy(), (float(tail[npsi]) if self.problem.free_time else None)


def continuation_path(alpha: float, path: Sequence[float] | str | None) -> list[float]:
    """The α values a continuation visits before the target α (validated)."""
    if path is None:
        return []
    if isinstance(path, str):
        if path != "auto":
            raise InputError(f"`continuation` must be 'auto', None or a sequence of alpha values, got {path!r}")
        start = max(1.0, 100.0 * alpha)
        k = max(1, math.ceil(2 * math.log10(start / alpha)))
        return [float(v) for v in np.geomspace(start, alpha, k + 1)[:-1]]
    if not isinstance(path, (Sequence, np.ndarray)):
        raise InputError(f"`continuation` must be 'auto', None or a sequence of alpha values, got {path!r}")
    try:
        values = [float(v) for v in path]
    except (TypeError, ValueError):
        raise InputError(f"`continuation` must be a sequence of numbers (alpha values), got {path!r}") from None
    if not values or any(not math.isfinite(v) or v <= 0 for v in values):
        raise InputError(f"`continuation` values of alpha must be positive and finite, got {path!r}")
    return [v for v in values if v != alpha]


def _root_call(tr: IndirectTranscription, w0: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, bool, str, int | None]:
    """One call of the rootfinder from w0: (w, its success, its status, its iteration count), w in the natural order."""
    with watch_interrupts():  # a Ctrl-C while it iterates is raised, never read as the solver's failure
        try:
            out = np.asarray(tr.rootfinder(w0 if tr.order is None else w0[tr.order], P)).ravel()
            stats = tr.rootfinder.stats()
            ok = bool(stats.get("success", False))
            inner = stats.get("nlpsol") if isinstance(stats.get("nlpsol"), dict) else {}
            msg = str(stats.get("return_status", inner.get("return_status", "unknown")))
            count = stats.get("iter_count", inner.get("iter_count"))
            iters = int(count) if count is not None else None  # kinsol reports no count
        except RuntimeError as exc:  # a plugin that raises despite error_on_fail=False
            if is_interrupt(exc):
                raise KeyboardInterrupt from None
            text = str(exc).strip()
            return np.full(tr.size, np.nan), False, text.splitlines()[-1] if text else "error", 0
    if tr.order is None:
        return out, ok, msg, iters
    w = np.empty_like(out)
    w[tr.order] = out
    return w, ok, msg, iters


def _residual(tr: IndirectTranscription, w: np.ndarray, P: np.ndarray) -> float:
    """Max-norm of the discrete equations at w (natural order), evaluated independently of the solver."""
    if not np.all(np.isfinite(w)):
        return math.inf
    return float(np.max(np.abs(np.asarray(tr.residual(w, P)).ravel()), initial=0.0))


@dataclass(frozen=True)
class _Attempt:
    w: np.ndarray
    solver_ok: bool
    solver_message: str
    iterations: int | None
    residual: float
    seconds: float
    #: What the message says of the solver: its own status, or "solved" where the check above it decided.
    outcome: str = ""


def _residual_limit(w: np.ndarray, tol: float) -> float:
    """Accepted max-norm residual: `tol` scaled by the size of the solution.

    This is the one criterion of an indirect solve.  The rootfinder is asked for more (an absolute
    ``abstol`` of min(`ROOT_ABSTOL`, tol) ≤ this limit), but its round-off floor grows like
    ε‖w‖/Δt, above ``abstol`` at large N (N = 1e6 on the jellyfish: 3.6e-10), where Newton then
    stops at ``max_iter``: a point that meets this limit is accepted whatever the rootfinder said,
    and one that does not is refused whatever it said (see `Indirect._attempt`).
    """
    scale = float(np.max(np.abs(w), initial=1.0)) if np.all(np.isfinite(w)) else 1.0
    return tol * max(1.0, scale)


def _free_arcs_lose_dichotomy(problem: Problem, P: np.ndarray) -> bool:
    """For a linear-quadratic problem with control bounds: whether its free-arc transfer matrix has lost the dichotomy.

    P is a τ-scheme's parameter vector [Δt, τ, τ_λ, p]; see `ocpstab.linear.dichotomy.free_arc_dichotomy`.
    """
    if not (problem.linear_quadratic and problem.has_bounds):
        return False
    dt, tau, tau_lam, p = split_parameters(P)
    values = dict(zip(problem.parameter_names, (float(v) for v in p)))
    counts = free_arc_dichotomy(problem, float(dt), Scheme(float(tau), float(tau_lam)), values)
    return counts is not None and counts[0] != counts[1]


def _endpoint_values(tr: IndirectTranscription, w: np.ndarray, P: np.ndarray, lam: np.ndarray, x: np.ndarray) -> dict:
    """The endpoint outputs of an indirect solution: ν, the final-state bound multipliers, T and its multiplier.

    The bound multiplier of a final state is λ_N − ∇ₓΦ(x_N, ν) (zero where the state is inside its bounds);
    that of T is −∂ℒ/∂T (zero where T is inside [T_min, T_max]).
    """
    problem = tr.problem
    nu, T = tr.endpoint(w)
    out: dict = {"terminal_multipliers": nu, "final_time": T}
    finite = bool(np.all(np.isfinite(w)))
    Pe = np.array(P, dtype=float)
    if T is not None:
        Pe[0], Pe[time_index(problem, Pe)] = T / tr.N, T
    p = Pe[len(Pe) - problem.p.numel() :]
    if problem.final_bounded:
        if finite:
            dPhi = np.asarray(problem.functions["terminal"](x[-1], nu, p)[0], dtype=float).ravel()
            lo, hi = (np.asarray(v, dtype=float).ravel() for v in problem.functions["final_bounds"](p))
            mult = lam[-1] - dPhi
            # exact zeros inside the bounds, where the transversality row is λ_N − ∇ₓΦ = 0 itself
            margin = 1e-9 * np.maximum(1.0, np.abs(x[-1]))
            inside = (~np.isfinite(lo) | (x[-1] > lo + margin)) & (~np.isfinite(hi) | (x[-1] < hi - margin))
            out["final_bound_multipliers"] = np.where(inside, 0.0, mult)
        else:
            out["final_bound_multipliers"] = np.full(problem.nx, np.nan)
    if T is not None:
        out["time_multiplier"] = -float(tr.time_gradient(w, P)) if finite else math.nan
    return out


#: Options of the Ipopt fallback of ``continuation="auto"`` (bounded effort).
FALLBACK_OPTIONS = {"nlpsol_options": {"ipopt.max_iter": 200}}


@dataclass(frozen=True)
class Indirect(Method):
    """The indirect method: the discrete Euler–Lagrange equations solved by ``casadi.rootfinder``.

    Parameters
    ----------
    solver : {"newton", "fast_newton", "kinsol", "ipopt"}
        Rootfinder plugin; ``ipopt`` is ``casadi.nlpsol`` used as a rootfinder.
    solver_options : mapping, optional
        Options passed to the plugin (merged over ocpstab's defaults).
    continuation : "auto", sequence of float or None
        Continuation in α.  ``"auto"`` (default): solve directly and, only if that fails, walk α
        down from max(1, 100 α) in half-decade steps, each solve warm-started from the previous one
        (halving a step that fails, at most six times per step and 4 × steps + 24 attempts in all);
        if that fails too, Ipopt as the rootfinder from the initial guess, polished by `solver`
        (``stats["fallback"] = "ipopt"``).  A sequence gives the α path explicitly (the target α is
        appended).  None: one attempt.  Linear-quadratic problems are solved in one attempt.
    tol : float
        Accepted max-norm residual of the discrete equations, relative to max(1, ‖w‖∞), checked
        independently of the solver's own report: the one criterion of success.  The solver's own
        stopping tolerance is set no looser than it (``abstol`` = min(1e-10, tol)); a solver that
        stops short of that target (at the round-off floor of a large N) at a point within `tol`
        has solved the equations, and one that claims success above `tol` has not.  On a
        linear-quadratic problem Newton's method makes one step per rootfinder call: the first
        step solves the linear equations and is accepted when it meets `tol` (up to four more
        refine a point that does not), so the Jacobian is factorised once.
    ordering : {"auto", "amd", "natural"}
        The order in which ``newton``'s sparse LU (``csparse``, the default ``linear_solver``)
        factorises the equations: ``"natural"`` (unknowns interleaved per step, a banded matrix),
        ``"amd"`` (one symmetric approximate-minimum-degree permutation of the unknowns and the
        equations, computed once per build), ``"auto"`` (default: ``"amd"`` from
        `ocpstab.methods._rootfinders.AMD_MIN_BLOCK` unknowns per step on, as for the heat model,
        whose band would fill 120 · nx² · N bytes).  The other plugins and linear solvers order
        for themselves.
    """

    solver: str = field(default="newton", metadata={"build": True})
    solver_options: Any = field(default=None, metadata={"build": True})
    continuation: Any = "auto"
    tol: float = 1e-8
    ordering: str = field(default="auto", metadata={"build": True})

    name = "indirect"
    multistage = True
    failure_advice = (
        "Try continuation='auto', a guess (for example the direct solution: "
        "ocpstab.solve_indirect_from_direct), or another solver (solver='ipopt')."
    )

    def __post_init__(self) -> None:
        if not isinstance(self.solver, str) or self.solver not in ROOTFINDERS:
            raise InputError(f"`solver` must be one of {', '.join(ROOTFINDERS)}, got {self.solver!r}")
        object.__setattr__(self, "solver_options", check_options(self.solver_options, "solver_options"))
        object.__setattr__(self, "tol", check_tol(self.tol))
        continuation_path(1.0, self.continuation)  # validate the form before any work
        if not isinstance(self.ordering, str) or self.ordering not in ORDERINGS:
            raise InputError(f"`ordering` must be one of {', '.join(ORDERINGS)}, got {self.ordering!r}")
        if isinstance(self.continuation, (list, np.ndarray)):
            object.__setattr__(self, "continuation", tuple(float(v) for v in self.continuation))

    def transcribe(self, problem: Problem, N: int) -> IndirectTranscription:
        return self.build(problem, N, TAU_STEP)

    def build(self, problem: Problem, N: int, step: Step = TAU_STEP) -> IndirectTranscription:
        problem.require_regular_control("the indirect method")
        layout = step.indirect_layout(problem, N)
        options = dict(self.solver_options)
        system = _system(problem, layout, step, uses_amd(self.ordering, layout.n_block, self.solver, options))
        calls = 1
        if problem.is_linear_quadratic and self.solver in ("newton", "fast_newton"):
            # One Newton step solves a linear system: the rootfinder makes one per call and the residual
            # check accepts it (a second Jacobian evaluation only to confirm it would cost as much again);
            # a few more calls refine a point that misses `tol`.  Beyond that Newton only chases round-off
            # (e.g. where the discrete problem is numerically singular).
            if "max_iter" not in options:
                options["max_iter"], calls = 1, 5
            if self.solver == "newton":
                options.setdefault("line_search", False)  # nothing to search on a linear system
        elif problem.linear_quadratic and self.solver == "newton":
            # linear-quadratic with control bounds: piecewise linear equations, for which the full semismooth
            # Newton step is the method (on the bounded jellyfish over dt 0.02-0.2, alpha 1e-5-0.1: median 7
            # iterations against 15 with a line search, and 18x less time)
            options.setdefault("line_search", False)
        if self.solver in ABSTOL_SOLVERS and self.tol < ROOT_ABSTOL:
            options.setdefault("abstol", self.tol)  # the rootfinder's target never looser than `tol`
        rf = make_rootfinder(self.solver, system.root_residual, options, jacobian=system.root_jacobian)
        return IndirectTranscription(
            problem, N, layout, system.residual, rf, system.cost, system.control_gradient, self.solver, step,
            system.order, calls, system.time_gradient,
        )  # fmt: skip

    def cache_key(self) -> str:
        """`Method.cache_key`, with the rootfinder's tolerance when `tol` sets it (below `ROOT_ABSTOL`)."""
        key = super().cache_key()
        return key if self.tol >= ROOT_ABSTOL else f"{key}|abstol={self.tol!r}"

    # ------------------------------------------------------------------ solving
    def _vector(self, tr: IndirectTranscription, start: Start, P: np.ndarray) -> np.ndarray:
        if start.vector is not None:
            if start.vector.size != tr.size:
                raise InputError(f"`guess` vector must have {tr.size} entries for N = {tr.N}, got {start.vector.size}")
            return start.vector
        lam = start.lam if start.lam is not None else np.zeros_like(start.x)
        problem = tr.problem
        tail = []
        if problem.n_terminal:
            nu = start.terminal_multipliers
            tail.append(np.zeros(problem.n_terminal) if nu is None else np.asarray(nu, dtype=float).ravel())
        if problem.free_time:
            tail.append([float(P[time_index(problem, P)])])  # the horizon: the initial guess of T
        end = np.concatenate(tail) if tail else None
        return tr.pack(start.x, lam, tr.step.indirect_local(problem, P, start.x, lam, start.u), end)

    def _attempt(self, tr: IndirectTranscription, w0: np.ndarray, P: np.ndarray) -> _Attempt:
        begin = time.perf_counter()
        w, ok, msg, iters = _root_call(tr, w0, P)
        res, calls = _residual(tr, w, P), 1
        while calls < tr.newton_calls and not ok and not res <= _residual_limit(w, self.tol) and math.isfinite(res):
            w, ok, msg, more = _root_call(tr, w, P)  # one more Newton step from the last point
            iters = None if iters is None or more is None else iters + more
            res, calls = _residual(tr, w, P), calls + 1
        seconds = time.perf_counter() - begin
        limit = _residual_limit(w, self.tol)
        if not ok and res <= limit:
            # stopped short of its own, tighter target (at the round-off floor of a large system, or after the
            # one Newton step that solves linear equations): the point solves the equations to the one
            # criterion, checked above
            if tr.newton_calls > 1:  # linear equations: one Newton step is the solve, checked here
                steps = "1 Newton step" if calls == 1 else f"{calls} Newton steps"
                note = f"solved ({steps} on the linear equations, residual {res:.3e} <= {limit:.3e})"
            else:
                note = f"{msg} at a residual within tolerance ({res:.3e} <= {limit:.3e}; its own target was tighter)"
            return _Attempt(w, True, msg, iters, res, seconds, note)
        return _Attempt(w, ok, msg, iters, res, seconds, msg)

    def _accepted(self, a: _Attempt) -> bool:
        return a.solver_ok and math.isfinite(a.residual) and a.residual <= _residual_limit(a.w, self.tol)

    def run(self, tr: IndirectTranscription, P: np.ndarray, start: Start, scheme: Scheme | RKScheme) -> Outcome:
        problem = tr.problem
        w0 = self._vector(tr, start, P)
        attempts = [self._attempt(tr, w0, P)]
        final, path_done = attempts[-1], []
        # Newton is exact in one step on a linear-quadratic problem: continuation cannot help.  Nor where a
        # linear-quadratic problem with bounds has lost the dichotomy on its free arcs: no alpha path makes that
        # discrete problem well posed, and semismooth Newton only cycles among active sets there.
        if (
            not self._accepted(final)
            and self.continuation is not None
            and not problem.is_linear_quadratic
            and not (scheme.kind == "tau" and _free_arcs_lose_dichotomy(problem, P))
        ):
            final, path_done = self._continue(tr, w0, P, attempts, final)
        fallback = None
        if (
            not self._accepted(final)
            and self.continuation == "auto"
            and self.solver != "ipopt"
            and not problem.linear_quadratic
        ):
            # Last resort: Ipopt as the rootfinder (robust far from the solution), then polish with `solver`.
            # Not for a linear-quadratic problem with control bounds: its equations are piecewise linear, the
            # semismooth Newton and the continuation are what solves them, and Ipopt on the nonsmooth
            # projection equation only spends effort where the discrete problem itself is ill-posed.
            ipopt = Indirect(solver="ipopt", solver_options=FALLBACK_OPTIONS, continuation=None, tol=self.tol)
            rough_tr, _ = cached_transcription(ipopt, problem, tr.N, tr.step)
            rough = ipopt._attempt(rough_tr, w0, P)
            attempts.append(rough)
            if math.isfinite(rough.residual):
                polished = self._attempt(tr, rough.w, P)
                attempts.append(polished)
                if self._accepted(polished):
                    final, fallback = polished, "ipopt"
        x, lam, u, stages = tr.unpack_all(final.w)
        finite = bool(np.all(np.isfinite(final.w)))
        stats: dict[str, Any] = {
            "solver": tr.solver,
            "solver_status": final.solver_message,
            # what decided the outcome, as the message says: the solver's own status, or the residual check
            "outcome": final.outcome or final.solver_message,
            "decided_by": "solver" if final.outcome in ("", final.solver_message) else "residual check",
            "attempts": len(attempts),
            "continuation": list(path_done),
            "unknowns": tr.size,
        }
        if fallback is not None:
            stats["fallback"] = fallback
        counts = [a.iterations for a in attempts]
        nu_bound = None
        if problem.has_bounds and finite:
            nu_bound = -np.asarray(tr.control_gradient(final.w, P)).T.reshape(u.shape[0], problem.nu)
        endpoint = _endpoint_values(tr, final.w, P, lam, x) if problem.has_endpoint_conditions else None
        return Outcome(
            endpoint=endpoint,
            stages=stages,
            bound_multipliers=nu_bound,
            x=x,
            u=u,
            lam=lam,
            multipliers=None,
            cost=float(tr.cost(final.w, P)) if finite else math.nan,
            solver_ok=final.solver_ok,
            solver_message=f"{tr.solver}: {final.outcome or final.solver_message}",
            iterations=None if any(c is None for c in counts) else sum(counts),
            residual=final.residual,
            residual_limit=_residual_limit(final.w, self.tol),
            seconds=sum(a.seconds for a in attempts),
            residual_detail="max-norm of the discrete Euler–Lagrange equations",
            stats=stats,
        )

    def _continue(self, tr, w0, P, attempts, final):
        """Walk the control weight α down to the target, each solve warm-started from the last accepted one."""
        if tr.problem.control_weight is None:
            return final, []  # no control weight to continue in
        alpha_index = len(P) - tr.problem.p.numel() + tr.problem.parameter_names.index(tr.problem.control_weight)
        alpha = float(P[alpha_index])
        queue = [*continuation_path(alpha, self.continuation), alpha]
        total = len(queue)
        w, prev_alpha, splits, done = w0, None, 0, []
        while queue:
            a = queue[0]
            Pa = P.copy()
            Pa[alpha_index] = a
            att = self._attempt(tr, w, Pa)
            attempts.append(att)
            if self._accepted(att):
                w, prev_alpha, splits = att.w, a, 0
                done.append(a)
                queue.pop(0)
                continue
            # at most 6 halvings of one continuation step, and a bounded total effort; an iterate that
            # overflowed says the discrete problem at this alpha is beyond floating point: no smaller step helps
            if prev_alpha is None or splits >= 6 or len(attempts) > 4 * total + 24 or not np.all(np.isfinite(att.w)):
                break
            splits += 1
            queue.insert(0, math.sqrt(prev_alpha * a))
        return (attempts[-1] if done and done[-1] == alpha else final), done
