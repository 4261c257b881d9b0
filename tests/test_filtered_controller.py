"""The ch. 6 adaptive controller with filtered velocity (6.9): layers (a)-(c) of
STYLE.md §8. Its closed loop (with the FrictionAdapter) is in
tests/test_adaptive_loop.py."""

import numpy as np
import pytest
from pydrake.systems.framework import PortDataType

from drake_osc.thesis.presets import FILTERED_K, THESIS_K_F
from drake_osc.systems.filtered_controller import (
    FilteredAdaptiveCommand,
    FilteredVelocityAdaptiveController,
    filtered_velocity_adaptive_law,
)
from drake_osc.systems.reference_source import (TaskReferenceSource,
                                                fix_reference_inputs)
from drake_osc.station.builder import DEFAULT_INITIAL_Q
from drake_osc.math.trajectories import CircleTrajectory, Circle

T = 1e-3
Q0 = np.array(DEFAULT_INITIAL_Q)
Q = Q0 + np.array([0.02, -0.03, 0.04, 0.05, -0.06, 0.07])
K = FILTERED_K  # Sec. 6.4: 50
K_F = np.array(THESIS_K_F)  # (6.19)


# `model` and `trajectory` fixtures: tests/conftest.py


def _controller(k=K, K_f=K_F):
    return FilteredVelocityAdaptiveController(time_step=T, k=k, K_f=K_f)


OUTPUTS = ("F_command", "actuation", "tracking_error", "filtered_tracking_error")


def _latched_after_update(controller, context):
    """{output name: value} after the periodic update of `context` (the
    outputs are state; read through the ports, whatever the state order)."""
    update = controller.EvalUniquePeriodicDiscreteUpdate(context)
    after = context.Clone()
    after.SetDiscreteState(update)
    return {name: controller.GetOutputPort(name).Eval(after).copy()
            for name in OUTPUTS}


def _names(system, kind):
    if kind == "input":
        return [system.get_input_port(i).get_name()
                for i in range(system.num_input_ports())]
    return [system.get_output_port(i).get_name()
            for i in range(system.num_output_ports())]


# --- (a) topology -------------------------------------------------------------

def test_ports_sizes_and_no_feedthrough():
    controller = _controller()
    assert _names(controller, "input") == [
        "opspace", "X_WEd", "xdot_d", "xddot_d", "xdot_hat", "f_hat"]
    assert _names(controller, "output") == list(OUTPUTS)
    for name in ("opspace", "X_WEd"):
        assert controller.GetInputPort(name).get_data_type() == \
            PortDataType.kAbstractValued
    for name in ("xdot_d", "xddot_d", "xdot_hat", "f_hat"):
        assert controller.GetInputPort(name).size() == 6
    for i in range(controller.num_output_ports()):
        assert controller.get_output_port(i).size() == 6
    # Every output is latched state: nothing feeds through, from any input,
    # the reference inputs included (no observer needs the F of the same tick
    # in this loop).
    assert not controller.HasAnyDirectFeedthrough()
    for i in range(controller.num_input_ports()):
        for j in range(controller.num_output_ports()):
            assert not controller.HasDirectFeedthrough(i, j)
    assert controller.get_input_port_opspace() is controller.GetInputPort("opspace")
    assert controller.gains()["k"] == K
    np.testing.assert_array_equal(controller.gains()["K_f"], K_F)


OWNER = r"FilteredVelocityAdaptiveController\."


@pytest.mark.parametrize("kwargs,match", [
    ({"k": 0.0}, OWNER + r"k = 0.0: allowed one finite number > 0 \[1/s\]"),
    ({"k": [50.0] * 6}, OWNER + r"k = \[50.0.*\]: allowed one finite number"),
    ({"k": True}, OWNER + r"k = True: allowed one finite number"),
    ({"K_f": [1.0] * 5}, OWNER + r"K_f = \[1.0, 1.0, 1.0, 1.0, 1.0\] has 5 "
                                 r"values: allowed 6 finite values"),
    ({"K_f": [1.0] * 5 + [0.0]}, OWNER + r"K_f\[5\] = 0.0 .*: allowed 6 finite "
                                         r"values, each > 0"),
])
def test_bad_gains_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        _controller(**kwargs)


def test_bad_time_step_is_named_and_source_rejects_bad_trajectory():
    with pytest.raises(ValueError, match="pose_and_derivatives"):
        TaskReferenceSource(object())
    with pytest.raises(ValueError,
                       match=OWNER + r"time_step = -1.0: allowed one finite "
                                     r"number > 0"):
        FilteredVelocityAdaptiveController(time_step=-1.0, k=K, K_f=K_F)


# --- (b) one update against the written-out law ---------------------------------

@pytest.mark.parametrize("with_f_hat", [False, True])
def test_update_is_the_written_out_law_6_9(model, trajectory, with_f_hat):
    controller = _controller()
    state = model.evaluate(Q)
    xdot_hat = np.array([0.03, -0.02, 0.01, 0.05, -0.04, 0.02])  # J q̇_f
    f_hat = np.array([0.4, -0.2, 0.3, 0.02, 0.01, -0.03])
    t = 2.3
    context = controller.CreateDefaultContext()
    context.SetTime(t)
    fix_reference_inputs(controller, context, trajectory.pose_and_derivatives(t))
    controller.get_input_port_opspace().FixValue(context, state)
    controller.get_input_port_xdot_hat().FixValue(context, xdot_hat)
    if with_f_hat:
        controller.get_input_port_f_hat().FixValue(context, f_hat)
    else:
        f_hat = np.zeros(6)

    p_d, R_d, xd_dot, xd_ddot = trajectory.pose_and_derivatives(t)
    e = np.concatenate([p_d - state.p_WE,                              # (6.1)
                        0.5 * sum(np.cross(state.R_WE[:, i], R_d[:, i])
                                  for i in range(3))])                 # (3.58)
    e_dot = xd_dot - xdot_hat                                          # (6.3)
    r = e_dot + K_F * e                                                # (6.4)
    a, b = xdot_hat, xdot_hat + r                                      # x̂̇ + r
    psi_term = 0.25 * (state.bias(a + b) - state.bias(a - b))          # (A.3)
    F = (state.Lambda @ (xd_ddot + K_F * e_dot) + K * state.Lambda @ r
         + psi_term + state.p + f_hat)                                 # (6.9)
    Gamma = state.J.T @ F

    latched = _latched_after_update(controller, context)
    values = [latched[name] for name in OUTPUTS]
    np.testing.assert_allclose(values[0], F, rtol=1e-11, atol=1e-9)
    np.testing.assert_allclose(values[1], Gamma, rtol=1e-11, atol=1e-9)
    np.testing.assert_allclose(values[2], e, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(values[3], r, rtol=1e-12, atol=1e-15)
    # The system calls the pure function.
    command = filtered_velocity_adaptive_law(
        state, trajectory.pose_and_derivatives(t), xdot_hat, f_hat, K, K_F)
    assert isinstance(command, FilteredAdaptiveCommand)
    for value, expected in zip(values, command):
        np.testing.assert_array_equal(value, expected)
    # Outputs are the state: before an update they hold the initial zeros
    # (F_command included: it is latched here).
    for name in OUTPUTS:
        np.testing.assert_array_equal(
            controller.GetOutputPort(name).Eval(context), np.zeros(6))


# --- (c) physical answers ---------------------------------------------------------

def test_zero_error_and_velocity_give_gravity_plus_friction_compensation(model):
    state = model.evaluate(Q)
    at_rest = CircleTrajectory(Circle(), state.p_WE, state.R_WE)
    controller = _controller()
    context = controller.CreateDefaultContext()  # t = 0: x_d = x(Q), at rest
    fix_reference_inputs(controller, context, at_rest.pose_and_derivatives(0.0))
    controller.get_input_port_opspace().FixValue(context, state)
    controller.get_input_port_xdot_hat().FixValue(context, np.zeros(6))
    tau_f_hat = np.array([1.0, -2.0, 0.5, 0.1, -0.2, 0.3])
    controller.get_input_port_f_hat().FixValue(
        context, state.J_inv.T @ tau_f_hat)  # f̂_f = J⁻ᵀ τ̂_f (6.8)
    latched = _latched_after_update(controller, context)
    plant = model.plant
    plant_context = plant.CreateDefaultContext()
    plant.SetPositions(plant_context, Q)
    g = -plant.CalcGravityGeneralizedForces(plant_context)
    # Γ = Jᵀ(p + J⁻ᵀτ̂_f) = g(q) + τ̂_f: the joint torque holds the arm and
    # adds the estimated friction.
    np.testing.assert_allclose(latched["actuation"], g + tau_f_hat,
                               rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(latched["F_command"],
                               state.p + state.J_inv.T @ tau_f_hat,
                               rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(latched["tracking_error"], np.zeros(6),
                               atol=1e-15)
    np.testing.assert_allclose(latched["filtered_tracking_error"], np.zeros(6),
                               atol=1e-15)


def test_pure_velocity_error_is_damped_by_lambda(model):
    """At x_d = x with ẋ_d = ẍ_d = 0 (e = 0), a velocity x̂̇ gives ė = r = −x̂̇,
    x̂̇ + r = 0, so Ψ(x, x̂̇)(x̂̇ + r) = 0 and F = p − Λ(K_f + k)x̂̇: gravity
    plus damping through the operational inertia."""
    state = model.evaluate(Q)
    at_rest = CircleTrajectory(Circle(), state.p_WE, state.R_WE)
    xdot_hat = np.array([0.01, 0.02, -0.01, 0.03, -0.02, 0.01])
    command = filtered_velocity_adaptive_law(
        state, at_rest.pose_and_derivatives(0.0), xdot_hat, np.zeros(6), K, K_F)
    np.testing.assert_allclose(command.r, -xdot_hat, atol=1e-15)
    np.testing.assert_allclose(
        command.F, -state.Lambda @ ((K_F + K) * xdot_hat) + state.p,
        rtol=1e-10, atol=1e-10)
