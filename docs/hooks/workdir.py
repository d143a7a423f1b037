"""MkDocs hook: the pages' executed code blocks (markdown-exec) run in a scratch folder, as a reader's session would.

markdown-exec runs a page's ``exec="on"`` blocks while the page is rendered, in the build's working directory.
Before the pages are rendered this hook makes a fresh temporary folder that links the repository's top-level
entries (so that ``examples/models/…`` and the like resolve), changes into it, and puts the running Python's
``bin`` folder first on ``PATH`` (so that ``ocpstab`` in a console block is this environment's); after the build
it changes back and removes the folder.  What the blocks write (``result.json``, ``sweep-out/``, …) never lands
in the checkout.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from pathlib import Path

from mkdocs.config.defaults import MkDocsConfig

_STATE: dict[str, str] = {}


def on_pre_build(config: MkDocsConfig) -> None:
    root = Path(config.config_file_path).resolve().parent
    work = tempfile.mkdtemp(prefix="ocpstab-site-")
    for entry in root.iterdir():
        if not entry.name.startswith("."):
            os.symlink(entry, os.path.join(work, entry.name))
    _STATE.update(cwd=os.getcwd(), work=work, path=os.environ.get("PATH", ""))
    os.environ["PATH"] = str(Path(sys.executable).parent) + os.pathsep + _STATE["path"]
    os.environ.setdefault("MPLBACKEND", "Agg")
    os.chdir(work)


def on_post_build(config: MkDocsConfig) -> None:
    _restore()


def on_build_error(error: Exception) -> None:
    _restore()


def _restore() -> None:
    if "work" not in _STATE:
        return
    os.chdir(_STATE["cwd"])
    os.environ["PATH"] = _STATE["path"]
    shutil.rmtree(_STATE.pop("work"), ignore_errors=True)
