"""A user's own model with endpoint conditions: Zermelo's boat crossing a river in minimum time.

    x' = V cos θ + c,   y' = V sin θ,   x(0) = y(0) = 0,   x(T) = x_f, y(T) = y_f,
    minimise T (a free final time in [0.1, 20]).

The boat has speed V through the water, the current c is uniform, the heading θ is the control.
The optimal heading is constant and the minimum time solves (x_f − cT)² + y_f² = V²T²
(`minimum_time`).  The model has no control weight: ``--alpha`` does not apply, and a solve
takes the number of steps ``--steps N`` instead of ``--dt``::

    ocpstab models examples/models/zermelo.py:zermelo
    ocpstab solve examples/models/zermelo.py:zermelo --method direct --tau 0.5 --steps 40
    ocpstab solve examples/models/zermelo.py:zermelo --method indirect --tau 0.5 --steps 40 --set c=0.5 --json -
"""

import math

import casadi as ca

from ocpstab import Problem


def zermelo() -> Problem:
    """Zermelo's navigation problem; every number below is a parameter a user may --set."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")  # states: position along and across the river
    theta = ca.SX.sym("theta")  # control: heading
    V, c, xf, yf, T = (ca.SX.sym(n) for n in ("V", "c", "xf", "yf", "T"))
    return Problem.define(
        name="zermelo",
        description="a boat of speed V in a uniform current c, from (0, 0) to (xf, yf) in minimum time",
        states=ca.vertcat(x, y),
        controls=theta,
        parameters=[
            (V, 1.0, "speed through the water", True),
            (c, 0.3, "speed of the current along x"),
            (xf, 1.0, "final x"),
            (yf, 1.0, "final y"),
            (T, 2.0, "final time (free; this is its initial guess)", True),
        ],
        control_weight=None,  # no weight on the control: a minimum-time problem
        dynamics=ca.vertcat(V * ca.cos(theta) + c, V * ca.sin(theta)),
        running_cost=0,
        terminal_cost=T,  # minimise the final time itself
        initial_state=[0.0, 0.0],
        final_state={"x": xf, "y": yf},  # the terminal constraints x(T) = xf, y(T) = yf
        final_time=(0.1, 20.0),  # T is free in this range
    )


def minimum_time(V: float = 1.0, c: float = 0.3, xf: float = 1.0, yf: float = 1.0) -> float:
    """The closed-form minimum time: the positive root of (c² − V²)T² − 2 c x_f T + x_f² + y_f² = 0 (|c| < V)."""
    a, b, k = c * c - V * V, -2.0 * c * xf, xf * xf + yf * yf
    return (-b - math.sqrt(b * b - 4 * a * k)) / (2 * a)
