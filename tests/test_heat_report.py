"""The heat-equation section of `ocpstab reproduce` (ocpstab.paper.heat): its claims against independent references.

The references are built here: the rates from a numpy Laplacian's eigenvalues, each mode's 2 × 2 transfer
matrix written out by hand for MP, indirect iE and the direct iE pairing (symplectic Euler), and the fully
discrete solution of each mode assembled and solved with scipy (tests/test_heat.py's `mode_indirect`).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

import ocpstab
from ocpstab.models import load_model
from ocpstab.models.heat import heat_exact
from ocpstab.paper import QUICK
from ocpstab.paper.heat import heat_study, mode_index, observed_class, per_mode_class, ringing_share
from ocpstab.paper.heat_report import report_lines

from .test_heat import basis, laplacian, mode_indirect, step_target


# ---------------------------------------------------------------------- independent references
def gammas(alpha: float, nx: int) -> np.ndarray:
    """γ_k = √(b_k² + 1/α), b_k the eigenvalues of −L (numpy), increasing."""
    b = np.sort(np.linalg.eigvalsh(-laplacian(nx)))
    return np.sqrt(b * b + 1.0 / alpha)


def mode_matrix(panel: tuple[str, str], b: float, alpha: float, dt: float) -> np.ndarray:
    """One mode's transfer matrix (x_{n−1}, λ_{n−1}) ↦ (x_n, λ_n), from its homogeneous discrete equations

    (x_n − x_{n−1})/Δt = −b x_{n−τ} − λ_{n−τλ}/α,   (λ_n − λ_{n−1})/Δt = b λ_{n−τλ} − x_{n−τ}

    (those of `mode_indirect` with v_t = 0, u eliminated), τλ = τ for the indirect scheme and τλ = 1 − τ for
    the direct transcription (direct iE: the pairing (0, 1), symplectic Euler).
    """
    method, scheme = panel
    tau = {"MP": 0.5, "iE": 0.0}[scheme]
    tl = tau if method == "indirect" else 1.0 - tau
    # unknowns z = (x, λ): E z_n = F z_{n−1} with x_{n−τ} = τ x_{n−1} + (1 − τ) x_n, λ_{n−τλ} likewise
    E = np.array(
        [[1 + dt * b * (1 - tau), dt * (1 - tl) / alpha], [dt * (1 - tau), 1 - dt * b * (1 - tl)]], dtype=float
    )
    F = np.array([[1 - dt * b * tau, -dt * tl / alpha], [-dt * tau, 1 + dt * b * tl]], dtype=float)
    return np.linalg.solve(E, F)


def hand_class(panel: tuple[str, str], alpha: float, dt: float, nx: int) -> str:
    """unstable (a mode without one eigenvalue inside and one outside), oscillatory (a negative one), smooth."""
    lost = osc = False
    for b in np.sort(np.linalg.eigvalsh(-laplacian(nx))):
        e = np.linalg.eigvals(mode_matrix(panel, b, alpha, dt))
        assert np.all(np.abs(e.imag) <= 1e-9 * np.abs(e).max())
        e = e.real
        lost |= not ((abs(e[0]) > 1) != (abs(e[1]) > 1))
        osc |= bool(np.any(e < 0))
    return "unstable" if lost else "oscillatory" if osc else "smooth"


PANELS = (("indirect", "MP"), ("indirect", "iE"), ("direct", "iE"))


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    folder = tmp_path_factory.mktemp("heat")
    return folder, heat_study(folder, QUICK)


# ---------------------------------------------------------------------- the per-mode theory the section uses
def test_hand_transfer_matrices_are_the_closed_forms():
    """MP: (2 ± γΔt)/(2 ∓ γΔt); indirect iE: 1/(1 ∓ γΔt); direct iE: a positive reciprocal pair."""
    for b, alpha, dt in [(10.0, 1e-2, 0.02), (1e4, 1e-6, 1e-3), (3.0, 1.0, 0.5)]:
        g = np.sqrt(b * b + 1 / alpha) * dt
        mp = np.sort(np.linalg.eigvals(mode_matrix(("indirect", "MP"), b, alpha, dt)).real)
        assert np.allclose(mp, np.sort([(2 + g) / (2 - g), (2 - g) / (2 + g)]), rtol=1e-9)
        ie = np.sort(np.linalg.eigvals(mode_matrix(("indirect", "iE"), b, alpha, dt)).real)
        assert np.allclose(ie, np.sort([1 / (1 - g), 1 / (1 + g)]), rtol=1e-9)
        d = np.linalg.eigvals(mode_matrix(("direct", "iE"), b, alpha, dt)).real
        assert np.all(d > 0) and d.prod() == pytest.approx(1.0, rel=1e-9)


@pytest.mark.parametrize("panel", PANELS)
def test_per_mode_class_is_the_hand_transfer_matrices(panel):
    nx = 50
    for alpha in (1e-10, 1e-8, 1e-6, 1e-2, 1.0):
        for dt in (3e-5, 8e-5, 1.5e-4, 2.7e-4, 5e-4, 0.02):
            assert per_mode_class(*panel, dt, alpha, nx) == hand_class(panel, alpha, dt, nx), (alpha, dt)


def test_direct_ie_never_rings_nor_loses_the_dichotomy():
    """The pairing (0, 1) at every mode of nx = 50 over 12 decades of α and 5 of Δt."""
    for alpha in np.geomspace(1e-10, 1e2, 7):
        for dt in np.geomspace(1e-6, 0.1, 6):
            assert hand_class(("direct", "iE"), alpha, dt, 50) == "smooth"


def test_ie_bound_is_two_over_gamma_and_about_h2_over_2():
    for nx in (5, 10, 20, 50):
        g = gammas(1e-2, nx)[-1]
        h = 1 / (nx + 1)
        below, above = 0.999 * 2 / g, 1.001 * 2 / g
        assert hand_class(("indirect", "iE"), 1e-2, below, nx) != "unstable"
        assert hand_class(("indirect", "iE"), 1e-2, above, nx) == "unstable"
        assert 2 / g == pytest.approx(h * h / 2, rel=0.07)


def test_gauss2_never_changes_sign_nor_damps_the_stiff_modes(quick):
    """R(z) = 1 + z bᵀ(I − zA)⁻¹1 of the 2-stage Gauss tableau (typed from its closed form): R(−x) > 0 for
    every x > 0 and R(−x) → 1; and the section's gauss2 rows do not oscillate."""
    r3 = np.sqrt(3.0) / 6
    A, b = np.array([[0.25, 0.25 - r3], [0.25 + r3, 0.25]]), np.array([0.5, 0.5])

    def R(z):
        return 1 + z * b @ np.linalg.solve(np.eye(2) - z * A, np.ones(2))

    xs = np.geomspace(1e-3, 1e8, 400)
    assert all(R(-x) > 0 for x in xs) and R(-1e8) == pytest.approx(1.0, abs=1e-6)
    assert R(-1.0) == pytest.approx((1 - 1 / 2 + 1 / 12) / (1 + 1 / 2 + 1 / 12), rel=1e-12)
    _, d = quick
    rows = [r for r in d["table"] if r["scheme"] == "gauss2"]
    assert rows and all(r["success"] and r["index"] <= 1e-6 for r in rows)


# ---------------------------------------------------------------------- the section's numbers (quick run)
def test_ie_status_follows_the_numpy_bound(quick):
    _, d = quick
    ie = [r for r in d["bound"] if (r["method"], r["scheme"]) == ("indirect", "iE")]
    assert len(ie) == len(QUICK.heat_bound_nx) * len(QUICK.heat_bound_factors)
    for r in ie:
        bound = 2 / gammas(d["bound_alpha"], r["nx"])[-1]
        assert r["dt"] == pytest.approx(r["T"] / r["N"], rel=1e-12)
        assert r["status"] == ("dichotomy_lost" if r["dt"] > bound else "success"), r
    assert {r["dt"] > 2 / gammas(d["bound_alpha"], r["nx"])[-1] for r in ie} == {True, False}  # both sides


def test_bound_and_phase_theory_classes_are_the_hand_ones(quick):
    _, d = quick
    for r in d["bound"]:
        assert r["theory_class"] == hand_class((r["method"], r["scheme"]), d["bound_alpha"], r["dt"], r["nx"]), r
    for r in d["phase"]:  # the sweep's class comes from the transfer matrix of the whole problem
        assert r["theory_class"] == hand_class((r["method"], r["scheme"]), r["alpha"], r["dt"], QUICK.heat_nx), r
    assert {r["theory_class"] for r in d["phase"]} == {"smooth", "oscillatory", "unstable"}


def test_ringing_counts_are_gamma_dt_above_two(quick):
    _, d = quick
    nx = QUICK.heat_nx
    excited = np.abs(basis(nx)[0] @ step_target(nx)) > 1e-12
    for g in d["ringing"]:
        rings = gammas(g["alpha"], nx) * QUICK.heat_dt > 2
        assert g["formula_ringing"] == rings.tolist()
        assert g["ringing_all"] == rings.sum() and g["ringing_excited"] == (rings & excited).sum()
        assert g["excited"] == excited.tolist()


def test_table_errors_against_the_hand_discrete_modes(quick):
    """The τ-scheme rows: the error of y against the closed form, from the fully discrete modes solved by scipy."""
    _, d = quick
    nx, dt = QUICK.heat_nx, QUICK.heat_dt
    N = round(1 / dt)
    S, mu = basis(nx)
    vt = S @ step_target(nx)
    t = np.linspace(0.0, 1.0, N + 1)
    checked = 0
    for r in d["table"]:
        if r["scheme"] not in ("MP", "iE") or not r["success"]:
            continue
        tau = {"MP": 0.5, "iE": 0.0}[r["scheme"]]
        tau_lam = tau if r["method"] == "indirect" else 1 - tau
        C = np.column_stack([mode_indirect(mu[k], vt[k], r["alpha"], dt, N, tau, tau_lam)[0] for k in range(nx)])
        exact = heat_exact(t, {"kappa": 1.0, "alpha": r["alpha"], "T": 1.0}, nx=nx)["x"]
        err = np.max(np.abs(C @ S - exact)) / np.max(np.abs(exact))
        assert r["error_y"] == pytest.approx(err, rel=1e-6), r
        checked += 1
    assert checked == 6  # MP both ways and direct iE, at each α (indirect iE lost the dichotomy)
    lost = [r for r in d["table"] if (r["method"], r["scheme"]) == ("indirect", "iE")]
    assert all(r["status"] == "dichotomy_lost" for r in lost)  # Δt = 0.02 is far above 2/γ_nx


@pytest.mark.slow
def test_full_grid_claims_direct_ie_against_mp():
    """At nx = 50, Δt = 0.02 (the full plan's table): direct iE beats MP at α = 1e-6, MP beats it at 1e-2."""
    nx, dt, N = 50, 0.02, 50
    S, mu = basis(nx)
    vt = S @ step_target(nx)
    t = np.linspace(0.0, 1.0, N + 1)
    err = {}
    for alpha in (1e-2, 1e-6):
        exact = heat_exact(t, {"kappa": 1.0, "alpha": alpha, "T": 1.0}, nx=nx)["x"]
        for name, tau, tau_lam in (("MP", 0.5, 0.5), ("direct iE", 0.0, 1.0)):
            C = np.column_stack([mode_indirect(mu[k], vt[k], alpha, dt, N, tau, tau_lam)[0] for k in range(nx)])
            err[alpha, name] = np.max(np.abs(C @ S - exact)) / np.max(np.abs(exact))
    assert err[1e-6, "direct iE"] < 0.2 * err[1e-6, "MP"]
    assert err[1e-2, "MP"] < 0.2 * err[1e-2, "direct iE"]


# ---------------------------------------------------------------------- MP's ring, mode by mode
@pytest.mark.slow
@pytest.mark.parametrize("alpha", [1e-2, 1e-6])
def test_mp_rings_exactly_where_gamma_dt_exceeds_two(alpha):
    """The full plan's grid: each excited mode of the hand discrete solution alternates iff γ_kΔt > 2, and so
    does the section's `mode_index` of the solver's solution."""
    nx, dt, N = 50, 0.02, 50
    S, mu = basis(nx)
    vt = S @ step_target(nx)
    rings = gammas(alpha, nx) * dt > 2
    excited = np.abs(vt) > 1e-12
    for k in np.flatnonzero(excited):
        c = mode_indirect(mu[k], vt[k], alpha, dt, N, 0.5, 0.5)[0]
        dc = np.diff(c)
        alternates = np.all(dc[1:5] * dc[:4] < 0)  # the ring launched at t = 0
        assert alternates == rings[k], k
    r = ocpstab.solve(load_model("heat"), dt, "MP", {"alpha": alpha}, method="indirect")
    seen = mode_index(r, nx) > 1e-6
    assert np.array_equal(seen[excited], rings[excited])


def test_mode_index_on_a_synthetic_trajectory():
    """y = S c with mode 3 alternating and the others smooth: only mode 3's index is positive."""
    nx, N = 6, 40
    S, _ = basis(nx)
    t = np.linspace(0, 1, N + 1)
    C = np.column_stack([np.exp(-(k + 1) * t) for k in range(nx)])
    C[:, 2] += 0.3 * (-0.9) ** np.arange(N + 1)
    fake = type("R", (), {"x": C @ S, "lam": 0 * C @ S, "u": (C @ S)[1:]})()  # what mode_index reads
    idx = mode_index(fake, nx)
    assert idx[2] > 0.1 and np.all(idx[[0, 1, 3, 4, 5]] == 0.0)


def test_ringing_share_is_zero_or_one_at_the_extremes():
    nx = 10
    dt_none = 0.5 / gammas(1e-2, nx)[-1]  # γ_kΔt < 2 for every k: no mode rings
    assert ringing_share("indirect", "MP", dt_none, 1e-2, nx, 40 * dt_none) == 0.0
    dt_all = 3.0 / gammas(1e-2, nx)[0]  # γ_1Δt > 2: every mode rings
    assert ringing_share("indirect", "MP", dt_all, 1e-2, nx, 40 * dt_all) == pytest.approx(1.0, rel=1e-12)


def test_observed_class_of_a_lost_dichotomy_and_a_smooth_solve():
    p = load_model("heat:nx=5")
    bound = 2 / gammas(1e-2, 5)[-1]
    T = 10 * bound
    lost = ocpstab.solve(p, T / 8, "iE", {"alpha": 1e-2, "T": T}, method="indirect")
    kept = ocpstab.solve(p, T / 20, "iE", {"alpha": 1e-2, "T": T}, method="direct")
    assert observed_class(lost)[0] == "unstable"
    assert observed_class(kept)[0] == "smooth"


def test_report_states_the_bound_plainly_only_when_it_holds(quick):
    _, d = quick
    text = "\n".join(d["report"])
    assert "returns `dichotomy_lost` at every point above the bound and succeeds at every point below it" in text
    rows = [dict(r) for r in d["bound"]]
    flip = next(r for r in rows if (r["method"], r["scheme"]) == ("indirect", "iE") and r["ratio"] < 1)
    flip["status"] = "dichotomy_lost"
    text = "\n".join(report_lines({**d, "bound": rows}))
    assert "does NOT follow the bound" in text and "at every point above the bound" not in text


def test_the_full_plan_solves_in_a_single_threaded_interpreter(quick, monkeypatch):
    """`heat_single_threaded_blas`: the same numbers from a fresh interpreter with its BLAS on one thread."""
    import json

    from ocpstab.paper.heat import BLAS_THREADS, _compute_single_threaded

    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    table, kept, ringing, bound, phase = _compute_single_threaded(QUICK, None)
    _, d = quick
    assert "OPENBLAS_NUM_THREADS" not in os.environ and BLAS_THREADS[0] == "OPENBLAS_NUM_THREADS"  # ours untouched
    for key, mine in (("table", table), ("ringing", ringing), ("bound", bound), ("phase", phase["records"])):
        assert json.dumps(mine, sort_keys=True, default=str) == json.dumps(d[key], sort_keys=True, default=str), key
    mp = kept["indirect MP"]
    assert mp.x.shape == (round(1 / QUICK.heat_dt) + 1, QUICK.heat_nx) and mp.success
