"""The results folder of a reproduction: built aside, installed as a whole, listed in MANIFEST.json.

A run writes every file into a *staging* folder beside the output folder (in its parent,
``.<name>.ocpstab-reproduce.<run id>.<pid>.staging``), so nothing in the output folder
changes while the run computes.  At the end it writes ``MANIFEST.json`` (each file with
its size, SHA-256 and the run id, and the ocpstab version) and installs the set:

- when the output folder holds nothing but files of earlier runs, the staging folder
  takes its place: exchanged with it in one atomic step where the system offers one
  (Linux ``renameat2`` with ``RENAME_EXCHANGE``), else the old folder is renamed aside
  and the new one renamed in; then the old set is removed;
- when it holds anything else (a user's files; or it is the working folder, a symbolic
  link or a mount point), the new files are moved in one by one: the old MANIFEST.json
  is removed first and the new one moved in last, so a set without a MANIFEST.json is
  one being replaced, and files of the user's are left alone.

A run in progress holds a lock on its staging folder.  A run that was killed leaves the
folder behind; the next run for the same output folder removes it (or, when the run
was killed while moving files in, finishes the move; or, when it was killed between the
two renames, renames the old folder back), and removes the zero-byte temporaries that
versions before MANIFEST.json left in the output folder itself.  Only names this module
and `reproduce` make are ever removed.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import hashlib
import json
import os
import platform
import re
import secrets
import shutil
import stat
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from ocpstab import InputError
from ocpstab._io import OUT, atomic_write, ensure_writable_dir, write_json

__all__ = ["MANIFEST", "TAG", "Staging", "new_run_id", "recover", "verify"]

#: The word that marks the staging and set-aside folders of a run.
TAG = "ocpstab-reproduce"
#: The name of the file list of a results folder.
MANIFEST = "MANIFEST.json"
#: Marker in a staging folder whose files are being moved into the output folder.
INSTALLING = ".installing"

_RUN = r"[0-9]{8}T[0-9]{6}Z-[0-9a-f]{6}"
_ENTRY = re.compile(rf"^\.(?:(?P<name>.+)\.)?{TAG}\.(?P<run>{_RUN})\.(?P<pid>[0-9]+)\.(?P<kind>staging|old)$")
# `ocpstab._io.atomic_write` names its temporaries ``.<stem>.<8 random characters><suffix>``
_TEMPORARY = re.compile(r"^\.(?P<stem>[A-Za-z0-9_-]+)\.[a-z0-9_]{8}\.[A-Za-z0-9]+$")
_PROBE = re.compile(r"^\.ocpstab-probe\.[a-z0-9_]{8}$")


def new_run_id() -> str:
    """A fresh run id: the UTC time and six random hex digits, e.g. ``20250101T120000Z-3fa2c1``."""
    return time.strftime("%Y%m%dT%H%M%SZ", time.gmtime()) + "-" + secrets.token_hex(3)


def _is_temporary(name: str, stems: Sequence[str]) -> bool:
    m = _TEMPORARY.match(name)
    return bool(m and m["stem"] in stems) or bool(_PROBE.match(name))


def _is_ours(name: str, stems: Sequence[str]) -> bool:
    """Whether a run of `reproduce` (with these file stems) makes entries of this name."""
    if name in (MANIFEST, INSTALLING) or _is_temporary(name, stems):
        return True
    return not name.startswith(".") and name.split(".", 1)[0] in stems


def _manifest_names(path: Path) -> list[str]:
    """The plain file names a MANIFEST.json lists ([] if it is missing or unreadable)."""
    try:
        files = json.loads(path.read_text(encoding="utf-8"))["files"]
        names = [str(f["name"]) for f in files]
    except (OSError, ValueError, KeyError, TypeError):
        return []
    return [n for n in names if n and "/" not in n and "\\" not in n and n not in (".", "..")]


# ---------------------------------------------------------------------- locks
def _lock(path: Path) -> int | None:
    """An open descriptor holding an exclusive lock on the folder `path` (None where locks are unavailable)."""
    try:
        import fcntl
    except ImportError:
        return None
    fd = os.open(path, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise
    except OSError:
        os.close(fd)
        return None
    return fd


def _pid_alive(pid: int) -> bool:
    if os.name == "nt":  # os.kill would terminate the process there: never call a folder stale
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


@contextlib.contextmanager
def _claim(path: Path, pid: int) -> Iterator[bool]:
    """Yield whether the run that made `path` is gone, holding its lock while the caller cleans up."""
    try:
        fd = _lock(path)
    except BlockingIOError:
        yield False  # its run is alive
        return
    except OSError:
        yield False
        return
    try:
        yield fd is not None or not _pid_alive(pid)
    finally:
        if fd is not None:
            os.close(fd)


# ---------------------------------------------------------------------- moving and removing
def _move(src: Path, dst: Path) -> None:
    """Rename `src` to `dst`, replacing it; across file systems copy atomically, then remove `src`."""
    try:
        os.replace(src, dst)
    except OSError as exc:
        if exc.errno != errno.EXDEV:
            raise
        atomic_write(dst, lambda tmp: shutil.copyfile(src, tmp))
        src.unlink()


def _discard(folder: Path, stems: Sequence[str]) -> bool:
    """Remove the entries of `folder` a run makes, then the folder if that empties it; False if it stays."""
    try:
        names = os.listdir(folder)
    except FileNotFoundError:
        return True
    except OSError:
        return False
    for name in names:
        path = folder / name
        if _is_ours(name, stems) and (path.is_file() or path.is_symlink()):
            with contextlib.suppress(OSError):
                path.unlink()
    try:
        folder.rmdir()
    except FileNotFoundError:
        return True
    except OSError:
        return False
    return True


def _move_in(src: Path, target: Path, stems: Sequence[str]) -> None:
    """Move the set in `src` into `target` file by file: old MANIFEST.json out first, the new one in last."""
    if not (src / MANIFEST).is_file():  # already moved in: only the marker is left
        _discard(src, stems)
        return
    new = _manifest_names(src / MANIFEST)
    old = _manifest_names(target / MANIFEST)
    (target / MANIFEST).unlink(missing_ok=True)  # from here on the folder's set is marked incomplete
    for name in new:
        if (src / name).is_file():
            _move(src / name, target / name)
    for name in set(old) - set(new):
        if _is_ours(name, stems) and (target / name).is_file():
            (target / name).unlink()
    _move(src / MANIFEST, target / MANIFEST)
    _discard(src, stems)


def _exchange(a: Path, b: Path) -> bool:
    """Swap two folders in one atomic step (Linux renameat2); False where the system cannot."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    renameat2.restype = ctypes.c_int
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(b))


# ---------------------------------------------------------------------- recovery
def recover(out: str | os.PathLike, stems: Sequence[str]) -> list[str]:
    """Clean up after killed runs into `out`; return one line per thing done.

    Staging folders of runs that are no longer running are removed (or their
    interrupted move into `out` is finished), a set-aside old folder is renamed back
    when `out` is missing, and zero-byte temporaries of the files with these `stems`
    (left by versions before MANIFEST.json) are removed from `out`.  Folders of a run
    still in progress, and anything not named by a run, are left alone.
    """
    target = Path(os.path.abspath(out))
    notes: list[str] = []
    places: list[tuple[Path, str | None]] = [(target.parent, target.name), (target, None)]
    for base, name in places:
        try:
            entries = sorted(os.scandir(base), key=lambda e: e.name)
        except OSError:
            continue
        for entry in entries:
            m = _ENTRY.match(entry.name)
            if not m or m["name"] != name or not entry.is_dir(follow_symlinks=False):
                continue
            path = Path(entry.path)
            with _claim(path, int(m["pid"])) as stale:
                if not stale:
                    continue
                try:
                    if m["kind"] == "old" and not target.exists():
                        os.rename(path, target)
                        notes.append(f"restored the results of an interrupted run from {path.name}")
                    elif m["kind"] == "staging" and (path / INSTALLING).exists():
                        target.mkdir(parents=True, exist_ok=True)
                        _move_in(path, target, stems)
                        notes.append(f"finished installing run {m['run']}, interrupted while moving its files in")
                    elif _discard(path, stems):
                        notes.append(f"removed {path.name}, left by an interrupted run")
                    else:
                        notes.append(f"left {path}: it holds files a run does not make")
                except OSError as exc:
                    notes.append(f"could not clean up {path}: {exc.strerror or exc}")
    with contextlib.suppress(OSError):
        for entry in os.scandir(target):
            if _is_temporary(entry.name, stems) and entry.is_file(follow_symlinks=False):
                os.unlink(entry.path)
                notes.append(f"removed the temporary file {entry.name}, left by an interrupted run")
    return notes


# ---------------------------------------------------------------------- the staging folder
class Staging:
    """The folder one run builds its results in, and their installation into the output folder.

    Use `Staging.create`; then write the files into `path`, call `write_manifest` and
    `install`, and `close` (or `discard` on failure).

    Attributes
    ----------
    target : Path
        The output folder (absolute).
    path : Path
        The staging folder.
    run_id : str
    inside : bool
        Whether the staging folder is inside `target` (its parent could not be written):
        the set is then installed file by file.
    notes : list of str
        What the clean-up of earlier runs did.
    """

    def __init__(self, target: Path, path: Path, run_id: str, stems: Sequence[str], notes: list[str]) -> None:
        self.target, self.path, self.run_id, self.stems, self.notes = target, path, run_id, tuple(stems), notes
        self.inside = path.parent == target
        self._fd: int | None = None

    @classmethod
    def create(cls, out: str | os.PathLike, stems: Sequence[str], argument: str = OUT) -> Staging:
        """Clean up after killed runs, check `out` can be written, and make a locked staging folder.

        Raises
        ------
        InputError
            Naming `argument`, when `out` cannot be created or written.
        """
        notes = recover(out, stems)
        ensure_writable_dir(out, argument)
        target = Path(os.path.abspath(out))
        run_id = new_run_id()
        candidates = (
            target.parent / f".{target.name}.{TAG}.{run_id}.{os.getpid()}.staging",
            target / f".{TAG}.{run_id}.{os.getpid()}.staging",
        )
        for path in candidates:
            try:
                path.mkdir()
                break
            except OSError:
                continue
        else:
            raise InputError(f"`{argument}` {str(out)!r}: cannot make a staging folder beside or inside it")
        staging = cls(target, path, run_id, stems, notes)
        with contextlib.suppress(OSError):
            staging._fd = _lock(path)
        return staging

    def write_manifest(self, **extra: Any) -> dict[str, Any]:
        """Write MANIFEST.json listing every file in the staging folder; return its content.

        `extra` entries (e.g. ``plan="full"``) are added at the top level.
        """
        import casadi
        import numpy

        import ocpstab

        files = []
        for path in sorted(self.path.iterdir()):
            if path.name.startswith(".") or path.name == MANIFEST or not path.is_file():
                continue
            files.append(
                {
                    "name": path.name,
                    "bytes": path.stat().st_size,
                    "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
                    "run_id": self.run_id,
                }
            )
        manifest = {
            "run_id": self.run_id,
            "ocpstab_version": ocpstab.__version__,
            **extra,
            "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "python": platform.python_version(),
            "casadi": casadi.__version__,
            "numpy": numpy.__version__,
            "files": files,
        }
        write_json(self.path / MANIFEST, manifest)
        return manifest

    def install(self) -> str:
        """Put the staged set in place of the old one; return how (``exchanged``, ``renamed``, ``moved in``)."""
        if not self.inside and self._swappable():
            with contextlib.suppress(OSError):
                return self._swap()
        (self.path / INSTALLING).write_text(self.run_id, encoding="utf-8")
        _move_in(self.path, self.target, self.stems)
        return "moved in"

    def _swappable(self) -> bool:
        """Whether `target` may be replaced as a folder: a plain folder holding only files a run makes."""
        target = self.target
        if target.is_symlink() or not target.is_dir() or os.path.ismount(target):
            return False
        cwd = Path.cwd()
        if cwd == target or target in cwd.parents:
            return False
        try:
            entries = list(os.scandir(target))
        except OSError:
            return False
        return all(e.is_file(follow_symlinks=False) and _is_ours(e.name, self.stems) for e in entries)

    def _swap(self) -> str:
        target, staging = self.target, self.path
        os.chmod(staging, stat.S_IMODE(os.stat(target).st_mode))
        if _exchange(staging, target):
            _discard(staging, self.stems)  # it now holds the old set (a failure here leaves it for `recover`)
            return "exchanged"
        old = target.parent / f".{target.name}.{TAG}.{self.run_id}.{os.getpid()}.old"
        fd = None
        with contextlib.suppress(OSError):
            fd = _lock(target)  # the old set keeps this lock while it is aside
        try:
            os.rename(target, old)
            try:
                os.rename(staging, target)
            except OSError:
                os.rename(old, target)
                raise
        finally:
            if fd is not None:
                os.close(fd)
        _discard(old, self.stems)
        return "renamed"

    def discard(self) -> None:
        """Remove the staging folder and what the run wrote into it (after a failure or an interruption)."""
        with contextlib.suppress(OSError):
            if self.path.is_dir() and not (self.path / INSTALLING).exists():
                _discard(self.path, self.stems)

    def close(self) -> None:
        """Release the lock on the staging folder."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


def verify(folder: str | os.PathLike) -> list[str]:
    """Check a results folder against its MANIFEST.json: one line per problem, [] when the set is complete.

    Each listed file must exist with the listed size and SHA-256 and carry the
    manifest's run id.
    """
    if not isinstance(folder, (str, os.PathLike)):
        raise InputError(f"`folder` must be a folder name, got {folder!r}")
    folder = Path(folder)
    try:
        manifest = json.loads((folder / MANIFEST).read_text(encoding="utf-8"))
    except FileNotFoundError:
        return [f"{folder / MANIFEST} is missing: the set is incomplete or being replaced"]
    except (OSError, ValueError) as exc:
        return [f"{folder / MANIFEST} cannot be read: {exc}"]
    entries = manifest.get("files", []) if isinstance(manifest, dict) else None
    if not isinstance(entries, list) or not all(
        isinstance(e, dict) and isinstance(e.get("name"), str) and {"bytes", "sha256"} <= set(e) for e in entries
    ):
        return [f"{folder / MANIFEST} is not a manifest (a list of files with name, bytes and sha256)"]
    problems = []
    for entry in entries:
        path = folder / entry["name"]
        if entry.get("run_id") != manifest.get("run_id"):
            problems.append(f"{entry['name']}: run {entry.get('run_id')}, not {manifest.get('run_id')}")
        if not path.is_file():
            problems.append(f"{entry['name']}: missing")
            continue
        data = path.read_bytes()
        if len(data) != entry["bytes"] or hashlib.sha256(data).hexdigest() != entry["sha256"]:
            problems.append(f"{entry['name']}: differs from the file run {manifest.get('run_id')} wrote")
    return problems
