"""The paper's figures, data and REPORT.md from one call (``ocpstab reproduce``)."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ._io import ensure_writable_dir, save_figure, write_json, write_text
from .indirect import solve_indirect
from .models.jellyfish import alpha_threshold, jellyfish
from .scheme import IE, MP

__all__ = ["reproduce"]

Progress = Callable[[str], None]


def _fig2(out: Path, progress: Progress) -> dict:
    """Fig. 2: optimal velocity, MP and iE, against the closed form, above and below α_th."""
    from .plots import plt

    problem = jellyfish()
    dt = 0.1
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    data: dict = {"dt": dt, "curves": []}
    for ax, scheme in zip(axes, (MP, IE)):
        th = alpha_threshold(scheme.tau_x, dt)
        for alpha in (4 * th, th / 4):
            r = solve_indirect(problem, dt, scheme, {"alpha": alpha})
            ax.plot(
                r.t, r.x[:, 0], ".-", ms=3, lw=1, label=f"α = {alpha:.3g} ({'above' if alpha > th else 'below'} α_th)"
            )
            ex = problem.exact(r.t, r.params)["x"][:, 0]
            ax.plot(r.t, ex, "k.", ms=2)
            data["curves"].append(
                {"scheme": scheme.name, "alpha": alpha, "t": r.t, "v": r.x[:, 0], "v_exact": ex, "success": r.success}
            )
        ax.set_title(f"{scheme.name}, Δt = {dt}, α_th = {th:.3g} (dots: closed form)")
        ax.set_xlabel("t")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("v")
    fig.tight_layout()
    save_figure(fig, out / "fig2_velocity.png", dpi=130)
    save_figure(fig, out / "fig2_velocity.pdf")
    plt.close(fig)
    write_json(out / "fig2_velocity.json", data)
    progress("Fig. 2 written")
    return data


def _orders(progress: Progress) -> dict[str, float]:
    problem = jellyfish()
    dts = np.array([0.1, 0.05, 0.025, 0.0125, 0.00625])
    orders = {}
    for scheme in (MP, IE):
        errs = []
        for dt in dts:
            r = solve_indirect(problem, float(dt), scheme, {"alpha": 0.1})
            ex = problem.exact(r.t, r.params)
            errs.append(np.max(np.abs(r.x - ex["x"])))
        orders[scheme.name] = float(np.polyfit(np.log(dts), np.log(errs), 1)[0])
    progress("convergence orders measured")
    return orders


def reproduce(out: str | Path = "ocpstab-results", progress: Progress | None = None) -> Path:
    """Regenerate the paper's figures, data and REPORT.md into `out`.

    Parameters
    ----------
    out : path
        Output folder; created if needed, checked for writing before any work.
        Existing files that this function makes are replaced, others left alone.
    progress : callable, optional
        Called with a line of text after each stage.

    Returns
    -------
    Path
        The output folder.
    """
    folder = ensure_writable_dir(out)
    say = progress or (lambda text: None)
    start = time.perf_counter()
    _fig2(folder, say)
    orders = _orders(say)
    lines = [
        "# ocpstab reproduction report",
        "",
        "Paper: Bijalwan & Muñoz, *On the numerical stability of discretised Optimal Control Problems*.",
        "",
        "## Thresholds at (m, b, a, v_o, v_t, T, Δt) = (1, 1, 1, 0, 20, 10, 0.1)",
        "",
        "| quantity | paper | ocpstab (closed form) |",
        "|---|---|---|",
        f"| α_th,MP | 2.5E-3 | {alpha_threshold(0.5, 0.1):.6g} |",
        f"| α_th,iE | 1.01E-2 | {alpha_threshold(0.0, 0.1):.6g} |",
        "",
        "## Convergence orders (indirect, jellyfish, α = 0.1, max error of v against the closed form)",
        "",
        "| scheme | expected | measured |",
        "|---|---|---|",
        f"| MP | 2 | {orders['MP']:.3f} |",
        f"| iE | 1 | {orders['iE']:.3f} |",
        "",
        f"Total time: {time.perf_counter() - start:.1f} s.",
        "",
    ]
    write_text(folder / "REPORT.md", "\n".join(lines))
    say(f"REPORT.md written to {folder}")
    return folder
