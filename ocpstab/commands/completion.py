"""``ocpstab completion``: a shell completion script for the command line, written by shtab."""

from __future__ import annotations

import argparse

from ..errors import OcpstabError

#: The shells shtab writes scripts for.
SHELLS = ("bash", "zsh", "tcsh")


class CompletionUnavailable(OcpstabError, RuntimeError):
    """shtab, which writes the completion scripts, is not installed."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "completion",
        help="print a shell completion script (bash, zsh or tcsh)",
        description="Print a tab-completion script for the commands, options and choices of ocpstab, written by "
        "shtab from this command line's own parser (install it with the extra: pip install 'ocpstab[completion]'). "
        "Load it in the running shell with eval, or save it where the shell reads completions.",
    )
    p.add_argument("shell", metavar="SHELL", choices=SHELLS, help=f"the shell: {', '.join(SHELLS)} (required)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    try:
        import shtab
    except ImportError:
        raise CompletionUnavailable(
            "shell completion is written by shtab, which is not installed: pip install 'ocpstab[completion]'"
        ) from None
    print(shtab.complete(args.parser, shell=args.shell), end="")  # the full parser, set by ocpstab.cli
    return 0
