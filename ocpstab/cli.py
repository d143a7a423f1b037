"""The ``ocpstab`` command line: an argparse layer over the public API.

Every command lives in :mod:`ocpstab.commands`.  Bad input ends with one line on
standard error and exit status 2, never a traceback; a solve that does not succeed
still writes its output and ends with status 1.  An unexpected exception (a bug) is
also one line and status 1, unless ``OCPSTAB_TRACEBACK=1`` is set.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from .errors import InputError, OcpstabError

__all__ = ["build_parser", "main"]


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are InputError (one line, exit 2)."""

    def error(self, message: str):  # type: ignore[override]
        raise InputError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    """The full parser with every sub-command registered."""
    from .commands import COMMANDS

    parser = _Parser(
        prog="ocpstab",
        description="Numerical stability of discretised optimal control problems (indirect and direct τ-schemes).",
    )
    from . import __version__

    parser.add_argument("--version", action="version", version=f"ocpstab {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for module in COMMANDS:
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        return int(args.run(args) or 0)
    except InputError as exc:
        print(f"ocpstab: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except OcpstabError as exc:
        print(f"ocpstab: {_one_line(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("ocpstab: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 1
    except Exception as exc:  # a bug, here or in a user's model: one line, the traceback on request
        if os.environ.get("OCPSTAB_TRACEBACK"):
            raise
        print(
            f"ocpstab: internal error: {type(exc).__name__}: {_one_line(exc)} "
            "(set OCPSTAB_TRACEBACK=1 to see the traceback, and please report it)",
            file=sys.stderr,
        )
        return 1


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
