"""A heat-equation phase sweep on a Dask LocalCluster (2 worker processes) gives the serial sweep's table.

Dask is in the ``test`` extra (pyproject.toml), which CI installs (.ci/run), so this runs in CI; it skips,
saying why, only where ``distributed`` is not installed.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from ocpstab.models import load_model
from ocpstab.models.heat import indirect_ie_max_dt
from ocpstab.sweep import records_equal, run_sweep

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


def test_dask_local_cluster_gives_the_serial_table(serial, tmp_path):
    distributed = pytest.importorskip("distributed", reason="the optional extra ocpstab[dask] is not installed")
    factory = functools.partial(load_model, MODEL)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        sweep = run_sweep(load_model(MODEL), **GRID, out=tmp_path, scheduler=cluster.scheduler_address, factory=factory)
    assert len(sweep.records) == len(serial.records)
    assert records_equal(sweep.records, serial.records)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["phase.csv", "phase.json", "phase.jsonl"]
    assert np.all(np.isfinite([r["spectral_radius"] for r in sweep.records]))
