"""The CasADi linearisation of one step, built once per problem and step (and N, mapped) and cached."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .._memo import ProblemMemo
from .._step import TAU_STEP, Step, model_parameters
from ..problem import Problem

__all__ = ["linearisation"]

# ---------------------------------------------------------------------- CasADi builds and their cache
_BUILT: ProblemMemo[Any] = ProblemMemo(128)


def _cached(problem: Problem, key: tuple, build: Callable[[], Any]) -> Any:
    return _BUILT.get(problem, key, build)[0]


@dataclass(frozen=True, eq=False)
class _Built:
    """The linearisation Function and where each flat output entry goes: per matrix, its (rows, cols, row, col)."""

    function: ca.Function
    patterns: tuple[tuple[int, int, np.ndarray, np.ndarray], ...]


def _build_linearisation(problem: Problem, step: Step) -> _Built:
    """``[z_prev; z_next; local; P] -> [nz ∂r/∂z_prev; nz [∂r/∂z_next ∂r/∂local]; nz r; nz f_x; …; nz Hu_λ]``.

    One input and one flat output, the structural nonzeros of each matrix one after the other
    (scattered into dense arrays by `_jacobians`), because CasADi's per-argument call overhead
    dominates these tiny evaluations, and a dense output would make CasADi build every structural
    zero (11 s for the heat model at nx = 400).  P as in `ocpstab._step`; the continuous blocks are
    taken at the step's point (`StepFunctions.point`: the τ-points, or the b-weighted means of the stages).
    """
    nx = problem.nx
    steps = step.functions(problem)
    n_local = step.indirect_layout(problem, 1).n_local
    zp, zn, loc = ca.SX.sym("z_prev", 2 * nx), ca.SX.sym("z_next", 2 * nx), ca.SX.sym("local", n_local)
    P = ca.SX.sym("P", steps.euler_lagrange.size1_in(1))
    p = model_parameters(problem, P)
    window = ca.vertcat(zp, loc, zn)
    r = steps.euler_lagrange(window, P)
    A = ca.jacobian(r, zp)
    B = ca.jacobian(r, ca.vertcat(zn, loc))
    xs, us, lam = problem.x, problem.u, ca.SX.sym("lam", nx)
    f, hx, hu, _ = problem.functions["ham"](xs, us, lam, problem.p)
    blocks = [ca.jacobian(e, v) for e in (f, hx, hu) for v in (xs, us, lam)]
    xk, uk, lk = steps.point(window, P)
    at_point = ca.Function("ham_jacobian", [xs, us, lam, problem.p], blocks)(xk, uk, lk, p)
    mats = [A, B, r, *at_point]
    out = ca.vertcat(*[ca.sparsity_cast(m, ca.Sparsity.dense(m.nnz(), 1)) for m in mats])
    patterns = tuple(
        (m.size1(), m.size2(), *(np.asarray(v, dtype=np.int64) for v in m.sparsity().get_triplet())) for m in mats
    )
    return _Built(ca.Function("linearisation", [ca.vertcat(zp, zn, loc, P)], [out]), patterns)


def linearisation(problem: Problem, step: Step = TAU_STEP, N: int | None = None) -> tuple[ca.Function, tuple]:
    """The linearisation Function of one step (N None) or mapped over N steps, and its output patterns."""
    single = _cached(problem, ("linearisation", step.key), lambda: _build_linearisation(problem, step))
    if N is None:
        return single.function, single.patterns
    return _cached(problem, ("linearisation", step.key, N), lambda: single.function.map(N)), single.patterns
