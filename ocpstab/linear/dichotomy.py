"""The dichotomy check of every solve: has the discrete system a solution satisfies lost the continuous dichotomy?

For a two-point boundary-value problem the split of growing and decaying modes is what stability
means (Ascher, Mattheij & Russell 1995; England & Mattheij 1988): a discretisation that turns a
growing mode into a decaying one must fit the terminal condition with that mode, whose amplitude
then grows like |μ|^{−N}.  The solve pipeline calls `dichotomy_warning` on every result and, when it
returns a reason, reports ``Status.DICHOTOMY_LOST`` (success false).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..errors import InputError
from ..problem import Problem, check_problem
from ..result import Result
from ..scheme import Scheme
from .linearise import linearise_result, point_spectra
from .spectra import GROWTH_TOL, classifiable, count_growing

__all__ = ["NOT_JUDGED_SINGULAR", "dichotomy_verdict", "dichotomy_warning", "free_arc_dichotomy", "lq_dichotomy"]

#: Why the dichotomy of a solve of a problem whose control enters the Hamiltonian linearly is not judged.
NOT_JUDGED_SINGULAR = (
    "not judged: the control enters the Hamiltonian linearly (∂²H/∂u² ≡ 0, a bang-bang or singular problem), so "
    "∇ᵤH = 0 does not determine the control and the discrete system has no one-step map on (x, lambda) to judge"
)


def _fmt(v: complex) -> str:
    return f"{v.real:.6g}" + (f"{v.imag:+.3g}j" if v.imag != 0 else "")


def lq_dichotomy(
    problem: Problem, dt: float, scheme: Scheme, values: Mapping[str, float]
) -> tuple[int, int, np.ndarray] | None:
    """The lean test of a linear-quadratic point (called on every solve; arguments not validated).

    Returns
    -------
    (n_growing, n_growing_continuous, eigenvalues) or None
        The two counts of `ocpstab.linear.spectra.dichotomy_counts` and the step eigenvalues;
        None when the point cannot be judged (the model is not finite there, or H_uu is singular).
    """
    spectra = point_spectra(problem, dt, scheme, values)
    if spectra is None:
        return None
    d, c = spectra
    if not classifiable(c, dt):
        return None
    n_grow, n_grow_c = count_growing(d, c, dt, GROWTH_TOL)
    return n_grow, n_grow_c, d


def free_arc_dichotomy(
    problem: Problem, dt: float, scheme: Scheme, values: Mapping[str, float]
) -> tuple[int, int, np.ndarray] | None:
    """For a linear-quadratic problem with control bounds: the dichotomy counts of its free-arc transfer matrix.

    The linearisation at the zero point, inside the box, is that of every step where no bound is active.
    None when the problem is not piecewise linear-quadratic, zero is not in the box, or the point cannot be judged.
    """
    if not (problem.linear_quadratic and problem.has_bounds):
        return None
    lb, ub = problem.control_bounds(values)
    if np.any(lb > 0) or np.any(ub < 0):
        return None  # zero is not a free point: no free-arc matrix to read there
    return lq_dichotomy(problem, dt, scheme, values)


def dichotomy_verdict(problem: Problem, result: Result) -> tuple[bool | None, str]:
    """Why a solve must not be trusted because its discrete system lost the dichotomy.

    Parameters
    ----------
    problem : Problem
    result : Result
        A result of either method (its pairing, Δt, parameters and, for a nonlinear problem,
        its solution are used).

    Returns
    -------
    (verdict, reason)
        (True, "") when the dichotomy is preserved; (False, why) when it is lost; (None, why)
        when it cannot be judged: a linear-quadratic point (or every step of a nonlinear
        solution) where the model gives NaN or infinite derivatives.

    Notes
    -----
    Criterion.  Linear-quadratic problem: the transfer matrix at the point, whose dichotomy
    decides the conditioning of the whole discrete boundary-value problem (a growing mode
    turned decaying must meet the terminal condition with an amplitude ~ |μ|^{−N}; on the
    jellyfish with iE and γΔt > 2 this is the |v| ≈ 1e19 blow-up).  It is judged whether or
    not the solver converged, since it is the cause of the failure.  Nonlinear problem: the
    frozen-coefficient linearisation around the converged solution, step by step; the solve
    is flagged when the dichotomy is lost at any step, counting only the hyperbolic modes
    (centre modes, such as the double zero of a cyclic coordinate, carry no growth and are
    left out of both counts, see `dichotomy_counts`).  A solve that did not converge is not
    linearised (its iterate is not a solution) and keeps its status.

    Not judged: a point or step where the model gives NaN or infinite derivatives (for example
    parameter values at which 1/α or 1/m overflow); the steps of a nonlinear solution that can
    be judged still are.  Not judged either: a scheme with node controls
    (``RKScheme(..., controls="nodes")``), which has no one-step map on (x, λ), and a problem whose
    control enters the Hamiltonian linearly (∂²H/∂u² structurally zero: the control cannot be
    eliminated at any step, so a linearisation would count modes of a map that does not exist); the
    pipeline does not flag such a solve and records the reason in ``stats["dichotomy"]`` and the message.
    """
    problem = check_problem(problem)
    if not isinstance(result, Result):
        raise InputError(f"`result` must be an ocpstab.Result, got {type(result).__name__}")
    if result.pairing.node_controls:
        # node controls couple two steps through the shared control: no one-step map on (x, λ) to judge
        # (the jellyfish's pencil keeps a reciprocal pair off the unit circle, docs/theory-rk.md)
        return None, "not judged: node controls have no one-step map on (x, lambda)"
    if not problem.control_regular:
        # ∂²H/∂u² ≡ 0: ∇ᵤH = 0 does not determine u, so no step has a control to eliminate and no map on (x, λ)
        return None, NOT_JUDGED_SINGULAR
    if problem.is_linear_quadratic:
        counts = lq_dichotomy(problem, result.dt, result.pairing, result.params)
        if counts is None:
            return None, (
                "The linearisation at this point is not finite (NaN or infinite derivatives at these parameter "
                "values), so whether the discrete system keeps the dichotomy cannot be judged."
            )
        if counts[0] == counts[1]:
            return True, ""
        n_grow, n_grow_c, d = counts
        eig = ", ".join(_fmt(v) for v in d)
        return False, (
            f"Transfer matrix at this point: {n_grow} eigenvalue(s) with |mu| > 1 (eigenvalues {eig}) "
            f"against {n_grow_c} continuous eigenvalue(s) with Re > 0."
        )
    if not result.success:
        # piecewise linear-quadratic: the free-arc matrix decides whether the discrete problem is well posed
        # wherever no bound is active
        counts = free_arc_dichotomy(problem, result.dt, result.pairing, result.params)
        if counts is not None and counts[0] != counts[1]:
            return False, (
                f"On its free arcs (no bound active) the transfer matrix has {counts[0]} eigenvalue(s) with "
                f"|mu| > 1 against {counts[1]} continuous eigenvalue(s) with Re > 0."
            )
        return True, ""
    lin = linearise_result(problem, result)
    N = lin.M.shape[0]
    counts = np.zeros((N, 2), dtype=int)
    judged = ~lin.nonfinite & ~np.any(np.isnan(lin.eigenvalues), axis=1)
    judged &= np.all(np.isfinite(lin.continuous_eigenvalues), axis=1)
    for n in np.flatnonzero(judged):  # numpy loop over small matrices
        if not classifiable(lin.continuous_eigenvalues[n], result.dt):
            judged[n] = False
            continue
        counts[n] = count_growing(lin.eigenvalues[n], lin.continuous_eigenvalues[n], result.dt, GROWTH_TOL)
    if N and not np.any(judged):
        return None, (
            "The linearisation is not finite at any step (NaN or infinite derivatives along the solution), "
            "so whether the discrete system keeps the dichotomy cannot be judged."
        )
    lost = judged & (counts[:, 0] != counts[:, 1])
    if not np.any(lost):
        return True, ""
    steps = np.flatnonzero(lost) + 1
    shown = ", ".join(str(k) for k in steps[:8]) + (" ..." if len(steps) > 8 else "")
    k = steps[0] - 1
    return False, (
        f"Linearised around the solution, {len(steps)} of {N} steps lose the dichotomy (steps {shown}; "
        f"step {k + 1}: {counts[k, 0]} discrete |mu| > 1 against {counts[k, 1]} continuous Re > 0)."
    )


def dichotomy_warning(problem: Problem, result: Result) -> str | None:
    """Why a solve must not be trusted because its discrete system lost the dichotomy; None otherwise.

    See `dichotomy_verdict` (a point that cannot be judged gives None here).
    """
    verdict, reason = dichotomy_verdict(problem, result)
    return reason if verdict is False else None
