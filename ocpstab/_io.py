"""Atomic file output: every file is written to a temporary name, then renamed."""

from __future__ import annotations

import json
import os
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .errors import InputError
from .result import jsonable

__all__ = ["atomic_write", "ensure_writable_dir", "save_figure", "write_json", "write_text"]


def atomic_write(path: str | os.PathLike, writer: Callable[[str], None]) -> Path:
    """Call ``writer(tmp_path)`` then rename the temporary file to `path`.

    The temporary file lives in the target folder and keeps the suffix, so that
    writers that infer a format from it (matplotlib) work.  On any error the
    temporary file is removed and the target is left untouched.
    """
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise InputError(f"cannot write `{target}`: folder `{folder}` does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=target.suffix or ".tmp", dir=folder)
    os.close(fd)
    try:
        writer(tmp)
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return target


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write `text` atomically."""

    def _w(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)

    try:
        return atomic_write(path, _w)
    except PermissionError as exc:
        raise InputError(f"cannot write `{path}`: {exc.strerror}") from None


def write_json(path: str | os.PathLike, obj: Any) -> Path | None:
    """Write `obj` as strict JSON (non-finite numbers become null); ``-`` is standard output."""
    text = json.dumps(jsonable(obj), indent=1, allow_nan=False) + "\n"
    if str(path) == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return None
    return write_text(path, text)


def save_figure(fig: Any, path: str | os.PathLike, **kwargs: Any) -> Path:
    """Save a matplotlib figure atomically; the format follows the suffix."""
    try:
        return atomic_write(path, lambda tmp: fig.savefig(tmp, **kwargs))
    except PermissionError as exc:
        raise InputError(f"cannot write `{path}`: {exc.strerror}") from None


def ensure_writable_dir(path: str | os.PathLike, argument: str = "--out") -> Path:
    """Create the folder if needed and check that files can be written in it, before any work."""
    folder = Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".ocpstab-probe.", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except FileExistsError:
        raise InputError(f"`{argument}` {str(folder)!r} exists and is not a folder") from None
    except OSError as exc:
        raise InputError(f"`{argument}` {str(folder)!r} cannot be written: {exc.strerror}") from None
    return folder
