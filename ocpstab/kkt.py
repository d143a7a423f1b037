"""The direct transcription's KKT recurrence of a linear-quadratic problem, from the built NLP.

The KKT conditions of the direct NLP of a linear-quadratic problem are linear and, away from the ends,
the same at every step: a recurrence ``E y_{n−1} + F y_n = 0`` on the blocks

    y_n = [node_n, local_n, multipliers of step n]

(node = x, or (x, u) with node controls; local = the step's controls and stages; the multipliers of
the step's constraints).  Its rows are those of step n: its constraints, the stationarity in its local
unknowns, and the stationarity in node_{n−1}, which sums the two steps that meet there.  This is the
theory of every scheme that has no one-step transfer map on (x, λ) — controls at the nodes couple two
steps — and it holds for the Runge–Kutta stage schemes too (the tests check it against their transfer
matrices).  A τ-step with 0 < τ < 1 is refused: its cost at the τ-point couples three blocks.

The blocks are read off the KKT matrix of the built transcription at N = 3 (`ocpstab.methods.direct`:
the constraint Jacobian and the Hessian of the Lagrangian handed to Ipopt), the middle step's rows and
columns; a problem whose middle rows reach beyond two blocks is refused.  The modes are the
generalised eigenvalues of the pencil (`ocpstab.tableau._nodes.pencil_eigenvalues`, a shifted solve), the
structural infinities (unknowns of a block the next block does not see) dropped by count; the
recurrence is symplectic, so its modes come in pairs (z, 1/z) and the growing ones say it all.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .errors import InputError
from .linear.linearise import hamiltonian_matrix
from .linear.spectra import ANGLE_TOL
from .pipeline import transcribe
from .problem import Problem, check_dt, check_problem
from .scheme import RKScheme, Scheme, as_scheme
from .tableau._nodes import pencil_eigenvalues

__all__ = ["KKTModes", "direct_kkt_modes", "direct_kkt_oscillates", "direct_kkt_pencil", "kkt_modes"]

#: Steps of the transcription the blocks are read from: the middle one is away from both ends.
_STEPS = 3
#: No modes (a theory that could not be computed).
_NONE = np.empty(0, dtype=complex)


def _blocks(problem: Problem, scheme: Scheme | RKScheme) -> tuple:
    """The transcription at N = 3 and the index sets (into w, into g) of the middle step's rows and blocks."""
    tr = transcribe(problem, _STEPS, "direct", scheme)
    lay, nx = tr.layout, problem.nx
    nn, nl, nb = lay.n_node, lay.n_local, lay.n_block
    nc = tr.step.n_constraints(problem)

    def node(k: int) -> list[int]:
        return list(range(nn)) if k == 0 else list(range(nn + (k - 1) * nb + nl, nn + (k - 1) * nb + nl + nn))

    def local(k: int) -> list[int]:
        return list(range(nn + (k - 1) * nb, nn + (k - 1) * nb + nl))

    def mult(k: int) -> list[int]:  # rows of g
        return list(range(nx + (k - 1) * nc, nx + k * nc))

    # rows: step 2's constraints (g), the stationarity in local_2 and in node_1 (w); blocks y_1 and y_2
    rows_w, rows_g = local(2) + node(1), mult(2)
    prev_w, prev_g = node(1) + local(1), mult(1)
    cur_w, cur_g = node(2) + local(2), mult(2)
    return tr, rows_w, rows_g, (prev_w, prev_g), (cur_w, cur_g)


def _dense(M: ca.DM, rows: list[int], cols: list[int]) -> np.ndarray:
    return np.asarray(M[rows, cols].full()) if rows and cols else np.zeros((len(rows), len(cols)))


def _reaches_beyond(M: ca.DM, rows: list[int], keep: list[int]) -> bool:
    """Whether the rows of M hold a nonzero value outside the columns `keep`."""
    if not rows:
        return False
    sub = M[rows, :]
    _, cols = sub.sparsity().get_triplet()
    outside = ~np.isin(np.asarray(cols, dtype=np.int64), np.asarray(keep, dtype=np.int64))
    return bool(np.any(np.asarray(sub.nonzeros())[outside] != 0.0))


def _checked(problem: object, dt: object, scheme: object, values: object) -> tuple:
    """The arguments of the KKT theory, validated: (problem, dt, scheme, every parameter value)."""
    problem = check_problem(problem)
    dt = check_dt(dt)
    scheme = as_scheme(scheme)
    if values is not None and not isinstance(values, Mapping):
        raise InputError(f"`values` must be a mapping of parameter names to numbers, got {type(values).__name__}")
    return problem, dt, scheme, problem.values(dict(values or {}))


def direct_kkt_pencil(
    problem: Problem, dt: float, scheme: Scheme | RKScheme | str, values: Mapping[str, float]
) -> tuple[np.ndarray, np.ndarray]:
    """(E, F) of the direct KKT recurrence E y_{n−1} + F y_n = 0 of a linear-quadratic problem at one point.

    Parameters
    ----------
    problem : Problem
        Linear-quadratic (`Problem.is_linear_quadratic`).
    dt : float
        The step.
    scheme : Scheme, RKScheme or str
        The direct scheme (node controls or not).
    values : mapping
        Every parameter value (`Problem.values`).

    Raises
    ------
    InputError
        For an invalid argument (naming it), a problem that is not linear-quadratic, or one whose KKT
        rows of a step reach beyond the two neighbouring blocks (a τ-step with 0 < τ < 1).
    """
    problem, dt, scheme, values = _checked(problem, dt, scheme, values)
    if not problem.is_linear_quadratic:
        raise InputError(
            f"the direct KKT recurrence is the theory of a linear-quadratic problem; model '{problem.name}' is not"
        )
    tr, rows_w, rows_g, (prev_w, prev_g), (cur_w, cur_g) = _blocks(problem, scheme)
    P = tr.parameters(dt, scheme, values)
    _, J = tr.derivatives[1](np.zeros(tr.size), P)  # constant: the problem is linear-quadratic
    U = tr.derivatives[2](np.zeros(tr.size), P, 1.0, np.zeros(tr.n_constraints))  # upper triangle
    H = U + U.T - ca.diag(ca.diag(U))
    JT = J.T
    # K = [[H, Jᵀ], [J, 0]]: rows_w read H and Jᵀ, rows_g read J
    if (
        _reaches_beyond(H, rows_w, prev_w + cur_w)
        or _reaches_beyond(JT, rows_w, prev_g + cur_g)
        or _reaches_beyond(J, rows_g, prev_w + cur_w)
    ):
        raise InputError(
            f"the KKT rows of a step of model '{problem.name}' reach beyond its two neighbouring blocks: "
            "no two-block recurrence (a tau-step's cost at the tau-point couples three)"
        )

    def block(cols_w: list[int], cols_g: list[int]) -> np.ndarray:
        top = np.hstack([_dense(H, rows_w, cols_w), _dense(JT, rows_w, cols_g)])
        bottom = np.hstack([_dense(J, rows_g, cols_w), np.zeros((len(rows_g), len(cols_g)))])
        return np.vstack([bottom, top])

    return block(prev_w, prev_g), block(cur_w, cur_g)


@dataclass(frozen=True)
class KKTModes:
    """The growing modes of the direct KKT recurrence at one point, and what they say.

    Attributes
    ----------
    modes : ndarray of complex
        The modes |z| > 1, by decreasing modulus (their reciprocals are the decaying ones).
    oscillatory : bool or None
        Some mode lies within `ANGLE_TOL` of the negative real axis; None where that is not judged
        (continuous dynamics that turn) or cannot be computed (a KKT matrix that is not finite, a
        pencil singular for every shift, a linear-algebra failure): then `modes` may be empty.
    reason : str
        Why `oscillatory` is None ("" otherwise).
    """

    modes: np.ndarray
    oscillatory: bool | None
    reason: str = ""


def kkt_modes(problem: Problem, dt: float, scheme: Scheme | RKScheme | str, values: Mapping[str, float]) -> KKTModes:
    """The growing modes of the direct KKT recurrence and their class (one pencil, one eigen-solve).

    The structural infinities (unknowns of a block the next block does not see) are dropped by count,
    n − rank F; where F's rank at the point is below its structural rank (a pole of the recurrence, an
    isolated α) the rank is taken at α × 1.37 too, and the larger used.  A growing mode is oscillatory
    where it lies within `ANGLE_TOL` of the negative real axis (`ocpstab.linear.spectra.classify`'s rule)
    and the continuous dynamics do not turn: every eigenvalue of the continuous Hamiltonian matrix real
    (the jellyfish, the heat equation).  Where they turn, a discrete mode must be paired with its
    continuous counterpart to tell a numerical turn from a physical one, which the recurrence's extra
    modes (those of the node controls) do not allow: not judged.  A numerical failure (a model whose
    derivatives are not finite at the point, a pencil singular for every shift) is not judged either,
    with the reason, never an exception.

    Raises
    ------
    InputError
        For an invalid argument (`problem` not a Problem, `dt` not a positive finite number, an
        unknown scheme, invalid parameter values), naming it, and as `direct_kkt_pencil`.
    """
    problem, dt, scheme, values = _checked(problem, dt, scheme, values)
    E, F = direct_kkt_pencil(problem, dt, scheme, values)
    where = f"model '{problem.name}' at dt = {dt:g}" + (f", alpha = {values['alpha']:g}" if "alpha" in values else "")
    if not (np.all(np.isfinite(E)) and np.all(np.isfinite(F))):
        return KKTModes(_NONE, None, f"the KKT matrix of {where} is not finite (NaN or infinite derivatives)")
    try:
        rank = np.linalg.matrix_rank(F)
        if rank < ca.sprank(ca.sparsify(ca.DM(F)).sparsity()) and "alpha" in values:
            other = {**values, "alpha": float(values["alpha"]) * 1.37}
            F_other = direct_kkt_pencil(problem, dt, scheme, other)[1]
            if np.all(np.isfinite(F_other)):
                rank = max(rank, np.linalg.matrix_rank(F_other))
        z = pencil_eigenvalues(E, F)
        mu = np.linalg.eigvals(hamiltonian_matrix(problem, values))
    except InputError as exc:  # the pencil is singular for every shift
        return KKTModes(_NONE, None, f"{exc} ({where})")
    except np.linalg.LinAlgError as exc:
        return KKTModes(_NONE, None, f"the KKT pencil of {where} cannot be solved ({exc})")
    z = z[np.argsort(-np.abs(z), kind="stable")][F.shape[0] - rank :]
    modes = z[np.abs(z) > 1.0]
    if not np.all(np.isfinite(mu)):
        return KKTModes(modes, None, f"the continuous Hamiltonian matrix of {where} is not finite")
    if np.any(np.abs(mu.imag) > 1e-9 * np.maximum(1.0, np.abs(mu))):
        turning = complex(mu[np.argmax(np.abs(mu.imag))])
        reason = (
            f"the continuous dynamics of model '{problem.name}' turn (complex Hamiltonian eigenvalues, e.g. "
            f"{turning:.4g}): the direct KKT recurrence's modes are not classified"
        )
        return KKTModes(modes, None, reason)
    return KKTModes(modes, bool(np.any(np.abs(np.angle(modes)) >= np.pi - ANGLE_TOL)))


def direct_kkt_modes(
    problem: Problem, dt: float, scheme: Scheme | RKScheme | str, values: Mapping[str, float]
) -> np.ndarray:
    """The growing modes |z| > 1 of the direct KKT recurrence, by decreasing modulus (see `kkt_modes`)."""
    return kkt_modes(problem, dt, scheme, values).modes


def direct_kkt_oscillates(
    problem: Problem, dt: float, scheme: Scheme | RKScheme | str, values: Mapping[str, float]
) -> bool:
    """True when some growing mode of the direct KKT recurrence lies near the negative real axis (`kkt_modes`).

    Raises
    ------
    InputError
        For continuous dynamics that turn (not judged), and as `direct_kkt_pencil`.
    """
    found = kkt_modes(problem, dt, scheme, values)
    if found.oscillatory is None:
        raise InputError(found.reason)
    return found.oscillatory
