"""The one result type of every solve, direct or indirect, and its status table."""

from __future__ import annotations

import enum
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _format as read
from ._endpoints import ENDPOINT_KEYS, endpoint_from_dict
from ._format import Summarised, fmt_error, fmt_seconds, fmt_value, html_table, jsonable
from ._jsontext import read_json_source, write_json_document
from ._named import problem_of
from ._values import results_close, results_equal
from .errors import InputError, OcpstabError
from .scheme import RKScheme, Scheme, scheme_from_dict, tableau_dict

__all__ = ["Result", "SolveFailed", "Status", "jsonable"]


class Status(enum.Enum):
    """Outcome of a solve; each member carries its explanation."""

    SUCCESS = "success"
    SOLVER_FAILED = "solver_failed"
    RESIDUAL_TOO_LARGE = "residual_too_large"
    NONFINITE = "nonfinite"
    DICHOTOMY_LOST = "dichotomy_lost"
    DICHOTOMY_UNKNOWN = "dichotomy_unknown"

    @property
    def explanation(self) -> str:
        """A sentence a user can act on."""
        return _EXPLANATIONS[self]


_EXPLANATIONS = {
    Status.SUCCESS: "The solver converged and the residual of the discrete equations was checked.",
    Status.SOLVER_FAILED: "The solver did not converge.",
    Status.RESIDUAL_TOO_LARGE: "The solver reported success but the residual of the discrete equations, "
    "checked independently, is above tolerance.",
    Status.NONFINITE: "The solution contains NaN or infinite values.",
    Status.DICHOTOMY_UNKNOWN: "The solver converged, but the discrete system's linearisation is not finite, so "
    "whether it keeps the continuous dichotomy (and so whether the solution approximates the continuous one) "
    "cannot be judged: the result is not trusted. Check the parameter values (one may be too extreme for "
    "floating point).",
    Status.DICHOTOMY_LOST: "The discrete Hamiltonian system has lost the continuous dichotomy of growing "
    "and decaying modes: the discrete boundary-value problem is unstable and its solution is not "
    "an approximation of the continuous one. Reduce dt.",
}


class SolveFailed(OcpstabError, RuntimeError):
    """Raised by `Result.raise_for_status` for an unsuccessful result (also a RuntimeError)."""


@dataclass(frozen=True, repr=False)
class Result(Summarised):
    """The solution of one discretised OCP, from either method.

    Attributes
    ----------
    t : ndarray, shape (N+1,)
        Node times.
    x : ndarray, shape (N+1, nx)
        States at the nodes.
    u : ndarray, shape (N s, nu)
        Controls at their times `t_u`: for a τ-scheme one per step (s = 1), at the state
        τ-point; for an s-stage scheme one per stage, step by step (row (n−1)s + i − 1 is
        U_{n,i}).
    t_u : ndarray, shape (N s,)
        Times of the controls: t_n − τ Δt for a τ-scheme, t_{n−1} + c_i Δt for an s-stage one.
    lam : ndarray, shape (N+1, nx)
        Nodal costates λ_0 … λ_N, for both methods (for the direct method reconstructed
        from its multipliers, see `ocpstab.methods.direct`).
    t_lam : ndarray, shape (N+1,)
        Times of `lam` (the node times).
    cost : float
        Discrete cost Σ Δt L(x_{n−τ}, u_n) + φ(x_N) (Σ Δt Σ_i b_i L(X_i, U_i) + φ(x_N) for s stages).
    success : bool
        True only if the solver converged, the solution is finite, the independently
        checked residual is small, and no stability check failed.
    status : Status
        Machine-readable outcome.
    message : str
        The solver's own message and our explanation.
    iterations : int or None
        Solver iterations (summed over a continuation); None when the solver does not
        report them (KINSOL).
    residual : float
        Max-norm of the discrete optimality equations at the returned point.
    build_s, solve_s : float
        Seconds spent building (0 when reused from the cache) and solving (for the direct method
        with control bounds, its active-set polish included, kept or not).
    method : str
        ``"indirect"`` or ``"direct"``.
    scheme : Scheme or RKScheme
        The scheme: a τ-scheme or a Runge–Kutta scheme.
    params : dict
        Every parameter value used (α and T among them).
    dt : float
        Time step.
    model : str
        Model name.
    stats : dict
        Solver statistics and strategy details.
    multipliers : ndarray, shape (N, nx) or (N s, nx), or None
        The direct transcription's multipliers (no Δt factor), None for the indirect method:
        for a τ-scheme μ_n of its dynamics constraints; for an s-stage scheme the stage costates
        Λ_{n,i} = μ_n + Σ_j (a_ji / b_i) ξ_{n,j} (μ_n, ξ_{n,j} minus the multipliers of the step
        and stage constraints), step by step.
    t_multipliers : ndarray, shape (N,) or (N s,), or None
        Times of `multipliers`: the costate τ-points t_n − (1 − τ)Δt; for s stages
        t_{n−1} + c̄_i Δt, c̄ the nodes of the adjoint tableau.
    pairing : Scheme or RKScheme
        The indirect (discrete Euler–Lagrange) scheme whose equations this solution
        satisfies: `scheme` for the indirect method, Scheme(τ, 1 − τ) for the direct one,
        RKScheme(A, "adjoint") for the direct s-stage one.
    stages : dict or None
        For an s-stage scheme: ``t`` (N s,) the stage times t_{n−1} + c_i Δt, ``x`` (N s, nx)
        the stage states X_{n,i}, ``t_lam`` (N s,) and ``lam`` (N s, nx) the stage costates
        Λ_{n,i} of `pairing` (their times from its costate tableau).  None for a τ-scheme (its
        stage is written through the nodes).
    bound_multipliers : ndarray, shape (N s, nu), or None
        For a problem with control bounds: ν_n = −∇ᵤH at each control point `t_u` (no Δt
        factor), positive where the upper bound is active, negative at the lower one, zero
        on free arcs.  Direct: Ipopt's bound multipliers λ_x[u_n]/Δt (λ_x/(Δt b_i) at stage i;
        at a node control, at both of its rows, λ_x/(Δt(b_1 + b_s)), minus the b-weighted mean of its two
        stages' ∇ᵤH); indirect: −∇ᵤH of the solution.  None without bounds.
    active : ndarray of int, shape (N s, nu), or None
        The active set: +1 where u_n sits at its upper bound, −1 at its lower bound, 0 free
        (to 1e-6 relative); None without bounds.
    control_bounds : tuple of ndarray, or None
        The (lower, upper) bounds (nu,) in force; None without bounds.
    closed_form : dict or None
        For a model with a closed form (`ocpstab.closed_form`): ``exact`` (``x``, ``u``,
        ``lam`` at `t`, `t_u`, `t_lam`) and ``error_vs_exact`` (their max abs errors), or
        ``exact_error`` (why the closed form could not be used at this point); None for a
        model without one.
    control_weight : str or None
        The parameter that weighs the control (`alpha` reads it); None for a model without one.
    endpoint : dict or None
        For a problem with endpoint conditions, the keys `ocpstab._endpoints.ENDPOINT_KEYS` (each also a
        key of `to_dict`; docs/guide/endpoints.md): ν with λ_N = ∇ₓ(φ + νᵀψ), the final-state bound
        multipliers, T (solved when free) with its bounds and multiplier −∂ℒ/∂T.  None otherwise.
    total_s : float
        Seconds the whole `ocpstab.solve` call took: validation, build, solve, the status and
        dichotomy checks and the closed form (NaN for a result not made by `ocpstab.solve`).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    t_u: np.ndarray
    lam: np.ndarray
    t_lam: np.ndarray
    cost: float
    success: bool
    status: Status
    message: str
    iterations: int | None
    residual: float
    build_s: float
    solve_s: float
    method: str
    scheme: Scheme | RKScheme
    params: dict[str, float]
    dt: float
    model: str = ""
    stats: dict[str, Any] = field(default_factory=dict)
    multipliers: np.ndarray | None = None
    t_multipliers: np.ndarray | None = None
    pairing: Scheme | RKScheme | None = None
    bound_multipliers: np.ndarray | None = None
    active: np.ndarray | None = None
    control_bounds: tuple[np.ndarray, np.ndarray] | None = None
    closed_form: dict[str, Any] | None = None
    stages: dict[str, np.ndarray] | None = None
    control_weight: str | None = "alpha"
    endpoint: dict[str, Any] | None = None
    total_s: float = math.nan

    def __post_init__(self) -> None:
        if self.pairing is None:
            object.__setattr__(self, "pairing", self.scheme)

    @property
    def N(self) -> int:
        """Number of steps."""
        return len(self.t) - 1

    @property
    def alpha(self) -> float:
        """The control weight α: the value of the model's `control_weight` parameter (NaN for a model without one)."""
        if self.control_weight is None:
            return math.nan
        return self.params[self.control_weight]

    def raise_for_status(self) -> Result:
        """Return self if successful, else raise `SolveFailed` with the message."""
        if not self.success:
            raise SolveFailed(f"{self.method} {self.scheme.name} solve failed ({self.status.value}): {self.message}")
        return self

    def __eq__(self, other: object) -> bool:
        """Every field equal (arrays exactly, NaN equal to NaN; `stats` as JSON writes it): see `allclose`."""
        return results_equal(self, other) if isinstance(other, Result) else NotImplemented

    def allclose(self, other: Result, rtol: float = 1e-9, atol: float = 0.0) -> bool:
        """Whether `other` is the same discrete solution to ``|a − b| ≤ atol + rtol·|b|`` (NaN equal to NaN).

        Compared: the model and N (exactly), the times, `x`, `u`, `lam`, `cost`, `dt` and `params`.  Not
        compared: the method, scheme, status and diagnostics (timings, iterations, residual, message,
        `stats`, multipliers), so the indirect and direct solutions of one system (τ = ½) are close.
        `rtol`, `atol` must be non-negative (the defaults are those of `math.isclose`).
        """
        if not isinstance(other, Result):
            raise InputError(f"`other` must be an ocpstab.Result, got {type(other).__name__}")
        return results_close(self, other, rtol, atol)

    # ------------------------------------------------------------------ what a user sees
    def _summary(self) -> tuple[str, list[tuple[str, str]]]:
        rows = [
            ("model", self.model or "?"),
            ("method", self.method),
            ("scheme", self.scheme.name),
            ("alpha" if self.control_weight in (None, "alpha") else self.control_weight, fmt_value(self.alpha)),
            ("dt", fmt_value(self.dt)),
            ("N", str(self.N)),
            ("status", self.status.value),
            ("cost", fmt_value(self.cost)),
            ("residual", fmt_error(self.residual)),
        ]
        return "Result", rows

    def __repr__(self) -> str:
        """One line, under 400 characters: the point, the status, the cost and the residual."""
        return Summarised.__repr__(self)

    def _repr_html_(self) -> str:
        """A small HTML table for notebooks: the summary, iterations, time, errors and the message."""
        _, rows = self._summary()
        rows.append(("iterations", fmt_value(self.iterations)))
        times = f"build {fmt_seconds(self.build_s)}, solve {fmt_seconds(self.solve_s)}"
        rows.append(("time", f"{times}, total {fmt_seconds(self.total_s)}"))
        cf = self.closed_form or {}
        if "error_vs_exact" in cf:
            rows.append(("error vs exact", ", ".join(f"{k} {fmt_error(v)}" for k, v in cf["error_vs_exact"].items())))
        if "exact_error" in cf:
            rows.append(("closed form", f"not compared: {cf['exact_error']}"))
        rows.append(("message", self.message))
        return html_table("Result", rows)

    def plot(self, problem: Any = None, **kwargs: Any) -> Any:
        """The states, controls and costates over time (maps for many states, `plot_solutions`): a Figure.

        Calls `ocpstab.plots.plot_solutions` (imported here, inside the method: the one import
        of this module from a higher layer, so that plotting stays in `ocpstab.plots` and
        importing a result never imports matplotlib).

        Parameters
        ----------
        problem : Problem, optional
            The problem solved: its state and control names label the axes, and its closed form,
            where it has one usable at this point, is drawn.  Default: the model the result
            names (`ocpstab._named.problem_of`), where it can be found without running code.
        **kwargs
            Passed to `ocpstab.plots.plot_solutions` (``title``, ``view``).

        Returns
        -------
        matplotlib.figure.Figure
        """
        from . import plots

        problem = problem_of(self) if problem is None else problem
        return plots.plot_solutions([self], problem=problem, exact=closed_form_drawable(self, problem), **kwargs)

    # ------------------------------------------------------------------ serialisation
    def to_dict(self) -> dict[str, Any]:
        """The result as plain JSON types, with exactly the keys of ``ocpstab solve --json``.

        Arrays become (nested) lists, numpy scalars Python numbers, non-finite floats None,
        schemes objects ``{"tau", "tau_costate", "name"}`` (with ``tableau`` for a Runge–Kutta
        scheme, whose ``tau`` and ``tau_costate`` are None); for a model with a closed form the
        keys of `closed_form` (``exact`` and ``error_vs_exact``, or ``exact_error``) come last.
        ``json.dumps`` writes it as strict JSON; `from_dict` reads it back.
        """
        out = {
            "model": self.model,
            "method": self.method,
            "tau": self.scheme.to_dict()["tau"],
            "tau_costate": self.scheme.to_dict()["tau_costate"],
            "scheme": self.scheme.name,
            "tableau": tableau_dict(self.scheme),
            "controls": getattr(self.scheme, "controls", None),
            "alpha": self.alpha,
            "dt": self.dt,
            "N": self.N,
            "params": dict(self.params),
            "t": self.t,
            "x": self.x,
            "u": self.u,
            "t_u": self.t_u,
            "lam": self.lam,
            "t_lam": self.t_lam,
            "cost": self.cost,
            "success": self.success,
            "status": self.status.value,
            "message": self.message,
            "iterations": self.iterations,
            "residual": self.residual,
            "timing": {"build_s": self.build_s, "solve_s": self.solve_s, "total_s": self.total_s},
            "stats": self.stats,
            "multipliers": self.multipliers,
            "t_multipliers": self.t_multipliers,
            "pairing": self.pairing,
            "bound_multipliers": self.bound_multipliers,
            "active": self.active,
            "control_bounds": None
            if self.control_bounds is None
            else {"lower": self.control_bounds[0], "upper": self.control_bounds[1]},
            "stages": self.stages,
            "control_weight": self.control_weight,
        }
        for key in ENDPOINT_KEYS:
            if self.endpoint is not None and key in self.endpoint:
                out[key] = self.endpoint[key]
        for key in CLOSED_FORM_KEYS:
            if self.closed_form is not None and key in self.closed_form:
                out[key] = self.closed_form[key]
        return jsonable(out)

    def to_json(self, path: str | os.PathLike | None = None) -> str | Path:
        """The result as strict JSON text (`to_dict`), returned, or written to `path`.

        Parameters
        ----------
        path : str or path-like, optional
            A file to write (safely: to a temporary name beside it, then renamed; an existing
            file keeps its mode), ``-`` for standard output.  None: return the text.

        Returns
        -------
        str or Path
            The text, or the file written.
        """
        return write_json_document(self.to_dict(), path)

    @classmethod
    def from_json(cls, source: str | os.PathLike) -> Result:
        """Read a result written by `to_json` or ``ocpstab solve --json``.

        Parameters
        ----------
        source : str or path-like
            The JSON text itself (a string starting with ``{``), or the name of a file holding it.

        Returns
        -------
        Result
            See `from_dict`.

        Raises
        ------
        InputError
            If `source` cannot be read, is not JSON, or is not a result.
        """
        data, where = read_json_source(source)
        return cls.from_dict(data, where)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "`data`") -> Result:
        """The result of a `to_dict` mapping (or the parsed JSON of ``ocpstab solve --json``).

        Arrays come back as float ndarrays (None read as NaN; `active` as integers, the
        missing bounds of `control_bounds` as ∓inf), `scheme` and `pairing` as `Scheme` or
        `RKScheme` (with its ``controls``; a file without that key takes them from the scheme's
        name), `status` as `Status`, `cost` and `residual` None as NaN.  `stats` stays as JSON
        gave it (its arrays are lists).  Every key is checked for its type (``success`` a JSON
        boolean, numbers numbers, strings strings), ``success`` against ``status`` (true exactly
        for ``success``), and ``scheme`` against the scheme rebuilt from the tableau.

        Raises
        ------
        InputError
            If a key of a result is missing, malformed or inconsistent with another; the message
            names the key, and `where` the source.
        """
        if not isinstance(data, Mapping):
            raise InputError(f"{where} must hold a JSON object (a result), got {type(data).__name__}")
        missing = [k for k in _REQUIRED if k not in data]
        if missing:
            raise InputError(f"{where} is not a result (from Result.to_json or ocpstab solve --json): lacks {missing}")
        try:
            status, success = _status(data)
            timing = read.json_object(data, "timing")
            result = cls(
                t=read.json_array(data["t"]),
                x=read.json_array(data["x"], 2),
                u=read.json_array(data["u"], 2),
                t_u=read.json_array(data["t_u"]),
                lam=read.json_array(data["lam"], 2),
                t_lam=read.json_array(data["t_lam"]),
                cost=read.json_number(data, "cost"),
                success=success,
                status=status,
                message=read.json_text(data, "message"),
                iterations=read.json_count(data, "iterations"),
                residual=read.json_number(data, "residual"),
                build_s=read.json_number(timing, "build_s", "timing"),
                solve_s=read.json_number(timing, "solve_s", "timing"),
                total_s=read.json_number(timing, "total_s", "timing") if "total_s" in timing else math.nan,
                method=read.json_text(data, "method"),
                scheme=read.scheme_from_result_dict(data),
                params={
                    str(k): read.json_number(data["params"], k, "params") for k in read.json_object(data, "params")
                },
                dt=read.json_number(data, "dt"),
                model=read.json_text(data, "model"),
                stats=dict(read.json_object(data, "stats") if data.get("stats") is not None else {}),
                multipliers=read.json_optional_array(data.get("multipliers"), 2),
                t_multipliers=read.json_optional_array(data.get("t_multipliers")),
                pairing=_scheme(data.get("pairing")),
                bound_multipliers=read.json_optional_array(data.get("bound_multipliers"), 2),
                active=None if data.get("active") is None else np.asarray(data["active"], dtype=np.int8),
                control_bounds=read.json_bounds(data.get("control_bounds")),
                closed_form=read.json_closed_form(data),
                stages=read.json_stage_values(data.get("stages")),
                control_weight=data.get("control_weight", "alpha"),
                endpoint=endpoint_from_dict(data),
            )
            read.json_check_shapes(result)
            return result
        except (TypeError, ValueError, KeyError, AttributeError) as exc:
            if isinstance(exc, InputError):
                raise InputError(f"{where}: {exc}") from None
            raise InputError(f"{where} is not a well-formed result: {type(exc).__name__}: {exc}") from None


#: Keys `Result.closed_form` may hold, written last by `Result.to_dict`.
CLOSED_FORM_KEYS = ("exact", "error_vs_exact", "exact_error")
#: Keys a serialised result must have.
_REQUIRED = (
    "model", "method", "tau", "tau_costate", "dt", "params", "t", "x", "u", "t_u", "lam", "t_lam", "cost",
    "success", "status", "message", "iterations", "residual", "timing",
)  # fmt: skip


def _status(data: Mapping[str, Any]) -> tuple[Status, bool]:
    """`status` and `success`, each of its type and consistent with the other (success exactly for ``success``)."""
    value, success = data["status"], data["success"]
    try:
        status = Status(value)
    except ValueError:
        choices = ", ".join(s.value for s in Status)
        raise ValueError(f"{value!r} is not a valid status (key `status` must be one of {choices})") from None
    if not isinstance(success, bool):
        raise InputError(f"key `success` must be true or false (a JSON boolean), got {success!r}")
    if success != (status is Status.SUCCESS):
        raise InputError(
            f"key `success` is {str(success).lower()} but key `status` is {status.value!r}: a result succeeds "
            "exactly when its status is 'success'"
        )
    return status, success


def _scheme(value: Any) -> Scheme | RKScheme | None:
    return None if value is None else scheme_from_dict(value)


def closed_form_drawable(result: Result, problem: Any) -> bool:
    """Whether a figure of `result` can draw `problem`'s closed form: it has one and it was usable here."""
    if problem is None or getattr(problem, "exact", None) is None:
        return False
    return result.closed_form is None or "exact_error" not in result.closed_form
