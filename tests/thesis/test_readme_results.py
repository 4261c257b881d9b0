"""The results tables of docs/RESULTS.md are generated (`drake-osc reproduce
--readme docs/RESULTS.md`), not typed: they match what the command writes
from the committed sample of the full run's reproduce.json (the documents'
own checks are tests/test_readme.py)."""

import json
import os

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
