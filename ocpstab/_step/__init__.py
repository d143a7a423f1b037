"""One step of a scheme, written once: the parameter layout, the unknowns' layout and the per-step equations.

Every transcription (indirect and direct), the direct NLP's derivatives and the linearisation of the
stability analysis read the step from here.  There is one step class per kind of scheme
(`step_for`): `TauStep` for the τ-schemes (`ocpstab.Scheme`) and `RKStep` for the s-stage
Runge–Kutta schemes (`ocpstab.RKScheme`); each gives the layouts, the per-step Functions and the
few numeric maps a method needs, so a method is written once for every scheme.

Parameters
----------
Every transcription takes one numeric parameter vector (`parameter_vector`):

    P = [Δt, τ, τ_λ, p]                 for a τ-scheme,
    P = [Δt, vec A, b, vec Ā, p]        for an s-stage scheme (A and Ā row by row),

a direct transcription ignores τ_λ and Ā (its costate pairing is fixed).  Δt, the scheme's
coefficients and every model parameter are symbols of the built Functions, so one build per N
(and s) serves a whole sweep and every tableau with s stages.

Unknowns
--------
The unknowns of a transcription are interleaved per step (`Layout`),

    w = [node_0, local_1, node_1, local_2, node_2, …, local_N, node_N],

with node = (x, λ) for the indirect method and node = x for the direct one.  The local block is
u_n for a τ-scheme; for s stages it carries the stages, [X_1 … X_s, Λ_1 … Λ_s, U_1 … U_s] (indirect)
and [X_1 … X_s, U_1 … U_s] (direct).  The *window* of step n, [node_{n−1}, local_n, node_n], is
contiguous in w, so a per-step Function of the window and its Jacobian map onto banded global
matrices.

Equations of step n of a τ-scheme (y_{n−τ} := τ y_{n−1} + (1 − τ) y_n, H = L + λᵀf)
-----------------------------------------------------------------------------------
state constraint (direct) and cost

    g_n = x_n − x_{n−1} − Δt f(x_{n−τ}, u_n, p),      l_n = Δt L(x_{n−τ}, u_n, p);

discrete Euler–Lagrange residual (indirect, the paper's Eq. 6 for τ_λ = τ; with control bounds
the control row is the discrete minimum principle u_n − proj_[lb, ub](u_n − ∇ᵤH))

    r_n = [(λ_{n−1} − λ_n)/Δt − ∇ₓH(x_{n−τ}, u_n, λ_{n−τ_λ});  ∇ᵤH(x_{n−τ}, u_n, λ_{n−τ_λ});
           (x_n − x_{n−1})/Δt − f(x_{n−τ}, u_n, p)];

in the order (adjoint, control, state) of the unknowns (λ_{n−1}, u_n, x_n) they pair with: with the
unknowns interleaved as above, the Jacobian of the whole system then has a structurally nonzero
diagonal (a regular control), which the structural-rank check of ``casadi.rootfinder`` and the
fill-reducing ordering of the indirect method rely on (an s-stage step orders its rows the same way);

nodal costate from a direct multiplier μ_n (see `ocpstab.methods.direct`)

    λ_{n−1} = μ_n + τΔt ∇ₓH(x_{n−τ}, u_n, μ_n).

The s-stage equations are in `ocpstab._step._rk`.
"""

from __future__ import annotations

from collections.abc import Mapping

import casadi as ca
import numpy as np

from ..problem import Problem
from ..scheme import RKScheme, Scheme
from ._layout import BLOCK as BLOCK
from ._layout import Layout as Layout
from ._layout import StepFunctions as StepFunctions
from ._layout import direct_tail as direct_tail
from ._layout import flat as flat
from ._layout import indirect_tail as indirect_tail
from ._layout import map_blocks as map_blocks
from ._nodes import NodeStep as NodeStep
from ._rk import RKStep as RKStep
from ._tau import N_SCHEME_PARAMETERS as N_SCHEME_PARAMETERS
from ._tau import TauStep as TauStep
from ._tau import multipliers_from_nodal as multipliers_from_nodal
from ._tau import split_parameters as split_parameters
from ._tau import step_functions as step_functions

__all__ = [
    "N_SCHEME_PARAMETERS",
    "TAU_STEP",
    "Layout",
    "NodeStep",
    "RKStep",
    "Step",
    "StepFunctions",
    "TauStep",
    "direct_tail",
    "flat",
    "free_time_parameters",
    "indirect_tail",
    "map_blocks",
    "model_parameters",
    "multipliers_from_nodal",
    "parameter_vector",
    "split_parameters",
    "step_for",
    "step_functions",
    "time_index",
]

#: The step of every τ-scheme.
TAU_STEP = TauStep()

#: A step class: `TauStep`, `RKStep` or `NodeStep`.
Step = TauStep | RKStep | NodeStep


def step_for(scheme: Scheme | RKScheme) -> Step:
    """The step of `scheme`: `TAU_STEP` (τ-scheme), ``RKStep(s)`` (s stages), ``NodeStep(s)`` (node controls)."""
    if scheme.kind == "tau":
        return TAU_STEP
    return NodeStep(scheme.stages) if getattr(scheme, "controls", "stages") == "nodes" else RKStep(scheme.stages)


def parameter_vector(problem: Problem, dt: float, scheme: Scheme | RKScheme, values: Mapping[str, float]) -> np.ndarray:
    """The numeric parameter vector P = [Δt, scheme coefficients, p] of every transcription."""
    return np.concatenate([[float(dt)], scheme.coefficients(), problem.parameter_vector(values)])


def model_parameters(problem: Problem, P):
    """The model parameters p: the last entries of P (symbolic or numeric), whatever the scheme."""
    return P[P.shape[0] - problem.p.numel() :]


def time_index(problem: Problem, P) -> int:
    """Index in P of the model parameter T."""
    return P.shape[0] - problem.p.numel() + problem.parameter_names.index("T")


def free_time_parameters(problem: Problem, P: ca.MX, T: ca.MX, N: int) -> ca.MX:
    """P of a free final time: Δt = T/N and the model parameter T replaced by the unknown `T` (symbolic).

    Every per-step Function reads Δt and the model parameters from P, so this one substitution
    gives the time-scaled dynamics x_n − x_{n−1} = (T/N) f and costs that contain T.
    """
    i = time_index(problem, P)
    return ca.vertcat(T / N, P[1:i], T, P[i + 1 :])
