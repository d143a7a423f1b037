"""``ocpstab reproduce``: every figure and number of the paper, into one folder."""

from __future__ import annotations

import argparse
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "reproduce",
        help="regenerate the paper's figures, data and REPORT.md",
        description="Regenerate every figure and number of the paper (Figs. 1-4, the pendulum onset study) and of "
        "the toolkit's own sections (control bounds, Runge-Kutta schemes, the heat equation), their data and "
        "REPORT.md into one folder. REPORT.md ends with the time of each stage; the measured run times are on the "
        "documentation's paper-reproduction page.",
    )
    p.add_argument(
        "--out", "-o", default="ocpstab-results", metavar="DIR", help="output folder (default: ./ocpstab-results)"
    )
    p.add_argument(
        "--jobs",
        "-j",
        type=int,
        default=None,
        metavar="K",
        help="worker processes for the phase sweep (default: the CPU count)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="the same stages and files on coarse grids, for tests and the documentation's figures (default: off)",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..errors import InputError
    from ..paper import reproduce

    if args.jobs is not None and args.jobs < 1:
        raise InputError(f"`--jobs` must be ≥ 1, got {args.jobs}")

    folder = reproduce(
        args.out,
        progress=lambda line: print(f"[ocpstab] {line}", file=sys.stderr, flush=True),
        jobs=args.jobs,
        bars=sys.stderr.isatty(),
        quick=args.quick,
    )
    print(folder / "REPORT.md")
    return 0
