"""The task reference on ports (drake_osc.systems.reference_source):
TaskReferenceSource, connect_reference and fix_reference_inputs. Layers (a)-(c)
of STYLE.md §8; the controllers' use of the reference inputs is in
tests/test_controllers.py, test_filtered_controller.py, test_force_motion.py
and test_friction_adaptation.py."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, PortDataType
from pydrake.systems.primitives import LogVectorOutput

from drake_osc.thesis.presets import adaptation_config
from drake_osc.thesis.presets import OC_K_ND, OC_K_S
from drake_osc.math.trajectories import (Hold, HoldTrajectory,
                                         OperationalReference, Waypoints,
                                         WaypointsTrajectory)
from drake_osc.station.builder import DEFAULT_INITIAL_Q
from drake_osc.systems.friction_adapter import FrictionAdapter
from drake_osc.systems.observer_controller import ObserverBasedController
from drake_osc.systems.reference_source import (REFERENCE_PORTS,
                                                TaskReferenceSource,
                                                connect_reference,
                                                fix_reference_inputs,
                                                reference_from_ports)

T = 1e-3
Q0 = np.array(DEFAULT_INITIAL_Q)
Q = Q0 + np.array([0.02, -0.03, 0.04, 0.05, -0.06, 0.07])
TIMES = [0.0, 0.37, 1.0, 2.3, 4.9]


# `model` and `trajectory` fixtures: tests/conftest.py


class SpinningReference:
    """A user's own trajectory (not from drake_osc.math.trajectories): a point
    moving along a line while the tool spins about W z, with non-zero
    translational and angular velocity and acceleration."""

    def __init__(self):
        self.calls = []

    def pose_and_derivatives(self, t):
        self.calls.append(t)
        angle = 0.1 * t + 0.2 * t * t
        R = RotationMatrix(RollPitchYaw(0.0, 0.0, angle)).matrix() @ np.diag(
            [-1.0, 1.0, -1.0])
        p = np.array([0.4 + 0.01 * t, -0.1 + 0.003 * t * t, 0.3])
        xdot = np.array([0.01, 0.006 * t, 0.0, 0.0, 0.0, 0.1 + 0.4 * t])
        xddot = np.array([0.0, 0.006, 0.0, 0.0, 0.0, 0.4])
        return OperationalReference(p, R, xdot, xddot)


def _rotating_waypoints(model):
    start = model.evaluate(Q0)
    return WaypointsTrajectory(
        Waypoints(times_s=[2.0, 4.0], offsets_m=[[0.02, 0.0, -0.01],
                                                 [0.0, 0.03, 0.0]],
                  rpy_offsets_deg=[[5.0, -3.0, 8.0], [0.0, 4.0, -6.0]]),
        start.p_WE, start.R_WE)


def _trajectories(model, trajectory):
    start = model.evaluate(Q0)
    return {"circle": trajectory,
            "hold": HoldTrajectory(Hold(), start.p_WE, start.R_WE),
            "rotating_waypoints": _rotating_waypoints(model),
            "user_object": SpinningReference()}


def _outputs(source, context):
    return (source.get_output_port_X_WEd().Eval(context),
            source.get_output_port_xdot_d().Eval(context).copy(),
            source.get_output_port_xddot_d().Eval(context).copy())


# --- (a) topology -----------------------------------------------------------

def test_ports_no_inputs_no_state_no_feedthrough(trajectory):
    source = TaskReferenceSource(trajectory)
    assert source.num_input_ports() == 0
    assert [source.get_output_port(i).get_name()
            for i in range(source.num_output_ports())] == list(REFERENCE_PORTS)
    assert list(REFERENCE_PORTS) == ["X_WEd", "xdot_d", "xddot_d"]
    assert source.get_output_port_X_WEd().get_data_type() == \
        PortDataType.kAbstractValued
    assert isinstance(source.get_output_port_X_WEd().Allocate().get_value(),
                      RigidTransform)
    for port in (source.get_output_port_xdot_d(),
                 source.get_output_port_xddot_d()):
        assert port.get_data_type() == PortDataType.kVectorValued
        assert port.size() == 6
    for i, name in enumerate(REFERENCE_PORTS):
        assert source.GetOutputPort(name) is source.get_output_port(i)
    # No inputs, so nothing can feed through; no state and no events: the
    # outputs are a function of the time only.
    assert not source.HasAnyDirectFeedthrough()
    context = source.CreateDefaultContext()
    assert context.num_continuous_states() == 0
    assert context.num_discrete_state_groups() == 0
    assert context.num_abstract_states() == 0
    assert source.trajectory() is trajectory


@pytest.mark.parametrize("bad", [object(), 3.0, "circle", None])
def test_rejects_an_object_without_pose_and_derivatives(bad):
    with pytest.raises(ValueError, match=r"TaskReferenceSource: trajectory must "
                                         r"have a method pose_and_derivatives"):
        TaskReferenceSource(bad)


def test_rejects_a_non_callable_pose_and_derivatives():
    class NotCallable:
        pose_and_derivatives = 1.0

    with pytest.raises(ValueError, match="pose_and_derivatives.*got NotCallable"):
        TaskReferenceSource(NotCallable())


# --- (b) values against the trajectory ----------------------------------------

@pytest.mark.parametrize("kind", ["circle", "hold", "rotating_waypoints",
                                  "user_object"])
def test_outputs_are_the_trajectory_at_the_context_time(model, trajectory, kind):
    reference_trajectory = _trajectories(model, trajectory)[kind]
    source = TaskReferenceSource(reference_trajectory)
    context = source.CreateDefaultContext()
    for t in TIMES:
        context.SetTime(t)
        expected = reference_trajectory.pose_and_derivatives(t)
        X_WEd, xdot_d, xddot_d = _outputs(source, context)
        np.testing.assert_array_equal(X_WEd.translation(), expected.p_WEd)
        np.testing.assert_allclose(X_WEd.rotation().matrix(), expected.R_WEd,
                                   rtol=0, atol=1e-15)
        np.testing.assert_array_equal(xdot_d, expected.xdot_d)
        np.testing.assert_array_equal(xddot_d, expected.xddot_d)
        # Back to an OperationalReference: what the controllers evaluate.
        back = reference_from_ports(X_WEd, xdot_d, xddot_d)
        assert isinstance(back, OperationalReference)
        np.testing.assert_array_equal(back.p_WEd, expected.p_WEd)
        np.testing.assert_allclose(back.R_WEd, expected.R_WEd, rtol=0,
                                   atol=1e-15)


def test_the_three_outputs_share_one_evaluation_per_time():
    spinning = SpinningReference()
    source = TaskReferenceSource(spinning)
    context = source.CreateDefaultContext()
    context.SetTime(1.5)
    for _ in range(2):
        _outputs(source, context)
    assert spinning.calls == [1.5]
    context.SetTime(1.6)
    _outputs(source, context)
    assert spinning.calls == [1.5, 1.6]


def test_a_simulated_source_logs_the_trajectory(trajectory):
    builder = DiagramBuilder()
    source = builder.AddSystem(TaskReferenceSource(trajectory))
    logs = [LogVectorOutput(source.GetOutputPort(name), builder, 0.01)
            for name in ("xdot_d", "xddot_d")]
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(3.0)
    context = simulator.get_context()
    for log, index in zip(logs, (2, 3)):
        data = log.FindLog(context)
        for t, value in zip(data.sample_times(), data.data().T):
            np.testing.assert_allclose(
                value, trajectory.pose_and_derivatives(t)[index], rtol=1e-12,
                atol=1e-15)


# --- connect_reference and fix_reference_inputs --------------------------------

def _controller():
    return ObserverBasedController(time_step=T, k_s=OC_K_S, k_nd=OC_K_ND)


def _connection_sources(diagram, system):
    """{input name: (source system, output name)} of system's connected inputs."""
    found = {}
    for (consumer, index), (source, output) in diagram.connection_map().items():
        if consumer is system:
            found[system.get_input_port(index).get_name()] = (
                source, source.get_output_port(output).get_name())
    return found


@pytest.mark.parametrize("law, ports", [
    ("observed", []), ("desired", ["xdot_d"]), ("filtered", ["X_WEd", "xdot_d"])])
def test_connect_reference_connects_the_ports_the_system_has(trajectory, law,
                                                             ports):
    builder = DiagramBuilder()
    source = builder.AddSystem(TaskReferenceSource(trajectory))
    controller = builder.AddSystem(_controller())
    adapter = builder.AddSystem(FrictionAdapter(
        adaptation_config(law=law), time_step=T))
    connect_reference(builder, source, controller)
    connect_reference(builder, source, adapter)
    for system in (controller, adapter):
        for i in range(system.num_input_ports()):
            port = system.get_input_port(i)
            if port.get_name() not in REFERENCE_PORTS:
                builder.ExportInput(port, f"{system.get_name()}.{port.get_name()}")
    diagram = builder.Build()
    assert _connection_sources(diagram, controller) == {
        name: (source, name) for name in REFERENCE_PORTS}
    assert _connection_sources(diagram, adapter) == {
        name: (source, name) for name in ports}


def test_fix_reference_inputs_is_the_connected_source(model, trajectory):
    """A controller fixed with fix_reference_inputs(reference at t) computes the
    same F, Γ and e as one fed by a TaskReferenceSource at time t."""
    state = model.evaluate(Q)
    xdot_hat = np.array([0.03, -0.02, 0.01, 0.05, -0.04, 0.02])
    x_tilde = np.array([1.0, -2.0, 0.5, 3.0, -1.0, 2.0]) * 1e-4
    t = 2.3
    reference = _rotating_waypoints(model)

    fixed = _controller()
    fixed_context = fixed.CreateDefaultContext()
    fixed_context.SetTime(t)
    fix_reference_inputs(fixed, fixed_context, reference.pose_and_derivatives(t))

    builder = DiagramBuilder()
    source = builder.AddSystem(TaskReferenceSource(reference))
    connected = builder.AddSystem(_controller())
    connect_reference(builder, source, connected)
    for name in ("opspace", "xdot_hat", "x_tilde"):
        builder.ExportInput(connected.GetInputPort(name), name)
    diagram = builder.Build()
    root = diagram.CreateDefaultContext()
    root.SetTime(t)
    for name, value in (("opspace", state), ("xdot_hat", xdot_hat),
                        ("x_tilde", x_tilde)):
        diagram.GetInputPort(name).FixValue(root, value)
    connected_context = connected.GetMyContextFromRoot(root)

    for name, value in (("opspace", state), ("xdot_hat", xdot_hat),
                        ("x_tilde", x_tilde)):
        fixed.GetInputPort(name).FixValue(fixed_context, value)
    np.testing.assert_array_equal(
        fixed.get_output_port_F_command().Eval(fixed_context),
        connected.get_output_port_F_command().Eval(connected_context))
    fixed_update = fixed.EvalUniquePeriodicDiscreteUpdate(fixed_context)
    connected_update = connected.EvalUniquePeriodicDiscreteUpdate(
        connected_context)
    for i in range(fixed_update.num_groups()):
        np.testing.assert_array_equal(fixed_update.get_vector(i).value(),
                                      connected_update.get_vector(i).value())


def test_fix_reference_inputs_fixes_only_the_ports_the_system_has(trajectory):
    reference = trajectory.pose_and_derivatives(1.0)
    adapter = FrictionAdapter(adaptation_config(law="desired"),
                              time_step=T)
    context = adapter.CreateDefaultContext()
    fix_reference_inputs(adapter, context, reference)  # no X_WEd, xddot_d here
    np.testing.assert_array_equal(
        adapter.get_input_port_xdot_d().Eval(context), reference.xdot_d)
    observed = FrictionAdapter(adaptation_config(), time_step=T)
    fix_reference_inputs(observed, observed.CreateDefaultContext(), reference)
    controller = _controller()
    context = controller.CreateDefaultContext()
    fix_reference_inputs(controller, context, reference)
    X_WEd = controller.get_input_port_X_WEd().Eval(context)
    np.testing.assert_array_equal(X_WEd.translation(), reference.p_WEd)
    np.testing.assert_allclose(X_WEd.rotation().matrix(), reference.R_WEd,
                               rtol=0, atol=1e-15)
    np.testing.assert_array_equal(
        controller.get_input_port_xddot_d().Eval(context), reference.xddot_d)

