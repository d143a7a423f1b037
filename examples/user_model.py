"""A user's own model from a file: the damped oscillator of ``examples/models/damped_oscillator.py``.

Loads the model the way the command line does (``path/to/file.py:NAME``), solves it
with the indirect mid-point and implicit Euler schemes, and prints for each the
success, the discrete cost, the residual of the discrete Euler–Lagrange equations
recomputed here with numpy from the model's own formulas, and the error against a
fine-grid solution (which falls at order 2 for MP, 1 for iE).  Also shows ``--set``
through the API (a stiffer spring).  Saves ``user_model.png``.

Run: ``python examples/user_model.py [OUTPUT_DIR]``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from _shared import save

import ocpstab
from ocpstab.models import load_model
from ocpstab.plots import plot_solutions

MODEL = f"{Path(__file__).resolve().parent / 'models' / 'damped_oscillator.py'}:damped_oscillator"


def discrete_residual(r, values) -> float:
    """Max residual of the discrete Euler–Lagrange equations of the damped oscillator, by hand."""
    c, k, q, w, xt, x_init, alpha = (values[n] for n in ("c", "k", "q", "w", "xt", "x_init", "alpha"))
    tx, tl, dt = r.scheme.tau_x, r.scheme.tau_lam, r.dt
    x, lam, u = r.x, r.lam, r.u[:, 0]
    xm = tx * x[:-1] + (1 - tx) * x[1:]
    lm = tl * lam[:-1] + (1 - tl) * lam[1:]
    state = (x[1:] - x[:-1]) / dt - np.column_stack([xm[:, 1], -c * xm[:, 1] - k * xm[:, 0] + u])
    # H = ½q(x − xt)² + α/2 u² + λ₁ v + λ₂(−c v − k x + u)
    hx = np.column_stack([q * (xm[:, 0] - xt) - k * lm[:, 1], lm[:, 0] - c * lm[:, 1]])
    adjoint = (lam[:-1] - lam[1:]) / dt - hx
    control = alpha * u + lm[:, 1]
    boundary = np.concatenate([x[0] - [x_init, 0.0], lam[-1] - [0.0, w * x[-1, 1]]])
    return float(max(np.abs(a).max() for a in (state, adjoint, control, boundary)))


def main() -> None:
    problem = load_model(MODEL)
    print(f"model {problem.name}: {problem.description}")
    print(
        f"  states {problem.state_names}, controls {problem.control_names}, "
        f"linear-quadratic: {problem.is_linear_quadratic}"
    )
    print(f"  parameters {problem.defaults}")
    params = {"alpha": 1e-2}
    fine = ocpstab.solve_indirect(problem, 0.05 / 16, ocpstab.MP, params)
    results = []
    for scheme in (ocpstab.MP, ocpstab.IE):
        errs = []
        for dt in (0.1, 0.05, 0.025):
            r = ocpstab.solve_indirect(problem, dt, scheme, params)
            stride = round(dt / fine.dt)
            errs.append(float(np.max(np.abs(r.x - fine.x[::stride]))))
            if dt == 0.05:
                results.append(r)
                print(
                    f"{scheme.name}: success {r.success}, cost {r.cost:.6f}, final state {r.x[-1].round(4)}, "
                    f"residual (numpy) {discrete_residual(r, r.params):.1e}"
                )
        slope = np.polyfit(np.log([0.1, 0.05, 0.025]), np.log(errs), 1)[0]
        print(
            f"  error vs fine MP grid at dt 0.1, 0.05, 0.025: {', '.join(f'{e:.2e}' for e in errs)}; "
            f"slope {slope:.2f} (expected {scheme.order})"
        )
    stiff = ocpstab.solve_indirect(problem, 0.05, ocpstab.MP, {**params, "k": 16.0})
    print(f"--set k=16: success {stiff.success}, cost {stiff.cost:.6f} (default k = 4: {results[0].cost:.6f})")
    print(
        f"same from the command line: ocpstab solve {MODEL} --method indirect --tau 0.5 --alpha 1e-2 "
        "--dt 0.05 --set k=16"
    )
    save(
        plot_solutions(results, problem=problem, title="damped oscillator (user model), α = 1e-2, Δt = 0.05"),
        "user_model.png",
    )


if __name__ == "__main__":
    main()
