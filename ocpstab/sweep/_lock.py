"""The lock of a sweep's output folder: one run at a time, the owner named in the refusal."""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

from .._io import OUT
from ..errors import InputError

__all__ = ["LOCK_NAME", "FolderLock"]

LOCK_NAME = ".phase.lock"


class FolderLock:
    """An exclusive lock on an output folder for the length of a run (``fcntl.flock`` on `LOCK_NAME`).

    The lock file holds the process id of its owner and is removed when the run ends; a
    run that was killed leaves it behind unlocked, and the next run takes it over.
    """

    def __init__(self, folder: Path) -> None:
        self.path = folder / LOCK_NAME
        self.fd = -1
        self.note = ""

    def __enter__(self) -> FolderLock:
        try:
            import fcntl
        except ImportError:
            self.note = "no file locks on this platform: runs on one folder are not serialised"
            return self
        for _ in range(20):
            fd = self._open()
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                owner = _read_owner(fd)
                os.close(fd)
                if exc.errno in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                    by = f" (process {owner})" if owner else ""
                    raise InputError(
                        f"{OUT} {str(self.path.parent)!r} is in use by another sweep{by}; "
                        "wait for it to end or choose another folder"
                    ) from None
                if exc.errno in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
                    self.note = (
                        f"the file system of {str(self.path.parent)!r} has no locks: runs on it are not serialised"
                    )
                    return self
                raise InputError(f"cannot lock {str(self.path)!r}: {exc.strerror or exc}") from None
            try:
                same = os.path.samestat(os.stat(self.path), os.fstat(fd))
            except FileNotFoundError:
                same = False
            if same:  # else the file was removed (and maybe re-created) by its previous owner: retry
                self.fd = fd
                os.ftruncate(fd, 0)
                os.write(fd, f"{os.getpid()}\n".encode())
                return self
            os.close(fd)
        raise InputError(f"cannot lock {str(self.path)!r}: it keeps being replaced")

    def _open(self) -> int:
        """The lock file, created or opened without following a symbolic link; refused unless a plain file.

        A link (symbolic or hard) there would make the lock's truncation and removal act on another file.
        """
        flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
        flags |= getattr(os, "O_NONBLOCK", 0)  # a FIFO there must not block the open
        where = str(self.path)
        try:
            fd = os.open(self.path, flags, 0o666)
        except OSError as exc:
            if os.path.islink(self.path):
                raise InputError(
                    f"the lock file {where!r} is a symbolic link; it is never followed: remove it (a sweep makes "
                    "its own lock file there)"
                ) from None
            raise InputError(f"cannot create the lock file {where!r}: {exc.strerror or exc}") from None
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_nlink != 1:
            os.close(fd)
            what = "not a regular file" if not stat.S_ISREG(st.st_mode) else "a hard link to another file"
            raise InputError(f"the lock file {where!r} is {what}; remove it (a sweep makes its own lock file there)")
        return fd

    def __exit__(self, *exc: object) -> None:
        if self.fd >= 0:
            try:
                os.unlink(self.path)  # while still locked: a waiting run re-checks the path
            except OSError:
                pass
            os.close(self.fd)
            self.fd = -1


def _read_owner(fd: int) -> str:
    try:
        text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
    except OSError:
        return ""
    return text if text.isdigit() else ""
