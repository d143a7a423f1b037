"""Indirect versus direct on one problem, scheme and parameter set; and indirect from direct.

The direct transcription with state τ is the indirect *partitioned* scheme
``Scheme(tau, 1 - tau)`` (see :mod:`ocpstab.direct`), so the two methods agree for
τ = ½ (MP) and differ, by O(1) at coarse Δt, for τ ≠ ½ where the indirect scheme is the
unpartitioned Eq. 6.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .direct import nodal_costates, solve_direct
from .errors import InputError
from .indirect import solve_indirect
from .problem import Problem
from .result import Result
from .scheme import Scheme, as_scheme

__all__ = ["SOLVERS", "Comparison", "compare", "differences", "oscillation", "solve_indirect_from_direct", "solver_for"]

#: The solve function of each method: ``f(problem, dt, scheme, params, *, guess=None, ...) -> Result``.
SOLVERS = {"indirect": solve_indirect, "direct": solve_direct}


def solver_for(method: str):
    """The solve function of a method name (see :data:`SOLVERS`).

    Raises
    ------
    InputError
        For a name that is not ``indirect`` or ``direct``.
    """
    try:
        return SOLVERS[method]
    except (KeyError, TypeError):
        raise InputError(f"`method` must be 'indirect' or 'direct', got {method!r}") from None


def oscillation(result: Result) -> float:
    """The oscillation index of a result (:func:`ocpstab.oscillation.oscillation_index`, the max over x, u, λ)."""
    from .oscillation import oscillation_index

    return float(oscillation_index(result).value)


@dataclass(frozen=True)
class Comparison:
    """Indirect and direct solutions of one discretised problem, side by side.

    Attributes
    ----------
    indirect, direct : Result
    diff : dict
        Max-abs differences on common times: ``x`` at the nodes, ``u`` at the control
        τ-points (the same for both methods), ``lam`` at the nodes (the direct nodal
        costates reconstructed from the multipliers, :func:`ocpstab.direct.nodal_costates`,
        against the indirect λ), and ``cost`` (absolute difference of the discrete costs).
    oscillation : dict
        ``{"indirect": float, "direct": float}``, the oscillation index of :mod:`ocpstab.oscillation`.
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

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (without the two solutions)."""
        return {"diff": dict(self.diff), "oscillation": dict(self.oscillation), "status": dict(self.status)}


def _maxabs(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise AssertionError(f"shapes {a.shape} and {b.shape} differ")
    return float(np.max(np.abs(a - b), initial=0.0))


def differences(indirect: Result, direct: Result) -> dict[str, float]:
    """Max-abs differences of x, u, λ (nodal) and cost between two results of the same N and τ."""
    if indirect.N != direct.N or not math.isclose(indirect.dt, direct.dt):
        raise InputError("`indirect` and `direct` must share N and dt")
    return {
        "x": _maxabs(indirect.x, direct.x),
        "u": _maxabs(indirect.u, direct.u),
        "lam": _maxabs(nodal_costates(indirect), nodal_costates(direct)),
        "cost": abs(float(indirect.cost) - float(direct.cost)),
    }


def compare(
    problem: Problem,
    dt: float,
    scheme: Scheme | float | str,
    params: Mapping[str, float] | None = None,
    *,
    indirect_options: Mapping[str, Any] | None = None,
    ipopt_options: Mapping[str, Any] | None = None,
) -> Comparison:
    """Solve one problem both ways with the same τ and compare.

    Parameters
    ----------
    problem : Problem
    dt : float
    scheme : Scheme, float or str
        τ of both methods.  The indirect method uses it as given (Eq. 6, or a
        partitioned scheme if given one); the direct method uses its state τ.
    params : mapping, optional
    indirect_options : mapping, optional
        Keyword arguments for :func:`ocpstab.solve_indirect` (solver, continuation, …).
    ipopt_options : mapping, optional
        Ipopt options for :func:`ocpstab.direct.solve_direct`.

    Returns
    -------
    Comparison
    """
    scheme = as_scheme(scheme)
    ind = solve_indirect(problem, dt, scheme, params, **dict(indirect_options or {}))
    dire = solve_direct(problem, dt, Scheme(scheme.tau_x), params, ipopt_options=ipopt_options)
    finite = all(np.all(np.isfinite(a)) for a in (ind.x, ind.u, ind.lam, dire.x, dire.u, dire.lam))
    diff = differences(ind, dire) if finite else dict.fromkeys(("x", "u", "lam", "cost"), math.nan)
    return Comparison(
        indirect=ind,
        direct=dire,
        diff=diff,
        oscillation={"indirect": oscillation(ind), "direct": oscillation(dire)},
        status={"indirect": ind.status.value, "direct": dire.status.value},
    )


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
    state τ; its states, controls and nodal costates (:func:`ocpstab.direct.nodal_costates`)
    initialise the indirect rootfinder.  For the indirect partitioned scheme
    ``Scheme(tau, 1 - tau)`` this guess is already the solution; for the unpartitioned
    scheme at τ ≠ ½ it is an O(Δt) approximation, good enough for Newton.

    Parameters
    ----------
    problem, dt, scheme, params
        As for :func:`ocpstab.solve_indirect`.
    ipopt_options : mapping, optional
        Ipopt options of the direct solve.
    **indirect_options
        Further keyword arguments of :func:`ocpstab.solve_indirect` (``solver``,
        ``solver_options``, ``tol``; ``continuation`` defaults to None here).

    Returns
    -------
    Result
        The indirect result; ``stats["from_direct"]`` records the direct solve's status,
        iterations and seconds.  If the direct solve fails, the indirect one is still
        attempted from its (unconverged) iterate when that is finite, else from zero.
    """
    scheme = as_scheme(scheme)
    if "guess" in indirect_options:
        raise InputError("`guess` is set by solve_indirect_from_direct; do not pass it")
    dire = solve_direct(problem, dt, Scheme(scheme.tau_x), params, ipopt_options=ipopt_options)
    lam = nodal_costates(dire)
    usable = all(np.all(np.isfinite(a)) for a in (dire.x, dire.u, lam))
    guess = {"x": dire.x, "u": dire.u, "lam": lam} if usable else None
    indirect_options.setdefault("continuation", None)
    ind = solve_indirect(problem, dt, scheme, params, guess=guess, **indirect_options)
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
