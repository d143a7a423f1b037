"""Ctrl-C inside a solver: the interrupt ends the call with `KeyboardInterrupt`, never a failed attempt.

CasADi checks for a pending SIGINT while Ipopt or a rootfinder iterates, runs Python's handler
(which raises `KeyboardInterrupt` inside the C++ call) and then swallows the exception: measured
with CasADi 3.8.2, the ``newton`` rootfinder raises ``RuntimeError("... KeyboardInterrupt")``,
Ipopt returns the status ``NonIpopt_Exception_Thrown`` (after a ``WARNING("KeyboardInterruptException")``
line on ``sys.stderr``), and a call that left the exception set shows later as ``SystemError: ...
returned a result with an exception set``.  Read as a solver's verdict, any of these turns a
Ctrl-C into a failed solve, a retry or a recorded sweep point.

`solver_call` runs one CasADi call with a SIGINT handler of its own around Python's (main thread
only): it records that the signal came, lets Python's handler raise as before (so that CasADi
stops iterating), keeps whatever CasADi prints after the signal off ``sys.stderr``, and raises
`KeyboardInterrupt` once the call has returned or raised.  Outside the main thread (no handler
can be installed there) the call's own error says it: `is_interrupt`.
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

__all__ = ["InterruptWatch", "is_interrupt", "solver_call", "watch_interrupts"]

T = TypeVar("T")

#: What CasADi's messages say of an interrupt it swallowed.
_MARKS = ("KeyboardInterrupt",)


def is_interrupt(exc: BaseException | None) -> bool:
    """Whether `exc` is, or was caused by, a Ctrl-C (a `KeyboardInterrupt` in its cause or context chain,
    or a CasADi error whose message ends in its swallowed ``KeyboardInterrupt``)."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        if isinstance(exc, KeyboardInterrupt):
            return True
        if isinstance(exc, (RuntimeError, SystemError)):
            lines = str(exc).strip().splitlines()
            if lines and any(mark in lines[-1] for mark in _MARKS):
                return True
        exc = exc.__cause__ or exc.__context__
    return False


class _Hush:
    """``sys.stderr`` during a watched call: passed through until the signal came, then dropped."""

    def __init__(self, stream: Any, watch: InterruptWatch) -> None:
        self._stream, self._watch = stream, watch

    def write(self, text: str) -> int:
        if self._watch.fired:  # CasADi's report of the interrupt it swallowed: the command says it once
            return len(text)
        return self._stream.write(text)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


class InterruptWatch:
    """Whether a SIGINT arrived while watched (`fired`)."""

    def __init__(self) -> None:
        self.fired = False

    def raise_if_fired(self) -> None:
        """Raise `KeyboardInterrupt` if the signal came."""
        if self.fired:
            raise KeyboardInterrupt


@contextmanager
def watch_interrupts() -> Iterator[InterruptWatch]:
    """Watch for SIGINT around a block; an interrupt the block swallowed is raised when it ends.

    Where Python does not handle SIGINT (ignored, as in a sweep's pool workers, or the default
    action) or outside the main thread nothing is installed, and only the block's own error tells.
    """
    watch = InterruptWatch()
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.getsignal(signal.SIGINT)
    if not callable(previous):
        try:
            yield watch
        except BaseException as exc:
            if not isinstance(exc, KeyboardInterrupt) and is_interrupt(exc):
                raise KeyboardInterrupt from None
            raise
        return

    def handler(signum: int, frame: Any) -> None:
        watch.fired = True
        previous(signum, frame)  # Python's own: raises KeyboardInterrupt, which stops CasADi's loop

    stderr = sys.stderr
    signal.signal(signal.SIGINT, handler)
    sys.stderr = _Hush(stderr, watch)
    try:
        yield watch
    except BaseException as exc:
        if not isinstance(exc, KeyboardInterrupt) and (watch.fired or is_interrupt(exc)):
            raise KeyboardInterrupt from None
        raise
    finally:
        if isinstance(sys.stderr, _Hush) and sys.stderr._watch is watch:
            sys.stderr = stderr
        signal.signal(signal.SIGINT, previous)
    watch.raise_if_fired()


def solver_call(function: Callable[..., T], *args: Any, **kwargs: Any) -> T:
    """``function(*args, **kwargs)`` (a CasADi solver call), raising `KeyboardInterrupt` if Ctrl-C came meanwhile."""
    with watch_interrupts():
        return function(*args, **kwargs)
