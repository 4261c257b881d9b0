"""The task-space front end (drake_osc.run.front_end): its ports as its
docstring lists them, the velocity source's gains required by name, and
clear errors for a wrong port, a source without a force input, a bad
trajectory and a singular start."""

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from drake_osc.thesis import presets as thesis
from drake_osc.run import front_end as fe
from drake_osc.math.trajectories import Hold, Waypoints
from drake_osc.station.builder import StationConfig, make_station


def _front(velocity, **kwargs):
    builder = DiagramBuilder()
    station = make_station(StationConfig(), builder=builder)
    return builder, fe.add_task_space_front_end(builder, station,
                                                velocity=velocity, **kwargs)


OBSERVER = fe.VelocitySourceConfig(kind="observer", k=list(thesis.OC_K))
BACKWARD = fe.VelocitySourceConfig(kind="backward_difference",
                                   filter_cutoff_hz=100.0)


@pytest.mark.parametrize("velocity", [OBSERVER, BACKWARD],
                         ids=["observer", "backward_difference"])
def test_every_listed_port_exists(velocity):
    _, front = _front(velocity)
    for name in front.OUTPUTS:
        assert front.output(name).get_name() == (
            "qdot_filtered" if (name == "qdot_hat" and velocity is BACKWARD)
            else name)
    assert front.input("actuation").size() == 6
    for name in front.OUTPUTS + front.INPUTS:
        assert f"| {name} |" in fe.__doc__, name
    assert front.velocity_estimate.startswith(velocity.kind + ".")


def test_force_input_only_for_force_driven_sources():
    _, observer = _front(OBSERVER)
    assert observer.input("F_command").size() == 6
    _, backward = _front(BACKWARD)
    with pytest.raises(fe.FrontEndError, match="integrates no force"):
        backward.input("F_command")
    with pytest.raises(fe.FrontEndError, match="'Gamma'.*has q_measured"):
        backward.output("Gamma")


@pytest.mark.parametrize("velocity, message", [
    (fe.VelocitySourceConfig(kind="observer"), r"velocity\.k is missing"),
    (fe.VelocitySourceConfig(kind="backward_difference"),
     r"velocity\.filter_cutoff_hz is missing"),
    (fe.VelocitySourceConfig(kind="finite_difference"), r"velocity\.kind"),
    (fe.VelocitySourceConfig(kind="observer", k=[1.0] * 5), r"velocity\.k"),
    (fe.VelocitySourceConfig(kind="backward_difference",
                             filter_cutoff_hz=600.0),
     r"velocity\.filter_cutoff_hz"),
])
def test_velocity_source_errors_name_the_field(velocity, message):
    with pytest.raises(ValueError, match=message):
        _front(velocity)


def test_start_pose_is_the_first_encoder_sample():
    _, front = _front(OBSERVER, trajectory=Hold())
    setup = front.setup
    counts = setup.station.encoders.counts_per_radian()
    assert np.allclose(setup.q0_measured * counts,
                       np.round(setup.q0_measured * counts))
    start = setup.start
    np.testing.assert_array_equal(
        start.p_WE, setup.model.evaluate(setup.q0_measured).p_WE)
    reference = setup.trajectory.pose_and_derivatives(1.0)
    assert np.allclose(reference.p_WEd, start.p_WE)
    assert np.allclose(reference.xdot_d, 0.0)


def test_any_trajectory_object_is_used_as_it_is():
    class Still:
        def __init__(self, reference):
            self.reference = reference

        def pose_and_derivatives(self, t):
            return self.reference

    _, hold = _front(OBSERVER, trajectory=Hold())
    still = Still(hold.setup.trajectory.pose_and_derivatives(0.0))
    _, front = _front(OBSERVER, trajectory=still)
    assert front.setup.trajectory is still
    with pytest.raises(fe.FrontEndError, match="pose_and_derivatives"):
        _front(OBSERVER, trajectory=[0.0, 0.1])
    with pytest.raises(ValueError, match="trajectory"):
        _front(OBSERVER, trajectory=Waypoints(times_s=[1.0, 0.5],
                                             offsets_m=[[0, 0, 0]] * 2))


def test_singular_start_is_refused_with_the_joint_to_move():
    builder = DiagramBuilder()
    config = StationConfig()
    config.initial_q_rad = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    station = make_station(config, builder=builder)
    with pytest.raises(fe.FrontEndError, match="start pose is singular.*joint"):
        fe.add_task_space_front_end(builder, station, velocity=OBSERVER)


def test_controller_without_the_observer_force_port_is_refused():
    from drake_osc.systems.observer_controller import ObserverBasedController

    builder, front = _front(OBSERVER)
    controller = builder.AddNamedSystem("controller", ObserverBasedController(
        time_step=1e-3, k_s=list(thesis.OC_K_S), k_nd=list(thesis.OC_K_ND),
        k_i=[0.0] * 6))
    with pytest.raises(fe.FrontEndError, match="'F_observer'.*no such output"):
        fe.connect_task_space_controller(builder, front, controller,
                                         observer_force="F_observer")
