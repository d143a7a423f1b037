"""Figures read where readers look: no colliding labels, labels beside their traces, legends off the data and
axis labels, and the comparison's zig-zag near t = T shown in an inset on the last steps.

Each check is geometric, on the drawn figure (the text boxes after a draw), or compares what is drawn with the
solution arrays themselves.
"""

from __future__ import annotations

import importlib.util
import itertools
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

from ocpstab import InputError
from ocpstab.compare import compare
from ocpstab.models import load_model

ROOT = Path(__file__).resolve().parents[1]


def _boxes(fig, texts):
    renderer = fig.canvas.get_renderer()
    return [t.get_window_extent(renderer) for t in texts if t.get_visible() and t.get_text()]


def _overlap(a, b, pad: float = 0.5) -> bool:
    return a.x0 < b.x1 - pad and b.x0 < a.x1 - pad and a.y0 < b.y1 - pad and b.y0 < a.y1 - pad


@pytest.fixture(scope="module")
def heat_data():
    from ocpstab.paper import heat
    from ocpstab.paper.plan import QUICK

    return heat._compute(QUICK, 1)  # table, kept, ringing, bound, phase: what heat_study draws


def test_heat_phase_nx_ticks_are_integers_that_do_not_collide(heat_data):
    from ocpstab.paper.heat import BOUND_ALPHA
    from ocpstab.paper.heat_figures import phase_figure

    _, _, _, bound, phase = heat_data
    fig = phase_figure(phase, bound, BOUND_ALPHA)
    fig.canvas.draw()
    bottom = [ax for ax in fig.axes if ax.get_xlabel() == "nx"]
    assert len(bottom) == 3
    labels = []
    for ax in bottom:
        lo, hi = ax.get_xlim()
        shown = [t for t in ax.get_xticklabels() if t.get_text() and lo <= t.get_position()[0] <= hi]
        assert shown and all(t.get_text().isdigit() for t in shown), [t.get_text() for t in shown]
        assert not [t for t in ax.get_xticklabels(minor=True) if t.get_text()]
        labels += [t for t in shown]
    boxes = _boxes(fig, labels)
    assert not [(a, b) for a, b in itertools.combinations(boxes, 2) if _overlap(a, b)]


def test_heat_ringing_mode_labels_sit_just_above_their_traces(heat_data):
    from ocpstab.paper.heat_figures import ringing_figure

    _, kept, ringing, _, _ = heat_data
    fig = ringing_figure(kept, ringing)
    ax = fig.axes[1]
    assert ax.get_title().startswith("(b)")
    traces = [line for line in ax.get_lines() if line.get_marker() == "s"]  # the MP traces, one per mode
    labels = [t for t in ax.texts if t.get_text().startswith("mode ")]
    assert len(traces) == len(labels) == 3
    for trace, label in zip(traces, labels):
        y = np.asarray(trace.get_ydata())
        steady = float(np.median(y[len(y) // 2 :]))
        gap = label.xy[1] - steady
        assert 0.0 < gap < 1.0, (label.get_text(), steady, label.xy[1])  # above its own trace, below the next


def _hook_figures():
    spec = importlib.util.spec_from_file_location("docs_hook_figures", ROOT / "docs" / "hooks" / "figures.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_docs_phase_figure_legend_keeps_off_the_axis_labels(tmp_path, monkeypatch):
    from ocpstab.plots import plt

    hook = _hook_figures()
    drawn = []
    monkeypatch.setattr(hook, "_save", lambda fig, path: drawn.append(fig))
    hook.phase(tmp_path / "phase.png")
    (fig,) = drawn
    try:
        fig.canvas.draw()
        (legend,) = fig.legends
        box = legend.get_window_extent(fig.canvas.get_renderer())
        xlabels = _boxes(fig, [ax.xaxis.label for ax in fig.axes if ax.get_visible()])
        ticks = _boxes(fig, [t for ax in fig.axes if ax.get_visible() for t in ax.get_xticklabels()])
        assert len(xlabels) == 4
        assert not [b for b in xlabels + ticks if _overlap(box, b)]
    finally:
        plt.close(fig)


@pytest.fixture(scope="module")
def zigzag():
    return compare(load_model("jellyfish"), 0.1, 0.0, {"alpha": 3e-3})  # indirect iE zig-zags near t = T


def test_the_comparison_figure_has_an_inset_on_the_last_steps(zigzag):
    fig = zigzag.plot()
    fig.canvas.draw()
    panels = fig.axes[:3]  # v, u, λ (the fourth is the difference)
    r = zigzag.indirect
    for ax, values, times in zip(panels, (r.x[:, 0], r.u[:, 0], r.lam[:, 0]), (r.t, r.t_u, r.t_lam)):
        insets = [child for child in ax.child_axes]
        assert len(insets) == 1
        inset = insets[0]
        lo, hi = inset.get_xlim()
        assert hi >= r.t[-1] and np.isclose(hi - lo, 8.0 * r.dt + r.dt)  # the last 8 steps, half a step each side
        first = inset.get_lines()[0]  # the indirect solution itself, redrawn
        np.testing.assert_array_equal(first.get_xdata(), times)
        np.testing.assert_array_equal(first.get_ydata(), values)
        inside = values[(times >= lo) & (times <= hi)]
        y0, y1 = inset.get_ylim()
        assert y0 <= inside.min() and inside.max() <= y1  # the zig-zag fills the inset
        assert (inside.max() - inside.min()) > 0.3 * (y1 - y0)
    legend = panels[0].get_legend().get_window_extent(fig.canvas.get_renderer())
    inset_box = panels[0].child_axes[0].get_tightbbox(fig.canvas.get_renderer())
    assert not _overlap(legend, inset_box)


def test_one_result_has_no_inset_unless_asked(zigzag):
    assert not zigzag.indirect.plot().axes[0].child_axes
    from ocpstab.plots import plot_solutions

    assert len(plot_solutions([zigzag.indirect], inset=True).axes[0].child_axes) == 1
    with pytest.raises(InputError, match="`inset` must be True, False or None"):
        plot_solutions([zigzag.indirect], inset="yes")
