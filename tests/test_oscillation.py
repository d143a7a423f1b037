"""The oscillation index and the observed onset, against closed forms and the transfer matrix's theory."""

import numpy as np
import pytest

from ocpstab import IE, MP, Scheme, solve_indirect
from ocpstab.models.jellyfish import alpha_threshold, direct_alpha_threshold
from ocpstab.oscillation import is_oscillatory, observed_onset, oscillation_index, zigzag_amplitude

from .conftest import PAPER

RNG = np.random.default_rng(12345)


def noisy(arr, level):
    arr = np.asarray(arr, dtype=float)
    return arr * (1 + level * RNG.standard_normal(arr.shape))


def test_synthetic_sequences():
    k = np.arange(41)
    assert oscillation_index({"x": (-1.0) ** k}).value == pytest.approx(1.0)  # pure period 2: amplitude = range
    assert oscillation_index({"x": np.sin(2 * np.pi * k / 12)}).value == 0.0  # resolved oscillation: no zig-zag
    jump = np.r_[np.zeros(37), 1e-4, 1e-2, 1.0, 1.0]  # a one-step monotone layer
    assert oscillation_index({"x": jump}).value == 0.0
    bump = np.exp(-((k - 20) ** 2) / 4.0)  # a single extremum
    assert oscillation_index({"x": bump}).value == 0.0
    zig = np.r_[np.zeros(30), 0.0, 1e-3, -1e-2, 1.0]  # alternating layer, zig-zag amplitude 1e-3 of the range 1.01
    assert oscillation_index({"x": zig}).value == pytest.approx(1e-3 / 1.01)
    assert zigzag_amplitude([1.0, 2.0, 1.0]).size == 0


@pytest.mark.parametrize("alpha", [1e-8, 1e-4, 1e-2, 1.0, 1e2])
def test_closed_form_samples_are_not_oscillatory(jelly, alpha):
    values = {**PAPER, "alpha": alpha}
    for N in (50, 200, 2000):
        t = np.linspace(0, values["T"], N + 1)
        ex = jelly.exact(t, values)
        assert oscillation_index(ex).value == 0.0
        assert not is_oscillatory({k: noisy(v, 1e-12) for k, v in ex.items()})


@pytest.mark.parametrize("scheme", [MP, IE, Scheme(0.0, 1.0)])
@pytest.mark.parametrize("dt", [0.02, 0.1, 0.2])
def test_solutions_above_threshold_are_not_oscillatory(jelly, scheme, dt):
    th = alpha_threshold(scheme.tau_x, dt) if not scheme.is_partitioned else 1e-6
    for factor in (1.5, 10.0):
        r = solve_indirect(jelly, dt, scheme, {"alpha": factor * th})
        assert r.success, r.message
        idx = oscillation_index(r)
        assert idx.value == 0.0 and not idx.oscillatory
        perturbed = {"x": noisy(r.x, 1e-12), "lam": noisy(r.lam, 1e-12), "u": noisy(r.u, 1e-12)}
        assert not is_oscillatory(perturbed)


@pytest.mark.parametrize("scheme", [MP, IE])
@pytest.mark.parametrize("dt", [0.05, 0.1])
def test_solutions_below_threshold_are_oscillatory(jelly, scheme, dt):
    th = alpha_threshold(scheme.tau_x, dt)
    r = solve_indirect(jelly, dt, scheme, {"alpha": 0.9 * th})
    assert r.success, r.message
    idx = oscillation_index(r)
    assert idx.oscillatory and idx.value > 100 * idx.threshold  # clearly above, 10 % below the threshold
    if scheme is IE:  # only the growing mode 1/(1 - gamma dt) < 0 alternates: a layer at t = T
        assert idx.time > PAPER["T"] - 3 * dt


def test_bad_input():
    with pytest.raises(ValueError, match="threshold"):
        oscillation_index({"x": np.zeros(5)}, threshold=0.0)
    with pytest.raises(ValueError, match="trajectory"):
        oscillation_index({"y": np.zeros(5)})
    with pytest.raises(ValueError, match="trajectory"):
        oscillation_index([1.0, 2.0])


# ---------------------------------------------------------------------- onset (the expensive part)
DTS = [0.02, 0.05, 0.1, 0.2]


@pytest.mark.parametrize("dt", DTS)
@pytest.mark.parametrize("tau", [0.5, 0.0])
def test_indirect_onset_within_5_percent(jelly, tau, dt):
    o = observed_onset(jelly, dt, method="indirect", scheme=tau)
    theory = alpha_threshold(tau, dt)
    assert o.theory_alpha == pytest.approx(theory, rel=1e-10)
    assert o.observed_alpha is not None
    assert 0.95 * theory <= o.observed_alpha <= theory * (1 + 1e-6)
    lo, hi = o.bracket
    assert lo < hi <= lo * (1 + 1e-3)


@pytest.mark.parametrize("dt", DTS)
def test_direct_mp_onset_within_5_percent(jelly, dt):
    o = observed_onset(jelly, dt, method="direct", scheme=MP)
    theory = direct_alpha_threshold(0.5, dt)
    assert theory == pytest.approx(alpha_threshold(0.5, dt), rel=1e-14)
    assert o.theory_alpha == pytest.approx(theory, rel=1e-10)
    assert 0.95 * theory <= o.observed_alpha <= theory * (1 + 1e-6)


@pytest.mark.parametrize("dt", [0.02, 0.2])
def test_direct_ie_has_no_onset(jelly, dt):
    o = observed_onset(jelly, dt, method="direct", scheme=IE, alpha_range=(1e-6, 10.0))
    assert o.observed_alpha is None and o.theory_alpha is None and o.bracket is None
    assert "no oscillation found in [1e-06, 10]" in o.note


def test_onset_with_a_user_solve(jelly):
    """The partitioned stand-in for direct MP, given as a callable, equals the method's own solve."""
    calls = []

    def solve(dt, alpha):
        calls.append(alpha)
        return solve_indirect(jelly, dt, Scheme(0.5, 0.5), {"alpha": alpha})

    o = observed_onset(jelly, 0.1, solve=solve, scheme=MP, method="indirect")
    ref = observed_onset(jelly, 0.1, method="indirect", scheme=MP)
    assert o.observed_alpha == ref.observed_alpha and o.solves == len(calls)


def test_onset_bad_input(jelly):
    with pytest.raises(ValueError, match="alpha_range"):
        observed_onset(jelly, 0.1, alpha_range=(1e-2, 1e-3))
    with pytest.raises(ValueError, match="method"):
        observed_onset(jelly, 0.1, method="shooting")
    with pytest.raises(ValueError, match="dt"):
        observed_onset(jelly, 0.3)


@pytest.mark.parametrize("method,theory", [("indirect", alpha_threshold), ("direct", direct_alpha_threshold)])
def test_quarter_tau_onset_within_5_percent(jelly, method, theory):
    o = observed_onset(jelly, 0.2, method=method, scheme=0.25)
    ref = theory(0.25, 0.2)
    assert 0.95 * ref <= o.observed_alpha <= ref * (1 + 1e-6)
