"""Built-in models by name, and users' models loaded from ``path/to/file.py:NAME``."""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Callable
from pathlib import Path

from ..errors import ModelError
from ..problem import Problem
from .jellyfish import jellyfish, jellyfish_exact
from .pendulum import pendulum

__all__ = ["MODELS", "jellyfish", "jellyfish_exact", "load_model", "pendulum"]

#: Factories of the built-in models, by the name the command line uses.
MODELS: dict[str, Callable[[], Problem]] = {"jellyfish": jellyfish, "pendulum": pendulum}

_LOADED: dict[str, Problem] = {}


def load_model(spec: str | Problem) -> Problem:
    """Return the problem named by `spec`.

    Parameters
    ----------
    spec : str or Problem
        A built-in name (see :data:`MODELS`), or ``path/to/file.py:NAME`` where NAME
        in that file is a :class:`~ocpstab.Problem` or a function of no arguments
        returning one.  A Problem is returned as it is.

    Raises
    ------
    ModelError
        For an unknown name, a missing file, a file that fails to import, a missing
        NAME, or a NAME that is not a problem.
    """
    if isinstance(spec, Problem):
        return spec
    if not isinstance(spec, str) or not spec:
        raise ModelError(f"`model` must be a model name or 'file.py:NAME', got {spec!r}")
    if spec in _LOADED:
        return _LOADED[spec]
    if spec in MODELS:
        problem = MODELS[spec]()
    elif ":" in spec or spec.endswith(".py"):
        problem = _from_file(spec)
    else:
        raise ModelError(
            f"unknown model {spec!r}; built-in models: {', '.join(sorted(MODELS))}, or give path/to/file.py:NAME"
        )
    _LOADED[spec] = problem
    return problem


def _from_file(spec: str) -> Problem:
    path_text, sep, name = spec.rpartition(":")
    if not sep or not name or not path_text:
        raise ModelError(f"model file must be given as path/to/file.py:NAME, got {spec!r}")
    path = Path(path_text)
    if not path.is_file():
        raise ModelError(f"model file {str(path)!r} does not exist")
    module_name = f"ocpstab_user_model_{abs(hash(str(path.resolve())))}"
    try:
        loader_spec = importlib.util.spec_from_file_location(module_name, path)
        if loader_spec is None or loader_spec.loader is None:
            raise ModelError(f"model file {str(path)!r} cannot be imported as Python")
        module = importlib.util.module_from_spec(loader_spec)
        sys.modules[module_name] = module
        loader_spec.loader.exec_module(module)
    except SyntaxError as exc:
        raise ModelError(f"model file {str(path)!r} has a syntax error at line {exc.lineno}: {exc.msg}") from None
    except ModelError:
        raise
    except Exception as exc:  # the user's module raised while importing
        raise ModelError(f"model file {str(path)!r} raised {type(exc).__name__} on import: {exc}") from None
    if not hasattr(module, name):
        raise ModelError(f"model file {str(path)!r} has no attribute {name!r}")
    obj = getattr(module, name)
    if isinstance(obj, Problem):
        return obj
    if callable(obj):
        try:
            made = obj()
        except ModelError:
            raise
        except Exception as exc:
            raise ModelError(f"{name}() in {str(path)!r} raised {type(exc).__name__}: {exc}") from None
        if isinstance(made, Problem):
            return made
        raise ModelError(f"{name}() in {str(path)!r} must return an ocpstab.Problem, got {type(made).__name__}")
    raise ModelError(f"{name!r} in {str(path)!r} must be an ocpstab.Problem or a function returning one")
