"""The jellyfish: the paper's linear-quadratic example (Sec. 3, Eq. 8–10).

m v̇ = −b v + u − m a, v(0) = v_o; minimise ∫₀ᵀ ½ (v − v_t)² + α/2 u² dt.
"""

from __future__ import annotations

from collections.abc import Mapping

import casadi as ca
import numpy as np

from ..problem import Problem

__all__ = ["alpha_threshold", "gamma", "jellyfish", "jellyfish_exact"]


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
    t = np.asarray(t)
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
    det = bmg * E * E - bpg
    D1 = ((vo - v_p) * E + bpg * lam_p) / det
    C2 = (-bmg * E * lam_p - (vo - v_p)) / det
    e_end = np.exp(-g * (T - t))
    e_start = np.exp(-g * t)
    v = D1 * bmg * e_end + C2 * bpg * e_start + v_p
    lam = D1 * e_end + C2 * e_start + lam_p
    u = -lam / (alpha * m)
    return {"x": v.reshape(-1, 1), "lam": lam.reshape(-1, 1), "u": u.reshape(-1, 1)}


def jellyfish() -> Problem:
    """The jellyfish OCP with the paper's parameters (m, b, a, v_o, v_t, T) = (1, 1, 1, 0, 20, 10)."""
    v, u = ca.SX.sym("v"), ca.SX.sym("u")
    m, b, a, vo, vt, alpha, T = (ca.SX.sym(n) for n in ("m", "b", "a", "vo", "vt", "alpha", "T"))
    return Problem.define(
        name="jellyfish",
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
