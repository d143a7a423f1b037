"""What a sweep computes: the grid, the spec (the resume file's header), the columns of work."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InputError
from ..problem import MAX_STEPS, Problem
from ..scheme import NODES_SUFFIX, RK_SCHEME_NAMES, RKScheme, Scheme, as_scheme

__all__ = [
    "FIELDS",
    "MAX_AXIS",
    "MAX_POINTS",
    "METHODS",
    "Column",
    "Grid",
    "SweepSpec",
    "parse_range",
    "plan_columns",
    "point_key",
    "point_order",
    "scheme_entry",
    "scheme_of",
]

METHODS = ("indirect", "direct")
#: Largest number of values on one axis of a grid, and of points in one sweep.
MAX_AXIS = 10_000
MAX_POINTS = 1_000_000

#: Columns of phase.csv, in order (and the keys of every record).
FIELDS = (
    "method",
    "tau",
    "alpha",
    "dt_requested",
    "dt",
    "N",
    "success",
    "status",
    "oscillation_index",
    "oscillatory",
    "spectral_radius",
    "dichotomy_preserved",
    "theory_oscillatory",
    "theory_class",
    "observed_class",
    "seconds",
)


def parse_range(text: str, argument: str) -> tuple[float, float, int]:
    """Parse ``LO:HI:N`` (N ≥ 2, 0 < LO < HI).

    Raises
    ------
    InputError
        Naming `argument`, for any malformed part.
    """
    parts = str(text).split(":")
    if len(parts) != 3:
        raise InputError(f"`{argument}` expects LO:HI:N, got {text!r}")
    try:
        lo, hi = float(parts[0]), float(parts[1])
        n = int(parts[2])
    except ValueError:
        raise InputError(f"`{argument}` expects LO:HI:N with numbers LO, HI and an integer N, got {text!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo <= 0:
        raise InputError(f"`{argument}`: LO and HI must be finite and > 0, got {text!r}")
    if lo >= hi:
        raise InputError(f"`{argument}`: LO must be < HI, got {text!r}")
    if n < 2:
        raise InputError(f"`{argument}`: N must be ≥ 2, got {text!r}")
    if n > MAX_AXIS:
        raise InputError(f"`{argument}`: N must be ≤ {MAX_AXIS}, got {text!r}")
    return lo, hi, n


def names_a_tableau(value: str) -> bool:
    """Whether `value` starts with a Runge–Kutta preset's name (``gauss2``, ``trapezoidal-nodes/adjoint``, …)."""
    return value.strip().lower().partition("/")[0].removesuffix(NODES_SUFFIX) in RK_SCHEME_NAMES


def scheme_entry(value: object, argument: str = "taus") -> float | str:
    """A sweep's scheme entry: τ as a float, or a Runge–Kutta scheme's name (``gauss2``, ``radau3``, …,
    ``radau2/adjoint`` with a costate pairing, ``lobatto2-nodes`` with node controls).

    Raises
    ------
    InputError
        Naming `argument`, for a value that is neither a τ in [0, 1] nor a Runge–Kutta scheme name
        (`ocpstab.scheme.as_scheme`); a preset's name with a pairing or controls it cannot take says why.
    """
    if isinstance(value, RKScheme):
        return _named_scheme(value, argument)
    if isinstance(value, str):
        try:
            scheme = as_scheme(value)
        except InputError as exc:
            if names_a_tableau(value):
                raise InputError(f"`{argument}` entry {value!r}: {exc}") from None
            scheme = None
        if not isinstance(scheme, RKScheme):  # a τ is given as a number
            raise InputError(f"`{argument}` entries must be τ values or Runge-Kutta scheme names, got {value!r}")
        return scheme.name
    return Scheme(value).tau  # type: ignore[arg-type]


def _named_scheme(scheme: RKScheme, argument: str) -> str:
    """The name of `scheme` when that name rebuilds it exactly (a sweep records and rebuilds schemes by name)."""
    try:
        rebuilt = as_scheme(scheme.name)
    except InputError:
        rebuilt = None
    if rebuilt == scheme:
        return scheme.name
    why = (
        f"the name {scheme.name!r} is that of a preset whose tableau differs from this one's"
        if rebuilt is not None
        else f"the name {scheme.name!r} is not a preset's"
    )
    raise InputError(
        f"`{argument}` entry RKScheme {scheme.name!r}: a sweep records each scheme by its name and rebuilds it from "
        f"that name in its workers and on resume, and {why}; sweep a preset (one of {', '.join(RK_SCHEME_NAMES)}, "
        "with /COSTATE or -nodes), or solve this tableau point by point with ocpstab.solve"
    )


def scheme_of(entry: float | str) -> Scheme | RKScheme:
    """The scheme of a sweep entry (`scheme_entry`): every name it writes is accepted back."""
    return as_scheme(entry) if isinstance(entry, str) else Scheme(entry)


@dataclass(frozen=True)
class Grid:
    """A log-spaced (α, Δt) grid.

    Each requested Δt is rounded so that N = round(T/Δt) is an integer and Δt = T/N;
    both the requested and the used Δt are recorded.
    """

    alphas: tuple[float, ...]
    dts: tuple[float, ...]

    @classmethod
    def logspace(cls, alpha: tuple[float, float, int], dt: tuple[float, float, int]) -> Grid:
        """Grid with `alpha` = (lo, hi, n) and `dt` = (lo, hi, n), both log-spaced."""
        return cls(tuple(float(a) for a in np.geomspace(*alpha)), tuple(float(d) for d in np.geomspace(*dt)))


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep computes; the header of its resume file."""

    model: str
    methods: tuple[str, ...]
    taus: tuple[float | str, ...]
    grid: Grid
    overrides: Mapping[str, float] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The spec as the JSON object stored in the resume file's header and in phase.json."""
        return {
            "model": self.model,
            "methods": list(self.methods),
            "taus": list(self.taus),
            "alphas": list(self.grid.alphas),
            "dts": list(self.grid.dts),
            "overrides": dict(sorted(self.overrides.items())),
        }


@dataclass(frozen=True)
class Column:
    """One unit of work: a (method, τ, N) with its α values, walked downwards (τ, or a Runge–Kutta scheme's name)."""

    overrides: tuple[tuple[str, float], ...]
    method: str
    tau: float | str
    N: int
    dt_requested: float
    alphas: tuple[float, ...]

    @property
    def size(self) -> int:
        """Number of points."""
        return len(self.alphas)


def point_key(rec: Mapping[str, Any]) -> tuple[str, float | str, int, float]:
    """The identity of a point: (method, τ or scheme name, N, α)."""
    tau = rec["tau"] if isinstance(rec["tau"], str) else float(rec["tau"])
    return (rec["method"], tau, int(rec["N"]), float(rec["alpha"]))


def point_order(rec: Mapping[str, Any]) -> tuple:
    """The order of the sweep's table: by method, then the τ values before the scheme names, then N and α."""
    method, tau, N, alpha = point_key(rec)
    named = isinstance(tau, str)
    return (method, named, tau if named else "", 0.0 if named else tau, N, alpha)


def steps_of(spec: SweepSpec, problem: Problem) -> tuple[float, dict[int, float], list[str]]:
    """T, the map N → requested Δt (the first Δt that rounds to N) and the notes on rounding."""
    T = problem.values(dict(spec.overrides))["T"]
    notes = []
    seen: dict[int, float] = {}
    for dt in spec.grid.dts:
        N = max(1, round(T / dt))
        if N > MAX_STEPS:
            raise InputError(
                f"`dt` = {dt:.10g} gives T/dt = {T / dt:.6g} steps for T = {T:g}; at most {MAX_STEPS:.0e} are supported"
            )
        if abs(T / N - dt) > 1e-9 * dt:
            notes.append(f"dt = {dt:.10g} does not divide T = {T:g}: used N = {N}, dt = {T / N:.10g}")
        if N in seen:
            notes.append(f"dt = {dt:.10g} rounds to the same N = {N} as dt = {seen[N]:.10g}: solved once")
            continue
        seen[N] = dt
    return T, seen, notes


def plan_columns(spec: SweepSpec, problem: Problem) -> tuple[list[Column], list[str]]:
    """The columns of a sweep (largest N first, for load balance) and the notes on Δt rounding."""
    _, seen, notes = steps_of(spec, problem)
    overrides = tuple(sorted(spec.overrides.items()))
    cols = [
        Column(overrides, method, tau, N, dtr, spec.grid.alphas)
        for method in spec.methods
        for tau in spec.taus
        for N, dtr in sorted(seen.items(), key=lambda kv: -kv[0])
    ]
    return cols, notes
