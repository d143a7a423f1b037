"""``ocpstab reproduce``: every figure and number of the paper, into one folder."""

from __future__ import annotations

import argparse
import sys
from typing import Any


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

    bars = sys.stderr.isatty() and not args.quiet
    with _StageBar(bars) as stages:
        folder = reproduce(
            args.out,
            progress=stages.line,
            jobs=args.jobs,
            bars=bars,
            quick=args.quick,
            started=stages.started,
        )
    print(folder / "REPORT.md")
    return 0


class _StageBar:
    """On a terminal: an overall bar of the stages, its label the stage running; elsewhere lines as they finish."""

    def __init__(self, bar: bool) -> None:
        self.bar: Any = None
        self.show = bar

    def __enter__(self) -> _StageBar:
        return self

    def __exit__(self, kind: object, *exc: object) -> None:
        if self.bar is not None:
            if kind is None:
                self.bar.update(self.bar.total - self.bar.n)
            self.bar.close()

    def started(self, name: str, k: int, n: int) -> None:
        if not self.show:
            return
        if self.bar is None:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=n, unit="stage", desc="reproduce", dynamic_ncols=True, leave=True)
        self.bar.update(k - 1 - self.bar.n)  # the stages before this one are done
        self.bar.set_description_str(f"[{k}/{n}] {name}")

    def line(self, text: str) -> None:
        if self.bar is not None:
            self.bar.write(f"[ocpstab] {text}", file=sys.stderr)  # above the bar
        else:
            print(f"[ocpstab] {text}", file=sys.stderr, flush=True)
