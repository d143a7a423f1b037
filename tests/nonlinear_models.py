"""Small nonlinear test models (not shipped): a damped pendulum swung to an angle."""

import casadi as ca

from ocpstab import Problem


def pendulum() -> Problem:
    """θ' = ω, ω' = −(g/l) sin θ − c ω + u; L = ½ q (θ − θ_t)² + ½ ω² + α/2 u²; φ = ½ k (θ − θ_t)².

    Nonlinear in the state (sin θ) and with a terminal cost, so ∇ₓH is not affine and
    λ_N = ∇φ(x_N) ≠ 0.
    """
    x = ca.SX.sym("x", 2)
    th, om = x[0], x[1]
    u = ca.SX.sym("u")
    g, c, q, k, tht, th0, alpha, T = (ca.SX.sym(n) for n in ("g", "c", "q", "k", "tht", "th0", "alpha", "T"))
    return Problem.define(
        name="test_pendulum",
        states=x,
        controls=u,
        parameters=[
            (g, 9.81, "g/l"),
            (c, 0.3, "damping"),
            (q, 4.0, "angle weight"),
            (k, 2.0, "terminal weight"),
            (tht, 2.0, "target angle"),
            (th0, 0.1, "initial angle"),
            (alpha, 1e-1, "control weight", True),
            (T, 3.0, "final time", True),
        ],
        dynamics=ca.vertcat(om, -g * ca.sin(th) - c * om + u),
        running_cost=0.5 * q * (th - tht) ** 2 + 0.5 * om**2 + 0.5 * alpha * u**2,
        terminal_cost=0.5 * k * (th - tht) ** 2,
        initial_state=ca.vertcat(th0, 0.0),
        description="damped pendulum driven to the angle tht (nonlinear test model)",
    )
