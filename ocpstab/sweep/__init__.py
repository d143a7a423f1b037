"""Sweeps over an (α, Δt) grid: parallel, distributable, resumable.

A sweep is cut into *columns*: one (method, τ, N) with all its α values.  A column
reuses one build (the transcriptions are cached per N in each worker process) and
warm-starts each α from its neighbour, walking α downwards.  Columns run on a process
pool (default), serially (``jobs=1``) or on a Dask distributed cluster (``scheduler=``).

The sweep takes a `Problem`; it does not look models up by name.  Forked pool workers
inherit the problem; a Dask cluster (and a platform without fork) rebuilds it from a
picklable `factory`.  Pool workers die with the sweep's process, however it ends.

Every finished point is appended to ``<out>/phase.jsonl`` as soon as its column
returns, one JSON object per line after a header line holding the sweep's spec, so a
killed sweep resumes (``resume=True``) without recomputing or losing any point.  On
resume every line is validated against the spec; a file that does not pass is refused
naming the line and left byte for byte as it was, and only a torn last line (a prefix
of a line the sweep writes) is dropped (see `ocpstab.sweep._store` for the format and
the rule).  The folder is locked for the run, so a second run on it is refused.  At the
end ``phase.csv`` and ``phase.json`` are written atomically, then the caller's `plot`
(the command line writes ``phase.png``).

Modules: ``_spec`` (grid, spec, columns), ``_point`` (per-point analysis and the one
solve call), ``_executors`` (serial, pool, Dask), ``_store`` (lock and resume file),
``_output`` (CSV, JSON, theory curves), ``_run`` (`run_sweep`).
"""

from __future__ import annotations

from ._output import records_equal as records_equal
from ._output import theory_curves as theory_curves
from ._output import to_csv as to_csv
from ._output import write_outputs as write_outputs
from ._point import classify as classify
from ._run import run_sweep as run_sweep
from ._spec import FIELDS as FIELDS
from ._spec import MAX_AXIS as MAX_AXIS
from ._spec import MAX_POINTS as MAX_POINTS
from ._spec import METHODS as METHODS
from ._spec import Grid as Grid
from ._spec import SweepSpec as SweepSpec
from ._spec import parse_range as parse_range
from ._sweep import Sweep as Sweep

__all__ = [
    "FIELDS",
    "Grid",
    "Sweep",
    "SweepSpec",
    "parse_range",
    "records_equal",
    "run_sweep",
    "theory_curves",
    "to_csv",
]
