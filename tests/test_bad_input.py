"""One contract for bad input, on every command: exit 2, exactly one line on
stderr that names the field (or the file and line), no traceback, nothing
written, found before anything is simulated.

The cases run `drake_osc.cli.main` in this process (a case costs
milliseconds, not a Python start); tests/test_faults.py checks the same
contract end to end in subprocesses, with signals and concurrent runs.
"""

import json
import os

import numpy as np
import pytest

from drake_osc import cli

OUT = "{tmp}/out"


def _set(*items):
    args = []
    for item in items:
        args += ["--set", item]
    return args


def _run(*extra, scenario="ch4_roc"):
    return ["run", scenario, "--out", OUT, *extra]


# (case id, argv, words the one stderr line must contain)
RUN_CASES = [
    ("unknown scenario", ["run", "ch99_nothing", "--out", OUT], ["ch99_nothing", "known"]),
    ("missing file", ["run", "{tmp}/missing.yaml", "--out", OUT], ["missing.yaml", "not found"]),
    ("directory as file", ["run", "{tmp}/dir.yaml", "--out", OUT], ["dir.yaml"]),
    ("absurd payload", _run(*_set("station.payload.mass_kg=1e308")), ["station.payload.mass_kg", "1e+308", "1000"]),
    ("absurd surface stiffness", _run(*_set("station.surface.stiffness_N_per_m=1e308"), scenario="ch8_oc_damping"), ["station.surface.stiffness_N_per_m", "1e+308"]),
    ("absurd sensor stiffness", _run(*_set("station.force_sensor.axial_stiffness_N_per_m=1e300"), scenario="ch8_oc_damping"), ["station.force_sensor.axial_stiffness_N_per_m", "1e+300"]),
    ("empty file", ["run", "{tmp}/empty.yaml", "--out", OUT], ["empty.yaml", "empty", "mapping"]),
    ("comments only", ["run", "{tmp}/comments.yaml", "--out", OUT], ["comments.yaml", "empty"]),
    ("unknown top key", _run(*_set("durations=1")), ["durations", "unknown field"]),
    ("unknown nested key", _run(*_set("station.payload.mass=1")), ["station.payload.mass", "unknown field"]),
    ("unknown controller key", _run(*_set("controller.kp=[1,1,1,1,1,1]")), ["controller.kp", "unknown field"]),
    ("set without =", _run("--set", "duration_s"), ["duration_s", "key=value"]),
    ("set YAML syntax", _run(*_set("controller.k=[1,2")), ["controller.k", "YAML syntax"]),
    ("mapping set to scalar", _run(*_set("station.payload=1")), ["station.payload", "mapping"]),
    ("scalar set to mapping", _run(*_set("duration_s={a: 1}")), ["duration_s", "allowed a number"]),
    ("list set to scalar", _run(*_set("controller.k=200")), ["controller.k", "list of numbers"]),
    ("string for number", _run(*_set("duration_s=abc")), ["duration_s", "'abc'"]),
    ("string in a list", _run(*_set("controller.k_s=[1,2,a,4,5,6]")), ["controller.k_s[2]", "'a'"]),
    ("bool for number", _run(*_set("log_period_s=true")), ["log_period_s", "allowed a number"]),
    ("number for bool", _run(*_set("station.force_sensor.tare=1")), ["station.force_sensor.tare", "true or false"]),
    ("unknown controller tag", _run(*_set("controller=!Nope {}")), ["controller", "!Nope", "allowed"]),
    ("unknown trajectory tag", _run(*_set("trajectory=!Spiral {}")), ["trajectory", "!Spiral"]),
    ("gain length", _run(*_set("controller.k_s=[1,2,3]")), ["controller.k_s", "3 values", "allowed 6"]),
    ("negative gain", _run(*_set("controller.k_nd=[1,1,1,1,1,-1]")), ["controller.k_nd[5]", "-1"]),
    ("nan gain", _run(*_set("controller.k=[.nan,1,1,1,1,1]")), ["controller.k[0]", "nan"]),
    ("inf gain", _run(*_set("controller.k_i=[1,1,1,1,1,.inf]")), ["controller.k_i[5]", "inf"]),
    ("bad integrator", _run(*_set("controller.integrator=rk5")), ["controller.integrator", "'rk5'", "'rk4'"]),
    ("bad estimation error", _run(*_set("controller.estimation_error=approx")), ["controller.estimation_error", "approx"]),
    ("bad velocity source", _run(*_set("controller.velocity_source=radar")), ["controller.velocity_source", "radar"]),
    ("zero estimator time", _run(*_set("controller.velocity_source_tuning.acceleration_time_s=0")), ["controller.velocity_source_tuning.acceleration_time_s", "0"]),
    ("NaN estimator scale", _run(*_set("controller.velocity_source_tuning.acceleration_scale_rad_s2=.nan"), scenario="ch8_oc_damping"), ["controller.velocity_source_tuning.acceleration_scale_rad_s2", "nan"]),
    ("cutoff at Nyquist", _run(*_set("controller.filter_cutoff_hz=500")), ["controller.filter_cutoff_hz", "500"]),
    ("negative cutoff", _run(*_set("controller.filter_cutoff_hz=-5")), ["controller.filter_cutoff_hz", "-5"]),
    ("q_hat offset length", _run(*_set("controller.initial_q_hat_offset_rad=[0,0]")), ["controller.initial_q_hat_offset_rad", "2 values"]),
    ("negative duration set", _run(*_set("duration_s=-1")), ["duration_s", "-1"]),
    ("zero duration set", _run(*_set("duration_s=0")), ["duration_s", "0"]),
    ("nan duration set", _run(*_set("duration_s=.nan")), ["duration_s", "nan"]),
    ("inf duration set", _run(*_set("duration_s=.inf")), ["duration_s", "inf"]),
    ("huge duration set", _run(*_set("duration_s=1e300")), ["duration_s", "1e+300"]),
    ("--duration negative", _run("--duration", "-1"), ["--duration", "-1"]),
    ("--duration zero", _run("--duration", "0"), ["--duration", "0"]),
    ("--duration nan", _run("--duration", "nan"), ["--duration", "nan"]),
    ("--duration inf", _run("--duration", "inf"), ["--duration", "inf"]),
    ("--duration below the log period", _run("--duration", "0.0001"), ["duration_s", "0.0001", "log_period_s"]),
    ("--duration text", _run("--duration", "ten"), ["--duration", "ten"]),
    ("log period zero", _run(*_set("log_period_s=0")), ["log_period_s", "0"]),
    ("log period inf", _run(*_set("log_period_s=.inf")), ["log_period_s", "inf"]),
    ("log period tiny", _run(*_set("log_period_s=1e-12")), ["log_period_s", "1e-12"]),
    ("error window length", _run(*_set("metrics.error_window_s=[1]")), ["metrics.error_window_s", "1 values"]),
    ("error window order", _run(*_set("metrics.error_window_s=[5, 2]")), ["metrics.error_window_s", "t1 > t0"]),
    ("error window nan", _run(*_set("metrics.error_window_s=[.nan, -1]")), ["metrics.error_window_s[0]", "nan"]),
    ("plant step not divisor", _run(*_set("station.plant_time_step_s=0.0003")), ["station.plant_time_step_s", "0.0003"]),
    ("plant step nan", _run(*_set("station.plant_time_step_s=.nan")), ["station.plant_time_step_s", "nan"]),
    ("plant step negative", _run(*_set("station.plant_time_step_s=-0.001")), ["station.plant_time_step_s", "-0.001"]),
    ("control period inf", _run(*_set("station.control_period_s=.inf")), ["station.control_period_s", "inf"]),
    ("command delay too long", _run(*_set("station.command_delay_s=0.002")), ["station.command_delay_s", "0.002"]),
    ("command delay nan", _run(*_set("station.command_delay_s=.nan")), ["station.command_delay_s", "nan"]),
    ("start pose length", _run(*_set("station.initial_q_rad=[0,0,0]")), ["station.initial_q_rad", "3 values"]),
    ("start pose beyond limits", _run(*_set("station.initial_q_rad=[0,0.785,-3.14,0,-0.785,10]")), ["station.initial_q_rad", "joint limits"]),
    ("start pose nan", _run(*_set("station.initial_q_rad=[0,.nan,0,0,0,0]")), ["station.initial_q_rad[1]", "nan"]),
    ("start pose singular", _run(*_set("station.initial_q_rad=[0, 0.785, -3.14159, 0, 0, 0]")), ["station.initial_q_rad", "cond(J)", "joint 5"]),
    ("torque limit zero", _run(*_set("station.torque_limit_Nm=[56,97,48,21,20,0]")), ["station.torque_limit_Nm[5]", "0"]),
    ("torque limit length", _run(*_set("station.torque_limit_Nm=[1,1,1,1,1]")), ["station.torque_limit_Nm", "5 values"]),
    ("contact approximation", _run(*_set("station.discrete_contact_approximation=fast")), ["station.discrete_contact_approximation", "fast"]),
    ("unknown robot", _run(*_set("station.robot=kuka")), ["station.robot", "kuka", "puma560"]),
    ("friction preset", _run(*_set("station.friction.preset=sticky")), ["station.friction.preset", "sticky"]),
    ("bristle frequency zero", _run(*_set("station.friction.bristle_frequency_hz=0")), ["station.friction.bristle_frequency_hz", "0"]),
    ("bristle frequency too high", _run(*_set("station.friction.bristle_frequency_hz=5000")), ["bristle_frequency_hz", "5000"]),
    ("friction viscous negative", _run(*_set("station.friction.parameters={viscous: [1,1,1,1,1,-1]}")), ["station.friction.parameters.viscous[5]", "-1"]),
    ("friction decay zero", _run(*_set("station.friction.parameters={viscous: [1, 1, 1, 1, 1, 1], coulomb: [1, 1, 1, 1, 1, 1], static: [0, 0, 0, 0, 0, 0], decay: 0}")), ["station.friction.parameters.decay", "0"]),
    ("encoder counts zero", _run(*_set("station.encoders.counts_per_degree=[0,1,1,1,1,1]")), ["station.encoders.counts_per_degree[0]", "0"]),
    ("encoder noise negative", _run(*_set("station.encoders.noise_std_counts=-1")), ["station.encoders.noise_std_counts", "-1"]),
    ("encoder seed negative", _run(*_set("station.encoders.seed=-3")), ["station.encoders.seed", "-3"]),
    ("encoder seed float", _run(*_set("station.encoders.seed=1.5")), ["station.encoders.seed", "1.5"]),
    ("sensor noise nan", _run(*_set("station.force_sensor.noise_std_force_N=.nan")), ["station.force_sensor.noise_std_force_N", "nan"]),
    ("sensor cutoff negative", _run(*_set("station.force_sensor.cutoff_hz=-1")), ["station.force_sensor.cutoff_hz", "-1"]),
    ("payload mass nan", _run(*_set("station.payload.mass_kg=.nan")), ["station.payload.mass_kg", "nan"]),
    ("payload mass inf", _run(*_set("station.payload.mass_kg=.inf")), ["station.payload.mass_kg", "inf"]),
    ("payload mass negative", _run(*_set("station.payload.mass_kg=-1")), ["station.payload.mass_kg", "-1"]),
    ("payload position length", _run(*_set("station.payload.p_TC_m=[0,0]")), ["station.payload.p_TC_m", "2 values"]),
    ("uncertainty relative 1", _run(*_set("station.uncertainty.random_relative=1.0")), ["station.uncertainty.random_relative", "1"]),
    ("uncertainty scale zero", _run(*_set("station.uncertainty.mass_scale=[1,1,0,1,1,1]")), ["station.uncertainty.mass_scale[2]", "0"]),
    ("surface stiffness inf", _run(*_set("station.surface.enabled=true", "station.surface.stiffness_N_per_m=.inf")), ["station.surface.stiffness_N_per_m", "inf"]),
    ("surface stiffness zero", _run(*_set("station.surface.enabled=true", "station.surface.stiffness_N_per_m=0")), ["station.surface.stiffness_N_per_m", "0"]),
    ("surface height nan", _run(*_set("station.surface.enabled=true", "station.surface.height_m=.nan")), ["station.surface.height_m", "nan"]),
    ("surface friction negative", _run(*_set("station.surface.enabled=true", "station.surface.friction_coefficient=-0.1")), ["station.surface.friction_coefficient", "-0.1"]),
    ("circle amplitude negative", _run(*_set("trajectory.amplitude_m=-0.01")), ["trajectory.amplitude_m", "-0.01"]),
    ("circle frequency zero", _run(*_set("trajectory.frequency_hz=0")), ["trajectory.frequency_hz", "0"]),
    ("circle axes", _run(*_set("trajectory.axes=xz")), ["trajectory.axes", "xz"]),
    ("waypoint length", _run(*_set("trajectory=!Waypoints {times_s: [1], offsets_m: [[0, 0]]}")), ["trajectory.offsets_m[0]", "2 values"]),
    ("waypoint times order", _run(*_set("trajectory=!Waypoints {times_s: [1, 0.5], offsets_m: [[0,0,0],[0,0,0]]}")), ["trajectory.times_s[1]", "increasing"]),
    ("ideal gains", _run(*_set("controller.natural_frequency_hz=-1"), scenario="reference_ideal"), ["controller.natural_frequency_hz", "-1"]),
    ("adaptation law", _run(*_set("controller.friction.law=filtered"), scenario="ch5_adaptive"), ["controller.friction.law", "filtered"]),
    ("adaptation gain length", _run(*_set("controller.friction.K_ad=[1,2]"), scenario="ch5_adaptive"), ["K_ad", "2 values"]),
    ("theta initial nan", _run(*_set("controller.friction.theta_hat_initial=[.nan]"), scenario="ch5_adaptive"), ["theta_hat_initial", "1 values"]),
    ("filtered K_f mismatch", _run(*_set("controller.K_f=[1,1,1,1,1,1]"), scenario="ch6_adaptive"), ["controller.friction.K_f", "controller.K_f"]),
    ("filtered k zero", _run(*_set("controller.k=0"), scenario="ch6_adaptive"), ["controller.k", "0"]),
    ("sigma beyond 1", _run(*_set("controller.sigma_F=[1,1,2]"), scenario="ch8_oc_damping"), ["controller.sigma_F[2]", "2"]),
    ("desired force length", _run(*_set("controller.desired_force_P={times_s: [0], values_N: [[0,-10]]}"), scenario="ch8_oc_damping"), ["controller.desired_force_P.values_N[0]", "2 values"]),
    ("force profile nan", _run(*_set("controller.desired_force_P={times_s: [0], values_N: [[0, 0, .nan]]}"), scenario="ch8_oc_damping"), ["controller.desired_force_P.values_N[0][2]", "nan"]),
    ("impact threshold nan", _run(*_set("controller.impact.contact_threshold_N=.nan"), scenario="ch8_oc_damping"), ["controller.impact.contact_threshold_N", "nan"]),
    ("impact reimpact below settle", _run(*_set("controller.impact.reimpact_threshold_N=10"), scenario="ch8_oc_damping"), ["controller.impact.reimpact_threshold_N", "10"]),
    ("damping flag", _run(*_set("controller.damping_enabled=maybe"), scenario="ch8_oc_damping"), ["controller.damping_enabled", "maybe"]),
    ("ch9 with BD", _run(*_set("controller.velocity_source=backward_difference"), scenario="ch9_adaptive"), ["controller.friction", "observer"]),
    ("task frame roll beyond 180", _run(*_set("task_frame.rpy_deg=[200, 0, 0]")), ["task_frame.rpy_deg[0]", "200", ">= -180 and <= 180", "deg"]),
    ("task frame length", _run(*_set("task_frame.rpy_deg=[10, 0]")), ["task_frame.rpy_deg", "2 values", "allowed 3"]),
    ("task frame pitch nan", _run(*_set("task_frame.rpy_deg=[0, .nan, 0]"), scenario="ch8_oc_tilted10"), ["task_frame.rpy_deg[1]", "nan"]),
    ("task frame turn zero", _run(*_set("task_frame.turn_s=0"), scenario="ch8_oc_tilted10"), ["task_frame.turn_s", "0", "> 0 and <= 60"]),
    ("task frame turn huge", _run(*_set("task_frame.turn_s=100"), scenario="ch8_oc_tilted10"), ["task_frame.turn_s", "100", "<= 60"]),
    ("weight payload negative", _run(*_set("controller.tool_weight_compensation.payload_mass_kg=-1"), scenario="ch8_oc_damping"), ["controller.tool_weight_compensation.payload_mass_kg", "-1", ">= 0 and <= 10"]),
    ("weight payload inf", _run(*_set("controller.tool_weight_compensation.payload_mass_kg=.inf"), scenario="ch8_oc_tilted10"), ["controller.tool_weight_compensation.payload_mass_kg", "inf"]),
    ("weight payload centre length", _run(*_set("controller.tool_weight_compensation.payload_p_TC_m=[0, 0]"), scenario="ch8_oc_tilted10"), ["controller.tool_weight_compensation.payload_p_TC_m", "2 values"]),
    ("weight payload centre far", _run(*_set("controller.tool_weight_compensation.payload_p_TC_m=[0, 0, 2]"), scenario="ch8_oc_tilted10"), ["controller.tool_weight_compensation.payload_p_TC_m[2]", "2", "<= 1"]),
    ("out is a file", ["run", "ch4_roc", "--out", "{tmp}/a_file"], ["--out", "a_file", "is a file"]),
    ("out below a file", ["run", "ch4_roc", "--out", "{tmp}/a_file/run"], ["--out", "a_file", "is a file"]),
    ("out unwritable", ["run", "ch4_roc", "--out", "/proc/drake_osc_out/run"], ["--out", "/proc/drake_osc_out/run"]),
]

FILE_CASES = [
    ("YAML syntax in file", "duration_s: 1\nstation:\n  payload: {mass_kg: 1\n", ["bad.yaml:4", "YAML syntax"]),
    ("duplicate key", "duration_s: 1\nduration_s: 2\n", ["bad.yaml:2", "duration_s", "twice"]),
    ("duplicate nested key", "station:\n  payload:\n    mass_kg: 1\n    mass_kg: 2\n", ["bad.yaml:4", "mass_kg", "twice"]),
    ("not a mapping", "- 1\n- 2\n", ["bad.yaml", "mapping"]),
    ("unknown key in file", "duration_s: 1\nstaton: {}\n", ["bad.yaml", "staton", "unknown field"]),
    ("scalar for list in file", "controller: !ObserverController\n  k: 200\n", ["bad.yaml", "controller.k", "200"]),
    ("text for number in file", "controller: !ObserverController\n  k_s: abc\n", ["bad.yaml", "controller.k_s", "abc"]),
    ("mapping for scalar in file", "station:\n  payload: 1\n", ["bad.yaml", "station.payload", "mapping"]),
]

OTHER_CASES = [
    ("experiment unknown", ["experiment", "table_99"], ["table_99", "known"]),
    ("experiment out is a file", ["experiment", "gain_vibration", "--quick", "--out", "{tmp}/a_file"], ["--out", "is a file"]),
    ("reproduce jobs zero", ["reproduce", "--quick", "--jobs", "0", "--out", OUT], ["--jobs", "0"]),
    ("reproduce unknown only", ["reproduce", "--quick", "--only", "nope", "--out", OUT], ["nope"]),
    ("reproduce report-only missing", ["reproduce", "--report-only", "--out", "{tmp}/missing_dir"], ["--report-only", "missing_dir"]),
    ("plot missing dir", ["plot", "{tmp}/missing_run"], ["missing_run", "no such directory"]),
    ("plot no files", ["plot", "{tmp}/empty_dir"], ["empty_dir", "metrics.json"]),
    ("plot corrupt log", ["plot", "{tmp}/corrupt_log"], ["log.npz", "not a readable log"]),
    ("plot corrupt metrics", ["plot", "{tmp}/corrupt_metrics"], ["metrics.json", "not a readable metrics"]),
    ("plot empty log", ["plot", "{tmp}/empty_log"], ["log.npz", "empty"]),
    ("replay corrupt log", ["replay", "{tmp}/corrupt_log"], ["log.npz", "not a readable log"]),
    ("replay missing dir", ["replay", "{tmp}/missing_run"], ["missing_run"]),
    ("graph negative depth", ["graph", "ch4_roc", "--max-depth", "-1"], ["--max-depth", "-1"]),
    ("graph unknown scenario", ["graph", "ch99"], ["ch99", "known"]),
    ("graph bad set", ["graph", "ch4_roc", "--set", "controller.k=1"], ["controller.k", "list"]),
    ("no command", [], ["required"]),
    ("unknown command", ["fly"], ["fly"]),
    ("unknown option", ["run", "ch4_roc", "--fast"], ["--fast"]),
]


@pytest.fixture
def workspace(tmp_path):
    """Files and directories the cases point to."""
    (tmp_path / "dir.yaml").mkdir()
    (tmp_path / "empty.yaml").write_text("")
    (tmp_path / "comments.yaml").write_text("# a scenario to be written\n")
    (tmp_path / "a_file").write_text("not a directory\n")
    (tmp_path / "empty_dir").mkdir()
    for name in ("corrupt_log", "corrupt_metrics", "empty_log"):
        (tmp_path / name).mkdir()
    (tmp_path / "corrupt_log" / "metrics.json").write_text("{}")
    (tmp_path / "corrupt_log" / "log.npz").write_bytes(b"PK\x03\x04 half a file")
    (tmp_path / "corrupt_metrics" / "metrics.json").write_text('{"status": "o')
    np.savez(tmp_path / "corrupt_metrics" / "log.npz", a=np.zeros(1),
             **{"a.t": np.zeros(1)})
    (tmp_path / "empty_log" / "metrics.json").write_text(json.dumps({"status": "error"}))
    np.savez(tmp_path / "empty_log" / "log.npz", **{"q_measured": np.zeros((6, 0)),
                                                    "q_measured.t": np.zeros(0)})
    return tmp_path


def _snapshot(directory):
    return sorted(os.path.relpath(os.path.join(root, name), directory)
                  for root, dirs, files in os.walk(directory)
                  for name in dirs + files)


def _no_simulation(*args, **kwargs):
    raise AssertionError("bad input must be found before simulating")


def _check_contract(argv, words, workspace, capsys, monkeypatch):
    monkeypatch.chdir(workspace)
    monkeypatch.setattr("drake_osc.run.runner.simulate", _no_simulation)
    before = _snapshot(workspace)
    argv = [a.replace("{tmp}", str(workspace)) for a in argv]
    try:
        code = cli.main(argv)
    except SystemExit as e:  # argparse's own errors
        code = e.code
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert code == 2, captured.err
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("drake-osc: error: ")
    assert "Traceback" not in captured.err
    for word in words:
        assert word in lines[0], f"{word!r} not in {lines[0]!r}"
    assert _snapshot(workspace) == before, "bad input must write nothing"


@pytest.mark.parametrize("argv, words", [c[1:] for c in RUN_CASES + OTHER_CASES],
                         ids=[c[0] for c in RUN_CASES + OTHER_CASES])
def test_bad_input_is_one_line_and_exit_2(argv, words, workspace, capsys,
                                           monkeypatch):
    _check_contract(argv, words, workspace, capsys, monkeypatch)


@pytest.mark.parametrize("text, words", [c[1:] for c in FILE_CASES],
                         ids=[c[0] for c in FILE_CASES])
def test_bad_scenario_file_is_one_line_and_exit_2(text, words, workspace,
                                                  capsys, monkeypatch):
    (workspace / "bad.yaml").write_text(text)
    _check_contract(["run", "{tmp}/bad.yaml", "--out", OUT], words, workspace,
                    capsys, monkeypatch)


def test_a_file_that_is_not_utf8(workspace, capsys, monkeypatch):
    (workspace / "bad.yaml").write_bytes(b"duration_s: 1\ndescription: \xff\n")
    _check_contract(["run", "{tmp}/bad.yaml", "--out", OUT],
                    ["bad.yaml", "UTF-8"], workspace, capsys, monkeypatch)


def test_the_table_is_large():
    assert len(RUN_CASES) + len(FILE_CASES) + len(OTHER_CASES) + 1 >= 80
