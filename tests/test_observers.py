"""Velocity sources: OperationalSpaceDynamics (one evaluation per tick), the
velocity observer (3.3)-(3.4)/(4.1)-(4.2)/(5.1)-(5.2) and the backward difference
(3.64) + Butterworth low-pass. Layers (a)-(d) of STYLE.md §8; the closed-loop
layer (d) of the observer is in tests/test_controllers.py (it needs the
controller)."""

import copy
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput, Sine

from drake_osc.systems.observer_controller import ObserverBasedController
from drake_osc.systems.velocity_estimators import (BackwardDifferenceVelocity, VelocityObserver,
                                 butterworth2_coefficients, observer_step,
                                 rk4_observer_step)
from drake_osc.math.opspace import (OperationalSpaceModel, estimation_error,
                               estimation_error_linearized)
from drake_osc.systems.opspace_dynamics import OperationalSpaceDynamics
from drake_osc.station.builder import DEFAULT_INITIAL_Q, make_control_plant
from drake_osc.systems.reference_source import (TaskReferenceSource,
                                                connect_reference)
from drake_osc.math.trajectories import Circle, CircleTrajectory

T = 1e-3
Q0 = np.array(DEFAULT_INITIAL_Q)
K_OBSERVER = np.array([200.0, 200.0, 200.0, 60.0, 60.0, 60.0])  # (3.62)
K_I = np.array([2000.0, 2000.0, 2000.0, 3000.0, 3000.0, 3000.0])  # (4.34)
Q = Q0 + np.array([0.02, -0.03, 0.04, 0.05, -0.06, 0.07])  # a generic pose
Q_HAT = Q + np.array([1.0, -2.0, 1.5, -3.0, 2.0, -1.0]) * 1e-3
Y = np.array([0.02, -0.01, 0.015, 0.1, -0.05, 0.08])
F = np.array([-25.0, 10.0, 55.0, -1.0, -4.0, 0.5])
F_HAT = np.array([0.5, -0.3, 0.2, 0.05, -0.02, 0.01])


class CountingModel(OperationalSpaceModel):
    """OperationalSpaceModel that counts its evaluate() calls."""

    calls = 0

    def evaluate(self, q):
        self.calls += 1
        return super().evaluate(q)


# `model` fixture: tests/conftest.py


def _port_names(system, kind):
    count = (system.num_input_ports() if kind == "input"
             else system.num_output_ports())
    get = system.get_input_port if kind == "input" else system.get_output_port
    return [get(i).get_name() for i in range(count)]


def _observer_context(observer, state, q_hat=Q_HAT, y=Y, F=F, f_hat=None):
    context = observer.CreateDefaultContext()
    observer.get_input_port_q_measured().FixValue(context, state.q)
    observer.get_input_port_opspace().FixValue(context, state)
    observer.get_input_port_F_command().FixValue(context, F)
    if f_hat is not None:
        observer.get_input_port_f_hat().FixValue(context, f_hat)
    context.SetDiscreteState(observer.q_hat_state_index(), q_hat)
    context.SetDiscreteState(observer.y_state_index(), y)
    return context


# --- OperationalSpaceDynamics ------------------------------------------------

def test_opspace_dynamics_ports_and_value(model):
    system = OperationalSpaceDynamics(model)
    assert _port_names(system, "input") == ["q_measured"]
    assert _port_names(system, "output") == ["opspace"]
    assert system.get_input_port_q_measured().size() == 6
    assert system.HasDirectFeedthrough(0, 0)
    context = system.CreateDefaultContext()
    system.get_input_port_q_measured().FixValue(context, Q)
    state = system.get_output_port_opspace().Eval(context)
    expected = model.evaluate(Q)
    np.testing.assert_array_equal(state.q, Q)
    np.testing.assert_allclose(state.Lambda, expected.Lambda, rtol=1e-12)
    np.testing.assert_allclose(state.p, expected.p, rtol=1e-12)
    # A context holding an evaluated state can be cloned (Drake deep-copies the
    # cache); the immutable state is shared, not copied.
    clone = context.Clone()
    assert system.get_output_port_opspace().Eval(clone) is not None
    assert copy.deepcopy(state) is state
    with pytest.raises(ValueError, match="OperationalSpaceModel"):
        OperationalSpaceDynamics("not a model")


def test_observer_and_controller_of_one_tick_share_one_evaluation():
    plant, handles = make_control_plant()
    counting = CountingModel(plant, handles.tool_tip_frame)
    start = counting.evaluate(Q)
    counting.calls = 0
    trajectory = CircleTrajectory(Circle(), start.p_WE, start.R_WE)
    builder = DiagramBuilder()
    source = builder.AddSystem(ConstantVectorSource(Q))
    opspace = builder.AddSystem(OperationalSpaceDynamics(counting))
    observer = builder.AddSystem(VelocityObserver(time_step=T, k=K_OBSERVER))
    controller = builder.AddSystem(ObserverBasedController(
        time_step=T, k_s=np.full(6, 50.0), k_nd=np.full(6, 50.0)))
    reference = builder.AddSystem(TaskReferenceSource(trajectory))
    connect_reference(builder, reference, controller)
    builder.Connect(source.get_output_port(), opspace.get_input_port_q_measured())
    builder.Connect(source.get_output_port(),
                    observer.get_input_port_q_measured())
    builder.Connect(opspace.get_output_port_opspace(),
                    observer.get_input_port_opspace())
    builder.Connect(opspace.get_output_port_opspace(),
                    controller.get_input_port_opspace())
    builder.Connect(observer.get_output_port_xdot_hat(),
                    controller.get_input_port_xdot_hat())
    builder.Connect(observer.get_output_port_x_tilde(),
                    controller.get_input_port_x_tilde())
    builder.Connect(controller.get_output_port_F_command(),
                    observer.get_input_port_F_command())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    # Every consumer of the same tick: the observer's outputs, both updates.
    observer_context = observer.GetMyContextFromRoot(context)
    observer.get_output_port_qdot_hat().Eval(observer_context)
    diagram.EvalUniquePeriodicDiscreteUpdate(context)
    controller.EvalUniquePeriodicDiscreteUpdate(
        controller.GetMyContextFromRoot(context))
    assert counting.calls == 1
    # A new measurement is a new evaluation, once.
    source.get_mutable_source_value(
        source.GetMyMutableContextFromRoot(context)).set_value(Q + 1e-3)
    diagram.EvalUniquePeriodicDiscreteUpdate(context)
    observer.get_output_port_xdot_hat().Eval(observer_context)
    assert counting.calls == 2


# --- VelocityObserver: (a) topology ------------------------------------------

def test_observer_ports_and_feedthrough():
    observer = VelocityObserver(time_step=T, k=K_OBSERVER)
    assert _port_names(observer, "input") == [
        "q_measured", "opspace", "F_command", "f_hat"]
    assert _port_names(observer, "output") == [
        "xdot_hat", "qdot_hat", "x_tilde", "q_hat"]
    for name in ("q_measured", "F_command", "f_hat"):
        assert observer.GetInputPort(name).size() == 6
    for i in range(observer.num_output_ports()):
        assert observer.get_output_port(i).size() == 6
    inputs = {name: observer.GetInputPort(name).get_index()
              for name in _port_names(observer, "input")}
    for output in ("x_tilde", "xdot_hat", "qdot_hat"):
        j = observer.GetOutputPort(output).get_index()
        # The estimate of t_k uses the measurement of t_k ...
        assert observer.HasDirectFeedthrough(inputs["q_measured"], j)
        assert observer.HasDirectFeedthrough(inputs["opspace"], j)
        # ... but never the force: no algebraic loop with the controller.
        assert not observer.HasDirectFeedthrough(inputs["F_command"], j)
        assert not observer.HasDirectFeedthrough(inputs["f_hat"], j)
    q_hat = observer.GetOutputPort("q_hat").get_index()
    assert not any(observer.HasDirectFeedthrough(i, q_hat)
                   for i in inputs.values())


@pytest.mark.parametrize("kwargs, match", [
    (dict(k=[200.0] * 5), r"VelocityObserver\.k = \[200\.0, 200\.0, 200\.0, "
                          r"200\.0, 200\.0\] has 5 values: allowed 6 finite "
                          r"values, each >= 0"),
    (dict(k=K_OBSERVER, k_i=[1.0] * 7),
     r"VelocityObserver\.k_i = \[1\.0(, 1\.0){6}\] has 7 values: allowed 6"),
    (dict(k=[-1.0] * 6), r"VelocityObserver\.k\[0\] = -1\.0 \(in .*\): allowed "
                         r"6 finite values, each >= 0"),
    (dict(k=K_OBSERVER, integrator="rk2"),
     r"VelocityObserver\.integrator = 'rk2': allowed 'rk4', 'euler'"),
    (dict(k=K_OBSERVER, estimation_error="angles"),
     r"VelocityObserver\.estimation_error = 'angles': allowed 'linearized', "
     r"'exact'"),
    (dict(k=K_OBSERVER, initial_q_hat_offset=[0.0] * 3),
     r"VelocityObserver\.initial_q_hat_offset = \[0\.0, 0\.0, 0\.0\] has 3 "
     r"values: allowed 6"),
    (dict(k=K_OBSERVER, time_step=0.0),
     r"VelocityObserver\.time_step = 0\.0: allowed one finite number > 0"),
])
def test_observer_rejects_bad_parameters(kwargs, match):
    kwargs.setdefault("time_step", T)
    with pytest.raises(ValueError, match=match):
        VelocityObserver(**kwargs)


# --- VelocityObserver: (b) one update against the equations ------------------

@pytest.mark.parametrize("with_f_hat", [False, True])
def test_observer_euler_update_is_the_written_out_law(model, with_f_hat):
    observer = VelocityObserver(time_step=T, k=K_OBSERVER, k_i=K_I,
                                integrator="euler")
    state = model.evaluate(Q)
    context = _observer_context(observer, state,
                                f_hat=F_HAT if with_f_hat else None)
    f_hat = F_HAT if with_f_hat else np.zeros(6)
    J, J_inv, Lambda = state.J, state.J_inv, state.Lambda
    x_tilde = J @ (Q - Q_HAT)                                        # (3.49)
    xdot_hat = Y + K_OBSERVER * x_tilde                              # (3.3)
    y_dot = np.linalg.solve(Lambda, F - state.bias(xdot_hat) - state.p
                            + K_I * x_tilde - f_hat)                 # (5.2)
    q_hat_next = Q_HAT + T * J_inv @ xdot_hat                        # (3.45)
    y_next = Y + T * y_dot

    np.testing.assert_allclose(
        observer.get_output_port_x_tilde().Eval(context), x_tilde, rtol=1e-12)
    np.testing.assert_allclose(
        observer.get_output_port_xdot_hat().Eval(context), xdot_hat, rtol=1e-12)
    np.testing.assert_allclose(
        observer.get_output_port_qdot_hat().Eval(context), J_inv @ xdot_hat,
        rtol=1e-12)
    np.testing.assert_array_equal(
        observer.get_output_port_q_hat().Eval(context), Q_HAT)
    update = observer.EvalUniquePeriodicDiscreteUpdate(context)
    np.testing.assert_allclose(
        update.get_vector(observer.q_hat_state_index()).CopyToVector(),
        q_hat_next, rtol=0, atol=1e-14)
    np.testing.assert_allclose(
        update.get_vector(observer.y_state_index()).CopyToVector(), y_next,
        rtol=1e-12, atol=1e-14)


def test_observer_rk4_step_matches_fine_integration_of_the_held_tick(model):
    """RK4 over one tick = the tick's ODE (measurement, x̃, F held) integrated
    by 200 midpoint substeps (a second path, O(h²) accurate)."""
    state = model.evaluate(Q)
    observer = VelocityObserver(time_step=T, k=K_OBSERVER, k_i=K_I)
    context = _observer_context(observer, state)
    update = observer.EvalUniquePeriodicDiscreteUpdate(context)
    q_hat_rk4 = update.get_vector(observer.q_hat_state_index()).CopyToVector()
    y_rk4 = update.get_vector(observer.y_state_index()).CopyToVector()

    x_tilde = estimation_error_linearized(state, Q_HAT)  # held over the tick

    def derivatives(y):
        xdot_hat = y + K_OBSERVER * x_tilde
        return state.J_inv @ xdot_hat, np.linalg.solve(
            state.Lambda, F - state.bias(xdot_hat) - state.p + K_I * x_tilde)

    q_hat, y = Q_HAT.copy(), Y.copy()
    n = 200
    h = T / n
    for _ in range(n):
        _, y_dot = derivatives(y)
        q_hat_dot_mid, y_dot_mid = derivatives(y + 0.5 * h * y_dot)
        q_hat = q_hat + h * q_hat_dot_mid
        y = y + h * y_dot_mid
    y_change = np.linalg.norm(y_rk4 - Y)
    assert y_change > 1e-2  # the tick really moves y
    np.testing.assert_allclose(y_rk4, y, rtol=0, atol=1e-8 * y_change)
    np.testing.assert_allclose(q_hat_rk4, q_hat, rtol=0, atol=1e-12)
    # The system calls observer_step.
    q_hat_f, y_f = observer_step(state, Q_HAT, Y, F, np.zeros(6), K_OBSERVER, K_I,
                                 T, integrator="rk4")
    np.testing.assert_array_equal(q_hat_f, q_hat_rk4)
    np.testing.assert_array_equal(y_f, y_rk4)


def test_observer_rk4_stages_in_one_call_equal_the_stage_by_stage_step(model):
    """With the compiled model, RK4's three later stages are one kernel call
    (its own C q̇, J̇q̇ at each stage); the stage-by-stage loop over the
    state's velocity_terms gives the same (q̂, y) to 1e-12."""
    state = model.evaluate(Q)
    arguments = state.chain_arguments()
    assert arguments is not None  # the compiled terms are the default
    x_tilde = estimation_error_linearized(state, Q_HAT)
    held_force = F - state.p + K_I * x_tilde
    k_x_tilde = K_OBSERVER * x_tilde
    Lambda_inv = state.Lambda_inv()
    dy1 = Lambda_inv @ (held_force - state.bias(Y + k_x_tilde))
    step = (Q_HAT, Y, dy1, held_force, k_x_tilde, Lambda_inv, state.J_inv,
            state.A, T, state.velocity_terms)
    one_call = rk4_observer_step(*step, arguments)
    by_stage = rk4_observer_step(*step)
    assert np.linalg.norm(one_call[1] - Y) > 1e-2  # the tick moves y
    for a, b in zip(one_call, by_stage):
        np.testing.assert_allclose(a, b, rtol=0,
                                   atol=1e-12 * max(1.0, np.abs(b).max()))


def test_observer_exact_estimation_error(model):
    state = model.evaluate(Q)
    observer = VelocityObserver(time_step=T, k=K_OBSERVER,
                                estimation_error="exact")
    context = _observer_context(observer, state)
    x_tilde = observer.get_output_port_x_tilde().Eval(context)
    np.testing.assert_allclose(x_tilde, estimation_error(state, Q_HAT),
                               rtol=1e-12)
    # First-order agreement with (3.49) for a few mrad of q - q_hat.
    linearized = estimation_error_linearized(state, Q_HAT)
    assert np.linalg.norm(x_tilde - linearized) < 0.02 * np.linalg.norm(
        linearized)


# --- VelocityObserver: (c) physical answers ----------------------------------

def test_observer_initializes_at_rest_from_the_measurement(model):
    state = model.evaluate(Q)
    offset = np.full(6, 2e-3)
    observer = VelocityObserver(time_step=T, k=K_OBSERVER,
                                initial_q_hat_offset=offset)
    context = _observer_context(observer, state, q_hat=np.zeros(6),
                                y=np.zeros(6))
    observer.ExecuteInitializationEvents(context)
    np.testing.assert_allclose(observer.get_output_port_q_hat().Eval(context),
                               Q + offset, rtol=1e-15)
    # y(0) = -k x_tilde(0), so xdot_hat(0) = 0 (3.3).
    x_tilde = observer.get_output_port_x_tilde().Eval(context)
    np.testing.assert_allclose(x_tilde, -state.J @ offset, rtol=1e-12)
    np.testing.assert_allclose(
        context.get_discrete_state(observer.y_state_index()).value(),
        -K_OBSERVER * x_tilde, rtol=1e-12)
    np.testing.assert_allclose(observer.get_output_port_xdot_hat().Eval(context),
                               np.zeros(6), atol=1e-15)


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
def test_observer_at_rest_with_gravity_force_stays_at_rest(model, integrator):
    """F = p(x), x_hat = x, xdot_hat = 0: the model's equilibrium (2.2)."""
    state = model.evaluate(Q)
    observer = VelocityObserver(time_step=T, k=K_OBSERVER, k_i=K_I,
                                integrator=integrator)
    context = _observer_context(observer, state, q_hat=Q, y=np.zeros(6),
                                F=state.p)
    simulator = Simulator(observer, context)
    simulator.Initialize()
    simulator.AdvanceTo(0.1)
    np.testing.assert_allclose(observer.get_output_port_q_hat().Eval(context), Q,
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        observer.get_output_port_xdot_hat().Eval(context), np.zeros(6),
        atol=1e-10)
    # 1 N more along x: the observer accelerates as the model would, xddot =
    # Lambda^-1 [1, 0, ...] (the start of (2.2), before velocity terms matter).
    push = np.array([1.0, 0, 0, 0, 0, 0])
    context = _observer_context(observer, state, q_hat=Q, y=np.zeros(6),
                                F=state.p + push)
    update = observer.EvalUniquePeriodicDiscreteUpdate(context)
    y_next = update.get_vector(observer.y_state_index()).CopyToVector()
    expected = T * np.linalg.solve(state.Lambda, push)
    np.testing.assert_allclose(y_next, expected, rtol=0,
                               atol=1e-6 * np.linalg.norm(expected))


# --- Backward difference + Butterworth ---------------------------------------

def _butterworth_response(b, a, f_hz, sample_period):
    z = np.exp(1j * 2 * np.pi * f_hz * sample_period)
    return (b[0] + b[1] / z + b[2] / z**2) / (a[0] + a[1] / z + a[2] / z**2)


def _analog_butterworth(f_hz, cutoff_hz):
    s = 1j * f_hz / cutoff_hz
    return 1.0 / (s**2 + math.sqrt(2.0) * s + 1.0)


def test_butterworth2_coefficients():
    b, a = butterworth2_coefficients(100.0, T)
    assert a[0] == 1.0
    assert abs(_butterworth_response(b, a, 0.0, T) - 1.0) < 1e-14  # DC gain
    assert abs(abs(_butterworth_response(b, a, 100.0, T))
               - 1.0 / math.sqrt(2.0)) < 1e-12  # -3 dB at the cutoff
    assert np.all(np.abs(np.roots(a)) < 1.0)  # stable
    # The bilinear map with prewarping: H_d(e^{jωT}) = H_a(jΩ), Ω the warped
    # frequency, exactly; and close to H_a(jω) well below Nyquist.
    for f in (0.2, 5.0, 30.0, 100.0, 250.0, 450.0):
        warped = 100.0 * math.tan(math.pi * f * T) / math.tan(math.pi * 100.0 * T)
        assert abs(_butterworth_response(b, a, f, T)
                   - _analog_butterworth(warped, 100.0)) < 1e-12
    for f, tolerance in ((5.0, 5e-3), (30.0, 3e-2)):
        assert abs(_butterworth_response(b, a, f, T)
                   - _analog_butterworth(f, 100.0)) < tolerance
    # Low-frequency delay: the analog √2/ω_c, compressed by the warping factor
    # πf_cT / tan(πf_cT) (2.18 ms instead of 2.25 ms at 100 Hz, 1 kHz).
    f = 0.2
    delay = -np.angle(_butterworth_response(b, a, f, T)) / (2 * np.pi * f)
    warping = math.pi * 100.0 * T / math.tan(math.pi * 100.0 * T)
    assert delay == pytest.approx(math.sqrt(2.0) / (2 * np.pi * 100.0) * warping,
                                  rel=1e-5)
    with pytest.raises(ValueError, match="Nyquist"):
        butterworth2_coefficients(500.0, T)
    with pytest.raises(ValueError, match="sample_period"):
        butterworth2_coefficients(100.0, 0.0)


def test_backward_difference_ports_and_feedthrough():
    bd = BackwardDifferenceVelocity(time_step=T, cutoff_hz=100.0)
    assert _port_names(bd, "input") == ["q_measured", "opspace"]
    assert _port_names(bd, "output") == [
        "qdot_filtered", "qdot_backward_difference", "xdot_hat", "x_tilde"]
    q, opspace = 0, 1
    out = {name: bd.GetOutputPort(name).get_index()
           for name in _port_names(bd, "output")}
    for name in ("qdot_backward_difference", "qdot_filtered", "xdot_hat"):
        assert bd.HasDirectFeedthrough(q, out[name])
    assert bd.HasDirectFeedthrough(opspace, out["xdot_hat"])
    assert not bd.HasDirectFeedthrough(opspace, out["qdot_filtered"])
    assert not bd.HasDirectFeedthrough(q, out["x_tilde"])
    assert not bd.HasDirectFeedthrough(opspace, out["x_tilde"])
    with pytest.raises(ValueError, match="Nyquist"):
        BackwardDifferenceVelocity(time_step=T, cutoff_hz=600.0)


def test_backward_difference_update_is_the_written_out_filter(model):
    bd = BackwardDifferenceVelocity(time_step=T, cutoff_hz=100.0)
    b, a = butterworth2_coefficients(100.0, T)
    state = model.evaluate(Q)
    q_previous = Q - np.array([1.0, 2.0, -1.0, 0.5, -0.5, 3.0]) * 1e-4
    s1 = np.array([0.01, -0.02, 0.03, -0.04, 0.05, -0.06])
    s2 = np.array([-0.002, 0.001, 0.0, 0.003, -0.001, 0.002])
    context = bd.CreateDefaultContext()
    bd.get_input_port_q_measured().FixValue(context, Q)
    bd.get_input_port_opspace().FixValue(context, state)
    context.SetDiscreteState(bd.q_previous_state_index(), q_previous)
    context.SetDiscreteState(bd.filter_state_index(), np.concatenate([s1, s2]))
    u = (Q - q_previous) / T                                          # (3.64)
    y = b[0] * u + s1
    np.testing.assert_allclose(
        bd.get_output_port_qdot_backward_difference().Eval(context), u,
        rtol=1e-12)
    np.testing.assert_allclose(bd.get_output_port_qdot_filtered().Eval(context),
                               y, rtol=1e-12)
    np.testing.assert_allclose(bd.get_output_port_xdot_hat().Eval(context),
                               state.J @ y, rtol=1e-12)
    np.testing.assert_array_equal(bd.get_output_port_x_tilde().Eval(context),
                                  np.zeros(6))
    update = bd.EvalUniquePeriodicDiscreteUpdate(context)
    np.testing.assert_array_equal(
        update.get_vector(bd.q_previous_state_index()).CopyToVector(), Q)
    np.testing.assert_allclose(
        update.get_vector(bd.filter_state_index()).CopyToVector(),
        np.concatenate([b[1] * u - a[1] * y + s2, b[2] * u - a[2] * y]),
        rtol=1e-12)


def test_backward_difference_starts_at_rest():
    bd = BackwardDifferenceVelocity(time_step=T, cutoff_hz=100.0)
    context = bd.CreateDefaultContext()
    bd.get_input_port_q_measured().FixValue(context, Q)
    bd.ExecuteInitializationEvents(context)
    np.testing.assert_array_equal(
        bd.get_output_port_qdot_backward_difference().Eval(context), np.zeros(6))
    np.testing.assert_array_equal(bd.get_output_port_qdot_filtered().Eval(context),
                                  np.zeros(6))


@pytest.mark.parametrize("f_hz", [2.0, 40.0, 100.0])
def test_backward_difference_sinusoid_response(f_hz):
    """(d) q = A sin(ωt): in steady state q̇_f = |G| A sin(ωt + ∠G) at the
    samples, G(z) = H(z) (1 − z⁻¹)/T, the filter times the difference."""
    amplitude = np.linspace(0.01, 0.06, 6)
    omega = 2 * np.pi * f_hz
    builder = DiagramBuilder()
    sine = builder.AddSystem(Sine(amplitude, np.full(6, omega), np.zeros(6)))
    bd = builder.AddSystem(BackwardDifferenceVelocity(time_step=T,
                                                      cutoff_hz=100.0))
    builder.Connect(sine.get_output_port(0), bd.get_input_port_q_measured())
    log_filtered = LogVectorOutput(bd.get_output_port_qdot_filtered(), builder, T)
    log_raw = LogVectorOutput(bd.get_output_port_qdot_backward_difference(),
                              builder, T)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(0.6)
    context = simulator.get_context()
    t = log_filtered.FindLog(context).sample_times()
    filtered = log_filtered.FindLog(context).data()
    raw = log_raw.FindLog(context).data()
    b, a = butterworth2_coefficients(100.0, T)
    z = np.exp(1j * omega * T)
    difference = (1 - 1 / z) / T
    G = _butterworth_response(b, a, f_hz, T) * difference
    steady = t > 0.3  # the filter's transient (poles |z| ~ 0.6) is long gone
    expected = np.outer(amplitude, np.ones(t.size)) * abs(G) * np.sin(
        omega * t + np.angle(G))
    np.testing.assert_allclose(filtered[:, steady], expected[:, steady],
                               atol=1e-9 * omega * amplitude.max())
    expected_raw = np.outer(amplitude, np.ones(t.size)) * abs(difference) * np.sin(
        omega * t + np.angle(difference))
    np.testing.assert_allclose(raw[:, 1:], expected_raw[:, 1:],
                               atol=1e-9 * omega * amplitude.max())
