"""Rootfinder plugins and their options: the lookup table of indirect solvers."""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

import casadi as ca
import numpy as np

from ..errors import InputError

__all__ = ["ABSTOL_SOLVERS", "AMD_MIN_BLOCK", "ORDERINGS", "ROOTFINDERS", "ROOT_ABSTOL", "fill_reducing_order",
           "make_rootfinder", "uses_amd"]  # fmt: skip

#: The rootfinder's own absolute target on the max-norm residual (tighter than the accepted
#: tol·max(1, ‖w‖∞) of `ocpstab.methods.Indirect`, which decides success).
ROOT_ABSTOL = 1e-10
#: The plugins that take ``abstol``.
ABSTOL_SOLVERS = ("newton", "fast_newton", "kinsol")


def _newton(opts: Mapping[str, Any]) -> tuple[str, dict[str, Any]]:
    base = {"abstol": ROOT_ABSTOL, "abstolStep": 1e-14, "max_iter": 60, "linear_solver": "csparse"}
    base.update(opts)
    return "newton", base


def _fast_newton(opts: Mapping[str, Any]) -> tuple[str, dict[str, Any]]:
    base = {"abstol": ROOT_ABSTOL, "abstolStep": 1e-14, "max_iter": 60, "linear_solver": "csparse"}
    base.update(opts)
    return "fast_newton", base


def _kinsol(opts: Mapping[str, Any]) -> tuple[str, dict[str, Any]]:
    base = {"abstol": ROOT_ABSTOL, "max_iter": 200, "print_level": 0}
    base.update(opts)
    return "kinsol", base


def _ipopt(opts: Mapping[str, Any]) -> tuple[str, dict[str, Any]]:
    ipopt = {
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "print_time": False,
        "ipopt.tol": 1e-12,
        "show_eval_warnings": False,  # NaN/Inf is reported by the result's status
        "calc_lam_p": False,
    }
    ipopt.update(opts.get("nlpsol_options", {}))
    base = {k: v for k, v in opts.items() if k != "nlpsol_options"}
    return "nlpsol", {"nlpsol": "ipopt", "nlpsol_options": ipopt, **base}


#: Indirect solvers by name: Newton with a sparse LU (default), Newton with a fixed
#: sparse factorisation and no line search, KINSOL, and Ipopt as a rootfinder.
ROOTFINDERS = {"newton": _newton, "fast_newton": _fast_newton, "kinsol": _kinsol, "ipopt": _ipopt}


def make_rootfinder(
    name: str, residual: ca.Function, options: Mapping[str, Any] | None, jacobian: ca.Function | None = None
) -> ca.Function:
    """Create ``casadi.rootfinder`` for `residual` with the plugin named `name`.

    Raises
    ------
    InputError
        For an unknown solver name or options CasADi rejects.
    """
    if name not in ROOTFINDERS:
        raise InputError(f"`solver` must be one of {', '.join(ROOTFINDERS)}, got {name!r}")
    plugin, opts = ROOTFINDERS[name](dict(options or {}))
    opts["error_on_fail"] = False
    opts.setdefault("show_eval_warnings", False)  # NaN/overflow is reported by our own status
    if jacobian is not None and name != "ipopt":
        opts.setdefault("jacobian_function", jacobian)
    try:
        return ca.rootfinder("indirect", plugin, residual, opts)
    except RuntimeError as exc:
        raise InputError(f"`solver_options` rejected by CasADi's {plugin}: {casadi_reason(str(exc))}") from None


def casadi_reason(text: str) -> str:
    """The telling line of a CasADi exception text (which ends in hints and search paths)."""
    lib = re.search(r"libcasadi_(\w+?)_(\w+)\.so", text)
    if lib:
        return f"unknown {lib.group(1)} plugin {lib.group(2)!r} (not in this CasADi build)"
    for pattern in (r"Unknown option: [^\n]+", r"Illegal type for [^\n]+", r"[^\n]*\bfailed:[^\n]*\n[^\n]+"):
        hit = re.search(pattern, text)
        if hit:
            return " ".join(hit.group(0).split())
    lines = [ln.strip() for ln in text.strip().splitlines() if ln.strip()]
    return lines[0] if lines else "rejected"


# ---------------------------------------------------------------------- the order of the unknowns
#: Orderings of the unknowns and equations the rootfinder factorises: ``"natural"`` (interleaved per step,
#: banded), ``"amd"`` (one symmetric approximate-minimum-degree permutation of both), ``"auto"`` (``"amd"``
#: from `AMD_MIN_BLOCK` unknowns per step on, ``"natural"`` below).
ORDERINGS = ("auto", "amd", "natural")

#: Unknowns per step from which ``ordering="auto"`` permutes by AMD.  CasADi's ``csparse`` LU factorises
#: in the given order: the natural one fills the whole band of the interleaved unknowns, about
#: (3 n_step)² entries per step, which is nothing for the small models and 120 · nx² · N bytes for the
#: heat model (nx = 400, N = 400: beyond 8 GB); the AMD order fills a tenth of that there.  Below this
#: size the band is as small as any fill and the permutation only costs time (benchmarks/bench_heat.py).
AMD_MIN_BLOCK = 24


def uses_amd(ordering: str, n_block: int, solver: str, options: Mapping[str, Any]) -> bool:
    """Whether the rootfinder factorises the AMD-permuted system: ``ordering`` resolved for a step of `n_block`.

    Only ``newton`` with the ``csparse`` LU (the default) is permuted; the others order for fill
    themselves (``fast_newton``'s sparse QR, ``linear_solver`` ``qr`` or ``mumps``) or do not factorise
    the Jacobian as given (``kinsol``, ``ipopt``).
    """
    if solver != "newton" or options.get("linear_solver", "csparse") != "csparse":
        return False
    return ordering == "amd" or (ordering == "auto" and n_block >= AMD_MIN_BLOCK)


def fill_reducing_order(pattern: ca.Sparsity) -> np.ndarray:
    """The AMD permutation of the symmetric pattern of J + Jᵀ, J the square sparsity `pattern`.

    Applied to the unknowns and the equations alike it keeps the diagonal on the diagonal (the
    step's rows pair with its unknowns, see `ocpstab._step`), so the LU's pivots stay there.
    """
    return np.asarray((pattern + pattern.T).amd(), dtype=np.int64)
