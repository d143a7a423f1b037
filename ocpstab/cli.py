"""The ``ocpstab`` command line: an argparse layer over the public API.

Every command lives in `ocpstab.commands`.  Bad input (and a computation that cannot
be made in floating point at the given numbers) ends with one line on standard error
and exit status 2, never a traceback, and writes nothing; a usage error reads
``ocpstab COMMAND: error: ...`` with a pointer to ``--help`` (and, for a mistyped command,
choice or option, "did you mean ...?").  Bare ``ocpstab`` prints the help when standard
output is a terminal (status 2).  A solve that does not succeed still writes its output and
ends with status 1.  When standard output is closed by its reader (a broken pipe, as in
``ocpstab models | head -2``) the command ends quietly with status 0.  A Ctrl-C (SIGINT), also one
that arrives while a solver iterates, is one line ``ocpstab: interrupted`` and status 130, and nothing
is written for the work it cut short.  An unexpected
exception (a bug) is one line and status 1, unless ``OCPSTAB_TRACEBACK=1`` is set.

Every command has ``-q``/``--quiet`` (added here to each command's parser): nothing but errors
is printed (what the command writes to standard output and standard error is discarded, and
no warning line is printed; the files asked for, ``--json -`` among them, are still written,
and the exit status tells the outcome).  A progress bar is drawn only on a terminal: when standard
error is not a tty, or with ``--quiet``, a command's ``--no-progress`` is set.  Every option's
help states its default (`HelpFormatter`).
"""

from __future__ import annotations

import argparse
import contextlib
import difflib
import io
import os
import re
import sys
import warnings
from collections.abc import Sequence

from ._io import OutputError
from .errors import InputError, OcpstabError

__all__ = ["build_parser", "main"]


class UsageError(InputError):
    """A command line argparse cannot parse; `prog` is the (sub-)command it belongs to."""

    def __init__(self, prog: str, message: str) -> None:
        super().__init__(message)
        self.prog = prog


class HelpFormatter(argparse.HelpFormatter):
    """States every option's default in its help: ``(required)``, ``(default: off)`` for a flag, or
    ``(default: VALUE)``, unless the help already says it (an option whose default is None must).
    An epilog of examples (`ocpstab.commands._examples`) keeps its lines as written."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        if text.startswith(EXAMPLES_HEADING):
            return "".join(indent + line for line in text.splitlines(keepends=True))
        return super()._fill_text(text, width, indent)

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if (
            not action.option_strings
            or action.help is argparse.SUPPRESS
            or "default" in text
            or "(required)" in text
            or isinstance(action, (argparse._HelpAction, argparse._VersionAction))
        ):
            return text
        if action.required:
            return f"{text} (required)"
        if isinstance(action, argparse._StoreTrueAction):
            return f"{text} (default: off)"
        if action.default is None or action.default == []:
            return text
        return f"{text} (default: %(default)s)"


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are UsageError (one line, exit 2) and whose help states defaults."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str):  # type: ignore[override]
        # an option with a short alias is named by its long name: "argument --json", not "argument -o/--json"
        message = _SHORT_ALIAS.sub(r"argument \1", message)
        choice = _INVALID_CHOICE.search(message)
        if choice:
            message += did_you_mean(choice.group(1), re.findall(r"'([^']*)'", choice.group(2)))
        raise UsageError(self.prog, message)


#: "argument -o/--json" in argparse's messages.
_SHORT_ALIAS = re.compile(r"argument -\w/(--[\w-]+)")
#: argparse's message for a value outside an argument's choices (a command name among them).
_INVALID_CHOICE = re.compile(r"invalid choice: '([^']*)' \(choose from (.*)\)")
#: The first line of an epilog of examples.
EXAMPLES_HEADING = "examples:"


def did_you_mean(word: str, choices: Sequence[str]) -> str:
    """``"; did you mean 'solve'?"`` for the choice closest to `word` (difflib), or "" when none is close."""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


QUIET_HELP = (
    "print nothing but errors: no summary line, warning, note or progress bar; the files asked for are "
    "still written and the exit status tells the outcome (default: off)"
)


def build_parser() -> argparse.ArgumentParser:
    """The full parser with every sub-command registered (and ``-q``/``--quiet`` added to each)."""
    from .commands import COMMANDS

    parser = _Parser(
        prog="ocpstab",
        description="Numerical stability of discretised optimal control problems (indirect and direct tau-schemes).",
    )
    from . import __version__

    parser.add_argument("--version", action="version", version=f"ocpstab {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for module in COMMANDS:
        module.register(sub)
    from .commands._examples import EXAMPLES, epilog

    parser.epilog = epilog("ocpstab")
    for name, command in sub.choices.items():
        if name in EXAMPLES:
            command.epilog = epilog(name)
    for command in sub.choices.values():
        taken = command._option_string_actions
        if "--quiet" not in taken:
            flags = ["--quiet"] if "-q" in taken else ["-q", "--quiet"]
            command.add_argument(*flags, action="store_true", help=QUIET_HELP)
    return parser


def _parse(argv: Sequence[str] | None) -> argparse.Namespace:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    command = getattr(args, "command", None)
    if extra:
        prog = f"{parser.prog} {command}" if command else parser.prog
        options = _subparser(parser, command)._option_string_actions if command else parser._option_string_actions
        unknown = next((e.split("=", 1)[0] for e in extra if e.startswith("--")), None)
        hint = did_you_mean(unknown, [o for o in options if o.startswith("--")]) if unknown else ""
        raise UsageError(prog, f"unrecognized arguments: {' '.join(extra)}{hint}")
    if command == "completion":
        args.parser = parser  # the script describes the whole command line
    return args


def _subparser(parser: argparse.ArgumentParser, command: str) -> argparse.ArgumentParser:
    """The parser of sub-command `command`."""
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[command]


class _Discard(io.TextIOBase):
    """A text stream that keeps nothing (what a command prints under ``--quiet``)."""

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        return len(text)


def _run(args: argparse.Namespace) -> int:
    if hasattr(args, "no_progress"):  # a progress bar only on a terminal, never with --quiet
        from .commands._common import show_progress

        args.no_progress = not show_progress(args)
    with contextlib.ExitStack() as stack:
        if getattr(args, "quiet", False):  # nothing but the errors main prints; the data of --json - still out
            stack.enter_context(contextlib.redirect_stderr(_Discard()))
            if getattr(args, "json", None) != "-":
                stack.enter_context(contextlib.redirect_stdout(_Discard()))
        try:
            return int(args.run(args) or 0)
        except SystemExit as exc:  # from a user's model function: not a way to leave the command line
            raise RuntimeError(f"a model function called sys.exit({exc.code!r})") from None


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    args: argparse.Namespace | None = None
    if not (sys.argv[1:] if argv is None else list(argv)) and _isatty(sys.stdout):
        build_parser().print_help()  # bare `ocpstab` on a terminal: the help (elsewhere the one usage line)
        return 2
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        try:
            args = _parse(argv)
            status = _run(args)
            sys.stdout.flush()  # a closed pipe shows here, not at exit
        except UsageError as exc:
            return _error(f"{exc.prog}: error: {_message(exc)}; see '{exc.prog} --help'", 2)
        except InputError as exc:
            return _error(f"ocpstab: error: {_message(exc)}", 2)
        except OutputError as exc:
            return _error(f"ocpstab: error: {_message(exc)}", 1)
        except OcpstabError as exc:
            return _error(f"ocpstab: error: {_message(exc)}", 1)
        except KeyboardInterrupt:
            return _error("ocpstab: interrupted", 130)
        except BrokenPipeError:  # the reader has gone (`ocpstab models | head -2`): end quietly, as `cat` does
            _silence_stdout()
            return 0
        except ArithmeticError as exc:  # overflow, division by zero: bad input when an input is extreme
            from .commands._common import extreme_input

            culprit = extreme_input(args) if args is not None else None
            if culprit is not None and not os.environ.get("OCPSTAB_TRACEBACK"):
                return _error(
                    f"ocpstab: error: the computation cannot be made in floating point at these inputs "
                    f"({type(exc).__name__}: {_one_line(exc)}); the most extreme is {culprit}: "
                    "give values of moderate size",
                    2,
                )
            return _internal(exc)
        except Exception as exc:  # a bug, here or in a user's model: one line, the traceback on request
            if _interrupted(exc):  # a Ctrl-C that CasADi turned into an error of its own
                return _error("ocpstab: interrupted", 130)
            return _internal(exc)
    seen = set()
    if getattr(args, "quiet", False):
        caught = []
    for w in caught:  # warnings of a computation that ran, one line each (a failed one's line is its error)
        line = f"ocpstab: warning: {w.category.__name__}: {_one_line(w.message)}"
        if line not in seen:
            seen.add(line)
            _error(line, 0)
    return status


def _interrupted(exc: BaseException) -> bool:
    from .methods._interrupt import is_interrupt

    return is_interrupt(exc)


def _isatty(stream) -> bool:
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty and isatty())
    except ValueError:  # a closed stream
        return False


def _internal(exc: Exception) -> int:
    if os.environ.get("OCPSTAB_TRACEBACK"):
        raise exc
    return _error(
        f"ocpstab: internal error: {type(exc).__name__}: {_one_line(exc)} "
        "(set OCPSTAB_TRACEBACK=1 to see the traceback, and please report it)",
        1,
    )


def _error(line: str, status: int) -> int:
    try:
        print(line, file=sys.stderr, flush=True)
    except BrokenPipeError:  # standard error closed too: the exit status must do
        _silence(sys.stderr)
    return status


def _silence_stdout() -> None:
    _silence(sys.stdout)


def _silence(stream) -> None:
    """Point `stream`'s descriptor at /dev/null, so that the flush at exit does not fail again.

    The recipe of the Python documentation for SIGPIPE.
    """
    try:
        fd = stream.fileno()
    except (AttributeError, OSError, ValueError):  # not a real file (captured output)
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


def _one_line(exc: BaseException | Warning | str) -> str:
    return " ".join(str(exc).split())


#: A prefix a message may already carry (from a model file, or a message passed on): never doubled.
_PREFIX = re.compile(r"^(?:ocpstab(?: [\w-]+)?: )?(?:error: )+", re.IGNORECASE)


def _message(exc: BaseException) -> str:
    """The one-line message of `exc` without a leading ``ocpstab: error:`` or ``error:`` of its own."""
    from .commands._spelling import cli_spelling

    text = _one_line(exc)
    stripped = _PREFIX.sub("", text)
    return cli_spelling(stripped or text)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
