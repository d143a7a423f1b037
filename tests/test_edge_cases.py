"""Edge cases found in review: false oscillation onsets, unbounded inputs, reporting details."""

from pathlib import Path

import numpy as np
import pytest

from ocpstab import IE, MP, InputError, ModelError, Status, solve_direct, solve_indirect
from ocpstab.models import load_model
from ocpstab.oscillation import observed_onset, oscillation_index, zigzag_amplitude
from ocpstab.sweep import parse_range, run_sweep

from .helpers import damped_pendulum, discrete_cost

ROOT = Path(__file__).resolve().parents[1]
DAMPED = f"{ROOT}/examples/models/damped_oscillator.py:damped_oscillator"


def test_a_flat_dip_of_a_smooth_curve_is_no_zigzag_but_an_alternation_is():
    # increments +5.4e-6, -4.7e-7, +2.0e-5: a curve that sits flat for one step (measured on the damped oscillator)
    dip = np.cumsum([0.0, 2.1e-4, 8.4e-5, 5.4e-6, -4.7e-7, 2.0e-5, 6.7e-5])
    assert np.all(zigzag_amplitude(dip) == 0.0)
    # a ramp of slope 1/11 per step plus ±0.1: increments 1/11 ± 0.2 alternate; the smallest is 0.2 − 1/11
    saw = np.linspace(0.0, 1.0, 12) + 0.1 * (-1.0) ** np.arange(12)
    assert zigzag_amplitude(saw).max() == pytest.approx(2 * 0.1 - 1 / 11, rel=1e-12)


def test_damped_oscillator_has_no_false_onset_near_alpha_0_02():
    problem = load_model(DAMPED)
    r = solve_indirect(problem, 0.1, IE, {"alpha": 0.0199})
    assert not oscillation_index(r).oscillatory
    onset = observed_onset(problem, 0.1, method="indirect", scheme=IE, alpha_range=(1e-6, 10.0))
    assert onset.observed_alpha is None or onset.observed_alpha < 1e-3


def test_an_isolated_oscillatory_alpha_is_skipped_and_named():
    """A solve callable that 'oscillates' at one isolated α and for good below 1e-3."""
    problem = load_model("jellyfish")
    real = solve_indirect(problem, 0.1, MP, {"alpha": 1e-4})  # oscillatory (α < α_th,MP = 2.5e-3)
    smooth = solve_indirect(problem, 0.1, MP, {"alpha": 1.0})

    def solve(dt, alpha):
        return real if (alpha < 1e-3 or 0.09 < alpha < 0.11) else smooth

    o = observed_onset(problem, 0.1, solve=solve, alpha_range=(1e-5, 0.8), scan_factor=2.0, rtol=1e-3, theory=False)
    assert o.observed_alpha is not None and 0.9e-3 < o.observed_alpha < 1.01e-3
    assert "isolated" in o.note


@pytest.mark.parametrize("rtol", [1e-16, 1e-300, 0.0, 1.0])
def test_onset_rtol_below_resolution_is_refused(rtol):
    with pytest.raises(InputError, match="rtol"):
        observed_onset(load_model("jellyfish"), 0.1, rtol=rtol)


def test_huge_grids_and_steps_are_refused_before_any_work(tmp_path):
    with pytest.raises(InputError, match="alpha"):
        parse_range("1e-3:1e-1:100000000", "alpha")
    with pytest.raises(InputError, match="dt"):
        run_sweep(load_model("jellyfish"), alpha=(1e-3, 1e-1, 2), dt=(1e-9, 1e-8, 2), out=tmp_path, jobs=1)
    assert not (tmp_path / "phase.jsonl").exists()


def test_repeated_methods_and_taus_are_solved_once():
    sweep = run_sweep(
        load_model("jellyfish"),
        methods=("indirect", "indirect"),
        taus=(0.5, 0.5),
        alpha=(1e-2, 1e-1, 2),
        dt=(0.1, 0.2, 2),
        jobs=1,
    )
    assert len(sweep.records) == 4 and any("repeated" in n for n in sweep.notes)


def test_dt_message_shows_enough_digits_and_accepted_dt_snaps_to_T_over_N(jelly):
    with pytest.raises(InputError, match=r"0\.100001"):
        solve_indirect(jelly, 0.100001, MP, {"alpha": 0.1})
    r = solve_indirect(jelly, 0.1 * (1 + 1e-11), MP, {"alpha": 0.1})
    assert r.t[-1] == 10.0 and r.dt == 0.1


def test_model_function_calling_sys_exit_is_a_model_error(tmp_path):
    path = tmp_path / "ext.py"
    path.write_text("import sys\n\ndef f():\n    sys.exit(3)\n")
    with pytest.raises(ModelError, match="SystemExit"):
        load_model(f"{path}:f")


def test_iterations_are_reported_or_none_never_a_false_zero(jelly):
    pend = load_model("pendulum")
    ipopt = solve_indirect(pend, 0.2, MP, {"alpha": 1e-2}, solver="ipopt")
    assert ipopt.success and ipopt.iterations > 0 and ipopt.stats["solver_status"] != "unknown"
    newton = solve_indirect(pend, 0.2, MP, {"alpha": 1e-2})
    assert newton.success and isinstance(newton.iterations, int) and newton.iterations > 0
    kinsol = solve_indirect(jelly, 0.1, MP, {"alpha": 0.1}, solver="kinsol")
    assert kinsol.success, kinsol.message
    assert kinsol.iterations is None  # KINSOL reports no count: None, not a made-up 0
    assert kinsol.to_dict()["iterations"] is None


@pytest.mark.parametrize("max_iter", [1, 3])
def test_failed_direct_solve_reports_the_true_cost_not_zero(max_iter):
    """Ipopt stopped early: the cost is the discrete cost at the returned point (from the model's L, φ)."""
    problem = damped_pendulum()
    r = solve_direct(problem, 0.05, MP, {"alpha": 0.05}, ipopt_options={"max_iter": max_iter})
    assert r.status is Status.SOLVER_FAILED and np.all(np.isfinite(r.x))
    assert r.cost != 0.0
    assert r.cost == pytest.approx(discrete_cost(problem, 0.5, 0.05, r.params, r.x, r.u), rel=1e-12)


SQRT_MODEL = '''
import casadi as ca
from ocpstab import Problem


def sqrt_drag() -> Problem:
    """x' = -sqrt(x) + u driven to a negative target: the solvers step outside x >= 0."""
    x, u, alpha = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("alpha")
    return Problem.define(
        name="sqrt_drag", states=x, controls=u, parameters=[(alpha, 1e-2, "control weight", True)],
        dynamics=-ca.sqrt(x) + u, running_cost=0.5 * (x + 2) ** 2 + 0.5 * alpha * u**2,
        initial_state=1.0, horizon=5.0,
    )
'''


@pytest.mark.parametrize("method", ["direct", "indirect"])
def test_a_model_evaluated_outside_its_domain_fails_quietly_with_the_reason(tmp_path, method):
    """NaN in the model's equations: a failed result (exit 1) and one summary line, no CasADi warnings."""
    import subprocess
    import sys

    (tmp_path / "sqrt_drag.py").write_text(SQRT_MODEL)
    cmd = [sys.executable, "-m", "ocpstab", "solve", "sqrt_drag.py:sqrt_drag", "--method", method, "--tau", "MP"]
    proc = subprocess.run([*cmd, "--alpha", "1e-4", "--dt", "0.1"], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 1, proc.stderr
    assert "WARNING" not in proc.stderr + proc.stdout
    assert proc.stderr == "" and len(proc.stdout.strip().splitlines()) == 1
    line = proc.stdout.strip()
    assert "success" not in line.split(":")[1].split(",")[0]
    if method == "indirect":
        assert "NaN at the returned point" in line
    else:
        assert "nonfinite" in line
