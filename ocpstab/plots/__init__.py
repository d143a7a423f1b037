"""Figures.  Every function returns a matplotlib Figure; saving is the caller's."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.layout_engine
import matplotlib.lines
import matplotlib.patches
import matplotlib.pyplot as plt
import matplotlib.ticker
import numpy as np

from ..errors import InputError
from ..problem import Problem
from ..result import Result

__all__ = ["MAX_LINES", "ClosedForm", "plot_pendulum_fig4", "plot_pendulum_onset", "plot_phase", "plot_solutions"]
from ._checks import ClosedForm as ClosedForm
from ._checks import _check_results, _closed_values, _mapping, _rows
from ._files import check_figure_output as check_figure_output
from ._files import figure_formats as figure_formats
from ._files import render_figure as render_figure
from ._files import save_figure as save_figure
from ._inset import last_steps_inset, legend_loc
from ._maps import plot_maps

#: The most states `plot_solutions` draws as one panel each (``view="auto"``); more get space–time maps.
MAX_LINES = 6
#: The views of `plot_solutions`.
VIEWS = ("auto", "lines", "maps")

#: How the k-th result is drawn in `plot_solutions`: the first as a line, the others as markers over it.
_RESULT_STYLE = (
    {"ls": "-", "lw": 1.3, "marker": ".", "ms": 3},
    {"ls": "none", "marker": "o", "ms": 5, "mfc": "none", "mew": 1.0},
    {"ls": "none", "marker": "s", "ms": 5, "mfc": "none", "mew": 1.0},
    {"ls": "none", "marker": "^", "ms": 5, "mfc": "none", "mew": 1.0},
)


def plot_solutions(
    results: Sequence[Result],
    *,
    exact: bool | ClosedForm | None = True,
    title: str | None = None,
    problem: Problem | None = None,
    view: str = "auto",
    inset: bool | None = None,
):
    """States, controls and nodal costates of one or more results over time.

    The first result is drawn as a line, the others as open markers over it, so that
    equal solutions stay visible; for two results on the same grid a last panel shows
    their difference |first − second| (max over the components) for x, u and λ.

    Parameters
    ----------
    results : sequence of Result
        Solutions to lay over each other (e.g. indirect and direct).  The costates drawn
        are `Result.lam` at `Result.t_lam`, the nodal costates for both methods.
    exact : bool or callable
        The closed form to draw as a dotted line: a callable ``exact(t, values)``
        returning ``{"x", "u", "lam"}`` arrays (as `ocpstab.Problem.exact`), True for
        `problem`'s closed form when it has one, or False / None for none.
    title : str, optional
        Default: the model, each result's method and scheme, α and Δt.

    Notes
    -----
    With control bounds, the bounds are drawn as dashed lines on the control panels and the
    steps where the first result's control sits at a bound are shaded (the active arcs).
    problem : Problem, optional
        The problem solved: its state and control names label the axes, and its
        closed form is the one `exact=True` draws.  Nothing is looked up by name.
    view : {"auto", "lines", "maps"}
        ``lines``: one panel per state, control and costate.  ``maps``: space–time maps
        of the first result's x, u and λ over (t, component index), a row of maps of
        |first − second| for two results on one grid, and profiles of every result
        at t = T/4, T/2, 3T/4, T (the closed form dotted): the view of a discretised PDE.
        ``auto``: maps for more than `MAX_LINES` states, lines otherwise.
    inset : bool, optional
        Lines view: an inset on each panel showing the last steps (max(8, 8 % of N) of them),
        where a scheme's zig-zag near t = T lives, placed where the panel is emptiest.
        Default: for two or more results (a comparison).
    """
    _check_results(results, problem)
    if title is not None and not isinstance(title, str):
        raise InputError(f"`title` must be a string or None, got {title!r}")
    if view not in VIEWS:
        raise InputError(f"`view` must be one of {', '.join(VIEWS)}, got {view!r}")
    first = results[0]
    nx, nu = first.x.shape[1], first.u.shape[1]
    closed = _closed_form(exact, problem)
    same_grid = len(results) == 2 and _same_grid(*results)
    xs, us = _names(problem, nx, nu)
    runs = ", ".join(dict.fromkeys(f"{r.method} {r.scheme.name}" for r in results))
    title = title or f"{first.model}: {runs}; {_point_text(first)}"
    if view == "maps" or (view == "auto" and nx > MAX_LINES):
        return plot_maps(results, (xs, us), closed, _closed_values, same_grid, title)
    rows = nx + nu + nx + (1 if same_grid else 0)
    fig, axes = plt.subplots(rows, 1, figsize=(7, 1.9 * rows + 0.6), sharex=True, squeeze=False)
    axes = axes[:, 0]
    for k, r in enumerate(results):
        style = {**_RESULT_STYLE[min(k, len(_RESULT_STYLE) - 1)], "label": f"{r.method} {r.scheme.name}"}
        color = f"C{k}"
        for i in range(nx):
            axes[i].plot(r.t, r.x[:, i], color=color, zorder=3 + k, **style)
        for j in range(nu):
            if k == 0:
                axes[nx + j].step(r.t_u, r.u[:, j], where="mid", color=color, lw=1.3, zorder=3, label=style["label"])
            else:
                axes[nx + j].plot(r.t_u, r.u[:, j], color=color, zorder=3 + k, **style)
        for i in range(nx):
            axes[nx + nu + i].plot(r.t_lam, r.lam[:, i], color=color, zorder=3 + k, **style)
    if closed is not None:
        tt = np.linspace(first.t[0], first.t[-1], 600)
        ex = _closed_values(closed, tt, first.params, nx, nu)
        for i in range(nx):
            axes[i].plot(tt, ex["x"][:, i], "k:", lw=1.2, label="closed form")
        for j in range(nu):
            axes[nx + j].plot(tt, ex["u"][:, j], "k:", lw=1.2, label="closed form")
        for i in range(nx):
            axes[nx + nu + i].plot(tt, ex["lam"][:, i], "k:", lw=1.2, label="closed form")
    _mark_bounds(axes[nx : nx + nu], first)
    _mark_endpoints(axes[:nx], first, xs)
    if inset is None:
        inset = len(results) > 1
    elif not isinstance(inset, (bool, np.bool_)):
        raise InputError(f"`inset` must be True, False or None, got {inset!r}")
    if inset:
        for ax in axes[: nx + nu + nx]:
            last_steps_inset(ax, first.t, first.dt)
    names = xs + us + [f"λ[{n}]" for n in xs]
    for ax, name in zip(axes, names):
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    if same_grid:
        _difference_panel(axes[-1], *results)
    axes[0].legend(fontsize=8, loc=legend_loc(axes[0]))
    axes[-1].set_xlabel("t")
    fig.suptitle(title)
    height = fig.get_figheight()
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.3 / height))  # room for the title above the first panel
    return fig


def _names(problem: Problem | None, nx: int, nu: int) -> tuple[list[str], list[str]]:
    """The state and control names of `problem` when it fits the shape, else ``x[i]``, ``u[j]``."""
    if problem is not None and problem.nx == nx and problem.nu == nu:
        return list(problem.state_names), list(problem.control_names)
    return [f"x[{i}]" for i in range(nx)], [f"u[{j}]" for j in range(nu)]


def _mark_bounds(axes, r: Result) -> None:
    """Dashed lines at the control bounds and shaded active arcs (where the first result sits at a bound)."""
    if r.control_bounds is None or r.active is None:
        return
    lower, upper = r.control_bounds
    half = 0.5 * r.dt
    for j, ax in enumerate(axes):
        for value, sign in ((lower[j], -1), (upper[j], 1)):
            if np.isfinite(value):
                ax.axhline(value, color="0.35", ls="--", lw=0.8, zorder=1)
            at = np.asarray(r.active)[:, j] == sign
            for k in np.flatnonzero(at):
                ax.axvspan(r.t_u[k] - half, r.t_u[k] + half, color="C1" if sign > 0 else "C4", alpha=0.12, lw=0)
        if np.any(np.asarray(r.active)[:, j] != 0):
            handles = [
                matplotlib.patches.Patch(color="C1", alpha=0.3, label="upper bound active"),
                matplotlib.patches.Patch(color="C4", alpha=0.3, label="lower bound active"),
                matplotlib.lines.Line2D([], [], color="0.35", ls="--", lw=0.8, label="bounds"),
            ]
            ax.legend(handles=handles, fontsize=7, loc="center right")


def _point_text(r: Result) -> str:
    """``α = …, Δt = …`` of a result: its control weight (none for a model without one), a free T with N."""
    parts = (
        []
        if r.control_weight is None
        else [f"{'α' if r.control_weight == 'alpha' else r.control_weight} = {r.alpha:g}"]
    )
    if (r.endpoint or {}).get("final_time_bounds") is not None:
        parts.append(f"T = {r.t[-1]:.6g} (free), N = {r.N}")
    parts.append(f"Δt = {r.dt:g}")
    return ", ".join(parts)


def _mark_endpoints(axes, r: Result, names: list[str]) -> None:
    """Fixed final states (a filled diamond at t = T), free initial states (an open circle at t = 0) and the final
    states' bounds (a dashed segment over the last tenth of the horizon), from the first result's `endpoint`."""
    end = r.endpoint or {}
    fixed = {label.split("(T) = ")[0] for label in end.get("terminal_constraints") or [] if "(T) = " in label}
    free = set(end.get("free_initial_state") or [])
    bounds = end.get("final_state_bounds")
    T = r.t[-1]
    for i, (ax, name) in enumerate(zip(axes, names)):
        if name in fixed:
            ax.plot([T], [r.x[-1, i]], "D", color="k", ms=5, zorder=6, label=f"{name}(T) fixed")
        if name in free:
            ax.plot([r.t[0]], [r.x[0, i]], "o", mfc="none", color="k", ms=6, zorder=6, label=f"{name}(0) free")
        if bounds is not None:
            for value in (bounds["lower"][i], bounds["upper"][i]):
                if np.isfinite(value):
                    ax.plot([0.9 * T, T], [value, value], color="0.35", ls="--", lw=0.9, zorder=1)


def _closed_form(exact: bool | ClosedForm | None, problem: Problem | None) -> ClosedForm | None:
    if callable(exact):
        return exact
    if exact is True:
        return None if problem is None else problem.exact
    if exact in (False, None):
        return None
    raise InputError(f"`exact` must be a callable exact(t, values), True or False, got {exact!r}")


def _same_grid(a: Result, b: Result) -> bool:
    return (
        a.x.shape == b.x.shape
        and a.u.shape == b.u.shape
        and a.lam.shape == b.lam.shape
        and np.allclose(a.t, b.t)
        and np.allclose(a.t_u, b.t_u)
        and np.allclose(a.t_lam, b.t_lam)
    )


def _difference_panel(ax, a: Result, b: Result) -> None:
    """|a − b| over time, the max over the components, for x (at the nodes), u and λ, on a log scale.

    Exact zeros are drawn on the bottom edge: 1e-17 times the smaller of the two results' largest |value|.
    """

    def scale(r: Result) -> float:
        v = np.abs(np.concatenate([r.x.ravel(), r.u.ravel(), r.lam.ravel()]))
        v = v[np.isfinite(v)]
        return float(v.max()) if v.size and v.max() > 0 else 1.0

    floor = 1e-17 * min(scale(a), scale(b))
    top = floor
    for key, t, color in (("x", a.t, "C2"), ("u", a.t_u, "C3"), ("lam", a.t_lam, "C4")):
        d = np.max(np.abs(getattr(a, key) - getattr(b, key)), axis=1)
        if np.any(np.isfinite(d)):
            top = max(top, float(np.nanmax(d)))
        ax.semilogy(t, np.maximum(d, floor), ".-", color=color, ms=3, lw=1, label="λ" if key == "lam" else key)
    ax.set_ylim(floor / 3, top * 30)
    ax.set_ylabel(f"|{a.method} − {b.method}|", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="best", ncol=3, title="max over components; 0 on the bottom edge", title_fontsize=7)


_CLASS_STYLE = {
    "smooth": ("tab:green", "o"),
    "oscillatory": ("tab:orange", "s"),
    "unstable": ("tab:red", "x"),
    "failed": ("0.4", "+"),
    "unknown": ("0.7", "."),
}


def _decimal_log_axis(axis) -> None:
    """Ticks at 1, 2, 5 × 10^k on a log axis, labelled as plain decimals (0.02, 0.1, 0.5)."""
    axis.set_major_locator(matplotlib.ticker.LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _pos: f"{v:g}"))
    axis.set_minor_locator(matplotlib.ticker.LogLocator(base=10, subs=tuple(range(1, 10))))
    axis.set_minor_formatter(matplotlib.ticker.NullFormatter())


def _tau(value):
    """A sweep's scheme entry: τ as a float, a Runge–Kutta scheme's name as it is."""
    return value if isinstance(value, str) else float(value)


def _tau_order(value) -> tuple:
    """τ panels by decreasing τ, then the Runge–Kutta schemes by name."""
    return (1, value) if isinstance(value, str) else (0, -value)


def plot_phase(records, curves=(), *, title: str | None = None):
    """The (α, Δt) phase diagram (the paper's Fig. 3): observed classes under theoretical onset curves.

    Each panel shades the side of its theory curve where the theory predicts
    oscillation (α below the onset); a panel whose theory has no onset says so in its
    title.  One legend for all panels sits below them.

    Parameters
    ----------
    records : sequence of dict
        Sweep records (see `ocpstab.sweep.FIELDS`).
    curves : sequence of dict
        Theory curves ``{"method", "tau", "dt": [...], "alpha": [...]}``; None entries are gaps.
    title : str, optional
    """
    records = _rows(records, "records", ("method", "tau", "alpha", "dt", "observed_class", "dichotomy_preserved"))
    curves = _rows(curves, "curves", ("method", "tau", "dt", "alpha"))
    if title is not None and not isinstance(title, str):
        raise InputError(f"`title` must be a string or None, got {title!r}")
    order = {"indirect": 0, "direct": 1}
    panels = sorted(
        {(r["method"], _tau(r["tau"])) for r in records}, key=lambda p: (order.get(p[0], 2), _tau_order(p[1]))
    )
    n = max(1, len(panels))
    cols = min(2, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5.6 * cols, 4.4 * rows + 0.7), squeeze=False)
    handles: dict[str, Any] = {}
    for ax, (method, tau) in zip(axes.ravel(), panels):
        sel = [r for r in records if r["method"] == method and _tau(r["tau"]) == tau]
        for cls, (color, marker) in _CLASS_STYLE.items():
            pts = [(r["alpha"], r["dt"]) for r in sel if r["observed_class"] == cls]
            if pts:
                a, d = zip(*pts)
                dots = ax.scatter(a, d, s=14, c=color, marker=marker, linewidths=1, zorder=3)
                handles.setdefault(f"observed {cls}", dots)
        lost = [(r["alpha"], r["dt"]) for r in sel if not r["dichotomy_preserved"]]
        if lost:
            a, d = zip(*lost)
            dots = ax.scatter(a, d, s=40, facecolors="none", edgecolors="tab:red", lw=0.6, zorder=4)
            handles.setdefault("theory: dichotomy lost", dots)
        ax.set_xscale("log")
        ax.set_yscale("log")
        name = tau if isinstance(tau, str) else {0.5: "MP", 0.0: "iE", 1.0: "eE"}.get(tau, f"τ={tau:g}")
        panel_title = f"{method} {name}"
        mine = [c for c in curves if c["method"] == method and _tau(c["tau"]) == tau]
        for c in mine:
            a = np.array([np.nan if v is None else v for v in c["alpha"]], dtype=float)
            dts = np.asarray(c["dt"], dtype=float)
            if not np.any(np.isfinite(a)):
                panel_title += " (theory: no oscillatory onset in range)"
                continue
            (line,) = ax.plot(a, dts, "k-", lw=1.5, zorder=5)
            handles.setdefault("theory: onset α(Δt)", line)
            shade = _shade_oscillatory(ax, a, dts)
            handles.setdefault("theory: oscillatory side (α below the onset)", shade)
        ax.set_xlabel("α")
        ax.set_ylabel("Δt")
        _decimal_log_axis(ax.yaxis)
        ax.set_title(panel_title, fontsize=11)
        ax.grid(alpha=0.3, which="both")
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title)
    labels = list(handles)
    fig.legend(
        [handles[k] for k in labels], labels, loc="lower center", ncol=min(len(labels), 4), fontsize=8, frameon=False
    )
    legend_rows = (len(labels) + 3) // 4
    # the layout is the figure's engine, redone at every draw: a caller that resizes the figure, or lays
    # it out once more, still gets the room below the panels for the legend (never over the α labels)
    fig.set_layout_engine(_LegendRoom(0.15 + 0.22 * legend_rows))
    return fig


class _LegendRoom(matplotlib.layout_engine.TightLayoutEngine):
    """Tight layout above a band of fixed height (inches) at the bottom of the figure, kept at every draw."""

    def __init__(self, inches: float) -> None:
        super().__init__()
        self.inches = inches

    def execute(self, fig) -> None:
        self.set(rect=(0, min(0.5, self.inches / fig.get_figheight()), 1, 1))
        super().execute(fig)


def _shade_oscillatory(ax, alpha: np.ndarray, dts: np.ndarray):
    """Fill the region left of the onset curve (α below the onset: oscillatory) and label both sides."""
    xlim = ax.get_xlim()
    ok = np.isfinite(alpha)
    shade = ax.fill_betweenx(
        dts,
        xlim[0] * 1e-3,
        np.where(ok, alpha, xlim[0] * 1e-3),
        where=ok,
        color="tab:orange",
        alpha=0.12,
        lw=0,
        zorder=1,
    )
    ax.set_xlim(xlim)
    i = int(np.flatnonzero(ok)[len(np.flatnonzero(ok)) // 2])
    box = {"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.8}
    ax.annotate(
        "← oscillatory",
        (alpha[i], dts[i]),
        xytext=(-6, 0),
        textcoords="offset points",
        ha="right",
        va="center",
        fontsize=8,
        style="italic",
        bbox=box,
        zorder=6,
    )
    ax.annotate(
        "smooth →",
        (alpha[i], dts[i]),
        xytext=(6, 0),
        textcoords="offset points",
        ha="left",
        va="center",
        fontsize=8,
        style="italic",
        bbox=box,
        zorder=6,
    )
    return shade


def plot_pendulum_fig4(data: dict):
    """Fig. 4: the pendulum's x₁(t), u(t) and y₂(t) for each α, MP, indirect (and direct).

    Parameters
    ----------
    data : dict
        The output of `ocpstab.paper.pendulum.fig4_data`.
    """
    from matplotlib.lines import Line2D

    _mapping(data, "data", ("curves", "params", "dt"))
    _mapping(data["params"], "data['params']", ("xt",))
    for i, c in enumerate(_rows(data["curves"], "data['curves']", ("alpha", "indirect"))):
        _mapping(c["indirect"], f"data['curves'][{i}]['indirect']", ("t", "x1", "t_u", "u", "y2"))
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
        The output of `ocpstab.paper.pendulum.onset_table`.
    """
    table = _rows(table, "table", ("dt",))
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
