"""The τ family on the jellyfish: the closed-form thresholds α_th(τ), checked by solving above and below them.

For τ ∈ {0, ¼, ½, ¾, 1} at Δt = 0.1, prints α_th(τ) = c²Δt²/(m² − c²b²Δt²) with
c = max(τ, 1 − τ) (from :func:`ocpstab.models.jellyfish.alpha_threshold`), the two
eigenvalues of the transfer matrix (1 + τγΔt)/(1 − (1−τ)γΔt) and
(1 − τγΔt)/(1 + (1−τ)γΔt) at α = 2 α_th and α = α_th / 2 (one turns negative below
the threshold), and the number of step-to-step reversals of the computed v (a crude
count: ocpstab's oscillation index lives in ``ocpstab.oscillation``).  Saves
``tau_family.png``: α_th(τ) against τ, and v(t) below the threshold for each τ.

Run: ``python examples/tau_family.py [OUTPUT_DIR]``.
"""

from __future__ import annotations

import numpy as np
from _shared import reversals, save

import ocpstab
from ocpstab.models import jellyfish
from ocpstab.models.jellyfish import alpha_threshold, gamma
from ocpstab.plots import plt


def eigenvalues(tau: float, alpha: float, dt: float) -> tuple[float, float]:
    gdt = gamma(alpha) * dt
    return (1 + tau * gdt) / (1 - (1 - tau) * gdt), (1 - tau * gdt) / (1 + (1 - tau) * gdt)


def main() -> None:
    problem = jellyfish()
    dt = 0.1
    taus = (0.0, 0.25, 0.5, 0.75, 1.0)
    fig, (ax_th, ax_v, ax_end) = plt.subplots(1, 3, figsize=(14, 4), gridspec_kw={"width_ratios": [1.2, 1, 1]})
    grid = np.linspace(0, 1, 201)
    ax_th.semilogy(grid, [alpha_threshold(t, dt) for t in grid], "k-", lw=1.2)
    ax_th.set_xlabel("τ")
    ax_th.set_ylabel("α_th(τ)")
    ax_th.set_title(f"jellyfish threshold, Δt = {dt} (below: oscillatory)")
    ax_th.grid(alpha=0.3, which="both")
    print(f"jellyfish, dt = {dt}: alpha_th(tau) = c^2 dt^2 / (m^2 - c^2 b^2 dt^2), c = max(tau, 1 - tau)")
    print(
        f"{'tau':>5} {'alpha_th':>9} {'alpha':>9} {'eig 1':>8} {'eig 2':>8} {'negative':>8} {'reversals':>9} {'status'}"
    )
    for tau in taus:
        th = alpha_threshold(tau, dt)
        for factor in (2.0, 0.5):
            alpha = factor * th
            e1, e2 = eigenvalues(tau, alpha, dt)
            r = ocpstab.solve_indirect(problem, dt, tau, {"alpha": alpha})
            print(
                f"{tau:5.2f} {th:9.3e} {alpha:9.3e} {e1:8.3f} {e2:8.3f} {min(e1, e2) < 0!s:>8} "
                f"{reversals(r.x[:, 0]):9d} {r.status.value}"
            )
            if factor < 1:
                for ax in (ax_v, ax_end):
                    ax.plot(r.t, r.x[:, 0], ".-", ms=3, lw=0.8, label=f"τ = {tau:g}, α = α_th/2")
        ax_th.plot([tau], [th], "o", ms=5)
    T = problem.defaults["T"]
    for ax, (lo, hi), where in ((ax_v, (0.0, 1.5), "start"), (ax_end, (T - 1.5, T), "end")):
        ax.set_xlim(lo, hi)
        ax.set_xlabel("t")
        ax.set_title(f"v below the threshold: boundary layer at the {where}")
        ax.grid(alpha=0.3)
    ax_v.set_ylabel("v")
    ax_end.set_ylim(17, 22)
    ax_v.legend(fontsize=7)
    fig.tight_layout()
    save(fig, "tau_family.png")
    print(
        "paper: alpha_th,MP = 2.5E-3 and alpha_th,iE = 1.01E-2 at dt = 0.1; "
        f"here {alpha_threshold(0.5, dt):.4g} and {alpha_threshold(0.0, dt):.4g}"
    )


if __name__ == "__main__":
    main()
