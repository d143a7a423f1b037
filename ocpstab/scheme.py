"""The τ-scheme, as data shared by the indirect and the direct transcription.

For a step n (from t_{n-1} to t_n) the τ-point of a nodal quantity y is

    y_{n-τ} := τ y_{n-1} + (1 - τ) y_n                      (paper, after Eq. 6)

so τ = 0 is implicit Euler (iE), τ = ½ the mid-point rule (MP) and τ = 1 explicit
Euler (eE).  A *partitioned* scheme evaluates the states at τ and the costates at a
different τ_λ; the direct transcription with state τ is exactly the indirect
partitioned scheme (τ, 1 - τ) (see `ocpstab.direct`).
"""

from __future__ import annotations

import functools
import math
import numbers
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import InputError
from .tableau import PRESETS, ButcherTableau, adjoint_tableau, partitioned_order

__all__ = [
    "CONTROLS",
    "EE",
    "IE",
    "MP",
    "RK_SCHEME_NAMES",
    "RKScheme",
    "Scheme",
    "as_scheme",
    "as_tau_scheme",
    "scheme_from_dict",
    "tableau_dict",
]

_NAMES = {0.0: "iE", 0.5: "MP", 1.0: "eE"}


def _check_tau(value: object, argument: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"`{argument}` must be a number in [0, 1], got {value!r}")
    tau = float(value)
    if not math.isfinite(tau) or not 0.0 <= tau <= 1.0:
        raise InputError(f"`{argument}` must be a number in [0, 1], got {value!r}")
    return tau


@dataclass(frozen=True)
class Scheme:
    """A (possibly partitioned) τ-scheme.

    Parameters
    ----------
    tau : float
        Weight of the previous node in the state τ-point, in [0, 1].
    tau_costate : float, optional
        Weight of the previous node in the costate τ-point.  ``None`` (default)
        means the same as `tau`: the paper's Eq. 6.

    Notes
    -----
    The local order of accuracy is 2 for the unpartitioned mid-point rule and 1
    for every other member of the family.
    """

    tau: float
    tau_costate: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "tau", _check_tau(self.tau, "tau"))
        if self.tau_costate is not None:
            tau_lam = _check_tau(self.tau_costate, "tau_costate")
            # one scheme, one value: Scheme(0.5, 0.5) is Scheme(0.5) (equal, same hash, same name)
            object.__setattr__(self, "tau_costate", None if tau_lam == self.tau else tau_lam)

    @property
    def tau_x(self) -> float:
        """Weight of the previous node in the state τ-point."""
        return self.tau

    @property
    def tau_lam(self) -> float:
        """Weight of the previous node in the costate τ-point."""
        return self.tau if self.tau_costate is None else self.tau_costate

    @property
    def is_partitioned(self) -> bool:
        """True when states and costates use different τ."""
        return self.tau_lam != self.tau_x

    @property
    def order(self) -> int:
        """Order of accuracy of the scheme (2 for MP, 1 otherwise)."""
        return 2 if self.tau_x == 0.5 and self.tau_lam == 0.5 else 1

    @property
    def name(self) -> str:
        """Short name: ``iE``, ``MP``, ``eE``, ``tau=0.25`` or ``tau=(0, 1)``."""
        if not self.is_partitioned:
            return _NAMES.get(self.tau, f"tau={self.tau:g}")
        return f"tau=({self.tau_x:g}, {self.tau_lam:g})"

    #: The kind of step (`ocpstab._step` builds one step per kind and number of stages).
    kind = "tau"
    #: The τ-scheme's one stage is written through the nodes (x_{n−τ}).
    stages = 1
    #: Its control is per step (no controls at the nodes, see `RKScheme`).
    node_controls = False

    def coefficients(self) -> np.ndarray:
        """The scheme's entries of the parameter vector P = [Δt, τ, τ_λ, p]: [τ, τ_λ]."""
        return np.array([self.tau_x, self.tau_lam])

    def control_times(self, t: np.ndarray, dt: float) -> np.ndarray:
        """Times of the controls, one per step: the state τ-points t_n − τΔt."""
        return t[1:] - self.tau_x * dt

    def multiplier_times(self, t: np.ndarray, dt: float) -> np.ndarray:
        """Times of a direct transcription's multipliers μ_n: the costate τ-points t_n − (1 − τ)Δt."""
        return t[1:] - (1.0 - self.tau_x) * dt

    def direct_pairing(self) -> Scheme:
        """The indirect scheme equivalent to the direct transcription with this state τ.

        Returns
        -------
        Scheme
            ``Scheme(tau, 1 - tau)``.
        """
        return Scheme(self.tau_x, 1.0 - self.tau_x)

    def state_scheme(self) -> Scheme:
        """The unpartitioned scheme of the state τ: `Scheme(tau)`."""
        return Scheme(self.tau_x)

    def direct_scheme(self) -> Scheme:
        """The scheme a direct transcription solves with: `Scheme(tau)`.

        Raises
        ------
        InputError
            When the costate τ is neither τ nor the direct pairing's 1 − τ.
        """
        if self.is_partitioned and not math.isclose(self.tau_lam, 1.0 - self.tau_x, abs_tol=1e-15):
            raise InputError(
                f"`scheme`: the direct transcription pairs state τ = {self.tau_x:g} with costate τ = "
                f"{1 - self.tau_x:g}; got tau_costate = {self.tau_lam:g}"
            )
        return Scheme(self.tau_x)

    def to_dict(self) -> dict[str, Any]:
        """``{"tau", "tau_costate", "name"}`` (the JSON form)."""
        return {"tau": self.tau_x, "tau_costate": self.tau_lam, "name": self.name}


IE = Scheme(0.0)
MP = Scheme(0.5)
EE = Scheme(1.0)


# ---------------------------------------------------------------------- Runge–Kutta schemes
#: The Runge–Kutta preset names `as_scheme` and `RKScheme` accept (besides ``NAME/COSTATE``).
RK_SCHEME_NAMES = (*PRESETS, "trapezoidal", "hermite-simpson")

_RK_ALIASES = {"trapezoidal": "lobatto2", "trapezoid": "lobatto2", "hermite-simpson": "lobatto3"}

#: Two tableaux closer than this (entrywise) are one: the costate tableau of `RKScheme` is then None.
SAME_TABLEAU_TOL = 1e-14

#: Where a Runge–Kutta scheme's controls live (`RKScheme.controls`).
CONTROLS = ("stages", "nodes")

#: The suffix of a preset name that asks for node controls (``trapezoidal-nodes``, ``lobatto3-nodes``).
NODES_SUFFIX = "-nodes"


def _check_controls(value: object, tab: ButcherTableau) -> str:
    """`controls` of an `RKScheme`: ``"stages"`` or ``"nodes"`` (the latter only with stages at both nodes)."""
    if not isinstance(value, str) or value.strip().lower() not in CONTROLS:
        raise InputError(f"`controls` must be one of {', '.join(CONTROLS)}, got {value!r}")
    controls = value.strip().lower()
    if controls == "nodes" and not (
        tab.stages >= 2 and abs(tab.c[0]) <= SAME_TABLEAU_TOL and abs(tab.c[-1] - 1.0) <= SAME_TABLEAU_TOL
    ):
        raise InputError(
            f"`controls` = 'nodes' needs a tableau whose first stage is at t_(n-1) and last at t_n (c_1 = 0, "
            f"c_s = 1, as trapezoidal and hermite-simpson), got {tab.name} with c = {np.round(tab.c, 6).tolist()}"
        )
    return controls


def _rk_name(name: str) -> str | None:
    key = name.strip().lower().replace("_", "-")
    key = _RK_ALIASES.get(key, key)
    return key if key in PRESETS else None


def _tableau(value: object, argument: str) -> ButcherTableau:
    if isinstance(value, ButcherTableau):
        return value
    if isinstance(value, str) and _rk_name(value) is not None:
        return PRESETS[_rk_name(value)]  # type: ignore[index]
    extra = ', "adjoint"' if argument == "costate" else ""
    raise InputError(
        f"`{argument}` must be a ButcherTableau or a Runge-Kutta preset name ({', '.join(RK_SCHEME_NAMES)}{extra}), "
        f"got {value!r}"
    )


@functools.lru_cache(maxsize=256)
def _pair_order(tableau: ButcherTableau, costate: ButcherTableau) -> int:
    return partitioned_order(tableau, costate)


@dataclass(frozen=True)
class RKScheme:
    """A Runge–Kutta (collocation) scheme: a Butcher tableau for the states and one for the costates.

    Parameters
    ----------
    tableau : ButcherTableau or str
        The states' tableau (A, b, c), or a preset name (``gauss2``, ``radau3``, ``hermite-simpson``, …).
    costate : ButcherTableau, str or None
        The costates' tableau (Ā, b̄) of the indirect scheme.  None (default): the same tableau, what
        optimising and then integrating both equations with one method gives.  ``"adjoint"``: Hager's
        transformed adjoint ā_ij = b_j − b_j a_ji / b_i (`ocpstab.tableau.adjoint_tableau`), the pairing
        of the direct transcription.  It must have as many stages as `tableau`.  A costate tableau
        within `SAME_TABLEAU_TOL` of `tableau` is `tableau` (stored as None: for Gauss the adjoint is
        the tableau itself).
    controls : {"stages", "nodes"}
        ``"stages"`` (default): one control per stage and step, U_{n,i}.  ``"nodes"``: the controls at the
        first and last stage are one unknown per node, shared by the end of step n and the start of step
        n + 1 (U_{n,s} = U_{n+1,1} = u_n), the interior stages keep theirs — trapezoidal and Hermite–Simpson
        with controls at the nodes (and the midpoint), as Betts, GPOPS, ICLOCS and Moco transcribe them.
        Only for tableaux with c_1 = 0 and c_s = 1, and only for the direct method (docs/theory-rk.md,
        "Controls at the nodes").

    Notes
    -----
    One step carries s stages X_i (states), Λ_i (costates) and U_i (controls), stage i at
    t_{n−1} + c_i Δt; see `ocpstab._step` for the equations.  `RKScheme(tau_tableau(tau))` is the
    τ-scheme written with its stage as an unknown: the same solution as `Scheme(tau)` to round-off.

    Raises
    ------
    InputError
        For a tableau that is not one, a costate tableau with another number of stages, one whose
        weights are not those of `tableau` (the step's costate update and the cost share the weights), or
        node controls with a tableau without stages at both nodes.

    Examples
    --------
    >>> import numpy as np
    >>> from ocpstab import RKScheme, solve
    >>> from ocpstab.models import jellyfish
    >>> gauss2 = RKScheme("gauss2")
    >>> gauss2.stages, gauss2.order
    (2, 4)
    >>> problem = jellyfish()
    >>> fine = solve(problem, 0.05, gauss2, {"alpha": 1e-2})
    >>> coarse = solve(problem, 0.1, gauss2, {"alpha": 1e-2})
    >>> exact = {dt: problem.exact(r.t, r.params)["x"] for dt, r in ((0.05, fine), (0.1, coarse))}
    >>> rate = np.log2(np.abs(coarse.x - exact[0.1]).max() / np.abs(fine.x - exact[0.05]).max())
    >>> bool(rate > 3.5)  # fourth order at the nodes
    True
    """

    tableau: ButcherTableau
    costate: ButcherTableau | None = None
    controls: str = "stages"

    def __post_init__(self) -> None:
        tab = _tableau(self.tableau, "tableau")
        object.__setattr__(self, "tableau", tab)
        object.__setattr__(self, "controls", _check_controls(self.controls, tab))
        if self.costate is None:
            return
        if isinstance(self.costate, str) and self.costate.strip().lower() == "adjoint":
            costate = adjoint_tableau(tab)
        else:
            costate = _tableau(self.costate, "costate")
        if costate.stages != tab.stages:
            raise InputError(
                f"`costate`: a costate tableau must have the stages of the state tableau ({tab.name}: "
                f"{tab.stages}), got {costate.name} with {costate.stages}"
            )
        if not np.allclose(costate.b, tab.b, rtol=0.0, atol=SAME_TABLEAU_TOL):
            raise InputError(
                f"`costate`: the costate tableau must have the weights b of the state tableau ({tab.name}: "
                f"{np.round(tab.b, 6).tolist()}), got {costate.name} with {np.round(costate.b, 6).tolist()}"
            )
        object.__setattr__(self, "costate", None if costate.isclose(tab, SAME_TABLEAU_TOL) else costate)

    kind = "rk"

    @property
    def stages(self) -> int:
        """Number of stages s."""
        return self.tableau.stages

    @property
    def costate_tableau(self) -> ButcherTableau:
        """The costates' tableau (the state tableau when `costate` is None)."""
        return self.tableau if self.costate is None else self.costate

    @property
    def is_partitioned(self) -> bool:
        """True when the costates use another tableau."""
        return self.costate is not None

    @property
    def order(self) -> int:
        """Order of the (partitioned) scheme, counted on the (bicoloured) rooted trees up to 6."""
        if self.costate is None:
            return int(self.tableau.order)
        return _pair_order(self.tableau, self.costate)

    @property
    def node_controls(self) -> bool:
        """True when the controls at the nodes are shared by the two steps (``controls="nodes"``)."""
        return self.controls == "nodes"

    @property
    def name(self) -> str:
        """``gauss2``; ``radau2/adjoint`` with Hager's adjoint; ``lobatto3/lobatto-iiib3`` with another tableau.

        Node controls append ``-nodes`` to the state tableau's name (``lobatto2-nodes/adjoint``); every name
        is accepted back by `as_scheme`.
        """
        state = self.tableau.name + (NODES_SUFFIX if self.node_controls else "")
        if self.costate is None:
            return state
        if self.costate.isclose(adjoint_tableau(self.tableau), SAME_TABLEAU_TOL):
            return f"{state}/adjoint"
        return f"{state}/{self.costate.name}"

    def coefficients(self) -> np.ndarray:
        """The scheme's entries of the parameter vector P = [Δt, vec A, b, vec Ā, p] (A row by row)."""
        bar = self.costate_tableau
        return np.concatenate([self.tableau.A.ravel(), self.tableau.b, bar.A.ravel()])

    def control_times(self, t: np.ndarray, dt: float) -> np.ndarray:
        """Times of the stage controls, (N s,): t_{n−1} + c_i Δt, step by step."""
        return (t[:-1, None] + self.tableau.c[None, :] * dt).ravel()

    def multiplier_times(self, t: np.ndarray, dt: float) -> np.ndarray:
        """Times of the direct transcription's stage costates Λ_{n,i}, (N s,): t_{n−1} + c̄_i Δt, c̄ of the adjoint."""
        return self.direct_pairing().stage_costate_times(t, dt)

    def stage_costate_times(self, t: np.ndarray, dt: float) -> np.ndarray:
        """Times of the stage costates Λ_{n,i} of this scheme, (N s,): t_{n−1} + c̄_i Δt, c̄ of `costate_tableau`."""
        return (t[:-1, None] + self.costate_tableau.c[None, :] * dt).ravel()

    def direct_pairing(self) -> RKScheme:
        """The indirect scheme the direct transcription with this tableau is: RKScheme(A, adjoint(A)).

        With node controls, ``RKScheme(A, "adjoint", controls="nodes")``: the (A, Ā) stage equations with the
        control of each node minimising H at the b-weighted mean of its two stage costates (docs/theory-rk.md).
        """
        return RKScheme(self.tableau, "adjoint", self.controls)

    def state_scheme(self) -> RKScheme:
        """The unpartitioned scheme of the state tableau: `RKScheme(tableau)` (with the same `controls`)."""
        return RKScheme(self.tableau, controls=self.controls)

    def direct_scheme(self) -> RKScheme:
        """The scheme a direct transcription solves with: `RKScheme(tableau)`.

        Raises
        ------
        InputError
            When the costate tableau is neither the tableau nor its adjoint (the direct pairing).
        """
        if self.costate is not None and self.costate != self.direct_pairing().costate:
            raise InputError(
                f"`scheme`: the direct transcription with {self.tableau.name} pairs the costates with its adjoint "
                f"tableau ({self.tableau.name}/adjoint); got costate tableau {self.costate.name}"
            )
        return RKScheme(self.tableau, controls=self.controls)

    def to_dict(self) -> dict[str, Any]:
        """``{"tau": None, "tau_costate": None, "name", "tableau", "controls"}``, the tableau as in `tableau_dict`."""
        return {
            "tau": None,
            "tau_costate": None,
            "name": self.name,
            "tableau": tableau_dict(self),
            "controls": self.controls,
        }


def _one_tableau(t: ButcherTableau) -> dict[str, Any]:
    return {"name": t.name, "A": t.A.tolist(), "b": t.b.tolist(), "c": t.c.tolist()}


def tableau_dict(scheme: Scheme | RKScheme) -> dict[str, Any] | None:
    """The JSON form of a scheme's tableaux: ``{"name", "A", "b", "c", "costate": {…}}``; None for a τ-scheme."""
    if not isinstance(scheme, RKScheme):
        return None
    return {**_one_tableau(scheme.tableau), "costate": _one_tableau(scheme.costate_tableau)}


def scheme_from_dict(value: Any) -> Scheme | RKScheme:
    """The scheme of a `to_dict` mapping (``tau``/``tau_costate`` or ``tableau``)."""
    tab = value.get("tableau")
    if tab is None:
        return Scheme(value["tau"], value["tau_costate"])

    def read(d: Any) -> ButcherTableau:
        return ButcherTableau(
            np.asarray(d["A"], dtype=float),
            np.asarray(d["b"], dtype=float),
            np.asarray(d["c"], dtype=float),
            str(d["name"]),
        )

    costate = read(tab["costate"]) if tab.get("costate") is not None else None
    return RKScheme(read(tab), costate, value.get("controls") or "stages")


def as_scheme(scheme: Scheme | RKScheme | float | str) -> Scheme | RKScheme:
    """Turn a scheme, a τ value or a name into a scheme.

    ``iE``, ``MP``, ``eE`` and numbers are τ-schemes (`Scheme`); a Runge–Kutta preset name
    (`RK_SCHEME_NAMES`: ``gauss1`` … ``gauss3``, ``radau1`` … ``radau3``, ``lobatto2``,
    ``lobatto3``, ``trapezoidal``, ``hermite-simpson``, ``lobatto-iiib2``, ``lobatto-iiib3``) is the
    `RKScheme` of that tableau, and ``NAME/COSTATE`` (``radau2/adjoint``, ``lobatto3/lobatto-iiib3``)
    the partitioned one.  ``NAME-nodes`` (``trapezoidal-nodes``, ``hermite-simpson-nodes``) is the
    scheme with controls at the nodes, ``RKScheme(NAME, controls="nodes")``.

    Raises
    ------
    InputError
        If `scheme` is none of these; the message lists the valid names.
    """
    if isinstance(scheme, (Scheme, RKScheme)):
        return scheme
    if isinstance(scheme, str):
        presets = {"ie": IE, "mp": MP, "ee": EE}
        key = scheme.strip().lower()
        if key in presets:
            return presets[key]
        state, _, costate = key.partition("/")
        controls = "stages"
        if state.endswith(NODES_SUFFIX) and _rk_name(state[: -len(NODES_SUFFIX)]) is not None:
            state, controls = state[: -len(NODES_SUFFIX)], "nodes"
        if _rk_name(state) is not None:
            return RKScheme(state, costate or None, controls)
        try:
            return Scheme(float(key))
        except ValueError:
            raise InputError(
                f"`tau` must be a number in [0, 1] or one of iE, MP, eE, got {scheme!r} (a Runge-Kutta scheme is "
                f"one of {', '.join(RK_SCHEME_NAMES)}, or NAME/adjoint, NAME/COSTATE_NAME, NAME-nodes)"
            ) from None
    return Scheme(scheme)  # type: ignore[arg-type]


def as_tau_scheme(value: Scheme | float | str) -> Scheme:
    """A τ-scheme from a Scheme, a τ value or ``iE``, ``MP``, ``eE`` (a Runge–Kutta name refused).

    Raises
    ------
    InputError
        Naming `tau`, when `value` is not a τ-scheme.
    """
    head = value.partition("/")[0].strip().lower() if isinstance(value, str) else ""
    if isinstance(value, str) and _rk_name(head.removesuffix(NODES_SUFFIX)) is not None:
        raise InputError(
            f"`tau` must be a number in [0, 1] or one of iE, MP, eE, got {value!r} (give a Runge-Kutta "
            "scheme as `scheme`, --scheme on the command line)"
        )
    scheme = as_scheme(value)
    if not isinstance(scheme, Scheme):
        raise InputError(f"`tau` must be a number in [0, 1] or one of iE, MP, eE, got {value!r}")
    return scheme


def tau_point(previous, following, tau):
    """The τ-point τ·previous + (1 − τ)·following (works on numbers, arrays and CasADi symbols)."""
    return tau * previous + (1 - tau) * following
