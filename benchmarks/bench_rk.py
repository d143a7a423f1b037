"""Runge–Kutta schemes with s = 2 stages at scale: build and solve against scipy / a hand-written nlpsol (not a test).

Run: ``PYTHONPATH=. python benchmarks/bench_rk.py [--max-n 100000] [--repeat 3] [--schemes gauss2,radau2]``

For the jellyfish (α = 1e-2, T = 10) with each two-stage scheme and N = 1e3 … 1e5 steps, in the same run:

- indirect build: ``ocpstab.transcribe_indirect(problem, N, scheme=...)`` from an empty cache
  (`ocpstab.methods._cache.clear`), in µs per step and stage;
- indirect solve: the best of ``--repeat`` ``ocpstab.solve`` calls (``Result.solve_s``, the rootfinder
  call only) against ``scipy.sparse.linalg.spsolve`` of the same linear system, assembled here with
  numpy from the per-step Jacobian of the s-stage step's Euler–Lagrange Function (taken once, at zero:
  the problem is linear-quadratic) and the boundary rows; the nodal states of the two are compared;
- direct build: ``ocpstab.transcribe_direct(problem, N, scheme=...)`` from an empty cache, µs per step
  and stage;
- direct solve: ``ocpstab.solve(..., method="direct")`` against the same collocation NLP written by hand
  in SX (stage states X, stage controls U and nodes v interleaved per step as ocpstab orders them, the
  same symbolic parameters P = [Δt, vec A, b, vec Ā, p], the same Ipopt options), given to
  ``casadi.nlpsol`` as it is; the nodal states are compared.

Targets (N = 1e5, s = 2): build ≤ 10 µs per step and stage (both methods); indirect solve ≤ 2 × spsolve;
direct solve ≤ 1.5 × the hand-written nlpsol.
"""

from __future__ import annotations

import argparse
import time

import casadi as ca
import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

import ocpstab
from ocpstab._step import parameter_vector, step_for
from ocpstab.methods import _cache
from ocpstab.methods._ipopt import DEFAULT_IPOPT_OPTIONS
from ocpstab.models import jellyfish
from ocpstab.scheme import as_scheme

#: Targets checked in the printed verdicts.
BUILD_US_PER_STEP_STAGE = 10.0
INDIRECT_RATIO = 2.0
DIRECT_RATIO = 1.5


def assemble(problem, N, dt, scheme, values):
    """A w = b of the s-stage Euler–Lagrange equations, assembled with numpy from one step's Jacobian.

    The unknowns are ocpstab's interleaved w = [z_0, local_1, z_1, …, local_N, z_N], z = (x, λ),
    local = [X_1 … X_s, Λ_1 … Λ_s, U_1 … U_s]; the rows are [x_0 − x0(p); r_1; …; r_N; λ_N − ∇φ(x_N)].
    """
    nx = problem.nx
    step = step_for(scheme)
    layout = step.indirect_layout(problem, N)
    nz, nc, n = layout.n_node, layout.n_block, layout.size
    P = parameter_vector(problem, dt, scheme, values)
    p = P[P.size - problem.p.numel() :]
    win = ca.SX.sym("window", layout.n_window)
    r = step.functions(problem).euler_lagrange(win, P)
    Jw, r0 = (np.array(v) for v in ca.Function("b", [win], [ca.jacobian(r, win), r])(np.zeros(layout.n_window)))
    zN = ca.SX.sym("zN", nz)
    term = zN[nx:] - problem.functions["dphi"](zN[:nx], p)
    Jt, t0 = (np.array(v) for v in ca.Function("t", [zN], [ca.jacobian(term, zN), term])(np.zeros(nz)))
    ii, jj = np.nonzero(Jw)
    k = np.arange(N)[:, None]
    ti, tj = np.nonzero(Jt)
    rows = np.concatenate([np.arange(nx), (nx + k * nc + ii).ravel(), n - nx + ti])
    cols = np.concatenate([np.arange(nx), (layout.window_offsets()[:, None] + jj).ravel(), n - nz + tj])
    vals = np.concatenate([np.ones(nx), np.tile(Jw[ii, jj], N), Jt[ti, tj]])
    A = sp.csc_matrix((vals, (rows, cols)), shape=(n, n))
    x0 = np.asarray(problem.functions["x0"](p)).ravel()
    b = np.concatenate([x0, np.tile(-r0.ravel(), N), -t0.ravel()])
    return A, b, layout


def hand_nlp(N: int, s: int) -> ca.Function:
    """The jellyfish's s-stage collocation NLP by hand in SX, unknowns [v_0, X_1, U_1, v_1, …] as ocpstab's."""
    w = ca.SX.sym("w", 1 + N * (2 * s + 1))
    blocks = ca.reshape(w[1:], 2 * s + 1, N)
    X, U, v = blocks[:s, :], blocks[s : 2 * s, :], blocks[2 * s, :]
    vprev = ca.horzcat(w[0], v[:, :-1])
    dt = ca.SX.sym("dt")
    A, b, Abar = ca.SX.sym("A", s * s), ca.SX.sym("b", s), ca.SX.sym("Abar", s * s)
    m, bb, a, vo, vt, alpha, T = (ca.SX.sym(n) for n in ("m", "b", "a", "vo", "vt", "alpha", "T"))
    F = -bb / m * X + U / m - a  # (s, N) stage derivatives
    Am = ca.reshape(A, s, s).T  # A row by row
    G = X - ca.repmat(vprev, s, 1) - dt * ca.mtimes(Am, F)
    g = v - vprev - dt * ca.mtimes(b.T, F)
    Lst = 0.5 * (X - vt) ** 2 + 0.5 * alpha * U**2
    J = dt * ca.sum2(ca.mtimes(b.T, Lst))
    cons = ca.vertcat(w[0] - vo, ca.vec(ca.vertcat(G, g)))
    P = ca.vertcat(dt, A, b, Abar, m, bb, a, vo, vt, alpha, T)
    opts = {"ipopt": dict(DEFAULT_IPOPT_OPTIONS), "print_time": False}
    return ca.nlpsol("hand", "ipopt", {"x": w, "p": P, "f": J, "g": cons}, opts)


def best(fn, reps):
    out, times = None, []
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def build_seconds(transcribe, problem, N, scheme, repeat) -> float:
    """Best of `repeat` builds of ``transcribe(problem, N, scheme=scheme)``, each from an empty cache."""
    seconds = []
    for _ in range(repeat):
        _cache.clear()
        t0 = time.perf_counter()
        transcribe(problem, N, scheme=scheme)
        seconds.append(time.perf_counter() - t0)
    return min(seconds)


def indirect_case(problem, N, dt, scheme, values, reps):
    """(best solve seconds, spsolve seconds, max |x - x_spsolve|) of the indirect method."""
    rs = [ocpstab.solve(problem, dt, scheme, values) for _ in range(reps)]
    assert all(r.success for r in rs), rs[-1].message
    Am, bv, layout = assemble(problem, N, dt, scheme, values)
    spt, wsp = best(lambda: spsolve(Am, bv), reps)
    nodes, _ = layout.unpack(wsp)
    return min(r.solve_s for r in rs), spt, float(np.abs(nodes[:, : problem.nx] - rs[-1].x).max())


def direct_case(problem, N, dt, scheme, values, reps):
    """(best solve seconds, hand-written nlpsol seconds, max |x - x_hand|) of the direct method."""
    ds = [ocpstab.solve(problem, dt, scheme, values, method="direct") for _ in range(reps)]
    assert all(d.success for d in ds), ds[-1].message
    s = scheme.stages
    hand = hand_nlp(N, s)
    P = parameter_vector(problem, dt, scheme, values)
    hst, sol = best(lambda: hand(x0=0, p=P, lbg=0, ubg=0), reps)
    assert hand.stats()["success"]
    wh = np.asarray(sol["x"]).ravel()
    vh = np.concatenate([wh[:1], wh[1:].reshape(N, 2 * s + 1)[:, -1]])
    return min(d.solve_s for d in ds), hst, float(np.abs(vh - ds[-1].x[:, 0]).max())


#: method -> (transcription, case, name of the baseline, its target ratio)
CASES = {
    "indirect": (ocpstab.transcribe_indirect, indirect_case, "spsolve", INDIRECT_RATIO),
    "direct": (ocpstab.transcribe_direct, direct_case, "hand nlpsol", DIRECT_RATIO),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-n", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--schemes", default="gauss2,radau2,trapezoidal")
    args = ap.parse_args()
    problem = jellyfish()
    values = problem.values({"alpha": 1e-2})
    print(f"jellyfish, alpha = 1e-2, T = {values['T']:g}; best of {args.repeat}; Ipopt {DEFAULT_IPOPT_OPTIONS}")
    print(
        f"{'scheme':>12} {'N':>7} {'method':>8} {'build s':>8} {'us/st.s':>8} {'solve s':>8} "
        f"{'base s':>8} {'ratio':>6} {'max|dx|':>8}"
    )
    verdicts = []
    for name in args.schemes.split(","):
        scheme = as_scheme(name)
        for N in (1_000, 10_000, 100_000):
            if N > args.max_n:
                break
            dt = values["T"] / N
            reps = args.repeat if N >= 10_000 else 5 * args.repeat
            for method, (transcribe, case, baseline, target) in CASES.items():
                build = build_seconds(transcribe, problem, N, scheme, args.repeat)
                solve, base, dx = case(problem, N, dt, scheme, values, reps)
                us = build / (N * scheme.stages) * 1e6
                print(
                    f"{scheme.name:>12} {N:>7} {method:>8} {build:>8.3f} {us:>8.2f} {solve:>8.4f} {base:>8.4f} "
                    f"{solve / base:>6.2f} {dx:>8.1e}",
                    flush=True,
                )
                if N == 100_000:
                    verdicts.append(
                        f"{scheme.name} {method} build at N = 1e5: {us:.1f} us/step/stage "
                        f"(<= {BUILD_US_PER_STEP_STAGE:g})"
                    )
                if N >= 10_000:
                    verdicts.append(
                        f"{scheme.name} {method} solve/{baseline} at N = {N:.0e}: {solve / base:.2f}x (<= {target:g})"
                    )
                _cache.clear()
    for v in verdicts:
        print(v)


if __name__ == "__main__":
    main()
