"""Thesis-style figures: which apply to which run, and that they are written."""

import os
import subprocess
import sys

import numpy as np
import pytest

from drake_osc.viz import plotting
from drake_osc.run.runner import run, write_outputs
from drake_osc.run.scenario import ScenarioError, load_scenario, scenario_names

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _is_png(path):
    with open(path, "rb") as f:
        return f.read(8) == PNG_MAGIC


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "drake_osc.cli", *args],
                          check=False, capture_output=True, text=True, cwd=ROOT,
                          timeout=600)


def test_run_plot_writes_the_figures_that_apply(tmp_path):
    out = tmp_path / "run"
    result = _cli("run", "ch3_oc", "--duration", "0.5", "--out", str(out),
                  "--set", "controller.monitor_backward_difference=true", "--plot")
    assert result.returncode == 0, result.stderr
    for name in ("tracking_errors.png", "velocities_observed_vs_filtered.png",
                 "pseudo_velocity_errors.png", "velocity_estimate_errors.png"):
        assert _is_png(out / name), name
    # No adapter, no surface: those figures do not apply.
    assert not (out / "friction_coefficients.png").exists()
    assert not (out / "contact_force.png").exists()
    # The resolved scenario is saved and repeats the run.
    saved = load_scenario(str(out / "scenario.yaml"))
    assert saved == load_scenario("ch3_oc", [
        "duration_s=0.5", "controller.monitor_backward_difference=true"])


def test_plot_command_on_a_run_directory(tmp_path):
    out = tmp_path / "run"
    assert _cli("run", "ch3_bd", "--duration", "0.3", "--out", str(out)
                ).returncode == 0
    figures = tmp_path / "figures"
    result = _cli("plot", str(out), "--out", str(figures))
    assert result.returncode == 0, result.stderr
    written = sorted(os.path.basename(p) for p in result.stdout.split())
    # BD alone: no observer to compare with, but errors and velocity vs truth.
    assert written == ["pseudo_velocity_errors.png", "tracking_errors.png",
                       "velocity_estimate_errors.png"]
    bad = _cli("plot", str(tmp_path / "nothing"))
    assert bad.returncode == 2 and "metrics.json" in bad.stderr


@pytest.fixture(scope="module")
def short_run():
    scenario = load_scenario("ch3_oc", ["duration_s=0.4",
                                        "trajectory.frequency_hz=0.5"])
    return run(scenario, name="ch3_oc")


def test_a_run_directory_gives_the_reference_it_followed_without_a_rebuild(
        tmp_path, short_run, monkeypatch):
    """No scenario.yaml, and a trajectory diagrams/ch3_oc.yaml does not have
    (0.5 Hz): the figures still read the task the run followed, from its
    log, and nothing is built again."""
    import drake_osc.run.scenario as scenario_module
    from drake_osc.run import metrics as M

    def no_rebuild(*args, **kwargs):
        raise AssertionError("the loop was built again")

    monkeypatch.setattr(scenario_module, "build_closed_loop", no_rebuild)
    write_outputs(str(tmp_path), short_run.metrics, short_run.logs)
    data = plotting.run_data(str(tmp_path))
    assert data.trajectory is not None and data.scenario is None
    times, x = data.logs["cheat.state"]
    errors = M.tracking_errors(data.control_plant, data.tool_tip_frame,
                               data.trajectory, times, x[:6])
    window = short_run.metrics["error_window_s"]
    mask = (times >= window[0] - 1e-9) & (times <= window[1] + 1e-9)
    assert np.allclose(M.max_abs_errors(errors, mask)[0],
                       short_run.metrics["max_abs_position_error_mm"],
                       rtol=0, atol=1e-12)
    assert _is_png(plotting.plot_pseudo_velocity_errors(
        data, str(tmp_path / "p.png")))


def test_a_log_without_the_reference_falls_back_honestly(tmp_path, short_run):
    """A log.npz not written by runner.run (no reference.* keys): the figures
    that need x_d use the logged controller error or are skipped."""
    logs = {key: value for key, value in short_run.logs.items()
            if not key.startswith("reference.")}
    write_outputs(str(tmp_path), short_run.metrics, logs)
    data = plotting.run_data(str(tmp_path))
    assert data.trajectory is None
    assert any("no recorded reference" in note for note in data.notes)
    _, _, what = plotting.tracking_errors(data)
    assert "encoder" in what
    assert plotting.plot_pseudo_velocity_errors(data, str(tmp_path / "p.png")) \
        is None
    assert _is_png(plotting.plot_tracking_errors(data, str(tmp_path / "e.png")))


def test_thesis_bounds_only_for_the_exact_thesis_scenario(short_run,
                                                         monkeypatch):
    """The library draws no published bounds of its own; with the thesis'
    lookup registered, only for the exact thesis scenario."""
    from drake_osc.thesis.presets import (THESIS_TRACKING,
                                          register_tracking_maxima)

    exact = run(load_scenario("ch3_oc", ["duration_s=0.05"]), name="ch3_oc")
    monkeypatch.setattr(plotting, "PUBLISHED_MAXIMA", [])
    assert plotting.from_result(exact).published_max is None
    register_tracking_maxima()
    assert plotting.from_result(exact).published_max == THESIS_TRACKING["3.1"]["OC"]
    # The 0.5 Hz variant is not what Table 3.1 measured.
    assert plotting.from_result(short_run).published_max is None


def test_friction_figure_from_a_logged_theta_hat(tmp_path):
    times = np.arange(0.0, 2.0, 1e-3)
    theta = np.outer(np.linspace(0.1, 1.8, 18), 1 - np.exp(-times))
    true = {"viscous_Nms_per_rad": [1.0] * 6, "coulomb_Nm": [0.5] * 6,
            "static_Nm": [0.7] * 6}
    data = plotting.RunData({"friction_theta_true": true},
                            {"friction_adapter.theta_hat": (times, theta)})
    assert _is_png(plotting.plot_friction_coefficients(data,
                                                       str(tmp_path / "f.png")))
    no_adapter = plotting.RunData({}, {"observer.qdot_hat": (times, theta[:6])})
    assert plotting.plot_friction_coefficients(no_adapter,
                                               str(tmp_path / "g.png")) is None


def test_contact_figure_only_with_contact(tmp_path):
    times = np.arange(0.0, 1.0, 1e-3)
    f = np.zeros((3, times.size))
    data = plotting.RunData({}, {"cheat.f_contact_W": (times, f)})
    assert plotting.plot_contact_force(data, str(tmp_path / "none.png")) is None
    f[2, times >= 0.4] = -10.0 - 30.0 * np.exp(-(times[times >= 0.4] - 0.4) / 0.02)
    metrics = {"contact": True, "impact_time_s": 0.4, "force_impact_peak_N": -40.0,
               "settle_time_s": 0.1, "force_mean_N": -10.0, "force_min_N": -10.5,
               "force_max_N": -9.5}
    data = plotting.RunData(metrics, {"cheat.f_contact_W": (times, f)})
    assert _is_png(plotting.plot_contact_force(data, str(tmp_path / "c.png")))


def test_envelope_keeps_every_extreme():
    rng = np.random.default_rng(3)
    times = np.arange(100_000) * 1e-3
    values = rng.normal(size=times.size)
    t, y = plotting.envelope(times, values, max_points=1000)
    assert t.size <= 1000
    assert y.max() == values.max() and y.min() == values.min()
    assert np.all(np.diff(t) >= 0)
    _, short_y = plotting.envelope(times[:10], values[:10])
    assert np.array_equal(short_y, values[:10])


def test_plot_run_from_a_run_result(tmp_path, short_run):
    paths = plotting.plot_run(short_run, str(tmp_path))
    names = [os.path.basename(p) for p in paths]
    assert names == ["tracking_errors.png", "pseudo_velocity_errors.png",
                     "velocity_estimate_errors.png"]


@pytest.mark.parametrize("name", scenario_names())
def test_saved_scenario_reads_back_equal(tmp_path, name):
    """A run directory's scenario.yaml is the run's scenario, exactly."""
    from drake_osc.cli import save_scenario

    try:
        scenario = load_scenario(name, ["duration_s=0.25"])
    except ScenarioError as e:  # a shipped scenario that does not load: a bug
        pytest.fail(f"shipped scenario {name} does not load: {e}")
    path = save_scenario(scenario, str(tmp_path))
    assert load_scenario(path) == scenario


def test_contact_figure_follows_the_task_normal_and_the_force_profile(
        tmp_path):
    """A 5 -> 20 N ramp pressed into a surface tilted by 20°, the task in its
    frame: the figure shows the force along the surface normal and the
    desired ramp along it, not W's z against a constant."""
    scenario = load_scenario("ch8_oc_tilted10", [
        "station.surface.roll_deg=20", "task_frame.rpy_deg=[20, 0, 0]",
        "controller.desired_force_P={times_s: [1.0, 3.0], "
        "values_N: [[0, 0, -5], [0, 0, -20]]}"])
    n = np.array([0.0, -np.sin(np.radians(20)), np.cos(np.radians(20))])
    times = np.arange(0.0, 4.0, 1e-3)
    pressing = np.interp(times, [1.0, 3.0], [5.0, 20.0])
    f = -np.outer(n, pressing)  # the tool presses along -n
    f[:, times < 0.5] = 0.0
    from drake_osc.run.metrics import DESIRED_FORCE_LOG

    # What runner.recorded_reference writes into the run's log.
    f_d_W = scenario.controller.desired_force_W(
        times, scenario.task_frame.rotation_or_none())
    data = plotting.RunData({"contact": True, "impact_time_s": 0.5},
                            {"cheat.f_contact_W": (times, f),
                             DESIRED_FORCE_LOG: (times, f_d_W)},
                            scenario=scenario)
    t_impact, axis_name, series = plotting.contact_force_series(data)
    assert t_impact == 0.5 and "normal" in axis_name
    curves = {label: values for label, _, values, _, _ in series}
    true = curves["true contact force n·f (cheat.f_contact_W)"]
    desired = curves["desired n·f_d"]
    np.testing.assert_allclose(true[times >= 0.5], -pressing[times >= 0.5],
                               atol=1e-9)
    np.testing.assert_allclose(desired, -pressing, atol=1e-9)
    assert _is_png(plotting.plot_contact_force(data, str(tmp_path / "c.png")))
