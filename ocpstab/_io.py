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

__all__ = ["atomic_write", "check_output", "ensure_writable_dir", "save_figure", "write_json", "write_text"]


def atomic_write(path: str | os.PathLike, writer: Callable[[str], None]) -> Path:
    """Call ``writer(tmp_path)`` then rename the temporary file to `path`.

    The temporary file lives in the target folder and keeps the suffix, so that
    writers that infer a format from it (matplotlib) work.  On any error the
    temporary file is removed and the target is left untouched.
    """
    target = check_output(path)
    folder = target.parent
    fd, tmp = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=target.suffix or ".tmp", dir=folder)
    os.close(fd)
    try:
        writer(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file the user's usual mode
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return target


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_output(path: str | os.PathLike, argument: str | None = None, *, figure: bool = False) -> Path:
    """Check, before any work, that a file can be written at `path`.

    The folder must exist (it is not created) and `path` must not be a folder; for a
    figure the suffix must name a format matplotlib writes.  Nothing is written.

    Raises
    ------
    InputError
        Naming `argument` (e.g. ``--json``) and the path.
    """
    target = Path(path)
    name = f"`{argument}` " if argument else ""
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.exists():
        raise InputError(f"{name}cannot write `{target}`: folder `{folder}` does not exist")
    if not folder.is_dir():
        raise InputError(f"{name}cannot write `{target}`: `{folder}` is not a folder")
    if target.is_dir():
        raise InputError(f"{name}cannot write `{target}`: it is a folder; give a file name")
    if figure:
        formats = _figure_formats()
        suffix = target.suffix.lower().lstrip(".")
        if suffix not in formats:
            raise InputError(
                f"{name}`{target}`: the suffix must name a figure format ({', '.join(sorted(formats))}), "
                f"got {target.suffix or 'none'!r}"
            )
    return target


def _figure_formats() -> set[str]:
    from matplotlib.backend_bases import FigureCanvasBase

    return set(FigureCanvasBase.get_supported_filetypes())


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write `text` atomically."""

    def _w(tmp: str) -> None:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)

    try:
        return atomic_write(path, _w)
    except OSError as exc:
        raise InputError(f"cannot write `{path}`: {exc.strerror or exc}") from None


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
    check_output(path, figure=True)
    try:
        return atomic_write(path, lambda tmp: fig.savefig(tmp, **kwargs))
    except OSError as exc:
        raise InputError(f"cannot write `{path}`: {exc.strerror or exc}") from None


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
