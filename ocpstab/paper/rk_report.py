"""The Runge–Kutta section of REPORT.md, from what `ocpstab.paper.rk.rk_study` computed (and nothing else)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .figures import PAPER_DT

__all__ = ["rk_report"]


# ---------------------------------------------------------------------- REPORT.md
def _e(v: float | None, digits: int = 4) -> str:
    return "none" if v is None else f"{v:.{digits}g}".replace("e-0", "e-")


def _pct(v: float | None) -> str:
    return "–" if v is None else f"{100 * v:.2f} %"


def _onset(d: Mapping[str, Any], name: str, method: str) -> Mapping[str, Any]:
    return next(r for r in d["onsets"] if r["scheme"] == name and r["method"] == method)


def _intervals(row: Mapping[str, Any]) -> str:
    if not row["intervals"]:
        return "never"
    return ", ".join(f"({a:.4g}, {'∞' if b is None else f'{b:.4g}'})" for a, b in row["intervals"])


def _table(d: Mapping[str, Any]) -> list[str]:
    L = [
        "| scheme | s | order | slope x: indirect | direct | onset γΔt (indirect) | α_th indirect: theory "
        "| observed | α_th direct: theory | observed | indirect loses the dichotomy for γΔt in | checked |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for o, dich in zip(d["orders"], d["dichotomy"]):
        name = o["scheme"]
        ind, dire = _onset(d, name, "indirect"), _onset(d, name, "direct")
        L.append(
            f"| {name} | {o['stages']} | {o['order']} | {o['indirect']['slope']:.2f} | {o['direct']['slope']:.2f} | "
            f"{_e(ind['gamma_dt'])} | {_e(ind['theory'])} | {_e(ind['observed'])} | {_e(dire['theory'])} | "
            f"{_e(dire['observed'])} | {_intervals(dich)} | {'yes' if dich['agree'] else 'NO'} |"
        )
    return L


def _visibility_table(d: Mapping[str, Any]) -> list[str]:
    L = [
        "| scheme | method | α_th | observed | shortfall | predicted (κν² = 1e-6) | ν at the bracket (theory) "
        "| layer | seen: component, t, κ | ν_max below α_th |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in d["onsets"]:
        v = r.get("visibility")
        if v is None:
            continue
        seen = v["seen"]
        L.append(
            f"| {r['scheme']} | {r['method']} | {r['theory']:.4g} | {r['observed']:.4g} | {_pct(v['shortfall'])} | "
            f"{_pct(v['predicted_shortfall'])} | {v['nu'][0]:.3g} … {v['nu'][1]:.3g} | {v['layer']} | "
            f"{seen['component']}, {seen['time']:.3g}, {seen['kappa']:.3g} | {v['nu_max']:.3g} |"
        )
    return L


def _panel(d: Mapping[str, Any], model: str, method: str, name: str) -> str:
    c = d["phase"]["counts"][f"{model} {method} {name}"]
    seen = ", ".join(f"{n} {k}" for k, n in c["observed"].items() if n)
    return f"{seen} ({c['agree']}/{c['points']} as the theory)"


def _oscillatory(d: Mapping[str, Any], model: str, name: str) -> str:
    """``indirect k/n, direct k/n``: the panel's points observed oscillatory (or unstable, or failed)."""
    parts = []
    for method in ("indirect", "direct"):
        c = d["phase"]["counts"][f"{model} {method} {name}"]
        bad = c["observed"]["oscillatory"] + c["observed"]["unstable"] + c["observed"]["failed"]
        index = "" if c["max_index"] is None else f" (largest index {c['max_index']:.1e})"
        parts.append(f"{method} {bad}/{c['points']}{index}")
    return ", ".join(parts)


def _conclusion(d: Mapping[str, Any]) -> list[str]:
    g2 = next(o for o in d["orders"] if o["scheme"] == "gauss2")
    hs, hs_i = _onset(d, "lobatto3", "direct"), _onset(d, "lobatto3", "indirect")
    tr, tr_d = _onset(d, "lobatto2", "indirect"), _onset(d, "lobatto2", "direct")
    r2_d, r3_d, g3 = _onset(d, "radau2", "direct"), _onset(d, "radau3", "direct"), _onset(d, "gauss3", "direct")
    g2_seen = [_onset(d, "gauss2", m)["observed"] for m in ("indirect", "direct")]
    radau = [(r["scheme"], r["intervals"][0][0]) for r in d["dichotomy"] if r["scheme"].startswith("radau")]
    text = (
        "**Which collocation scheme for a small-α problem: Gauss2.** On the jellyfish neither of its transcriptions"
        " oscillates for any α or Δt (R(z) has no real zero or pole, and det S = Q(γΔt)Q(−γΔt) > 0); observed: "
        + ("none" if g2_seen == [None, None] else f"{_e(g2_seen[0])}, {_e(g2_seen[1])}")
        + f" down to α = {_e(d['onset_alpha'][0])} at Δt = {PAPER_DT:g}. It keeps the dichotomy, its indirect and"
        f" direct transcriptions are one discrete problem (Ā = A), and its nodal order is 4 (measured"
        f" {g2['indirect']['slope']:.2f}, {g2['direct']['slope']:.2f})."
        f" Directly, Radau3 never oscillates either (det S > 0 for every η and σ; observed: {_e(r3_d['observed'])}),"
        f" nor does the trapezoid while bΔt < 2m (observed: {_e(tr_d['observed'])}), and Hermite–Simpson does only"
        f" faintly: below α_th = {_e(hs['theory'])} (about Δt²/24)"
    )
    v = hs.get("visibility")
    if v is not None:
        text += (
            f" its mode shrinks by at least 1/ν_max = {1 / v['nu_max']:.0f} per step, a zig-zag of at most"
            f" ν_max² = {v['nu_max'] ** 2:.1e} of the range that the default index sees only in a band under α_th"
            f" (ν falls back to 0 like α: {v['nu_at_alpha_min']:.1e} at α = 1e-6)"
        )
    v, w = tr.get("visibility"), r2_d.get("visibility")
    text += (
        f"; direct Radau2 oscillates below {_e(r2_d['theory'])}"
        + (f" (ν_max = {w['nu_max']:.3g})" if w else "")
        + f". Indirectly, avoid the trapezoid, which is MP (α_th = {_e(tr['theory'])}"
        + (f", with a mode that persists: ν = {v['nu_at_alpha_min']:.2f} at α = 1e-6" if v else "")
        + "), and Radau IIA, which loses the dichotomy beyond γΔt = "
        + ", ".join(f"{g:.3g} ({name})" for name, g in radau)
        + f"; Hermite–Simpson never oscillates indirectly (observed: {_e(hs_i['observed'])})."
        f" Higher order is no cure: Gauss3 oscillates both ways beyond γΔt = {_e(g3['gamma_dt'])}"
        f" (α < {_e(g3['theory'])} at Δt = {PAPER_DT:g})."
        " On the pendulum, points observed oscillatory, unstable or failed (and the largest oscillation index of a"
        " successful solve): "
        + "; ".join(f"{d['phase']['labels'][n]} {_oscillatory(d, 'pendulum', n)}" for n in d["phase"]["schemes"])
        + "."
    )
    return [text]


def rk_report(d: Mapping[str, Any]) -> list[str]:
    """The markdown lines of the section: the table of every preset, the visibility table, the panels, the advice."""
    o = d["orders"][0]
    levels = len(o["dt"])
    grids = d["phase"]["grids"]
    L = [
        "Beyond the paper: every Runge–Kutta preset of `ocpstab.tableau` (Gauss, Radau IIA, Lobatto IIIA and IIIB, one",
        "to three stages) on the jellyfish, the same-tableau indirect scheme and the direct transcription (its",
        "costates follow Hager's adjoint tableau Ā, docs/theory-rk.md). *Order*: the tableau's; *slope*: of max|x −",
        f"x_exact| at the nodes over {levels} step sizes halving from T/N₀ (α = ½, T = 2; N₀ = 32, 16, 8, 4 for order",
        f"1, 2, 3–4, 5–6). *Onset* at Δt = {PAPER_DT:g}: the closed forms (γΔt where R(±γΔt) turns negative; α_th)",
        "beside the observed onset (bisection in log α on the oscillation index, default threshold 1e-6, over",
        f"[{_e(d['onset_alpha'][0])}, {_e(d['onset_alpha'][1])}]); *none*: no α oscillates. *Dichotomy*: where the",
        "same-tableau indirect scheme loses it (`dichotomy_loss_intervals`);",
        "*checked*: a solve at 0.8 × each end and one inside report `dichotomy_lost` exactly inside, and the direct",
        "transcription keeps it at α = 1e-6 (γΔt = 100).",
        "",
        *_table(d),
        "",
        "The default index sees the onsets late, by a share that depends on the scheme and hardly on Δt. Below α_th",
        "an eigenvalue has crossed to the negative axis through 0 (or ∞): ν = min(|e|, 1/|e|) is small, the mode's",
        "increments along its boundary layer are d, νd, ν²d, and the index (the smallest of three alternating",
        "increments over the range) is κν², κ = |d| / range: 1 in the initial layer, where the state's first step is",
        "its whole range. So the observed onset is where κν² = 1e-6 (ν = 1e-3 for κ = 1), which the theory's",
        "eigenvalues alone place (*predicted*), and the shortfall falls as √threshold (tests/test_rk_onsets.py: within",
        "1 % of the theory for every preset, both methods, Δt = 0.02 … 0.2 at threshold 1e-9). ν is given at both ends",
        "of the observed bracket; *seen*: the component and time of the zig-zag the index measured at the bracket's",
        "lower end, and its κ; ν_max: the largest ν below α_th (α ≥ 1e-6), ν_max² bounds the zig-zag's share of the",
        "range.",
        "",
        *_visibility_table(d),
        "",
        "Phase panels (`rk_phase.png`): gauss2 (never oscillates either way), radau2 (oscillates both ways, its",
        "indirect scheme loses the dichotomy), hermite-simpson (oscillates only directly, and faintly) and trapezoidal",
        "(indirect MP; directly never) on the jellyfish"
        f" ({grids['jellyfish']['alpha'][2]} × {grids['jellyfish']['dt'][2]} points, closed-form onset lines) and the",
        f"pendulum ({grids['pendulum']['alpha'][2]} × {grids['pendulum']['dt'][2]} points; its theory is the",
        "step-by-step linearisation along each solution). Observed classes per panel (and how many match the theory):",
        "",
        "| scheme | jellyfish indirect | jellyfish direct | pendulum indirect | pendulum direct |",
        "|---|---|---|---|---|",
        *[
            f"| {d['phase']['labels'][name]} | "
            + " | ".join(_panel(d, model, method, name) for model, method in d["phase"]["columns"])
            + " |"
            for name in d["phase"]["schemes"]
        ],
        "",
        *_conclusion(d),
    ]
    return L
