"""Views that fit the model: maps for many states, value comparisons, JSON of comparisons, sweep summaries.

References are independent of the code under test: the solution arrays themselves, numpy's own
comparison, the jellyfish's closed-form onset α_th,MP = (Δt/2)² / (1 − (Δt/2)²), record counts.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
from collections import Counter

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.collections import QuadMesh
from PIL import Image

from ocpstab import InputError, Result, solve
from ocpstab.compare import Comparison, compare
from ocpstab.models import load_model
from ocpstab.sweep import run_sweep

from .test_result_api import assert_same_result


@pytest.fixture(scope="module")
def heat_result():
    return solve(load_model("heat:nx=20"), 0.05, 0.5, {"alpha": 1e-2}, method="direct")


@pytest.fixture(scope="module")
def jelly_pair():
    problem = load_model("jellyfish")
    return solve(problem, 0.1, 0.5, method="indirect"), solve(problem, 0.1, 0.5, method="direct")


def _panels(fig):
    """The axes of a figure that are not colour bars."""
    return [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]


# ---------------------------------------------------------------------- maps for many states
def test_heat_is_drawn_as_maps_and_profiles_not_one_panel_per_component(heat_result):
    r = heat_result
    fig = r.plot()
    panels = _panels(fig)
    assert len(panels) == 6  # x, u, λ maps and their profiles (one panel per component would be 60)
    assert fig.get_figheight() < 10
    meshes = [c for ax in panels for c in ax.collections if isinstance(c, QuadMesh)]
    assert len(meshes) == 3
    for mesh, values in zip(meshes, (r.x, r.u, r.lam)):  # each map is the solution itself, component by time
        np.testing.assert_array_equal(np.asarray(mesh.get_array()).reshape(values.T.shape), values.T)
    k = int(np.argmin(np.abs(r.t - 0.5)))  # the profile at T/2 is the state at that node
    half = next(line for line in panels[3].get_lines() if line.get_label() == f"t = {r.t[k]:.3g}")
    np.testing.assert_array_equal(half.get_ydata(), r.x[k])
    png = io.BytesIO()
    fig.savefig(png, format="png")
    assert png.tell() < 2_000_000
    with Image.open(io.BytesIO(png.getvalue())) as image:
        width, height = image.size
    assert width <= 2000 and height <= 1500


def test_two_heat_results_add_a_row_of_difference_maps(heat_result):
    problem = load_model("heat:nx=20")
    other = solve(problem, 0.05, 0.5, {"alpha": 1e-2}, method="indirect")
    from ocpstab.plots import plot_solutions

    fig = plot_solutions([heat_result, other], problem=problem)
    meshes = [c for ax in _panels(fig) for c in ax.collections if isinstance(c, QuadMesh)]
    assert len(_panels(fig)) == 9 and len(meshes) == 6
    floor = max(np.abs(heat_result.x).max(), 1.0) * 1e-17
    want = np.log10(np.maximum(np.abs(heat_result.x - other.x), floor)).T
    np.testing.assert_allclose(np.asarray(meshes[3].get_array()).reshape(want.shape), want)


def test_a_small_model_keeps_one_panel_per_component(jelly_pair):
    fig = jelly_pair[0].plot()
    assert len(fig.axes) == 3  # v, u, λ


def test_view_can_be_chosen_and_is_checked(heat_result):
    assert len(_panels(heat_result.plot(view="lines"))) == 60
    with pytest.raises(InputError, match="`view` must be one of auto, lines, maps"):
        heat_result.plot(view="map")


def test_cli_plot_of_heat_50_is_a_small_figure(tmp_path):
    from ocpstab.cli import main

    out = tmp_path / "f.png"
    argv = ["solve", "heat:nx=50", "--method", "direct", "--tau", "0.5", "--alpha", "1e-2", "--dt", "0.01"]
    assert main([*argv, "--plot", str(out), "--quiet"]) == 0
    assert 0 < out.stat().st_size < 2_000_000
    with Image.open(out) as image:
        width, height = image.size
    assert width <= 2000 and height <= 1500


# ---------------------------------------------------------------------- labels from the model named
def test_plot_without_the_problem_labels_with_the_named_model(jelly_pair):
    r = jelly_pair[0]
    problem = load_model("jellyfish")
    for result in (r, Result.from_json(r.to_json())):
        labels = [ax.get_ylabel() for ax in result.plot().axes]
        assert labels == [*problem.state_names, *problem.control_names, *(f"λ[{n}]" for n in problem.state_names)]
        assert "x[0]" not in labels


def test_a_model_file_named_by_a_result_is_never_imported(tmp_path, jelly_pair):
    marker = tmp_path / "imported"
    model = tmp_path / "evil.py"
    model.write_text(f"open({str(marker)!r}, 'w').close()\n")
    r = dataclasses.replace(jelly_pair[0], model=f"{model}:P")
    labels = [ax.get_ylabel() for ax in r.plot().axes]
    assert labels[0] == "x[0]" and not marker.exists()


# ---------------------------------------------------------------------- value comparison
def test_a_result_equals_its_json_round_trip(jelly_pair, heat_result):
    for r in (*jelly_pair, heat_result):
        back = Result.from_json(r.to_json())
        assert back == r and r == back
        assert_same_result(back, r)  # the field-by-field reference of the serialisation tests


def test_equality_sees_one_changed_value(jelly_pair):
    r = jelly_pair[0]
    x = r.x.copy()
    x[3, 0] = np.nextafter(x[3, 0], np.inf)
    assert dataclasses.replace(r, x=x) != r
    assert dataclasses.replace(r, message=r.message + " ") != r
    assert (r == "a result") is False and r != 3


def test_allclose_agrees_with_numpy(jelly_pair):
    ind, dire = jelly_pair
    for rtol, atol in ((1e-9, 0.0), (0.0, 1e-8), (0.0, 1e-15), (1e-14, 0.0)):
        want = all(
            np.allclose(getattr(ind, k), getattr(dire, k), rtol=rtol, atol=atol)
            for k in ("t", "x", "u", "t_u", "lam", "t_lam", "cost", "dt")
        )
        assert ind.allclose(dire, rtol=rtol, atol=atol) is want
    assert ind.allclose(dire, atol=1e-8)  # MP: indirect and direct solve one discrete system
    assert not ind.allclose(dire, rtol=0.0, atol=1e-16)


def test_allclose_tells_different_schemes_apart():
    problem = load_model("jellyfish")
    a = solve(problem, 0.1, 0.0, method="indirect")
    b = solve(problem, 0.1, 0.0, method="direct")  # the partitioned pairing: O(Δt) apart
    assert np.max(np.abs(a.x - b.x)) > 1e-3
    assert not a.allclose(b, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("bad", [-1.0, math.nan, "1e-3", True])
def test_allclose_refuses_a_bad_tolerance(jelly_pair, bad):
    with pytest.raises(InputError, match="`rtol` must be a non-negative number"):
        jelly_pair[0].allclose(jelly_pair[1], rtol=bad)
    with pytest.raises(InputError, match=r"`other` must be an ocpstab\.Result"):
        jelly_pair[0].allclose(jelly_pair[1].to_dict())


# ---------------------------------------------------------------------- comparison JSON
def test_comparison_round_trips_every_field(tmp_path):
    c = compare(load_model("jellyfish"), 0.1, 0.0)
    for back in (Comparison.from_json(c.to_json()), Comparison.from_json(c.to_json(tmp_path / "c.json"))):
        assert_same_result(back.indirect, c.indirect)
        assert_same_result(back.direct, c.direct)
        assert (back.diff, back.oscillation, back.status) == (c.diff, c.oscillation, c.status)
        assert back == c
    assert json.loads(c.to_json()) == c.to_dict()


def test_comparison_with_a_nonfinite_difference_round_trips():
    c = compare(load_model("jellyfish"), 0.1, 0.5)
    nan = dataclasses.replace(c, diff={**c.diff, "x": math.nan})
    back = Comparison.from_json(nan.to_json())
    assert math.isnan(back.diff["x"]) and back == nan and back != c


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ('{"indirect": {}}', "is not a comparison"),
        ("{not json", "is not valid JSON"),
        ('{"indirect": {}, "direct": {}, "diff": {}, "oscillation": {}, "status": {}}', "key 'indirect'"),
    ],
)
def test_comparison_from_bad_json_names_the_problem(text, fragment):
    with pytest.raises(InputError, match=fragment):
        Comparison.from_json(text)


# ---------------------------------------------------------------------- sweeps
@pytest.fixture(scope="module")
def sweep():
    return run_sweep(load_model("jellyfish"), methods=("indirect", "direct"), taus=(0.5,),
                     alpha=(1e-3, 1e-1, 4), dt=(0.02, 0.4, 4), jobs=1)  # fmt: skip


def test_sweep_repr_is_one_short_line_with_the_counts(sweep):
    text = repr(sweep)
    assert "\n" not in text and len(text) < 400
    counts = Counter(r["observed_class"] for r in sweep.records)
    assert f"points {len(sweep.records)}: " in text
    for cls, n in counts.items():
        assert f"{n} {cls}" in text
    assert "jellyfish" in text and "MP" in text


def test_sweep_html_has_a_row_per_method_and_scheme(sweep):
    html = sweep._repr_html_()
    assert html.startswith("<table>") and len(html) < 5000
    for method in ("indirect", "direct"):
        mine = Counter(r["observed_class"] for r in sweep.records if r["method"] == method)
        row = ", ".join(f"{n} {c}" for c, n in sorted(mine.items(), key=lambda kv: kv[0] != "smooth"))
        assert f"<th style='text-align:left'>{method} MP</th><td style='text-align:left'>{row}" in html


def test_sweep_plot_draws_the_theory_onset(sweep):
    assert sweep.theory == ()  # no folder: none attached
    fig = sweep.plot()
    lines = [line for ax in fig.axes for line in ax.get_lines() if line.get_color() == "k"]
    assert len(lines) == 2  # one onset curve per panel
    for line in lines:
        dt, alpha = np.asarray(line.get_ydata()), np.asarray(line.get_xdata())
        half = (dt / 2) ** 2
        np.testing.assert_allclose(alpha, half / (1 - half), rtol=2e-3)  # the jellyfish's α_th,MP


def test_sweep_with_theory_attaches_the_curves(sweep):
    attached = sweep.with_theory()
    assert len(attached.theory) == 2 and attached.records == sweep.records
    assert attached.with_theory() is not None and attached.with_theory().theory == attached.theory
    with pytest.raises(InputError, match="`problem` is model 'pendulum'"):
        sweep.with_theory(load_model("pendulum"))


def test_sweep_progress_uses_tqdm_auto(monkeypatch):
    import tqdm.auto

    made = []

    class Bar:
        def __init__(self, *args, **kwargs):
            made.append(kwargs)

        def update(self, n):
            made.append(n)

        def close(self):
            made.append("closed")

    monkeypatch.setattr(tqdm.auto, "tqdm", Bar)
    run_sweep(load_model("jellyfish"), alpha=(1e-2, 1e-1, 2), dt=(0.1, 0.2, 2), jobs=1, progress=True)
    assert made and made[0]["total"] == 4 and made[-1] == "closed"


# ---------------------------------------------------------------------- the documented examples
@pytest.mark.parametrize(
    ("page", "heading"),
    [
        ("guide/comparison.md", "Comparing results and saving comparisons"),
        ("guide/sweeps.md", "Looking at a sweep"),
        ("models/heat.md", "Figures of a solution"),
    ],
)
def test_the_documented_views_run_and_print_what_the_page_shows(tmp_path, monkeypatch, capsys, page, heading):
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / page).read_text(encoding="utf-8")
    section = text.split(f"\n## {heading}\n", 1)[1].split("\n## ", 1)[0]
    (code, shown), *_ = re.findall(r"```python\n(.*?)```\n\n```text\n(.*?)```", section, flags=re.S)
    monkeypatch.chdir(tmp_path)
    exec(compile(code, f"{page}: {heading}", "exec"), {"__name__": "__doc_block__"})
    assert capsys.readouterr().out == shown
