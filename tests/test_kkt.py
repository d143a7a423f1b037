"""The direct KKT recurrence of a linear-quadratic problem (`ocpstab.kkt`), read off the built NLP.

Checked against three independent references:

- the jellyfish's hand-assembled pencil (`ocpstab.tableau.node_control_pencil`), node and stage controls;
- the heat model mode by mode: each sine mode is a jellyfish with m = 1, b = its decay rate, so the
  recurrence's modes are the union of those of the per-mode pencils;
- for stage controls, the transfer matrices of the indirect scheme the direct one satisfies (`pairing`:
  the linearised one-step map, another derivation altogether), on three models.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import ocpstab
from ocpstab import RKScheme
from ocpstab.errors import InputError
from ocpstab.kkt import direct_kkt_modes, direct_kkt_oscillates, direct_kkt_pencil
from ocpstab.methods import Direct
from ocpstab.models import jellyfish, load_model
from ocpstab.models.heat import mode_rates
from ocpstab.onset import theoretical_onset
from ocpstab.tableau import PRESETS, node_control_alpha_threshold, node_control_eigenvalues

ROOT = Path(__file__).resolve().parents[1]
DAMPED = f"{ROOT}/examples/models/damped_oscillator.py:damped_oscillator"
NODE_SCHEMES = ("trapezoidal", "hermite-simpson", "lobatto3")


def _same(a: np.ndarray, b: np.ndarray, rtol: float = 1e-7) -> bool:
    a, b = np.sort_complex(np.asarray(a)), np.sort_complex(np.asarray(b))
    return a.shape == b.shape and np.allclose(a, b, rtol=rtol, atol=0)


@pytest.mark.parametrize("dt", [0.05, 0.1, 0.2])
@pytest.mark.parametrize("alpha", [0.5, 1e-2, 1e-4])
@pytest.mark.parametrize("controls", ["nodes", "stages"])
@pytest.mark.parametrize("name", NODE_SCHEMES)
def test_the_jellyfish_modes_are_the_hand_assembled_pencils(name, controls, alpha, dt):
    problem = jellyfish()
    values = problem.values({"alpha": alpha})
    modes = direct_kkt_modes(problem, dt, RKScheme(name, controls=controls), values)
    hand = node_control_eigenvalues(RKScheme(name).tableau, dt, alpha, values["m"], values["b"], controls=controls)
    assert _same(modes, hand)


@pytest.mark.parametrize("alpha", [1e-1, 1e-3])
@pytest.mark.parametrize("name", ["trapezoidal", "hermite-simpson"])
def test_the_heat_modes_are_the_per_mode_pencils(name, alpha):
    nx, dt = 4, 0.05
    problem = load_model(f"heat:nx={nx}")
    modes = direct_kkt_modes(problem, dt, RKScheme(name, controls="nodes"), problem.values({"alpha": alpha}))
    per_mode = [node_control_eigenvalues(RKScheme(name).tableau, dt, alpha, 1.0, rate) for rate in mode_rates(nx, 1.0)]
    assert _same(modes, np.concatenate(per_mode))


@pytest.mark.parametrize("alpha", [1e-2, 1e-5])
@pytest.mark.parametrize("name", ["gauss2", "radau2", "gauss3", "hermite-simpson"])
@pytest.mark.parametrize("model", ["jellyfish", DAMPED, "heat:nx=4"])
def test_with_stage_controls_the_modes_are_the_pairings_transfer_matrix_eigenvalues(model, name, alpha):
    problem, dt, scheme = load_model(model), 0.1, RKScheme(name)
    modes = direct_kkt_modes(problem, dt, scheme, problem.values({"alpha": alpha}))
    report = ocpstab.stability.analyse(problem, dt, Direct().pairing(scheme), {"alpha": alpha})
    eig = np.asarray(report.eigenvalues)
    assert _same(modes, eig[np.abs(eig) > 1.0], rtol=1e-6)


@pytest.mark.parametrize("dt", [0.05, 0.1, 0.2])
def test_the_trapezoidal_node_control_onset_is_mps(dt):
    """Trapezoidal node controls have MP's modes R(±γΔt): they turn at γΔt = 2, γ² = 1 + 1/α (m = b = 1).

    Near the onset a mode passes through a pole, where the shifted solve resolves it only to a few
    parts in 1e8 (the hand-assembled pencil, better scaled, to a few in 1e9).
    """
    problem = jellyfish()
    found = theoretical_onset(problem, dt, RKScheme("trapezoidal", controls="nodes"), {}, alpha_range=(1e-8, 1e4))
    closed = dt * dt / (4.0 - dt * dt)
    assert found.kind == "crossing"
    assert found.alpha == pytest.approx(closed, rel=1e-7)
    assert node_control_alpha_threshold(PRESETS["lobatto2"], dt) == pytest.approx(closed, rel=1e-7)


def test_hermite_simpson_node_modes_turn_but_do_not_alternate():
    """In its complex window (0.044 < α/Δt² < 0.157) the modes turn by less than 41° per step: no onset."""
    problem, dt = jellyfish(), 0.1
    scheme = RKScheme("hermite-simpson", controls="nodes")
    values = problem.values({"alpha": 0.1 * dt * dt})
    modes = direct_kkt_modes(problem, dt, scheme, values)
    assert np.all(modes.imag != 0) and not direct_kkt_oscillates(problem, dt, scheme, values)
    assert theoretical_onset(problem, dt, scheme, {}, alpha_range=(1e-8, 1e4)).kind == "never"


def test_refusals_name_what_is_missing():
    with pytest.raises(InputError, match="is not"):
        direct_kkt_pencil(load_model("pendulum"), 0.1, RKScheme("trapezoidal", controls="nodes"), {})
    jelly = jellyfish()
    with pytest.raises(InputError, match="beyond its two neighbouring blocks"):  # a τ-step's cost couples nodes
        direct_kkt_pencil(jelly, 0.1, "MP", jelly.values())
    damped = load_model(DAMPED)
    with pytest.raises(InputError, match="turn"):
        direct_kkt_oscillates(damped, 0.1, RKScheme("trapezoidal", controls="nodes"), damped.values())
