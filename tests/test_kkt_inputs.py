"""The node-control KKT theory (`ocpstab.kkt`): bad arguments are InputErrors naming them; a model whose
derivatives are not finite gives a theory that is not judged, with its reason, never an internal error."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ocpstab import InputError
from ocpstab.cli import main
from ocpstab.kkt import direct_kkt_oscillates, direct_kkt_pencil, kkt_modes
from ocpstab.models import load_model
from ocpstab.sweep import run_sweep

#: A linear-quadratic model whose dynamics coefficient is a hostile number.
HOSTILE = """
import math
import casadi as ca
from ocpstab import Problem

def _lq(gain):
    x, u, alpha = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("alpha")
    return Problem.define(name="hostile", states=x, controls=u, parameters=[(alpha, 0.1, "control weight", True)],
                          dynamics=-gain * x + u, running_cost=0.5 * (x - 1) ** 2 + 0.5 * alpha * u ** 2,
                          initial_state=0.0, horizon=1.0)

def nan():
    return _lq(math.nan)

def inf():
    return _lq(math.inf)

def huge():
    return _lq(1e300)
"""


@pytest.fixture
def hostile(tmp_path):
    path = tmp_path / "hostile.py"
    path.write_text(HOSTILE)
    return lambda name: f"{path}:{name}"


@pytest.fixture
def jelly():
    problem = load_model("jellyfish")
    return problem, problem.values({"alpha": 1e-2})


@pytest.mark.parametrize(
    ("change", "argument"),
    [
        ({"problem": None}, "`problem`"),
        ({"problem": "jellyfish"}, "`problem`"),
        ({"dt": math.nan}, "`dt`"),
        ({"dt": 0.0}, "`dt`"),
        ({"dt": -0.1}, "`dt`"),
        ({"dt": math.inf}, "`dt`"),
        ({"dt": "0.1"}, "`dt`"),
        ({"dt": True}, "`dt`"),
        ({"scheme": "no-such-scheme"}, "scheme"),
        ({"values": 3}, "`values`"),
        ({"values": {"alpha": -1.0}}, "alpha"),
        ({"values": {"nope": 1.0}}, "nope"),
    ],
    ids=lambda v: repr(v) if not isinstance(v, str) else v,
)
@pytest.mark.parametrize("function", [kkt_modes, direct_kkt_pencil, direct_kkt_oscillates], ids=lambda f: f.__name__)
def test_bad_arguments_are_input_errors_naming_them(jelly, function, change, argument):
    problem, values = jelly
    args = {"problem": problem, "dt": 0.1, "scheme": "trapezoidal-nodes", "values": values, **change}
    with pytest.raises(InputError, match=argument.replace("`", "`?")):
        function(args["problem"], args["dt"], args["scheme"], args["values"])


def test_the_valid_point_still_classifies(jelly):
    # the trapezoid with node controls on the jellyfish: modes of the pencil by scipy's QZ, independently
    scipy_linalg = pytest.importorskip("scipy.linalg")
    problem, values = jelly
    found = kkt_modes(problem, 0.1, "trapezoidal-nodes", values)
    assert found.oscillatory is not None and found.reason == ""
    E, F = direct_kkt_pencil(problem, 0.1, "trapezoidal-nodes", values)
    z = scipy_linalg.eigvals(-E, F)  # E v + z F v = 0
    z = z[np.isfinite(z) & (np.abs(z) > 1.0) & (np.abs(z) < 1e8)]
    assert np.allclose(np.sort(np.abs(z))[::-1], np.abs(found.modes), rtol=1e-8)


@pytest.mark.parametrize("name", ["nan", "inf", "huge"])
def test_a_hostile_model_is_not_judged_with_a_reason(hostile, name):
    problem = load_model(hostile(name))
    values = problem.values({"alpha": 1e-2})
    found = kkt_modes(problem, 0.1, "trapezoidal-nodes", values)
    assert found.oscillatory is None and found.reason
    expected = "singular for every shift" if name == "huge" else "not finite"
    assert expected in found.reason, found.reason
    with pytest.raises(InputError, match=r"KKT|pencil"):
        direct_kkt_oscillates(problem, 0.1, "trapezoidal-nodes", values)


@pytest.mark.parametrize("name", ["nan", "inf", "huge"])
def test_onset_of_a_hostile_model_with_node_controls_has_no_theory(hostile, capsys, name):
    status = main(["onset", hostile(name), "--scheme", "trapezoidal-nodes", "--method", "direct", "--dt", "0.1"])
    captured = capsys.readouterr()
    assert "internal error" not in captured.err and "Traceback" not in captured.err
    assert status == 0, captured.err
    assert "theory none" in captured.out and "no theory:" in captured.out


def test_a_sweep_of_a_hostile_model_with_node_controls_records_unknown_theory(hostile):
    problem = load_model(hostile("nan"))
    sweep = run_sweep(
        problem, methods=("direct",), taus=("trapezoidal-nodes",), alpha=(1e-2, 1e-1, 2), dt=(0.1, 0.2, 2)
    )
    assert len(sweep.records) == 4
    for rec in sweep.records:
        assert rec["theory_class"] == "unknown" and not rec["status"].startswith("error"), rec
