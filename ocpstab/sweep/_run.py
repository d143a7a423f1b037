"""`run_sweep`: validate, lock the folder, resume, run the columns, write the outputs."""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._io import OUT, check_output, ensure_writable_dir
from ..errors import InputError
from ..pipeline import check_point
from ..problem import Problem
from ..scheme import NODES_SUFFIX
from ._executors import ProblemFactory, check_jobs, check_scheduler, effective_jobs, open_executor
from ._lock import FolderLock
from ._output import OUTPUTS, with_theory, write_outputs
from ._spec import (
    MAX_POINTS,
    METHODS,
    Column,
    Grid,
    SweepSpec,
    parse_range,
    plan_columns,
    point_key,
    point_order,
    scheme_entry,
    scheme_of,
)
from ._store import Appender, ResumeState, check_resume_path, read_resume
from ._sweep import Sweep

__all__ = ["run_sweep"]

RESUME_FILE = "phase.jsonl"
#: Seconds between flushes of the resume file to the disk (a serial sweep writes every point as it is done;
#: the records reach the file at once, the disk at most this late, and at the end).
SYNC_PERIOD = 1.0


def _check_problem(problem: object) -> Problem:
    if isinstance(problem, Problem):
        return problem
    if isinstance(problem, str):
        raise InputError(
            f"`problem` must be a Problem, got the name {problem!r}: load it first "
            f"(ocpstab.models.load_model({problem!r})) and, for worker processes, pass "
            f"factory=functools.partial(load_model, {problem!r})"
        )
    raise InputError(f"`problem` must be a Problem, got {type(problem).__name__}")


def _check_overrides(problem: Problem, overrides: object) -> dict[str, float]:
    if overrides is None:
        return {}
    if not isinstance(overrides, Mapping):
        raise InputError(f"`overrides` must be a mapping of parameter names to numbers, got {type(overrides).__name__}")
    weight = problem.require_control_weight("a phase sweep")
    if weight in overrides:
        raise InputError(f"`overrides` must not set {weight}: it is swept (give its range as `alpha`)")
    values = problem.values(dict(overrides))  # refuses unknown names and invalid values
    return {k: values[k] for k in sorted(overrides)}


def _sequence(value: object, argument: str, expected: str) -> tuple:
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (Sequence, np.ndarray)):
        raise InputError(f"`{argument}` must be {expected}, got {value!r}")
    return tuple(value)


def _range(value: object, argument: str) -> tuple[float, float, int]:
    if len(_sequence(value, argument, "(lo, hi, n)")) != 3:
        raise InputError(f"`{argument}` must be (lo, hi, n), got {value!r}")
    return parse_range(":".join(map(str, value)), argument)  # type: ignore[arg-type]


def _make_spec(problem, methods, taus, alpha, dt, overrides) -> tuple[SweepSpec, list[str]]:
    if isinstance(methods, str):
        methods = (methods,)
    methods = _sequence(methods, "methods", f"a non-empty list of {', '.join(METHODS)}")
    bad = [m for m in methods if not isinstance(m, str) or m not in METHODS]
    if bad or not methods:
        raise InputError(f"`methods` must be a non-empty list of {', '.join(METHODS)}, got {list(methods)!r}")
    taus = tuple(scheme_entry(t) for t in _sequence(taus, "taus", "a list of state τ values in [0, 1] or scheme names"))
    if not taus:
        raise InputError("`taus` must list at least one τ")
    nodes = [t for t in taus if isinstance(t, str) and t.endswith(NODES_SUFFIX)]
    if nodes and "indirect" in methods:
        raise InputError(
            f"`taus` (--scheme): {', '.join(nodes)} has node controls, a direct transcription only (they couple two "
            "steps: no one-step indirect scheme); sweep them with methods=('direct',) (--method direct)"
        )
    repeated = [m for i, m in enumerate(methods) if m in methods[:i]] + [
        t if isinstance(t, str) else f"tau={t:g}" for i, t in enumerate(taus) if t in taus[:i]
    ]
    methods, taus = tuple(dict.fromkeys(methods)), tuple(dict.fromkeys(taus))
    alpha, dt = _range(alpha, "alpha"), _range(dt, "dt")
    points = len(methods) * len(taus) * alpha[2] * dt[2]
    if points > MAX_POINTS:
        raise InputError(
            f"the sweep has {points} points; at most {MAX_POINTS:,} are supported (reduce N in --alpha/--dt)"
        )
    values = _check_overrides(problem, overrides)
    spec = SweepSpec(problem.source or problem.name, methods, taus, Grid.logspace(alpha, dt), values)
    notes = [f"repeated {', '.join(repeated)} in the arguments: each solved once"] if repeated else []
    return spec, notes


def run_sweep(
    problem: Problem,
    *,
    methods: Sequence[str] = ("indirect",),
    taus: Sequence[float | str] = (0.5,),
    alpha: tuple[float, float, int] = (1e-4, 1e-1, 20),
    dt: tuple[float, float, int] = (0.01, 0.5, 20),
    overrides: Mapping[str, float] | None = None,
    out: str | os.PathLike | None = None,
    jobs: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    force: bool = False,
    progress: bool = False,
    on_record: Callable[[dict[str, Any]], None] | None = None,
    factory: ProblemFactory | None = None,
    plot: Callable[[Sweep], None] | None = None,
    on_note: Callable[[str], None] | None = None,
) -> Sweep:
    """Run (or resume) a sweep over a log-spaced (α, Δt) grid.

    Parameters
    ----------
    problem : Problem
        The model.
    methods : sequence of {"indirect", "direct"}
    taus : sequence of float, str or RKScheme
        State τ of each scheme, or a Runge–Kutta scheme (``gauss2``, ``radau3``, …: the same-tableau
        indirect scheme, and the direct transcription of the tableau; ``radau2/adjoint`` or an
        `RKScheme` with a costate tableau for another indirect pairing; ``trapezoidal-nodes`` for
        controls at the nodes, direct only).  The table lists the τ values first, then the names.
    alpha, dt : (lo, hi, n)
        Log-spaced ranges.
    overrides : mapping, optional
        Model parameter values (not ``alpha``, which is swept).
    out : path, optional
        Folder for phase.jsonl (the resume file), phase.csv and phase.json, locked for the
        run.  Without it nothing is written and nothing can be resumed.
    jobs : int, optional
        Worker processes, at most the number of columns of work and of CPUs (default: the
        number of CPUs); 1 runs in this process.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://HOST:PORT``); columns are submitted
        there and rebuilt from `factory`.
    resume : bool
        Continue the sweep whose phase.jsonl is in `out`.
    force : bool
        Overwrite phase.csv, phase.json and phase.png of an earlier run in `out` that left no
        phase.jsonl (a resume file is never overwritten: resume it, or remove it).
    progress : bool
        Show a tqdm progress bar: the notebook widget in a notebook (``tqdm.auto``), else the
        text bar on standard error.
    on_record : callable, optional
        Called with each new record as it is written (used by tests to interrupt).
    factory : callable, optional
        A picklable function of no arguments that rebuilds `problem`, e.g.
        ``functools.partial(load_model, "jellyfish")``: needed for a Dask scheduler and
        where worker processes cannot be forked (forked workers inherit `problem`).
    plot : callable, optional
        Called as ``plot(sweep)`` once phase.csv and phase.json are written, with the
        folder still locked (the command line draws phase.png there).
    on_note : callable, optional
        Called with each note (`Sweep.notes`) as soon as it is known: those of the grid, the
        folder and the resume file before the first point is solved (before the progress bar),
        the rest at the end.

    Returns
    -------
    Sweep

    Raises
    ------
    InputError
        For a `problem` that is not a Problem, bad ranges, methods, τ, `jobs` or overrides,
        an unusable `out` (empty, unwritable, in use by another run, holding outputs of
        another run without `force`, holding a sweep without `resume`), a resume file that
        is corrupt, foreign, unreadable, read-only or a folder, a malformed or unreachable
        scheduler; and, before the first point, whatever a solve of some point would refuse
        (`ocpstab.pipeline.check_point`: a scheme the method does not take, control bounds with
        lower > upper, a solve above the memory cap, an invalid ``OCPSTAB_MEMORY_CAP``).

    Examples
    --------
    >>> from ocpstab.models import load_model
    >>> from ocpstab.sweep import run_sweep
    >>> sweep = run_sweep(
    ...     load_model("jellyfish"), methods=("indirect", "direct"), taus=(0.0,),
    ...     alpha=(1e-4, 1e-1, 4), dt=(0.1, 0.2, 2), jobs=1,
    ... )
    >>> len(sweep.records)
    16
    >>> sorted({r["observed_class"] for r in sweep.records if r["method"] == "direct"})  # direct iE never oscillates
    ['smooth']
    """
    problem = _check_problem(problem)
    if factory is not None and not callable(factory):
        raise InputError(f"`factory` must be a function of no arguments returning the problem, got {factory!r}")
    if plot is not None and not callable(plot):
        raise InputError(f"`plot` must be a function of the finished sweep, got {plot!r}")
    if on_record is not None and not callable(on_record):
        raise InputError(f"`on_record` must be a function of one record, got {on_record!r}")
    if on_note is not None and not callable(on_note):
        raise InputError(f"`on_note` must be a function of one line of text, got {on_note!r}")
    for name, flag in (("resume", resume), ("force", force), ("progress", progress)):
        if not isinstance(flag, (bool, np.bool_)):
            raise InputError(f"`{name}` must be True or False, got {flag!r}")
    spec, notes = _make_spec(problem, methods, taus, alpha, dt, overrides)
    jobs = check_jobs(jobs)
    parsed = check_scheduler(scheduler)
    columns, more = plan_columns(spec, problem)
    notes += more
    _check_points(problem, spec, columns)
    where = _Where(jobs, scheduler, parsed, factory)
    hooks = _Hooks(progress, on_record, plot, on_note)
    if out is None:
        if resume:
            raise InputError(f"`resume` (--resume) needs an output folder, {OUT}")
        return _run(spec, problem, columns, notes, where, None, hooks)
    if not str(out).strip():
        raise InputError(f"{OUT} must name a folder, got {str(out)!r}")
    folder = ensure_writable_dir(out)
    with FolderLock(folder) as lock:
        if lock.note:
            notes.append(lock.note)
        state, fd = _prepare_folder(folder, spec, problem, resume, force, drawn=plot is not None)
        try:
            private = tuple(x for x in (fd, lock.fd) if x is not None and x >= 0)
            return _run(spec, problem, columns, notes, where, _Files(folder, state, fd, private), hooks)
        finally:
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)


def _check_points(problem: Problem, spec: SweepSpec, columns: Sequence[Column]) -> None:
    """Refuse, before the first point, what a solve of any point would refuse (`ocpstab.pipeline.check_point`).

    Each column (method, scheme, N) is checked once, at its first α: the method and the scheme it
    accepts, the memory cap at N (``OCPSTAB_MEMORY_CAP`` parsed); the control bounds at every α of the
    grid (they may depend on α).  The checks build nothing, so a refused sweep costs no solve.
    """
    overrides = dict(spec.overrides)
    weight = problem.require_control_weight("a phase sweep")
    if problem.has_bounds:
        for alpha in spec.grid.alphas:
            problem.control_bounds(problem.values({**overrides, weight: alpha}))
    values = {**overrides, weight: spec.grid.alphas[0]}
    T = problem.values(values)["T"]
    for col in columns:
        check_point(problem, T / col.N, scheme_of(col.tau), values, method=col.method)


@dataclass(frozen=True)
class _Where:
    """Where the columns run."""

    jobs: int | None
    scheduler: str | None
    parsed: tuple[str, str, int] | None
    factory: ProblemFactory | None


@dataclass(frozen=True)
class _Files:
    """The output folder once checked: the resume file's state, a write handle, handles workers must drop."""

    folder: Path
    state: ResumeState | None
    fd: int | None
    private: tuple[int, ...]


@dataclass(frozen=True)
class _Hooks:
    progress: bool
    on_record: Callable[[dict[str, Any]], None] | None
    plot: Callable[[Sweep], None] | None
    on_note: Callable[[str], None] | None = None

    def notes(self, notes: Sequence[str]) -> None:
        for note in notes:
            if self.on_note is not None:
                self.on_note(note)


def _prepare_folder(
    folder: Path, spec: SweepSpec, problem: Problem, resume: bool, force: bool, drawn: bool = True
) -> tuple[ResumeState | None, int | None]:
    """Check the folder's files before any work; returns the validated resume state and a write handle.

    Every output the run will write (phase.csv, phase.json, and phase.png when `drawn`) is checked as
    `ocpstab._io.check_output` checks a file (not a folder, not read-only, ...), so that a file that
    cannot be written is found before the first point, not after the work.  Nothing is changed here:
    a refused file stays as it is.
    """
    path = folder / RESUME_FILE
    for name in OUTPUTS:
        if (folder / name).is_dir():
            raise InputError(f"cannot write {str(folder / name)!r}: it is a folder")
    for name in OUTPUTS if drawn else tuple(n for n in OUTPUTS if n != "phase.png"):
        check_output(folder / name)
    state = None
    if check_resume_path(path):
        size = path.stat().st_size
        if size and not resume:
            raise InputError(
                f"{str(path)!r} holds a sweep already: pass resume=True (--resume) to continue it, "
                "or choose another folder"
            )
        state = read_resume(path, spec, problem) if size else ResumeState([], 0, 0, False, ())
        try:
            fd = os.open(path, os.O_WRONLY | getattr(os, "O_CLOEXEC", 0))  # opening changes nothing
        except OSError as exc:
            raise InputError(f"cannot write the resume file {str(path)!r}: {exc.strerror or exc}") from None
    else:
        fd = None
    if state is None or state.size == 0:
        left = [name for name in OUTPUTS if (folder / name).exists()]
        if left and not force:
            raise InputError(
                f"{OUT} {str(folder)!r} holds {', '.join(left)} of another run but no {RESUME_FILE}: "
                "pass force=True (--force) to overwrite them, or choose another folder"
            )
    return state, fd


def _run(
    spec: SweepSpec,
    problem: Problem,
    columns: list[Column],
    notes: list[str],
    where: _Where,
    files: _Files | None,
    hooks: _Hooks,
) -> Sweep:
    state = files.state if files is not None else None
    folder = files.folder if files is not None else None
    done = list(state.records) if state is not None else []
    if state is not None:
        notes += state.notes
    finished = {point_key(r) for r in done}
    todo = []
    for col in columns:
        left = tuple(a for a in col.alphas if (col.method, col.tau, col.N, a) not in finished)
        if left:
            todo.append(Column(col.overrides, col.method, col.tau, col.N, col.dt_requested, left))
    workers = effective_jobs(where.jobs, len(todo))
    if where.jobs is not None and where.jobs > workers and where.scheduler is None and todo:
        notes.append(f"jobs = {where.jobs} capped at {workers} (columns of work: {len(todo)}, CPUs: {os.cpu_count()})")

    hooks.notes(notes)  # before the bar and the work
    told = len(notes)
    start = time.perf_counter()
    records = list(done)
    total = sum(len(c.alphas) for c in columns)
    bar = None
    appender = None
    executor = (
        open_executor(
            workers, where.scheduler, where.parsed, problem, where.factory, files.private if files is not None else ()
        )
        if todo
        else contextlib.nullcontext()
    )
    try:
        with executor as ex:
            # connected (or the pool made) before anything is written: an unreachable scheduler leaves no file
            if files is not None:
                appender = Appender.prepare(files.folder / RESUME_FILE, files.fd, state, spec)
            if hooks.progress:
                from tqdm.auto import tqdm  # the notebook widget in a notebook, the text bar on a terminal

                bar = tqdm(total=total, initial=len(done), unit="pt", desc="sweep", dynamic_ncols=True)
            for batch in ex.run(todo) if ex is not None else ():
                for rec in batch:
                    if appender is not None:
                        appender.write(rec)
                    records.append(rec)
                    if hooks.on_record is not None:
                        hooks.on_record(rec)
                if appender is not None:
                    appender.sync_every(SYNC_PERIOD)
                if bar is not None:
                    bar.update(len(batch))
    finally:
        if appender is not None:
            appender.close()
        if bar is not None:
            bar.close()
    records.sort(key=point_order)
    sweep = Sweep(spec, tuple(records), tuple(notes), time.perf_counter() - start, folder)
    if folder is not None or hooks.plot is not None:
        sweep = with_theory(sweep, problem)
    hooks.notes(sweep.notes[told:])
    if folder is not None:
        write_outputs(sweep)
    if hooks.plot is not None:
        hooks.plot(sweep)
    return sweep
