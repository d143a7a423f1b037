"""The public API's contract, case by case.

Every public function given one bad argument (or asked for a computation that cannot be made)
raises `ocpstab.InputError` (a ValueError; a `ModelError` for a problem definition) whose message
names the argument, never an AttributeError, TypeError, KeyError, ZeroDivisionError,
OverflowError, IndexError or a numpy warning (the suite turns warnings into errors), and writes
nothing: the folder the call could write to keeps its listing and every file's bytes.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import pytest

import ocpstab
from ocpstab import (
    IE,
    MP,
    Direct,
    Indirect,
    InputError,
    ModelError,
    Problem,
    Result,
    Scheme,
    analyse,
    analyse_result,
    observed_onset,
    oscillation_index,
    plots,
    solve,
    solve_direct,
    solve_indirect,
    solve_indirect_from_direct,
    tableau,
    theoretical_onset,
    transcribe,
    transcribe_direct,
    transcribe_indirect,
    transfer_matrix,
)
from ocpstab import methods as methods_module
from ocpstab.compare import compare
from ocpstab.methods import method_for, register
from ocpstab.models import jellyfish, jellyfish_exact, load_model
from ocpstab.paper import reproduce
from ocpstab.stability import classify, dichotomy_counts, hamiltonian_matrix, linearised_transfer_matrices
from ocpstab.sweep import run_sweep

from .helpers import duffing, jellyfish_direct_kkt


# ---------------------------------------------------------------------- what the cases share
def _oscillator(name: str = "osc") -> Problem:
    """A two-state linear-quadratic problem (another model than the jellyfish)."""
    x, u, alpha, k = ca.SX.sym("x", 2), ca.SX.sym("u"), ca.SX.sym("alpha"), ca.SX.sym("k")
    return Problem.define(
        name=name,
        states=x,
        controls=u,
        parameters=[(alpha, 0.1, "control weight", True), (k, 1.0)],
        dynamics=ca.vertcat(x[1], -k * x[0] + u),
        running_cost=ca.sumsqr(x) + alpha * u**2,
        initial_state=[1.0, 0.0],
        horizon=1.0,
    )


def _define(**changes: Any) -> Problem:
    """`Problem.define` of a valid one-state problem with `changes`; a callable change gets the symbols."""
    x, u, alpha, k = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("alpha"), ca.SX.sym("k")
    syms = {"x": x, "u": u, "alpha": alpha, "k": k}
    args: dict[str, Any] = {
        "name": "mine",
        "states": x,
        "controls": u,
        "parameters": [(alpha, 0.1, "control weight", True), (k, 1.0)],
        "dynamics": -k * x + u,
        "running_cost": 0.5 * (x - 1) ** 2 + 0.5 * alpha * u**2,
        "initial_state": 0.0,
        "horizon": 1.0,
    }
    for key, value in changes.items():
        args[key] = value(syms) if callable(value) and key != "exact" else value
    return Problem.define(**args)


@functools.cache
def _jelly() -> Problem:
    return jellyfish()


@functools.cache
def _osc() -> Problem:
    return _oscillator()


@functools.cache
def _result() -> Result:
    """Indirect MP on the jellyfish, N = 100."""
    return solve_indirect(_jelly(), 0.1, MP)


@functools.cache
def _direct_result() -> Result:
    return solve_direct(_jelly(), 0.1, MP)


@functools.cache
def _osc_result() -> Result:
    """Indirect MP on the oscillator, N = 10 (another model, nx = 2)."""
    return solve_indirect(_osc(), 0.1, MP)


@dataclass(frozen=True)
class Ctx:
    tmp: Path

    @property
    def jelly(self) -> Problem:
        return _jelly()

    @property
    def osc(self) -> Problem:
        return _osc()

    @property
    def r(self) -> Result:
        return _result()

    @property
    def rd(self) -> Result:
        return _direct_result()

    @property
    def ro(self) -> Result:
        return _osc_result()


#: name -> (call, fragment of the message, error class)
CASES: dict[str, tuple[Callable[[Ctx], Any], str, type[Exception]]] = {}


def _case(name: str, call: Callable[[Ctx], Any], fragment: str, error: type[Exception] = InputError) -> None:
    assert name not in CASES, name
    CASES[name] = (call, fragment, error)


class _Opaque:
    """An object of no type the API knows."""


# ---------------------------------------------------------------------- the problem argument
_PROBLEM_CALLS: dict[str, Callable[[Any], Any]] = {
    "solve": lambda p: solve(p, 0.1),
    "solve_indirect": lambda p: solve_indirect(p, 0.1),
    "solve_direct": lambda p: solve_direct(p, 0.1),
    "transcribe": lambda p: transcribe(p, 10),
    "transcribe_indirect": lambda p: transcribe_indirect(p, 10),
    "transcribe_direct": lambda p: transcribe_direct(p, 10),
    "compare": lambda p: compare(p, 0.1, MP),
    "solve_indirect_from_direct": lambda p: solve_indirect_from_direct(p, 0.1, MP),
    "analyse": lambda p: analyse(p, 0.1, MP),
    "transfer_matrix": lambda p: transfer_matrix(p, 0.1, MP),
    "theoretical_onset": lambda p: theoretical_onset(p, 0.1, MP),
    "observed_onset": lambda p: observed_onset(p, 0.1),
    "hamiltonian_matrix": lambda p: hamiltonian_matrix(p),
    "run_sweep": lambda p: run_sweep(p, alpha=(1e-2, 1e-1, 2), dt=(0.1, 0.2, 2)),
}
for _fn, _call in _PROBLEM_CALLS.items():
    _case(f"{_fn}: problem None", lambda c, f=_call: f(None), "`problem` must be")
    _case(f"{_fn}: problem a model name", lambda c, f=_call: f("jellyfish"), "`problem` must be")
for _fn in ("solve", "compare", "analyse", "theoretical_onset"):
    _case(f"{_fn}: problem a number", lambda c, f=_PROBLEM_CALLS[_fn]: f(3), "`problem` must be")
_case("analyse_result: problem None", lambda c: analyse_result(None, c.r), "`problem` must be")
_case("analyse_result: problem a string", lambda c: analyse_result("jellyfish", c.r), "`problem` must be")
_case("linearised_transfer_matrices: problem None", lambda c: linearised_transfer_matrices(None, c.r), "`problem`")
_case("analyse_result: result None", lambda c: analyse_result(c.jelly, None), "`result` must be")
_case("analyse_result: result of another model", lambda c: analyse_result(c.jelly, c.ro), "`result`")
_case("linearised_transfer_matrices: result a dict", lambda c: linearised_transfer_matrices(c.jelly, {}), "`result`")

# ---------------------------------------------------------------------- tolerances
for _label, _tol in (("zero", 0.0), ("a string", "x"), ("one", 1.0), ("NaN", math.nan), ("inf", math.inf),
                     ("a bool", True), ("None", None)):  # fmt: skip
    _case(f"solve_indirect: tol {_label}", lambda c, t=_tol: solve_indirect(c.jelly, 0.1, tol=t), "`tol`")
for _label, _tol in (("zero", 0.0), ("a string", "x"), ("negative", -1e-8)):
    _case(f"solve_direct: tol {_label}", lambda c, t=_tol: solve_direct(c.jelly, 0.1, tol=t), "`tol`")
_case("Indirect: tol a list", lambda c: Indirect(tol=[1e-8]), "`tol`")
_case("Direct: tol NaN", lambda c: Direct(tol=math.nan), "`tol`")
_case("compare: indirect tol zero", lambda c: compare(c.jelly, 0.1, MP, indirect_options={"tol": 0}), "`tol`")
for _label, _value in (("NaN", math.nan), ("negative", -1.0), ("inf", math.inf), ("a string", "small")):
    _case(f"analyse: growth_tol {_label}", lambda c, v=_value: analyse(c.jelly, 0.1, MP, growth_tol=v), "`growth_tol`")
_case("analyse: angle_tol above pi/2", lambda c: analyse(c.jelly, 0.1, MP, angle_tol=2.0), "`angle_tol`")
_case("analyse_result: growth_tol NaN", lambda c: analyse_result(c.jelly, c.r, growth_tol=math.nan), "`growth_tol`")
_case("analyse_result: angle_tol None", lambda c: analyse_result(c.jelly, c.r, angle_tol=None), "`angle_tol`")
_case("classify: growth_tol NaN", lambda c: classify([2.0, 0.5], [1.0, -1.0], 0.1, growth_tol=math.nan), "growth_tol")
_case("dichotomy_counts: growth_tol negative", lambda c: dichotomy_counts([2.0, 0.5], [1.0, -1.0], 0.1, -1.0),
      "`growth_tol`")  # fmt: skip
for _label, _value in (("NaN", math.nan), ("zero", 0.0), ("negative", -1e-3), ("one", 1.0), ("a string", "fine")):
    _case(f"theoretical_onset: rtol {_label}", lambda c, v=_value: theoretical_onset(c.jelly, 0.1, MP, rtol=v),
          "`rtol`")  # fmt: skip
_case("observed_onset: rtol NaN", lambda c: observed_onset(c.jelly, 0.1, rtol=math.nan), "`rtol`")
for _label, _value in (("inf", math.inf), ("one", 1.0), ("NaN", math.nan), ("below one", 0.5)):
    _case(f"theoretical_onset: scan_factor {_label}",
          lambda c, v=_value: theoretical_onset(c.jelly, 0.1, MP, scan_factor=v), "`scan_factor`")  # fmt: skip
_case("observed_onset: scan_factor inf", lambda c: observed_onset(c.jelly, 0.1, scan_factor=math.inf), "`scan_factor`")
for _label, _value in (("reversed", (1.0, 1e-3)), ("negative", (-1.0, 1.0)), ("NaN", (math.nan, 1.0)),
                       ("one number", (1e-3,)), ("a string", "1e-3:1"), ("None", None),
                       ("three numbers", (1, 2, 3))):  # fmt: skip
    _case(f"theoretical_onset: alpha_range {_label}",
          lambda c, v=_value: theoretical_onset(c.jelly, 0.1, MP, alpha_range=v), "`alpha_range`")  # fmt: skip
_case("observed_onset: alpha_range reversed", lambda c: observed_onset(c.jelly, 0.1, alpha_range=(1, 1e-3)),
      "`alpha_range`")  # fmt: skip
_case("observed_onset: threshold zero", lambda c: observed_onset(c.jelly, 0.1, threshold=0.0), "`threshold`")
_case("observed_onset: noise_rtol NaN", lambda c: observed_onset(c.jelly, 0.1, noise_rtol=math.nan), "`noise_rtol`")
_case("observed_onset: confirm negative", lambda c: observed_onset(c.jelly, 0.1, confirm=-1), "`confirm`")
_case("observed_onset: confirm a float", lambda c: observed_onset(c.jelly, 0.1, confirm=1.5), "`confirm`")
_case("observed_onset: theory a string", lambda c: observed_onset(c.jelly, 0.1, theory="no"), "`theory`")
_case("observed_onset: solve not callable", lambda c: observed_onset(c.jelly, 0.1, solve=5), "`solve`")
_case("observed_onset: method unknown", lambda c: observed_onset(c.jelly, 0.1, method="shooting"), "`method`")
_case("observed_onset: dt zero", lambda c: observed_onset(c.jelly, 0.0), "`dt`")
_case("theoretical_onset: dt NaN", lambda c: theoretical_onset(c.jelly, math.nan, MP), "`dt`")

# ---------------------------------------------------------------------- run_sweep
_SWEEP = {"alpha": (1e-2, 1e-1, 2), "dt": (0.5, 1.0, 2)}


def _sweep(c: Ctx, **kwargs: Any) -> Any:
    return run_sweep(c.jelly, **{**_SWEEP, "out": c.tmp / "sweep", **kwargs})


_case("run_sweep: overrides set alpha", lambda c: _sweep(c, overrides={"alpha": 1e-2}),
      "`overrides` must not set alpha")  # fmt: skip
_case("run_sweep: overrides unknown", lambda c: _sweep(c, overrides={"mass": 2.0}), "unknown parameter `mass`")
_case("run_sweep: overrides NaN", lambda c: _sweep(c, overrides={"m": math.nan}), "`m`")
_case("run_sweep: overrides a list", lambda c: _sweep(c, overrides=[("m", 2.0)]), "`overrides`")
_case("run_sweep: methods unknown", lambda c: _sweep(c, methods=("shooting",)), "`methods`")
_case("run_sweep: methods None", lambda c: _sweep(c, methods=None), "`methods`")
_case("run_sweep: taus out of range", lambda c: _sweep(c, taus=(2.0,)), "tau")
_case("run_sweep: taus a number", lambda c: _sweep(c, taus=0.5), "`taus`")
_case("run_sweep: taus strings", lambda c: _sweep(c, taus=("MP",)), "tau")
_case("run_sweep: alpha two numbers", lambda c: _sweep(c, alpha=(1e-2, 1e-1)), "`alpha`")
_case("run_sweep: alpha a string", lambda c: _sweep(c, alpha="1e-2:1e-1:2"), "`alpha`")
_case("run_sweep: alpha None", lambda c: _sweep(c, alpha=None), "`alpha`")
_case("run_sweep: alpha N fractional", lambda c: _sweep(c, alpha=(1e-2, 1e-1, 2.5)), "`alpha`")
_case("run_sweep: dt reversed", lambda c: _sweep(c, dt=(1.0, 0.5, 2)), "`dt`")
_case("run_sweep: dt NaN", lambda c: _sweep(c, dt=(math.nan, 0.5, 2)), "`dt`")
_case("run_sweep: dt too many steps", lambda c: _sweep(c, dt=(1e-9, 1e-8, 2)), "`dt`")
_case("run_sweep: jobs zero", lambda c: _sweep(c, jobs=0), "`jobs`")
_case("run_sweep: jobs a string", lambda c: _sweep(c, jobs="2"), "`jobs`")
_case("run_sweep: out is a file", lambda c: _sweep(c, out=c.tmp / "file.txt"), "file.txt")
_case("run_sweep: out under a file", lambda c: _sweep(c, out=c.tmp / "file.txt" / "sweep"), "file.txt")
_case("run_sweep: resume without out", lambda c: _sweep(c, out=None, resume=True), "`resume`")
_case("run_sweep: on_record not callable", lambda c: _sweep(c, on_record=5), "`on_record`")
_case("run_sweep: plot not callable", lambda c: _sweep(c, plot="yes"), "`plot`")
_case("run_sweep: factory not callable", lambda c: _sweep(c, factory="jellyfish"), "`factory`")
_case("run_sweep: scheduler not an address", lambda c: _sweep(c, scheduler=5), "scheduler")

# ---------------------------------------------------------------------- oscillation_index
for _label, _value in (("strings", {"x": ["a", "b", "c"]}), ("ragged", {"x": [[1.0, 2.0], [3.0]]}),
                       ("None", None), ("a string", "x"), ("a number", 3.0), ("no series", {"y": [1, 2]}),
                       ("object array", {"u": np.array([object(), object()])}), ("complex", {"x": [1j, 2j, 3j]}),
                       ("times of other length", {"x": [0.0, 1.0, 0.0, 1.0], "t": [0.0, 1.0]}),
                       ("times strings", {"x": [0.0, 1.0, 0.0, 1.0], "t": ["a", "b", "c", "d"]})):  # fmt: skip
    _case(f"oscillation_index: trajectory {_label}", lambda c, v=_value: oscillation_index(v), "`trajectory")
_case("oscillation_index: threshold NaN", lambda c: oscillation_index(c.r, threshold=math.nan), "`threshold`")
_case("oscillation_index: noise_rtol negative", lambda c: oscillation_index(c.r, noise_rtol=-1.0), "`noise_rtol`")
_case("zigzag_amplitude: strings", lambda c: ocpstab.oscillation.zigzag_amplitude(["a", "b"]), "`y`")
_case("is_oscillatory: a string", lambda c: ocpstab.oscillation.is_oscillatory("x"), "`trajectory`")

# ---------------------------------------------------------------------- the guess
_case("solve: guess wrong size", lambda c: solve(c.jelly, 0.1, guess=np.zeros(3)), "`guess` vector must have")
_case("solve: guess 2-d of wrong shape", lambda c: solve(c.jelly, 0.1, guess=np.zeros((3, 4))), "`guess`")
_case("solve: guess a set", lambda c: solve(c.jelly, 0.1, guess={1, 2}), "`guess`")
_case("solve: guess an object", lambda c: solve(c.jelly, 0.1, guess=_Opaque()), "`guess`")
_case("solve: guess NaN", lambda c: solve(c.jelly, 0.1, guess=np.full(302, np.nan)), "`guess` must be finite")
_case("solve: guess strings", lambda c: solve(c.jelly, 0.1, guess=["a"] * 302), "`guess`")
_case("solve: guess mapping with NaN u", lambda c: solve(c.jelly, 0.1, guess={"x": np.zeros(101),
      "u": np.full(100, np.nan)}), "`guess` must be finite")  # fmt: skip
_case("solve: guess mapping of strings", lambda c: solve(c.jelly, 0.1, guess={"x": "a", "u": "b"}), "`guess['x']`")
_case("solve: guess mapping lam of wrong shape", lambda c: solve(c.jelly, 0.1, guess={"x": np.zeros(101),
      "u": np.zeros(100), "lam": np.zeros(7)}), "`guess['lam']`")  # fmt: skip
_case("solve: guess a result of other N", lambda c: solve(c.jelly, 0.2, guess=c.r), "`guess` is a result with N = 100")
_case("solve: guess a result of another model", lambda c: solve(c.osc, 0.01, guess=c.r), "`guess`")
_case("solve_direct: guess wrong size", lambda c: solve_direct(c.jelly, 0.1, guess=np.zeros(3)), "`guess`")
_case("solve_direct: guess a result of another model", lambda c: solve_direct(c.osc, 0.01, guess=c.r), "`guess`")
_case("solve: guess a result with NaN x", lambda c: solve(c.jelly, 0.1, guess=replace(c.r, x=np.full_like(c.r.x,
      np.nan))), "`guess` must be finite")  # fmt: skip

# ---------------------------------------------------------------------- params
for _label, _value, _fragment in (
    ("unknown name", {"mass": 2.0}, "unknown parameter `mass`"),
    ("NaN", {"m": math.nan}, "`m`"),
    ("inf", {"b": math.inf}, "`b`"),
    ("a bool", {"vt": True}, "`vt`"),
    ("a string", {"alpha": "small"}, "`alpha`"),
    ("None", {"alpha": None}, "`alpha`"),
    ("complex", {"alpha": 1e-2 + 1j}, "`alpha`"),
    ("an array", {"alpha": np.array([1e-2, 1e-3])}, "`alpha`"),
    ("a key not a string", {1: 2.0}, "unknown parameter"),
    ("a list", [("alpha", 1e-2)], "`params` must be a mapping"),
    ("T zero", {"T": 0.0}, "`T`"),
):
    _case(f"solve: params {_label}", lambda c, v=_value: solve(c.jelly, 0.1, MP, v), _fragment)
_case("analyse: params unknown", lambda c: analyse(c.jelly, 0.1, MP, {"mass": 1.0}), "unknown parameter `mass`")
_case("analyse: params NaN", lambda c: analyse(c.jelly, 0.1, MP, {"alpha": math.nan}), "`alpha`")
_case("transfer_matrix: params a bool", lambda c: transfer_matrix(c.jelly, 0.1, MP, {"m": False}), "`m`")
_case("compare: params a string", lambda c: compare(c.jelly, 0.1, MP, {"alpha": "x"}), "`alpha`")
_case("solve_indirect_from_direct: params inf", lambda c: solve_indirect_from_direct(c.jelly, 0.1, MP,
      {"alpha": math.inf}), "`alpha`")  # fmt: skip
_case("hamiltonian_matrix: params unknown", lambda c: hamiltonian_matrix(c.jelly, {"mass": 1.0}), "`mass`")
_case("Problem.values: a string", lambda c: c.jelly.values("alpha=1"), "`params`")

# ---------------------------------------------------------------------- dt
for _label, _value, _fragment in (
    ("not dividing T", 0.3, "must divide the horizon"),
    ("zero", 0.0, "`dt`"),
    ("negative", -0.1, "`dt`"),
    ("NaN", math.nan, "`dt`"),
    ("inf", math.inf, "`dt`"),
    ("huge number of steps", 1e-9, "at most 1e+07"),
    ("tiny", 1e-320, "`dt`"),
    ("a string", "0.1", "`dt`"),
    ("None", None, "`dt`"),
    ("a bool", True, "`dt`"),
    ("complex", 0.1 + 0j, "`dt`"),
    ("an array", np.array([0.1]), "`dt`"),
):
    _case(f"solve: dt {_label}", lambda c, v=_value: solve(c.jelly, v), _fragment)
_case("solve_direct: dt not dividing T", lambda c: solve_direct(c.jelly, 0.3), "must divide the horizon")
_case("compare: dt huge number of steps", lambda c: compare(c.jelly, 1e-9, MP), "at most 1e+07")
_case("analyse: dt zero", lambda c: analyse(c.jelly, 0.0, MP), "`dt`")
_case("analyse: dt a string", lambda c: analyse(c.jelly, "0.1", MP), "`dt`")
_case("transfer_matrix: dt inf", lambda c: transfer_matrix(c.jelly, math.inf, MP), "`dt`")
_case("classify: dt zero", lambda c: classify([2.0, 0.5], [1.0, -1.0], 0.0), "`dt`")
_case("transcribe: N zero", lambda c: transcribe(c.jelly, 0), "`N`")
_case("transcribe: N a float", lambda c: transcribe(c.jelly, 10.5), "`N`")
_case("transcribe: N too many", lambda c: transcribe(c.jelly, 10**9), "`N`")
_case("transcribe_direct: N a bool", lambda c: transcribe_direct(c.jelly, True), "`N`")
_case("Problem.steps: dt NaN", lambda c: c.jelly.steps(c.jelly.defaults, math.nan), "`dt`")

# ---------------------------------------------------------------------- the scheme
for _label, _value in (("above one", 1.5), ("negative", -0.1), ("NaN", math.nan), ("inf", math.inf),
                       ("None", None), ("a list", [0.5]), ("a dict", {"tau": 0.5}), ("complex", 0.5j),
                       ("an unknown name", "RK4"), ("empty", ""), ("a bool", True)):  # fmt: skip
    _case(f"solve: scheme {_label}", lambda c, v=_value: solve(c.jelly, 0.1, v), "`tau`")
_case("Scheme: tau_costate a string", lambda c: Scheme(0.5, "x"), "`tau_costate`")
_case("Scheme: tau_costate above one", lambda c: Scheme(0.5, 2.0), "`tau_costate`")
_case("solve_direct: a partitioned scheme it cannot use", lambda c: solve_direct(c.jelly, 0.1, Scheme(0.25, 0.5)),
      "scheme")  # fmt: skip
_case("analyse: scheme unknown", lambda c: analyse(c.jelly, 0.1, "RK4"), "`tau`")
_case("theoretical_onset: scheme a list", lambda c: theoretical_onset(c.jelly, 0.1, [0.5]), "`tau`")
_case("compare: scheme above one", lambda c: compare(c.jelly, 0.1, 2.0), "`tau`")

# ---------------------------------------------------------------------- solvers and their options
_case("solve_indirect: solver unknown", lambda c: solve_indirect(c.jelly, 0.1, solver="lu"), "`solver` must be one of")
_case("solve_indirect: solver None", lambda c: solve_indirect(c.jelly, 0.1, solver=None), "`solver` must be one of")
_case("solve_indirect: solver option unknown", lambda c: solve_indirect(c.jelly, 0.1, solver_options={"frob": 1}),
      "`solver_options`")  # fmt: skip
_case("solve_indirect: solver option wrong type", lambda c: solve_indirect(c.jelly, 0.1,
      solver_options={"max_iter": "many"}), "max_iter")  # fmt: skip
_case("solve_indirect: linear solver unknown", lambda c: solve_indirect(c.jelly, 0.1,
      solver_options={"linear_solver": "ma27"}), "`solver_options`")  # fmt: skip
_case("solve_indirect: ipopt option unknown", lambda c: solve_indirect(c.jelly, 0.1, solver="ipopt",
      solver_options={"nlpsol_options": {"ipopt.frob": 1}}), "`solver_options`")  # fmt: skip
_case("solve_indirect: solver options key not a string", lambda c: solve_indirect(c.jelly, 0.1,
      solver_options={1: 2}), "`solver_options`")  # fmt: skip
_case("solve_direct: ipopt option unknown", lambda c: solve_direct(c.jelly, 0.1, ipopt_options={"frob": 1}),
      "`ipopt_options`")  # fmt: skip
_case("solve_direct: ipopt option wrong type", lambda c: solve_direct(c.jelly, 0.1,
      ipopt_options={"max_iter": "many"}), "max_iter")  # fmt: skip
_case("solve_direct: ipopt option out of range", lambda c: solve_direct(c.jelly, 0.1, ipopt_options={"tol": -1.0}),
      "`ipopt_options`")  # fmt: skip
_case("solve_direct: ipopt linear solver missing", lambda c: solve_direct(c.jelly, 0.1,
      ipopt_options={"linear_solver": "ma57"}), "`ipopt_options`")  # fmt: skip
_case("solve_direct: ipopt options a list", lambda c: solve_direct(c.jelly, 0.1, ipopt_options=["tol"]),
      "`ipopt_options`")  # fmt: skip
_case("solve_direct: warm_start a string", lambda c: solve_direct(c.jelly, 0.1, warm_start="no"), "`warm_start`")
_case("solve_indirect: continuation a number", lambda c: solve_indirect(c.jelly, 0.1, continuation=5),
      "`continuation`")  # fmt: skip
_case("solve_indirect: continuation NaN", lambda c: solve_indirect(c.jelly, 0.1, continuation=[math.nan]),
      "`continuation`")  # fmt: skip
_case("compare: indirect_options unknown", lambda c: compare(c.jelly, 0.1, MP, indirect_options={"frob": 1}),
      "`indirect_options`")  # fmt: skip
_case("compare: ipopt_options unknown", lambda c: compare(c.jelly, 0.1, MP, ipopt_options={"frob": 1}),
      "`ipopt_options`")  # fmt: skip
_case("solve_indirect_from_direct: unknown option", lambda c: solve_indirect_from_direct(c.jelly, 0.1, MP, frob=1),
      "frob")  # fmt: skip

# ---------------------------------------------------------------------- methods
_case("solve: method unknown", lambda c: solve(c.jelly, 0.1, method="shooting"), "`method` must be one of")
_case("solve: method None", lambda c: solve(c.jelly, 0.1, method=None), "`method` must be one of")
_case("solve: method an object", lambda c: solve(c.jelly, 0.1, method=_Opaque()), "`method` must be one of")
_case("solve: method a class of another kind", lambda c: solve(c.jelly, 0.1, method=dict), "`method` must be one of")
_case("compare: indirect a Direct", lambda c: compare(c.jelly, 0.1, MP, indirect=Direct()), "`indirect`")
_case("compare: direct an Indirect", lambda c: compare(c.jelly, 0.1, MP, direct=Indirect()), "`direct`")
_case("compare: indirect a name", lambda c: compare(c.jelly, 0.1, MP, indirect="newton"), "`indirect`")
_case("compare: direct an object", lambda c: compare(c.jelly, 0.1, MP, direct=_Opaque()), "`direct`")
_case("method_for: a number", lambda c: method_for(5), "`method`")
_case("register: not a class", lambda c: register(5), "`cls`")
_case("register: a class without a name", lambda c: register(type("Nameless", (methods_module.Method,), {})), "`cls`")
_case("register: a class of another kind", lambda c: register(dict), "`cls`")
_case("Indirect: solver options a list", lambda c: Indirect(solver_options=[("max_iter", 1)]), "`solver_options`")
_case("Direct: warm_start None", lambda c: Direct(warm_start=None), "`warm_start`")

# ---------------------------------------------------------------------- Problem.define
_x = ca.SX.sym("xx")
_DEFINE = {
    "dynamics of wrong shape": ({"dynamics": lambda s: ca.vertcat(s["x"], s["x"])}, "`dynamics` must have shape"),
    "dynamics MX": ({"dynamics": ca.MX.sym("q")}, "`dynamics` must be a casadi.SX expression"),
    "running cost MX": ({"running_cost": ca.MX.sym("q")}, "`running_cost` must be a casadi.SX expression"),
    "running cost not scalar": ({"running_cost": lambda s: ca.vertcat(s["x"], s["u"])}, "`running_cost` must have"),
    "dynamics an undeclared symbol": ({"dynamics": lambda s: s["u"] + ca.SX.sym("zz")}, "undeclared symbols ['zz']"),
    "initial state of a state": ({"initial_state": lambda s: s["x"]}, "`initial_state` depends on undeclared"),
    "terminal cost of a control": ({"terminal_cost": lambda s: s["u"] ** 2}, "`terminal_cost` depends on undeclared"),
    "terminal cost a string": ({"terminal_cost": "x**2"}, "`terminal_cost`"),
    "alpha declared, never used": (
        {"running_cost": lambda s: 0.5 * (s["x"] - 1) ** 2 + 0.5 * s["u"] ** 2},
        "`parameters`: 'alpha'",
    ),
    "alpha only in the initial state": (
        {"running_cost": lambda s: 0.5 * (s["x"] - 1) ** 2 + 0.5 * s["u"] ** 2, "initial_state": lambda s: s["alpha"]},
        "`parameters`: 'alpha'",
    ),
    "states a list": ({"states": [_x]}, "`states` must be a casadi.SX"),
    "states MX": ({"states": ca.MX.sym("x")}, "`states` must be a casadi.SX"),
    "controls empty": ({"controls": ca.SX(0, 1)}, "`controls` must have at least one element"),
    "controls numbers": ({"controls": ca.SX(1.0)}, "`controls` must consist of purely symbolic"),
    "parameter symbol MX": ({"parameters": lambda s: [(s["alpha"], 0.1), (ca.MX.sym("q"), 1.0)]}, "`parameters[1]`"),
    "parameter default NaN": ({"parameters": lambda s: [(s["alpha"], 0.1), (s["k"], math.nan)]}, "`k`"),
    "parameter default a bool": ({"parameters": lambda s: [(s["alpha"], True), (s["k"], 1.0)]}, "alpha"),
    "parameters None": ({"parameters": None}, "`parameters` must be a sequence"),
    "horizon NaN": ({"horizon": math.nan}, "`T`"),
    "horizon inf": ({"horizon": math.inf}, "`T`"),
    "horizon zero": ({"horizon": 0.0}, "`T`"),
    "horizon a bool": ({"horizon": True}, "`horizon`"),
    "name None": ({"name": None}, "`name`"),
    "description a number": ({"description": 5}, "`description`"),
    "exact not callable": ({"exact": "closed form"}, "`exact`"),
    "bounds a string": ({"control_bounds": "0:1"}, "`control_bounds`"),
    "bounds a number": ({"control_bounds": 1.0}, "`control_bounds`"),
    "bounds a set": ({"control_bounds": {(0.0, 1.0)}}, "`control_bounds`"),
    "bounds name unknown": ({"control_bounds": {"v": (0.0, 1.0)}}, "`control_bounds` names ['v']"),
    "bounds key not a string": ({"control_bounds": {0: (0.0, 1.0)}}, "`control_bounds`"),
    "bounds not a pair": ({"control_bounds": {"u": 1.0}}, "`control_bounds` of control 'u' must be a pair"),
    "bounds three numbers": ({"control_bounds": [(0.0, 1.0, 2.0)]}, "must be a pair"),
    "bounds one pair too many": ({"control_bounds": [(0.0, 1.0), (0.0, 1.0)]}, "one (lo, hi) pair per control"),
    "bounds strings": ({"control_bounds": [("lo", "hi")]}, "lower bound of 'u'"),
    "bounds NaN": ({"control_bounds": [(math.nan, 1.0)]}, "must not be NaN"),
    "bounds a bool": ({"control_bounds": [(False, 1.0)]}, "lower bound of 'u'"),
    "bounds reversed": ({"control_bounds": [(1.0, 0.0)]}, "lower 1 > upper 0"),
    "bounds both inf": ({"control_bounds": [(math.inf, math.inf)]}, "leave no admissible value"),
    "bounds MX": ({"control_bounds": [(ca.MX.sym("q"), 1.0)]}, "got casadi.MX"),
    "bounds a vector": ({"control_bounds": [(ca.SX.sym("q", 2), 1.0)]}, "must be a scalar"),
    "bounds of a state": ({"control_bounds": lambda s: [(-s["x"], 1.0)]}, "undeclared symbols"),
    "bounds reversed at the default": ({"control_bounds": lambda s: [(s["k"], 0.5)]}, "lower 1 > upper 0.5"),
    "bounds a numpy array": ({"control_bounds": np.array([[0.0, 1.0]])}, "`control_bounds`"),
}
for _label, (_changes, _fragment) in _DEFINE.items():
    _case(f"Problem.define: {_label}", lambda c, ch=_changes: _define(**ch), _fragment, ModelError)
_case("quadratic_cost: R of wrong shape", lambda c: ocpstab.quadratic_cost(ca.SX.sym("x", 2), ca.SX.sym("u"),
      np.eye(3), np.eye(1), [0, 0], 1.0), "`R`", ModelError)  # fmt: skip
_case("solve: bounds reversed at these parameters", lambda c: solve(load_model("jellyfish-bounded"), 0.1, MP,
      {"u_max": -1.0}), "u_max")  # fmt: skip


# ---------------------------------------------------------------------- Result.from_json, to_json
def _tampered(c: Ctx, **changes: Any) -> str:
    import json

    data = c.r.to_dict()
    for key, value in changes.items():
        if value is _DROP:
            del data[key]
        else:
            data[key] = value
    return json.dumps(data)


_DROP = object()
_case("Result.from_json: None", lambda c: Result.from_json(None), "`source`")
_case("Result.from_json: a number", lambda c: Result.from_json(5), "`source`")
_case("Result.from_json: not JSON", lambda c: Result.from_json("{not json"), "`source` is not valid JSON")
_case("Result.from_json: an empty object", lambda c: Result.from_json("{}"), "`source` is not a result")
_case("Result.from_json: a list", lambda c: Result.from_json(" [1, 2]"), "`source`")
_case("Result.from_json: bytes", lambda c: Result.from_json(b"{}"), "`source`")
_case("Result.from_json: a missing file", lambda c: Result.from_json(c.tmp / "absent.json"), "`source` file")
_case("Result.from_json: a folder", lambda c: Result.from_json(c.tmp), "`source` file")
_case("Result.from_json: a binary file", lambda c: Result.from_json(c.tmp / "binary.bin"), "`source` file")
_case("Result.from_json: x a string", lambda c: Result.from_json(_tampered(c, x="abc")), "`source`")
_case("Result.from_json: x ragged", lambda c: Result.from_json(_tampered(c, x=[[1.0], [2.0, 3.0]])), "`source`")
_case("Result.from_json: status unknown", lambda c: Result.from_json(_tampered(c, status="great")), "`source`")
_case("Result.from_json: tau out of range", lambda c: Result.from_json(_tampered(c, tau=3.0)), "`source`")
_case("Result.from_json: params a list", lambda c: Result.from_json(_tampered(c, params=[1, 2])), "`source`")
_case("Result.from_json: timing missing", lambda c: Result.from_json(_tampered(c, timing={})), "`source`")
_case("Result.from_json: pairing a string", lambda c: Result.from_json(_tampered(c, pairing="MP")), "`source`")
_case("Result.from_json: control bounds a number", lambda c: Result.from_json(_tampered(c, control_bounds=3)),
      "`source`")  # fmt: skip
_case("Result.from_json: exact a list", lambda c: Result.from_json(_tampered(c, exact=[1, 2], error_vs_exact={})),
      "`source`")  # fmt: skip
_case("Result.from_json: iterations a string", lambda c: Result.from_json(_tampered(c, iterations="x")), "`source`")
_case("Result.from_json: t of another length", lambda c: Result.from_json(_tampered(c, t=[0.0, 1.0])), "`source`")
_case("Result.from_dict: a list", lambda c: Result.from_dict([1, 2]), "`data`")
_case("Result.to_json: a missing folder", lambda c: c.r.to_json(c.tmp / "none" / "r.json"), "`path`")
_case("Result.to_json: a folder", lambda c: c.r.to_json(c.tmp), "`path` cannot write")
_case("Result.to_json: a number", lambda c: c.r.to_json(5), "`path`")

# ---------------------------------------------------------------------- comparisons of results
_case("differences: a result of another model", lambda c: ocpstab.compare.differences(c.r, c.ro), "`indirect`")
_case("differences: not a result", lambda c: ocpstab.compare.differences(c.r, 5), "`direct`")
_case("oscillation: not a result", lambda c: ocpstab.compare.oscillation({"x": "a"}), "`trajectory")
_case("oscillation_text: a string", lambda c: ocpstab.compare.oscillation_text("x"), "`index`")

# ---------------------------------------------------------------------- plots
_case("plot_solutions: results of different models", lambda c: plots.plot_solutions([c.r, c.ro]), "`results`")
_case("plot_solutions: no results", lambda c: plots.plot_solutions([]), "`results`")
_case("plot_solutions: a result, not a list", lambda c: plots.plot_solutions(c.r), "`results`")
_case("plot_solutions: not results", lambda c: plots.plot_solutions([5]), "`results[0]`")
_case("plot_solutions: exact a string", lambda c: plots.plot_solutions([c.r], exact="yes"), "`exact`")
_case("plot_solutions: problem of another model", lambda c: plots.plot_solutions([c.r], problem=c.osc), "`problem`")
_case("plot_solutions: problem a string", lambda c: plots.plot_solutions([c.r], problem="jellyfish"), "`problem`")
_case("plot_solutions: title a number", lambda c: plots.plot_solutions([c.r], title=5), "`title`")
_case("Result.plot: problem of another model", lambda c: c.r.plot(c.osc), "`problem`")
_case("plot_phase: records a number", lambda c: plots.plot_phase(5), "`records`")
_case("plot_phase: records lacking keys", lambda c: plots.plot_phase([{"method": "indirect"}]), "`records[0]`")
_case("plot_phase: curves lacking keys", lambda c: plots.plot_phase([], [{"method": "indirect"}]), "`curves[0]`")
_case("plot_pendulum_fig4: an empty mapping", lambda c: plots.plot_pendulum_fig4({}), "`data`")
_case("plot_pendulum_onset: rows lacking keys", lambda c: plots.plot_pendulum_onset([{"x": 1}]), "`table[0]`")

# ---------------------------------------------------------------------- reproduce
_case("reproduce: out is a file", lambda c: reproduce(c.tmp / "file.txt", quick=True), "file.txt")
_case("reproduce: out under a file", lambda c: reproduce(c.tmp / "file.txt" / "out", quick=True), "file.txt")
_case("reproduce: jobs zero", lambda c: reproduce(c.tmp / "out", quick=True, jobs=0), "`jobs`")
_case("reproduce: progress not callable", lambda c: reproduce(c.tmp / "out", "loud", quick=True), "`progress`")
_case("reproduce: out None", lambda c: reproduce(None, quick=True), "out`")
_case("reproduce: quick a string", lambda c: reproduce(c.tmp / "out", quick="yes"), "`quick`")
_case("verify: folder None", lambda c: ocpstab.paper.verify(None), "`folder`")

# ---------------------------------------------------------------------- models
_case("load_model: None", lambda c: load_model(None), "model", ModelError)
_case("load_model: unknown", lambda c: load_model("jelly"), "unknown model 'jelly'", ModelError)
_case("load_model: empty", lambda c: load_model(""), "model", ModelError)
_case("jellyfish_exact: values lacking keys", lambda c: jellyfish_exact(np.linspace(0, 1, 3), {"m": 1.0}), "`values`")
_case("jellyfish_exact: t strings", lambda c: jellyfish_exact(["a"], c.jelly.defaults), "`t`")

# ---------------------------------------------------------------------- tableaux
_case("gauss: zero stages", lambda c: tableau.gauss(0), "`s`")
_case("gauss: a float", lambda c: tableau.gauss(1.5), "`s`")
_case("radau_iia: a string", lambda c: tableau.radau_iia("2"), "`s`")
_case("lobatto_iiia: one stage", lambda c: tableau.lobatto_iiia(1), "`s`")
_case("tableau_for: unknown", lambda c: tableau.tableau_for("rk99"), "`name`")
_case("tableau_for: a number", lambda c: tableau.tableau_for(5), "`name`")
_case("tau_tableau: above one", lambda c: tableau.tau_tableau(2.0), "`tau`")
_case("ButcherTableau: A not square", lambda c: tableau.ButcherTableau(np.zeros((1, 2)), [1.0], [0.0]), "`A`")
_case("ButcherTableau: b NaN", lambda c: tableau.ButcherTableau([[0.5]], [math.nan], [0.5]), "`b`")
_case("alpha_threshold: dt zero", lambda c: tableau.alpha_threshold(tableau.gauss(1), 0.0), "`dt`")
_case("alpha_threshold: not a tableau", lambda c: tableau.alpha_threshold("MP", 0.1), "`tableau`")
_case("indirect_eigenvalues: alpha negative", lambda c: tableau.indirect_eigenvalues(tableau.gauss(1), 0.1, -1.0),
      "`alpha`")  # fmt: skip
_case("direct_eigenvalues: m NaN", lambda c: tableau.direct_eigenvalues(tableau.gauss(1), 0.1, 1e-2, m=math.nan),
      "`m`")  # fmt: skip
_case("transfer_matrix (tableau): K of odd size", lambda c: tableau.transfer_matrix(tableau.gauss(1), np.eye(3), 0.1),
      "`K`")  # fmt: skip
_case("transfer_matrix (tableau): K strings", lambda c: tableau.transfer_matrix(tableau.gauss(1), [["a"]], 0.1), "`K`")
_case("jellyfish_matrix: alpha zero", lambda c: tableau.jellyfish_matrix(0.0), "`alpha`")
_case("classical_order: a string", lambda c: tableau.classical_order("MP"), "`tableau`")
_case("order_residuals: max_order zero", lambda c: tableau.order_residuals(tableau.gauss(1), 0), "`max_order`")
_case("rooted_trees: negative", lambda c: tableau.rooted_trees(-1), "`max_order`")
_case("rooted_trees: colours four", lambda c: tableau.rooted_trees(3, 4), "`colours`")
_case("is_symplectic: tol NaN", lambda c: tableau.is_symplectic(tableau.gauss(1), math.nan), "`tol`")
_case("simplifying_assumptions: tol negative", lambda c: tableau.simplifying_assumptions(tableau.gauss(1), -1.0),
      "`tol`")  # fmt: skip
_case("stability_function: a number", lambda c: tableau.stability_function(5), "`tableau`")
_case("direct_table: dt zero", lambda c: tableau.direct_table(0.0), "`dt`")
_case("direct_oscillation_sigma: eta NaN", lambda c: tableau.direct_oscillation_sigma(tableau.gauss(1), math.nan),
      "`eta`")  # fmt: skip
_case("adjoint_tableau: a string", lambda c: tableau.adjoint_tableau("MP"), "`tableau`")

_case("direct_alpha_threshold: not a tableau", lambda c: tableau.direct_alpha_threshold("gauss2", 0.1), "`tableau`")
_case("dichotomy_loss_intervals: None", lambda c: tableau.dichotomy_loss_intervals(None), "`tableau`")
_case("oscillation_onset_gamma_dt: a number", lambda c: tableau.oscillation_onset_gamma_dt(5), "`tableau`")
_case("direct_stage_determinant: a name", lambda c: tableau.direct_stage_determinant("gauss2"), "`tableau`")
_case("partitioned_order: costate tableau a string", lambda c: tableau.partitioned_order(tableau.gauss(2), "x"),
      "`costate_tableau`")  # fmt: skip
_case("partitioned_order: stages differ", lambda c: tableau.partitioned_order(tableau.gauss(2), tableau.gauss(1)),
      "`costate_tableau`")  # fmt: skip
_case("is_symplectic_pair: a number", lambda c: tableau.is_symplectic_pair(tableau.gauss(1), 5), "`costate_tableau`")
_case("jellyfish_matrix: b a string", lambda c: tableau.jellyfish_matrix(1e-2, b="x"), "`b`")
_case("transfer_matrix (tableau): costate tableau a string", lambda c: tableau.transfer_matrix(tableau.gauss(1),
      np.eye(2), 0.1, costate_tableau="x"), "`costate_tableau`")  # fmt: skip
_case("transfer_matrix (tableau): K NaN", lambda c: tableau.transfer_matrix(tableau.gauss(1),
      np.full((2, 2), np.nan), 0.1), "`K`")  # fmt: skip
_case("direct_oscillates: not a tableau", lambda c: tableau.direct_oscillates(None, 0.1, 1e-2), "`tableau`")

# ---------------------------------------------------------------------- computations floating point cannot make
_case("classify: dt times the eigenvalues overflows", lambda c: classify([2.0, 0.5], [1e308, -1e308], 1e300), "`dt`")
_case("dichotomy_counts: dt times the eigenvalues overflows",
      lambda c: dichotomy_counts([2.0, 0.5], [1e308, -1e308], 1e300), "`dt`")  # fmt: skip
_case("transfer_matrix (tableau): overflows", lambda c: tableau.transfer_matrix(tableau.gauss(2),
      tableau.jellyfish_matrix(1e-300), 1e10), "`dt`")  # fmt: skip
_case("direct_eigenvalues: overflows", lambda c: tableau.direct_eigenvalues(tableau.gauss(2), 1e200, 1e-300), "`dt`")
_case("direct_alpha_threshold: overflows", lambda c: tableau.direct_alpha_threshold(tableau.gauss(2), 1e300),
      "`eta` = b dt / m")  # fmt: skip
_case("theoretical_onset: mass 1e-300", lambda c: theoretical_onset(c.jelly, 0.1, MP, {"m": 1e-300}),
      "gives NaN or infinite derivatives")  # fmt: skip
_case("analyse: mass 1e-300", lambda c: analyse(c.jelly, 0.1, MP, {"m": 1e-300}), "floating point")

# ---------------------------------------------------------------------- onsets, sweeps, methods: the rest
_case("log_bisection: test not callable", lambda c: ocpstab.onset.log_bisection(5, (1e-3, 1.0), 1e-3), "`test`")
_case("log_bisection: alpha_range reversed", lambda c: ocpstab.onset.log_bisection(bool, (1.0, 1e-3), 1e-3,
      scan_factor=2.0), "`alpha_range`")  # fmt: skip
_case("log_bisection: grid increasing", lambda c: ocpstab.onset.log_bisection(bool, (1e-3, 1.0), 1e-3,
      grid=[1e-2, 1e-1]), "`grid`")  # fmt: skip
_case("check_alpha_range: a string", lambda c: ocpstab.onset.check_alpha_range("1e-3:1"), "`alpha_range`")
_case("resolve_solve: problem None", lambda c: ocpstab.onset.resolve_solve(None, "indirect", MP, {}), "`problem`")
_case("resolve_solve: method unknown", lambda c: ocpstab.onset.resolve_solve(c.jelly, "shooting", MP, {}), "`method`")
_case("run_sweep: resume a string", lambda c: _sweep(c, resume="yes"), "`resume`")
_case("run_sweep: force a number", lambda c: _sweep(c, force=1), "`force`")
_case("run_sweep: progress None", lambda c: _sweep(c, progress=None), "`progress`")
_case("run_sweep: methods a number", lambda c: _sweep(c, methods=[1]), "`methods`")
_case("Indirect: continuation unknown", lambda c: Indirect(continuation="fast"), "`continuation`")
_case("Indirect: solver a number", lambda c: Indirect(solver=5), "`solver`")
_case("Indirect: solver options key empty", lambda c: Indirect(solver_options={"": 1}), "`solver_options`")
_case("Direct: polish a string", lambda c: Direct(polish="no"), "`polish`")
_case("method_for: an empty name", lambda c: method_for(""), "`method`")
_case("transcribe: method a number", lambda c: transcribe(c.jelly, 10, method=5), "`method`")
_case("zigzag_amplitude: noise_rtol NaN", lambda c: ocpstab.oscillation.zigzag_amplitude([0.0, 1.0, 0.0, 1.0],
      noise_rtol=math.nan), "`noise_rtol`")  # fmt: skip
_case("is_oscillatory: threshold negative", lambda c: ocpstab.oscillation.is_oscillatory(c.r, threshold=-1.0),
      "`threshold`")  # fmt: skip
_case("dichotomy_warning: problem None", lambda c: ocpstab.stability.dichotomy_warning(None, c.r), "`problem`")
_case("dichotomy_warning: result a number", lambda c: ocpstab.stability.dichotomy_warning(c.jelly, 5), "`result`")
_case("classify: lengths differ", lambda c: classify([2.0, 0.5], [1.0], 0.1), "`discrete` and `continuous`")
_case("classify: strings", lambda c: classify(["a"], ["b"], 0.1), "`discrete`")
_case("classify: NaN", lambda c: classify([math.nan, 0.5], [1.0, -1.0], 0.1), "`discrete`")
_case("quadratic_cost: Q of wrong shape", lambda c: ocpstab.quadratic_cost(ca.SX.sym("x", 2), ca.SX.sym("u"),
      np.eye(2), np.eye(2), [0, 0], 1.0), "`Q`", ModelError)  # fmt: skip
_case("Problem.steps: values without T", lambda c: c.jelly.steps({}, 0.1), "`values`")
_case("Problem.control_bounds: unknown name", lambda c: load_model("jellyfish-bounded").control_bounds({"x": 1.0}),
      "`values`")  # fmt: skip
_case("solve: guess mapping with NaN lam", lambda c: solve(c.jelly, 0.1, guess={"x": np.zeros(101),
      "u": np.zeros(100), "lam": np.full(101, np.nan)}), "`guess` must be finite")  # fmt: skip
_case("load_model: a number", lambda c: load_model(5), "model", ModelError)


# ---------------------------------------------------------------------- the battery
def _prepare(tmp: Path) -> None:
    (tmp / "file.txt").write_text("a regular file\n")
    (tmp / "binary.bin").write_bytes(b"\xff\xfe\x00garbage")


def _snapshot(folder: Path) -> dict[str, bytes | str]:
    """Every entry under `folder`, recursively, with its bytes (or a marker for a folder)."""
    out: dict[str, bytes | str] = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs:
            out[os.path.relpath(os.path.join(root, name), folder)] = "<folder>"
        for name in files:
            path = Path(root, name)
            out[os.path.relpath(path, folder)] = path.read_bytes()
    return out


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_refused_naming_the_argument_and_nothing_written(tmp_path, case):
    call, fragment, error = CASES[case]
    folder = tmp_path / "work"
    folder.mkdir()
    _prepare(folder)
    before, beside = _snapshot(folder), sorted(os.listdir(tmp_path))
    with pytest.raises(error) as info:
        call(Ctx(folder))
    assert isinstance(info.value, InputError)  # and so a ValueError
    assert fragment in str(info.value), str(info.value)
    assert _snapshot(folder) == before
    assert sorted(os.listdir(tmp_path)) == beside  # nothing staged beside the folder either


def test_the_battery_is_large():
    assert len(CASES) >= 60


# ---------------------------------------------------------------------- not errors: what a computation gives
def test_extreme_data_is_measured_without_overflow():
    """Increments of ±1e308 overflow; the index is scale-free, so it is that of the same data scaled down."""
    zigzag = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -0.5])
    huge, small = oscillation_index({"x": 1e308 * zigzag}), oscillation_index({"x": zigzag})
    assert huge.value == small.value == 1.0  # a full-range zig-zag: amplitude 2 over a range of 2
    amplitude = ocpstab.oscillation.zigzag_amplitude(1e300 * zigzag)
    np.testing.assert_array_equal(amplitude, 1e300 * ocpstab.oscillation.zigzag_amplitude(zigzag))


def test_a_solve_at_extreme_parameters_is_a_status():
    """b = 1e300 with implicit Euler: the linearisation overflows; the solve ran, so it is a failed result."""
    r = solve_indirect(_jelly(), 0.1, IE, {"b": 1e300})
    assert r.success is False and r.status.value != "success" and r.message


def test_verify_reports_a_malformed_manifest(tmp_path):
    (tmp_path / "MANIFEST.json").write_text("[1, 2]")
    assert ocpstab.paper.verify(tmp_path) == [f"{tmp_path / 'MANIFEST.json'} is not a manifest (a list of files "
                                               "with name, bytes and sha256)"]  # fmt: skip


# ---------------------------------------------------------------------- the one criterion of an indirect solve
def _eq12_residual(v, lam, u, dt, alpha, vt):
    """The paper's Eq. 12 (indirect MP on the jellyfish, m = b = a = 1) at target velocity `vt`, by hand."""
    vm, lm = 0.5 * (v[1:] + v[:-1]), 0.5 * (lam[1:] + lam[:-1])
    r1 = (lam[1:] - lam[:-1]) / dt - lm + vm - vt
    r2 = (v[1:] - v[:-1]) / dt + vm - u + 1.0
    r3 = u + lm / alpha
    return max(np.abs(r1).max(), np.abs(r2).max(), np.abs(r3).max())


def test_a_residual_above_the_rootfinders_target_but_within_tol_is_a_success():
    """Round-off puts the residual above the rootfinder's absolute 1e-10, inside tol·max(1, ‖w‖∞): a solution.

    v_t = 2e5 makes ‖w‖∞ ≈ 2e6 at N = 1000, so the round-off floor of the discrete equations is
    ~3e-9 while tol·‖w‖∞ ≈ 2e-2; Newton stops at max_iter there (the same happens to the paper's
    jellyfish at N = 1e6, Δt = 1e-5: 3.6e-10 against 2.0e-6).  It used to be reported as solver_failed.
    """
    dt, alpha, vt = 0.01, 1e-2, 2e5
    r = solve_indirect(_jelly(), dt, MP, {"vt": vt, "alpha": alpha})
    assert r.residual > 1e-10  # the regime: above the rootfinder's own target
    assert r.success and r.status.value == "success", r.message
    assert r.stats["solver_status"] == "max_iteration_reached"
    assert "solved (1 Newton step on the linear equations, residual" in r.message, r.message
    size = max(np.abs(a).max() for a in (r.x, r.lam, r.u))  # ‖w‖∞ of the unknowns (x, λ, u)
    assert r.residual <= r.stats["residual_tolerance"] == pytest.approx(1e-8 * size, rel=1e-12)
    # the point is the discrete solution: the paper's equations by hand, and the direct KKT system
    # solved by scipy (direct MP is indirect MP)
    v, lam, u = r.x[:, 0], r.lam[:, 0], r.u[:, 0]
    assert _eq12_residual(v, lam, u, dt, alpha, vt) <= r.stats["residual_tolerance"]
    v_ref, u_ref, _, _ = jellyfish_direct_kkt(0.5, dt, alpha, vt=vt)
    assert np.abs(v - v_ref).max() <= 1e-12 * np.abs(v_ref).max()
    assert np.abs(u - u_ref).max() <= 1e-12 * np.abs(u_ref).max()


def test_a_tol_below_the_rootfinders_default_target_sets_it():
    """tol = 1e-11 on a nonlinear problem: the rootfinder used to stop at its own 1e-10 (2.7e-11) and the
    solve was then refused as residual_too_large; now its target is tol and one more Newton step meets it."""
    problem = duffing()
    loose = solve_indirect(problem, 0.02, MP, continuation=None)
    tight = solve_indirect(problem, 0.02, MP, continuation=None, tol=1e-11)
    assert loose.success and tight.success, tight.message
    assert tight.residual <= tight.stats["residual_tolerance"] < loose.residual
    assert tight.iterations == loose.iterations + 1
    np.testing.assert_allclose(tight.x, loose.x, rtol=0, atol=1e-9)  # the same solution, polished
