"""The interleaved layout of the unknowns, the per-step Functions' container and the mapping over the steps."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .._memo import ProblemMemo
from ..problem import Problem


def _grid(v: ca.MX, n: int, m: int) -> ca.MX:
    """``reshape(v, n, m)``; a dense `v` by reinterpreting its non-zeros (cheaper to build at large m)."""
    return ca.sparsity_cast(v, ca.Sparsity.dense(n, m)) if v.is_dense() else ca.reshape(v, n, m)


# ---------------------------------------------------------------------- layout
@dataclass(frozen=True)
class Layout:
    """The interleaved unknowns w = [node_0, local_1, node_1, …, local_N, node_N, tail].

    Attributes
    ----------
    n_node : int
        Unknowns per node (2nx for the indirect method, nx for the direct one).
    n_local : int
        Unknowns per step between two nodes (nu for a one-stage scheme).
    N : int
        Number of steps.
    n_tail : int
        Unknowns after the last node that belong to no step: the multipliers ν of the terminal
        constraints (indirect) and a free final time T (both methods, last).
    """

    n_node: int
    n_local: int
    N: int
    n_tail: int = 0

    @property
    def n_block(self) -> int:
        """Unknowns per step: local + node."""
        return self.n_local + self.n_node

    @property
    def n_window(self) -> int:
        """Length of a step's window [node_{n−1}, local_n, node_n]."""
        return 2 * self.n_node + self.n_local

    @property
    def size(self) -> int:
        """Number of unknowns."""
        return self.n_node + self.N * self.n_block + self.n_tail

    @property
    def last_node(self) -> int:
        """Index in w of the first entry of node N."""
        return self.N * self.n_block

    def windows(self, w: ca.MX) -> ca.MX:
        """The (n_window, N) matrix whose column n−1 is step n's window (symbolic)."""
        nb, N = self.n_block, self.N
        tail = w[self.n_node : self.n_node + N * nb] if self.n_tail else w[self.n_node :]
        return ca.vertcat(_grid(w[: N * nb], nb, N), _grid(tail, nb, N)[self.n_local :, :])

    def nodes(self, w: ca.MX) -> ca.MX:
        """The (n_node, N + 1) matrix of the nodes (symbolic)."""
        rest = w[self.n_node : self.n_node + self.N * self.n_block] if self.n_tail else w[self.n_node :]
        blocks = _grid(rest, self.n_block, self.N)
        return ca.horzcat(w[: self.n_node], blocks[self.n_local :, :])

    def tail(self, w):
        """The unknowns after the last node (symbolic or numeric)."""
        return w[self.size - self.n_tail : self.size]

    def window_offsets(self) -> np.ndarray:
        """Index in w of the first entry of each step's window."""
        return np.arange(self.N, dtype=np.int64) * self.n_block

    def pack(self, nodes: np.ndarray, local: np.ndarray, tail: np.ndarray | None = None) -> np.ndarray:
        """w from nodes (N + 1, n_node), local blocks (N, n_local) and the tail (n_tail; zeros when None)."""
        nodes = np.asarray(nodes, dtype=float).reshape(self.N + 1, self.n_node)
        local = np.asarray(local, dtype=float).reshape(self.N, self.n_local)
        end = np.zeros(self.n_tail) if tail is None else np.asarray(tail, dtype=float).reshape(self.n_tail)
        return np.concatenate([nodes[0], np.hstack([local, nodes[1:]]).ravel(), end])

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(nodes (N + 1, n_node), local (N, n_local)) from w (the tail left out: `tail`)."""
        w = np.asarray(w, dtype=float).ravel()
        blocks = w[self.n_node : self.n_node + self.N * self.n_block].reshape(self.N, self.n_block)
        return np.vstack([w[: self.n_node], blocks[:, self.n_local :]]), blocks[:, : self.n_local].copy()


# ---------------------------------------------------------------------- step Functions
@dataclass(frozen=True, eq=False)
class StepFunctions:
    """The per-step SX Functions of one problem (built once per problem, see `step_functions`).

    Attributes
    ----------
    state : casadi.Function
        ``(window, P) -> (g, l)`` on the direct window [x_{n−1}, local_n, x_n]: the step's
        constraints (nx for a τ-scheme, (s + 1) nx for s stages) and its running cost.
    euler_lagrange : casadi.Function
        ``(window, P) -> r`` on the indirect window [z_{n−1}, local_n, z_n], z = (x, λ).
    nodal : casadi.Function
        ``(window, mu, P) -> λ_{n−1}`` on the direct window, `mu` the step's multipliers
        (minus CasADi's λ_g of the step's constraints).
    control_gradient : casadi.Function
        ``(window, P) -> ∇ᵤH`` at the step's control points on the indirect window: minus the
        bound multipliers ν of a bounded control (zero on a free arc).
    running_cost : casadi.Function
        ``(window, P) -> l`` on the indirect window: the step's running cost.
    lagrangian : casadi.Function
        ``(window, P) -> ℓ`` on the indirect window: the part of the step's discrete Lagrangian that
        depends on Δt and the model parameters, Δt Σᵢ bᵢ H(Xᵢ, Uᵢ, Λᵢ) (Δt H at the τ-points for a
        τ-scheme); its derivative in T is the step's share of the free-final-time condition.
    point : casadi.Function
        ``(window, P) -> (x, u, λ)`` on the indirect window: where the continuous Hamiltonian matrix
        of the step is taken (the τ-points; for s stages the b-weighted means of the stages).
    """

    state: ca.Function
    euler_lagrange: ca.Function
    nodal: ca.Function
    control_gradient: ca.Function
    running_cost: ca.Function
    point: ca.Function
    lagrangian: ca.Function | None = None


def indirect_tail(problem: Problem) -> int:
    """Unknowns after the last node of the indirect layout: the terminal multipliers ν and a free T."""
    return problem.n_terminal + int(problem.free_time)


def direct_tail(problem: Problem) -> int:
    """Unknowns after the last node of the direct layout: a free final time T."""
    return int(problem.free_time)


# ---------------------------------------------------------------------- the per-problem cache of built steps
_STEPS: ProblemMemo[StepFunctions] = ProblemMemo(256)


def cached_step(problem: Problem, key: tuple, build: Callable[[], StepFunctions]) -> StepFunctions:
    """The step Functions of `problem` for the step `key`, built on first use and kept while the problem lives."""
    return _STEPS.get(problem, key, build)[0]


# ---------------------------------------------------------------------- mapping over the steps
def flat(M: ca.MX) -> ca.MX:
    """``vec(M)``, M's entries column by column: for a dense M its non-zeros reinterpreted as a column.

    The same column as ``casadi.vec``, but without a reshaped sparsity pattern to compute: about 7
    times cheaper to build for the (n, N) outputs of a map at N = 1e5.
    """
    return _grid(M, M.numel(), 1)


#: Steps per expanded block of `map_blocks`.
BLOCK = 16


def map_blocks(fn: ca.Function, N: int, columns: list, constants: list) -> list:
    """Evaluate the per-step `fn` over N steps in blocks of `BLOCK` expanded steps.

    `columns` are (n, N) MX inputs; `constants` are shared by every step and passed once (reduced
    inputs of the maps: repeating P over N columns, then summing it back in the reverse derivative, cost
    half of the direct build at N = 1e5).  The per-step Function is
    mapped over BLOCK steps and expanded to SX, then mapped over the blocks in MX (the remainder is
    one more expanded block), which amortises the per-call overhead of a mapped evaluation.

    Returns
    -------
    list of casadi.MX
        The outputs of `fn`, each (n_out, N).
    """
    q, r = divmod(N, BLOCK)
    shared = list(range(len(columns), len(columns) + len(constants)))  # not repeated per step

    def mapped(f: ca.Function, n: int) -> ca.Function:
        return f.map("map", "serial", n, shared, [])

    def cols(a: int, b: int) -> list:
        return list(columns) if (a, b) == (0, N) else [c[:, a:b] for c in columns]

    pieces = []
    if q:
        block = mapped(fn, BLOCK).expand() if BLOCK > 1 else fn
        pieces.append(mapped(block, q)(*cols(0, q * BLOCK), *constants))
    if r:
        pieces.append(mapped(fn, r).expand()(*cols(q * BLOCK, N), *constants))
    pieces = [list(p) if isinstance(p, (list, tuple)) else [p] for p in pieces]
    if len(pieces) == 1:
        return pieces[0]
    return [ca.horzcat(a, b) for a, b in zip(pieces[0], pieces[1])]
