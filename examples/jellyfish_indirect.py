"""The jellyfish (paper Sec. 3) solved by the indirect τ-scheme, MP and iE, against the closed form.

Prints the max errors of v, u and λ against the closed form (Eq. 10, corrected) at
Δt = 0.1 for α above and below the thresholds, and the convergence orders measured
at α = 0.1 (expected 2 for MP, 1 for iE).  Saves ``jellyfish_indirect.png``.

Run: ``python examples/jellyfish_indirect.py [OUTPUT_DIR]``.
"""

from __future__ import annotations

import numpy as np
from _shared import reversals, save

import ocpstab
from ocpstab.models import jellyfish
from ocpstab.models.jellyfish import alpha_threshold
from ocpstab.plots import plt


def errors(result, problem):
    ex_x = problem.exact(result.t, result.params)["x"]
    ex_u = problem.exact(result.t_u, result.params)["u"]
    ex_lam = problem.exact(result.t_lam, result.params)["lam"]
    return (
        float(np.max(np.abs(result.x - ex_x))),
        float(np.max(np.abs(result.u - ex_u))),
        float(np.max(np.abs(result.lam - ex_lam))),
    )


def main() -> None:
    problem = jellyfish()
    dt = 0.1
    print(f"jellyfish, paper parameters {problem.defaults}, dt = {dt}")
    print(
        f"closed-form thresholds: alpha_th,MP = {alpha_threshold(0.5, dt):.4g}, "
        f"alpha_th,iE = {alpha_threshold(0.0, dt):.4g}"
    )
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    print(f"{'scheme':>6} {'alpha':>8} {'success':>7} {'err v':>9} {'err u':>9} {'err lam':>9} {'reversals':>9}")
    for ax, scheme in zip(axes, (ocpstab.MP, ocpstab.IE)):
        th = alpha_threshold(scheme.tau_x, dt)
        for alpha in (1e-1, 4 * th, th / 4):
            r = ocpstab.solve_indirect(problem, dt, scheme, {"alpha": alpha})
            ev, eu, el = errors(r, problem)
            print(
                f"{scheme.name:>6} {alpha:8.2e} {r.success!s:>7} {ev:9.2e} {eu:9.2e} {el:9.2e} "
                f"{reversals(r.x[:, 0]):9d}"
            )
            ax.plot(r.t, r.x[:, 0], ".-", ms=3, lw=1, label=f"α = {alpha:.3g}")
            tt = np.linspace(0, r.t[-1], 500)
            ax.plot(tt, problem.exact(tt, r.params)["x"][:, 0], "k:", lw=1)
        ax.set_title(f"indirect {scheme.name}, Δt = {dt} (dotted: closed form)")
        ax.set_xlabel("t")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("v")
    fig.tight_layout()
    save(fig, "jellyfish_indirect.png")

    dts = np.array([0.1, 0.05, 0.025, 0.0125])
    for scheme in (ocpstab.MP, ocpstab.IE):
        errs = [errors(ocpstab.solve_indirect(problem, float(h), scheme, {"alpha": 0.1}), problem)[0] for h in dts]
        slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
        print(
            f"convergence at alpha = 0.1, {scheme.name}: errors {', '.join(f'{e:.2e}' for e in errs)}; "
            f"slope {slope:.3f} (expected {scheme.order})"
        )


if __name__ == "__main__":
    main()
