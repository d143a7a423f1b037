"""The pendulum study (paper Sec. 4, Fig. 4): solutions, oscillation measures and the onset of oscillation.

Functions the reproduction calls:

- :func:`fig4_data`: x₁(t) (and u) for α ∈ {1e-2, 1e-3, 1e-4} at Δt = 0.2, MP, indirect and,
  when a direct solver is passed, direct;
- :func:`oscillation_index` and :func:`zigzag_count`: the two measures used on trajectories;
- :func:`transfer_eigenvalues`: eigenvalues of the linearised discrete Euler–Lagrange step
  along a computed trajectory;
- :func:`onset_study`: the predicted onset α (from the linearisation) against the observed
  one (from the trajectories), by a sweep in α refined by bisection;
- :func:`onset_table`: those onsets for several Δt beside the paper's α_th ~ O(Δt²) rule;
- :func:`convergence_study`: the error against a fine grid and its slope in Δt;
- :func:`pendulum_study`: all of the above with timings.

Notes
-----
**Transfer matrix of step n.**  The per-step residual r(z_{n−1}, z_n, u_n) = 0 of Eq. 6
(:func:`ocpstab.indirect.step_residual`, z = (x, λ), 2 nₓ + n_u equations) is linearised
at the computed (z_{n−1}, z_n, u_n):  A δz_{n−1} + B (δz_n, δu_n) = 0 with
A = ∂r/∂z_{n−1}, B = ∂r/∂(z_n, u_n).  Eliminating δu_n gives δz_n = M_n δz_{n−1},
M_n = −[B⁻¹ A] restricted to its first 2 nₓ rows.  For the jellyfish this is the paper's
A (Eq. 14) exactly.

**Predicted onset.**  For a linear time-invariant system the mid-point rule maps each
eigenvalue h of the continuous Hamiltonian matrix to μ = (1 + hΔt/2)/(1 − hΔt/2); μ is on
the negative real axis exactly when h is real with |h|Δt > 2 (the jellyfish's
γΔt > 2, i.e. α < α_th,MP).  A complex pair (the spring's oscillation) never maps there.
So the local criterion, with frozen coefficients along the trajectory, is: *step n is
oscillatory when M_n has a real negative eigenvalue*; the predicted onset is the largest α
(for a given Δt) at which some step of the computed trajectory is oscillatory.  An
eigenvalue counts as real when |Im μ| ≤ 1e-8 |μ|.

**Observed onset.**  A trajectory y_0 … y_N *zigzags* at n when its increments reverse
sign twice in a row, Δy_n Δy_{n+1} < 0 and Δy_{n+1} Δy_{n+2} < 0, with the three |Δy|
above a floor of 1e-6 × (max y − min y) (round-off and solver noise never count).  A
resolved smooth curve has its extrema many steps apart; two extrema at adjacent nodes
are the step-to-step alternation of a negative eigenvalue.  The observed onset is the
largest α at which x₁ or u zigzags (``observed``, the components the paper plots), or
at which any component of x, λ or u does (``observed_any``).

**Oscillation index** (a graded measure, for the ordering in α):
I(y) = mean|Δ³y| / (4 mean|Δy|), clipped to [0, 1]: the total variation of the second
differences relative to (four times) the total variation of y, per difference.  It is 1 for a pure alternation
(−1)ⁿ and O((Δt/ℓ)²) for a curve that varies on a time scale ℓ ≫ Δt.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .errors import InputError
from .indirect import solve_indirect, step_residual
from .models.pendulum import pendulum
from .problem import Problem
from .result import Result
from .scheme import MP, Scheme

__all__ = [
    "FIG4_ALPHAS",
    "ONSET_KEYS",
    "Onset",
    "convergence_study",
    "fig4_data",
    "onset_study",
    "onset_table",
    "oscillation_index",
    "pendulum_study",
    "transfer_eigenvalues",
    "zigzag_count",
]

#: The three control weights of the paper's Fig. 4.
FIG4_ALPHAS = (1e-2, 1e-3, 1e-4)

#: ``solve_direct(problem, dt, scheme, params) -> Result``, e.g. ``ocpstab.direct.solve_direct``.
DirectSolver = Callable[[Problem, float, Scheme, Mapping[str, float]], Result]


# ------------------------------------------------------------------ measures
def oscillation_index(y: np.ndarray, floor: float = 1e-12) -> float:
    """I(y) = mean|Δ³y| / (4 mean|Δy|), clipped to [0, 1]; 0 for a (numerically) constant y.

    Parameters
    ----------
    y : array_like, shape (n,)
        A trajectory sampled on a uniform grid.
    floor : float
        Below ``floor × max(1, max|y|)`` total variation, y counts as constant.
    """
    y = np.asarray(y, dtype=float).ravel()
    if y.size < 4:
        return 0.0
    tv = float(np.abs(np.diff(y)).sum())
    if tv <= floor * max(1.0, float(np.abs(y).max())):
        return 0.0
    return min(1.0, float(np.abs(np.diff(y, 3)).mean() / (4.0 * np.abs(np.diff(y)).mean())))


def zigzag_count(y: np.ndarray, floor: float = 1e-6) -> int:
    """Number of n with two consecutive reversals of the increments (Δyₙ Δyₙ₊₁ < 0 and Δyₙ₊₁ Δyₙ₊₂ < 0).

    Increments below ``floor × (max y − min y)`` never count.
    """
    y = np.asarray(y, dtype=float).ravel()
    d = np.diff(y)
    if d.size < 3:
        return 0
    big = np.abs(d) > floor * max(float(np.ptp(y)), np.finfo(float).tiny)
    rev = (d[:-1] * d[1:] < 0) & big[:-1] & big[1:]
    return int(np.sum(rev[:-1] & rev[1:]))


# ------------------------------------------------------------------ linearisation
_JAC_CACHE: dict[tuple[int, int], tuple[Problem, ca.Function]] = {}


def _step_jacobians(problem: Problem, N: int) -> ca.Function:
    """(∂r/∂z_prev, ∂r/∂(z_next, u)) of the step residual, mapped over N steps (cached per problem and N)."""
    key = (id(problem), N)
    hit = _JAC_CACHE.get(key)
    if hit is not None and hit[0] is problem:
        return hit[1]
    F = step_residual(problem)
    zp, zn = ca.SX.sym("zp", 2 * problem.nx), ca.SX.sym("zn", 2 * problem.nx)
    u = ca.SX.sym("u", problem.nu)
    dt, tx, tl = ca.SX.sym("dt"), ca.SX.sym("tau"), ca.SX.sym("tau_lam")
    p = ca.SX.sym("p", problem.p.numel())
    r = F(zp, zn, u, dt, tx, tl, p)
    J = ca.Function("step_jac", [zp, zn, u, dt, tx, tl, p], [ca.jacobian(r, zp), ca.jacobian(r, ca.vertcat(zn, u))])
    if len(_JAC_CACHE) > 64:
        _JAC_CACHE.clear()
    _JAC_CACHE[key] = (problem, J.map(N))
    return _JAC_CACHE[key][1]


def transfer_matrices(problem: Problem, result: Result) -> np.ndarray:
    """One-step transfer matrices M_n of the linearised discrete Euler–Lagrange system.

    Returns
    -------
    ndarray, shape (N, 2 nₓ, 2 nₓ)
        δz_n = M_n δz_{n−1}, z = (x, λ), with the control eliminated (see the module Notes).
    """
    if result.lam.shape[0] != result.t.size:
        raise InputError("`result` must carry nodal costates (an indirect result)")
    nx, nu, N = problem.nx, problem.nu, result.t.size - 1
    Z = np.hstack([result.x, result.lam]).T
    A, B = _step_jacobians(problem, N)(
        Z[:, :-1],
        Z[:, 1:],
        result.u.T,
        result.dt,
        result.scheme.tau_x,
        result.scheme.tau_lam,
        problem.parameter_vector(result.params),
    )
    nr, nz = 2 * nx + nu, 2 * nx
    A = np.asarray(A).reshape(nr, N, nz).transpose(1, 0, 2)
    B = np.asarray(B).reshape(nr, N, nr).transpose(1, 0, 2)
    return -np.linalg.solve(B, A)[:, :nz, :]


def transfer_eigenvalues(problem: Problem, result: Result) -> np.ndarray:
    """Eigenvalues of every step's transfer matrix, shape (N, 2 nₓ), complex."""
    return np.linalg.eigvals(transfer_matrices(problem, result))


def negative_real_steps(eigenvalues: np.ndarray, rtol: float = 1e-8) -> np.ndarray:
    """Indices of the steps whose transfer matrix has a real negative eigenvalue."""
    e = np.asarray(eigenvalues)
    neg = (e.real < 0) & (np.abs(e.imag) <= rtol * np.abs(e))
    return np.flatnonzero(neg.any(axis=1))


# ------------------------------------------------------------------ Fig. 4
def fig4_data(
    alphas: Sequence[float] = FIG4_ALPHAS,
    dt: float = 0.2,
    params: Mapping[str, float] | None = None,
    *,
    solve_direct: DirectSolver | None = None,
    reference_dt: float | None = 0.0125,
    problem: Problem | None = None,
) -> dict[str, Any]:
    """Data of Fig. 4: the MP solutions for each α, indirect and (optionally) direct.

    Parameters
    ----------
    alphas : sequence of float
    dt : float
    params : mapping, optional
        Overrides of the pendulum's parameters (α is set per curve).
    solve_direct : callable, optional
        ``solve_direct(problem, dt, scheme, params) -> Result``; without it only the
        indirect method is solved.
    reference_dt : float or None
        Also solve indirect MP on this fine grid, as the converged solution the
        figure draws for comparison (None: skip).
    problem : Problem, optional
        The pendulum by default.

    Returns
    -------
    dict
        ``dt``, ``params`` and ``curves``: one entry per α with ``indirect`` (and
        ``direct``) each holding t, x1, t_u, u, success, status, residual, solve_s,
        oscillation {x1, u} (index) and zigzag {x1, u}; plus ``diff_direct_indirect``
        (max |Δx|, |Δu|) when both were solved, and ``reference`` (the fine-grid
        curve) when `reference_dt` is given.
    """
    problem = problem or pendulum()
    base = dict(params or {})
    curves = []
    for alpha in alphas:
        values = {**base, "alpha": float(alpha)}
        entry: dict[str, Any] = {"alpha": float(alpha)}
        ind = solve_indirect(problem, dt, MP, values)
        entry["indirect"] = _curve(ind)
        if solve_direct is not None:
            dr = solve_direct(problem, dt, MP, values)
            entry["direct"] = _curve(dr)
            if dr.x.shape == ind.x.shape and dr.u.shape == ind.u.shape:
                entry["diff_direct_indirect"] = {
                    "x": float(np.max(np.abs(dr.x - ind.x))),
                    "u": float(np.max(np.abs(dr.u - ind.u))),
                }
        if reference_dt is not None:
            fine = solve_indirect(problem, reference_dt, MP, values)
            entry["reference"] = {"dt": float(reference_dt), **_curve(fine)}
        curves.append(entry)
    return {"dt": float(dt), "scheme": "MP", "params": problem.values(base), "curves": curves}


def _curve(r: Result) -> dict[str, Any]:
    x1, u = r.x[:, 0], r.u[:, 0]
    return {
        "method": r.method,
        "t": r.t,
        "x1": x1,
        "t_u": r.t_u,
        "u": u,
        "y2": r.x[:, 2],
        "success": r.success,
        "status": r.status.value,
        "residual": r.residual,
        "solve_s": r.solve_s,
        "oscillation": {"x1": oscillation_index(x1), "u": oscillation_index(u)},
        "zigzag": {"x1": zigzag_count(x1), "u": zigzag_count(u)},
    }


# ------------------------------------------------------------------ onset
#: The onset criteria of :func:`onset_study`, in order.
ONSET_KEYS = ("predicted", "predicted_sustained", "observed", "observed_any")


def _components(problem: Problem, r: Result) -> list[tuple[str, np.ndarray]]:
    out = [(name, r.x[:, i]) for i, name in enumerate(problem.state_names)]
    out += [(f"lam_{name}", r.lam[:, i]) for i, name in enumerate(problem.state_names)]
    return out + [(name, r.u[:, j]) for j, name in enumerate(problem.control_names)]


@dataclass(frozen=True)
class Onset:
    """The α below which a criterion holds, bracketed.

    Attributes
    ----------
    alpha : float or None
        Geometric mid-point of the bracket; None if the criterion never held in range.
    bracket : tuple of float or None
        (α where it holds, α above where it does not).
    criterion : str
    """

    alpha: float | None
    bracket: tuple[float, float] | None
    criterion: str


def onset_study(
    dt: float = 0.2,
    params: Mapping[str, float] | None = None,
    *,
    alpha_range: tuple[float, float] = (1e-4, 1e-1),
    points: int = 13,
    rtol: float = 0.01,
    problem: Problem | None = None,
) -> dict[str, Any]:
    """Predicted (linearisation) and observed (zigzag) onset α of indirect MP, by sweep and bisection.

    The sweep runs from the largest α down (each solve warm-started from the previous
    one); the first grid interval where a criterion switches on is bisected
    geometrically until its relative width is below `rtol`.

    Returns
    -------
    dict
        ``predicted``, ``predicted_sustained``, ``observed`` and ``observed_any`` (each an
        :class:`Onset`), ``sweep`` (per α: success, negative-eigenvalue steps, zigzags of
        x1 and u, the components that zigzag, oscillation indices),
        ``dt``, ``solves`` and ``paper_rule`` (α_th,MP of the jellyfish formula at this
        Δt with m = b = 1, the paper's "conservative" O(Δt²) rule).
    """
    problem = problem or pendulum()
    lo, hi = alpha_range
    if not (0 < lo < hi) or points < 2:
        raise InputError(
            f"`alpha_range` must be (lo, hi) with 0 < lo < hi and `points` ≥ 2, got {alpha_range} and {points}"
        )
    base = dict(params or {})
    solves = 0
    cache: dict[float, dict[str, Any]] = {}
    last: list[Result | None] = [None]

    def probe(alpha: float) -> dict[str, Any]:
        nonlocal solves
        if alpha in cache:
            return cache[alpha]
        r = solve_indirect(problem, dt, MP, {**base, "alpha": alpha}, guess=last[0])
        if not r.success and last[0] is not None:
            r = solve_indirect(problem, dt, MP, {**base, "alpha": alpha})
        solves += 1
        rec: dict[str, Any] = {"alpha": alpha, "success": r.success}
        if r.success:
            last[0] = r
            neg = negative_real_steps(transfer_eigenvalues(problem, r))
            rec.update(
                negative_steps=neg.tolist(),
                zigzag={"x1": zigzag_count(r.x[:, 0]), "u": zigzag_count(r.u[:, 0])},
                zigzag_any=[name for name, y in _components(problem, r) if zigzag_count(y) > 0],
                oscillation={"x1": oscillation_index(r.x[:, 0]), "u": oscillation_index(r.u[:, 0])},
            )
        cache[alpha] = rec
        return rec

    def predicted(rec: dict[str, Any]) -> bool:
        return rec["success"] and len(rec["negative_steps"]) > 0

    def sustained(rec: dict[str, Any]) -> bool:
        steps = rec["negative_steps"] if rec["success"] else []
        return any(b == a + 1 for a, b in itertools.pairwise(steps))

    def observed(rec: dict[str, Any]) -> bool:
        return rec["success"] and (rec["zigzag"]["x1"] > 0 or rec["zigzag"]["u"] > 0)

    def observed_any(rec: dict[str, Any]) -> bool:
        return rec["success"] and len(rec["zigzag_any"]) > 0

    grid = [float(a) for a in np.geomspace(hi, lo, points)]
    sweep = [probe(a) for a in grid]
    out: dict[str, Any] = {"dt": float(dt), "alpha_range": [lo, hi], "sweep": sweep}
    for name, test, text in (
        ("predicted", predicted, "some step's transfer matrix has a real negative eigenvalue"),
        ("predicted_sustained", sustained, "two consecutive steps have a real negative eigenvalue"),
        ("observed", observed, "x1 or u zigzags (two consecutive reversals of the increments)"),
        ("observed_any", observed_any, "some component of x, λ or u zigzags"),
    ):
        out[name] = _bisect(grid, probe, test, rtol, text, last)
    out["solves"] = solves
    c = 0.5
    out["paper_rule"] = (c * dt) ** 2 / (1.0 - (c * dt) ** 2) if c * dt < 1 else None
    return out


def _bisect(grid, probe, test, rtol, text, last) -> Onset:
    flags = [test(probe(a)) for a in grid]
    if not any(flags):
        return Onset(None, None, text)
    i = flags.index(True)
    if i == 0:
        return Onset(None, (grid[0], math.inf), text + " (already at the top of the range)")
    below, above = grid[i], grid[i - 1]
    while above / below > 1.0 + rtol:
        mid = math.sqrt(above * below)
        last[0] = None  # start each bisection probe from the default guess: no path dependence
        if test(probe(mid)):
            below = mid
        else:
            above = mid
    return Onset(math.sqrt(above * below), (below, above), text)


def onset_table(
    dts: Sequence[float] = (0.4, 0.2, 0.1, 0.05),
    params: Mapping[str, float] | None = None,
    *,
    alpha_range: tuple[float, float] = (1e-4, 1e-1),
    points: int = 13,
    problem: Problem | None = None,
) -> list[dict[str, Any]]:
    """The onset α of every criterion of :func:`onset_study` per Δt, beside the paper's O(Δt²) rule.

    Returns
    -------
    list of dict
        Per Δt: ``dt``, one α (or None) per :data:`ONSET_KEYS` and their brackets, ``paper_rule`` and ``solves``.
    """
    problem = problem or pendulum()
    rows = []
    for dt in dts:
        o = onset_study(float(dt), params, alpha_range=alpha_range, points=points, problem=problem)
        row: dict[str, Any] = {"dt": float(dt), "paper_rule": o["paper_rule"], "solves": o["solves"]}
        for key in ONSET_KEYS:
            row[key] = o[key].alpha
            row[key + "_bracket"] = list(o[key].bracket) if o[key].bracket else None
        rows.append(row)
    return rows


def convergence_study(
    alpha: float = 1e-2,
    dts: Sequence[float] = (0.2, 0.1, 0.05, 0.025),
    ref_dt: float = 0.003125,
    params: Mapping[str, float] | None = None,
    *,
    solve_direct: DirectSolver | None = None,
    problem: Problem | None = None,
) -> dict[str, Any]:
    """Max error of the states at the common nodes against a fine-grid solution, and its slope in Δt.

    Each Δt must be a multiple of `ref_dt` so the coarse nodes are fine nodes.  The slope
    is the least-squares fit of log(error) on log(Δt) (2 expected for MP).

    Returns
    -------
    dict
        ``alpha``, ``dts``, ``ref_dt`` and per method (``indirect``, and ``direct`` when
        given) ``errors`` and ``slope`` (None if a solve failed).
    """
    problem = problem or pendulum()
    values = {**dict(params or {}), "alpha": float(alpha)}
    solvers: dict[str, Callable[[float], Result]] = {"indirect": lambda dt: solve_indirect(problem, dt, MP, values)}
    if solve_direct is not None:
        solvers["direct"] = lambda dt: solve_direct(problem, dt, MP, values)
    out: dict[str, Any] = {"alpha": float(alpha), "dts": [float(d) for d in dts], "ref_dt": float(ref_dt)}
    for name, solve in solvers.items():
        ref = solve(float(ref_dt))
        errors: list[float] = []
        for dt in dts:
            stride = round(dt / ref_dt)
            if abs(stride * ref_dt - dt) > 1e-9 * dt:
                raise InputError(f"`dts`: {dt:g} is not a multiple of `ref_dt` = {ref_dt:g}")
            r = solve(float(dt))
            ok = r.success and ref.success
            errors.append(float(np.max(np.abs(r.x - ref.x[::stride]))) if ok else math.nan)
        good = all(math.isfinite(e) and e > 0 for e in errors)
        slope = float(np.polyfit(np.log(dts), np.log(errors), 1)[0]) if good else None
        out[name] = {"errors": errors, "slope": slope, "reference_success": ref.success}
    return out


# ------------------------------------------------------------------ all
def pendulum_study(
    *,
    dt: float = 0.2,
    params: Mapping[str, float] | None = None,
    solve_direct: DirectSolver | None = None,
    onset_points: int = 13,
    onset_dts: Sequence[float] = (0.4, 0.2, 0.1, 0.05),
) -> dict[str, Any]:
    """Fig. 4 data, oscillation measures, onsets (at `dt` and per Δt) and convergence, timed.

    Returns
    -------
    dict
        ``fig4`` (see :func:`fig4_data`), ``onset`` (see :func:`onset_study`, with the
        Onsets as dicts), ``onset_table`` (see :func:`onset_table`), ``convergence``
        (see :func:`convergence_study`) and ``timing`` {fig4_s, onset_s, onset_table_s,
        convergence_s, total_s}.
    """
    problem = pendulum()
    t0 = time.perf_counter()
    fig4 = fig4_data(dt=dt, params=params, solve_direct=solve_direct, problem=problem)
    t1 = time.perf_counter()
    onset = onset_study(dt, params, points=onset_points, problem=problem)
    t2 = time.perf_counter()
    table = onset_table(onset_dts, params, problem=problem) if onset_dts else []
    t3 = time.perf_counter()
    conv = convergence_study(params=params, solve_direct=solve_direct, problem=problem)
    t4 = time.perf_counter()
    for key in ONSET_KEYS:
        o = onset[key]
        onset[key] = {"alpha": o.alpha, "bracket": list(o.bracket) if o.bracket else None, "criterion": o.criterion}
    timing = {"fig4_s": t1 - t0, "onset_s": t2 - t1, "onset_table_s": t3 - t2, "convergence_s": t4 - t3}
    timing["total_s"] = t4 - t0
    return {"fig4": fig4, "onset": onset, "onset_table": table, "convergence": conv, "timing": timing}
