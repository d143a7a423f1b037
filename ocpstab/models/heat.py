"""The 1-D heat equation with distributed control: a stiff linear-quadratic model with nx states.

Method of lines on (0, 1) with zero Dirichlet boundaries: states y_i(t) at x_i = i h, i = 1 … nx,
h = 1/(nx + 1), controls u ∈ ℝ^nx,

    y' = κ L y + u,   L = tridiag(1, −2, 1)/h²,   y(0) = 0,
    minimise ∫₀ᵀ (h/2) Σᵢ (yᵢ − y_t(xᵢ))² + (α h/2) Σᵢ uᵢ² dt        (no terminal cost).

Closed form, mode by mode.  The orthonormal sine basis S (S_ik = √(2h) sin(kπ x_i), S = Sᵀ = S⁻¹)
diagonalises L: L S = −S diag(μ_k), μ_k = (4/h²) sin²(kπh/2).  With y = S c and u = S w every mode is
an independent jellyfish (`ocpstab.models.jellyfish`) with m = 1, b = κ μ_k, a = 0, v_o = 0 and target
v_t,k = (S y_t)_k, its cost multiplied by h (which does not move the minimiser); the costates are
λ = h S λ_J.  See ``docs/models/heat.md`` for the stability results this gives.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import InputError, ModelError
from ..problem import Problem
from .jellyfish import (
    alpha_threshold,
    direct_alpha_threshold,
    direct_eigenvalues,
    indirect_eigenvalues,
    jellyfish_exact,
)

__all__ = [
    "DEFAULT_NX",
    "MAX_NX",
    "TARGETS",
    "ModeThreshold",
    "alpha_thresholds",
    "dichotomy_lost_modes",
    "grid",
    "heat",
    "heat_exact",
    "indirect_ie_max_dt",
    "mode_gammas",
    "mode_rates",
    "oscillating_modes",
    "sine_basis",
    "spectrum",
    "target_modes",
    "target_values",
]

#: Default number of interior grid points.
DEFAULT_NX = 50

#: Largest nx accepted.  Memory of one solve, measured (benchmarks/bench_heat.py; MP, peak resident
#: memory): the indirect method (csparse LU in AMD order) 0.71 GB at nx = 100, N = 1000 and 1.19 GB at
#: nx = 400, N = 400; the direct method 0.50 GB and 0.88 GB.  Larger solves are refused up front by the
#: memory estimate of `ocpstab.pipeline` (its cap, 4 GiB by default, is OCPSTAB_MEMORY_CAP; docs/guide/scale.md).
MAX_NX = 500


def _step(x: np.ndarray) -> np.ndarray:
    return ((x >= 0.25) & (x <= 0.75)).astype(float)


def _sine(x: np.ndarray) -> np.ndarray:
    return np.sin(np.pi * x)


#: Targets y_t(x) by name: ``step`` (1 on [1/4, 3/4], 0 elsewhere: excites the high modes) and
#: ``sine`` (sin(πx), which is exactly the first mode of the grid).
TARGETS: dict[str, Callable[[np.ndarray], np.ndarray]] = {"step": _step, "sine": _sine}


# ---------------------------------------------------------------------- checks
def _check_nx(nx: object) -> int:
    if isinstance(nx, bool) or not isinstance(nx, numbers.Integral):
        raise ModelError(f"option `nx` of model 'heat' must be an integer, got {nx!r}")
    n = int(nx)
    if n < 1:
        raise ModelError(f"option `nx` of model 'heat' must be >= 1, got {n}")
    if n > MAX_NX:
        raise ModelError(f"option `nx` of model 'heat' must be <= {MAX_NX} (memory of the transcriptions), got {n}")
    return n


def _check_target(target: object) -> str:
    if not isinstance(target, str) or target not in TARGETS:
        raise ModelError(f"option `target` of model 'heat' must be one of {', '.join(TARGETS)}, got {target!r}")
    return target


def _positive(value: object, argument: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"`{argument}` must be a positive number, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise InputError(f"`{argument}` must be a positive finite number, got {value!r}")
    return v


def _check_tau(tau: object) -> float:
    if isinstance(tau, bool) or not isinstance(tau, numbers.Real) or not 0.0 <= float(tau) <= 1.0:
        raise InputError(f"`tau` must be a number in [0, 1], got {tau!r}")
    return float(tau)


def _check_method(method: object) -> str:
    if method not in ("indirect", "direct"):
        raise InputError(f"`method` must be 'indirect' or 'direct', got {method!r}")
    return str(method)


# ---------------------------------------------------------------------- grid and modes
def grid(nx: int) -> np.ndarray:
    """The interior grid points x_i = i h, i = 1 … nx, h = 1/(nx + 1)."""
    nx = _check_nx(nx)
    return np.arange(1, nx + 1) / (nx + 1.0)


def sine_basis(nx: int) -> np.ndarray:
    """The orthonormal discrete sine basis S, S_ik = √(2h) sin(kπ x_i) (symmetric, S² = I).

    Column k − 1 is the eigenvector of L = tridiag(1, −2, 1)/h² with eigenvalue −μ_k.
    """
    nx = _check_nx(nx)
    h = 1.0 / (nx + 1)
    i = np.arange(1, nx + 1)
    return math.sqrt(2.0 * h) * np.sin(np.pi * h * np.outer(i, i))


def mode_rates(nx: int, kappa: float = 1.0) -> np.ndarray:
    """b_k = κ μ_k = κ (4/h²) sin²(kπh/2), k = 1 … nx: the decay rates of the modes (increasing in k).

    For k ≪ nx, b_k ≈ κ k²π²; the stiffest, b_nx = κ (4/h²) cos²(πh/2) ≈ 4κ/h².
    """
    nx = _check_nx(nx)
    kappa = _positive(kappa, "kappa")
    h = 1.0 / (nx + 1)
    k = np.arange(1, nx + 1)
    return kappa * (4.0 / h**2) * np.sin(0.5 * np.pi * k * h) ** 2


def mode_gammas(alpha: float, nx: int, kappa: float = 1.0) -> np.ndarray:
    """γ_k = sqrt(b_k² + 1/α): mode k's continuous rates are ±γ_k."""
    alpha = _positive(alpha, "alpha")
    b = mode_rates(nx, kappa)
    return np.sqrt(b * b + 1.0 / alpha)


def target_values(nx: int, target: str = "step") -> np.ndarray:
    """y_t(x_i) on the grid."""
    return TARGETS[_check_target(target)](grid(nx))


def target_modes(nx: int, target: str = "step") -> np.ndarray:
    """Each mode's share of the target, v_t = S y_t (for ``step`` the even modes are 0 by symmetry)."""
    return sine_basis(nx) @ target_values(nx, target)


# ---------------------------------------------------------------------- closed form
def heat_exact(t: np.ndarray, values: Mapping[str, float], *, nx: int, target: str = "step") -> dict[str, np.ndarray]:
    """Closed-form optimal y, λ, u: the sum of the modes' jellyfish closed forms.

    Parameters
    ----------
    t : array_like
        Times in [0, T]; may be complex (complex-step differentiation).
    values : mapping
        ``kappa``, ``alpha``, ``T``.
    nx, target
        The structure of the model (see `heat`).

    Returns
    -------
    dict
        ``x``, ``lam``, ``u``, each (len(t), nx): y = C S, λ = h Λ_J S, u = W S, with row n of C, Λ_J, W
        the modes' jellyfish v, λ, u at t_n (`ocpstab.models.jellyfish.jellyfish_exact`).
    """
    nx = _check_nx(nx)
    h = 1.0 / (nx + 1)
    S = sine_basis(nx)
    b = mode_rates(nx, values["kappa"])
    vt = S @ target_values(nx, target)
    t = np.asarray(t)
    dtype = complex if np.iscomplexobj(t) else float
    C = np.zeros((t.size, nx), dtype=dtype)
    LJ = np.zeros_like(C)
    W = np.zeros_like(C)
    for k in range(nx):  # nx scalar closed forms, each vectorised in t
        if vt[k] == 0.0:
            continue  # v_o = 0, a = 0, v_t = 0: the mode stays at rest
        mode = {"m": 1.0, "b": b[k], "a": 0.0, "vo": 0.0, "vt": vt[k], "T": values["T"], "alpha": values["alpha"]}
        sol = jellyfish_exact(t.ravel(), mode)
        C[:, k], LJ[:, k], W[:, k] = sol["x"][:, 0], sol["lam"][:, 0], sol["u"][:, 0]
    return {"x": C @ S, "lam": h * (LJ @ S), "u": W @ S}


# ---------------------------------------------------------------------- closed-form stability
def _mode_eigenvalues(tau: float, dt: float, alpha: float, b: float, method: str) -> tuple[float, float]:
    if method == "direct":
        return direct_eigenvalues(tau, dt, alpha, 1.0, b)
    try:
        return indirect_eigenvalues(tau, dt, alpha, 1.0, b)
    except ZeroDivisionError:  # (1 − τ)γΔt = 1 exactly: a pole of the step
        x = math.sqrt(b * b + 1.0 / alpha) * dt
        return math.inf, (1 - tau * x) / (1 + (1 - tau) * x)


def _mode_table(tau, dt, alpha, nx, kappa, method) -> np.ndarray:
    tau, dt, alpha = _check_tau(tau), _positive(dt, "dt"), _positive(alpha, "alpha")
    method = _check_method(method)
    return np.array([_mode_eigenvalues(tau, dt, alpha, float(bk), method) for bk in mode_rates(nx, kappa)])


def spectrum(
    tau: float, dt: float, alpha: float, nx: int = DEFAULT_NX, kappa: float = 1.0, method: str = "indirect"
) -> np.ndarray:
    """The eigenvalues of the 2nx × 2nx transfer matrix: the union of the modes' closed forms.

    Parameters
    ----------
    tau : float
        The state τ of the scheme, in [0, 1].
    dt, alpha : float
        Time step and control weight.
    nx : int
        Number of grid points.
    kappa : float
        Diffusivity κ.
    method : {"indirect", "direct"}
        ``indirect``: the τ-scheme of the Euler–Lagrange equations, mode k's eigenvalues from
        `ocpstab.models.jellyfish.indirect_eigenvalues` with b = b_k.  ``direct``: the direct
        transcription, i.e. the partitioned pairing (τ, 1 − τ),
        `ocpstab.models.jellyfish.direct_eigenvalues`.

    Returns
    -------
    ndarray, shape (2nx,)
        Real eigenvalues, by decreasing modulus.
    """
    ev = _mode_table(tau, dt, alpha, nx, kappa, method).ravel()
    return ev[np.argsort(-np.abs(ev), kind="stable")]


def oscillating_modes(
    tau: float, dt: float, alpha: float, nx: int = DEFAULT_NX, kappa: float = 1.0, method: str = "indirect"
) -> np.ndarray:
    """Boolean per mode k = 1 … nx: mode k has a negative eigenvalue (it alternates from step to step).

    For MP (either method) this is γ_k Δt > 2; for indirect τ, (1 − τ)γ_kΔt > 1 or τγ_kΔt > 1.
    """
    return np.any(_mode_table(tau, dt, alpha, nx, kappa, method) < 0.0, axis=1)


def dichotomy_lost_modes(
    tau: float, dt: float, alpha: float, nx: int = DEFAULT_NX, kappa: float = 1.0, method: str = "indirect"
) -> np.ndarray:
    """Boolean per mode: the mode's pair of eigenvalues no longer has one inside and one outside the unit circle.

    Indirect τ-scheme: |1 − 2τ| γ_k Δt > 2 (`ocpstab.models.jellyfish.dichotomy_lost`); never for the
    direct transcription (its pairing is symplectic: a reciprocal pair off the unit circle).
    """
    ev = np.abs(_mode_table(tau, dt, alpha, nx, kappa, method))
    return ~((ev[:, 0] > 1.0) & (ev[:, 1] < 1.0) | (ev[:, 1] > 1.0) & (ev[:, 0] < 1.0))


def indirect_ie_max_dt(alpha: float, nx: int = DEFAULT_NX, kappa: float = 1.0) -> float:
    """The largest Δt at which indirect iE keeps the dichotomy in every mode: 2/γ_nx.

    Since γ_nx ≥ b_nx = κ (4/h²) cos²(πh/2), this is below h²/(2κ cos²(πh/2)) ≈ h²/(2κ): a CFL-like bound.
    """
    return float(2.0 / mode_gammas(alpha, nx, kappa)[-1])


@dataclass(frozen=True)
class ModeThreshold:
    """The oscillation threshold in α of one mode.

    Attributes
    ----------
    k : int
        Mode number, 1 … nx.
    b : float
        The mode's rate b_k = κ μ_k.
    alpha : float or None
        The mode oscillates for α below it (``kind == "crossing"``); None otherwise.
    kind : {"crossing", "always", "never"}
        ``always``: every α > 0 oscillates (e.g. MP with b_kΔt ≥ 2); ``never``: no α does (direct iE).
    """

    k: int
    b: float
    alpha: float | None
    kind: str


def _threshold(tau: float, dt: float, b: float, method: str) -> tuple[float | None, str]:
    if method == "indirect":
        a = alpha_threshold(tau, dt, 1.0, b)
        return (a, "crossing") if a is not None else (None, "always")
    a = direct_alpha_threshold(tau, dt, 1.0, b)
    if a is not None:
        return a, "crossing"
    # no threshold: D = (1 − bτΔt)(1 + b(1 − τ)Δt) − s Δt² τ(1 − τ) has the sign of its first term for every α
    # when τ ∈ {0, 1}; otherwise D < 0 for every α (1 ≤ bτΔt)
    if tau in (0.0, 1.0):
        return None, ("always" if (1 - b * tau * dt) * (1 + b * (1 - tau) * dt) < 0 else "never")
    return None, "always"


def alpha_thresholds(
    tau: float, dt: float, nx: int = DEFAULT_NX, kappa: float = 1.0, method: str = "indirect"
) -> tuple[ModeThreshold, ...]:
    """The α-threshold of oscillation of every mode (closed form of `ocpstab.models.jellyfish`).

    Indirect τ: α_th,k = c²Δt²/(1 − c²b_k²Δt²), c = max(τ, 1 − τ), ``always`` when c b_k Δt ≥ 1.
    Direct τ: α_th,k = τ(1 − τ)Δt²/((1 − b_kτΔt)(1 + b_k(1 − τ)Δt)).  The whole system oscillates below
    the largest crossing, and at every α as soon as one mode is ``always``.

    Returns
    -------
    tuple of ModeThreshold
        One per mode, k = 1 … nx.
    """
    tau, dt, method = _check_tau(tau), _positive(dt, "dt"), _check_method(method)
    return tuple(
        ModeThreshold(k + 1, float(bk), *_threshold(tau, dt, float(bk), method))
        for k, bk in enumerate(mode_rates(nx, kappa))
    )


# ---------------------------------------------------------------------- the model
def _laplacian(nx: int) -> ca.DM:
    h = 1.0 / (nx + 1)
    i = np.arange(nx)
    rows = np.concatenate([i, i[1:], i[:-1]])
    cols = np.concatenate([i, i[:-1], i[1:]])
    vals = np.concatenate([np.full(nx, -2.0), np.ones(2 * (nx - 1))]) / h**2
    return ca.DM(ca.Sparsity.triplet(nx, nx, rows.tolist(), cols.tolist()), vals[np.lexsort((rows, cols))])


def model_name(nx: int, target: str) -> str:
    """The model's name: ``heat``, followed by its options that differ from the defaults (``heat:nx=200``)."""
    options = [f"nx={nx}"] if nx != DEFAULT_NX else []
    options += [f"target={target}"] if target != "step" else []
    return "heat" + (":" + ",".join(options) if options else "")


def heat(nx: int = DEFAULT_NX, target: str = "step") -> Problem:
    """The controlled 1-D heat equation, method of lines with central differences.

    Parameters
    ----------
    nx : int
        Number of interior grid points, 1 ≤ nx ≤ `MAX_NX` (h = 1/(nx + 1)); the model has nx states
        ``y_0 … y_{nx−1}`` (y at x_1 … x_nx) and nx controls ``u_0 … u_{nx−1}``.
    target : {"step", "sine"}
        y_t: 1 on [1/4, 3/4] and 0 elsewhere (at the grid points), or sin(πx).

    Returns
    -------
    Problem
        Parameters ``kappa`` (diffusivity, 1), ``alpha`` (1e-2), ``T`` (1); closed form `heat_exact`.

    Raises
    ------
    ModelError
        For an nx that is not an integer in [1, MAX_NX] or an unknown target; the message names the option.
    """
    nx, target = _check_nx(nx), _check_target(target)
    h = 1.0 / (nx + 1)
    y, u = ca.SX.sym("y", nx), ca.SX.sym("u", nx)
    kappa, alpha, T = ca.SX.sym("kappa"), ca.SX.sym("alpha"), ca.SX.sym("T")
    e = y - ca.DM(target_values(nx, target))

    def exact(t: np.ndarray, values: Mapping[str, float]) -> dict[str, np.ndarray]:
        return heat_exact(t, values, nx=nx, target=target)

    return Problem.define(
        name=model_name(nx, target),
        states=y,
        controls=u,
        parameters=[
            (kappa, 1.0, "diffusivity", True),
            (alpha, 1e-2, "control weight", True),
            (T, 1.0, "final time", True),
        ],
        dynamics=kappa * ca.mtimes(_laplacian(nx), y) + u,
        running_cost=0.5 * h * ca.sumsqr(e) + 0.5 * alpha * h * ca.sumsqr(u),
        initial_state=ca.DM.zeros(nx),
        description=(
            f"1-D heat equation y' = kappa y_xx + u on {nx} grid points, target {target} "
            "(options nx=INT, target=step|sine)"
        ),
        exact=exact,
    )
