"""The problem a result or a sweep names, for the plots drawn without one: found without running a user's code."""

from __future__ import annotations

from typing import Any


def named_problem(name: str) -> Any:
    """The problem named `name` (a result's `model`, a sweep's spec): a built-in model, or a model file
    already loaded in this process (`ocpstab.models.loaded_problem`); None when there is none.

    A file named in a result read from JSON is never imported: plotting runs no code it names.
    """
    from . import models  # inside: the registry sits a layer above (the notebook conveniences only)

    return models.loaded_problem(name)


def problem_of(result: Any) -> Any:
    """`named_problem` of `result.model` when its shape fits the result's, else None."""
    problem = named_problem(result.model)
    if problem is None or (problem.nx, problem.nu) != (result.x.shape[1], result.u.shape[1]):
        return None
    return problem
