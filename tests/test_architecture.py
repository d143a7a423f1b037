"""The package's architecture, read from its source: the layers, no cycles, where matplotlib and models may go.

The import graph is built with `ast` from every module of ``ocpstab/``: every ``import`` and ``from … import``
anywhere in a module (at the top, in a function, under ``if TYPE_CHECKING``), relative imports resolved, each
resolved to the ocpstab modules it loads.  Importing ``ocpstab.a.b`` also runs ``ocpstab/a/__init__.py``, so that
package counts as imported too (except by its own modules, and except the top package ``ocpstab``, which every
import runs).  The layer table is the one of docs/architecture.md ("The layers").
"""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "ocpstab"

#: The only imports allowed to point up: the notebook conveniences `Result.plot` and `Comparison.plot`
#: import the plotting module inside the method (plotting itself stays in ocpstab.plots).
#: `ocpstab._named` (the problem a result or sweep names, for those plots) imports the registry the same way,
#: and `Sweep.plot` imports the plotting module as `Result.plot` does.
UPWARD_ALLOWED = {
    ("ocpstab.result", "ocpstab.plots"),
    ("ocpstab.compare", "ocpstab.plots"),
    ("ocpstab._named", "ocpstab.models"),
    ("ocpstab.sweep._views", "ocpstab.plots"),
}

#: Module prefix → layer; an import may point only to the same layer or a lower one.  The longest prefix wins.
LAYERS: dict[str, float] = {
    "ocpstab.errors": 0,
    "ocpstab.scheme": 0,
    "ocpstab.problem": 0,
    "ocpstab.result": 0,
    "ocpstab._io": 0,  # writing files atomically (imports errors and _format)
    "ocpstab._format": 0,
    "ocpstab._values": 0,  # comparing two results' values (Result.__eq__, Result.allclose)
    "ocpstab._jsontext": 0,  # JSON given as text or a file name
    "ocpstab._named": 0,  # the problem a result names (imports the registry inside its function)
    "ocpstab._memo": 0,  # the one memo of builds per problem  # number formatting, summaries, JSON conversion
    "ocpstab.tableau": 0,  # Runge–Kutta tableaux and their theory (data)
    "ocpstab._step": 1,
    "ocpstab.models": 1,
    "ocpstab.linear": 2,
    "ocpstab.methods": 3,
    "ocpstab.pipeline": 4,
    "ocpstab.closed_form": 4,  # the comparison with a model's closed form, attached by the pipeline
    "ocpstab.indirect": 4,
    "ocpstab.direct": 4,
    "ocpstab.stability": 5,
    "ocpstab.kkt": 5,  # the direct KKT recurrence, read off a built transcription
    "ocpstab.oscillation": 5,
    "ocpstab.onset": 5,
    "ocpstab._zigzag": 5,  # the oscillation index (shared by oscillation and onset)
    "ocpstab._define": 0,  # the parts of Problem.define checked one by one
    "ocpstab._parameters": 0,  # the parameters of Problem.define, the quadratic cost, the step check
    "ocpstab._endpoints": 0,  # the endpoint conditions: checked, read back, reported
    "ocpstab.compare": 5,
    "ocpstab.sweep": 5,
    "ocpstab": 5.5,  # ocpstab/__init__.py: the public API, re-exported from any layer below 6
    "ocpstab.plots": 6,
    "ocpstab.paper": 7,
    "ocpstab.commands": 8,
    "ocpstab.cli": 8,
    "ocpstab.__main__": 8,
}

#: The only modules that may import matplotlib (prefixes).
MATPLOTLIB_ALLOWED = ("ocpstab.plots", "ocpstab.paper", "ocpstab.commands")
#: The only modules that may import the command line (prefixes).
COMMAND_LINE = ("ocpstab.commands", "ocpstab.cli", "ocpstab.__main__")
#: The analysis layers, which take problems as arguments and never look models up by name.
ANALYSIS_LAYERS = (2, 3, 4, 5, 6)
#: The longest a module may be.
MAX_LINES = 500


# ---------------------------------------------------------------------- the graph
def module_names(package: Path, name: str = "ocpstab") -> dict[str, Path]:
    """Dotted name → file of every module of the package rooted at `package`."""
    out = {}
    for path in sorted(package.rglob("*.py")):
        parts = [name, *path.relative_to(package).with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def is_package(path: Path) -> bool:
    return path.name == "__init__.py"


def _existing(name: str, modules: dict[str, Path]) -> str | None:
    """The longest prefix of the dotted `name` that is a module of the package."""
    parts = name.split(".")
    while parts:
        candidate = ".".join(parts)
        if candidate in modules:
            return candidate
        parts.pop()
    return None


def imports_of(module: str, path: Path, modules: dict[str, Path], top: str = "ocpstab") -> tuple[set[str], set[str]]:
    """The package modules `module` imports, and the outside top-level packages it imports.

    Returns
    -------
    (internal, external)
        `internal`: dotted names of package modules (implicit parent packages included, see the module
        docstring); `external`: first components of the other imported modules.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = module if is_package(path) else module.rpartition(".")[0]
    targets: set[str] = set()
    external: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == top or alias.name.startswith(top + "."):
                    targets.add(alias.name)
                else:
                    external.add(alias.name.split(".")[0])
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                if node.level > 1:
                    base = base[: -(node.level - 1)]
                assert base, f"{path}: relative import beyond the top package"
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            if not (source == top or source.startswith(top + ".")):
                external.add(source.split(".")[0])
                continue
            for alias in node.names:
                sub = f"{source}.{alias.name}"
                targets.add(sub if sub in modules else source)
    internal: set[str] = set()
    for target in targets:
        resolved = _existing(target, modules)
        assert resolved is not None, f"{module} imports {target}, which is not a module of {top}"
        internal.add(resolved)
        parts = resolved.split(".")
        for k in range(2, len(parts)):  # the packages whose __init__ the import runs
            parent = ".".join(parts[:k])
            if not (module == parent or module.startswith(parent + ".")):
                internal.add(parent)
    internal.discard(module)
    return internal, external


def import_graph(package: Path = PACKAGE, top: str = "ocpstab") -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    """(module → package modules it imports, module → outside packages it imports) for the whole package."""
    modules = module_names(package, top)
    graph, external = {}, {}
    for name, path in modules.items():
        graph[name], external[name] = imports_of(name, path, modules, top)
    return graph, external


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return sorted(found)


def layer_of(module: str) -> float | None:
    """The layer of `module` by the longest matching prefix of LAYERS; None if no prefix matches."""
    best = None
    for prefix in LAYERS:
        if (module == prefix or module.startswith(prefix + ".")) and (best is None or len(prefix) > len(best)):
            best = prefix
    if best == "ocpstab" and module != "ocpstab":
        return None  # a module the table does not place (only the package's __init__ is layer 5.5)
    return None if best is None else LAYERS[best]


def _under(module: str, prefixes: tuple[str, ...]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in prefixes)


@pytest.fixture(scope="module")
def graph():
    return import_graph()


# ---------------------------------------------------------------------- the graph builder itself
def test_the_graph_builder_resolves_every_form_of_import(tmp_path):
    """On a small package written here: absolute, relative (levels 1 and 2), `from . import sub`,
    function-level and TYPE_CHECKING imports, a name imported from a module, and implicit parent packages."""
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    files = {
        "__init__.py": "from . import a as a\nfrom .b import thing as thing\n",
        "a.py": "import os\nimport pkg.b\n",
        "b.py": "thing = 1\ndef f():\n    from .sub import deep\n    import numpy.linalg\n",
        "c.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg.sub.deep import x\n",
        "sub/__init__.py": "",
        "sub/deep.py": "from .. import a\nfrom ..b import thing\nfrom . import other\nx = 1\n",
        "sub/other.py": "from pkg import thing\n",
    }
    for name, text in files.items():
        (pkg / name).write_text(text)
    g, ext = import_graph(pkg, "pkg")
    assert g == {
        "pkg": {"pkg.a", "pkg.b"},
        "pkg.a": {"pkg.b"},
        "pkg.b": {"pkg.sub.deep", "pkg.sub"},
        "pkg.c": {"pkg.sub.deep", "pkg.sub"},
        "pkg.sub": set(),
        "pkg.sub.deep": {"pkg.a", "pkg.b", "pkg.sub.other"},
        "pkg.sub.other": {"pkg"},
    }
    assert ext["pkg.a"] == {"os"} and ext["pkg.b"] == {"numpy"} and ext["pkg.c"] == {"typing"}
    # b's function-level import closes the cycle a -> b -> sub.deep -> a (and sub.deep -> sub.other -> pkg -> a)
    assert cycles(g) == [["pkg", "pkg.a", "pkg.b", "pkg.sub.deep", "pkg.sub.other"]]
    assert cycles({**g, "pkg.b": set()}) == []
    assert cycles({"x": {"y"}, "y": {"x"}, "z": {"x"}}) == [["x", "y"]]


def test_the_graph_of_ocpstab_has_its_known_arrows(graph):
    """A few arrows the source is known to have, so that an empty or wrong graph cannot pass the checks below."""
    g, external = graph
    assert len(g) >= 30
    assert {"ocpstab._step", "ocpstab.methods._cache", "ocpstab.methods"} <= g["ocpstab.pipeline"]
    assert {"ocpstab._step", "ocpstab.problem"} <= g["ocpstab.methods.indirect"]
    assert "ocpstab.compare" in g["ocpstab"]  # `from . import compare`
    assert "casadi" in external["ocpstab._step._tau"] and "casadi" in external["ocpstab._step._rk"]


# ---------------------------------------------------------------------- the rules
def test_every_module_has_a_layer(graph):
    g, _ = graph
    missing = sorted(m for m in g if layer_of(m) is None)
    assert not missing, f"modules the layer table does not place: {missing}"


def test_no_import_cycles(graph):
    g, _ = graph
    g = {m: {t for t in ts if (m, t) not in UPWARD_ALLOWED} for m, ts in g.items()}
    found = cycles(g)
    assert not found, "import cycles (function-level imports included):\n" + "\n".join(" <-> ".join(c) for c in found)


def test_imports_point_down_the_layers(graph):
    g, _ = graph
    up = [
        f"{m} (layer {layer_of(m):g}) imports {t} (layer {layer_of(t):g})"
        for m in sorted(g)
        for t in sorted(g[m])
        if layer_of(m) is not None
        and layer_of(t) is not None
        and layer_of(t) > layer_of(m)
        and (m, t) not in UPWARD_ALLOWED
    ]
    assert not up, "imports that go up the layers:\n" + "\n".join(up)


def test_the_allowed_upward_imports_are_inside_functions():
    """`Result.plot` and `Comparison.plot` import plots at call time: importing the module never loads matplotlib."""
    for module, target in UPWARD_ALLOWED:
        path = PACKAGE / (module.split(".", 1)[1].replace(".", "/") + ".py")
        tree = ast.parse(path.read_text(encoding="utf-8"))
        top = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
        for node in top:
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            assert not any(target.rsplit(".", 1)[1] in n for n in names), f"{module} imports {target} at the top"


def test_models_import_the_problem_layer_only(graph):
    g, _ = graph
    bad = [
        f"{m} imports {t}"
        for m in sorted(g)
        if _under(m, ("ocpstab.models",))
        for t in sorted(g[m])
        if not _under(t, ("ocpstab.models", "ocpstab.problem", "ocpstab.errors"))
    ]
    assert not bad, "models may import only ocpstab.problem (and its errors):\n" + "\n".join(bad)


def test_no_analysis_module_looks_models_up(graph):
    g, _ = graph
    bad = [
        f"{m} (layer {layer_of(m):g}) imports {t}"
        for m in sorted(g)
        if layer_of(m) in ANALYSIS_LAYERS
        for t in sorted(g[m])
        if _under(t, ("ocpstab.models",))
    ]
    assert not bad, "analysis modules (layers 2-6) take problems as arguments:\n" + "\n".join(bad)


def test_matplotlib_only_in_plots_paper_and_commands(graph):
    _, external = graph
    bad = sorted(m for m, ext in external.items() if "matplotlib" in ext and not _under(m, MATPLOTLIB_ALLOWED))
    assert not bad, f"modules importing matplotlib outside plots, paper/ and commands/: {bad}"


def test_only_the_command_line_imports_the_command_line(graph):
    g, _ = graph
    bad = [
        f"{m} imports {t}"
        for m in sorted(g)
        if not _under(m, COMMAND_LINE)
        for t in sorted(g[m])
        if _under(t, ("ocpstab.commands", "ocpstab.cli"))
    ]
    assert not bad, "only cli, __main__ and commands/ may import commands/ or cli:\n" + "\n".join(bad)


#: Run in a fresh interpreter: importing a submodule later would set the attribute and hide the clash.
_HIDDEN = """
import importlib, json, pkgutil, sys
package = importlib.import_module(sys.argv[1])
attrs = dict(vars(package))
bad = []
for info in pkgutil.iter_modules(package.__path__):
    if info.name in attrs:
        module = importlib.import_module(sys.argv[1] + '.' + info.name)
        if attrs[info.name] is not module:
            bad.append(f'{sys.argv[1]}.{info.name} is {attrs[info.name]!r}, not the submodule')
print(json.dumps(bad))
"""


def hidden_submodules(package: str, path: Path) -> list[str]:
    """Attributes of the imported `package` (found on `path`) named like a submodule but not that submodule."""
    proc = subprocess.run(
        [sys.executable, "-c", _HIDDEN, package],
        cwd=path,
        env={**os.environ, "PYTHONPATH": str(path), "MPLBACKEND": "Agg"},
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_the_hiding_check_finds_a_hidden_submodule(tmp_path):
    pkg = tmp_path / "hiding"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("from . import kept as kept\nfrom .solve import solve as solve\n")
    (pkg / "kept.py").write_text("x = 1\n")
    (pkg / "solve.py").write_text("def solve():\n    return 1\n")
    (pkg / "unused.py").write_text("")
    bad = hidden_submodules("hiding", tmp_path)
    assert len(bad) == 1 and bad[0].startswith("hiding.solve is <function solve")


def test_package_attributes_do_not_hide_submodules():
    """`ocpstab.<name>` is the submodule ocpstab/<name> wherever that submodule exists."""
    bad = hidden_submodules("ocpstab", ROOT)
    assert not bad, "package attributes hiding a submodule:\n" + "\n".join(bad)


def test_modules_are_at_most_500_lines():
    long = {
        name: n
        for name, path in module_names(PACKAGE).items()
        if (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_LINES
    }
    assert not long, f"modules over {MAX_LINES} lines: {dict(sorted(long.items()))}"
