"""The observed onset: the α below which computed solutions oscillate (the oscillation index)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .._zigzag import NOISE_RTOL, THRESHOLD, check_noise_rtol, check_threshold, oscillation_index
from ..errors import InputError
from ..methods import Method, method_for
from ..methods._interrupt import is_interrupt
from ..pipeline import check_point, grid
from ..pipeline import solve as run_solve
from ..problem import Problem, check_problem
from ..result import Result
from ..scheme import MP, Scheme, as_scheme
from ._bisection import check_alpha_range, check_rtol, check_scan_factor, log_bisection
from ._theoretical import theoretical_onset

__all__ = ["ObservedOnset", "Solve", "observed_onset", "resolve_solve"]


# ---------------------------------------------------------------------- observed onset
@dataclass(frozen=True)
class ObservedOnset:
    """The observed oscillation onset in α for one Δt, method and scheme.

    Attributes
    ----------
    observed_alpha : float or None
        Geometric mean of `bracket`: below it the index says oscillatory.  None when no onset
        could be established in `alpha_range` (see `note`).
    theory_alpha : float or None
        The transfer matrix's onset (`theoretical_onset`) for a linear-quadratic model; None
        where there is none or for a nonlinear model.
    bracket : (float, float) or None
        (lo, hi): the index says oscillatory at lo and not at hi; hi/lo ≤ 1 + rtol unless the
        bisection stopped at a failed solve (said in `note`).
    alpha_range : (float, float)
    method : str
    scheme : Scheme
        The user's scheme (the direct method's state τ).
    dt : float
    solves : int
        Number of solves made.
    failed : tuple of float
        α of every solve that failed (success false, or the solve raised): never used to
        conclude, see `log_bisection`.
    solver : str
        What solved the points.
    note : str
    parameter : str
        The parameter the α of every field above stands for (the model's control weight by default).
    """

    observed_alpha: float | None
    theory_alpha: float | None
    bracket: tuple[float, float] | None
    alpha_range: tuple[float, float]
    method: str
    scheme: Scheme
    dt: float
    solves: int
    failed: tuple[float, ...]
    solver: str
    note: str
    parameter: str = "alpha"

    @property
    def relative_error(self) -> float | None:
        """|observed − theory| / theory, when both exist."""
        if self.observed_alpha is None or self.theory_alpha is None:
            return None
        return abs(self.observed_alpha - self.theory_alpha) / self.theory_alpha

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready keys of ``ocpstab onset --json``."""
        return {
            "observed_alpha": self.observed_alpha,
            "theory_alpha": self.theory_alpha,
            "bracket": list(self.bracket) if self.bracket else None,
            "relative_error": self.relative_error,
            "alpha_range": list(self.alpha_range),
            "method": self.method,
            "tau": self.scheme.to_dict()["tau"],
            "scheme": self.scheme,
            "dt": self.dt,
            "solves": self.solves,
            "failed": list(self.failed),
            "solver": self.solver,
            "note": self.note,
            "parameter": self.parameter,
        }


Solve = Callable[[float, float], Result]


def resolve_solve(
    problem: Problem,
    method: str | Method,
    scheme: Scheme | float | str,
    values: Mapping[str, object],
    parameter: str | None = None,
    steps: int | None = None,
) -> tuple[Solve, str]:
    """A ``solve(dt, alpha) -> Result`` for a method (name or object), and a description of it.

    ``alpha`` is the value of `parameter` (default: the model's control weight).  With `steps` (a free final
    time) every solve takes N = `steps`, and ``dt`` only keys its warm starts.

    Every solve goes through `ocpstab.solve` with the method and `scheme`.  A nonlinear problem
    is warm-started from the previous successful point of the same Δt.
    """
    problem, scheme, m = check_problem(problem), as_scheme(scheme), method_for(method)
    values = problem.values(values)
    last: dict[float, Result] = {}

    def warm(dt: float) -> Result | None:
        r = last.get(dt)
        return r if (r is not None and r.success and not problem.is_linear_quadratic) else None

    weight = problem.swept_parameter(parameter, "the observed onset")

    def solve(dt: float, alpha: float) -> Result:
        grid = {"steps": steps} if steps is not None else {"dt": dt}
        r = run_solve(problem, scheme=scheme, params={**values, weight: alpha}, method=m, guess=warm(dt), **grid)
        last[dt] = r
        return r

    return solve, f"{m.name} {scheme.name}"


def _alphas(values: Sequence[float]) -> str:
    return ", ".join(f"{v:.4g}" for v in values[:6]) + (" ..." if len(values) > 6 else "")


def observed_onset(
    problem: Problem,
    dt: float | None,
    *,
    method: str | Method = "indirect",
    scheme: Scheme | float | str = MP,
    params: Mapping[str, object] | None = None,
    solve: Solve | None = None,
    alpha_range: tuple[float, float] = (1e-6, 1e1),
    scan_factor: float = 2.0,
    rtol: float = 1e-3,
    threshold: float = THRESHOLD,
    noise_rtol: float = NOISE_RTOL,
    theory: bool = True,
    confirm: int = 2,
    parameter: str | None = None,
    steps: int | None = None,
) -> ObservedOnset:
    """Find the α below which computed solutions oscillate, by bisection in log α.

    Scans α down from the top of `alpha_range` by `scan_factor` to the first point whose
    solution the index calls oscillatory, then bisects that bracket in log α to relative width
    `rtol` (`log_bisection`).  A solve that fails (success false, or it raises anything but an
    InputError) is counted in `failed` and never concluded from.

    Parameters
    ----------
    problem : Problem
    dt : float or None
        Time step; must divide T.  None with `steps`.
    method : str or Method
        Used when `solve` is None, see `resolve_solve`; also selects the theory (that of the
        method's pairing: Scheme(τ, 1 − τ) for the direct method).
    scheme : Scheme, float or str
    params : mapping, optional
        Other parameter values (alpha is swept).
    solve : callable, optional
        ``solve(dt, alpha) -> Result``: any solver of your own.
    alpha_range : (float, float)
        0 < lo < hi, finite.
    scan_factor : float
        Ratio of successive scan points, finite and > 1.  Keep it below the ratio between the
        onset and any lower α where solves fail (4 for indirect iE on the jellyfish).
    rtol : float
        Relative width of the final bracket, in [1e-12, 1).
    threshold, noise_rtol : float
        Passed to `ocpstab.oscillation.oscillation_index`.
    theory : bool
        Also compute the theoretical onset (linear-quadratic models only; for node controls, which have
        no one-step transfer matrix, from the direct KKT recurrence, `ocpstab.kkt`: the note says so).
    confirm : int
        An oscillatory scan point is taken as the onset only if none of the next `confirm`
        scan points below it is a successful non-oscillatory solve (a real onset persists as
        α falls); isolated oscillatory points are skipped and named in the note.
    parameter : str, optional
        The parameter "α" stands for: any parameter of the model but T (positive over
        `alpha_range`); default the model's control weight.  The result names it.
    steps : int, optional
        For a model with a free final time (then `dt` is None): the number of steps N of every solve.
        The search runs at fixed N; the result's `dt` is the mean step T/N of the solve at the onset
        (the horizon's guess where there is none), and the note says so.

    Returns
    -------
    ObservedOnset

    Examples
    --------
    >>> from ocpstab.models import jellyfish
    >>> from ocpstab.models.jellyfish import alpha_threshold
    >>> from ocpstab.onset import observed_onset
    >>> on = observed_onset(jellyfish(), 0.05, method="indirect", scheme="iE")
    >>> bool(abs(on.observed_alpha / alpha_threshold(0.0, 0.05) - 1) < 0.02)  # the closed-form threshold
    True
    """
    problem = check_problem(problem)
    scheme = as_scheme(scheme)
    lo, hi = check_alpha_range(alpha_range)
    scan_factor, rtol = check_scan_factor(scan_factor), check_rtol(rtol)
    threshold, noise_rtol = check_threshold(threshold), check_noise_rtol(noise_rtol)
    if isinstance(confirm, bool) or not isinstance(confirm, int) or confirm < 0:
        raise InputError(f"`confirm` must be an integer ≥ 0, got {confirm!r}")
    if not isinstance(theory, bool):
        raise InputError(f"`theory` must be True or False, got {theory!r}")
    values = problem.values(params)
    N, dt = grid(problem, values, dt, steps)  # a free final time: the mean step of the horizon's guess
    steps = N if problem.free_time else None
    m = method_for(method)
    if solve is None or parameter is not None:
        weight = problem.swept_parameter(parameter, "the observed onset")
    else:  # a solve of the caller's own: α is whatever it makes of it
        weight = problem.control_weight
    if solve is None:
        for alpha in (hi, lo):  # what a solve of the search would refuse, before the theory and the first solve
            check_point(problem, None if steps else dt, scheme, {**values, weight: alpha}, method=m, steps=steps)
        solve, solver = resolve_solve(problem, m, scheme, values, weight, steps)
    elif not callable(solve):
        raise InputError(f"`solve` must be a callable (dt, alpha) -> Result, got {type(solve).__name__}")
    else:
        solver = getattr(solve, "__name__", "user solve")
    theory_alpha = None
    pairing = m.pairing(scheme)
    # node controls couple two steps: no one-step transfer matrix, the theory is the direct KKT recurrence's
    kkt_theory = pairing.node_controls
    no_theory = theory_note = ""
    solved_T: list[float] = []
    if theory and problem.is_linear_quadratic:
        try:
            found_theory = theoretical_onset(problem, dt, pairing, values, alpha_range=(lo, hi), parameter=weight)
            theory_alpha = found_theory.alpha
            if found_theory.kind == "always":
                theory_note = f"; theory: oscillatory at the top of the range already (alpha = {hi:g}), no threshold"
        except InputError as exc:
            if not kkt_theory:
                raise
            no_theory = str(exc)
    errors: list[str] = []

    def oscillates(alpha: float) -> bool | None:
        try:
            r = solve(float(dt), alpha)
        except InputError:
            raise
        except Exception as exc:  # a solve that raises is a failed probe, never a conclusion
            if is_interrupt(exc):  # but a Ctrl-C inside a solver ends the search
                raise KeyboardInterrupt from None
            errors.append(f"{type(exc).__name__}: {exc}")
            return None
        if not isinstance(r, Result):
            raise InputError(f"`solve` must return an ocpstab.Result, got {type(r).__name__}")
        if not r.success:
            return None
        if steps is not None:
            solved_T.append(float(r.t[-1]))
        idx = oscillation_index(r, threshold=threshold, noise_rtol=noise_rtol)
        return None if not math.isfinite(idx.value) else idx.oscillatory

    found = log_bisection(oscillates, (lo, hi), rtol, scan_factor=scan_factor, confirm=confirm)
    failed = found.failed
    if found.kind == "top":
        note = f"oscillatory already at the top of the range, alpha = {hi:g}"
    elif found.kind == "failed":
        note = f"every solve failed ({found.probes} solves): no onset can be concluded"
    elif found.kind == "none":
        note = f"no oscillation found in [{lo:g}, {hi:g}]"
    elif found.kind == "no_upper":
        note = f"oscillatory at alpha = {found.lower:g}, and no successful non-oscillatory solve above it"
    else:
        note = f"bisection in log {weight or 'alpha'}"
    if found.isolated:
        note += f"; skipped isolated oscillatory alpha(s) {_alphas(found.isolated)} (not persistent below)"
    if found.stopped_at is not None:
        note += f"; the bisection stopped at the failed solve at alpha = {found.stopped_at:.6g}"
    if failed and found.kind != "failed":
        note += f"; {len(failed)} solve(s) failed (alpha {_alphas(failed)}) and were not used"
    if errors:
        note += f"; the solve raised {errors[0]}"
    note += theory_note
    if steps is not None:
        dt = solved_T[-1] / steps if solved_T else dt
        note += f"; a free final time: every solve at N = {steps}, dt is the mean step T/N of the last solve"
    if no_theory:
        note += f"; no theory: {no_theory}"
    elif theory and kkt_theory and problem.is_linear_quadratic:
        note += "; theory from the direct KKT recurrence (node controls have no one-step transfer matrix)"
    bracket = (found.lower, found.upper) if found.kind == "crossing" else None
    return ObservedOnset(
        found.alpha, theory_alpha, bracket, (lo, hi), m.name, scheme, float(dt), found.probes, failed, solver, note,
        weight or problem.control_weight or "alpha",
    )  # fmt: skip
