"""How numbers read in every human line, summary and report: one formatter.

Values (a cost, α, Δt, an eigenvalue, a threshold) show 10 significant digits, enough to be
copied back into an option (10 digits are within 5e-10 relative, inside the 1e-9 to which a Δt
must divide T); small diagnostic quantities (errors, differences, residuals, the oscillation
index, seconds) show 3.  Both switch to exponent notation where plain decimals would hide the
number, so an oscillation index of 2.6e-6 reads ``2.6e-06``, never ``0.000``.  A missing
value (None) reads ``none``; NaN and infinities read ``nan``, ``inf``, ``-inf``.

`jsonable` turns arrays, numpy scalars, enumerations and schemes into plain JSON types, a
non-finite float into None (strict JSON).

`Summarised` gives a frozen dataclass a short ``repr`` and a small HTML table for notebooks
from a declaration of the rows to show (see its docstring).
"""

from __future__ import annotations

import enum
import html
import math
import numbers
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, ClassVar

import numpy as np

from .errors import InputError
from .scheme import NODES_SUFFIX, RKScheme, Scheme, scheme_from_dict

__all__ = [
    "ERROR_DIGITS",
    "VALUE_DIGITS",
    "Summarised",
    "fmt_complex",
    "fmt_count",
    "fmt_error",
    "fmt_flag",
    "fmt_seconds",
    "fmt_value",
    "fmt_values",
    "html_table",
    "jsonable",
]

#: Significant digits of a value.
VALUE_DIGITS = 10
#: Significant digits of an error, a difference, a residual, an index or a time.
ERROR_DIGITS = 3


def _number(x: Any, digits: int) -> str:
    if x is None:
        return "none"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, numbers.Integral):
        return str(int(x))
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{digits}g}"


def fmt_value(x: Any) -> str:
    """A value with 10 significant digits: ``0.0101010101``, ``1.559756417e+65``, ``none``."""
    return _number(x, VALUE_DIGITS)


def fmt_error(x: Any) -> str:
    """An error, residual or index with 3 significant digits: ``6.04e-14``, ``2.6e-06``, ``0``."""
    return _number(x, ERROR_DIGITS)


def fmt_seconds(x: Any) -> str:
    """A duration with 3 significant digits and its unit: ``0.00123 s``."""
    return f"{_number(x, ERROR_DIGITS)} s"


def fmt_count(n: Any, singular: str, plural: str | None = None) -> str:
    """A count with its noun in the right number: ``1 iteration``, ``3 iterations``, ``0 points``;
    None reads ``no count of iterations`` (a solver that does not report it)."""
    many = plural or singular + "s"
    if n is None:
        return f"no count of {many}"
    return f"{int(n)} {singular if int(n) == 1 else many}"


def fmt_complex(z: Any) -> str:
    """A complex value: ``-0.4621372522`` when real, ``0.5+0.25j`` otherwise (each part a value)."""
    if isinstance(z, Sequence) and not isinstance(z, str) and len(z) == 2:  # a JSON [re, im] pair
        z = complex(float(z[0]), float(z[1]))
    z = complex(z)
    if z.imag == 0:
        return fmt_value(z.real)
    sign = "-" if z.imag < 0 else "+"
    return f"{fmt_value(z.real)}{sign}{fmt_value(abs(z.imag))}j"


def fmt_values(xs: Iterable[Any] | None, fmt: Callable[[Any], str] = fmt_value) -> str:
    """A list of numbers in brackets, ``[0.001, 0.01]``; ``none`` for None."""
    if xs is None:
        return "none"
    return "[" + ", ".join(fmt(x) for x in xs) + "]"


def fmt_flag(flag: Any, yes: str, no: str) -> str:
    """`yes` or `no` according to `flag`."""
    return yes if bool(flag) else no


def jsonable(obj: Any) -> Any:
    """Convert arrays, numpy scalars and non-finite floats (→ None) for strict JSON."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    if isinstance(obj, enum.Enum):
        return obj.value
    if isinstance(obj, (Scheme, RKScheme)):
        return jsonable(obj.to_dict())
    return obj


def html_table(title: str, rows: Sequence[tuple[str, str]]) -> str:
    """A small HTML table: `title` as its caption, one (label, text) row each; all text escaped."""
    body = "".join(
        f"<tr><th style='text-align:left'>{html.escape(k)}</th><td style='text-align:left'>{html.escape(v)}</td></tr>"
        for k, v in rows
    )
    return f"<table><caption style='text-align:left'><b>{html.escape(title)}</b></caption>{body}</table>"


#: Formatters by kind, for `Summarised.SUMMARY`.
KINDS: dict[str, Callable[[Any], str]] = {
    "text": lambda v: str(v),
    "value": fmt_value,
    "error": fmt_error,
    "seconds": fmt_seconds,
    "scheme": lambda s: getattr(s, "name", str(s)),
    "flag": lambda v: fmt_flag(v, "yes", "no"),
    "count": lambda v: str(len(v)),
    "values": fmt_values,
}

#: Longest text of one field in a repr (a user's model name may be long).
FIELD_WIDTH = 80


def _clip(text: str, width: int = FIELD_WIDTH) -> str:
    text = " ".join(text.split())
    return text if len(text) <= width else text[: width - 1] + "…"


class Summarised:
    """A short ``repr`` and a notebook HTML table, from the rows a class declares.

    A class either defines ``_summary(self) -> (title, rows)``, rows being (label, text) pairs,
    or declares ``SUMMARY``: (label, attribute, kind) triples, kind one of ``text``, ``value``,
    ``error``, ``seconds``, ``scheme``, ``flag``, ``count`` (the length) and ``values``
    (a list), formatted by this module's formatters; the title is then the class name.  A frozen
    dataclass using it needs ``repr=False`` (else the dataclass writes its own ``__repr__``)::

        @dataclass(frozen=True, repr=False)
        class StabilityReport(Summarised):
            SUMMARY = (("model", "model", "text"), ("alpha", "alpha", "value"), ...)

    The repr is one line, ``<Title: label text, label text, ...>``, each text clipped to 80
    characters.
    """

    SUMMARY: ClassVar[tuple[tuple[str, str, str], ...]] = ()

    def _summary(self) -> tuple[str, list[tuple[str, str]]]:
        rows = [(label, KINDS[kind](getattr(self, attribute))) for label, attribute, kind in self.SUMMARY]
        return type(self).__name__, rows

    def __repr__(self) -> str:
        title, rows = self._summary()
        return f"<{_clip(title)}: " + ", ".join(f"{label} {_clip(text)}" for label, text in rows) + ">"

    def _repr_html_(self) -> str:
        title, rows = self._summary()
        return html_table(title, rows)


# ---------------------------------------------------------------------- reading JSON back, typed
def json_float(value: Any) -> float:
    """A JSON number back as a float, null as NaN."""
    return math.nan if value is None else float(value)


def json_number(data: Mapping[str, Any], key: str, parent: str = "") -> float:
    """`data[key]`, a JSON number (None read as NaN); an InputError naming the key otherwise."""
    value = data[key]
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        name = f"{parent}.{key}" if parent else key
        raise InputError(f"key `{name}` must be a number (or null), got {value!r}")
    return float(value)


def json_text(data: Mapping[str, Any], key: str) -> str:
    """`data[key]`, a JSON string; an InputError naming the key otherwise."""
    value = data[key]
    if not isinstance(value, str):
        raise InputError(f"key `{key}` must be a string, got {value!r}")
    return value


def json_count(data: Mapping[str, Any], key: str) -> int | None:
    """`data[key]`, a JSON integer ≥ 0 or null; an InputError naming the key otherwise."""
    value = data[key]
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise InputError(f"key `{key}` must be an integer ≥ 0 (or null), got {value!r}")
    return value


def json_object(data: Mapping[str, Any], key: str) -> Mapping[str, Any]:
    """`data[key]`, a JSON object; an InputError naming the key otherwise."""
    value = data[key]
    if not isinstance(value, Mapping):
        raise InputError(f"key `{key}` must be a JSON object, got {value!r}")
    return value


def json_array(value: Any, ndim: int = 1) -> np.ndarray:
    """Nested lists of numbers (null as NaN) as a float array of `ndim` dimensions (ValueError otherwise)."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim != ndim:
        raise ValueError(f"expected a {ndim}-dimensional array, got shape {arr.shape}")
    return arr


def json_optional_array(value: Any, ndim: int = 1) -> np.ndarray | None:
    """`json_array`, or None for null."""
    return None if value is None else json_array(value, ndim)


def json_bounds(value: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """(lower, upper) of a serialised ``{"lower", "upper"}`` pair of bound arrays, null read as ∓inf."""
    if value is None:
        return None
    lower = np.array([-math.inf if v is None else float(v) for v in value["lower"]])
    upper = np.array([math.inf if v is None else float(v) for v in value["upper"]])
    return lower, upper


def json_check_shapes(r: Any) -> None:
    """Raise ValueError unless the arrays of `r` fit one grid of N steps (N + 1 nodes)."""
    N, nx, nu = len(r.t) - 1, r.x.shape[1], r.u.shape[1]
    s = len(r.stages["t"]) // N if r.stages is not None and N else 1  # controls (and multipliers) per step
    expected = {"x": (N + 1, nx), "u": (N * s, nu), "t_u": (N * s,), "lam": (N + 1, nx), "t_lam": (N + 1,)}
    if r.multipliers is not None:
        expected["multipliers"] = (N * s, nx)
    for name, shape in expected.items():
        if getattr(r, name).shape != shape:
            raise ValueError(f"`{name}` must have shape {shape} for t of {N + 1} nodes, got {getattr(r, name).shape}")


def json_stage_values(value: Any) -> dict[str, np.ndarray] | None:
    if value is None:
        return None
    return {k: json_array(value[k], 2 if k in ("x", "lam") else 1) for k in ("t", "x", "t_lam", "lam")}


def json_closed_form(data: Mapping[str, Any]) -> dict[str, Any] | None:
    if "exact_error" in data:
        return {"exact_error": str(data["exact_error"])}
    if "exact" not in data:
        return None
    return {
        "exact": {k: json_array(v, 2) for k, v in data["exact"].items()},
        "error_vs_exact": {k: json_float(v) for k, v in data["error_vs_exact"].items()},
    }


def scheme_from_result_dict(data: Mapping[str, Any]) -> Scheme | RKScheme:
    """The scheme of a result's JSON; its node controls from ``controls`` or, in older files, from its name."""
    value = dict(data)
    name = data.get("scheme")
    if name is not None and not isinstance(name, str):
        raise InputError(f"key `scheme` must be a scheme's name (a string), got {name!r}")
    if value.get("controls") is None and value.get("tableau") is not None:
        state = (name or "").partition("/")[0]
        value["controls"] = "nodes" if state.endswith(NODES_SUFFIX) else "stages"
    scheme = scheme_from_dict(value)
    if name is not None and name != scheme.name:
        raise InputError(f"key `scheme` is {name!r}, but the scheme its other keys describe is {scheme.name!r}")
    return scheme
