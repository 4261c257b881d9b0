"""The fast path (`controller.fused: true`, systems.fused_controller)
equals the composed loop: the same plant trajectory, the same velocity
estimate, the same metrics, for each stack it covers and each velocity
source."""

import numpy as np
import pytest

from drake_osc.run import runner
from drake_osc.run.scenario import ScenarioError, build_closed_loop, load_scenario
from drake_osc.systems.friction_adapter import (FrictionAdaptation,
                                                FrictionAdaptationConfig)
from drake_osc.systems.fused_force_motion import FusedForceMotionController
from drake_osc.systems.fused_controller import (
    FilteredAdaptiveLaw, FilteredFriction, FusedTaskSpaceController,
    ObservedFriction, ObserverBasedLaw)
from drake_osc.systems.velocity_estimators import (BackwardDifferenceSource,
                                                   ObserverSource)

# scenario -> the composed loop's log of the joint velocity estimate
STACKS = {"ch3_oc": "observer.qdot_hat", "ch4_roc": "observer.qdot_hat",
          "ch3_bd": "backward_difference.qdot_filtered",
          "ch4_bd": "backward_difference.qdot_filtered",
          "ch5_adaptive": "observer.qdot_hat",
          "ch6_adaptive": "backward_difference.qdot_filtered",
          "ch7_adaptive": "observer.qdot_hat"}
TOLERANCE = 1e-12  # the issue's: equal up to round-off, on any CPU
DURATION = ["duration_s=0.4", "metrics.error_window_s=[0.1, -1]"]


def _runs(name):
    return {fused: runner.run(load_scenario(
        name, DURATION + [f"controller.fused={str(fused).lower()}"]), name=name)
        for fused in (False, True)}


@pytest.mark.parametrize("name", sorted(STACKS))
def test_fused_equals_composed(name):
    runs = _runs(name)
    composed, fused = runs[False], runs[True]
    assert composed.metrics["status"] == fused.metrics["status"] == "ok"
    assert isinstance(fused.loop.systems["controller"], FusedTaskSpaceController)
    assert "observer" not in fused.loop.systems
    for key in ("cheat.state", "cheat.actuation_applied", "q_measured"):
        np.testing.assert_allclose(fused.logs[key][1], composed.logs[key][1],
                                   rtol=0, atol=TOLERANCE, err_msg=key)
    np.testing.assert_allclose(fused.logs["controller.qdot_hat"][1],
                               composed.logs[STACKS[name]][1], rtol=0,
                               atol=TOLERANCE)
    for port in ("tracking_error", "F_command"):
        np.testing.assert_allclose(fused.logs[f"controller.{port}"][1],
                                   composed.logs[f"controller.{port}"][1],
                                   rtol=0, atol=TOLERANCE, err_msg=port)
    for figure in ("max_abs_position_error_mm", "max_abs_orientation_error_deg",
                   "velocity_rms_error", "max_abs_torque_Nm"):
        np.testing.assert_allclose(fused.metrics[figure],
                                   composed.metrics[figure], rtol=0,
                                   atol=TOLERANCE, err_msg=figure)
    if "friction_adapter" in composed.loop.systems:  # ch. 5-7: θ̂ and τ̂_f too
        for port in ("theta_hat", "tau_f_hat", "f_hat"):
            np.testing.assert_allclose(
                fused.logs[f"controller.{port}"][1],
                composed.logs[f"friction_adapter.{port}"][1], rtol=0,
                atol=TOLERANCE, err_msg=port)
        for block, values in composed.metrics["friction_theta_hat"].items():
            np.testing.assert_allclose(fused.metrics["friction_theta_hat"][block],
                                       values, rtol=0, atol=TOLERANCE)


# The contact stacks (systems.fused_force_motion): 1 s runs, through the
# approach, the impact (ch. 8 at 0.58 s), damping and the sigmoid return.
CONTACT_STACKS = {"ch8_oc_damping": "observer.qdot_hat",
                  "ch8_bd_damping": "backward_difference.qdot_filtered",
                  "ch9_adaptive": "observer.qdot_hat"}
CONTACT_DURATION = ["duration_s=1.0", "metrics.error_window_s=[0.1, -1]"]
# composed log -> the fused controller's
CONTACT_LOGS = {"impact_switch.mode": "controller.mode",
                "impact_switch.blend": "controller.blend",
                **{f"controller.{port}": f"controller.{port}" for port in (
                    "F_command", "F_observer", "tracking_error", "force_error",
                    "f_contact")}}


def _numbers(value, prefix=""):
    """{path: float} of every number in a metrics dict."""
    if isinstance(value, dict):
        return {k: v for key, item in value.items()
                for k, v in _numbers(item, f"{prefix}{key}.").items()}
    if isinstance(value, (list, tuple)):
        return {k: v for i, item in enumerate(value)
                for k, v in _numbers(item, f"{prefix}{i}.").items()}
    return {prefix[:-1]: value}


@pytest.mark.parametrize("name", sorted(CONTACT_STACKS))
def test_fused_contact_stack_equals_composed(name):
    runs = {fused: runner.run(load_scenario(
        name, CONTACT_DURATION + [f"controller.fused={str(fused).lower()}"]),
        name=name) for fused in (False, True)}
    composed, fused = runs[False], runs[True]
    assert isinstance(fused.loop.systems["controller"],
                      FusedForceMotionController)
    assert set(np.unique(composed.logs["impact_switch.mode"][1])) == {0, 1, 2}
    for key in ("cheat.state", "cheat.actuation_applied", "q_measured",
                "cheat.f_contact_W", "F_S"):
        np.testing.assert_allclose(fused.logs[key][1], composed.logs[key][1],
                                   rtol=0, atol=TOLERANCE, err_msg=key)
    for key, fused_key in {**CONTACT_LOGS, CONTACT_STACKS[name]:
                           "controller.qdot_hat"}.items():
        np.testing.assert_allclose(fused.logs[fused_key][1],
                                   composed.logs[key][1], rtol=0,
                                   atol=TOLERANCE, err_msg=key)
    figures = _numbers(composed.metrics)
    assert figures.keys() == _numbers(fused.metrics).keys()
    for path, value in _numbers(fused.metrics).items():
        if path in ("wall_time_s", "realtime_factor"):
            continue
        if isinstance(value, float):
            assert abs(value - figures[path]) <= TOLERANCE, path
        else:
            assert value == figures[path], path


def test_fused_is_one_system_with_one_update_between_the_encoders_and_drives():
    loop = build_closed_loop(load_scenario("ch4_roc", [
        "controller.fused=true", "controller.monitor_backward_difference=false"]))
    fused = loop.systems["controller"]
    assert set(loop.systems) == {"controller", "logged_outputs",
                                 "velocity_estimate"}
    assert [fused.get_input_port(i).get_name()
            for i in range(fused.num_input_ports())] == ["q_measured"]
    assert {fused.get_output_port(i).get_name()
            for i in range(fused.num_output_ports())} == {
        "actuation", "tracking_error", "F_command", "xdot_hat", "qdot_hat",
        "x_tilde", "logged"}
    timing = fused.GetUniquePeriodicDiscreteUpdateAttribute()  # one update
    assert timing.period_sec() == 1e-3 and timing.offset_sec() == 0.0


@pytest.mark.parametrize("name", ["ch5_adaptive", "ch9_adaptive"])
def test_the_logged_output_is_the_others_side_by_side_and_one_logger(name):
    """"logged" holds every output but the actuation in logged_layout()'s
    rows, and a run logs it once (its loggers of the controller are views
    of one VectorLogSink)."""
    from pydrake.systems.analysis import Simulator
    loop = build_closed_loop(load_scenario(name, ["controller.fused=true"]))
    fused = loop.systems["controller"]
    layout = fused.logged_layout()
    assert set(layout) == {fused.get_output_port(i).get_name()
                           for i in range(fused.num_output_ports())} - {
        "actuation", "logged"}
    simulator = Simulator(loop.diagram)
    simulator.AdvanceTo(0.0305)
    context = fused.GetMyContextFromRoot(simulator.get_context())
    logged = fused.GetOutputPort("logged").Eval(context)
    for port, rows in layout.items():
        np.testing.assert_array_equal(logged[rows],
                                      fused.GetOutputPort(port).Eval(context))
    sinks = {loop.loggers[f"controller.{port}"].logger for port in layout}
    assert len(sinks) == 1
    log = loop.loggers["controller.xdot_hat"].FindLog(simulator.get_context())
    assert log.data().shape == (6, log.num_samples()) and log.num_samples() > 30


def test_a_source_the_fast_path_lacks_is_named():
    with pytest.raises(ScenarioError, match=r"controller\.fused.*'kalman'"):
        load_scenario("ch4_roc", ["controller.fused=true",
                                  "controller.velocity_source=kalman"]).validate()


def test_sources_check_their_arguments():
    with pytest.raises(ValueError, match=r"ObserverSource\.k"):
        ObserverSource(k=[1.0] * 5, time_step=1e-3)
    with pytest.raises(ValueError, match=r"ObserverSource\.integrator"):
        ObserverSource(k=[1.0] * 6, integrator="midpoint", time_step=1e-3)
    with pytest.raises(ValueError, match="BackwardDifferenceSource.*cutoff"):
        BackwardDifferenceSource(cutoff_hz=600.0, time_step=1e-3)


def test_a_law_takes_only_the_sources_and_the_adaptation_it_has(tmp_path):
    from drake_osc.run.front_end import task_space_setup
    from drake_osc.station.builder import StationConfig, make_station

    setup = task_space_setup(make_station(StationConfig()))
    source = ObserverSource(k=[100.0] * 6, time_step=1e-3)
    filtered = FilteredAdaptiveLaw(k=50.0, K_f=[30.0] * 6)
    observed = FrictionAdaptation(FrictionAdaptationConfig(
        law="observed", K_ad=[1.0] * 3), 1e-3)

    def build(**parts):
        return FusedTaskSpaceController(time_step=1e-3, model=setup.model,
                                        trajectory=setup.trajectory, **parts)

    with pytest.raises(ValueError, match="source = .*FilteredAdaptiveLaw "
                                         "BackwardDifferenceSource"):
        build(law=filtered, source=source)
    with pytest.raises(ValueError, match="ObservedFriction needs the "
                                         "ObserverSource"):
        build(law=ObserverBasedLaw(k_s=[1.0] * 6, k_nd=[1.0] * 6),
              source=BackwardDifferenceSource(cutoff_hz=100.0, time_step=1e-3),
              friction=ObservedFriction(observed))
    with pytest.raises(ValueError, match="law 'filtered'"):
        FilteredFriction(observed)
    with pytest.raises(ValueError, match="law = "):
        build(law=object(), source=source)


def test_the_fast_path_with_drakes_calls_agrees_with_the_compiled_terms(
        monkeypatch):
    """A model the compiled terms cannot take (here forced) keeps Drake's
    calls, and the fast path then ticks by begin + velocity_terms_at: its 0.5 s
    run of ch5_adaptive agrees with the compiled one to 1e-9 (free motion:
    the two orders of summation differ in the last bits only)."""
    from drake_osc.math import opspace, serial_chain

    def runs():
        result = runner.run(load_scenario("ch5_adaptive", [
            "controller.fused=true", "duration_s=0.5"]), name="ch5_adaptive")
        return result.metrics, result.logs["controller.qdot_hat"][1]

    compiled_metrics, compiled = runs()

    def unsupported(*args):
        raise serial_chain.UnsupportedChain("forced by the test")

    monkeypatch.setattr(opspace.SerialChain, "from_plant", unsupported)
    drake_metrics, drake = runs()
    assert drake_metrics["status"] == compiled_metrics["status"] == "ok"
    np.testing.assert_allclose(drake, compiled, rtol=0.0, atol=1e-9)
