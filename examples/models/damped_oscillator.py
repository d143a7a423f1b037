"""A user's own model: a damped oscillator driven to a target position.

    ẍ + c ẋ + k x = u,   x(0) = x_init, ẋ(0) = 0,
    minimise ∫₀ᵀ ½ q (x − x_t)² + α/2 u² dt + ½ w ẋ(T)².

Two states (position x, velocity v), one control (force u): a linear-quadratic
problem not in the package.  Use it with any command that takes a MODEL::

    ocpstab models examples/models/damped_oscillator.py:damped_oscillator
    ocpstab solve examples/models/damped_oscillator.py:damped_oscillator \\
        --method indirect --tau 0.5 --alpha 1e-2 --dt 0.05 --set c=0.5 --json -
"""

import casadi as ca

from ocpstab import Problem


def damped_oscillator() -> Problem:
    """The damped oscillator; every number below is a parameter a user may --set."""
    x, v = ca.SX.sym("x"), ca.SX.sym("v")  # states: position, velocity
    u = ca.SX.sym("u")  # control: force
    c, k, q, w, xt, x_init, alpha = (ca.SX.sym(n) for n in ("c", "k", "q", "w", "xt", "x_init", "alpha"))
    return Problem.define(
        name="damped_oscillator",
        states=ca.vertcat(x, v),
        controls=u,
        parameters=[
            # (symbol, default, description[, must be positive])
            (c, 0.2, "damping coefficient"),
            (k, 4.0, "spring stiffness", True),
            (q, 1.0, "weight of the tracking error"),
            (w, 1.0, "weight of the final velocity (terminal cost)"),
            (xt, 1.0, "target position"),
            (x_init, 0.0, "initial position"),
            (alpha, 1e-2, "control weight", True),
        ],
        dynamics=ca.vertcat(v, -c * v - k * x + u),
        running_cost=0.5 * q * (x - xt) ** 2 + 0.5 * alpha * u**2,
        terminal_cost=0.5 * w * v**2,
        initial_state=ca.vertcat(x_init, 0.0),
        horizon=5.0,  # adds the parameter T with default 5
        description="damped oscillator x'' + c x' + k x = u driven to x_t (a user's model file)",
    )
