"""Figures of a solution: seconds to draw and write, and the file's size (not a test).

``ocpstab solve heat:nx=50 --method direct --tau 0.5 --alpha 1e-2 --dt 0.01 --plot f.png`` must write a figure
under 2 MB in under 2 s of plotting.  Measured here from Python on one solve: the figure of `Result.plot`
(space–time maps and profiles, the heat model's view) drawn and written as the command line writes it, the best
of ``--repeat`` in wall and CPU seconds (on a shared machine the wall time is the CPU time over the share of a
core the run gets), for each nx; importing matplotlib, once per process, is reported apart.

Run: ``PYTHONPATH=. python benchmarks/bench_plots.py [--nx 20 50 200] [--repeat 3]``
"""

from __future__ import annotations

import argparse
import io
import time

#: Targets checked in the printed verdicts.
PLOT_S = 2.0
PNG_BYTES = 2_000_000


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nx", type=int, nargs="+", default=[20, 50, 200])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    t0 = time.perf_counter()
    import ocpstab
    from ocpstab.models import load_model
    from ocpstab.plots import plt, render_figure

    imported = time.perf_counter() - t0
    print(f"import ocpstab.plots (matplotlib): {imported:.2f} s")
    print(f"{'nx':>5} {'plot s':>8} {'CPU s':>7} {'file kB':>8} {'pixels':>11}  verdict")
    for nx in args.nx:
        result = ocpstab.solve(load_model(f"heat:nx={nx}"), 0.01, 0.5, {"alpha": 1e-2}, method="direct")
        best, cpu, data = float("inf"), float("inf"), b""
        for _ in range(args.repeat):
            start, start_cpu = time.perf_counter(), time.process_time()
            fig = result.plot()
            data = render_figure(fig, "f.png", dpi=120)
            best, cpu = min(best, time.perf_counter() - start), min(cpu, time.process_time() - start_cpu)
            plt.close(fig)
        from PIL import Image

        size = Image.open(io.BytesIO(data)).size
        ok = best < PLOT_S and len(data) < PNG_BYTES
        verdict = "ok" if ok else "SLOW/LARGE"
        print(f"{nx:>5} {best:>8.2f} {cpu:>7.2f} {len(data) / 1e3:>8.0f} {size[0]:>5}×{size[1]:<5}  {verdict}")


if __name__ == "__main__":
    main()
