"""Built-in models by name, and users' models loaded from ``path/to/file.py:NAME``."""

from __future__ import annotations

import contextlib
import dataclasses
import difflib
import importlib.util
import inspect
import sys
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

from ..errors import ModelError
from ..problem import Problem
from .classic import brachistochrone, double_integrator, min_time_double_integrator
from .heat import heat
from .jellyfish import jellyfish, jellyfish_exact
from .jellyfish_bounded import jellyfish_bounded
from .pendulum import pendulum, pendulum_bounded

__all__ = [
    "MODELS",
    "brachistochrone",
    "double_integrator",
    "heat",
    "jellyfish",
    "jellyfish_bounded",
    "jellyfish_exact",
    "load_model",
    "loaded_problem",
    "min_time_double_integrator",
    "model_options",
    "pendulum",
    "pendulum_bounded",
]

#: Factories of the built-in models, by the name the command line uses.  A factory's keyword
#: arguments with defaults are the model's options (``heat:nx=200,target=sine``).
MODELS: dict[str, Callable[..., Problem]] = {
    "jellyfish": jellyfish,
    "jellyfish-bounded": jellyfish_bounded,
    "pendulum": pendulum,
    "pendulum-bounded": pendulum_bounded,
    "heat": heat,
    "double-integrator": double_integrator,
    "min-time-double-integrator": min_time_double_integrator,
    "brachistochrone": brachistochrone,
}

# Loaded problems are cached so that repeated loads give the same object (the
# transcription caches are keyed on it).  Files are keyed on their resolved path,
# modification time and size, so an edited file is loaded afresh.
_LOADED: dict[object, Problem] = {}

_FORM = "path/to/file.py:NAME"
_OPTIONS_FORM = "NAME:KEY=VALUE[,KEY=VALUE...]"


def load_model(spec: str | Problem) -> Problem:
    """Return the problem named by `spec`.

    Parameters
    ----------
    spec : str or Problem
        A built-in name (see `MODELS`), optionally with options
        ``NAME:KEY=VALUE[,KEY=VALUE...]`` (e.g. ``heat:nx=200,target=sine``, see
        `model_options`), or ``path/to/file.py:NAME`` where NAME in that file is a
        `ocpstab.Problem` or a function of no arguments returning one.  A built-in name
        never contains '/' nor ends in ``.py``, so the two forms cannot be confused.  A
        Problem is returned as it is.

    Returns
    -------
    Problem
        The same object for repeated calls with the same name, or with the same
        unchanged file.

    Raises
    ------
    ModelError
        For an unknown name, an unknown option or an option value of the wrong type or
        out of range (the message names the option), a missing file, a file that fails to import (syntax
        error or exception), a missing NAME, or a NAME that is not a problem.  The
        message names the file and NAME.

    Notes
    -----
    The file is imported as a module of its own with its folder on ``sys.path``
    during the import, so it may import helper modules that sit beside it.
    """
    if isinstance(spec, Problem):
        return spec
    if not isinstance(spec, str) or not spec.strip():
        raise ModelError(f"`model` must be a built-in model name or '{_FORM}', got {spec!r}")
    head, sep, rest = spec.partition(":")
    if head in MODELS:
        return _builtin(head, _parse_options(head, rest) if sep else {})
    if ":" in spec or spec.endswith(".py"):
        return _from_file(spec)
    raise ModelError(f"unknown model {spec!r}; built-in models: {', '.join(MODELS)}, or give {_FORM}"
                     f"{_did_you_mean(head, MODELS)}")  # fmt: skip


def loaded_problem(name: str) -> Problem | None:
    """The problem whose `Problem.name` (or `Problem.source`) is `name`, found without running a user's code.

    A built-in model by its name (``heat:nx=50``, as a result records it), or the one model loaded
    from a file in this process under that name or source; None otherwise (an unknown name, a name two loaded
    files share, a file not loaded here: a file named in a result read from JSON is never imported).
    """
    if not isinstance(name, str) or not name:
        return None
    head, sep, rest = name.partition(":")
    if head in MODELS:
        try:
            problem = _builtin(head, _parse_options(head, rest) if sep else {})
        except ModelError:
            return None
        return problem if problem.name == name else None
    found = {id(p): p for key, p in _LOADED.items() if isinstance(key, tuple) and name in (p.name, p.source)}
    return next(iter(found.values())) if len(found) == 1 else None


def _did_you_mean(word: str, choices: Iterable[str]) -> str:
    """``"; did you mean 'jellyfish'?"`` for the name closest to `word` (difflib), or ""."""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def model_options(name: str) -> dict[str, Any]:
    """The options of the built-in model `name` and their defaults (its factory's keyword arguments).

    Raises
    ------
    ModelError
        For a name that is not a built-in model.
    """
    if name not in MODELS:
        raise ModelError(f"unknown model {name!r}; built-in models: {', '.join(MODELS)}{_did_you_mean(name, MODELS)}")
    return {
        p.name: p.default
        for p in inspect.signature(MODELS[name]).parameters.values()
        if p.default is not inspect.Parameter.empty
    }


def _parse_options(name: str, text: str) -> dict[str, Any]:
    """``KEY=VALUE,...`` of a built-in model, each converted to the type of the option's default."""
    declared = model_options(name)
    if not declared:
        raise ModelError(f"model {name!r} takes no options, got {name}:{text}")
    if not text.strip():
        raise ModelError(f"model spec '{name}:' must give options as {_OPTIONS_FORM}")
    out: dict[str, Any] = {}
    for item in text.split(","):
        key, eq, value = (part.strip() for part in item.partition("="))
        if not eq or not key or not value:
            raise ModelError(f"option {item.strip()!r} of model {name!r} must be KEY=VALUE ({_OPTIONS_FORM})")
        if key not in declared:
            hint = ""
            if key in MODELS[name]().parameter_names:
                hint = (
                    f"; `{key}` is a parameter of the model, not an option of its spec: give its value as "
                    f"--set {key}={value} on the command line (params={{'{key}': {value}}} in Python)"
                )
            raise ModelError(
                f"unknown option `{key}` of model {name!r}; its options: {', '.join(declared)}"
                f"{hint or _did_you_mean(key, declared)}"
            )
        if key in out:
            raise ModelError(f"option `{key}` of model {name!r} is given twice")
        out[key] = _convert(name, key, value, declared[key])
    return out


def _convert(name: str, key: str, text: str, default: Any) -> Any:
    kind = type(default)
    if kind is bool:
        if text.lower() not in ("true", "false"):
            raise ModelError(f"option `{key}` of model {name!r} must be true or false, got {text!r}")
        return text.lower() == "true"
    try:
        if kind is int:
            return int(text)
        if kind is float:
            return float(text)
    except ValueError:
        what = "an integer" if kind is int else "a number"
        raise ModelError(f"option `{key}` of model {name!r} must be {what}, got {text!r}") from None
    return text


def _builtin(name: str, options: dict[str, Any]) -> Problem:
    """The built-in model with its options; ``source`` is the canonical spec (defaults left out)."""
    declared = model_options(name)
    given = {k: v for k, v in options.items() if v != declared[k]}
    canonical = name + (":" + ",".join(f"{k}={given[k]}" for k in declared if k in given) if given else "")
    if canonical not in _LOADED:
        _LOADED[canonical] = dataclasses.replace(MODELS[name](**given), source=canonical)
    return _LOADED[canonical]


@contextlib.contextmanager
def _folder_on_path(folder: Path) -> Iterator[None]:
    entry = str(folder)
    sys.path.insert(0, entry)
    try:
        yield
    finally:
        with contextlib.suppress(ValueError):
            sys.path.remove(entry)


def _from_file(spec: str) -> Problem:
    path_text, sep, name = spec.rpartition(":")
    if not sep:
        raise ModelError(
            f"model file must be given as {_FORM} (NAME: the problem or the function making it), got {spec!r}"
        )
    if not path_text or not name.strip():
        raise ModelError(
            f"model file must be given as {_FORM}, got {spec!r}: the {'path' if not path_text else 'NAME'} is empty"
        )
    name = name.strip()
    if not name.isidentifier():
        raise ModelError(f"NAME in model {spec!r} must be a Python identifier, got {name!r}")
    path = Path(path_text).expanduser()
    where = f"model file {str(path)!r}"
    if not path.exists():
        raise ModelError(f"{where} does not exist")
    if not path.is_file():
        raise ModelError(f"{where} is not a file")
    resolved = path.resolve()
    stat = resolved.stat()
    key = (str(resolved), stat.st_mtime_ns, stat.st_size, name)
    if key in _LOADED:
        return _LOADED[key]
    module_name = f"ocpstab_user_model_{abs(hash(key[:3]))}"
    loader_spec = importlib.util.spec_from_file_location(module_name, resolved)
    if loader_spec is None or loader_spec.loader is None:
        raise ModelError(f"{where} cannot be imported as Python (is it a .py file?)")
    module = importlib.util.module_from_spec(loader_spec)
    sys.modules[module_name] = module
    try:
        with _folder_on_path(resolved.parent):
            loader_spec.loader.exec_module(module)
    except SyntaxError as exc:
        sys.modules.pop(module_name, None)
        raise ModelError(f"{where} has a syntax error at line {exc.lineno}: {exc.msg}") from None
    except (Exception, SystemExit) as exc:  # the user's module raised while importing
        sys.modules.pop(module_name, None)
        raise ModelError(f"{where} raised {type(exc).__name__} on import: {exc}") from None
    if not hasattr(module, name):
        found = sorted(
            k
            for k, v in vars(module).items()
            if not k.startswith("_") and (isinstance(v, Problem) or inspect.isfunction(v))
        )
        hint = f"; it defines {', '.join(found)}" if found else ""
        raise ModelError(f"{where} has no attribute {name!r}{hint}")
    problem = dataclasses.replace(_as_problem(getattr(module, name), name, where), source=f"{resolved}:{name}")
    _LOADED[key] = problem
    return problem


def _describe(obj: object) -> str:
    kind = type(obj)
    return kind.__name__ if kind.__module__ == "builtins" else f"{kind.__module__}.{kind.__qualname__}"


def _as_problem(obj: object, name: str, where: str) -> Problem:
    if isinstance(obj, Problem):
        return obj
    if not callable(obj):
        raise ModelError(
            f"{name!r} in {where} must be an ocpstab.Problem or a function returning one, got {_describe(obj)}"
        )
    try:
        inspect.signature(obj).bind()
    except TypeError:
        raise ModelError(f"{name}() in {where} must be callable without arguments") from None
    except ValueError:  # no signature available (a builtin): just call it
        pass
    try:
        made = obj()
    except ModelError as exc:
        raise ModelError(f"{name}() in {where}: {exc}") from None
    except (Exception, SystemExit) as exc:
        raise ModelError(f"{name}() in {where} raised {type(exc).__name__}: {exc}") from None
    if isinstance(made, Problem):
        return made
    hint = ""
    if type(made).__name__ == "Problem":
        hint = " (a Problem of another ocpstab installation: import ocpstab from the same environment)"
    raise ModelError(f"{name}() in {where} must return an ocpstab.Problem, got {_describe(made)}{hint}")
