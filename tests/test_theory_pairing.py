"""The theory page's claim, checked independently of ocpstab.direct: on a nonlinear problem, a hand-written
direct τ NLP (casadi.nlpsol + Ipopt, written here) equals ocpstab's indirect partitioned (τ, 1 − τ) scheme for
every τ, and Ipopt's multipliers are μ_n = −λ_g,n = (1 − τ) λ_{n−1} + τ λ_n (docs/theory.md)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ocpstab import Problem, Scheme, solve_indirect


@pytest.fixture(scope="module")
def swing():
    th, om, u = ca.SX.sym("theta"), ca.SX.sym("omega"), ca.SX.sym("u")
    g, alpha = ca.SX.sym("g"), ca.SX.sym("alpha")
    return Problem.define(
        name="swing",
        states=ca.vertcat(th, om),
        controls=u,
        parameters=[(g, 9.81, "gravity", True), (alpha, 1e-2, "control weight", True)],
        dynamics=ca.vertcat(om, -g * ca.sin(th) + u),
        running_cost=0.5 * (th - 1.0) ** 2 + 0.5 * alpha * u**2,
        terminal_cost=0.5 * om**2,
        initial_state=[0.0, 0.0],
        horizon=3.0,
    )


def direct_by_hand(problem, tau, dt, values):
    """min Σ Δt L(x_{n−τ}, u_n) + φ(x_N) s.t. x_0 = x0, x_n − x_{n−1} − Δt f(x_{n−τ}, u_n) = 0."""
    N, nx, nu = problem.steps(values, dt), problem.nx, problem.nu
    pv = problem.parameter_vector(values)
    X, U = ca.MX.sym("X", nx, N + 1), ca.MX.sym("U", nu, N)
    Xm = tau * X[:, :-1] + (1 - tau) * X[:, 1:]
    F = problem.functions["f"].map(N)(Xm, U, pv)
    J = dt * ca.sum2(problem.functions["L"].map(N)(Xm, U, pv)) + problem.functions["phi"](X[:, -1], pv)
    g = ca.vertcat(X[:, 0] - problem.functions["x0"](pv), ca.vec(X[:, 1:] - X[:, :-1] - dt * F))
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-12}
    solver = ca.nlpsol("direct", "ipopt", {"x": ca.vertcat(ca.vec(X), ca.vec(U)), "f": J, "g": g}, opts)
    sol = solver(x0=0, lbg=0, ubg=0)
    assert solver.stats()["success"], solver.stats()["return_status"]
    w = np.asarray(sol["x"]).ravel()
    x = w[: nx * (N + 1)].reshape(N + 1, nx)
    u = w[nx * (N + 1) :].reshape(N, nu)
    lam_g = np.asarray(sol["lam_g"]).ravel()[nx:].reshape(N, nx)
    return x, u, lam_g


@pytest.mark.parametrize("tau", [0.0, 0.25, 0.5, 0.75, 1.0])
def test_direct_tau_is_indirect_tau_one_minus_tau(swing, tau):
    values, dt = swing.values({"alpha": 1e-2}), 0.05
    x, u, lam_g = direct_by_hand(swing, tau, dt, values)
    r = solve_indirect(swing, dt, Scheme(tau).direct_pairing(), values)
    assert r.success, r.message
    assert np.max(np.abs(x - r.x)) < 1e-9
    assert np.max(np.abs(u - r.u)) < 1e-9
    mu = (1 - tau) * r.lam[:-1] + tau * r.lam[1:]  # λ at the costate τ-point t_n − (1 − τ)Δt
    assert np.max(np.abs(-lam_g - mu)) < 1e-9
    if tau != 0.5:  # and it is not the unpartitioned scheme of Eq. 6
        same = solve_indirect(swing, dt, Scheme(tau), values)
        assert np.max(np.abs(x - same.x)) > 1e-3
