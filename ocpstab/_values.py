"""Comparing two results' values: exactly, field by field (`Result.__eq__`), or to a tolerance (`Result.allclose`)."""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ._format import jsonable
from .errors import InputError

#: The arrays and numbers `Result.allclose` compares to a tolerance.
CLOSE_FIELDS = ("t", "x", "u", "t_u", "lam", "t_lam", "cost", "dt")


def same(a: Any, b: Any) -> bool:
    """Exact equality of two values: arrays by shape and value (NaN equal to NaN), mappings key by key."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)) or a.shape != b.shape:
            return False
        return bool(np.array_equal(a, b, equal_nan=a.dtype.kind in "fc" and b.dtype.kind in "fc"))
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b)


def results_equal(a: Any, b: Any) -> bool:
    """Every dataclass field of `a` and `b` equal (`same`); ``stats`` compared as JSON writes it."""
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "stats":
            x, y = json.loads(json.dumps(jsonable(x))), json.loads(json.dumps(jsonable(y)))
        if not same(x, y):
            return False
    return True


def _close(a: Any, b: Any, rtol: float, atol: float) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.all(np.isclose(a, b, rtol=rtol, atol=atol, equal_nan=True)))


def results_close(a: Any, b: Any, rtol: float, atol: float) -> bool:
    """`Result.allclose`: the same model and N, `CLOSE_FIELDS` and the parameters within ``atol + rtol·|b|``."""
    for name, value in (("rtol", rtol), ("atol", atol)):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) or not value >= 0:
            raise InputError(f"`{name}` must be a non-negative number, got {value!r}")
    if (a.model, a.N) != (b.model, b.N) or a.params.keys() != b.params.keys():
        return False
    pairs = [(getattr(a, k), getattr(b, k)) for k in CLOSE_FIELDS] + [(a.params[k], b.params[k]) for k in a.params]
    return all(_close(x, y, float(rtol), float(atol)) for x, y in pairs)
