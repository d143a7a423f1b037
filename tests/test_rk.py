"""Runge–Kutta schemes both ways through the one pipeline, checked against independent references.

- The direct transcription with tableau A is the indirect partitioned scheme (A, adjoint(A)) (Hager): the two
  codes (an NLP solved by Ipopt, the discrete Euler–Lagrange equations solved by Newton) give the same nodal x,
  λ, stage controls and stage costates, for every preset, a user's tableau, and the nonlinear pendulum.  The
  direct solution, with the stage costates of the multiplier map, is put into the residual of the indirect
  equations of the pair.
- Orders at the nodes against the jellyfish's closed form, by regression slope.
- Transfer-matrix eigenvalues of the same-tableau indirect scheme on the jellyfish against R(±γΔt), R the
  stability function of `ocpstab.tableau`; and the dichotomy check of every solve against the theory's
  γΔt where the dichotomy is lost.
"""

from __future__ import annotations

import numpy as np
import pytest

import ocpstab
from ocpstab import RKScheme, Scheme
from ocpstab.errors import InputError
from ocpstab.linear.linearise import linearised_transfer_matrices
from ocpstab.models import jellyfish, jellyfish_bounded, pendulum
from ocpstab.models.jellyfish import gamma, jellyfish_exact
from ocpstab.scheme import RK_SCHEME_NAMES, as_scheme
from ocpstab.tableau import PRESETS, ButcherTableau, dichotomy_loss_gamma_dt, stability_function, tau_tableau

#: Classical RK4, a user's tableau (explicit, positive weights).
RK4 = ButcherTableau(
    [[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1, 0]], [1 / 6, 1 / 3, 1 / 3, 1 / 6], [0, 0.5, 0.5, 1], "rk4"
)
#: A two-stage SDIRK tableau with γ = 1 − 1/√2 (L-stable, order 2), another user's tableau.
_G = 1 - 1 / np.sqrt(2)
SDIRK2 = ButcherTableau([[_G, 0], [1 - _G, _G]], [1 - _G, _G], [_G, 1.0], "sdirk2")

SCHEMES = [*PRESETS.values(), RK4, SDIRK2]


@pytest.fixture(scope="module")
def jelly():
    return jellyfish()


def _local(result):
    """The indirect local blocks [X, Λ, U] of an s-stage result, (N, s (2nx + nu))."""
    N = result.N
    return np.hstack([result.stages["x"].reshape(N, -1), result.stages["lam"].reshape(N, -1), result.u.reshape(N, -1)])


# ---------------------------------------------------------------------- direct = the indirect adjoint pair
@pytest.mark.parametrize("tableau", SCHEMES, ids=lambda t: t.name)
def test_direct_is_the_indirect_adjoint_pair(jelly, tableau):
    scheme = RKScheme(tableau)
    d = ocpstab.solve(jelly, 0.1, scheme, {"alpha": 1e-2}, method="direct")
    i = ocpstab.solve(jelly, 0.1, scheme.direct_pairing(), {"alpha": 1e-2})
    assert d.success and i.success, (d.message, i.message)
    assert d.pairing == scheme.direct_pairing() == i.scheme
    assert d.u.shape == (d.N * tableau.stages, 1) and d.multipliers.shape == (d.N * tableau.stages, 1)
    for key in ("x", "lam", "u"):
        assert np.abs(getattr(d, key) - getattr(i, key)).max() <= 1e-8, key
    # the stage costates of the multiplier map are the pair's stage unknowns Λ
    assert np.abs(d.multipliers - i.stages["lam"]).max() <= 1e-8
    assert np.abs(d.stages["x"] - i.stages["x"]).max() <= 1e-8
    assert np.array_equal(d.t_multipliers, i.stages["t_lam"])
    # and the direct solution solves the pair's discrete Euler–Lagrange equations
    tr = ocpstab.transcribe(jelly, d.N, "indirect", scheme=i.scheme)
    w = tr.pack(d.x, d.lam, _local(d))
    assert np.abs(np.asarray(tr.residual(w, tr.parameters(d.dt, i.scheme, d.params)))).max() <= 1e-9


@pytest.mark.parametrize("name", ["gauss2", "radau2", "lobatto3"])
def test_direct_is_the_adjoint_pair_on_the_nonlinear_pendulum(name):
    pend = pendulum()
    scheme = as_scheme(name)
    d = ocpstab.solve(pend, 0.2, scheme, {"alpha": 1e-2}, method="direct")
    i = ocpstab.solve(pend, 0.2, scheme.direct_pairing(), {"alpha": 1e-2}, guess=d)
    assert d.success and i.success, (d.message, i.message)
    for key in ("x", "lam", "u"):
        assert np.abs(getattr(d, key) - getattr(i, key)).max() <= 1e-8, key
    assert np.abs(d.multipliers - i.stages["lam"]).max() <= 1e-8
    # the same-tableau indirect scheme is another scheme: for Radau IIA it differs at this Δt
    if name == "radau2":
        same = ocpstab.solve(pend, 0.2, scheme, {"alpha": 1e-2}, guess=d)
        assert same.success and np.abs(same.lam - d.lam).max() > 1e-4


def test_the_stage_costate_map_is_not_its_transpose(jelly):
    """Λ_i = μ + Σ_j (a_ji/b_i) ξ_j; the transposed map (a_ij) fails the pair's equations (Radau IIA, A ≠ Aᵀ-scaled)."""
    from ocpstab._step import RKStep

    scheme = as_scheme("radau2")
    d = ocpstab.solve(jelly, 0.1, scheme, {"alpha": 1e-2}, method="direct")
    P = ocpstab.transcribe(jelly, d.N, "direct", scheme=scheme).parameters(d.dt, scheme, d.params)
    A, b = scheme.tableau.A, scheme.tableau.b
    # recover ξ from Λ (A is invertible for Radau IIA): b_i (Λ_i − μ) = Σ_j a_ji ξ_j
    lam_stage = d.multipliers.reshape(d.N, 2, 1)
    mu = d.lam[1:, None, :]
    xi = np.linalg.solve(A.T, (b[:, None] * (lam_stage - mu)).transpose(1, 0, 2).reshape(2, -1)).reshape(2, d.N, 1)
    mult = np.hstack([xi.transpose(1, 0, 2).reshape(d.N, -1), d.lam[1:]])
    step = RKStep(2)
    assert np.allclose(step.stage_costates(jelly, P, mult), d.multipliers, atol=1e-13)
    # the nodal costates: λ_{n−1} = μ_n + Σ_i ξ_{n,i}
    assert np.abs(d.lam[:-1] - (d.lam[1:] + xi.sum(axis=0))).max() <= 1e-10
    wrong = mu + np.einsum("ij,jnk->nik", A / b[:, None], xi)
    assert np.abs(wrong.reshape(-1, 1) - d.multipliers).max() > 1e-3


def test_a_tau_tableau_is_the_tau_scheme(jelly):
    for tau in (0.0, 0.3, 0.5, 1.0):
        for method in ("indirect", "direct"):
            rk = ocpstab.solve(jelly, 0.1, RKScheme(tau_tableau(tau)), {"alpha": 1e-2}, method=method)
            ref = ocpstab.solve(jelly, 0.1, Scheme(tau), {"alpha": 1e-2}, method=method)
            assert rk.success and ref.success
            for key in ("x", "u", "lam", "t_u"):
                assert np.abs(getattr(rk, key) - getattr(ref, key)).max() <= 1e-10, (tau, method, key)
            assert abs(rk.cost - ref.cost) <= 1e-9 * abs(ref.cost)
            if method == "direct":
                assert np.abs(rk.multipliers - ref.multipliers).max() <= 1e-10
                assert np.abs(rk.t_multipliers - ref.t_multipliers).max() <= 1e-12


# ---------------------------------------------------------------------- orders
#: (preset, expected order at the nodes, numbers of steps on [0, 2]): the errors stay above 1e-11.
ORDERS = [
    ("gauss1", 2, (16, 32, 64, 128)),
    ("gauss2", 4, (8, 16, 32, 64)),
    ("gauss3", 6, (4, 8, 16, 32)),
    ("radau1", 1, (64, 128, 256, 512)),
    ("radau2", 3, (8, 16, 32, 64)),
    ("radau3", 5, (4, 8, 16, 32)),
    ("lobatto2", 2, (16, 32, 64, 128)),
    ("lobatto3", 4, (8, 16, 32, 64)),
]


def _slope(h, e):
    return float(np.polyfit(np.log(h), np.log(e), 1)[0])


def nodal_orders(problem, name, method, Ns, values):
    """Regression slopes of the max errors of x, λ at the nodes and u at the stage times, and the errors."""
    errors = {"x": [], "lam": [], "u": []}
    T = values["T"]
    for N in Ns:
        r = ocpstab.solve(problem, T / N, name, values, method=method)
        assert r.success, r.message
        exact = jellyfish_exact(r.t, r.params)
        errors["x"].append(np.abs(r.x - exact["x"]).max())
        errors["lam"].append(np.abs(r.lam - exact["lam"]).max())
        errors["u"].append(np.abs(r.u - jellyfish_exact(r.t_u, r.params)["u"]).max())
    h = T / np.asarray(Ns, dtype=float)
    return {k: _slope(h, np.asarray(v)) for k, v in errors.items()}, errors


@pytest.mark.parametrize("method", ["indirect", "direct"])
@pytest.mark.parametrize(("name", "order", "Ns"), ORDERS, ids=[o[0] for o in ORDERS])
def test_orders_at_the_nodes(jelly, name, order, Ns, method):
    slopes, errors = nodal_orders(jelly, name, method, Ns, {"alpha": 0.5, "T": 2.0})
    assert min(errors["x"][-1], errors["lam"][-1]) > 1e-11  # above round-off: the slope is the scheme's
    assert abs(slopes["x"] - order) <= 0.15, slopes
    assert abs(slopes["lam"] - order) <= 0.15, slopes
    assert slopes["u"] >= 0.9  # the stage controls converge too (their orders are reported, not asserted)


# ---------------------------------------------------------------------- transfer matrices and the dichotomy
@pytest.mark.parametrize("name", list(PRESETS))
@pytest.mark.parametrize("dt", [0.05, 0.2, 0.5])
def test_same_tableau_transfer_eigenvalues_are_the_stability_function(jelly, name, dt):
    alpha = 1e-2
    R = stability_function(PRESETS[name])
    g = gamma(alpha)
    expected = np.sort(np.array([R(g * dt), R(-g * dt)]))
    M = ocpstab.transfer_matrix(jelly, dt, name, {"alpha": alpha}).M
    got = np.sort(np.linalg.eigvals(M).real)
    assert np.abs(np.linalg.eigvals(M).imag).max() == 0.0
    assert np.allclose(got, expected, rtol=1e-10, atol=0.0)


@pytest.mark.parametrize("name", ["gauss2", "radau2", "lobatto3"])
def test_the_linearised_steps_of_a_solution_have_the_same_eigenvalues(jelly, name):
    """The linearisation around a solve eliminates each step's stages from the solution's window."""
    r = ocpstab.solve(jelly, 0.2, name, {"alpha": 1e-2})
    M, _, singular = linearised_transfer_matrices(jelly, r)
    R = stability_function(as_scheme(name).tableau)
    g = gamma(1e-2)
    expected = np.sort([R(g * 0.2), R(-g * 0.2)])
    assert not singular.any()
    assert np.allclose(np.sort(np.linalg.eigvals(M).real, axis=1), expected, rtol=1e-10)


@pytest.mark.parametrize("name", ["radau1", "radau2", "radau3"])
def test_the_dichotomy_check_of_every_solve_follows_the_theory(jelly, name):
    """Radau IIA loses the dichotomy beyond γΔt = 2, 6, 11.84 (docs/theory-rk.md): the solve says so."""
    limit = dichotomy_loss_gamma_dt(PRESETS[name])
    g = gamma(1e-2)
    for factor, lost in ((0.9, False), (1.1, True)):
        N = round(10.0 * g / (factor * limit))
        r = ocpstab.solve(jelly, 10.0 / N, name, {"alpha": 1e-2})
        assert (g * r.dt > limit) == lost
        assert r.status.value == ("dichotomy_lost" if lost else "success"), r.message


def test_gauss_and_the_direct_transcription_keep_the_dichotomy(jelly):
    for name, method in (("gauss2", "indirect"), ("radau1", "direct"), ("radau2", "direct")):
        r = ocpstab.solve(jelly, 1.0, name, {"alpha": 1e-2}, method=method)  # γΔt ≈ 10
        assert r.status.value == "success", (name, method, r.message)


# ---------------------------------------------------------------------- bounds, builds, results
@pytest.mark.parametrize("name", ["gauss2", "radau2", "lobatto3"])
def test_control_bounds_with_stages(name):
    """The box on every stage control: direct (Ipopt bounds) is the indirect pair (projection form)."""
    problem = jellyfish_bounded()
    scheme = as_scheme(name)
    d = ocpstab.solve(problem, 0.1, scheme, {"alpha": 1e-2}, method="direct")
    i = ocpstab.solve(problem, 0.1, scheme.direct_pairing(), {"alpha": 1e-2}, guess=d)
    assert d.success and i.success, (d.message, i.message)
    lower, upper = d.control_bounds
    assert np.all(d.u >= lower - 1e-9) and np.all(d.u <= upper + 1e-9)
    assert np.any(d.active != 0) and d.active.shape == d.u.shape
    assert np.array_equal(d.active, i.active)
    for key in ("x", "lam", "u", "bound_multipliers"):
        assert np.abs(getattr(d, key) - getattr(i, key)).max() <= 1e-6, key


def test_one_build_serves_every_tableau_with_as_many_stages(jelly):
    N = 37
    first = ocpstab.solve(jelly, 10.0 / N, "radau2", {"alpha": 1e-2})
    for name in ("gauss2", "lobatto-iiib2", RKScheme("radau2", "adjoint"), RKScheme(SDIRK2)):
        again = ocpstab.solve(jelly, 10.0 / N, name, {"alpha": 1e-2})
        assert again.success and again.build_s == 0.0 and again.stats["build_cached"]
    assert first.success
    assert ocpstab.solve(jelly, 10.0 / N, "gauss3", {"alpha": 1e-2}).build_s > 0.0  # three stages: another build


def test_a_result_with_stages_round_trips_through_json(jelly):
    r = ocpstab.solve(jelly, 0.5, "radau2", {"alpha": 1e-2}, method="direct")
    data = r.to_dict()
    assert data["scheme"] == "radau2" and data["tau"] is None
    assert data["tableau"]["name"] == "radau2" and np.allclose(data["tableau"]["A"], PRESETS["radau2"].A, atol=0)
    assert data["pairing"]["name"] == "radau2/adjoint"
    assert data["pairing"]["tableau"]["costate"]["b"] == PRESETS["radau2"].b.tolist()
    back = ocpstab.Result.from_json(r.to_json())
    assert back.scheme == r.scheme and back.pairing == r.pairing
    for key in ("t", "x", "u", "t_u", "lam", "multipliers", "t_multipliers"):
        assert np.array_equal(getattr(back, key), getattr(r, key)), key
    assert all(np.array_equal(back.stages[k], r.stages[k]) for k in r.stages)
    # the stage controls live at t_{n-1} + c_i dt
    assert np.allclose(r.t_u, (r.t[:-1, None] + PRESETS["radau2"].c[None, :] * r.dt).ravel(), rtol=0, atol=1e-15)


def test_a_guess_of_another_scheme_is_interpolated_to_the_stage_times(jelly):
    tau = ocpstab.solve(jelly, 0.1, "MP", {"alpha": 1e-2})
    r = ocpstab.solve(jelly, 0.1, "gauss3", {"alpha": 1e-2}, guess=tau)
    back = ocpstab.solve(jelly, 0.1, "MP", {"alpha": 1e-2}, guess=r)
    assert r.success and back.success
    assert np.abs(back.x - tau.x).max() <= 1e-10


# ---------------------------------------------------------------------- bad input
def test_scheme_names_and_costates_are_checked():
    assert set(RK_SCHEME_NAMES) >= {"gauss1", "gauss3", "radau3", "lobatto2", "lobatto3", "trapezoidal"}
    assert as_scheme("hermite-simpson") == RKScheme("lobatto3")
    assert as_scheme("trapezoidal").tableau == PRESETS["lobatto2"]
    assert as_scheme("MP") == Scheme(0.5) and as_scheme(0.25) == Scheme(0.25)
    assert as_scheme("radau2/adjoint") == as_scheme("radau2").direct_pairing()
    assert RKScheme("gauss2", "adjoint") == RKScheme("gauss2")  # Gauss is its own adjoint
    assert RKScheme("lobatto3", "lobatto-iiib3").name == "lobatto3/adjoint"
    with pytest.raises(InputError, match="gauss1, gauss2"):
        as_scheme("gauss7")
    with pytest.raises(InputError, match="stages"):
        RKScheme("gauss2", "radau3")
    with pytest.raises(InputError, match="weights b"):
        RKScheme("gauss2", "radau2")
    with pytest.raises(InputError, match="`costate`"):
        RKScheme("gauss2", "no-such-tableau")
    with pytest.raises(InputError, match="`tableau`"):
        RKScheme(3)


def test_the_direct_method_refuses_a_costate_tableau_it_does_not_pair_with(jelly):
    lobatto_iiic3 = ButcherTableau(
        [[1 / 6, -1 / 3, 1 / 6], [1 / 6, 5 / 12, -1 / 12], [1 / 6, 2 / 3, 1 / 6]], [1 / 6, 2 / 3, 1 / 6], [0, 0.5, 1]
    )
    with pytest.raises(InputError, match="adjoint"):
        ocpstab.solve(jelly, 0.1, RKScheme("lobatto3", lobatto_iiic3), method="direct")
    same = ocpstab.solve(jelly, 0.1, RKScheme("lobatto3", "lobatto3"), method="direct")  # the state tableau
    assert same.success and same.scheme == RKScheme("lobatto3")
    ok = ocpstab.solve(jelly, 0.1, RKScheme("lobatto3", "adjoint"), method="direct")
    assert ok.success and ok.scheme == RKScheme("lobatto3")


def test_a_method_for_tau_schemes_refuses_stages(jelly):
    from ocpstab.methods import Method

    class TauOnly(Method):
        name = "tau_only"

    with pytest.raises(InputError, match="τ-schemes only"):
        ocpstab.solve(jelly, 0.1, "gauss2", method=TauOnly())


# ---------------------------------------------------------------------- the transcriptions themselves
@pytest.mark.parametrize("name", ["gauss2", "radau3", "lobatto3"])
def test_transcribe_with_a_scheme_is_the_build_the_solve_uses(jelly, name):
    s, N, values = PRESETS[name].stages, 40, {**jelly.defaults, "alpha": 1e-2}
    dt = values["T"] / N
    ind = ocpstab.transcribe_indirect(jelly, N, scheme=name)
    assert ind.layout.n_local == s * (2 * jelly.nx + jelly.nu)
    assert ocpstab.transcribe(jelly, N, "indirect", name) is ind
    r = ocpstab.solve(jelly, dt, name, values)
    assert r.success and r.stats["build_cached"]
    # the solve's nodes and stages, packed into the transcription's unknowns, satisfy its residual
    local = np.hstack([r.stages["x"].reshape(N, -1), r.stages["lam"].reshape(N, -1), r.u.reshape(N, -1)])
    w = ind.pack(r.x, r.lam, local)
    P = ind.parameters(dt, name, values)
    assert np.abs(np.asarray(ind.residual(w, P))).max() <= 1e-10
    x, lam, u = ind.unpack(w)
    assert np.array_equal(x, r.x) and np.array_equal(lam, r.lam) and np.array_equal(u, r.u)

    dire = ocpstab.transcribe_direct(jelly, N, scheme=name)
    assert dire.layout.n_local == s * (jelly.nx + jelly.nu)
    assert ocpstab.transcribe(jelly, N, "direct", name) is dire
    d = ocpstab.solve(jelly, dt, name, values, method="direct")
    assert d.success and d.stats["build_cached"]
    # the same discrete optimum: direct RK(A) is the indirect pair (A, adjoint of A); for Gauss the same tableau
    if name == "gauss2":
        assert np.abs(d.x - r.x).max() <= 1e-10


def test_transcribe_refuses_an_unknown_scheme(jelly):
    with pytest.raises(InputError, match="gauss2"):
        ocpstab.transcribe_indirect(jelly, 10, scheme="gauss9")


@pytest.mark.parametrize("name", ["radau2", "gauss3", "lobatto3"])
@pytest.mark.parametrize("dt", [0.02, 0.05, 0.1, 0.2])
def test_the_step_eigenvalues_at_the_direct_pole_keep_one_inside_and_one_outside(jelly, name, dt):
    """Exactly at the direct onset the step has a pole: μ → ∞ and 1/μ → 0, round-off of either map's norm."""
    from ocpstab.linear.linearise import point_spectra
    from ocpstab.tableau import direct_alpha_threshold

    alpha = direct_alpha_threshold(PRESETS[name], dt)
    scheme = as_scheme(name).direct_pairing()
    for a in (alpha, alpha * (1 + 1e-12), alpha * (1 - 1e-12)):
        mu = np.abs(point_spectra(jelly, dt, scheme, jelly.values({"alpha": a}))[0])
        assert mu[0] > 1e12 and mu[1] < 1e-12, (a, mu)  # the closed form's pair, |μ| ≈ 2.6e13 next to the pole
    r = ocpstab.solve(jelly, dt, name, {"alpha": alpha}, method="direct")
    assert r.success, r.message
