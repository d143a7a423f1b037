"""A heat-equation phase sweep on a Dask LocalCluster (2 worker processes) gives the serial sweep's table.

Dask is in the ``test`` extra (pyproject.toml), which CI installs (.ci/run), so this runs in CI; it skips,
saying why, only where ``distributed`` is not installed.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ocpstab.models import load_model
from ocpstab.models.heat import indirect_ie_max_dt
from ocpstab.sweep import records_equal, run_sweep

ROOT = Path(__file__).resolve().parents[1]
MODEL = "heat:nx=8"
#: 3 × 3 (α, Δt) grid × {indirect, direct} × {MP, iE}; Δt from 1/3 to 3 times indirect iE's bound 2/γ_nx.
GRID = {
    "methods": ("indirect", "direct"),
    "taus": (0.5, 0.0),
    "alpha": (1e-6, 1e-2, 3),
    "dt": (2e-3, 2e-2, 3),
    "overrides": {"T": 0.1},
}


@pytest.fixture(scope="module")
def serial():
    return run_sweep(load_model(MODEL), **GRID, jobs=1)


def test_the_grid_straddles_the_ie_bound(serial):
    bound = indirect_ie_max_dt(1e-2, 8)
    assert min(serial.spec.grid.dts) < bound < max(serial.spec.grid.dts)
    ie = [r for r in serial.records if r["method"] == "indirect" and r["tau"] == 0.0 and r["alpha"] == 1e-2]
    assert {r["status"] for r in ie} == {"success", "dichotomy_lost"}
    assert all((r["status"] == "dichotomy_lost") == (r["dt"] > bound) for r in ie)
    assert len(serial.records) == 36


#: The Dask run, in its own interpreter: a cluster leaves multiprocessing's resource tracker running as a child
#: of the process that started it until that process exits, which other tests (that count a test process's
#: children after stopping a pool) must not see.
DASK_RUN = """
import functools, json, sys
import distributed
from ocpstab.models import load_model
from ocpstab.sweep import run_sweep
grid = json.loads(sys.argv[1])
if __name__ == "__main__":
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as c:
        run_sweep(load_model(sys.argv[2]), **grid, out=sys.argv[3], scheduler=c.scheduler_address,
                  factory=functools.partial(load_model, sys.argv[2]))
"""


def test_dask_local_cluster_gives_the_serial_table(serial, tmp_path):
    pytest.importorskip("distributed", reason="the optional extra ocpstab[dask] is not installed")
    script = tmp_path / "dask_run.py"
    script.write_text(DASK_RUN)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, str(script), json.dumps(GRID), MODEL, str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    records = json.loads((out / "phase.json").read_text())["records"]
    assert len(records) == len(serial.records)
    assert records_equal(records, serial.records)
    assert sorted(p.name for p in out.iterdir()) == ["phase.csv", "phase.json", "phase.jsonl"]
    assert np.all(np.isfinite([r["spectral_radius"] for r in records]))
