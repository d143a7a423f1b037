"""Indirect versus direct on one problem, scheme and parameter set; and indirect from direct.

The direct transcription with state τ is the indirect *partitioned* scheme
``Scheme(tau, 1 - tau)`` (see `ocpstab.methods.direct`), so the two methods agree for
τ = ½ (MP) and differ, by O(1) at coarse Δt, for τ ≠ ½ where the indirect scheme is the
unpartitioned Eq. 6.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ._format import Summarised, fmt_error, fmt_value, html_table
from .errors import InputError
from .methods import Direct, Indirect, Method, method_for
from .oscillation import THRESHOLD, oscillation_index
from .pipeline import solve
from .problem import Problem, check_problem
from .result import Result, closed_form_drawable, jsonable
from .scheme import RKScheme, Scheme, as_scheme

__all__ = ["Comparison", "compare", "differences", "oscillation", "oscillation_text", "solve_indirect_from_direct"]


def oscillation(result: Result) -> float:
    """The oscillation index of a result (`ocpstab.oscillation.oscillation_index`, the max over x, u, λ)."""
    return float(oscillation_index(result).value)


def oscillation_text(index: float, threshold: float = THRESHOLD) -> str:
    """An oscillation index as a human line shows it: ``2.6e-06 (oscillatory)``, ``0 (smooth)``."""
    for name, value in (("index", index), ("threshold", threshold)):
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            raise InputError(f"`{name}` must be a number, got {value!r}")
    return f"{fmt_error(index)} ({'oscillatory' if index > threshold else 'smooth'})"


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
    """

    indirect: Result
    direct: Result
    diff: dict[str, float]
    oscillation: dict[str, float]
    status: dict[str, str]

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
        ``oscillation`` and ``status`` as the attributes (a non-finite difference is None).
        """
        return jsonable(
            {
                "indirect": self.indirect.to_dict(),
                "direct": self.direct.to_dict(),
                "diff": dict(self.diff),
                "oscillation": dict(self.oscillation),
                "status": dict(self.status),
            }
        )

    def plot(self, problem: Problem | None = None, *, title: str | None = None) -> Any:
        """Both solutions (x, u, λ) laid over each other: a matplotlib Figure.

        Calls `ocpstab.plots.plot_solutions`, imported inside the method (plotting stays in
        `ocpstab.plots`; importing this module never imports matplotlib).

        Parameters
        ----------
        problem : Problem, optional
            The problem solved: its names label the axes, and its closed form, where it has one
            usable at this point for both results, is drawn.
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
        exact = closed_form_drawable(self.indirect, problem) and closed_form_drawable(self.direct, problem)
        return plots.plot_solutions([self.indirect, self.direct], title=title, problem=problem, exact=exact)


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

    Returns
    -------
    Comparison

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
    dir_method = _side(direct, "direct", Indirect) or Direct(ipopt_options=ipopt_options)
    ind = solve(problem, dt, scheme, params, method=ind_method)
    dire = solve(problem, dt, scheme.state_scheme(), params, method=dir_method)
    finite = all(np.all(np.isfinite(a)) for a in (ind.x, ind.u, ind.lam, dire.x, dire.u, dire.lam))
    diff = differences(ind, dire) if finite else dict.fromkeys(("x", "u", "lam", "cost"), math.nan)
    return Comparison(
        indirect=ind,
        direct=dire,
        diff=diff,
        oscillation={"indirect": oscillation(ind), "direct": oscillation(dire)},
        status={"indirect": ind.status.value, "direct": dire.status.value},
    )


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
    return replace(ind, stats=stats, message=message, solve_s=ind.solve_s + dire.solve_s)
