"""The command line: list, run, and one clear line with exit 2 for bad input."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from drake_osc.run.scenario import load_scenario, scenario_names

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "drake_osc.cli", *args],
                          capture_output=True, text=True, cwd=cwd or ROOT,
                          timeout=600)


def test_list_names_every_scenario_file():
    result = _cli("list")
    assert result.returncode == 0
    assert result.stdout.split() == scenario_names()
    assert "reference_ideal" in result.stdout.split()


def test_experiment_help_lists_every_experiment():
    """`experiment --help` names every experiment of the registry, in its
    order (drake_osc.thesis.NAMES, the registry's keys)."""
    from drake_osc.thesis.registry import EXPERIMENTS

    result = _cli("experiment", "--help")
    assert result.returncode == 0
    listed = result.stdout.split("experiments:", 1)[1].replace(",", " ").split()
    assert listed == list(EXPERIMENTS)


@pytest.mark.parametrize("name", scenario_names())
def test_every_scenario_loads(name):
    scenario = load_scenario(name)
    assert scenario.duration_s > 0


def _bad_yaml(tmp_path, text):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return str(path)


BAD_INPUTS = [
    (["run", "no_such_scenario"], "unknown scenario 'no_such_scenario'"),
    (["run", "missing/file.yaml"], "not found"),
    (["run", "reference_ideal", "--duration", "-1"], "--duration -1.0"),
    (["run", "reference_ideal", "--set", "station.no_such_key=1"],
     "no_such_key"),
    (["run", "reference_ideal", "--set", "station.torque_limit_Nm=[1, 2]"],
     "torque_limit_Nm"),
    (["run", "reference_ideal", "--set", "duration_s=abc"], "duration_s"),
    (["run", "reference_ideal", "--set", "novalue"], "key=value"),
    (["frobnicate"], "invalid choice"),
]


@pytest.mark.parametrize("args,expected", BAD_INPUTS)
def test_bad_input_exits_2_with_one_line(args, expected):
    result = _cli(*args)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert expected in lines[0]
    assert "Traceback" not in result.stderr


def test_mistyped_yaml_key_in_a_file_exits_2(tmp_path):
    path = _bad_yaml(tmp_path, "duration_s: 1.0\nstation:\n  plant_time_stepp_s: 0.001\n")
    result = _cli("run", path)
    assert result.returncode == 2
    assert "plant_time_stepp_s" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_run_writes_metrics_and_log(tmp_path):
    out = tmp_path / "run"
    result = _cli("run", "reference_ideal", "--duration", "0.3", "--out", str(out),
                  "--set", "metrics.error_window_s=[0.0, -1.0]")
    assert result.returncode == 0, result.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    for key in ("scenario", "sim_time_s", "wall_time_s", "realtime_factor",
                "status", "max_abs_position_error_mm",
                "max_abs_orientation_error_deg", "error_window_s",
                "friction_theta_true"):
        assert key in metrics
    assert metrics["status"] == "ok"
    assert metrics["sim_time_s"] == pytest.approx(0.3)
    log = np.load(out / "log.npz")
    assert "cheat.state" in log.files and "cheat.state.t" in log.files
    assert log["cheat.state"].shape == (12, log["cheat.state.t"].size)
    assert log["cheat.state.t"][-1] == pytest.approx(0.3)


def test_a_diverging_run_is_reported_unstable_with_its_log(tmp_path):
    """Damping far too high for the 1 ms delay makes the loop diverge."""
    out = tmp_path / "unstable"
    result = _cli("run", "reference_ideal", "--duration", "1.0", "--out", str(out),
                  "--set", "controller.natural_frequency_hz=300",
                  "--set", "controller.damping_ratio=5",
                  "--set", "station.torque_limit_Nm=[1e4, 1e4, 1e4, 1e4, 1e4, 1e4]")
    assert result.returncode == 0, result.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "unstable"
    assert "joint speed" in metrics["message"]
    assert metrics["sim_time_s"] < 1.0
    log = np.load(out / "log.npz")
    assert 0 < log["cheat.state.t"].size < 1000


def test_adjusted_values_and_suspicious_set_ups_are_said_on_stderr(tmp_path):
    """A run shorter than its error window's start is judged over its second
    half and says so before it runs; a force axis turned away from the
    surface's normal is named; a consistent set-up says nothing."""
    short = _cli("run", "ch4_roc", "--duration", "0.2", "--out",
                 str(tmp_path / "short"))
    assert short.returncode == 0, short.stderr
    notes = [line for line in short.stderr.splitlines() if "note:" in line]
    assert len(notes) == 1 and "metrics.error_window_s: configured window " \
        "[10.0, -1.0]" in notes[0] and "second half" in notes[0], short.stderr
    metrics = json.loads((tmp_path / "short" / "metrics.json").read_text())
    assert metrics["error_window_note"] in notes[0]
    assert metrics["error_window_s"][0] == pytest.approx(0.1, abs=1e-3)

    from drake_osc.run.scenario import scenario_notes

    assert scenario_notes(load_scenario("ch8_oc_tilted10")) == []
    turned = scenario_notes(load_scenario("ch8_oc_tilted10",
                                          ["task_frame.rpy_deg=[0, 0, 0]"]))
    assert len(turned) == 1 and "10.0° from the surface's normal" in turned[0]


def test_plot_and_replay_to_an_unwritable_place_are_one_line(tmp_path):
    run = _cli("run", "ch4_roc", "--duration", "0.1", "--out",
               str(tmp_path / "run"))
    assert run.returncode == 0, run.stderr
    (tmp_path / "a_file").write_text("not a directory\n")
    for command, out in (("plot", tmp_path / "a_file" / "figures"),
                         ("replay", tmp_path / "a_file" / "replay.html")):
        result = _cli(command, str(tmp_path / "run"), "--out", str(out))
        lines = result.stderr.strip().splitlines()
        assert result.returncode == 2, result.stderr
        assert len(lines) == 1 and lines[0].startswith("drake-osc: error: --out")
        assert "a_file" in lines[0] and "Traceback" not in result.stderr
