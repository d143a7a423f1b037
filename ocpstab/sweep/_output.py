"""Output files of a sweep: phase.csv and phase.json (atomically), the theory curves, table comparison."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from .._io import write_json, write_text
from ..errors import InputError
from ..methods import method_for
from ..methods._interrupt import is_interrupt
from ..problem import Problem
from ..stability import theoretical_onset
from ._spec import FIELDS, SweepSpec, scheme_of

__all__ = ["OUTPUTS", "records_equal", "theory_curves", "to_csv", "write_outputs"]

#: The files a sweep leaves in its folder besides phase.jsonl (phase.png when a `plot` writes it).
OUTPUTS = ("phase.csv", "phase.json", "phase.png")


def to_csv(records: Sequence[Mapping[str, Any]]) -> str:
    """The records as CSV text with the columns `FIELDS`."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(FIELDS), lineterminator="\n")
    writer.writeheader()
    for rec in records:
        writer.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in rec.items() if k in FIELDS})
    return buf.getvalue()


def theory_curves(
    spec: SweepSpec, problem: Problem, n: int = 24, missing: list[str] | None = None
) -> list[dict[str, Any]]:
    """Theoretical onset α(Δt) per method and τ, on a Δt grid of `n` points (linear-quadratic models).

    A node-control scheme whose theory does not apply to the model is left out, and said in `missing`.
    """
    missing = [] if missing is None else missing
    values = problem.values(dict(spec.overrides))
    dts = np.geomspace(min(spec.grid.dts), max(spec.grid.dts), n)
    lo, hi = min(spec.grid.alphas) / 10, max(spec.grid.alphas) * 10
    curves = []
    for method in spec.methods:
        for tau in spec.taus:
            scheme = method_for(method).pairing(scheme_of(tau))
            try:
                onsets = [
                    theoretical_onset(
                        problem, float(d), scheme, values, alpha_range=(lo, hi), scan_factor=10**0.5, rtol=1e-4
                    ).alpha
                    for d in dts
                ]
            except InputError as exc:  # a scheme without theory here (node controls on turning dynamics)
                if not scheme.node_controls:
                    raise
                missing.append(f"no theory curve for {method} {tau}: {exc}")
                continue
            curves.append({"method": method, "tau": tau, "dt": dts.tolist(), "alpha": onsets})
    return curves


def with_theory(sweep: Any, problem: Problem) -> Any:
    """The sweep with its theory curves (linear-quadratic models); a failure is a note, not an error."""
    if not problem.is_linear_quadratic:
        return sweep
    missing: list[str] = []
    try:
        curves = theory_curves(sweep.spec, problem, missing=missing)
    except Exception as exc:  # theory is an overlay; the table stands without it
        if is_interrupt(exc):  # but a Ctrl-C inside it ends the run
            raise KeyboardInterrupt from None
        note = f"theory curves unavailable: {type(exc).__name__}: {exc}"
        return replace(sweep, notes=(*sweep.notes, note), theory=())
    return replace(sweep, notes=(*sweep.notes, *missing), theory=tuple(curves))


def write_outputs(sweep: Any) -> None:
    """phase.csv and phase.json in the sweep's folder, each written atomically."""
    folder = sweep.folder
    assert folder is not None
    write_text(folder / "phase.csv", to_csv(sweep.records))
    payload = {
        "spec": sweep.spec.to_json(),
        "notes": list(sweep.notes),
        "seconds": sweep.seconds,
        "theory": list(sweep.theory),
        "records": list(sweep.records),
    }
    write_json(folder / "phase.json", payload)


def _comparable(v: Any) -> Any:
    return None if isinstance(v, float) and not math.isfinite(v) else v


def records_equal(a: Sequence[Mapping[str, Any]], b: Sequence[Mapping[str, Any]]) -> bool:
    """Whether two tables agree in every field but the timing (NaN and null count as equal)."""
    strip = [{k: _comparable(v) for k, v in r.items() if k != "seconds"} for r in a]
    other = [{k: _comparable(v) for k, v in r.items() if k != "seconds"} for r in b]
    return json.dumps(strip, sort_keys=True, default=str) == json.dumps(other, sort_keys=True, default=str)
