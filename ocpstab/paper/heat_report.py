"""REPORT.md's heat-equation section, from the data `ocpstab.paper.heat.heat_study` computes."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ocpstab.models.heat import indirect_ie_max_dt, mode_gammas, mode_rates

__all__ = ["report_lines"]


def _e(v: float | None, digits: int = 2) -> str:
    return "–" if v is None else f"{v:.{digits}e}" if v != 0 else "0"


def _at(o: Mapping[str, Any]) -> str:
    return f"{o['index']:.2g} (t = {o['time']:.3g})" if o["index"] > 0 else "0"


def report_lines(d: Mapping[str, Any]) -> list[str]:
    """The section's lines of REPORT.md from the data `heat_study` computes."""
    rings, table = d["ringing"], d["table"]
    g = min(rings, key=lambda g: g["alpha"])
    nx, dt = g["nx"], g["dt"]
    L = [
        f"Beyond the paper: the controlled 1-D heat equation (`heat:nx={nx}`, step target, κ = 1, T = 1), a stiff",
        "linear-quadratic problem whose every sine mode k is a jellyfish with b_k = κ μ_k and γ_k = √(b_k² + 1/α)",
        f"(b_1 = {mode_rates(nx)[0]:.4g} … b_{nx} = {mode_rates(nx)[-1]:.4g}). By the per-mode formulas MP "
        "(Crank–Nicolson) rings in mode k when γ_kΔt > 2, indirect",
        "iE loses the dichotomy in mode k when γ_kΔt > 2, and direct iE (the symplectic Euler pairing) does",
        "neither, at any Δt.",
        "",
        f"**MP rings in the stiff modes** (`heat_ringing.png`, Δt = {dt:g}). Per α: the modes that ring by the formula"
        " (all / excited by the step target: the odd ones, the even ones stay at rest); the excited modes whose own",
        "coordinates (c_k, λ_k, w_k) have an oscillation index above 1e-6, and on how many of them that agrees with",
        "the formula; the index of the whole solution (x, λ, u) and of y over each half of the horizon; direct iE:",
        "",
        "| α | ringing by formula (from mode) | excited modes with index > 1e-6 | agree | index (where, t) "
        "| y: t ≤ T/2 (t) | y: t > T/2 (t) | direct iE: modes alternating, index |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rings:
        e = r["ends"]
        L.append(
            f"| {r['alpha']:g} | {r['ringing_all']} / {r['ringing_excited']} (k ≥ {r['first_ringing_mode']}) | "
            f"{r['seen_excited']} of {r['excited_count']} | {r['agree_excited']} of {r['excited_count']} | "
            f"{r['index']['value']:.2g} ({r['index']['where']}, {r['index']['time']:.3g}) | "
            f"{_at(e['start'])} | {_at(e['end'])} | "
            f"{r['direct_ie_modes_alternating']}, {r['direct_ie_index']:.2g} |"
        )
    L += [
        "",
        "Mode by mode the index sees exactly what the formula says. In the solution it sees the ring only where the",
        f"ringing modes carry a visible share of it: at α = {g['alpha']:g} the zig-zag of y is largest at the first "
        "and the last steps (panels a, c) and",
        "decays into the interior by each mode's |μ₋| = (γ_kΔt − 2)/(γ_kΔt + 2), close to 1 for the stiffest",
        "(panel b);",
        f"at α = {max(rings, key=lambda g: g['alpha'])['alpha']:g} the stiff modes hold almost none of the target "
        "(mode k settles at v_t,k/(1 + α b_k²)) and the whole solution's index stays small.",
        "",
        f"**The schemes side by side** (nx = {nx}, Δt = {dt:g}, N = {round(1 / dt)}): status, relative max error of y"
        " and u against the closed form (`heat_exact`, continuous), oscillation index (and where), the theory of the",
        "point (per-mode formulas for the τ-schemes, the transfer matrix for the Runge–Kutta ones), and the modes",
        "that ring / lose the dichotomy by the per-mode formulas.",
        "",
        "| α | method | scheme | status | error y | error u | index (where, t) | theory | modes ringing / lost |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in table:
        err_y = _e(r["error_y"]) if r["success"] else f"– (max abs y = {r['max_abs_y']:.1e})"
        where = f" ({r['index_where']}, {r['index_time']:.3g})" if r["index"] > 0 else ""
        modes = f"{r['modes_ringing']} / {r['modes_lost']}" if "modes_ringing" in r else "–"
        L.append(
            f"| {r['alpha']:g} | {r['method']} | {r['scheme']} | {r['status']} | {err_y} | "
            f"{_e(r['error_u']) if r['success'] else '–'} | {r['index']:.2g}{where} | {r['theory_class']} | {modes} |"
        )
    L += ["", *_pick(table), "", *_bound_lines(d), "", *_phase_lines(d)]
    return L


def _pick(table: list[dict[str, Any]]) -> list[str]:
    def get(alpha, method, scheme):
        return next(r for r in table if r["alpha"] == alpha and r["method"] == method and r["scheme"] == scheme)

    small, large = min(r["alpha"] for r in table), max(r["alpha"] for r in table)
    die, mp, ie = get(small, "direct", "iE"), get(small, "indirect", "MP"), get(small, "indirect", "iE")
    rad, gau = get(small, "direct", "radau2"), get(small, "direct", "gauss2")
    rad_th = sorted({get(a, "direct", "radau2")["theory_class"] for a in (small, large)})
    gau_th = sorted({get(a, "direct", "gauss2")["theory_class"] for a in (small, large)})
    lines = [
        "**Which to pick for a stiff problem.** Direct iE: its pairing keeps the dichotomy and has no negative",
        "eigenvalue in any mode at any (α, Δt) (per-mode formulas; the phase diagrams below). At "
        f"α = {small:g} its error in y is {_e(die['error_y'])} with index {die['index']:.2g}, where MP's is "
        f"{_e(mp['error_y'])} with index {mp['index']:.2g}",
        f"and indirect iE returns {ie['status']}. It is first order: at α = {large:g}, where the stiff modes carry "
        f"almost none of the target, MP's error is {_e(get(large, 'indirect', 'MP')['error_y'])} against direct iE's "
        f"{_e(get(large, 'direct', 'iE')['error_y'])}.",
        f"Direct radau2 (L-stable) is more accurate than both ({_e(rad['error_y'])} at α = {small:g}, "
        f"{_e(get(large, 'direct', 'radau2')['error_y'])} at α = {large:g}), but the theory of its transcription at "
        f"these points is {' / '.join(rad_th)} and its index is {rad['index']:.2g} at α = {small:g} "
        f"({rad['index_where']}).",
        f"Direct gauss2 (theory here: {' / '.join(gau_th)}; R(z) = (1 + z/2 + z²/12)/(1 − z/2 + z²/12) has no real"
        " zero) does not ring but does not damp the stiff",
        f"modes either (R(−∞) = 1): error {_e(gau['error_y'])} at α = {small:g}. Avoid indirect iE above "
        "Δt ≈ h²/(2κ), and MP (R(−∞) = −1) and gauss2 where the stiff modes are excited.",
    ]
    return lines


def _bound_lines(d: Mapping[str, Any]) -> list[str]:
    ie = [r for r in d["bound"] if r["method"] == "indirect" and r["scheme"] == "iE"]
    ratios = sorted({round(r["ratio"], 2) for r in ie})
    exact = all((r["status"] == "dichotomy_lost") == (r["ratio"] > 1.0) for r in ie)
    L = [
        f"**Indirect iE's CFL-like bound Δt < 2/γ_nx ≈ h²/(2κ)** (α = {d['bound_alpha']:g}; T = "
        f"{ie[0]['N'] * ie[0]['ratio']:.3g} · 2/γ_nx, so that each nx takes the same N). Status of indirect iE at "
        f"Δt / (2/γ_nx) = {', '.join(f'{v:g}' for v in ratios)}:",
        "",
        f"| nx | 2/γ_nx | h²/2 | {' | '.join(f'Δt = {v:g} · 2/γ' for v in ratios)} |",
        f"|---|---|---|{'---|' * len(ratios)}",
    ]
    for nx in sorted({r["nx"] for r in ie}):
        sel = sorted((r for r in ie if r["nx"] == nx), key=lambda r: r["ratio"])
        L.append(
            f"| {nx} | {sel[0]['bound']:.3g} | {sel[0]['h2_over_2']:.3g} | "
            + " | ".join(f"{r['status']} ({r['observed_class']})" for r in sel)
            + " |"
        )
    L += [
        "",
        (
            "Plainly: indirect iE returns `dichotomy_lost` at every point above the bound and succeeds at every point"
            " below it."
            if exact
            else "The status does NOT follow the bound at every point: see `heat_ringing.json` (key `bound`)."
        ),
        "Between 1/γ_nx and 2/γ_nx it succeeds, with a negative eigenvalue in its stiffest modes (theory",
        "oscillatory; whether the index sees it: below). A practical step (Δt = 0.01 on T = 1) is "
        f"{0.01 / indirect_ie_max_dt(d['bound_alpha'], 50):.0f} times the bound at nx = 50.",
    ]
    return L


def _phase_lines(d: Mapping[str, Any]) -> list[str]:
    nx = d["ringing"][0]["nx"]
    L = [
        f"**Phase diagrams** (`heat_phase.png`). Top: (α, Δt) at nx = {nx}, solved on a short horizon T = "
        f"{d['phase_T']:g} (the classes do not depend on T; N = T/Δt stays small); shading: the number of modes with a",
        "negative eigenvalue by the per-mode formulas; lines: Δt = 2/γ_nx(α) and 1/γ_nx(α). Bottom: (nx, Δt) at",
        f"α = {d['bound_alpha']:g}, the points of the table above. Observed class against the theory (transfer",
        "matrix in the sweep, per-mode formulas for the (nx, Δt) points), and the transfer matrix's class against the",
        "per-mode formulas:",
        "",
        "| diagram | panel | points | observed = theory | theory = per-mode formula |",
        "|---|---|---|---|---|",
    ]
    for key, name in (("alpha_dt", "(α, Δt)"), ("nx_dt", "(nx, Δt)")):
        for panel, a in d["agreement"][key].items():
            L.append(f"| {name} | {panel} | {a['points']} | {a['observed_is_theory']} | {a['theory_is_per_mode']} |")
    for theory, observed in (("oscillatory", "smooth"), ("smooth", "oscillatory")):
        for key, name in (("phase", "(α, Δt)"), ("bound", "(nx, Δt)")):
            off = [r for r in d[key] if r["theory_class"] == theory and r["observed_class"] == observed]
            if not off:
                continue
            panels = sorted({f"{r['method']} {r['scheme']}" for r in off})
            top = max(r["oscillation_index"] for r in off)
            gdt = [r["dt"] * mode_gammas(r.get("alpha", d["bound_alpha"]), r.get("nx", nx))[-1] for r in off]
            text = (
                f"Theory {theory}, observed {observed}: {len(off)} points of the {name} diagram ({', '.join(panels)};"
                f" γ_nxΔt from {min(gdt):.3g} to {max(gdt):.3g}; index "
                + ("0 at every one" if top == 0 else f"at most {top:.2g}")
                + ")."
            )
            if theory == "oscillatory":
                share = max(r["ringing_share"] for r in off)
                text += (
                    f" The modes that ring there carry at most {share:.2g} of the solution (their part of the closed"
                    " form, over max |y|): their alternation rides on the monotone change of the other modes and does"
                    " not reverse the increments of y, λ or u, which the index needs."
                )
                if key == "bound":
                    seen = sum(r["ringing_seen"] for r in off)
                    text += (
                        f" Mode by mode it is there: of the {sum(r['ringing_excited'] for r in off)} excited modes"
                        f" that ring at these points, {seen} have an index above 1e-6 in their own coordinates."
                    )
            else:
                text += " No mode has a negative eigenvalue there; the points are in `heat_ringing.json`."
            L += ["", text]
    return L
