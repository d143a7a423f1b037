"""The resume store: phase.jsonl written, read and validated record by record (the folder lock is `_lock`).

Format of phase.jsonl
---------------------
Line 1 is the header ``{"format": "ocpstab-phase/2", "spec": {...}}``; every further line is one
point: a JSON object with exactly the keys `FIELDS` in that order, then ``"check"``, the first 16
hex digits of the SHA-256 of the JSON list of the values in that order.  Files written before the
format had a name (header ``{"spec": {...}}``, records without ``"check"``) are read too, checked
field by field only.

Every line is checked against the sweep (the header must equal the spec of the arguments, each
record must lie on the grid, hold values of the right type, be consistent where one field
determines another, carry the right check, and appear once).  Anything else refuses the file
with a one-line error naming the line; a refused file is never written to, truncated or renamed.

The torn last line
------------------
A killed sweep can leave its last line without its newline.  The bytes after the last newline
(or the whole file, if it has no newline) are dropped, and the file truncated to the last
newline, only when they are a *prefix of a line this sweep could have written*: the exact start
of the header of this spec, or the start of a record in which every key is the expected one in
the expected order, every complete value is valid for its field, and the cut value (if any) is
the start of a JSON string, number, ``true``, ``false`` or ``null``.  Random bytes, an edited
line that lost its newline, a line of another program fail that test and refuse the file.
"""

from __future__ import annotations

import json
import math
import os
import stat
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..problem import Problem
from ..result import jsonable
from ._records import _NAN_FIELDS, CHECK, _Context, _digest, _is_record_start, _parse, _record_error, _Refused, _short
from ._spec import FIELDS, SweepSpec, point_key, steps_of

__all__ = ["FORMAT", "Appender", "ResumeState", "header_line", "read_resume", "record_line"]

FORMAT = "ocpstab-phase/2"


# ---------------------------------------------------------------------- lines
def header_line(spec: SweepSpec) -> bytes:
    """The first line of the resume file of `spec`."""
    return (json.dumps({"format": FORMAT, "spec": jsonable(spec.to_json())}, allow_nan=False) + "\n").encode()


def record_line(rec: Mapping[str, Any]) -> bytes:
    """One record as a line of the resume file (non-finite numbers as null, then its check)."""
    values = {k: jsonable(rec[k]) for k in FIELDS}
    return (json.dumps({**values, CHECK: _digest(values)}, allow_nan=False) + "\n").encode()


# ---------------------------------------------------------------------- reading
@dataclass(frozen=True)
class ResumeState:
    """What an existing resume file holds once validated.

    Attributes
    ----------
    records : list of dict
        The finished points (null numbers back to NaN, without ``check``).
    keep : int
        Bytes of the file to keep: its length, or less when a torn last line is to be dropped.
    size : int
        Length of the file as read.
    has_header : bool
        Whether the kept part holds the header line (else it is rewritten from the start).
    notes : tuple of str
    """

    records: list[dict[str, Any]]
    keep: int
    size: int
    has_header: bool
    notes: tuple[str, ...]


def _context(spec: SweepSpec, problem: Problem, checked: bool) -> _Context:
    T, steps, _ = steps_of(spec, problem)
    return _Context(spec, float(T), steps, frozenset(spec.grid.alphas), checked)


def _check_header(obj: Any, spec: SweepSpec) -> bool:
    """Validate the header; returns whether the records carry checks (the current format)."""
    if not isinstance(obj, dict) or "spec" not in obj:
        raise _Refused(1, "no sweep header (a JSON object with `spec`)")
    keys = set(obj)
    if keys == {"format", "spec"}:
        if obj["format"] != FORMAT:
            raise _Refused(1, f"unknown format {_short(obj['format'])} (this version reads {FORMAT!r})")
        checked = True
    elif keys == {"spec"}:
        checked = False
    else:
        raise _Refused(1, f"unexpected keys in the header: {', '.join(sorted(keys - {'format', 'spec'}))}")
    mine = jsonable(spec.to_json())
    theirs = obj["spec"]
    if theirs != mine:
        diff = sorted(k for k in mine if not isinstance(theirs, dict) or theirs.get(k) != mine[k])
        extra = sorted(set(theirs) - set(mine)) if isinstance(theirs, dict) else []
        raise _Refused(
            1,
            f"it belongs to a different sweep (differs in: {', '.join(diff + extra) or 'spec'}); "
            "use the same arguments or another --out",
        )
    return checked


def read_resume(path: Path, spec: SweepSpec, problem: Problem) -> ResumeState:
    """Read and validate an existing resume file; it is only read, never changed, here.

    Raises
    ------
    InputError
        Naming the file and the line, for a file that is not the resume file of `spec`
        (the caller leaves it untouched), or one that cannot be read.
    """
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot read the resume file {str(path)!r}: {exc.strerror or exc}") from None
    try:
        return _validate(raw, spec, problem, path)
    except _Refused as exc:
        raise InputError(
            f"resume file {str(path)!r} refused at line {exc.line}: {exc.why}; the file was left untouched"
        ) from None


def _validate(raw: bytes, spec: SweepSpec, problem: Problem, path: Path) -> ResumeState:
    size = len(raw)
    if not raw:
        return ResumeState([], 0, 0, False, ())
    header = header_line(spec)
    cut = raw.rfind(b"\n") + 1  # bytes kept: up to and with the last newline
    lines = raw[:cut].split(b"\n")[:-1]
    tail = raw[cut:]
    notes: list[str] = []
    if not lines:  # no complete line at all
        if header.startswith(tail):
            notes.append("the resume file held only the start of its header (interrupted write): started afresh")
            return ResumeState([], 0, size, False, tuple(notes))
        raise _Refused(1, "the file has no complete line and is not the start of a sweep header")
    checked = _check_header(_parse(lines[0], 1), spec)
    ctx = _context(spec, problem, checked)
    records: list[dict[str, Any]] = []
    seen: dict[tuple, int] = {}
    for number, line in enumerate(lines[1:], start=2):
        obj = _parse(line, number)
        why = _record_error(obj, ctx)
        if why:
            raise _Refused(number, why)
        key = point_key(obj)
        if key in seen:
            raise _Refused(
                number, f"the point (method, tau, N, alpha) = {key} was already recorded at line {seen[key]}"
            )
        seen[key] = number
        rec = {k: obj[k] for k in FIELDS}
        for k in _NAN_FIELDS:
            if rec[k] is None:
                rec[k] = math.nan
        records.append(rec)
    if tail:
        number = len(lines) + 1
        if not _is_record_start(tail, ctx):
            raise _Refused(number, "the last line has no newline and is not the start of a record of this sweep")
        notes.append(
            f"dropped the incomplete last line {number} of the resume file (interrupted write); its point is recomputed"
        )
    return ResumeState(records, cut, size, True, tuple(notes))


# ---------------------------------------------------------------------- writing
class Appender:
    """Appends records to a resume file: each line in one write, an fsync per `sync_every` period and at the end."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.synced = -math.inf

    @classmethod
    def prepare(cls, path: Path, fd: int | None, state: ResumeState | None, spec: SweepSpec) -> Appender:
        """Make the resume file ready to append to.

        `fd` is a write handle on the existing file validated as `state`, or None for a new
        file (created here).  The file must still be as it was read (its size is checked); a
        torn last line is cut off, and the header written when the kept part has none.
        """
        try:
            if fd is None:
                fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o666)
            else:
                fd = os.dup(fd)
        except OSError as exc:
            raise InputError(f"cannot write the resume file {str(path)!r}: {exc.strerror or exc}") from None
        app = cls(fd)
        try:
            if state is not None:
                if os.fstat(fd).st_size != state.size:
                    raise InputError(f"the resume file {str(path)!r} changed while it was being read; try again")
                if state.keep != state.size:
                    os.ftruncate(fd, state.keep)
            os.lseek(fd, 0, os.SEEK_END)
            if state is None or not state.has_header:
                app._write(header_line(spec))
                app.sync()
        except OSError as exc:
            app.close()
            raise InputError(f"cannot write the resume file {str(path)!r}: {exc.strerror or exc}") from None
        except BaseException:
            app.close()
            raise
        return app

    def _write(self, data: bytes) -> None:
        view = memoryview(data)
        while view:
            view = view[os.write(self.fd, view) :]

    def write(self, rec: Mapping[str, Any]) -> None:
        """Append one record."""
        self._write(record_line(rec))

    def sync(self) -> None:
        """Flush to the disk."""
        os.fsync(self.fd)
        self.synced = time.monotonic()

    def sync_every(self, seconds: float) -> None:
        """Flush to the disk if the last flush is more than `seconds` old."""
        if time.monotonic() - self.synced >= seconds:
            self.sync()

    def close(self) -> None:
        """Sync and close (idempotent)."""
        if self.fd >= 0:
            try:
                os.fsync(self.fd)
            finally:
                os.close(self.fd)
                self.fd = -1


def check_resume_path(path: Path) -> bool:
    """Whether a resume file exists at `path`; refuse a folder, a special file or an unreadable one there.

    Raises
    ------
    InputError
        Naming the file.
    """
    try:
        st = os.stat(path)
    except FileNotFoundError:
        if os.path.islink(path):
            raise InputError(f"the resume file {str(path)!r} is a broken symbolic link") from None
        return False
    except OSError as exc:
        raise InputError(f"cannot read the resume file {str(path)!r}: {exc.strerror or exc}") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(f"the resume file {str(path)!r} is a folder; remove it or choose another folder")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(f"the resume file {str(path)!r} is not a regular file")
    return True
