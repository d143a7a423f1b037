"""Reading JSON given as text or as a file name, with errors that name the source."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from .errors import InputError


def read_json_source(source: Any) -> tuple[Any, str]:
    """The parsed JSON of `source` (JSON text starting with ``{``, or a file name) and how errors name it.

    Raises
    ------
    InputError
        If `source` is neither, cannot be read, or is not JSON.
    """
    if isinstance(source, str) and source.lstrip().startswith("{"):
        text, where = source, "`source`"
    elif isinstance(source, (str, os.PathLike)):
        where = f"`source` file {os.fspath(source)!r}"
        try:
            text = Path(source).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError(f"{where} cannot be read: {exc}") from None
    else:
        raise InputError(f"`source` must be JSON text or a file name, got {type(source).__name__}")
    try:
        return json.loads(text), where
    except json.JSONDecodeError as exc:
        raise InputError(f"{where} is not valid JSON: {exc}") from None
