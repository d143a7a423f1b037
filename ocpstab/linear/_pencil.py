"""The eigenvalues of one step's pencil, from numpy alone (no QZ): the step's two Schur complements.

The linearised step A dz_{n−1} + B_z dz_n + B_u du_n = 0 (A = ∂r/∂z_{n−1}, [B_z B_u] = [∂r/∂z_n ∂r/∂u])
is a pencil whose finite eigenvalues are those of the one-step map; eliminating the control forwards
gives the transfer matrix M, backwards its inverse.  See `step_eigenvalues` for how the two are
combined so that both ends of the spectrum are accurate.
"""

from __future__ import annotations

import numpy as np

from .spectra import sorted_discrete

__all__ = ["RATIONAL_MIN_NZ", "eigvals", "eliminate", "point_eigenvalues", "step_eigenvalues", "tau_eigenvalues"]

#: Size 2nx of the step from which the step eigenvalues of a τ-scheme with τ_λ = τ come from the continuous
#: ones (`tau_eigenvalues`, one eigenvalue problem of size 2nx) rather than from the pencil's two Schur
#: complements (two, and the solves of size 2nx + nu before them): 0.5 s against 2 s at nx = 400.
RATIONAL_MIN_NZ = 64

#: A map's eigenvalue below this multiple of ε‖map‖ is round-off (`_combine`).
_NOISE = 1e3 * np.finfo(float).eps


def eliminate(A: np.ndarray, B: np.ndarray, r: np.ndarray, nz: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Batched M = −(B⁻¹A)[:nz], c = −(B⁻¹r)[:nz]; steps whose B is singular become NaN (and flagged)."""
    rhs = np.concatenate([A, r[:, :, None]], axis=2)
    singular = np.zeros(A.shape[0], dtype=bool)
    try:
        X = np.linalg.solve(B, -rhs)
    except np.linalg.LinAlgError:
        X = np.empty_like(rhs)
        for k in range(A.shape[0]):  # numpy loop over small matrices
            try:
                X[k] = np.linalg.solve(B[k], -rhs[k])
            except np.linalg.LinAlgError:
                X[k], singular[k] = np.nan, True
    singular |= ~np.all(np.isfinite(X), axis=(1, 2))
    X[singular] = np.nan
    return X[:, :nz, :nz], X[:, :nz, nz], singular


def eigvals(M: np.ndarray) -> np.ndarray:
    """Eigenvalues of a stack (K, n, n); a NaN matrix gives NaN eigenvalues."""
    out = np.full(M.shape[:2], complex(np.nan, np.nan))
    ok = np.all(np.isfinite(M), axis=(1, 2))
    if np.any(ok):
        out[ok] = np.linalg.eigvals(M[ok])
    return out


def _shifted_pencil(A: np.ndarray, B: np.ndarray, nz: int) -> np.ndarray:
    """The pencil's eigenvalues when neither map exists (an eigenvalue at 0 and one at ∞ at once).

    (P + μQ) y = 0 with P = [A, B_u], Q = [B_z, 0] is (P + σQ)⁻¹Q y = y/(σ − μ) for any σ where
    P + σQ is invertible; the nz eigenvalues θ of largest modulus give μ = σ − 1/θ, the others are
    the control's structural zeros.  Absolute, not relative, accuracy (a fallback): θ within
    1e-12‖C‖ of 0 gives μ = ∞, and μ within the round-off 100ε‖C‖σ² of 0 is 0.
    """
    P = np.concatenate([A, B[:, nz:]], axis=1)
    Q = np.concatenate([B[:, :nz], np.zeros_like(B[:, nz:])], axis=1)
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(Q))):
        return np.full(nz, complex(np.nan, np.nan))
    for sigma in (1.0, -1.0, 2.0, -0.5):
        shifted = P + sigma * Q
        if not np.linalg.cond(shifted) < 1e12:
            continue
        C = np.linalg.solve(shifted, Q)
        theta, size = sorted_discrete(np.linalg.eigvals(C))[:nz], np.linalg.norm(C)
        infinite = np.abs(theta) <= 1e-12 * size  # round-off of an exact θ = 0
        mu = sigma - 1.0 / np.where(infinite, 1.0, theta)
        mu[np.abs(mu) <= 100 * np.finfo(float).eps * size * sigma**2] = 0.0  # round-off of an exact μ = 0
        return sorted_discrete(np.where(infinite, complex(np.inf, 0.0), mu))
    return np.full(nz, complex(np.nan, np.nan))


def step_eigenvalues(A: np.ndarray, B: np.ndarray, nz: int) -> np.ndarray:
    """Eigenvalues of stacked one-step maps, each row by decreasing modulus, accurate at both ends.

    Parameters
    ----------
    A : ndarray, shape (K, k, nz)
        ∂r/∂z_{n−1} of K steps.
    B : ndarray, shape (K, k, k)
        [∂r/∂z_n ∂r/∂u] of the same steps.
    nz : int
        2nx.

    Returns
    -------
    ndarray of complex, shape (K, nz)
        The finite eigenvalues μ of the pencil A v + μ B_z v + B_u w = 0 (∞ at a pole of the
        step); NaN only where the Jacobians are not finite or the pencil is singular (det ≡ 0).

    Notes
    -----
    numpy has no QZ algorithm, so the generalised problem is not solved as one pencil.  The
    control is eliminated twice instead: the forward map M (from B) and the backward map M⁻¹
    (from [∂r/∂z_{n−1} ∂r/∂u]), two Schur complements of the same pencil.  An eigenvalue λ of a
    matrix X is computed with an absolute error of about ε‖X‖, so its relative accuracy is
    |λ|/‖X‖.  Rank by rank (forward eigenvalues by decreasing, backward ones by increasing
    modulus) each eigenvalue is taken from the map in which it is larger relative to that map's
    norm: the forward map gives the large ones, the reciprocals of the backward map the small
    ones, each to full relative accuracy, also near a pole of the step where ‖M‖ → ∞ and M's own
    small eigenvalues are round-off of either sign.  Where neither map exists (a zero and an
    infinite eigenvalue at once) the pencil is shifted instead, see `_shifted_pencil`.
    """
    zeros = np.zeros(A.shape[:2])
    fwd, _, _ = eliminate(A, B, zeros, nz)
    bwd, _, _ = eliminate(B[:, :, :nz], np.concatenate([A, B[:, :, nz:]], axis=2), zeros, nz)
    d_f, d_b = eigvals(fwd), eigvals(bwd)
    n_f, n_b = _frobenius(fwd), _frobenius(bwd)
    out = np.empty((A.shape[0], nz), dtype=complex)
    for k in range(A.shape[0]):  # numpy loop over small matrices
        out[k] = _combine(d_f[k], d_b[k], n_f[k], n_b[k], A[k], B[k], nz)
    return out


def point_eigenvalues(A: np.ndarray, B: np.ndarray, nz: int) -> np.ndarray:
    """`step_eigenvalues` of one step (A (k, nz), B (k, k)), without the batching: the same numbers, faster."""
    fwd = _solve(B, -A)
    bwd = _solve(np.concatenate([A, B[:, nz:]], axis=1), -B[:, :nz])
    nan = np.full(nz, complex(np.nan, np.nan))
    d_f = nan if fwd is None else np.linalg.eigvals(fwd[:nz])
    d_b = nan if bwd is None else np.linalg.eigvals(bwd[:nz])
    n_f = np.nan if fwd is None else _frobenius(fwd[:nz])
    n_b = np.nan if bwd is None else _frobenius(bwd[:nz])
    return _combine(d_f, d_b, n_f, n_b, A, B, nz)


def _frobenius(M: np.ndarray) -> np.ndarray:
    """Frobenius norm over the last two axes (one formula for the batched and the single path)."""
    return np.sqrt(np.sum(np.abs(M) ** 2, axis=(-2, -1)))


def _solve(M: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
    try:
        X = np.linalg.solve(M, rhs)
    except np.linalg.LinAlgError:
        return None
    return X if np.all(np.isfinite(X)) else None


def _combine(d_f, d_b, n_f: float, n_b: float, A: np.ndarray, B: np.ndarray, nz: int) -> np.ndarray:
    """One step's eigenvalues from the forward (d_f, norm n_f) and backward (d_b, n_b) maps' (NaN: no map)."""
    if not (np.isfinite(n_f) or np.isfinite(n_b)):
        return _shifted_pencil(A, B, nz)
    f = sorted_discrete(d_f)
    nu = sorted_discrete(d_b)[::-1]  # by increasing modulus: rank k pairs with f[k]
    b = np.divide(1.0, nu, out=np.full(nu.shape, complex(np.inf, 0.0)), where=nu != 0)
    if not (np.isfinite(n_f) and np.isfinite(n_b)):
        # one map only: its eigenvalues carry an absolute error of about ε‖map‖.  Near a pole of the other
        # map's step (a zero and a pole at once, to round-off) that error reaches the map's smallest
        # eigenvalue, which is then noise of either sign: the shifted pencil decides instead
        d, norm = (b, n_b) if np.isfinite(n_b) else (f, n_f)
        small = np.min(np.abs(nu)) if np.isfinite(n_b) else np.min(np.abs(f))
        if _NOISE * norm < small:
            return d
        shifted = _shifted_pencil(A, B, nz)
        return d if np.any(np.isnan(shifted)) else shifted
    return sorted_discrete(np.where(np.abs(f) * n_b >= np.abs(nu) * n_f, f, b))


def tau_eigenvalues(continuous: np.ndarray, dt: float, tau: float) -> np.ndarray:
    """The step eigenvalues of a τ-scheme with τ_λ = τ from the continuous eigenvalues s, by decreasing modulus.

    Notes
    -----
    With one τ for the state and the costate the linearised step is z_n − z_{n−1} = Δt K z_{n−τ},
    z_{n−τ} = τ z_{n−1} + (1 − τ) z_n, the control eliminated as in K (its equation is linear in the
    τ-point values).  So M = (I − (1 − τ)Δt K)⁻¹ (I + τΔt K) is a rational function of K, and its
    eigenvalues are μ = (1 + τΔt s)/(1 − (1 − τ)Δt s): infinite at a pole of the step (a zero
    denominator).  Exact in exact arithmetic; each μ is as accurate as s, absolutely, so a μ near
    0 (1 + τΔt s ≈ 0) has less relative accuracy than `step_eigenvalues` gives, which the dichotomy
    counts (|μ| against 1) do not need.
    """
    s = np.asarray(continuous, dtype=complex)
    num, den = 1.0 + tau * dt * s, 1.0 - (1.0 - tau) * dt * s
    with np.errstate(divide="ignore", invalid="ignore"):
        mu = np.where(den == 0, complex(np.inf, 0.0), num / np.where(den == 0, 1.0, den))
    return sorted_discrete(mu)
