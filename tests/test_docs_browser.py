"""The built documentation typesets its formulas in a real browser with the network off.

Headless Chromium opens pages of the built site from ``file://`` with every request sent to a dead
proxy and every host name unresolvable, runs the pages' scripts (MathJax, shipped with the site),
and dumps the DOM.  Skipped only when no Chromium binary is installed
(``apt-get install chromium`` on Debian).
"""

from __future__ import annotations

import shutil
import subprocess

import pytest

from .test_docs import build_site, raw_tex, read_page

CHROMIUM = next(
    (path for name in ("chromium", "chromium-browser", "google-chrome") if (path := shutil.which(name))), None
)

pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no chromium binary installed")

#: Pages with formulas, and the least number of formulas each must show typeset.
PAGES = {"theory": 80, "reproduction": 10, "guide/own-models": 1}


@pytest.fixture(scope="session")
def built_site(tmp_path_factory):
    return build_site(tmp_path_factory)  # the same build as tests/test_docs.py's


def rendered_dom(url: str, profile) -> str:
    """The DOM of `url` after its scripts ran (up to 20 s of virtual time), with no network at all."""
    proc = subprocess.run(
        [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            f"--user-data-dir={profile}",
            "--proxy-server=127.0.0.1:9",  # the discard port: nothing listens, every request fails
            "--proxy-bypass-list=<-loopback>",  # loopback too goes to the dead proxy
            "--host-resolver-rules=MAP * ~NOTFOUND",  # and no host name resolves
            "--virtual-time-budget=20000",
            "--dump-dom",
            url,
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert proc.returncode == 0 and "</html>" in proc.stdout, proc.stderr[-2000:]
    return proc.stdout


@pytest.mark.parametrize("page", sorted(PAGES))
def test_formulas_are_typeset_offline(built_site, tmp_path, page):
    html = built_site / page / "index.html"
    source = read_page(html, {})
    formulas = source.tags.get(".arithmatex", 0)
    assert formulas >= PAGES[page], f"{page}: {formulas} formulas in the built page"
    dom_file = tmp_path / "dom.html"
    dom_file.write_text(rendered_dom(html.as_uri(), tmp_path / "profile"), encoding="utf-8")
    rendered = read_page(dom_file, {"mjx-container": None})
    typeset = rendered.tags.get("mjx-container", 0)
    # one container per formula: none left out, none typeset twice (e.g. the hidden MathML of a formula)
    assert typeset == formulas, f"{page}: {typeset} MathJax containers for {formulas} formulas"
    assert rendered.tags.get("mjx-merror", 0) == 0, f"{page}: MathJax reports a TeX error"
    assert not raw_tex(rendered.text), f"{page}: TeX left in the rendered text: {raw_tex(rendered.text)}"


# ---------------------------------------------------------------------- every page, as a reader sees it
#: What the browser checks on a page once MathJax has typeset it (run in the page by Selenium):
#: raw TeX left in the text, display equations wider than the column that do not scroll on their own, drawn-text
#: blocks (``text`` fences: diagrams, tables of numbers) that wrap, and images that did not load.
PAGE_CHECKS = r"""
const done = arguments[arguments.length - 1];
const mj = window.MathJax;
const ready = mj && mj.startup && mj.startup.promise ? mj.startup.promise : Promise.resolve();
ready.then(() => {
  const out = {rawTex: [], clipped: [], wrapped: [], broken: []};
  const body = document.querySelector("article") || document.body;
  const copy = body.cloneNode(true);
  copy.querySelectorAll("mjx-container, pre, code, script, style, .arithmatex").forEach(e => e.remove());
  const text = copy.textContent;
  for (const d of ["\\(", "\\)", "\\[", "\\]", "$$", "\\begin{"]) {
    const i = text.indexOf(d);
    if (i >= 0) out.rawTex.push(text.slice(Math.max(0, i - 50), i + 50).replace(/\s+/g, " "));
  }
  const column = body.getBoundingClientRect();
  document.querySelectorAll('mjx-container[display="true"]').forEach(m => {
    let box = m, scrolls = false;
    for (let e = m; e && e !== body; e = e.parentElement) {
      const ox = getComputedStyle(e).overflowX;
      if (ox === "auto" || ox === "scroll") { scrolls = true; box = e; break; }
    }
    const r = m.getBoundingClientRect(), b = box.getBoundingClientRect();
    const wide = r.width > column.width + 1 || r.right > column.right + 1;
    if (wide && !scrolls) out.clipped.push(m.textContent.slice(0, 60));
    if (scrolls && b.right > column.right + 1) out.clipped.push("scroll box too wide: " + m.textContent.slice(0, 60));
  });
  document.querySelectorAll(".language-text pre > code, pre > code.language-text").forEach(c => {
    const lines = c.textContent.replace(/\n$/, "").split("\n").length;
    const lh = parseFloat(getComputedStyle(c).lineHeight);
    const pad = parseFloat(getComputedStyle(c).paddingTop) + parseFloat(getComputedStyle(c).paddingBottom);
    if (c.getBoundingClientRect().height - pad > lines * lh * 1.05 + 2) out.wrapped.push(c.textContent.slice(0, 60));
  });
  document.querySelectorAll("img").forEach(img => {
    if (!img.complete || img.naturalWidth === 0) out.broken.push(img.getAttribute("src"));
  });
  done(out);
});
"""

#: Widths a reader sees the pages at: a desktop window and a phone.
WIDTHS = {"desktop": 1280, "phone": 390}


@pytest.fixture(scope="module")
def browser():
    webdriver = pytest.importorskip("selenium.webdriver")
    driver_path = shutil.which("chromedriver")
    if driver_path is None:
        pytest.skip("no chromedriver installed (apt-get install chromium-driver)")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in (
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--proxy-server=127.0.0.1:9",  # no network: every request goes to a dead proxy
        "--proxy-bypass-list=<-loopback>",
        "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE localhost",  # the driver talks to the browser on localhost
    ):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=webdriver.ChromeService(executable_path=driver_path), options=options)
    driver.set_script_timeout(60)
    yield driver
    driver.quit()


@pytest.mark.parametrize("width", sorted(WIDTHS))
def test_every_page_renders_cleanly(built_site, browser, width):
    """On every page: no raw TeX, no clipped display equation, no wrapped diagram, no broken image."""
    from .test_docs import pages

    browser.set_window_size(WIDTHS[width], 900)
    problems = {}
    for html in pages(built_site):
        rel = html.relative_to(built_site).as_posix()
        if width == "phone" and rel.startswith("api/"):
            continue  # the reference is generated from docstrings; checked at desktop width
        browser.get(html.as_uri())
        found = browser.execute_async_script(PAGE_CHECKS)
        found = {k: v for k, v in found.items() if v}
        if found:
            problems[rel] = found
    assert not problems, "\n".join(f"{page}: {found}" for page, found in problems.items())


def test_the_page_checks_catch_what_they_look_for(browser, tmp_path):
    """A page with each fault is reported: raw TeX, a too-wide equation, a wrapped diagram, a missing image."""
    page = tmp_path / "faults.html"
    wide = " + ".join(f"x_{{{i}}}" for i in range(120))
    diagram = "-" * 400
    page.write_text(
        "<html><body><article style='width: 300px'>"
        "<p>left \\( x \\) raw</p>"
        f"<div style='overflow: visible'><mjx-container display='true' style='display: block; width: 2000px'>{wide}"
        "</mjx-container></div>"
        f"<pre><code class='language-text' style='white-space: pre-wrap; line-height: 16px'>{diagram}</code></pre>"
        "<img src='missing.png'>"
        "</article></body></html>",
        encoding="utf-8",
    )
    browser.set_window_size(1280, 900)
    browser.get(page.as_uri())
    found = browser.execute_async_script(PAGE_CHECKS)
    assert found["rawTex"] and found["clipped"] and found["wrapped"] and found["broken"] == ["missing.png"], found
