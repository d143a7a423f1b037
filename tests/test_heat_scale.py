"""The heat model at scale: the size cap, the indirect method's row order and AMD order, the one-step acceptance
of a linear-quadratic solve, the fast stability check, and the models listing of vector models.

References are independent of the code under test: the structural rank and diagonal of the assembled
Jacobian read with scipy, the direct method (Ipopt) for the indirect MP solution, the dense pencil
eigenvalues (`point_eigenvalues`) and numpy's eigenvalues of the transfer matrix for the fast spectra,
CasADi's own dense Jacobians for the sparse linearisation.
"""

from __future__ import annotations

import subprocess
import sys

import casadi as ca
import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import maximum_bipartite_matching

import ocpstab
from ocpstab._step import RKStep, parameter_vector, step_for
from ocpstab.commands.models import name_list
from ocpstab.errors import InputError
from ocpstab.linear._pencil import RATIONAL_MIN_NZ, point_eigenvalues, tau_eigenvalues
from ocpstab.linear.dichotomy import lq_dichotomy
from ocpstab.linear.linearise import _continuous, _jacobians, _zero_point, linearise_point, point_spectra
from ocpstab.methods import Direct, Indirect
from ocpstab.methods._cache import is_cached
from ocpstab.methods.indirect import _residual_and_jacobian
from ocpstab.models import load_model
from ocpstab.pipeline import MEMORY_CAP, memory_cap, memory_estimate
from ocpstab.scheme import MP, Scheme, as_scheme

ALPHA = {"alpha": 1e-2}


def _scipy(J: ca.DM) -> sp.csc_matrix:
    colind, row = J.sparsity().get_ccs()
    return sp.csc_matrix((np.array(J.nonzeros()), np.array(row), np.array(colind)), shape=J.shape)


# ---------------------------------------------------------------------- the size cap
def test_a_solve_above_the_cap_is_refused_up_front_with_the_size_estimate_and_cap():
    problem = load_model("heat:nx=500")
    N = 10_000
    method = Indirect()
    with pytest.raises(InputError) as info:
        ocpstab.solve(problem, 1.0 / N, MP, ALPHA, method=method)
    text = str(info.value)
    estimate = memory_estimate(problem, method, N)
    assert estimate > MEMORY_CAP  # the regime: tens of GB
    assert f"N = {N} steps" in text and "500 states" in text
    assert f"{estimate / 2**30:.3g} GiB" in text and "cap of 4 GiB" in text
    assert "OCPSTAB_MEMORY_CAP" in text and "fewer steps" in text
    assert not is_cached(method, problem, N)  # refused before anything was built


def test_the_cap_is_read_from_the_environment(monkeypatch):
    monkeypatch.delenv("OCPSTAB_MEMORY_CAP", raising=False)
    assert memory_cap() == MEMORY_CAP == 4 * 2**30
    for text, value in (("8G", 8 * 2**30), ("500M", 500 * 2**20), ("16GiB", 16 * 2**30), ("1e9", 1e9)):
        monkeypatch.setenv("OCPSTAB_MEMORY_CAP", text)
        assert memory_cap() == value
    monkeypatch.setenv("OCPSTAB_MEMORY_CAP", "none")
    assert memory_cap() == np.inf
    for bad in ("abc", "-3G", "0"):
        monkeypatch.setenv("OCPSTAB_MEMORY_CAP", bad)
        with pytest.raises(InputError, match="OCPSTAB_MEMORY_CAP must be a positive size"):
            memory_cap()


def test_a_lowered_cap_refuses_a_small_solve_and_a_solve_under_it_runs(monkeypatch):
    problem = load_model("heat:nx=8")
    estimate = memory_estimate(problem, Indirect(), 50)
    monkeypatch.setenv("OCPSTAB_MEMORY_CAP", str(int(estimate) - 1))
    with pytest.raises(InputError, match=r"above the cap"):
        ocpstab.solve_indirect(problem, 1 / 50, MP, ALPHA)
    monkeypatch.setenv("OCPSTAB_MEMORY_CAP", str(int(estimate) + 1))
    r = ocpstab.solve_indirect(problem, 1 / 50, MP, ALPHA)
    assert r.success, r.message


def test_a_transcription_above_the_cap_is_refused_before_it_is_built(monkeypatch):
    problem = load_model("heat:nx=8")
    estimate = memory_estimate(problem, Direct(), 50)
    monkeypatch.setenv("OCPSTAB_MEMORY_CAP", str(int(estimate) - 1))
    with pytest.raises(InputError, match=r"the direct solve .* above the cap"):
        ocpstab.transcribe_direct(problem, 50)
    assert not is_cached(Direct(), problem, 50)
    monkeypatch.setenv("OCPSTAB_MEMORY_CAP", str(int(estimate) + 1))
    assert ocpstab.transcribe_direct(problem, 50).N == 50


def test_the_advice_names_the_other_method_when_it_fits(monkeypatch):
    problem = load_model("heat:nx=100")
    N = 400
    natural = memory_estimate(problem, Indirect(ordering="natural"), N)
    direct = memory_estimate(problem, Direct(), N)
    assert direct < natural
    monkeypatch.setenv("OCPSTAB_MEMORY_CAP", str(int(direct) + 1))
    with pytest.raises(InputError) as info:
        ocpstab.solve(problem, 1 / N, MP, ALPHA, method=Indirect(ordering="natural"))
    assert "ordering='auto'" in str(info.value) and "or the direct method" in str(info.value)


def test_the_cli_refuses_it_with_exit_2_and_one_line():
    cmd = [sys.executable, "-m", "ocpstab", "solve", "heat:nx=500", "--dt", "1e-4", "--alpha", "0.01", "--tau", "MP"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "estimated to need" in lines[0] and "OCPSTAB_MEMORY_CAP" in lines[0]
    assert "Traceback" not in proc.stderr


def test_the_estimate_is_above_the_measured_memory_of_the_heat_solves():
    """Peak resident memory measured by benchmarks/bench_heat.py (MP, N = 400): the estimate covers it."""
    measured_mb = {("indirect", 50): 174, ("indirect", 100): 307, ("indirect", 200): 595, ("direct", 100): 235}
    for (name, nx), mb in measured_mb.items():
        method = Indirect() if name == "indirect" else Direct()
        estimate = memory_estimate(load_model(f"heat:nx={nx}"), method, 400)
        assert mb * 2**20 <= estimate <= 2 * mb * 2**20


# ---------------------------------------------------------------------- the indirect method's order
@pytest.mark.parametrize("scheme", [MP, "gauss2"])
def test_the_step_rows_put_a_structural_nonzero_on_every_diagonal_entry(scheme):
    """Rows ordered like the unknowns they pair with: the assembled Jacobian has a zero-free diagonal."""
    problem = load_model("heat:nx=6")
    step = step_for(as_scheme(scheme))
    layout = step.indirect_layout(problem, 7)
    jac = _residual_and_jacobian(problem, layout, step)[1]
    P = parameter_vector(problem, 0.1, as_scheme(scheme), problem.values(ALPHA))
    J = _scipy(jac(np.zeros(layout.size), P)[0])
    assert np.all(J.diagonal() != 0)
    assert np.all(maximum_bipartite_matching(J, perm_type="column") >= 0)  # full structural rank


def test_the_amd_order_gives_the_natural_orders_solution_and_the_direct_one():
    problem = load_model("heat:nx=12")
    N = 40
    amd = ocpstab.solve(problem, 1 / N, MP, ALPHA, method=Indirect(ordering="amd"))
    natural = ocpstab.solve(problem, 1 / N, MP, ALPHA, method=Indirect(ordering="natural"))
    direct = ocpstab.solve_direct(problem, 1 / N, MP, ALPHA)
    assert amd.success and natural.success and direct.success
    scale = np.abs(natural.x).max()
    for key in ("x", "u", "lam"):
        np.testing.assert_allclose(getattr(amd, key), getattr(natural, key), rtol=0, atol=1e-11 * max(1.0, scale))
        np.testing.assert_allclose(getattr(amd, key), getattr(direct, key), rtol=0, atol=1e-7)
    tr = ocpstab.transcribe(problem, N, Indirect(ordering="amd"))
    assert tr.order is not None and np.array_equal(np.sort(tr.order), np.arange(tr.size))
    assert ocpstab.transcribe(problem, N, Indirect(ordering="natural")).order is None


def test_ordering_auto_permutes_large_steps_only():
    assert ocpstab.transcribe(load_model("heat:nx=10"), 5, Indirect()).order is not None  # 30 unknowns per step
    assert ocpstab.transcribe(load_model("jellyfish"), 5, Indirect()).order is None
    with pytest.raises(InputError, match="`ordering` must be one of auto, amd, natural"):
        Indirect(ordering="metis")


def test_an_rk_solve_in_amd_order_satisfies_its_equations():
    problem = load_model("heat:nx=10")
    scheme = as_scheme("gauss2")
    r = ocpstab.solve(problem, 0.05, scheme, ALPHA, method=Indirect(ordering="amd"))
    ref = ocpstab.solve(problem, 0.05, scheme, ALPHA, method=Indirect(ordering="natural"))
    assert r.success and ref.success and isinstance(step_for(scheme), RKStep)
    np.testing.assert_allclose(r.x, ref.x, rtol=0, atol=1e-10)


def test_a_linear_quadratic_solve_takes_one_newton_step_checked_by_the_residual():
    r = ocpstab.solve_indirect(load_model("heat:nx=30"), 1 / 100, MP, ALPHA)
    assert r.success and r.iterations == 1
    assert r.residual <= r.stats["residual_tolerance"]
    assert "solved (1 Newton step on the linear equations" in r.message, r.message


# ---------------------------------------------------------------------- the stability check
@pytest.mark.parametrize("tau", [0.0, 0.3, 0.5, 1.0])
@pytest.mark.parametrize("dt", [0.01, 0.2])
@pytest.mark.parametrize("model", ["heat:nx=3", "heat:nx=6", "jellyfish"])
def test_the_step_eigenvalues_from_k_equal_the_pencils(model, tau, dt):
    """The rational map of K's eigenvalues against the dense pencil's two Schur complements, on small cases."""
    problem = load_model(model)
    values = problem.values({"alpha": 1e-3})
    scheme = Scheme(tau)
    jac = _zero_point(problem, dt, scheme, values)
    nz = 2 * problem.nx
    dense = point_eigenvalues(jac.A[0], jac.B[0], nz)
    fast = tau_eigenvalues(np.linalg.eigvals(_continuous(jac.blocks)[0]), dt, tau)
    finite = np.isfinite(dense)
    assert np.array_equal(finite, np.isfinite(fast))
    np.testing.assert_allclose(fast[finite], dense[finite], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("tau", [0.0, 0.25, 0.5])
def test_a_large_steps_fast_spectra_give_the_dense_verdict(tau):
    problem = load_model("heat:nx=40")
    assert 2 * problem.nx >= RATIONAL_MIN_NZ  # the fast path
    values = problem.values(ALPHA)
    dt = 0.02
    d, _ = point_spectra(problem, dt, Scheme(tau), values)
    jac = _zero_point(problem, dt, Scheme(tau), values)
    dense = point_eigenvalues(jac.A[0], jac.B[0], 2 * problem.nx)
    np.testing.assert_allclose(d, dense, rtol=1e-8, atol=1e-10)
    lin = linearise_point(problem, dt, Scheme(tau), values)
    np.testing.assert_allclose(
        np.abs(lin.eigenvalues[0]), np.sort(np.abs(np.linalg.eigvals(lin.M[0])))[::-1], rtol=1e-8
    )
    counts = lq_dichotomy(problem, dt, Scheme(tau), values)
    grow = int(np.sum(np.log(np.abs(dense)) > 1e-8))
    assert counts[0] == grow and counts[1] == problem.nx


def test_the_sparse_linearisation_equals_casadis_dense_jacobians():
    problem = load_model("pendulum")
    scheme = MP
    step = step_for(scheme)
    steps = step.functions(problem)
    P = parameter_vector(problem, 0.1, scheme, problem.values({}))
    rng = np.random.default_rng(3)
    nz, nl = 2 * problem.nx, problem.nu
    zp, zn, loc = rng.normal(size=nz), rng.normal(size=nz), rng.normal(size=nl)
    win = ca.SX.sym("w", 2 * nz + nl)
    r = steps.euler_lagrange(win, P)
    dense = ca.Function("d", [win], [ca.densify(ca.jacobian(r, win))])(np.concatenate([zp, loc, zn]))
    dense = np.asarray(dense)
    jac = _jacobians(problem, zp, zn, loc, P, step=step)
    np.testing.assert_array_equal(jac.A[0], dense[:, :nz])
    np.testing.assert_array_equal(jac.B[0], np.hstack([dense[:, nz + nl :], dense[:, nz : nz + nl]]))


# ---------------------------------------------------------------------- the models listing
def test_runs_of_indexed_names_are_listed_by_their_ends():
    assert name_list([f"y_{i}" for i in range(50)]) == "y_0 … y_49 (50)"
    assert name_list(["y[1]", "y[2]", "y[3]", "y[4]", "z"]) == "y[1] … y[4] (4), z"
    assert name_list(["a1", "a2", "a3"]) == "a1, a2, a3"  # short runs as they are
    assert name_list(["u_0", "u_1", "u_2", "u_3", "u_5"]) == "u_0 … u_3 (4), u_5"
    assert name_list(["x1", "x2", "y2", "vx2", "vy2"]) == "x1, x2, y2, vx2, vy2"


def test_the_models_command_lists_the_heat_states_on_a_short_line():
    proc = subprocess.run(
        [sys.executable, "-m", "ocpstab", "models", "heat"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 0
    line = next(ln for ln in proc.stdout.splitlines() if ln.strip().startswith("states"))
    assert line.strip() == "states y_0 … y_49 (50); controls u_0 … u_49 (50)"
