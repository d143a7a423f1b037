"""Direct transcription: build and solve seconds against a plain hand-written nlpsol (not a test).

For the jellyfish at τ = ½ (MP), α = 1e-2, for N = 1e2 … 1e5 steps, in the same run:

- ocpstab: ``transcribe_direct`` (one SX step Function mapped over N in MX, P = [Δt, τ, p]
  as NLP parameters) and ``solve_direct`` (Ipopt with ocpstab's default options);
- baseline: the same NLP written by hand with vectorised SX expressions (v, u stacked,
  the same Ipopt options, the same symbolic parameters), ``casadi.nlpsol`` directly.

Prints seconds and the ratios ocpstab / baseline.  Targets (issue 3): build ≤ 3 s at
N = 1e5; solve ≤ 1.5 × the baseline.  ``--expand`` also times ocpstab's graph with
nlpsol's ``expand=True`` (slow to build at large N).

Run: ``PYTHONPATH=. python benchmarks/bench_direct.py [--max-n 100000] [--repeat 3] [--expand]``
"""

from __future__ import annotations

import argparse
import time

import casadi as ca
import numpy as np

import ocpstab.direct as direct
from ocpstab.direct import DEFAULT_IPOPT_OPTIONS, solve_direct, transcribe_direct
from ocpstab.models import jellyfish


def baseline(N: int):
    """The jellyfish MP NLP written by hand in SX (v_0..v_N, u_1..u_N stacked)."""
    v, u = ca.SX.sym("v", N + 1), ca.SX.sym("u", N)
    dt, tau = ca.SX.sym("dt"), ca.SX.sym("tau")
    m, b, a, vo, vt, alpha, T = (ca.SX.sym(n) for n in ("m", "b", "a", "vo", "vt", "alpha", "T"))
    vm = tau * v[:-1] + (1 - tau) * v[1:]
    g = ca.vertcat(v[0] - vo, v[1:] - v[:-1] - dt * (-b / m * vm + u / m - a))
    J = ca.sum1(dt * (0.5 * (vm - vt) ** 2 + 0.5 * alpha * u**2))
    P = ca.vertcat(dt, tau, m, b, a, vo, vt, alpha, T)
    opts = {"ipopt": dict(DEFAULT_IPOPT_OPTIONS), "print_time": False}
    return ca.nlpsol("hand", "ipopt", {"x": ca.vertcat(v, u), "p": P, "f": J, "g": g}, opts)


def best(fn, repeat):
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-n", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--expand", action="store_true", help="also time expand=True builds (slow at large N)")
    args = ap.parse_args()
    problem = jellyfish()
    dt_total = 10.0
    values = {**problem.defaults, "alpha": 1e-2}
    p = problem.parameter_vector(values)
    print(
        f"{'N':>7} {'variant':>14} {'build_s':>9} {'solve_s':>9} {'hand_build':>10} {'hand_solve':>10} "
        f"{'build/hand':>10} {'solve/hand':>10} {'max|dv|':>9}"
    )
    for N in (100, 1_000, 10_000, 100_000):
        if N > args.max_n:
            break
        dt = dt_total / N
        P = np.concatenate([[dt, 0.5], p])
        t0 = time.perf_counter()
        hand = baseline(N)
        hand_build = time.perf_counter() - t0
        hand_solve, sol = best(lambda h=hand, q=P: h(x0=0, p=q, lbg=0, ubg=0), args.repeat)
        v_hand = np.asarray(sol["x"]).ravel()[: N + 1]
        variants = [False, True] if args.expand else [False]
        for expand in variants:
            direct.EXPAND = expand
            direct._CACHE.clear()
            direct._GRAPHS.clear()
            t0 = time.perf_counter()
            transcribe_direct(problem, N)
            build = time.perf_counter() - t0
            _, r = best(lambda h=dt: solve_direct(problem, h, 0.5, values), args.repeat)
            assert r.success, r.message
            dv = float(np.abs(r.x[:, 0] - v_hand).max())
            print(
                f"{N:>7} {'expand' if expand else 'map (default)':>14} {build:>9.3f} {r.solve_s:>9.4f} "
                f"{hand_build:>10.3f} {hand_solve:>10.4f} {build / hand_build:>10.2f} "
                f"{r.solve_s / hand_solve:>10.2f} {dv:>9.1e}",
                flush=True,
            )
        direct.EXPAND = False


if __name__ == "__main__":
    main()
