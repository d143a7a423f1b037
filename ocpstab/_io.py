"""File output that never loses, clobbers or widens a user's file.

A regular file is written to a temporary name beside it (prefix ``.ocpstab-tmp-``),
given the mode and owner of the file it replaces (or the user's usual mode for a new
file), then renamed over it; a symbolic link is written through (its target is
replaced, the link stays a link); a FIFO or a character device is written directly.
On any error, a KeyboardInterrupt or a SIGTERM the temporary file is removed and the
target is left as it was.  ``-`` is standard output.
"""

from __future__ import annotations

import contextlib
import json
import os
import select
import signal
import stat
import sys
import tempfile
import threading
from collections.abc import Callable, Collection, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ._format import jsonable
from .errors import InputError, OcpstabError

__all__ = [
    "TEMP_PREFIX",
    "OutputError",
    "atomic_write",
    "check_output",
    "ensure_writable_dir",
    "figure_format",
    "render_json",
    "write_files",
    "write_json",
    "write_text",
]

#: Prefix of every temporary file this module makes (a probe or a file being written).
TEMP_PREFIX = ".ocpstab-tmp-"


class OutputError(OcpstabError):
    """Output that was valid when checked could not be written completely (a closed pipe, a full disk)."""


@dataclass(frozen=True)
class _Plan:
    """How one output goes out: to standard output, directly into a FIFO or device, or by rename."""

    kind: str  # "stdout", "direct" or "rename"
    path: Path  # the name given (for "direct") or the regular file to create or replace (for "rename")
    given: str
    existing: os.stat_result | None


def _name(argument: str | None) -> str:
    return f"`{argument}` " if argument else ""


def _plan(path: str | os.PathLike, argument: str | None) -> _Plan:
    """Check that `path` can be written and decide how; nothing is written (a probe file is made and removed)."""
    if isinstance(path, Path):
        text = str(path)
    elif isinstance(path, (str, os.PathLike)):
        text = os.fspath(path)
    else:
        raise InputError(f"{_name(argument)}expects a file name, got {path!r}")
    if not isinstance(text, str) or not text.strip():
        raise InputError(f"{_name(argument)}expects a file name ('-' for standard output), got {text!r}")
    if text == "-":
        return _Plan("stdout", Path("-"), text, None)
    if "\0" in text:
        raise InputError(f"{_name(argument)}cannot write {text!r}: a file name cannot hold a NUL character")
    cannot = f"{_name(argument)}cannot write `{text}`"
    if text.endswith(("/", os.sep)):
        raise InputError(f"{cannot}: a name ending in '/' names a folder; give a file name")
    try:
        st = os.stat(text)  # follows symbolic links
    except FileNotFoundError:
        st = None
    except NotADirectoryError:
        raise InputError(f"{cannot}: `{_first_non_folder(Path(text))}` is not a folder") from None
    except OSError as exc:  # a loop of symbolic links, a name too long, a folder we may not enter
        raise InputError(f"{cannot}: {exc.strerror or exc}") from None
    if st is not None:
        mode = st.st_mode
        if stat.S_ISDIR(mode):
            raise InputError(f"{cannot}: it is a folder; give a file name")
        if stat.S_ISFIFO(mode) or stat.S_ISCHR(mode):
            if not os.access(text, os.W_OK):
                raise InputError(f"{cannot}: permission denied")
            return _Plan("direct", Path(text), text, st)
        if not stat.S_ISREG(mode):
            kind = "a block device" if stat.S_ISBLK(mode) else "a socket" if stat.S_ISSOCK(mode) else "not a file"
            raise InputError(f"{cannot}: it is {kind}; give a regular file, a FIFO or '-'")
        if not (mode & 0o222) or not os.access(text, os.W_OK):
            raise InputError(
                f"{cannot}: the file is read-only (mode {stat.S_IMODE(mode):04o}); "
                "make it writable or choose another name"
            )
        if text in ("/dev/stdout", "/dev/stderr") or text.startswith(("/dev/fd/", "/proc/self/fd/")):
            return _Plan("direct", Path(text), text, st)  # an open descriptor: write into it, as a shell would
        target = Path(os.path.realpath(text))
    else:
        target = Path(os.path.realpath(text)) if os.path.islink(text) else Path(text)  # a dangling link: its target
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.exists():
        raise InputError(f"{cannot}: folder `{folder}` does not exist")
    if not folder.is_dir():
        raise InputError(f"{cannot}: `{folder}` is not a folder")
    try:
        with _removed_on_signal():
            fd, probe = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}probe.", dir=folder)
            os.close(fd)
            os.unlink(probe)
    except OSError as exc:
        raise InputError(f"{cannot}: folder `{folder}` cannot be written ({exc.strerror or exc})") from None
    return _Plan("rename", target, text, st)


def _first_non_folder(path: Path) -> Path:
    for parent in reversed(path.parents):
        if parent.exists() and not parent.is_dir():
            return parent
    return path.parent


def figure_format(path: str | os.PathLike, argument: str | None, formats: Collection[str]) -> str:
    """The figure format named by the suffix of `path`, one of `formats`, or an InputError naming `argument`."""
    text = os.fspath(path)
    suffix = Path(text).suffix.lower().lstrip(".")
    if suffix not in formats:
        raise InputError(
            f"{_name(argument)}`{text}`: the suffix must name a figure format ({', '.join(sorted(formats))}), "
            f"got {Path(text).suffix or 'none'!r}"
        )
    return suffix


def check_output(
    path: str | os.PathLike, argument: str | None = None, *, figure_formats: Collection[str] | None = None
) -> Path:
    """Check, before any work, that a file can be written at `path`.

    `path` must be a non-empty name; an existing one must be a writable regular file
    (or a symbolic link to one), a FIFO or a character device, not a folder, a block
    device or a socket; a new one needs an existing, writable folder (it is not
    created).  For a figure (`figure_formats` given, see `ocpstab.plots.check_figure_output`) the
    suffix must name one of those formats and the path cannot be standard output.  Nothing
    is left behind (a probe file is created in the folder and removed at once).

    Returns
    -------
    Path
        The file that will be written: for a symbolic link, its target.

    Raises
    ------
    InputError
        Naming `argument` (e.g. ``--json``), the path and what is wrong.
    """
    plan = _plan(path, argument)
    if figure_formats is not None:
        if plan.kind == "stdout":
            raise InputError(f"{_name(argument)}cannot write a figure to standard output; give a file name")
        figure_format(path, argument, figure_formats)
    return plan.path


@contextlib.contextmanager
def _removed_on_signal() -> Iterator[None]:
    """Turn a SIGTERM into an exception for the duration, so that ``finally`` clauses run.

    The signal is delivered again afterwards under the handler that was there before
    (by default: the process ends as SIGTERM ends it), once the temporary files are gone.
    Outside the main thread, or when SIGTERM is ignored, nothing changes.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGTERM)
    if previous in (signal.SIG_IGN, None):
        yield
        return
    received: list[int] = []

    def _raise(signum: int, frame: object) -> None:
        received.append(signum)
        raise _Terminated

    signal.signal(signal.SIGTERM, _raise)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
        if received:
            os.kill(os.getpid(), signal.SIGTERM)


class _Terminated(BaseException):
    """Raised by the SIGTERM handler of `_removed_on_signal`."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _take_over(tmp: str, existing: os.stat_result | None) -> None:
    """Give the temporary file the owner and mode of the file it replaces (or the user's usual mode)."""
    if existing is None:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; a new file gets the user's usual mode
        return
    own = os.stat(tmp)
    if (own.st_uid, own.st_gid) != (existing.st_uid, existing.st_gid):
        with contextlib.suppress(OSError):  # only the owner's group may be given, and only root may give the user
            os.chown(tmp, existing.st_uid, existing.st_gid)
        with contextlib.suppress(OSError):
            os.chown(tmp, -1, existing.st_gid)
    os.chmod(tmp, stat.S_IMODE(existing.st_mode))  # after chown, which clears set-id bits


def _stage(plan: _Plan, writer: Callable[[str], None]) -> str:
    """Write through `writer` to a temporary file beside ``plan.path``; return its name."""
    target = plan.path
    fd, tmp = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}{target.name}.", suffix=target.suffix or ".tmp", dir=target.parent)
    os.close(fd)
    try:
        writer(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        _take_over(tmp, plan.existing)
    except BaseException:
        _remove(tmp)
        raise
    return tmp


def _remove(tmp: str) -> None:
    with contextlib.suppress(FileNotFoundError):
        os.unlink(tmp)


def atomic_write(path: str | os.PathLike, writer: Callable[[str], None]) -> Path:
    """Call ``writer(name)`` to write the file at `path` safely.

    For a regular file (new or existing, or the target of a symbolic link) `name` is
    a temporary file in the target's folder with the target's suffix (so that writers
    inferring a format from it, like matplotlib, work); it takes the mode and owner of
    the file it replaces and is renamed over it.  For a FIFO or a character device
    `name` is the path itself.  On any exception, a KeyboardInterrupt or a SIGTERM
    the temporary file is removed and the target is left untouched.

    Returns
    -------
    Path
        The file written (for a symbolic link, its target).

    Raises
    ------
    InputError
        If `path` cannot be written (see `check_output`); ``-`` is refused here.
    """
    plan = _plan(path, None)
    if plan.kind == "stdout":
        raise InputError("atomic_write cannot write to standard output ('-'); give a file name")
    if plan.kind == "direct":
        writer(str(plan.path))
        return plan.path
    with _removed_on_signal():
        tmp = _stage(plan, writer)
        try:
            os.replace(tmp, plan.path)
        finally:
            _remove(tmp)
    return plan.path


def render_json(obj: Any) -> str:
    """`obj` as strict JSON text (non-finite numbers become null)."""
    return json.dumps(jsonable(obj), indent=1, allow_nan=False) + "\n"


def _to_stdout(data: bytes | str) -> None:
    """Write `data` to standard output completely, or raise (BrokenPipeError when the reader has gone).

    The binary layer is written in a loop: when Python runs unbuffered (``-u``,
    PYTHONUNBUFFERED) it is a raw file whose short writes the text layer would drop.
    """
    stream = sys.stdout
    binary = getattr(stream, "buffer", None)
    if binary is None:  # a text-only stand-in (io.StringIO)
        stream.write(data if isinstance(data, str) else data.decode("utf-8"))
        stream.flush()
        return
    raw = data.encode(stream.encoding or "utf-8") if isinstance(data, str) else data
    stream.flush()
    view = memoryview(raw)
    while view:
        written = binary.write(view)
        if written is None:  # a non-blocking descriptor that is full: wait for it
            select.select([], [binary], [])
            continue
        view = view[written:]
    binary.flush()


def _direct(plan: _Plan, data: bytes) -> None:
    try:
        with open(plan.path, "wb") as fh:
            fh.write(data)
    except BrokenPipeError:
        raise OutputError(f"cannot write `{plan.given}`: the reader closed the pipe before all was written") from None
    except OSError as exc:
        raise OutputError(f"cannot write `{plan.given}`: {exc.strerror or exc}") from None


def write_files(outputs: Sequence[tuple[str | os.PathLike, bytes | str, str | None]]) -> list[Path | None]:
    """Write several outputs, all or none.

    Parameters
    ----------
    outputs : sequence of (path, data, argument)
        `data` as bytes or text (UTF-8); `argument` (e.g. ``--json``) names the path
        in error messages.  ``-`` is standard output, written last.

    Every path is checked first, then every regular file is written to its temporary
    name, and only when all of them are complete are they renamed into place; FIFOs,
    devices and standard output follow.  An error before the renames leaves every
    target untouched and no temporary file behind.

    Returns
    -------
    list of Path or None
        The file written for each output (None for standard output).

    Raises
    ------
    InputError
        If a path cannot be written (checked before anything is written).
    OutputError
        If a pipe is closed by its reader, or the disk fills up, while writing.
    """
    plans = [(_plan(path, argument), data) for path, data, argument in outputs]
    staged: list[tuple[str, Path]] = []
    try:
        with _removed_on_signal():
            try:
                for plan, data in plans:
                    if plan.kind == "rename":
                        raw = data.encode("utf-8") if isinstance(data, str) else data
                        staged.append((_stage(plan, lambda tmp, raw=raw: Path(tmp).write_bytes(raw)), plan.path))
                for tmp, target in staged:
                    os.replace(tmp, target)
            finally:
                for tmp, _ in staged:
                    _remove(tmp)
    except OSError as exc:
        raise OutputError(f"cannot write `{exc.filename or 'output'}`: {exc.strerror or exc}") from None
    for plan, data in plans:
        if plan.kind == "direct":
            _direct(plan, data.encode("utf-8") if isinstance(data, str) else data)
    for plan, data in plans:
        if plan.kind == "stdout":
            _to_stdout(data)
    return [None if plan.kind == "stdout" else plan.path for plan, _ in plans]


def write_text(path: str | os.PathLike, text: str, argument: str | None = None) -> Path:
    """Write `text` safely (see `atomic_write`); `argument` names `path` in error messages."""
    written = write_files([(path, text, argument)])[0]
    return written if written is not None else Path("-")


def write_json(path: str | os.PathLike, obj: Any) -> Path | None:
    """Write `obj` as strict JSON (non-finite numbers become null); ``-`` is standard output."""
    return write_files([(path, render_json(obj), None)])[0]


#: How an output folder is named in errors: the Python argument and the command-line option.
OUT = "`out` (--out)"


def ensure_writable_dir(path: str | os.PathLike, argument: str = OUT) -> Path:
    """Create the folder if needed and check that it can be written in, before any work; errors name `argument`."""
    if not str(path).strip():
        raise InputError(f"{argument} expects a folder name, got {str(path)!r}")
    folder = Path(path)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with _removed_on_signal():
            fd, probe = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}probe.", dir=folder)
            os.close(fd)
            os.unlink(probe)
    except FileExistsError:
        raise InputError(f"{argument} {str(folder)!r} exists and is not a folder") from None
    except OSError as exc:
        raise InputError(f"{argument} {str(folder)!r} cannot be written: {exc.strerror}") from None
    return folder
