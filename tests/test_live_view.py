"""The live view (drake_osc.run.live_view): it shows the run and changes no
number of it; --realtime paces the simulation."""

import io
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from drake_osc.run import live_view
from drake_osc.run.runner import json_ready, run
from drake_osc.run.scenario import load_scenario
from drake_osc.viz.replay import make_meshcat

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NOT_COMPARED = {"wall_time_s", "realtime_factor"}


def _metrics(result):
    metrics = json.loads(json.dumps(json_ready(result.metrics)))
    return {k: v for k, v in metrics.items() if k not in NOT_COMPARED}


def test_live_view_shows_the_run_and_changes_no_number():
    # 1 s of ch. 8: the approach, the impact at ~0.5 s and pressing on. On
    # the default 1e7 N/m contact the tool bounces and is out of contact at
    # most of the visualizer's publishes; a soft surface (1e6 N/m, Drake's
    # default tip, a rigid sensor) keeps it on the surface at 1 s, so the
    # contact force is drawn.
    scenario = ["duration_s=1.0", "station.surface.stiffness_N_per_m=1e6",
                "station.surface.tip_point_stiffness_N_per_m=null",
                "station.force_sensor.axial_stiffness_N_per_m=null"]
    plain = run(load_scenario("ch8_oc_damping", scenario), name="ch8")
    meshcat = make_meshcat()
    live = run(load_scenario("ch8_oc_damping", scenario), name="ch8",
               meshcat=meshcat)
    assert plain.metrics["force_impact_peak_N"] < -5  # there was contact
    assert _metrics(live) == _metrics(plain)
    assert plain.logs.keys() == live.logs.keys()
    for key, (times, data) in plain.logs.items():
        assert np.array_equal(times, live.logs[key][0]), key
        assert np.array_equal(data, live.logs[key][1]), key
    for path in ("/drake/visualizer/puma560/link2/puma560/upper_arm",
                 "/drake/visualizer/end_effector/tool/end_effector/probe",
                 "/drake/visualizer/surface",
                 "/drake/contact_forces/point/tool+world",
                 "/task/desired_path", "/task/desired_point",
                 "/task/tool_tip_trail"):
        assert meshcat.HasPath(path), path
    systems = {s.get_name() for s in live.loop.diagram.GetSystems()}
    assert {"meshcat_visualizer", "contact_visualizer",
            "task_path_view"} <= systems


def test_realtime_rate_paces_the_simulation():
    # At a quarter of real time 0.2 s of simulation take at least 0.8 s.
    result = run(load_scenario("ch3_oc", ["duration_s=0.2"]), name="ch3",
                 realtime_rate=0.25)
    assert result.metrics["status"] == "ok"
    assert result.metrics["wall_time_s"] >= 0.8 * 0.99


def test_cli_meshcat_says_the_url_and_stays_on_localhost(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "drake_osc.cli", "run", "ch3_oc", "--duration",
         "0.1", "--out", str(tmp_path / "run"), "--meshcat", "--realtime"],
        check=False, capture_output=True, text=True, cwd=ROOT, timeout=300,
        stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stderr
    urls = [line for line in result.stderr.splitlines()
            if "live view (Meshcat): http://localhost:" in line]
    assert len(urls) == 1, result.stderr
    assert "not only on localhost" not in result.stderr
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["status"] == "ok"
    assert metrics["wall_time_s"] >= 0.1 * 0.99  # --realtime


def test_a_host_other_than_localhost_is_said():
    said = []
    meshcat = live_view.open_live_view("127.0.0.1", say=said.append)
    assert said == [f"live view (Meshcat): {meshcat.web_url()}"]
    for host in ("localhost", "127.0.0.1", "127.0.0.2", "::1"):
        assert live_view.host_note(host) is None, host
    for host in ("*", "0.0.0.0", "192.168.1.10", "robot.example"):
        assert "not only on localhost" in live_view.host_note(host), host


def test_keep_open_waits_only_on_a_terminal():
    said = []

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    meshcat = make_meshcat()
    live_view.keep_open(meshcat, say=said.append, stdin=io.StringIO("\n"))
    assert said == []
    live_view.keep_open(meshcat, say=said.append, stdin=Terminal("\n"))
    assert len(said) == 1 and "press Enter" in said[0]


def test_task_path_view_rejects_a_bad_period():
    from pydrake.math import RotationMatrix

    from drake_osc.math.trajectories import Hold, make_trajectory
    from drake_osc.station.builder import make_control_plant

    plant, handles = make_control_plant()
    trajectory = make_trajectory(Hold(), np.zeros(3), RotationMatrix())
    with pytest.raises(ValueError, match="publish_period"):
        live_view.TaskPathView(make_meshcat(), plant, handles.tool_tip_frame,
                               trajectory, 1.0, publish_period=0.0)
