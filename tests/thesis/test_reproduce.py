"""`drake-osc reproduce`: the registry, claims, the report, one real quick run."""

import importlib
import inspect
import json
import os
import pkgutil
import subprocess
import sys

import pytest

import drake_osc.thesis
from drake_osc.thesis import registry, reproduce

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def _write(path, text):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)


def _fake_outputs(out):
    """Two experiments' outputs as the thesis harness writes them, plus a figure."""
    _write(os.path.join(out, "fake_tables", "results.json"), json.dumps({
        "quick": True,
        "tables": {"3.1": {"thesis": {"OC": [1, 2]}, "ratio_thesis": [1.4, 3.5],
                           "ratio_simulation": [1.2, 2.0, 2.2, 3.0, 3.1, 4.0],
                           "confirmed": True}},
        "roc_better_than_oc_payload": False,
        "runs": {"r1": {"smoother": False}},  # per-run detail, not a claim
    }))
    _write(os.path.join(out, "fake_tables", "results.md"),
           "# Fake tables (quick runs)\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\n"
           "## Section\n\nratio → **confirmed**.\n")
    _write(os.path.join(out, "fake_tables", "runs", "r1", "tracking_errors.png"),
           "png")
    _write(os.path.join(out, "fake_claims", "results.json"), json.dumps({
        "quick": True,
        "claims": [{"claim": "observer is smoother", "thesis": "yes",
                    "simulation": [0.5, 0.7], "confirmed": False},
                   {"claim": "no lag", "thesis": 0.0, "simulation": 0.1,
                    "confirmed": True}]}))
    _write(os.path.join(out, "fake_claims", "results.md"), "# Fake claims\n")


def test_report_from_fake_experiment_outputs(tmp_path):
    out = str(tmp_path)
    _fake_outputs(out)
    header = reproduce.run_header(quick=True,
                                  command="drake-osc reproduce --quick --out x",
                                  wall_time_s=12.5)
    outcomes = [
        {"name": "fake_tables", "status": "ok", "wall_time_s": 10.0,
         "plot_time_s": 1.0, "doc": "Fake tables. More text.",
         "figures": {"r1": ["runs/r1/tracking_errors.png"]}},
        {"name": "fake_claims", "status": "ok", "wall_time_s": 2.5},
        {"name": "fake_broken", "status": "error", "message": "ValueError: boom"},
    ]
    summary = reproduce.write_report(out, outcomes, header=header)
    text = (tmp_path / "results.md").read_text()
    # Header: when (UTC), the command, the mode, the commit.
    assert "UTC" in text and "`drake-osc reproduce --quick --out x`" in text
    assert "Mode: **quick**" in text and "Git commit:" in text
    # Claims table: generic keys and the explicit "claims" list.
    assert "| fake_tables | tables › 3.1 | ratio 1.4, 3.5 | ratio 1.2–4 (6 values) " \
           "| yes |" in text
    assert "| fake_tables | roc better than oc payload |" in text
    assert "r1" not in text.split("## Claims")[1].split("## fake_tables")[0]
    assert "runs › r1" not in text  # nested per-run flags are not claims
    assert "| fake_claims | observer is smoother | yes | 0.5, 0.7 | **no** |" in text
    assert "| fake_claims | no lag | 0 | 0.1 | yes |" in text
    # The reports' own verdict sentences are quoted too.
    assert "- fake_tables: ratio → **confirmed**." in text
    # Per experiment: the figure links and its own report, headings demoted.
    assert "[tracking errors](fake_tables/runs/r1/tracking_errors.png)" in text
    assert "### Fake tables (quick runs)" in text and "#### Section" in text
    assert "| fake_broken | error: ValueError: boom |" in text
    saved = json.loads((tmp_path / "reproduce.json").read_text())
    assert [e["name"] for e in saved["experiments"]] == [
        "fake_tables", "fake_claims", "fake_broken"]
    assert summary["experiments"][0]["claims"][0]["confirmed"] is True
    # --report-only rebuilds the same report from disk.
    reproduce.rewrite_report(out)
    assert (tmp_path / "results.md").read_text().count("| fake_claims |") == 3


def test_claims_of_the_existing_experiments_shapes():
    claims = reproduce.extract_claims(
        {"quick": False, "smoother_confirmed": True, "no_lag_confirmed": False,
         "runs": {"ch3_f0.1": {"smoother": True, "no_lag": False}}})
    assert [(c["claim"], c["confirmed"]) for c in claims] == [
        ("smoother", True), ("no lag", False)]
    claims = reproduce.extract_claims(
        {"quick": True, "vibration_Nm": {"OC": [1.0]},
         "ratio_bd_to_oc": [5.7, 8.1], "confirmed": True},
        default_label="BD with the observer's gains vibrates")
    assert claims == [{"claim": "BD with the observer's gains vibrates",
                       "thesis": "—", "simulation": "bd to oc 5.7, 8.1",
                       "confirmed": True}]


def _entry_function_modules():
    """{module name: module} of every module of drake_osc.thesis that
    defines an entry function `run(out_dir, *, quick, progress)`."""
    found = {}
    for info in pkgutil.iter_modules(drake_osc.thesis.__path__):
        module = importlib.import_module(f"drake_osc.thesis.{info.name}")
        entry = getattr(module, "run", None)
        if callable(entry) and entry.__module__ == module.__name__:
            found[info.name] = module
    return found


def test_the_registry_lists_every_experiment_module():
    modules = _entry_function_modules()
    assert list(registry.EXPERIMENTS) == [
        "tracking_tables", "velocity_quality", "gain_vibration",
        "contact_tables", "contact_convergence", "contact_compliance",
        "impact_map", "contact_modes", "friction_ch5",
        "friction_ch6", "friction_ch7", "velocity_estimators"]
    assert set(registry.EXPERIMENTS) == set(modules)
    for name, function in registry.EXPERIMENTS.items():
        assert function is modules[name].run
        parameters = inspect.signature(function).parameters
        assert list(parameters) == ["out_dir", "quick", "progress"]
        assert parameters["quick"].kind is inspect.Parameter.KEYWORD_ONLY
        assert parameters["quick"].default is False
        assert parameters["progress"].default is None
        assert inspect.getdoc(function), name  # the report's description
    assert reproduce.experiments() is registry.EXPERIMENTS


def test_reproduce_rejects_unknown_experiment_names(tmp_path):
    with pytest.raises(ValueError, match="unknown experiment 'nope'; known: "
                       "tracking_tables, velocity_quality"):
        reproduce.reproduce(str(tmp_path), quick=True, only=["gain_vibration",
                                                             "nope"])
    assert not os.listdir(tmp_path)  # nothing ran


def test_a_failing_experiment_is_reported_and_the_rest_still_run(tmp_path,
                                                                 monkeypatch):
    def good(out_dir, *, quick=False, progress=None):
        """A claim that holds."""
        os.makedirs(out_dir, exist_ok=True)
        _write(os.path.join(out_dir, "results.json"),
               json.dumps({"quick": quick, "confirmed": True}))
        _write(os.path.join(out_dir, "results.md"), "# Good\n")

    def bad(out_dir, *, quick=False, progress=None):
        raise RuntimeError("diverged in setup")

    monkeypatch.setattr(registry, "EXPERIMENTS", {"bad": bad, "good": good})
    summary = reproduce.reproduce(str(tmp_path), quick=True, plots=False)
    status = {e["name"]: e["status"] for e in summary["experiments"]}
    assert status == {"bad": "error", "good": "ok"}
    assert "diverged in setup" in (tmp_path / "bad" / "error.txt").read_text()
    text = (tmp_path / "results.md").read_text()
    assert "| good | A claim that holds | — | — | yes |" in text


def test_reproduce_one_real_quick_experiment_end_to_end(tmp_path):
    """gain_vibration --quick: 3 runs of 6 s, about 15 s here (< 60 s)."""
    out = tmp_path / "reproduce"
    result = subprocess.run(
        [sys.executable, "-m", "drake_osc.cli", "reproduce", "--quick",
         "--only", "gain_vibration", "--out", str(out)],
        check=False, capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert result.returncode == 0, result.stderr
    text = (out / "results.md").read_text()
    assert "| gain_vibration | ok |" in text
    assert "| gain_vibration | The gain claim of §3.5.2" in text
    for label in ("OC_3.62", "BD_3.63", "BD_3.62"):
        assert (out / "gain_vibration" / "runs" / label /
                "tracking_errors.png").is_file()
        assert f"(gain_vibration/runs/{label}/tracking_errors.png)" in text
    saved = json.loads((out / "reproduce.json").read_text())
    assert saved["header"]["mode"] == "quick"
    assert saved["experiments"][0]["wall_time_s"] < 60


def test_the_over_seeds_cell_names_a_mode_other_than_the_verdicts():
    """Seed statistics of quick runs beside full-run verdicts say so; of the
    verdicts' own mode (or of unknown mode) they say nothing more."""
    from drake_osc.thesis import reproduce as R

    seeds = {"text": "21/30 seeds", "mode": "quick"}
    assert R._seeds_cell(seeds, "full") == "21/30 seeds (quick-mode runs)"
    assert R._seeds_cell(seeds, "quick") == "21/30 seeds"
    assert R._seeds_cell({"text": "21/30 seeds"}, "full") == "21/30 seeds"
    assert R._seeds_cell(None, "full") == "—"
    summary = {"header": {"mode": "quick"}, "experiments": [
        {"name": "e", "claims": [{"id": "c", "seeds": {"text": "t"}}]}]}
    other = {"header": {"seeds": 30, "mode": "quick", "command": "x"},
             "experiments": [{"name": "e", "claims": [
                 {"id": "c", "seeds": {"text": "new"}}]}]}
    merged = R.merge_seed_statistics(summary, other, why="test")
    assert merged["experiments"][0]["claims"][0]["seeds"] == {
        "text": "new", "mode": "quick"}
