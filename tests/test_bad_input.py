"""Bad-input battery: the API and the command line reject bad input with a clear error naming the argument.

API: the error is an InputError (a ValueError) or, for a model definition or a model
file, a ModelError (an InputError).  Command line: exit status 2, one line on standard
error, no traceback, and no output file written or changed.  A solver that fails gives
``success=False``, never an exception.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import ocpstab
from ocpstab import IE, MP, InputError, ModelError, Problem, Status, solve_direct, solve_indirect, transcribe_indirect
from ocpstab._io import atomic_write, ensure_writable_dir, write_json
from ocpstab.cli import main
from ocpstab.models import jellyfish, load_model
from ocpstab.scheme import Scheme, as_scheme

from .helpers import singular_control, swing_up

ROOT = Path(__file__).resolve().parents[1]
JELLY = ["jellyfish", "--tau", "0.5", "--alpha", "1e-2", "--dt", "0.1"]
#: One error line: ``ocpstab: error: ...`` (bad input) or ``ocpstab COMMAND: error: ...`` (a usage error).
ERROR_LINE = re.compile(r"ocpstab(?: [a-z]+)?: error: [^\n]+\n")


def _one_error_line(err: str) -> bool:
    return ERROR_LINE.fullmatch(err) is not None


# ---------------------------------------------------------------------- model definitions
def _oscillator(**changes):
    """Problem.define arguments of a valid two-state problem, with `changes` applied."""
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u")
    alpha, k = ca.SX.sym("alpha"), ca.SX.sym("k")
    args = {
        "name": "osc",
        "states": x,
        "controls": u,
        "parameters": [(alpha, 0.1, "control weight", True), (k, 1.0)],
        "dynamics": ca.vertcat(x[1], -k * x[0] + u),
        "running_cost": ca.sumsqr(x) + alpha * u**2,
        "initial_state": [1.0, 0.0],
        "horizon": 1.0,
    }
    syms = {"x": x, "u": u, "alpha": alpha, "k": k}
    for key, value in changes.items():
        args[key] = value(syms) if callable(value) else value
    return args


DEFINITION_CASES = {
    "f wrong shape": ({"dynamics": lambda s: s["x"][0]}, "`dynamics` must have shape (2, 1), got (1, 1)"),
    "f too long": ({"dynamics": lambda s: ca.vertcat(s["x"], s["u"])}, "`dynamics` must have shape (2, 1)"),
    "f is MX": ({"dynamics": ca.MX.sym("q", 2)}, "`dynamics` must be a casadi.SX expression"),
    "f is a string": ({"dynamics": "x"}, "`dynamics` must be a casadi.SX expression"),
    "L not scalar": ({"running_cost": lambda s: s["x"]}, "`running_cost` must have shape (1, 1), got (2, 1)"),
    "phi not scalar": ({"terminal_cost": lambda s: s["x"]}, "`terminal_cost` must have shape (1, 1)"),
    "undeclared symbol in f": (
        {"dynamics": lambda s: ca.vertcat(s["x"][1], ca.SX.sym("zz") + s["u"])},
        "`dynamics` depends on undeclared symbols ['zz']",
    ),
    "phi depends on u": ({"terminal_cost": lambda s: s["u"] ** 2}, "`terminal_cost` depends on undeclared"),
    "x0 depends on x": ({"initial_state": lambda s: s["x"]}, "`initial_state` depends on undeclared symbols"),
    "x0 wrong shape": ({"initial_state": [1.0, 0.0, 0.0]}, "`initial_state` must have shape (2, 1)"),
    "x0 NaN": ({"initial_state": [math.nan, 0.0]}, "`initial_state` must be finite"),
    "duplicate names": (
        {"parameters": lambda s: [(s["alpha"], 0.1), (s["k"], 1.0), (ca.SX.sym("k"), 2.0)]},
        "`parameters`: duplicate names ['k']",
    ),
    "parameter named like a state": (
        {"parameters": lambda s: [(s["alpha"], 0.1), (ca.SX.sym("x_0"), 1.0)]},
        "names ['x_0'] are also used by states",
    ),
    "alpha default negative": ({"parameters": lambda s: [(s["alpha"], -0.1)]}, "`alpha`"),
    "default not a number": ({"parameters": lambda s: [(s["alpha"], "small")]}, "`parameters[0]` (alpha)"),
    "default infinite": ({"parameters": lambda s: [(s["alpha"], 0.1), (s["k"], math.inf)]}, "`k`"),
    "parameter not a tuple": ({"parameters": ["alpha"]}, "`parameters[0]` must be a tuple"),
    "parameters a dict": ({"parameters": {"alpha": 0.1}}, "`parameters` must be a sequence"),
    "vector parameter": (
        {"parameters": lambda s: [(s["alpha"], 0.1), (ca.SX.sym("kk", 2), 1.0)]},
        "`parameters[1]`: the symbol must be one scalar",
    ),
    "horizon negative": ({"horizon": -1.0}, "`T`"),
    "horizon a string": ({"horizon": "ten"}, "`horizon` must be a number"),
    "horizon missing": ({"horizon": None}, "`horizon`"),
    "horizon and T": (
        {"parameters": lambda s: [(s["alpha"], 0.1), (s["k"], 1.0), (ca.SX.sym("T"), 2.0)]},
        "either as `horizon` or as a parameter named 'T'",
    ),
    "states MX": ({"states": ca.MX.sym("x", 2)}, "`states` must be a casadi.SX column of symbols"),
    "states an expression": ({"states": lambda s: 2 * s["x"]}, "`states` must consist of purely symbolic"),
    "controls unused": (
        {"dynamics": lambda s: ca.vertcat(s["x"][1], -s["x"][0]), "running_cost": lambda s: ca.sumsqr(s["x"])},
        "the controls enter neither `dynamics` nor `running_cost`",
    ),
    "empty name": ({"name": ""}, "`name` must be a non-empty string"),
    "exact not callable": ({"exact": 5}, "`exact` must be a function"),
}


@pytest.mark.parametrize("case", DEFINITION_CASES, ids=list(DEFINITION_CASES))
def test_bad_definition(case):
    changes, expected = DEFINITION_CASES[case]
    with pytest.raises(ModelError) as info:
        Problem.define(**_oscillator(**changes))
    assert expected in str(info.value)
    assert isinstance(info.value, ValueError)


def test_valid_definition_is_accepted():
    problem = Problem.define(**_oscillator())
    assert problem.nx == 2 and problem.nu == 1 and problem.is_linear_quadratic
    listed = Problem.define(**_oscillator(dynamics=lambda s: [s["x"][1], -s["k"] * s["x"][0] + s["u"]]))
    point = ([0.3, -0.7], [1.1], [0.1, 2.0, 1.0])  # a list of expressions is stacked as a column
    assert np.allclose(np.asarray(listed.functions["f"](*point)), [[-0.7], [1.1 - 2.0 * 0.3]])
    with pytest.raises(ModelError, match="`dynamics` must be a list of scalar expressions"):
        Problem.define(**_oscillator(dynamics=lambda s: [s["x"][1], "fast"]))


# ---------------------------------------------------------------------- solve arguments
@pytest.fixture(scope="module")
def jelly():
    return jellyfish()


SOLVE_CASES = {
    "alpha zero": (dict(params={"alpha": 0.0}), "`alpha`"),
    "alpha negative": (dict(params={"alpha": -1e-2}), "`alpha`"),
    "alpha NaN": (dict(params={"alpha": math.nan}), "`alpha`"),
    "alpha infinite": (dict(params={"alpha": math.inf}), "`alpha`"),
    "alpha a string": (dict(params={"alpha": "small"}), "`alpha`"),
    "alpha a bool": (dict(params={"alpha": True}), "`alpha`"),
    "mass zero": (dict(params={"m": 0.0}), "`m`"),
    "unknown parameter": (dict(params={"mass": 2.0}), "unknown parameter `mass`"),
    "params a list": (dict(params=[1e-2]), "`params` must be a mapping"),
    "dt zero": (dict(dt=0.0), "`dt`"),
    "dt negative": (dict(dt=-0.1), "`dt`"),
    "dt NaN": (dict(dt=math.nan), "`dt`"),
    "dt infinite": (dict(dt=math.inf), "`dt`"),
    "dt a string": (dict(dt="0.1"), "`dt`"),
    "dt not dividing T": (dict(dt=0.3), "`dt` = 0.3 must divide the horizon T = 10"),
    "dt larger than T": (dict(dt=20.0), "`dt` = 20 must divide"),
    "dt far too small": (dict(dt=1e-300), "at most 1e+07"),
    "tau above 1": (dict(scheme=1.5), "`tau` must be a number in [0, 1]"),
    "tau negative": (dict(scheme=-0.1), "`tau` must be a number in [0, 1]"),
    "tau NaN": (dict(scheme=math.nan), "`tau`"),
    "tau unknown name": (dict(scheme="RK4"), "one of iE, MP, eE"),
    "tau None": (dict(scheme=None), "`tau`"),
    "solver unknown": (dict(solver="lu"), "`solver` must be one of newton"),
    "solver option unknown": (
        dict(solver_options={"bogus": 1}),
        "`solver_options` rejected by CasADi's newton: Unknown",
    ),
    "solver option wrong type": (dict(solver_options={"max_iter": "many"}), "max_iter"),
    "solver options a list": (dict(solver_options=[("max_iter", 3)]), "`solver_options` must be a mapping"),
    "linear solver unknown": (dict(solver_options={"linear_solver": "nope"}), "'nope'"),
    "tol negative": (dict(tol=-1.0), "`tol` must be a number in (0, 1)"),
    "tol NaN": (dict(tol=math.nan), "`tol`"),
    "guess wrong size": (dict(guess=np.zeros(3)), "`guess` vector must have 302 entries"),
    "guess a string": (dict(guess="zeros"), "`guess` must be a Result"),
    "guess NaN": (dict(guess=np.full(302, np.nan)), "`guess` must be finite"),
    "guess mapping incomplete": (dict(guess={"x": np.zeros(101)}), "`guess` mapping lacks keys ['u']"),
    "guess mapping wrong shapes": (
        dict(guess={"x": np.zeros(5), "lam": np.zeros(5), "u": np.zeros(5)}),
        "`guess['x']` must have shape (101, 1)",
    ),
    "continuation a number": (dict(continuation=5), "`continuation` must be 'auto', None or a sequence"),
    "continuation unknown word": (dict(continuation="fast"), "`continuation` must be 'auto'"),
    "continuation negative alpha": (dict(continuation=[1.0, -1.0]), "`continuation` values of alpha"),
}


@pytest.mark.parametrize("case", SOLVE_CASES, ids=list(SOLVE_CASES))
def test_bad_solve_argument(jelly, case):
    changes, expected = SOLVE_CASES[case]
    kwargs = {"dt": 0.1, "scheme": MP, "params": {"alpha": 1e-2}, **changes}
    dt, scheme, params = kwargs.pop("dt"), kwargs.pop("scheme"), kwargs.pop("params")
    with pytest.raises(InputError) as info:
        solve_indirect(jelly, dt, scheme, params, **kwargs)
    assert expected in str(info.value)


@pytest.mark.parametrize(
    ("call", "expected"),
    [
        (lambda p: transcribe_indirect(p, 0), "`N` must be an integer ≥ 1"),
        (lambda p: transcribe_indirect(p, 10.0), "`N` must be an integer ≥ 1"),
        (lambda p: Scheme(0.5, tau_costate=2.0), "`tau_costate` must be a number in [0, 1]"),
        (lambda p: as_scheme("0.5.1"), "`tau`"),
        (lambda p: p.values({"T": -1.0}), "`T`"),
        (lambda p: ocpstab.quadratic_cost(p.x, p.u, np.eye(2), np.eye(1), [0.0], 1.0), "`R` must have shape (1, 1)"),
        (lambda p: ensure_writable_dir(ROOT / "README.md" / "sub"), "`out` (--out)"),
    ],
    ids=["N zero", "N float", "tau_costate", "tau text", "T negative", "R shape", "out under a file"],
)
def test_other_bad_api_inputs(jelly, call, expected):
    with pytest.raises(InputError) as info:
        call(jelly)
    assert expected in str(info.value)


def test_numpy_numbers_are_accepted(jelly):
    """Not an error: numpy scalars are numbers (τ as np.float32 or np.int64 was wrongly rejected)."""
    r = solve_indirect(jelly, np.float64(0.1), np.float32(0.5), {"alpha": np.float32(1e-2)})
    assert r.success and r.scheme == MP
    assert solve_indirect(jelly, 0.1, np.int64(0)).scheme == IE


# ---------------------------------------------------------------------- solver failures
@pytest.mark.parametrize(
    ("make", "dt", "scheme", "kwargs"),
    [
        (jellyfish, 0.1, MP, {"solver_options": {"max_iter": 0}}),
        (swing_up, 0.1, MP, {"solver_options": {"max_iter": 3}, "continuation": None}),
        (swing_up, 0.1, MP, {"solver": "fast_newton", "solver_options": {"max_iter": 1}, "continuation": None}),
    ],
    ids=["max_iter 0", "nonlinear, 3 Newton steps, no continuation", "fast_newton 1 step"],
)
def test_failed_solver_is_a_status(make, dt, scheme, kwargs):
    r = solve_indirect(make(), dt, scheme, **kwargs)
    assert r.success is False
    assert r.status in (Status.SOLVER_FAILED, Status.RESIDUAL_TOO_LARGE, Status.NONFINITE)
    assert r.message and r.status.explanation in r.message


def test_singular_control_hessian_is_refused_by_the_indirect_method_and_a_status_for_the_direct():
    """L linear in u: ∂²H/∂u² ≡ 0, so ∇ᵤH = 0 cannot determine u."""
    problem = singular_control()
    with pytest.raises(ModelError, match="running_cost"):
        solve_indirect(problem, 0.1, IE, continuation=None)
    # the discrete problem is well posed: cost Σ Δt x_n² + α (x_N − x_0) (implicit Euler), minimised by
    # x_n = 0 for 0 < n < N and x_N = −α / (2 Δt), which the direct method finds
    r = solve_direct(problem, 0.1, IE)
    assert r.success, r.message
    assert np.allclose(r.x[1:-1, 0], 0.0, atol=1e-8) and r.x[-1, 0] == pytest.approx(-1e-2 / 0.2, abs=1e-8)
    written = json.loads(json.dumps(ocpstab.result.jsonable(r.to_dict()), allow_nan=False))  # strict JSON
    assert written["success"] is True and written["x"][-1] == [pytest.approx(-1e-2 / 0.2, abs=1e-8)]


# ---------------------------------------------------------------------- model files
GOOD_MODEL = """
import casadi as ca
from ocpstab import Problem

def make():
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    alpha, gain = ca.SX.sym("alpha"), ca.SX.sym("gain")
    return Problem.define(name="mine", states=x, controls=u,
                          parameters=[(alpha, 0.1, "control weight", True), (gain, 1.0, "input gain")],
                          dynamics=-x + gain * u, running_cost=0.5 * (x - 1) ** 2 + 0.5 * alpha * u ** 2,
                          initial_state=0.0, horizon=1.0)

PROBLEM = make()
NUMBER = 42

def needs_argument(scale):
    return make()

def returns_number():
    return 3

def raises():
    raise RuntimeError("no licence for this model")
"""

MODEL_FILE_CASES = {
    "missing file": ("absent.py:make", None, "model file '{dir}/absent.py' does not exist"),
    "a folder": ("{dir}:make", None, "is not a file"),
    "syntax error": ("bad.py:make", "def make(:\n    pass\n", "has a syntax error at line 1"),
    "raises on import": (
        "boom.py:make",
        "import numpy\nraise ImportError('needs torch')\n",
        "raised ImportError on import: needs torch",
    ),
    "exits on import": ("exits.py:make", "import sys\nsys.exit(3)\n", "raised SystemExit on import"),
    "lacks NAME": ("good.py:nothing", GOOD_MODEL, "has no attribute 'nothing'; it defines"),
    "NAME not a problem": (
        "good.py:NUMBER",
        GOOD_MODEL,
        "'NUMBER' in model file '{dir}/good.py' must be an ocpstab.Problem",
    ),
    "NAME needs arguments": ("good.py:needs_argument", GOOD_MODEL, "must be callable without arguments"),
    "NAME returns the wrong type": ("good.py:returns_number", GOOD_MODEL, "must return an ocpstab.Problem, got int"),
    "NAME raises": (
        "good.py:raises",
        GOOD_MODEL,
        "raises() in model file '{dir}/good.py' raised RuntimeError: no licence",
    ),
    "NAME empty": ("good.py:", GOOD_MODEL, "the NAME is empty"),
    "NAME not an identifier": ("good.py:make()", GOOD_MODEL, "must be a Python identifier"),
    "no NAME": ("good.py", GOOD_MODEL, "path/to/file.py:NAME"),
    "bad definition inside": (
        "def.py:make",
        "import casadi as ca\nfrom ocpstab import Problem\n\ndef make():\n"
        "    x, u, a = ca.SX.sym('x'), ca.SX.sym('u'), ca.SX.sym('alpha')\n"
        "    return Problem.define(name='d', states=x, controls=u, parameters=[(a, 1.0)],\n"
        "                          dynamics=ca.vertcat(x, x), running_cost=u**2, initial_state=0, horizon=1)\n",
        "make() in model file '{dir}/def.py': `dynamics` must have shape (1, 1), got (2, 1)",
    ),
}


def _write_model(tmp_path, spec, text):
    if text is not None:
        (tmp_path / spec.split(":")[0]).write_text(text)
    return str(tmp_path / spec) if not spec.startswith("{dir}") else spec.format(dir=tmp_path)


@pytest.mark.parametrize("case", MODEL_FILE_CASES, ids=list(MODEL_FILE_CASES))
def test_bad_model_file_api(tmp_path, case):
    spec, text, expected = MODEL_FILE_CASES[case]
    with pytest.raises(ModelError) as info:
        load_model(_write_model(tmp_path, spec, text))
    assert expected.format(dir=tmp_path) in str(info.value)


@pytest.mark.parametrize("case", ["missing file", "syntax error", "lacks NAME", "NAME returns the wrong type"])
def test_bad_model_file_cli(tmp_path, capsys, case):
    spec, text, expected = MODEL_FILE_CASES[case]
    model = _write_model(tmp_path, spec, text)
    for argv in (["solve", model, *JELLY[1:]], ["models", model]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert _one_error_line(err), err
        assert expected.format(dir=tmp_path) in err


def test_unknown_model(capsys):
    with pytest.raises(ModelError, match="unknown model 'jelly'; built-in models: jellyfish"):
        load_model("jelly")
    with pytest.raises(ModelError, match="`model` must be"):
        load_model(42)  # type: ignore[arg-type]
    assert main(["solve", "jelly", *JELLY[1:]]) == 2
    assert "unknown model 'jelly'" in capsys.readouterr().err


def test_user_model_set_and_reload(tmp_path, capsys):
    """--set works on a user's parameter; an edited file is loaded afresh; an unknown --set is named."""
    path = tmp_path / "good.py"
    path.write_text(GOOD_MODEL)
    spec = f"{path}:make"
    assert load_model(spec) is load_model(spec)
    base = ["solve", spec, "--tau", "0.5", "--alpha", "0.1", "--dt", "0.1", "--json", "-"]
    assert main(base) == 0
    one = json.loads(capsys.readouterr().out)
    assert main([*base, "--set", "gain=2"]) == 0
    two = json.loads(capsys.readouterr().out)
    assert one["params"]["gain"] == 1.0 and two["params"]["gain"] == 2.0
    assert two["cost"] < one["cost"]  # a larger gain makes the same tracking cheaper
    assert main([*base, "--set", "gian=2"]) == 2
    assert "unknown parameter `gian` for model 'mine'; known: alpha, gain, T" in capsys.readouterr().err
    assert main(["models", spec]) == 0
    listing = capsys.readouterr().out
    assert "gain" in listing and "input gain" in listing
    path.write_text(GOOD_MODEL.replace('name="mine"', 'name="mine2"'))
    os.utime(path, ns=(1, 1))  # a different modification time, even within the clock's resolution
    assert load_model(spec).name == "mine2"


def test_model_file_may_import_its_neighbours(tmp_path):
    (tmp_path / "helpers_for_model.py").write_text(GOOD_MODEL)
    (tmp_path / "main_model.py").write_text("from helpers_for_model import make\n")
    assert load_model(f"{tmp_path / 'main_model.py'}:make").name == "mine"


# ---------------------------------------------------------------------- command line
CLI_CASES = {
    "tau out of range": (["--tau", "2"], "`tau` must be a number in [0, 1]"),
    "tau NaN": (["--tau", "nan"], "`tau`"),
    "alpha NaN": (["--alpha", "nan"], "argument --alpha: expected a finite number"),
    "alpha infinite": (["--alpha", "inf"], "argument --alpha: expected a finite number"),
    "alpha not a number": (["--alpha", "small"], "argument --alpha: expected a number"),
    "alpha negative": (["--alpha", "-1"], "`alpha`"),
    "dt zero": (["--dt", "0"], "`dt`"),
    "dt not dividing T": (["--dt", "0.3"], "must divide the horizon"),
    "set malformed": (["--set", "m"], "`--set` expects NAME=VALUE, got 'm'"),
    "set empty value": (["--set", "m="], "`--set` expects NAME=VALUE"),
    "set not a number": (["--set", "m=heavy"], "`--set m` expects a number, got 'heavy'"),
    "set infinite": (["--set", "m=inf"], "`--set m` must be finite"),
    "set unknown": (["--set", "mass=2"], "unknown parameter `mass`"),
    "set zero mass": (["--set", "m=0"], "`m`"),
    "alpha twice": (["--set", "alpha=1"], "give alpha once"),
    "set huge T": (["--set", "T=1e300"], "at most 1e+07"),
    "unknown method": (["--method", "shooting"], "argument --method: invalid choice: 'shooting'"),
    "unknown solver": (["--solver", "lu"], "`solver` must be one of"),
    "unknown option": (["--frobnicate"], "unrecognized arguments: --frobnicate"),
    "json in a missing folder": (["--json", "{tmp}/none/out.json"], "`--json` cannot write"),
    "json under a file": (["--json", "{tmp}/file.txt/out.json"], "file.txt` is not a folder"),
    "json is a folder": (["--json", "{tmp}"], "it is a folder"),
    "plot unknown format": (["--plot", "{tmp}/fig.xyz"], "`--plot`"),
    "plot without suffix": (["--plot", "{tmp}/fig"], "the suffix must name a figure format"),
    "plot under a file": (["--plot", "{tmp}/file.txt/fig.png"], "is not a folder"),
    "json and plot the same": (["--json", "{tmp}/same.png", "--plot", "{tmp}/same.png"], "name the same file"),
}


def _replace(argv, tmp_path):
    return [a.format(tmp=tmp_path) for a in argv]


@pytest.mark.parametrize("case", CLI_CASES, ids=list(CLI_CASES))
def test_bad_command_line(tmp_path, capsys, case):
    extra, expected = CLI_CASES[case]
    (tmp_path / "file.txt").write_text("a regular file\n")
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(["solve", *JELLY, *_replace(extra, tmp_path)]) == 2
    captured = capsys.readouterr()
    assert _one_error_line(captured.err), captured.err
    assert expected in captured.err
    assert "Traceback" not in captured.err and captured.out == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written, no temporary left


@pytest.mark.parametrize(
    "argv",
    [[], ["bogus"], ["solve"], ["models", "nope"], ["reproduce", "--out", "{tmp}/file.txt"]],
    ids=["no command", "unknown command", "solve without arguments", "unknown model", "out is a file"],
)
def test_bad_command(tmp_path, capsys, argv):
    (tmp_path / "file.txt").write_text("x")
    assert main(_replace(argv, tmp_path)) == 2
    err = capsys.readouterr().err
    assert _one_error_line(err), err


def test_existing_output_is_untouched_when_a_later_error_occurs(tmp_path, capsys):
    out = tmp_path / "out.json"
    out.write_text("precious\n")
    (tmp_path / "file.txt").write_text("x")
    status = main(["solve", *JELLY, "--json", str(out), "--plot", str(tmp_path / "file.txt" / "fig.png")])
    assert status == 2 and "--plot" in capsys.readouterr().err
    assert out.read_text() == "precious\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt", "out.json"]


def test_interrupted_write_leaves_the_old_file(tmp_path):
    target = tmp_path / "data.json"
    target.write_text("old\n")

    def half_then_fail(tmp):
        Path(tmp).write_text('{"half": ')
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(target, half_then_fail)
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["data.json"]
    with pytest.raises(InputError, match="does not exist"):
        write_json(tmp_path / "missing" / "x.json", {"a": 1})


def _run(*argv, cwd):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    env.pop("OCPSTAB_TRACEBACK", None)
    return subprocess.run(
        [sys.executable, "-m", "ocpstab", *argv], cwd=cwd, env=env, capture_output=True, text=True, timeout=120
    )


@pytest.mark.parametrize(
    "argv",
    [
        ["solve", *JELLY[:2], "1.5", *JELLY[3:]],
        ["solve", *JELLY, "--json", "file.txt/out.json"],
        ["solve", "syntax.py:make", *JELLY[1:]],
        ["solve", *JELLY, "--dt", "1e-300"],
    ],
    ids=["tau 1.5", "json under a file", "model file syntax error", "dt tiny"],
)
def test_subprocess_one_line_exit_2(tmp_path, argv):
    (tmp_path / "file.txt").write_text("x")
    (tmp_path / "syntax.py").write_text("def make(:\n")
    proc = _run(*argv, cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert _one_error_line(proc.stderr), proc.stderr
    assert "Traceback" not in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt", "syntax.py"]


def test_subprocess_failed_solve_still_writes_strict_json(tmp_path):
    """A solve that fails (indirect iE with γΔt ≈ 3.2 > 2: dichotomy lost): exit 1, no traceback, JSON written."""
    proc = _run("solve", "jellyfish", "--tau", "0", "--alpha", "1e-3", "--dt", "0.1", "--json", "r.json", cwd=tmp_path)
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    payload = json.loads((tmp_path / "r.json").read_text())
    assert payload["success"] is False and payload["status"] == "dichotomy_lost"


# ---------------------------------------------------------------------- phase, onset, compare, stability
def test_the_commands_checked_below_are_registered():
    from ocpstab.commands import COMMANDS

    names = {module.__name__.rsplit(".", 1)[-1] for module in COMMANDS}
    assert {"phase", "onset", "compare", "stability"} <= names


PHASE = ["phase", "jellyfish", "--method", "indirect", "--tau", "0.5"]
PHASE_CASES = {
    "alpha LO >= HI": (["--alpha", "1e-1:1e-4:5", "--dt", "0.1:0.2:2"], "alpha"),
    "alpha N < 2": (["--alpha", "1e-4:1e-1:1", "--dt", "0.1:0.2:2"], "alpha"),
    "alpha without N": (["--alpha", "1e-4:1e-1", "--dt", "0.1:0.2:2"], "alpha"),
    "alpha not numbers": (["--alpha", "a:b:3", "--dt", "0.1:0.2:2"], "alpha"),
    "alpha NaN": (["--alpha", "nan:1e-1:3", "--dt", "0.1:0.2:2"], "alpha"),
    "alpha negative": (["--alpha", "-1:1e-1:3", "--dt", "0.1:0.2:2"], "alpha"),
    "dt LO >= HI": (["--alpha", "1e-4:1e-1:3", "--dt", "0.2:0.1:2"], "dt"),
    "dt N fractional": (["--alpha", "1e-4:1e-1:3", "--dt", "0.1:0.2:2.5"], "dt"),
    "jobs zero": (["--alpha", "1e-4:1e-1:3", "--dt", "0.1:0.2:2", "--jobs", "0"], "jobs"),
    "unknown method": (["--alpha", "1e-4:1e-1:3", "--dt", "0.1:0.2:2", "--method", "indirect,shooting"], "method"),
    "tau out of range": (["--alpha", "1e-4:1e-1:3", "--dt", "0.1:0.2:2", "--tau", "0.5,2"], "tau"),
}


@pytest.mark.parametrize("case", PHASE_CASES, ids=list(PHASE_CASES))
def test_bad_phase_range(tmp_path, capsys, case):
    extra, argument = PHASE_CASES[case]
    out = tmp_path / "phase"
    assert main([*PHASE, *extra, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert _one_error_line(err) and argument in err, err
    assert not (out / "phase.csv").exists()


def test_phase_unreachable_scheduler_is_named(tmp_path):
    proc = _run(
        *PHASE, "--alpha", "1e-4:1e-1:3", "--dt", "0.1:0.2:2", "--out", "p", "--scheduler", "tcp://127.0.0.1:9",
        cwd=tmp_path,
    )  # fmt: skip
    assert proc.returncode == 2 and "tcp://127.0.0.1:9" in proc.stderr and "Traceback" not in proc.stderr


ONSET_CASES = {
    "range LO >= HI": ["--alpha-range", "1e-1:1e-4"],
    "range one number": ["--alpha-range", "1e-4"],
    "range not numbers": ["--alpha-range", "small:large"],
    "range infinite": ["--alpha-range", "1e-4:inf"],
}


@pytest.mark.parametrize("case", ONSET_CASES, ids=list(ONSET_CASES))
def test_bad_onset_range(tmp_path, capsys, case):
    argv = ["onset", "jellyfish", "--method", "indirect", "--tau", "0.5", "--dt", "0.1", *ONSET_CASES[case]]
    assert main([*argv, "--json", str(tmp_path / "o.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "alpha-range" in err
    assert not (tmp_path / "o.json").exists()


COMMON_CASES = [c for c in CLI_CASES if c not in ("unknown method", "unknown solver")]
#: (command, case) pairs: `stability` has no --plot.
COMMAND_CASES = [
    (command, case)
    for command in ("compare", "stability")
    for case in COMMON_CASES
    if not (command == "stability" and "--plot" in CLI_CASES[case][0])
]


@pytest.mark.parametrize(("command", "case"), COMMAND_CASES, ids=[f"{c}-{k}" for c, k in COMMAND_CASES])
def test_common_bad_input_of_other_commands(tmp_path, capsys, command, case):
    extra, expected = CLI_CASES[case]
    (tmp_path / "file.txt").write_text("a regular file\n")
    argv = [command, *JELLY, *_replace(extra, tmp_path)]
    if command == "stability" and "--json" not in extra:
        argv += ["--json", str(tmp_path / "s.json")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert _one_error_line(err), err
    assert expected in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]


def test_direct_failure_is_a_status(jelly):
    r = solve_direct(jelly, 0.1, MP, {"alpha": 1e-2}, ipopt_options={"max_iter": 0})
    assert r.success is False and r.status is not Status.SUCCESS and r.message
    with pytest.raises(InputError, match="no_such_option"):
        solve_direct(jelly, 0.1, MP, {"alpha": 1e-2}, ipopt_options={"no_such_option": 1})
