"""An inset on a panel's last steps, where a scheme's zig-zag near t = T lives, placed where the panel is empty."""

from __future__ import annotations

import numpy as np

#: Candidate places of the inset, in axes coordinates (x0, y0, width, height): the four corners, then the middle.
PLACES = (
    (0.07, 0.48, 0.38, 0.38),
    (0.55, 0.48, 0.38, 0.38),
    (0.07, 0.17, 0.38, 0.38),
    (0.55, 0.17, 0.38, 0.38),
    (0.31, 0.32, 0.38, 0.38),
)  # room inside the frame for the inset's own tick labels and title
#: The margin about a place kept free of data too (axes coordinates).
MARGIN = 0.1
#: The steps an inset shows: at least this many, or this fraction of the horizon.
LAST_STEPS, LAST_FRACTION = 8, 0.08


def window(t: np.ndarray, dt: float) -> tuple[float, float, int]:
    """The last steps: max(`LAST_STEPS`, `LAST_FRACTION` of N) of them; their time span (half a step of margin)."""
    steps = min(len(t) - 1, max(LAST_STEPS, round(LAST_FRACTION * (len(t) - 1))))
    T1 = float(t[-1])
    return T1 - (steps + 0.5) * dt, T1 + 0.5 * dt, steps


def _points(ax, lines) -> np.ndarray:
    """The finite vertices of `lines` in axes coordinates."""
    to_axes = ax.transData + ax.transAxes.inverted()
    points = [np.column_stack([np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)])
              for line in lines]  # fmt: skip
    xy = to_axes.transform(np.concatenate(points)) if points else np.zeros((0, 2))
    return xy[np.all(np.isfinite(xy), axis=1)]


def _covered(xy: np.ndarray, box: tuple[float, float, float, float], m: float) -> int:
    """How many of `xy` lie in `box` (x0, y0, w, h) grown by `m` on every side."""
    x0, y0, w, h = box
    inside_x = (xy[:, 0] >= x0 - m) & (xy[:, 0] <= x0 + w + m)
    return int(np.sum(inside_x & (xy[:, 1] >= y0 - m) & (xy[:, 1] <= y0 + h + m)))


def _emptiest(ax, lines) -> tuple[float, float, float, float]:
    """The place (of `PLACES`) whose neighbourhood (its labels and title) holds the fewest drawn points."""
    xy = _points(ax, lines)
    return min(PLACES, key=lambda place: _covered(xy, place, MARGIN))


#: Where a legend may go (matplotlib's names) and the box it takes there, roughly (axes coordinates).
LEGEND_BOXES = {
    "upper left": (0.0, 0.7, 0.3, 0.3),
    "upper right": (0.7, 0.7, 0.3, 0.3),
    "lower left": (0.0, 0.0, 0.3, 0.3),
    "lower right": (0.7, 0.0, 0.3, 0.3),
    "center left": (0.0, 0.35, 0.3, 0.3),
    "center right": (0.7, 0.35, 0.3, 0.3),
    "upper center": (0.35, 0.7, 0.3, 0.3),
    "lower center": (0.35, 0.0, 0.3, 0.3),
}


def legend_loc(ax) -> str:
    """``"best"``, or on a panel with an inset the legend place clear of it that covers the fewest points."""
    place = getattr(ax, "_ocpstab_inset", None)
    if place is None:
        return "best"
    x0, y0, w, h = place

    def clear(box) -> bool:
        bx, by, bw, bh = box
        return bx + bw <= x0 - 0.02 or bx >= x0 + w + 0.02 or by + bh <= y0 - 0.1 or by >= y0 + h + 0.1

    xy = _points(ax, ax.get_lines())
    free = [loc for loc, box in LEGEND_BOXES.items() if clear(box)] or list(LEGEND_BOXES)
    return min(free, key=lambda loc: _covered(xy, LEGEND_BOXES[loc], 0.0))


def last_steps_inset(ax, t: np.ndarray, dt: float):
    """Redraw the panel's lines on its last steps in an inset (with the zoom marked on the panel); returns it.

    None when the panel has no line, or the window is the whole horizon (nothing to zoom).
    """
    lines = [line for line in ax.get_lines() if len(np.atleast_1d(line.get_xdata())) > 1]
    lo, hi, steps = window(t, dt)
    if not lines or steps >= len(t) - 1:
        return None
    ax.autoscale_view()
    place = _emptiest(ax, lines)
    inset = ax.inset_axes(place)
    ax._ocpstab_inset = place  # for `legend_loc`
    ys = []
    for line in lines:
        x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
        style = {
            "color": line.get_color(),
            "ls": line.get_linestyle(),
            "lw": line.get_linewidth(),
            "marker": line.get_marker(),
            "ms": line.get_markersize(),
            "mfc": line.get_markerfacecolor(),
            "mec": line.get_markeredgecolor(),
            "drawstyle": line.get_drawstyle(),
            "zorder": line.get_zorder(),
        }
        inset.plot(x, y, **style)
        inside = (x >= lo) & (x <= hi) & np.isfinite(y)
        ys.append(y[inside])
    values = np.concatenate(ys)
    if values.size:
        pad = 0.08 * (float(values.max() - values.min()) or max(abs(float(values.max())), 1e-12))
        inset.set_ylim(float(values.min()) - pad, float(values.max()) + pad)
    inset.set_xlim(lo, hi)
    inset.tick_params(labelsize=7)
    inset.set_title(f"last {steps} steps", fontsize=7, pad=2)
    inset.grid(alpha=0.3)
    ax.indicate_inset_zoom(inset, edgecolor="0.4")
    return inset
