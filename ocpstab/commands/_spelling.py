"""The command line's spelling of the API's messages: ``method='direct'`` reads ``--method direct`` there.

The library's errors name the Python arguments (`taus`, ``resume=True``), as a Python caller writes them;
`cli_spelling` rewrites those names into the options of the command line before the one line is printed,
so a message never teaches a spelling the command line does not take.
"""

from __future__ import annotations

import re

__all__ = ["cli_spelling"]

#: Python keyword spellings and the options that say the same on the command line.
_KEYWORDS = (
    (re.compile(r"\bmethods=\('(direct|indirect)',\)"), r"--method \1"),
    (re.compile(r"\bmethod='(direct|indirect)'"), r"--method \1"),
    (re.compile(r"\bmethod=\"(direct|indirect)\""), r"--method \1"),
    (re.compile(r"\bresume=True\b"), "--resume"),
    (re.compile(r"\bforce=True\b"), "--force"),
    (re.compile(r"\bordering='(auto|amd|natural)'"), r"--ordering \1"),
)

#: API argument names (as the messages quote them, in backquotes) and their command-line options.
_ARGUMENTS = {
    "taus": "--tau/--scheme",
    "methods": "--method",
    "method": "--method",
    "resume": "--resume",
    "force": "--force",
    "out": "--out",
    "jobs": "--jobs",
    "scheduler": "--scheduler",
    "overrides": "--set",
    "params": "--set",
    "scheme": "--scheme",
    "tau_costate": "--tau-costate",
    "costate": "--costate",
}

_QUOTED = re.compile(r"`([a-z_]+)`")
#: An API message may already name the option in brackets after the argument: ``resume=True (--resume)``,
#: ```taus` (--scheme)``; once translated, the option in brackets is the one meant.
_DOUBLED = re.compile(r"(--[a-z-]+(?: [a-z]+)?) \(\1\)")
_QUOTED_DOUBLED = re.compile(r"`--[a-z/-]+` \((--[a-z-]+)\)")


def cli_spelling(message: str) -> str:
    """`message` with the API's spellings of arguments replaced by the command line's options."""
    for pattern, replacement in _KEYWORDS:
        message = pattern.sub(replacement, message)
    message = _QUOTED.sub(lambda m: f"`{_ARGUMENTS.get(m.group(1), m.group(1))}`", message)
    message = _QUOTED_DOUBLED.sub(r"`\1`", message)
    return _DOUBLED.sub(r"\1", message)
