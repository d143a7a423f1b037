"""Figures.  Every function returns a matplotlib Figure; saving is the caller's."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import matplotlib.ticker
import numpy as np

from .result import Result

__all__ = ["plot_pendulum_fig4", "plot_pendulum_onset", "plot_solutions"]


def plot_solutions(results: Sequence[Result], *, exact: bool = True, title: str | None = None, problem=None):
    """States, controls and costates of one or more results over time.

    Parameters
    ----------
    results : sequence of Result
        Solutions to lay over each other (e.g. indirect and direct).
    exact : bool
        Draw the model's closed form, where it has one, as dots.
    title : str, optional
    problem : Problem, optional
        The problem solved: its state and control names label the axes and its
        closed form (if any) is drawn.  Without it a built-in model is looked up by
        the result's model name.
    """
    first = results[0]
    nx, nu = first.x.shape[1], first.u.shape[1]
    rows = nx + nu + nx
    fig, axes = plt.subplots(rows, 1, figsize=(7, 1.9 * rows + 0.6), sharex=True, squeeze=False)
    axes = axes[:, 0]
    from .models import MODELS, load_model

    for r in results:
        label = f"{r.method} {r.scheme.name}"
        for i in range(nx):
            axes[i].plot(r.t, r.x[:, i], ".-", ms=3, lw=1, label=label)
        for j in range(nu):
            axes[nx + j].step(r.t_u, r.u[:, j], where="mid", lw=1, label=label)
        for i in range(nx):
            axes[nx + nu + i].plot(r.t_lam, r.lam[:, i], ".-", ms=3, lw=1, label=label)
    if problem is None and first.model in MODELS:
        problem = load_model(first.model)
    if exact and problem is not None and problem.exact is not None:
        tt = np.linspace(first.t[0], first.t[-1], 600)
        ex = problem.exact(tt, first.params)
        for i in range(nx):
            axes[i].plot(tt, ex["x"][:, i], "k:", lw=1.2, label="closed form")
        for j in range(nu):
            axes[nx + j].plot(tt, ex["u"][:, j], "k:", lw=1.2, label="closed form")
        for i in range(nx):
            axes[nx + nu + i].plot(tt, ex["lam"][:, i], "k:", lw=1.2, label="closed form")
    if problem is not None and problem.nx == nx and problem.nu == nu:
        xs, us = list(problem.state_names), list(problem.control_names)
    else:
        xs, us = [f"x[{i}]" for i in range(nx)], [f"u[{j}]" for j in range(nu)]
    names = xs + us + [f"λ[{n}]" for n in xs]
    for ax, name in zip(axes, names):
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("t")
    fig.suptitle(title or f"{first.model}: α = {first.alpha:g}, Δt = {first.dt:g}")
    fig.tight_layout()
    return fig


_CLASS_STYLE = {
    "smooth": ("tab:green", "o"),
    "oscillatory": ("tab:orange", "s"),
    "unstable": ("tab:red", "x"),
    "failed": ("0.4", "+"),
    "unknown": ("0.7", "."),
}


def plot_phase(records, curves=(), *, title: str | None = None):
    """The (α, Δt) phase diagram (the paper's Fig. 3): observed classes under theoretical onset curves.

    Parameters
    ----------
    records : sequence of dict
        Sweep records (see :data:`ocpstab.sweep.FIELDS`).
    curves : sequence of dict
        Theory curves ``{"method", "tau", "dt": [...], "alpha": [...]}``; None entries are gaps.
    """
    order = {"indirect": 0, "direct": 1}
    panels = sorted({(r["method"], float(r["tau"])) for r in records}, key=lambda p: (order.get(p[0], 2), -p[1]))
    n = max(1, len(panels))
    cols = min(2, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5.6 * cols, 4.4 * rows), squeeze=False)
    for ax, (method, tau) in zip(axes.ravel(), panels):
        sel = [r for r in records if r["method"] == method and float(r["tau"]) == tau]
        for cls, (color, marker) in _CLASS_STYLE.items():
            pts = [(r["alpha"], r["dt"]) for r in sel if r["observed_class"] == cls]
            if pts:
                a, d = zip(*pts)
                ax.scatter(a, d, s=14, c=color, marker=marker, label=f"observed {cls}", linewidths=1)
        for c in curves:
            if c["method"] == method and float(c["tau"]) == tau:
                a = np.array([np.nan if v is None else v for v in c["alpha"]], dtype=float)
                ax.plot(a, c["dt"], "k-", lw=1.5, label="theory: onset α(Δt)")
        lost = [(r["alpha"], r["dt"]) for r in sel if not r["dichotomy_preserved"]]
        if lost:
            a, d = zip(*lost)
            ax.scatter(a, d, s=40, facecolors="none", edgecolors="tab:red", lw=0.6, label="theory: dichotomy lost")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("α")
        ax.set_ylabel("Δt")
        name = {0.5: "MP", 0.0: "iE", 1.0: "eE"}.get(tau, f"τ={tau:g}")
        ax.set_title(f"{method} {name}")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7, loc="lower right")
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_pendulum_fig4(data: dict):
    """Fig. 4: the pendulum's x₁(t), u(t) and y₂(t) for each α, MP, indirect (and direct).

    Parameters
    ----------
    data : dict
        The output of :func:`ocpstab.pendulum_study.fig4_data`.
    """
    from matplotlib.lines import Line2D

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    handles = []
    for c, color in zip(data["curves"], colors):
        ind = c["indirect"]
        handles.append(Line2D([], [], color=color, marker="o", ms=4, lw=1.4, label=f"α = {c['alpha']:g}"))
        for ax, key, tkey in ((axes[0], "x1", "t"), (axes[1], "u", "t_u"), (axes[2], "y2", "t")):
            if "reference" in c:
                ax.plot(c["reference"][tkey], c["reference"][key], "-", color=color, lw=0.9, alpha=0.4)
            ax.plot(ind[tkey], ind[key], "o-", color=color, ms=4, lw=1.4, zorder=3)
            if "direct" in c:
                ax.plot(c["direct"][tkey], c["direct"][key], "x", color="k", ms=4.5, mew=0.9, zorder=4)
    coarse = np.concatenate([c["indirect"]["u"] for c in data["curves"]])
    if coarse.size and np.all(np.isfinite(coarse)):
        pad = 0.15 * (coarse.max() - coarse.min() + 1e-12)
        axes[1].set_ylim(coarse.min() - pad, coarse.max() + pad)  # the fine grid's initial spike is clipped
    axes[2].axhline(data["params"]["xt"], color="k", ls=":", lw=1)
    handles.append(Line2D([], [], color="0.3", marker="o", ms=4, lw=1.4, label=f"indirect, Δt = {data['dt']:g}"))
    if any("direct" in c for c in data["curves"]):
        handles.append(Line2D([], [], color="k", marker="x", ms=5, mew=0.9, ls="none", label="direct (Ipopt)"))
    ref = next((c["reference"]["dt"] for c in data["curves"] if "reference" in c), None)
    if ref:
        handles.append(Line2D([], [], color="0.3", lw=0.9, alpha=0.5, label=f"indirect, Δt = {ref:g} (reference)"))
    handles.append(Line2D([], [], color="k", ls=":", lw=1, label="target height x_t"))
    titles = (
        "(a) x₁: position of mass 1 (the paper's Fig. 4)",
        "(b) u = ẋ₁: velocity of mass 1",
        "(c) y₂: height of mass 2",
    )
    for ax, name, title in zip(axes, ("x₁", "u", "y₂"), titles):
        ax.set_xlabel("t")
        ax.set_ylabel(name)
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=9, frameon=False)
    fig.suptitle(f"Elastic inverted pendulum, mid-point rule (MP), Δt = {data['dt']:g}")
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return fig


def plot_pendulum_onset(table: Sequence[dict]):
    """Onset α of oscillation against Δt for the pendulum: predicted, observed and the paper's rule.

    Parameters
    ----------
    table : sequence of dict
        The output of :func:`ocpstab.pendulum_study.onset_table`.
    """
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    dts = np.array([row["dt"] for row in table])
    series = (
        ("predicted", "o-", "predicted: some step has an oscillatory mode"),
        ("predicted_sustained", "s--", "predicted: two consecutive steps"),
        ("observed", "^-", "observed: x₁ or u oscillates"),
        ("observed_any", "v-", "observed: some component of x, λ, u oscillates"),
        ("paper_rule", "k:", "paper's rule: jellyfish α_th,MP = (Δt/2)² / (1 − (Δt/2)²)"),
    )
    for key, style, label in series:
        vals = np.array([np.nan if row.get(key) is None else row[key] for row in table], dtype=float)
        ax.loglog(dts, vals, style, ms=5, lw=1.2, label=label)
    ax.set_xticks(dts, [f"{d:g}" for d in dts])
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("Δt")
    ax.set_ylabel("onset α (oscillation below)")
    ax.set_title("Elastic inverted pendulum, indirect MP: onset of oscillation")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
