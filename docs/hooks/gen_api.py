"""mkdocs-gen-files script: the API reference, complete by construction.

Run by the ``gen-files`` plugin at every build.  It writes, as virtual pages under ``api/``:

- ``api/index.md``: every name of ``ocpstab.__all__``, its kind, the module that defines it and the first
  line of its docstring; then every public module with the first line of its docstring;
- one page per public module (every module of the package whose dotted path has no part starting with ``_``,
  except the command-line layer ``ocpstab.commands`` and ``ocpstab.cli``, which docs/cli.md documents), with
  a mkdocstrings ``:::`` directive; a module that a hand-written page already documents with ``:::`` is linked
  to that page instead of being documented twice;
- ``api/SUMMARY.md``: the navigation of those pages (mkdocs-literate-nav);
- ``guide/tour.ipynb``: the notebook ``examples/tour.ipynb``, which mkdocs-jupyter executes and renders.

A module or a name added to the package appears in the reference without anything else to edit.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
from pathlib import Path

import mkdocs_gen_files

import ocpstab

DOCS = Path(__file__).resolve().parents[1]
#: Parts of the package documented elsewhere (the command line: docs/cli.md).
NOT_API = ("ocpstab.commands", "ocpstab.cli")


def public_modules() -> list[str]:
    names = ["ocpstab"]
    for info in pkgutil.walk_packages(ocpstab.__path__, "ocpstab."):
        parts = info.name.split(".")
        if any(p.startswith("_") for p in parts[1:]) or info.name.startswith(NOT_API):
            continue
        names.append(info.name)
    return sorted(names)


def documented_elsewhere() -> dict[str, str]:
    """Module → the hand-written page (relative to docs/) that documents it with a ``:::`` directive."""
    found: dict[str, str] = {}
    for md in sorted(DOCS.rglob("*.md")):
        rel = md.relative_to(DOCS).as_posix()
        if rel.startswith("api/"):
            continue
        for m in re.finditer(r"^::: (ocpstab[\w.]*)\s*$", md.read_text(encoding="utf-8"), flags=re.M):
            found.setdefault(m[1], rel)
    return found


def page_of(module: str) -> str:
    return "index.md" if module == "ocpstab" else module.removeprefix("ocpstab.") + ".md"


def summary(obj) -> str:
    doc = inspect.getdoc(obj) or ""
    first = doc.strip().split("\n\n", 1)[0]
    return " ".join(first.split()).replace("|", "\\|")


def kind(obj) -> str:
    if inspect.ismodule(obj):
        return "module"
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if callable(obj):
        return "function"
    return "constant"


def link(module: str, elsewhere: dict[str, str], anchor: str = "") -> str:
    target = f"../{elsewhere[module]}" if module in elsewhere else page_of(module)
    return f"[`{module}`]({target}{'#' + anchor if anchor else ''})"


def main() -> None:
    modules = public_modules()
    elsewhere = documented_elsewhere()
    lines = [
        "# API reference",
        "",
        "Generated from the package itself when the site is built: every name that `import ocpstab` gives",
        "(its `__all__`) and every public module, each documented from its docstrings (numpydoc; the paper's",
        "equation numbers are in the Notes sections).",
        "",
        "## The names of `ocpstab`",
        "",
        "| name | kind | defined in | what it is |",
        "|---|---|---|---|",
    ]
    for name in sorted(ocpstab.__all__, key=str.lower):
        obj = getattr(ocpstab, name)
        home = obj.__name__ if inspect.ismodule(obj) else getattr(obj, "__module__", None) or "ocpstab"
        if home not in modules or kind(obj) == "constant":  # documented where a public module exports it
            home = next((m for m in modules if m != "ocpstab" and name in getattr(_imp(m), "__all__", ())), home)
        where = link(home, elsewhere) if home in modules else f"`{home}`"
        what = summary(obj) if kind(obj) != "constant" else f"a `{type(obj).__name__}`: `{_short(obj)}`"
        lines.append(f"| `ocpstab.{name}` | {kind(obj)} | {where} | {what} |")
    lines += ["", "## Modules", "", "| module | what it holds |", "|---|---|"]
    for module in modules:
        lines.append(f"| {link(module, elsewhere)} | {summary(_imp(module))} |")
    with mkdocs_gen_files.open("api/index.md", "w") as f:
        f.write("\n".join(lines) + "\n")

    nav = ["* [Overview](index.md)"]
    for module in modules:
        if module == "ocpstab" or module in elsewhere:
            continue
        page = page_of(module)
        with mkdocs_gen_files.open(f"api/{page}", "w") as f:
            f.write(f"# {module}\n\n::: {module}\n{_options(module, modules)}")
        mkdocs_gen_files.set_edit_path(f"api/{page}", Path("..") / _source(module))
        nav.append(f"* [{module}]({page})")
    with mkdocs_gen_files.open("api/SUMMARY.md", "w") as f:
        f.write("\n".join(nav) + "\n")


def _options(module: str, modules: list[str]) -> str:
    """A package documents the names of its `__all__` that no public submodule documents (no object twice)."""
    mod = _imp(module)
    if not hasattr(mod, "__path__"):
        return ""
    own = []
    for name in getattr(mod, "__all__", ()):
        obj = getattr(mod, name)
        home = getattr(obj, "__name__", "") if inspect.ismodule(obj) else getattr(obj, "__module__", "")
        if inspect.ismodule(obj) or (home in modules and home != module):
            continue
        own.append(name)
    listed = ", ".join(f'"{n}"' for n in own)
    return f"    options:\n      members: [{listed}]\n" if own else "    options:\n      members: false\n"


def _short(obj) -> str:
    text = repr(obj) if not isinstance(obj, dict) else "{" + ", ".join(map(repr, obj)) + "}"
    return text if len(text) <= 80 else text[:77] + "..."


def _imp(module: str):
    return importlib.import_module(module)


def _source(module: str) -> str:
    path = Path(inspect.getfile(_imp(module))).resolve()
    return path.relative_to(DOCS.parent).as_posix()


main()

# The notebook of examples/ on its page (mkdocs-jupyter executes it when the site is built).
with mkdocs_gen_files.open("guide/tour.ipynb", "w") as f:
    f.write((DOCS.parent / "examples" / "tour.ipynb").read_text(encoding="utf-8"))
