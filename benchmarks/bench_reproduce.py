"""How long ``ocpstab reproduce`` takes, whole and ``--quick``, end to end (not a test).

Each run is a fresh ``python -m ocpstab reproduce --out TMP [--quick]`` process in a temporary folder, timed by
the wall clock from start to exit; ``--repeat R`` runs each R times and keeps the best (on a shared machine the
spread is given too).  With ``--write`` the figures replace the ``reproduce`` section of
``docs/snippets/timings.md``, which the documentation includes wherever it quotes the run time.

Run: ``PYTHONPATH=. python benchmarks/bench_reproduce.py [--repeat 3] [--write]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timings import write_section


def run(quick: bool) -> float:
    with tempfile.TemporaryDirectory(prefix="ocpstab-bench-") as tmp:
        cmd = [sys.executable, "-m", "ocpstab", "reproduce", "--out", str(Path(tmp) / "out")]
        if quick:
            cmd.append("--quick")
        env = {**os.environ, "MPLBACKEND": "Agg"}
        begin = time.perf_counter()
        subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return time.perf_counter() - begin


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--write", action="store_true", help="write the figures into docs/snippets/timings.md")
    args = ap.parse_args(argv)
    rows = []
    for label, quick in (("`ocpstab reproduce`", False), ("`ocpstab reproduce --quick`", True)):
        times = sorted(run(quick) for _ in range(max(1, args.repeat)))
        spread = f" (runs: {', '.join(f'{t:.1f}' for t in times)} s)" if len(times) > 1 else ""
        rows.append(f"| {label} | {times[0]:.1f} s{spread} |")
        print(rows[-1], flush=True)
    body = "| run | wall time, best run |\n|---|---|\n" + "\n".join(rows)
    if args.write:
        print(f"wrote {write_section('reproduce', body)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
