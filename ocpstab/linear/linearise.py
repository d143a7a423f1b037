"""The linearisation of one step of the discrete Euler–Lagrange equations, and its matrices.

One step r(z_{n−1}, ℓ_n, z_n) = 0 of a scheme (`ocpstab._step`, z = (x, λ), ℓ_n the step's local block:
the control u_n of a τ-scheme, the stages [X, Λ, U] of an s-stage one) is linearised with CasADi
Jacobians and the whole local block is eliminated numerically:

    [∂r/∂z_n  ∂r/∂ℓ] [dz_n; dℓ_n] = −∂r/∂z_{n−1} dz_{n−1}   ⇒   z_n = M z_{n−1} + m.

For a linear-quadratic problem the Jacobians are constant, so M and m are those of the whole
discrete system at one parameter point (the paper's A of Eq. 14 for τ = ½ and B of Eq. 21 for
τ = 0).  For a nonlinear problem the linearisation is taken around a computed solution, one
(M_n, m_n) per step, from one mapped Jacobian Function evaluated over the N steps.  The direct
transcription with state τ is analysed through its indirect pairing Scheme(τ, 1 − τ).

The same evaluation gives the blocks of the linearised continuous equations at the step's
τ-point, hence the continuous Hamiltonian matrix K (control eliminated).  The step eigenvalues come
from `step_eigenvalues` (numpy only, accurate at both ends of the spectrum).  Every Jacobian is
checked for finiteness: a model that gives NaN or ∞ at the point has no linearisation, and the
analyses built on this module refuse it rather than report numbers made from it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._memo import ProblemMemo
from .._step import TAU_STEP, Step, parameter_vector, step_for
from ..errors import InputError
from ..problem import Problem, check_dt, check_problem
from ..result import Result
from ..scheme import RKScheme, Scheme, as_scheme
from ._build import linearisation as _linearisation
from ._pencil import RATIONAL_MIN_NZ, eigvals, eliminate, point_eigenvalues, step_eigenvalues, tau_eigenvalues
from .spectra import sorted_continuous

__all__ = [
    "Linearisation",
    "TransferMatrix",
    "hamiltonian_matrix",
    "linearise_point",
    "linearise_result",
    "linearised_transfer_matrices",
    "point_spectra",
    "step_eigenvalues",
    "transfer_matrix",
]


@dataclass(frozen=True)
class _Jacobians:
    """Batched Jacobians of K steps: A (K, k, 2nx), B (K, k, k), r (K, k), the 9 continuous blocks."""

    A: np.ndarray
    B: np.ndarray
    r: np.ndarray
    blocks: list[np.ndarray]
    bad: np.ndarray

    def nonfinite(self) -> np.ndarray:
        """Per step: True when some Jacobian or residual entry is NaN or infinite."""
        return self.bad


def _jacobians(
    problem: Problem, zp, zn, local, P: np.ndarray, N: int | None = None, step: Step = TAU_STEP
) -> _Jacobians:
    """Evaluate the linearisation at one point (N None, 1-D inputs) or mapped over N steps (columns)."""
    fun, patterns = _linearisation(problem, step, N)
    if N is None:
        flat = np.array(fun(np.concatenate([zp, zn, local, P]))).T
    else:
        flat = np.array(fun(np.vstack([zp, zn, local, np.repeat(P[:, None], N, axis=1)]))).T
    out, start = [], 0
    for rows, cols, row, col in patterns:  # the structural nonzeros into dense matrices (zeros elsewhere)
        stop = start + row.size
        dense = np.zeros((flat.shape[0], rows, cols))
        dense[:, row, col] = flat[:, start:stop]
        out.append(dense)
        start = stop
    return _Jacobians(out[0], out[1], out[2][:, :, 0], out[3:], ~np.all(np.isfinite(flat), axis=1))


def _continuous(blocks: list[np.ndarray], active: np.ndarray | None = None) -> np.ndarray:
    """Batched K = [[f_x, 0], [−Hx_x, −Hx_λ]] − [[f_u], [−Hx_u]] Hu_u⁻¹ [Hu_x, Hu_λ]; NaN where Hu_u is singular.

    `active` (K, nu) marks controls held at a bound on that step: they are fixed there, so only the
    free controls are eliminated (an active control cuts the state–costate coupling through u).
    """
    fx, fu, _, hxx, hxu, hxl, hux, huu, hul = blocks
    if active is not None and np.any(active):
        fu, hxu, hux, hul, huu = (np.array(v, copy=True) for v in (fu, hxu, hux, hul, huu))
        k_idx, j_idx = np.nonzero(active)
        fu[k_idx, :, j_idx] = 0.0
        hxu[k_idx, :, j_idx] = 0.0
        hux[k_idx, j_idx, :] = 0.0
        hul[k_idx, j_idx, :] = 0.0
        huu[k_idx, j_idx, :] = 0.0
        huu[k_idx, :, j_idx] = 0.0
        huu[k_idx, j_idx, j_idx] = 1.0
    K0 = np.concatenate([np.concatenate([fx, np.zeros_like(fx)], axis=2), np.concatenate([-hxx, -hxl], axis=2)], axis=1)
    left, right = np.concatenate([fu, -hxu], axis=1), np.concatenate([hux, hul], axis=2)
    try:
        return K0 - left @ np.linalg.solve(huu, right)
    except np.linalg.LinAlgError:
        out = np.full_like(K0, np.nan)
        for k in range(K0.shape[0]):  # numpy loop over small matrices
            try:
                out[k] = K0[k] - left[k] @ np.linalg.solve(huu[k], right[k])
            except np.linalg.LinAlgError:
                pass
        return out


# ---------------------------------------------------------------------- the linearisation of steps
@dataclass(frozen=True)
class Linearisation:
    """The linearised steps: transfer matrices, continuous matrices and both spectra.

    Attributes
    ----------
    M : ndarray, shape (K, 2nx, 2nx)
        Transfer matrices (NaN at a pole of the step).
    m : ndarray, shape (K, 2nx)
        Affine parts: z_n ≈ M_n z_{n−1} + m_n.
    singular : ndarray of bool, shape (K,)
        True where [∂r/∂z_n ∂r/∂ℓ] is singular (an eigenvalue at infinity), ℓ the local block.
    K : ndarray, shape (K, 2nx, 2nx)
        Continuous Hamiltonian matrices at the steps' points (τ-points, or the b-weighted means of
        the stages).
    eigenvalues : ndarray of complex, shape (K, 2nx)
        Step eigenvalues (`step_eigenvalues`), each row by decreasing modulus.
    continuous_eigenvalues : ndarray of complex, shape (K, 2nx)
        Eigenvalues of K, each row by decreasing real part (NaN where H_uu is singular).
    nonfinite : ndarray of bool, shape (K,)
        True where the model gives NaN or ∞ Jacobians: no number of that row is meaningful.
    """

    M: np.ndarray
    m: np.ndarray
    singular: np.ndarray
    K: np.ndarray
    eigenvalues: np.ndarray
    continuous_eigenvalues: np.ndarray
    nonfinite: np.ndarray


def _linearisation_of(
    jac: _Jacobians,
    nz: int,
    z: np.ndarray | None = None,
    active: np.ndarray | None = None,
    rational: tuple[float, float] | None = None,
) -> Linearisation:
    """M, m, K and both spectra from the Jacobians; m from the residual, or from the trajectory z when given.

    `active` (K, nu): the controls held at a bound on each step (see `_continuous`).  `rational`
    (Δt, τ) of a τ-scheme with τ_λ = τ: the step eigenvalues from the continuous ones
    (`tau_eigenvalues`) wherever K is finite.
    """
    # at extreme inputs the products overflow: the infinities are masked as non-finite rows, not warned about
    with np.errstate(over="ignore", invalid="ignore"):
        M, c, singular = eliminate(jac.A, jac.B, jac.r if z is None else np.zeros_like(jac.r), nz)
        affine = c if z is None else z[1:] - np.einsum("nij,nj->ni", M, z[:-1])
        K = _continuous(jac.blocks, active)
        raw = eigvals(K)
        cont = np.array([sorted_continuous(row) for row in raw])
        if rational is not None and np.all(np.isfinite(K)) and not np.any(jac.nonfinite()):
            eig = np.array([tau_eigenvalues(row, *rational) for row in raw])
        else:
            eig = step_eigenvalues(jac.A, jac.B, nz)
    return Linearisation(M, affine, singular, K, eig, cont, jac.nonfinite())


def _rational(
    problem: Problem, dt: float, scheme: Scheme | RKScheme, values: Mapping[str, float]
) -> tuple[float, float] | None:
    """(Δt, τ) where the step eigenvalues at the zero point come from K's (`tau_eigenvalues`), else None.

    A τ-scheme with τ_λ = τ, a step of at least `RATIONAL_MIN_NZ` (below it the pencil is as cheap
    and accurate at both ends), and zero strictly inside any control bounds (a free point).
    """
    if scheme.kind != "tau" or scheme.is_partitioned or 2 * problem.nx < RATIONAL_MIN_NZ:
        return None
    if problem.has_bounds:
        lb, ub = problem.control_bounds(values)
        if not (np.all(lb < 0) and np.all(ub > 0)):
            return None
    return float(dt), float(scheme.tau)


def _zero_point(problem: Problem, dt: float, scheme: Scheme | RKScheme, values: Mapping[str, float]) -> _Jacobians:
    """The Jacobians of one step of `scheme` at zero (exact for a linear-quadratic problem)."""
    step = step_for(scheme)
    nz, n_local = 2 * problem.nx, step.indirect_layout(problem, 1).n_local
    P = parameter_vector(problem, dt, scheme, values)
    return _jacobians(problem, np.zeros(nz), np.zeros(nz), np.zeros(n_local), P, step=step)


def linearise_point(
    problem: Problem, dt: float, scheme: Scheme | RKScheme, values: Mapping[str, float]
) -> Linearisation:
    """The linearisation of a linear-quadratic problem at one parameter point (K = 1; inputs not validated)."""
    jac = _zero_point(problem, dt, scheme, values)
    return _linearisation_of(jac, 2 * problem.nx, rational=_rational(problem, dt, scheme, values))


#: The spectra of the last points asked for, per problem: a sweep asks twice for each point (the solve's
#: dichotomy check, then the point's classification), and at PDE size each ask is two dense eigenproblems.
_SPECTRA: ProblemMemo[tuple[np.ndarray, np.ndarray] | None] = ProblemMemo(16)


def point_spectra(
    problem: Problem, dt: float, scheme: Scheme | RKScheme, values: Mapping[str, float]
) -> tuple[np.ndarray, np.ndarray] | None:
    """Step and continuous eigenvalues at one point, sorted: the lean form of `linearise_point`.

    The same numbers as ``linearise_point`` (the same solves, one step unbatched), for the check
    made on every solve; None when the model is not finite at the point or H_uu is singular.  A
    large τ-scheme step with τ_λ = τ takes its step eigenvalues from K's (`tau_eigenvalues`).
    The last points' spectra are kept (copies are returned).
    """
    key = (float(dt), scheme, tuple(sorted((k, float(v)) for k, v in values.items())))
    found = _SPECTRA.get(problem, key, lambda: _point_spectra(problem, dt, scheme, values))[0]
    return None if found is None else (found[0].copy(), found[1].copy())


def _point_spectra(
    problem: Problem, dt: float, scheme: Scheme | RKScheme, values: Mapping[str, float]
) -> tuple[np.ndarray, np.ndarray] | None:
    nz = 2 * problem.nx
    jac = _zero_point(problem, dt, scheme, values)
    if jac.nonfinite()[0]:
        return None
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is a non-finite result, handled as one
        K = _continuous(jac.blocks)[0]
        if not np.all(np.isfinite(K)):
            return None
        continuous = np.linalg.eigvals(K)
        rational = _rational(problem, dt, scheme, values)
        if rational is not None:  # from K's eigenvalues: one eigenvalue problem instead of three
            return tau_eigenvalues(continuous, *rational), sorted_continuous(continuous)
        return point_eigenvalues(jac.A[0], jac.B[0], nz), sorted_continuous(continuous)


def check_result(problem: Problem, result: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nodal x, λ and u (N s, nu) of a finite `result` of `problem`, or an InputError naming `result`."""
    if not isinstance(result, Result):
        raise InputError(f"`result` must be an ocpstab.Result, got {type(result).__name__}")
    x, lam, u = np.asarray(result.x), np.asarray(result.lam), np.asarray(result.u)
    N, nx, s = x.shape[0] - 1, problem.nx, result.pairing.stages
    if x.shape != (N + 1, nx) or lam.shape != (N + 1, nx) or u.shape != (N * s, problem.nu):
        raise InputError(
            f"`result` must hold nodal x ({N + 1}, {nx}), lam ({N + 1}, {nx}) and u ({N * s}, {problem.nu}) "
            f"of model '{problem.name}', got x {x.shape}, lam {lam.shape}, u {u.shape}"
        )
    if result.pairing.kind != "tau":  # an s-stage step: its window holds the stages
        stages = result.stages or {}
        for key in ("x", "lam"):
            got = np.asarray(stages.get(key, np.zeros((0, 0))))
            if got.shape != (N * s, nx):
                raise InputError(
                    f"`result` of the {s}-stage scheme {result.pairing.name} must hold its stage states and costates "
                    f"(`stages['{key}']` of shape ({N * s}, {nx})), got {got.shape}"
                )
            if not np.all(np.isfinite(got)):
                raise InputError(
                    f"`result` has NaN or infinite stage values `stages['{key}']`: it cannot be linearised"
                )
    for name, arr in (("x", x), ("lam", lam), ("u", u)):
        if not np.all(np.isfinite(arr)):
            raise InputError(
                f"`result` has NaN or infinite {name} (status {result.status.value}): a solution that is not "
                "finite cannot be linearised"
            )
    return x, lam, u


def linearise_result(problem: Problem, result: Result) -> Linearisation:
    """The linearisation around a computed solution, one row per step, from one mapped evaluation.

    The Jacobians of step n are taken at (z_{n−1}, ℓ_n, z_n) with the scheme the solution
    satisfies (``result.pairing``; ℓ_n = u_n, or the stages of ``result.stages`` and the stage
    controls); K_n at the step's point.  With control bounds the step's
    Jacobian is that of the discrete minimum principle (a control at its bound is fixed) and K_n
    eliminates only the free controls (``result.active``): the analysis follows the active set.
    Validates `problem` and `result` (finite, of this problem's shape); rows of steps where the
    model is not finite are flagged `nonfinite`.
    """
    problem = check_problem(problem)
    x, lam, u = check_result(problem, result)
    N, nx = x.shape[0] - 1, problem.nx
    z = np.hstack([x, lam])
    scheme = result.pairing
    step = step_for(scheme)
    P = parameter_vector(problem, result.dt, scheme, result.params)
    if result.stages is None:
        local = u
    else:
        local = np.hstack([np.asarray(result.stages[k]).reshape(N, -1) for k in ("x", "lam")] + [u.reshape(N, -1)])
    active = None if result.active is None else np.any((np.asarray(result.active) != 0).reshape(N, -1, u.shape[1]), 1)
    jac = _jacobians(problem, z[:-1].T, z[1:].T, local.T, P, N, step)
    return _linearisation_of(jac, 2 * nx, z=z, active=active)


def nonfinite_error(problem: Problem, where: str) -> InputError:
    """The error of an analysis refused because the model is not finite `where`."""
    return InputError(
        f"model '{problem.name}' gives NaN or infinite derivatives of its dynamics or costs {where}: "
        "there is no linearisation to analyse (check the model's expressions and parameter values)"
    )


# ---------------------------------------------------------------------- public matrices
@dataclass(frozen=True)
class TransferMatrix:
    """The affine one-step map z_n = M z_{n−1} + m of the discrete Hamiltonian system.

    Attributes
    ----------
    M : ndarray, shape (2nx, 2nx)
        Transfer matrix (NaN when the step's implicit part is singular).
    m : ndarray, shape (2nx,)
        Affine part.
    singular : bool
        True when [∂r/∂z_n ∂r/∂u] is singular (an eigenvalue at infinity).
    """

    M: np.ndarray
    m: np.ndarray
    singular: bool


def check_point(problem: object, dt: object, scheme: object, params: object, what: str):
    """Validate (problem, dt, scheme, params) of a linear-quadratic analysis at one point."""
    problem = check_problem(problem)
    problem.require_regular_control(what)
    if not problem.is_linear_quadratic:
        raise InputError(
            f"model '{problem.name}' is not linear-quadratic: {what} depends on the solution; "
            "analyse a computed solution (analyse_result, linearised_transfer_matrices)"
        )
    return problem, check_dt(dt), as_scheme(scheme), problem.values(params)


def transfer_matrix(
    problem: Problem, dt: float, scheme: Scheme | float | str, params: Mapping[str, object] | None = None
) -> TransferMatrix:
    """The transfer matrix of a linear-quadratic problem at one parameter point.

    Parameters
    ----------
    problem : Problem
        Must be linear-quadratic (constant Jacobians); for a nonlinear problem use
        `linearised_transfer_matrices` on a computed solution.
    dt : float
        Time step Δt (need not divide T: the one-step map does not depend on N).
    scheme : Scheme, float or str
        The indirect scheme; pass ``scheme.direct_pairing()`` for the direct transcription.
    params : mapping, optional
        Parameter overrides.

    Returns
    -------
    TransferMatrix

    Raises
    ------
    InputError
        For an invalid argument, a nonlinear model, or a model that is not finite at the point.

    Notes
    -----
    For the jellyfish this is the paper's A (Eq. 14, τ = ½) and B (Eq. 21, τ = 0).
    """
    problem, dt, scheme, values = check_point(problem, dt, scheme, params, "the transfer matrix")
    lin = linearise_point(problem, dt, scheme, values)
    if lin.nonfinite[0]:
        raise nonfinite_error(problem, f"at dt = {dt:g}, alpha = {values.get('alpha', float('nan')):g}")
    return TransferMatrix(lin.M[0], lin.m[0], bool(lin.singular[0]))


def linearised_transfer_matrices(problem: Problem, result: Result) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-step transfer matrices of the linearisation around a computed solution.

    Parameters
    ----------
    problem : Problem
    result : Result
        A finite solution of either method (nodal costates, shape (N+1, nx)); its pairing,
        Δt and parameters are used.

    Returns
    -------
    M : ndarray, shape (N, 2nx, 2nx)
        dz_n = M_n dz_{n−1}, the Jacobians taken at (z_{n−1}, z_n, u_n).
    m : ndarray, shape (N, 2nx)
        m_n = z_n − M_n z_{n−1}, so that z_n ≈ M_n z_{n−1} + m_n near the solution.
    singular : ndarray of bool, shape (N,)
    """
    problem = check_problem(problem)
    problem.require_regular_control("the transfer matrix")
    lin = linearise_result(problem, result)
    if np.any(lin.nonfinite):
        raise nonfinite_error(problem, f"at steps {_steps(lin.nonfinite)} of the solution")
    return lin.M, lin.m, lin.singular


def _steps(mask: np.ndarray) -> str:
    steps = np.flatnonzero(mask) + 1
    return ", ".join(str(k) for k in steps[:8]) + (" ..." if len(steps) > 8 else "")


def hamiltonian_matrix(
    problem: Problem, params: Mapping[str, object] | None = None, *, at: Mapping[str, Any] | None = None
) -> np.ndarray:
    """The continuous Hamiltonian matrix K, control eliminated: d(x, λ)/dt = K (x, λ) + k.

    Parameters
    ----------
    problem : Problem
    params : mapping, optional
        Parameter overrides.
    at : mapping, optional
        ``{"x", "u", "lam"}`` (any of them, finite, of the model's sizes): the point of
        linearisation, zero by default (exact for a linear-quadratic problem).

    Returns
    -------
    ndarray, shape (2nx, 2nx)
        K = [[f_x, 0], [−H_xx, −f_xᵀ]] − [[f_u], [−H_xu]] H_uu⁻¹ [H_ux, f_uᵀ] from
        ẋ = f, λ̇ = −∇ₓH, 0 = ∇ᵤH (paper's Eq. 5).  For the jellyfish its eigenvalues are ±γ.

    Raises
    ------
    InputError
        For an invalid argument, a model that is not finite at the point, or H_uu singular there.
    """
    problem = check_problem(problem)
    values = problem.values(params)
    if at is not None and not isinstance(at, Mapping):
        raise InputError(f"`at` must be a mapping with any of x, u, lam, got {type(at).__name__}")
    at = dict(at or {})
    if set(at) - {"x", "u", "lam"}:
        raise InputError(f"`at` keys must be among x, u, lam, got {sorted(set(at) - {'x', 'u', 'lam'})}")
    point = {}
    for key, size in (("x", problem.nx), ("u", problem.nu), ("lam", problem.nx)):
        try:
            arr = np.asarray(at.get(key, np.zeros(size)), dtype=float).ravel()
        except (TypeError, ValueError):
            raise InputError(f"`at['{key}']` must be {size} number(s)") from None
        if arr.size != size or not np.all(np.isfinite(arr)):
            raise InputError(f"`at['{key}']` must be {size} finite number(s), got {arr.tolist()}")
        point[key] = arr
    z = np.concatenate([point["x"], point["lam"]])
    P = np.concatenate([[1.0, 0.5, 0.5], problem.parameter_vector(values)])
    jac = _jacobians(problem, z, z, point["u"], P)
    if jac.nonfinite()[0]:
        raise nonfinite_error(problem, "at this point")
    K = _continuous(jac.blocks)[0]
    if not np.all(np.isfinite(K)):
        raise InputError(f"model '{problem.name}': ∂²H/∂u² is singular at this point, K does not exist")
    return K
