"""Validation of phase.jsonl's records, and the test for a torn last line (see `ocpstab.sweep._store`)."""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..result import Status
from ._point import observed_class_of, theory_class_of
from ._spec import FIELDS, SweepSpec

CHECK = "check"
_THEORY = ("smooth", "oscillatory", "unstable", "unknown")
_OBSERVED = ("smooth", "oscillatory", "unstable", "failed")
_NAN_FIELDS = ("oscillation_index", "spectral_radius")


def _digest(values: Mapping[str, Any]) -> str:
    text = json.dumps([values[k] for k in FIELDS], allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class _Context:
    spec: SweepSpec
    T: float
    steps: Mapping[int, float]  # N -> requested dt
    alphas: frozenset[float]
    checked: bool  # records carry "check"

    @property
    def keys(self) -> tuple[str, ...]:
        return (*FIELDS, CHECK) if self.checked else FIELDS


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _short(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 40 else text[:37] + "..."


def _field_error(name: str, v: Any, ctx: _Context) -> str | None:
    """Why `v` cannot be the value of field `name` in this sweep (None if it can)."""
    spec = ctx.spec
    if name == "method":
        return None if isinstance(v, str) and v in spec.methods else f"`method` = {_short(v)} is not one of the sweep's"
    if name == "tau":
        ok = (_is_number(v) or isinstance(v, str)) and v in spec.taus
        return None if ok else f"`tau` = {_short(v)} is not one of the sweep's τ"
    if name == "alpha":
        return None if _is_number(v) and v in ctx.alphas else f"`alpha` = {_short(v)} is not on the sweep's α grid"
    if name == "N":
        ok = isinstance(v, int) and not isinstance(v, bool) and v in ctx.steps
        return None if ok else f"`N` = {_short(v)} is not a number of steps of the sweep's Δt grid"
    if name == "dt_requested":
        ok = _is_number(v) and v in ctx.steps.values()
        return None if ok else f"`dt_requested` = {_short(v)} is not on the sweep's Δt grid"
    if name == "dt":
        ok = _is_number(v) and math.isfinite(v) and v > 0
        return None if ok else f"`dt` = {_short(v)} is not a positive number"
    if name in ("success", "oscillatory", "dichotomy_preserved", "theory_oscillatory"):
        return None if isinstance(v, bool) else f"`{name}` = {_short(v)} is not true or false"
    if name == "status":
        known = {s.value for s in Status}
        ok = isinstance(v, str) and (v in known or (v.startswith("error: ") and len(v) <= 300))
        return None if ok else f"`status` = {_short(v)} is not a solve status"
    if name in _NAN_FIELDS:
        ok = v is None or (_is_number(v) and math.isfinite(v) and v >= 0)
        return None if ok else f"`{name}` = {_short(v)} is not a number ≥ 0 or null"
    if name == "theory_class":
        return None if v in _THEORY else f"`theory_class` = {_short(v)} is not one of {', '.join(_THEORY)}"
    if name == "observed_class":
        return None if v in _OBSERVED else f"`observed_class` = {_short(v)} is not one of {', '.join(_OBSERVED)}"
    if name == "seconds":
        ok = _is_number(v) and math.isfinite(v) and v >= 0
        return None if ok else f"`seconds` = {_short(v)} is not a number ≥ 0"
    if name == CHECK:
        ok = isinstance(v, str) and re.fullmatch(r"[0-9a-f]{16}", v) is not None
        return None if ok else f"`check` = {_short(v)} is not 16 hex digits"
    return f"unexpected key {name!r}"


def _record_error(obj: Any, ctx: _Context) -> str | None:
    """Why `obj` is not a record of this sweep (None if it is)."""
    if not isinstance(obj, dict):
        return f"a record must be a JSON object, got {type(obj).__name__}"
    keys = tuple(obj)
    if keys != ctx.keys:
        missing = [k for k in ctx.keys if k not in obj]
        extra = [k for k in keys if k not in ctx.keys]
        if missing or extra:
            parts = ([f"missing {', '.join(missing)}"] if missing else []) + (
                [f"unexpected {', '.join(map(repr, extra))}"] if extra else []
            )
            return f"not a record of this sweep ({'; '.join(parts)})"
        return "the keys of the record are not in the order the sweep writes them"
    for name in keys:
        why = _field_error(name, obj[name], ctx)
        if why:
            return why
    N = obj["N"]
    if obj["dt_requested"] != ctx.steps[N]:
        return f"`dt_requested` = {obj['dt_requested']!r} does not go with N = {N} (expected {ctx.steps[N]!r})"
    if obj["dt"] != ctx.T / N:
        return f"`dt` = {obj['dt']!r} is not T/N = {ctx.T / N!r}"
    error = obj["status"].startswith("error: ")
    if error and obj["success"]:
        return "`success` is true for a point whose solve raised"
    if obj["oscillatory"] and not obj["success"]:
        return "`oscillatory` is true for a point whose solve failed"
    if obj["success"] and obj["oscillation_index"] is not None:
        from ..oscillation import THRESHOLD

        if obj["oscillatory"] != (obj["oscillation_index"] > THRESHOLD):
            return (
                f"`oscillatory` = {obj['oscillatory']} contradicts `oscillation_index` = {obj['oscillation_index']!r}"
            )
    expected = observed_class_of(obj["success"], obj["status"], obj["oscillatory"])
    if obj["observed_class"] != expected:
        return (
            f"`observed_class` = {obj['observed_class']!r} contradicts success, status and oscillatory ({expected!r})"
        )
    if error:
        if obj["theory_class"] != "unknown" or obj["dichotomy_preserved"] or obj["theory_oscillatory"]:
            return "the theory fields of a point whose solve raised must be unknown, false, false"
    elif obj["theory_class"] == "unknown":  # no theory at this point (node controls, a nonlinear model's NaN)
        if obj["dichotomy_preserved"] or obj["theory_oscillatory"]:
            return "the theory fields of a point whose theory is unknown must be false, false"
    else:
        expected = theory_class_of(obj["dichotomy_preserved"], obj["theory_oscillatory"])
        if obj["theory_class"] != expected:
            return (
                f"`theory_class` = {obj['theory_class']!r} contradicts dichotomy_preserved and "
                f"theory_oscillatory ({expected!r})"
            )
    if ctx.checked and obj[CHECK] != _digest(obj):
        return "its `check` does not match its values (the line was edited)"
    return None


class _Refused(Exception):
    def __init__(self, line: int, why: str) -> None:
        super().__init__(line, why)
        self.line, self.why = line, why


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not JSON")


def _no_duplicate_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"key {k!r} appears twice")
        out[k] = v
    return out


def _parse(line: bytes, number: int) -> Any:
    if not line.strip():
        raise _Refused(number, "empty line")
    try:
        text = line.decode("utf-8")
        return json.loads(text, parse_constant=_reject_constant, object_pairs_hook=_no_duplicate_keys)
    except UnicodeDecodeError:
        raise _Refused(number, "not UTF-8 text") from None
    except ValueError as exc:  # JSONDecodeError is a ValueError
        raise _Refused(number, f"not JSON ({str(exc).splitlines()[0][:80]})") from None


# the torn last line: a prefix of a line the sweep writes
_STRING = re.compile(r'"(?:[^"\\\x00-\x1f]|\\(?:["\\/bfnrt]|u[0-9a-fA-F]{4}))*"')
_STRING_START = re.compile(r'"(?:[^"\\\x00-\x1f]|\\(?:["\\/bfnrt]|u[0-9a-fA-F]{4}))*(?:\\(?:u[0-9a-fA-F]{0,3})?)?')
_NUMBER_CHARS = re.compile(r"[-+0-9.eE]+")
_NUMBER_START = re.compile(r"-?(?:(?:0|[1-9][0-9]*)(?:\.[0-9]*)?(?:[eE][+-]?[0-9]*)?)?")
_WORDS = ("true", "false", "null")


def _choices(key: str, ctx: _Context) -> tuple[str, ...] | None:
    """The JSON texts field `key` can take, where they are few (None: any value of its type)."""
    if key == "method":
        values: tuple = ctx.spec.methods
    elif key == "tau":
        values = ctx.spec.taus
    elif key == "alpha":
        values = ctx.spec.grid.alphas
    elif key == "N":
        values = tuple(ctx.steps)
    elif key == "dt_requested":
        values = tuple(ctx.steps.values())
    elif key == "dt":
        values = tuple(ctx.T / N for N in ctx.steps)
    elif key in ("success", "oscillatory", "dichotomy_preserved", "theory_oscillatory"):
        values = (True, False)
    elif key == "theory_class":
        values = _THEORY
    elif key == "observed_class":
        values = _OBSERVED
    else:
        return None
    return tuple(json.dumps(v) for v in values)


def _is_value_start(key: str, cut: str, ctx: _Context) -> bool:
    """Whether `cut` (running to the end of the torn line) can be the start of a value of field `key`."""
    choices = _choices(key, ctx)
    if choices is not None:
        return any(c.startswith(cut) for c in choices)
    if cut.startswith('"'):
        return _STRING_START.fullmatch(cut) is not None
    if cut[:1] in tuple("-0123456789"):
        return _NUMBER_START.fullmatch(cut) is not None
    return any(w.startswith(cut) for w in _WORDS)


def _is_record_start(tail: bytes, ctx: _Context) -> bool:
    """Whether `tail` is the start (a proper or whole prefix, without newline) of a record of this sweep."""
    try:
        text = tail.decode("ascii")  # the sweep writes ASCII only (JSON with ensure_ascii)
    except UnicodeDecodeError:
        return False
    pos = 0
    for i, key in enumerate(ctx.keys):
        literal = ("{" if i == 0 else ", ") + json.dumps(key) + ": "
        rest = text[pos:]
        if len(rest) <= len(literal):
            return literal.startswith(rest)
        if not rest.startswith(literal):
            return False
        pos += len(literal)
        first = text[pos]
        if first == '"':
            match = _STRING.match(text, pos)
            token = match.group() if match else text[pos:]
        elif first in "-0123456789":
            token = _NUMBER_CHARS.match(text, pos).group()
        else:
            token = next((w for w in _WORDS if text.startswith(w, pos)), text[pos:])
        if pos + len(token) == len(text):  # the line was cut in (or right after) this value
            return _is_value_start(key, token, ctx)
        try:
            value = json.loads(token)
        except ValueError:
            return False
        if _field_error(key, value, ctx) is not None:
            return False
        pos += len(token)
    if text[pos:] == "":
        return True
    if text[pos:] != "}":
        return False
    try:  # a whole record that only lacks its newline: it must be valid as a whole
        obj = json.loads(text, parse_constant=_reject_constant, object_pairs_hook=_no_duplicate_keys)
    except ValueError:
        return False
    return _record_error(obj, ctx) is None
