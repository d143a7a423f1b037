"""Space–time maps of x, u and λ with a few profiles: the view of a model with many states (a PDE's grid)."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import MaxNLocator

from ..result import Result

#: Times, as fractions of the horizon, at which the profiles are drawn.
PROFILE_FRACTIONS = (0.25, 0.5, 0.75, 1.0)


def _nearest(times: np.ndarray, t: float) -> int:
    return int(np.argmin(np.abs(np.asarray(times) - t)))


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around sorted centres (half-way between neighbours, the ends mirrored)."""
    c = np.asarray(centres, dtype=float)
    if len(c) == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])


def plot_maps(
    results: Sequence[Result],
    names: tuple[list[str], list[str]],
    closed: Callable | None,
    closed_values: Callable,
    same_grid: bool,
    title: str,
):
    """Maps of the first result's x, u and λ over (t, component), profiles of every result at a few times.

    Parameters
    ----------
    results : sequence of Result
        Checked already: one model.
    names : (state names, control names)
        The labels of the component axes' ends.
    closed : callable or None
        The closed form, drawn dotted on the profiles.
    closed_values : callable
        ``closed_values(closed, t, params, nx, nu)``: the closed form checked (`_checks._closed_values`).
    same_grid : bool
        Two results on one grid: a row of maps of their difference |first − second| is added.
    title : str
    """
    first = results[0]
    nx, nu = first.x.shape[1], first.u.shape[1]
    panels = (("x", first.t, nx, names[0]), ("u", first.t_u, nu, names[1]), ("lam", first.t_lam, nx, names[0]))
    map_rows = 2 if same_grid else 1
    height = 3.4 * (map_rows + 1) + 0.6
    fig, axes = plt.subplots(map_rows + 1, 3, figsize=(13, height), squeeze=False)
    # a fixed layout: a layout engine measures every label, several times the cost of drawing the figure
    fig.subplots_adjust(left=0.06, right=0.95, bottom=0.5 / height, top=1 - 0.55 / height, wspace=0.32, hspace=0.4)
    for col, (key, times, width, labels) in enumerate(panels):
        label = "λ" if key == "lam" else key
        values = np.asarray(getattr(first, key), dtype=float)
        _map(fig, axes[0, col], times, values, f"{label}: {first.method} {first.scheme.name}", labels, "viridis")
        if same_grid:
            diff = np.abs(values - np.asarray(getattr(results[1], key), dtype=float))
            floor = max(float(np.nanmax(np.abs(values), initial=0.0)), 1.0) * 1e-17
            shown = np.log10(np.maximum(diff, floor))
            ax = axes[1, col]
            _map(fig, ax, times, shown, f"log₁₀ |{first.method} − {results[1].method}| of {label}", labels, "magma")
        _profiles(axes[map_rows, col], results, key, width, label, closed, closed_values)
    axes[map_rows, 0].legend(fontsize=7, loc="best")
    fig.suptitle(title)
    return fig


def _map(fig, ax, times: np.ndarray, values: np.ndarray, title: str, labels: list[str], cmap: str) -> None:
    finite = values[np.isfinite(values)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    index = np.arange(values.shape[1])
    mesh = ax.pcolormesh(
        _edges(times), _edges(index), values.T, cmap=cmap, vmin=lo, vmax=hi if hi > lo else lo + 1, shading="flat"
    )
    mesh.set_rasterized(True)
    bar = fig.colorbar(mesh, ax=ax, shrink=0.9, pad=0.02)
    bar.locator = MaxNLocator(5)  # few ticks: laying out tick labels is most of the time a figure takes
    ax.xaxis.set_major_locator(MaxNLocator(5))
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("t")
    ax.set_ylabel("component")
    ticks = np.unique(np.linspace(0, len(index) - 1, min(len(index), 5)).round().astype(int))
    ax.set_yticks(ticks, [labels[i] if i < len(labels) else str(i) for i in ticks], fontsize=8)


def _profiles(ax, results, key: str, width: int, label: str, closed, closed_values) -> None:
    """The first result's profiles (lines) at `PROFILE_FRACTIONS` of the horizon, the others as markers over them."""
    first = results[0]
    times = getattr(first, {"x": "t", "u": "t_u", "lam": "t_lam"}[key])
    T0, T1 = float(first.t[0]), float(first.t[-1])
    index = np.arange(width)
    picks = [_nearest(times, T0 + f * (T1 - T0)) for f in PROFILE_FRACTIONS]
    for n, k in enumerate(dict.fromkeys(picks)):
        color = f"C{n}"
        ax.plot(index, getattr(first, key)[k], "-", color=color, lw=1.3, label=f"t = {times[k]:.3g}")
        for m, other in enumerate(results[1:]):
            values = getattr(other, key)
            if values.shape == getattr(first, key).shape:
                ax.plot(index, values[k], "o^s"[m % 3], color=color, ms=3.5, mfc="none", mew=0.8)
        if closed is not None:
            exact = closed_values(closed, np.array([times[k]]), first.params, first.x.shape[1], first.u.shape[1])
            ax.plot(index, exact[key][0], "k:", lw=1.1, label="closed form" if n == 0 else None)
    others = ", ".join(f"{r.method} (markers)" for r in results[1:])
    ax.set_title(f"{label} profiles" + (f"; {others}" if others else ""), fontsize=9)
    ax.set_xlabel("component index")
    ax.set_ylabel(label)
    ax.grid(alpha=0.3)
