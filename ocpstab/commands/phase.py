"""``ocpstab phase``: the (α, Δt) phase diagram of a sweep, resumable and parallel."""

from __future__ import annotations

import argparse
import sys

from ..errors import InputError
from ..scheme import as_scheme
from ._common import add_model_argument, parse_sets


def _list(text: str, argument: str) -> list[str]:
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise InputError(f"`{argument}` expects a comma-separated list, got {text!r}")
    return items


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "phase",
        help="sweep an (alpha, dt) grid and draw the phase diagram",
        description="Sweep a log-spaced (α, Δt) grid; write phase.csv, phase.json, phase.png (and phase.jsonl, the "
        "resume file) in --out.",
    )
    add_model_argument(p)
    p.add_argument("--method", default="indirect", help="indirect, direct or both: indirect,direct")
    p.add_argument("--tau", default="0.5", help="comma-separated τ values or iE, MP, eE (e.g. MP,iE)")
    p.add_argument("--alpha", required=True, metavar="LO:HI:N", help="log-spaced α range")
    p.add_argument("--dt", required=True, metavar="LO:HI:N", help="log-spaced Δt range (each rounded to divide T)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--jobs", type=int, default=None, metavar="K", help="worker processes (default: CPU count)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS", help="Dask distributed scheduler address")
    p.add_argument("--resume", action="store_true", help="continue the sweep in --out")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..sweep import parse_range, run_sweep

    methods = _list(args.method, "--method")
    taus = [as_scheme(t).tau for t in _list(args.tau, "--tau")]
    alpha = parse_range(args.alpha, "--alpha")
    dt = parse_range(args.dt, "--dt")
    if args.jobs is not None and args.jobs < 1:
        raise InputError(f"`--jobs` must be ≥ 1, got {args.jobs}")
    sweep = run_sweep(
        args.model,
        methods=methods,
        taus=taus,
        alpha=alpha,
        dt=dt,
        overrides=parse_sets(args.sets),
        out=args.out,
        jobs=args.jobs,
        scheduler=args.scheduler,
        resume=args.resume,
        progress=not args.no_progress,
    )
    for note in sweep.notes:
        print(f"note: {note}", file=sys.stderr)
    failed = sum(1 for r in sweep.records if r["observed_class"] == "failed")
    print(
        f"{len(sweep.records)} points in {sweep.seconds:.1f} s ({failed} failed); "
        f"wrote {sweep.folder}/phase.csv, phase.json, phase.png"
    )
    return 0
