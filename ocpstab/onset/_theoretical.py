"""The theoretical onset: the α at which the transfer matrix of a linear-quadratic model turns oscillatory."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..kkt import direct_kkt_oscillates
from ..linear.linearise import check_point, linearise_point, nonfinite_error
from ..linear.spectra import classify
from ..problem import Problem
from ..scheme import Scheme
from ._bisection import check_alpha_range, check_rtol, check_scan_factor, log_bisection

__all__ = ["TheoreticalOnset", "theoretical_onset"]


# ---------------------------------------------------------------------- theoretical onset
@dataclass(frozen=True)
class TheoreticalOnset:
    """The α at which an eigenvalue of the transfer matrix crosses to the negative axis.

    Attributes
    ----------
    alpha : float or None
        The largest crossing in the range; None if there is none.
    kind : {"crossing", "always", "never"}
        ``crossing``: oscillatory below `alpha`, not above (up to the range's top);
        ``always``: oscillatory at the top of the range already (no threshold);
        ``never``: not oscillatory anywhere on the scan.
    bracket : tuple of float or None
        (lo, hi) with lo oscillatory and hi not, after bisection.
    alpha_range : tuple of float
    scheme : Scheme
    dt : float
    """

    alpha: float | None
    kind: str
    bracket: tuple[float, float] | None
    alpha_range: tuple[float, float]
    scheme: Scheme
    dt: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready keys."""
        return {
            "alpha": self.alpha,
            "kind": self.kind,
            "bracket": list(self.bracket) if self.bracket else None,
            "alpha_range": list(self.alpha_range),
            "scheme": self.scheme,
            "dt": self.dt,
        }


def theoretical_onset(
    problem: Problem,
    dt: float,
    scheme: Scheme | float | str,
    params: Mapping[str, object] | None = None,
    *,
    alpha_range: tuple[float, float] = (1e-8, 1e4),
    scan_factor: float = 10**0.25,
    rtol: float = 1e-12,
    parameter: str | None = None,
) -> TheoreticalOnset:
    """The theoretical oscillation onset of a linear-quadratic model, found numerically.

    Scans α down from the top of `alpha_range` by `scan_factor` until the transfer matrix
    becomes oscillatory (`ocpstab.linear.spectra.classify`), then bisects in log α on that
    sign function to relative width `rtol` (`log_bisection`).

    Parameters
    ----------
    problem : Problem
        Linear-quadratic.
    dt : float
    scheme : Scheme, float or str
        Indirect scheme (``Scheme(tau).direct_pairing()`` for the direct transcription).
    params : mapping, optional
        Other parameter values (alpha is swept).
    alpha_range : (float, float)
        0 < lo < hi, finite.
    scan_factor : float
        Ratio between scan points, finite and > 1.
    rtol : float
        Relative width of the final bracket, in [1e-12, 1).
    parameter : str, optional
        The parameter varied (default: the model's control weight), see `observed_onset`.

    Returns
    -------
    TheoreticalOnset

    Raises
    ------
    InputError
        For an invalid argument, a nonlinear model, or a model that gives NaN or infinite
        derivatives at a probed α.

    Notes
    -----
    The crossing passes through 0 or ∞ (a pole of the step's implicit part), so the sign
    function, not the eigenvalue, is bisected.  A scheme with node controls (direct only) has no
    one-step map: its onset is where a growing mode of the direct KKT recurrence first alternates
    (`ocpstab.kkt`; for the trapezoid on the jellyfish `ocpstab.tableau.node_control_alpha_threshold`,
    which counts any complex mode and so differs for Hermite–Simpson).  For the
    jellyfish the result is
    `ocpstab.models.jellyfish.alpha_threshold` (indirect) and
    `ocpstab.models.jellyfish.direct_alpha_threshold` (direct pairing).
    """
    problem, dt, scheme, base = check_point(problem, dt, scheme, params, "the theoretical onset")
    lo, hi = check_alpha_range(alpha_range)
    scan_factor, rtol = check_scan_factor(scan_factor), check_rtol(rtol)

    weight = problem.swept_parameter(parameter, "the theoretical onset")

    def oscillatory(alpha: float) -> bool:
        if scheme.node_controls:  # no one-step map: the growing modes of the direct KKT recurrence
            return direct_kkt_oscillates(problem, dt, scheme, problem.values({**base, weight: alpha}))
        lin = linearise_point(problem, dt, scheme, problem.values({**base, weight: alpha}))
        d, c = lin.eigenvalues[0], lin.continuous_eigenvalues[0]
        if lin.nonfinite[0] or np.any(np.isnan(c)):
            raise nonfinite_error(problem, f"(or a singular ∂²H/∂u²) at alpha = {alpha:g}, dt = {dt:g}")
        return classify(d, c, dt).oscillatory

    found = log_bisection(oscillatory, (lo, hi), rtol, scan_factor=scan_factor)
    kind = {"top": "always", "crossing": "crossing"}.get(found.kind, "never")
    bracket = (found.lower, found.upper) if kind == "crossing" else None
    return TheoreticalOnset(found.alpha, kind, bracket, (lo, hi), scheme, dt)
