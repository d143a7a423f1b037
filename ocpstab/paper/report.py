"""REPORT.md: the paper's numbers beside ours, the findings beyond the paper, and the run's timings.

Every number is one computed by the run that writes the report (the stage results
passed in, and the closed forms and transfer matrices evaluated here).
"""

from __future__ import annotations

import platform
from typing import Any

import numpy as np

from ocpstab import IE, MP, analyse
from ocpstab.models import load_model
from ocpstab.models.jellyfish import alpha_threshold, eq15_eigenvalues, eq22_eigenvalues, gamma

from .figures import PAPER_DT
from .plan import FULL, Plan

__all__ = ["report"]


def _g(v: float | None, digits: int = 4) -> str:
    return "none" if v is None else f"{v:.{digits}g}"


def _mismatch_lines(off: list[dict[str, Any]]) -> list[str]:
    """One paragraph on the points whose observed class is not the theory's."""
    if not off:
        return ["Every point's observed class is the theory's."]
    observed = sorted({m["observed"] for m in off})
    theory = sorted({m["theory"] for m in off})
    ratios = [m["ratio_to_threshold"] for m in off if m["ratio_to_threshold"]]
    mods = [m["largest_negative_eigenvalue_modulus"] for m in off if m["largest_negative_eigenvalue_modulus"]]
    idx = [m["oscillation_index"] for m in off if m["oscillation_index"] == m["oscillation_index"]]
    text = (
        f"The {len(off)} points where they differ are observed {' / '.join(observed)} where the theory says "
        f"{' / '.join(theory)}"
    )
    if ratios:
        text += f", at α between {min(ratios):.3g} and {max(ratios):.3g} times the threshold α_th(Δt)"
    if mods:
        text += (
            f"; there the negative eigenvalue has modulus {min(mods):.3g} or more, so the alternating mode shrinks by"
            f" that factor per step away from the boundary and its zig-zag (index at most {max(idx, default=0.0):.2g})"
            " stays under the decision threshold 1e-6"
        )
    return [text + ". The list is in `fig3_phase.json` (key `mismatches`)."]


def report(
    f1: dict[str, Any],
    f2: dict[str, Any],
    f3: dict[str, Any],
    f4: dict[str, Any],
    on: list[dict[str, Any]],
    od: dict[str, float],
    ie: list[dict[str, Any]],
    stages: dict[str, float],
    total: float,
    *,
    plan: Plan = FULL,
    run_id: str | None = None,
    bounds: dict[str, Any] | None = None,
    runge_kutta: dict[str, Any] | None = None,
    heat: dict[str, Any] | None = None,
    endpoints: dict[str, Any] | None = None,
) -> str:
    """The text of REPORT.md from the results of each stage.

    Parameters
    ----------
    f1, f2, f3 : dict
        What `ocpstab.paper.figures.fig1`, `fig2` and `fig3` return.
    f4 : dict
        What `ocpstab.paper.pendulum_report.reproduce_fig4` returns.
    on, od, ie : list or dict
        What `ocpstab.paper.findings.onsets`, `orders` and `ie_blow_up` return.
    stages : dict
        Seconds per stage; `total` the seconds of the whole run.
    plan : Plan
        The grids the stages used.
    run_id : str, optional
        The run's id, as in MANIFEST.json.
    bounds : dict, optional
        What `ocpstab.paper.bounds.bounds_study` returns (the control-bounds section).
    runge_kutta : dict, optional
        What `ocpstab.paper.rk.rk_study` returns (the Runge–Kutta section).
    heat : dict, optional
        What `ocpstab.paper.heat.heat_study` returns (the heat-equation section).
    """
    dt = PAPER_DT
    th_mp, th_ie = alpha_threshold(0.5, dt), alpha_threshold(0.0, dt)
    on_mp = next(r for r in on if r["dt"] == dt and r["method"] == "indirect" and r["scheme"] == "MP")
    on_ie = next(r for r in on if r["dt"] == dt and r["method"] == "indirect" and r["scheme"] == "iE")
    L = [
        "# ocpstab reproduction report",
        "",
        "Paper: A. Bijalwan and J. J. Muñoz, *On the numerical stability of discretised Optimal Control Problems*.",
        f"Every number below was computed by this run (`ocpstab reproduce{' --quick' if plan.quick else ''}`); nothing"
        " is copied from the paper but",
        "the column headed *paper*.",
        "",
        *(_QUICK if plan.quick else []),
        "## The paper's numbers beside ours",
        "",
        "At (m, b, a, v_o, v_t, T, Δt) = (1, 1, 1, 0, 20, 10, 0.1).",
        "",
        "| quantity | paper | ocpstab: closed form | ocpstab: transfer matrix (numeric) | ocpstab: observed onset |",
        "|---|---|---|---|---|",
        f"| α_th,MP (Eq. aMP) | 2.5E-3 | {th_mp:.6g} | {_g(on_mp['theory'], 6)} | {_g(on_mp['observed'], 5)} |",
        f"| α_th,iE (Eq. aiE) | 1.01E-2 | {th_ie:.6g} | {_g(on_ie['theory'], 6)} | {_g(on_ie['observed'], 5)} |",
        "",
        "Eigenvalues at this Δt, closed form (Eq. 15 for MP, Eq. 22 for iE) against the numeric transfer matrix",
        "formed from CasADi's Jacobians of the discrete equations:",
        "",
        "| scheme | α | formula e₁, e₂ | numeric e₁, e₂ | ρ formula (Eq. 16 / 22) |",
        "|---|---|---|---|---|",
    ]
    problem = load_model("jellyfish")
    for scheme, formula, th in ((MP, eq15_eigenvalues, th_mp), (IE, eq22_eigenvalues, th_ie)):
        for alpha in (2 * th, th / 2):
            e = formula(dt, alpha)
            num = sorted(analyse(problem, dt, scheme, {"alpha": alpha}).eigenvalues.real.tolist(), key=abs)
            g = gamma(alpha) * dt
            rho = (2 + g) / abs(2 - g) if scheme is MP else 1 / abs(1 - g)
            L.append(
                f"| {scheme.name} | {alpha:.4g} | {e[0]:.6g}, {e[1]:.6g} | {num[1]:.6g}, {num[0]:.6g} | {rho:.6g} |"
            )
    L += [
        "",
        f"Fig. 1 (`fig1_spectrum.png`): the largest relative difference between the closed-form and the numeric"
        f" spectral radius over the sampled α is {f1['max_rel_diff_rho']:.1e}.",
        "",
        "## Figures",
        "",
        "| figure | files | what it shows |",
        "|---|---|---|",
        "| Fig. 1 | `fig1_spectrum.png/.pdf/.json` | spectral radius and eigenvalues of the indirect MP and iE"
        " transfer matrices against α at Δt = 0.1: closed form (lines) and numeric (circles), α_th dotted; dashed:"
        " the direct iE transcription (its pairing (0, 1)), whose eigenvalues stay positive; direct MP = indirect MP |",
        "| Fig. 2 | `fig2_velocity.png/.pdf/.json` | indirect MP and iE velocity against the closed form (dots), at"
        " α = 4 α_th (smooth) and α_th / 2 (oscillating) |",
        f"| Fig. 3 | `fig3_phase.png/.pdf/.csv/.json` | {f3['points']} solves on a {f3['grid'][0]} × {f3['grid'][1]}"
        " (α, Δt) grid, indirect and"
        " direct, MP and iE: observed class (marker) under the theoretical onset α(Δt) (line) |",
        f"| Fig. 4 | {', '.join(f'`{f}`' for f in f4['files'][:2])} … | {f4['caption']} |",
        "",
        "Fig. 2, measured: "
        + "; ".join(
            f"{c['scheme']} α = {c['alpha']:.3g} ({c['where']}): max |v − v_exact| = {c['max_error']:.3g}"
            for c in f2["curves"]
        )
        + ".",
        "",
        "Fig. 3, agreement of the observed class with the theory (smooth / oscillatory / unstable), per panel: "
        + "; ".join(f"{k}: {s}/{n}" for k, (s, n) in f3["agree"].items())
        + ".",
        "",
        *_mismatch_lines(f3["mismatches"]),
        "",
        "## Findings beyond the paper",
        "",
        "### 1. Direct and indirect onsets differ, and the direct ones follow the partitioned pairing",
        "",
        "Observed onset (bisection in log α on the oscillation index, `ocpstab onset`) against the theory (the α at",
        "which a transfer-matrix eigenvalue crosses to the negative axis). The direct transcription with state τ has",
        "exactly the optimality conditions of the indirect *partitioned* scheme (τ, 1 − τ) — for any smooth problem",
        "and any τ (tests/test_direct_identity.py, tests/test_theory_pairing.py) — so its theory is that pairing's:",
        "α_th,direct(τ) = τ(1−τ)Δt² / ((m − bτΔt)(m + b(1−τ)Δt)), which equals α_th,MP at τ = ½ and does not exist for",
        "τ ∈ {0, 1}: direct iE (implicit Euler paired with an explicit-Euler costate, i.e. symplectic Euler) never",
        "oscillates on the jellyfish.",
        "",
        "| Δt | method | scheme | observed | theory (numeric) | closed form | rel. error |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in on:
        err = (
            f"{(r['observed'] - r['theory']) / r['theory']:+.2%}"
            if r["observed"] is not None and r["theory"] is not None
            else ("—" if r["observed"] is None and r["theory"] is None else "mismatch")
        )
        L.append(
            f"| {r['dt']} | {r['method']} | {r['scheme']} | {_g(r['observed'], 5)} | {_g(r['theory'], 5)} | "
            f"{_g(r['closed_form'], 5)} | {err} |"
        )
    L += [
        "",
        "### 2. Indirect iE loses the dichotomy where the paper calls it stable",
        "",
        "The paper's stability test is ρ ≤ 1, the initial-value notion. For a two-point boundary-value problem the",
        "relevant property is the *dichotomy*: as many growing discrete modes (|e| > 1) as continuous ones",
        "(Re μ > 0; here one, e^{γt}). Indirect iE keeps it only while γΔt < 2 — that is, for α above α_th,MP(Δt):",
        'below it both iE eigenvalues lie inside the unit circle (ρ < 1, "stable" by the paper\'s criterion),',
        "the terminal condition λ_N = 0 can only be met by exponentially large modes, and the discrete solution",
        "blows up. ocpstab returns such a solve with `success: false`, `status: dichotomy_lost`:",
        "",
        "| Δt | α | γΔt | eigenvalues (e₁, e₂) | status | max abs v returned |",
        "|---|---|---|---|---|---|",
    ]
    for r in ie:
        e1, e2 = r["eigenvalues"]
        L.append(
            f"| {r['dt']} | {r['alpha']:.3g} | {r['gamma_dt']:.4g} | {e1:.4g}, {e2:.4g} | {r['status']} | "
            f"{r['max_abs_v']:.3g} |"
        )
    L += [
        "",
        "For general τ the indirect scheme loses the dichotomy when |1 − 2τ| γΔt > 2; MP never does, nor does any",
        "direct pairing (its eigenvalues come in reciprocal pairs).",
        "",
        "### 3. Convergence orders",
        "",
        "Max error of v against the closed form at α = 0.1, slope of log(error) against log(Δt) over",
        f"Δt = {plan.order_dts[0]:g} … {plan.order_dts[-1]:g}:",
        "",
        "| method | measured order | expected |",
        "|---|---|---|",
    ]
    for k, v in od.items():
        L.append(f"| {k} | {v:.3f} | {2 if 'MP' in k else 1} |")
    L += ["", "### 4. The elastic inverted pendulum: predicted against observed onset", "", *f4["report"], ""]
    L += [
        "### 5. Corrections to the paper's equations",
        "",
        "- Eq. 10 prints u = λ/(αm); the control equation αu + λ/m = 0 (the paper's own Eq. 12c and 19c) gives",
        "  u = −λ/(αm). ocpstab's closed form uses the minus sign and satisfies the ODEs (tests/test_closed_form.py).",
        "- Eq. 10 as printed contains e^{γT}, which overflows near α = 1e-4 at T = 10; ocpstab writes it with",
        "  decaying exponentials only (finite and exact from α = 1e-8 to 1e2).",
        "- Eq. 1 says max; the functional of Eq. 2 is minimised.",
        "- After Eq. 16 the paper says MP solutions stay bounded only away from γΔt = 2 by a margin ε ≈ 2 in",
        "  log10; the dichotomy shows that MP keeps exactly one growing and one decaying mode for every γΔt ≠ 2, so",
        "  the MP boundary-value problem is well posed everywhere but at the single point γΔt = 2.",
        "- Eq. 25 writes M = diag(m₁, m₁, m₂, m₂) for the pendulum although mass 1 is driven kinematically (u = v₁):",
        "  see docs/models/pendulum.md for the model as implemented.",
        "",
        *(["### 6. Control bounds", "", *bounds["report"], ""] if bounds else []),
        *(["### 7. Runge–Kutta and collocation schemes", "", *runge_kutta["report"], ""] if runge_kutta else []),
        *(["### 8. The heat equation: a stiff problem mode by mode", "", *heat["report"], ""] if heat else []),
        *(
            ["### 9. Endpoint conditions: a fixed final velocity, a free final time", "", *endpoints["report"], ""]
            if endpoints
            else []
        ),
        "## Run",
        "",
        "| stage | seconds |",
        "|---|---|",
        *[f"| {k} | {v:.1f} |" for k, v in stages.items()],
        f"| **total** | **{total:.1f}** |",
        "",
        f"Python {platform.python_version()} on {platform.machine()}; "
        f"casadi {__import__('casadi').__version__}, numpy {np.__version__}.",
        "",
    ]
    if run_id:
        L += [
            f"Run `{run_id}` ({plan.name} plan). `MANIFEST.json` lists every file this run wrote, with its size and"
            " SHA-256.",
            "",
        ]
    return "\n".join(L)


_QUICK = [
    "> **Quick run** (`--quick`): every stage and file of the full run, on coarse grids, to check the pipeline in",
    "> seconds. Its numbers are not the paper's resolution; run `ocpstab reproduce` for those.",
    "",
]
