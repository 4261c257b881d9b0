"""The parallel force/motion controller of ch. 8 (drake_osc.systems.force_motion), its
loop (drake_osc.run.force_motion) and the contact scenarios. Layers (a)-(d) of
STYLE.md §8.

The closed-loop runs here use a frictionless surface (μ = 0) and the 1 ms plant
step, so that what they check is the force/motion law and the impact switch in
a few seconds; the scenarios' sliding friction and 0.0625 ms step are run by
`drake-osc run ch8_*` (see the scenario files).
"""

import dataclasses as dc
import typing

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_file
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource

from drake_osc.thesis.presets import force_motion_controller
from drake_osc.thesis.presets import (CH8_DESIRED_FORCE_N, CH8_OC_K_I,
                                     CH8_OC_K_ND, CH8_OC_K_S)
from drake_osc.run import runner
from drake_osc.run import scenario as S
from drake_osc.run.force_motion import (
    ForceMotionController,
    add_force_motion_controller,
)
from drake_osc.run.registry import controller_kinds
from drake_osc.systems.observer_controller import observer_based_control_law
from drake_osc.systems.force_motion import (
    ForceMotionParameters,
    ParallelForceMotionController,
    approach_direction_W,
    approach_reference,
    force_integral_step,
    parallel_force_motion_law,
    sensor_pose_in_tool_frame,
    sensor_wrench_at_tool,
)
from drake_osc.systems.impact import APPROACH, DAMPING, FORCE_MOTION
from drake_osc.systems.reference_source import (TaskReferenceSource,
                                                connect_reference,
                                                fix_reference_inputs)
from drake_osc.station.builder import (CONTACT_PLANT_TIME_STEP_S,
                                       DEFAULT_INITIAL_Q, StationConfig,
                                       make_control_plant)
from drake_osc.math.trajectories import Circle, CircleTrajectory, ForceProfile

T = 1e-3
Q0 = np.array(DEFAULT_INITIAL_Q)
Q = Q0 + np.array([0.02, -0.03, 0.04, 0.05, -0.06, 0.07])  # tool tilted
GAP = 0.005
K_S, K_ND, K_I = (np.array(CH8_OC_K_S), np.array(CH8_OC_K_ND),
                  np.array(CH8_OC_K_I))
XDOT_HAT = np.array([0.03, -0.02, 0.01, 0.05, -0.04, 0.02])
X_TILDE = np.array([1.0, -2.0, 0.5, 3.0, -1.0, 2.0]) * 1e-4
F_HAT = np.array([0.4, -0.2, 0.3, 0.02, 0.01, -0.03])
F_S = np.array([1.5, -0.7, -9.0, 0.05, -0.08, 0.02])
INTEGRAL = np.array([0.0, 0.0, -0.3, 0.0, 0.0, 0.0])
# The desired wrench on the f_d_W port: the thesis' 10 N press, and another
# one, pressing harder, tilted, with a desired moment.
PRESS_10_N = np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])
F_D_W = np.array([1.0, -2.0, -15.0, 0.1, -0.2, 0.05])


@pytest.fixture(scope="module")
def handles():
    return make_control_plant()[1]


@pytest.fixture(scope="module")
def X_TS(handles):
    return sensor_pose_in_tool_frame(handles)


@pytest.fixture(scope="module")
def tip_z():
    plant, handles = make_control_plant()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, Q0)
    return handles.tool_tip_frame.CalcPoseInWorld(context).translation()[2]


def test_force_motion_controller_is_a_registered_kind():
    """ForceMotionController is in the registry and the scenario's controller
    union (YAML `!ForceMotionController`)."""
    assert controller_kinds()[ForceMotionController] is add_force_motion_controller
    field = {f.name: f for f in dc.fields(S.Scenario)}["controller"]
    assert ForceMotionController in typing.get_args(field.type)


def _params(**overrides):
    values = force_motion_controller(k_s=K_S, k_nd=K_ND, k_i=K_I).law_values()
    values.update(overrides)
    return ForceMotionParameters.make(**values)


def _controller(X_TS, **overrides):
    return ParallelForceMotionController(time_step=T, parameters=_params(
        **overrides), X_TS=X_TS)


LATCHED = ("actuation", "tracking_error", "force_error", "f_contact")


def _latched_after_update(controller, context):
    """(update, {latched output: value after the periodic update}); the
    latched outputs are state, read in a fresh context holding the update."""
    update = controller.EvalUniquePeriodicDiscreteUpdate(context)
    after = controller.CreateDefaultContext()
    after.SetDiscreteState(update)
    return update, {name: controller.GetOutputPort(name).Eval(after).copy()
                    for name in LATCHED}


def _context(controller, state, trajectory, *, mode, blend=0.7, t=2.3,
             integral=INTEGRAL, offset=0.0, f_hat=True, f_d_W=PRESS_10_N):
    context = controller.CreateDefaultContext()
    context.SetTime(t)
    fix_reference_inputs(controller, context, trajectory.pose_and_derivatives(t))
    controller.get_input_port_opspace().FixValue(context, state)
    controller.get_input_port_xdot_hat().FixValue(context, XDOT_HAT)
    controller.get_input_port_x_tilde().FixValue(context, X_TILDE)
    controller.get_input_port_F_S().FixValue(context, F_S)
    controller.get_input_port_mode().FixValue(context, [float(mode)])
    controller.get_input_port_blend().FixValue(context, [blend])
    if f_hat:
        controller.get_input_port_f_hat().FixValue(context, F_HAT)
    controller.get_input_port_f_d_W().FixValue(context, f_d_W)
    context.SetDiscreteState(controller.force_integral_state_index(), integral)
    context.SetDiscreteState(controller.approach_offset_state_index(), [offset])
    return context


# --- (a) topology -----------------------------------------------------------

def test_ports_and_feedthrough(X_TS):
    controller = _controller(X_TS)
    inputs = [controller.get_input_port(i).get_name()
              for i in range(controller.num_input_ports())]
    outputs = [controller.get_output_port(i).get_name()
               for i in range(controller.num_output_ports())]
    assert inputs == ["opspace", "X_WEd", "xdot_d", "xddot_d", "xdot_hat",
                      "f_hat", "x_tilde", "F_S", "mode", "blend", "f_d_W"]
    assert outputs == ["F_command", "actuation", "tracking_error", "F_observer",
                       "force_error", "f_contact"]
    for name, size in (("xdot_d", 6), ("xddot_d", 6), ("f_d_W", 6), ("F_S", 6),
                       ("mode", 1), ("blend", 1)):
        assert controller.GetInputPort(name).size() == size
    index = {name: i for i, name in enumerate(outputs)}
    for i, name in enumerate(inputs):
        # F_command and F_observer are this tick's law (the observer integrates
        # with it): every input, the reference and f_d_W included, feeds
        # through; everything else is latched state.
        for latched in LATCHED:
            assert not controller.HasDirectFeedthrough(i, index[latched])
        for law in ("F_command", "F_observer"):
            assert controller.HasDirectFeedthrough(i, index[law]), (name, law)


def test_the_loop_builds_without_algebraic_loop():
    loop = S.build_closed_loop(_contact_scenario(0.01))
    systems = loop.systems
    for name in ("opspace", "task_reference", "observer", "impact_switch",
                 "controller"):
        assert systems[name].get_name() == name
    assert isinstance(systems["task_reference"], TaskReferenceSource)
    # The desired force enters on f_d_W only, from its source.
    assert isinstance(systems["desired_force"], TrajectorySource)
    feeds = {(system.get_name(), index): (source.get_name(), output)
             for (system, index), (source, output)
             in loop.diagram.connection_map().items()}
    for name in ("controller", "impact_switch"):
        f_d_W = systems[name].get_input_port_f_d_W().get_index()
        assert feeds[(name, f_d_W)] == ("desired_force", 0)
    observer = systems["observer"]
    assert not observer.HasDirectFeedthrough(
        observer.get_input_port_F_command().get_index(),
        observer.get_output_port_xdot_hat().get_index())
    assert not systems["impact_switch"].HasAnyDirectFeedthrough()
    assert set(systems["logged_outputs"]["controller"]) >= {
        "F_command", "tracking_error", "force_error"}
    assert systems["logged_outputs"]["impact_switch"] == ["mode", "blend"]
    loop.diagram.CreateDefaultContext()  # evaluates no cycle


# --- (b) one update against the written-out law ------------------------------

def test_with_every_axis_in_motion_control_it_is_the_chapter_4_law(
        model, trajectory, X_TS):
    state = model.evaluate(Q)
    ref = trajectory.pose_and_derivatives(2.3)
    F_m, Gamma_m, e_m = observer_based_control_law(
        state, ref, XDOT_HAT, X_TILDE, F_HAT, K_S, K_ND, K_I)
    for compensation in ("full", "selected"):
        # The literal (8.11) observer force is then ch. 4's F_command.
        controller = _controller(X_TS, sigma_F=[1, 1, 1], sigma_M=[1, 1, 1],
                                 gravity_compensation=compensation,
                                 observer_force="motion_only")
        for mode in (DAMPING, FORCE_MOTION):
            context = _context(controller, state, trajectory, mode=mode)
            np.testing.assert_allclose(
                controller.get_output_port_F_command().Eval(context), F_m,
                rtol=1e-12, atol=1e-10)
            _, latched = _latched_after_update(controller, context)
            np.testing.assert_allclose(latched["actuation"], Gamma_m,
                                       rtol=1e-12, atol=1e-10)
            np.testing.assert_array_equal(latched["tracking_error"], e_m)
            np.testing.assert_array_equal(
                controller.get_output_port_F_observer().Eval(context), F_m)


@pytest.mark.parametrize("f_d_port", ["press_10_N", "tilted"])
def test_force_motion_update_is_the_written_out_formula(model, trajectory, X_TS,
                                                        f_d_port):
    """Mode 2: f = Ω(f*_motion − p) + p + Λ Ω̄ f_sigmoid(K_pf e + K_if ∫e)
    − Ω̄ f_sensor (the cancelling feed-forward, (2.20)), with Ω, Ω̄ of (8.6), (8.9) and e = f_d − f_contact in T;
    f_d on the f_d_W port: [0, 0, −10] N, or the tilted F_D_W."""
    state = model.evaluate(Q)
    blend = 0.7
    controller = _controller(X_TS)
    f_d = F_D_W if f_d_port == "tilted" else PRESS_10_N
    context = _context(controller, state, trajectory, mode=FORCE_MOTION,
                       blend=blend, f_d_W=f_d)

    R = state.R_WE                                   # R_WT: T is the tool tip
    F_m, _, _ = observer_based_control_law(
        state, trajectory.pose_and_derivatives(2.3), XDOT_HAT, X_TILDE, F_HAT,
        K_S, K_ND, K_I)                              # (8.12)
    Omega = np.zeros((6, 6))
    Omega[:3, :3] = R @ np.diag([1, 1, 0.1]) @ R.T   # (8.6)
    Omega[3:, 3:] = np.eye(3)
    Omega_bar = np.zeros((6, 6))
    Omega_bar[:3, :3] = R @ np.diag([0, 0, 0.9])     # (8.9)
    # The reading at the tip, in T: R_TS = I, S is 0.12 m behind the tip.
    f_T = F_S[:3]
    tau_T = F_S[3:] - np.cross([0, 0, 0.12], f_T)
    f_sensor_T = np.r_[f_T, tau_T]
    e_force = np.r_[R.T @ f_d[:3], R.T @ f_d[3:]] + f_sensor_T   # (8.5)
    K_pf = np.array([0.05] * 3 + [0] * 3)
    K_if = np.array([2.0] * 3 + [0] * 3)
    f_star = blend * (K_pf * e_force + K_if * INTEGRAL)           # (8.49)
    F = (Omega @ (F_m - state.p) + state.p
         + state.Lambda @ Omega_bar @ f_star - Omega_bar @ f_sensor_T)  # (8.1)

    np.testing.assert_allclose(controller.get_output_port_F_command().Eval(
        context), F, rtol=1e-12, atol=1e-10)
    f_contact_W = -np.r_[R @ f_T, R @ tau_T]
    np.testing.assert_allclose(controller.get_output_port_F_observer().Eval(
        context), F - f_contact_W, rtol=1e-12, atol=1e-10)  # f − f_contact
    update, latched = _latched_after_update(controller, context)
    np.testing.assert_allclose(latched["actuation"], state.J.T @ F,
                               rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(latched["f_contact"], f_contact_W, atol=1e-14)
    np.testing.assert_allclose(latched["force_error"], f_d - f_contact_W,
                               atol=1e-14)
    # ∫e integrates on the force axes only (σ < 1: the tool's z), offset held.
    np.testing.assert_allclose(
        update.get_vector(controller.force_integral_state_index()).CopyToVector(),
        INTEGRAL + T * np.r_[0, 0, e_force[2], 0, 0, 0], atol=1e-15)
    assert update.get_vector(controller.approach_offset_state_index())[0] == 0.0

    # The law is the pure function the system calls, with f_d as its last
    # argument.
    command = parallel_force_motion_law(
        state, trajectory.pose_and_derivatives(2.3), XDOT_HAT, X_TILDE, F_HAT,
        F_S, FORCE_MOTION, blend, INTEGRAL, 0.0, controller.parameters(), X_TS,
        f_d)
    np.testing.assert_array_equal(
        controller.get_output_port_F_command().Eval(context), command.F)
    np.testing.assert_allclose(command.e_force_T, e_force, atol=1e-14)

    # The literal (8.11) integrates f*_motion; the literal (8.3) sign adds
    # the reading, doubling the contact force instead of cancelling it.
    literal = _controller(X_TS, observer_force="motion_only",
                          sensor_feedforward="double_contact")
    context = _context(literal, state, trajectory, mode=FORCE_MOTION,
                       blend=blend, f_d_W=f_d)
    np.testing.assert_array_equal(
        literal.get_output_port_F_observer().Eval(context), F_m)
    np.testing.assert_allclose(
        literal.get_output_port_F_command().Eval(context),
        F + 2 * Omega_bar @ f_sensor_T, rtol=1e-12, atol=1e-10)


def test_damping_and_approach_modes(model, trajectory, X_TS):
    state = model.evaluate(Q)
    R = state.R_WE
    controller = _controller(X_TS, damping_gain_per_s=80.0,
                             approach_speed_m_per_s=0.01)
    F_m, _, _ = observer_based_control_law(
        state, trajectory.pose_and_derivatives(2.3), XDOT_HAT, X_TILDE, F_HAT,
        K_S, K_ND, K_I)
    Omega = np.kron(np.eye(2), R) @ np.diag([1, 1, 0.1, 1, 1, 1]) @ np.kron(
        np.eye(2), R.T)
    Omega_bar = np.kron(np.eye(2), R) @ np.diag([0, 0, 0.9, 0, 0, 0])
    # Mode 1 (8.46)-(8.47) along the force axes: f*_damp = −K_d x̂̇ (in T).
    context = _context(controller, state, trajectory, mode=DAMPING)
    f_damp_T = -80.0 * np.kron(np.eye(2), R.T) @ XDOT_HAT
    F = Omega @ (F_m - state.p) + state.p + state.Lambda @ Omega_bar @ f_damp_T
    np.testing.assert_allclose(controller.get_output_port_F_command().Eval(
        context), F, rtol=1e-12, atol=1e-10)
    update = controller.EvalUniquePeriodicDiscreteUpdate(context)
    np.testing.assert_array_equal(
        update.get_vector(controller.force_integral_state_index()).CopyToVector(),
        np.zeros(6))                                 # reset outside mode 2
    # Mode 0: the ch. 4 law toward x_d moved by d along n = f_d/|f_d| = −Z,
    # the offset moving at 10 mm/s once its ramp (2 m/s² from rest) is over.
    d = 0.002
    context = _context(controller, state, trajectory, mode=APPROACH, offset=d)
    context.SetDiscreteState(controller.approach_time_state_index(), [0.1])
    p_d, R_d, xd_dot, xd_ddot = trajectory.pose_and_derivatives(2.3)
    n = np.r_[0, 0, -1.0, 0, 0, 0]
    F_0, _, _ = observer_based_control_law(
        state, (p_d + [0, 0, -d], R_d, xd_dot + 0.01 * n, xd_ddot), XDOT_HAT,
        X_TILDE, F_HAT, K_S, K_ND, K_I)
    np.testing.assert_allclose(controller.get_output_port_F_command().Eval(
        context), F_0, rtol=1e-12, atol=1e-10)
    update = controller.EvalUniquePeriodicDiscreteUpdate(context)
    assert update.get_vector(controller.approach_offset_state_index())[0] == (
        pytest.approx(d + 0.01 * T, abs=1e-15))
    assert update.get_vector(controller.approach_time_state_index())[0] == (
        pytest.approx(0.1 + T, abs=1e-15))
    # 2 ms into the approach: ḋ = a t_a = 4 mm/s, d̈ = a along n.
    context.SetDiscreteState(controller.approach_time_state_index(), [0.002])
    F_ramp, _, _ = observer_based_control_law(
        state, (p_d + [0, 0, -d], R_d, xd_dot + 0.004 * n, xd_ddot + 2.0 * n),
        XDOT_HAT, X_TILDE, F_HAT, K_S, K_ND, K_I)
    np.testing.assert_allclose(controller.get_output_port_F_command().Eval(
        context), F_ramp, rtol=1e-12, atol=1e-10)
    update = controller.EvalUniquePeriodicDiscreteUpdate(context)
    assert update.get_vector(controller.approach_offset_state_index())[0] == (
        pytest.approx(d + 0.004 * T, abs=1e-15))


def test_zero_error_at_rest_holds_gravity_and_selected_scales_it(model, X_TS):
    """At rest on the trajectory, out of contact, blend 0: "full" commands p;
    the literal Ω f*_motion of (8.2) commands Ω p (σ_FZ = 0.1 of the weight)."""
    state = model.evaluate(Q0)
    at_rest = CircleTrajectory(Circle(axes="xy"), state.p_WE, state.R_WE)
    for compensation, expected in (("full", state.p),
                                   ("selected",
                                    np.diag([1, 1, 0.1, 1, 1, 1]) @ state.p)):
        controller = _controller(X_TS, gravity_compensation=compensation,
                                 sensor_feedforward="none")
        context = _context(controller, state, at_rest, mode=FORCE_MOTION,
                           blend=0.0, t=0.0, f_hat=False)
        for port, value in ((controller.get_input_port_xdot_hat(), np.zeros(6)),
                            (controller.get_input_port_x_tilde(), np.zeros(6)),
                            (controller.get_input_port_F_S(), np.zeros(6))):
            port.FixValue(context, value)
        np.testing.assert_allclose(
            controller.get_output_port_F_command().Eval(context), expected,
            atol=1e-10)


def test_f_d_W_is_the_one_desired_force_fixed_or_from_a_source(
        model, trajectory, X_TS):
    """The desired force enters on f_d_W only (no configured default: an
    unconnected port is Drake's error naming it); fixed or from a source in a
    diagram, the force error output (f_d − f_contact, W), the law's e_force_T
    (R_TW f_d − f_contact_T) and F follow it."""
    state = model.evaluate(Q)
    R = state.R_WE
    controller = _controller(X_TS)
    params = controller.parameters()
    assert "desired_force_W" not in {f.name for f in dc.fields(params)}
    f_sensor_T, f_sensor_W = sensor_wrench_at_tool(F_S, R, X_TS)
    rotate = np.kron(np.eye(2), R.T)

    def check(context, f_d):
        law = controller.EvalLaw(context)
        np.testing.assert_allclose(law.e_force_T, rotate @ f_d + f_sensor_T,
                                   atol=1e-14)
        expected = parallel_force_motion_law(
            state, trajectory.pose_and_derivatives(2.3), XDOT_HAT, X_TILDE,
            F_HAT, F_S, FORCE_MOTION, 0.7, INTEGRAL, 0.0, params, X_TS, f_d)
        np.testing.assert_array_equal(
            controller.get_output_port_F_command().Eval(context), expected.F)
        _, latched = _latched_after_update(controller, context)
        np.testing.assert_allclose(latched["force_error"], f_d + f_sensor_W,
                                   atol=1e-14)
        np.testing.assert_allclose(latched["f_contact"], -f_sensor_W,
                                   atol=1e-14)
        return expected.F

    bare = controller.CreateDefaultContext()
    with pytest.raises(RuntimeError, match="f_d_W"):
        controller.get_input_port_f_d_W().Eval(bare)
    F_press = check(_context(controller, state, trajectory, mode=FORCE_MOTION),
                    PRESS_10_N)
    fixed = _context(controller, state, trajectory, mode=FORCE_MOTION,
                     f_d_W=F_D_W)
    F_fixed = check(fixed, F_D_W)
    assert np.linalg.norm(F_fixed - F_press) > 1e-3  # K_pf e_force moved F

    # Connected in a diagram: a constant source of F_D_W.
    builder = DiagramBuilder()
    system = builder.AddSystem(controller)
    wrench = builder.AddSystem(ConstantVectorSource(F_D_W))
    builder.Connect(wrench.get_output_port(), system.get_input_port_f_d_W())
    reference = builder.AddSystem(TaskReferenceSource(trajectory))
    connect_reference(builder, reference, system)
    for name in ("opspace", "xdot_hat", "x_tilde", "F_S", "mode", "blend",
                 "f_hat"):
        builder.ExportInput(system.GetInputPort(name), name)
    diagram = builder.Build()
    root = diagram.CreateDefaultContext()
    root.SetTime(2.3)
    for name, value in (("opspace", state), ("xdot_hat", XDOT_HAT),
                        ("x_tilde", X_TILDE), ("F_S", F_S),
                        ("mode", [float(FORCE_MOTION)]), ("blend", [0.7]),
                        ("f_hat", F_HAT)):
        diagram.GetInputPort(name).FixValue(root, value)
    context = system.GetMyMutableContextFromRoot(root)
    context.SetDiscreteState(system.force_integral_state_index(), INTEGRAL)
    np.testing.assert_array_equal(check(context, F_D_W), F_fixed)


def test_the_approach_follows_the_connected_desired_force(model, trajectory,
                                                          X_TS):
    """Mode 0 moves x_d along n = f_d/|f_d| of the CURRENT f_d: with F_D_W on
    the port, along its (tilted) force, not the configured −Z."""
    n = approach_direction_W(F_D_W)
    np.testing.assert_allclose(n, F_D_W[:3] / np.linalg.norm(F_D_W[:3]))
    np.testing.assert_array_equal(approach_direction_W(np.zeros(6)), np.zeros(3))
    np.testing.assert_array_equal(
        approach_direction_W(PRESS_10_N), [0, 0, -1.0])
    state = model.evaluate(Q)
    controller = _controller(X_TS, approach_speed_m_per_s=0.01)
    d = 0.002
    context = _context(controller, state, trajectory, mode=APPROACH, offset=d,
                       f_d_W=F_D_W)
    context.SetDiscreteState(controller.approach_time_state_index(), [0.1])
    p_d, R_d, xd_dot, xd_ddot = trajectory.pose_and_derivatives(2.3)
    shifted = approach_reference(trajectory.pose_and_derivatives(2.3),
                                 controller.parameters(), APPROACH, d, F_D_W)
    np.testing.assert_allclose(shifted.p_WEd, p_d + d * n, atol=1e-15)
    np.testing.assert_allclose(shifted.xdot_d, xd_dot + np.r_[0.01 * n, 0, 0, 0],
                               atol=1e-15)
    F_0, _, _ = observer_based_control_law(
        state, (p_d + d * n, R_d, xd_dot + np.r_[0.01 * n, 0, 0, 0], xd_ddot),
        XDOT_HAT, X_TILDE, F_HAT, K_S, K_ND, K_I)
    np.testing.assert_allclose(controller.get_output_port_F_command().Eval(
        context), F_0, rtol=1e-12, atol=1e-10)


def test_sensor_reading_becomes_the_contact_force_at_the_tip(X_TS):
    """The surface pushes the tip up with 10 N and drags it with 2 N along W x;
    the tool points down (R_WS = R_WT = diag(−1, 1, −1)). The sensor reads that
    wrench in S with its moment about S, 0.12 m behind the tip; at the tip the
    moment vanishes and f_contact = −f_sensor: −10 N along Z, as sensors.py's
    convention says."""
    R_WT = np.diag([-1.0, 1.0, -1.0])
    f_env_W = np.array([2.0, 0.0, 10.0])
    f_S = R_WT.T @ f_env_W
    tau_S = np.cross([0, 0, 0.12], f_S)              # tip at (0, 0, 0.12) in S
    _, f_sensor_W = sensor_wrench_at_tool(np.r_[f_S, tau_S], R_WT, X_TS)
    np.testing.assert_allclose(f_sensor_W, np.r_[f_env_W, 0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(X_TS.translation(), [0, 0, -0.12], atol=1e-15)
    assert X_TS.rotation().IsExactlyIdentity()


def test_integral_anti_windup_and_reset():
    params = _params(force_integral_limit_Ns=0.5)
    e = np.array([3.0, -2.0, -400.0, 1.0, 1.0, 1.0])
    integral = np.zeros(6)
    for _ in range(10):
        integral = force_integral_step(integral, e, FORCE_MOTION, params, T)
    np.testing.assert_allclose(integral, [0, 0, -0.5, 0, 0, 0])
    np.testing.assert_array_equal(
        force_integral_step(integral, e, DAMPING, params, T), np.zeros(6))


def test_law_rejects_a_bad_mode_and_bad_parameters(model, trajectory, X_TS):
    state = model.evaluate(Q)
    params = _params()
    with pytest.raises(ValueError, match="mode = 3: allowed"):
        parallel_force_motion_law(
            state, trajectory.pose_and_derivatives(0.0), XDOT_HAT, X_TILDE,
            F_HAT, F_S, 3, 0.0, INTEGRAL, 0.0, params, X_TS, PRESS_10_N)
    controller = _controller(X_TS)
    context = _context(controller, state, trajectory, mode=FORCE_MOTION)
    controller.get_input_port_mode().FixValue(context, [1.5])
    with pytest.raises(ValueError, match="mode = 1.5: allowed"):
        controller.get_output_port_F_command().Eval(context)
    owner = r"ParallelForceMotionController\."
    for field, value, match in (
            ("sigma_F", [1, 1, 2], r"sigma_F\[2\] = 2 .*allowed 3 finite "
                                   r"values, each >= 0 and <= 1"),
            ("k_s", [1.0] * 5, r"k_s = \[1.0, 1.0, 1.0, 1.0, 1.0\] has 5 "
                               r"values: allowed 6"),
            ("sensor_feedforward", "plus", r"sensor_feedforward = 'plus': "
                                           r"allowed 'cancel_contact'"),
            ("observer_force", "both", r"observer_force = 'both': allowed "
                                       r"'total', 'motion_only'"),
            ("damping_gain_per_s", -1.0, r"damping_gain_per_s = -1.0: allowed "
                                         r"one finite number >= 0")):
        with pytest.raises(ValueError, match=owner + match):
            _params(**{field: value})
    with pytest.raises(ValueError, match="X_TS"):
        ParallelForceMotionController(time_step=T, parameters=_params(),
                                      X_TS=np.eye(4))
    with pytest.raises(ValueError, match="parameters"):
        ParallelForceMotionController(time_step=T, parameters=None, X_TS=X_TS)
    with pytest.raises(ValueError, match=owner + r"time_step = 0.0: allowed"):
        ParallelForceMotionController(time_step=0.0, parameters=_params(),
                                      X_TS=X_TS)
    # A ramp shorter than a tick is a velocity step: refused by name.
    with pytest.raises(ValueError, match=owner + r"approach_acceleration_m_per_s2"
                       r" = 20.0: allowed at most .* = 10 m/s²"):
        ParallelForceMotionController(
            time_step=T, parameters=_params(approach_acceleration_m_per_s2=20.0),
            X_TS=X_TS)
    with pytest.raises(ValueError, match="pose_and_derivatives"):
        TaskReferenceSource(object())


# --- configuration and scenarios ----------------------------------------------

@pytest.mark.parametrize("field, value", [
    ("k_nd", [1.0] * 5),
    ("desired_force_P", ForceProfile(times_s=[0.0], values_N=[[0.0, -10.0]])),
    ("desired_force_P", None),
    ("sigma_F", [1, 1, -0.1]), ("observer_force", "sensor"),
    ("velocity_source", "encoder"), ("gravity_compensation", "none"),
    ("force_integral_limit_Ns", -1.0)])
def test_config_errors_name_the_field(field, value):
    force_motion_controller().validate()
    config = force_motion_controller(**{field: value})
    with pytest.raises(ValueError, match=rf"controller\.{field}"):
        config.validate()
    config = force_motion_controller()
    config.impact.settle_time_s = -1.0
    with pytest.raises(ValueError, match=r"controller\.impact\.settle_time_s"):
        config.validate()


@pytest.mark.parametrize("name, source, damping", [
    ("ch8_oc_damping", "observer", True),
    ("ch8_oc_no_damping", "observer", False),
    ("ch8_bd_damping", "backward_difference", True)])
def test_contact_scenarios(tip_z, name, source, damping):
    scenario = S.load_scenario(name)
    surface = scenario.station.surface
    assert surface.enabled
    assert surface.height_m == pytest.approx(tip_z - GAP, abs=1e-9)
    # the station's contact defaults and the JR3's axial spring
    assert surface.stiffness_N_per_m == StationConfig().surface.stiffness_N_per_m
    assert surface.tip_friction_coefficient is None
    assert scenario.station.force_sensor.axial_stiffness_N_per_m == 2e7
    # the contact tasks' converged plant step
    assert scenario.station.plant_time_step_s == CONTACT_PLANT_TIME_STEP_S
    controller = scenario.controller
    assert isinstance(controller, ForceMotionController)
    assert controller.desired_force_P.times_s == [0.0]
    assert controller.desired_force_P.values_N == [list(CH8_DESIRED_FORCE_N)] \
        == [[0.0, 0.0, -10.0]]
    assert controller.sigma_F == [1.0, 1.0, 0.1]
    assert controller.velocity_source == source
    assert controller.damping_enabled is damping
    assert scenario.trajectory.axes == "xy"
    assert scenario.trajectory.frequency_hz == 0.2
    raw = yaml_load_file(S.scenario_path(name))
    assert raw["controller"]["_tag"] == "!ForceMotionController"


def test_the_wrist_gain_scenario_is_ch8_with_the_analysis_gain_only():
    """ch8_oc_damping_wrist_gain = ch8_oc_damping with k_φ 64 /s: every
    other field equal, and 64 above the analysis' wrist observer limit."""
    from drake_osc.analysis import force_loop as FL

    wrist = S.load_scenario("ch8_oc_damping_wrist_gain")
    thesis = S.load_scenario("ch8_oc_damping",
                             ["controller.k=[108,108,108,64,64,64]"])
    assert dc.replace(wrist, description=thesis.description) == thesis
    limit = FL.orientation_observer_gain_limit(
        FL.force_loop_parameters(S.load_scenario("ch8_oc_damping")))
    assert np.all((np.asarray(limit) > 32.0) & (np.asarray(limit) < 64.0))


# --- (d) closed loop ------------------------------------------------------------

def _contact_scenario(duration, **controller):
    scenario = S.Scenario(duration_s=duration)
    surface = scenario.station.surface
    surface.enabled = True
    plant, handles = make_control_plant()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, Q0)
    surface.height_m = (handles.tool_tip_frame.CalcPoseInWorld(context)
                        .translation()[2] - GAP)
    surface.friction_coefficient = 0.0
    scenario.trajectory = Circle(axes="xy", frequency_hz=0.2)
    scenario.controller = force_motion_controller(**controller)
    scenario.metrics.error_window_s = [duration / 2, -1.0]
    return scenario


def _run(duration, **controller):
    result = runner.run(_contact_scenario(duration, **controller), name="test")
    assert result.metrics["status"] == "ok", result.metrics["message"]
    return result


def _contact_figures(result):
    t, f = result.logs["cheat.f_contact_W"]
    _, mode = result.logs["impact_switch.mode"]
    k_impact = np.flatnonzero(np.abs(f[2]) > 0.5)[0]
    settled = t >= t[k_impact] + 1.0
    errors = result.logs["controller.tracking_error"][1]
    return {"t": t, "f_z": f[2], "mode": mode[0], "t_impact": t[k_impact],
            "settled": settled,
            "e_xy_mm": np.abs(errors[:2, k_impact:]).max(axis=1) * 1e3}


def _transitions(mode):
    changes = np.flatnonzero(np.diff(mode)) + 1
    return [int(mode[0])] + [int(mode[k]) for k in changes]


@pytest.fixture(scope="module")
def damping_run():
    return _run(4.0, damping_enabled=True)


@pytest.fixture(scope="module")
def no_damping_run():
    return _run(4.0)  # ForceMotionController's default: no damping control


def test_contact_force_settles_to_the_desired_force(damping_run):
    fig = _contact_figures(damping_run)
    # 5 mm at 10 mm/s, plus the approach servo's lag.
    assert 0.5 < fig["t_impact"] < 0.7
    assert _transitions(fig["mode"]) == [APPROACH, DAMPING, FORCE_MOTION]
    f_settled = fig["f_z"][fig["settled"]]
    assert np.mean(f_settled) == pytest.approx(-10.0, rel=0.1)
    # Joint stick-slip (at ~2.36 s, a joint reversing) pushes it to −26 N
    # once (rigid sensor, 1 ms plant step, μ = 0).
    assert np.all(np.abs(f_settled + 10.0) < 20.0)
    assert np.mean(f_settled < -0.5) > 0.99   # (almost) never loses contact
    assert np.all(fig["e_xy_mm"] < 5.0)       # the circle is tracked meanwhile
    metrics = damping_run.metrics
    assert metrics["contact"] and metrics["force_impact_peak_N"] < -5.0


def test_without_damping_the_simulated_impact_is_still_stable(no_damping_run,
                                                              damping_run):
    """Fig. 8.3 reports instability without damping control. In this
    simulation (rigid arm, 1e6 N/m point contact, tool inertia in the F/T
    reading, 10 mm/s approach) the loop without damping settles as well:
    the mode goes straight from approach to force/motion control, and the force
    after settling is as close to f_d as with damping."""
    fig = _contact_figures(no_damping_run)
    assert _transitions(fig["mode"]) == [APPROACH, FORCE_MOTION]
    f_settled = fig["f_z"][fig["settled"]]
    assert np.mean(f_settled) == pytest.approx(-10.0, rel=0.1)
    assert np.all(f_settled < -0.5)
    damped = _contact_figures(damping_run)
    assert abs(np.min(fig["f_z"]) - np.min(damped["f_z"])) < 10.0


def test_the_literal_observer_force_has_no_equilibrium_in_contact(damping_run):
    """Driven by f*_motion alone (8.11), the observer's model misses the
    contact force: with the tool held by the surface its x̃ drifts (26 mm
    after 4 s here, 4.3 mm with the total force, the default)."""
    literal = _run(4.0, observer_force="motion_only", damping_enabled=True)

    def x_tilde_z_mm(result):
        t, x_tilde = result.logs["observer.x_tilde"]
        return 1e3 * np.abs(x_tilde[2, t > 2.0]).max()

    assert x_tilde_z_mm(damping_run) < 6.0
    assert x_tilde_z_mm(literal) > 3.0 * x_tilde_z_mm(damping_run)


def test_the_same_scenario_gives_the_same_run():
    first, second = _run(0.7), _run(0.7)
    for key in ("cheat.state", "controller.F_command", "impact_switch.mode"):
        np.testing.assert_array_equal(first.logs[key][1], second.logs[key][1])
    assert np.any(first.logs["impact_switch.mode"][1] > 0)  # past the impact
