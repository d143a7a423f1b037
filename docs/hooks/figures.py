"""MkDocs hook: the documentation's figures, drawn by ocpstab itself at build time so that they never drift.

Before the pages are collected, every figure in `FIGURES` whose PNG in ``docs/figures/`` (a build-only
folder, not in git) is missing or older than the newest source (the ``ocpstab`` package and this file)
is drawn again from the public API: the solvers, the comparison, the stability analysis, the sweep,
``ocpstab.plots`` and the jellyfish's closed forms.  The grids are small: all figures together take a
few seconds, and an unchanged source tree draws nothing.
"""

from __future__ import annotations

import logging
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
from mkdocs.config.defaults import MkDocsConfig
from mkdocs.exceptions import PluginError

log = logging.getLogger("mkdocs.hooks.figures")

#: Step of the paper's jellyfish figures.
DT = 0.1
#: Resolution of every figure.
DPI = 110
#: Colours of the two schemes, the same in every figure.
COLOURS = {"MP": "tab:blue", "iE": "tab:orange"}


# ---------------------------------------------------------------------- the figures
def spectrum(path: Path) -> None:
    """Fig. 1: spectral radius and eigenvalues of indirect MP and iE against α, closed form and numeric."""
    from ocpstab import IE, MP
    from ocpstab.models import jellyfish
    from ocpstab.models.jellyfish import alpha_threshold, indirect_eigenvalues
    from ocpstab.plots import plt
    from ocpstab.stability import analyse

    problem = jellyfish()
    alphas = np.geomspace(1e-5, 1.0, 300)
    sample = np.geomspace(1e-5, 1.0, 9)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9.6, 3.8))
    for scheme in (MP, IE):
        name, colour = scheme.name, COLOURS[scheme.name]
        e = np.array([indirect_eigenvalues(scheme.tau_x, DT, a) for a in alphas])
        reports = [analyse(problem, DT, scheme, {"alpha": float(a)}) for a in sample]
        ax1.loglog(alphas, np.abs(e).max(axis=1), color=colour, label=f"{name}: closed form")
        ax1.loglog(
            sample,
            [r.spectral_radius for r in reports],
            "o",
            ms=4,
            mfc="none",
            color=colour,
            label=f"{name}: transfer matrix",
        )
        for k in range(2):
            y = e[:, k].copy()
            jump = np.flatnonzero(np.sign(y[1:]) != np.sign(y[:-1]))
            y[jump[np.abs(y[jump]) > 10]] = np.nan  # no line through the pole at γΔt = 1/(1 − τ)
            ax2.plot(alphas, y, color=colour, lw=1.2, label=f"{name}: e₁, e₂" if k == 0 else None)
        numeric = np.array([np.sort(r.eigenvalues.real) for r in reports])
        ax2.plot(sample, numeric, "o", ms=4, mfc="none", color=colour)
        threshold = alpha_threshold(scheme.tau_x, DT)
        for ax in (ax1, ax2):
            ax.axvline(threshold, color=colour, ls=":", lw=1.2)
    ax1.axhline(1.0, color="k", lw=0.8)
    ax1.set_title(f"(a) spectral radius ρ, Δt = {DT:g}", fontsize=10)
    ax1.set_ylabel("ρ")
    ax2.set_xscale("log")
    ax2.set_yscale("symlog", linthresh=1.0)
    ax2.axhline(0.0, color="k", lw=0.8)
    ax2.set_title("(b) eigenvalues (circles: numeric transfer matrix)", fontsize=10)
    ax2.set_ylabel("e₁, e₂")
    for ax in (ax1, ax2):
        ax.set_xlabel("α   (dotted: α_th)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7.5, loc="upper right")
    fig.tight_layout()
    _save(fig, path)


def velocity(path: Path) -> None:
    """Fig. 2: the optimal velocity, indirect MP and iE, above and below α_th, against the closed form."""
    from ocpstab import IE, MP, solve_indirect
    from ocpstab.models import jellyfish
    from ocpstab.models.jellyfish import alpha_threshold
    from ocpstab.plots import plt

    problem = jellyfish()
    fig, axes = plt.subplots(1, 2, figsize=(9.6, 3.6), sharey=True)
    for ax, scheme in zip(axes, (MP, IE)):
        threshold = alpha_threshold(scheme.tau_x, DT)
        for alpha, where, style in ((4 * threshold, "above", "o-"), (threshold / 2, "below", "s-")):
            r = solve_indirect(problem, DT, scheme, {"alpha": alpha})
            t = np.linspace(r.t[0], r.t[-1], 800)
            exact = problem.exact(t, r.params)["x"][:, 0]
            line = ax.plot(r.t, r.x[:, 0], style, ms=2.5, lw=0.9, label=f"α = {alpha:.3g} ({where} α_th)")[0]
            ax.plot(t, exact, "-", color="k", lw=0.8, alpha=0.6)
            line.set_zorder(3)
        ax.plot([], [], "-", color="k", lw=0.8, alpha=0.6, label="closed form")
        ax.set_title(
            f"({'a' if scheme is MP else 'b'}) indirect {scheme.name}, Δt = {DT:g}, α_th = {threshold:.3g}", fontsize=10
        )
        ax.set_xlabel("t")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    axes[0].set_ylabel("velocity v")
    fig.tight_layout()
    _save(fig, path)


def phase(path: Path) -> None:
    """Fig. 3: the (α, Δt) phase diagram of the jellyfish, indirect and direct, MP and iE, on a small grid."""
    from ocpstab.models import load_model
    from ocpstab.models.jellyfish import alpha_threshold, direct_alpha_threshold
    from ocpstab.plots import plot_phase
    from ocpstab.sweep import run_sweep

    with warnings.catch_warnings():
        # indirect iE blows up where it loses the dichotomy (|v| ~ 1e33): the oscillation index of
        # those solutions overflows on the way to its answer, "unstable"
        warnings.simplefilter("ignore", RuntimeWarning)
        sweep = run_sweep(
            load_model("jellyfish"),
            methods=("indirect", "direct"),
            taus=(0.5, 0.0),
            alpha=(1e-5, 1.0, 16),
            dt=(0.02, 0.5, 10),
            jobs=1,
        )
    dts = np.geomspace(0.02, 0.5, 40)
    curves = []
    for method, onset in (("indirect", alpha_threshold), ("direct", direct_alpha_threshold)):
        for tau in (0.5, 0.0):
            curves.append(
                {"method": method, "tau": tau, "dt": dts.tolist(), "alpha": [onset(tau, float(d)) for d in dts]}
            )
    fig = plot_phase(sweep.records, curves, title="jellyfish, T = 10: observed class and theoretical onset")
    fig.set_size_inches(9.6, 8.0)  # plot_phase keeps its legend below the panels at any size
    _save(fig, path)


def pendulum(path: Path) -> None:
    """Fig. 4: the elastic inverted pendulum, x₁(t) for three α, MP at Δt = 0.2, indirect and direct."""
    from ocpstab import MP, solve_indirect
    from ocpstab.direct import solve_direct
    from ocpstab.models import pendulum as pendulum_model
    from ocpstab.plots import plt

    problem = pendulum_model()
    dt, fine = 0.2, 0.0125
    fig, ax = plt.subplots(figsize=(7.2, 3.9))
    for alpha, colour in zip((1e-2, 1e-3, 1e-4), ("tab:blue", "tab:orange", "tab:green")):
        values = {"alpha": alpha}
        coarse = solve_indirect(problem, dt, MP, values)
        direct = solve_direct(problem, dt, MP, values)
        reference = solve_indirect(problem, fine, MP, values)
        ax.plot(reference.t, reference.x[:, 0], "-", color=colour, lw=0.9, alpha=0.45)
        ax.plot(coarse.t, coarse.x[:, 0], "o-", color=colour, ms=3.5, lw=1.3, label=f"α = {alpha:g}")
        ax.plot(direct.t, direct.x[:, 0], "x", color="k", ms=4, mew=0.8)
    ax.plot([], [], "x", color="k", ms=4, mew=0.8, label="direct (Ipopt)")
    ax.plot([], [], "-", color="0.3", lw=0.9, alpha=0.6, label=f"indirect, Δt = {fine:g} (reference)")
    ax.set_title(f"Elastic inverted pendulum: x₁(t), mid-point rule, Δt = {dt:g} (circles: indirect)", fontsize=10)
    ax.set_xlabel("t")
    ax.set_ylabel("x₁ (position of mass 1)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    _save(fig, path)


def zigzag(path: Path) -> None:
    """The period-2 zig-zag: indirect iE above its threshold (smooth) beside below it (alternating)."""
    from ocpstab import IE, solve_indirect
    from ocpstab.models import jellyfish
    from ocpstab.models.jellyfish import alpha_threshold
    from ocpstab.plots import plt

    problem = jellyfish()
    threshold = alpha_threshold(0.0, DT)
    fig, axes = plt.subplots(1, 2, figsize=(9.6, 3.5), sharey=False)
    for ax, alpha, where in ((axes[0], 2 * threshold, "above"), (axes[1], threshold / 2, "below")):
        r = solve_indirect(problem, DT, IE, {"alpha": alpha})
        t = np.linspace(8.0, r.t[-1], 600)
        exact = problem.exact(t, r.params)["u"][:, 0]
        keep = r.t_u >= 8.0
        ax.plot(t, exact, "-", color="k", lw=0.9, alpha=0.6, label="closed form")
        ax.plot(r.t_u[keep], r.u[keep, 0], "o-", color=COLOURS["iE"], ms=3.5, lw=1.1, label="indirect iE")
        ax.set_title(f"α = {alpha:.3g}, {where} α_th,iE = {threshold:.3g}", fontsize=10)
        ax.set_xlabel("t  (last 2 time units of T = 10)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower left")
    axes[0].set_ylabel("control u")
    fig.suptitle(f"jellyfish, implicit Euler, Δt = {DT:g}: the boundary layer at t = T", fontsize=10.5)
    fig.tight_layout()
    _save(fig, path)


def eigenvalues(path: Path) -> None:
    """e₁, e₂ of indirect MP and iE against γΔt, the oscillation threshold and the loss of the dichotomy marked."""
    from ocpstab.models.jellyfish import gamma, indirect_eigenvalues
    from ocpstab.plots import plt

    alphas = np.geomspace(2.8e-4, 100.0, 3000)  # γΔt from 6 down to 0.1
    x = np.array([gamma(a) * DT for a in alphas])
    fig, axes = plt.subplots(1, 2, figsize=(9.6, 3.7), sharey=True)
    for ax, (name, tau) in zip(axes, (("MP", 0.5), ("iE", 0.0))):
        e = np.array([indirect_eigenvalues(tau, DT, a) for a in alphas])
        for k, label in enumerate((r"$e_1$, image of $e^{\gamma t}$", r"$e_2$, image of $e^{-\gamma t}$")):
            y = e[:, k].copy()
            y[np.abs(y) > 60] = np.nan  # the pole at γΔt = 1/(1 − τ)
            ax.plot(x, y, ("-", "--")[k], color=COLOURS[name], lw=1.5, label=label)
        onset = 1.0 / max(tau, 1.0 - tau)
        ax.axvline(onset, color="tab:red", ls=":", lw=1.4, label=f"oscillation below α_th: γΔt = {onset:g}")
        if abs(1 - 2 * tau) > 0:
            lost = 2.0 / abs(1 - 2 * tau)
            ax.axvspan(lost, x.max(), color="tab:red", alpha=0.08, label=f"dichotomy lost: γΔt > {lost:g}")
        ax.axhspan(-1.0, 1.0, color="0.5", alpha=0.12, lw=0, label="unit disc |e| < 1")
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_yscale("symlog", linthresh=1.0)
        ax.set_ylim(-60, 60)
        ax.set_xlim(0, x.max())
        ax.set_title(f"indirect {name} (τ = {tau:g})", fontsize=10)
        ax.set_xlabel("γΔt")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7.5, loc="upper right")  # above |e| = 1 right of the pole: no curve there
    axes[0].set_ylabel("eigenvalue")
    fig.tight_layout()
    _save(fig, path)


def comparison(path: Path) -> None:
    """Indirect and direct iE at α = 3e-3, Δt = 0.1, beside the closed form (``ocpstab.plots.plot_solutions``)."""
    from ocpstab.compare import compare
    from ocpstab.models import jellyfish
    from ocpstab.plots import plot_solutions

    problem = jellyfish()
    c = compare(problem, DT, 0.0, {"alpha": 3e-3})
    fig = plot_solutions(
        [c.indirect, c.direct],
        problem=problem,
        title=f"jellyfish, iE, α = 3e-3, Δt = {DT:g}: indirect oscillates, direct does not",
    )
    _save(fig, path)


def first_solve(path: Path) -> None:
    """The first solve of the home page and getting-started: `Result.plot` of indirect MP, α = 1e-2, Δt = 0.1."""
    from ocpstab import MP, solve_indirect
    from ocpstab.models import jellyfish

    problem = jellyfish()
    result = solve_indirect(problem, dt=DT, scheme=MP, params={"alpha": 1e-2})
    fig = result.plot(problem)
    fig.set_size_inches(8.0, 6.0)
    fig.tight_layout()
    _save(fig, path)


#: File name in docs/figures/ → the function that draws it.
FIGURES: dict[str, Callable[[Path], None]] = {
    "spectrum.png": spectrum,
    "velocity.png": velocity,
    "phase.png": phase,
    "pendulum.png": pendulum,
    "zigzag.png": zigzag,
    "eigenvalues.png": eigenvalues,
    "comparison.png": comparison,
    "first-solve.png": first_solve,
}


# ---------------------------------------------------------------------- the reproduction's and the examples' figures
def _study(name: str) -> Callable[[Path], None]:
    """A stage of `ocpstab reproduce` on its quick grids (the same code, coarser), written into `folder`."""

    def run(folder: Path) -> None:
        from ocpstab.paper.plan import QUICK

        if name == "bounds":
            from ocpstab.paper.bounds import bounds_study

            bounds_study(folder, QUICK, jobs=1)
        elif name == "rk":
            from ocpstab.paper.rk import rk_study

            rk_study(folder, QUICK, jobs=1)
        elif name == "heat":
            from ocpstab.paper.heat import heat_study

            heat_study(folder, QUICK, jobs=1)
        elif name == "fig4":
            from ocpstab.paper.pendulum_report import reproduce_fig4

            reproduce_fig4(folder, QUICK)

    return run


def _example(script: str) -> Callable[[Path], None]:
    """An example script of examples/, run as a reader runs it, with its output folder."""

    def run(folder: Path) -> None:
        root = Path(__file__).resolve().parents[2]
        env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONPATH": str(root)}
        proc = subprocess.run(
            [sys.executable, str(root / "examples" / script), str(folder)],
            cwd=root,
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )
        if proc.returncode != 0:
            raise PluginError(f"examples/{script} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")

    return run


#: A producer of several figures (a reproduction stage, an example script) → the PNGs it writes that the pages
#: show, each copied into docs/figures/ under the same name.
PRODUCERS: dict[str, tuple[Callable[[Path], None], tuple[str, ...]]] = {
    "bounds": (_study("bounds"), ("fig5_bounds.png",)),
    "rk": (_study("rk"), ("rk_phase.png",)),
    "heat": (_study("heat"), ("heat_phase.png", "heat_ringing.png")),
    "fig4": (_study("fig4"), ("fig4_pendulum.png", "fig4_onset.png")),
    "examples/jellyfish_indirect.py": (_example("jellyfish_indirect.py"), ("jellyfish_indirect.png",)),
    "examples/tau_family.py": (_example("tau_family.py"), ("tau_family.png",)),
    "examples/user_model.py": (_example("user_model.py"), ("user_model.png",)),
    "examples/jellyfish_direct_vs_indirect.py": (
        _example("jellyfish_direct_vs_indirect.py"),
        ("jellyfish_direct_vs_indirect.png",),
    ),
    "examples/rk_orders.py": (_example("rk_orders.py"), ("rk_orders.png",)),
}


def _produce(name: str, out: Path) -> None:
    fn, pngs = PRODUCERS[name]
    with tempfile.TemporaryDirectory(prefix="ocpstab-figures-") as tmp:
        fn(Path(tmp))
        for png in pngs:
            found = sorted(Path(tmp).rglob(png))
            if not found:
                raise PluginError(f"{name} wrote no {png}")
            shutil.copyfile(found[0], out / f".{png}.tmp")
            (out / f".{png}.tmp").replace(out / png)


# ---------------------------------------------------------------------- the build
def _legend_below(fig, ncol: int) -> None:
    """Replace the legends of the panels by one legend under them, each label once, covering no data."""
    handles: dict[str, object] = {}
    for ax in fig.axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(label, handle)
        if ax.get_legend() is not None:
            ax.get_legend().remove()
    rows = -(-len(handles) // ncol)
    fig.legend(handles.values(), handles.keys(), loc="lower center", ncol=ncol, fontsize=8.5, frameon=False)
    fig.tight_layout(rect=(0, 0.045 * rows * 4.0 / fig.get_size_inches()[1], 1, 1))


def _save(fig, path: Path) -> None:
    from ocpstab.plots import plt

    tmp = path.with_name(f".{path.name}.tmp")
    fig.savefig(tmp, dpi=DPI, format="png")
    plt.close(fig)
    tmp.replace(path)


def _import_ocpstab(root: Path) -> None:
    """Import ocpstab from this checkout (not an installed copy of another version)."""
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    import matplotlib

    matplotlib.use("Agg")
    import ocpstab

    where = Path(ocpstab.__file__).resolve().parent
    if where != root / "ocpstab":
        raise PluginError(f"the figures must be drawn by the ocpstab of {root}, but ocpstab was imported from {where}")


def newest_source(root: Path) -> float:
    """Modification time of the newest file the figures depend on."""
    paths = [Path(__file__).resolve(), *(root / "ocpstab").rglob("*.py"), *(root / "examples").rglob("*.py")]
    return max(p.stat().st_mtime for p in paths)


def on_pre_build(config: MkDocsConfig) -> None:
    root = Path(config.config_file_path).resolve().parent
    out = Path(config.docs_dir) / "figures"
    out.mkdir(exist_ok=True)
    _import_ocpstab(root)
    newest = newest_source(root)
    stale = [name for name in FIGURES if not (out / name).is_file() or (out / name).stat().st_mtime <= newest]
    start = time.perf_counter()
    for name in stale:
        t0 = time.perf_counter()
        FIGURES[name](out / name)
        log.debug("figure %s drawn in %.2f s", name, time.perf_counter() - t0)
    produced = [
        name
        for name, (_, pngs) in PRODUCERS.items()
        if any(not (out / png).is_file() or (out / png).stat().st_mtime <= newest for png in pngs)
    ]
    for name in produced:
        _produce(name, out)
    if stale or produced:
        log.info("figures: drew %s in %.1f s", ", ".join(stale + produced), time.perf_counter() - start)
