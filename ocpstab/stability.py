"""Linear stability reports of the discrete Hamiltonian system: eigenvalues, oscillation, dichotomy.

The linearisation, the matrices and the spectra are those of `ocpstab.linear`; this module turns
them into reports at one parameter point (`analyse`, linear-quadratic models) and step by step
along a computed solution (`analyse_result`, any model).  The direct transcription with state τ is
analysed through its indirect pairing Scheme(τ, 1 − τ): its optimality conditions are exactly that
scheme's (see `ocpstab.scheme`), so the matrices are the same.

Two notions of stability are reported:

* ``spectral_radius_le_1``: ρ(M) ≤ 1, the paper's (initial-value) notion.  When the continuous
  system has a growing mode it holds only if the discretisation has lost that mode (indirect iE
  on the jellyfish with γΔt > 2), so it is reported but not used.
* ``dichotomy_preserved``: the number of discrete eigenvalues with |μ| > 1 equals the number of
  eigenvalues of the continuous Hamiltonian matrix with Re > 0.  For a two-point boundary-value
  problem this split of growing and decaying modes is what stability means.  **The toolkit warns
  on the dichotomy**: every solve returns ``Status.DICHOTOMY_LOST`` (success false) when the scheme
  its solution satisfies has lost it, see `ocpstab.linear.dichotomy.dichotomy_warning`.

A discrete mode is **oscillatory** when its eigenvalue lies on or near the negative real axis while
its continuous counterpart e^{μΔt} is real and positive (`ocpstab.linear.spectra.classify`).

Every analysis refuses a model that gives NaN or infinite derivatives at the point (an InputError
saying so) rather than reporting eigenvalues made from them.  The theoretical onset in α lives in
`ocpstab.onset` and is re-exported here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._format import Summarised
from .errors import InputError
from .linear.dichotomy import dichotomy_warning
from .linear.linearise import (
    TransferMatrix,
    check_point,
    hamiltonian_matrix,
    linearise_point,
    linearise_result,
    linearised_transfer_matrices,
    nonfinite_error,
    transfer_matrix,
)
from .linear.spectra import (
    ANGLE_TOL,
    CENTRE_RTOL,
    GROWTH_TOL,
    Classification,
    check_angle_tol,
    check_growth_tol,
    classify,
    dichotomy_counts,
)
from .onset import TheoreticalOnset, check_alpha_range, theoretical_onset
from .problem import Problem, check_problem
from .result import Result
from .scheme import Scheme

__all__ = [
    "ANGLE_TOL",
    "CENTRE_RTOL",
    "GROWTH_TOL",
    "Classification",
    "StabilityReport",
    "StepwiseStability",
    "TheoreticalOnset",
    "TransferMatrix",
    "analyse",
    "analyse_result",
    "check_alpha_range",
    "classify",
    "dichotomy_counts",
    "dichotomy_warning",
    "hamiltonian_matrix",
    "linearised_transfer_matrices",
    "theoretical_onset",
    "transfer_matrix",
]


def _pairs(z: np.ndarray) -> list[list[float]]:
    return [[float(v.real), float(v.imag)] for v in np.asarray(z, dtype=complex).ravel()]


@dataclass(frozen=True, repr=False)
class StabilityReport(Summarised):
    """Linear stability of a discrete Hamiltonian system at one parameter point.

    Attributes
    ----------
    model : str
    scheme : Scheme
        The indirect scheme analysed (a direct transcription's pairing for ``direct``).
    dt, alpha : float
    params : dict
    matrix : ndarray, shape (2nx, 2nx)
        Transfer matrix M (NaN when the step is singular).
    affine : ndarray, shape (2nx,)
        Affine part m.
    eigenvalues : ndarray of complex
        Eigenvalues of M, by decreasing modulus (∞ at a pole of the step).
    continuous_matrix : ndarray, shape (2nx, 2nx)
        Continuous Hamiltonian matrix K (control eliminated).
    continuous_eigenvalues : ndarray of complex
        Eigenvalues of K, by decreasing real part.
    spectral_radius : float
        ρ(M) (inf when the step is singular).
    spectral_radius_le_1 : bool
        The paper's IVP notion ρ ≤ 1.
    n_growing, n_growing_continuous : int
        Discrete |μ| > 1 and continuous Re μ > 0 counts.
    dichotomy_preserved : bool
        n_growing == n_growing_continuous: the notion the toolkit warns on.
    oscillatory : bool
        Some discrete eigenvalue near the negative real axis has a real positive
        continuous counterpart e^{μΔt}.
    singular : bool
    """

    SUMMARY = (
        ("model", "model", "text"),
        ("scheme", "scheme", "scheme"),
        ("alpha", "alpha", "value"),
        ("dt", "dt", "value"),
        ("spectral radius", "spectral_radius", "value"),
        ("oscillatory", "oscillatory", "flag"),
        ("dichotomy preserved", "dichotomy_preserved", "flag"),
    )

    model: str
    scheme: Scheme
    dt: float
    alpha: float
    params: dict[str, float]
    matrix: np.ndarray
    affine: np.ndarray
    eigenvalues: np.ndarray
    continuous_matrix: np.ndarray
    continuous_eigenvalues: np.ndarray
    spectral_radius: float
    spectral_radius_le_1: bool
    n_growing: int
    n_growing_continuous: int
    dichotomy_preserved: bool
    oscillatory: bool
    singular: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready keys (eigenvalues as [re, im] pairs)."""
        return {
            "model": self.model,
            "scheme": self.scheme,
            "tau": self.scheme.to_dict()["tau"],
            "tau_costate": self.scheme.to_dict()["tau_costate"],
            "dt": self.dt,
            "alpha": self.alpha,
            "params": dict(self.params),
            "eigenvalues": _pairs(self.eigenvalues),
            "spectral_radius": self.spectral_radius,
            "spectral_radius_le_1": self.spectral_radius_le_1,
            "continuous_eigenvalues": _pairs(self.continuous_eigenvalues),
            "n_growing": self.n_growing,
            "n_growing_continuous": self.n_growing_continuous,
            "dichotomy_preserved": self.dichotomy_preserved,
            "oscillatory": self.oscillatory,
            "singular": self.singular,
            "transfer_matrix": self.matrix,
            "affine": self.affine,
            "continuous_matrix": self.continuous_matrix,
        }


def analyse(
    problem: Problem,
    dt: float,
    scheme: Scheme | float | str,
    params: Mapping[str, object] | None = None,
    *,
    growth_tol: float = GROWTH_TOL,
    angle_tol: float = ANGLE_TOL,
) -> StabilityReport:
    """Stability of a linear-quadratic problem's discrete system at one point.

    Parameters
    ----------
    problem : Problem
        Linear-quadratic.
    dt : float
        Time step Δt > 0 (need not divide T).
    scheme : Scheme, float or str
        Indirect scheme (``Scheme(tau).direct_pairing()`` for the direct transcription).
    params : mapping, optional
        Parameter overrides.
    growth_tol : float
        Tolerance on log|μ| and Re(μ)Δt when counting growing modes, see `classify`
        (default `GROWTH_TOL` = 1e-8).
    angle_tol : float
        Half-angle of the oscillation cones, radians, see `classify` (default `ANGLE_TOL` = π/4).

    Returns
    -------
    StabilityReport

    Raises
    ------
    InputError
        For an invalid argument, a nonlinear model, or a model that gives NaN or infinite
        derivatives at the point (no eigenvalues are made up from them).

    Notes
    -----
    On the jellyfish the eigenvalues are the paper's Eq. 15 (MP) and Eq. 22 (iE); see
    `ocpstab.models.jellyfish.indirect_eigenvalues` for every τ.

    Examples
    --------
    >>> import numpy as np
    >>> from ocpstab.models import jellyfish
    >>> from ocpstab.models.jellyfish import indirect_eigenvalues
    >>> from ocpstab.stability import analyse
    >>> rep = analyse(jellyfish(), 0.1, "iE", {"alpha": 1e-3})
    >>> bool(rep.spectral_radius < 1), bool(rep.dichotomy_preserved)  # "stable" by ρ, yet the dichotomy is lost
    (True, False)
    >>> bool(np.allclose(np.sort(rep.eigenvalues.real), np.sort(indirect_eigenvalues(0.0, 0.1, 1e-3))))  # closed form
    True
    """
    problem, dt, scheme, values = check_point(problem, dt, scheme, params, "the stability analysis")
    growth_tol, angle_tol = check_growth_tol(growth_tol), check_angle_tol(angle_tol)
    lin = linearise_point(problem, dt, scheme, values)
    where = f"at dt = {dt:g}, alpha = {values.get('alpha', float('nan')):g} ({scheme.name})"
    if lin.nonfinite[0]:
        raise nonfinite_error(problem, where)
    d, c = lin.eigenvalues[0], lin.continuous_eigenvalues[0]
    if np.any(np.isnan(c)):
        extreme = max(values, key=lambda k: abs(np.log10(abs(values[k]))) if values[k] else 0.0)
        raise InputError(
            f"model '{problem.name}': the continuous matrix K is not finite {where}: ∂²H/∂u² is singular there, or "
            "the analysis cannot be made in floating point at these inputs (the most extreme parameter: "
            f"`{extreme}` = {values[extreme]:g})"
        )
    cl = classify(d, c, dt, growth_tol=growth_tol, angle_tol=angle_tol)
    rho = float(np.max(np.abs(d)))
    return StabilityReport(
        model=problem.name,
        scheme=scheme,
        dt=dt,
        alpha=values.get("alpha", float("nan")),
        params=values,
        matrix=lin.M[0],
        affine=lin.m[0],
        eigenvalues=d,
        continuous_matrix=lin.K[0],
        continuous_eigenvalues=c,
        spectral_radius=rho,
        spectral_radius_le_1=bool(rho <= 1.0),
        n_growing=cl.n_growing,
        n_growing_continuous=cl.n_growing_continuous,
        dichotomy_preserved=cl.dichotomy_preserved,
        oscillatory=cl.oscillatory,
        singular=bool(lin.singular[0]),
    )


@dataclass(frozen=True, repr=False)
class StepwiseStability(Summarised):
    """Stability of the linearisation of a computed solution, step by step.

    Attributes
    ----------
    model : str
    scheme : Scheme
    dt, alpha : float
    matrices : ndarray, shape (N, 2nx, 2nx)
        M_n.
    eigenvalues : ndarray of complex, shape (N, 2nx)
        Eigenvalues of M_n, each row by decreasing modulus.
    continuous_eigenvalues : ndarray of complex, shape (N, 2nx)
        Eigenvalues of K at step n's τ-point, by decreasing real part.
    spectral_radius : ndarray, shape (N,)
    oscillatory : ndarray of bool, shape (N,)
    dichotomy_preserved : ndarray of bool, shape (N,)
    n_growing, n_growing_continuous : ndarray of int, shape (N,)
    """

    SUMMARY = (
        ("model", "model", "text"),
        ("scheme", "scheme", "scheme"),
        ("alpha", "alpha", "value"),
        ("dt", "dt", "value"),
        ("steps", "spectral_radius", "count"),
        ("max spectral radius", "max_spectral_radius", "value"),
        ("oscillatory", "any_oscillatory", "flag"),
        ("dichotomy preserved", "all_dichotomy_preserved", "flag"),
    )

    model: str
    scheme: Scheme
    dt: float
    alpha: float
    matrices: np.ndarray
    eigenvalues: np.ndarray
    continuous_eigenvalues: np.ndarray
    spectral_radius: np.ndarray
    oscillatory: np.ndarray
    dichotomy_preserved: np.ndarray
    n_growing: np.ndarray
    n_growing_continuous: np.ndarray

    @property
    def max_spectral_radius(self) -> float:
        """max_n ρ(M_n)."""
        return float(np.max(self.spectral_radius))

    @property
    def any_oscillatory(self) -> bool:
        """True if some step has an oscillatory mode."""
        return bool(np.any(self.oscillatory))

    @property
    def steps_lost(self) -> np.ndarray:
        """Indices n (1-based step numbers) where the dichotomy is lost."""
        return np.flatnonzero(~self.dichotomy_preserved) + 1

    @property
    def all_dichotomy_preserved(self) -> bool:
        """True if no step loses the dichotomy."""
        return bool(np.all(self.dichotomy_preserved))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (per-step arrays included)."""
        worst = int(np.argmax(self.spectral_radius))
        return {
            "model": self.model,
            "scheme": self.scheme,
            "tau": self.scheme.to_dict()["tau"],
            "tau_costate": self.scheme.to_dict()["tau_costate"],
            "dt": self.dt,
            "alpha": self.alpha,
            "steps": len(self.spectral_radius),
            "spectral_radius": self.max_spectral_radius,
            "spectral_radius_le_1": bool(self.max_spectral_radius <= 1.0),
            "eigenvalues": _pairs(self.eigenvalues[worst]),
            "continuous_eigenvalues": _pairs(self.continuous_eigenvalues[worst]),
            "worst_step": worst + 1,
            "oscillatory": self.any_oscillatory,
            "oscillatory_steps": int(np.sum(self.oscillatory)),
            "dichotomy_preserved": self.all_dichotomy_preserved,
            "dichotomy_lost_steps": [int(k) for k in self.steps_lost],
            "per_step": {
                "spectral_radius": self.spectral_radius,
                "oscillatory": self.oscillatory,
                "dichotomy_preserved": self.dichotomy_preserved,
                "n_growing": self.n_growing,
                "n_growing_continuous": self.n_growing_continuous,
            },
        }


def analyse_result(
    problem: Problem, result: Result, *, growth_tol: float = GROWTH_TOL, angle_tol: float = ANGLE_TOL
) -> StepwiseStability:
    """Step-by-step stability of the linearisation around a computed solution.

    Parameters
    ----------
    problem : Problem
    result : Result
        A finite solution of either method; it is linearised with the indirect scheme its
        solution satisfies (``result.pairing``: Scheme(τ, 1 − τ) for a direct solve).
    growth_tol : float
        See `classify` (default `GROWTH_TOL` = 1e-8).
    angle_tol : float
        See `classify` (default `ANGLE_TOL` = π/4).

    Returns
    -------
    StepwiseStability

    Raises
    ------
    InputError
        For an invalid argument, a result that is not finite, or a model that gives NaN or
        infinite derivatives (or a singular ∂²H/∂u²) at some step of the solution.

    Notes
    -----
    The per-step Jacobians come from one mapped CasADi Function over the N steps; the
    continuous matrix K is evaluated at the step's τ-point.  This is the frozen coefficient
    analysis: each step is judged as if its linearisation held everywhere.
    """
    problem = check_problem(problem)
    problem.require_regular_control("the stability analysis")
    growth_tol, angle_tol = check_growth_tol(growth_tol), check_angle_tol(angle_tol)
    lin = linearise_result(problem, result)
    bad = lin.nonfinite | np.any(np.isnan(lin.continuous_eigenvalues), axis=1)
    if np.any(bad):
        steps = np.flatnonzero(bad) + 1
        shown = ", ".join(str(k) for k in steps[:8]) + (" ..." if len(steps) > 8 else "")
        raise nonfinite_error(problem, f"(or a singular ∂²H/∂u²) at steps {shown} of the solution")
    d, c = lin.eigenvalues, lin.continuous_eigenvalues
    N = d.shape[0]
    osc, keep = np.zeros(N, dtype=bool), np.zeros(N, dtype=bool)
    ng, ngc = np.zeros(N, dtype=int), np.zeros(N, dtype=int)
    for n in range(N):  # numpy loop over small matrices
        cl = classify(d[n], c[n], result.dt, growth_tol=growth_tol, angle_tol=angle_tol)
        osc[n], keep[n], ng[n], ngc[n] = cl.oscillatory, cl.dichotomy_preserved, cl.n_growing, cl.n_growing_continuous
    return StepwiseStability(
        model=problem.name,
        scheme=result.pairing,
        dt=result.dt,
        alpha=result.alpha,
        matrices=lin.M,
        eigenvalues=d,
        continuous_eigenvalues=c,
        spectral_radius=np.max(np.abs(d), axis=1),
        oscillatory=osc,
        dichotomy_preserved=keep,
        n_growing=ng,
        n_growing_continuous=ngc,
    )
