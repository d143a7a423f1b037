"""Benchmark: build and solve of the indirect jellyfish, N = 1e2 … 1e5, against scipy's spsolve.

Run: ``python benchmarks/bench_indirect.py [--max-n 100000] [--repeat 3]``

For each N it prints the build time (µs per step), the solve time (µs per step) and the
ratio of the solve to ``scipy.sparse.linalg.spsolve`` on the same linear system,
assembled here from the per-step Jacobian blocks and measured in the same run.
Targets (issue 2): build ≤ 10 µs/step at N = 1e5; solve ≤ 2× spsolve.
"""

from __future__ import annotations

import argparse
import time

import casadi as ca
import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

import ocpstab
from ocpstab import indirect
from ocpstab.models import jellyfish


def assemble(problem, N, dt, scheme, values):
    """The linear system A w = -g(0) of the jellyfish's discrete Euler-Lagrange equations, assembled blockwise."""
    nx, nu = problem.nx, problem.nu
    step = indirect.step_residual(problem)
    zp, zn, u = ca.SX.sym("zp", 2 * nx), ca.SX.sym("zn", 2 * nx), ca.SX.sym("u", nu)
    pv = problem.parameter_vector(values)
    r = step(zp, zn, u, dt, scheme.tau_x, scheme.tau_lam, pv)
    blocks = ca.Function("b", [zp, zn, u], [ca.jacobian(r, zp), ca.jacobian(r, zn), ca.jacobian(r, u), r])
    Jp, Jn, Ju, r0 = (np.array(v) for v in blocks(np.zeros(2 * nx), np.zeros(2 * nx), np.zeros(nu)))
    nz, nc = 2 * nx, nu + 2 * nx
    n = nz + N * nc
    rows, cols, vals = [], [], []

    def put(block, r0_, c0_):
        ii, jj = np.nonzero(block)
        for k in range(N):  # numpy assembly of the reference system (not CasADi expressions)
            rows.append(ii + r0_ + k * nc)
            cols.append(jj + c0_(k))
            vals.append(block[ii, jj])

    row0 = nx
    put(Jp, row0, lambda k: 0 if k == 0 else nz + (k - 1) * nc + nu)
    put(Jn, row0, lambda k: nz + k * nc + nu)
    put(Ju, row0, lambda k: nz + k * nc)
    # boundary rows: x_0 = vo, lambda_N = 0
    rows += [np.arange(nx), np.arange(n - nx, n)]
    cols += [np.arange(nx), np.arange(n - nx, n)]
    vals += [np.ones(nx), np.ones(nx)]
    A = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n))
    rhs = np.concatenate([[values["vo"]], np.tile(-r0.ravel(), N), [0.0]])
    return A, rhs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-n", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    problem = jellyfish()
    values = problem.values({"alpha": 1e-2})
    print(
        f"{'N':>7} {'build s':>9} {'build us/step':>14} {'solve s':>9} {'solve us/step':>14} "
        f"{'spsolve s':>10} {'ratio':>6} {'residual':>9} {'max|w-w_sp|':>11}"
    )
    for N in (100, 1000, 10_000, 100_000):
        if N > args.max_n:
            break
        T = values["T"]
        dt = T / N
        indirect._CACHE.clear()
        start = time.perf_counter()
        tr = ocpstab.transcribe_indirect(problem, N)
        build = time.perf_counter() - start
        solves = []
        for _ in range(args.repeat):
            r = ocpstab.solve_indirect(problem, dt, ocpstab.MP, values)
            solves.append(r.solve_s)
        A, rhs = assemble(problem, N, dt, ocpstab.MP, values)
        sps = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            w_sp = spsolve(A, rhs)
            sps.append(time.perf_counter() - t0)
        w = tr.pack(r.x, r.lam, r.u)
        solve, spt = min(solves), min(sps)
        print(
            f"{N:>7} {build:>9.3f} {build / N * 1e6:>14.1f} {solve:>9.4f} {solve / N * 1e6:>14.2f} "
            f"{spt:>10.4f} {solve / spt:>6.2f} {r.residual:>9.1e} {np.abs(w - w_sp).max():>11.1e}"
        )


if __name__ == "__main__":
    main()
