"""The elastic inverted pendulum (paper Sec. 4, Fig. 4): x₁(t) for α = 1e-2, 1e-3, 1e-4.

Solves the mid-point scheme at Δt = 0.2, indirect (rootfinder with continuation in α)
and direct (Ipopt), and prints for each α the status, the cost, the residual and the
oscillation index of x₁ and u (`ocpstab.oscillation.oscillation_index`; growing as α
falls: smooth at 1e-2, a kink at 1e-3, oscillation at 1e-4).  Saves ``pendulum.png``.

Run: ``python examples/pendulum.py [OUTPUT_DIR]``.
"""

from __future__ import annotations

from _shared import save

import ocpstab
from ocpstab.models import load_model
from ocpstab.oscillation import oscillation_index
from ocpstab.plots import plt


def main() -> None:
    problem = load_model("pendulum")
    dt = 0.2
    solvers = {"indirect": ocpstab.solve_indirect, "direct": ocpstab.solve_direct}
    fig, axes = plt.subplots(1, len(solvers), figsize=(5.5 * len(solvers), 4), squeeze=False, sharey=True)
    print(f"pendulum {problem.defaults}, MP, dt = {dt}")
    print(f"{'method':>8} {'alpha':>7} {'status':>16} {'cost':>12} {'residual':>9} {'osc x1':>7} {'osc u':>7}")
    for ax, (method, solve) in zip(axes[0], solvers.items()):
        for alpha in (1e-2, 1e-3, 1e-4):
            r = solve(problem, dt, ocpstab.MP, {"alpha": alpha})
            index = oscillation_index(r).per_component
            print(
                f"{method:>8} {alpha:7.0e} {r.status.value:>16} {r.cost:12.6g} {r.residual:9.1e} "
                f"{index['x[0]']:7.3f} {index['u[0]']:7.3f}"
            )
            ax.plot(r.t, r.x[:, 0], ".-", ms=3, lw=1, label=f"α = {alpha:g}")
        ax.set_title(f"{method} MP, Δt = {dt}")
        ax.set_xlabel("t")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0][0].set_ylabel(problem.state_names[0])
    fig.tight_layout()
    save(fig, "pendulum.png")


if __name__ == "__main__":
    main()
