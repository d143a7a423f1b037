"""The heat model: its equations, its per-mode closed forms, and what they say about the τ-schemes.

The references are built here, independently of the code under test: the sine basis and the rates
from their formulas (checked to diagonalise a numpy Laplacian), and the FULLY DISCRETE solution of
each mode (the scalar jellyfish's τ-scheme or direct NLP, assembled by hand and solved with scipy),
transformed back to the grid.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import ocpstab
from ocpstab.errors import InputError, ModelError
from ocpstab.models import load_model, model_options
from ocpstab.models.heat import (
    MAX_NX,
    alpha_thresholds,
    dichotomy_lost_modes,
    heat,
    indirect_ie_max_dt,
    mode_gammas,
    mode_rates,
    oscillating_modes,
    spectrum,
)
from ocpstab.models.jellyfish import indirect_eigenvalues
from ocpstab.oscillation import zigzag_amplitude


# ---------------------------------------------------------------------- independent references
def laplacian(nx: int) -> np.ndarray:
    h = 1.0 / (nx + 1)
    return (np.diag(-2.0 * np.ones(nx)) + np.diag(np.ones(nx - 1), 1) + np.diag(np.ones(nx - 1), -1)) / h**2


def basis(nx: int) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal sine basis S and μ_k with L S = −S diag(μ), checked here."""
    h = 1.0 / (nx + 1)
    i = np.arange(1, nx + 1)
    S = np.sqrt(2 * h) * np.sin(np.pi * h * np.outer(i, i))
    mu = 4 / h**2 * np.sin(np.pi * i * h / 2) ** 2
    assert np.allclose(S @ S.T, np.eye(nx), atol=1e-12)
    assert np.allclose(laplacian(nx) @ S, -S * mu, atol=1e-9 * mu.max())
    return S, mu


def step_target(nx: int) -> np.ndarray:
    x = np.arange(1, nx + 1) / (nx + 1)
    return ((x >= 0.25) & (x <= 0.75)).astype(float)


def mode_indirect(b, vt, alpha, dt, N, tau, tau_lam):
    """Scalar τ-scheme (m = 1, a = 0, v_o = 0): unknowns v_0..v_N, λ_0..λ_N, u_1..u_N; returns v, λ, u."""
    n = np.arange(1, N + 1)
    V, Lm, U = (lambda k: k), (lambda k: N + 1 + k), (lambda k: 2 * (N + 1) + k - 1)
    adj, st, ctl = n, N + n, 2 * N + n
    rows = [[0], adj, adj, adj, adj, st, st, st, ctl, ctl, ctl, [3 * N + 1]]
    cols = [[V(0)], Lm(n - 1), Lm(n), V(n - 1), V(n), V(n), V(n - 1), U(n), U(n), Lm(n - 1), Lm(n), [Lm(N)]]
    one = np.ones(N)
    vals = [
        [1.0],
        (1 / dt + b * tau_lam) * one,  # (λ_{n−1} − λ_n)/Δt − (v_{n−τ} − v_t) + b λ_{n−τλ} = 0
        (-1 / dt + b * (1 - tau_lam)) * one,
        -tau * one,
        -(1 - tau) * one,
        (1 / dt + b * (1 - tau)) * one,  # (v_n − v_{n−1})/Δt + b v_{n−τ} − u_n = 0
        (-1 / dt + b * tau) * one,
        -one,
        alpha * one,  # α u_n + λ_{n−τλ} = 0
        tau_lam * one,
        (1 - tau_lam) * one,
        [1.0],  # λ_N = 0
    ]
    size = 3 * N + 2
    A = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(size, size))
    rhs = np.zeros(size)
    rhs[adj] = -vt
    z = spla.spsolve(A, rhs)
    return z[: N + 1], z[N + 1 : 2 * N + 2], z[2 * N + 2 :]


def mode_direct(b, vt, alpha, dt, N, tau):
    """Scalar direct NLP min Σ Δt[½(v_{n−τ} − v_t)² + α/2 u_n²], v_0 = 0, v_n − v_{n−1} = Δt(−b v_{n−τ} + u_n).

    Solved through its KKT system (Lagrangian J + νᵀg); returns v, u and the costates μ_n = −ν_n, n = 1..N.
    """
    E_prev = sp.eye(N, N + 1, 0, format="csc")
    E_next = sp.eye(N, N + 1, 1, format="csc")
    Tm = tau * E_prev + (1 - tau) * E_next  # v ↦ v_{n−τ}
    H = sp.block_diag([dt * (Tm.T @ Tm), dt * alpha * sp.eye(N)], format="csc")
    c = np.concatenate([-dt * vt * (Tm.T @ np.ones(N)), np.zeros(N)])
    G = sp.vstack(
        [
            sp.hstack([sp.eye(1, N + 1), sp.csc_matrix((1, N))]),
            sp.hstack([E_next - E_prev + dt * b * Tm, -dt * sp.eye(N)]),
        ]
    )
    K = sp.bmat([[H, G.T], [G, None]], format="csc")
    sol = spla.spsolve(K, np.concatenate([-c, np.zeros(N + 1)]))
    w, nu = sol[: 2 * N + 1], sol[2 * N + 1 :]
    return w[: N + 1], w[N + 1 :], -nu[1:]


def close(a, ref, tol):
    return np.max(np.abs(np.asarray(a) - ref)) <= tol * np.max(np.abs(ref))


# ---------------------------------------------------------------------- the model's equations
def test_model_equations_match_hand_written():
    nx, kappa, alpha = 7, 0.7, 3e-3
    p = heat(nx=nx)
    h = 1 / (nx + 1)
    rng = np.random.default_rng(0)
    y, u = rng.normal(size=nx), rng.normal(size=nx)
    values = p.values({"kappa": kappa, "alpha": alpha})
    pv = p.parameter_vector(values)
    f = np.asarray(p.functions["f"](y, u, pv)).ravel()
    assert np.allclose(f, kappa * laplacian(nx) @ y + u, rtol=1e-13, atol=1e-10)
    L = float(p.functions["L"](y, u, pv))
    assert L == pytest.approx(0.5 * h * np.sum((y - step_target(nx)) ** 2) + 0.5 * alpha * h * np.sum(u**2), rel=1e-13)
    assert p.is_linear_quadratic and p.nx == nx and p.nu == nx
    assert np.allclose(np.asarray(p.functions["x0"](pv)).ravel(), 0.0)
    _, mu = basis(nx)
    assert np.allclose(mode_rates(nx, kappa), kappa * mu, rtol=1e-13)
    assert np.allclose(np.sort(mode_rates(nx, kappa)), np.sort(np.linalg.eigvalsh(-kappa * laplacian(nx))), rtol=1e-10)


def test_sine_target_is_the_first_mode():
    nx = 9
    S, _ = basis(nx)
    p = heat(nx=nx, target="sine")
    sol = p.exact(np.linspace(0, 1, 5), p.defaults)
    modes = sol["x"] @ S  # only mode 1 moves
    assert np.max(np.abs(modes[:, 1:])) <= 1e-13 * np.max(np.abs(modes[:, 0]))


# ---------------------------------------------------------------------- the closed form
def _derivative_residuals(p, t, dt_fn, values):
    nx = p.nx
    h = 1 / (nx + 1)
    sol = p.exact(t, values)
    yd, ld = dt_fn(lambda s: p.exact(s, values)["x"]), dt_fn(lambda s: p.exact(s, values)["lam"])
    Lk = values["kappa"] * laplacian(nx)
    target = step_target(nx)
    r_state = yd - (sol["x"] @ Lk.T + sol["u"])
    r_adj = ld - (-h * (sol["x"] - target) - sol["lam"] @ Lk)  # λ' = −∇_y H, H = L + λᵀ(κLy + u)
    r_ctl = values["alpha"] * h * sol["u"] + sol["lam"]  # ∇_u H = 0
    return sol, yd, ld, r_state, r_adj, r_ctl


@pytest.mark.parametrize("alpha", [1e2, 1e-2, 1e-6])
def test_exact_satisfies_the_odes_complex_step(alpha):
    p = heat(nx=50)
    values = {**p.defaults, "alpha": alpha, "kappa": 1.3}
    t = np.linspace(0.0, 1.0, 801)

    def cstep(fun):
        return np.imag(fun(t + 1e-30j)) / 1e-30

    sol, yd, ld, rs, ra, rc = _derivative_residuals(p, t, cstep, values)
    assert np.all(np.isfinite(sol["x"])) and np.all(np.isfinite(sol["lam"]))
    assert np.max(np.abs(rs)) <= 1e-9 * np.max(np.abs(yd))
    assert np.max(np.abs(ra)) <= 1e-9 * np.max(np.abs(ld))
    assert np.max(np.abs(rc)) <= 1e-12 * np.max(np.abs(sol["lam"]))
    assert np.max(np.abs(sol["x"][0])) <= 1e-12 and np.max(np.abs(sol["lam"][-1])) <= 1e-15


def test_exact_satisfies_the_odes_central_differences():
    p = heat(nx=10)
    values = {**p.defaults, "alpha": 1e-2}
    t = np.linspace(0.05, 0.95, 91)
    eps = 1e-5

    def central(fun):
        return (fun(t + eps) - fun(t - eps)) / (2 * eps)

    _, yd, ld, rs, ra, _ = _derivative_residuals(p, t, central, values)
    assert np.max(np.abs(rs)) <= 1e-6 * np.max(np.abs(yd))
    assert np.max(np.abs(ra)) <= 1e-6 * np.max(np.abs(ld))


def test_mp_converges_to_exact_at_second_order():
    p = load_model("heat:nx=10")
    errs = []
    for N in (200, 400):
        r = ocpstab.solve_indirect(p, 1 / N, "MP", {"alpha": 1e-2})
        assert r.success
        ex = p.exact(r.t, r.params)["x"]
        errs.append(np.max(np.abs(r.x - ex)))
    assert errs[1] < 1e-4 and errs[0] / errs[1] == pytest.approx(4.0, rel=0.05)


# ---------------------------------------------------------------------- spectrum
CASES = [(tau, dt, alpha) for tau in (0.5, 0.0, 0.25, 1.0) for dt in (1e-2, 1e-4) for alpha in (1e-2, 1e-6)]


@pytest.mark.parametrize("method", ["indirect", "direct"])
@pytest.mark.parametrize(("tau", "dt", "alpha"), CASES)
def test_transfer_matrix_spectrum_is_the_modes_closed_form(method, tau, dt, alpha):
    p = load_model("heat")
    scheme = ocpstab.Scheme(tau) if method == "indirect" else ocpstab.Scheme(tau).direct_pairing()
    rep = ocpstab.analyse(p, dt, scheme, {"alpha": alpha})
    assert rep.eigenvalues.shape == (100,)
    assert np.max(np.abs(rep.eigenvalues.imag)) == 0.0
    numeric, closed = np.sort(rep.eigenvalues.real), np.sort(spectrum(tau, dt, alpha, 50, 1.0, method))
    assert np.max(np.abs(numeric - closed) / np.abs(closed)) <= 1e-10
    assert rep.oscillatory == bool(np.any(oscillating_modes(tau, dt, alpha, 50, 1.0, method)))
    assert rep.dichotomy_preserved == (not np.any(dichotomy_lost_modes(tau, dt, alpha, 50, 1.0, method)))


# ---------------------------------------------------------------------- solves against the discrete modes
SOLVES = [
    ("indirect", 0.5, 0.05, 1e-2),
    ("indirect", 0.5, 0.01, 1e-4),
    ("indirect", 0.0, 1e-3, 1e-2),  # iE below its dichotomy bound 2/γ_nx = 1.14e-3
    ("direct", 0.5, 0.05, 1e-2),
    ("direct", 0.5, 0.01, 1e-4),
    ("direct", 0.0, 0.05, 1e-2),
    ("direct", 0.0, 0.01, 1e-4),
]


@pytest.mark.parametrize(("method", "tau", "dt", "alpha"), SOLVES)
def test_solve_matches_the_fully_discrete_modes(method, tau, dt, alpha):
    nx, N = 20, round(1 / dt)
    h = 1 / (nx + 1)
    S, mu = basis(nx)
    vt = S @ step_target(nx)
    p = load_model("heat:nx=20")
    solve = ocpstab.solve_indirect if method == "indirect" else ocpstab.solve_direct
    r = solve(p, dt, tau, {"alpha": alpha})
    assert r.success, r.message
    C, LJ, W, M = np.zeros((N + 1, nx)), np.zeros((N + 1, nx)), np.zeros((N, nx)), np.zeros((N, nx))
    for k in range(nx):
        tau_lam = tau if method == "indirect" else 1 - tau  # the direct solution solves the pairing (τ, 1 − τ)
        C[:, k], LJ[:, k], W[:, k] = mode_indirect(mu[k], vt[k], alpha, dt, N, tau, tau_lam)
        if method == "direct":
            v, u, M[:, k] = mode_direct(mu[k], vt[k], alpha, dt, N, tau)
            # the NLP's own optimum is the pairing's solution (two independent references agree)
            if vt[k] != 0.0:
                assert close(v, C[:, k], 1e-10) and close(u, W[:, k], 1e-10)
    assert close(r.x, C @ S, 1e-8)
    assert close(r.u, W @ S, 1e-8)
    assert close(r.lam, h * LJ @ S, 1e-8)  # λ = h S λ_J: the cost of each mode carries the factor h
    if method == "direct":
        assert close(r.multipliers, h * M @ S, 1e-8)


# ---------------------------------------------------------------------- what the modes say
def _modes_index(r, S, h):
    """Oscillation index of each mode's (c, λ_J, w) from a solution on the grid."""
    C, LJ, W = r.x @ S, r.lam @ S / h, r.u @ S
    return np.array(
        [ocpstab.oscillation_index({"x": C[:, k], "lam": LJ[:, k], "u": W[:, k]}).value for k in range(S.shape[0])]
    )


@pytest.mark.parametrize("method", ["indirect", "direct"])
@pytest.mark.parametrize("alpha", [1e2, 1e-2, 1e-6])
def test_mp_rings_exactly_in_the_modes_with_gamma_dt_above_2(method, alpha):
    nx, dt = 50, 0.01
    S, _ = basis(nx)
    p = load_model("heat")
    solve = ocpstab.solve_indirect if method == "indirect" else ocpstab.solve_direct
    r = solve(p, dt, "MP", {"alpha": alpha})
    assert r.success
    x = mode_gammas(alpha, nx) * dt
    excited = np.abs(S @ step_target(nx)) > 1e-12  # the odd modes (the step is symmetric about 1/2)
    index = _modes_index(r, S, 1 / (nx + 1))
    ringing = index > 1e-6
    assert np.array_equal(ringing[excited], x[excited] > 2)
    assert np.array_equal(oscillating_modes(0.5, dt, alpha, nx, 1.0, method), x > 2)
    assert np.all(index[excited & (x > 10)] > 0.4)  # the stiff modes alternate at O(1) relative amplitude
    modes = r.x @ S
    assert np.max(np.abs(modes[:, ~excited])) <= 1e-12 * np.max(np.abs(modes))  # the even modes stay at rest


def test_mp_ring_decays_by_the_closed_form_eigenvalues_from_both_ends():
    nx, dt, alpha = 30, 2e-3, 1e-2
    S, mu = basis(nx)
    r = ocpstab.solve_indirect(load_model("heat:nx=30"), dt, "MP", {"alpha": alpha})
    c = (r.x @ S)[:, nx - 2]  # mode 29, the stiffest excited one: γΔt = 7.6
    grow, decay = indirect_eigenvalues(0.5, dt, alpha, 1.0, mu[nx - 2])
    assert grow < -1 < decay < 0
    d = np.diff(c)
    assert np.allclose(d[1:8] / d[:7], decay, rtol=1e-6)  # the ring launched at t = 0 decays forward by μ₋
    assert np.allclose(d[-8:-1] / d[-7:], 1 / grow, rtol=1e-6)  # the one launched at t = T backward by 1/μ₊


def test_mp_zigzag_shows_in_the_solution_near_both_ends():
    nx, dt, alpha = 50, 0.01, 1e-6
    r = ocpstab.solve_indirect(load_model("heat"), dt, "MP", {"alpha": alpha})
    assert r.success
    index = ocpstab.oscillation_index(r)
    assert index.oscillatory and index.value > 0.1
    amp = np.max([zigzag_amplitude(r.x[:, i]) for i in range(nx)], axis=0)  # window k is t_k … t_{k+3}
    assert amp[0] > 0 and amp[-1] > 0
    assert np.argmax(amp[: amp.size // 2]) <= 3 and np.argmax(amp[amp.size // 2 :]) >= amp.size // 2 - 4
    # direct iE at the same point: no mode alternates, and the solution is not oscillatory (index 4e-8)
    d = ocpstab.solve_direct(load_model("heat"), dt, "iE", {"alpha": alpha})
    assert d.success and not ocpstab.oscillation_index(d).oscillatory
    S, _ = basis(nx)
    excited = np.abs(S @ step_target(nx)) > 1e-12  # the even modes hold round-off only
    assert np.all(_modes_index(d, S, 1 / (nx + 1))[excited] == 0.0)


@pytest.mark.parametrize("alpha", [1e2, 1e-2, 1e-6])
@pytest.mark.parametrize("nx", [10, 50, 200])
def test_mp_oscillates_above_two_over_gamma(nx, alpha):
    dt_max = indirect_ie_max_dt(alpha, nx)  # 2/γ_nx
    assert dt_max == pytest.approx(2 / mode_gammas(alpha, nx)[-1], rel=1e-15)
    assert oscillating_modes(0.5, 1.001 * dt_max, alpha, nx)[-1]
    assert not np.any(oscillating_modes(0.5, 0.999 * dt_max, alpha, nx))
    if nx == 50:  # the full transfer matrix agrees
        p = load_model("heat")
        assert ocpstab.analyse(p, 1.001 * dt_max, "MP", {"alpha": alpha}).oscillatory
        assert not ocpstab.analyse(p, 0.999 * dt_max, "MP", {"alpha": alpha}).oscillatory


@pytest.mark.parametrize("nx", [10, 50, 200])
def test_mp_rings_at_every_alpha_above_the_cfl_like_bound(nx):
    h = 1 / (nx + 1)
    dt_b = 2 / mode_rates(nx)[-1]  # = h²/(2 cos²(πh/2)): b_nx Δt = 2
    assert dt_b == pytest.approx(h**2 / (2 * np.cos(np.pi * h / 2) ** 2), rel=1e-12)
    b = mode_rates(nx)
    for dt in (1.001 * dt_b, 0.999 * dt_b, 10 * dt_b):
        kinds = [t.kind for t in alpha_thresholds(0.5, dt, nx)]
        assert kinds == ["always" if bk * dt >= 2 else "crossing" for bk in b]
    assert alpha_thresholds(0.5, 1.001 * dt_b, nx)[-1].kind == "always"
    assert alpha_thresholds(0.5, 0.999 * dt_b, nx)[-1].kind == "crossing"
    for alpha in (1e8, 1e2, 1e-2, 1e-6):
        assert oscillating_modes(0.5, 1.001 * dt_b, alpha, nx)[-1]


@pytest.mark.parametrize(("nx", "kappa"), [(5, 1.0), (5, 0.25), (10, 1.0), (10, 0.25), (10, 4.0), (20, 1.0)])
def test_indirect_ie_loses_the_dichotomy_exactly_above_two_over_gamma(nx, kappa):
    alpha = 1e-2
    p = load_model(f"heat:nx={nx}")
    dt_max = indirect_ie_max_dt(alpha, nx, kappa)
    h = 1 / (nx + 1)
    assert dt_max == pytest.approx(h**2 / (2 * kappa), rel=0.12)  # the CFL-like bound ~ h²/(2κ)
    N_lost, N_kept = int(np.floor(1 / dt_max)), int(np.ceil(1 / dt_max))
    lost = ocpstab.solve_indirect(p, 1 / N_lost, "iE", {"alpha": alpha, "kappa": kappa})
    kept = ocpstab.solve_indirect(p, 1 / N_kept, "iE", {"alpha": alpha, "kappa": kappa})
    assert lost.status is ocpstab.Status.DICHOTOMY_LOST and not lost.success
    assert kept.status is ocpstab.Status.SUCCESS
    assert dichotomy_lost_modes(0.0, 1 / N_lost, alpha, nx, kappa)[-1]
    assert not np.any(dichotomy_lost_modes(0.0, 1 / N_kept, alpha, nx, kappa))
    # the direct transcription's iE (the pairing (0, 1)) keeps it at any step
    d = ocpstab.solve_direct(p, 0.05, "iE", {"alpha": alpha, "kappa": kappa})
    assert d.success
    assert not np.any(dichotomy_lost_modes(0.0, 0.05, alpha, nx, kappa, "direct"))
    assert not np.any(oscillating_modes(0.0, 0.05, alpha, nx, kappa, "direct"))


@pytest.mark.parametrize(
    ("tau", "method", "dt"), [(0.5, "indirect", 0.01), (0.0, "indirect", 0.005), (0.25, "direct", 0.02)]
)
def test_alpha_thresholds_give_the_numeric_onset(tau, method, dt):
    nx = 5
    p = load_model("heat:nx=5")
    modes = alpha_thresholds(tau, dt, nx, 1.0, method)
    assert all(t.kind == "crossing" for t in modes)
    alpha_th = max(t.alpha for t in modes)
    assert alpha_th == modes[-1].alpha  # the stiffest mode oscillates first
    scheme = ocpstab.Scheme(tau) if method == "indirect" else ocpstab.Scheme(tau).direct_pairing()
    onset = ocpstab.theoretical_onset(p, dt, scheme)
    assert onset.kind == "crossing" and onset.alpha == pytest.approx(alpha_th, rel=1e-9)


def test_alpha_threshold_kinds():
    assert {t.kind for t in alpha_thresholds(0.0, 0.05, 20, 1.0, "direct")} == {"never"}
    top = alpha_thresholds(0.5, 0.01, 20)[-1]
    assert top.kind == "always" and top.alpha is None and top.k == 20
    assert alpha_thresholds(1.0, 0.05, 20, 1.0, "direct")[-1].kind == "always"


# ---------------------------------------------------------------------- the registry and bad input
def test_model_specs_with_options():
    assert model_options("heat") == {"nx": 50, "target": "step"}
    assert model_options("jellyfish") == {"final": "free"}
    assert load_model("heat") is load_model("heat:nx=50") is load_model("heat:target=step,nx=50")
    p = load_model("heat:nx=12,target=sine")
    assert p is load_model("heat: target = sine , nx=12")
    assert (p.nx, p.name, p.source) == (12, "heat:nx=12,target=sine", "heat:nx=12,target=sine")
    assert heat(nx=12, target="sine").name == p.name
    assert load_model(p.source) is p
    assert heat().name == "heat" and load_model("heat").source == "heat"


def test_file_specs_still_load(tmp_path):
    f = tmp_path / "mine.py"
    f.write_text("from ocpstab.models.heat import heat\n\ndef small():\n    return heat(nx=3)\n")
    assert load_model(f"{f}:small").nx == 3


@pytest.mark.parametrize(
    ("spec", "words"),
    [
        ("heat:nx=0", ["`nx`", ">= 1", "0"]),
        ("heat:nx=-3", ["`nx`", ">= 1"]),
        ("heat:nx=2.5", ["`nx`", "integer", "2.5"]),
        ("heat:nx=1e3", ["`nx`", "integer"]),
        ("heat:nx=abc", ["`nx`", "integer"]),
        (f"heat:nx={MAX_NX + 1}", ["`nx`", f"<= {MAX_NX}"]),
        ("heat:nx=10000000000", ["`nx`", f"<= {MAX_NX}"]),
        ("heat:target=square", ["`target`", "step, sine", "square"]),
        ("heat:kappa=2", ["unknown option `kappa`", "nx, target"]),
        ("heat:foo=1", ["unknown option `foo`"]),
        ("heat:nx", ["KEY=VALUE"]),
        ("heat:nx=", ["KEY=VALUE"]),
        ("heat:", ["KEY=VALUE"]),
        ("heat:nx=3,nx=4", ["`nx`", "twice"]),
        ("jellyfish:nx=3", ["unknown option `nx` of model 'jellyfish'", "its options: final"]),
    ],
)
def test_bad_model_specs(spec, words):
    with pytest.raises(ModelError) as info:
        load_model(spec)
    for w in words:
        assert w in str(info.value)


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"nx": 0}, ">= 1"),
        ({"nx": 2.5}, "integer"),
        ({"nx": True}, "integer"),
        ({"nx": MAX_NX + 1}, f"<= {MAX_NX}"),
        ({"target": "square"}, "`target`"),
        ({"target": 1}, "`target`"),
    ],
)
def test_bad_factory_arguments(kwargs, word):
    with pytest.raises(ModelError, match="option") as info:
        heat(**kwargs)
    assert word in str(info.value)


def test_bad_kappa_and_arguments_of_the_closed_forms():
    p = heat(nx=4)
    for bad in (0.0, -1.0):
        with pytest.raises(InputError, match="`kappa`"):
            p.values({"kappa": bad})
        with pytest.raises(InputError, match="`kappa`"):
            mode_rates(4, bad)
    with pytest.raises(InputError, match="`kappa`"):
        ocpstab.solve_indirect(p, 0.1, "MP", {"kappa": -1.0})
    with pytest.raises(InputError, match="`method`"):
        spectrum(0.5, 0.1, 1e-2, 4, 1.0, "shooting")
    with pytest.raises(InputError, match="`tau`"):
        spectrum(1.5, 0.1, 1e-2, 4)
    with pytest.raises(InputError, match="`dt`"):
        alpha_thresholds(0.5, 0.0, 4)
    with pytest.raises(InputError, match="`alpha`"):
        mode_gammas(-1.0, 4)
    with pytest.raises(ModelError, match="`nx`"):
        mode_rates(0)


def test_cli_bad_spec_is_one_line_exit_2():
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": str(root)}
    proc = subprocess.run(
        [sys.executable, "-m", "ocpstab", "models", "heat:nx=2.5"],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        cwd=root,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "`nx`" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize("method", ["indirect", "direct"])
def test_cli_json_matches_the_fully_discrete_modes(method, capsys):
    """``ocpstab solve heat:nx=20 ... --json -``, both methods: the per-mode discrete jellyfish to 1e-8."""
    from ocpstab.cli import main

    nx, tau, dt, alpha = 20, 0.5, 0.05, 1e-2
    N, h = round(1 / dt), 1 / (nx + 1)
    argv = ["solve", "heat:nx=20", "--method", method, "--tau", "0.5", "--alpha", str(alpha), "--dt", str(dt)]
    assert main([*argv, "--json", "-"]) == 0
    data = json.loads(capsys.readouterr().out)
    S, mu = basis(nx)
    vt = S @ step_target(nx)
    C, LJ, W = np.zeros((N + 1, nx)), np.zeros((N + 1, nx)), np.zeros((N, nx))
    for k in range(nx):
        C[:, k], LJ[:, k], W[:, k] = mode_indirect(mu[k], vt[k], alpha, dt, N, tau, tau)  # MP pairs with itself
    assert data["success"] and data["status"] == "success"
    assert close(np.array(data["x"]), C @ S, 1e-8)
    assert close(np.array(data["u"]), W @ S, 1e-8)
    assert close(np.array(data["lam"]), h * LJ @ S, 1e-8)
