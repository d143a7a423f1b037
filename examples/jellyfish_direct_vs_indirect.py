"""Direct versus indirect on the jellyfish, and why they differ for iE: direct τ is indirect (τ, 1 − τ).

For τ = ½ and τ = 0 at α = 1e-3, Δt = 0.1, prints the max differences of v and u
between the direct solve (Ipopt) and (a) the indirect solve with the same τ and
(b) the indirect *partitioned* scheme with τ for the states and 1 − τ for the costates
(``Scheme.direct_pairing()``).  Expected: MP agrees with both (to solver tolerance);
direct iE differs from indirect iE by O(1) but equals the partitioned (0, 1) scheme.
Also prints the differences reported by ``ocpstab.compare.compare``.  Saves
``jellyfish_direct_vs_indirect.png``.

Needs ``ocpstab.direct`` (issue 3); prints ``skipped: ...`` and exits 0 without it.

Run: ``python examples/jellyfish_direct_vs_indirect.py [OUTPUT_DIR]``.
"""

from __future__ import annotations

import numpy as np
from _shared import require, reversals, save

require("ocpstab.direct", "issue 3: direct transcription")

import ocpstab  # noqa: E402
from ocpstab.direct import solve_direct  # noqa: E402
from ocpstab.models import jellyfish  # noqa: E402
from ocpstab.plots import plt  # noqa: E402


def main() -> None:
    problem = jellyfish()
    dt, alpha = 0.1, 1e-3
    params = {"alpha": alpha}
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    print(f"jellyfish, alpha = {alpha:g}, dt = {dt}")
    print(
        f"{'tau':>4} {'|dv| same tau':>14} {'|du| same tau':>14} {'|dv| (tau,1-tau)':>17} {'|du| (tau,1-tau)':>17}"
        f" {'rev. direct':>11} {'rev. indirect':>13}"
    )
    for ax, scheme in zip(axes, (ocpstab.MP, ocpstab.IE)):
        direct = solve_direct(problem, dt, scheme, params)
        same = ocpstab.solve_indirect(problem, dt, scheme, params)
        paired = ocpstab.solve_indirect(problem, dt, scheme.direct_pairing(), params)
        print(
            f"{scheme.tau_x:4g} {np.max(np.abs(direct.x - same.x)):14.2e} {np.max(np.abs(direct.u - same.u)):14.2e} "
            f"{np.max(np.abs(direct.x - paired.x)):17.2e} {np.max(np.abs(direct.u - paired.u)):17.2e} "
            f"{reversals(direct.x[:, 0]):11d} {reversals(same.x[:, 0]):13d}"
        )
        ax.plot(same.t, same.x[:, 0], ".-", ms=3, lw=1, label=f"indirect {scheme.name}")
        ax.plot(direct.t, direct.x[:, 0], "s", ms=3, mfc="none", label=f"direct {scheme.name}")
        ax.plot(paired.t, paired.x[:, 0], "-", lw=0.8, label=f"indirect {paired.scheme.name}")
        tt = np.linspace(0, direct.t[-1], 500)
        ax.plot(tt, problem.exact(tt, direct.params)["x"][:, 0], "k:", lw=1, label="closed form")
        ax.set_title(f"τ = {scheme.tau_x:g}, α = {alpha:g}, Δt = {dt}")
        ax.set_xlabel("t")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_ylabel("v")
    fig.tight_layout()
    save(fig, "jellyfish_direct_vs_indirect.png")
    try:
        from ocpstab.compare import compare
    except ImportError:
        print("ocpstab.compare not available yet (issue 3): comparison layer skipped")
        return
    for scheme in (ocpstab.MP, ocpstab.IE):
        cmp = compare(problem, dt, scheme, params)
        diff = getattr(cmp, "diff", None)
        if diff is None and isinstance(cmp, dict):
            diff = cmp.get("diff")
        print(f"compare {scheme.name}: diff {diff}")


if __name__ == "__main__":
    main()
