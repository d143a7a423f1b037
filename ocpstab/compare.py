"""Indirect versus direct on one problem, scheme and parameter set; and indirect from direct.

The direct transcription with state τ is the indirect *partitioned* scheme
``Scheme(tau, 1 - tau)`` (see `ocpstab.methods.direct`), so the two methods agree for
τ = ½ (MP) and differ, by O(1) at coarse Δt, for τ ≠ ½ where the indirect scheme is the
unpartitioned Eq. 6.
"""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ._format import Summarised, fmt_error, fmt_value, html_table
from ._jsontext import read_json_source, write_json_document
from ._named import problem_of
from .errors import InputError
from .methods import Direct, Indirect, Method, method_for
from .oscillation import THRESHOLD, oscillation_index
from .pipeline import check_point, solve
from .problem import Problem, check_problem
from .result import Result, closed_form_drawable, jsonable
from .scheme import RKScheme, Scheme, as_scheme

__all__ = [
    "Comparison",
    "agreement",
    "compare",
    "differences",
    "oscillation",
    "oscillation_text",
    "solve_indirect_from_direct",
]


def oscillation(result: Result) -> float:
    """The oscillation index of a result (`ocpstab.oscillation.oscillation_index`, the max over x, u, λ).

    NaN for a result with NaN or infinite values: such a trajectory has no zig-zag to measure.
    """
    index = oscillation_index(result)  # validates `result`
    if not all(np.all(np.isfinite(a)) for a in (result.x, result.u, result.lam)):
        return math.nan
    return float(index.value)


def oscillation_text(index: float, threshold: float = THRESHOLD) -> str:
    """An oscillation index as a human line shows it: ``2.6e-06 (oscillatory)``, ``0 (smooth)``.

    NaN (a solution that is not finite) reads ``not measured (the solution is not finite)``.
    """
    for name, value in (("index", index), ("threshold", threshold)):
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise InputError(f"`{name}` must be a number, got {value!r}")
    if not math.isfinite(index):
        return "not measured (the solution is not finite)"
    return f"{fmt_error(index)} ({'oscillatory' if index > threshold else 'smooth'})"


#: Two solutions of the same discrete equations are distinct when they differ by more than this, relative
#: (max |Δx| or |Δu| against max(1, max |x|), max(1, max |u|)), or their costs by more than `COST_RTOL`.
SOLUTION_RTOL = 1e-5
COST_RTOL = 1e-7


def agreement(indirect: Result, direct: Result, diff: Mapping[str, float]) -> dict[str, Any]:
    """Whether the two methods found one solution, two, or cannot be told apart by the numbers alone.

    When both succeeded and the direct pairing is the indirect scheme (MP, Gauss: the same discrete
    equations), the discretisation explains no difference: solutions further apart than `SOLUTION_RTOL`
    (or costs than `COST_RTOL`) are two solutions, local optima of one discrete problem, and the lower
    cost is named.  With different pairings the methods solve different equations, whose difference
    the numbers alone do not bound: not judged (a cross-start tells).

    Returns
    -------
    dict
        ``same_equations`` (bool), ``distinct`` (True, False, or None when not judged), ``better``
        (``"indirect"``, ``"direct"`` or None), ``message`` (a sentence).
    """
    same = indirect.pairing == direct.pairing
    out: dict[str, Any] = {"same_equations": same, "distinct": None, "better": None}
    if not (indirect.success and direct.success):
        failed = " and ".join(r.method for r in (indirect, direct) if not r.success)
        out["message"] = f"not judged: the {failed} solve did not succeed"
        return out
    if not same:
        out["message"] = (
            f"not judged: the methods solve different discrete equations (indirect {indirect.pairing.name}, "
            f"direct {direct.pairing.name}), which differ by the discretisation"
        )
        return out
    scale_x = max(1.0, float(np.max(np.abs(indirect.x), initial=0.0)))
    scale_u = max(1.0, float(np.max(np.abs(indirect.u), initial=0.0)))
    cost_scale = max(1.0, abs(float(indirect.cost)))
    distinct = bool(
        diff["x"] > SOLUTION_RTOL * scale_x
        or diff["u"] > SOLUTION_RTOL * scale_u
        or diff["cost"] > COST_RTOL * cost_scale
    )
    out["distinct"] = distinct
    if not distinct:
        out["message"] = "one solution: both methods solve the same discrete equations and agree"
        return out
    better, worse = (indirect, direct) if indirect.cost < direct.cost else (direct, indirect)
    out["better"] = better.method
    out["message"] = (
        f"two different solutions of the same discrete equations (max |dx| {fmt_error(diff['x'])}, max |du| "
        f"{fmt_error(diff['u'])}), more than the discretisation can explain: local optima; the {better.method} "
        f"cost {fmt_value(better.cost)} is lower than the {worse.method} cost {fmt_value(worse.cost)}"
    )
    return out


@dataclass(frozen=True, repr=False)
class Comparison(Summarised):
    """Indirect and direct solutions of one discretised problem, side by side.

    Attributes
    ----------
    indirect, direct : Result
    diff : dict
        Max-abs differences on common times: ``x`` at the nodes, ``u`` at the control
        τ-points (the same for both methods), ``lam`` at the nodes (the direct nodal
        costates reconstructed from the multipliers against the indirect λ), and ``cost``
        (absolute difference of the discrete costs).
    oscillation : dict
        ``{"indirect": float, "direct": float}``, the oscillation index of `ocpstab.oscillation`.
    status : dict
        ``{"indirect": str, "direct": str}``, each method's status value.
    agreement : dict
        Whether the methods found one solution or two (`agreement`): ``same_equations``, ``distinct``
        (None: not judged), ``better`` (the method of the lower cost when distinct), ``message``; and,
        after a cross-start, ``cross_start`` (per method: whether the start from the other's solution
        was kept).
    """

    indirect: Result
    direct: Result
    diff: dict[str, float]
    oscillation: dict[str, float]
    status: dict[str, str]
    agreement: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """True when both solves succeeded."""
        return self.indirect.success and self.direct.success

    def _summary(self) -> tuple[str, list[tuple[str, str]]]:
        r = self.direct
        rows = [
            ("model", r.model or "?"),
            ("scheme", self.indirect.scheme.name),
            ("alpha", fmt_value(r.params.get("alpha"))),
            ("dt", fmt_value(r.dt)),
            ("N", str(r.N)),
            ("status", f"indirect {self.status['indirect']}, direct {self.status['direct']}"),
            ("max |indirect - direct|", ", ".join(f"{k} {fmt_error(v)}" for k, v in self.diff.items())),
            ("oscillation", ", ".join(f"{m} {oscillation_text(v)}" for m, v in self.oscillation.items())),
        ]
        return "Comparison", rows

    def __repr__(self) -> str:
        """One line, under 400 characters: the point, both statuses, the differences, the oscillation."""
        return Summarised.__repr__(self)

    def _repr_html_(self) -> str:
        """A small HTML table for notebooks: the summary and each method's cost and message."""
        _, rows = self._summary()
        for r in (self.indirect, self.direct):
            rows.append((f"{r.method} cost", fmt_value(r.cost)))
            rows.append((f"{r.method} message", r.message))
        return html_table("Comparison", rows)

    def to_dict(self) -> dict[str, Any]:
        """The JSON of ``ocpstab compare --json``, as plain JSON types.

        ``indirect`` and ``direct`` are each `ocpstab.Result.to_dict`; ``diff``,
        ``oscillation``, ``status`` and ``agreement`` as the attributes (a non-finite difference or
        index is None).
        """
        return jsonable(
            {
                "indirect": self.indirect.to_dict(),
                "direct": self.direct.to_dict(),
                "diff": dict(self.diff),
                "oscillation": dict(self.oscillation),
                "status": dict(self.status),
                "agreement": dict(self.agreement),
            }
        )

    def to_json(self, path: str | os.PathLike | None = None) -> str | Path:
        """The comparison as strict JSON text (`to_dict`, the JSON of ``ocpstab compare --json``), or written to `path`.

        Parameters
        ----------
        path : str or path-like, optional
            A file to write (atomically), ``-`` for standard output.  None: return the text.

        Returns
        -------
        str or Path
        """
        return write_json_document(self.to_dict(), path)

    @classmethod
    def from_json(cls, source: str | os.PathLike) -> Comparison:
        """Read a comparison written by `to_json` or ``ocpstab compare --json``.

        Parameters
        ----------
        source : str or path-like
            The JSON text itself (a string starting with ``{``), or the name of a file holding it.

        Returns
        -------
        Comparison
            Equal (``==``, field by field) to the comparison written; a difference written as
            None (not finite) reads NaN.

        Raises
        ------
        InputError
            If `source` cannot be read, is not JSON, or is not a comparison.
        """
        data, where = read_json_source(source)
        if not isinstance(data, Mapping) or not {"indirect", "direct", "diff", "oscillation", "status"} <= set(data):
            raise InputError(
                f"{where} is not a comparison (from Comparison.to_json or ocpstab compare --json): it needs the keys "
                "indirect, direct, diff, oscillation and status"
            )
        try:
            numbers_of = {
                key: {str(k): math.nan if v is None else float(v) for k, v in dict(data[key]).items()}
                for key in ("diff", "oscillation")
            }
            status = {str(k): str(v) for k, v in dict(data["status"]).items()}
        except (TypeError, ValueError) as exc:
            raise InputError(f"{where} is not a well-formed comparison: {exc}") from None
        return cls(
            indirect=Result.from_dict(data["indirect"], f"{where}, key 'indirect',"),
            direct=Result.from_dict(data["direct"], f"{where}, key 'direct',"),
            diff=numbers_of["diff"],
            oscillation=numbers_of["oscillation"],
            status=status,
        )

    def __eq__(self, other: object) -> bool:
        """Every field equal: both results (`Result.__eq__`), the differences, indices and statuses."""
        if not isinstance(other, Comparison):
            return NotImplemented
        return (
            self.indirect == other.indirect
            and self.direct == other.direct
            and self.status == other.status
            and all(_same_numbers(getattr(self, k), getattr(other, k)) for k in ("diff", "oscillation"))
        )

    def plot(self, problem: Problem | None = None, *, title: str | None = None) -> Any:
        """Both solutions (x, u, λ) laid over each other: a matplotlib Figure.

        Calls `ocpstab.plots.plot_solutions`, imported inside the method (plotting stays in
        `ocpstab.plots`; importing this module never imports matplotlib).

        Parameters
        ----------
        problem : Problem, optional
            The problem solved: its names label the axes, and its closed form, where it has one
            usable at this point for both results, is drawn.  Default: the model the results name
            (`ocpstab._named.problem_of`).
        title : str, optional
            Default: the model, scheme, α, Δt and max|Δx|.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from . import plots

        r = self.direct
        if title is None:
            title = (
                f"{r.model} {self.indirect.scheme.name}: α = {fmt_value(r.alpha)}, Δt = {fmt_value(r.dt)}; "
                f"max|Δx| = {fmt_error(self.diff['x'])}"
            )
        problem = problem_of(self.indirect) if problem is None else problem
        exact = closed_form_drawable(self.indirect, problem) and closed_form_drawable(self.direct, problem)
        return plots.plot_solutions([self.indirect, self.direct], title=title, problem=problem, exact=exact)


def _same_numbers(a: Mapping[str, float], b: Mapping[str, float]) -> bool:
    return a.keys() == b.keys() and all(a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])) for k in a)


def _maxabs(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)), initial=0.0))


def differences(indirect: Result, direct: Result) -> dict[str, float]:
    """Max-abs differences of x, u, λ (nodal) and cost between two results of the same N and Δt."""
    for name, r in (("indirect", indirect), ("direct", direct)):
        if not isinstance(r, Result):
            raise InputError(f"`{name}` must be an ocpstab.Result, got {type(r).__name__}")
    if indirect.N != direct.N or not math.isclose(indirect.dt, direct.dt):
        raise InputError("`indirect` and `direct` must share N and dt")
    if indirect.x.shape != direct.x.shape or indirect.u.shape != direct.u.shape:
        raise InputError("`indirect` and `direct` must be solutions of the same model")
    return {
        "x": _maxabs(indirect.x, direct.x),
        "u": _maxabs(indirect.u, direct.u),
        "lam": _maxabs(indirect.lam, direct.lam),
        "cost": abs(float(indirect.cost) - float(direct.cost)),
    }


def compare(
    problem: Problem,
    dt: float,
    scheme: Scheme | RKScheme | float | str,
    params: Mapping[str, float] | None = None,
    *,
    indirect_options: Mapping[str, Any] | None = None,
    ipopt_options: Mapping[str, Any] | None = None,
    indirect: Method | None = None,
    direct: Method | None = None,
    cross_start: bool = False,
) -> Comparison:
    """Solve one problem both ways with the same τ and compare.

    Parameters
    ----------
    problem : Problem
    dt : float
    scheme : Scheme, RKScheme, float or str
        The scheme of both methods.  The indirect method uses it as given (Eq. 6, or a
        partitioned scheme if given one); the direct method uses its state τ (its state
        tableau for a Runge–Kutta scheme).
    params : mapping, optional
    indirect_options : mapping, optional
        Options of `ocpstab.methods.Indirect` (solver, solver_options, continuation, tol).
    ipopt_options : mapping, optional
        Ipopt options of `ocpstab.methods.Direct`.
    indirect, direct : Method, optional
        The two method objects, instead of the options above.
    cross_start : bool
        When both solves succeed but the methods found different solutions (or solve different
        equations), solve each method again from the other's solution (``solve(..., guess=...)``)
        and keep, for each, the successful solve of lower cost: a local optimum of one method is
        then replaced by the better one the other found.

    Returns
    -------
    Comparison
        With `Comparison.agreement`: one solution, two (the lower cost named), or not judged.

    Examples
    --------
    >>> from ocpstab.compare import compare
    >>> from ocpstab.models import jellyfish
    >>> c = compare(jellyfish(), 0.1, 0.0, {"alpha": 3e-3})  # implicit Euler, below its threshold 1.01e-2
    >>> c.status
    {'indirect': 'success', 'direct': 'success'}
    >>> bool(c.oscillation["indirect"] > 0.1), bool(c.oscillation["direct"] < 1e-6)
    (True, True)
    """
    check_problem(problem)
    scheme = as_scheme(scheme)
    if indirect is not None and indirect_options is not None:
        raise InputError("give either `indirect` or `indirect_options`, not both")
    if direct is not None and ipopt_options is not None:
        raise InputError("give either `direct` or `ipopt_options`, not both")
    if indirect_options is not None and not isinstance(indirect_options, Mapping):
        raise InputError(f"`indirect_options` must be a mapping of Indirect options, got {indirect_options!r}")
    try:
        ind_method = _side(indirect, "indirect", Direct) or Indirect(**dict(indirect_options or {}))
    except TypeError as exc:
        raise InputError(f"`indirect_options`: {exc}") from None
    if not isinstance(cross_start, bool):
        raise InputError(f"`cross_start` must be True or False, got {cross_start!r}")
    dir_method = _side(direct, "direct", Indirect) or Direct(ipopt_options=ipopt_options)
    check_point(problem, dt, scheme, params, method=ind_method)  # both sides' refusals before either solve
    check_point(problem, dt, scheme.state_scheme(), params, method=dir_method)
    ind = solve(problem, dt, scheme, params, method=ind_method)
    dire = solve(problem, dt, scheme.state_scheme(), params, method=dir_method)
    diff = _differences(ind, dire)
    agree = agreement(ind, dire, diff)
    if cross_start and ind.success and dire.success and agree["distinct"] is not False:
        crossed = {}
        new_dire = solve(problem, dt, scheme.state_scheme(), params, method=dir_method, guess=ind)
        new_ind = solve(problem, dt, scheme, params, method=ind_method, guess=dire)
        if new_dire.success and new_dire.cost < dire.cost:
            dire, crossed["direct"] = new_dire, True
        if new_ind.success and new_ind.cost < ind.cost:
            ind, crossed["indirect"] = new_ind, True
        diff = _differences(ind, dire)
        agree = agreement(ind, dire, diff)
        agree["cross_start"] = {"direct": crossed.get("direct", False), "indirect": crossed.get("indirect", False)}
    return Comparison(
        indirect=ind,
        direct=dire,
        diff=diff,
        oscillation={"indirect": oscillation(ind), "direct": oscillation(dire)},
        status={"indirect": ind.status.value, "direct": dire.status.value},
        agreement=agree,
    )


def _differences(ind: Result, dire: Result) -> dict[str, float]:
    finite = all(np.all(np.isfinite(a)) for a in (ind.x, ind.u, ind.lam, dire.x, dire.u, dire.lam))
    return differences(ind, dire) if finite else dict.fromkeys(("x", "u", "lam", "cost"), math.nan)


def _side(method: object, argument: str, other: type[Method]) -> Method | None:
    """The method object of one side of a comparison (None when not given), refusing the other side's kind."""
    if method is None:
        return None
    try:
        m = method_for(method)  # type: ignore[arg-type]
    except InputError:
        raise InputError(f"`{argument}` must be a Method object or a method name, got {method!r}") from None
    if isinstance(m, other):
        raise InputError(f"`{argument}` must be a method of the {argument} kind, got {type(m).__name__}")
    return m


def solve_indirect_from_direct(
    problem: Problem,
    dt: float,
    scheme: Scheme | float | str,
    params: Mapping[str, float] | None = None,
    *,
    ipopt_options: Mapping[str, Any] | None = None,
    **indirect_options: Any,
) -> Result:
    """Solve the indirect scheme starting the rootfinder from the direct solution.

    The direct NLP (Ipopt, robust from a poor guess) is solved first with the same
    state τ; its states, controls and nodal costates initialise the indirect rootfinder.
    For the indirect partitioned scheme ``Scheme(tau, 1 - tau)`` this guess is already the
    solution; for the unpartitioned scheme at τ ≠ ½ it is an O(Δt) approximation, good
    enough for Newton.

    Parameters
    ----------
    problem, dt, scheme, params
        As for `ocpstab.solve_indirect`.
    ipopt_options : mapping, optional
        Ipopt options of the direct solve.
    **indirect_options
        Options of `ocpstab.methods.Indirect` (``solver``, ``solver_options``, ``tol``;
        ``continuation`` defaults to None here).

    Returns
    -------
    Result
        The indirect result; ``stats["from_direct"]`` records the direct solve's status,
        iterations and seconds.  If the direct solve fails, the indirect one is still
        attempted from its (unconverged) iterate when that is finite, else from the default.
    """
    check_problem(problem)
    scheme = as_scheme(scheme)
    if "guess" in indirect_options:
        raise InputError("`guess` is set by solve_indirect_from_direct; do not pass it")
    indirect_options.setdefault("continuation", None)
    try:
        method = Indirect(**indirect_options)
    except TypeError as exc:
        raise InputError(f"`indirect_options`: {exc}") from None
    dire = solve(problem, dt, scheme.state_scheme(), params, method=Direct(ipopt_options=ipopt_options))
    usable = all(np.all(np.isfinite(a)) for a in (dire.x, dire.u, dire.lam))
    guess = {"x": dire.x, "u": dire.u, "lam": dire.lam} if usable else None
    ind = solve(problem, dt, scheme, params, method=method, guess=guess)
    stats = dict(ind.stats)
    stats["from_direct"] = {
        "status": dire.status.value,
        "iterations": dire.iterations,
        "solve_s": dire.solve_s,
        "build_s": dire.build_s,
        "guess_used": usable,
    }
    message = ind.message + f" (initialised from the direct solution: {dire.status.value})"
    total = ind.total_s + dire.total_s
    return replace(ind, stats=stats, message=message, solve_s=ind.solve_s + dire.solve_s, total_s=total)
