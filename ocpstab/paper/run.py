"""`reproduce`: every stage of the paper reproduction, built aside and installed as one set."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ocpstab import InputError
from ocpstab._io import write_text

from . import bounds, endpoints, figures, findings, heat, pendulum_report, rk
from .output import Staging
from .plan import FULL, QUICK
from .report import report

__all__ = ["STAGES", "STEMS", "reproduce"]

#: The number of stages of a run (each reported to `reproduce`'s `started` and `progress`).
STAGES = 11

Progress = Callable[[str], None]

#: The stems of the files a run writes (each as .png/.pdf with .json or .csv), and REPORT.md and MANIFEST.json.
STEMS = (
    "fig1_spectrum",
    "fig2_velocity",
    "fig3_phase",
    "fig4_pendulum",
    "fig4_onset",
    "fig5_bounds",
    "fig5_phase_bounded",
    "rk_phase",
    "heat_ringing",
    "heat_phase",
    "REPORT",
    "MANIFEST",
)


def reproduce(
    out: str | Path = "ocpstab-results",
    progress: Progress | None = None,
    *,
    jobs: int | None = None,
    bars: bool = False,
    quick: bool = False,
    started: Callable[[str, int, int], None] | None = None,
) -> Path:
    """Regenerate the paper's figures, data and REPORT.md into `out`.

    The files are built in a staging folder beside `out` and installed at the end as
    one set with a MANIFEST.json (see [ocpstab.paper.output][]): an interrupted run
    leaves the previous set in `out` as it was, and the next run removes what the
    interrupted one left.  Files in `out` that a run does not make are left alone.

    Parameters
    ----------
    out : path
        Output folder; created if needed and checked for writing before any work.
    progress : callable, optional
        Called with a line of text after each stage.
    jobs : int, optional
        Worker processes for the phase sweep (default: the CPU count; 1 in the quick run).
    bars : bool
        Show a tqdm bar during the sweep.
    quick : bool
        The same stages and files on coarse grids ([QUICK][ocpstab.paper.plan.QUICK]),
        in a few seconds: for tests and the documentation's figures.
    started : callable, optional
        Called as ``started(name, k, n)`` when stage `k` of `n` (from 1) begins, before its work
        (the command line shows it on an overall bar).

    Returns
    -------
    Path
        The output folder.

    Raises
    ------
    InputError
        When `out` cannot be created or written.
    """
    _check_arguments(out, progress, jobs, bars, quick)
    if started is not None and not callable(started):
        raise InputError(f"`started` must be a function (name, k, n), or None, got {started!r}")
    plan = QUICK if quick else FULL
    say = progress or (lambda text: None)
    staging = Staging.create(out, STEMS)
    for note in staging.notes:
        say(note)
    folder = staging.path
    meta = {"ocpstab reproduce run": staging.run_id}
    start = time.perf_counter()
    stages: dict[str, float] = {}

    def stage(name: str, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        if started is not None:
            started(name, len(stages) + 1, STAGES)
        t0 = time.perf_counter()
        value = fn(*args, **kwargs)
        stages[name] = time.perf_counter() - t0
        say(f"{name} ({stages[name]:.1f} s)")
        return value

    try:
        f1 = stage("Fig. 1: spectral radius and eigenvalues", figures.fig1, folder, plan, meta)
        f2 = stage("Fig. 2: optimal velocity against the closed form", figures.fig2, folder, meta)
        f3 = stage("Fig. 3: (alpha, dt) phase diagram", figures.fig3, folder, plan, jobs, bars, meta)
        f4 = stage("Fig. 4: elastic inverted pendulum", pendulum_report.reproduce_fig4, folder, plan, metadata=meta)
        on = stage("onsets: observed against theory", findings.onsets, plan)
        od = stage("convergence orders", findings.orders, plan)
        ie = stage("indirect iE beyond gamma*dt = 2", findings.ie_blow_up)
        fb = stage("Fig. 5: control bounds", bounds.bounds_study, folder, plan, jobs, meta)
        fr = stage("Runge-Kutta schemes: orders, onsets, phase panels", rk.rk_study, folder, plan, jobs, meta)
        fh = stage("heat equation", heat.heat_study, folder, plan, jobs, meta)
        fe = stage("endpoint conditions: fixed final state, free final time", endpoints.endpoint_study, plan)
        total = time.perf_counter() - start
        text = report(
            f1,
            f2,
            f3,
            f4,
            on,
            od,
            ie,
            stages,
            total,
            plan=plan,
            run_id=staging.run_id,
            bounds=fb,
            runge_kutta=fr,
            heat=fh,
            endpoints=fe,
        )
        write_text(folder / "REPORT.md", text)
        staging.write_manifest(plan=plan.name)
        staging.install()
    except BaseException:
        staging.discard()
        raise
    finally:
        staging.close()
    say(f"REPORT.md written to {out} ({total:.1f} s in all)")
    return Path(out)


def _check_arguments(out: object, progress: object, jobs: object, bars: object, quick: object) -> None:
    """Refuse a bad argument of `reproduce` before anything is made."""
    if not isinstance(out, (str, os.PathLike)):
        raise InputError(f"`out` must be a folder name, got {out!r}")
    if progress is not None and not callable(progress):
        raise InputError(f"`progress` must be a function of one line of text, or None, got {progress!r}")
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise InputError(f"`jobs` must be an integer ≥ 1, got {jobs!r}")
    for name, flag in (("bars", bars), ("quick", quick)):
        if not isinstance(flag, bool):
            raise InputError(f"`{name}` must be True or False, got {flag!r}")
