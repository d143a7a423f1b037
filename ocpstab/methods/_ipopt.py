"""Ipopt options: ocpstab's defaults, normalisation, and validation by Ipopt itself."""

from __future__ import annotations

import contextlib
import io
import json
from collections.abc import Mapping
from typing import Any

import casadi as ca
import numpy as np

from ..errors import InputError
from ._interrupt import watch_interrupts

__all__ = ["DEFAULT_IPOPT_OPTIONS", "WARM_START_OPTIONS", "validate_ipopt_options"]

#: Ipopt options ocpstab sets unless the caller overrides them: quiet, and a tight
#: tolerance (the solution is compared with the indirect one to 1e-8); control bounds held exactly
#: (Ipopt relaxes every bound by 1e-8 relative by default, which the bound check would see).
DEFAULT_IPOPT_OPTIONS: dict[str, Any] = {"print_level": 0, "sb": "yes", "tol": 1e-10, "bound_relax_factor": 0.0}

#: Options a warm start adds (used only when the guess carries multipliers).
WARM_START_OPTIONS: dict[str, Any] = {
    "warm_start_init_point": "yes",
    "warm_start_bound_push": 1e-9,
    "warm_start_mult_bound_push": 1e-9,
    "mu_init": 1e-9,
}

_VALIDATED: set[str] = set()


def _normalise_options(options: Mapping[str, Any] | None) -> dict[str, Any]:
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise InputError(f"`ipopt_options` must be a mapping of Ipopt option names to values, got {options!r}")
    out: dict[str, Any] = {}
    for key, value in options.items():
        if not isinstance(key, str) or not key:
            raise InputError(f"`ipopt_options` keys must be Ipopt option names, got {key!r}")
        name = key[len("ipopt.") :] if key.startswith("ipopt.") else key
        if isinstance(value, (np.floating, np.integer)):
            value = value.item()
        out[name] = value
    return out


def _probe(options: Mapping[str, Any]) -> str | None:
    """Try `options` on a one-variable NLP; return Ipopt's complaint, or None if accepted."""
    z = ca.SX.sym("z")
    buf = io.StringIO()
    with watch_interrupts(), contextlib.redirect_stdout(buf):  # a Ctrl-C here is not Ipopt's complaint
        try:
            S = ca.nlpsol(
                "probe",
                "ipopt",
                {"x": z, "f": (z - 1) ** 2, "g": z},
                {"ipopt": dict(options), "print_time": False, "error_on_fail": False},
            )
            S(x0=0, lbg=-10, ubg=10)
            status = str(S.stats().get("return_status", ""))
        except RuntimeError as exc:
            lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
            said = [ln.strip() for ln in buf.getvalue().splitlines() if ln.strip()]
            detail = said[0] if said else (lines[-1] if lines else "rejected")
            return detail.split(": ", 1)[-1] if "ipopt_interface.cpp" in detail else detail
    if status == "Invalid_Option":
        said = [ln.strip() for ln in buf.getvalue().splitlines() if ln.strip()]
        return said[0] if said else "Ipopt reported Invalid_Option"
    return None


def validate_ipopt_options(options: Mapping[str, Any] | None) -> dict[str, Any]:
    """The caller's Ipopt options merged over ocpstab's defaults, each checked with Ipopt.

    Parameters
    ----------
    options : mapping, optional
        Ipopt option names (with or without the ``ipopt.`` prefix) and values.

    Returns
    -------
    dict
        The merged options.

    Raises
    ------
    InputError
        Naming the first option Ipopt rejects (unknown name, wrong type, value out of
        range, or a setting Ipopt cannot honour such as an unavailable linear solver),
        whether CasADi reports it when the solver is made or Ipopt when it runs.
    """
    user = _normalise_options(options)
    merged = {**DEFAULT_IPOPT_OPTIONS, **user}
    key = json.dumps(merged, sort_keys=True, default=str)
    if key in _VALIDATED:
        return merged
    if _probe(merged) is not None:
        for name, value in user.items():
            complaint = _probe({**DEFAULT_IPOPT_OPTIONS, name: value})
            if complaint is not None:
                raise InputError(f"`ipopt_options`: Ipopt rejects option {name!r} = {value!r}: {complaint}")
        raise InputError(f"`ipopt_options`: Ipopt rejects the combination {user!r}: {_probe(merged)}")
    _VALIDATED.add(key)
    return merged
