"""The command line's guess at the input that made a computation overflow: the one farthest from 1 in decades."""

from __future__ import annotations

import argparse
import math

__all__ = ["EXTREME", "extreme_input"]

#: Inputs whose magnitude is beyond 10**±EXTREME are named when a computation overflows.
EXTREME = 30


def _numbers(text: object) -> list[float]:
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        return [float(text)]
    if not isinstance(text, str):
        return []
    out = []
    for part in text.replace(",", ":").split(":"):
        try:
            out.append(float(part))
        except ValueError:
            pass
    return out


def extreme_input(args: argparse.Namespace) -> str | None:
    """The numeric input farthest from 1 in decades, as "`--flag` = value", if beyond 10**±`EXTREME`.

    Used to name the likely cause when a computation overflows or divides by zero;
    None when every input is of moderate size (then it is not the inputs' fault).
    """
    given: list[tuple[str, float]] = []
    for attr, flag in (
        ("alpha", "--alpha"),
        ("dt", "--dt"),
        ("tau", "--tau"),
        ("tau_costate", "--tau-costate"),
        ("alpha_range", "--alpha-range"),
    ):
        given += [(flag, v) for v in _numbers(getattr(args, attr, None))]
    given += [("--rtol", v) for v in _numbers(getattr(args, "rtol", None))]
    for item in getattr(args, "sets", None) or []:
        name, _, text = str(item).partition("=")
        given += [(f"--set {name.strip()}", v) for v in _numbers(text)]
    scored = [(abs(math.log10(abs(v))), flag, v) for flag, v in given if v != 0 and math.isfinite(v)]
    if not scored:
        return None
    decades, flag, value = max(scored)
    return f"`{flag}` = {value:g}" if decades >= EXTREME else None
