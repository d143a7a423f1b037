"""An (α, Δt) sweep of the jellyfish on a process pool and on a local Dask cluster.

Runs the phase diagram of indirect MP and iE over a small grid twice: on a process
pool of 2 workers (``--jobs 2``) and on a local Dask cluster (``--scheduler ADDRESS``),
through ``ocpstab phase`` (issue 4's command line, whose options and output files
are fixed there), prints the wall time of each and whether the two tables are the
same, and saves each run's ``phase.png`` (Fig. 3 of the paper for this grid).

Needs ``ocpstab.sweep`` (issue 4), and ``dask.distributed`` for the second half;
prints ``skipped: ...`` and exits 0 without them.

Run: ``python examples/sweep.py [OUTPUT_DIR]``.
"""

from __future__ import annotations

import csv
import importlib.util
import time

from _shared import output_dir, require

require("ocpstab.sweep", "issue 4: sweeps and phase diagrams")

from ocpstab.cli import main as ocpstab_main  # noqa: E402

GRID = ["jellyfish", "--method", "indirect", "--tau", "0.5,0", "--alpha", "1e-4:1e-1:6", "--dt", "0.1:0.2:2"]


def run_phase(folder, *extra: str) -> float:
    start = time.perf_counter()
    status = ocpstab_main(["phase", *GRID, "--out", str(folder), *extra])
    if status != 0:
        raise SystemExit(f"ocpstab phase ended with status {status}")
    return time.perf_counter() - start


def table(folder) -> list[dict]:
    with open(folder / "phase.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def main() -> None:
    out = output_dir()
    pool_dir = out / "sweep_pool"
    seconds = run_phase(pool_dir, "--jobs", "2")
    rows = table(pool_dir)
    print(f"process pool (2 workers): {len(rows)} points in {seconds:.1f} s")
    print(f"figure: {pool_dir / 'phase.png'}")
    if importlib.util.find_spec("distributed") is None:
        print("dask.distributed not installed (pip install 'ocpstab[dask]'): Dask half skipped")
        return
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        dask_dir = out / "sweep_dask"
        seconds = run_phase(dask_dir, "--scheduler", cluster.scheduler_address)
    same = table(dask_dir) == rows
    print(
        f"local Dask cluster (2 workers at {cluster.scheduler_address}): {len(rows)} points in {seconds:.1f} s; "
        f"same table as the process pool: {same}"
    )
    print(f"figure: {dask_dir / 'phase.png'}")


if __name__ == "__main__":
    main()
