"""What a user sees of a sweep: a one-line summary, a notebook table per scheme, the phase diagram with theory."""

from __future__ import annotations

from collections import Counter
from typing import Any

from .._format import fmt_seconds, fmt_value, html_table
from .._named import named_problem
from ..errors import InputError
from ..problem import Problem
from ._output import theory_curves
from ._spec import scheme_of

#: The observed classes in the order a summary lists them.
CLASSES = ("smooth", "oscillatory", "unstable", "failed", "unknown")


def _scheme_name(tau: float | str) -> str:
    return tau if isinstance(tau, str) else scheme_of(tau).name


def _span(values) -> str:
    values = sorted(values)
    if not values:
        return "none"
    if len(values) == 1:
        return fmt_value(values[0])
    return f"{fmt_value(values[0])}…{fmt_value(values[-1])} ({len(values)})"


def _counts(records) -> str:
    counts = Counter(r.get("observed_class") for r in records)
    text = ", ".join(f"{counts[c]} {c}" for c in CLASSES if counts[c])
    lost = sum(1 for r in records if not r.get("dichotomy_preserved", True))
    return (text or "none") + (f"; {lost} lost the dichotomy" if lost else "")


def summary(sweep: Any) -> tuple[str, list[tuple[str, str]]]:
    """The rows of the repr and of the notebook table: the spec, the point counts, the time."""
    spec = sweep.spec
    rows = [
        ("model", spec.model),
        ("methods", "+".join(spec.methods)),
        ("schemes", "+".join(_scheme_name(t) for t in spec.taus)),
        ("alpha", _span(spec.grid.alphas)),
        ("dt", _span(spec.grid.dts)),
        ("points", f"{len(sweep.records)}: {_counts(sweep.records)}"),
        ("time", fmt_seconds(sweep.seconds)),
    ]
    if sweep.notes:
        rows.append(("notes", str(len(sweep.notes))))
    if sweep.folder is not None:
        rows.append(("folder", str(sweep.folder)))
    return "Sweep", rows


def html(sweep: Any) -> str:
    """The summary table, a row of class counts per method and scheme, and the notes."""
    _, rows = summary(sweep)
    rows = [r for r in rows if r[0] != "notes"]
    for method in sweep.spec.methods:
        for tau in sweep.spec.taus:
            mine = [r for r in sweep.records if r["method"] == method and r["tau"] == tau]
            rows.append((f"{method} {_scheme_name(tau)}", _counts(mine)))
    rows.append(("theory curves", str(len(sweep.theory)) if sweep.theory else "none attached (see Sweep.with_theory)"))
    rows += [("note", n) for n in sweep.notes]
    return html_table("Sweep", rows)


def theory_for(sweep: Any, problem: Problem | None) -> tuple[tuple[dict[str, Any], ...], tuple[str, ...]]:
    """The sweep's theory curves: those attached, else those of `problem` (default: the model the spec names).

    Returns the curves and notes (why there are none, a scheme without theory).
    """
    if sweep.theory:
        return sweep.theory, ()
    if problem is not None and not isinstance(problem, Problem):
        raise InputError(f"`problem` must be an ocpstab.Problem or None, got {type(problem).__name__}")
    problem = named_problem(sweep.spec.model) if problem is None else problem
    if problem is None:
        return (), (f"no theory curves: model {sweep.spec.model!r} is not loaded here (pass problem=)",)
    if (problem.source or problem.name) != sweep.spec.model:  # the name the spec records
        raise InputError(f"`problem` is model {problem.source or problem.name!r}, the sweep is of {sweep.spec.model!r}")
    if not problem.is_linear_quadratic:
        return (), (f"no theory curves: model {sweep.spec.model!r} is not linear-quadratic",)
    missing: list[str] = []
    curves = theory_curves(sweep.spec, problem, missing=missing)
    return tuple(curves), tuple(missing)


def plot(sweep: Any, problem: Problem | None = None, title: str | None = None) -> Any:
    """`ocpstab.plots.plot_phase` of the records under the theory curves (`theory_for`)."""
    from .. import plots

    curves, _ = theory_for(sweep, problem)
    if title is None:
        title = f"{sweep.spec.model}: observed classes and theoretical onset"
    return plots.plot_phase(list(sweep.records), list(curves), title=title)
