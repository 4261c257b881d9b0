"""The user's documents: the README within 300 lines, its port tables
naming every port of the Station's and the front end's docstrings, every
relative link and anchor of README.md, docs/GUIDE.md and docs/RESULTS.md
resolving, every shipped scenario listed, and the README's own controller
running."""

import os
import re

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
RESULTS = os.path.join(ROOT, "docs", "RESULTS.md")
README = os.path.join(ROOT, "README.md")
DOCUMENTS = [README, os.path.join(ROOT, "docs", "GUIDE.md"), RESULTS]
README_MAX_LINES = 300


def _read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def _without_fenced_code(text):
    """text with every ``` fenced block blanked (its lines kept, emptied)."""
    lines, fenced = [], False
    for line in text.split("\n"):
        if line.lstrip().startswith("```"):
            fenced = not fenced
            lines.append("")
        else:
            lines.append("" if fenced else line)
    return "\n".join(lines)


def _anchors(text):
    """GitHub's anchors of a Markdown text's headings: lower case, punctuation
    (backticks, colons, apostrophes, …) dropped, spaces to hyphens, a
    repeated one suffixed -1, -2, ..."""
    anchors, seen = set(), {}
    for line in _without_fenced_code(text).split("\n"):
        heading = re.match(r"#{1,6} +(.*?) *$", line)
        if not heading:
            continue
        slug = re.sub(r"[^\w\- ]", "", heading.group(1).lower()).replace(" ", "-")
        anchors.add(slug if slug not in seen else f"{slug}-{seen[slug]}")
        seen[slug] = seen.get(slug, 0) + 1
    return anchors


def _link_targets(text):
    """The targets of the [text](target) links and ![alt](target) images
    outside code."""
    prose = re.sub(r"`[^`]*`", "", _without_fenced_code(text))
    return re.findall(r"\]\(([^)\s]+)\)", prose)


def _first_column(text):
    """The first cells of a Markdown text's table rows (header and separator
    rows left out), backticks removed."""
    cells, previous = [], ""
    for line in (l.strip() for l in text.split("\n")):
        if line.startswith("|") and not re.match(r"\|\s*-", line):
            if previous.startswith("|"):  # not a header
                cells.append(line.split("|")[1].strip().strip("`"))
        previous = line
    return cells


def test_readme_is_at_most_300_lines():
    lines = _read(README).count("\n")
    assert lines <= README_MAX_LINES, (
        f"README.md has {lines} lines, more than {README_MAX_LINES}: move "
        "the details to docs/GUIDE.md (generated results: docs/RESULTS.md)")


def test_readmes_port_tables_name_every_port_of_the_docstrings():
    """The README's tables of the station's and the front end's ports are the
    docstrings' (Station, run.front_end): every port named there is a row
    here, so that they cannot drift apart."""
    from drake_osc.run import front_end
    from drake_osc.station.builder import Station

    readme_rows = set(_first_column(_read(README)))
    for where, doc in (("Station", Station.__doc__),
                       ("drake_osc.run.front_end", front_end.__doc__)):
        ports = _first_column(doc)
        assert len(ports) >= 9, (where, ports)
        missing = [p for p in ports if p not in readme_rows]
        assert not missing, f"README.md's port tables lack {where}'s {missing}"


def test_every_relative_link_of_the_documents_resolves():
    """Each relative link or image of README.md, docs/GUIDE.md and
    docs/RESULTS.md names a file or directory of the repository (and a
    heading, for a #anchor), except those into out/: the reports and figures
    that `drake-osc reproduce` writes there, not committed."""
    out = os.path.join(ROOT, "out") + os.sep
    broken, checked = [], 0
    for document in DOCUMENTS:
        text = _read(document)
        for target in _link_targets(text):
            if re.match(r"[a-z][a-z0-9+.-]*:", target):  # https:, mailto:
                continue
            path, _, anchor = target.partition("#")
            full = (os.path.normpath(os.path.join(os.path.dirname(document), path))
                    if path else document)
            if full.startswith(out):
                continue
            checked += 1
            where = f"{os.path.relpath(document, ROOT)}: ({target})"
            if not os.path.exists(full):
                broken.append(where)
            elif anchor and anchor not in _anchors(_read(full)):
                broken.append(where + " has no such heading")
    assert checked >= 20
    assert not broken, "links that do not resolve: " + "; ".join(broken)


def test_the_link_check_finds_a_missing_file_and_a_missing_heading():
    text = ("# A title\n\n## The `x`: y's\n\n[a](#the-x-ys) [b](nowhere.md)\n"
            "```\n[c](inside_code.md)\n# not a heading\n```\n")
    assert _link_targets(text) == ["#the-x-ys", "nowhere.md"]
    assert _anchors(text) == {"a-title", "the-x-ys"}
    assert _anchors("## How to add …\n## How to add …\n") == {
        "how-to-add-", "how-to-add--1"}


def test_readme_lists_every_scenario():
    names = {os.path.splitext(name)[0]
             for name in os.listdir(os.path.join(ROOT, "diagrams"))
             if name.endswith(".yaml")}
    listed = {n.strip().strip("`") for cell in _first_column(_read(README))
              for n in cell.split(",")}
    assert names - listed == set(), "README.md's Scenarios table lacks these"


def test_readmes_own_controller_runs():
    """The README's "Your own controller" code, as printed, builds the loop
    and runs 10 ticks (its 10 s shortened)."""
    text = _read(README)
    section = text.split("## Your own controller in a few lines", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    assert code.count("AdvanceTo(10.0)") == 1
    namespace = {"__name__": "readme_controller"}
    exec(compile(code.replace("AdvanceTo(10.0)", "AdvanceTo(0.01)"),
                 "README.md", "exec"), namespace)
    assert issubclass(namespace["TaskSpacePD"],
                      namespace["TaskSpaceController"])
