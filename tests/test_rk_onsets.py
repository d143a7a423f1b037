"""Observed oscillation onsets of every Runge–Kutta preset, both methods, against the closed-form theory.

On the jellyfish at Δt ∈ {0.02, 0.05, 0.1, 0.2}: the observed onset (`ocpstab.observed_onset`, bisection in log α
on the oscillation index) against `ocpstab.tableau.alpha_threshold` (the same-tableau indirect scheme) and
`direct_alpha_threshold` (the direct transcription, the pair (A, Ā)), closed forms computed from the stability
function and the stage determinant, never from a solve.

**Why the default index sees the onset late, and by how much.**  Just below α_th an eigenvalue e of the transfer
matrix has crossed to the negative axis, through 0 or through ∞, so ν = min(|e|, 1/|e|) is small.  Its alternating
mode lives in one boundary layer: e ∈ (−1, 0) decays away from t = 0 (the initial layer), e < −1 grows into t = T
(the terminal layer, ν = 1/|e| per step read backwards).  Along the layer its increments are d, νd, ν²d, …; the
index takes the smallest of three alternating increments over the component's range, so it is κν² with κ = |d| /
range.  In the initial layer the state's first step is its whole range (v goes from v_o = 0 to its outer value in
one step): κ = 1, and the index sees the mode once

    ν(α)² = threshold,   i.e. at ν = √threshold = 1e-3 for the default threshold 1e-6,

which lies below α_th by δ ≈ √threshold / s, s = |dν/d ln α| at α_th: 0.4 % for the mid-point family, 2.4 % for
Gauss3, 4.9 % for direct Hermite–Simpson, whose ν rises slowly below α_th.  Where R has a real pole but no real
zero (indirect radau1 and radau3) only the terminal layer carries the mode, κ < 1 (the control's last jump is a
fraction of its range that grows with Δt: 0.04 at Δt = 0.02, 0.35 at 0.2 for radau1), and the shortfall is
larger (1 % and 0.35 %).  The shortfall falls as √threshold: a sensitive index (threshold 1e-9) puts every onset
within 1 % of the theory (its shortfall is at most 0.15 %, direct Hermite–Simpson's).

**Where the mode stays invisible.**  For direct radau2 and direct Hermite–Simpson (lobatto3, and lobatto-iiib3 whose
pair is the same) ν never exceeds 0.02 below α_th and falls back to 0 like α as α → 0: the theory says oscillatory
for every α < α_th, the solutions show a zig-zag of at most ν² ≤ 4e-4 of the range (5e-5 for Hermite–Simpson),
and below a band of α the default index calls them smooth.  The last test solves there and checks that what the
index sees is the theory's ν².
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.optimize import brentq

import ocpstab
from ocpstab.oscillation import NOISE_RTOL, THRESHOLD, oscillation_index, zigzag_amplitude
from ocpstab.tableau import PRESETS, alpha_threshold, direct_alpha_threshold, direct_eigenvalues, indirect_eigenvalues

DTS = (0.02, 0.05, 0.1, 0.2)
METHODS = ("indirect", "direct")
CASES = [(name, method, dt) for name in PRESETS for method in METHODS for dt in DTS]
#: The index's defaults, and a sensitive one.  Its shortfall √1e-9 / s is at most 0.15 % (direct Hermite–Simpson);
#: below it the solves' round-off shows: with threshold 1e-12 / noise 1e-14 the smooth direct lobatto-iiib3 solve
#: at Δt = 0.02 and α = 1.01 α_th has index 3.6e-12 (its onset is then observed 42 % high), with 1e-10 / 1e-12
#: the smooth direct lobatto-iiib2 solve at Δt = 0.05 and α = 1e-6 has index 1.1e-10.
DEFAULT = {"threshold": THRESHOLD, "noise_rtol": NOISE_RTOL}
SENSITIVE = {"threshold": 1e-9, "noise_rtol": 1e-11}
#: The sensitive pass scans α down from 10 by 4 (the default index would need 2: direct Hermite–Simpson's mode is
#: visible to it only for α in (0.025, 0.94) α_th, below which ν falls back to 0 like α, so the persistence check
#: of a scan by 4, at α/4 and α/16, could refute the onset).
SCAN = 4.0


def theory(name: str, method: str, dt: float) -> float:
    """The closed-form onset α_th (0.0: no α oscillates)."""
    onset = alpha_threshold if method == "indirect" else direct_alpha_threshold
    return onset(PRESETS[name], dt)


def mode(name: str, method: str, dt: float, alpha: float) -> tuple[float, str] | None:
    """(ν, layer) of the alternating mode at α from the theory's eigenvalues; None when none is negative.

    ν = min(|e|, 1/|e|) of a negative eigenvalue e; the layer is ``initial`` when some negative e lies in (−1, 0)
    (it decays from t = 0), else ``terminal`` (e < −1 only: it decays backwards from t = T).
    """
    eigen = indirect_eigenvalues if method == "indirect" else direct_eigenvalues
    negative = [abs(e) for e in eigen(PRESETS[name], dt, alpha) if e < 0]
    if not negative:
        return None
    inside = [e for e in negative if e < 1]
    return (min(inside), "initial") if inside else (1 / max(negative), "terminal")


def _series(result: ocpstab.Result, component: str) -> np.ndarray:
    """The series the oscillation index calls `component` (``x[0]``, ``lam[0]``, ``u[0]``, ``u_stage2[0]``)."""
    name, j = component[:-1].split("[")
    if name.startswith("u_stage"):
        s = result.scheme.stages
        return result.u[int(name[len("u_stage") :]) - 1 :: s, int(j)]
    return getattr(result, name)[:, int(j)]


@dataclass(frozen=True)
class Window:
    """The zig-zag the index measured on one solve: its three increments and the component's range."""

    component: str
    time: float
    increments: tuple[float, float, float]
    span: float
    index: float

    @property
    def kappa(self) -> float:
        """The layer's jump (the largest increment) over the component's range."""
        return max(abs(d) for d in self.increments) / self.span

    @property
    def ratio(self) -> float:
        """Smallest over largest increment: ν² for a mode decaying by ν per step."""
        d = [abs(v) for v in self.increments]
        return min(d) / max(d)


def window(result: ocpstab.Result, threshold: float, noise_rtol: float) -> Window:
    idx = oscillation_index(result, threshold=threshold, noise_rtol=noise_rtol)
    y = _series(result, idx.component)
    a = zigzag_amplitude(y, noise_rtol=noise_rtol)
    k = int(np.argmax(a))  # window (y_k, …, y_{k+3}): increments d[k], d[k+1], d[k+2]
    d = np.diff(y)[k : k + 3]
    span = float(np.max(y) - np.min(y))
    assert a[k] / span == pytest.approx(idx.value, rel=1e-12)  # the window is the one the index reports
    return Window(idx.component, idx.time, tuple(float(v) for v in d), span, idx.value)


@dataclass(frozen=True)
class Measured:
    sensitive: ocpstab.ObservedOnset
    default: ocpstab.ObservedOnset | None  # only where the theory has an onset
    floor: float | None  # the sensitive index of the smooth solve at 2 α_th
    seen: Window | None  # what the default index saw at the lower end of its bracket


@pytest.fixture(scope="module")
def measure(jelly):
    """measure(name, method, dt) -> Measured, each solve made once for both indices (cached per case)."""

    @functools.cache
    def run(name: str, method: str, dt: float) -> Measured:
        memo: dict[float, ocpstab.Result] = {}

        def solve(step: float, alpha: float) -> ocpstab.Result:
            if alpha not in memo:
                memo[alpha] = ocpstab.solve(jelly, step, name, {"alpha": alpha}, method=method)
            return memo[alpha]

        sensitive = ocpstab.observed_onset(
            jelly, dt, method=method, scheme=name, solve=solve, rtol=5e-3, scan_factor=SCAN, theory=False, **SENSITIVE
        )
        th = theory(name, method, dt)
        if th == 0.0:
            return Measured(sensitive, None, None, None)
        # the default index on (0.9, 1) α_th: every default shortfall is below 6 %, and over the whole range the
        # sensitive pass found nothing oscillating above α_th (what the default index calls oscillatory, the
        # sensitive one does too: a lower threshold and a lower noise floor)
        default = ocpstab.observed_onset(
            jelly,
            dt,
            method=method,
            scheme=name,
            solve=solve,
            alpha_range=(0.9 * th, th),
            rtol=1e-5,
            theory=False,
            **DEFAULT,
        )
        floor = oscillation_index(solve(dt, 2 * th), **SENSITIVE).value
        seen = window(solve(dt, default.bracket[0]), **DEFAULT) if default.bracket else None
        return Measured(sensitive, default, floor, seen)

    return run


def _id(case) -> str:
    return f"{case[0]}-{case[1]}-dt{case[2]:g}"


ONSET_CASES = [c for c in CASES if theory(*c) > 0]


def test_the_grid_holds_onsets_and_schemes_that_never_oscillate():
    never = sorted({(n, m) for n, m, dt in CASES if theory(n, m, dt) == 0.0})
    assert len(ONSET_CASES) == 48 and len(never) == 8
    assert ("gauss2", "indirect") in never and ("lobatto3", "indirect") in never and ("radau3", "direct") in never
    assert all(math.isfinite(theory(*c)) for c in CASES)  # no scheme oscillates for every α here


# ---------------------------------------------------------------------- (a) a sensitive index: within 1 %
@pytest.mark.slow
@pytest.mark.parametrize("case", CASES, ids=_id)
def test_the_sensitive_index_finds_the_theory_onset_within_one_percent(measure, case):
    th = theory(*case)
    o = measure(*case).sensitive
    if th == 0.0:  # the theory says never: no solve of the range oscillates
        assert o.observed_alpha is None, o.note
        assert o.note.startswith("no oscillation found"), o.note
        return
    assert o.bracket is not None and o.bracket[1] / o.bracket[0] <= 1 + 5e-3, o.note
    assert abs(o.observed_alpha / th - 1) <= 0.01, (o.observed_alpha, th)
    # the index of the smooth solution at 2 α_th is round-off, well under the sensitive threshold
    assert measure(*case).floor < SENSITIVE["threshold"] / 10


# ---------------------------------------------------------------------- (b) the default index: where ν² = threshold
@pytest.mark.slow
@pytest.mark.parametrize("case", ONSET_CASES, ids=_id)
def test_the_default_index_sees_the_mode_once_kappa_nu_squared_reaches_the_threshold(measure, case):
    """At the default index's onset the theory's ν satisfies κν² = threshold, κ = 1 in the initial layer.

    Tolerance 1 %: the bracket (relative width 1e-5) moves ν² by at most 1e-5/δ ≤ 0.3 % for the smallest
    shortfall δ = 0.35 %, and the model neglects terms of relative size ν ≈ 1e-3 (the other mode, the outer
    solution's increments); a criterion off by a power of ν (ν or ν³ = threshold) would miss by a factor 1000.
    """
    name, method, dt = case
    th = theory(*case)
    m = measure(*case)
    o, seen = m.default, m.seen
    assert o.bracket is not None and seen is not None, o.note
    nu, layer = mode(name, method, dt, o.observed_alpha)
    threshold = DEFAULT["threshold"]
    # what the index measured is the theory's mode: three increments of one layer, falling by ν² over two steps
    assert seen.ratio == pytest.approx(mode(name, method, dt, o.bracket[0])[0] ** 2, rel=0.01)
    # an initial-layer jump is the component's whole range (a symmetric scheme has the same ν in the terminal layer,
    # where the last stage control's jump can be its whole range too); a terminal layer alone is a part of it
    expected = {"initial": (0.999, 1.0 + 1e-9), "terminal": (0.01, 0.99)}[layer]
    assert expected[0] <= seen.kappa <= expected[1], seen
    ends = (seen.time, 10.0 - seen.time) if layer == "initial" else (10.0 - seen.time,)  # T = 10
    assert min(ends) <= 3 * dt, seen
    assert seen.kappa * nu**2 == pytest.approx(threshold, rel=0.01)
    if layer == "initial":
        assert nu == pytest.approx(math.sqrt(threshold), rel=0.005)  # the criterion from the theory alone
    # hence the shortfall: the α where κ ν(α)² = threshold, from the theory's eigenvalues
    predicted = brentq(lambda a: seen.kappa * mode(name, method, dt, a)[0] ** 2 - threshold, th * 0.5, th * (1 - 1e-9))
    shortfall = 1 - o.observed_alpha / th
    assert shortfall == pytest.approx(1 - predicted / th, rel=0.01)
    assert 0.003 < shortfall < 0.06  # so the default index is not within 1 % everywhere


# ---------------------------------------------------------------------- (c) the shortfall falls as √threshold
TENTH = sorted({(n, m) for n, m, dt in ONSET_CASES if dt == 0.1})


@pytest.mark.slow
@pytest.mark.parametrize("scheme", TENTH, ids=lambda s: f"{s[0]}-{s[1]}")
def test_the_shortfall_falls_as_the_square_root_of_the_threshold(jelly, measure, scheme):
    name, method = scheme
    dt, th = 0.1, theory(name, method, 0.1)
    thresholds = [DEFAULT["threshold"], 1e-8, 1e-10]
    shortfalls = [1 - measure(name, method, dt).default.observed_alpha / th]
    for threshold in thresholds[1:]:
        o = ocpstab.observed_onset(
            jelly,
            dt,
            method=method,
            scheme=name,
            alpha_range=(0.9 * th, th),
            rtol=threshold * 1e3,
            threshold=threshold,
            noise_rtol=threshold / 100,
            theory=False,
        )
        shortfalls.append(1 - o.observed_alpha / th)
    slope = np.polyfit(np.log(thresholds), np.log(shortfalls), 1)[0]
    assert slope == pytest.approx(0.5, abs=0.02), shortfalls
    assert shortfalls[-1] < 0.01 * 0.1  # at 1e-10 every onset is within 0.1 % of the theory


# ---------------------------------------------------------------------- (d) where the mode is never visible
def _nu(name: str, method: str, dt: float, alpha: float) -> float:
    found = mode(name, method, dt, alpha)
    return math.nan if found is None else found[0]


FADING = [  # at Δt = 0.1: the onsets whose ν falls back towards 0 as α → 0 (below the default index's reach)
    s for s in TENTH if _nu(*s, 0.1, 1e-6) ** 2 < THRESHOLD / 10
]


def test_the_fading_modes_are_those_of_the_direct_radau2_and_hermite_simpson():
    assert FADING == [("lobatto-iiib3", "direct"), ("lobatto3", "direct"), ("radau2", "direct")]
    for name, method in FADING:  # the largest ν below α_th: at most 0.02, so the index stays under ν² ≤ 4e-4
        alphas = np.geomspace(1e-6, theory(name, method, 0.1) * (1 - 1e-9), 100)
        peak = max(_nu(name, method, 0.1, a) for a in alphas)
        assert 5e-3 < peak < 2e-2, (name, peak)


@pytest.mark.slow
@pytest.mark.parametrize("scheme", FADING, ids=lambda s: f"{s[0]}-{s[1]}")
def test_below_its_band_the_mode_is_in_theory_and_too_small_for_the_default_index(jelly, scheme):
    """Well below α_th the theory says oscillatory, the default index says smooth: it sees a zig-zag of ν²."""
    name, method = scheme
    dt, th = 0.1, theory(name, method, 0.1)
    alphas = np.geomspace(1e-6, th * (1 - 1e-9), 100)
    peak = alphas[int(np.nanargmax([_nu(name, method, dt, a) for a in alphas]))]
    alpha = brentq(lambda a: _nu(name, method, dt, a) ** 2 - THRESHOLD / 10, 1e-6, peak)
    nu, layer = mode(name, method, dt, alpha)
    assert layer == "initial" and nu**2 == pytest.approx(THRESHOLD / 10)
    r = ocpstab.solve(jelly, dt, name, {"alpha": alpha}, method=method)
    assert r.success
    assert not oscillation_index(r, **DEFAULT).oscillatory
    seen = window(r, **SENSITIVE)
    assert seen.kappa == pytest.approx(1.0, abs=1e-3) and seen.index == pytest.approx(nu**2, rel=0.01)
