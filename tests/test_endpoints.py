"""Endpoint conditions: terminal constraints, free initial states, final-state bounds and a free final time.

References: closed forms (the rest-to-rest double integrator, the jellyfish with a fixed final velocity,
the brachistochrone's cycloid, the minimum-time double integrator's bang-bang time), an independent CasADi
Opti transcription of the same discrete problem, and the identity direct τ ≡ indirect (τ, 1 − τ): the direct
solution with its multipliers ν and its T satisfies the indirect equations, evaluated by their own residual.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ocpstab
from ocpstab import Problem, Result, Scheme
from ocpstab.errors import InputError, ModelError
from ocpstab.models import load_model
from ocpstab.models.classic import brachistochrone_time


def indirect_residual(problem: Problem, d: Result) -> float:
    """Max-norm of the indirect equations of `d.pairing` at the direct solution `d` (x, nodal λ, u, stages, ν, T)."""
    tr = ocpstab.transcribe(problem, d.N, "indirect", d.pairing)
    end = d.endpoint or {}
    tail = list(end.get("terminal_multipliers", [])) + ([end["T"]] if problem.free_time else [])
    if d.stages is None:
        local = d.u
    else:
        s = d.pairing.stages
        local = np.hstack([d.stages["x"].reshape(d.N, -1), d.stages["lam"].reshape(d.N, -1), d.u.reshape(d.N, -1)])
        assert local.shape[1] == s * (2 * problem.nx + problem.nu)
    w = tr.pack(d.x, d.lam, local, np.array(tail) if tail else None)
    P = tr.parameters(d.dt, d.pairing, d.params)
    return float(np.max(np.abs(np.asarray(tr.residual(w, P)))))


# ---------------------------------------------------------------------- the rest-to-rest double integrator
@pytest.mark.parametrize("method", ["indirect", "direct"])
@pytest.mark.parametrize("scheme", ["gauss2", "radau2", "lobatto3"])
def test_rest_to_rest_minimum_energy_is_the_cubic(method, scheme):
    """u = 6 − 12t, λ = (−12, 12t − 6), ν = λ(1) = (−12, 6), cost 6: a cubic, exact for these orders ≥ 3."""
    p = load_model("double-integrator")
    r = ocpstab.solve(p, 0.05, scheme, method=method)
    assert r.success, r.message
    assert np.max(np.abs(r.u[:, 0] - (6 - 12 * r.t_u))) < 1e-10
    assert np.max(np.abs(r.x[:, 0] - (3 * r.t**2 - 2 * r.t**3))) < 1e-10
    assert np.max(np.abs(r.lam - np.column_stack([np.full_like(r.t, -12.0), 12 * r.t - 6]))) < 1e-9
    assert np.allclose(r.endpoint["terminal_multipliers"], [-12.0, 6.0], atol=1e-9)
    assert r.cost == pytest.approx(6.0, abs=1e-10)
    assert np.allclose(r.x[-1], [1.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("method", ["indirect", "direct"])
def test_rest_to_rest_midpoint_richardson_reaches_the_continuous_control(method):
    """MP's error expands in even powers of Δt: two Richardson levels over Δt, Δt/2, Δt/4 give u = 6 − 12t to 1e-10."""
    p = load_model("double-integrator")
    runs = [ocpstab.solve(p, dt, "MP", method=method) for dt in (0.02, 0.01, 0.005)]
    assert all(r.success for r in runs)
    where = runs[0].t[1:-1]  # every control is linear in t between its mid-points: interpolation is exact
    u = [np.interp(where, r.t_u, r.u[:, 0]) for r in runs]
    level1 = [(4 * u[1] - u[0]) / 3, (4 * u[2] - u[1]) / 3]
    level2 = (16 * level1[1] - level1[0]) / 15
    assert np.max(np.abs(level1[0] - (6 - 12 * where))) > 1e-8  # one level is not enough (an O(Δt⁴) term)
    assert np.max(np.abs(level2 - (6 - 12 * where))) < 1e-10


# ---------------------------------------------------------------------- the identity with ν and T
@pytest.mark.parametrize("tau", [0.0, 0.3, 0.5, 1.0])
def test_direct_solution_and_its_nu_solve_the_indirect_equations(tau):
    p = load_model("double-integrator")
    d = ocpstab.solve(p, 0.05, tau, {"w": 3.0, "alpha": 1e-3}, method="direct")
    assert d.success, d.message
    assert indirect_residual(p, d) < 1e-9
    i = ocpstab.solve(p, 0.05, Scheme(tau, 1 - tau), {"w": 3.0, "alpha": 1e-3}, method="indirect")
    assert i.success, i.message
    assert np.allclose(i.endpoint["terminal_multipliers"], d.endpoint["terminal_multipliers"], atol=1e-8)
    assert np.max(np.abs(i.x - d.x)) < 1e-9 and np.max(np.abs(i.lam - d.lam)) < 1e-8


def _random_endpoint_problem(seed: int, nx: int, npsi: int, free0: bool, bounded: bool) -> Problem:
    rng = np.random.default_rng(seed)
    x, u = ca.SX.sym("x", nx), ca.SX.sym("u", 1)
    alpha = ca.SX.sym("alpha")
    A = rng.normal(size=(nx, nx)) * 0.5
    B = rng.normal(size=(nx, 1))
    C = rng.normal(size=(npsi, nx))
    d = rng.normal(size=npsi)
    cost = 0.5 * ca.sumsqr(x - rng.normal(size=nx)) + alpha / 2 * ca.sumsqr(u)
    names = [str(s) for s in ca.vertsplit(x)]
    return Problem.define(
        name="random-endpoints",
        states=x,
        controls=u,
        parameters=[(alpha, 0.1)],
        dynamics=ca.mtimes(A, x) + ca.mtimes(B, u),
        running_cost=cost,
        initial_state=rng.normal(size=nx),
        horizon=1.0,
        terminal_constraints=ca.mtimes(ca.DM(C), x) - d if npsi else None,
        free_initial_state=[names[-1]] if free0 else None,
        initial_cost=0.5 * x[nx - 1] ** 2 if free0 else None,
        final_state_bounds={names[0]: (-0.2, 0.2)} if bounded else None,
    )


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**31 - 1),
    nx=st.integers(2, 3),
    npsi=st.integers(0, 1),
    free0=st.booleans(),
    bounded=st.booleans(),
    tau=st.sampled_from([0.0, 0.25, 0.5, 0.75]),
)
def test_random_endpoint_problems_direct_is_indirect_partitioned(seed, nx, npsi, free0, bounded, tau):
    p = _random_endpoint_problem(seed, nx, npsi, free0, bounded)
    d = ocpstab.solve(p, 0.1, tau, method="direct")
    assert d.success, d.message
    assert indirect_residual(p, d) < 1e-9
    i = ocpstab.solve(p, 0.1, Scheme(tau, 1 - tau), method="indirect", guess=None if not bounded else d)
    assert i.success, i.message
    assert np.max(np.abs(i.x - d.x)) < 1e-8
    assert np.max(np.abs(i.lam - d.lam)) < 1e-7
    if free0:  # λ_0 = −∂φ₀/∂x_0 on the free initial state
        assert i.lam[0, -1] == pytest.approx(-i.x[0, -1], abs=1e-9)
    if bounded:
        assert np.allclose(i.endpoint["final_bound_multipliers"], d.endpoint["final_bound_multipliers"], atol=1e-7)


# ---------------------------------------------------------------------- the jellyfish with a fixed final velocity
@pytest.mark.parametrize("method", ["indirect", "direct"])
@pytest.mark.parametrize(("scheme", "order"), [("MP", 2), ("iE", 1)])
def test_fixed_final_velocity_jellyfish_converges_to_its_closed_form(method, scheme, order):
    p = load_model("jellyfish:final=fixed")
    errors = []
    for dt in (0.1, 0.05, 0.025):
        r = ocpstab.solve(p, dt, scheme, {"alpha": 0.1}, method=method)
        assert r.success, r.message
        assert r.x[-1, 0] == pytest.approx(15.0, abs=1e-10)
        errors.append(r.closed_form["error_vs_exact"]["x"])
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(rates - order) < 0.15), rates


def test_fixed_final_velocity_closed_form_solves_the_continuous_equations():
    """The closed form meets v(0) = v_o, v(T) = v_f and the Hamiltonian system (checked by differences)."""
    from ocpstab.models.jellyfish import jellyfish_exact

    values = {"m": 1.0, "b": 1.0, "a": 1.0, "vo": 0.0, "vt": 20.0, "T": 10.0, "alpha": 1e-2, "vf": 15.0}
    t = np.linspace(0, 10, 200001)
    e = jellyfish_exact(t, values)
    v, lam = e["x"][:, 0], e["lam"][:, 0]
    assert v[0] == pytest.approx(0.0, abs=1e-9) and v[-1] == pytest.approx(15.0, abs=1e-9)
    h = t[1] - t[0]
    dv, dl = np.gradient(v, h), np.gradient(lam, h)
    # v' = −b v/m + u/m − a with u = −λ/(α m);  λ' = −(v − v_t) + (b/m) λ
    assert np.max(np.abs(dv[1:-1] - (-v - lam / 1e-2 - 1.0)[1:-1])) < 1e-3
    assert np.max(np.abs(dl[1:-1] - (-(v - 20.0) + lam)[1:-1])) < 1e-3


# ---------------------------------------------------------------------- the brachistochrone (free final time)
def _line_guess(N: int, rows: int) -> dict:
    t = np.linspace(0, 1, N + 1)
    return {"x": np.column_stack([10 * t, 10 - 5 * t, 10 * t]), "u": np.full((rows, 1), 1.57)}


def _opti_trapezoid(N: int, x: np.ndarray, u: np.ndarray, T: float) -> float:
    """The trapezoid with node controls, written independently with CasADi Opti (OptimalControlProblems.jl's),
    started from nodal states `x` (N + 1, 3), nodal controls `u` (N + 1,) and the final time `T`."""
    g = 9.80665
    o = ca.Opti()
    X, U, tf = o.variable(3, N + 1), o.variable(1, N + 1), o.variable()
    F = ca.vertcat(X[2, :] * ca.sin(U), -X[2, :] * ca.cos(U), g * ca.cos(U))
    o.subject_to(X[:, 1:] == X[:, :-1] + tf / N / 2 * (F[:, 1:] + F[:, :-1]))
    o.subject_to(X[:, 0] == ca.DM([0, 10, 0]))
    o.subject_to(X[0, N] == 10)
    o.subject_to(X[1, N] == 5)
    o.subject_to(o.bounded(-np.pi, U, np.pi))
    o.subject_to(o.bounded(0.1, tf, 10))
    o.minimize(tf)
    o.set_initial(X, x.T)
    o.set_initial(U, u[None, :])
    o.set_initial(tf, T)
    o.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-12})
    return float(o.solve().value(tf))


def test_brachistochrone_trapezoid_with_node_controls_equals_an_independent_transcription():
    """The same local optimum from the same start (the N = 20 solution interpolated): the trapezoid with node
    controls has several (from a straight line at N = 100 both solvers stop at T = 1.8329 or 1.8169)."""
    p = load_model("brachistochrone")
    coarse = ocpstab.solve(p, None, "trapezoidal-nodes", method="direct", steps=20, guess=_line_guess(20, 40))
    assert coarse.success, coarse.message
    N = 100
    s = np.linspace(0.0, 1.0, N + 1)
    x = np.column_stack([np.interp(s, coarse.t / coarse.t[-1], coarse.x[:, j]) for j in range(3)])
    u_nodes = np.interp(s, coarse.t_u / coarse.t[-1], coarse.u[:, 0])
    guess = {"x": x, "u": np.repeat(u_nodes, 2)[1:-1, None]}  # each step's two node controls
    r = ocpstab.solve(p, None, "trapezoidal-nodes", method="direct", steps=N, guess=guess)
    assert r.success, r.message
    assert r.endpoint["T"] == pytest.approx(_opti_trapezoid(N, x, u_nodes, coarse.endpoint["T"]), abs=1e-9)
    assert r.dt == pytest.approx(r.endpoint["T"] / N, rel=1e-15) and r.t[-1] == pytest.approx(r.endpoint["T"])
    assert np.allclose(r.x[-1, :2], [10.0, 5.0], atol=1e-10)
    assert math.isnan(r.alpha) and r.control_weight is None


@pytest.mark.parametrize("scheme", ["MP", "gauss3"])
def test_brachistochrone_direct_and_indirect_agree_and_converge_to_the_cycloid(scheme):
    p = load_model("brachistochrone")
    N = 20
    rows = N * ocpstab.scheme.as_scheme(scheme).stages
    d = ocpstab.solve(p, None, scheme, method="direct", steps=N, guess=_line_guess(N, rows))
    assert d.success, d.message
    assert indirect_residual(p, d) < 1e-9  # the identity holds with T an unknown
    i = ocpstab.solve(p, None, d.pairing, method="indirect", steps=N, guess=d)
    assert i.success, i.message
    assert i.endpoint["T"] == pytest.approx(d.endpoint["T"], abs=1e-12)
    assert abs(i.endpoint["time_multiplier"]) < 1e-9  # T inside its bounds: −∂ℒ/∂T = 0
    if scheme == "gauss3":  # order 6: at N = 20 the continuous optimum to 1e-9
        assert d.endpoint["T"] == pytest.approx(brachistochrone_time(10.0, 5.0), abs=1e-9)


# ---------------------------------------------------------------------- minimum time, bang-bang
def test_minimum_time_double_integrator_direct_is_bang_bang():
    p = load_model("min-time-double-integrator")
    N = 40
    r = ocpstab.solve(p, None, "MP", method="direct", steps=N)
    assert r.success, r.message
    assert r.endpoint["T"] == pytest.approx(2.0, abs=1e-8)  # T* = 2 sqrt(x0)
    assert np.allclose(np.abs(r.u[:, 0]), 1.0, atol=1e-6)
    with pytest.raises(ModelError, match="∂²H/∂u²"):
        ocpstab.solve(p, None, "MP", method="indirect", steps=N)


def test_regularised_minimum_time_indirect_converges_to_the_bang_bang_time():
    """T(ε) of the u²-regularised problem, both ways, falls to the bang-bang T* = 2 as ε does (N = 40).

    Below ε ≈ 0.02 the discrete optimum sits at its corner T = 2 with every control at a bound, where the
    semismooth Newton Jacobian is singular: the indirect method stops there (status, not an answer)."""
    p = load_model("min-time-double-integrator:regularised=true")
    N = 40
    times = []
    for eps in (0.4, 0.2, 0.1, 0.05):
        d = ocpstab.solve(p, None, "MP", {"eps": eps}, method="direct", steps=N)
        i = ocpstab.solve(p, None, "MP", {"eps": eps}, method="indirect", steps=N, guess=d)
        assert d.success and i.success, (d.message, i.message)
        assert i.endpoint["T"] == pytest.approx(d.endpoint["T"], abs=1e-10)
        times.append(i.endpoint["T"])
    gaps = np.array(times) - 2.0
    assert np.all(gaps > 0) and np.all(np.diff(gaps) < 0)
    assert gaps[-1] < 2e-3 and gaps[0] / gaps[-1] > 20
    corner = ocpstab.solve(p, None, "MP", {"eps": 1e-3}, method="direct", steps=N)
    assert corner.success and corner.endpoint["T"] == pytest.approx(2.0, abs=1e-8)


# ---------------------------------------------------------------------- bad input
def _define(**kw):
    x, v, u, alpha = ca.SX.sym("x"), ca.SX.sym("v"), ca.SX.sym("u"), ca.SX.sym("alpha")
    base = dict(
        name="bad",
        states=ca.vertcat(x, v),
        controls=u,
        parameters=[(alpha, 1.0)],
        dynamics=ca.vertcat(v, u),
        running_cost=alpha / 2 * u**2,
        initial_state=[0, 0],
        horizon=1.0,
    )
    base.update(kw)
    return Problem.define(**base)


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"final_state": {"y": 1.0}}, "not states"),
        ({"final_state": {"x": 1.0, "v": 0.0}, "terminal_constraints": [ca.SX.sym("x") * 0 + 1]}, "depends on no"),
        ({"final_state": {"x": 1.0}, "final_state_bounds": {"x": (2.0, 3.0)}}, "outside"),
        ({"final_state_bounds": {"x": (3.0, 2.0)}}, "lower 3 > upper 2"),
        ({"final_state_bounds": {"x": (float("nan"), 2.0)}}, "finite"),
        ({"final_time": (2.0, 1.0)}, "T_min ≤ T_max"),
        ({"final_time": (0.0, 1.0)}, "0 < T_min"),
        ({"final_time": (2.0, 3.0)}, "must lie in"),
        ({"free_initial_state": ["w"]}, "not states"),
        ({"control_weight": "beta"}, "declared parameter"),
    ],
)
def test_bad_endpoint_definitions_name_the_argument(kw, match):
    with pytest.raises(ModelError, match=match):
        _define(**kw)


def test_more_terminal_constraints_than_states_is_refused():
    x, v, u = ca.SX.sym("x"), ca.SX.sym("v"), ca.SX.sym("u")
    with pytest.raises(ModelError, match="more than"):
        Problem.define(
            name="bad", states=ca.vertcat(x, v), controls=u, parameters=[],
            dynamics=ca.vertcat(v, u), running_cost=u**2, initial_state=[0, 0], horizon=1.0,
            terminal_constraints=[x - 1, v, x + v - 1],
        )  # fmt: skip


def test_free_time_problem_refuses_dt_and_asks_for_steps():
    p = load_model("brachistochrone")
    with pytest.raises(InputError, match="steps"):
        ocpstab.solve(p, 0.1, "MP", method="direct")
    with pytest.raises(InputError, match="steps"):
        ocpstab.solve(p, None, "MP", method="direct")
    with pytest.raises(InputError, match="not both"):
        ocpstab.solve(load_model("jellyfish"), 0.1, "MP", steps=100)


def test_infeasible_endpoint_is_a_status_not_an_answer():
    """|u| ≤ 1 cannot bring the double integrator from rest at 0 to rest at 1 in T = 1 (it needs T ≥ 2)."""
    p = _define(final_state={"x": 1.0, "v": 0.0}, control_bounds={"u": (-1.0, 1.0)})
    r = ocpstab.solve(p, 0.05, "MP", method="direct")
    assert not r.success
    assert r.status.value == "solver_failed"
    assert "Infeasible" in r.message


def test_endpoint_keys_round_trip_through_json():
    p = load_model("brachistochrone")
    r = ocpstab.solve(p, None, "MP", method="direct", steps=20, guess=_line_guess(20, 20))
    back = Result.from_json(r.to_json())
    for key in ("terminal_multipliers", "final_time_bounds"):
        assert np.array_equal(back.endpoint[key], r.endpoint[key])
    assert (
        back.endpoint["T"] == r.endpoint["T"]
        and back.endpoint["terminal_constraints"] == r.endpoint["terminal_constraints"]
    )
    assert back.control_weight is None and r.to_dict()["alpha"] is None


def test_a_model_without_alpha_has_no_control_weight_and_solves():
    """`alpha` is not required: a model declares its control weight (or none); --alpha then does not apply."""
    x, u, k = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("k")
    p = Problem.define(
        name="no-alpha", states=x, controls=u, parameters=[(k, 2.0)], dynamics=-x + u,
        running_cost=0.5 * (x - 1) ** 2 + k / 2 * u**2, initial_state=0.0, horizon=1.0,
    )  # fmt: skip
    assert p.control_weight is None
    r = ocpstab.solve(p, 0.1, "MP", method="indirect")
    d = ocpstab.solve(p, 0.1, "MP", method="direct")
    assert r.success and d.success and np.max(np.abs(r.x - d.x)) < 1e-10
    assert math.isnan(r.alpha) and r.to_dict()["alpha"] is None
    w = Problem.define(
        name="weighted-by-k", states=x, controls=u, parameters=[(k, 2.0)], dynamics=-x + u,
        running_cost=0.5 * (x - 1) ** 2 + k / 2 * u**2, initial_state=0.0, horizon=1.0, control_weight="k",
    )  # fmt: skip
    assert ocpstab.solve(w, 0.1, "MP", {"k": 0.5}).alpha == 0.5


@pytest.mark.parametrize("method", ["indirect", "direct"])
def test_fixing_the_end_does_not_move_the_midpoint_onset_of_the_tracking_double_integrator(method):
    """Rest to rest against a free end, ½(x − 1)² + (α/2)u², Δt = 0.05: the same observed MP onset, near the
    |s|Δt = 2 estimate α = w (Δt/2)⁴ of its complex modes s⁴ = −w/α."""
    onsets = [
        ocpstab.onset.observed_onset(
            load_model(spec), 0.05, method=method, scheme="MP", params={"w": 1.0}, alpha_range=(1e-10, 1e-2), rtol=1e-3
        ).observed_alpha
        for spec in ("double-integrator", "double-integrator:final=free")
    ]
    assert onsets[0] == pytest.approx(onsets[1], rel=2e-3)
    assert onsets[0] == pytest.approx(0.025**4, rel=0.15)


def test_plots_mark_fixed_ends_and_name_a_free_final_time():
    import matplotlib

    matplotlib.use("Agg")
    p = load_model("brachistochrone")
    r = ocpstab.solve(p, None, "MP", method="direct", steps=20, guess=_line_guess(20, 20))
    fig = r.plot(p)
    labels = [line.get_label() for ax in fig.axes for line in ax.get_lines()]
    assert "x(T) fixed" in labels and "y(T) fixed" in labels and "v(T) fixed" not in labels
    title = fig._suptitle.get_text()
    assert "T = 1.80" in title and "(free)" in title and "nan" not in title
    matplotlib.pyplot.close(fig)


def test_an_onset_searches_any_parameter_and_names_it():
    """The jellyfish's MP onset in its mass m at α = 0.01, Δt = 0.1: oscillatory below m = sqrt((Δt²/α + b²Δt²)/4)."""
    on = ocpstab.onset.observed_onset(
        load_model("jellyfish"), 0.1, scheme="MP", params={"alpha": 1e-2}, alpha_range=(0.1, 100.0), parameter="m"
    )
    closed = math.sqrt((0.1**2 / 1e-2 + 0.1**2) / 4)
    assert on.parameter == "m" and on.to_dict()["parameter"] == "m"
    assert on.theory_alpha == pytest.approx(closed, rel=1e-9)
    assert on.observed_alpha == pytest.approx(closed, rel=5e-3)
    with pytest.raises(InputError, match="other than T"):
        ocpstab.onset.observed_onset(load_model("jellyfish"), 0.1, parameter="T")


def test_an_onset_of_a_free_final_time_runs_at_a_fixed_number_of_steps_and_says_so():
    p = load_model("min-time-double-integrator:regularised=true")
    with pytest.raises(InputError, match="steps"):
        ocpstab.onset.observed_onset(p, 0.05, method="direct", alpha_range=(1e-3, 1.0))
    on = ocpstab.onset.observed_onset(p, None, method="direct", steps=40, alpha_range=(1e-3, 1.0), rtol=1e-2)
    assert on.parameter == "eps" and on.solves > 0
    assert "every solve at N = 40" in on.note
    assert 2.0 / 40 <= on.dt < 2.1 / 40  # the mean step T/N of a solve, T just above the bang-bang T* = 2
