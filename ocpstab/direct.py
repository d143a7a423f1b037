"""Direct transcription: the τ-scheme NLP, its Ipopt solve, and costates from its multipliers.

Discretise, then optimise.  With y_{n−τ} := τ y_{n−1} + (1 − τ) y_n the NLP is

    min  Σ_{n=1}^{N} Δt L(x_{n−τ}, u_n, p) + φ(x_N, p)
    s.t. g_0 = x_0 − x0(p) = 0,
         g_n = x_n − x_{n−1} − Δt f(x_{n−τ}, u_n, p) = 0,   n = 1 … N,

over w = [x_0, u_1, x_1, …, u_N, x_N] (interleaved per step, so that the KKT matrix is
banded), with the NLP parameters P = [Δt, τ, p]: one build per N serves every α, Δt, τ
and model constant.  The per-step constraint and cost are one SX Function mapped over
the N steps in MX.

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
at the time t_n − (1 − τ)Δt.  ``Result.lam`` of a direct solve holds μ (N, nx) and
``Result.t_lam`` those times (the mid-points for τ = ½, t_{n−1} for τ = 0, t_n for
τ = 1).

Nodal costates
--------------
The nodal costates λ_0 … λ_N follow from the μ's without any recursion:

    λ_N = ∇φ(x_N),     λ_{n−1} = μ_n + τΔt ∇ₓH(x_{n−τ}, u_n, μ_n),   n = 1 … N

(see :func:`nodal_costates`; the τ = 1 case is λ_n = μ_n and τ = 0 is λ_{n−1} = μ_n).
By the KKT conditions above these satisfy μ_n = (1−τ)λ_{n−1} + τλ_n exactly and
λ_0 = −λ_g[g_0].  (The naive backward recursion λ_{n−1} = (μ_n − τλ_n)/(1−τ) amplifies
errors by τ/(1−τ) per step and is unusable for τ > ½.)  With them (x, λ, u) solves the
indirect *partitioned* scheme (τ for the states, 1−τ for the costates,
``Scheme(tau, 1 - tau)``) exactly: its adjoint equation is
(λ_{n−1} − λ_n)/Δt = ∇ₓH(x_{n−τ}, u_n, λ_{n−(1−τ)}) with λ_{n−(1−τ)} = μ_n, and its state
and control equations are the direct ones.  This holds for any smooth problem and any
τ, linear-quadratic or not (the tests check it on a nonlinear pendulum at τ = ¼, ½, ¾).
``Result.stats["lam_nodal"]`` holds them, at the node times ``Result.t``.

Building and solving
--------------------
The per-step Function is mapped over blocks of :data:`BLOCK` steps (expanded to SX
inside a block) and the blocks are mapped in MX, which amortises the cost of a mapped
call.  Ipopt's gradient, constraint Jacobian and Hessian of the Lagrangian are handed
to ``nlpsol`` ready-made (:mod:`ocpstab._direct_derivatives`: per-step SX derivatives,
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
import json
import math
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ._direct_derivatives import derivative_functions
from .errors import InputError
from .problem import Problem
from .result import Result, Status
from .scheme import Scheme, as_scheme, tau_point

__all__ = [
    "DEFAULT_IPOPT_OPTIONS",
    "DirectTranscription",
    "nodal_costates",
    "solve_direct",
    "step_function",
    "transcribe_direct",
]

#: Ipopt options ocpstab sets unless the caller overrides them: quiet, and a tight
#: tolerance (the solution is compared with the indirect one to 1e-8).
DEFAULT_IPOPT_OPTIONS: dict[str, Any] = {"print_level": 0, "sb": "yes", "tol": 1e-10}

#: Options a warm start adds (used only when the guess carries multipliers).
WARM_START_OPTIONS: dict[str, Any] = {
    "warm_start_init_point": "yes",
    "warm_start_bound_push": 1e-9,
    "warm_start_mult_bound_push": 1e-9,
    "mu_init": 1e-9,
}

#: Whether nlpsol expands the MX graph to SX (then nlpsol's own AD is used).  Measured in
#: benchmarks/bench_direct.py: expanding costs far more at build time (3.7 s at N = 1e4,
#: tens of seconds at 1e5) than it saves per solve; kept as a switch for the benchmark.
EXPAND = False

#: Steps per block: the per-step SX Function is mapped over BLOCK steps and expanded to
#: one SX Function, which is then mapped over the N / BLOCK blocks in MX (the remainder
#: is one more expanded block).  This amortises the per-call overhead of a mapped
#: evaluation over BLOCK steps (benchmarks/bench_direct.py).
BLOCK = 16

#: Hand Ipopt the per-step derivatives of :mod:`ocpstab._direct_derivatives` instead of
#: letting nlpsol differentiate the mapped graph (faster to build at large N).
STRUCTURED = True


def _map_blocks(fn: ca.Function, N: int, columns: list, constants: list) -> list:
    """Evaluate the per-step `fn` over N steps: `columns` are (n, N) MX inputs, `constants` shared.

    Returns the outputs of `fn`, each as an (n_out, N) MX.
    """
    q, r = divmod(N, BLOCK)
    pieces = []
    if q:
        block = fn.map(BLOCK).expand() if BLOCK > 1 else fn
        pieces.append(block.map(q)(*[c[:, : q * BLOCK] for c in columns], *constants))
    if r:
        pieces.append(fn.map(r).expand()(*[c[:, q * BLOCK :] for c in columns], *constants))
    if len(pieces) == 1:
        return list(pieces[0]) if isinstance(pieces[0], (list, tuple)) else [pieces[0]]
    if not isinstance(pieces[0], (list, tuple)):
        return [ca.horzcat(pieces[0], pieces[1])]
    return [ca.horzcat(a, b) for a, b in zip(pieces[0], pieces[1])]


def step_function(problem: Problem) -> ca.Function:
    """The per-step constraint and cost of the direct transcription.

    Returns
    -------
    casadi.Function
        ``(x_prev, x_next, u, dt, tau, p) -> (g, l)`` with
        g = x_next − x_prev − Δt f(x_{n−τ}, u, p) and l = Δt L(x_{n−τ}, u, p).
    """
    nx = problem.nx
    xp, xn = ca.SX.sym("x_prev", nx), ca.SX.sym("x_next", nx)
    u, dt, tau = ca.SX.sym("u", problem.nu), ca.SX.sym("dt"), ca.SX.sym("tau")
    p = ca.SX.sym("p", problem.p.numel())
    xm = tau_point(xp, xn, tau)
    g = xn - xp - dt * problem.functions["f"](xm, u, p)
    cost = dt * problem.functions["L"](xm, u, p)
    return ca.Function(
        "direct_step", [xp, xn, u, dt, tau, p], [g, cost], ["x_prev", "x_next", "u", "dt", "tau", "p"], ["g", "l"]
    )


def _nodal_step(problem: Problem) -> ca.Function:
    """(x_prev, x_next, u, mu, dt, tau, p) -> μ + τΔt ∇ₓH(x_{n−τ}, u, μ) = λ_{n−1}."""
    nx = problem.nx
    xp, xn = ca.SX.sym("x_prev", nx), ca.SX.sym("x_next", nx)
    u, mu = ca.SX.sym("u", problem.nu), ca.SX.sym("mu", nx)
    dt, tau = ca.SX.sym("dt"), ca.SX.sym("tau")
    p = ca.SX.sym("p", problem.p.numel())
    _, hx, _, _ = problem.functions["ham"](tau_point(xp, xn, tau), u, mu, p)
    return ca.Function("nodal_step", [xp, xn, u, mu, dt, tau, p], [mu + tau * dt * hx])


@dataclass(frozen=True, eq=False)
class _Graph:
    """The NLP expressions of one problem at one N (shared by every option set)."""

    nlp: dict
    constraints: ca.Function  # (w, P) -> g
    kkt: ca.Function  # (w, lam_g, P) -> (g, ∇_w ℒ)
    nodal: ca.Function  # (w, lam_g, P) -> λ (nx, N+1)
    seconds: float


@dataclass(frozen=True, eq=False)
class DirectTranscription:
    """The direct NLP of one problem at one N with one set of Ipopt options.

    Attributes
    ----------
    problem : Problem
    N : int
        Number of steps.
    solver : casadi.Function
        ``casadi.nlpsol`` with Ipopt: inputs x0, p (= P), lam_g0, lbg, ubg.
    constraints : casadi.Function
        ``(w, P) -> g``, g = [g_0; g_1; …; g_N].
    kkt : casadi.Function
        ``(w, lam_g, P) -> (g, ∇_w ℒ)``: the residuals checked after each solve.
    nodal : casadi.Function
        ``(w, lam_g, P) -> λ`` of shape (nx, N+1), see :func:`nodal_costates`.
    ipopt_options : dict
        The Ipopt options in force (ocpstab's defaults merged with the caller's).
    build_s : float
        Seconds the build took (the expressions, if not cached, plus ``nlpsol``).
    """

    problem: Problem
    N: int
    solver: ca.Function
    constraints: ca.Function
    kkt: ca.Function
    nodal: ca.Function
    ipopt_options: dict
    build_s: float
    _graph: _Graph = field(repr=False)
    _warm: dict = field(default_factory=dict, repr=False)

    @property
    def size(self) -> int:
        """Number of decision variables, (N + 1) nx + N nu."""
        return self.problem.nx + self.N * (self.problem.nu + self.problem.nx)

    @property
    def n_constraints(self) -> int:
        """Number of equality constraints, (N + 1) nx."""
        return (self.N + 1) * self.problem.nx

    def parameters(self, dt: float, tau: float, values: Mapping[str, float]) -> np.ndarray:
        """The numeric NLP parameter vector P = [Δt, τ, p]."""
        return np.concatenate([[dt, tau], self.problem.parameter_vector(values)])

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Split the decision variables into x (N+1, nx) and u (N, nu)."""
        nx, nu = self.problem.nx, self.problem.nu
        w = np.asarray(w, dtype=float).ravel()
        blocks = w[nx:].reshape(self.N, nu + nx)
        return np.vstack([w[:nx], blocks[:, nu:]]), blocks[:, :nu].copy()

    def pack(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`unpack`; checks shapes."""
        nx, nu, N = self.problem.nx, self.problem.nu, self.N
        if np.size(x) != (N + 1) * nx or np.size(u) != N * nu:
            raise InputError(f"`guess` must hold x ({N + 1}, {nx}) and u ({N}, {nu}) for N = {N}")
        x = np.asarray(x, dtype=float).reshape(N + 1, nx)
        u = np.asarray(u, dtype=float).reshape(N, nu)
        return np.concatenate([x[0], np.hstack([u, x[1:]]).ravel()])

    def objective(self, w: np.ndarray, P: np.ndarray) -> float:
        """The NLP's objective (the discrete cost) at `w`, evaluated afresh."""
        fun = self._warm.get("objective")
        if fun is None:
            nlp = self._graph.nlp
            fun = ca.Function("objective", [nlp["x"], nlp["p"]], [nlp["f"]])
            self._warm["objective"] = fun
        return float(fun(w, P))

    def warm_solver(self) -> ca.Function:
        """The same NLP with Ipopt's warm-start options added (built once, on first use)."""
        hit = self._warm.get("solver")
        if hit is None:
            opts = {**WARM_START_OPTIONS, **self.ipopt_options}
            hit = _nlpsol(self._graph.nlp, opts)
            self._warm["solver"] = hit
        return hit


_GRAPHS: dict[tuple, _Graph] = {}
_CACHE: dict[tuple, DirectTranscription] = {}
_VALIDATED: set[str] = set()
_LOCK = threading.Lock()


def _graph(problem: Problem, N: int) -> _Graph:
    key = (id(problem), N)
    with _LOCK:
        hit = _GRAPHS.get(key)
    if hit is not None and hit.nlp["_problem"] is problem:
        return hit
    start = time.perf_counter()
    nx, nu = problem.nx, problem.nu
    nc = nu + nx
    w = ca.MX.sym("w", nx + N * nc)
    P = ca.MX.sym("P", 2 + problem.p.numel())
    dt, tau, p = P[0], P[1], P[2:]
    x0 = w[:nx]
    blocks = ca.reshape(w[nx:], nc, N)
    U, X = blocks[:nu, :], blocks[nu:, :]
    Xprev = ca.horzcat(x0, X[:, : N - 1]) if N > 1 else x0
    G, Lrow = _map_blocks(step_function(problem), N, [Xprev, X, U], [dt, tau, p])
    xN = X[:, N - 1]
    g = ca.vertcat(x0 - problem.functions["x0"](p), ca.vec(G))
    J = ca.sum2(Lrow) + problem.functions["phi"](xN, p)
    grad_f, jac_g, hess_lag = derivative_functions(problem, N, w, P, _map_blocks)
    lam_g = ca.MX.sym("lam_g", g.numel())
    # The KKT check uses CasADi's reverse-mode AD of the NLP graph, independent of the
    # structured derivatives handed to Ipopt.
    grad = ca.gradient(J + ca.dot(lam_g, g), w)
    kkt = ca.Function("kkt", [w, lam_g, P], [g, grad], ["w", "lam_g", "P"], ["g", "grad_lagrangian"])
    mu = -ca.reshape(lam_g[nx:], nx, N)
    (lam_prev,) = _map_blocks(_nodal_step(problem), N, [Xprev, X, U, mu], [dt, tau, p])
    nodal = ca.Function("nodal_costates", [w, lam_g, P], [ca.horzcat(lam_prev, problem.functions["dphi"](xN, p))])
    constraints = ca.Function("g", [w, P], [g], ["w", "P"], ["g"])
    nlp = {"x": w, "p": P, "f": J, "g": g, "_problem": problem, "_derivatives": (grad_f, jac_g, hess_lag)}
    built = _Graph(nlp, constraints, kkt, nodal, time.perf_counter() - start)
    with _LOCK:
        if len(_GRAPHS) > 64:
            _GRAPHS.clear()
        _GRAPHS[key] = built
    return built


def _nlpsol(nlp: dict, ipopt: Mapping[str, Any]) -> ca.Function:
    opts = {
        "ipopt": dict(ipopt),
        "print_time": False,
        "expand": EXPAND,
        "error_on_fail": False,
        "show_eval_warnings": False,  # NaN/Inf is reported by the result's status
    }
    if STRUCTURED and not EXPAND:
        grad_f, jac_g, hess_lag = nlp["_derivatives"]
        opts.update({"grad_f": grad_f, "jac_g": jac_g})
        if ipopt.get("hessian_approximation", "exact") == "exact":
            opts["hess_lag"] = hess_lag
    clean = {k: v for k, v in nlp.items() if not k.startswith("_")}
    with contextlib.redirect_stdout(io.StringIO()):
        return ca.nlpsol("direct", "ipopt", clean, opts)


def _normalise_options(options: Mapping[str, Any] | None) -> dict[str, Any]:
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise InputError(f"`ipopt_options` must be a mapping of Ipopt option names to values, got {options!r}")
    out: dict[str, Any] = {}
    for key, value in options.items():
        if not isinstance(key, str) or not key:
            raise InputError(f"`ipopt_options` keys must be Ipopt option names, got {key!r}")
        name = key[len("ipopt.") :] if key.startswith("ipopt.") else key
        if isinstance(value, (np.floating, np.integer)):
            value = value.item()
        out[name] = value
    return out


def _probe(options: Mapping[str, Any]) -> str | None:
    """Try `options` on a one-variable NLP; return Ipopt's complaint, or None if accepted."""
    z = ca.SX.sym("z")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        try:
            S = ca.nlpsol(
                "probe",
                "ipopt",
                {"x": z, "f": (z - 1) ** 2, "g": z},
                {"ipopt": dict(options), "print_time": False, "error_on_fail": False},
            )
            S(x0=0, lbg=-10, ubg=10)
            status = str(S.stats().get("return_status", ""))
        except RuntimeError as exc:
            lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
            said = [ln.strip() for ln in buf.getvalue().splitlines() if ln.strip()]
            detail = said[0] if said else (lines[-1] if lines else "rejected")
            return detail.split(": ", 1)[-1] if "ipopt_interface.cpp" in detail else detail
    if status == "Invalid_Option":
        said = [ln.strip() for ln in buf.getvalue().splitlines() if ln.strip()]
        return said[0] if said else "Ipopt reported Invalid_Option"
    return None


def validate_ipopt_options(options: Mapping[str, Any] | None) -> dict[str, Any]:
    """The caller's Ipopt options merged over ocpstab's defaults, each checked with Ipopt.

    Parameters
    ----------
    options : mapping, optional
        Ipopt option names (with or without the ``ipopt.`` prefix) and values.

    Returns
    -------
    dict
        The merged options.

    Raises
    ------
    InputError
        Naming the first option Ipopt rejects (unknown name, wrong type, value out of
        range, or a setting Ipopt cannot honour such as an unavailable linear solver),
        whether CasADi reports it when the solver is made or Ipopt when it runs.
    """
    user = _normalise_options(options)
    merged = {**DEFAULT_IPOPT_OPTIONS, **user}
    key = json.dumps(merged, sort_keys=True, default=str)
    if key in _VALIDATED:
        return merged
    if _probe(merged) is not None:
        for name, value in user.items():
            complaint = _probe({**DEFAULT_IPOPT_OPTIONS, name: value})
            if complaint is not None:
                raise InputError(f"`ipopt_options`: Ipopt rejects option {name!r} = {value!r}: {complaint}")
        raise InputError(f"`ipopt_options`: Ipopt rejects the combination {user!r}: {_probe(merged)}")
    _VALIDATED.add(key)
    return merged


def transcribe_direct(
    problem: Problem, N: int, *, ipopt_options: Mapping[str, Any] | None = None
) -> DirectTranscription:
    """Build (or fetch from the cache) the direct transcription at N steps.

    Parameters
    ----------
    problem : Problem
    N : int
        Number of steps, ≥ 1.
    ipopt_options : mapping, optional
        Ipopt options (names without the ``ipopt.`` prefix; the prefix is accepted),
        merged over :data:`DEFAULT_IPOPT_OPTIONS`.

    Returns
    -------
    DirectTranscription

    Raises
    ------
    InputError
        For a bad N or an option Ipopt rejects.

    Notes
    -----
    The NLP of the module docstring.  Cached per (problem, N, options); the NLP
    expressions are shared by every option set of the same (problem, N).
    """
    if isinstance(N, bool) or not isinstance(N, (int, np.integer)) or N < 1:
        raise InputError(f"`N` must be an integer ≥ 1, got {N!r}")
    N = int(N)
    merged = validate_ipopt_options(ipopt_options)
    key = (id(problem), N, json.dumps(merged, sort_keys=True, default=str))
    with _LOCK:
        hit = _CACHE.get(key)
    if hit is not None and hit.problem is problem:
        return hit
    start = time.perf_counter()
    graph = _graph(problem, N)
    solver = _nlpsol(graph.nlp, merged)
    build_s = time.perf_counter() - start
    tr = DirectTranscription(problem, N, solver, graph.constraints, graph.kkt, graph.nodal, merged, build_s, graph)
    with _LOCK:
        if len(_CACHE) > 64:
            _CACHE.clear()
        _CACHE[key] = tr
    return tr


# ---------------------------------------------------------------------- costates
def nodal_costates(result: Result) -> np.ndarray:
    """Nodal costates λ_0 … λ_N (N+1, nx) of a result.

    For a direct result these are reconstructed from the multipliers (module
    docstring, "Nodal costates"); for an indirect result they are its own ``lam``.
    """
    if result.method == "direct":
        return np.asarray(result.stats["lam_nodal"], dtype=float)
    return np.asarray(result.lam, dtype=float)


def _lam_g_from(tr: DirectTranscription, guess: Result, tau: float) -> np.ndarray | None:
    """Ipopt's λ_g for a warm start, from a result's costates (None if it has none usable)."""
    nx, N = tr.problem.nx, tr.N
    if guess.method == "direct" and guess.lam.shape == (N, nx) and "lam_nodal" in guess.stats:
        mu = np.asarray(guess.lam, dtype=float)
        lam0 = np.asarray(guess.stats["lam_nodal"], dtype=float)[0]
    elif guess.method == "indirect" and guess.lam.shape == (N + 1, nx):
        lam = np.asarray(guess.lam, dtype=float)
        mu = (1 - tau) * lam[:-1] + tau * lam[1:]
        lam0 = lam[0]
    else:
        return None
    out = -np.concatenate([lam0, mu.ravel()])
    return out if np.all(np.isfinite(out)) else None


def _guess(tr: DirectTranscription, guess: Any, P: np.ndarray, tau: float) -> tuple[np.ndarray, np.ndarray | None]:
    if guess is None:
        x0 = np.asarray(tr.problem.functions["x0"](P[2:])).ravel()
        return tr.pack(np.tile(x0, (tr.N + 1, 1)), np.zeros((tr.N, tr.problem.nu))), None
    if isinstance(guess, Result):
        if guess.N != tr.N:
            raise InputError(f"`guess` is a result with N = {guess.N}, expected N = {tr.N}")
        return tr.pack(guess.x, guess.u), _lam_g_from(tr, guess, tau)
    if isinstance(guess, Mapping):
        missing = {"x", "u"} - set(guess)
        if missing:
            raise InputError(f"`guess` mapping lacks keys {sorted(missing)}; it needs x and u (lam optional)")
        lam_g = None
        if guess.get("lam") is not None:
            lam = np.asarray(guess["lam"], dtype=float)
            nx, N = tr.problem.nx, tr.N
            if lam.size != (N + 1) * nx:
                raise InputError(f"`guess['lam']` must hold nodal costates ({N + 1}, {nx})")
            lam = lam.reshape(N + 1, nx)
            lam_g = -np.concatenate([lam[0], ((1 - tau) * lam[:-1] + tau * lam[1:]).ravel()])
        return tr.pack(guess["x"], guess["u"]), lam_g
    arr = np.asarray(guess, dtype=float).ravel()
    if arr.size != tr.size:
        raise InputError(f"`guess` vector must have {tr.size} entries for N = {tr.N}, got {arr.size}")
    return arr, None


# ---------------------------------------------------------------------- solving
def solve_direct(
    problem: Problem,
    dt: float,
    scheme: Scheme | float | str,
    params: Mapping[str, float] | None = None,
    *,
    guess: Any = None,
    ipopt_options: Mapping[str, Any] | None = None,
    warm_start: bool = True,
    tol: float = 1e-8,
) -> Result:
    """Solve the direct τ-scheme NLP with Ipopt.

    Parameters
    ----------
    problem : Problem
    dt : float
        Time step Δt; must divide T.
    scheme : Scheme, float or str
        The state τ (a Scheme, a τ value, or ``"MP"``, ``"iE"``, ``"eE"``).  The
        direct transcription fixes the costate pairing at 1 − τ: a partitioned
        scheme is accepted only as ``Scheme(tau, 1 - tau)``.
    params : mapping, optional
        Parameter values overriding the defaults.
    guess : Result, mapping or array, optional
        Initial point: a result of the same N (direct or indirect; its x and u, and
        its costates as Ipopt's initial multipliers), a mapping with ``x``, ``u`` and
        optionally nodal ``lam``, or the raw decision vector.  Default: x ≡ x0, u ≡ 0.
    ipopt_options : mapping, optional
        Ipopt options, merged over :data:`DEFAULT_IPOPT_OPTIONS`.
    warm_start : bool
        When the guess carries costates, start Ipopt from them with its warm-start
        options (:data:`WARM_START_OPTIONS`).  False: the guess is only the primal start.
    tol : float
        Accepted max-norm of the constraints and of the gradient of the Lagrangian,
        relative to max(1, ‖w‖∞, ‖λ_g‖∞), checked independently of Ipopt.

    Returns
    -------
    Result
        ``lam``/``t_lam``: the multipliers μ_n at the costate τ-points t_n − (1−τ)Δt;
        ``stats["lam_nodal"]``: the nodal costates λ_0 … λ_N.  ``success`` is true only
        if Ipopt succeeded, the solution is finite and the residuals are small.

    Raises
    ------
    InputError
        For bad arguments or Ipopt options Ipopt rejects.
    """
    scheme = as_scheme(scheme)
    if scheme.is_partitioned and not math.isclose(scheme.tau_lam, 1.0 - scheme.tau_x, abs_tol=1e-15):
        raise InputError(
            f"`scheme`: the direct transcription pairs state τ = {scheme.tau_x:g} with costate τ = "
            f"{1 - scheme.tau_x:g}; got tau_costate = {scheme.tau_lam:g}"
        )
    tau = scheme.tau_x
    if not isinstance(warm_start, bool):
        raise InputError(f"`warm_start` must be True or False, got {warm_start!r}")
    values = problem.values(params)
    N = problem.steps(values, dt)
    dt = values["T"] / N  # accepted to 1e-9 relative; snapped so that t_N = T exactly
    merged = validate_ipopt_options(ipopt_options)
    cached = (id(problem), N, json.dumps(merged, sort_keys=True, default=str)) in _CACHE
    tr = transcribe_direct(problem, N, ipopt_options=ipopt_options)
    build_s = 0.0 if cached else tr.build_s
    P = tr.parameters(dt, tau, values)
    w0, lam_g0 = _guess(tr, guess, P, tau)
    if not np.all(np.isfinite(w0)):
        raise InputError("`guess` must be finite (its x and u contain NaN or infinite values)")
    use_warm = warm_start and lam_g0 is not None
    solver = tr.warm_solver() if use_warm else tr.solver
    args: dict[str, Any] = {"x0": w0, "p": P, "lbg": 0.0, "ubg": 0.0}
    if use_warm:
        args["lam_g0"] = lam_g0
    start = time.perf_counter()
    out = solver(**args)
    solve_s = time.perf_counter() - start
    st = solver.stats()
    return_status = str(st.get("return_status", "unknown"))
    if return_status == "Invalid_Option":
        raise InputError(f"`ipopt_options`: Ipopt reported Invalid_Option for {tr.ipopt_options!r}")
    w = np.asarray(out["x"]).ravel()
    lam_g = np.asarray(out["lam_g"]).ravel()
    cost = float(out["f"])
    if not st.get("success", False):  # Ipopt's f can be stale after a failure: evaluate it at the returned point
        cost = tr.objective(w, P)
    return _result(tr, w, lam_g, cost, P, scheme, values, dt, build_s, solve_s, st, use_warm, tol)


def _result(
    tr: DirectTranscription,
    w: np.ndarray,
    lam_g: np.ndarray,
    cost: float,
    P: np.ndarray,
    scheme: Scheme,
    values: Mapping[str, float],
    dt: float,
    build_s: float,
    solve_s: float,
    st: Mapping[str, Any],
    warm: bool,
    tol: float,
) -> Result:
    nx, N = tr.problem.nx, tr.N
    tau = scheme.tau_x
    finite = bool(np.all(np.isfinite(w)) and np.all(np.isfinite(lam_g)) and math.isfinite(cost))
    if finite:
        g, grad = tr.kkt(w, lam_g, P)
        viol = float(np.max(np.abs(np.asarray(g)), initial=0.0))
        dual = float(np.max(np.abs(np.asarray(grad)), initial=0.0))
        lam_nodal = np.asarray(tr.nodal(w, lam_g, P)).T.reshape(N + 1, nx)
    else:
        viol = dual = math.inf
        lam_nodal = np.full((N + 1, nx), np.nan)
    residual = max(viol, dual)
    scale = max(1.0, float(np.max(np.abs(w), initial=0.0)), float(np.max(np.abs(lam_g), initial=0.0))) if finite else 1
    limit = tol * scale
    ipopt_ok = bool(st.get("success", False))
    return_status = str(st.get("return_status", "unknown"))
    if not finite:
        status = Status.NONFINITE
    elif not ipopt_ok:
        status = Status.SOLVER_FAILED
    elif not residual <= limit:
        status = Status.RESIDUAL
    else:
        status = Status.SUCCESS
    explanation = (
        "Ipopt did not converge. Try an initial guess (`guess`, e.g. a solution at a nearby alpha) "
        "or other `ipopt_options` (e.g. a larger max_iter)."
        if status is Status.SOLVER_FAILED
        else status.explanation
    )
    message = f"ipopt: {return_status}. {explanation}"
    if status is Status.RESIDUAL:
        message += f" (constraint violation {viol:.3e}, Lagrangian gradient {dual:.3e}, limit {limit:.3e})"
    x, u = tr.unpack(w)
    mu = -lam_g[nx:].reshape(N, nx)
    t = np.linspace(0.0, N * dt, N + 1)
    stats = {
        "solver": "ipopt",
        "solver_status": return_status,
        "constraint_violation": viol,
        "lagrangian_gradient": dual,
        "residual_tolerance": limit,
        "lam_nodal": lam_nodal,
        "lam0_multiplier": -lam_g[:nx],
        "equivalent_indirect_scheme": scheme.direct_pairing().name,
        "warm_start": warm,
        "unknowns": tr.size,
        "build_cached": build_s == 0.0,
    }
    return Result(
        t=t,
        x=x,
        u=u,
        t_u=t[1:] - tau * dt,
        lam=mu,
        t_lam=t[1:] - (1.0 - tau) * dt,
        cost=cost if finite else math.nan,
        success=status is Status.SUCCESS,
        status=status,
        message=message,
        iterations=int(st.get("iter_count", 0) or 0),
        residual=residual,
        build_s=build_s,
        solve_s=solve_s,
        method="direct",
        scheme=Scheme(tau),
        params=dict(values),
        dt=dt,
        model=tr.problem.name,
        stats=stats,
    )
