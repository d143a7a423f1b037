"""The direct transcription's KKT recurrence of a linear-quadratic problem, from the built NLP.

The KKT conditions of the direct NLP of a linear-quadratic problem are linear and, away from the ends,
the same at every step: a recurrence ``E y_{n−1} + F y_n = 0`` on the blocks

    y_n = [node_n, local_n, multipliers of step n]

(node = x, or (x, u) with node controls; local = the step's controls and stages; the multipliers of
the step's constraints).  Its rows are those of step n: its constraints, the stationarity in its local
unknowns, and the stationarity in node_{n−1}, which sums the two steps that meet there.  This is the
theory of every scheme that has no one-step transfer map on (x, λ) — controls at the nodes couple two
steps — and it holds for the others too (the tests check it against their transfer matrices).

The blocks are read off the KKT matrix of the built transcription at N = 3 (`ocpstab.methods.direct`:
the constraint Jacobian and the Hessian of the Lagrangian handed to Ipopt), the middle step's rows and
columns; a problem whose middle rows reach beyond two blocks is refused.  The modes are the
generalised eigenvalues of the pencil (`ocpstab.tableau._nodes.pencil_eigenvalues`, a shifted solve), the
structural infinities (unknowns of a block the next block does not see) dropped by count; the
recurrence is symplectic, so its modes come in pairs (z, 1/z) and the growing ones say it all.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .errors import InputError
from .linear.linearise import hamiltonian_matrix
from .linear.spectra import ANGLE_TOL
from .pipeline import transcribe
from .problem import Problem
from .scheme import RKScheme, Scheme, as_scheme
from .tableau._nodes import pencil_eigenvalues

__all__ = ["direct_kkt_modes", "direct_kkt_oscillates", "direct_kkt_pencil"]

#: Steps of the transcription the blocks are read from: the middle one is away from both ends.
_STEPS = 3


def _blocks(problem: Problem, scheme: Scheme | RKScheme) -> tuple:
    tr = transcribe(problem, _STEPS, "direct", scheme)
    lay, nx = tr.layout, problem.nx
    nn, nl, nb = lay.n_node, lay.n_local, lay.n_block
    nc = tr.step.n_constraints(problem)
    nw = lay.size

    def node(k: int) -> np.ndarray:
        return np.arange(nn) if k == 0 else nn + (k - 1) * nb + nl + np.arange(nn)

    def local(k: int) -> np.ndarray:
        return nn + (k - 1) * nb + np.arange(nl)

    def mult(k: int) -> np.ndarray:
        return nw + nx + (k - 1) * nc + np.arange(nc)

    rows = np.concatenate([mult(2), local(2), node(1)])  # step 2's constraints, stationarity in local_2, node_1
    prev = np.concatenate([node(1), local(1), mult(1)])
    cur = np.concatenate([node(2), local(2), mult(2)])
    return tr, rows, prev, cur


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
        For a problem that is not linear-quadratic, or whose KKT rows of a step reach beyond the two
        neighbouring blocks.
    """
    if not problem.is_linear_quadratic:
        raise InputError(
            f"the direct KKT recurrence is the theory of a linear-quadratic problem; model '{problem.name}' is not"
        )
    scheme = as_scheme(scheme)
    tr, rows, prev, cur = _blocks(problem, scheme)
    P = tr.parameters(dt, scheme, values)
    w = np.zeros(tr.size)
    lam_g = np.zeros(tr.n_constraints)
    _, jac = tr.derivatives[1](w, P)
    hess = tr.derivatives[2](w, P, 1.0, lam_g)
    J = np.asarray(jac.full() if hasattr(jac, "full") else jac)
    Hu = np.asarray(hess.full() if hasattr(hess, "full") else hess)
    H = Hu + Hu.T - np.diag(np.diag(Hu))
    K = np.block([[H, J.T], [J, np.zeros((J.shape[0], J.shape[0]))]])
    block = K[rows]
    others = np.setdiff1d(np.arange(K.shape[1]), np.concatenate([prev, cur]))
    if np.any(block[:, others] != 0.0):
        raise InputError(
            f"the KKT rows of a step of model '{problem.name}' reach beyond its two neighbouring blocks: "
            "no two-block recurrence"
        )
    return block[:, prev], block[:, cur]


def direct_kkt_modes(
    problem: Problem, dt: float, scheme: Scheme | RKScheme | str, values: Mapping[str, float]
) -> np.ndarray:
    """The growing modes |z| > 1 of the direct KKT recurrence, by decreasing modulus.

    The structural infinities are counted from the rank of F at the point and at α × 1.37 (the larger:
    F loses rank at a pole of the recurrence, an isolated α) and dropped.
    """
    E, F = direct_kkt_pencil(problem, dt, scheme, values)
    other = {**values, "alpha": float(values["alpha"]) * 1.37} if "alpha" in values else values
    rank = max(np.linalg.matrix_rank(F), np.linalg.matrix_rank(direct_kkt_pencil(problem, dt, scheme, other)[1]))
    z = pencil_eigenvalues(E, F)
    z = z[np.argsort(-np.abs(z), kind="stable")][F.shape[0] - rank :]
    return z[np.abs(z) > 1.0]


def direct_kkt_oscillates(
    problem: Problem, dt: float, scheme: Scheme | RKScheme | str, values: Mapping[str, float]
) -> bool:
    """True when some growing mode of the direct KKT recurrence lies near the negative real axis.

    The rule of the transfer matrices (`ocpstab.linear.spectra.classify`): a mode z with
    |arg z| ≥ π − `ANGLE_TOL` alternates, where the continuous dynamics do not turn.  So every
    eigenvalue of the continuous Hamiltonian matrix must be real here (the jellyfish, the heat
    equation); where they turn, a discrete mode must be paired with its continuous counterpart to tell
    a numerical turn from a physical one, which the recurrence's extra modes (those of the node
    controls) do not allow: refused.  Its modes come in pairs (z, 1/z), so the growing ones decide.

    Raises
    ------
    InputError
        For continuous dynamics that turn (complex eigenvalues of the Hamiltonian matrix), and as
        `direct_kkt_pencil`.
    """
    mu = np.linalg.eigvals(hamiltonian_matrix(problem, values))
    if np.any(np.abs(mu.imag) > 1e-9 * np.maximum(1.0, np.abs(mu))):
        raise InputError(
            f"the continuous dynamics of model '{problem.name}' turn (complex Hamiltonian eigenvalues, e.g. "
            f"{complex(mu[np.argmax(np.abs(mu.imag))]):.4g}): the direct KKT recurrence's modes are not classified"
        )
    modes = direct_kkt_modes(problem, dt, scheme, values)
    return bool(np.any(np.abs(np.angle(modes)) >= np.pi - ANGLE_TOL))
