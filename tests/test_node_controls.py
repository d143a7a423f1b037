"""Controls at the nodes: trapezoidal and Hermite–Simpson with the node controls shared by two steps.

- The direct solve against a hand-assembled numpy KKT solve of the same discrete problem (the classic
  trapezoidal form and the separated Hermite–Simpson form, written without ocpstab's stage unknowns).
- The discrete adjoint: the multipliers' costates satisfy the (A, Ā) stage equations and, at a node, the
  control minimises H at the b-weighted mean of the two stage costates there — not at the nodal λ.
- Orders against the closed form, for both variants and the stage controls.
- The KKT pencil of the jellyfish (ocpstab.tableau.node_control_*) against scipy's QZ, the stage-control
  theory and, for the trapezoid, the closed form R(±γΔt); the onset against `ocpstab.observed_onset`.
- Bad input, in Python and on the command line.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sl

import ocpstab
from ocpstab import RKScheme
from ocpstab.errors import InputError
from ocpstab.models import jellyfish, load_model
from ocpstab.models.jellyfish import jellyfish_exact
from ocpstab.scheme import as_scheme, scheme_from_dict
from ocpstab.tableau import (
    PRESETS,
    adjoint_tableau,
    direct_alpha_threshold,
    direct_eigenvalues,
    node_control_alpha_threshold,
    node_control_eigenvalues,
    node_control_oscillates,
    node_control_pencil,
)

from .helpers import loglog_slope

ROOT = Path(__file__).resolve().parents[1]
VALUES = {"m": 1.0, "b": 1.0, "a": 1.0, "vo": 0.0, "vt": 20.0, "T": 2.0}
SCHEMES = ("trapezoidal", "hermite-simpson")


@pytest.fixture(scope="module")
def jelly():
    return jellyfish()


def _nodes(name: str) -> RKScheme:
    return RKScheme(name, controls="nodes")


# ---------------------------------------------------------------------- the hand-assembled KKT solve
def _hand_kkt(name: str, N: int, alpha: float, fixed: dict | None = None):
    """x (N+1), node u (N+1), midpoint u (N, Hermite–Simpson), cost, λ_0 of the QP by one numpy solve.

    Unknowns [x_0 … x_N, u_0 … u_N (, X_c1 … X_cN, u_c1 … u_cN)]; f = −(b/m)x + u/m − a,
    L = ½(x − v_t)² + ½αu²; trapezoid x_n = x_{n−1} + h/2 (f_{n−1} + f_n), cost h/2 (L_{n−1} + L_n);
    Hermite–Simpson X_c = x_{n−1} + h(5/24 f_{n−1} + 1/3 f_c − 1/24 f_n), x_n = x_{n−1} + h/6 (f_{n−1} + 4 f_c + f_n),
    cost h/6 (L_{n−1} + 4 L_c + L_n).  KKT of min ½wᵀHw + gᵀw s.t. Cw = d: [H Cᵀ; C 0][w; ν] = [−g; d].
    `fixed` holds controls at given values, {("u" | "uc", n): value}; the multipliers of those rows are
    returned too, in Ipopt's sign (∇J + Cᵀν + λ = 0: λ > 0 holds a control down).
    """
    m, b, a, vo, vt, T = (VALUES[k] for k in ("m", "b", "a", "vo", "vt", "T"))
    h = T / N
    hs = name == "hermite-simpson"
    nw = 2 * (N + 1) + (2 * N if hs else 0)
    ix = np.arange(N + 1)
    iu = N + 1 + np.arange(N + 1)
    ixc = 2 * (N + 1) + np.arange(N)
    iuc = 2 * (N + 1) + N + np.arange(N)
    H, g = np.zeros((nw, nw)), np.zeros(nw)

    def cost(xi, ui, weight):  # weight · (½(x − vt)² + ½αu²)
        H[xi, xi] += weight
        g[xi] -= weight * vt
        H[ui, ui] += weight * alpha

    rows, d = [], []

    def f_row(row, xi, ui, coef):  # row += coef · f(x, u) (its constant part goes to d)
        row[xi] += -coef * b / m
        row[ui] += coef / m
        return coef * a  # the constant coef · (−a), moved to the right-hand side

    r0 = np.zeros(nw)
    r0[0] = 1.0
    rows.append(r0)
    d.append(vo)
    for n in range(1, N + 1):
        weights = (h / 6, 4 * h / 6, h / 6) if hs else (h / 2, h / 2)
        cost(ix[n - 1], iu[n - 1], weights[0])
        cost(ix[n], iu[n], weights[-1])
        if hs:
            cost(ixc[n - 1], iuc[n - 1], weights[1])
            row = np.zeros(nw)  # X_c − x_{n−1} − h(5/24 f_{n−1} + 1/3 f_c − 1/24 f_n) = 0
            row[ixc[n - 1]] += 1.0
            row[ix[n - 1]] -= 1.0
            rhs = f_row(row, ix[n - 1], iu[n - 1], -5 * h / 24)
            rhs += f_row(row, ixc[n - 1], iuc[n - 1], -h / 3)
            rhs += f_row(row, ix[n], iu[n], h / 24)
            rows.append(row)
            d.append(rhs)
        row = np.zeros(nw)  # x_n − x_{n−1} − h Σ b f = 0
        row[ix[n]] += 1.0
        row[ix[n - 1]] -= 1.0
        rhs = f_row(row, ix[n - 1], iu[n - 1], -weights[0])
        rhs += f_row(row, ix[n], iu[n], -weights[-1])
        if hs:
            rhs += f_row(row, ixc[n - 1], iuc[n - 1], -weights[1])
        rows.append(row)
        d.append(rhs)
    held = sorted((fixed or {}).items())
    for (kind, n), value in held:
        row = np.zeros(nw)
        row[(iu if kind == "u" else iuc)[n]] = 1.0
        rows.append(row)
        d.append(value)
    C, d = np.array(rows), np.array(d)
    K = np.block([[H, C.T], [C, np.zeros((C.shape[0], C.shape[0]))]])
    sol = np.linalg.solve(K, np.concatenate([-g, d]))
    w, nu = sol[:nw], sol[nw:]
    J = 0.5 * w @ H @ w + g @ w
    # the constant ½vt² per unit weight: Σ weights = T
    J += 0.5 * vt * vt * T
    if fixed is not None:
        return (
            w[ix],
            w[iu],
            (w[iuc] if hs else None),
            J,
            -nu[0],
            dict(zip([k for k, _ in held], nu[len(nu) - len(held) :])),
        )
    return w[ix], w[iu], (w[iuc] if hs else None), J, -nu[0]


@pytest.mark.parametrize("alpha", [0.5, 1e-2, 1e-3])
@pytest.mark.parametrize("name", SCHEMES)
def test_direct_solve_is_the_hand_assembled_kkt_solve(jelly, name, alpha):
    N = 20
    r = ocpstab.solve(jelly, VALUES["T"] / N, _nodes(name), {**VALUES, "alpha": alpha}, method="direct")
    assert r.success, r.message
    x, u, uc, J, lam0 = _hand_kkt(name, N, alpha)
    s = r.scheme.stages
    U = r.u.reshape(N, s)
    assert np.allclose(r.x[:, 0], x, rtol=0, atol=1e-8 * max(1, np.abs(x).max()))
    assert np.allclose(U[:, 0], u[:-1], rtol=0, atol=1e-8 * max(1, np.abs(u).max()))  # u_{n−1} starts step n
    assert np.allclose(U[:, -1], u[1:], rtol=0, atol=1e-8 * max(1, np.abs(u).max()))  # u_n ends it
    if uc is not None:
        assert np.allclose(U[:, 1], uc, rtol=0, atol=1e-8 * max(1, np.abs(uc).max()))
    assert r.cost == pytest.approx(J, rel=1e-9)
    assert r.lam[0, 0] == pytest.approx(lam0, rel=1e-7, abs=1e-9)  # λ_0 = ∂J*/∂v_o in both forms


def test_stage_controls_are_another_discrete_problem(jelly):
    """Same tableau, same step: the stage-control solve is not the node-control one (two controls per node)."""
    point = {**VALUES, "alpha": 1e-2}
    nodes = ocpstab.solve(jelly, 0.1, _nodes("trapezoidal"), point, method="direct")
    stages = ocpstab.solve(jelly, 0.1, "trapezoidal", point, method="direct")
    U_nodes, U_stages = nodes.u.reshape(-1, 2), stages.u.reshape(-1, 2)
    assert np.array_equal(U_nodes[:-1, 1], U_nodes[1:, 0])  # one control per node
    assert np.abs(U_stages[:-1, 1] - U_stages[1:, 0]).max() > 1e-2  # two, O(Δt) apart
    assert np.abs(nodes.x - stages.x).max() > 1e-4
    assert nodes.cost < stages.cost or nodes.cost > stages.cost


# ---------------------------------------------------------------------- the discrete adjoint
def _grad_u(u, lam, alpha, m=1.0):
    return alpha * u + lam / m  # ∇ᵤH of the jellyfish


def _grad_x(x, lam, b=1.0, m=1.0, vt=20.0):
    return (x - vt) - (b / m) * lam  # ∇ₓH


@pytest.mark.parametrize("name", SCHEMES)
def test_the_discrete_adjoint_of_node_controls(jelly, name):
    alpha, N = 1e-2, 20
    r = ocpstab.solve(jelly, VALUES["T"] / N, _nodes(name), {**VALUES, "alpha": alpha}, method="direct")
    assert r.success, r.message
    tab = r.scheme.tableau
    bw, s, h = tab.b, tab.stages, r.dt
    Abar = adjoint_tableau(tab).A
    X = r.stages["x"].reshape(N, s)
    Lam = r.multipliers.reshape(N, s)
    U = r.u.reshape(N, s)
    lam = r.lam[:, 0]
    hx = _grad_x(X, Lam)
    # the costate step and the stages: the (A, Ā) equations, as for stage controls
    assert np.allclose(lam[:-1] - lam[1:], h * hx @ bw, rtol=0, atol=1e-9)
    assert np.allclose(Lam, lam[:-1, None] - h * hx @ Abar.T, rtol=0, atol=1e-9)
    # the interior stages' controls minimise H at their own stage
    assert np.abs(_grad_u(U[:, 1:-1], Lam[:, 1:-1], alpha)).max(initial=0.0) < 1e-9
    # a node's control minimises H at the b-weighted mean of the two stage costates at the node
    mean = (bw[-1] * Lam[:-1, -1] + bw[0] * Lam[1:, 0]) / (bw[0] + bw[-1])
    assert np.abs(_grad_u(U[:-1, -1], mean, alpha)).max() < 1e-9
    assert abs(_grad_u(U[0, 0], Lam[0, 0], alpha)) < 1e-9  # the ends: one step each
    assert abs(_grad_u(U[-1, -1], Lam[-1, -1], alpha)) < 1e-9
    # … and not at the nodal costate λ_n, nor at either stage costate alone (the stage-control conditions)
    gap = np.abs(_grad_u(U[:-1, -1], lam[1:-1], alpha)).max()
    assert gap > 1e-6
    assert np.abs(_grad_u(U[:-1, -1], Lam[:-1, -1], alpha)).max() > 1e-3
    # the mean differs from λ_n by O(Δt²): halving Δt divides the gap by about four (α = ½, N = 40, 80)
    gaps = []
    for n_steps in (40, 80):
        rr = ocpstab.solve(jelly, VALUES["T"] / n_steps, _nodes(name), {**VALUES, "alpha": 0.5}, method="direct")
        gaps.append(np.abs(_grad_u(rr.u.reshape(n_steps, s)[:-1, -1], rr.lam[1:-1, 0], 0.5)).max())
    assert 3.6 < gaps[0] / gaps[1] < 4.4


# ---------------------------------------------------------------------- orders
def _orders(problem, scheme, Ns):
    errors = {"x": [], "lam": [], "u_inner": [], "u_ends": []}
    for N in Ns:
        r = ocpstab.solve(problem, VALUES["T"] / N, scheme, {**VALUES, "alpha": 0.5}, method="direct")
        assert r.success, r.message
        exact = jellyfish_exact(r.t, r.params)
        s = scheme.stages
        err = np.abs(r.u - jellyfish_exact(r.t_u, r.params)["u"]).reshape(N, s)
        errors["x"].append(np.abs(r.x - exact["x"]).max())
        errors["lam"].append(np.abs(r.lam - exact["lam"]).max())
        errors["u_inner"].append(max(err[1:, 0].max(), err[:-1, -1].max(), err[:, 1:-1].max(initial=0.0)))
        errors["u_ends"].append(max(err[0, 0], err[-1, -1]))
    h = VALUES["T"] / np.asarray(Ns, dtype=float)
    return {k: loglog_slope(h, v) for k, v in errors.items()}


#: (scheme, controls, numbers of steps on [0, 2], expected slopes x, λ, inner u, u at the ends)
ORDERS = [
    ("trapezoidal", "stages", (32, 64, 128, 256), (2, 2, 1, 1)),
    ("trapezoidal", "nodes", (32, 64, 128, 256), (2, 2, 2, 1)),
    ("hermite-simpson", "stages", (16, 32, 64, 128), (4, 4, 2, 2)),
    ("hermite-simpson", "nodes", (16, 32, 64, 128), (4, 4, 2, 2)),
]


@pytest.mark.parametrize(("name", "controls", "Ns", "expected"), ORDERS, ids=[f"{o[0]}-{o[1]}" for o in ORDERS])
def test_orders(jelly, name, controls, Ns, expected):
    slopes = _orders(jelly, RKScheme(name, controls=controls), Ns)
    for key, want in zip(("x", "lam", "u_inner", "u_ends"), expected):
        assert abs(slopes[key] - want) <= 0.15, (key, slopes)


# ---------------------------------------------------------------------- the pencil and the onset
def _qz_growing(E, F):
    """The eigenvalues 1 < |z| < 1e10 of E v + z F v = 0 by scipy's QZ (the reference)."""
    z = sl.eigvals(-E, F)
    z = z[np.isfinite(z)]
    return z[(np.abs(z) > 1.0) & (np.abs(z) < 1e10)]


@pytest.mark.parametrize("alpha", [1.0, 0.1, 1e-2, 3e-3, 1e-3, 1e-4])
@pytest.mark.parametrize("name", ["lobatto2", "lobatto3", "lobatto-iiib3"])
def test_pencil_eigenvalues_against_qz(name, alpha):
    tab = PRESETS[name]
    for controls in ("stages", "nodes"):
        E, F = node_control_pencil(tab, 0.1, alpha, controls=controls)
        ours = np.sort_complex(node_control_eigenvalues(tab, 0.1, alpha, controls=controls))
        ref = np.sort_complex(_qz_growing(E, F))
        assert ours.shape == ref.shape
        assert np.allclose(ours, ref, rtol=1e-8, atol=0)
        # reciprocal pairs: every growing mode has its decaying partner 1/z among the QZ eigenvalues
        allz = sl.eigvals(-E, F)
        for z in ref:
            assert np.min(np.abs(allz - 1 / z)) <= 1e-7 * max(1.0, abs(1 / z)) + 1e-9


@pytest.mark.parametrize("dt", [0.05, 0.1, 0.2])
@pytest.mark.parametrize("alpha", [1.0, 1e-2, 1e-3, 1e-4])
def test_stage_control_pencil_is_the_direct_theory(dt, alpha):
    for name in ("lobatto2", "lobatto3", "gauss2", "radau2"):
        mu = node_control_eigenvalues(PRESETS[name], dt, alpha, controls="stages")
        assert mu.shape == (1,)
        assert mu[0] == pytest.approx(direct_eigenvalues(PRESETS[name], dt, alpha)[0], rel=1e-9)


@pytest.mark.parametrize("dt", [0.05, 0.1, 0.2])
@pytest.mark.parametrize("alpha", [1.0, 1e-2, 2e-3, 1e-4])
def test_trapezoidal_node_controls_have_the_trapezoidal_rules_eigenvalues(dt, alpha):
    """(z − 1)/(z + 1) = ±γΔt/2 (docs/theory-rk.md): R(±γΔt) of the trapezoidal rule, as indirect MP."""
    x = np.sqrt(1.0 + 1.0 / alpha) * dt
    R = (1 + x / 2) / (1 - x / 2)
    mu = node_control_eigenvalues(PRESETS["lobatto2"], dt, alpha)
    assert mu.shape == (1,) and mu[0] == pytest.approx(R if abs(R) > 1 else 1 / R, rel=1e-9)


@pytest.mark.parametrize("dt", [0.05, 0.1, 0.2])
def test_thresholds(dt):
    # trapezoidal: nodes as the trapezoidal rule, α_th = Δt²/(4m² − b²Δt²); stages never
    assert node_control_alpha_threshold(PRESETS["lobatto2"], dt) == pytest.approx(dt * dt / (4 - dt * dt), rel=1e-7)
    assert node_control_alpha_threshold(PRESETS["lobatto2"], dt, controls="stages") == 0.0
    # Hermite–Simpson stages: the direct theory's threshold
    hs = PRESETS["lobatto3"]
    assert node_control_alpha_threshold(hs, dt, controls="stages") == pytest.approx(
        direct_alpha_threshold(hs, dt), rel=1e-8
    )
    # Hermite–Simpson nodes: a window of complex modes, α/Δt² in (0.044, 0.157), never a negative real mode
    top = node_control_alpha_threshold(hs, dt)
    assert 0.150 < top / dt**2 < 0.160
    for ratio in (0.05, 0.1, 0.15):
        modes = node_control_eigenvalues(hs, dt, ratio * dt * dt)
        assert np.all(np.abs(modes.imag) > 0) and 0 < np.abs(np.angle(modes)).max() < np.radians(41)
    for ratio in (1e-3, 0.02, 0.04, 0.2, 10.0, 1e3):
        modes = node_control_eigenvalues(hs, dt, ratio * dt * dt)
        assert modes.shape == (2,) and np.all(modes.imag == 0) and np.all(modes.real > 1)


def test_hermite_simpson_midpoint_mode_is_a_one_step_layer():
    """The spurious pair of the midpoint control lies far off the unit circle: it does not ring."""
    hs = PRESETS["lobatto3"]
    for alpha in (1.0, 0.1, 1e-2):
        modes = node_control_eigenvalues(hs, 0.1, alpha)
        assert modes.shape == (2,)
        physical = direct_eigenvalues(hs, 0.1, alpha)[0]
        assert modes[1].real == pytest.approx(physical, rel=2e-3)
        assert modes[0].real > 100.0


def test_observed_onsets(jelly):
    dt = 0.1
    trap = ocpstab.observed_onset(jelly, dt, method="direct", scheme=_nodes("trapezoidal"), theory=False,
                                  alpha_range=(1e-5, 1.0))  # fmt: skip
    theory = node_control_alpha_threshold(PRESETS["lobatto2"], dt)
    assert trap.observed_alpha == pytest.approx(theory, rel=0.02)
    # the stage-control trapezoid does not oscillate at all
    none = ocpstab.observed_onset(jelly, dt, method="direct", scheme="trapezoidal", theory=False,
                                  alpha_range=(1e-5, 1.0))  # fmt: skip
    assert none.observed_alpha is None
    # Hermite–Simpson nodes: the complex window's modes turn by < 41° per step while they grow or decay
    # by a factor > 10: no alternation is seen
    hs = ocpstab.observed_onset(jelly, dt, method="direct", scheme=_nodes("hermite-simpson"), theory=False,
                                alpha_range=(1e-5, 1.0))  # fmt: skip
    assert hs.observed_alpha is None and not hs.failed
    assert np.abs(node_control_eigenvalues(PRESETS["lobatto3"], dt, 1e-3)).min() > 10


def test_oscillation_shows_in_the_node_controls(jelly):
    r = ocpstab.solve(jelly, 0.1, _nodes("trapezoidal"), {"alpha": 1e-3}, method="direct")
    assert r.success and node_control_oscillates(PRESETS["lobatto2"], 0.1, 1e-3)
    u = r.u.reshape(-1, 2)[:, 0]
    du = np.diff(u[1:10])  # the boundary layer at t = 0 decays by |z| ≈ 4.4 per step, alternating
    assert np.all(du[1:] * du[:-1] < 0)
    assert ocpstab.oscillation.oscillation_index(r).oscillatory


# ---------------------------------------------------------------------- names and JSON
def test_names_and_round_trip():
    sc = _nodes("trapezoidal")
    assert sc.name == "lobatto2-nodes" and sc.node_controls
    assert as_scheme("trapezoidal-nodes") == sc == as_scheme("lobatto2-nodes")
    assert as_scheme("hermite-simpson-nodes/adjoint") == RKScheme("lobatto3", "adjoint", "nodes")
    assert sc.direct_pairing().name == "lobatto2-nodes/adjoint"
    assert as_scheme(sc.direct_pairing().name) == sc.direct_pairing()
    assert scheme_from_dict(sc.to_dict()) == sc
    assert scheme_from_dict(RKScheme("lobatto3").to_dict()) == RKScheme("lobatto3")
    assert RKScheme("lobatto3") != RKScheme("lobatto3", controls="nodes")
    assert RKScheme("lobatto-iiib3", controls="nodes").controls == "nodes"  # c = (0, ½, 1)


def test_result_json_keys(jelly, tmp_path):
    r = ocpstab.solve(jelly, 0.1, _nodes("hermite-simpson"), {"alpha": 1e-2}, method="direct")
    data = r.to_dict()
    assert r.success
    assert r.u.shape == (3 * r.N, 1) and r.t_u.shape == (3 * r.N,)
    assert r.multipliers.shape == (3 * r.N, 1) and r.lam.shape == (r.N + 1, 1)
    assert r.pairing == RKScheme("lobatto3", "adjoint", "nodes")
    assert data["scheme"] == "lobatto3-nodes"
    assert data["pairing"]["name"] == "lobatto3-nodes/adjoint" and data["pairing"]["controls"] == "nodes"


# ---------------------------------------------------------------------- bad input
@pytest.mark.parametrize("name", ["gauss2", "radau2", "gauss1", "radau1"])
def test_refused_without_stages_at_both_nodes(name):
    with pytest.raises(InputError, match="`controls` = 'nodes' needs"):
        RKScheme(name, controls="nodes")
    with pytest.raises(InputError, match="`controls` = 'nodes' needs"):
        node_control_pencil(PRESETS[name], 0.1, 1e-2)


@pytest.mark.parametrize("value", ["edges", "", None, 1, "node"])
def test_refused_controls_value(value):
    with pytest.raises(InputError, match="`controls` must be one of stages, nodes"):
        RKScheme("trapezoidal", controls=value)


def test_refused_by_the_indirect_method_and_the_linearisation(jelly):
    with pytest.raises(InputError, match="direct transcription only"):
        ocpstab.solve(jelly, 0.1, _nodes("trapezoidal"), {"alpha": 1e-2})
    with pytest.raises(InputError, match="direct transcription only"):
        ocpstab.stability.analyse(jelly, 0.1, _nodes("hermite-simpson"), {"alpha": 1e-2})


@pytest.mark.parametrize("name", SCHEMES)
def test_control_bounds_give_the_qp_solved_by_hand_on_the_active_set(name):
    """The bounded solve is the QP with its active controls held at the bound, solved by numpy.

    With the hand solution's free controls inside the box and its held ones' multipliers of the right
    sign it is the bounded QP's KKT point (convex: the optimum), independently of ocpstab; ocpstab's
    x, u, cost and bound multipliers must be it.
    """
    N, alpha, umax = 20, 1e-2, 30.0
    problem = load_model("jellyfish-bounded")
    r = ocpstab.solve(
        problem, VALUES["T"] / N, _nodes(name), {**VALUES, "alpha": alpha, "u_max": umax}, method="direct"
    )
    assert r.success, r.message
    s = r.scheme.stages
    U, active = r.u.reshape(N, s), r.active.reshape(N, s)
    node_active = np.concatenate([active[:, 0], active[-1:, -1]])
    assert np.array_equal(active[1:, 0], active[:-1, -1])  # a node's two rows are one control
    fixed = {("u", n): umax * a for n, a in enumerate(node_active) if a}
    if s == 3:
        fixed.update({("uc", n): umax * a for n, a in enumerate(active[:, 1]) if a})
    assert 0 < len(fixed) < 2 * N  # a saturated arc and a free one
    x, u, uc, J, _, held = _hand_kkt(name, N, alpha, fixed)
    free = np.ones(N + 1, dtype=bool)
    free[[n for kind, n in held if kind == "u"]] = False
    assert np.all(np.abs(u[free]) < umax)  # the free controls are inside the box ...
    assert all(m * np.sign(fixed[k]) > 0 for k, m in held.items())  # ... and the held ones pressed against it
    tol = 1e-8 * max(1.0, np.abs(u).max())
    assert np.allclose(r.x[:, 0], x, rtol=0, atol=tol)
    assert np.allclose(U[:, 0], u[:-1], rtol=0, atol=tol) and np.allclose(U[:, -1], u[1:], rtol=0, atol=tol)
    if uc is not None:
        assert np.allclose(U[:, 1], uc, rtol=0, atol=tol)
    assert r.cost == pytest.approx(J, rel=1e-9)
    # ν = λ / (h · the weight of the control): h(b_1 + b_s) at an inner node, h b_1 and h b_s at the ends
    h, b = VALUES["T"] / N, ((1 / 6, 4 / 6, 1 / 6) if s == 3 else (0.5, 0.5))  # the quadrature weights
    nu = r.bound_multipliers.reshape(N, s)
    for (kind, n), m in held.items():
        if kind == "uc":
            assert nu[n, 1] == pytest.approx(m / (h * b[1]), rel=1e-6)
            continue
        weight = b[0] if n == 0 else b[-1] if n == N else b[0] + b[-1]
        rows = ([nu[n, 0]] if n < N else []) + ([nu[n - 1, -1]] if n > 0 else [])
        assert rows == pytest.approx([m / (h * weight)] * len(rows), rel=1e-6)
    assert np.all(nu[active == 0] == pytest.approx(0.0, abs=1e-6))


def _cli(*argv):
    return subprocess.run([sys.executable, "-m", "ocpstab", *argv], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--scheme", "gauss2", "--controls", "nodes", "--method", "direct"], "--controls nodes` cannot be used"),
        (["--scheme", "trapezoidal", "--controls", "nodes"], "direct transcription only"),
        (["--tau", "MP", "--controls", "nodes"], "`--controls` applies to --scheme"),
        (["--scheme", "trapezoidal", "--controls", "edges"], "invalid choice"),
        (["--scheme", "trapezoidal-nodes", "--controls", "stages", "--method", "direct"], "contradicts"),
        (["--scheme", "gauss2-nodes", "--method", "direct"], "cannot be used with --scheme gauss2-nodes"),
    ],
)
def test_cli_bad_input(argv, needle):
    proc = _cli("solve", "jellyfish", "--alpha", "1e-2", "--dt", "0.1", *argv)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and needle in proc.stderr and "Traceback" not in proc.stderr


def test_cli_solve_with_node_controls(tmp_path):
    out = tmp_path / "r.json"
    proc = _cli("solve", "jellyfish", "--scheme", "trapezoidal", "--controls", "nodes", "--alpha", "1e-2",
                "--dt", "0.1", "--method", "direct", "--json", str(out))  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    import json

    data = json.loads(out.read_text())
    assert data["scheme"] == "lobatto2-nodes" and data["pairing"]["name"] == "lobatto2-nodes/adjoint"
    assert data["pairing"]["controls"] == "nodes"
    u = np.asarray(data["u"]).reshape(-1, 2)
    assert np.array_equal(u[:-1, 1], u[1:, 0])


def test_the_onset_of_node_controls_takes_its_theory_from_the_kkt_recurrence_and_the_dichotomy_is_not_judged():
    jelly = jellyfish()
    onset = ocpstab.observed_onset(jelly, 0.1, method="direct", scheme="trapezoidal-nodes", rtol=1e-2)
    assert "theory from the direct KKT recurrence" in onset.note
    # the theory is the hand-assembled pencil's threshold, and the observed onset lies at it
    theory = node_control_alpha_threshold(PRESETS["lobatto2"], 0.1)
    assert onset.theory_alpha == pytest.approx(theory, rel=1e-6)
    assert onset.observed_alpha == pytest.approx(theory, rel=0.02)
    r = ocpstab.solve(jelly, 0.1, "trapezoidal-nodes", {"alpha": 1e-3}, method="direct")
    assert r.success and r.stats["dichotomy"].startswith("not judged: node controls")


# ---------------------------------------------------------------------- phase sweeps
def test_a_sweep_of_node_controls_classes_its_points_by_the_kkt_recurrence(jelly, tmp_path):
    from ocpstab.sweep import run_sweep

    sweep = run_sweep(
        jelly,
        methods=("direct",),
        taus=("trapezoidal-nodes", "hermite-simpson-nodes"),
        alpha=(1e-4, 1e-1, 7),
        dt=(0.05, 0.2, 3),
        out=tmp_path,
        jobs=1,
    )
    assert len(sweep.records) == 42 and all(r["success"] for r in sweep.records)
    for r in sweep.records:
        # the hand-assembled pencil: the trapezoid alternates below its threshold, Hermite–Simpson never
        if r["tau"] == "lobatto2-nodes":
            expected = (
                "oscillatory" if r["alpha"] < node_control_alpha_threshold(PRESETS["lobatto2"], r["dt"]) else "smooth"
            )
        else:
            expected = "smooth"
        assert r["theory_class"] == expected, r
        assert r["observed_class"] == expected, r
    assert {c["tau"] for c in sweep.theory} == {"lobatto2-nodes", "lobatto3-nodes"}


def test_a_sweep_of_node_controls_refuses_the_indirect_method_and_leaves_unknown_what_it_cannot_class(tmp_path):
    from ocpstab.sweep import run_sweep

    with pytest.raises(InputError, match="node controls, a direct transcription only"):
        run_sweep(jellyfish(), methods=("indirect", "direct"), taus=("trapezoidal-nodes",), alpha=(1e-3, 1e-1, 2),
                  dt=(0.1, 0.2, 2))  # fmt: skip
    damped = load_model(f"{ROOT}/examples/models/damped_oscillator.py:damped_oscillator")
    sweep = run_sweep(damped, methods=("direct",), taus=("radau2", "trapezoidal-nodes"), alpha=(1e-3, 1e-1, 2),
                      dt=(0.1, 0.2, 2), out=tmp_path)  # fmt: skip
    nodes = [r for r in sweep.records if r["tau"] == "lobatto2-nodes"]
    assert {r["theory_class"] for r in nodes} == {"unknown"} and all(r["success"] for r in sweep.records)
    assert not any(r["dichotomy_preserved"] for r in nodes)  # not judged, as for a failed point
    # the stage-control column keeps its theory curve; the node one is left out, and said
    assert [c["tau"] for c in sweep.theory] == ["radau2"]
    assert any(n.startswith("no theory curve for direct lobatto2-nodes") and "turn" in n for n in sweep.notes)


def test_cli_phase_takes_node_controls(tmp_path):
    proc = _cli("phase", "jellyfish", "--scheme", "trapezoidal-nodes", "--method", "direct", "--alpha", "1e-4:1e-1:3",
                "--dt", "0.05:0.2:2", "--out", str(tmp_path), "--no-progress", "-q")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    data = json.loads((tmp_path / "phase.json").read_text())
    assert {r["tau"] for r in data["records"]} == {"lobatto2-nodes"}
    proc = _cli("phase", "jellyfish", "--scheme", "trapezoidal-nodes", "--method", "indirect", "--alpha", "1e-4:1e-1:3",
                "--dt", "0.05:0.2:2", "--out", str(tmp_path / "x"))  # fmt: skip
    assert proc.returncode == 2 and "direct transcription only" in proc.stderr and "Traceback" not in proc.stderr


def test_cli_phase_says_why_a_tableau_takes_no_node_controls(tmp_path):
    proc = _cli("phase", "jellyfish", "--scheme", "gauss2-nodes", "--method", "direct", "--alpha", "1e-4:1e-1:3",
                "--dt", "0.05:0.2:2", "--out", str(tmp_path))  # fmt: skip
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "c_1 = 0, c_s = 1" in lines[0] and "gauss2" in lines[0]
