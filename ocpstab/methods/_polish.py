"""The direct method's active-set polish: a bounded re-solve with the estimated active controls fixed.

An interior point leaves a nearly degenerate bound and its multiplier both about sqrt(μ) from
complementarity; the polish fixes the controls the solution puts at a bound, frees the others and
solves again from the solution, updating the two sets (a primal–dual active-set method), within a
budget of Ipopt iterations and of time (`POLISH_MAX_ITER`, `polish_budget`).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ._interrupt import solver_call

__all__ = ["POLISH_MAX_ITER", "POLISH_MIN_S", "POLISH_TIME_FRACTION", "per_control", "polish", "polish_budget"]

#: Ipopt iterations a re-solve of the active-set polish may take (it needs 1–2 where it helps).
POLISH_MAX_ITER = 25
#: The polish starts no re-solve once it has spent this fraction of the main solve's time (or `POLISH_MIN_S`).
POLISH_TIME_FRACTION = 1.0
#: Seconds the polish may always spend, however quick the main solve was.
POLISH_MIN_S = 0.05


def polish_budget(main_seconds: float) -> float:
    """Seconds the active-set polish may spend after a main solve of `main_seconds`."""
    return max(POLISH_MIN_S, POLISH_TIME_FRACTION * main_seconds)


def per_control(values: np.ndarray, weights, N: int) -> np.ndarray:
    """`values` (N s, nu) divided by each control's weight: Δt, Δt b_i of stage i (s, 1), or per step (N, s, 1)."""
    if np.ndim(weights) == 0:
        return values / weights
    s = weights.shape[-2]
    return (values.reshape(N, s, -1) / (weights if np.ndim(weights) == 3 else weights[None])).reshape(values.shape)


def polish(tr: Any, P, w, lam_g, lam_x, lbx, ubx, rounds: int = 6, budget: float = math.inf):
    """Re-solve with the estimated active controls fixed at their bounds and the others free.

    The estimate is the semismooth one: a control is held at its upper bound where u + ν ≥ ub, at its
    lower bound where u + ν ≤ lb (ν = λ_x/Δt).  After each re-solve a free control found outside its
    box is held at the bound it crossed and a held one whose multiplier has the wrong sign is freed
    (a primal–dual active-set update), for at most `rounds` re-solves of at most `POLISH_MAX_ITER`
    Ipopt iterations each, and no re-solve is started once `budget` seconds are spent.

    Returns
    -------
    (better, report)
        `better` is (out, w, lam_g, lam_x) of the last re-solve once its point is a KKT point of the
        bounded problem, or None; `report` is ``{"outcome", "rounds", "iterations", "seconds"}``.
    """
    begin = time.perf_counter()
    report: dict[str, Any] = {"outcome": "", "rounds": 0, "iterations": 0, "seconds": 0.0}

    def done(outcome: str, better=None):
        report.update(outcome=outcome, seconds=time.perf_counter() - begin)
        return better, report

    idx = tr.control_index.ravel()
    u, lb, ub = w[idx], lbx[idx], ubx[idx]
    nu_est = per_control(lam_x[tr.control_index], tr.step.control_weights(P, tr.N), tr.N).ravel()
    state = np.where(u + nu_est >= ub, 1, np.where(u + nu_est <= lb, -1, 0))
    finite_lb, finite_ub = np.nan_to_num(lb, neginf=0.0), np.nan_to_num(ub, posinf=0.0)
    slack = 1e-9 * np.maximum(1.0, np.maximum(np.abs(finite_lb), np.abs(finite_ub)))
    solver = tr.polish_solver(POLISH_MAX_ITER)
    x0, g0, m0 = w.copy(), lam_g, lam_x
    for _ in range(rounds):
        if time.perf_counter() - begin > budget:
            return done("stopped: time budget spent")
        held = state != 0
        if tr.n_constraints + np.unique(idx[held]).size > tr.size:
            # the held controls and the constraints outnumber the unknowns: the active set alone fixes the
            # point (a bang-bang solution), and a re-solve is overdetermined
            return done("skipped: the active set leaves no degree of freedom")
        fixed = np.where(state > 0, ub, lb)
        lbx2, ubx2 = lbx.copy(), ubx.copy()  # the other bounds (final state, free T) stay
        lbx2[idx], ubx2[idx] = -np.inf, np.inf
        lbx2[idx[held]] = ubx2[idx[held]] = fixed[held]
        x0[idx[held]] = fixed[held]
        out = solver_call(solver, x0=x0, p=P, lbg=0.0, ubg=0.0, lbx=lbx2, ubx=ubx2, lam_g0=g0, lam_x0=m0)
        st = solver.stats()
        report["rounds"] += 1
        report["iterations"] += int(st.get("iter_count", 0) or 0)
        if not st.get("success", False):
            return done(f"discarded: re-solve {st.get('return_status', 'failed')}")
        w2, lam_g2, lam_x2 = (np.asarray(out[k]).ravel() for k in ("x", "lam_g", "lam_x"))
        u2, mult = w2[idx], lam_x2[idx]
        above, below = ~held & (u2 > ub + slack), ~held & (u2 < lb - slack)
        wrong = (state > 0) & (mult < -slack) | (state < 0) & (mult > slack)
        if not (np.any(above) or np.any(below) or np.any(wrong)):
            return done("kept", (out, w2, lam_g2, lam_x2))
        state = np.where(above, 1, np.where(below, -1, np.where(wrong, 0, state)))
        x0, g0, m0 = np.clip(w2, lbx, ubx), lam_g2, lam_x2
    return done(f"discarded: no KKT point in {rounds} re-solves")


def bound_residual(u: np.ndarray, lam_x: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> float:
    """Primal violation of the control bounds and violated complementarity of their multipliers.

    λ_x > 0 is allowed only at the upper bound and λ_x < 0 only at the lower one: the measure is
    max(lb − u, u − ub, λ⁺ (ub − u), λ⁻ (u − lb)) over the finite bounds, λ± the positive and negative parts.
    """
    up, low = np.maximum(lam_x, 0.0), np.maximum(-lam_x, 0.0)
    with np.errstate(invalid="ignore"):
        terms = [
            np.where(np.isfinite(lb), lb - u, -np.inf),
            np.where(np.isfinite(ub), u - ub, -np.inf),
            np.where(np.isfinite(ub), up * (ub - u), up),
            np.where(np.isfinite(lb), low * (u - lb), low),
        ]
    return float(max(0.0, *(np.max(t, initial=0.0) for t in terms)))


def polish_final(tr: Any, P, out, w, lam_g, lam_x, lbx, ubx) -> tuple:
    """Re-solve once with the final state's bounds held where active and dropped where inactive.

    An interior point leaves an inactive bound's multiplier at about μ/distance (1e-8 to 1e-7 near a bound)
    where the indirect transversality condition has an exact zero; the re-solve (one or two Ipopt iterations
    from the solution) makes the free ones exact zeros and holds the active ones exactly.  It is kept only if
    it succeeds, the freed states stay inside their bounds and the held ones' multipliers have their sign.

    Returns
    -------
    (out, w, lam_g, lam_x)
        The re-solve's, or the arguments themselves.
    """
    last, nx = tr.layout.last_node, tr.problem.nx
    idx = np.arange(last, last + nx)
    x, lo, hi = w[idx], lbx[idx], ubx[idx]
    tol = 1e-7 * np.maximum(1.0, np.abs(x))
    with np.errstate(invalid="ignore"):
        at_hi, at_lo = np.isfinite(hi) & (x >= hi - tol), np.isfinite(lo) & (x <= lo + tol)
    free = (np.isfinite(lo) | np.isfinite(hi)) & ~at_hi & ~at_lo
    lbx2, ubx2, x0 = lbx.copy(), ubx.copy(), w.copy()
    lbx2[idx[free]], ubx2[idx[free]] = -np.inf, np.inf
    lbx2[idx[at_hi]] = ubx2[idx[at_hi]] = x0[idx[at_hi]] = hi[at_hi]
    lbx2[idx[at_lo]] = ubx2[idx[at_lo]] = x0[idx[at_lo]] = lo[at_lo]
    if tr.n_constraints + int(np.sum(at_hi | at_lo)) > tr.size:
        return out, w, lam_g, lam_x  # no degree of freedom left to re-solve for
    solver = tr.polish_solver(POLISH_MAX_ITER)
    new = solver_call(solver, x0=x0, p=P, lbg=0.0, ubg=0.0, lbx=lbx2, ubx=ubx2, lam_g0=lam_g, lam_x0=lam_x)
    if not solver.stats().get("success", False):
        return out, w, lam_g, lam_x
    w2, lam_g2, lam_x2 = (np.asarray(new[k]).ravel() for k in ("x", "lam_g", "lam_x"))
    x2, m2 = w2[idx], lam_x2[idx]
    with np.errstate(invalid="ignore"):
        outside = free & ((x2 < lo - tol) | (x2 > hi + tol))
    wrong = (at_hi & (m2 < -tol)) | (at_lo & (m2 > tol))
    if np.any(outside) or np.any(wrong):
        return out, w, lam_g, lam_x
    return new, w2, lam_g2, lam_x2
