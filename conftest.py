"""Every code block of the documentation and the README, and every docstring example, runs in the test suite.

Sybil collects the Markdown pages (``docs/**/*.md``, ``README.md``) and the package's modules:

- a ``python`` block runs as written, the blocks of one page in one namespace, in order (as a reader types
  them); ``--8<-- "FILE"`` lines are the file's text, as on the built page (pymdownx.snippets);
- a ``bash`` or ``sh`` block runs in ``bash -euo pipefail`` and must exit 0; a ``console`` block runs its
  ``$ `` lines and must exit with the block's ``returncode="N"`` (0 unless the page says so);
- a docstring's ``>>>`` example is a doctest.

Each page runs in a fresh temporary folder that links the repository's top-level entries (``examples/``,
``benchmarks/``, …), so that the files a block writes land there and relative paths work.  A block that is only
illustrative says so in a ``<!-- skip: next "why" -->`` comment before it, and shows as skipped with that reason.
Blocks marked ``exec="on"`` are also run by markdown-exec when the site is built: their output on the page is
produced then.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from doctest import ELLIPSIS, NORMALIZE_WHITESPACE
from pathlib import Path

from sybil import Example, Lexeme, Sybil
from sybil.evaluators.python import PythonEvaluator
from sybil.parsers.abstract import AbstractCodeBlockParser
from sybil.parsers.markdown import SkipParser
from sybil.parsers.markdown.lexers import DirectiveInHTMLCommentLexer, FencedCodeBlockLexer
from sybil.parsers.rest import DocTestParser

ROOT = Path(__file__).resolve().parent
SNIPPET = re.compile(r'^[ \t]*--8<--[ \t]+"([^"]+)"[ \t]*$', re.M)
#: ``key="value"`` pairs of a fence's info string (markdown-exec's options).
OPTION = re.compile(r'(\w+)="([^"]*)"')


def fence_options(info: str) -> tuple[str, dict[str, str]]:
    """The language of a fence's info string and its ``key="value"`` options."""
    language, _, rest = info.strip().partition(" ")
    return language, dict(OPTION.findall(rest))


class FenceParser(AbstractCodeBlockParser):
    """Fenced blocks whose info string starts with one of `languages` (options such as ``exec="on"`` may follow)."""

    def __init__(self, languages: tuple[str, ...], evaluator) -> None:
        super().__init__(
            [
                FencedCodeBlockLexer(language=r".+", mapping={"language": "arguments", "source": "source"}),
                DirectiveInHTMLCommentLexer(directive=r"(invisible-)?code(-block)?", arguments=".+"),
            ],
            language="|".join(languages),
            evaluator=evaluator,
        )
        self.languages = languages

    def __call__(self, document):
        for region in self.lexers(document):
            language, _ = fence_options(region.lexemes["arguments"])
            if language in self.languages:
                region.parsed = region.lexemes["source"]
                region.evaluator = self._evaluator
                yield region


def with_snippets(source: str) -> str:
    return SNIPPET.sub(lambda m: (ROOT / m[1]).read_text(encoding="utf-8"), source)


_python = PythonEvaluator()


def evaluate_python(example: Example):
    source = example.parsed
    example.parsed = Lexeme(with_snippets(str(source)), source.offset, source.line_offset)
    try:
        return _python(example)
    finally:
        example.parsed = source


def _env() -> dict[str, str]:
    bindir = str(Path(sys.executable).parent)
    return {**os.environ, "PATH": bindir + os.pathsep + os.environ.get("PATH", ""), "MPLBACKEND": "Agg"}


def _run(command: str, cwd: str, expected: int, example: Example) -> None:
    proc = subprocess.run(
        ["bash", "-euo", "pipefail", "-c", command],
        cwd=cwd,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=600,
        stdin=subprocess.DEVNULL,
    )
    if proc.returncode != expected:
        raise AssertionError(
            f"{example.path}:{example.line}: `{command}` exited {proc.returncode} (expected {expected})\n"
            f"{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}"
        )


def console_commands(source: str) -> list[str]:
    """The commands of a console session: each ``$ `` line with its ``\\`` continuation lines."""
    commands, current = [], None
    for line in source.splitlines():
        if current is not None:
            current += "\n" + line
        elif line.startswith("$ "):
            current = line[2:]
        else:
            continue
        if not current.endswith("\\"):
            commands.append(current)
            current = None
    return commands


def evaluate_shell(example: Example):
    source = str(example.parsed)
    cwd = example.namespace["__workdir__"]
    language, options = fence_options(example.region.lexemes["arguments"])
    if language == "console":
        expected = int(options.get("returncode", "0"))
        for command in console_commands(source):
            _run(command, cwd, expected, example)
    else:
        _run(source, cwd, 0, example)


def setup(namespace: dict) -> None:
    """A fresh working folder for the page, with the repository's top-level entries linked into it."""
    work = tempfile.mkdtemp(prefix="ocpstab-docs-")
    for entry in ROOT.iterdir():
        if not entry.name.startswith("."):
            os.symlink(entry, os.path.join(work, entry.name))
    namespace["__workdir__"] = work
    namespace["__cwd__"] = os.getcwd()
    namespace["__name__"] = "__main__"  # a page's block is a reader's script
    os.chdir(work)


def teardown(namespace: dict) -> None:
    import matplotlib.pyplot as plt

    plt.close("all")
    os.chdir(namespace["__cwd__"])
    shutil.rmtree(namespace["__workdir__"], ignore_errors=True)


markdown = Sybil(
    parsers=[
        FenceParser(("python",), evaluate_python),
        FenceParser(("bash", "sh", "console"), evaluate_shell),
        SkipParser(),
    ],
    patterns=["README.md", "docs/*.md", "docs/**/*.md"],
    setup=setup,
    teardown=teardown,
    name="docs",
)

docstrings = Sybil(
    parsers=[DocTestParser(optionflags=ELLIPSIS | NORMALIZE_WHITESPACE)],
    patterns=["ocpstab/*.py", "ocpstab/**/*.py"],
    name="docstrings",
)

pytest_collect_file = (markdown + docstrings).pytest()
