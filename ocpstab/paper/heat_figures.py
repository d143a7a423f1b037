"""The figures of the heat-equation section (`ocpstab.paper.heat`): MP's ring, and the two phase diagrams."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ocpstab.models.heat import heat_exact, indirect_ie_max_dt, mode_gammas, sine_basis

__all__ = ["PANELS", "phase_figure", "ringing_figure"]

#: The (method, scheme) of each phase-diagram panel (direct MP is indirect MP: the same pairing (½, ½)).
PANELS = (("indirect", "MP"), ("indirect", "iE"), ("direct", "iE"))

#: Marker of each observed class (as in the paper's Fig. 3).
STYLE = {
    "smooth": ("tab:green", "o"),
    "oscillatory": ("tab:orange", "s"),
    "unstable": ("tab:red", "x"),
    "failed": ("0.4", "+"),
}
#: How each solution is drawn in the ringing figure.
CURVES = (
    ("indirect MP", "indirect MP (= direct MP)", {"color": "tab:orange", "marker": "s", "ms": 3.5, "lw": 1.0}),
    ("direct iE", "direct iE", {"color": "tab:blue", "marker": "o", "ms": 3.5, "lw": 1.0, "mfc": "none"}),
    ("direct radau2", "direct radau2", {"color": "tab:purple", "marker": "^", "ms": 3.5, "lw": 0.8, "mfc": "none"}),
)


def ringing_figure(kept: Mapping[str, Any], ringing: Sequence[Mapping[str, Any]]):
    """MP's ring at the smallest α: y at one point, three modes, the per-mode formula against the index.

    Parameters
    ----------
    kept : mapping
        The solves at the smallest α by ``"method scheme"`` (``indirect MP``, ``direct iE``, ``direct radau2``).
    ringing : sequence of dict
        Per α, what `ocpstab.paper.heat` measured mode by mode (``gamma_dt``, ``mode_index_mp``, …).
    """
    from ocpstab.plots import plt

    mp = kept["indirect MP"]
    nx = mp.x.shape[1]
    small = min(ringing, key=lambda g: g["alpha"])
    fine = np.linspace(0.0, mp.t[-1], 801)
    exact = heat_exact(fine, mp.params, nx=nx)
    S = sine_basis(nx)
    fig, axes = plt.subplots(2, 2, figsize=(13, 8))
    (ax_y, ax_m), (ax_p, ax_k) = axes
    # (a) y at the grid point where MP's zig-zag is largest
    i = int(small["index"]["where"].strip("x[]")) if small["index"]["where"].startswith("x[") else nx // 5
    ax_y.plot(fine, exact["x"][:, i], color="0.55", lw=2.2, label="closed form (continuous)")
    for key, label, style in CURVES:
        r = kept[key]
        ax_y.plot(r.t, r.x[:, i], label=label, **style)
    ax_y.set_title(f"(a) y at x = {(i + 1) / (nx + 1):.3f} (x[{i}]), α = {small['alpha']:g}, Δt = {small['dt']:g}")
    ax_y.set_xlabel("t")
    ax_y.set_ylabel("y")
    ax_y.legend(fontsize=8, loc="upper center", ncol=2)
    # (b) three modes' own coordinates, each over its steady value
    excited = np.flatnonzero(small["excited"])
    picks = (excited[0], excited[len(excited) // 2], excited[-1])
    c_mp, c_ex = mp.x @ S, exact["x"] @ S
    gdt = np.asarray(small["gamma_dt"])
    for n, (k, color) in enumerate(zip(picks, ("tab:orange", "tab:brown", "tab:red"))):
        scale = float(c_ex[np.argmax(np.abs(c_ex[:, k])), k])  # signed: each steady value at +1, under its label
        shift = 2.2 * n
        mu = (gdt[k] - 2) / (gdt[k] + 2)
        ax_m.plot(fine, c_ex[:, k] / scale + shift, color="0.55", lw=2.0)
        ax_m.plot(mp.t, c_mp[:, k] / scale + shift, "s-", color=color, ms=2.5, lw=0.8)
        ax_m.annotate(
            f"mode {k + 1}: γΔt = {gdt[k]:.3g}, |μ₋| = {abs(mu):.3f}",
            (0.5, shift + 1.62),
            ha="center",
            fontsize=8,
            bbox={"fc": "white", "ec": "none", "alpha": 0.85},
        )
    ax_m.set_title("(b) MP: three modes' c_k(t) / steady value, offset (grey: closed form)")
    ax_m.set_xlabel("t")
    ax_m.set_yticks([])
    ax_m.set_ylim(-0.4, 2.2 * len(picks) + 0.2)
    # (c) the profile y(x) at the first two steps: the high modes' sign flips from step to step
    x = np.arange(1, nx + 1) / (nx + 1)
    for n, style in ((1, "s-"), (2, "o--")):
        ax_p.plot(
            x,
            mp.x[n],
            style,
            color="tab:orange",
            ms=3,
            lw=0.9,
            mfc="none" if n == 2 else None,
            label=f"MP, t = {mp.t[n]:.3g}",
        )
    ax_p.plot(x, heat_exact(mp.t[1:2], mp.params, nx=nx)["x"][0], color="0.55", lw=2.0, label="closed form")
    ax_p.set_title("(c) MP: y(x) at the first two steps, alternating about the closed form")
    ax_p.set_xlabel("x")
    ax_p.set_ylabel("y")
    ax_p.legend(fontsize=8)
    # (d) per mode: γ_kΔt against 2 (the formula) and whether the mode's own index is above 1e-6 (the solve)
    k = np.arange(1, nx + 1)
    for g, color in zip(sorted(ringing, key=lambda g: -g["alpha"]), ("tab:green", "tab:orange")):
        gd, idx = np.asarray(g["gamma_dt"]), np.asarray(g["mode_index_mp"])
        exc, seen = np.asarray(g["excited"]), idx > 1e-6
        ax_k.semilogy(k, gd, "-", color=color, lw=0.8)
        for sel, fill, word in ((exc & seen, color, ">"), (exc & ~seen, "white", "≤")):
            if sel.any():
                ax_k.semilogy(
                    k[sel],
                    gd[sel],
                    "s",
                    color=color,
                    mfc=fill,
                    ms=5,
                    label=f"α = {g['alpha']:g}: mode's index {word} 1e-6",
                )
    ax_k.axhline(2.0, color="k", lw=1.0, ls="--", label="γ_kΔt = 2 (MP rings above)")
    ax_k.set_title("(d) MP per excited mode: γ_kΔt > 2 against the mode's own index")
    ax_k.set_xlabel("mode k")
    ax_k.set_ylabel("γ_k Δt")
    ax_k.legend(fontsize=8, loc="lower right")
    for ax in axes.ravel():
        ax.grid(alpha=0.3, which="both")
    fig.suptitle(f"Heat equation, nx = {nx}: the mid-point rule (Crank–Nicolson) rings in the stiff modes")
    fig.tight_layout()
    return fig


def _onset_lines(ax, x: np.ndarray, two: np.ndarray, top: float, panel: tuple[str, str]) -> None:
    """The lines Δt = 2/γ_nx and 1/γ_nx over `x` and, on the indirect iE panel, the hatched theory region above."""
    ax.plot(x, two, "k-", lw=1.4, label="Δt = 2/γ_nx")
    ax.plot(x, two / 2, "k--", lw=1.0, label="Δt = 1/γ_nx")
    if panel == ("indirect", "iE"):
        ax.fill_between(
            x, two, top, facecolor="none", edgecolor="tab:red", hatch="///", lw=0, label="theory: dichotomy lost"
        )


def _classes(ax, points: Sequence[Mapping[str, Any]], xkey: str) -> None:
    for cls, (color, marker) in STYLE.items():
        sel = [p for p in points if p["observed_class"] == cls]
        if sel:
            ax.scatter(
                [p[xkey] for p in sel],
                [p["dt"] for p in sel],
                s=36,
                c=color,
                marker=marker,
                linewidths=1.2,
                zorder=4,
                label=f"observed {cls}",
            )
    off = [p for p in points if p["observed_class"] != p["theory_class"]]
    if off:
        ax.scatter(
            [p[xkey] for p in off],
            [p["dt"] for p in off],
            s=110,
            facecolors="none",
            edgecolors="k",
            lw=0.7,
            zorder=5,
            label="observed ≠ theory",
        )


def _count_modes(panel: tuple[str, str], alphas: np.ndarray, dts: np.ndarray, nx: int) -> np.ndarray:
    """Modes with a negative eigenvalue per (Δt, α): MP γ_kΔt > 2, indirect iE γ_kΔt > 1, direct iE none."""
    limit = {("indirect", "MP"): 2.0, ("indirect", "iE"): 1.0}.get(panel)
    if limit is None:
        return np.zeros((dts.size, alphas.size))
    g = np.array([mode_gammas(a, nx) for a in alphas])  # (α, k)
    return np.sum(g[None, :, :] * dts[:, None, None] > limit, axis=2)


#: The tick values of an integer axis drawn on a log scale (nx): 1, 2, 5 × 10^k.
_NICE = tuple(m * 10**k for k in range(5) for m in (1, 2, 5))


def _integer_log_axis(axis, lo: float, hi: float) -> None:
    """Ticks of a log-scaled integer axis at the 1, 2, 5 × 10^k inside (lo, hi), labelled as integers, no minor labels.

    Matplotlib's own log ticks label the minor ticks of a short range as ``3×10⁰``, ``4×10⁰``, which collide.
    """
    import matplotlib.ticker

    ticks = [v for v in _NICE if lo <= v <= hi] or [round(lo), round(hi)]
    axis.set_major_locator(matplotlib.ticker.FixedLocator(ticks))
    axis.set_major_formatter(matplotlib.ticker.FixedFormatter([str(int(v)) for v in ticks]))
    axis.set_minor_formatter(matplotlib.ticker.NullFormatter())


def phase_figure(phase: Mapping[str, Any], bound: Sequence[Mapping[str, Any]], bound_alpha: float):
    """Top row: (α, Δt) at one nx over the per-mode theory; bottom row: (nx, Δt) at `bound_alpha`."""
    import matplotlib.ticker

    from ocpstab.plots import plt

    nx, records = phase["nx"], phase["records"]
    fig, axes = plt.subplots(2, 3, figsize=(14, 8.4), sharey="row")
    a_lo = 10.0 ** np.floor(np.log10(min(r["alpha"] for r in records)) - 1)
    a_hi = 10.0 ** np.ceil(np.log10(max(r["alpha"] for r in records)) + 1)
    d_lo = min(r["dt"] for r in records) / 1.6
    d_hi = max(r["dt"] for r in records) * 1.6
    alphas, dts = np.geomspace(a_lo, a_hi, 100), np.geomspace(d_lo, d_hi, 90)
    two = np.array([indirect_ie_max_dt(a, nx) for a in alphas])
    mesh = None
    for ax, panel in zip(axes[0], PANELS):
        count = _count_modes(panel, alphas, dts, nx)
        mesh = ax.pcolormesh(
            alphas, dts, count, cmap="Oranges", vmin=0, vmax=nx, shading="auto", zorder=0, rasterized=True
        )
        _onset_lines(ax, alphas, two, d_hi, panel)
        _classes(ax, [r for r in records if (r["method"], r["scheme"]) == panel], "alpha")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(a_lo * 1.6, a_hi / 1.6)  # no tick label at the shared edges
        ax.set_ylim(d_lo, d_hi)
        ax.set_xlabel("α")
        ax.xaxis.set_major_locator(matplotlib.ticker.LogLocator(base=100.0))
        ax.set_title(f"{panel[0]} {panel[1]}: nx = {nx}, T = {phase['T']:g}", fontsize=10)
    axes[0, 0].set_ylabel("Δt")
    bar = fig.colorbar(mesh, cax=fig.add_axes((0.915, 0.57, 0.012, 0.33)))
    bar.set_label("modes with a negative eigenvalue\n(per-mode formula)", fontsize=8)
    steps = round(bound[0]["T"] / bound[0]["bound"])
    n_all = np.arange(2, 2 * max(p["nx"] for p in bound) + 1)
    two_n = np.array([indirect_ie_max_dt(bound_alpha, int(n)) for n in n_all])
    for ax, panel in zip(axes[1], PANELS):
        _onset_lines(ax, n_all, two_n, 1.0, panel)
        ax.plot(n_all, 0.5 / (n_all + 1.0) ** 2, ":", color="tab:blue", lw=1.4, label="h²/(2κ)")
        _classes(ax, [p for p in bound if (p["method"], p["scheme"]) == panel], "nx")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(n_all[0] * 1.2, n_all[-1])
        ax.set_ylim(0.2 * min(p["dt"] for p in bound), 4 * max(p["dt"] for p in bound))
        _integer_log_axis(ax.xaxis, n_all[0] * 1.2, n_all[-1])
        ax.set_xlabel("nx")
        ax.set_title(f"{panel[0]} {panel[1]}: α = {bound_alpha:g}, T = {steps} · 2/γ_nx", fontsize=10)
    axes[1, 0].set_ylabel("Δt")
    handles, labels = {}, []
    for ax in axes.ravel():
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in handles:
                handles[lab] = h
                labels.append(lab)
    fig.legend([handles[k] for k in labels], labels, loc="lower center", ncol=5, fontsize=8, frameon=False)
    for ax in axes.ravel():
        ax.grid(alpha=0.3, which="both")
    fig.suptitle("Heat equation: phase diagrams, observed class over the per-mode theory")
    fig.subplots_adjust(left=0.06, right=0.9, bottom=0.13, top=0.92, hspace=0.32, wspace=0.08)
    return fig
