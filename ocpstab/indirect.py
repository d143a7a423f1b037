"""Indirect transcription: the discrete Euler–Lagrange equations of the τ-scheme (Eq. 6).

Optimise, then discretise.  For n = 1 … N, with y_{n−τ} := τ y_{n−1} + (1 − τ) y_n,

    (λ_{n−1} − λ_n)/Δt = ∇ₓH(x_{n−τ}, u_n, λ_{n−τ_λ})        (adjoint)
    (x_n − x_{n−1})/Δt = f(x_{n−τ}, u_n)                        (state)
    0                  = ∇ᵤH(x_{n−τ}, u_n, λ_{n−τ_λ})           (control)
    x_0 = x0(p),  λ_N = ∇φ(x_N)

with H = L + λᵀf differentiated by CasADi.  τ_λ = τ is the paper's Eq. 6; τ_λ ≠ τ is
the partitioned scheme (τ_λ = 1 − τ is the direct transcription's pairing).

The per-step residual is one SX Function mapped over the N steps in MX; Δt, τ, τ_λ
and every model parameter are inputs, so one build per N serves all of them.
Unknowns are interleaved per step, w = [x_0, λ_0, u_1, x_1, λ_1, …, u_N, x_N, λ_N],
which keeps the sparse LU's fill-in banded.
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ._solvers import make_rootfinder
from .errors import InputError
from .problem import Problem
from .result import Result, Status
from .scheme import MP, Scheme, as_scheme, tau_point

__all__ = ["IndirectTranscription", "solve_indirect", "step_residual", "transcribe_indirect"]


def step_residual(problem: Problem) -> ca.Function:
    """The per-step residual of the discrete Euler–Lagrange equations.

    Returns
    -------
    casadi.Function
        ``(z_prev, z_next, u, dt, tau, tau_lam, p) -> r`` with z = (x, λ) and
        r = (adjoint (nx), state (nx), control (nu)).
    """
    nx, nu, npar = problem.nx, problem.nu, problem.p.numel()
    zp = ca.SX.sym("z_prev", 2 * nx)
    zn = ca.SX.sym("z_next", 2 * nx)
    u = ca.SX.sym("u", nu)
    dt, tx, tl = ca.SX.sym("dt"), ca.SX.sym("tau"), ca.SX.sym("tau_lam")
    p = ca.SX.sym("p", npar)
    xm = tau_point(zp[:nx], zn[:nx], tx)
    lm = tau_point(zp[nx:], zn[nx:], tl)
    f, hx, hu, _ = problem.functions["ham"](xm, u, lm, p)
    r = ca.vertcat((zp[nx:] - zn[nx:]) / dt - hx, (zn[:nx] - zp[:nx]) / dt - f, hu)
    return ca.Function(
        "step_residual", [zp, zn, u, dt, tx, tl, p], [r], ["z_prev", "z_next", "u", "dt", "tau", "tau_lam", "p"], ["r"]
    )


def _step_cost(problem: Problem) -> ca.Function:
    nx = problem.nx
    xp, xn = ca.SX.sym("x_prev", nx), ca.SX.sym("x_next", nx)
    u, dt, tx = ca.SX.sym("u", problem.nu), ca.SX.sym("dt"), ca.SX.sym("tau")
    p = ca.SX.sym("p", problem.p.numel())
    L = problem.functions["L"](tau_point(xp, xn, tx), u, p)
    return ca.Function("step_cost", [xp, xn, u, dt, tx, p], [dt * L])


@dataclass(frozen=True, eq=False)
class IndirectTranscription:
    """The discrete Euler–Lagrange system of one problem at one N, ready to solve.

    Attributes
    ----------
    problem : Problem
    N : int
        Number of steps.
    residual : casadi.Function
        ``G(w, P) -> g`` with P = [Δt, τ, τ_λ, p].
    rootfinder : casadi.Function
        ``casadi.rootfinder`` of `residual`: ``(w_guess, P) -> w``.
    cost : casadi.Function
        ``(w, P) -> discrete cost``.
    solver : str
        Plugin name (see :data:`ocpstab._solvers.ROOTFINDERS`).
    build_s : float
        Seconds the build took.
    """

    problem: Problem
    N: int
    residual: ca.Function
    rootfinder: ca.Function
    cost: ca.Function
    solver: str
    build_s: float

    @property
    def size(self) -> int:
        """Number of unknowns."""
        return 2 * self.problem.nx + self.N * (self.problem.nu + 2 * self.problem.nx)

    def parameters(self, dt: float, scheme: Scheme, values: Mapping[str, float]) -> np.ndarray:
        """The numeric parameter vector P = [Δt, τ, τ_λ, p]."""
        return np.concatenate([[dt, scheme.tau_x, scheme.tau_lam], self.problem.parameter_vector(values)])

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Split the unknowns into x (N+1, nx), λ (N+1, nx), u (N, nu)."""
        nx, nu = self.problem.nx, self.problem.nu
        w = np.asarray(w, dtype=float).ravel()
        blocks = w[2 * nx :].reshape(self.N, nu + 2 * nx)
        x = np.vstack([w[:nx], blocks[:, nu : nu + nx]])
        lam = np.vstack([w[nx : 2 * nx], blocks[:, nu + nx :]])
        return x, lam, blocks[:, :nu].copy()

    def pack(self, x: np.ndarray, lam: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`unpack`; checks shapes."""
        nx, nu, N = self.problem.nx, self.problem.nu, self.N
        x = np.asarray(x, dtype=float).reshape(-1, nx) if np.size(x) == (N + 1) * nx else None
        lam = np.asarray(lam, dtype=float).reshape(-1, nx) if np.size(lam) == (N + 1) * nx else None
        u = np.asarray(u, dtype=float).reshape(-1, nu) if np.size(u) == N * nu else None
        if x is None or lam is None or u is None:
            raise InputError(f"`guess` must hold x ({N + 1}, {nx}), lam ({N + 1}, {nx}) and u ({N}, {nu}) for N = {N}")
        blocks = np.hstack([u, x[1:], lam[1:]])
        return np.concatenate([x[0], lam[0], blocks.ravel()])


_CACHE: dict[tuple, IndirectTranscription] = {}
_CACHE_LOCK = threading.Lock()


def transcribe_indirect(
    problem: Problem, N: int, *, solver: str = "newton", solver_options: Mapping[str, Any] | None = None
) -> IndirectTranscription:
    """Build (or fetch from the cache) the indirect transcription at N steps.

    Parameters
    ----------
    problem : Problem
    N : int
        Number of steps, ≥ 1.
    solver : {"newton", "fast_newton", "kinsol", "ipopt"}
        Rootfinder plugin; ``ipopt`` is ``casadi.nlpsol`` used as a rootfinder.
    solver_options : mapping, optional
        Options passed to the plugin (merged over ocpstab's defaults).

    Returns
    -------
    IndirectTranscription
    """
    if isinstance(N, bool) or not isinstance(N, (int, np.integer)) or N < 1:
        raise InputError(f"`N` must be an integer ≥ 1, got {N!r}")
    N = int(N)
    key = (id(problem), N, solver, json.dumps(solver_options or {}, sort_keys=True, default=str))
    with _CACHE_LOCK:
        hit = _CACHE.get(key)
    if hit is not None and hit.problem is problem:
        return hit
    start = time.perf_counter()
    nx, nu = problem.nx, problem.nu
    nz, nc = 2 * nx, nu + 2 * nx
    w = ca.MX.sym("w", nz + N * nc)
    P = ca.MX.sym("P", 3 + problem.p.numel())
    dt, tx, tl, p = P[0], P[1], P[2], P[3:]
    z0 = w[:nz]
    blocks = ca.reshape(w[nz:], nc, N)
    U, Z = blocks[:nu, :], blocks[nu:, :]
    Zprev = ca.horzcat(z0, Z[:, : N - 1]) if N > 1 else z0
    R = step_residual(problem).map(N)(Zprev, Z, U, dt, tx, tl, p)
    xN = Z[:nx, N - 1]
    g = ca.vertcat(
        z0[:nx] - problem.functions["x0"](p),
        ca.vec(R),
        Z[nx:, N - 1] - problem.functions["dphi"](xN, p),
    )
    G = ca.Function("G", [w, P], [g], ["w", "P"], ["g"])
    rf = make_rootfinder(solver, G, solver_options)
    Xprev = ca.horzcat(z0[:nx], Z[:nx, : N - 1]) if N > 1 else z0[:nx]
    J = ca.sum2(_step_cost(problem).map(N)(Xprev, Z[:nx, :], U, dt, tx, p)) + problem.functions["phi"](xN, p)
    cost = ca.Function("cost", [w, P], [J])
    tr = IndirectTranscription(problem, N, G, rf, cost, solver, time.perf_counter() - start)
    with _CACHE_LOCK:
        if len(_CACHE) > 64:
            _CACHE.clear()
        _CACHE[key] = tr
    return tr


# ---------------------------------------------------------------------- solving
def _default_guess(tr: IndirectTranscription, P: np.ndarray) -> np.ndarray:
    """The initial state x0(p) held over the horizon, zero costates and controls.

    Zero states would put a nonlinear model at a singular point (the pendulum's spring
    length l = 0 gives NaN); the held initial state is where the trajectory starts.
    """
    nx, N = tr.problem.nx, tr.N
    x0 = np.asarray(tr.problem.functions["x0"](P[3:]), dtype=float).ravel()
    return tr.pack(np.tile(x0, (N + 1, 1)), np.zeros((N + 1, nx)), np.zeros((N, tr.problem.nu)))


def _guess_vector(tr: IndirectTranscription, guess: Any, P: np.ndarray) -> np.ndarray:
    if guess is None:
        return _default_guess(tr, P)
    if isinstance(guess, Result):
        lam = guess.lam
        if lam.shape[0] != tr.N + 1:  # direct costates live at τ-points: no nodal guess
            lam = np.zeros((tr.N + 1, tr.problem.nx))
        return tr.pack(guess.x, lam, guess.u)
    if isinstance(guess, Mapping):
        missing = {"x", "lam", "u"} - set(guess)
        if missing:
            raise InputError(f"`guess` mapping lacks keys {sorted(missing)}; it needs x, lam and u")
        return tr.pack(guess["x"], guess["lam"], guess["u"])
    arr = np.asarray(guess, dtype=float).ravel()
    if arr.size != tr.size:
        raise InputError(f"`guess` vector must have {tr.size} entries for N = {tr.N}, got {arr.size}")
    return arr


@dataclass(frozen=True)
class _Attempt:
    w: np.ndarray
    solver_ok: bool
    solver_message: str
    iterations: int
    residual: float
    seconds: float


def _attempt(tr: IndirectTranscription, w0: np.ndarray, P: np.ndarray) -> _Attempt:
    start = time.perf_counter()
    try:
        w = np.asarray(tr.rootfinder(w0, P)).ravel()
        stats = tr.rootfinder.stats()
        ok = bool(stats.get("success", False))
        msg = str(stats.get("return_status", "unknown"))
        iters = int(stats.get("iter_count", stats.get("n_iter", 0)) or 0)
    except RuntimeError as exc:  # a plugin that raises despite error_on_fail=False
        w = np.full(tr.size, np.nan)
        ok, msg, iters = False, str(exc).strip().splitlines()[-1] if str(exc).strip() else "error", 0
    seconds = time.perf_counter() - start
    if np.all(np.isfinite(w)):
        res = float(np.max(np.abs(np.asarray(tr.residual(w, P)).ravel()), initial=0.0))
    else:
        res = math.inf
    return _Attempt(w, ok, msg, iters, res, seconds)


def residual_tolerance(w: np.ndarray, tol: float) -> float:
    """Accepted max-norm residual: `tol` scaled by the size of the solution."""
    scale = float(np.max(np.abs(w), initial=1.0)) if np.all(np.isfinite(w)) else 1.0
    return tol * max(1.0, scale)


def _accepted(a: _Attempt, tol: float) -> bool:
    return a.solver_ok and math.isfinite(a.residual) and a.residual <= residual_tolerance(a.w, tol)


def _continuation_path(alpha: float, path: Sequence[float] | str | None) -> list[float]:
    if path is None:
        return []
    if isinstance(path, str):
        if path != "auto":
            raise InputError(f"`continuation` must be 'auto', None or a sequence of alpha values, got {path!r}")
        start = max(1.0, 100.0 * alpha)
        k = max(1, math.ceil(2 * math.log10(start / alpha)))
        return [float(v) for v in np.geomspace(start, alpha, k + 1)[:-1]]
    values = [float(v) for v in path]
    if not values or any(not math.isfinite(v) or v <= 0 for v in values):
        raise InputError("`continuation` values of alpha must be positive and finite")
    return [v for v in values if v != alpha]


#: Options of the Ipopt fallback of ``continuation="auto"`` (bounded effort).
_FALLBACK_OPTIONS = {"nlpsol_options": {"ipopt.max_iter": 200}}


def solve_indirect(
    problem: Problem,
    dt: float,
    scheme: Scheme | float | str = MP,
    params: Mapping[str, object] | None = None,
    *,
    guess: Any = None,
    continuation: Sequence[float] | str | None = "auto",
    solver: str = "newton",
    solver_options: Mapping[str, Any] | None = None,
    tol: float = 1e-8,
) -> Result:
    """Solve the indirect τ-scheme with ``casadi.rootfinder``.

    Parameters
    ----------
    problem : Problem
    dt : float
        Time step Δt; must divide T.
    scheme : Scheme, float or str
        The τ-scheme (a Scheme, a τ value, or ``"MP"``, ``"iE"``, ``"eE"``).
    params : mapping, optional
        Parameter values overriding the defaults (``alpha`` among them).
    guess : Result, mapping or array, optional
        Initial guess: a result of the same N (its nodal costates are used when it has
        them), a mapping with ``x``, ``lam``, ``u``, or the raw unknown vector.
        By default x0(p) held constant, zero costates and controls.
    continuation : "auto", sequence of float or None
        Continuation in α.  ``"auto"`` (default): solve directly and, only if that
        fails, walk α down from max(1, 100 α) in half-decade steps, each solve
        warm-started from the previous one (halving a step that fails, at most six
        times per step and 4 × steps + 24 attempts in all); if that fails too, Ipopt as the rootfinder from the initial
        guess, polished by `solver` (``stats["fallback"] = "ipopt"``).  A sequence
        gives the α path explicitly (the target α is appended).  None: one attempt.
        Without `guess`, every solve starts from the initial state x0(p) held over
        the horizon with zero costates and controls.
    solver : {"newton", "fast_newton", "kinsol", "ipopt"}
    solver_options : mapping, optional
    tol : float
        Accepted max-norm residual of the discrete equations, relative to
        max(1, ‖w‖∞), checked independently of the solver's own report.

    Returns
    -------
    Result
        ``success`` is false, with the status and the solver's message, when the
        solver fails, the residual is above tolerance or the solution is not finite.
    """
    scheme = as_scheme(scheme)
    values = problem.values(params)
    N = problem.steps(values, dt)
    dt = float(dt)
    built_before = (id(problem), N, solver, json.dumps(solver_options or {}, sort_keys=True, default=str)) in _CACHE
    tr = transcribe_indirect(problem, N, solver=solver, solver_options=solver_options)
    build_s = 0.0 if built_before else tr.build_s
    alpha = values["alpha"]
    P = tr.parameters(dt, scheme, values)
    w0 = _guess_vector(tr, guess, P)
    attempts = [_attempt(tr, w0, P)]
    path_done: list[float] = []
    final = attempts[-1]
    # Newton is exact in one step on a linear-quadratic problem: continuation cannot help.
    if not _accepted(final, tol) and continuation is not None and not tr.problem.is_linear_quadratic:
        path = [*_continuation_path(alpha, continuation), alpha]
        w = w0
        prev_alpha = None
        queue = list(path)
        splits = 0
        while queue:
            a = queue[0]
            att = _attempt(tr, w, tr.parameters(dt, scheme, {**values, "alpha": a}))
            attempts.append(att)
            if _accepted(att, tol):
                w = att.w
                path_done.append(a)
                prev_alpha = a
                queue.pop(0)
                splits = 0
                continue
            # at most 6 halvings of one continuation step, and a bounded total effort
            if prev_alpha is None or splits >= 6 or len(attempts) > 4 * len(path) + 24:
                break
            splits += 1
            queue.insert(0, math.sqrt(prev_alpha * a))
        final = attempts[-1] if path_done and path_done[-1] == alpha else final
    fallback = None
    if not _accepted(final, tol) and continuation == "auto" and solver != "ipopt" and not problem.is_linear_quadratic:
        # Last resort: Ipopt as the rootfinder (robust far from the solution), then polish with `solver`.
        ipopt = transcribe_indirect(problem, N, solver="ipopt", solver_options=_FALLBACK_OPTIONS)
        rough = _attempt(ipopt, w0, P)
        attempts.append(rough)
        if math.isfinite(rough.residual):
            polished = _attempt(tr, rough.w, P)
            attempts.append(polished)
            if _accepted(polished, tol):
                final, fallback = polished, "ipopt"
    result = _result(tr, final, P, scheme, values, dt, build_s, attempts, path_done, tol)
    if fallback is not None:
        result.stats["fallback"] = fallback
    return result


def _result(
    tr: IndirectTranscription,
    a: _Attempt,
    P: np.ndarray,
    scheme: Scheme,
    values: Mapping[str, float],
    dt: float,
    build_s: float,
    attempts: Sequence[_Attempt],
    path: Sequence[float],
    tol: float,
) -> Result:
    x, lam, u = tr.unpack(a.w)
    t = np.linspace(0.0, tr.N * dt, tr.N + 1)
    finite = bool(np.all(np.isfinite(a.w)))
    cost = float(tr.cost(a.w, P)) if finite else math.nan
    limit = residual_tolerance(a.w, tol)
    if not finite:
        status = Status.NONFINITE
    elif not a.solver_ok:
        status = Status.SOLVER_FAILED
    elif not (a.residual <= limit):
        status = Status.RESIDUAL
    else:
        status = Status.SUCCESS
    message = f"{tr.solver}: {a.solver_message}. {status.explanation}"
    if status is Status.RESIDUAL:
        message += f" (residual {a.residual:.3e} > {limit:.3e})"
    stats = {
        "solver": tr.solver,
        "solver_status": a.solver_message,
        "attempts": len(attempts),
        "continuation": list(path),
        "residual_tolerance": limit,
        "unknowns": tr.size,
        "build_cached": build_s == 0.0,
    }
    return Result(
        t=t,
        x=x,
        u=u,
        t_u=t[1:] - scheme.tau_x * dt,
        lam=lam,
        t_lam=t.copy(),
        cost=cost,
        success=status is Status.SUCCESS,
        status=status,
        message=message,
        iterations=sum(at.iterations for at in attempts),
        residual=a.residual,
        build_s=build_s,
        solve_s=sum(at.seconds for at in attempts),
        method="indirect",
        scheme=scheme,
        params=dict(values),
        dt=dt,
        model=tr.problem.name,
        stats=stats,
    )
