"""Where columns run: in this process, on a process pool whose workers die with their parent, or on Dask.

Pool workers are forked (where the platform can) and inherit the problem; elsewhere, and on a
Dask cluster, they rebuild it once from the caller's factory.  A worker never outlives the
sweep's process: on Linux it asks the kernel for SIGKILL when its parent dies
(``prctl(PR_SET_PDEATHSIG)``), and everywhere a watchdog thread polls ``os.getppid()`` and
kills the worker when the parent has changed.  Workers ignore SIGINT: the parent handles
Ctrl-C and terminates them.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import hashlib
import multiprocessing
import os
import pickle
import re
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from ..errors import InputError
from ..problem import Problem
from ._point import iter_column, run_column
from ._spec import Column

__all__ = ["check_jobs", "check_scheduler", "effective_jobs", "open_executor"]

#: How often a worker's watchdog checks that its parent is alive (seconds).
WATCHDOG_PERIOD = 0.2

ProblemFactory = Callable[[], Problem]


def check_jobs(jobs: object) -> int | None:
    """`jobs` as given: None (the CPU count) or an integer ≥ 1.

    Raises
    ------
    InputError
        For anything else.
    """
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise InputError(f"`jobs` must be an integer ≥ 1, got {jobs!r}")
    return jobs


def effective_jobs(jobs: int | None, columns: int) -> int:
    """Worker processes to start: min(requested, columns of work, CPUs); 1 runs in this process."""
    cpus = os.cpu_count() or 1
    wanted = cpus if jobs is None else jobs
    return max(1, min(wanted, columns, cpus))


# ---------------------------------------------------------------------- scheduler address
_HOST = re.compile(r"[A-Za-z0-9._-]+|\[[0-9A-Fa-f:.]+\]")


def check_scheduler(address: object) -> tuple[str, str, int] | None:
    """Check a Dask scheduler address before any connection; returns (protocol, host, port).

    ``tcp://HOST:PORT`` (also ``tls://``, ``ws://``, ``wss://``, ``ucx://``) or ``HOST:PORT``.

    Raises
    ------
    InputError
        Naming ``--scheduler``, for a malformed address or a missing ``distributed``.
    """
    if address is None:
        return None
    if not isinstance(address, str) or not address.strip():
        raise InputError(f"`--scheduler` expects an address like tcp://HOST:PORT, got {address!r}")
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise InputError("`--scheduler` needs the optional extra: pip install 'ocpstab[dask]'") from None
    protocol, sep, rest = address.partition("://")
    if not sep:
        protocol, rest = "tcp", address
    if protocol not in ("tcp", "tls", "ws", "wss", "ucx"):
        raise InputError(
            f"`--scheduler` {address!r} is not a valid address: unknown protocol {protocol!r} "
            "(expected tcp://HOST:PORT, or tls, ws, wss, ucx)"
        )
    host, colon, port_text = rest.rpartition(":")
    if not colon or not host or _HOST.fullmatch(host) is None or not port_text.isdigit():
        raise InputError(f"`--scheduler` {address!r} is not a valid address: expected {protocol}://HOST:PORT")
    port = int(port_text)
    if not 0 < port < 65536:
        raise InputError(f"`--scheduler` {address!r} is not a valid address: port {port} is not in 1..65535")
    return protocol, host.strip("[]"), port


def _dask_client(address: str, parsed: tuple[str, str, int]):
    from distributed import Client

    protocol, host, port = parsed
    if protocol in ("tcp", "tls", "ws", "wss"):
        try:  # a quick probe: a refused connection is known at once, not after Dask's retries
            socket.create_connection((host, port), timeout=5).close()
        except OSError as exc:
            reason = exc.strerror or type(exc).__name__
            raise InputError(f"`--scheduler` {address!r} is unreachable: {reason}") from None
    # Built in two steps so that a failed connection can be closed here, at once: a Client whose
    # __init__ raised would otherwise be closed by its __del__, which waits 10 s and prints a traceback.
    client = Client.__new__(Client)
    try:
        client.__init__(address, timeout="5s", set_as_default=False)
    except BaseException as exc:
        with contextlib.suppress(BaseException):
            client.close(timeout=1)
        if isinstance(exc, (OSError, TimeoutError, ValueError)):
            raise InputError(
                f"`--scheduler` {address!r} is unreachable: {type(exc).__name__}: {exc}".rstrip(": ")
            ) from None
        raise
    return client


# ---------------------------------------------------------------------- pool workers
_WORKER_PROBLEM: Problem | None = None
_REBUILT: dict[str, Problem] = {}


def _die_with_parent(parent: int) -> None:
    """Ask the kernel to SIGKILL this process when its parent dies (Linux), and start the watchdog."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            PR_SET_PDEATHSIG = 1
            libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)
    start_watchdog(parent)


def start_watchdog(parent: int) -> threading.Thread:
    """A daemon thread that SIGKILLs this process once its parent is no longer `parent` (portable fallback)."""

    def watch() -> None:
        while True:
            time.sleep(WATCHDOG_PERIOD)
            if os.getppid() != parent:
                os.kill(os.getpid(), getattr(signal, "SIGKILL", signal.SIGTERM))

    thread = threading.Thread(target=watch, name="ocpstab-watchdog", daemon=True)
    thread.start()
    return thread


#: The BLAS thread limit of a pool worker (kept referenced for the worker's life).
_BLAS_LIMIT: Any = None


def limit_blas_threads() -> None:
    """Run this process's BLAS (OpenBLAS, MKL, …) on one thread.

    A pool worker is one of `jobs` processes that already share the cores: a threaded BLAS in each
    (forked workers inherit it) spins threads against the other workers.  On 2 cores a heat-model
    sweep with 2 workers took 20 s with the default threads against 8.7 s with one
    (benchmarks/bench_heat_sweep.py); the small matrices of the paper's models never start threads.
    """
    global _BLAS_LIMIT
    from threadpoolctl import threadpool_limits

    _BLAS_LIMIT = threadpool_limits(limits=1, user_api="blas")


def _init_worker(parent: int, problem: Problem | None, factory: ProblemFactory | None, close: Sequence[int]) -> None:
    """Pool initializer: die with the parent, leave Ctrl-C to it, drop its files, BLAS on one thread, the problem."""
    _die_with_parent(parent)
    limit_blas_threads()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for fd in close:
        with contextlib.suppress(OSError):
            os.close(fd)
    global _WORKER_PROBLEM
    _WORKER_PROBLEM = problem if problem is not None else factory()  # type: ignore[misc]


def _pool_column(col: Column) -> list[dict[str, Any]]:
    assert _WORKER_PROBLEM is not None
    return run_column(_WORKER_PROBLEM, col)


def _remote_column(token: str, factory: ProblemFactory, col: Column) -> list[dict[str, Any]]:
    """A column on a Dask worker: the problem rebuilt once per worker process and factory."""
    problem = _REBUILT.get(token)
    if problem is None:
        problem = _REBUILT[token] = factory()
    return run_column(problem, col)


def _token(factory: ProblemFactory) -> str:
    try:
        return hashlib.sha256(pickle.dumps(factory)).hexdigest()
    except Exception:
        return f"{id(factory)}"


def _needs_factory(where: str) -> InputError:
    return InputError(
        f"`factory` is needed to run on {where}: a picklable function of no arguments that rebuilds the "
        "problem, e.g. functools.partial(ocpstab.models.load_model, 'jellyfish')"
    )


# ---------------------------------------------------------------------- executors
class _Serial:
    def __init__(self, problem: Problem) -> None:
        self.problem = problem

    def run(self, columns: Sequence[Column]) -> Iterator[list[dict[str, Any]]]:
        for col in columns:  # point by point: an interrupt loses only the point it cut short
            for record in iter_column(self.problem, col):
                yield [record]

    def close(self, ok: bool) -> None:
        pass


class _Pool:
    def __init__(self, jobs: int, problem: Problem, factory: ProblemFactory | None, close: Sequence[int]) -> None:
        methods = multiprocessing.get_all_start_methods()
        if "fork" in methods:
            ctx = multiprocessing.get_context("fork")
            args = (os.getpid(), problem, None, tuple(close))  # inherited, not pickled
        else:
            if factory is None:
                raise _needs_factory("worker processes on this platform (no fork)")
            ctx = multiprocessing.get_context("spawn")
            args = (os.getpid(), None, factory, ())
        self.pool = cf.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_init_worker, initargs=args)

    def run(self, columns: Sequence[Column]) -> Iterator[list[dict[str, Any]]]:
        futures = [self.pool.submit(_pool_column, c) for c in columns]
        for fut in cf.as_completed(futures):
            yield fut.result()

    def close(self, ok: bool) -> None:
        if ok:
            self.pool.shutdown(wait=True)
            return
        # interrupted or failed: stop the workers now rather than let them finish their columns
        processes = list(getattr(self.pool, "_processes", {}).values())
        self.pool.shutdown(wait=False, cancel_futures=True)
        for p in processes:
            with contextlib.suppress(Exception):
                p.kill()
        for p in processes:
            with contextlib.suppress(Exception):
                p.join(timeout=5)


class _Dask:
    def __init__(self, address: str, parsed: tuple[str, str, int], factory: ProblemFactory | None) -> None:
        if factory is None:
            raise _needs_factory("a Dask cluster")
        self.factory = factory
        self.token = _token(factory)
        self.client = _dask_client(address, parsed)
        self.futures: list[Any] = []

    def run(self, columns: Sequence[Column]) -> Iterator[list[dict[str, Any]]]:
        from distributed import as_completed

        n = len(columns)
        self.futures = self.client.map(_remote_column, [self.token] * n, [self.factory] * n, list(columns), pure=False)
        for fut in as_completed(self.futures, loop=self.client.loop):
            yield fut.result()

    def close(self, ok: bool) -> None:
        if not ok and self.futures:
            with contextlib.suppress(Exception):
                self.client.cancel(self.futures)
        with contextlib.suppress(Exception):
            self.client.close(timeout=5)


@contextlib.contextmanager
def open_executor(
    jobs: int,
    scheduler: str | None,
    parsed: tuple[str, str, int] | None,
    problem: Problem,
    factory: ProblemFactory | None,
    close_in_workers: Sequence[int] = (),
):
    """An executor with ``run(columns)`` yielding each column's records as it finishes.

    Serial for ``jobs == 1`` and no scheduler.  On leaving by an exception the workers are
    stopped at once (pool) or the submitted columns cancelled (Dask).
    """
    if scheduler is not None:
        assert parsed is not None
        ex: Any = _Dask(scheduler, parsed, factory)
    elif jobs <= 1:
        ex = _Serial(problem)
    else:
        ex = _Pool(jobs, problem, factory, close_in_workers)
    ok = False
    try:
        yield ex
        ok = True
    finally:
        ex.close(ok)
