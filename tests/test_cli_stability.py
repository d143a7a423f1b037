"""`ocpstab stability` and `ocpstab onset` on the command line."""

import json
import textwrap

import pytest

from ocpstab.cli import main
from ocpstab.models.jellyfish import alpha_threshold, eq15_eigenvalues, gamma


def run_json(capsys, argv):
    status = main([*argv, "--json", "-"])
    out = capsys.readouterr().out
    return status, json.loads(out)


def test_stability_mp(capsys):
    status, data = run_json(capsys, ["stability", "jellyfish", "--tau", "0.5", "--alpha", "1e-2", "--dt", "0.1"])
    assert status == 0
    for key in ("eigenvalues", "spectral_radius", "oscillatory", "dichotomy_preserved", "alpha_threshold"):
        assert key in data
    eig = sorted(re for re, im in data["eigenvalues"])
    assert eig == pytest.approx(sorted(eq15_eigenvalues(0.1, 1e-2)), rel=1e-10)
    assert all(im == 0 for _, im in data["eigenvalues"])
    assert data["spectral_radius"] == pytest.approx(max(eq15_eigenvalues(0.1, 1e-2)), rel=1e-10)
    assert data["oscillatory"] is False and data["dichotomy_preserved"] is True
    assert data["alpha_threshold"] == pytest.approx(alpha_threshold(0.5, 0.1), rel=1e-10)
    g = gamma(1e-2)
    assert sorted(re for re, _ in data["continuous_eigenvalues"]) == pytest.approx([-g, g], rel=1e-12)


def test_stability_ie_lost_dichotomy(capsys):
    status, data = run_json(capsys, ["stability", "jellyfish", "--tau", "iE", "--alpha", "1e-3", "--dt", "0.1"])
    assert status == 0
    assert data["dichotomy_preserved"] is False and data["spectral_radius_le_1"] is True
    assert data["oscillatory"] is True and data["n_growing"] == 0 and data["n_growing_continuous"] == 1
    assert data["alpha_threshold"] == pytest.approx(1.0101010101e-2, rel=1e-10)


def test_stability_direct_ie_has_no_threshold(capsys):
    argv = ["stability", "jellyfish", "--tau", "0", "--alpha", "1e-3", "--dt", "0.1", "--method", "direct"]
    status, data = run_json(capsys, argv)
    assert status == 0 and data["alpha_threshold"] is None
    assert data["scheme"] == {"tau": 0.0, "tau_costate": 1.0, "name": "tau=(0, 1)"}
    assert data["oscillatory"] is False and data["dichotomy_preserved"] is True


def test_onset_indirect_and_direct(capsys, tmp_path):
    out = tmp_path / "onset.json"
    assert main(["onset", "jellyfish", "--method", "indirect", "--tau", "0.5", "--dt", "0.1", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    th = alpha_threshold(0.5, 0.1)
    assert data["theory_alpha"] == pytest.approx(th, rel=1e-10)
    assert 0.95 * th <= data["observed_alpha"] <= th
    lo, hi = data["bracket"]
    assert lo <= data["observed_alpha"] <= hi
    argv = ["onset", "jellyfish", "--method", "direct", "--tau", "0", "--dt", "0.1", "--alpha-range", "1e-5:1"]
    status, data = run_json(capsys, argv)
    assert status == 0 and data["observed_alpha"] is None and data["theory_alpha"] is None
    assert data["bracket"] is None and data["alpha_range"] == [1e-5, 1.0]


@pytest.mark.parametrize("bad", ["1:1e-5", "1e-3", "a:b", "0:1", "1e-3:1e-3"])
def test_onset_bad_alpha_range(capsys, bad):
    argv = ["onset", "jellyfish", "--method", "indirect", "--tau", "0.5", "--dt", "0.1", "--alpha-range", bad]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--alpha-range" in err and len(err.strip().splitlines()) == 1


def test_stability_of_a_nonlinear_user_model(capsys, tmp_path):
    path = tmp_path / "sine.py"
    path.write_text(
        textwrap.dedent(
            """
            import casadi as ca
            from ocpstab import Problem

            def sine():
                x, u, alpha = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("alpha")
                return Problem.define(name="sine", states=x, controls=u, parameters=[(alpha, 1e-2, "w", True)],
                                      dynamics=-x + 0.3 * ca.sin(x) + u,
                                      running_cost=0.5 * (x - 1) ** 2 + 0.5 * alpha * u ** 2,
                                      initial_state=0.0, horizon=1.0)
            """
        )
    )
    argv = ["stability", f"{path}:sine", "--tau", "0", "--alpha", "1e-3", "--dt", "0.1"]
    status, data = run_json(capsys, argv)
    assert status == 0 and data["linearised"] is True
    assert data["dichotomy_preserved"] is False and data["solve"]["status"] == "dichotomy_lost"
    assert data["steps"] == 10 and data["alpha_threshold"] is None
    status, data = run_json(capsys, [*argv[:3], "0.5", *argv[4:]])
    assert status == 0 and data["dichotomy_preserved"] is True and data["solve"]["success"] is True


def test_a_large_model_prints_its_largest_eigenvalues_and_json_all(capsys, tmp_path):
    args = ["stability", "heat:nx=10", "--tau", "0.5", "--alpha", "1e-2", "--dt", "0.01"]
    assert main(args) == 0
    line = capsys.readouterr().out
    out = tmp_path / "s.json"
    assert main([*args, "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert len(data["eigenvalues"]) == 20  # 2 nx
    shown = line.split("eigenvalues [")[1].split(", …")[0].split(", ")
    assert len(shown) == 8 and "(20 in all, by decreasing modulus; --json has every one)" in line
    moduli = sorted((abs(complex(*e)) if isinstance(e, list) else abs(e) for e in data["eigenvalues"]), reverse=True)
    assert [abs(float(v)) for v in shown] == pytest.approx(moduli[:8], rel=1e-9)
