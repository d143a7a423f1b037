"""Trust in the data and the solvers: nothing made up or lost, no false alarm, no hidden time, no silent second answer.

Each test here failed before the defect it names was fixed.  The references are independent of the code under
test: the published optimum of catalyst mixing, a scipy control-parametrisation solve of Jackson's problem, the
lower cost of two solutions of one set of equations, the wall clock around a call, the JSON text itself.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ocpstab
from ocpstab import InputError, Result, RKScheme, Scheme, Status
from ocpstab.cli import main
from ocpstab.compare import compare, oscillation, oscillation_text
from ocpstab.errors import ModelError
from ocpstab.methods import direct as direct_method
from ocpstab.models import load_model
from ocpstab.scheme import as_scheme
from ocpstab.sweep import run_sweep
from ocpstab.sweep._point import classify
from ocpstab.tableau import PRESETS, ButcherTableau

from .classic_models import CATALYST_MIXING_OPTIMUM, catalyst_mixing, catalyst_mixing_regularised, jackson

CLASSIC = str(Path(__file__).with_name("classic_models.py"))


# ---------------------------------------------------------------------- made-up or lost data
def test_node_controls_survive_the_json_round_trip():
    r = ocpstab.solve(load_model("jellyfish"), 0.5, "trapezoidal-nodes", {"alpha": 1e-2}, method="direct")
    back = Result.from_json(r.to_json())
    assert back.scheme.node_controls and back.scheme == r.scheme and back.scheme.name == "lobatto2-nodes"
    assert back.pairing == r.pairing


def test_a_file_without_the_controls_key_takes_them_from_the_scheme_name():
    r = ocpstab.solve(load_model("jellyfish"), 0.5, "trapezoidal-nodes", {"alpha": 1e-2}, method="direct")
    data = json.loads(r.to_json())
    del data["controls"]
    assert Result.from_dict(data).scheme.node_controls


@pytest.fixture(scope="module")
def jelly_json():
    return json.loads(ocpstab.solve(load_model("jellyfish"), 0.5, "MP", {"alpha": 1e-2}).to_json())


@pytest.mark.parametrize(
    ("key", "value", "named"),
    [
        ("success", "false", "`success`"),
        ("success", 1, "`success`"),
        ("success", False, "`success`"),  # beside status success
        ("status", "dichotomy_lost", "`success`"),  # beside success true
        ("status", "great", "`status`"),
        ("cost", "0.5", "`cost`"),
        ("cost", True, "`cost`"),
        ("iterations", 1.5, "`iterations`"),
        ("iterations", "3", "`iterations`"),
        ("message", 3, "`message`"),
        ("method", None, "`method`"),
        ("model", 7, "`model`"),
        ("dt", "0.5", "`dt`"),
        ("residual", [1], "`residual`"),
        ("timing", 3, "`timing`"),
        ("params", [1, 2], "`params`"),
        ("scheme", "iE", "`scheme`"),
    ],
)
def test_from_json_refuses_a_mistyped_or_inconsistent_key(jelly_json, key, value, named):
    data = dict(jelly_json, **{key: value})
    with pytest.raises(InputError, match=named):
        Result.from_dict(data)


def test_from_json_refuses_a_mistyped_timing_or_parameter(jelly_json):
    with pytest.raises(InputError, match=r"`timing.solve_s`"):
        Result.from_dict(dict(jelly_json, timing={"build_s": 0.0, "solve_s": "fast"}))
    with pytest.raises(InputError, match=r"`params.alpha`"):
        Result.from_dict(dict(jelly_json, params={**jelly_json["params"], "alpha": "small"}))


_SCHEMES = [
    Scheme(0.5),
    Scheme(0.0),
    Scheme(0.25, 0.75),
    RKScheme("radau2"),
    RKScheme("radau2", "adjoint"),
    RKScheme("lobatto3", "lobatto-iiib3"),
    RKScheme("trapezoidal", controls="nodes"),
    RKScheme("hermite-simpson", "adjoint", "nodes"),
]

_floats = st.floats(-1e6, 1e6, allow_nan=False)


@st.composite
def results(draw):
    """A Result with arbitrary values in every field (of a consistent shape), as a user or a file may hold."""
    scheme = draw(st.sampled_from(_SCHEMES))
    N, nx, nu = draw(st.integers(1, 4)), draw(st.integers(1, 3)), draw(st.integers(1, 2))
    s = scheme.stages if isinstance(scheme, RKScheme) else 1

    def arr(*shape):
        return np.array(draw(st.lists(_floats, min_size=math.prod(shape), max_size=math.prod(shape)))).reshape(shape)

    status = draw(st.sampled_from(list(Status)))
    bounded = draw(st.booleans())
    t = np.linspace(0.0, 1.0, N + 1)
    return Result(
        t=t,
        x=arr(N + 1, nx),
        u=arr(N * s, nu),
        t_u=arr(N * s),
        lam=arr(N + 1, nx),
        t_lam=t.copy(),
        cost=draw(_floats),
        success=status is Status.SUCCESS,
        status=status,
        message=draw(st.text(max_size=20)),
        iterations=draw(st.none() | st.integers(0, 10**6)),
        residual=draw(_floats),
        build_s=draw(st.floats(0, 100)),
        solve_s=draw(st.floats(0, 100)),
        total_s=draw(st.floats(0, 100)),
        method=draw(st.sampled_from(["indirect", "direct", "mine"])),
        scheme=scheme,
        params={"alpha": draw(st.floats(1e-9, 1.0)), "T": 1.0},
        dt=1.0 / N,
        model=draw(st.text(max_size=10)),
        stats={"solver": "x", "list": [1.0, 2.0]},
        multipliers=arr(N * s, nx) if draw(st.booleans()) else None,
        t_multipliers=arr(N * s) if draw(st.booleans()) else None,
        pairing=draw(st.sampled_from(_SCHEMES)),
        bound_multipliers=arr(N * s, nu) if bounded else None,
        active=np.array(draw(st.lists(st.sampled_from([-1, 0, 1]), min_size=N * s * nu, max_size=N * s * nu)))
        .reshape(N * s, nu)
        .astype(np.int8)
        if bounded
        else None,
        control_bounds=(np.full(nu, -1.0), np.full(nu, np.inf)) if bounded else None,
        stages={"t": arr(N * s), "x": arr(N * s, nx), "t_lam": arr(N * s), "lam": arr(N * s, nx)} if s > 1 else None,
    )


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (
            np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True)
            and np.asarray(a).dtype.kind == np.asarray(b).dtype.kind
        )
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b and type(a) is type(b)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(results())
def test_every_field_of_a_result_round_trips_through_json(r):
    back = Result.from_json(r.to_json())
    for f in dataclasses.fields(Result):
        assert _same(getattr(r, f.name), getattr(back, f.name)), f.name


def test_schemes_round_trip_through_their_json():
    for scheme in _SCHEMES:
        from ocpstab.scheme import scheme_from_dict

        assert scheme_from_dict(json.loads(json.dumps(scheme.to_dict()))) == scheme


def test_a_sweep_refuses_a_tableau_named_like_a_preset(tmp_path):
    g = PRESETS["gauss2"]
    mine = RKScheme(ButcherTableau(g.A * 1.0001 - 0.0001 * np.eye(2) * 0, g.b, g.A.sum(axis=1) * 1.0001, "gauss2"))
    assert mine != as_scheme("gauss2")
    with pytest.raises(InputError, match=r"`taus` entry RKScheme 'gauss2'.*preset whose tableau differs"):
        run_sweep(load_model("jellyfish"), taus=(mine,), alpha=(1e-2, 1e-1, 2), dt=(0.5, 1.0, 2), jobs=1)


def test_a_sweep_takes_a_preset_given_as_an_rkscheme():
    sweep = run_sweep(
        load_model("jellyfish"), taus=(RKScheme("radau2"),), alpha=(1e-2, 1e-1, 2), dt=(0.5, 1.0, 2), jobs=1
    )
    assert {r["tau"] for r in sweep.records} == {"radau2"} and len(sweep.records) == 4
    assert not any(r["status"].startswith("error") for r in sweep.records)


def test_a_non_finite_point_is_unknown_not_unstable():
    problem = load_model("pendulum")
    r = ocpstab.solve(problem, 0.4, "MP", {"alpha": 1e-2})
    broken = dataclasses.replace(r, x=np.full_like(r.x, np.nan), success=False, status=Status.NONFINITE, cost=math.nan)
    record = classify("indirect", problem, broken)
    assert record["theory_class"] == "unknown" and record["observed_class"] == "failed"
    assert math.isnan(record["oscillation_index"]) and not record["oscillatory"]


def test_compare_says_a_non_finite_solution_is_not_measured():
    r = ocpstab.solve(load_model("jellyfish"), 0.5, "MP", {"alpha": 1e-2})
    broken = dataclasses.replace(r, lam=np.full_like(r.lam, np.inf))
    assert math.isnan(oscillation(broken))
    assert oscillation_text(oscillation(broken)) == "not measured (the solution is not finite)"
    assert "oscillatory" not in oscillation_text(math.inf)


# ---------------------------------------------------------------------- false alarms
def test_catalyst_mixing_direct_radau3_is_correct_and_not_flagged():
    r = ocpstab.solve(catalyst_mixing(), 1 / 50, "radau3", method="direct")
    assert r.success and r.status is Status.SUCCESS, r.message
    assert r.stats["dichotomy"].startswith("not judged: the control enters the Hamiltonian linearly")
    assert "The dichotomy is not judged" in r.message
    assert abs(r.cost - CATALYST_MIXING_OPTIMUM) < 2e-5  # the published optimum, to its 6 digits and N = 50


def _jackson_reference(K: int = 12) -> float:
    """−x₃(4) of the best piecewise-constant control on K intervals: scipy L-BFGS-B over LSODA integrations."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import minimize

    from .classic_models import jackson_rates

    def cost(u):
        x = np.array([1.0, 0.0, 0.0])
        for k in range(K):
            x = solve_ivp(lambda t, y, v=u[k]: jackson_rates(y, v), (0, 4 / K), x, rtol=1e-9, atol=1e-11).y[:, -1]
        return -x[2]

    return float(minimize(cost, np.full(K, 0.5), bounds=[(0.0, 1.0)] * K, method="L-BFGS-B").fun)


def test_jackson_direct_radau3_is_correct_and_not_flagged():
    r = ocpstab.solve(jackson(), 4 / 200, "radau3", method="direct")
    assert r.success and r.stats["dichotomy"].startswith("not judged"), r.message
    reference = _jackson_reference()
    # the discrete optimum over every control beats the best of 12 constant pieces, by little
    assert reference - 2e-3 < r.cost <= reference + 1e-6


def test_stability_of_a_singular_problem_by_the_direct_method_says_why(capsys):
    status = main(["stability", f"{CLASSIC}:catalyst_mixing", "--method", "direct", "--tau", "MP", "--dt", "0.02",
                   "--alpha", "1e-9"])  # fmt: skip
    err = capsys.readouterr().err.strip()
    assert status == 2 and len(err.splitlines()) == 1 and "Traceback" not in err
    assert "the indirect method needs ∂²H/∂u²" in err and "--method direct" in err
    assert "solve it by the direct method (--method direct" in err


# ---------------------------------------------------------------------- hidden time
@pytest.mark.parametrize("model", [catalyst_mixing, catalyst_mixing_regularised])
def test_the_reported_time_is_the_time_spent(model):
    problem = model()
    begin = time.perf_counter()
    r = ocpstab.solve(problem, 1 / 200, "MP", method="direct")
    wall = time.perf_counter() - begin
    assert r.status is not Status.SOLVER_FAILED, r.message  # whatever the status, the time is the time spent
    assert r.total_s >= wall - 0.01 and r.total_s <= wall
    polish = r.stats["polish"]
    assert r.solve_s >= polish["seconds"]
    assert polish["iterations"] <= polish["rounds"] * direct_method.POLISH_MAX_ITER
    assert polish["outcome"] == "kept" or polish["outcome"].startswith(("discarded", "stopped"))
    assert json.loads(r.to_json())["timing"]["total_s"] == pytest.approx(r.total_s)


# ---------------------------------------------------------------------- two answers
@pytest.fixture(scope="module")
def two_optima():
    return load_model("pendulum-bounded")


def test_compare_names_two_optima_and_the_better_cost(two_optima):
    c = compare(two_optima, 0.1, "MP", {"alpha": 1e-2})
    a = c.agreement
    assert a["same_equations"] and a["distinct"] is True
    better = min((c.indirect, c.direct), key=lambda r: r.cost)
    assert a["better"] == better.method == "indirect"
    assert "two different solutions" in a["message"] and "local optima" in a["message"]
    assert c.to_dict()["agreement"]["distinct"] is True


def test_the_cross_start_finds_the_better_optimum(two_optima):
    c = compare(two_optima, 0.1, "MP", {"alpha": 1e-2}, cross_start=True)
    plain = compare(two_optima, 0.1, "MP", {"alpha": 1e-2})
    assert c.agreement["distinct"] is False and c.agreement["cross_start"] == {"direct": True, "indirect": False}
    assert c.direct.cost < plain.direct.cost and c.direct.cost == pytest.approx(plain.indirect.cost, abs=1e-8)
    # the API's way to the same: the direct method started from the indirect solution
    again = ocpstab.solve(two_optima, 0.1, "MP", {"alpha": 1e-2}, method="direct", guess=plain.indirect)
    assert again.cost == pytest.approx(plain.indirect.cost, abs=1e-8)


def test_compare_cli_says_so_and_offers_the_cross_start(capsys):
    status = main(["compare", "pendulum-bounded", "--tau", "MP", "--alpha", "1e-2", "--dt", "0.1"])
    out = capsys.readouterr().out
    assert status == 0
    note = [ln for ln in out.splitlines() if ln.startswith("note: ")]
    assert len(note) == 1 and "the indirect cost 0.4508080537 is lower" in note[0] and "--cross-start" in note[0]
    assert main(["compare", "pendulum-bounded", "--tau", "MP", "--alpha", "1e-2", "--dt", "0.1", "--cross-start"]) == 0
    assert "note: " not in capsys.readouterr().out


def test_one_solution_is_one_solution():
    c = compare(load_model("jellyfish"), 0.1, "MP", {"alpha": 1e-2})
    assert c.agreement["distinct"] is False and c.agreement["better"] is None
    c = compare(load_model("jellyfish"), 0.1, "iE", {"alpha": 1e-2})
    assert c.agreement["distinct"] is None and c.agreement["message"].startswith("not judged")


# ---------------------------------------------------------------------- smaller truths
def test_indirect_bound_multipliers_are_exact_zeros_on_free_controls():
    r = ocpstab.solve(load_model("jellyfish-bounded"), 0.1, "MP", {"alpha": 1e-3, "u_max": 30.0})
    assert r.success and np.any(r.active != 0) and np.any(r.active == 0)
    assert np.all(r.bound_multipliers[r.active == 0] == 0.0)
    assert np.all(r.bound_multipliers[r.active > 0] > 0) and np.all(r.bound_multipliers[r.active < 0] < 0)


def test_a_state_dependent_bound_is_named_as_such():
    import casadi as ca

    v, u, alpha = ca.SX.sym("v"), ca.SX.sym("u"), ca.SX.sym("alpha")
    with pytest.raises(ModelError, match=r"depends on the state\(s\) \['v'\]: control bounds may depend only on"):
        ocpstab.Problem.define(
            name="m", states=v, controls=u, parameters=[(alpha, 1e-2)], dynamics=u - v,
            running_cost=v**2 + alpha * u**2, initial_state=1.0, horizon=1.0, control_bounds={"u": (-v, 1.0)},
        )  # fmt: skip


def test_the_direct_method_does_not_take_a_costate_tableau_silently(capsys):
    point = ["--alpha", "1e-2", "--dt", "0.1"]
    assert main(["solve", "jellyfish", "--method", "direct", "--scheme", "radau2", "--costate", "radau2", *point]) == 0
    err = capsys.readouterr().err
    assert "`--costate radau2` does not apply to --method direct" in err and "solved as radau2/adjoint" in err
    assert main(["solve", "jellyfish", "--method", "direct", "--scheme", "radau2", "--costate", "adjoint", *point]) == 0
    assert main(["solve", "jellyfish", "--method", "direct", "--scheme", "gauss2", "--costate", "gauss2", *point]) == 0
    assert "does not apply" not in capsys.readouterr().err  # Gauss is its own adjoint: that is the pairing
    assert (
        main(["solve", "jellyfish", "--method", "direct", "--scheme", "radau2", "--costate", "lobatto-iiib2", *point])
        == 2
    )


def test_the_solver_status_is_what_decided_success():
    r = ocpstab.solve(load_model("jellyfish"), 0.1, "MP", {"alpha": 1e-2})
    assert r.success
    assert r.message.startswith(f"newton: {r.stats['outcome']}.")
    assert r.stats["outcome"].startswith("solved (1 Newton step") and r.stats["decided_by"] == "residual check"
    assert r.stats["solver_status"] == "max_iteration_reached"  # the solver's own word, beside what decided
    bounded = ocpstab.solve(load_model("jellyfish-bounded"), 0.1, "MP", {"alpha": 1e-2})
    assert bounded.stats["decided_by"] == "solver" and bounded.stats["outcome"] == bounded.stats["solver_status"]


def test_sizes_are_printed_in_gib(monkeypatch):
    monkeypatch.setenv("OCPSTAB_MEMORY_CAP", "1K")
    with pytest.raises(InputError, match=r"GiB of memory, above the cap of 9.54e-07 GiB") as info:
        ocpstab.solve(load_model("jellyfish"), 0.1, "MP", {"alpha": 1e-2})
    assert " GB" not in str(info.value)


def test_a_parameter_given_as_a_model_option_points_to_set(capsys):
    assert main(["solve", "heat:kappa=2", "--tau", "MP", "--alpha", "1e-2", "--dt", "0.1"]) == 2
    assert "--set kappa=2" in capsys.readouterr().err
    with pytest.raises(ModelError, match=r"params=\{'kappa': 2\}"):
        load_model("heat:kappa=2")


def test_command_line_messages_use_the_command_line_spelling(tmp_path, capsys):
    grid = ["--alpha", "1e-2:1e-1:2", "--dt", "0.5:1:2", "--out", str(tmp_path)]
    assert main(["phase", "jellyfish", *grid, "--quiet"]) == 0
    assert main(["phase", "jellyfish", *grid]) == 2
    err = capsys.readouterr().err
    assert "--resume" in err and "resume=True" not in err and "(--resume)" not in err
    assert main(["solve", "jellyfish", "--scheme", "trapezoidal-nodes", "--alpha", "1e-2", "--dt", "0.5"]) == 2
    err = capsys.readouterr().err
    assert "--method direct" in err and "method='direct'" not in err and "`--scheme`" in err
    assert main(["phase", "jellyfish", "--scheme", "trapezoidal-nodes", *grid[:4], "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "--method direct" in err and "methods=" not in err and "(--scheme)" not in err
    # the API keeps the Python spelling
    with pytest.raises(InputError, match=r"resume=True"):
        run_sweep(load_model("jellyfish"), alpha=(1e-2, 1e-1, 2), dt=(0.5, 1.0, 2), out=tmp_path, jobs=1)


def test_a_sweep_resumes_its_own_points_of_unknown_theory(tmp_path):
    grid = {"alpha": (1e-2, 1e-1, 2), "dt": (0.2, 0.4, 2), "out": tmp_path, "jobs": 1}
    problem = load_model("pendulum")  # nonlinear, node controls: no theory at its points
    first = run_sweep(problem, methods=("direct",), taus=("trapezoidal-nodes",), **grid)
    assert {r["theory_class"] for r in first.records} == {"unknown"}
    again = run_sweep(problem, methods=("direct",), taus=("trapezoidal-nodes",), resume=True, **grid)
    assert [r["theory_class"] for r in again.records] == [r["theory_class"] for r in first.records]


@pytest.mark.parametrize("sets", [{"vt": -20.0}, {"vo": 30.0}])
def test_jellyfish_bounded_closed_form_of_an_arc_at_minus_u_max(sets):
    """The closed form with the arc at −u_max: its optimality system, and fine-grid solves converging to it."""
    from ocpstab.models.jellyfish_bounded import saturated_arc

    problem = load_model("jellyfish-bounded")
    values = problem.values({"alpha": 1e-2, **sets})
    ts, side = saturated_arc(values)
    assert side == -1.0 and 0.0 < ts < 1.0
    t = np.linspace(0, 10, 400001)
    e = problem.exact(t, values)
    v, lam, u = e["x"][:, 0], e["lam"][:, 0], e["u"][:, 0]
    keep, h = np.abs(t - ts) > 1e-3, t[1] - t[0]
    dv, dl = np.gradient(v, h), np.gradient(lam, h)
    assert np.abs(dv - (-v + u - 1.0))[keep][2:-2].max() < 1e-5  # m v' = −b v + u − m a
    assert np.abs(dl - (-(v - values["vt"]) + lam))[keep][2:-2].max() < 1e-5  # λ' = −(v − v_t) + (b/m) λ
    assert np.abs(u - np.clip(-lam / 1e-2, -50, 50)).max() < 1e-9  # u minimises H over the box
    assert lam[-1] == pytest.approx(0.0, abs=1e-12) and v[0] == values["vo"] and u[0] == -50.0
    far = []
    Ns = np.array([200, 400, 800, 1600])
    for N in Ns:  # MP: the state error is O(Δt²) away from the switch
        r = ocpstab.solve(problem, 10 / N, "MP", values, method="direct")
        assert r.success and "exact_error" not in r.closed_form, r.closed_form
        far.append(np.abs(r.x - problem.exact(r.t, values)["x"])[:, 0][np.abs(r.t - ts) > 0.5].max())
    assert abs(float(np.polyfit(np.log(10 / Ns), np.log(far), 1)[0]) - 2) < 0.1
