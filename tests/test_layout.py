"""The library and the thesis' reproduction apart: no module of drake_osc
outside drake_osc/thesis/ (and the command line, which offers both) imports
the thesis package, at the top or inside a function."""

import ast
import pathlib

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parent.parent / "drake_osc"
LIBRARY_MODULES = sorted(
    p for p in PACKAGE.rglob("*.py")
    if "thesis" not in p.relative_to(PACKAGE).parts[:1]
    and p.relative_to(PACKAGE) != pathlib.Path("cli.py"))


def thesis_imports(source):
    """The lines of `source` that import drake_osc.thesis (or from it)."""
    lines = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            names = [node.module or ""]
            if node.module == "drake_osc":
                names += [f"drake_osc.{a.name}" for a in node.names]
        else:
            continue
        if any(n == "drake_osc.thesis" or n.startswith("drake_osc.thesis.")
               for n in names):
            lines.append(node.lineno)
    return lines


def test_the_scan_finds_every_form_of_import():
    source = ("import drake_osc.thesis\n"
              "from drake_osc.thesis.presets import OC_K\n"
              "from drake_osc import thesis\n"
              "def f():\n    from drake_osc.thesis import presets\n"
              "from drake_osc import loops\n")
    assert thesis_imports(source) == [1, 2, 3, 5]


@pytest.mark.parametrize("path", LIBRARY_MODULES,
                         ids=lambda p: str(p.relative_to(PACKAGE)))
def test_the_library_never_imports_the_thesis(path):
    assert thesis_imports(path.read_text(encoding="utf-8")) == [], (
        f"{path.relative_to(PACKAGE)} imports drake_osc.thesis: the library "
        "must not depend on the reproduction")
