"""The optimal control problem: symbols, parameters, dynamics, costs, initial state, horizon.

A `Problem` is what a user writes with CasADi symbols.  Every other part of
ocpstab reads it and never changes it.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ._define import check_bound_values, check_free, column_of_symbols, expression
from ._define import control_bounds as control_bounds_of
from ._endpoints import Endpoints, EndpointViews, endpoints
from ._parameters import MAX_STEPS, Parameter, check_default, check_dt, nearest_steps, parse_parameters, quadratic_cost
from .errors import InputError, ModelError

__all__ = ["MAX_STEPS", "Parameter", "Problem", "check_problem", "quadratic_cost"]


#: Signature of a closed-form solution: ``exact(t, values) -> {"x", "u", "lam"}``,
#: each an array of shape ``(len(t), n)``.
ExactSolution = Callable[[np.ndarray, Mapping[str, float]], Mapping[str, np.ndarray]]


@dataclass(frozen=True, eq=False)
class Problem(EndpointViews):
    """A continuous optimal control problem written with CasADi SX symbols.

    Minimise φ₀(x(0), p) + ∫₀ᵀ L(x, u, p) dt + φ(x(T), p) subject to ẋ = f(x, u, p), x(0) = x0(p) on
    the states whose initial value is fixed, ψ(x(T), p) = 0 and lo ≤ x(T) ≤ hi, over a fixed horizon T
    or a free one in [T_min, T_max].  Build one with `Problem.define`; the fields are filled and checked
    there.

    Attributes
    ----------
    name : str
        Model name.
    x, u, p : casadi.SX
        Columns of the state, control and parameter symbols.
    parameters : tuple of Parameter
        Parameters in the order of `p`; always contains ``T`` (the horizon, or the initial guess of a
        free final time).
    control_weight : str or None
        The parameter that weighs the control (``alpha`` by default, when declared): the one the
        continuation of the indirect method and the α analyses vary; None for a model without one.
    ends : Endpoints
        The endpoint conditions (`ocpstab._endpoints.Endpoints`): free initial states and their
        cost, terminal equality constraints, final-state bounds, a free final time.
    f, L, phi, x0 : casadi.SX
        Dynamics (nx, 1), running cost (1, 1), terminal cost (1, 1) and initial state (nx, 1).
    exact : callable, optional
        A closed-form solution ``exact(t, values) -> {"x", "u", "lam"}``.
    source : str
        The spec it was loaded from (a built-in name or ``file.py:NAME``), so that
        worker processes can rebuild it; empty for a problem made in code.
    """

    name: str
    x: ca.SX
    u: ca.SX
    p: ca.SX
    parameters: tuple[Parameter, ...]
    f: ca.SX
    L: ca.SX
    phi: ca.SX
    x0: ca.SX
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    description: str = ""
    exact: ExactSolution | None = None
    functions: Mapping[str, ca.Function] = field(default_factory=dict, repr=False)
    linear_quadratic: bool = False
    source: str = ""
    control_regular: bool = True
    lbu: ca.SX | None = None
    ubu: ca.SX | None = None
    bounded: bool = False
    control_weight: str | None = "alpha"
    ends: Endpoints | None = None

    # ------------------------------------------------------------------ building
    @classmethod
    def define(
        cls,
        *,
        name: str,
        states: ca.SX,
        controls: ca.SX,
        parameters: Sequence[Parameter | tuple],
        dynamics: Any,
        running_cost: Any,
        initial_state: Any,
        horizon: float | None = None,
        terminal_cost: Any = None,
        description: str = "",
        exact: ExactSolution | None = None,
        control_bounds: Any = None,
        control_weight: str | object | None = ...,
        free_initial_state: Sequence[str] | None = None,
        initial_cost: Any = None,
        final_state: Mapping[str, Any] | None = None,
        terminal_constraints: Any = None,
        final_state_bounds: Mapping[str, Any] | None = None,
        final_time: tuple[float, float] | None = None,
    ) -> Problem:
        """Define and validate a problem.

        Parameters
        ----------
        name : str
            Model name used in messages and results.
        states, controls : casadi.SX
            Symbols of x (nx) and u (nu), e.g. ``casadi.SX.sym("x", 2)``.
        parameters : sequence
            Each a `Parameter` whose name is that of a declared symbol, or a tuple
            ``(symbol, default)`` / ``(symbol, default, description)`` /
            ``(symbol, default, description, positive)``.
        dynamics : casadi.SX
            f(x, u, p), shape (nx, 1).
        running_cost : casadi.SX
            L(x, u, p), scalar.  `quadratic_cost` gives the paper's Eq. 2.
        initial_state : casadi.SX or array_like
            x0(p), shape (nx, 1); may depend on parameters only.
        horizon : float, optional
            Final time T; adds a parameter ``T`` with this default.  Omit it when a
            parameter named ``T`` is declared.
        terminal_cost : casadi.SX, optional
            φ(x_N, p), scalar; zero when omitted.
        description : str
            One line describing the model.
        exact : callable, optional
            Closed-form solution, see the class docstring.
        control_bounds : mapping or sequence, optional
            Box bounds lo ≤ u ≤ hi on the controls: a mapping ``{control name: (lo, hi)}`` (controls
            not named are unbounded) or a sequence of ``(lo, hi)`` pairs, one per control.  Each bound
            is a number (``-inf``/``inf`` for none) or a casadi.SX expression of the declared
            parameters (e.g. ``(-u_max, u_max)``), so a sweep can vary it with ``--set``.
        control_weight : str or None, optional
            The parameter that weighs the control, the one the α analyses of ocpstab vary (onset,
            phase diagrams, the indirect method's continuation); it must enter `dynamics`,
            `running_cost` or `terminal_cost`.  Default: ``"alpha"`` when a parameter of that name is
            declared, else None (a model without a control weight: minimum time, a fixed energy).
        free_initial_state : sequence of str, optional
            States whose initial value is free: their entries of `initial_state` are only the initial
            guess, and λ(0) = −∂φ₀/∂x(0) holds there instead.
        initial_cost : casadi.SX, optional
            φ₀(x(0), p), scalar, a cost on the free initial states (written in the state symbols).
        final_state : mapping, optional
            ``{state name: value}``: fixes x_i(T) at a number or a parameter expression (shorthand for
            the terminal constraint x_i(T) − value = 0).
        terminal_constraints : casadi.SX or list, optional
            ψ(x(T), p) = 0, a column written in the state symbols (nonlinear allowed); with
            `final_state`, at most nx conditions in all.
        final_state_bounds : mapping, optional
            ``{state name: (lo, hi)}``: bounds lo ≤ x_i(T) ≤ hi (numbers, ±inf or parameter expressions).
        final_time : (float, float), optional
            (T_min, T_max): the final time T is free in this range (T_max may be inf) and an unknown of
            every solve; the horizon (``horizon`` or the parameter ``T``) is its initial guess, and the
            costs may depend on the parameter ``T`` (e.g. ``terminal_cost = T`` for minimum time).  A
            solve takes the number of steps N instead of Δt (Δt = T/N).

        Raises
        ------
        ModelError
            If a shape, a name or a dependency is wrong; the message names the argument.

        Examples
        --------
        The integrator x' = u, cost ½∫(x² + αu²), x(0) = 1: x = cosh(ω(T − t)) / cosh(ωT), ω = 1/√α.

        >>> import casadi as ca
        >>> import numpy as np
        >>> from ocpstab import Problem, solve
        >>> x, u, alpha = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("alpha")
        >>> problem = Problem.define(
        ...     name="integrator", states=x, controls=u, parameters=[(alpha, 0.25, "control weight", True)],
        ...     dynamics=u, running_cost=0.5 * x**2 + 0.5 * alpha * u**2, initial_state=1.0, horizon=1.0)
        >>> r = solve(problem, 0.01, "MP")
        >>> exact = np.cosh(2.0 * (1.0 - r.t)) / np.cosh(2.0)
        >>> bool(np.abs(r.x[:, 0] - exact).max() < 1e-4)
        True
        """
        if not isinstance(name, str) or not name:
            raise ModelError(f"`name` must be a non-empty string, got {name!r}")
        if not isinstance(description, str):
            raise ModelError(f"`description` must be a string, got {type(description).__name__}")
        if exact is not None and not callable(exact):
            raise ModelError(f"`exact` must be a function exact(t, values) -> {{x, u, lam}} or None, got {exact!r}")
        x = column_of_symbols(states, "states")
        u = column_of_symbols(controls, "controls")
        nx = x.numel()

        symbols, params = parse_parameters(parameters, name)

        names = [q.name for q in params]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ModelError(f"`parameters`: duplicate names {dup}")
        if control_weight is ...:
            control_weight = "alpha" if "alpha" in names else None
        if control_weight is not None and (not isinstance(control_weight, str) or control_weight not in names):
            raise ModelError(
                f"`control_weight` must be the name of a declared parameter or None, got {control_weight!r}; "
                f"parameters: {', '.join(names) or 'none'}"
            )
        if "T" in names:
            if horizon is not None:
                raise ModelError("give the horizon either as `horizon` or as a parameter named 'T', not both")
        else:
            if horizon is None:
                raise ModelError("`horizon` (final time T > 0) is required when no parameter 'T' is declared")
            if isinstance(horizon, bool) or not isinstance(horizon, numbers.Real):
                raise ModelError(f"`horizon` must be a number T > 0, got {horizon!r}")
            symbols.append(ca.SX.sym("T"))
            params.append(Parameter("T", float(horizon), "final time (horizon)", positive=True))
        for par in params:
            if par.name in ("alpha", "T") and not par.positive:
                params[params.index(par)] = Parameter(par.name, par.default, par.description, True)
        for par in params:
            check_default(par, name)
        p = ca.vertcat(*symbols)
        state_names = tuple(str(s) for s in ca.vertsplit(x))
        control_names = tuple(str(s) for s in ca.vertsplit(u))
        clash = sorted(set(names) & (set(state_names) | set(control_names)))
        if clash:
            raise ModelError(f"`parameters`: names {clash} are also used by states or controls")
        all_syms = [str(s) for s in ca.vertsplit(ca.vertcat(x, u, p))]
        if len(set(all_syms)) != len(all_syms):
            raise ModelError("states, controls and parameters must have distinct symbol names")

        f = expression(dynamics, "dynamics", (nx, 1))
        L = expression(running_cost, "running_cost", (1, 1))
        phi = expression(0.0 if terminal_cost is None else terminal_cost, "terminal_cost", (1, 1))
        x0 = expression(initial_state, "initial_state", (nx, 1))
        text = "the states, controls and declared parameters"
        check_free(f, [x, u, p], "dynamics", text)
        check_free(L, [x, u, p], "running_cost", text)
        check_free(phi, [x, p], "terminal_cost", "the states and declared parameters")
        check_free(x0, [p], "initial_state", "the declared parameters")
        lbu, ubu = control_bounds_of(control_bounds, u, p, [q.default for q in params], x)
        if not (ca.depends_on(f, u) or ca.depends_on(L, u)):
            raise ModelError("the controls enter neither `dynamics` nor `running_cost`")
        if control_weight is not None:
            weight = symbols[names.index(control_weight)]
            if not any(ca.depends_on(e, weight) for e in (f, L, phi)):
                raise ModelError(
                    f"`parameters`: '{control_weight}' (the control weight, `control_weight`, that the α analyses "
                    "of ocpstab vary) enters neither `dynamics`, `running_cost` nor `terminal_cost`; use it as the "
                    f"weight of the control, e.g. running_cost = ... + {control_weight}/2 * u**2, or declare "
                    "control_weight=None"
                )
        p_default = [q.default for q in params]
        ends = endpoints(
            x=x,
            p=p,
            p_default=p_default,
            state_names=state_names,
            free_initial_state=free_initial_state,
            initial_cost=initial_cost,
            final_state=final_state,
            terminal_constraints=terminal_constraints,
            final_state_bounds=final_state_bounds,
            final_time=final_time,
            horizon_default=next(q.default for q in params if q.name == "T"),
        )
        x0_default = np.asarray(ca.Function("x0", [p], [x0])(p_default), dtype=float).ravel()
        if not np.all(np.isfinite(x0_default)):
            raise ModelError(f"`initial_state` must be finite at the default parameters, got {x0_default.tolist()}")

        xu = ca.vertcat(x, u)
        linear_quadratic = bool(
            not ca.depends_on(ca.jacobian(f, xu), xu)
            and not ca.depends_on(ca.hessian(L, xu)[0], xu)
            and not ca.depends_on(ca.hessian(phi, x)[0], x)
            and not ca.depends_on(ca.hessian(ends.initial_cost, x)[0], x)
            and not ca.depends_on(ca.jacobian(ends.psi, x), x)
        )
        nu_psi = ca.SX.sym("nu", ends.n_psi)
        Phi = phi + ca.dot(nu_psi, ends.psi)  # the endpoint function φ + νᵀψ, whose gradient is λ_N
        lam = ca.SX.sym("lam", nx)
        H = L + ca.dot(lam, f)
        # the control-algebraic equation ∇ᵤH = 0 determines u only if ∂²H/∂u² can be invertible
        control_regular = bool(ca.sprank(ca.jacobian(ca.gradient(H, u), u).sparsity()) == u.numel())
        functions = {
            "f": ca.Function("f", [x, u, p], [f], ["x", "u", "p"], ["f"]),
            "L": ca.Function("L", [x, u, p], [L], ["x", "u", "p"], ["L"]),
            "phi": ca.Function("phi", [x, p], [phi], ["x", "p"], ["phi"]),
            "x0": ca.Function("x0", [p], [x0], ["p"], ["x0"]),
            "dphi": ca.Function("dphi", [x, p], [ca.gradient(phi, x)], ["x", "p"], ["dphi"]),
            "bounds": ca.Function("bounds", [p], [lbu, ubu], ["p"], ["lbu", "ubu"]),
            "terminal": ca.Function(
                "terminal",
                [x, nu_psi, p],
                [ca.gradient(Phi, x), ends.psi, Phi],
                ["x", "nu", "p"],
                ["dPhi", "psi", "Phi"],
            ),
            "initial": ca.Function(
                "initial",
                [x, p],
                [ends.initial_cost, ca.gradient(ends.initial_cost, x)],
                ["x", "p"],
                ["phi0", "dphi0"],
            ),
            "final_bounds": ca.Function("final_bounds", [p], [ends.lbxN, ends.ubxN], ["p"], ["lbx", "ubx"]),
            "ham": ca.Function(
                "ham",
                [x, u, lam, p],
                [f, ca.gradient(H, x), ca.gradient(H, u), H],
                ["x", "u", "lam", "p"],
                ["f", "Hx", "Hu", "H"],
            ),
        }
        return cls(
            name=name,
            x=x,
            u=u,
            p=p,
            parameters=tuple(params),
            f=f,
            L=L,
            phi=phi,
            x0=x0,
            state_names=state_names,
            control_names=control_names,
            description=description,
            exact=exact,
            functions=functions,
            linear_quadratic=linear_quadratic,
            control_regular=control_regular,
            lbu=lbu,
            ubu=ubu,
            bounded=any(not (e.is_constant() and math.isinf(float(e))) for e in ca.vertsplit(ca.vertcat(lbu, ubu))),
            control_weight=control_weight,
            ends=ends,
        )

    # ------------------------------------------------------------------ properties
    @property
    def nx(self) -> int:
        """Number of states."""
        return self.x.numel()

    @property
    def nu(self) -> int:
        """Number of controls."""
        return self.u.numel()

    def require_regular_control(self, what: str) -> None:
        """Raise ModelError when ∂²H/∂u² is structurally singular (the indirect equations cannot determine u)."""
        if not self.control_regular:
            raise ModelError(
                f"{what} needs ∂²H/∂u² to be invertible, but for model '{self.name}' it is structurally singular "
                "(a control that enters the Hamiltonian linearly: a singular or bang-bang problem); add a term "
                "strictly convex in u to `running_cost`, e.g. alpha/2 * u**2, or solve it by the direct method "
                "(method='direct', whose solve does not judge the dichotomy of such a problem)"
            )

    def swept_parameter(self, parameter: object, what: str) -> str:
        """The parameter an α analysis varies: `parameter` (a declared parameter other than T) or the control weight."""
        if parameter is None:
            return self.require_control_weight(what)
        if not isinstance(parameter, str) or parameter not in self.parameter_names or parameter == "T":
            raise InputError(
                f"`parameter` (--parameter) of {what} must name a parameter of model '{self.name}' other than T, "
                f"got {parameter!r}; "
                f"parameters: {', '.join(n for n in self.parameter_names if n != 'T')}"
            )
        return parameter

    def require_control_weight(self, what: str) -> str:
        """The name of the control-weight parameter, or an InputError saying that `what` varies one."""
        if self.control_weight is None:
            raise InputError(
                f"{what} varies the control weight α, but model '{self.name}' has none; declare the parameter that "
                "weighs the control with Problem.define(control_weight=NAME)"
            )
        return self.control_weight

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of the parameters, in the order of `p`."""
        return tuple(q.name for q in self.parameters)

    @property
    def defaults(self) -> dict[str, float]:
        """Default value of every parameter."""
        return {q.name: q.default for q in self.parameters}

    @property
    def is_linear_quadratic(self) -> bool:
        """True when f, ψ are affine, L, φ, φ₀ at most quadratic in (x, u), nothing is bounded and T is fixed.

        A bounded problem is piecewise linear-quadratic at best: its optimality conditions are
        nonsmooth, so it is solved and analysed as a nonlinear one; a free final time multiplies the
        dynamics by an unknown.
        """
        return self.linear_quadratic and not self.has_bounds and not self.final_bounded and not self.free_time

    @property
    def has_bounds(self) -> bool:
        """True when some control has a bound that is not ±∞ (decided once, in `define`)."""
        return self.bounded

    def control_bounds(self, values: Mapping[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """Numeric (lower, upper) bounds of the controls at parameter values `values`, each (nu,).

        Raises
        ------
        InputError
            When a bound is NaN or a lower bound exceeds its upper bound at these values.
        """
        lb, ub = (np.asarray(v, dtype=float).ravel() for v in self.functions["bounds"](self.parameter_vector(values)))
        check_bound_values(lb, ub, self.control_names, "at these parameter values")
        return lb, ub

    # ------------------------------------------------------------------ values
    def values(self, overrides: Mapping[str, object] | None = None) -> dict[str, float]:
        """Parameter values: the defaults updated by `overrides`, each validated.

        Raises
        ------
        InputError
            For an unknown name or an invalid value.
        """
        out = self.defaults
        known = {q.name: q for q in self.parameters}
        if overrides is not None and not isinstance(overrides, Mapping):
            raise InputError(
                f"`params` must be a mapping of parameter names to numbers, e.g. {{'alpha': 0.01}}, "
                f"got {type(overrides).__name__}"
            )
        for key, value in (overrides or {}).items():
            if key not in known:
                raise InputError(
                    f"unknown parameter `{key}` for model '{self.name}'; known: {', '.join(self.parameter_names)}"
                )
            out[key] = known[key].check(value, self.name)
        return out

    def parameter_vector(self, values: Mapping[str, float]) -> np.ndarray:
        """The numeric vector p in the order of the symbols (`values` as `Problem.values` gives them)."""
        missing = [n for n in self.parameter_names if not isinstance(values, Mapping) or n not in values]
        if missing:
            raise InputError(
                f"`values` must hold every parameter of model '{self.name}' (see Problem.values); lacks {missing}"
            )
        return np.array([float(values[n]) for n in self.parameter_names])

    def steps(self, values: Mapping[str, float], dt: float) -> int:
        """Number of steps N = T / Δt.

        Raises
        ------
        InputError
            If Δt is not a positive finite number, does not divide T (to 1e-9
            relative), or gives more than `MAX_STEPS` steps.
        """
        dt = check_dt(dt)
        if not isinstance(values, Mapping) or "T" not in values:
            raise InputError(f"`values` must hold the horizon T (see Problem.values), got {values!r}")
        T = float(values["T"])
        ratio = T / dt
        if not ratio <= MAX_STEPS + 0.5:  # also catches an overflow to inf
            raise InputError(
                f"`dt` = {dt:g} gives T/dt = {ratio:.6g} steps for T = {T:g}; at most {MAX_STEPS:.0e} are supported"
            )
        N = round(ratio)
        if N < 1 or abs(ratio - N) > 1e-9 * max(1.0, ratio):
            raise InputError(
                f"`dt` = {dt:.12g} must divide the horizon T = {T:.12g} into an integer number of steps "
                f"(T/dt = {ratio:.12g}); nearest: {nearest_steps(T, ratio)}"
            )
        return N


def check_problem(problem: object, argument: str = "problem") -> Problem:
    """Return `problem` if it is a `Problem`, else raise an InputError naming `argument`."""
    if not isinstance(problem, Problem):
        hint = " (load a model by name with ocpstab.models.load_model)" if isinstance(problem, str) else ""
        raise InputError(f"`{argument}` must be an ocpstab.Problem, got {type(problem).__name__}{hint}")
    return problem
