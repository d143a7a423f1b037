"""The canonical initial point of a solve (`Start`), from the caller's guess, validated once for every method."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .._step import model_parameters
from ..errors import InputError
from ..problem import Problem
from ..result import Result
from .base import Start

__all__ = ["start_from"]


def start_from(
    problem: Problem, N: int, P: np.ndarray, guess: Any, bounds: tuple | None = None, t_u: np.ndarray | None = None
) -> Start:
    """The canonical initial point (validated once, for every method); `t_u` the scheme's control times."""
    nx, nu = problem.nx, problem.nu
    nc = N if t_u is None else t_u.shape[0]  # control rows: N s
    if guess is None:
        x0 = np.asarray(problem.functions["x0"](model_parameters(problem, P)), dtype=float).ravel()
        u0 = np.zeros((nc, nu)) if bounds is None else np.tile(np.clip(0.0, *bounds), (nc, 1))
        return Start(np.tile(x0, (N + 1, 1)), u0, default=True)
    if isinstance(guess, Result):
        if guess.N != N:
            raise InputError(f"`guess` is a result with N = {guess.N}, expected N = {N}")
        if guess.x.shape != (N + 1, nx) or guess.u.ndim != 2 or guess.u.shape[1] != nu or guess.u.shape[0] % N:
            raise InputError(f"`guess` is a result of another model (x {guess.x.shape}, u {guess.u.shape})")
        lam = guess.lam if guess.lam.shape == (N + 1, nx) and np.all(np.isfinite(guess.lam)) else None
        same = guess.u.shape[0] == nc  # controls of another scheme with as many rows are used as they are
        u = _finite(guess.u, "u") if same else _resampled(guess, t_u)
        mult = guess.multipliers if guess.multipliers is not None and lam is not None and same else None
        nu = (guess.endpoint or {}).get("terminal_multipliers")
        if nu is None or np.shape(nu) != (problem.n_terminal,) or not np.all(np.isfinite(nu)):
            nu = None
        return Start(_finite(guess.x, "x"), u, lam, mult, terminal_multipliers=nu)
    if isinstance(guess, Mapping):
        missing = {"x", "u"} - set(guess)
        if missing:
            raise InputError(f"`guess` mapping lacks keys {sorted(missing)}; it needs x and u (lam optional)")
        x = _shaped(guess["x"], (N + 1, nx), "x")
        u = _shaped(guess["u"], (nc, nu), "u")
        lam = None if guess.get("lam") is None else _shaped(guess["lam"], (N + 1, nx), "lam")
        return Start(x, u, lam)
    try:
        vector = np.asarray(guess, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError(
            f"`guess` must be a Result, a mapping with x, u (and lam), or the raw unknown vector, "
            f"got {type(guess).__name__}"
        ) from None
    x0 = np.asarray(problem.functions["x0"](model_parameters(problem, P)), dtype=float).ravel()
    return Start(np.tile(x0, (N + 1, 1)), np.zeros((nc, nu)), vector=_finite(vector, "vector"))


def _resampled(guess: Result, t_u: np.ndarray) -> np.ndarray:
    """The guess's controls interpolated linearly (held beyond its ends) to the times `t_u`."""
    u = _finite(guess.u, "u")
    order = np.argsort(guess.t_u, kind="stable")
    return np.column_stack([np.interp(t_u, guess.t_u[order], u[order, j]) for j in range(u.shape[1])])


def _shaped(value: Any, shape: tuple[int, int], key: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"`guess['{key}']` must be an array of numbers of shape {shape}") from None
    if arr.size != shape[0] * shape[1]:
        what = "at the scheme's control times" if key == "u" else f"for N = {shape[0] - 1}"
        raise InputError(f"`guess['{key}']` must have shape {shape} {what}, got {arr.shape}")
    return _finite(arr.reshape(shape), key)


def _finite(arr: np.ndarray, key: str) -> np.ndarray:
    arr = np.asarray(arr, dtype=float)
    if not np.all(np.isfinite(arr)):
        bad = int(np.sum(~np.isfinite(arr)))
        raise InputError(f"`guess` must be finite; its {key} has {bad} NaN or infinite entries")
    return arr
