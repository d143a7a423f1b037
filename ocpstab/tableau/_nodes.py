"""The jellyfish theory of the direct transcription with controls at the nodes: its KKT pencil and onset.

With node controls the control of a node is shared by the two steps that meet there, so the KKT
conditions are no one-step map on (x, λ).  They are a recurrence E y_{n−1} + F y_n = 0 on the block
y_n = (x_n, u_n, X_{n,1…s}, U_{n,2…s−1}, ξ_{n,1…s}, μ_n) of node n and the step that ends there
(docs/theory-rk.md, "Controls at the nodes"); its generalised eigenvalues z (y_n = z y_{n−1}) are the
modes.  numpy has no QZ, so the pencil is solved shifted: (−E − σF)⁻¹F v = θ v with z = σ + 1/θ, σ
chosen where −E − σF is well conditioned (never an inversion at a pole of the recurrence).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from ._data import ButcherTableau, check_tableau
from ._theory import _check_positive


def _check_controls(tableau: ButcherTableau, controls: object) -> str:
    if controls not in ("stages", "nodes"):
        raise InputError(f"`controls` must be 'stages' or 'nodes', got {controls!r}")
    at_nodes = tableau.stages >= 2 and abs(tableau.c[0]) < 1e-14 and abs(tableau.c[-1] - 1) < 1e-14
    if controls == "nodes" and not at_nodes:
        raise InputError(
            f"`controls` = 'nodes' needs c_1 = 0 and c_s = 1, got {tableau.name} with c = "
            f"{np.round(tableau.c, 6).tolist()}"
        )
    return str(controls)


def node_control_pencil(
    tableau: ButcherTableau, dt: float, alpha: float, m: float = 1.0, b: float = 1.0, controls: str = "nodes"
) -> tuple[np.ndarray, np.ndarray]:
    """(E, F) of the direct transcription's KKT recurrence E y_{n−1} + F y_n = 0 on the jellyfish.

    The jellyfish m v̇ = −b v + u, L = ½v² + ½αu² (homogeneous part).  Block y_n: node n's x_n (and u_n
    with node controls), step n's stage states X_i, stage controls (all s, or the interior ones with node
    controls), the multipliers ξ_i of the stage constraints and μ_n of the step.  Rows: the stage and
    step constraints of step n, the stationarity in X_i and in the controls of step n, and at node n − 1
    the stationarity in x_{n−1} (−μ_{n−1} + μ_n + Σ_i ξ_{n,i} = 0) and, with node controls, in u_{n−1}:
    b_s ∇ᵤH(X_{n−1,s}, u_{n−1}, Λ_{n−1,s}) + b_1 ∇ᵤH(X_{n,1}, u_{n−1}, Λ_{n,1}) = 0.
    """
    check_tableau(tableau)
    controls = _check_controls(tableau, controls)
    h, alpha, m = _check_positive(dt, "dt"), _check_positive(alpha, "alpha"), _check_positive(m, "m")
    beta = float(b) / m
    A, w, s = tableau.A, tableau.b, tableau.stages
    nodes = controls == "nodes"
    own = list(range(1, s - 1)) if nodes else list(range(s))  # stage controls held by the step
    # indices in a block
    ix = 0
    iu = 1 if nodes else None
    iX = (2 if nodes else 1) + np.arange(s)
    iU = {i: iX[-1] + 1 + k for k, i in enumerate(own)}
    iXi = iX[-1] + 1 + len(own) + np.arange(s)
    imu = iXi[-1] + 1
    n = imu + 1
    E, F = np.zeros((n, n)), np.zeros((n, n))

    def control(i: int, Erow: np.ndarray, Frow: np.ndarray, coef: float) -> None:
        """Add coef·U_{n,i} to the row (U_1 = u_{n−1} in y_{n−1}, U_s = u_n in y_n with node controls)."""
        if nodes and i == 0:
            Erow[iu] += coef
        elif nodes and i == s - 1:
            Frow[iu] += coef
        else:
            Frow[iU[i]] += coef

    r = 0
    for i in range(s):  # X_i − x_{n−1} − h Σ_j a_ij (−β X_j + U_j/m) = 0
        F[r, iX[i]] += 1.0
        E[r, ix] -= 1.0
        for j in range(s):
            F[r, iX[j]] += h * A[i, j] * beta
            control(j, E[r], F[r], -h * A[i, j] / m)
        r += 1
    F[r, ix] += 1.0  # x_n − x_{n−1} − h Σ_i b_i (−β X_i + U_i/m) = 0
    E[r, ix] -= 1.0
    for i in range(s):
        F[r, iX[i]] += h * w[i] * beta
        control(i, E[r], F[r], -h * w[i] / m)
    r += 1
    for i in range(s):  # (1/h) ∂/∂X_i: b_i X_i − β (Σ_j a_ji ξ_j + b_i μ) − ξ_i/h = 0
        F[r, iX[i]] += w[i]
        F[r, iXi] += -beta * A[:, i]
        F[r, imu] += -beta * w[i]
        F[r, iXi[i]] += -1.0 / h
        r += 1
    for i in own:  # (1/h) ∂/∂U_i: α b_i U_i + (Σ_j a_ji ξ_j + b_i μ)/m = 0
        F[r, iU[i]] += alpha * w[i]
        F[r, iXi] += A[:, i] / m
        F[r, imu] += w[i] / m
        r += 1
    E[r, imu] -= 1.0  # ∂/∂x_{n−1}: −μ_{n−1} + μ_n + Σ_i ξ_{n,i} = 0
    F[r, imu] += 1.0
    F[r, iXi] += 1.0
    r += 1
    if nodes:  # (1/h) ∂/∂u_{n−1}: the two steps' stage terms
        E[r, iu] += alpha * (w[s - 1] + w[0])
        E[r, iXi] += A[:, s - 1] / m
        E[r, imu] += w[s - 1] / m
        F[r, iXi] += A[:, 0] / m
        F[r, imu] += w[0] / m
        r += 1
    assert r == n
    return E, F


def pencil_eigenvalues(E: np.ndarray, F: np.ndarray) -> np.ndarray:
    """All generalised eigenvalues z of E v + z F v = 0, by a shifted solve.

    (−E − σF)⁻¹F v = θ v, z = σ + 1/θ, for the first σ of a fixed list where −E − σF is well
    conditioned.  An infinite eigenvalue (F singular) comes out as a huge z of either sign (θ at
    round-off), an exact θ = 0 as ∞; `node_control_eigenvalues` drops them by count.
    """
    for sigma in (0.7071067811865476, -1.3228756555322954, 2.23606797749979, -0.4472135954999579, 3.3166247903554):
        M = -E - sigma * F
        if not np.linalg.cond(M) < 1e12:
            continue
        theta = np.linalg.eigvals(np.linalg.solve(M, F))
        with np.errstate(divide="ignore"):
            return np.where(theta == 0, complex(np.inf, 0.0), sigma + 1.0 / np.where(theta == 0, 1.0, theta))
    raise InputError("the pencil is singular for every shift (det(E + zF) vanishes identically)")


def node_control_eigenvalues(
    tableau: ButcherTableau, dt: float, alpha: float, m: float = 1.0, b: float = 1.0, controls: str = "nodes"
) -> np.ndarray:
    """The growing modes of the direct transcription of the jellyfish: the eigenvalues |z| > 1 of its KKT pencil.

    The KKT recurrence of a quadratic problem is symplectic: its modes come in pairs (z, 1/z), so the
    decaying ones are the reciprocals of these (the tests check the pairs with scipy's QZ).  They are
    taken from the pencil (E, F), where the shifted solve is accurate relative to a large z; the
    n − rank F structural infinities (unknowns of a block that the next block does not see) are
    dropped by count, the structure counted at α = 1, away from the recurrence's poles.  The small
    side is not used: trapezoidal node controls have a defective zero eigenvalue, which round-off
    spreads to ±1e-6 (in QZ too).  Sorted by decreasing modulus.  With ``controls="stages"`` the one
    growing mode is `direct_eigenvalues`' μ.
    """
    E, F = node_control_pencil(tableau, dt, alpha, m, b, controls)
    n = E.shape[0]
    _, F1 = node_control_pencil(tableau, dt, 1.0, m, b, controls)
    infinities = n - np.linalg.matrix_rank(F1)
    z = pencil_eigenvalues(E, F)
    z = z[np.argsort(-np.abs(z), kind="stable")][infinities:]
    return z[np.abs(z) > 1.0]


def node_control_oscillates(
    tableau: ButcherTableau, dt: float, alpha: float, m: float = 1.0, b: float = 1.0, controls: str = "nodes"
) -> bool:
    """True when some growing mode of the jellyfish's KKT pencil is not a positive real number (and so its
    reciprocal: the mode alternates, or turns)."""
    modes = node_control_eigenvalues(tableau, dt, alpha, m, b, controls)
    return bool(np.any((modes.real <= 0) | (np.abs(modes.imag) > 1e-9 * np.abs(modes))))


def node_control_alpha_threshold(
    tableau: ButcherTableau,
    dt: float,
    m: float = 1.0,
    b: float = 1.0,
    controls: str = "nodes",
    alpha_range: tuple[float, float] = (1e-10, 1e4),
    rtol: float = 1e-10,
) -> float:
    """The largest α below which the jellyfish's direct transcription oscillates (`node_control_oscillates`).

    Scanned down from the top of `alpha_range` by a factor 10^(1/8), then bisected in log α to `rtol`.

    Returns
    -------
    float
        The threshold; ∞ when the top of the range oscillates already, 0.0 when no α in the range does.
    """
    lo, hi = alpha_range

    def osc(a: float) -> bool:
        return node_control_oscillates(tableau, dt, a, m, b, controls)

    if osc(hi):
        return math.inf
    upper = hi
    while upper > lo:
        lower = upper / 10**0.125
        if osc(lower):
            break
        upper = lower
    else:
        return 0.0
    while upper / lower - 1.0 > rtol:
        mid = math.sqrt(lower * upper)
        if osc(mid):
            lower = mid
        else:
            upper = mid
    return math.sqrt(lower * upper)
