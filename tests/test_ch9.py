"""Ch. 9: the ch. 8 force/motion loop with the ch. 5 friction adaptation."""

import pytest

from drake_osc.run.runner import run
from drake_osc.run.scenario import ScenarioError, build_closed_loop, load_scenario
from drake_osc.systems.reference_source import REFERENCE_PORTS


def _source(loop, system_name, input_name):
    """(system name, output port name) that feeds system_name.input_name."""
    system = loop.systems[system_name]
    port = system.GetInputPort(input_name)
    source, index = loop.diagram.connection_map()[(system, port.get_index())]
    return source.get_name(), source.get_output_port(index).get_name()


def test_ch9_loop_adds_the_adapter_feeding_observer_and_controller():
    loop = build_closed_loop(load_scenario("ch9_adaptive", ["duration_s=0.5"]))
    adapter = loop.systems["friction_adapter"]
    assert adapter.get_output_port_f_hat().size() == 6
    assert "friction_adapter.theta_hat" in loop.loggers
    # f̂ reaches both consumers, and the loop has no algebraic loop (it builds
    # and the observer's outputs do not depend on f̂).
    for consumer in ("observer", "controller"):
        assert _source(loop, consumer, "f_hat") == ("friction_adapter", "f_hat")
    # The controller's x_d comes from the loop's task reference; the adapter's
    # law "observed" (5.53) reads no reference.
    for port in REFERENCE_PORTS:
        assert _source(loop, "controller", port) == ("task_reference", port)
        assert not adapter.HasInputPort(port)
    observer = loop.systems["observer"]
    f_hat_index = observer.get_input_port_f_hat().get_index()
    for output in ("xdot_hat", "qdot_hat", "x_tilde"):
        assert not observer.HasDirectFeedthrough(
            f_hat_index, observer.GetOutputPort(output).get_index())


def test_ch9_run_reports_identified_friction():
    metrics = run(load_scenario("ch9_adaptive", ["duration_s=1.0"]),
                  name="ch9_adaptive").metrics
    assert metrics["status"] == "ok"
    assert set(metrics["friction_theta_hat"]) >= {"viscous_Nms_per_rad",
                                                  "coulomb_Nm", "static_Nm"}
    assert "friction_theta_true" in metrics


def test_ch9_needs_the_observer():
    with pytest.raises(ScenarioError, match=r"controller\.friction: .*needs "
                                            r"velocity_source 'observer', got "
                                            r"'backward_difference'"):
        load_scenario("ch9_adaptive", [
            "controller.velocity_source=backward_difference"]).validate()
