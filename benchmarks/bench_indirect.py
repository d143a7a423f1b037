"""Benchmark: build and solve of the indirect jellyfish, N = 1e2 … 1e5, against scipy's spsolve (not a test).

Run: ``PYTHONPATH=. python benchmarks/bench_indirect.py [--max-n 100000] [--repeat 3]``

For each N, the jellyfish at τ = ½ (MP), α = 1e-2, T = 10:

- build: ``ocpstab.transcribe_indirect`` from an empty cache (`ocpstab.methods._cache.clear`),
  in seconds and µs per step;
- solve: the best of ``--repeat`` ``ocpstab.solve_indirect`` calls (five times as many below
  N = 1e4; ``Result.solve_s``, the rootfinder call only), in seconds and µs per step;
- baseline, in the same run: the same linear system A w = b assembled here with numpy from the
  per-step Jacobian of ``ocpstab._step.step_functions(problem).euler_lagrange`` (taken once, at
  zero) and solved by ``scipy.sparse.linalg.spsolve`` (best of as many); ``solve/sp`` is the
  ratio of the two solves, ``build/asm`` the ratio of the build to the numpy assembly.  The
  solutions are compared (``max|w-w_sp|``).

Targets: build ≤ 10 µs/step at N = 1e5; solve ≤ 2 × spsolve.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from bench_rk import assemble as assemble_steps
from scipy.sparse.linalg import spsolve

import ocpstab
from ocpstab.methods import _cache
from ocpstab.models import jellyfish

#: Targets checked in the printed verdicts.
BUILD_US_PER_STEP = 10.0
SOLVE_RATIO = 2.0


def assemble(problem, N, dt, scheme, values):
    """The linear system A w = b of the jellyfish's discrete Euler–Lagrange equations, assembled with numpy.

    The unknowns are ocpstab's interleaved w = [z_0, u_1, z_1, …, u_N, z_N], z = (x, λ); the rows
    are [x_0 − x0(p); r_1; …; r_N; λ_N − ∇φ(x_N)]: the per-step Jacobian with respect to the window
    [z_{n−1}, u_n, z_n] and the residual at zero are taken once (the problem is linear), then placed
    blockwise (`bench_rk.assemble`, which serves every step).
    """
    A, b, _ = assemble_steps(problem, N, dt, scheme, values)
    return A, b


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-n", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    problem = jellyfish()
    values = problem.values({"alpha": 1e-2})
    print(f"jellyfish MP, alpha = 1e-2, T = {values['T']:g}; best of {args.repeat}")
    print(
        f"{'N':>7} {'build s':>8} {'us/step':>8} {'asm s':>7} {'build/asm':>9} {'solve s':>8} {'us/step':>8} "
        f"{'spsolve s':>9} {'solve/sp':>8} {'residual':>9} {'max|w-w_sp|':>11}"
    )
    verdicts = []
    for N in (100, 1000, 10_000, 100_000):
        if N > args.max_n:
            break
        dt = values["T"] / N
        builds, solves = [], []
        for _ in range(args.repeat):
            _cache.clear()
            start = time.perf_counter()
            tr = ocpstab.transcribe_indirect(problem, N)
            builds.append(time.perf_counter() - start)
        reps = args.repeat if N >= 10_000 else 5 * args.repeat  # milliseconds each: noisy on a shared machine
        for _ in range(reps):
            r = ocpstab.solve_indirect(problem, dt, ocpstab.MP, values)
            assert r.success, r.message
            solves.append(r.solve_s)
        asms, sps = [], []
        for _ in range(reps):
            t0 = time.perf_counter()
            A, b = assemble(problem, N, dt, ocpstab.MP, values)
            asms.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            w_sp = spsolve(A, b)
            sps.append(time.perf_counter() - t0)
        w = tr.pack(r.x, r.lam, r.u)
        build, solve, asm, spt = min(builds), min(solves), min(asms), min(sps)
        print(
            f"{N:>7} {build:>8.3f} {build / N * 1e6:>8.1f} {asm:>7.3f} {build / asm:>9.2f} {solve:>8.4f} "
            f"{solve / N * 1e6:>8.2f} {spt:>9.4f} {solve / spt:>8.2f} {r.residual:>9.1e} "
            f"{np.abs(w - w_sp).max():>11.1e}",
            flush=True,
        )
        if N == 100_000:
            verdicts.append(f"build at N = 1e5: {build / N * 1e6:.1f} us/step (target <= {BUILD_US_PER_STEP:g})")
        if N >= 10_000:
            verdicts.append(f"solve/spsolve at N = {N:.0e}: {solve / spt:.2f}x (target <= {SOLVE_RATIO:g}x)")
    _cache.clear()
    for v in verdicts:
        print(v)


if __name__ == "__main__":
    main()
