"""The indirect method's equations as CasADi Functions: the residual, its Jacobian assembled per step, the cost.

The Jacobian is assembled from one mapped per-step Jacobian, in the natural order of the unknowns
(interleaved per step, a banded matrix) or permuted by AMD for the rootfinder's sparse LU
(`ocpstab.methods._rootfinders.fill_reducing_order`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .._step import TAU_STEP, Layout, Step, flat, free_time_parameters, map_blocks, model_parameters, time_index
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
    #: ``(w, P) -> ∂ℒ/∂T`` for a free final time (minus the multiplier of its bounds), else None.
    time_gradient: ca.Function | None = None


def residual_and_jacobian(
    problem: Problem, layout: Layout, step: Step = TAU_STEP
) -> tuple[ca.Function, ca.Function, ca.Function, ca.Function]:
    """The residual G(w, P), its Jacobian assembled blockwise from a mapped per-step Jacobian, the cost, ∇ᵤH.

    The natural order of the unknowns; see `system`.
    """
    built = system(problem, layout, step, amd=False)
    return built.residual, built.root_jacobian, built.cost, built.control_gradient


def _head_rows(problem: Problem, x0: ca.SX, lam0: ca.SX, p: ca.SX) -> ca.SX:
    """The initial conditions: x_0 = x0(p) on the fixed states, λ_0 = −∇φ₀(x_0) on the free ones."""
    target = problem.functions["x0"](p)
    _, dphi0 = problem.functions["initial"](x0, p)
    free = set(problem.free_initial)
    rows = [lam0[i] + dphi0[i] if i in free else x0[i] - target[i] for i in range(problem.nx)]
    return ca.vertcat(*rows)


def _terminal_rows(problem: Problem, xN: ca.SX, lamN: ca.SX, nu: ca.SX, p: ca.SX) -> ca.SX:
    """The discrete transversality conditions and the terminal constraints.

    λ_N = ∇ₓΦ(x_N, ν) with Φ = φ + νᵀψ (CasADi's gradient of the endpoint function), and ψ(x_N) = 0.
    On a final state with bounds the row is the projection x_N = proj_[lo, hi](x_N − (∇ₓΦ − λ_N)), the
    same semismooth complementarity as a bounded control's: λ_N − ∇ₓΦ is the bound's multiplier.
    """
    dPhi, psi, _ = problem.functions["terminal"](xN, nu, p)
    lo, hi = problem.functions["final_bounds"](p)
    rows = []
    for i in range(problem.nx):
        e_lo, e_hi = problem.ends.lbxN[i], problem.ends.ubxN[i]
        unbounded = e_lo.is_constant() and e_hi.is_constant() and math.isinf(float(e_lo)) and math.isinf(float(e_hi))
        if unbounded:
            rows.append(lamN[i] - dPhi[i])
        else:
            rows.append(xN[i] - ca.fmin(ca.fmax(xN[i] - (dPhi[i] - lamN[i]), lo[i]), hi[i]))
    return ca.vertcat(*rows, psi)


def _endpoint_lagrangian(problem: Problem, x0: ca.SX, lam0: ca.SX, xN: ca.SX, nu: ca.SX, p: ca.SX) -> ca.SX:
    """The endpoint part of the discrete Lagrangian: φ₀(x_0) + Φ(x_N, ν) + λ_0ᵀ x0(p) on the fixed states."""
    phi0, _ = problem.functions["initial"](x0, p)
    *_, Phi = problem.functions["terminal"](xN, nu, p)
    target = problem.functions["x0"](p)
    fixed = [i for i in range(problem.nx) if i not in set(problem.free_initial)]
    return phi0 + Phi + sum((lam0[i] * target[i] for i in fixed), ca.SX(0))


def system(problem: Problem, layout: Layout, step: Step = TAU_STEP, amd: bool = False) -> System:
    """The residual, its Jacobian (natural order, or permuted by AMD for the rootfinder), the cost and ∇ᵤH.

    Notes
    -----
    Letting CasADi differentiate the mapped residual costs ~50 µs/step to build; the per-step
    Jacobian is instead taken with respect to step n's window [z_{n−1}, local_n, z_n] (contiguous in w),
    mapped over the steps, and its nonzeros are placed into the global sparsity pattern computed
    once with numpy; the initial rows (with respect to z_0) and the terminal rows (with respect to
    [z_N, ν]) are two more small blocks.  The Jacobian is the same to the last bit (tests compare it
    with CasADi's own).  With `amd` the pattern is permuted symmetrically (`fill_reducing_order`)
    before it is made, so the rootfinder's LU factorises the permuted system at no extra cost per
    evaluation.

    A free final time T is the last unknown: Δt = T/N and the parameter T are replaced by it
    (`ocpstab._step.free_time_parameters`), and its equation is the stationarity of the discrete
    Lagrangian in T, T = proj_[T_min, T_max](T − ∂ℒ/∂T), with ∂ℒ/∂T taken by CasADi from the steps'
    `lagrangian` and the endpoint Lagrangian.  T couples every step, so its Jacobian is CasADi's AD
    of the residual.
    """
    nx, N = problem.nx, layout.N
    nz, nc, n = layout.n_node, layout.n_block, layout.size
    npsi, free_T = problem.n_terminal, problem.free_time
    steps = step.functions(problem)
    win = ca.SX.sym("window", layout.n_window)
    Ps = ca.SX.sym("P", steps.euler_lagrange.size1_in(1))
    r = steps.euler_lagrange(win, Ps)
    Jb = ca.jacobian(r, win)
    spb = Jb.sparsity()
    step_jac = ca.Function("step_jac", [win, Ps], [ca.sparsity_cast(Jb, ca.Sparsity.dense(spb.nnz(), 1)), r])
    p_s = model_parameters(problem, Ps)
    # the initial rows and their Jacobian with respect to z_0 = [x_0, λ_0]
    z0 = ca.SX.sym("z0", nz)
    head = _head_rows(problem, z0[:nx], z0[nx : 2 * nx], p_s)
    Jh = ca.jacobian(head, z0)
    sph = Jh.sparsity()
    head_fun = ca.Function("initial", [z0, Ps], [ca.sparsity_cast(Jh, ca.Sparsity.dense(sph.nnz(), 1)), head])
    # the terminal rows and their Jacobian with respect to [z_N, ν] = [x_N, λ_N, ν]
    zt = ca.SX.sym("zt", nz + npsi)
    term = _terminal_rows(problem, zt[:nx], zt[nx : 2 * nx], zt[nz:], p_s)
    Jt = ca.jacobian(term, zt)
    spt = Jt.sparsity()
    term_fun = ca.Function("terminal", [zt, Ps], [ca.sparsity_cast(Jt, ca.Sparsity.dense(spt.nnz(), 1)), term])

    w = ca.MX.sym("w", n)
    P = ca.MX.sym("P", Ps.numel())
    last = layout.last_node

    def effective(wn: ca.MX) -> ca.MX:
        """P, or for a free final time P with Δt = T/N and the parameter T taken from the unknowns."""
        return free_time_parameters(problem, P, wn[n - 1], N) if free_T else P

    def evaluated(wn: ca.MX, windows: ca.MX) -> tuple[ca.MX, ca.MX]:
        """The Jacobian's nonzeros (in the triplet order below) and the residual at the natural unknowns `wn`."""
        Pe = effective(wn)
        Jv, R = map_blocks(step_jac, N, [windows], [Pe])
        Jhv, gh = head_fun(wn[:nz], Pe)
        Jtv, gt = term_fun(wn[last : last + nz + npsi], Pe)
        rows = [gh, flat(R), gt]
        if free_T:
            rows.append(_time_row(problem, steps, windows, wn, Pe, layout))
        return ca.vertcat(Jhv, flat(Jv), Jtv), ca.vertcat(*rows)

    rh, ch = (np.asarray(v) for v in sph.get_triplet())
    rb, cb = (np.asarray(v) for v in spb.get_triplet())
    rt, ct = (np.asarray(v) for v in spt.get_triplet())
    k = np.arange(N)[:, None]
    rows = np.concatenate([rh, (nx + k * nc + rb).ravel(), nx + N * nc + rt])
    cols = np.concatenate([ch, (layout.window_offsets()[:, None] + cb).ravel(), last + ct])

    def pattern(rows: np.ndarray, cols: np.ndarray) -> tuple[ca.Sparsity, np.ndarray]:
        """The sparsity of the (rows, cols) triplets and the order that sorts them column-major."""
        sorted_nz = np.lexsort((rows, cols))
        colind = np.concatenate([[0], np.cumsum(np.bincount(cols, minlength=n))])
        return ca.Sparsity(n, n, colind.tolist(), rows[sorted_nz].tolist()), sorted_nz  # lists: numpy is 20x slower

    Z = layout.windows(w)  # built once: every map on w reads it
    if free_T:
        # T couples every step: CasADi's AD of the residual, in the natural order
        _, g = evaluated(w, Z)
        order, w_root = None, w
        G = root_residual = ca.Function("G", [w, P], [g], ["w", "P"], ["g"])
        jac = ca.Function("jac_g_w", [w, P], [ca.jacobian(g, w), g], ["w", "P"], ["J", "g"])
    else:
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

    # the discrete cost: the initial cost, the steps' running costs and the terminal cost
    Pe = effective(w)
    pe = model_parameters(problem, Pe)
    (costs,) = map_blocks(steps.running_cost, N, [Z], [Pe])
    phi0, _ = problem.functions["initial"](w[:nx], pe)
    cost = ca.Function("cost", [w, P], [phi0 + ca.sum2(costs) + problem.functions["phi"](w[last : last + nx], pe)])
    hu = ca.Function("control_gradient", [w, P], [map_blocks(steps.control_gradient, N, [Z], [Pe])[0]])
    time_gradient = None
    if free_T:
        time_gradient = ca.Function("time_gradient", [w, P], [_time_gradient(problem, steps, Z, w, Pe, layout)])
    return System(G, cost, hu, root_residual, jac, order, time_gradient)


def _time_gradient(problem: Problem, steps, windows: ca.MX, w: ca.MX, Pe: ca.MX, layout: Layout) -> ca.MX:
    """∂ℒ/∂T of the discrete Lagrangian: Σ_n (∂ℓ_n/∂Δt / N + ∂ℓ_n/∂T) + ∂/∂T of the endpoint Lagrangian (by AD)."""
    nx, N, nz, npsi = problem.nx, layout.N, layout.n_node, problem.n_terminal
    win = ca.SX.sym("window", layout.n_window)
    Ps = ca.SX.sym("P", Pe.numel())
    iT = time_index(problem, Ps)
    dl = ca.jacobian(steps.lagrangian(win, Ps), Ps)
    step_dT = ca.Function("step_time_gradient", [win, Ps], [ca.vertcat(dl[0], dl[iT])])
    (D,) = map_blocks(step_dT, N, [windows], [Pe])
    z0, zt = ca.SX.sym("z0", nz), ca.SX.sym("zt", nz + npsi)
    p_s = model_parameters(problem, Ps)
    E = _endpoint_lagrangian(problem, z0[:nx], z0[nx : 2 * nx], zt[:nx], zt[nz:], p_s)
    end_dT = ca.Function("endpoint_time_gradient", [z0, zt, Ps], [ca.jacobian(E, Ps)[iT]])
    last = layout.last_node
    return ca.sum2(D[0, :]) / N + ca.sum2(D[1, :]) + end_dT(w[:nz], w[last : last + nz + npsi], Pe)


def _time_row(problem: Problem, steps, windows: ca.MX, w: ca.MX, Pe: ca.MX, layout: Layout) -> ca.MX:
    """T = proj_[T_min, T_max](T − ∂ℒ/∂T): the free final time's stationarity, complementary at its bounds."""
    T = w[layout.size - 1]
    t_min, t_max = problem.final_time
    return T - ca.fmin(ca.fmax(T - _time_gradient(problem, steps, windows, w, Pe, layout), t_min), t_max)
