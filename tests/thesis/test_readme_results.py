"""The results tables of docs/RESULTS.md are generated (`drake-osc reproduce
--readme docs/RESULTS.md`), not typed: they match what the command writes
from the committed sample of the full run's reproduce.json. And the
documents hold together: README.md has at most 300 lines, its port tables
name every port of the Station's and the front end's docstrings, it lists
every scenario and its own controller runs; every relative link of README.md,
docs/GUIDE.md and docs/RESULTS.md resolves."""

import json
import os
import re

import pytest

from drake_osc.thesis import reproduce

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SAMPLE = os.path.join(ROOT, "tests", "data", "reproduce_sample.json")
RESULTS = os.path.join(ROOT, "docs", "RESULTS.md")


def test_the_results_tables_match_the_committed_sample():
    with open(SAMPLE, encoding="utf-8") as f:
        sample = json.load(f)
    with open(RESULTS, encoding="utf-8") as f:
        text = f.read()
    block = text.split(reproduce.README_BEGIN, 1)[1].split(reproduce.README_END, 1)[0]
    # The links go from docs/ to the repository's out/reproduce.
    expected = "\n".join(reproduce.readme_results(
        sample, "out/reproduce", links_to="../out/reproduce"))
    assert block.strip("\n") == expected, (
        "docs/RESULTS.md's results differ from tests/data/reproduce_sample.json: "
        "run drake-osc reproduce --report-only --out out/reproduce --readme "
        "docs/RESULTS.md in the repository's root and copy "
        "out/reproduce/reproduce.json to the sample")


def test_write_readme_results_replaces_only_the_marked_block(tmp_path,
                                                             monkeypatch):
    monkeypatch.chdir(tmp_path)  # out_dir and the document as a command names them
    summary = {"header": {"command": "drake-osc reproduce", "mode": "quick",
                          "date_utc": "d", "wall_time_s": 1.0, "cpus": 2,
                          "git_commit": "abcdef0123", "drake": "1.51.1"},
               "experiments": [{"name": "fake", "status": "ok",
                                "wall_time_s": 1.0, "claims": [
                   {"claim": "c", "thesis": "t", "simulation": "s",
                    "confirmed": False, "verdict": "not confirmed"}]}]}
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n\nbefore\n{reproduce.README_BEGIN}\nold\n"
                      f"{reproduce.README_END}\nafter\n")
    reproduce.write_readme_results(str(readme), summary, "out/r")
    text = readme.read_text()
    assert text.startswith("# x\n\nbefore\n") and text.endswith("\nafter\n")
    assert "old" not in text
    assert "| fake | ok | 1.0 s | — | — | 0/1 | [fake/results.md](out/r/fake/results.md) |" \
        in text
    assert "| fake | c | t | s | **no** | not confirmed | — |" in text
    assert "commit abcdef0, drake 1.51.1." in text
    # Its links go from the document's directory to out_dir.
    (tmp_path / "docs").mkdir()
    results = tmp_path / "docs" / "RESULTS.md"
    results.write_text(f"{reproduce.README_BEGIN}\n{reproduce.README_END}\n")
    reproduce.write_readme_results(os.path.join("docs", "RESULTS.md"), summary,
                                   "out/r")
    text = results.read_text()
    assert "[fake/results.md](../out/r/fake/results.md)" in text
    assert "Generated from `out/r/reproduce.json`" in text  # as the command said
    assert reproduce.links_of("/abs/out", "docs/RESULTS.md") == "/abs/out"
    (tmp_path / "plain.md").write_text("no markers\n")
    with pytest.raises(ValueError, match="no results markers"):
        reproduce.write_readme_results(str(tmp_path / "plain.md"), summary, "o")


def test_seed_statistics_merge_onto_the_matching_claims_only():
    with open(SAMPLE, encoding="utf-8") as f:
        summary = json.load(f)
    summary.pop("merged_seeds", None)
    for e in summary["experiments"]:  # the sample's own statistics removed
        for c in e["claims"]:
            c["seeds"] = None
    first = summary["experiments"][0]
    claim_id = first["claims"][0]["id"]
    stats = {"text": "holds on 12/30 seeds (40 %, 95 % CI 25–58 %)",
             "verdict": "not confirmed"}
    other = {"header": {"seeds": 30, "command": "drake-osc reproduce --seeds 30",
                        "mode": "quick", "date_utc": "d", "git_commit": "abc"},
             "experiments": [{"name": first["name"], "claims": [
                 dict(first["claims"][0], claim="(quick)", seeds=stats),
                 {"id": "no such claim", "claim": "c", "seeds": {"text": "x"}}]}]}
    merged = reproduce.merge_seed_statistics(summary, other, why="w")
    claims = merged["experiments"][0]["claims"]
    # The statistics, with the mode of their runs (the cell names it).
    assert claims[0]["seeds"] == dict(stats, mode="quick")
    assert claims[0]["id"] == claim_id
    assert claims[0]["claim"] == first["claims"][0]["claim"]  # the sample's
    assert all(c.get("seeds") is None for c in claims[1:])
    assert summary["experiments"][0]["claims"][0].get("seeds") is None  # copied
    lines = reproduce.readme_results(merged, "out/r")
    assert any(line.startswith("Over seeds: the statistics of 1 comparison "
                               "claims over 30 robots") for line in lines)
    assert any(stats["text"] in line for line in lines)
    with pytest.raises(ValueError, match="no seed statistics"):
        reproduce.merge_seed_statistics(summary, summary, why="w")


def test_merging_an_experiment_keeps_its_claims_seed_statistics():
    """An experiment re-run on its own replaces the sample's entry; its
    claims keep the seed statistics merged from their own --seeds run, and
    a worker's returned files never reach the sample."""
    summary = {"header": {"mode": "full"}, "experiments": [
        {"name": "e", "status": "ok", "claims": [
            {"id": "a", "claim": "old a", "seeds": {"text": "21/30"}},
            {"id": "b", "claim": "old b"}]}]}
    other = {"header": {"mode": "full", "command": "drake-osc reproduce"},
             "experiments": [{"name": "e", "status": "ok",
                              "returned_files": {"x": "bytes"}, "claims": [
                                  {"id": "a", "claim": "new a"},
                                  {"id": "b", "claim": "new b"}]}]}
    merged = reproduce.merge_into_summary(summary, other, why="w")
    entry = merged["experiments"][0]
    assert "returned_files" not in entry
    assert [c["claim"] for c in entry["claims"]] == ["new a", "new b"]
    assert entry["claims"][0]["seeds"] == {"text": "21/30"}
    assert entry["claims"][1]["seeds"] is None


# The documents: the README, the user's guide and the generated results.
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
    section = text.split("## Your own controller in 20 lines", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    assert code.count("AdvanceTo(10.0)") == 1
    namespace = {"__name__": "readme_controller"}
    exec(compile(code.replace("AdvanceTo(10.0)", "AdvanceTo(0.01)"),
                 "README.md", "exec"), namespace)
    assert issubclass(namespace["TaskSpacePD"],
                      namespace["TaskSpaceController"])
