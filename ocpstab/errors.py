"""Exceptions raised by ocpstab.

Every error caused by a caller's input is an `InputError`, which is also a
`ValueError`, so callers may catch either ours or Python's.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = ["InputError", "ModelError", "OcpstabError"]


class OcpstabError(Exception):
    """Base class of every exception raised deliberately by ocpstab."""


class InputError(OcpstabError, ValueError):
    """An argument has a value, type or shape that ocpstab cannot accept.

    The message names the argument and says what was expected.
    """


class ModelError(InputError):
    """A problem definition or a model file is malformed."""


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """``"; did you mean 'solve'?"`` for the choice closest to `word` (difflib), or "" when none is close:
    the end of a message refusing a mistyped name."""
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""
