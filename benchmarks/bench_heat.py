"""The heat model at scale: ocpstab's indirect and direct solves against plain scipy / CasADi floors (not a test).

The model ``heat:nx=NX`` (MP, α = 1e-2, T = 1, Δt = 1/N), for each size in the plan, each case in a fresh
subprocess (peak memory = the child's ``ru_maxrss``; limits: address space 8 GiB, 300 s wall clock;
OpenBLAS/OpenMP pinned to one thread: on a loaded 2-core machine a threaded 200 × 200 ``eigvals`` took
1.35 s instead of 0.03 s):

- ``indirect``: ``ocpstab.solve_indirect`` as shipped (Newton, csparse LU; each step's rows ordered like
  its unknowns, (adjoint, control, state); the unknowns and equations permuted by AMD, ``ordering="auto"``;
  one Newton step accepted by the residual check on this linear-quadratic problem);
- ``indirect_natural``: the same in the natural (interleaved, banded) order, ``ordering="natural"``;
- ``indirect_qr``: the same with ``solver_options={"linear_solver": "qr"}`` (CasADi's sparse QR, which
  orders its columns for fill);
- ``spsolve:ORDER``: ``scipy.sparse.linalg.spsolve`` of the same assembled linear system (the rootfinder's
  Jacobian at the start point, from ``ocpstab.methods.indirect._residual_and_jacobian``) with
  ``permc_spec=ORDER``; the best ordering is the floor;
- ``sprank``: the structural-rank check that ``casadi.rootfinder`` makes when it is built, on the shipped
  rows (it took 9.3 s at nx = 400 on the earlier (adjoint, state, control) rows, 0.28 s on these);
- ``direct``: ``ocpstab.solve_direct`` as shipped (Ipopt, MUMPS);
- ``nlpsol``: the same NLP written by hand in SX (vectorised, unknowns interleaved per step, the same
  Ipopt options), ``casadi.nlpsol`` as it is;
- ``stability``: ``ocpstab.stability.analyse`` at the point (the 2nx × 2nx transfer matrix, K and both
  spectra; first call, its build included) and the dichotomy check every solve makes
  (``ocpstab.linear.dichotomy.lq_dichotomy``, second call).

Before a case runs, its time and memory are extrapolated (a power law in nx, fitted on the smaller sizes
of the same kind, and linear in N); a case estimated above the limits is skipped and reported as such.

Run: ``PYTHONPATH=. python benchmarks/bench_heat.py [--plan growth|targets|all] [--kinds K1,K2] [--repeat R]
[--json out.jsonl]``;
one case: ``python benchmarks/bench_heat.py --case KIND NX N``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

MEMORY_LIMIT = 8 << 30
TIME_LIMIT = 300.0
ALPHA = 1e-2
KINDS = (
    "indirect",
    "indirect_natural",
    "indirect_qr",
    "spsolve:MMD_ATA",
    "spsolve:COLAMD",
    "spsolve:MMD_AT_PLUS_A",
    "spsolve:NATURAL",
    "direct",
    "nlpsol",
    "sprank",
    "stability",
)
PLANS = {
    "growth": [(nx, 400) for nx in (50, 100, 200, 400)],
    "targets": [(100, 1000), (400, 400)],
}
PLANS["all"] = [*PLANS["growth"], (100, 1000)]


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


# ---------------------------------------------------------------------- one case (in the child)
def _assembled(nx: int, N: int):
    """The indirect transcription's Jacobian J and right-hand side −G at the default start (w = 0)."""
    import numpy as np
    import scipy.sparse as sp

    from ocpstab._step import Layout, parameter_vector
    from ocpstab.methods.indirect import _residual_and_jacobian
    from ocpstab.models import load_model
    from ocpstab.scheme import MP

    problem = load_model(f"heat:nx={nx}")
    layout = Layout(2 * nx, nx, N)
    begin = time.perf_counter()
    jac = _residual_and_jacobian(problem, layout)[1]
    P = parameter_vector(problem, 1.0 / N, MP, problem.values({"alpha": ALPHA}))
    J, g = jac(np.zeros(layout.size), P)
    colind, row = J.sparsity().get_ccs()
    A = sp.csc_matrix((np.array(J.nonzeros()), np.array(row), np.array(colind)), shape=J.shape)
    return A, -np.asarray(g).ravel(), time.perf_counter() - begin


def _hand_nlpsol(nx: int, N: int):
    import casadi as ca
    import numpy as np

    from ocpstab.methods._ipopt import DEFAULT_IPOPT_OPTIONS
    from ocpstab.models.heat import target_values

    h = 1.0 / (nx + 1)
    Y, U = ca.SX.sym("Y", nx, N + 1), ca.SX.sym("U", nx, N)
    dt, tau, kappa, alpha = (ca.SX.sym(n) for n in ("dt", "tau", "kappa", "alpha"))
    i = np.arange(nx)
    L = ca.DM.triplet(
        np.r_[i, i[1:], i[:-1]].tolist(),
        np.r_[i, i[:-1], i[1:]].tolist(),
        (np.r_[-2.0 * np.ones(nx), np.ones(2 * nx - 2)] / h**2).tolist(),
        nx,
        nx,
    )
    Ym = tau * Y[:, :-1] + (1 - tau) * Y[:, 1:]
    E = Ym - ca.repmat(ca.DM(target_values(nx)), 1, N)
    J = dt * (0.5 * h * ca.sumsqr(E) + 0.5 * alpha * h * ca.sumsqr(U))
    g = ca.vertcat(Y[:, 0], ca.vec(Y[:, 1:] - Y[:, :-1] - dt * (kappa * ca.mtimes(L, Ym) + U)))
    w = ca.vertcat(Y[:, 0], ca.vec(ca.vertcat(U, Y[:, 1:])))  # interleaved per step, as ocpstab's
    nlp = {"x": w, "p": ca.vertcat(dt, tau, kappa, alpha), "f": J, "g": g}
    return ca.nlpsol("hand", "ipopt", nlp, {"ipopt": dict(DEFAULT_IPOPT_OPTIONS), "print_time": False})


def run_case(kind: str, nx: int, N: int) -> dict:
    """Run one case in this process and return its measurements."""
    import numpy as np

    import ocpstab
    from ocpstab.models import load_model

    out: dict = {"kind": kind, "nx": nx, "N": N}
    base = _rss_mb()
    dt = 1.0 / N
    if kind in ("indirect", "indirect_natural", "indirect_qr", "direct"):
        from ocpstab.methods import Indirect

        problem = load_model(f"heat:nx={nx}")
        begin = time.perf_counter()
        if kind == "direct":
            r = ocpstab.solve_direct(problem, dt, "MP", {"alpha": ALPHA})
        else:
            options = {"linear_solver": "qr"} if kind == "indirect_qr" else None
            ordering = "natural" if kind == "indirect_natural" else "auto"
            method = Indirect(solver_options=options, ordering=ordering)
            r = ocpstab.solve(problem, dt, "MP", {"alpha": ALPHA}, method=method)
        out.update(
            total_s=time.perf_counter() - begin,
            build_s=r.build_s,
            solve_s=r.solve_s,
            iterations=r.iterations,
            status=r.status.value,
            cost=r.cost,
            unknowns=r.stats.get("unknowns"),
        )
    elif kind.startswith("spsolve:"):
        import scipy.sparse.linalg as spla

        A, b, assemble = _assembled(nx, N)
        begin = time.perf_counter()
        x = spla.spsolve(A, b, permc_spec=kind.split(":", 1)[1])
        out.update(assemble_s=assemble, solve_s=time.perf_counter() - begin, unknowns=A.shape[0], nnz=A.nnz)
        out["residual"] = float(np.max(np.abs(A @ x - b)))
    elif kind == "sprank":  # the structural-rank check casadi.rootfinder makes when it is built
        import casadi as ca

        A, b, assemble = _assembled(nx, N)
        pattern = ca.Sparsity(A.shape[0], A.shape[1], A.indptr.tolist(), A.indices.tolist())
        begin = time.perf_counter()
        rank = ca.sprank(pattern)
        out["sprank_shipped_s"] = time.perf_counter() - begin
        assert rank == A.shape[0]
        out.update(assemble_s=assemble, unknowns=A.shape[0])
    elif kind == "stability":
        from ocpstab.linear.dichotomy import lq_dichotomy

        problem = load_model(f"heat:nx={nx}")
        begin = time.perf_counter()
        report = ocpstab.stability.analyse(problem, dt, "MP", {"alpha": ALPHA})
        out["analyse_s"] = time.perf_counter() - begin
        begin = time.perf_counter()
        counts = lq_dichotomy(problem, dt, ocpstab.MP, problem.values({"alpha": ALPHA}))
        out["dichotomy_s"] = time.perf_counter() - begin
        out.update(preserved=bool(report.dichotomy_preserved), counts=[int(counts[0]), int(counts[1])])
    elif kind == "nlpsol":
        begin = time.perf_counter()
        solver = _hand_nlpsol(nx, N)
        out["build_s"] = time.perf_counter() - begin
        begin = time.perf_counter()
        sol = solver(x0=0, p=[dt, 0.5, 1.0, ALPHA], lbg=0, ubg=0)
        stats = solver.stats()
        out.update(
            solve_s=time.perf_counter() - begin,
            iterations=stats["iter_count"],
            status=stats["return_status"],
            cost=float(sol["f"]),
        )
    else:
        raise SystemExit(f"unknown kind {kind!r}; kinds: {', '.join(KINDS)}")
    out.update(rss_base_mb=base, peak_rss_mb=_rss_mb())
    return out


# ---------------------------------------------------------------------- the driver
def _child(kind: str, nx: int, N: int) -> dict:
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    env["PYTHONPATH"] = os.pathsep.join([str(Path(__file__).resolve().parents[1]), env.get("PYTHONPATH", "")])
    cmd = [sys.executable, __file__, "--case", kind, str(nx), str(N)]
    begin = time.perf_counter()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=TIME_LIMIT)
    except subprocess.TimeoutExpired:
        return {"kind": kind, "nx": nx, "N": N, "stopped": f"over {TIME_LIMIT:g} s"}
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        return {"kind": kind, "nx": nx, "N": N, "stopped": f"exit {proc.returncode}: {tail[:160]}"}
    out = json.loads(lines[-1])
    out["wall_s"] = time.perf_counter() - begin
    return out


def _repeated(kind: str, nx: int, N: int, repeat: int) -> dict:
    """The case run `repeat` times: the least of every time, the largest peak memory."""
    rows = [_child(kind, nx, N) for _ in range(repeat)]
    good = [r for r in rows if "stopped" not in r]
    if not good:
        return rows[0]
    out = dict(good[0])
    for key in out:
        if key.endswith("_s"):
            out[key] = min(r[key] for r in good)
    out["peak_rss_mb"] = max(r["peak_rss_mb"] for r in good)
    out["runs"] = len(good)
    return out


def _estimate(done: list[dict], kind: str, nx: int, N: int) -> tuple[float, float] | None:
    """(seconds, peak MB) extrapolated from the two largest finished cases of this kind."""
    rows = sorted(
        (r for r in done if r["kind"] == kind and "stopped" not in r and _ok(r)), key=lambda r: r["nx"] * r["N"]
    )
    if len(rows) < 2:
        return None
    a, b = rows[-2], rows[-1]
    if a["nx"] == b["nx"]:
        return None

    def power(key: str) -> float:
        va, vb = max(a[key], 1e-6), max(b[key], 1e-6)
        slope = math.log(vb / (va * b["N"] / a["N"])) / math.log(b["nx"] / a["nx"])
        return vb * (nx / b["nx"]) ** max(slope, 1.0) * (N / b["N"])

    return power("wall_s"), power("peak_rss_mb")


def slope(rows: list[dict], key: str) -> float | None:
    """Log-log slope of `key` against nx over the finished rows (first and last)."""
    rows = sorted((r for r in rows if key in r and r.get(key)), key=lambda r: r["nx"])
    if len(rows) < 2 or rows[0]["nx"] == rows[-1]["nx"]:
        return None
    a, b = rows[0], rows[-1]
    return math.log(b[key] / a[key]) / math.log(b["nx"] / a["nx"])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plan", choices=sorted(PLANS), default="all")
    parser.add_argument("--kinds", default=",".join(KINDS), help="comma-separated kinds")
    parser.add_argument("--json", metavar="FILE", help="append every case as one JSON line")
    parser.add_argument("--repeat", type=int, default=1, help="run each case this often; seconds: the minimum")
    parser.add_argument("--case", nargs=3, metavar=("KIND", "NX", "N"), help="run one case in this process")
    parser.add_argument("--write", action="store_true", help="write the table into docs/snippets/timings.md")
    args = parser.parse_args(argv)
    if args.case:
        kind, nx, N = args.case[0], int(args.case[1]), int(args.case[2])
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
        print(json.dumps(run_case(kind, nx, N)))
        return 0
    kinds = [k.strip() for k in args.kinds.split(",") if k.strip()]
    done: list[dict] = []
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores", flush=True)
    for nx, N in sorted(PLANS[args.plan], key=lambda c: c[0] * c[1]):
        for kind in kinds:
            est = _estimate(done, kind, nx, N)
            if est is not None and (est[0] > TIME_LIMIT or est[1] * 2**20 > MEMORY_LIMIT):
                row = {"kind": kind, "nx": nx, "N": N, "stopped": f"estimated {est[0]:.0f} s, {est[1]:.0f} MB"}
            else:
                row = _repeated(kind, nx, N, max(1, args.repeat))
            done.append(row)
            if args.json:
                with open(args.json, "a", encoding="utf-8") as fh:
                    fh.write(json.dumps(row) + "\n")
            print(_line(row), flush=True)
    print("\nlog-log slopes in nx (N = 400):")
    for kind in kinds:
        rows = [r for r in done if r["kind"] == kind and r["N"] == 400 and "stopped" not in r and _ok(r)]
        slopes = {key: slope(rows, key) for key in ("build_s", "solve_s", "peak_rss_mb", "analyse_s")}
        parts = [f"{key} {s:.2f}" for key, s in slopes.items() if s is not None]
        if parts:
            print(f"  {kind:<22} " + ", ".join(parts) + f" (nx {rows[0]['nx']} → {rows[-1]['nx']})")
    if args.write:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from _timings import write_section

        print(f"wrote {write_section('heat', table(done))}")
    return 0


def table(done: list[dict]) -> str:
    """A Markdown table of the finished cases: a row per kind, a column per (nx, N); each cell build / solve /
    peak, the indirect solve over the best spsolve and the direct one over the hand-written nlpsol in brackets."""
    sizes = sorted({(r["nx"], r["N"]) for r in done}, key=lambda c: c[0] * c[1])
    kinds = list(dict.fromkeys(r["kind"] for r in done))
    by = {(r["kind"], r["nx"], r["N"]): r for r in done}

    def floor(kind: str, nx: int, N: int) -> float | None:
        if kind.startswith("indirect"):
            times = [r["solve_s"] for (k, x, n), r in by.items() if k.startswith("spsolve") and (x, n) == (nx, N)]
            times = [t for t in times if t]
            return min(times) if times else None
        if kind == "direct":
            r = by.get(("nlpsol", nx, N))
            return r.get("solve_s") if r else None
        return None

    def cell(kind: str, nx: int, N: int) -> str:
        r = by.get((kind, nx, N))
        if r is None:
            return ""
        if "stopped" in r:
            return f"stopped: {r['stopped']}"
        parts = []
        if r.get("build_s") is not None:
            parts.append(f"{r['build_s']:.2f} s")
        if r.get("solve_s") is not None:
            base = floor(kind, nx, N)
            parts.append(f"{r['solve_s']:.2f} s" + (f" ({r['solve_s'] / base:.2f}×)" if base else ""))
        if r.get("analyse_s") is not None:
            parts.append(f"analyse {r['analyse_s']:.2f} s, dichotomy check {r.get('dichotomy_s', 0.0):.2f} s")
        if r.get("sprank_shipped_s") is not None:
            parts.append(f"{r['sprank_shipped_s']:.2f} s")
        if r.get("peak_rss_mb") is not None:
            parts.append(f"{r['peak_rss_mb'] / 1024:.2f} GB")
        return " / ".join(parts)

    head = "| case | " + " | ".join(f"nx = {nx}, N = {N}" for nx, N in sizes) + " |"
    lines = [head, "|---|" + "---|" * len(sizes)]
    for kind in kinds:
        lines.append(f"| `{kind}` | " + " | ".join(cell(kind, nx, N) for nx, N in sizes) + " |")
    return "\n".join(lines)


def _ok(r: dict) -> bool:
    return r.get("status", "success") in ("success", "Solve_Succeeded")


def _line(r: dict) -> str:
    head = f"{r['kind']:<22} nx={r['nx']:<4} N={r['N']:<5}"
    if "stopped" in r:
        return f"{head} stopped: {r['stopped']}"
    fields = [
        ("build_s", "build {:.2f} s"),
        ("assemble_s", "assemble {:.2f} s"),
        ("solve_s", "solve {:.2f} s"),
        ("total_s", "total {:.2f} s"),
        ("iterations", "iter {}"),
        ("peak_rss_mb", "peak {:.0f} MB"),
        ("status", "{}"),
        ("residual", "res {:.1e}"),
        ("sprank_shipped_s", "sprank {:.2f} s"),
        ("analyse_s", "analyse {:.2f} s"),
        ("dichotomy_s", "dichotomy check {:.2f} s"),
    ]
    return head + " " + ", ".join(fmt.format(r[k]) for k, fmt in fields if r.get(k) is not None)


if __name__ == "__main__":
    sys.exit(main())
