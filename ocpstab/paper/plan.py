"""The grids of a reproduction run: the paper's (`FULL`) and a coarse one for tests and docs (`QUICK`)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["FULL", "QUICK", "Plan"]


@dataclass(frozen=True)
class Plan:
    """Every grid, range and tolerance one run of `reproduce` uses.

    Attributes
    ----------
    name : str
        ``"full"`` or ``"quick"``.
    fig1_alphas : int
        α points of Fig. 1's closed-form curves on [1e-5, 1].
    fig1_samples : int
        α points at which Fig. 1 forms the numeric transfer matrix.
    phase_alpha, phase_dt : (lo, hi, n)
        The log-spaced (α, Δt) grid of the Fig. 3 sweep.
    phase_theory_points : int
        Δt points of each theoretical onset curve of Fig. 3.
    onset_dts : tuple of float
        Δt of the jellyfish's observed-against-theory onsets (must hold 0.1, the paper's Δt).
    onset_rtol : float
        Relative width to which those onsets are bisected.
    order_dts : tuple of float
        Δt of the convergence-order regression (jellyfish, α = 0.1).
    pendulum_reference_dt : float
        Step of Fig. 4's fine reference solution.
    pendulum_onset_dts : tuple of float
        Δt of the pendulum's onset table (must hold 0.2, the paper's Δt).
    pendulum_onset_points : int
        α points of each pendulum onset sweep on [1e-4, 1e-1].
    pendulum_onset_rtol : float
        Relative width to which the pendulum onsets are bisected.
    pendulum_convergence_dts : tuple of float
        Δt of the pendulum's convergence study, each a multiple of
    pendulum_convergence_ref_dt : float
        the step of its fine reference.
    bounds_order_dts : tuple of float
        Δt of the bounded jellyfish's error study against its continuous solution.
    bounds_phase_alpha, bounds_phase_dt : (lo, hi, n)
        The grid of the phase diagram with a control bound.
    jobs : int or None
        Default worker processes for the sweep (None: the CPU count).
    rk_order_levels : int
        Step sizes (each half the previous) of each Runge–Kutta preset's order regression.
    rk_onset_alpha : (float, float)
        The α range of the Runge–Kutta onsets (Δt = 0.1).
    rk_onset_rtol : float
        Relative width to which those onsets are bisected.
    rk_phase_alpha, rk_phase_dt : (lo, hi, n)
        The jellyfish's grid of the Runge–Kutta phase panels.
    rk_pendulum_alpha, rk_pendulum_dt : (lo, hi, n)
        The pendulum's grid of the Runge–Kutta phase panels.
    heat_nx, heat_dt, heat_alphas
        The heat section's grid, step and control weights of its side-by-side table (T = 1).
    heat_bound_nx, heat_bound_factors, heat_bound_steps
        The (nx, Δt) diagram: each nx solved at Δt ≈ factor · 2/γ_nx on T = steps · 2/γ_nx.
    heat_phase_alpha, heat_phase_direct_alpha, heat_phase_dt, heat_phase_T
        The (α, Δt) sweep at heat_nx (indirect MP and iE; direct iE on its own α range) on the horizon T.
    heat_single_threaded_blas : bool
        Solve the heat section in a fresh interpreter with its BLAS on one thread (see `heat_study`).
    """

    name: str = "full"
    fig1_alphas: int = 400
    fig1_samples: int = 16
    phase_alpha: tuple[float, float, int] = (1e-5, 1.0, 26)
    phase_dt: tuple[float, float, int] = (0.01, 0.5, 18)
    phase_theory_points: int = 24
    onset_dts: tuple[float, ...] = (0.02, 0.05, 0.1, 0.2)
    onset_rtol: float = 2e-3
    order_dts: tuple[float, ...] = (0.05, 0.025, 0.0125, 0.00625, 0.003125)
    pendulum_reference_dt: float = 0.0125
    pendulum_onset_dts: tuple[float, ...] = (0.4, 0.2, 0.1, 0.05)
    pendulum_onset_points: int = 13
    pendulum_onset_rtol: float = 0.01
    pendulum_convergence_dts: tuple[float, ...] = (0.2, 0.1, 0.05, 0.025)
    pendulum_convergence_ref_dt: float = 0.003125
    bounds_order_dts: tuple[float, ...] = (0.05, 0.025, 0.0125, 0.00625)
    bounds_phase_alpha: tuple[float, float, int] = (1e-5, 1.0, 10)
    bounds_phase_dt: tuple[float, float, int] = (0.04, 0.5, 6)
    jobs: int | None = None
    rk_order_levels: int = 3
    rk_onset_alpha: tuple[float, float] = (1e-6, 0.1)
    rk_onset_rtol: float = 1e-3
    rk_phase_alpha: tuple[float, float, int] = (1e-5, 1.0, 8)
    rk_phase_dt: tuple[float, float, int] = (0.04, 0.5, 4)
    rk_pendulum_alpha: tuple[float, float, int] = (1e-4, 1e-1, 4)
    rk_pendulum_dt: tuple[float, float, int] = (0.1, 0.2, 2)
    heat_nx: int = 50
    heat_dt: float = 0.02
    heat_alphas: tuple[float, ...] = (1e-2, 1e-6)
    heat_bound_nx: tuple[int, ...] = (5, 10, 20, 50)
    heat_bound_factors: tuple[float, ...] = (0.4, 0.8, 1.25, 2.5)
    heat_bound_steps: int = 16
    heat_phase_alpha: tuple[float, float, int] = (1e-9, 1e-3, 4)
    heat_phase_direct_alpha: tuple[float, float, int] = (1e-5, 1e-3, 2)
    heat_phase_dt: tuple[float, float, int] = (8e-5, 5e-4, 4)
    heat_phase_T: float = 3e-3
    heat_single_threaded_blas: bool = True

    @property
    def quick(self) -> bool:
        """Whether this is the coarse plan."""
        return self.name != "full"


FULL = Plan()
"""The paper's resolution: what ``ocpstab reproduce`` runs."""

QUICK = Plan(
    name="quick",
    fig1_alphas=120,
    fig1_samples=6,
    phase_alpha=(1e-5, 1.0, 8),
    phase_dt=(0.02, 0.5, 4),
    phase_theory_points=6,
    onset_dts=(0.1,),
    onset_rtol=2e-2,
    order_dts=(0.05, 0.025, 0.0125),
    pendulum_reference_dt=0.05,
    pendulum_onset_dts=(0.2,),
    pendulum_onset_points=4,
    pendulum_onset_rtol=0.1,
    pendulum_convergence_dts=(0.2, 0.1),
    pendulum_convergence_ref_dt=0.025,
    bounds_order_dts=(0.05, 0.025),
    bounds_phase_alpha=(1e-5, 1.0, 5),
    bounds_phase_dt=(0.04, 0.5, 3),
    jobs=1,
    rk_order_levels=2,
    rk_onset_alpha=(1e-4, 0.1),
    rk_onset_rtol=2e-2,
    rk_phase_alpha=(1e-5, 1.0, 3),
    rk_phase_dt=(0.1, 0.5, 2),
    rk_pendulum_alpha=(1e-2, 1e-1, 2),
    rk_pendulum_dt=(0.2, 0.4, 2),
    heat_nx=10,
    heat_alphas=(1e-2, 1e-6),
    heat_bound_nx=(5, 10),
    heat_bound_factors=(0.8, 1.25),
    heat_bound_steps=10,
    heat_phase_alpha=(1e-8, 1e-2, 2),
    heat_phase_direct_alpha=(1e-4, 1e-2, 2),
    heat_phase_dt=(2e-3, 8e-3, 2),
    heat_phase_T=4.8e-2,
    heat_single_threaded_blas=False,
)
"""The same stages and files on coarse grids, in a few seconds (``ocpstab reproduce --quick``)."""
