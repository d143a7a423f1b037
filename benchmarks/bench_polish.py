"""The direct method's active-set polish on bang-bang and singular problems: its share of a solve (not a test).

Catalyst mixing and Jackson's problem (`tests/classic_models.py`: the control enters the Hamiltonian
linearly) solved directly at a few step counts and schemes.  Printed per solve: the status, the cost, the
reported ``solve_s`` (the main Ipopt solve and the polish) and ``total_s`` (the whole call), the wall time
around the call, and the polish's outcome, re-solves, iterations and seconds.  Targets: ``total_s`` within
1 % (or 10 ms) of the wall time; the polish at most its budget (as long as the main solve, at least 0.05 s)
plus one capped re-solve.

Run: ``PYTHONPATH=.:tests python benchmarks/bench_polish.py``
"""

from __future__ import annotations

import time

from classic_models import catalyst_mixing, jackson

import ocpstab

CASES = (
    (catalyst_mixing, 50, "radau3"),
    (catalyst_mixing, 200, "MP"),
    (jackson, 200, "radau3"),
    (jackson, 500, "trapezoidal-nodes"),
)


def main() -> None:
    for make, N, scheme in CASES:
        problem = make()
        dt = problem.values({})["T"] / N
        begin = time.perf_counter()
        r = ocpstab.solve(problem, dt, scheme, method="direct")
        wall = time.perf_counter() - begin
        p = r.stats["polish"]
        print(
            f"{problem.name:16s} N={N:4d} {scheme:18s} {r.status.value:18s} cost {r.cost:.7f}  solve {r.solve_s:6.3f} s"
            f"  total {r.total_s:6.3f} s  wall {wall:6.3f} s  polish {p['outcome']} ({p['rounds']} re-solves, "
            f"{p['iterations']} iterations, {p['seconds']:.3f} s)"
        )


if __name__ == "__main__":
    main()
