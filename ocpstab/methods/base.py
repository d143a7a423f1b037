"""What a method is: the small contract between a transcription method and the one solve pipeline.

A method is a frozen dataclass holding its options (validated in ``__post_init__``).  The pipeline
(`ocpstab.solve`) validates the problem, the scheme, Δt and the parameters once, asks the method
for its transcription at N steps (through one cache keyed by `Method.cache_key`), turns the
caller's guess into one canonical `Start`, and calls `Method.run`, which returns an
`Outcome`: the raw numbers and the solver's own verdict.  The status cascade, the dichotomy
check and the `ocpstab.Result` are the pipeline's, the same for every method.

A new method is one more dataclass with these members; register it with
`ocpstab.methods.register` or pass an instance as ``method=`` wherever a method name goes.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

import numpy as np

from .._step import TAU_STEP, Step
from ..errors import InputError
from ..problem import Problem
from ..scheme import RKScheme, Scheme

__all__ = ["Method", "Outcome", "Start", "check_tol"]


@dataclass(frozen=True)
class Start:
    """The canonical initial point of a solve, built once by the pipeline from the caller's guess.

    Attributes
    ----------
    x : ndarray, shape (N+1, nx)
    u : ndarray, shape (N s, nu)
        The controls at the scheme's control times (s = 1 for a τ-scheme).
    lam : ndarray, shape (N+1, nx), or None
        Nodal costates, when the guess has them.
    multipliers : ndarray, shape (N, nx), or None
        Direct multipliers μ_n, when the guess is a direct result of a τ-scheme.
    vector : ndarray or None
        A raw unknown vector given by the caller (method-specific layout), used as is.
    default : bool
        True when the caller gave no guess (x0(p) held, zero costates and controls).
    """

    x: np.ndarray
    u: np.ndarray
    lam: np.ndarray | None = None
    multipliers: np.ndarray | None = None
    vector: np.ndarray | None = None
    default: bool = False
    terminal_multipliers: np.ndarray | None = None


@dataclass(frozen=True)
class Outcome:
    """What a method's run returns: the numbers and the solver's own verdict, before any status.

    Attributes
    ----------
    x, u, lam : ndarray
        States (N+1, nx), controls (N s, nu) at the scheme's control times (s = 1 for a
        τ-scheme), nodal costates (N+1, nx).
    multipliers : ndarray or None
        The direct transcription's multipliers: μ_n (N, nx) for a τ-scheme, the stage costates
        Λ_{n,i} (N s, nx) for an s-stage scheme; None for the indirect method.
    cost : float
        The discrete cost at the returned point.
    solver_ok : bool
        The solver's own claim of success.
    solver_message : str
        The solver's return status.
    iterations : int or None
        Iterations summed over every attempt; None when the solver does not report them.
    residual : float
        Max-norm of the method's optimality equations at the returned point, computed independently.
    residual_limit : float
        The accepted residual (the method's tolerance scaled by the solution).
    seconds : float
        Time spent solving (every attempt).
    residual_detail : str
        What the residual is made of, said when it is too large.
    stats : dict
        Method-specific statistics.
    bound_multipliers : ndarray, shape (N s, nu), or None
        ν_n = −∇ᵤH at each control point for a problem with control bounds (positive where the
        upper bound is active, negative at the lower, zero on free arcs); None without bounds.
    stages : dict or None
        For an s-stage scheme: the stage states ``x`` and stage costates ``lam`` (N s, nx) of the
        solution (the window of the discrete Euler–Lagrange equations it satisfies); None for a
        τ-scheme.
    endpoint : dict or None
        For a problem with endpoint conditions: ``terminal_multipliers`` ν (n_psi,), ``final_time``
        (the solved T, or None when T is fixed), and where they apply ``final_bound_multipliers``
        (nx,) and ``time_multiplier`` (the multiplier of T's bounds, −∂ℒ/∂T).
    """

    x: np.ndarray
    u: np.ndarray
    lam: np.ndarray
    multipliers: np.ndarray | None
    cost: float
    solver_ok: bool
    solver_message: str
    iterations: int | None
    residual: float
    residual_limit: float
    seconds: float
    residual_detail: str = ""
    stats: dict[str, Any] = field(default_factory=dict)
    bound_multipliers: np.ndarray | None = None
    stages: dict[str, np.ndarray] | None = None
    endpoint: dict[str, Any] | None = None

    @property
    def finite(self) -> bool:
        """True when every number of the solution is finite."""
        arrays = [self.x, self.u, self.lam] + ([self.multipliers] if self.multipliers is not None else [])
        return all(bool(np.all(np.isfinite(a))) for a in arrays)


def check_tol(tol: object) -> float:
    """Validate a residual tolerance: a finite number in (0, 1)."""
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.floating, np.integer)):
        raise InputError(f"`tol` must be a number in (0, 1), got {tol!r}")
    value = float(tol)
    if not 0.0 < value < 1.0:
        raise InputError(f"`tol` must be a number in (0, 1), got {tol!r}")
    return value


def check_options(options: object, argument: str) -> dict[str, Any]:
    """Validate a mapping of solver options with string keys; return a plain dict."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise InputError(f"`{argument}` must be a mapping of option names to values, got {options!r}")
    out = {}
    for key, value in options.items():
        if not isinstance(key, str) or not key:
            raise InputError(f"`{argument}` keys must be non-empty option names, got {key!r}")
        out[key] = value.item() if isinstance(value, (np.floating, np.integer)) else value
    return out


class Method:
    """Base of every method: the members the solve pipeline calls.

    Subclasses are frozen dataclasses.  Class attributes: `name` (``"indirect"``, ``"direct"``, …)
    and `failure_advice` (what to try when the solver fails, naming real options).
    """

    name: ClassVar[str] = ""
    failure_advice: ClassVar[str] = ""

    def cache_key(self) -> str:
        """A string identifying the options that change the build (options that only change a run excluded)."""
        build = {f.name: getattr(self, f.name) for f in fields(self) if f.metadata.get("build", False)}
        return type(self).__qualname__ + json.dumps(build, sort_keys=True, default=repr)

    #: True when the method takes s-stage schemes (`ocpstab.RKScheme`) too, through `build`.
    multistage: ClassVar[bool] = False

    def check_scheme(self, scheme: Scheme | RKScheme) -> Scheme | RKScheme:
        """The scheme this method solves with, or an InputError when it cannot use `scheme`."""
        if scheme.kind != "tau" and not self.multistage:
            raise InputError(
                f"`scheme`: method {self.name or type(self).__name__!r} takes τ-schemes only, got {scheme.name}"
            )
        return scheme

    def pairing(self, scheme: Scheme | RKScheme) -> Scheme | RKScheme:
        """The indirect (discrete Euler–Lagrange) scheme whose equations a solution of this method satisfies."""
        return scheme

    def transcribe(self, problem: Problem, N: int) -> Any:
        """Build the transcription of `problem` at N steps of a τ-scheme (the pipeline caches it)."""
        raise NotImplementedError

    def build(self, problem: Problem, N: int, step: Step = TAU_STEP) -> Any:
        """Build the transcription of `problem` at N steps of `step` (`ocpstab._step.step_for`).

        The default builds the τ-scheme's `transcribe`; a method with `multistage` true overrides it.
        """
        return self.transcribe(problem, N)

    def run(self, transcription: Any, P: np.ndarray, start: Start, scheme: Scheme | RKScheme) -> Outcome:
        """Solve the built transcription at the parameter vector P (see `ocpstab._step`) from `start`."""
        raise NotImplementedError
