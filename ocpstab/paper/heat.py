"""The heat equation in `ocpstab reproduce`: a stiff problem, mode by mode, beyond the paper.

The built-in `heat` model (`ocpstab.models.heat`) is a sum of independent jellyfish, one per sine mode k,
with b_k = κ μ_k and γ_k = √(b_k² + 1/α).  The section shows

- the mid-point rule (Crank–Nicolson) ringing in the stiff modes, in the solution and mode by mode, beside
  the per-mode formula γ_kΔt > 2 and what the oscillation index sees;
- indirect implicit Euler losing the dichotomy above Δt = 2/γ_nx ≈ h²/(2κ), solved on both sides of it for
  several nx (the (nx, Δt) phase diagram);
- the τ-schemes and two Runge–Kutta schemes side by side on one grid, against the closed form;
- the (α, Δt) phase diagram at one nx: solves on a coarse grid (`ocpstab.sweep.run_sweep`) over the
  per-mode theory drawn densely.

Where a solve is not the point the per-mode closed forms are used (`mode_gammas`, `oscillating_modes`,
`dichotomy_lost_modes`, `indirect_ie_max_dt`).
"""

from __future__ import annotations

import functools
import os
import pickle
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ocpstab import oscillation_index, solve
from ocpstab.models import load_model
from ocpstab.models.heat import (
    dichotomy_lost_modes,
    heat_exact,
    indirect_ie_max_dt,
    mode_gammas,
    oscillating_modes,
    sine_basis,
    target_modes,
)
from ocpstab.oscillation import THRESHOLD
from ocpstab.sweep import classify, run_sweep

from .figures import save
from .heat_figures import PANELS, phase_figure, ringing_figure
from .heat_report import report_lines
from .plan import FULL, Plan

__all__ = ["SCHEMES", "heat_study", "mode_index", "observed_class", "per_mode_class", "ringing_share"]

#: (method, scheme) of the side-by-side table, in its order.
SCHEMES = (
    ("direct", "iE"),
    ("direct", "MP"),
    ("indirect", "iE"),
    ("indirect", "MP"),
    ("direct", "radau2"),
    ("direct", "gauss2"),
)
#: State τ of the τ-schemes by name.
TAU = {"MP": 0.5, "iE": 0.0}
#: The control weight of the (nx, Δt) diagram and of the iE bound.
BOUND_ALPHA = 1e-2
#: The environment variables that fix the BLAS libraries' thread counts when numpy is imported.
BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def _model(nx: int) -> str:
    return f"heat:nx={nx}"


def _excited(nx: int) -> np.ndarray:
    """The modes the step target excites (the odd ones: the even ones stay at rest)."""
    return np.abs(target_modes(nx)) > 1e-12


def mode_index(result, nx: int) -> np.ndarray:
    """The oscillation index of each mode's own coordinates (c_k, λ_k, w_k) = (S y, S λ / h, S u), k = 1 … nx."""
    S, h = sine_basis(nx), 1.0 / (nx + 1)
    C, LJ, W = result.x @ S, result.lam @ S / h, result.u @ S
    return np.array([oscillation_index({"x": C[:, k], "lam": LJ[:, k], "u": W[:, k]}).value for k in range(nx)])


def ringing_share(method: str, scheme: str, dt: float, alpha: float, nx: int, T: float) -> float:
    """How much of the closed-form solution the modes that ring carry: max |y_ring| / max |y| on the step grid.

    y_ring is the part of the closed form y = S c in the modes with a negative eigenvalue (per-mode formula).
    """
    ring = oscillating_modes(TAU[scheme], dt, alpha, nx, 1.0, method)
    if not ring.any():
        return 0.0
    S = sine_basis(nx)
    y = heat_exact(np.linspace(0.0, T, round(T / dt) + 1), {"kappa": 1.0, "alpha": alpha, "T": T}, nx=nx)["x"]
    return float(np.max(np.abs((y @ S)[:, ring] @ S[ring, :])) / np.max(np.abs(y)))


def per_mode_class(method: str, scheme: str, dt: float, alpha: float, nx: int) -> str:
    """The theory class of a τ-scheme point from the per-mode formulas: unstable, oscillatory or smooth."""
    tau = TAU[scheme]
    if np.any(dichotomy_lost_modes(tau, dt, alpha, nx, 1.0, method)):
        return "unstable"
    return "oscillatory" if np.any(oscillating_modes(tau, dt, alpha, nx, 1.0, method)) else "smooth"


# ---------------------------------------------------------------------- the side-by-side table
def observed_class(result) -> tuple[str, float]:
    """The observed class of a solve (as the sweep's: unstable, failed, oscillatory, smooth) and its index."""
    osc = oscillation_index(result)
    if result.status.value == "dichotomy_lost":
        return "unstable", osc.value
    if not result.success:
        return "failed", osc.value
    return ("oscillatory" if osc.oscillatory else "smooth"), osc.value


def _row(method: str, scheme: str, alpha: float, problem, r) -> dict[str, Any]:
    osc = oscillation_index(r)
    exact = r.closed_form.get("exact") if r.closed_form else None
    nx = problem.nx
    row: dict[str, Any] = {
        "method": method,
        "scheme": scheme,
        "alpha": alpha,
        "dt": r.dt,
        "status": r.status.value,
        "success": r.success,
        "index": osc.value,
        "index_where": osc.component,
        "index_time": osc.time,
        "observed_class": observed_class(r)[0],
        "max_abs_y": float(np.max(np.abs(r.x))),
        "error_y": None,
        "error_u": None,
    }
    if exact is not None:
        row["error_y"] = float(np.max(np.abs(r.x - exact["x"])) / np.max(np.abs(exact["x"])))
        row["error_u"] = float(np.max(np.abs(r.u - exact["u"])) / np.max(np.abs(exact["u"])))
    if scheme in TAU:  # the per-mode formulas
        tau = TAU[scheme]
        row["modes_ringing"] = int(np.sum(oscillating_modes(tau, r.dt, alpha, nx, 1.0, method)))
        row["modes_lost"] = int(np.sum(dichotomy_lost_modes(tau, r.dt, alpha, nx, 1.0, method)))
        row["theory_class"] = per_mode_class(method, scheme, r.dt, alpha, nx)
    else:  # a Runge–Kutta scheme: the transfer matrix of the point
        row["theory_class"] = classify(method, problem, r)["theory_class"]
    return row


def _table(plan: Plan) -> tuple[list[dict[str, Any]], dict[float, dict[str, Any]]]:
    problem = load_model(_model(plan.heat_nx))
    rows, kept = [], {}
    for alpha in plan.heat_alphas:
        for method, scheme in SCHEMES:
            r = solve(problem, plan.heat_dt, scheme, {"alpha": alpha}, method=method)
            rows.append(_row(method, scheme, alpha, problem, r))
            kept.setdefault(alpha, {})[f"{method} {scheme}"] = r
    return rows, kept


def _modes(nx: int, dt: float, alpha: float, mp, die) -> dict[str, Any]:
    """MP's ring mode by mode at one α: the formula γ_kΔt > 2 against each mode's own index."""
    excited = _excited(nx)
    formula = oscillating_modes(0.5, dt, alpha, nx)
    idx_mp, idx_die = mode_index(mp, nx), mode_index(die, nx)
    seen = idx_mp > THRESHOLD
    whole = oscillation_index(mp)
    half = mp.t <= 0.5 * mp.t[-1]
    ends = {}
    for name, sel in (("start", half), ("end", ~half)):
        o = oscillation_index({"x": mp.x[sel], "t": mp.t[sel]})
        ends[name] = {"index": o.value, "where": o.component, "time": o.time}
    return {
        "nx": nx,
        "dt": dt,
        "alpha": alpha,
        "gamma_dt": (mode_gammas(alpha, nx) * dt).tolist(),
        "excited": excited.tolist(),
        "formula_ringing": formula.tolist(),
        "mode_index_mp": idx_mp.tolist(),
        "mode_index_direct_ie": idx_die.tolist(),
        "ringing_all": int(formula.sum()),
        "ringing_excited": int((formula & excited).sum()),
        "excited_count": int(excited.sum()),
        "seen_excited": int((seen & excited).sum()),
        "agree_excited": int(np.sum((seen == formula) & excited)),
        "first_ringing_mode": int(np.argmax(formula)) + 1 if formula.any() else None,
        "index": {"value": whole.value, "where": whole.component, "time": whole.time},
        "ends": ends,
        "direct_ie_modes_alternating": int(np.sum((idx_die > THRESHOLD) & excited)),
        "direct_ie_index": oscillation_index(die).value,
    }


def _ringing(plan: Plan, kept: Mapping[float, Mapping[str, Any]]) -> list[dict[str, Any]]:
    """MP's ring at every α of the table, mode by mode; direct iE beside it."""
    return [
        _modes(plan.heat_nx, plan.heat_dt, alpha, kept[alpha]["indirect MP"], kept[alpha]["direct iE"])
        for alpha in plan.heat_alphas
    ]


# ---------------------------------------------------------------------- the iE bound: the (nx, Δt) diagram
def _bound_points(plan: Plan) -> list[dict[str, Any]]:
    """Solves on both sides of Δt = 2/γ_nx for each nx (T = steps · 2/γ_nx, so N is the same for every nx)."""
    rows = []
    for nx in plan.heat_bound_nx:
        problem = load_model(_model(nx))
        bound = indirect_ie_max_dt(BOUND_ALPHA, nx)
        T = plan.heat_bound_steps * bound
        for factor in plan.heat_bound_factors:
            N = round(plan.heat_bound_steps / factor)
            dt = T / N
            for method, scheme in PANELS:
                r = solve(problem, dt, scheme, {"alpha": BOUND_ALPHA, "T": T}, method=method)
                observed, index = observed_class(r)
                ring = oscillating_modes(TAU[scheme], r.dt, BOUND_ALPHA, nx, 1.0, method) & _excited(nx)
                seen = mode_index(r, nx) > THRESHOLD if r.success and ring.any() else np.zeros(nx, bool)
                rows.append(
                    {
                        "nx": nx,
                        "method": method,
                        "scheme": scheme,
                        "dt": r.dt,
                        "N": N,
                        "T": T,
                        "bound": bound,
                        "ratio": r.dt / bound,
                        "h2_over_2": 0.5 / (nx + 1) ** 2,
                        "status": r.status.value,
                        "oscillation_index": index,
                        "observed_class": observed,
                        "theory_class": per_mode_class(method, scheme, r.dt, BOUND_ALPHA, nx),
                        "ringing_share": ringing_share(method, scheme, r.dt, BOUND_ALPHA, nx, T),
                        "ringing_excited": int(ring.sum()),
                        "ringing_seen": int((ring & seen).sum()),
                    }
                )
    return rows


# ---------------------------------------------------------------------- the (α, Δt) diagram
def _phase(plan: Plan, jobs: int | None) -> dict[str, Any]:
    nx = plan.heat_nx
    problem, factory = load_model(_model(nx)), functools.partial(load_model, _model(nx))
    common = {"dt": plan.heat_phase_dt, "overrides": {"T": plan.heat_phase_T}, "factory": factory}
    jobs = jobs if jobs is not None else 1  # see `heat_study`: serial unless asked
    ind = run_sweep(problem, methods=("indirect",), taus=(0.5, 0.0), alpha=plan.heat_phase_alpha, jobs=jobs, **common)
    dire = run_sweep(problem, methods=("direct",), taus=(0.0,), alpha=plan.heat_phase_direct_alpha, jobs=jobs, **common)
    records = []
    for r in [*ind.records, *dire.records]:
        scheme = {0.5: "MP", 0.0: "iE"}[r["tau"]]
        records.append(
            {
                **{k: r[k] for k in ("method", "alpha", "dt", "N", "status", "oscillation_index")},
                "scheme": scheme,
                "observed_class": r["observed_class"],
                "theory_class": r["theory_class"],
                "per_mode_class": per_mode_class(r["method"], scheme, r["dt"], r["alpha"], nx),
                "ringing_share": ringing_share(r["method"], scheme, r["dt"], r["alpha"], nx, plan.heat_phase_T),
            }
        )
    return {"nx": nx, "T": plan.heat_phase_T, "records": records, "seconds": ind.seconds + dire.seconds}


def _agreement(records: list[dict[str, Any]]) -> dict[str, dict[str, int]]:
    out = {}
    for method, scheme in PANELS:
        sel = [r for r in records if r["method"] == method and r["scheme"] == scheme]
        out[f"{method} {scheme}"] = {
            "points": len(sel),
            "observed_is_theory": sum(r["observed_class"] == r["theory_class"] for r in sel),
            "theory_is_per_mode": sum(r["theory_class"] == r.get("per_mode_class", r["theory_class"]) for r in sel),
        }
    return out


# ---------------------------------------------------------------------- the study
def _compute(plan: Plan, jobs: int | None) -> tuple:
    """Every solve of the section: the table, the ring mode by mode, the (nx, Δt) points, the (α, Δt) sweep."""
    table, kept = _table(plan)
    ringing = _ringing(plan, kept)
    bound = _bound_points(plan)
    phase = _phase(plan, jobs)
    return table, kept[min(kept)], ringing, bound, phase


#: What the fresh interpreter of `_compute_single_threaded` runs: (plan, jobs) pickled in, the result out.
_CHILD = (
    "import pickle, sys; from ocpstab.paper.heat import _compute; "
    "args = pickle.load(sys.stdin.buffer); sys.stdout.buffer.write(pickle.dumps(_compute(*args)))"
)


def _compute_single_threaded(plan: Plan, jobs: int | None) -> tuple:
    """`_compute` in a fresh interpreter whose BLAS runs on one thread; nothing is written there.

    The child gets this environment with the variables of `BLAS_THREADS` set to 1 (read by the BLAS library
    when it imports numpy) and this ocpstab first on its path.  Interrupted, this process kills the child;
    killed, it leaves the child to finish its computation and exit, having written nothing.
    """
    root = str(Path(__file__).resolve().parents[2])
    env = {**os.environ, **dict.fromkeys(BLAS_THREADS, "1")}
    env["PYTHONPATH"] = os.pathsep.join([root, *filter(None, [os.environ.get("PYTHONPATH")])])
    proc = subprocess.Popen(
        [sys.executable, "-c", _CHILD], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env
    )
    try:
        out, err = proc.communicate(pickle.dumps((plan, jobs)))
    except BaseException:
        proc.kill()
        proc.wait()
        raise
    if proc.returncode != 0:
        raise RuntimeError(f"the heat section's solves failed (exit {proc.returncode}): {err.decode()[-2000:]}")
    return pickle.loads(out)


def heat_study(
    folder: Path, plan: Plan = FULL, jobs: int | None = None, metadata: Mapping[str, str] | None = None
) -> dict[str, Any]:
    """Every number and figure of the report's heat-equation section.

    Parameters
    ----------
    folder : Path
        Where ``heat_ringing.png/.pdf``, ``heat_phase.png/.pdf`` and ``heat_ringing.json`` are written.
    plan : Plan
        The grids (``heat_*`` fields).
    jobs : int, optional
        Worker processes of the (α, Δt) sweep; default 1 (in the process that solves).  Unlike the jellyfish's, a point
        here does dense linear algebra of size 2nx = 100 (the dichotomy check, the transfer matrix), which
        OpenBLAS runs on as many threads as there are CPUs: forked workers bring those threads onto the same
        cores.  Measured on 2 shared cores (benchmarks/bench_heat_sweep.py, 64 points): 12–243 s serial and
        20–109 s on two workers with the default threads, 11.7 s and 8.7 s with ``OPENBLAS_NUM_THREADS=1``.
        So with ``plan.heat_single_threaded_blas`` (the full plan) every solve of the section runs in a fresh
        interpreter with its BLAS on one thread; the figures and files are made here.
    metadata : mapping, optional
        Written into the figures (the run id).

    Returns
    -------
    dict
        ``table``, ``ringing``, ``bound`` (the (nx, Δt) points), ``phase`` (the (α, Δt) records),
        ``agreement``, ``files`` and ``report`` (the section's lines).
    """
    from ocpstab._io import write_json

    compute = _compute_single_threaded if plan.heat_single_threaded_blas else _compute
    table, kept, ringing, bound, phase = compute(plan, jobs)
    files = save(ringing_figure(kept, ringing), folder, "heat_ringing", metadata)
    files += save(phase_figure(phase, bound, BOUND_ALPHA), folder, "heat_phase", metadata)
    data = {
        "table": table,
        "ringing": ringing,
        "bound": bound,
        "phase": phase["records"],
        "phase_T": phase["T"],
        "bound_alpha": BOUND_ALPHA,
        "agreement": {"alpha_dt": _agreement(phase["records"]), "nx_dt": _agreement(bound)},
    }
    write_json(folder / "heat_ringing.json", data)
    return {**data, "files": [*files, "heat_ringing.json"], "report": report_lines(data)}
