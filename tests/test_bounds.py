"""Control bounds, both ways: the discrete minimum principle (indirect, semismooth Newton) and Ipopt's bounds (direct).

The bounded identity: the direct τ transcription with control bounds satisfies the indirect partitioned equations
(τ, 1 − τ) with the same bounds, the bound multipliers ν_n = λ_x[u_n]/Δt = −∇ᵤH_n; checked on random convex
linear-quadratic problems and on the nonlinear pendulum with a cart-velocity bound, with equal active sets.
The bounded jellyfish against its continuous solution (a saturated arc, then the free one).
"""

import casadi as ca
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ocpstab
from ocpstab import InputError, ModelError, Problem, Scheme, quadratic_cost, solve_direct, solve_indirect
from ocpstab.models import jellyfish, load_model
from ocpstab.models.jellyfish_bounded import jellyfish_bounded_exact, switching_time

TAUS = (0.0, 0.25, 0.5, 0.75, 1.0)


def bounded_lq(seed: int, nx: int, nu: int, width: float) -> Problem:
    """A random convex LQ problem whose controls are boxed to `width` times the unbounded optimum's range."""
    rng = np.random.default_rng(seed)
    x, u = ca.SX.sym("x", nx), ca.SX.sym("u", nu)
    alpha = ca.SX.sym("alpha")
    A = rng.uniform(-1, 1, (nx, nx))
    Bm = rng.uniform(-1, 1, (nx, nu))
    Mr, Mq = rng.uniform(-1, 1, (nx, nx)), rng.uniform(-1, 1, (nu, nu))
    R, Q = Mr.T @ Mr + 0.1 * np.eye(nx), Mq.T @ Mq + 0.1 * np.eye(nu)
    xt = rng.uniform(-2, 2, nx)
    x0 = rng.uniform(-1, 1, nx)
    common = dict(
        states=x,
        controls=u,
        parameters=[(alpha, float(rng.uniform(0.05, 0.5)), "control weight", True)],
        dynamics=ca.mtimes(ca.DM(A), x) + ca.mtimes(ca.DM(Bm), u),
        running_cost=quadratic_cost(x, u, R, Q, xt, alpha),
        initial_state=ca.DM(x0),
        horizon=1.0,
    )
    free = solve_indirect(Problem.define(name="free", **common), 0.05)
    lo, hi = free.u.min(axis=0), free.u.max(axis=0)
    mid, half = 0.5 * (lo + hi), (0.5 * width + 1e-3) * (hi - lo) + 1e-12  # relative: a small range binds too
    bounds = [(float(m - h), float(m + h)) for m, h in zip(mid, half)]
    return Problem.define(name=f"bounded_lq_{seed}", control_bounds=bounds, **common)


def residual_at(problem, direct, scheme):
    """Max-norm of the indirect (bounded) discrete Euler–Lagrange equations of `scheme` at the direct point."""
    tr = ocpstab.transcribe_indirect(problem, direct.N)
    w = tr.pack(direct.x, direct.lam, direct.u)
    return float(np.abs(np.asarray(tr.residual(w, tr.parameters(direct.dt, scheme, direct.params)))).max())


def assert_bounded_identity(problem, dt, tau, params=None, tol=1e-8):
    d = solve_direct(problem, dt, tau, params)
    i = solve_indirect(problem, dt, Scheme(tau, 1 - tau), params, guess=d)
    assert d.success, d.message
    assert i.success, i.message
    scale = max(1.0, np.abs(d.x).max(), np.abs(d.u).max(), np.abs(d.lam).max())
    assert residual_at(problem, d, Scheme(tau, 1 - tau)) < tol * scale
    # the same point, from a cold start too: the equations determine it
    cold = solve_indirect(problem, dt, Scheme(tau, 1 - tau), params)
    for r in (i, cold):
        assert np.abs(r.x - d.x).max() < tol * scale
        assert np.abs(r.u - d.u).max() < tol * scale
        assert np.abs(r.lam - d.lam).max() < tol * scale
        assert np.abs(r.bound_multipliers - d.bound_multipliers).max() < tol * scale
        assert np.array_equal(r.active, d.active)
    return d


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**31 - 1),
    nx=st.integers(1, 3),
    nu=st.integers(1, 2),
    width=st.sampled_from([0.3, 0.6]),
    tau=st.sampled_from(TAUS),
)
def test_random_bounded_lq_direct_tau_is_indirect_partitioned_with_bounds(seed, nx, nu, width, tau):
    problem = bounded_lq(seed, nx, nu, width)
    d = assert_bounded_identity(problem, 0.05, tau)
    assert np.any(d.active != 0)  # the bounds bind somewhere


@pytest.mark.parametrize("tau", TAUS)
@pytest.mark.parametrize("alpha", [1e-2, 1e-3])
def test_bounded_pendulum_identity_and_active_sets(tau, alpha):
    d = assert_bounded_identity(load_model("pendulum-bounded"), 0.05, tau, {"alpha": alpha})
    assert d.stats["active_set_polish"]
    assert 0 < np.sum(d.active != 0) < d.N


def test_bound_multipliers_sign_and_placement():
    p = load_model("jellyfish-bounded")
    for r in (solve_indirect(p, 0.1, 0.5), solve_direct(p, 0.1, 0.5)):
        up = r.active[:, 0] == 1
        assert up[0] and not up[-1]  # the initial push saturates, the end is free
        assert np.all(r.u[up, 0] == pytest.approx(50.0, abs=1e-9))
        assert np.all(r.bound_multipliers[up, 0] > 0)  # upper bound active: ν > 0
        assert np.abs(r.bound_multipliers[~up, 0]).max() < 1e-8  # free arc: ν = −∇ᵤH = 0
        # ν = −∇ᵤH at the control points, computed here by hand: H_u = α u + λ_{n−τ}/m
        lam_tau = 0.5 * (r.lam[:-1, 0] + r.lam[1:, 0])
        assert np.abs(r.bound_multipliers[:, 0] + (1e-2 * r.u[:, 0] + lam_tau)).max() < 1e-7


def test_wide_bounds_give_the_unbounded_solution():
    p = load_model("jellyfish-bounded")
    wide = {"alpha": 1e-2, "u_max": 1e4}
    free = solve_indirect(jellyfish(), 0.1, 0.5, {"alpha": 1e-2})
    for r in (solve_indirect(p, 0.1, 0.5, wide), solve_direct(p, 0.1, 0.5, wide)):
        assert r.success and not np.any(r.active)
        assert np.abs(r.x - free.x).max() < 1e-8 and np.abs(r.u - free.u).max() < 1e-6
    exact_b = jellyfish_bounded_exact(free.t, p.values(wide))
    exact_f = jellyfish().exact(free.t, jellyfish().values({"alpha": 1e-2}))
    assert switching_time(p.values(wide)) == 0.0
    assert np.abs(exact_b["x"] - exact_f["x"]).max() < 1e-12


# ---------------------------------------------------------------------- the continuous solution
def test_bounded_closed_form_satisfies_its_optimality_system():
    p = load_model("jellyfish-bounded")
    values = p.values({"alpha": 1e-2})
    ts = switching_time(values)
    assert 0.3 < ts < 0.5
    t = np.linspace(0, 10, 400001)
    e = jellyfish_bounded_exact(t, values)
    v, lam, u = e["x"][:, 0], e["lam"][:, 0], e["u"][:, 0]
    keep = np.abs(t - ts) > 1e-3
    h = t[1] - t[0]
    dv, dl = np.gradient(v, h), np.gradient(lam, h)
    assert np.abs(dv - (-v + u - 1.0))[keep][2:-2].max() < 1e-5  # m v' = −b v + u − m a
    assert np.abs(dl - (-(v - 20.0) + lam))[keep][2:-2].max() < 1e-5  # λ' = −(v − v_t) + (b/m) λ
    assert np.abs(u - np.clip(-lam / 1e-2, -50, 50)).max() < 1e-9  # u minimises H over the box
    assert lam[-1] == pytest.approx(0.0, abs=1e-12) and v[0] == 0.0
    near = jellyfish_bounded_exact(np.array([ts - 1e-10, ts + 1e-10]), values)
    assert np.ptp(near["x"]) < 1e-8 and np.ptp(near["lam"]) < 1e-8 and np.ptp(near["u"]) < 1e-6  # continuous at t_s


def _slope(h, err):
    return float(np.polyfit(np.log(h), np.log(err), 1)[0])


@pytest.mark.parametrize("method", ["indirect", "direct"])
def test_bounded_jellyfish_orders_against_the_continuous_solution(method):
    """MP: state error O(Δt²) away from the switch; iE: O(Δt).  At the switch the error depends on where t_s falls."""
    p = load_model("jellyfish-bounded")
    values = p.values({"alpha": 1e-2})
    ts = switching_time(values)
    # iE is first order only once γΔt ≪ 1 (γ ≈ 10 here; at Δt = 0.1 it sits at its onset γΔt = 1)
    for scheme, order, Ns in (
        (ocpstab.MP, 2, np.array([100, 200, 400, 800, 1600])),
        (ocpstab.IE, 1, np.array([400, 800, 1600, 3200])),
    ):
        far = []
        for N in Ns:
            r = ocpstab.solve(p, 10 / N, scheme, {"alpha": 1e-2}, method=method)
            assert r.success, r.message
            err = np.abs(r.x - p.exact(r.t, r.params)["x"])[:, 0]
            far.append(err[np.abs(r.t - ts) > 0.5].max())
        assert abs(_slope(10 / Ns, np.array(far)) - order) < 0.1


# ---------------------------------------------------------------------- bad input and failure
def _define(**changes):
    x, u, alpha, umax = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("alpha"), ca.SX.sym("u_max")
    kwargs = dict(
        name="box",
        states=x,
        controls=u,
        parameters=[(alpha, 0.1, "", True), (umax, 1.0)],
        dynamics=-x + u,
        running_cost=0.5 * (x - 1) ** 2 + 0.5 * alpha * u**2,
        initial_state=0.0,
        horizon=1.0,
    )
    kwargs.update(changes)
    return Problem.define(**kwargs)


@pytest.mark.parametrize(
    "bounds, message",
    [
        ({"v": (0, 1)}, "not controls"),
        ({"u": (2.0, 1.0)}, "lower 2 > upper 1"),
        ({"u": (float("nan"), 1.0)}, "NaN"),
        ({"u": (0.0,)}, "pair"),
        ([(0, 1), (0, 1)], "one (lo, hi) pair per control"),
        ({"u": ("low", 1.0)}, "number"),
        ({"u": (ca.SX.sym("x"), 1.0)}, "undeclared symbols"),
        ({"u": (ca.MX.sym("m"), 1.0)}, "casadi.MX"),
        ({"u": (float("inf"), float("inf"))}, "no admissible value"),
        ("u<1", "mapping"),
    ],
)
def test_bad_bounds_are_model_errors_naming_the_control(bounds, message):
    with pytest.raises(ModelError, match="control_bounds") as info:
        _define(control_bounds=bounds)
    assert message in str(info.value)


def test_parameter_bounds_are_checked_at_solve_time():
    umax = ca.SX.sym("u_max")
    p = _define(control_bounds={"u": (-1.0, ca.SX.sym("u_hi"))}) if False else None
    x, u, alpha, lo, hi = (ca.SX.sym(n) for n in ("x", "u", "alpha", "u_lo", "u_hi"))
    del umax
    p = Problem.define(
        name="box",
        states=x,
        controls=u,
        parameters=[(alpha, 0.1, "", True), (lo, -1.0), (hi, 1.0)],
        dynamics=-x + u,
        running_cost=0.5 * (x - 1) ** 2 + 0.5 * alpha * u**2,
        initial_state=0.0,
        horizon=1.0,
        control_bounds={"u": (lo, hi)},
    )
    for solve in (solve_indirect, solve_direct):
        with pytest.raises(InputError, match="lower 2 > upper 1"):
            solve(p, 0.1, 0.5, {"u_lo": 2.0})
    # a box of zero width is admissible: the control is fixed
    r = solve_direct(p, 0.1, 0.5, {"u_lo": 0.5, "u_hi": 0.5})
    assert r.success and np.allclose(r.u, 0.5) and np.all(r.active != 0)


def test_a_semismooth_solve_that_fails_says_so_and_suggests_the_direct_start():
    p = load_model("pendulum-bounded")
    r = solve_indirect(p, 0.05, 0.5, {"alpha": 1e-3}, continuation=None, solver_options={"max_iter": 1})
    assert not r.success and r.status.value == "solver_failed"
    assert "solve_indirect_from_direct" in r.message
    fixed = ocpstab.solve_indirect_from_direct(p, 0.05, 0.5, {"alpha": 1e-3})
    assert fixed.success


def test_a_users_bounded_model_file_works_from_the_command_line(tmp_path, capsys):
    """examples/models/boxed_oscillator.py: listed with its bounds, solved both ways to the same point."""
    import json
    from pathlib import Path

    from ocpstab.cli import main

    spec = (
        str(Path(__file__).resolve().parents[1] / "examples" / "models" / "boxed_oscillator.py") + ":boxed_oscillator"
    )
    assert main(["models", spec]) == 0
    assert "control bounds: -u_max <= u <= u_max (at the defaults -3 .. 3)" in capsys.readouterr().out
    out = tmp_path / "c.json"
    point = ["--tau", "0.5", "--alpha", "1e-3", "--dt", "0.05", "--set", "u_max=2"]
    assert main(["compare", spec, *point, "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    ind, dire = data["indirect"], data["direct"]
    assert ind["success"] and dire["success"] and ind["active"] == dire["active"]
    assert ind["control_bounds"] == {"lower": [-2.0], "upper": [2.0]}
    assert max(abs(a - b) for ra, rb in zip(ind["u"], dire["u"]) for a, b in zip(ra, rb)) < 1e-8
    assert sum(1 for row in ind["active"] if row[0]) > 10  # the bound binds on long arcs
