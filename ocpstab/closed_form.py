"""A solution against the model's closed form, computed once and attached to its result.

A model may carry a closed-form solution ``exact(t, values) -> {"x", "u", "lam"}`` (see
`ocpstab.Problem`).  The pipeline calls `closed_form_comparison` on every result of such a
model and stores what it returns as ``Result.closed_form``; ``Result.to_dict()`` (and so
``ocpstab solve --json``) writes its keys:

- ``exact``: ``x``, ``u``, ``lam`` of the closed form at the result's `t`, `t_u`, `t_lam`;
- ``error_vs_exact``: the max abs error of the result's `x`, `u`, `lam` against them;

or, when the closed form cannot be used at this point (it raised, returned another type or
shape, or a value that is not finite),

- ``exact_error``: why, and neither of the two above.

A closed form is never broadcast, reshaped or compared where it is not valid.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .methods._interrupt import is_interrupt
from .problem import Problem
from .result import Result

__all__ = ["closed_form_comparison", "evaluate_closed_form"]


def evaluate_closed_form(problem: Problem, result: Result) -> tuple[dict[str, np.ndarray] | None, str | None]:
    """The model's closed form at the times of `result`, checked; or None and the reason.

    ``exact(t, values)`` must return a mapping whose ``x`` has shape (len(t), nx) at the
    state times, ``u`` (len(t), nu) at the control times and ``lam`` (len(t), nx) at the
    costate times, all finite.  Anything else (an exception, also SystemExit; another type,
    another shape, NaN or inf) is reported, never broadcast or compared.  Warnings the
    closed form raises are silenced (a non-finite value is reported once, as the reason).

    Returns
    -------
    (dict or None, str or None)
        ``({"x", "u", "lam"}, None)``; ``(None, None)`` for a model without a closed form;
        ``(None, reason)`` when it cannot be used at this point.
    """
    if problem.exact is None:
        return None, None
    out: dict[str, np.ndarray] = {}
    for key, times, width, size in (
        ("x", result.t, problem.nx, "nx"),
        ("u", result.t_u, problem.nu, "nu"),
        ("lam", result.t_lam, problem.nx, "nx"),
    ):
        t = np.asarray(times, dtype=float)
        try:
            with np.errstate(all="ignore"):  # a non-finite value is reported below, once
                got = problem.exact(t, dict(result.params))
        except (Exception, SystemExit) as exc:
            if is_interrupt(exc):
                raise KeyboardInterrupt from None
            return None, f"the model's closed form `exact` raised {type(exc).__name__}: {exc}"
        if not isinstance(got, Mapping) or key not in got:
            kind = f"a mapping with keys {sorted(map(str, got))}" if isinstance(got, Mapping) else type(got).__name__
            return None, f"`exact(t, values)` must return a mapping with x, u, lam; got {kind}"
        try:
            value = np.asarray(got[key], dtype=float)
        except (TypeError, ValueError):
            return None, f"`exact(t, values)['{key}']` must be an array of numbers, got {type(got[key]).__name__}"
        expected = (len(t), width)
        if value.shape != expected:
            return None, f"`exact(t, values)['{key}']` must have shape (len(t), {size}) = {expected}, got {value.shape}"
        if not np.all(np.isfinite(value)):
            return None, f"`exact(t, values)['{key}']` is not finite at these parameters"
        out[key] = value
    return out, None


def _maxabs(a: np.ndarray, b: np.ndarray) -> float:
    with np.errstate(invalid="ignore", over="ignore"):
        return float(np.max(np.abs(np.asarray(a, dtype=float) - b), initial=0.0))


def closed_form_comparison(problem: Problem, result: Result) -> dict[str, Any] | None:
    """What ``Result.closed_form`` holds: the closed form and the errors, or why there are none.

    Returns
    -------
    dict or None
        ``{"exact": {"x", "u", "lam"}, "error_vs_exact": {"x", "u", "lam"}}`` (arrays and
        floats; an error is NaN or inf where the solution is not finite), ``{"exact_error": reason}``
        when the closed form cannot be used here, None for a model without one.
    """
    exact, reason = evaluate_closed_form(problem, result)
    if exact is not None:
        errors = {key: _maxabs(getattr(result, key), exact[key]) for key in ("x", "u", "lam")}
        return {"exact": exact, "error_vs_exact": errors}
    if reason is not None:
        return {"exact_error": reason}
    return None
