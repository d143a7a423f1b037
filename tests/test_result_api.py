"""What a user sees of a result from Python: repr, HTML, the one serialisation, JSON round trips, figures.

The closed form is checked against the model's `exact` evaluated here, the serialisation against the
JSON `ocpstab solve --json` and `ocpstab compare --json` write, and the round trip field by field.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import casadi as ca
import numpy as np
import pytest
from matplotlib.figure import Figure

import ocpstab
from ocpstab import MP, InputError, Result, Scheme, Status
from ocpstab._format import Summarised
from ocpstab.cli import main
from ocpstab.compare import compare
from ocpstab.models import jellyfish, load_model

POINT = {"alpha": 1e-2}
DT = 0.1


@pytest.fixture(scope="module")
def jelly():
    return jellyfish()


@pytest.fixture(scope="module")
def results(jelly):
    """An indirect and a direct solve of the jellyfish (closed form), and a direct solve with control bounds."""
    bounded = load_model("jellyfish-bounded")
    return {
        "indirect": ocpstab.solve(jelly, DT, MP, POINT),
        "direct": ocpstab.solve(jelly, DT, MP, POINT, method="direct"),
        "partitioned": ocpstab.solve(jelly, DT, Scheme(0.3, 0.7), POINT),
        "bounded": ocpstab.solve(bounded, DT, MP, POINT, method="direct"),
    }


def _plain(obj, path="") -> list[str]:
    """Where `obj` holds anything but plain, strict JSON types (finite floats)."""
    if isinstance(obj, dict):
        return [
            p
            for k, v in obj.items()
            for p in (([] if isinstance(k, str) else [f"{path} key"]) + _plain(v, f"{path}.{k}"))
        ]
    if isinstance(obj, list):
        return [p for i, v in enumerate(obj) for p in _plain(v, f"{path}[{i}]")]
    if isinstance(obj, float):
        return [] if math.isfinite(obj) else [f"{path} = {obj}"]
    if obj is None or type(obj) in (str, int, bool):
        return []
    return [f"{path}: {type(obj).__name__}"]


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.asarray(a).shape == np.asarray(b).shape and np.array_equal(a, b, equal_nan=True)
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and a == b


def assert_same_result(got: Result, want: Result) -> None:
    """Every field equal (arrays exactly, NaN where NaN); `stats` as JSON writes it."""
    for f in dataclasses.fields(Result):
        a, b = getattr(got, f.name), getattr(want, f.name)
        if f.name == "stats":
            b = json.loads(json.dumps(ocpstab.result.jsonable(b)))
        assert _same(a, b), f"{f.name}: {a!r} != {b!r}"
    assert isinstance(got.scheme, Scheme) and isinstance(got.status, Status)


# ---------------------------------------------------------------------- repr and HTML
@pytest.mark.parametrize("name", ["indirect", "direct", "partitioned", "bounded"])
def test_repr_is_a_short_summary(results, name):
    r = results[name]
    text = repr(r)
    assert len(text) < 400 and "\n" not in text
    for part in (r.model, r.method, r.scheme.name, f"alpha {r.alpha:.10g}", f"dt {r.dt:.10g}", f"N {r.N}",
                 f"status {r.status.value}", f"cost {r.cost:.10g}", f"residual {r.residual:.3g}"):  # fmt: skip
        assert part in text, (part, text)


def test_repr_stays_short_for_a_long_model_name_and_a_failure(results):
    r = dataclasses.replace(results["indirect"], model="m" * 1000, status=Status.SOLVER_FAILED, success=False,
                            message="x" * 5000)  # fmt: skip
    text = repr(r)
    assert len(text) < 400 and "solver_failed" in text and "x" * 100 not in text


def test_html_is_a_small_escaped_table(results):
    r = dataclasses.replace(results["indirect"], message="residual <1e-8 & fine")
    html = r._repr_html_()
    assert html.startswith("<table>") and html.endswith("</table>")
    assert "residual &lt;1e-8 &amp; fine" in html and "<1e-8" not in html
    assert html.count("<tr>") >= 10 and "error vs exact" in html and "43.47662607" in html


def test_comparison_repr_and_html(jelly):
    c = compare(jelly, DT, MP, {"alpha": 0.00249})  # just below the onset: an index of 2.6e-6
    text = repr(c)
    assert len(text) < 400 and "\n" not in text
    assert "indirect success, direct success" in text
    index = c.oscillation["indirect"]
    assert 1e-6 < index < 1e-5  # above the documented threshold
    assert f"indirect {index:.3g} (oscillatory)" in text
    html = c._repr_html_()
    assert html.startswith("<table>") and "oscillatory" in html and c.direct.message.split(".")[0] in html


# what each stability class needs (`repr=False`, the mixin as a base, its SUMMARY), checked on the real classes
REPORT_SUMMARY = (
    ("model", "model", "text"), ("scheme", "scheme", "scheme"), ("alpha", "alpha", "value"), ("dt", "dt", "value"),
    ("spectral radius", "spectral_radius", "value"), ("oscillatory", "oscillatory", "flag"),
    ("dichotomy preserved", "dichotomy_preserved", "flag"),
)  # fmt: skip
STEPWISE_SUMMARY = (
    ("model", "model", "text"), ("scheme", "scheme", "scheme"), ("alpha", "alpha", "value"), ("dt", "dt", "value"),
    ("steps", "spectral_radius", "count"), ("max spectral radius", "max_spectral_radius", "value"),
    ("oscillatory", "any_oscillatory", "flag"), ("dichotomy preserved", "all_dichotomy_preserved", "flag"),
)  # fmt: skip


def _summarised(obj, summary):
    """The report itself, once its class is checked to summarise exactly these rows."""
    assert isinstance(obj, Summarised) and type(obj).SUMMARY == summary
    return obj


def test_the_stability_reports_summary_mixin(jelly):
    from ocpstab.models.jellyfish import alpha_threshold

    rep = _summarised(ocpstab.analyse(jelly, DT, ocpstab.IE, {"alpha": 1e-3}), REPORT_SUMMARY)
    text = repr(rep)
    assert text.startswith("<StabilityReport: model jellyfish, scheme iE, alpha 0.001, dt 0.1, spectral radius 0.46")
    assert text.endswith("oscillatory yes, dichotomy preserved no>") and len(text) < 400
    assert "<caption" in rep._repr_html_() and "dichotomy preserved" in rep._repr_html_()
    pendulum = load_model("pendulum")
    r = ocpstab.solve(pendulum, 0.1, MP)
    step = _summarised(ocpstab.analyse_result(pendulum, r), STEPWISE_SUMMARY)
    assert f"steps {r.N}," in repr(step) and "max spectral radius" in repr(step) and len(repr(step)) < 400
    assert alpha_threshold(0.0, DT) > 1e-3  # iE at this point is below its threshold: oscillatory, as printed


# ---------------------------------------------------------------------- the one serialisation
def test_closed_form_is_attached_and_checked_against_the_model(jelly, results):
    for name in ("indirect", "direct", "partitioned"):
        r = results[name]
        ex = {k: jelly.exact(t, r.params)[k] for k, t in (("x", r.t), ("u", r.t_u), ("lam", r.t_lam))}
        assert set(r.closed_form) == {"exact", "error_vs_exact"}
        for key in ("x", "u", "lam"):
            np.testing.assert_array_equal(r.closed_form["exact"][key], ex[key])
            assert r.closed_form["error_vs_exact"][key] == np.max(np.abs(getattr(r, key) - ex[key]))
    ind, dire = (results[m].closed_form["error_vs_exact"] for m in ("indirect", "direct"))
    assert all(abs(ind[k] - dire[k]) < 1e-9 for k in ind)  # MP: the same discrete solution both ways


def test_no_closed_form_for_a_model_without_one():
    pendulum = load_model("pendulum")
    r = ocpstab.solve(pendulum, 0.1, MP)
    assert r.closed_form is None
    assert not {"exact", "error_vs_exact", "exact_error"} & set(r.to_dict())


def _user_model(exact):
    x, u, a = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("alpha")
    return ocpstab.Problem.define(name="mine", states=x, controls=u, parameters=[(a, 0.1, "control weight", True)],
                                  dynamics=-x + u, running_cost=0.5 * (x - 1) ** 2 + 0.5 * a * u**2,
                                  initial_state=0.0, horizon=1.0, exact=exact)  # fmt: skip


def test_an_unusable_closed_form_is_left_out_with_its_reason():
    def flat(t, values):
        n = len(t)
        return {"x": np.zeros(n), "u": np.zeros(n), "lam": np.zeros(n)}

    r = ocpstab.solve(_user_model(flat), 0.1, MP)
    assert r.success and r.closed_form == {
        "exact_error": "`exact(t, values)['x']` must have shape (len(t), nx) = (11, 1), got (11,)"
    }
    d = r.to_dict()
    assert "exact" not in d and "error_vs_exact" not in d and d["exact_error"] == r.closed_form["exact_error"]
    assert_same_result(Result.from_json(r.to_json()), r)


@pytest.mark.parametrize("name", ["indirect", "direct", "partitioned", "bounded"])
def test_to_dict_is_plain_json_and_round_trips(results, name):
    d = results[name].to_dict()
    assert _plain(d) == []
    assert json.loads(json.dumps(d, allow_nan=False)) == d


@pytest.mark.parametrize("method", ["indirect", "direct"])
def test_to_dict_is_what_the_command_line_writes(tmp_path, jelly, method):
    out = tmp_path / "r.json"
    assert main(["solve", "jellyfish", "--method", method, "--tau", "MP", "--alpha", "1e-2", "--dt", "0.1",
                 "--json", str(out)]) == 0  # fmt: skip
    written = json.loads(out.read_text())
    api = ocpstab.solve(jelly, DT, MP, POINT, method=method).to_dict()
    assert list(written) == list(api)  # the same keys, in the same order
    for d in (written, api):
        del d["timing"]
        del d["stats"]["build_cached"]
    assert written == api


def test_comparison_to_dict_is_what_compare_writes(tmp_path, jelly):
    out = tmp_path / "c.json"
    assert main(["compare", "jellyfish", "--tau", "MP", "--alpha", "1e-2", "--dt", "0.1", "--json", str(out)]) == 0
    written = json.loads(out.read_text())
    api = compare(jelly, DT, MP, POINT).to_dict()
    assert _plain(api) == [] and list(written) == list(api) == ["indirect", "direct", "diff", "oscillation", "status"]
    for d in (written, api):
        for method in ("indirect", "direct"):
            del d[method]["timing"]
            del d[method]["stats"]["build_cached"]
    assert written == api


@pytest.mark.parametrize("name", ["indirect", "direct", "partitioned", "bounded"])
def test_to_json_and_from_json_round_trip_every_field(tmp_path, results, name):
    r = results[name]
    assert_same_result(Result.from_json(r.to_json()), r)  # from the text
    path = r.to_json(tmp_path / "r.json")
    assert Path(path) == tmp_path / "r.json"
    assert_same_result(Result.from_json(path), r)  # from a file, by Path
    assert_same_result(Result.from_json(str(path)), r)  # and by name


def test_non_finite_numbers_and_open_bounds_round_trip(results):
    r = results["bounded"]
    x = r.x.copy()
    x[3, 0] = np.nan
    x[4, 0] = np.inf
    broken = dataclasses.replace(r, x=x, cost=math.nan, residual=math.inf, success=False, status=Status.NONFINITE,
                                 control_bounds=(np.array([-np.inf]), np.array([np.inf])))  # fmt: skip
    d = broken.to_dict()
    assert d["x"][3] == [None] and d["x"][4] == [None] and d["cost"] is None and d["residual"] is None
    assert d["control_bounds"] == {"lower": [None], "upper": [None]}
    back = Result.from_json(json.dumps(d))
    assert np.isnan(back.x[3, 0]) and np.isnan(back.x[4, 0])  # null reads as NaN: the JSON cannot tell inf
    assert math.isnan(back.cost) and math.isnan(back.residual) and back.status is Status.NONFINITE
    assert back.control_bounds[0][0] == -np.inf and back.control_bounds[1][0] == np.inf
    np.testing.assert_array_equal(np.delete(back.x, [3, 4], axis=0), np.delete(r.x, [3, 4], axis=0))


def test_from_json_reads_what_the_command_line_wrote(tmp_path, jelly):
    out = tmp_path / "r.json"
    argv = ["solve", "jellyfish", "--tau", "0.3", "--tau-costate", "0.7", "--alpha", "1e-2", "--dt", "0.1"]
    assert main([*argv, "--json", str(out)]) == 0
    back = Result.from_json(out)
    want = ocpstab.solve(jelly, DT, Scheme(0.3, 0.7), POINT)
    assert back.scheme == Scheme(0.3, 0.7) and back.N == 100 and back.status is Status.SUCCESS
    for key in ("t", "x", "u", "t_u", "lam", "t_lam"):
        np.testing.assert_array_equal(getattr(back, key), getattr(want, key))
    np.testing.assert_array_equal(back.closed_form["exact"]["x"], want.closed_form["exact"]["x"])


@pytest.mark.parametrize(
    ("source", "fragment"),
    [
        ("{not json", "`source` is not valid JSON"),
        ('{"model": "m"}', "`source` is not a result"),
        ("/nonexistent/r.json", "`source` file '/nonexistent/r.json' cannot be read"),
        (42, "`source` must be JSON text or a file name, got int"),
    ],
)
def test_from_json_refuses_what_is_not_a_result(source, fragment):
    with pytest.raises(InputError, match=None) as info:
        Result.from_json(source)
    assert fragment in str(info.value)


def test_from_json_names_a_malformed_field(results):
    d = results["indirect"].to_dict()
    d["status"] = "fine"
    with pytest.raises(InputError, match="`source` is not a well-formed result: ValueError: 'fine'"):
        Result.from_json(json.dumps(d))
    d = results["indirect"].to_dict()
    d["tau"] = 2
    with pytest.raises(InputError, match=r"`source`: `tau` must be a number in \[0, 1\]"):
        Result.from_json(json.dumps(d))


# ---------------------------------------------------------------------- figures
def _lines(ax) -> list[np.ndarray]:
    return [np.asarray(line.get_ydata(), dtype=float) for line in ax.get_lines()]


def test_result_plot_draws_the_solution_and_the_closed_form(jelly, results):
    import matplotlib.pyplot as plt

    r = results["indirect"]
    fig = r.plot(jelly)
    try:
        assert isinstance(fig, Figure)
        assert len(fig.axes) == 2 * jelly.nx + jelly.nu == 3
        x, u, lam = (_lines(ax) for ax in fig.axes)
        assert len(x) == len(u) == len(lam) == 2  # the solution and the closed form
        np.testing.assert_array_equal(x[0], r.x[:, 0])
        np.testing.assert_array_equal(lam[0], r.lam[:, 0])
        tt = np.linspace(0.0, 10.0, 600)
        np.testing.assert_allclose(x[1], jelly.exact(tt, r.params)["x"][:, 0])
        assert [ax.get_ylabel() for ax in fig.axes] == ["v", "u", "λ[v]"]
    finally:
        plt.close(fig)
    fig = r.plot()  # without the problem: no closed form
    try:
        assert [len(ax.get_lines()) for ax in fig.axes] == [1, 1, 1]
    finally:
        plt.close(fig)


def test_result_plot_leaves_out_an_unusable_closed_form():
    import matplotlib.pyplot as plt

    def raises(t, values):
        raise RuntimeError("no closed form here")

    problem = _user_model(raises)
    r = ocpstab.solve(problem, 0.1, MP)
    assert "exact_error" in r.closed_form
    fig = r.plot(problem)
    try:
        assert [len(ax.get_lines()) for ax in fig.axes] == [1, 1, 1]
        assert [ax.get_ylabel() for ax in fig.axes] == ["x", "u", "λ[x]"]
    finally:
        plt.close(fig)


def test_comparison_plot_draws_both_solutions(jelly):
    import matplotlib.pyplot as plt

    c = compare(jelly, DT, MP, POINT)
    fig = c.plot(jelly)
    try:
        assert isinstance(fig, Figure) and len(fig.axes) == 4  # v, u, λ and the |indirect − direct| panel
        x = _lines(fig.axes[0])
        assert len(x) == 3  # indirect, direct, closed form
        np.testing.assert_array_equal(x[0], c.indirect.x[:, 0])
        np.testing.assert_array_equal(x[1], c.direct.x[:, 0])
        assert "max|Δx|" in fig._suptitle.get_text()
        labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
        assert labels == ["indirect MP", "direct MP", "closed form"]
    finally:
        plt.close(fig)


def test_the_getting_started_examples_run(tmp_path, monkeypatch):
    """docs/getting-started.md: its Python blocks run as printed, and the round trip they show holds."""
    import re

    import matplotlib.pyplot as plt

    page = (Path(__file__).resolve().parents[1] / "docs" / "getting-started.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python[^\n]*\n(.*?)```", page, flags=re.S)
    assert len(blocks) == 3
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"print": lambda *a, **k: None}
    for block in blocks:
        exec(compile(block, "getting-started.md", "exec"), namespace)
    assert isinstance(namespace["fig"], Figure)
    plt.close(namespace["fig"])
    assert_same_result(namespace["back"], namespace["result"])
    assert json.loads((tmp_path / "result.json").read_text()) == namespace["result"].to_dict()
