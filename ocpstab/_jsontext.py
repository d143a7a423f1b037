"""JSON documents as text or files: written strictly, read back with errors that name the source."""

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


def write_json_document(document: Any, path: str | os.PathLike | None) -> str | Path:
    """`document` as strict JSON text (one-space indent), returned when `path` is None, else written there safely."""
    text = json.dumps(document, indent=1, allow_nan=False) + "\n"
    if path is None:
        return text
    from ._io import write_text

    return write_text(path, text, "path")
