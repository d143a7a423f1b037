"""The documentation builds with ``mkdocs build --strict`` (broken links, anchors and API pages fail it)."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
NEEDED = ("mkdocs", "material", "mkdocstrings", "mkdocstrings_handlers.python")


def _missing() -> list[str]:
    out = []
    for name in NEEDED:
        try:
            if importlib.util.find_spec(name) is None:
                out.append(name)
        except ModuleNotFoundError:
            out.append(name)
    return out


@pytest.mark.skipif(bool(_missing()), reason=f"documentation tools not installed: {_missing()}")
def test_mkdocs_build_strict(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NO_MKDOCS_2_WARNING": "1"}
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(tmp_path / "site")],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    api = (tmp_path / "site" / "api" / "indirect" / "index.html").read_text(encoding="utf-8")
    assert "solve_indirect" in api and "Returns" in api  # the API pages come from the docstrings
    guide = (tmp_path / "site" / "guide" / "own-models" / "index.html").read_text(encoding="utf-8")
    assert "every number below is a parameter a user may --set" in guide  # the example file itself


def test_every_page_is_in_the_nav():
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    pages = sorted(p.relative_to(ROOT / "docs").as_posix() for p in (ROOT / "docs").rglob("*.md"))
    assert pages and all(page in nav for page in pages), pages


def test_cli_reference_names_every_command_option_and_json_key():
    """docs/cli.md documents every registered command, each of its options, and every JSON key of a solve."""
    import argparse

    from ocpstab import MP, solve_indirect
    from ocpstab.cli import build_parser
    from ocpstab.commands.solve import result_payload
    from ocpstab.models import jellyfish

    text = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    missing = []
    for name, command in sub.choices.items():
        if f"## `ocpstab {name}`" not in text:
            missing.append(f"section for `ocpstab {name}`")
        for action in command._actions:
            for option in action.option_strings:
                if option.startswith("--") and option != "--help" and f"`{option}" not in text:
                    missing.append(f"{name} {option}")
    problem = jellyfish()
    payload = result_payload(solve_indirect(problem, 0.5, MP), problem)
    keys = set(payload) | {f"{k}" for k in payload["timing"]} | set(payload["stats"])
    missing += [f"JSON key {k}" for k in sorted(keys) if f"`{k}`" not in text]
    assert not missing, missing
