"""Runge–Kutta and collocation schemes as data: Butcher tableaux, their adjoints, orders and stability.

A scheme with s stages advances a step of length h = Δt from t_{n−1} by

    X_i = x_{n−1} + h Σ_j a_ij f(X_j, U_j),      x_n = x_{n−1} + h Σ_i b_i f(X_i, U_i),

with the stage X_i at t_{n−1} + c_i h, c = A·1.  The τ-scheme is the one-stage tableau
a₁₁ = 1 − τ, b₁ = 1 ([tau_tableau][ocpstab.tableau.tau_tableau]): its stage is x_{n−τ}.

The presets are built from the nodes the libraries give (``casadi.collocation_points`` for
Gauss–Legendre and Radau IIA, the roots of a Legendre derivative for Lobatto), never from typed
coefficient tables: a collocation tableau has a_ij = ∫₀^{c_i} ℓ_j and b_j = ∫₀¹ ℓ_j with ℓ_j the
Lagrange polynomials of the nodes.  The direct transcription of a tableau with b_i > 0 is the
partitioned scheme of the tableau and its adjoint ([adjoint_tableau][ocpstab.tableau.adjoint_tableau],
W. Hager, Numer. Math. 87, 2000).  The theory these functions compute is in docs/theory-rk.md.
"""

from __future__ import annotations

from ._data import PRESETS as PRESETS
from ._data import ButcherTableau as ButcherTableau
from ._data import adjoint_tableau as adjoint_tableau
from ._data import gauss as gauss
from ._data import lobatto_iiia as lobatto_iiia
from ._data import lobatto_iiib as lobatto_iiib
from ._data import preset_names as preset_names
from ._data import radau_iia as radau_iia
from ._data import tableau_for as tableau_for
from ._data import tau_tableau as tau_tableau
from ._nodes import node_control_alpha_threshold as node_control_alpha_threshold
from ._nodes import node_control_eigenvalues as node_control_eigenvalues
from ._nodes import node_control_oscillates as node_control_oscillates
from ._nodes import node_control_pencil as node_control_pencil
from ._orders import MAX_ORDER as MAX_ORDER
from ._orders import classical_order as classical_order
from ._orders import is_symplectic as is_symplectic
from ._orders import is_symplectic_pair as is_symplectic_pair
from ._orders import order_residuals as order_residuals
from ._orders import partitioned_order as partitioned_order
from ._orders import rooted_trees as rooted_trees
from ._orders import simplifying_assumptions as simplifying_assumptions
from ._tables import direct_table as direct_table
from ._tables import preset_table as preset_table
from ._theory import StabilityFunction as StabilityFunction
from ._theory import alpha_threshold as alpha_threshold
from ._theory import dichotomy_loss_gamma_dt as dichotomy_loss_gamma_dt
from ._theory import dichotomy_loss_intervals as dichotomy_loss_intervals
from ._theory import direct_alpha_threshold as direct_alpha_threshold
from ._theory import direct_eigenvalues as direct_eigenvalues
from ._theory import direct_oscillates as direct_oscillates
from ._theory import direct_oscillation_sigma as direct_oscillation_sigma
from ._theory import direct_stage_determinant as direct_stage_determinant
from ._theory import indirect_eigenvalues as indirect_eigenvalues
from ._theory import jellyfish_matrix as jellyfish_matrix
from ._theory import oscillation_onset_gamma_dt as oscillation_onset_gamma_dt
from ._theory import stability_function as stability_function
from ._theory import transfer_matrix as transfer_matrix

__all__ = [
    "MAX_ORDER",
    "PRESETS",
    "ButcherTableau",
    "StabilityFunction",
    "adjoint_tableau",
    "alpha_threshold",
    "classical_order",
    "dichotomy_loss_gamma_dt",
    "dichotomy_loss_intervals",
    "direct_alpha_threshold",
    "direct_eigenvalues",
    "direct_oscillates",
    "direct_oscillation_sigma",
    "direct_stage_determinant",
    "direct_table",
    "gauss",
    "indirect_eigenvalues",
    "is_symplectic",
    "is_symplectic_pair",
    "jellyfish_matrix",
    "lobatto_iiia",
    "lobatto_iiib",
    "node_control_alpha_threshold",
    "node_control_eigenvalues",
    "node_control_oscillates",
    "node_control_pencil",
    "order_residuals",
    "oscillation_onset_gamma_dt",
    "partitioned_order",
    "preset_names",
    "preset_table",
    "radau_iia",
    "rooted_trees",
    "simplifying_assumptions",
    "stability_function",
    "tableau_for",
    "tau_tableau",
    "transfer_matrix",
]
