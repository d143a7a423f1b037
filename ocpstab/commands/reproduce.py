"""``ocpstab reproduce``: every figure and number of the paper, into one folder."""

from __future__ import annotations

import argparse
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("reproduce", help="regenerate the paper's figures, data and REPORT.md")
    p.add_argument("--out", default="ocpstab-results", metavar="DIR", help="output folder (default ./ocpstab-results)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from ..reproduce import reproduce

    folder = reproduce(args.out, progress=lambda line: print(f"[ocpstab] {line}", file=sys.stderr, flush=True))
    print(folder / "REPORT.md")
    return 0
