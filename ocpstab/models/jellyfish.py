"""The jellyfish: the paper's linear-quadratic example (Sec. 3, Eq. 8–10).

m v̇ = −b v + u − m a, v(0) = v_o; minimise ∫₀ᵀ ½ (v − v_t)² + α/2 u² dt.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping

import casadi as ca
import numpy as np

from ..errors import InputError
from ..problem import Problem

__all__ = [
    "alpha_threshold",
    "dichotomy_lost",
    "direct_alpha_threshold",
    "direct_eigenvalues",
    "eq15_eigenvalues",
    "eq22_eigenvalues",
    "gamma",
    "indirect_eigenvalues",
    "jellyfish",
    "jellyfish_exact",
]


def gamma(alpha: float, m: float = 1.0, b: float = 1.0) -> float:
    """γ = sqrt(b²/m² + 1/(α m²)), the rate of the continuous modes e^{±γt}."""
    return float(np.sqrt((b / m) ** 2 + 1.0 / (alpha * m * m)))


def jellyfish_exact(t: np.ndarray, values: Mapping[str, float]) -> dict[str, np.ndarray]:
    """Closed-form optimal v, λ, u of the jellyfish (paper's Eq. 10, corrected and stabilised).

    Parameters
    ----------
    t : array_like
        Times in [0, T]; may be complex (for complex-step differentiation).
    values : mapping
        m, b, a, vo, vt, T, alpha.

    Returns
    -------
    dict
        ``x`` (len(t), 1) velocity, ``lam`` (len(t), 1) costate, ``u`` (len(t), 1) control.

    Notes
    -----
    With β = b/m, s = 1/(α m²) and γ = sqrt(β² + s), the Hamiltonian system
    λ̇ = −(v − v_t) + β λ, v̇ = −β v − s λ − a has modes e^{±γt} with eigenvectors
    (β ∓ γ, 1), so

        v = D₁ (β − γ) e^{−γ(T−t)} + C₂ (β + γ) e^{−γt} + v_p,
        λ = D₁ e^{−γ(T−t)} + C₂ e^{−γt} + λ_p,        u = −λ / (α m),

    where D₁ = C₁ e^{γT} of the paper.  Only decaying exponentials appear, and
    β − γ = −s/(β + γ) is computed without cancellation, so the formula stays finite
    and accurate for α from 1e-8 to 1e2.  The paper prints u = +λ/(α m); the control
    equation αu + λ/m = 0 (its own Eq. 12c and 19c) gives the minus sign used here.
    """
    t, values = _check_exact_arguments(t, values)
    m, b, a = values["m"], values["b"], values["a"]
    vo, vt, T, alpha = values["vo"], values["vt"], values["T"], values["alpha"]
    beta = b / m
    s = 1.0 / (alpha * m * m)
    g = np.sqrt(beta * beta + s)
    bmg = -s / (beta + g)  # β − γ
    bpg = beta + g
    lam_p = -(m * a + b * vt) / (m * g * g)
    v_p = (s * vt - beta * a) / (g * g)
    E = np.exp(-g * T)
    if "vf" in values:
        # fixed final velocity v(T) = v_f instead of λ(T) = 0: the same modes, the constants from
        # v(0) = v_o and v(T) = v_f (a 2 × 2 system solved in closed form, finite as E → 0)
        vf = values["vf"]
        D1 = ((vo - v_p) * E - (vf - v_p)) / (bmg * (E * E - 1.0))
        C2 = (E * (vf - v_p) - (vo - v_p)) / (bpg * (E * E - 1.0))
    else:
        det = bmg * E * E - bpg
        D1 = ((vo - v_p) * E + bpg * lam_p) / det
        C2 = (-bmg * E * lam_p - (vo - v_p)) / det
    e_end = np.exp(-g * (T - t))
    e_start = np.exp(-g * t)
    v = D1 * bmg * e_end + C2 * bpg * e_start + v_p
    lam = D1 * e_end + C2 * e_start + lam_p
    u = -lam / (alpha * m)
    return {"x": v.reshape(-1, 1), "lam": lam.reshape(-1, 1), "u": u.reshape(-1, 1)}


def _check_exact_arguments(t: object, values: object) -> tuple[np.ndarray, dict[str, float]]:
    """`t` as an array of (real or complex) numbers and the parameters `jellyfish_exact` reads, or an InputError."""
    keys = ("m", "b", "a", "vo", "vt", "T", "alpha")
    if not isinstance(values, Mapping) or any(k not in values for k in keys):
        got = sorted(map(str, values)) if isinstance(values, Mapping) else type(values).__name__
        raise InputError(f"`values` must be a mapping with the parameters {', '.join(keys)}, got {got}")
    bad = [k for k in keys if isinstance(values[k], bool) or not isinstance(values[k], numbers.Real)]
    if bad:
        raise InputError(f"`values` must hold real numbers; {', '.join(bad)} are not")
    try:
        arr = np.asarray(t)
    except (TypeError, ValueError):
        arr = np.asarray(None)
    if arr.dtype.kind not in "iufc":
        raise InputError(f"`t` must be an array of times (real or complex numbers), got {type(t).__name__}")
    out = {k: values[k] for k in keys}
    if "vf" in values:
        out["vf"] = values["vf"]
    return arr, out


def jellyfish(final: str = "free") -> Problem:
    """The jellyfish OCP with the paper's parameters (m, b, a, v_o, v_t, T) = (1, 1, 1, 0, 20, 10).

    Parameters
    ----------
    final : {"free", "fixed"}
        ``free`` (the paper): v(T) free, λ(T) = 0.  ``fixed``: the final velocity is held,
        v(T) = v_f (a parameter, default 15), a terminal constraint; the closed form has the same
        modes e^{±γt} with other constants (`jellyfish_exact`).
    """
    if final not in ("free", "fixed"):
        raise InputError(f"option `final` of 'jellyfish' must be 'free' or 'fixed', got {final!r}")
    v, u = ca.SX.sym("v"), ca.SX.sym("u")
    m, b, a, vo, vt, alpha, T = (ca.SX.sym(n) for n in ("m", "b", "a", "vo", "vt", "alpha", "T"))
    vf = ca.SX.sym("vf")
    fixed = final == "fixed"
    extra = [(vf, 15.0, "final velocity v(T), held fixed")] if fixed else []
    return Problem.define(
        name="jellyfish",
        final_state={"v": vf} if fixed else None,
        states=v,
        controls=u,
        parameters=[
            (m, 1.0, "mass", True),
            (b, 1.0, "drag coefficient (f_d = b v)"),
            (a, 1.0, "gravitational acceleration along -y"),
            (vo, 0.0, "initial velocity v(0)"),
            (vt, 20.0, "target velocity"),
            (alpha, 1e-2, "control weight", True),
            (T, 10.0, "final time", True),
            *extra,
        ],
        dynamics=-b / m * v + u / m - a,
        running_cost=0.5 * (v - vt) ** 2 + 0.5 * alpha * u**2,
        initial_state=vo,
        description="propelled body m v' = -b v + u - m a driven to v_t (paper Sec. 3)",
        exact=jellyfish_exact,
    )


def alpha_threshold(tau: float, dt: float, m: float = 1.0, b: float = 1.0) -> float | None:
    """Closed-form oscillation threshold of the indirect τ-scheme on the jellyfish.

    α_th(τ) = c² Δt² / (m² − c² b² Δt²) with c = max(τ, 1 − τ): below it an eigenvalue
    of the transfer matrix is negative.  Gives the paper's Eq. aMP (τ = ½) and Eq. aiE
    (τ = 0).  Returns None when m² ≤ c² b² Δt² (every α > 0 oscillates).
    """
    c = max(tau, 1.0 - tau)
    den = m * m - (c * b * dt) ** 2
    return None if den <= 0 else (c * dt) ** 2 / den


# ---------------------------------------------------------------------- closed-form stability
def eq15_eigenvalues(dt: float, alpha: float, m: float = 1.0, b: float = 1.0) -> tuple[float, float]:
    """Eigenvalues of the paper's A (indirect MP), Eq. 15: (2 + γΔt)/(2 − γΔt), (2 − γΔt)/(2 + γΔt)."""
    x = gamma(alpha, m, b) * dt
    return (2 + x) / (2 - x), (2 - x) / (2 + x)


def eq22_eigenvalues(dt: float, alpha: float, m: float = 1.0, b: float = 1.0) -> tuple[float, float]:
    """Eigenvalues of the paper's B (indirect iE), Eq. 22: 1/(1 − γΔt), 1/(1 + γΔt)."""
    x = gamma(alpha, m, b) * dt
    return 1 / (1 - x), 1 / (1 + x)


def indirect_eigenvalues(tau: float, dt: float, alpha: float, m: float = 1.0, b: float = 1.0) -> tuple[float, float]:
    """Eigenvalues of the indirect τ-scheme's transfer matrix on the jellyfish.

    Returns
    -------
    (float, float)
        (1 + τγΔt)/(1 − (1 − τ)γΔt), the image of the growing mode e^{γt}, and
        (1 − τγΔt)/(1 + (1 − τ)γΔt), the image of e^{−γt}.

    Notes
    -----
    The scheme is (z_n − z_{n−1})/Δt = K z_{n−τ} + k with the Hamiltonian matrix K of
    eigenvalues ±γ, so M = (I − (1 − τ)ΔtK)⁻¹(I + τΔtK).  τ = ½ gives Eq. 15 and τ = 0
    Eq. 22.  The first eigenvalue is negative for (1 − τ)γΔt > 1, the second for
    τγΔt > 1, hence `alpha_threshold`.  The dichotomy (one eigenvalue outside
    the unit circle) is lost exactly when |1 − 2τ| γΔt > 2: see `dichotomy_lost`.
    """
    x = gamma(alpha, m, b) * dt
    return (1 + tau * x) / (1 - (1 - tau) * x), (1 - tau * x) / (1 + (1 - tau) * x)


def dichotomy_lost(tau: float, dt: float, alpha: float, m: float = 1.0, b: float = 1.0) -> bool:
    """True when the indirect τ-scheme loses the dichotomy on the jellyfish: |1 − 2τ| γΔt > 2.

    Notes
    -----
    For τ < ½ the growing mode's eigenvalue −(1 + τx)/((1 − τ)x − 1), x = γΔt > 1/(1−τ),
    enters the unit disc when (1 − 2τ)x > 2; for τ > ½ the decaying one leaves it when
    (2τ − 1)x > 2.  Implicit Euler: γΔt > 2; the mid-point rule never (Cayley map).
    """
    return abs(1 - 2 * tau) * gamma(alpha, m, b) * dt > 2


def direct_eigenvalues(tau: float, dt: float, alpha: float, m: float = 1.0, b: float = 1.0) -> tuple[float, float]:
    """Eigenvalues of the direct τ-transcription, i.e. the indirect partitioned scheme (τ, 1 − τ).

    Returns
    -------
    (float, float)
        A reciprocal pair (μ, 1/μ), |μ| ≥ 1 first: the pairing is symplectic.

    Notes
    -----
    With h = Δt, β = b/m, s = 1/(α m²), a = 1 − βτh, c = 1 + β(1 − τ)h and
    D = ac − s h² τ(1 − τ), the characteristic polynomial is palindromic,
    μ + 1/μ = S := (a² + c² + s h² (τ² + (1 − τ)²)) / D.  Because
    S D − 2D = (a − c)² + s h² ≥ 0 and S D + 2D = (a + c)² + s h² (1 − 2τ)² ≥ 0,
    S ≥ 2 when D > 0 and S ≤ −2 when D < 0: the eigenvalues are always real, never on
    the unit circle (the dichotomy is always preserved), and negative iff D < 0.
    τ = ½ gives Eq. 15 (direct MP = indirect MP); τ = 0 gives
    S = (1 + c² + s h²)/c > 2: direct iE never oscillates.
    """
    h, beta, s = dt, b / m, 1.0 / (alpha * m * m)
    a, c = 1 - beta * tau * h, 1 + beta * (1 - tau) * h
    D = a * c - s * h * h * tau * (1 - tau)
    S = (a * a + c * c + s * h * h * (tau * tau + (1 - tau) ** 2)) / D
    mu = 0.5 * (S + math.copysign(math.sqrt(max(S * S - 4.0, 0.0)), S))
    return mu, 1.0 / mu


def direct_alpha_threshold(tau: float, dt: float, m: float = 1.0, b: float = 1.0) -> float | None:
    """Oscillation threshold of the direct τ-transcription on the jellyfish.

    α_th,direct(τ) = τ(1 − τ)Δt² / ((m − bτΔt)(m + b(1 − τ)Δt)): below it the
    eigenvalues of `direct_eigenvalues` are negative (D < 0).

    Returns
    -------
    float or None
        None when there is no threshold: τ ∈ {0, 1} (then D does not depend on α:
        never oscillatory for iE; eE oscillates for every α iff bΔt > m) or
        m ≤ bτΔt (every α oscillates).  τ = ½ gives the paper's α_th,MP.
    """
    num = tau * (1 - tau) * dt * dt
    den = (m - b * tau * dt) * (m + b * (1 - tau) * dt)
    return None if num <= 0 or den <= 0 else num / den
