"""An (α, Δt) sweep of the jellyfish on a process pool and on a local Dask cluster.

Runs the phase diagram of indirect and direct MP and iE over a small grid (6 α × 2 Δt,
48 points) twice: on a process pool of 2 workers, through the command line
(``ocpstab phase ... --jobs 2``), and on a local Dask cluster, through the Python API
(``ocpstab.sweep.run_sweep(..., scheduler=ADDRESS)``).  Prints the wall time of each,
the observed classes per method and τ (direct iE never oscillates; indirect iE
oscillates, then loses the dichotomy as α falls), whether the two tables are the same
(every field but the timing), and saves each run's ``phase.png`` (Fig. 3 of the paper
for this grid).

Needs ``dask.distributed`` (the ``[dask]`` extra) for the second half; without it that
half is skipped with a message.

Run: ``python examples/sweep.py [OUTPUT_DIR]``.
"""

from __future__ import annotations

import functools
import importlib.util
import json
import time
from collections import Counter

from _shared import output_dir

from ocpstab.cli import main as ocpstab_main
from ocpstab.models import load_model
from ocpstab.plots import plot_phase
from ocpstab.sweep import records_equal, run_sweep

ALPHA, DT = (1e-4, 1e-1, 6), (0.1, 0.2, 2)
METHODS, TAUS = ("indirect", "direct"), (0.5, 0.0)


def as_range(r: tuple[float, float, int]) -> str:
    return ":".join(map(str, r))


def main() -> None:
    out = output_dir()
    pool_dir = out / "sweep_pool"
    command = [
        "phase", "jellyfish", "--method", ",".join(METHODS), "--tau", ",".join(map(str, TAUS)),
        "--alpha", as_range(ALPHA), "--dt", as_range(DT), "--out", str(pool_dir), "--jobs", "2", "--no-progress",
        "--force",
    ]  # fmt: skip
    if (pool_dir / "phase.jsonl").exists():  # a rerun into the same folder starts afresh
        (pool_dir / "phase.jsonl").unlink()
    print("$ ocpstab " + " ".join(command))
    start = time.perf_counter()
    status = ocpstab_main(command)
    if status != 0:
        raise SystemExit(f"ocpstab phase ended with status {status}")
    seconds = time.perf_counter() - start
    pool = json.loads((pool_dir / "phase.json").read_text())["records"]
    print(
        f"process pool (2 workers): {len(pool)} points in {seconds:.1f} s wall (start-up, theory and figure included)"
    )
    classes = Counter((r["method"], r["tau"], r["observed_class"]) for r in pool)
    for (method, tau, cls), n in sorted(classes.items()):
        print(f"  {method:8s} tau={tau:g}: {n:2d} points {cls}")
    print(f"figure: {pool_dir / 'phase.png'}")

    if importlib.util.find_spec("distributed") is None:
        print("dask.distributed not installed (pip install 'ocpstab[dask]'): Dask half skipped")
        return
    from distributed import LocalCluster

    dask_dir = out / "sweep_dask"
    if (dask_dir / "phase.jsonl").exists():
        (dask_dir / "phase.jsonl").unlink()
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        start = time.perf_counter()
        address = cluster.scheduler_address
        sweep = run_sweep(
            load_model("jellyfish"), methods=METHODS, taus=TAUS, alpha=ALPHA, dt=DT, out=dask_dir, scheduler=address,
            factory=functools.partial(load_model, "jellyfish"), force=True,
        )  # fmt: skip
        seconds = time.perf_counter() - start
        # the workers leave before the scheduler closes: a worker's heartbeat to a closed scheduler is logged
        # as an error with its traceback on a busy machine
        cluster.scale(0)
        deadline = time.monotonic() + 30
        while cluster.workers and time.monotonic() < deadline:
            time.sleep(0.05)
    same = records_equal(sweep.records, pool)
    print(
        f"local Dask cluster (2 workers at {address}): {len(sweep.records)} points in {seconds:.1f} s; "
        f"same table as the process pool: {same}"
    )
    if not same:
        raise SystemExit("the Dask and process-pool tables differ")
    fig = plot_phase(sweep.records, sweep.theory, title="jellyfish: phase diagram (α, Δt)")
    fig.savefig(dask_dir / "phase.png", dpi=130)
    print(f"figure: {dask_dir / 'phase.png'}")


if __name__ == "__main__":
    main()
