"""The reproduction's endpoint section: a fixed final velocity against a free one, and a free final time.

Three short studies on the public API only:

- the jellyfish's observed oscillation onset (indirect and direct, MP and iE, Δt = 0.1) with v(T) free
  (λ(T) = 0, the paper) and with v(T) = v_f fixed, beside the closed-form thresholds, which depend on the
  step's transfer matrix only;
- the error of the fixed-final-velocity jellyfish against its closed form (MP, both methods);
- the brachistochrone (free final time, two terminal constraints): T* of the trapezoid with node controls,
  and of gauss3 both ways, against the cycloid's continuous minimum time.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ocpstab import IE, MP, solve
from ocpstab.models import load_model
from ocpstab.models.classic import brachistochrone_time
from ocpstab.models.jellyfish import alpha_threshold, direct_alpha_threshold
from ocpstab.onset import observed_onset

from .plan import FULL, Plan

__all__ = ["endpoint_study"]


def _line(N: int, rows: int) -> dict[str, np.ndarray]:
    """A straight-line start from (0, 10) to (10, 5) with v growing to 10, θ = 1.57 (OptimalControlProblems.jl's)."""
    s = np.linspace(0.0, 1.0, N + 1)
    return {"x": np.column_stack([10 * s, 10 - 5 * s, 10 * s]), "u": np.full((rows, 1), 1.57)}


def _shift(row: dict[str, Any]) -> str:
    """The relative shift of the observed onset from v(T) free to v(T) fixed, as text."""
    a, b = row["free"], row["fixed"]
    if a is None or b is None:
        return "nothing (no onset found either way)" if a is None and b is None else "from none to an onset"
    return f"{100 * (b - a) / a:+.3f} %"


def endpoint_study(plan: Plan = FULL) -> dict[str, Any]:
    """Run the three studies; return their numbers and the report's lines (``report``)."""
    dt = 0.1
    free, fixed = load_model("jellyfish"), load_model("jellyfish:final=fixed")
    onsets = []
    for method, scheme in (("indirect", MP), ("indirect", IE), ("direct", MP)):  # direct iE does not oscillate
        row: dict[str, Any] = {"method": method, "scheme": scheme.name}
        for key, problem in (("free", free), ("fixed", fixed)):
            o = observed_onset(
                problem, dt, method=method, scheme=scheme, alpha_range=(1e-6, 10.0), rtol=plan.onset_rtol
            )
            row[key] = o.observed_alpha
        row["closed_form"] = (
            alpha_threshold(scheme.tau_x, dt) if method == "indirect" else direct_alpha_threshold(scheme.tau_x, dt)
        )
        onsets.append(row)
    errors = {}
    for method in ("indirect", "direct"):
        r = solve(fixed, dt, MP, {"alpha": 0.1}, method=method)
        errors[method] = r.closed_form["error_vs_exact"]["x"] if r.success else float("nan")
    brach = load_model("brachistochrone")
    T_star = brachistochrone_time(10.0, 5.0)
    coarse = solve(brach, None, "trapezoidal-nodes", method="direct", steps=20, guess=_line(20, 40))
    N = 100
    s = np.linspace(0.0, 1.0, N + 1)
    x = np.column_stack([np.interp(s, coarse.t / coarse.t[-1], coarse.x[:, j]) for j in range(3)])
    u = np.interp(s, coarse.t_u / coarse.t[-1], coarse.u[:, 0])
    trap = solve(
        brach, None, "trapezoidal-nodes", method="direct", steps=N, guess={"x": x, "u": np.repeat(u, 2)[1:-1, None]}
    )
    g_direct = solve(brach, None, "gauss3", method="direct", steps=20, guess=_line(20, 60))
    g_indirect = solve(brach, None, g_direct.pairing, method="indirect", steps=20, guess=g_direct)
    rows = {
        "trapezoidal-nodes direct, N = 100": trap,
        "gauss3 direct, N = 20": g_direct,
        "gauss3 indirect (adjoint pairing), N = 20": g_indirect,
    }

    def g(v: float | None) -> str:
        return "none" if v is None else f"{v:.6g}"

    report = [
        "With the final velocity held, v(T) = v_f = 15, the transfer matrix of each step is unchanged; only the",
        "far-end condition differs (x_N instead of λ_N). The observed onsets (Δt = 0.1, bisection in log α):",
        "",
        "| method | scheme | v(T) free | v(T) = 15 | closed-form threshold |",
        "|---|---|---|---|---|",
        *[
            f"| {o['method']} | {o['scheme']} | {g(o['free'])} | {g(o['fixed'])} | {g(o['closed_form'])} |"
            for o in onsets
        ],
        "",
        *[f"- {o['method']} {o['scheme']}: fixing v(T) moves the observed onset by {_shift(o)}." for o in onsets],
        "",
        "The threshold is the transfer matrix's; the far-end condition only changes how strongly the zig-zag mode",
        "is excited, hence the small shift of the observed onset. The error of the fixed-end jellyfish against",
        f"its closed form (MP, α = 0.1, Δt = 0.1): indirect {errors['indirect']:.3e},",
        f"direct {errors['direct']:.3e} (tests/test_endpoints.py measures the orders 2 and 1 of MP and iE).",
        "",
        f"The brachistochrone (free final time; continuous optimum, the cycloid: T* = {T_star:.12f}):",
        "",
        "| discretisation | status | T | T − T* |",
        "|---|---|---|---|",
        *[
            f"| {name} | {r.status.value} | {r.endpoint['T']:.12f} | {r.endpoint['T'] - T_star:.2e} |"
            for name, r in rows.items()
        ],
        "",
        "The trapezoid with node controls has several local optima (from a straight line at N = 100 Ipopt stops at",
        "T = 1.8329 or 1.8169, depending on the transcription's details); started from the N = 20 solution it",
        "converges to the one next to the cycloid. At N = 500 that optimum is T = 1.80160404365 (an independent",
        "CasADi Opti transcription gives the same to 1e-14), below the 1.802932006652922 OptimalControlProblems.jl",
        "lists for its trapeze at N = 500, which is another of the local optima (its own runs disagree there).",
    ]
    return {"onsets": onsets, "errors": errors, "brachistochrone": {k: r.endpoint["T"] for k, r in rows.items()},
            "T_star": T_star, "report": report}  # fmt: skip
