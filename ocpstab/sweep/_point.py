"""Per-point analysis: solve one point, classify it (observed and theoretical), solve a column."""

from __future__ import annotations

import math
import time
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np

from ..kkt import kkt_modes
from ..linear.linearise import point_spectra
from ..linear.spectra import classifiable
from ..linear.spectra import classify as classify_spectra
from ..methods._interrupt import is_interrupt
from ..oscillation import oscillation_index
from ..pipeline import solve
from ..problem import Problem
from ..result import Result, Status
from ..scheme import RKScheme, Scheme
from ..stability import analyse, analyse_result
from ._spec import FIELDS, Column, scheme_of

__all__ = ["classify", "error_record", "iter_column", "observed_class_of", "run_column", "theory_class_of"]


def _solve(method: str, problem: Problem, dt: float, scheme: Scheme | RKScheme, values: Mapping[str, float], guess):
    """The one place where the sweep solves a point (through the one pipeline and its method table)."""
    return solve(problem, dt, scheme, values, method=method, guess=guess)


def theory_class_of(dichotomy_preserved: bool, theory_oscillatory: bool) -> str:
    """``unstable`` (dichotomy lost), ``oscillatory`` or ``smooth``."""
    if not dichotomy_preserved:
        return "unstable"
    return "oscillatory" if theory_oscillatory else "smooth"


def observed_class_of(success: bool, status: str, oscillatory: bool) -> str:
    """``unstable`` (status ``dichotomy_lost``), ``failed``, ``oscillatory`` or ``smooth``."""
    if status == Status.DICHOTOMY_LOST.value:
        return "unstable"
    if not success:
        return "failed"
    return "oscillatory" if oscillatory else "smooth"


def classify(method: str, problem: Problem, result: Result) -> dict[str, Any]:
    """The per-point record: observed oscillation, theory (transfer matrix), classes.

    Theory comes from the transfer matrix at the point for a linear-quadratic problem
    (`ocpstab.stability.analyse` with the scheme the solution satisfies, `result.pairing`:
    Scheme(τ, 1 − τ) for ``direct``), and from the step-by-step linearisation along
    the computed solution otherwise (`ocpstab.stability.analyse_result`, active-set aware
    for a problem with control bounds).  Node controls have no one-step map: their theory is the
    direct KKT recurrence (`ocpstab.kkt`, linear-quadratic models whose dynamics do not turn;
    ``unknown`` elsewhere).
    """
    osc = oscillation_index(result)
    # a trajectory with NaN or infinite values has no zig-zag to measure: its index is unknown, not infinite
    finite = bool(np.all(np.isfinite(result.x)) and np.all(np.isfinite(result.lam)) and np.all(np.isfinite(result.u)))
    index = float(osc.value) if finite else math.nan
    observed_osc = bool(result.success and osc.oscillatory)
    if result.pairing.node_controls:  # no one-step map: the direct KKT recurrence (symplectic: no dichotomy lost)
        theory_osc, dich, rho, known = _node_control_theory(problem, result)
    else:
        theory_osc, dich, rho, known = _one_step_theory(problem, result)
    theory_class = None if known else "unknown"
    return {
        "success": bool(result.success),
        "status": result.status.value,
        "oscillation_index": index,
        "oscillatory": observed_osc,
        "spectral_radius": rho,
        "dichotomy_preserved": dich,
        "theory_oscillatory": theory_osc,
        "theory_class": theory_class or theory_class_of(dich, theory_osc),
        "observed_class": observed_class_of(bool(result.success), result.status.value, observed_osc),
    }


def _one_step_theory(problem: Problem, result: Result) -> tuple[bool, bool, float, bool]:
    """(theory oscillatory, dichotomy preserved, spectral radius, known) from the one-step map of the point's pairing.

    A nonlinear model's theory is the linearisation along the solution: unknown (flag False, as for a point
    that failed) when the solution is not finite or the control enters the Hamiltonian linearly (no map).
    """
    spectra = point_spectra(problem, result.dt, result.pairing, result.params) if problem.is_linear_quadratic else None
    if spectra is not None and classifiable(spectra[1], result.dt):
        # the spectra the solve's dichotomy check took (kept by point_spectra), classified as `analyse` does
        d, c = spectra
        cl = classify_spectra(d, c, result.dt)
        return bool(cl.oscillatory), bool(cl.dichotomy_preserved), float(np.max(np.abs(d))), True
    if problem.is_linear_quadratic:  # not finite there: `analyse` says why (an error record)
        rep = analyse(problem, result.dt, result.pairing, result.params)
        return bool(rep.oscillatory), bool(rep.dichotomy_preserved), float(rep.spectral_radius), True
    if problem.control_regular and np.all(np.isfinite(result.x)) and np.all(np.isfinite(result.lam)):
        st = analyse_result(problem, result)
        osc, kept = bool(np.any(st.oscillatory)), bool(np.all(st.dichotomy_preserved))
        return osc, kept, float(np.max(st.spectral_radius)), True
    return False, False, math.nan, False


def _node_control_theory(problem: Problem, result: Result) -> tuple[bool, bool, float, bool]:
    """(theory oscillatory, dichotomy flag, largest mode, known) of a node-control point (`ocpstab.kkt`).

    Where the theory applies the recurrence is symplectic, its modes in pairs (z, 1/z): the flag is
    True.  Where it does not (a nonlinear model, continuous dynamics that turn) the point's theory is
    unknown and the flag False, as for a point that failed.
    """
    if problem.is_linear_quadratic:
        found = kkt_modes(problem, result.dt, result.scheme, problem.values(result.params))
        if found.oscillatory is not None:
            return found.oscillatory, True, float(np.max(np.abs(found.modes), initial=1.0)), True
    return False, False, math.nan, False


def error_record(exc: BaseException) -> dict[str, Any]:
    """The record of a point whose solve or analysis raised: failed, theory unknown."""
    return {
        "success": False,
        "status": f"error: {type(exc).__name__}: {exc}"[:300],
        "oscillation_index": math.nan,
        "oscillatory": False,
        "spectral_radius": math.nan,
        "dichotomy_preserved": False,
        "theory_oscillatory": False,
        "theory_class": "unknown",
        "observed_class": "failed",
    }


def run_column(problem: Problem, col: Column) -> list[dict[str, Any]]:
    """Solve one column, α downwards; a point that raises is recorded as failed and the column goes on."""
    return list(iter_column(problem, col))


def iter_column(problem: Problem, col: Column) -> Iterator[dict[str, Any]]:
    """`run_column` one point at a time: each record as soon as its point is done (a serial sweep writes it then).

    A Ctrl-C (also inside a solver) raises `KeyboardInterrupt`: the interrupted point yields no record.
    """
    base = problem.values(dict(col.overrides))
    dt = base["T"] / col.N
    scheme = scheme_of(col.tau)
    guess = None
    weight = problem.require_control_weight("a phase sweep")
    for alpha in sorted(col.alphas, reverse=True):
        values = {**base, weight: alpha}
        start = time.perf_counter()
        try:
            result = _solve(col.method, problem, dt, scheme, values, guess)
            record = classify(col.method, problem, result)
            # Warm start along alpha only where it helps: on a linear-quadratic problem the
            # solve is exact from any guess, and a cold start keeps every point reproducible
            # to the bit whatever order (or resume) it was computed in.
            if result.success and not problem.is_linear_quadratic:
                guess = result
        except Exception as exc:
            if is_interrupt(exc):  # a Ctrl-C inside a solver: the point is not computed, not failed
                raise KeyboardInterrupt from None
            record = error_record(exc)
        record.update(
            method=col.method,
            tau=col.tau,
            alpha=alpha,
            dt_requested=col.dt_requested,
            dt=dt,
            N=col.N,
            seconds=time.perf_counter() - start,
        )
        yield {k: record[k] for k in FIELDS}
