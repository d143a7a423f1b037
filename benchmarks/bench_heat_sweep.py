"""Benchmark: a heat-equation phase sweep on 1 and 2 workers, process pool and Dask LocalCluster (not a test).

Run: ``PYTHONPATH=. python benchmarks/bench_heat_sweep.py [--nx 50] [--alphas 8] [--dts 4] [--repeat 3]
[--blas default,1]``

The sweep is the (α, Δt) sweep of the heat section of ``ocpstab reproduce`` (``ocpstab.paper.heat``), larger:
``heat:nx=NX``, indirect MP and iE, α log-spaced on [1e-10, 1e-2] (``--alphas`` points), Δt on [8e-5, 5e-4]
(``--dts`` points), T = 3e-3 (so N = 6 … 38), given as a Problem with a picklable factory.  Each
configuration runs in a fresh subprocess (fresh caches; the BLAS threads are fixed when numpy is imported):

- ``serial``: ``run_sweep(jobs=1)``, in the process: the baseline;
- ``pool 2``: ``run_sweep(jobs=2)``, two forked worker processes;
- ``dask 2``: a ``distributed.LocalCluster`` of 2 worker processes, 1 thread each, ``run_sweep(scheduler=...)``
  (the time of the sweep; the cluster's start is printed apart).

and each under two BLAS settings (``--blas``): ``default`` (OpenBLAS's own thread count, the CPU count) and
``1`` (``OPENBLAS_NUM_THREADS=OMP_NUM_THREADS=MKL_NUM_THREADS=1`` in the child).  Dask's nanny sets those
variables to 1 in its workers whatever the parent has (``distributed.nanny.pre-spawn-environ``).  Every
configuration's table is compared with the serial one of the same BLAS setting (``records_equal``: every
field but the timing).  The figure is the wall time, best of ``--repeat``; the ratio is serial / it (> 1:
faster than one process).  The grid's points each do 100 × 100 dense linear algebra (the dichotomy check of
the solve and the transfer matrix of the point), unlike the jellyfish sweep of bench_sweep.py.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CONFIGS = ("serial", "pool 2", "dask 2")
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def _grid(args: argparse.Namespace) -> dict:
    return {
        "methods": ("indirect",),
        "taus": (0.5, 0.0),
        "alpha": (1e-10, 1e-2, args.alphas),
        "dt": (8e-5, 5e-4, args.dts),
        "overrides": {"T": 3e-3},
    }


def child(config: str, args: argparse.Namespace) -> None:
    """Run one configuration and print one JSON line: seconds of the sweep (and of the cluster's start)."""
    import functools

    from ocpstab.models import load_model
    from ocpstab.sweep import run_sweep

    name = f"heat:nx={args.nx}"
    problem, factory = load_model(name), functools.partial(load_model, name)
    out = Path(args.out)
    start_s = 0.0
    if config == "dask 2":
        import distributed

        t0 = time.perf_counter()
        with distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster:
            start_s = time.perf_counter() - t0
            t0 = time.perf_counter()
            sweep = run_sweep(problem, **_grid(args), factory=factory, scheduler=cluster.scheduler_address, out=out)
            wall = time.perf_counter() - t0
    else:
        t0 = time.perf_counter()
        sweep = run_sweep(problem, **_grid(args), factory=factory, jobs=1 if config == "serial" else 2, out=out)
        wall = time.perf_counter() - t0
    failed = sum(r["observed_class"] == "failed" for r in sweep.records)
    print(json.dumps({"wall": wall, "start": start_s, "points": len(sweep.records), "failed": failed}))


def run(config: str, blas: str, args: argparse.Namespace, out: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARIABLES}
    if blas != "default":
        env.update({k: blas for k in THREAD_VARIABLES})
    cmd = [sys.executable, __file__, "--child", config, "--out", str(out), "--nx", str(args.nx)]
    cmd += ["--alphas", str(args.alphas), "--dts", str(args.dts)]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise SystemExit(f"{config} (BLAS {blas}) failed:\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def difference(a: list[dict], b: list[dict]) -> str:
    """What differs between two tables of the same grid: the classes and statuses, and the numbers (relative)."""
    key = ("method", "tau", "alpha", "dt")
    other = {tuple(r[k] for k in key): r for r in b}
    classes, worst = 0, 0.0
    for r in a:
        s = other[tuple(r[k] for k in key)]
        classes += any(r[k] != s[k] for k in ("status", "observed_class", "theory_class", "success"))
        for k in ("oscillation_index", "spectral_radius"):
            x, y = float(r[k]), float(s[k])
            if x != y and x == x and y == y:
                worst = max(worst, abs(x - y) / max(abs(x), abs(y)))
    return f"{classes} points differ in class or status; numbers differ by {worst:.1e} relative at most"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nx", type=int, default=50)
    ap.add_argument("--alphas", type=int, default=8, help="α points on [1e-10, 1e-2]")
    ap.add_argument("--dts", type=int, default=4, help="Δt points on [8e-5, 5e-4]")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--blas", default="default,1", help="BLAS thread settings: default and/or a count")
    ap.add_argument("--child", choices=CONFIGS, help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.child, args)
        return
    from ocpstab.sweep import records_equal

    try:
        import distributed  # noqa: F401

        configs = CONFIGS
    except ImportError:
        print("distributed is not installed (pip install 'ocpstab[dask]'): the Dask configuration is skipped")
        configs = CONFIGS[:2]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"heat:nx={args.nx}, indirect MP + iE, {args.alphas} α × {args.dts} Δt; load average {load:.2f}")
    with tempfile.TemporaryDirectory() as tmp:
        for blas in args.blas.split(","):
            best, tables = {}, {}
            for rep in range(args.repeat):
                for config in configs:  # interleaved, so that every configuration sees the same load
                    out = Path(tmp) / f"{blas}-{config.replace(' ', '')}-{rep}"
                    got = run(config, blas, args, out)
                    if config not in best or got["wall"] < best[config]["wall"]:
                        best[config] = got
                    tables[config] = json.loads((out / "phase.json").read_text())["records"]
            base = best["serial"]["wall"]
            print(f"\nBLAS threads: {blas}  ({best['serial']['points']} points, best of {args.repeat})")
            for config in configs:
                b = best[config]
                same = records_equal(tables[config], tables["serial"])
                same = "True" if same else f"False ({difference(tables[config], tables['serial'])})"
                extra = f", cluster start {b['start']:.2f} s" if config.startswith("dask") else ""
                print(
                    f"  {config:7s} {b['wall']:7.2f} s   serial / this = {base / b['wall']:5.2f}x   "
                    f"failed {b['failed']}   table = serial's: {same}{extra}"
                )


if __name__ == "__main__":
    main()
