"""Runge–Kutta and collocation schemes in `ocpstab reproduce`: every preset both ways, and phase panels.

Beyond the paper.  For each preset of `ocpstab.tableau.PRESETS`, the same-tableau indirect scheme and the direct
transcription (whose costates follow Hager's adjoint tableau, docs/theory-rk.md) on the jellyfish:

- the nodal order: the tableau's, beside the slope of the max error of x against the closed form over a few steps;
- the oscillation onset at Δt = 0.1: the closed forms of `ocpstab.tableau` (`alpha_threshold`,
  `direct_alpha_threshold`, `oscillation_onset_gamma_dt`) beside the observed onset (`ocpstab.observed_onset`);
- where the indirect scheme loses the dichotomy (`dichotomy_loss_intervals`), each end checked by a solve on either
  side, and the direct transcription checked at the smallest α;
- how visible the oscillatory mode is to the oscillation index: the theory's eigenvalue ν (the negative one, or its
  inverse) at the observed onset.  The index sees the mode once κν² reaches its threshold, κ the layer's jump over
  the component's range, 1 in the initial layer (tests/test_rk_onsets.py derives and checks it); ν_max, the largest
  ν below the onset, bounds the zig-zag (ν² of the range) of the schemes whose ν falls back to 0 as α → 0;

and (α, Δt) phase panels of four schemes on the jellyfish and the pendulum, indirect and direct.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ocpstab import ObservedOnset, Problem, Result, observed_onset, oscillation_index, solve
from ocpstab._io import write_json
from ocpstab.models import load_model
from ocpstab.onset import log_bisection
from ocpstab.oscillation import THRESHOLD, zigzag_amplitude
from ocpstab.tableau import (
    PRESETS,
    alpha_threshold,
    dichotomy_loss_intervals,
    direct_alpha_threshold,
    direct_eigenvalues,
    indirect_eigenvalues,
    oscillation_onset_gamma_dt,
)

from .figures import PAPER_DT, save
from .plan import FULL, Plan
from .rk_report import rk_report

__all__ = ["COLUMNS", "LABELS", "PHASE_SCHEMES", "mode", "rk_study"]

METHODS = ("indirect", "direct")
#: The schemes of the phase panels, one per behaviour on the jellyfish (docs/reproduction.md says why), by the
#: preset names the sweep records; and their names in the figure and the report.
PHASE_SCHEMES = ("gauss2", "radau2", "lobatto3", "lobatto2")
LABELS = {
    "gauss2": "gauss2",
    "radau2": "radau2",
    "lobatto3": "hermite-simpson (lobatto3)",
    "lobatto2": "trapezoidal (lobatto2)",
}
#: Steps on [0, 2] of the coarsest order solve, by the tableau's order (the errors stay above round-off).
_BASE_STEPS = {1: 32, 2: 16, 3: 8, 4: 8, 5: 4, 6: 4}
#: The jellyfish at which the orders are measured (as examples/rk_orders.py).
_ORDER_VALUES = {"alpha": 0.5, "T": 2.0}
#: The smallest α of the dichotomy checks and of the theory's ν_max.
_ALPHA_MIN = 1e-6
#: The onset scan's factor, with one persistence check: the default index sees direct Hermite–Simpson's mode only
#: for α in (0.025, 0.94) α_th at Δt = 0.1 (below, ν falls back to 0 like α).  The first oscillatory scan point a
#: lies in (α_th/4, α_th), so its check a/4 > 0.0625 α_th is inside the band; a second, a/16, could fall below it.
_SCAN = 4.0


def _closed_onset(name: str, method: str, dt: float) -> float | None:
    """α_th of the closed form; None when no α oscillates."""
    th = (alpha_threshold if method == "indirect" else direct_alpha_threshold)(PRESETS[name], dt)
    return th if th > 0 else None


def _alpha_of_gamma_dt(g: float, dt: float) -> float:
    """The jellyfish's α (m = b = 1) at which γΔt = g: γ² = 1 + 1/α."""
    return 1.0 / ((g / dt) ** 2 - 1.0)


def mode(name: str, method: str, dt: float, alpha: float) -> tuple[float, str] | None:
    """(ν, layer) of the jellyfish's alternating mode from the theory's eigenvalues; None if none is negative.

    ν = min(|e|, 1/|e|) of a negative eigenvalue e.  ``initial``: some negative e lies in (−1, 0), the mode decays
    from t = 0; ``terminal``: e < −1 only, it decays backwards from t = T.
    """
    eigen = indirect_eigenvalues if method == "indirect" else direct_eigenvalues
    negative = [abs(e) for e in eigen(PRESETS[name], dt, alpha) if e < 0]
    if not negative:
        return None
    inside = [e for e in negative if e < 1]
    return (min(inside), "initial") if inside else (1.0 / max(negative), "terminal")


# ---------------------------------------------------------------------- orders
def _orders(problem: Problem, plan: Plan) -> list[dict[str, Any]]:
    """Per preset: the max nodal error of x against the closed form at a few steps, both ways, and its slope."""
    rows = []
    T = _ORDER_VALUES["T"]
    for name, tableau in PRESETS.items():
        steps = [_BASE_STEPS[tableau.order] * 2**k for k in range(plan.rk_order_levels)]
        h = np.array([T / n for n in steps])
        row: dict[str, Any] = {"scheme": name, "stages": tableau.stages, "order": tableau.order, "dt": h.tolist()}
        for method in METHODS:
            errors = []
            for n in steps:
                r = solve(problem, T / n, name, _ORDER_VALUES, method=method)
                errors.append(float(np.max(np.abs(r.x - problem.exact(r.t, r.params)["x"]))))
            row[method] = {"errors": errors, "slope": float(np.polyfit(np.log(h), np.log(errors), 1)[0])}
        rows.append(row)
    return rows


# ---------------------------------------------------------------------- what the index saw
def _series(result: Result, component: str) -> np.ndarray:
    """The series the oscillation index names `component` (``x[0]``, ``lam[0]``, ``u[0]``, ``u_stage2[0]``)."""
    name, j = component[:-1].split("[")
    if name.startswith("u_stage"):
        s = result.scheme.stages
        return result.u[int(name[len("u_stage") :]) - 1 :: s, int(j)]
    return getattr(result, name)[:, int(j)]


def _seen(result: Result) -> dict[str, Any]:
    """The zig-zag the default index measured: component, time, κ (jump over range) and the increments' ratio."""
    idx = oscillation_index(result)
    y = _series(result, idx.component)
    k = int(np.argmax(zigzag_amplitude(y)))
    d = np.abs(np.diff(y)[k : k + 3])
    span = float(np.max(y) - np.min(y))
    return {
        "component": idx.component,
        "time": idx.time,
        "index": idx.value,
        "kappa": float(d.max() / span),
        "ratio": float(d.min() / d.max()),
    }


def _visibility(name: str, method: str, dt: float, th: float, onset: ObservedOnset, problem: Problem) -> dict[str, Any]:
    """ν at both ends of the observed bracket, κ, the shortfall predicted from κν² = threshold, and ν_max."""
    lo, hi = onset.bracket
    seen = _seen(solve(problem, dt, name, {"alpha": lo}, method=method))
    nu_lo, layer = mode(name, method, dt, lo)
    found = mode(name, method, dt, hi)
    kappa = seen["kappa"]

    def visible(alpha: float) -> bool:
        m = mode(name, method, dt, alpha)
        return m is not None and kappa * m[0] ** 2 > THRESHOLD

    top = th * (1 - 1e-12)
    predicted = log_bisection(visible, (0.5 * th, top), 1e-9, grid=[top, 0.5 * th])
    alphas = np.geomspace(_ALPHA_MIN, top, 80)
    nus = [m[0] for m in (mode(name, method, dt, float(a)) for a in alphas) if m is not None]
    at_min = mode(name, method, dt, _ALPHA_MIN)
    return {
        "nu": [nu_lo, found[0] if found else 0.0],
        "layer": layer,
        "seen": seen,
        "shortfall": 1 - onset.observed_alpha / th,
        "predicted_shortfall": None if predicted.alpha is None else 1 - predicted.alpha / th,
        "nu_max": float(max(nus)),
        "nu_at_alpha_min": None if at_min is None else at_min[0],
    }


# ---------------------------------------------------------------------- onsets and the dichotomy
def _onsets(problem: Problem, plan: Plan) -> list[dict[str, Any]]:
    """Per preset and method at Δt = 0.1: the closed-form onset, the observed one, and the mode's visibility."""
    dt = PAPER_DT
    rows = []
    for name, tableau in PRESETS.items():
        for method in METHODS:
            th = _closed_onset(name, method, dt)
            o = observed_onset(
                problem, dt, method=method, scheme=name, rtol=plan.rk_onset_rtol, theory=False,
                alpha_range=plan.rk_onset_alpha, scan_factor=_SCAN, confirm=1,
            )  # fmt: skip
            if method == "indirect":
                g = oscillation_onset_gamma_dt(tableau)
                gamma_dt = None if math.isinf(g) else g
            else:
                gamma_dt = None if th is None else dt * math.sqrt(1.0 + 1.0 / th)
            row = {
                "scheme": name,
                "method": method,
                "dt": dt,
                "theory": th,
                "gamma_dt": gamma_dt,
                "observed": o.observed_alpha,
                "bracket": list(o.bracket) if o.bracket else None,
                "solves": o.solves,
                "note": o.note,
            }
            if th is not None and o.bracket is not None:
                row["visibility"] = _visibility(name, method, dt, th, o, problem)
            rows.append(row)
    return rows


def _dichotomy(problem: Problem) -> list[dict[str, Any]]:
    """The indirect scheme's loss intervals in γΔt, each end checked by a solve on either side (Δt = 0.1)."""
    dt = PAPER_DT
    g_max = dt * math.sqrt(1.0 + 1.0 / _ALPHA_MIN)
    rows = []
    for name, tableau in PRESETS.items():
        intervals = dichotomy_loss_intervals(tableau)
        checks = []
        for left, right in intervals:
            inside = 1.25 * left if math.isinf(right) else math.sqrt(left * right)
            for g, lost in ((0.8 * left, False), (inside, True)):
                r = solve(problem, dt, name, {"alpha": _alpha_of_gamma_dt(g, dt)}, method="indirect")
                checks.append({"gamma_dt": g, "expected_lost": lost, "status": r.status.value})
        if not intervals:
            r = solve(problem, dt, name, {"alpha": _ALPHA_MIN}, method="indirect")
            checks.append({"gamma_dt": g_max, "expected_lost": False, "status": r.status.value})
        r = solve(problem, dt, name, {"alpha": _ALPHA_MIN}, method="direct")
        direct = {"gamma_dt": g_max, "expected_lost": False, "status": r.status.value}
        agree = all((c["status"] == "dichotomy_lost") == c["expected_lost"] for c in [*checks, direct])
        rows.append(
            {
                "scheme": name,
                "intervals": [[a, None if math.isinf(b) else b] for a, b in intervals],
                "checks": checks,
                "direct": direct,
                "agree": agree,
            }
        )
    return rows


# ---------------------------------------------------------------------- phase panels
#: Marker of each observed class, and the background of each theory class.
_OBSERVED = {
    "smooth": ("tab:blue", "o"),
    "oscillatory": ("tab:orange", "^"),
    "unstable": ("tab:red", "s"),
    "failed": ("k", "x"),
}
_THEORY = {"oscillatory": "#fdd9b5", "unstable": "#f4b6b6"}
COLUMNS = (("jellyfish", "indirect"), ("jellyfish", "direct"), ("pendulum", "indirect"), ("pendulum", "direct"))


def _sweeps(plan: Plan, jobs: int | None) -> dict[str, Any]:
    """The (α, Δt) sweeps of the panel schemes, both ways, on the jellyfish and the pendulum."""
    import functools

    from ocpstab.sweep import run_sweep

    grids = {
        "jellyfish": (plan.rk_phase_alpha, plan.rk_phase_dt),
        "pendulum": (plan.rk_pendulum_alpha, plan.rk_pendulum_dt),
    }
    out = {}
    for model, (alpha, dt) in grids.items():
        out[model] = run_sweep(
            load_model(model),
            factory=functools.partial(load_model, model),
            methods=METHODS,
            taus=PHASE_SCHEMES,
            alpha=alpha,
            dt=dt,
            jobs=jobs if jobs is not None else plan.jobs,
        )
    return out


def _theory_lines(plan: Plan) -> list[dict[str, Any]]:
    """The jellyfish's closed-form onsets α_th(Δt) of the panel schemes, on a fine Δt grid (None: no onset)."""
    dts = np.geomspace(plan.rk_phase_dt[0], plan.rk_phase_dt[1], 40)
    lines = []
    for name in PHASE_SCHEMES:
        for method in METHODS:
            alpha = [_closed_onset(name, method, float(d)) for d in dts]
            lines.append({"scheme": name, "method": method, "dt": dts.tolist(), "alpha": alpha})
    return lines


def _counts(records: Mapping[str, list[dict[str, Any]]]) -> dict[str, dict[str, Any]]:
    """Per panel: the observed classes, and the points whose observed class is the theory's."""
    out = {}
    for model, recs in records.items():
        for name in PHASE_SCHEMES:
            for method in METHODS:
                sel = [r for r in recs if r["tau"] == name and r["method"] == method]
                classes = {c: sum(1 for r in sel if r["observed_class"] == c) for c in _OBSERVED}
                agree = sum(1 for r in sel if r["observed_class"] == r["theory_class"])
                theory_osc = sum(1 for r in sel if r["theory_class"] == "oscillatory")
                out[f"{model} {method} {name}"] = {
                    "points": len(sel),
                    "observed": classes,
                    "agree": agree,
                    "theory_oscillatory": theory_osc,
                    "max_index": max(
                        (r["oscillation_index"] for r in sel if r["success"] and math.isfinite(r["oscillation_index"])),
                        default=None,
                    ),
                }
    return out


def _ticks(ax: Any, records: list[dict[str, Any]]) -> None:
    """Decades of α and the grid's Δt as the ticks, no minor ticks (also much faster to draw than log locators)."""
    from matplotlib.ticker import FixedLocator, NullLocator

    alphas = [r["alpha"] for r in records]
    decades = 10.0 ** np.arange(math.floor(math.log10(min(alphas))), math.ceil(math.log10(max(alphas))) + 1)
    dts = sorted({r["dt"] for r in records})
    ax.xaxis.set_major_locator(FixedLocator(decades))
    ax.yaxis.set_major_locator(FixedLocator(dts))
    ax.yaxis.set_major_formatter(lambda v, _pos: f"{v:.3g}")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_minor_locator(NullLocator())
    # room around the grid, and a band above it for a panel's note
    ax.set_xlim(min(alphas) / 2.5, max(alphas) * 2.5)
    ax.set_ylim(min(dts) / 1.2, max(dts) * max(1.15, (max(dts) / min(dts)) ** 0.2))


def _figure(
    records: Mapping[str, list[dict[str, Any]]],
    lines: list[dict[str, Any]],
    folder: Path,
    metadata: Mapping[str, str] | None,
) -> list[str]:
    """Four schemes (rows) by model and method (columns): observed classes over the theory's, onset lines."""
    from ocpstab.plots import plt

    fig, axes = plt.subplots(len(PHASE_SCHEMES), len(COLUMNS), figsize=(13.5, 12.5), sharex="col", sharey="col")
    handles: dict[str, Any] = {}
    for i, name in enumerate(PHASE_SCHEMES):
        for j, (model, method) in enumerate(COLUMNS):
            ax = axes[i, j]
            sel = [r for r in records[model] if r["tau"] == name and r["method"] == method]
            for cls, color in _THEORY.items():
                pts = [(r["alpha"], r["dt"]) for r in sel if r["theory_class"] == cls]
                if pts:
                    a, d = zip(*pts)
                    h = ax.scatter(a, d, s=130, marker="s", c=color, lw=0, zorder=1)
                    handles.setdefault(f"theory: {cls}", h)
            for cls, (color, marker) in _OBSERVED.items():
                pts = [(r["alpha"], r["dt"]) for r in sel if r["observed_class"] == cls]
                if pts:
                    a, d = zip(*pts)
                    h = ax.scatter(a, d, s=22, c=color, marker=marker, lw=1, zorder=3)
                    handles.setdefault(f"observed {cls}", h)
            ax.set_xscale("log")
            ax.set_yscale("log")
            _ticks(ax, records[model])
            if model == "jellyfish":
                line = next(c for c in lines if c["scheme"] == name and c["method"] == method)
                a = np.array([np.nan if v is None else v for v in line["alpha"]])
                if np.any(np.isfinite(a)):
                    (h,) = ax.plot(a, line["dt"], "k-", lw=1.4, zorder=2)
                    handles.setdefault("closed-form onset α_th(Δt)", h)
                else:
                    box = {"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.85}
                    ax.text(0.03, 0.975, "theory: no onset", transform=ax.transAxes, fontsize=8, style="italic",
                            va="top", bbox=box, zorder=6)  # fmt: skip
            if i == 0:
                ax.set_title(f"{model}, {method}", fontsize=11)
            if j == 0:
                ax.set_ylabel(f"{LABELS[name]}\nΔt", fontsize=10)
            if i == len(PHASE_SCHEMES) - 1:
                ax.set_xlabel("α")
            ax.grid(alpha=0.3)
    labels = list(handles)
    fig.legend([handles[k] for k in labels], labels, loc="lower center", ncol=4, fontsize=9, frameon=False)
    fig.suptitle(
        "Runge–Kutta schemes: observed class (markers) over the theory's (background squares); "
        "jellyfish T = 10, pendulum T = 4"
    )
    fig.tight_layout(rect=(0, 0.05, 1, 0.98))
    return save(fig, folder, "rk_phase", metadata)


def rk_study(
    folder: Path, plan: Plan = FULL, jobs: int | None = None, metadata: Mapping[str, str] | None = None
) -> dict[str, Any]:
    """Every number and figure of the report's Runge–Kutta section.

    Returns
    -------
    dict
        ``files``, ``orders``, ``onsets``, ``dichotomy``, ``phase`` (per panel counts) and ``report`` (its lines).
    """
    problem = load_model("jellyfish")
    orders = _orders(problem, plan)
    onsets = _onsets(problem, plan)
    dichotomy = _dichotomy(problem)
    sweeps = _sweeps(plan, jobs)
    records = {model: s.records for model, s in sweeps.items()}
    lines = _theory_lines(plan)
    files = _figure(records, lines, folder, metadata)
    data = {
        "orders": orders,
        "onset_alpha": list(plan.rk_onset_alpha),
        "onsets": onsets,
        "dichotomy": dichotomy,
        "phase": {
            "schemes": list(PHASE_SCHEMES),
            "labels": dict(LABELS),
            "columns": [list(c) for c in COLUMNS],
            "grids": {
                "jellyfish": {"alpha": list(plan.rk_phase_alpha), "dt": list(plan.rk_phase_dt)},
                "pendulum": {"alpha": list(plan.rk_pendulum_alpha), "dt": list(plan.rk_pendulum_dt)},
            },
            "counts": _counts(records),
            "theory_lines": lines,
            "records": records,
        },
    }
    write_json(folder / "rk_phase.json", data)
    return {**data, "files": [*files, "rk_phase.json"], "report": rk_report(data)}
