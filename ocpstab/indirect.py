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
import numbers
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


def _nested_map(fun: ca.Function, N: int, reduce_in: list[int]) -> ca.Function:
    """``fun`` mapped over N, as two nested serial maps (cheaper to build than one flat map)."""
    a = max(1, int(math.sqrt(N)))
    while N % a:
        a -= 1
    if a == 1 or a == N:
        return fun.map("steps", "serial", N, reduce_in, [])
    return fun.map("inner", "serial", a, reduce_in, []).map("steps", "serial", N // a, reduce_in, [])


def _residual_and_jacobian(problem: Problem, N: int) -> tuple[ca.Function, ca.Function]:
    """The residual G(w, P) and its Jacobian assembled blockwise from a mapped per-step Jacobian.

    Notes
    -----
    Letting CasADi differentiate the mapped residual costs ~50 µs/step to build; the
    per-step Jacobian is instead taken with respect to the contiguous unknowns
    [z_{n-1}, u_n, z_n] of step n, mapped over the steps, and its nonzeros are placed
    into the global sparsity pattern computed once with numpy.  The Jacobian is the
    same to the last bit (tests compare it with CasADi's own).
    """
    nx, nu = problem.nx, problem.nu
    nz, nc = 2 * nx, nu + 2 * nx
    n = nz + N * nc
    npar = problem.p.numel()
    step = step_residual(problem)
    zp, zn, u = ca.SX.sym("zp", nz), ca.SX.sym("zn", nz), ca.SX.sym("u", nu)
    dt, tx, tl, p = ca.SX.sym("dt"), ca.SX.sym("tau"), ca.SX.sym("tau_lam"), ca.SX.sym("p", npar)
    r = step(zp, zn, u, dt, tx, tl, p)
    Jb = ca.jacobian(r, ca.vertcat(zp, u, zn))
    spb = Jb.sparsity()
    step_jac = ca.Function(
        "step_jac", [zp, zn, u, dt, tx, tl, p], [ca.sparsity_cast(Jb, ca.Sparsity.dense(spb.nnz(), 1)), r]
    )
    # terminal condition lambda_N - dphi(x_N) and its Jacobian with respect to [x_N, lambda_N]
    xN, lN = ca.SX.sym("xN", nx), ca.SX.sym("lN", nx)
    term = lN - problem.functions["dphi"](xN, p)
    Jt = ca.jacobian(term, ca.vertcat(xN, lN))
    spt = Jt.sparsity()
    term_fun = ca.Function("terminal", [xN, lN, p], [ca.sparsity_cast(Jt, ca.Sparsity.dense(spt.nnz(), 1)), term])

    w = ca.MX.sym("w", n)
    P = ca.MX.sym("P", 3 + npar)
    M = ca.reshape(ca.vertcat(ca.MX.zeros(nu), w), nc, N + 1)  # column k = [u_k; z_k], u_0 unused
    Jv, R = _nested_map(step_jac, N, [3, 4, 5, 6])(M[nu:, :N], M[nu:, 1:], M[:nu, 1:], P[0], P[1], P[2], P[3:])
    Jtv, gt = term_fun(w[n - nz : n - nx], w[n - nx :], P[3:])
    g = ca.vertcat(w[:nx] - problem.functions["x0"](P[3:]), ca.vec(R), gt)

    rb, cb = (np.asarray(v) for v in spb.get_triplet())
    rt, ct = (np.asarray(v) for v in spt.get_triplet())
    k = np.arange(N)[:, None]
    rows = np.concatenate([np.arange(nx), (nx + k * nc + rb).ravel(), n - nx + rt])
    cols = np.concatenate([np.arange(nx), (k * nc + cb).ravel(), n - nz + ct])
    order = np.lexsort((rows, cols))
    colind = np.concatenate([[0], np.cumsum(np.bincount(cols, minlength=n))])
    sparsity = ca.Sparsity(n, n, colind.tolist(), rows[order].tolist())  # lists: numpy arrays are 20x slower here
    values = ca.vertcat(ca.MX.ones(nx), ca.vec(Jv), Jtv)
    J = ca.sparsity_cast(values[order.tolist()], sparsity)
    G = ca.Function("G", [w, P], [g], ["w", "P"], ["g"])
    jac = ca.Function("jac_g_w", [w, P], [J, g], ["w", "P"], ["J", "g"])
    return G, jac


def _cost_function(problem: Problem, N: int) -> ca.Function:
    nx, nu = problem.nx, problem.nu
    nz, nc = 2 * nx, nu + 2 * nx
    w = ca.MX.sym("w", nz + N * nc)
    P = ca.MX.sym("P", 3 + problem.p.numel())
    M = ca.reshape(ca.vertcat(ca.MX.zeros(nu), w), nc, N + 1)
    X = M[nu : nu + nx, :]
    costs = _nested_map(_step_cost(problem), N, [3, 4, 5])(X[:, :N], X[:, 1:], M[:nu, 1:], P[0], P[1], P[3:])
    J = ca.sum2(costs) + problem.functions["phi"](X[:, N], P[3:])
    return ca.Function("cost", [w, P], [J])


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
    if solver_options is not None and not isinstance(solver_options, Mapping):
        raise InputError(f"`solver_options` must be a mapping of option names to values, got {solver_options!r}")
    N = int(N)
    key = (id(problem), N, solver, json.dumps(solver_options or {}, sort_keys=True, default=str))
    with _CACHE_LOCK:
        hit = _CACHE.get(key)
    if hit is not None and hit.problem is problem:
        return hit
    problem.require_regular_control("the indirect method")
    start = time.perf_counter()
    G, jac = _residual_and_jacobian(problem, N)
    options = dict(solver_options or {})
    if problem.is_linear_quadratic and solver in ("newton", "fast_newton"):
        # One Newton step solves a linear system; a few more refine it.  Beyond that Newton
        # only chases round-off (e.g. where the discrete problem is numerically singular).
        options.setdefault("max_iter", 5)
        if solver == "newton":
            options.setdefault("line_search", False)  # nothing to search on a linear system
    rf = make_rootfinder(solver, G, options, jacobian=jac)
    cost = _cost_function(problem, N)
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
        if lam.shape[0] != tr.N + 1:  # direct multipliers live at τ-points: use their nodal reconstruction
            lam = guess.stats.get("lam_nodal", np.zeros((tr.N + 1, tr.problem.nx)))
        return tr.pack(guess.x, lam, guess.u)
    if isinstance(guess, Mapping):
        missing = {"x", "lam", "u"} - set(guess)
        if missing:
            raise InputError(f"`guess` mapping lacks keys {sorted(missing)}; it needs x, lam and u")
        try:
            return _finite_guess(tr.pack(guess["x"], guess["lam"], guess["u"]))
        except (TypeError, ValueError) as exc:
            if isinstance(exc, InputError):
                raise
            raise InputError(f"`guess` x, lam and u must be arrays of numbers: {exc}") from None
    try:
        arr = np.asarray(guess, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(
            f"`guess` must be a Result, a mapping with x, lam and u, or a vector of {tr.size} numbers, "
            f"got {type(guess).__name__}"
        ) from None
    if arr.size != tr.size:
        raise InputError(f"`guess` vector must have {tr.size} entries for N = {tr.N}, got {arr.size}")
    return _finite_guess(arr)


def _finite_guess(w: np.ndarray) -> np.ndarray:
    if not np.all(np.isfinite(w)):
        raise InputError(f"`guess` must be finite; it has {int(np.sum(~np.isfinite(w)))} NaN or infinite entries")
    return w


@dataclass(frozen=True)
class _Attempt:
    w: np.ndarray
    solver_ok: bool
    solver_message: str
    iterations: int | None
    residual: float
    seconds: float


def _attempt(tr: IndirectTranscription, w0: np.ndarray, P: np.ndarray) -> _Attempt:
    start = time.perf_counter()
    try:
        w = np.asarray(tr.rootfinder(w0, P)).ravel()
        stats = tr.rootfinder.stats()
        ok = bool(stats.get("success", False))
        inner = stats.get("nlpsol") if isinstance(stats.get("nlpsol"), dict) else {}
        msg = str(stats.get("return_status", inner.get("return_status", "unknown")))
        count = stats.get("iter_count", inner.get("iter_count"))
        iters = int(count) if count is not None else None  # kinsol reports no count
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
    if not isinstance(path, Sequence) and not isinstance(path, np.ndarray):
        raise InputError(f"`continuation` must be 'auto', None or a sequence of alpha values, got {path!r}")
    try:
        values = [float(v) for v in path]
    except (TypeError, ValueError):
        raise InputError(f"`continuation` must be a sequence of numbers (alpha values), got {path!r}") from None
    if not values or any(not math.isfinite(v) or v <= 0 for v in values):
        raise InputError(f"`continuation` values of alpha must be positive and finite, got {path!r}")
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
    dt = values["T"] / N  # accepted to 1e-9 relative; snapped so that t_N = T exactly
    if isinstance(tol, bool) or not isinstance(tol, numbers.Real) or not (0.0 < float(tol) < math.inf):
        raise InputError(f"`tol` must be a positive finite number, got {tol!r}")
    if solver_options is not None and not isinstance(solver_options, Mapping):
        raise InputError(f"`solver_options` must be a mapping of option names to values, got {solver_options!r}")
    _continuation_path(values["alpha"], continuation)  # validate before any work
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
    result = Result(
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
        iterations=None if any(at.iterations is None for at in attempts) else sum(at.iterations for at in attempts),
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
    from .stability import flag_unstable  # imported here: stability imports this module

    return flag_unstable(tr.problem, result)
