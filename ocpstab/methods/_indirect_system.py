"""The indirect method's equations as CasADi Functions: the residual, its Jacobian assembled per step, the cost.

The Jacobian is assembled from one mapped per-step Jacobian, in the natural order of the unknowns
(interleaved per step, a banded matrix) or permuted by AMD for the rootfinder's sparse LU
(`ocpstab.methods._rootfinders.fill_reducing_order`).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .._step import TAU_STEP, Layout, Step, flat, map_blocks, model_parameters
from ..problem import Problem
from ._rootfinders import fill_reducing_order

__all__ = ["System", "residual_and_jacobian", "system"]


@dataclass(frozen=True, eq=False)
class System:
    """The discrete Euler–Lagrange system's Functions: the residual and cost on w, and what the rootfinder solves.

    `root_residual` and `root_jacobian` take the unknowns in the rootfinder's order, w[order]
    (the equations likewise permuted), or w itself when `order` is None.
    """

    residual: ca.Function
    cost: ca.Function
    control_gradient: ca.Function
    root_residual: ca.Function
    root_jacobian: ca.Function
    order: np.ndarray | None


def residual_and_jacobian(
    problem: Problem, layout: Layout, step: Step = TAU_STEP
) -> tuple[ca.Function, ca.Function, ca.Function, ca.Function]:
    """The residual G(w, P), its Jacobian assembled blockwise from a mapped per-step Jacobian, the cost, ∇ᵤH.

    The natural order of the unknowns; see `system`.
    """
    built = system(problem, layout, step, amd=False)
    return built.residual, built.root_jacobian, built.cost, built.control_gradient


def system(problem: Problem, layout: Layout, step: Step = TAU_STEP, amd: bool = False) -> System:
    """The residual, its Jacobian (natural order, or permuted by AMD for the rootfinder), the cost and ∇ᵤH.

    Notes
    -----
    Letting CasADi differentiate the mapped residual costs ~50 µs/step to build; the per-step
    Jacobian is instead taken with respect to step n's window [z_{n−1}, local_n, z_n] (contiguous in w),
    mapped over the steps, and its nonzeros are placed into the global sparsity pattern computed
    once with numpy.  The Jacobian is the same to the last bit (tests compare it with CasADi's own).
    With `amd` the pattern is permuted symmetrically (`fill_reducing_order`) before it is made, so the
    rootfinder's LU factorises the permuted system at no extra cost per evaluation.
    """
    nx, N = problem.nx, layout.N
    nz, nc, n = layout.n_node, layout.n_block, layout.size
    steps = step.functions(problem)
    win = ca.SX.sym("window", layout.n_window)
    Ps = ca.SX.sym("P", steps.euler_lagrange.size1_in(1))
    r = steps.euler_lagrange(win, Ps)
    Jb = ca.jacobian(r, win)
    spb = Jb.sparsity()
    step_jac = ca.Function("step_jac", [win, Ps], [ca.sparsity_cast(Jb, ca.Sparsity.dense(spb.nnz(), 1)), r])
    # terminal condition lambda_N - dphi(x_N) and its Jacobian with respect to [x_N, lambda_N]
    zN = ca.SX.sym("zN", nz)
    p_s = model_parameters(problem, Ps)
    term = zN[nx:] - problem.functions["dphi"](zN[:nx], p_s)
    Jt = ca.jacobian(term, zN)
    spt = Jt.sparsity()
    term_fun = ca.Function("terminal", [zN, Ps], [ca.sparsity_cast(Jt, ca.Sparsity.dense(spt.nnz(), 1)), term])

    w = ca.MX.sym("w", n)
    P = ca.MX.sym("P", Ps.numel())
    p = model_parameters(problem, P)

    Z = layout.windows(w)  # built once: every map on w reads it

    def evaluated(wn: ca.MX, windows: ca.MX) -> tuple[ca.MX, ca.MX]:
        """The Jacobian's nonzeros (in the triplet order below) and the residual at the natural unknowns `wn`."""
        Jv, R = map_blocks(step_jac, N, [windows], [P])
        Jtv, gt = term_fun(wn[n - nz :], P)
        g = ca.vertcat(wn[:nx] - problem.functions["x0"](p), flat(R), gt)
        return ca.vertcat(ca.MX.ones(nx), flat(Jv), Jtv), g

    rb, cb = (np.asarray(v) for v in spb.get_triplet())
    rt, ct = (np.asarray(v) for v in spt.get_triplet())
    k = np.arange(N)[:, None]
    rows = np.concatenate([np.arange(nx), (nx + k * nc + rb).ravel(), n - nx + rt])
    cols = np.concatenate([np.arange(nx), (layout.window_offsets()[:, None] + cb).ravel(), n - nz + ct])

    def pattern(rows: np.ndarray, cols: np.ndarray) -> tuple[ca.Sparsity, np.ndarray]:
        """The sparsity of the (rows, cols) triplets and the order that sorts them column-major."""
        sorted_nz = np.lexsort((rows, cols))
        colind = np.concatenate([[0], np.cumsum(np.bincount(cols, minlength=n))])
        return ca.Sparsity(n, n, colind.tolist(), rows[sorted_nz].tolist()), sorted_nz  # lists: numpy is 20x slower

    sparsity, sorted_nz = pattern(rows, cols)
    if amd:
        # one graph, on the permuted unknowns; the residual on w is that Function with its input and output permuted
        order = fill_reducing_order(sparsity)
        position = np.empty(n, dtype=np.int64)
        position[order] = np.arange(n)  # w = w_root[position], w_root = w[order]
        w_root = ca.MX.sym("w", n)
        w_natural = w_root[position.tolist()]
        values, g = evaluated(w_natural, layout.windows(w_natural))
        g = g[order.tolist()]
        sparsity, sorted_nz = pattern(position[rows], position[cols])
        root_residual = ca.Function("G", [w_root, P], [g], ["w", "P"], ["g"])
        G = ca.Function("G", [w, P], [root_residual(w[order.tolist()], P)[position.tolist()]], ["w", "P"], ["g"])
    else:
        order, w_root = None, w
        values, g = evaluated(w, Z)
        G = root_residual = ca.Function("G", [w, P], [g], ["w", "P"], ["g"])
    J = ca.sparsity_cast(values[sorted_nz.tolist()], sparsity)
    jac = ca.Function("jac_g_w", [w_root, P], [J, g], ["w", "P"], ["J", "g"])

    # the discrete cost: the steps' running costs and the terminal cost
    (costs,) = map_blocks(steps.running_cost, N, [Z], [P])
    cost = ca.Function("cost", [w, P], [ca.sum2(costs) + problem.functions["phi"](w[n - nz : n - nz + nx], p)])
    hu = ca.Function("control_gradient", [w, P], [map_blocks(steps.control_gradient, N, [Z], [P])[0]])
    return System(G, cost, hu, root_residual, jac, order)
