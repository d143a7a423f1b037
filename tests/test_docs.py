"""The documentation builds with ``mkdocs build --strict`` (broken links, anchors and API pages fail it).

The built site is checked as a reader gets it: it loads nothing from the network (MathJax is shipped
with it), every figure a page shows was drawn and is there, no TeX is left outside the math elements
MathJax typesets, and no Sphinx role leaks out of a docstring.  tests/test_docs_browser.py renders
pages in headless Chromium and checks the typesetting itself.
"""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
NEEDED = ("mkdocs", "material", "mkdocstrings", "mkdocstrings_handlers.python", "mathjax")

#: Text that MathJax would have typeset had it been inside a math element.
TEX_DELIMITERS = ("\\(", "\\)", "\\[", "\\]", "$$", "\\begin{")
#: A Sphinx role as it shows in a page rendered from a docstring: ":func:" before the code of the name.
SPHINX_ROLE = re.compile(r"(?<![\w.:]):(?:py:)?(?:func|mod|class|meth|data|attr|exc|obj|const):(?=`)")
#: Void elements: no end tag.
VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr"}
#: What a reader sees as code (and scripts, styles): not prose.
CODE = {"code", "pre", "kbd", "samp", "script", "style", "textarea"}


def _missing() -> list[str]:
    out = []
    for name in NEEDED:
        try:
            if importlib.util.find_spec(name) is None:
                out.append(name)
        except ModuleNotFoundError:
            out.append(name)
    return out


_SITE: dict[str, Path] = {}


def build_site(tmp_path_factory) -> Path:
    """The site of ``mkdocs build --strict``, built once per test session (skips without the tools)."""
    if _missing():
        pytest.skip(f"documentation tools not installed: {_missing()}")
    if "site" not in _SITE:
        site = tmp_path_factory.mktemp("docs") / "site"
        env = {**os.environ, "PYTHONPATH": str(ROOT), "NO_MKDOCS_2_WARNING": "1"}
        proc = subprocess.run(
            [sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(site)],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
            timeout=1200,  # it runs the pages' blocks, the notebook and the reproduction's quick stages
        )
        assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
        _SITE["site"] = site
    return _SITE["site"]


@pytest.fixture(scope="session")
def built_site(tmp_path_factory) -> Path:
    return build_site(tmp_path_factory)


def pages(site: Path) -> list[Path]:
    """Every page of the built site (not MathJax's or the theme's assets)."""
    return sorted(p for p in site.rglob("*.html") if "javascripts" not in p.relative_to(site).parts)


class PageText(HTMLParser):
    """The prose of a page: its text outside code, scripts, styles and the elements named by `skip`.

    A skipped code element stands in the text as `#k`, k indexing `codes` (its text), and a skipped
    math element as ⟨math⟩.  `skip` maps a tag to a class (an element of that tag with that class is skipped), or to
    None (every element of that tag is skipped).  Also collects the ``src`` of every ``img`` and the external
    resources (scripts, stylesheets, fonts, images) the page loads.
    """

    def __init__(self, skip: dict[str, str | None]) -> None:
        super().__init__(convert_charrefs=True)
        self.skip = skip
        self.stack: list[tuple[str, bool]] = []
        self.code: list[str] | None = None  # the text of the code element being skipped
        self.codes: list[str] = []
        self.parts: list[str] = []
        self.images: list[str] = []
        self.external: list[str] = []
        self.tags: dict[str, int] = {}

    def _skipped(self, tag: str, attrs: dict[str, str | None]) -> bool:
        if tag in CODE:
            return True
        if tag in self.skip:
            wanted = self.skip[tag]
            return wanted is None or wanted in (attrs.get("class") or "").split()
        return False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags[tag] = self.tags.get(tag, 0) + 1
        for name in (a.get("class") or "").split():
            self.tags[f".{name}"] = self.tags.get(f".{name}", 0) + 1
        if tag == "img" and a.get("src"):
            self.images.append(a["src"])
        url = a.get("src") if tag in ("script", "img", "iframe", "source") else None
        if tag == "link" and (a.get("rel") or "") != "canonical":
            url = a.get("href")
        if url and re.match(r"(?i)^(https?:)?//", url):
            self.external.append(f"<{tag}> {url}")
        if tag in VOID:
            return
        inside = bool(self.stack and self.stack[-1][1])
        skipped = not inside and self._skipped(tag, a)
        if skipped and tag in CODE:
            self.code = []
        elif skipped:
            self.parts.append("⟨math⟩")
        self.stack.append((tag, inside or skipped))

    def handle_endtag(self, tag):
        for i in range(len(self.stack) - 1, -1, -1):  # close up to the matching start tag
            if self.stack[i][0] == tag:
                outer = i == 0 or not self.stack[i - 1][1]
                if outer and self.stack[i][1] and self.code is not None:
                    if tag not in ("script", "style"):
                        self.parts.append(f"`#{len(self.codes)}`")
                        self.codes.append(" ".join("".join(self.code).split()))
                    self.code = None
                del self.stack[i:]
                return

    def handle_data(self, data):
        if not (self.stack and self.stack[-1][1]):
            self.parts.append(data)
        elif self.code is not None:
            self.code.append(data)

    @property
    def text(self) -> str:
        return "".join(self.parts)


def read_page(path: Path, skip: dict[str, str | None]) -> PageText:
    parser = PageText(skip)
    parser.feed(path.read_text(encoding="utf-8"))
    parser.close()
    return parser


#: In the built HTML the math is in arithmatex elements, which MathJax typesets (and nothing else).
STATIC_MATH = {"span": "arithmatex", "div": "arithmatex"}


def context(text: str, needle: str, width: int = 60) -> str:
    i = text.index(needle)
    return " ".join(text[max(0, i - width) : i + len(needle) + width].split())


def raw_tex(text: str) -> list[str]:
    """Each TeX delimiter in `text`, with its context."""
    return [context(text, d) for d in TEX_DELIMITERS if d in text]


def sphinx_roles(page: PageText) -> list[str]:
    """Each Sphinx role in the prose of `page`, with its context (the code put back)."""
    text = page.text
    found = []
    for m in SPHINX_ROLE.finditer(text):
        around = text[max(0, m.start() - 40) : m.end() + 60]
        found.append(" ".join(re.sub(r"`#(\d+)`", lambda c: f"`{page.codes[int(c[1])]}`", around).split()))
    return found


# ---------------------------------------------------------------------- the build
def test_mkdocs_build_strict(built_site):
    api = (built_site / "api" / "methods.indirect" / "index.html").read_text(encoding="utf-8")
    assert "solve_indirect" in api and "Returns" in api  # the API pages come from the docstrings
    guide = (built_site / "guide" / "own-models" / "index.html").read_text(encoding="utf-8")
    assert "every number below is a parameter a user may --set" in guide  # the example file itself


def test_the_site_loads_nothing_from_the_network(built_site):
    """MathJax, its fonts and every script and stylesheet are in the site: no CDN, no web fonts."""
    mathjax = built_site / "javascripts" / "mathjax"
    assert (mathjax / "tex-chtml.js").stat().st_size > 500_000
    assert any((mathjax / "output" / "chtml" / "fonts" / "woff-v2").glob("MathJax_Main-Regular.woff"))
    assert (mathjax / "input" / "tex" / "extensions" / "ams.js").is_file()  # loaded on demand
    assert (mathjax / "LICENSE").is_file()
    theory = (built_site / "theory" / "index.html").read_text(encoding="utf-8")
    assert re.search(r'<script src="\.\./javascripts/mathjax/tex-chtml\.js', theory), "MathJax not loaded"
    external = {p.relative_to(built_site).as_posix(): read_page(p, {}).external for p in pages(built_site)}
    assert not {k: v for k, v in external.items() if v}, external
    for css in built_site.rglob("*.css"):
        assert not re.search(r"(?i)(@import|url\()\s*['\"]?(https?:)?//", css.read_text(encoding="utf-8")), css


#: Page → the figures it must show (drawn by docs/hooks/figures.py).
FIGURES = {
    "reproduction": ["spectrum.png", "velocity.png", "phase.png", "pendulum.png"],
    "theory": ["eigenvalues.png", "zigzag.png"],
    "guide/sweeps": ["phase.png"],
    "guide/comparison": ["comparison.png"],
    "": ["first-solve.png"],
    "getting-started": ["first-solve.png"],
    "models/heat": ["heat_phase.png", "heat_ringing.png"],
    "models/pendulum": ["fig4_pendulum.png", "fig4_onset.png"],
    "guide/bounds": ["fig5_bounds.png"],
    "theory-rk": ["rk_phase.png"],
    "guide/examples": ["jellyfish_indirect.png", "tau_family.png", "user_model.png", "rk_orders.png"],
}


def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def test_every_figure_is_drawn_and_shown(built_site):
    for page, names in FIGURES.items():
        html = built_site / page / "index.html"
        shown = read_page(html, {}).images
        for name in names:
            src = next((s for s in shown if s.endswith(f"figures/{name}")), None)
            assert src is not None, f"{page} does not show {name}; it shows {shown}"
            target = (html.parent / src).resolve()
            width, height = _png_size(target)
            assert width >= 500 and height >= 250, (target, width, height)
    for html in pages(built_site):  # and no page shows an image that is not there
        for src in read_page(html, {}).images:
            if not re.match(r"(?i)^(https?:|data:)", src):
                assert (html.parent / src).resolve().is_file(), (html, src)


def test_no_raw_tex_outside_math_in_built_pages(built_site):
    """Every TeX delimiter is inside a math element (MathJax typesets those and only those)."""
    found = {}
    for html in pages(built_site):
        left = raw_tex(read_page(html, STATIC_MATH).text)
        if left:
            found[html.relative_to(built_site).as_posix()] = left
    assert not found, found
    theory = read_page(built_site / "theory" / "index.html", {})
    assert theory.tags.get(".arithmatex", 0) > 50  # the formulas are there, marked for MathJax


def test_no_sphinx_roles_in_built_pages(built_site):
    """Docstrings cross-reference with backticks or [name][ocpstab.module.name], never :func: and the like."""
    found = {}
    for html in pages(built_site):
        roles = sphinx_roles(read_page(html, STATIC_MATH))
        if roles:
            found[html.relative_to(built_site).as_posix()] = roles
    assert not found, "Sphinx roles left in the pages:\n" + "\n".join(
        f"{page}: {len(v)}: " + " | ".join(v) for page, v in found.items()
    )


def test_the_page_checks_see_what_they_look_for():
    """The parser finds raw TeX and roles in prose, and ignores them in math and code."""
    html = (
        '<p>a \\(x\\) b <span class="arithmatex">\\(y\\)</span> :func:<code>f</code>'
        "<code>:func:`g` \\(z\\)</code><br><img src='figures/a.png'></p><pre>\\[w\\]</pre>"
    )
    parser = PageText(STATIC_MATH)
    parser.feed(html)
    assert parser.text.count("\\(") == 1 and "y" not in parser.text and "w" not in parser.text
    assert raw_tex(parser.text) and len(sphinx_roles(parser)) == 1 and "`f`" in sphinx_roles(parser)[0]
    assert parser.images == ["figures/a.png"]


# ---------------------------------------------------------------------- the pages' content
def test_every_page_is_in_the_nav():
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    docs = ROOT / "docs"
    pages_ = sorted(p.relative_to(docs).as_posix() for p in docs.rglob("*.md") if "snippets" not in p.parts)
    assert pages_ and all(page in nav for page in pages_), pages_


def test_no_internal_or_stale_words_in_the_docs():
    """The pages speak of the project only: no planned features, no tracker or process words."""
    words = re.compile(r"(?i)\b(planned|issue \d+|issue|todo|fixme|uncomment)\b")
    hits = []
    for md in sorted((ROOT / "docs").rglob("*.md")):
        for n, line in enumerate(md.read_text(encoding="utf-8").splitlines(), 1):
            if words.search(line):
                hits.append(f"{md.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not hits, hits


def _python_blocks(markdown: str, heading: str) -> list[str]:
    section = markdown.split(f"\n## {heading}\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python[^\n]*\n(.*?)```", section, flags=re.S)


def test_the_closed_form_example_of_the_model_guide_runs_and_is_exact():
    """docs/guide/own-models.md: the integrator's `exact` is its solution (MP converges to it at order 2)."""
    guide = (ROOT / "docs" / "guide" / "own-models.md").read_text(encoding="utf-8")
    blocks = _python_blocks(guide, "A closed form (`exact`)")
    assert len(blocks) == 2
    namespace: dict = {}
    exec(compile(blocks[0], "own-models.md", "exec"), namespace)
    problem = namespace["integrator"]()
    assert [(p.name, p.description, p.positive) for p in problem.parameters] == [
        ("x0", "", False),  # (symbol, default)
        ("q", "weight of the state", False),  # (symbol, default, description)
        ("alpha", "control weight", True),  # (symbol, default, description, positive)
        ("T", "final time (horizon)", True),
    ]
    import ocpstab

    values = {"alpha": 1e-2, "x0": 2.0, "q": 3.0}
    errors = []
    for dt in (0.02, 0.01, 0.005):
        r = ocpstab.solve_indirect(problem, dt, ocpstab.MP, values)
        assert r.success, r.message
        ex_x = problem.exact(r.t, r.params)["x"]
        ex_u = problem.exact(r.t_u, r.params)["u"]
        ex_lam = problem.exact(r.t_lam, r.params)["lam"]
        assert ex_x.shape == r.x.shape and ex_u.shape == r.u.shape and ex_lam.shape == r.lam.shape
        errors.append([np.abs(r.x - ex_x).max(), np.abs(r.u - ex_u).max(), np.abs(r.lam - ex_lam).max()])
    errors = np.array(errors)
    orders = np.log2(errors[:-1] / errors[1:])
    assert np.all(orders[-1] > 1.8), orders  # second order: the closed form is the limit of the scheme
    assert errors[-1, 0] < 1e-3 * 2.0, errors
    # the closed form satisfies the Euler-Lagrange equations: x' = u, lam' = -q x, alpha u + lam = 0
    t = np.linspace(0.0, 2.0, 4001)
    ex = problem.exact(t, problem.values(values))
    x, u, lam = ex["x"][:, 0], ex["u"][:, 0], ex["lam"][:, 0]
    assert np.abs(np.gradient(x, t) - u)[5:-5].max() < 1e-3 * np.abs(u).max()
    assert np.abs(np.gradient(lam, t) + 3.0 * x)[5:-5].max() < 1e-3 * np.abs(x).max()
    assert np.abs(1e-2 * u + lam).max() < 1e-12 and abs(x[0] - 2.0) < 1e-12 and abs(lam[-1]) < 1e-12
    namespace["print"] = lambda *a, **k: None
    exec(compile(blocks[1], "own-models.md", "exec"), namespace)  # the usage block runs as printed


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


def test_the_main_entry_points_have_examples_that_the_suite_runs():
    """solve, compare, analyse, observed_onset, run_sweep, Problem.define and RKScheme show a runnable example.

    The root conftest.py collects every ``>>>`` example of the package's docstrings as a doctest (Sybil), so an
    example here is also a test; this checks that each main entry point keeps one.
    """
    import inspect

    import ocpstab
    from ocpstab.compare import compare
    from ocpstab.sweep import run_sweep

    entry_points = [
        ocpstab.solve,
        compare,
        ocpstab.analyse,
        ocpstab.observed_onset,
        run_sweep,
        ocpstab.Problem.define,
        ocpstab.RKScheme,
    ]
    missing = []
    for obj in entry_points:
        doc = inspect.getdoc(obj) or ""
        section = doc.split("Examples\n--------\n", 1)
        if len(section) < 2 or ">>> " not in section[1]:
            missing.append(obj.__qualname__)
    assert not missing, missing
