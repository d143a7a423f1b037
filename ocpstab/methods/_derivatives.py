"""Exact first and second derivatives of the direct NLP, assembled from per-step blocks.

``casadi.nlpsol`` would derive the constraint Jacobian and the Hessian of the
Lagrangian by algorithmic differentiation of the whole mapped MX graph; at N = 1e5 that
costs seconds of sparsity analysis and colouring (benchmarks/bench_direct.py).  The
NLP is a sum over steps of functions of the local variables z_n = (x_{n−1}, u_n, x_n),
which are contiguous in w = [x_0, u_1, x_1, …, u_N, x_N] (z_n starts at (n−1)(nu+nx)).
So each derivative is one small SX Function of z_n (CasADi's AD of the per-step
Function), mapped over the steps, whose outputs (the structural non-zeros of the local
block) are scattered and summed into the global sparse matrix by one constant sparse
0/1 matrix built with numpy.  Ipopt receives them through nlpsol's ``grad_f``,
``jac_g`` and ``hess_lag`` options.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np

from .._step import TAU_STEP, Layout, Step, flat, map_blocks, model_parameters, time_index
from ..problem import Problem

__all__ = ["derivative_functions"]


def _scatter(rows: np.ndarray, cols: np.ndarray, shape: tuple[int, int]) -> tuple[ca.Sparsity, Callable]:
    """Sparsity of the global matrix and a map from the triplet values (an MX column) to its non-zeros.

    Where every (row, col) occurs once the map is a permutation of the values (one index node);
    where some repeat (a node shared by two steps' windows) it is the constant 0/1 matrix S that
    sums the repeated ones, S[where[t], t] = 1.
    """
    nrow, ncol = shape
    key = cols.astype(np.int64) * nrow + rows.astype(np.int64)
    order = np.argsort(key, kind="stable")  # by (col, row): CCS order
    ordered = key[order]
    repeated = bool(np.any(ordered[1:] == ordered[:-1]))
    uniq = np.unique(ordered) if repeated else ordered
    ucol, urow = uniq // nrow, uniq % nrow
    colind = np.zeros(ncol + 1, dtype=np.int64)
    np.add.at(colind, ucol + 1, 1)
    sparsity = ca.Sparsity(nrow, ncol, np.cumsum(colind).tolist(), urow.tolist())
    if not repeated:
        index = order.tolist()
        return sparsity, lambda values: values[index]
    where = np.searchsorted(uniq, key)
    nt = len(key)
    # S (nnz × nt): S[where[t], t] = 1, in CCS (one entry per column t).
    S = ca.DM(ca.Sparsity(len(uniq), nt, list(range(nt + 1)), where.tolist()), 1.0)
    return sparsity, lambda values: ca.mtimes(S, values)


def _nonzeros(e: ca.SX) -> ca.SX:
    """The structural non-zeros of `e` as a column (0 × 1 when there are none)."""
    return ca.vertcat(*e.nonzeros()) if e.nnz() else ca.SX(0, 1)


def derivative_functions(
    problem: Problem, layout: Layout, w: ca.MX, P: ca.MX, step: Step = TAU_STEP
) -> tuple[ca.Function, ca.Function, ca.Function]:
    """``grad_f``, ``jac_g`` and ``hess_lag`` Functions for ``nlpsol`` (Ipopt's signatures).

    Parameters
    ----------
    problem : Problem
    layout : Layout
        The decision variables' layout (node x, local u or the stages).
    w, P : casadi.MX
        The decision and parameter symbols of the NLP.
    step : TauStep or RKStep
        The step (`ocpstab._step.step_for`).

    Returns
    -------
    grad_f : (w, P) -> (f, ∇f)
    jac_g : (w, P) -> (g, ∂g/∂w)
    hess_lag : (w, P, lam_f, lam_g) -> triu(∇²(lam_f f + lam_gᵀ g))
    """
    nx, N = problem.nx, layout.N
    nz = layout.n_window
    nc = step.n_constraints(problem)  # constraints per step
    free = set(problem.free_initial)
    fixed = [i for i in range(nx) if i not in free]
    n0, npsi = len(fixed), problem.n_terminal
    nw, ng = layout.size, n0 + N * nc + npsi
    state = step.functions(problem).state
    free_T = problem.free_time
    z = ca.SX.sym("window", nz)
    P_s = ca.SX.sym("P", P.numel())
    # a free final time T (the last decision variable) is one more variable of every step and of the ends
    T_s = ca.SX.sym("T", int(free_T))
    Pe_s = (
        ca.vertcat(T_s / N, P_s[1 : time_index(problem, P_s)], T_s, P_s[time_index(problem, P_s) + 1 :])
        if free_T
        else P_s
    )
    zt = ca.vertcat(z, T_s)
    g_s, cost_s = state(z, Pe_s)
    lam_s, sig_s = ca.SX.sym("lam", nc), ca.SX.sym("sigma")

    jac_loc = ca.jacobian(g_s, zt)
    hess_loc = ca.triu(ca.hessian(sig_s * cost_s + ca.dot(lam_s, g_s), zt)[0])
    # One Function per NLP derivative, so that no evaluation computes outputs it discards.
    grad_loc = ca.jacobian(cost_s, zt).T  # structural non-zeros only (a stage cost leaves the nodes out)
    d_grad = ca.Function("direct_step_grad", [z, T_s, P_s], [cost_s, _nonzeros(grad_loc)])
    d_jac = ca.Function("direct_step_jac", [z, T_s, P_s], [g_s, _nonzeros(jac_loc)])
    d2 = ca.Function("direct_step_d2", [z, lam_s, T_s, sig_s, P_s], [_nonzeros(hess_loc)])

    # the endpoint block: the initial and terminal costs and constraints, a function of v = [x_0, x_N, (T)]
    v = ca.SX.sym("ends", 2 * nx)
    ve = ca.vertcat(v, T_s)
    ps = model_parameters(problem, Pe_s)
    x0s, xNs = v[:nx], v[nx:]
    target = problem.functions["x0"](ps)
    phi0_s, _ = problem.functions["initial"](x0s, ps)
    _, psi_s, _ = problem.functions["terminal"](xNs, ca.SX.zeros(npsi), ps)
    cost_e = phi0_s + problem.functions["phi"](xNs, ps)
    g_e = ca.vertcat(*[x0s[i] - target[i] for i in fixed], psi_s)
    lam_e = ca.SX.sym("lam_ends", n0 + npsi)
    grad_e = ca.jacobian(cost_e, ve).T
    jac_e = ca.jacobian(g_e, ve)
    hess_e = ca.triu(ca.hessian(sig_s * cost_e + ca.dot(lam_e, g_e), ve)[0])
    e_grad = ca.Function("ends_grad", [v, T_s, P_s], [cost_e, _nonzeros(grad_e)])
    e_jac = ca.Function("ends_jac", [v, T_s, P_s], [ca.vec(g_e), _nonzeros(jac_e)])
    e_d2 = ca.Function("ends_d2", [v, lam_e, T_s, sig_s, P_s], [_nonzeros(hess_e)])

    Z = layout.windows(w)
    T = w[nw - 1] if free_T else ca.MX(0, 1)
    Lrow, grads = map_blocks(d_grad, N, [Z], [T, P])
    G, jnz = map_blocks(d_jac, N, [Z], [T, P])
    lamg = ca.MX.sym("lam_g", ng)
    lamf = ca.MX.sym("lam_f")
    Lam = ca.reshape(lamg[n0 : n0 + N * nc], nc, N)
    (hnz,) = map_blocks(d2, N, [Z, Lam], [T, lamf, P])

    steps = np.arange(N, dtype=np.int64)
    offset = layout.window_offsets()  # global index of z_n[0]
    # global index of each step's variables [window, (T)]: T is last in w, so an upper triangle stays one
    step_index = np.hstack([offset[:, None] + np.arange(nz)[None, :], np.full((N, int(free_T)), nw - 1)])
    xo = layout.last_node  # index of x_N: the last node is (x_N, …)
    ends = ca.vertcat(w[:nx], w[xo : xo + nx])
    # global index of each entry of v (x_0 before x_N before T, so an upper triangle in v is one in w)
    v_index = np.concatenate([np.arange(nx), xo + np.arange(nx), [nw - 1] * int(free_T)]).astype(np.int64)
    # global row of each endpoint constraint: the fixed initial states first, the ψ's last
    e_row = np.concatenate([np.arange(n0), ng - npsi + np.arange(npsi)]).astype(np.int64)

    def triplets(sp: ca.Sparsity) -> tuple[np.ndarray, np.ndarray]:
        r, c = sp.get_triplet()
        return np.array(r, dtype=np.int64), np.array(c, dtype=np.int64)

    # ---------------- objective and gradient
    cost_end, grad_end = e_grad(ends, T, P)
    f = ca.sum2(Lrow) + cost_end
    gr, _ = triplets(grad_loc.sparsity())
    ge, _ = triplets(grad_e.sparsity())
    rows = np.concatenate([step_index[:, gr].ravel(), v_index[ge]])
    sp_g, to_g = _scatter(rows, np.zeros_like(rows), (nw, 1))
    grad = to_g(ca.vertcat(flat(grads), grad_end))
    grad_f = ca.Function("nlp_grad_f", [w, P], [f, ca.densify(ca.MX(sp_g, grad))], ["x", "p"], ["f", "grad_f_x"])

    # ---------------- constraints and Jacobian
    g_end, jac_end = e_jac(ends, T, P)
    g = ca.vertcat(*([g_end[:n0]] if n0 else []), flat(G), *([g_end[n0:]] if npsi else []))
    jr, jc = triplets(jac_loc.sparsity())
    er, ec = triplets(jac_e.sparsity())
    rows = np.concatenate([(n0 + steps[:, None] * nc + jr[None, :]).ravel(), e_row[er]])
    cols = np.concatenate([step_index[:, jc].ravel(), v_index[ec]])
    sp_j, to_j = _scatter(rows, cols, (ng, nw))
    jvals = to_j(ca.vertcat(flat(jnz), jac_end))
    jac_g = ca.Function("nlp_jac_g", [w, P], [g, ca.MX(sp_j, jvals)], ["x", "p"], ["g", "jac_g_x"])

    # ---------------- Hessian of the Lagrangian (upper triangle)
    hr, hc = triplets(hess_loc.sparsity())
    tr_, tc_ = triplets(hess_e.sparsity())
    lam_end = ca.vertcat(*([lamg[:n0]] if n0 else []), *([lamg[ng - npsi :]] if npsi else []))
    tvals = e_d2(ends, lam_end, T, lamf, P) if hess_e.nnz() else ca.MX(0, 1)
    rows = np.concatenate([step_index[:, hr].ravel(), v_index[tr_]])
    cols = np.concatenate([step_index[:, hc].ravel(), v_index[tc_]])
    sp_h, to_h = _scatter(rows, cols, (nw, nw))
    hvals = to_h(ca.vertcat(flat(hnz), tvals))
    hess_lag = ca.Function(
        "nlp_hess_l", [w, P, lamf, lamg], [ca.MX(sp_h, hvals)], ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"]
    )
    return grad_f, jac_g, hess_lag
