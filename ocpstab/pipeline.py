"""The one solve pipeline, for every method.

`solve` validates each input once (the problem, the method and its options, the scheme, Δt → N
with the snap Δt = T/N, the parameters, the guess), builds the transcription through one cache,
runs the method, applies one status cascade and the dichotomy check, and returns the one
`ocpstab.Result`.  `solve_indirect` and `solve_direct` are the same pipeline with
the method's options spelled as keyword arguments.

Status cascade (the first that applies):

1. ``nonfinite``: the solution has NaN or infinite values;
2. ``solver_failed``: the solver did not claim success (the message says what to try);
3. ``residual_too_large``: the solver claimed success, but the method's optimality equations,
   evaluated independently at the returned point, are above the method's tolerance;
4. ``dichotomy_lost``: the discrete Hamiltonian system the solution satisfies (its `pairing`)
   has lost the continuous dichotomy (see `ocpstab.linear.dichotomy.dichotomy_verdict`);
   ``dichotomy_unknown``: the solver converged but the linearisation is not finite, so that
   cannot be judged;
5. ``success``.

Size cap.  Before anything is built, the solve's peak memory is estimated from its size
(`memory_estimate`); a solve estimated above the cap (`memory_cap`: 4 GiB, or the environment
variable ``OCPSTAB_MEMORY_CAP``) is refused with an `InputError` naming the size, the estimate and
the cap, rather than run until the operating system kills it.  See docs/guide/scale.md.
"""

from __future__ import annotations

import math
import os
import re
import time
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from ._endpoints import result_endpoint
from ._format import fmt_count
from ._parameters import grid as grid
from ._step import parameter_vector, step_for
from .closed_form import closed_form_comparison
from .errors import InputError
from .linear.dichotomy import dichotomy_verdict
from .methods import Direct, Indirect, Method, Outcome, method_for
from .methods._cache import cached_transcription
from .methods._interrupt import watch_interrupts
from .methods._start import start_from
from .problem import MAX_STEPS, Problem, check_problem
from .result import Result, Status
from .scheme import MP, RKScheme, Scheme, as_scheme

__all__ = [
    "MEMORY_CAP",
    "active_set",
    "check_point",
    "memory_cap",
    "memory_estimate",
    "solve",
    "solve_direct",
    "solve_indirect",
    "transcribe",
    "transcribe_direct",
    "transcribe_indirect",
]


def solve(
    problem: Problem,
    dt: float | None = None,
    scheme: Scheme | RKScheme | float | str = MP,
    params: Mapping[str, object] | None = None,
    *,
    method: str | Method = "indirect",
    guess: Any = None,
    steps: int | None = None,
) -> Result:
    """Solve one discretised optimal control problem with one method.

    Parameters
    ----------
    problem : Problem
    dt : float, optional
        Time step Δt; must divide the horizon T (to 1e-9 relative; then snapped to T/N).  Give
        either `dt` or `steps`; a problem with a free final time takes `steps` only (its Δt = T/N
        is an unknown).
    scheme : Scheme, RKScheme, float or str
        The scheme: a τ-scheme (a Scheme, a τ value, or ``"MP"``, ``"iE"``, ``"eE"``) or a
        Runge–Kutta scheme (an RKScheme, or a preset name such as ``"gauss2"``, ``"radau3"``,
        ``"hermite-simpson"``, see `ocpstab.scheme.as_scheme`).
    params : mapping, optional
        Parameter values overriding the defaults (``alpha`` among them).
    method : str or Method
        ``"indirect"`` (default), ``"direct"``, any name in `ocpstab.methods.METHODS`, or a
        method object such as ``Indirect(solver="ipopt")`` or ``Direct(warm_start=False)``.
    guess : Result, mapping or array, optional
        Initial point: a result of the same N (either method, any scheme; its x, u and nodal
        costates, and a direct result's multipliers; controls at other times are interpolated to
        this scheme's control times), a mapping with ``x``, ``u`` (at this scheme's control times,
        (N s, nu)) and optionally nodal ``lam``, or the method's raw unknown vector.  Default: x0(p)
        held over the horizon, zero costates and controls.  Stage states and costates of an
        s-stage scheme start from the nodal values interpolated to the stage times.
    steps : int, optional
        The number of steps N, instead of `dt` (Δt = T/N); required for a free final time, whose
        initial guess is the parameter T.

    Returns
    -------
    Result
        ``success`` is true only if the solver converged, the solution is finite, the
        independently checked residual is within tolerance and the dichotomy is preserved
        (or cannot be judged: node controls, a control entering H linearly; ``stats["dichotomy"]``
        and the message say so).  ``total_s`` is the time of the whole call.
        For a model with a closed form, ``closed_form`` holds it at the result's times and the
        errors against it, or why it could not be used (`ocpstab.closed_form`).

    Raises
    ------
    InputError
        For any invalid argument, naming it.

    Examples
    --------
    >>> import ocpstab
    >>> from ocpstab.models import jellyfish
    >>> problem = jellyfish()
    >>> r = ocpstab.solve(problem, dt=0.1, scheme=ocpstab.MP, params={"alpha": 1e-2})
    >>> r.success, r.method, r.x.shape, r.lam.shape
    (True, 'indirect', (101, 1), (101, 1))
    >>> bool(abs(ocpstab.solve(problem, 0.1, "MP", {"alpha": 1e-2}, method="direct").x - r.x).max() < 1e-8)
    True
    """
    begin = time.perf_counter()
    problem, m, scheme, values, bounds, N, dt = _checked(problem, dt, scheme, params, method, steps, guess)
    P = parameter_vector(problem, dt, scheme, values)
    t_u = scheme.control_times(np.linspace(0.0, N * dt, N + 1), dt)
    start = start_from(problem, N, P, guess, bounds, t_u)
    with watch_interrupts():  # a Ctrl-C inside a solver ends the solve, whatever the method made of it
        tr, build_s = cached_transcription(m, problem, N, step_for(scheme))
        outcome = m.run(tr, P, start, scheme)
    T = (outcome.endpoint or {}).get("final_time")
    if T is not None and math.isfinite(T) and T > 0:  # a free final time: the solved horizon and its step
        values, dt = {**values, "T": T}, T / N
    result = _result(problem, m, scheme, values, dt, N, build_s, outcome, bounds)
    if problem.exact is not None:
        result = replace(result, closed_form=closed_form_comparison(problem, result))
    return replace(result, total_s=time.perf_counter() - begin)


def _checked(
    problem: Problem,
    dt: float | None,
    scheme: Any,
    params: Mapping[str, object] | None,
    method: Any,
    steps: int | None = None,
    guess: Any = None,
) -> tuple:
    """The checks of a solve before anything is built, as (problem, method, scheme, values, bounds, N, Δt): the
    problem (a regular control for the indirect method), the method and its scheme, the values and their control
    and final-state bounds, Δt or the steps (`grid`; a free T's guess from a guess result), the memory cap."""
    problem = check_problem(problem)
    m = method_for(method)
    scheme = m.check_scheme(as_scheme(scheme))
    if isinstance(m, Indirect):  # as its build would, before anything is built
        problem.require_regular_control("the indirect method")
    values = problem.values(params)
    if problem.free_time and isinstance(guess, Result) and (guess.endpoint or {}).get("T") is not None:
        values = {**values, "T": float(guess.endpoint["T"])}  # a guess's final time starts the free one
    bounds = problem.control_bounds(values) if problem.has_bounds else None
    if problem.final_bounded:
        problem.final_state_bounds(values)  # NaN or lo > hi at these values: refused before any work
    N, dt = grid(problem, values, dt, steps)
    check_memory(problem, m, N, scheme)
    return problem, m, scheme, values, bounds, N, dt


def check_point(
    problem: Problem,
    dt: float | None,
    scheme: Any = MP,
    params: Any = None,
    *,
    method: Any = "indirect",
    steps: int | None = None,
) -> int:
    """N, once every check `solve` makes before it builds (`_checked`) has passed; else the InputError it raises."""
    return _checked(problem, dt, scheme, params, method, steps)[5]


def transcribe(
    problem: Problem, N: int, method: str | Method = "indirect", scheme: Scheme | RKScheme | float | str | None = None
) -> Any:
    """The built transcription of `problem` at N steps for `method` (from the one cache).

    `scheme` picks the step: None (default) or any τ-scheme builds the τ-step, which serves every τ;
    an s-stage scheme the s-stage step, which serves every s-stage tableau.  A transcription whose
    solve is estimated above the memory cap is refused, as the solve would be (`check_memory`).
    """
    problem = check_problem(problem)
    if isinstance(N, bool) or not isinstance(N, (int, np.integer)) or not 1 <= N <= MAX_STEPS:
        raise InputError(f"`N` must be an integer ≥ 1 (at most {MAX_STEPS:.0e}), got {N!r}")
    m = method_for(method)
    scheme = MP if scheme is None else m.check_scheme(as_scheme(scheme))
    check_memory(problem, m, int(N), scheme)  # as a solve would: nothing is built above the cap
    return cached_transcription(m, problem, int(N), step_for(scheme))[0]


# ---------------------------------------------------------------------- the size cap
#: Default cap on a solve's estimated peak memory, in bytes (4 GiB); ``OCPSTAB_MEMORY_CAP`` overrides it.
MEMORY_CAP = 4 << 30

#: Bytes per unknown of a transcription apart from its factorisation (CasADi graphs, work vectors, the
#: result), measured on the jellyfish at N = 1e5: 460 (indirect), 1,000 (direct).
_BASE_PER_UNKNOWN = {"indirect": 600.0, "direct": 1000.0}
#: Bytes per unknown of the factorisations on sparse steps of `_FACTOR_FULL` unknowns or more, measured on the
#: heat model (MP, N = 400, nx = 50 to 400; benchmarks/bench_heat.py): the indirect csparse LU in AMD
#: order 2.1–2.5 kB, Ipopt's MUMPS 2.4–2.6 kB; a smaller step fills in proportion (little on the jellyfish).
_FACTOR_PER_UNKNOWN = {"indirect": 2500.0, "direct": 3000.0}
_FACTOR_FULL = 64
#: Bytes per step and squared unknown per step of the indirect LU in the natural (banded) order: its
#: band fills, 13.3 n_step² bytes per step on the heat model (120 · nx² · N).
_BAND_BYTES = 16.0

_SIZE = re.compile(r"\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*([kKmMgGtT]?)i?[bB]?\s*")


def memory_cap() -> float:
    """The cap on a solve's estimated memory, in bytes: ``OCPSTAB_MEMORY_CAP`` or `MEMORY_CAP`.

    The variable takes a size such as ``8G``, ``500M``, ``16GiB`` or a number of bytes (binary
    multiples), or ``none`` for no cap.
    """
    text = os.environ.get("OCPSTAB_MEMORY_CAP")
    if text is None or not text.strip():
        return float(MEMORY_CAP)
    if text.strip().lower() in ("none", "off", "inf"):
        return math.inf
    hit = _SIZE.fullmatch(text)
    if hit is None or float(hit.group(1)) <= 0:
        raise InputError(
            f"environment variable OCPSTAB_MEMORY_CAP must be a positive size such as 8G, 500M or 16GiB, or none, "
            f"got {text!r}"
        )
    return float(hit.group(1)) * 1024.0 ** " KMGT".index(hit.group(2).upper() or " ")


def memory_estimate(problem: Problem, method: Method, N: int, scheme: Scheme | RKScheme = MP) -> float | None:
    """The estimated peak memory of a solve of `problem` at N steps by `method`, in bytes (None: no estimate).

    Notes
    -----
    The built-in methods only, from the transcription's size: n unknowns, n_step per step.  Indirect:
    600 B · n, and for the LU 2.5 kB · n · min(1, n_step/64) in the AMD order (``ordering``
    ``"auto"`` from 24 unknowns per step, or ``"amd"``) or 16 B · N · n_step² in the natural, banded
    one.  Direct: (1 kB + 3 kB · min(1, n_step/64)) · n.  The constants are measured on the
    jellyfish (N = 1e5) and the heat model (nx = 50 to 400, benchmarks/bench_heat.py), whose steps
    are sparse; a model whose step Jacobians are dense fills more in the AMD order, up to the band.
    """
    from .methods._rootfinders import uses_amd

    step = step_for(scheme)
    if isinstance(method, Indirect):
        layout = step.indirect_layout(problem, N)
        n = float(layout.size)
        if uses_amd(method.ordering, layout.n_block, method.solver, method.solver_options or {}):
            factor = _FACTOR_PER_UNKNOWN["indirect"] * n * min(1.0, layout.n_block / _FACTOR_FULL)
        else:
            factor = _BAND_BYTES * N * float(layout.n_block) ** 2
        return _BASE_PER_UNKNOWN["indirect"] * n + factor
    if isinstance(method, Direct):
        layout = step.direct_layout(problem, N)
        n = float(layout.size)
        fill = _FACTOR_PER_UNKNOWN["direct"] * min(1.0, layout.n_block / _FACTOR_FULL)
        return (_BASE_PER_UNKNOWN["direct"] + fill) * n
    return None


def _gb(b: float) -> str:
    return f"{b / 2**30:.3g} GiB"


def check_memory(problem: Problem, method: Method, N: int, scheme: Scheme | RKScheme) -> None:
    """Refuse, with an `InputError`, a solve whose `memory_estimate` is above `memory_cap`."""
    estimate, cap = memory_estimate(problem, method, N, scheme), memory_cap()
    if estimate is None or estimate <= cap:
        return
    advice = "take fewer steps (a larger dt) or a smaller model"
    if isinstance(method, Indirect) and method.ordering == "natural":
        advice = "use ordering='auto' (the AMD order), " + advice
    other = Direct() if isinstance(method, Indirect) else Indirect()
    other_estimate = memory_estimate(problem, other, N, scheme)
    if other_estimate is not None and other_estimate <= cap:
        advice += f", or the {other.name} method (estimated {_gb(other_estimate)})"
    raise InputError(
        f"the {method.name} solve of model '{problem.name}' at N = {N} steps ({fmt_count(problem.nx, 'state')}, "
        f"{fmt_count(problem.nu, 'control')}) is estimated to need {_gb(estimate)} of memory, above the cap of "
        f"{_gb(cap)}: "
        f"{advice}; or raise the cap with the environment variable OCPSTAB_MEMORY_CAP (for example "
        f"OCPSTAB_MEMORY_CAP=16G, or none), if the machine has the memory"
    )


# ---------------------------------------------------------------------- the result
def _result(
    problem: Problem,
    method: Method,
    scheme: Scheme | RKScheme,
    values: Mapping[str, float],
    dt: float,
    N: int,
    build_s: float,
    out: Outcome,
    bounds: tuple[np.ndarray, np.ndarray] | None = None,
) -> Result:
    if not out.finite or not math.isfinite(out.cost):
        status = Status.NONFINITE
    elif not out.solver_ok:
        status = Status.SOLVER_FAILED
    elif not out.residual <= out.residual_limit:
        status = Status.RESIDUAL_TOO_LARGE
    else:
        status = Status.SUCCESS
    explanation = status.explanation
    if status is Status.SOLVER_FAILED and method.failure_advice:
        explanation += " " + method.failure_advice
    message = f"{out.solver_message}. {explanation}"
    if status is Status.RESIDUAL_TOO_LARGE:
        message += f" ({out.residual_detail}: {out.residual:.3e} > {out.residual_limit:.3e})"
        if math.isnan(out.residual):
            message += (
                "; the equations are NaN at the returned point: the model is evaluated outside its domain there "
                "(a square root or logarithm of a negative number, a division by zero)"
            )
    t = np.linspace(0.0, N * dt, N + 1)
    stats = {**out.stats, "residual_tolerance": out.residual_limit, "build_cached": build_s == 0.0}
    active = None if bounds is None else active_set(out.u, *bounds, out.bound_multipliers)
    nu_bound = out.bound_multipliers
    if nu_bound is not None and active is not None and status is Status.SUCCESS:
        # ν = −∇ᵤH vanishes on a free control of a solution: its round-off (±1e-17) is not a multiplier
        nu_bound = np.where(active == 0, 0.0, nu_bound)
    result = Result(
        t=t,
        x=out.x,
        u=out.u,
        t_u=scheme.control_times(t, dt),
        lam=out.lam,
        t_lam=t.copy(),
        cost=out.cost if status is not Status.NONFINITE else math.nan,
        success=status is Status.SUCCESS,
        status=status,
        message=message,
        iterations=out.iterations,
        residual=out.residual,
        build_s=build_s,
        solve_s=out.seconds,
        method=method.name,
        scheme=scheme,
        params=dict(values),
        dt=dt,
        model=problem.name,
        stats=stats,
        multipliers=out.multipliers,
        t_multipliers=None if out.multipliers is None else scheme.multiplier_times(t, dt),
        pairing=method.pairing(scheme),
        stages=_stages(method.pairing(scheme), t, dt, out.stages),
        bound_multipliers=nu_bound,
        active=active,
        control_bounds=bounds,
        control_weight=problem.control_weight,
        endpoint=result_endpoint(problem, values, out.endpoint),
    )
    verdict, reason = dichotomy_verdict(problem, result)
    if verdict is True:
        return result
    # node controls and a control entering H linearly (∂²H/∂u² ≡ 0) have no one-step map on (x, λ):
    # nothing to judge, so no flag; the result says so
    if verdict is None and reason.startswith("not judged"):
        said = f"{message} The dichotomy is {reason}." if status is Status.SUCCESS else message
        return replace(result, message=said, stats={**stats, "dichotomy": reason})
    if verdict is None and status is not Status.SUCCESS:
        return result
    flag = Status.DICHOTOMY_LOST if verdict is False else Status.DICHOTOMY_UNKNOWN
    was = f" (solver outcome: {status.value})" if status is not Status.SUCCESS else ""
    message = f"{out.solver_message}{was}. {flag.explanation} {reason}"
    return replace(result, success=False, status=flag, message=message, stats={**stats, "dichotomy": reason})


def _stages(pairing: Scheme | RKScheme, t: np.ndarray, dt: float, stages: dict | None) -> dict | None:
    """`Result.stages` of an s-stage solution: the stage states and costates with their times."""
    if stages is None:
        return None
    return {
        "t": pairing.control_times(t, dt),
        "x": stages["x"],
        "t_lam": pairing.stage_costate_times(t, dt),
        "lam": stages["lam"],
    }


def active_set(
    u: np.ndarray, lower: np.ndarray, upper: np.ndarray, nu: np.ndarray | None = None, rtol: float = 1e-6
) -> np.ndarray:
    """+1 where a control sits at its upper bound, −1 at its lower bound, 0 where it is free.

    A bound is active where the control is within `rtol` · max(1, |bound|) of it; a control held in a
    box of zero width counts as at the bound its multiplier `nu` presses on (upper for ν ≥ 0).
    """
    u = np.asarray(u, dtype=float)
    with np.errstate(invalid="ignore"):
        at_upper = np.isfinite(upper) & (u >= upper - rtol * np.maximum(1.0, np.abs(upper)))
        at_lower = np.isfinite(lower) & (u <= lower + rtol * np.maximum(1.0, np.abs(lower)))
    out = at_upper.astype(np.int8) - at_lower.astype(np.int8)
    both = at_upper & at_lower
    if np.any(both):
        press = np.ones_like(u) if nu is None else np.where(np.asarray(nu) < 0, -1.0, 1.0)
        out[both] = press[both].astype(np.int8)
    return out


# ---------------------------------------------------------------------- the methods' own spellings
def solve_indirect(
    problem: Problem,
    dt: float,
    scheme: Scheme | float | str = MP,
    params: Mapping[str, object] | None = None,
    *,
    guess: Any = None,
    continuation: Any = "auto",
    solver: str = "newton",
    solver_options: Mapping[str, Any] | None = None,
    tol: float = 1e-8,
) -> Result:
    """Solve the indirect τ-scheme: ``solve(..., method=Indirect(solver, solver_options, continuation, tol))``.

    See `ocpstab.methods.Indirect` for the options and `solve` for the other arguments.

    Returns
    -------
    Result
        Nodal x, λ and the controls u at the τ-points; ``success`` false, with the status and
        the solver's message, when the rootfinder fails, the residual is above tolerance, the
        solution is not finite or the dichotomy is lost.
    """
    method = Indirect(solver=solver, solver_options=solver_options, continuation=continuation, tol=tol)
    return solve(problem, dt, scheme, params, method=method, guess=guess)


def solve_direct(
    problem: Problem,
    dt: float,
    scheme: Scheme | float | str = MP,
    params: Mapping[str, object] | None = None,
    *,
    guess: Any = None,
    ipopt_options: Mapping[str, Any] | None = None,
    warm_start: bool = True,
    tol: float = 1e-8,
) -> Result:
    """Solve the direct τ-scheme NLP: ``solve(..., method=Direct(ipopt_options, warm_start, tol))``.

    See `ocpstab.methods.Direct` for the options and `solve` for the other arguments.  The direct
    transcription fixes the costate pairing at 1 − τ: a partitioned scheme is accepted only as
    ``Scheme(tau, 1 - tau)``.

    Returns
    -------
    Result
        ``lam``: the nodal costates reconstructed from the multipliers; ``multipliers`` /
        ``t_multipliers``: the multipliers μ_n at the costate τ-points t_n − (1 − τ)Δt;
        ``pairing``: Scheme(τ, 1 − τ), whose indirect equations the solution satisfies.
    """
    method = Direct(ipopt_options=ipopt_options, warm_start=warm_start, tol=tol)
    return solve(problem, dt, scheme, params, method=method, guess=guess)


def transcribe_indirect(
    problem: Problem,
    N: int,
    *,
    solver: str = "newton",
    solver_options: Mapping[str, Any] | None = None,
    scheme: Scheme | RKScheme | float | str | None = None,
) -> Any:
    """The indirect transcription at N steps (from the one cache); `scheme` as in `transcribe`."""
    return transcribe(problem, N, Indirect(solver=solver, solver_options=solver_options), scheme)


def transcribe_direct(
    problem: Problem,
    N: int,
    *,
    ipopt_options: Mapping[str, Any] | None = None,
    scheme: Scheme | RKScheme | float | str | None = None,
) -> Any:
    """The direct transcription at N steps (from the one cache); `scheme` as in `transcribe`."""
    return transcribe(problem, N, Direct(ipopt_options=ipopt_options), scheme)
