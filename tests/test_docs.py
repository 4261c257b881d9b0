"""The API reference of `make docs`: pdoc writes a page per module from the
docstrings, every relative link (and its #anchor) in every page resolves, and
headless Chromium, offline, opens the landing page (the package's overview)
and module pages with no JavaScript error, each docstring shown as written,
and finds a class with the page's search.

The reference is built once, by the Makefile's own `docs` target run with this
interpreter (PY=) and without remaking the virtual environment (-o), into a
temporary directory (DOCS_OUT=): about 15 s.
"""

import html.parser
import importlib
import inspect
import os
import subprocess
import sys
import time
import urllib.parse
from pathlib import Path

import pytest

from conftest import require_program
from drake_osc.viz.browser import CHROMIUM_NAMES, HeadlessChromium

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "drake_osc"
# Schemes a page may link to that are not files of the reference.
EXTERNAL = ("http:", "https:", "mailto:", "data:", "javascript:")


def _modules():
    """Every module of drake_osc by its dotted name, packages included."""
    names = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if "__pycache__" in path.parts:
            continue
        parts = path.relative_to(ROOT).with_suffix("").parts
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def _page(out, module):
    """The page pdoc writes for a dotted module name."""
    return out / (module.replace(".", "/") + ".html")


class _Page(html.parser.HTMLParser):
    """The ids a page defines and the href/src values it links to."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.ids, self.links = set(), []

    def handle_starttag(self, tag, attrs):
        for name, value in attrs:
            if value is None:
                continue
            if name == "id" or (tag == "a" and name == "name"):
                self.ids.add(value)
            elif name in ("href", "src"):
                self.links.append(value)


def broken_links(out):
    """["page: link (why)", ...] for every relative href/src of every HTML file
    under `out` whose file is missing, or whose #anchor no element of that
    file has; links to other schemes (EXTERNAL) are not followed."""
    pages = {}
    for path in sorted(out.rglob("*.html")):
        parser = _Page()
        parser.feed(path.read_text(encoding="utf-8"))
        pages[path.resolve()] = parser
    broken = []
    for path, parser in pages.items():
        for link in parser.links:
            if link.lower().startswith(EXTERNAL) or link.startswith("//"):
                continue
            target, _, anchor = link.partition("#")
            target = urllib.parse.unquote(target.split("?")[0])
            file = (path.parent / target).resolve() if target else path
            where = f"{path.relative_to(out.resolve())}: {link}"
            if not file.is_file():
                broken.append(f"{where} (no file {file})")
            elif anchor and file in pages and \
                    urllib.parse.unquote(anchor) not in pages[file].ids:
                broken.append(f"{where} (no id {anchor!r} in {file.name})")
    return broken


def test_the_link_check_finds_what_is_broken(tmp_path):
    """broken_links reports a missing page and a missing anchor, and passes
    what resolves: the check of the reference can fail."""
    (tmp_path / "sub").mkdir()
    (tmp_path / "a.html").write_text(
        '<h1 id="top">A</h1><a href="sub/b.html#there">ok</a>'
        '<a href="#top">ok</a><img src="sub/b.html"><a href="https://x.org">x</a>'
        '<a href="missing.html">broken</a><a href="sub/b.html#nowhere">broken</a>'
        '<a href="#gone">broken</a>')
    (tmp_path / "sub" / "b.html").write_text(
        '<p id="there"></p><a href="../a.html?search=x#top">ok</a>')
    found = broken_links(tmp_path)
    assert len(found) == 3, found
    assert any("missing.html" in line for line in found)
    assert any("'nowhere'" in line for line in found)
    assert any("'gone'" in line for line in found)


@pytest.fixture(scope="module")
def docs(tmp_path_factory):
    """The directory `make docs` wrote the reference into."""
    require_program("make", install="apt-get install make")
    out = tmp_path_factory.mktemp("docs")
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS")}
    command = ["make", "--no-print-directory", "-o", ".venv/.installed", "docs",
               f"DOCS_OUT={out}", f"PY={sys.executable}"]
    result = subprocess.run(command, cwd=ROOT, env=env, capture_output=True,
                            text=True, timeout=600, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, (
        f"{' '.join(command)} exited with {result.returncode}\n"
        f"{result.stdout[-3000:]}\n{result.stderr[-3000:]}")
    return out


@pytest.mark.slow
def test_make_docs_writes_a_page_per_module(docs):
    """index.html, a page for every subpackage and every module (pdoc
    imported each one), none for the data packages."""
    assert (docs / "index.html").is_file()
    modules = _modules()
    subpackages = [p.parent.name for p in PACKAGE.glob("*/__init__.py")]
    assert len(subpackages) >= 8 and "drake_osc.cli" in modules
    missing = [m for m in modules if not _page(docs, m).is_file()]
    assert not missing, f"no page for {missing}"
    for data in ("models", "diagrams"):
        assert not _page(docs, f"drake_osc.{data}").exists()


@pytest.mark.slow
def test_every_relative_link_resolves(docs):
    assert len(list(docs.rglob("*.html"))) >= len(_modules()) + 1
    broken = broken_links(docs)
    assert not broken, f"{len(broken)} broken links:\n" + "\n".join(broken[:40])


def _wait_for(browser, expression, timeout_s=30.0):
    """Waits until a JavaScript expression is true; returns its last value."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = browser.evaluate(expression)
        if value or time.monotonic() > deadline:
            return value
        time.sleep(0.1)


def _docstring(browser, selector):
    """The text of the docstring of the element `selector`, as the page shows
    it (innerText), or None."""
    return browser.evaluate(
        "(() => { const d = document.querySelector(%r); "
        "return d ? d.innerText : null; })()" % f"{selector} .docstring")


@pytest.mark.slow
def test_the_reference_opens_in_a_browser(docs):
    """index.html leads to the overview of drake_osc, which links every
    subpackage; module pages show their docstrings as the source has them
    (equations, <placeholders>); the search finds a class; no JavaScript
    error and no request off the machine."""
    chromium = require_program(*CHROMIUM_NAMES, install="apt-get install chromium")
    # Module -> a class whose docstring is checked too; the first is the page
    # index.html has led to.
    shown = {
        "drake_osc": None,
        "drake_osc.systems.observer_controller": "ObserverBasedController",
        "drake_osc.thesis.runs": "RunSpec",
    }
    with HeadlessChromium(chromium, width=1200, height=900) as browser:
        browser.load((docs / "index.html").as_uri())
        assert _wait_for(browser, "location.pathname.endsWith('/drake_osc.html')"
                         " && document.readyState === 'complete'"), \
            browser.evaluate("location.href")
        assert browser.evaluate("document.title") == "drake_osc API documentation"
        linked = set(browser.evaluate(
            "[...document.querySelectorAll('.module-info .docstring a')]"
            ".map(a => a.getAttribute('href'))"))
        for init in PACKAGE.glob("*/__init__.py"):
            assert f"drake_osc/{init.parent.name}.html" in linked, (
                f"the overview does not link drake_osc.{init.parent.name}")

        for name, member in shown.items():
            module = importlib.import_module(name)
            if name != "drake_osc":
                browser.load(_page(docs, name).as_uri())
            assert browser.evaluate("document.title") == \
                f"{name} API documentation"
            assert browser.evaluate(
                "document.querySelector('h1.modulename').innerText") == name
            assert _docstring(browser, ".module-info").strip() == \
                inspect.getdoc(module), name
            if member:
                assert _docstring(browser, f"section[id={member!r}]").strip() == \
                    inspect.getdoc(getattr(module, member)), member
            browser.wait_frames(2)

        page = _page(docs, "drake_osc.systems.observer_controller")
        browser.load(page.as_uri() + "?search=ObserverBasedController")
        assert _wait_for(browser, "(document.querySelector('main.pdoc h4') || "
                         "{}).innerText"), browser.evaluate("document.body.innerText")
        results = browser.evaluate(
            "[...document.querySelectorAll('.search-result > a')]"
            ".map(a => a.getAttribute('href'))")
        target = "drake_osc/systems/observer_controller.html#ObserverBasedController"
        assert any(href.endswith(target) for href in results), results
        assert browser.errors == []
        assert browser.blocked == []
