"""Direct transcription: build and solve seconds against a plain hand-written nlpsol (not a test).

For the jellyfish at τ = ½ (MP), α = 1e-2, T = 10, for N = 1e2 … 1e5 steps, in the same run:

- baseline: the same NLP written by hand with vectorised SX expressions (v_0..v_N, u_1..u_N
  stacked, the same symbolic parameters P = [Δt, τ, τ_λ, p], the same Ipopt options), passed
  to ``casadi.nlpsol`` as it is (SX: nothing to expand);
- ocpstab (default): ``ocpstab.transcribe_direct`` from an empty cache
  (`ocpstab.methods._cache.clear`) — the one SX step Function of `ocpstab._step` mapped in MX
  over blocks of ``ocpstab._step.BLOCK`` steps, and Ipopt given the per-step derivatives of
  `ocpstab.methods._derivatives`; then ``ocpstab.solve_direct``;
- ``--variants``: also ocpstab's graph with nlpsol's own AD of the mapped graph
  (``ocpstab.methods.direct.STRUCTURED = False``) and with ``expand=True`` — both slow to build
  at large N, so they run only up to ``--variants-max-n`` (default 1e4).

Build seconds include everything up to a ready solver (for ocpstab: the NLP graph, the
KKT-check and nodal-costate Functions and ``nlpsol``); build and solve seconds are the best of
``--repeat`` (a solve: the solver call only, as ``Result.solve_s``; the hand-written one: its
``nlpsol`` call; five times as many solves below N = 1e4; the hand-written build at N = 1e5,
some 20 s, is timed once).  ``build/hand`` and
``solve/hand`` are the ratios to the baseline.  Targets: build ≤ 3 s at N = 1e5, solve ≤ 1.5 ×
the baseline.

Run: ``PYTHONPATH=. python benchmarks/bench_direct.py [--max-n 100000] [--repeat 3] [--variants]``
"""

from __future__ import annotations

import argparse
import time

import casadi as ca
import numpy as np

import ocpstab.methods.direct as direct
from ocpstab import solve_direct, transcribe_direct
from ocpstab._step import BLOCK
from ocpstab.methods import _cache
from ocpstab.methods._ipopt import DEFAULT_IPOPT_OPTIONS
from ocpstab.models import jellyfish

#: Targets checked in the printed verdicts.
BUILD_S_AT_1E5 = 3.0
SOLVE_RATIO = 1.5


def baseline(N: int) -> ca.Function:
    """The jellyfish τ-scheme NLP written by hand in SX (v_0..v_N, u_1..u_N stacked), P = [Δt, τ, τ_λ, p]."""
    v, u = ca.SX.sym("v", N + 1), ca.SX.sym("u", N)
    dt, tau, tau_lam = ca.SX.sym("dt"), ca.SX.sym("tau"), ca.SX.sym("tau_lam")
    m, b, a, vo, vt, alpha, T = (ca.SX.sym(n) for n in ("m", "b", "a", "vo", "vt", "alpha", "T"))
    vm = tau * v[:-1] + (1 - tau) * v[1:]
    g = ca.vertcat(v[0] - vo, v[1:] - v[:-1] - dt * (-b / m * vm + u / m - a))
    J = ca.sum1(dt * (0.5 * (vm - vt) ** 2 + 0.5 * alpha * u**2))
    P = ca.vertcat(dt, tau, tau_lam, m, b, a, vo, vt, alpha, T)
    opts = {"ipopt": dict(DEFAULT_IPOPT_OPTIONS), "print_time": False}
    return ca.nlpsol("hand", "ipopt", {"x": ca.vertcat(v, u), "p": P, "f": J, "g": g}, opts)


def solve_repeats(N: int, repeat: int) -> int:
    """Solves timed at N: `repeat`, five times that below N = 1e4 (milliseconds each, noisy on a shared machine)."""
    return repeat if N >= 10_000 else 5 * repeat


def _ocpstab(problem, N, dt, values, repeat, structured, expand):
    direct.STRUCTURED, direct.EXPAND = structured, expand
    builds = []
    try:
        for _ in range(repeat):
            _cache.clear()
            t0 = time.perf_counter()
            transcribe_direct(problem, N)
            builds.append(time.perf_counter() - t0)
        results = [solve_direct(problem, dt, 0.5, values) for _ in range(solve_repeats(N, repeat))]
    finally:
        direct.STRUCTURED, direct.EXPAND = True, False
        _cache.clear()
    assert all(r.success for r in results), results[-1].message
    return min(builds), min(r.solve_s for r in results), results[-1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-n", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--variants", action="store_true", help="also nlpsol-AD and expand=True builds")
    ap.add_argument("--variants-max-n", type=int, default=10_000)
    args = ap.parse_args()
    problem = jellyfish()
    values = {**problem.defaults, "alpha": 1e-2}
    p = problem.parameter_vector(values)
    print(f"jellyfish MP, alpha = 1e-2, T = 10; Ipopt options {DEFAULT_IPOPT_OPTIONS}; BLOCK = {BLOCK}")
    head = (
        f"{'N':>7} {'variant':>16} {'build_s':>8} {'solve_s':>8} {'hand_build':>10} {'hand_solve':>10} "
        f"{'build/hand':>10} {'solve/hand':>10} {'max|dv|':>8}"
    )
    print(head)
    verdicts = []
    for N in (100, 1_000, 10_000, 100_000):
        if N > args.max_n:
            break
        dt = 10.0 / N
        P = np.concatenate([[dt, 0.5, 0.5], p])
        variants = [("structured", True, False)]
        if args.variants and N <= args.variants_max_n:
            variants += [("nlpsol AD", False, False), ("expand=True", False, True)]
        # ocpstab first: the hand-written NLP at N = 1e5 is a large SX graph that, alive, slows the builds after it
        measured = [
            (name, *_ocpstab(problem, N, dt, values, args.repeat, structured, expand))
            for name, structured, expand in variants
        ]
        hand_builds = []
        for _ in range(1 if N >= 100_000 else args.repeat):  # ~20 s each at N = 1e5: timed once
            t0 = time.perf_counter()
            hand = baseline(N)
            hand_builds.append(time.perf_counter() - t0)
        hand_build = min(hand_builds)
        times = []
        for _ in range(solve_repeats(N, args.repeat)):
            t0 = time.perf_counter()
            sol = hand(x0=0, p=P, lbg=0, ubg=0)
            times.append(time.perf_counter() - t0)
        assert hand.stats()["success"]
        hand_solve = min(times)
        v_hand = np.asarray(sol["x"]).ravel()[: N + 1]
        del hand, sol  # not alive during the next N's builds
        for name, build, solve, r in measured:
            dv = float(np.abs(r.x[:, 0] - v_hand).max())
            print(
                f"{N:>7} {name:>16} {build:>8.3f} {solve:>8.4f} {hand_build:>10.3f} {hand_solve:>10.4f} "
                f"{build / hand_build:>10.2f} {solve / hand_solve:>10.2f} {dv:>8.1e}",
                flush=True,
            )
            if name == "structured":
                verdicts.append(f"solve/hand at N = {N:.0e}: {solve / hand_solve:.2f}x (target <= {SOLVE_RATIO:g}x)")
                if N == 100_000:
                    verdicts.append(f"build at N = 1e5: {build:.2f} s (target <= {BUILD_S_AT_1E5:g} s)")
    for v in verdicts:
        print(v)


if __name__ == "__main__":
    main()
