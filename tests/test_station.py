"""The truth station: ports, sensors, the control plant, and the loop timing."""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from conftest import simulate_with_constant_actuation
from drake_osc.station import puma560 as P
from drake_osc.station.builder import (DEFAULT_INITIAL_Q, StationConfig,
                               make_control_plant, make_station)

Q0 = np.array(DEFAULT_INITIAL_Q)


def _frictionless(**kwargs):
    config = StationConfig(**kwargs)
    config.friction.preset = "none"
    return config


def _gravity_torque(station, q):
    plant = station.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return -plant.CalcGravityGeneralizedForces(context)


def test_station_ports():
    station = make_station(StationConfig())
    diagram = station.diagram
    assert diagram.num_input_ports() == 1
    assert diagram.GetInputPort("actuation").size() == 6
    sizes = {"q_measured": 6, "F_S": 6, "cheat.state": 12,
             "cheat.friction_torque": 6, "cheat.f_contact_W": 3,
             "cheat.actuation_applied": 6}
    for name, size in sizes.items():
        assert diagram.GetOutputPort(name).size() == size
    for name in ("contact_results", "query_object"):
        assert diagram.HasOutputPort(name)


def test_control_plant_is_nominal_and_truth_plant_differs_only_as_configured():
    control_plant, _ = make_control_plant()
    control_context = control_plant.CreateDefaultContext()
    control_plant.SetPositions(control_context, Q0)
    M_control = control_plant.CalcMassMatrix(control_context)

    def truth_M(config):
        station = make_station(config)
        context = station.plant.CreateDefaultContext()
        return station.plant.CalcMassMatrix(context)  # default q = initial q

    np.testing.assert_allclose(truth_M(StationConfig()), M_control, rtol=1e-12)
    with_payload = StationConfig()
    with_payload.payload.mass_kg = 1.5
    assert np.max(np.abs(truth_M(with_payload) - M_control)) > 0.05
    perturbed = StationConfig()
    perturbed.uncertainty.mass_scale = [1, 1.2, 1, 1, 1, 1]
    station = make_station(perturbed)
    link2 = station.plant.GetBodyByName("link2")
    context = station.plant.CreateDefaultContext()
    assert link2.get_mass(context) == pytest.approx(1.2 * 17.4)
    nominal_link2 = control_plant.GetBodyByName("link2")
    assert nominal_link2.get_mass(control_context) == pytest.approx(17.4)


def test_random_uncertainty_is_seeded():
    a, b = StationConfig(), StationConfig()
    for config in (a, b):
        config.uncertainty.random_relative = 0.1
        config.uncertainty.seed = 4
    np.testing.assert_array_equal(a.uncertainty.scales()[0],
                                  b.uncertainty.scales()[0])
    assert not a.uncertainty.is_nominal()
    assert np.all(np.abs(a.uncertainty.scales()[0] - 1) <= 0.1)


def test_encoders_quantize_to_one_count():
    station = make_station(_frictionless())
    context = station.diagram.CreateDefaultContext()
    plant_context = station.plant.GetMyContextFromRoot(context)
    q = Q0 + np.array([1e-4, -2.3e-4, 3.1e-5, 7e-4, -5e-5, 2e-4])
    station.plant.SetPositions(plant_context, q)
    q_measured = station.diagram.GetOutputPort("q_measured").Eval(context)
    counts_per_radian = P.ENCODER_COUNTS_PER_DEGREE * 180 / np.pi
    counts = q_measured * counts_per_radian
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    assert np.all(np.abs(q_measured - q) <= 0.5 / counts_per_radian + 1e-12)
    assert np.any(q_measured != q)


def _tool_weight_in_world(station):
    context = station.plant.CreateDefaultContext()
    mass = station.handles.tool_body.get_mass(context)
    return mass * np.array([0.0, 0.0, -9.81])


def _R_WS(station, root_context):
    plant_context = station.plant.GetMyContextFromRoot(root_context)
    return station.handles.tool_body.EvalPoseInWorld(
        plant_context).rotation().matrix()


def test_ft_sensor_reads_the_tool_weight_at_rest():
    config = _frictionless()
    config.force_sensor.tare = False
    station = make_station(config)
    _, root_context = simulate_with_constant_actuation(
        station, _gravity_torque(station, Q0), 0.2)
    station_context = station.diagram.GetMyContextFromRoot(root_context)
    F_S = station.diagram.GetOutputPort("F_S").Eval(station_context)
    f_W = _R_WS(station, root_context) @ F_S[:3]
    np.testing.assert_allclose(f_W, _tool_weight_in_world(station), atol=1e-3)
    # Tared at the initial pose, the same reading is zero.
    tared = make_station(_frictionless())
    np.testing.assert_allclose(tared.ft_sensor.tare_wrench(), F_S, atol=1e-3)


def test_ft_sensor_reads_pressing_force_minus_tool_weight_in_steady_contact():
    """Press down with P = 20 N on a surface right under the tool tip."""
    config = _frictionless()
    config.force_sensor.tare = False
    control_plant, handles = make_control_plant()
    context = control_plant.CreateDefaultContext()
    control_plant.SetPositions(context, Q0)
    p_tip = handles.tool_tip_frame.CalcPoseInWorld(context).translation()
    config.surface.enabled = True
    config.surface.center_xy_m = p_tip[:2].tolist()
    config.surface.height_m = float(p_tip[2]) - 1e-4
    station = make_station(config)
    plant = station.plant
    plant_context = plant.CreateDefaultContext()
    J = plant.CalcJacobianTranslationalVelocity(
        plant_context, JacobianWrtVariable.kV, station.handles.tool_tip_frame,
        np.zeros(3),
        plant.world_frame(), plant.world_frame())
    pressing = 20.0
    u = _gravity_torque(station, Q0) + J.T @ np.array([0.0, 0.0, -pressing])
    _, root_context = simulate_with_constant_actuation(station, u, 1.0)
    station_context = station.diagram.GetMyContextFromRoot(root_context)
    F_S = station.diagram.GetOutputPort("F_S").Eval(station_context)
    f_W = _R_WS(station, root_context) @ F_S[:3]
    expected = np.array([0.0, 0.0, pressing]) + _tool_weight_in_world(station)
    np.testing.assert_allclose(f_W, expected, atol=0.05 * pressing)
    f_contact = station.diagram.GetOutputPort("cheat.f_contact_W").Eval(
        station_context)
    np.testing.assert_allclose(f_contact, [0, 0, -pressing], atol=0.05 * pressing)


class _StepCommand(LeafSystem):
    """A 1 ms controller whose latched command steps to `u_after` at t_step."""

    def __init__(self, period, u_before, u_after, t_step):
        super().__init__()
        self._u = (np.asarray(u_before), np.asarray(u_after))
        self._t_step = t_step
        state = self.DeclareDiscreteState(np.asarray(u_before))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._Update)
        self.DeclareStateOutputPort("u", state)

    def _Update(self, context, discrete_state):
        after = context.get_time() >= self._t_step - 1e-12
        discrete_state.set_value(self._u[int(after)])


@pytest.mark.parametrize("substeps,delay_steps", [(1, 1), (2, 2), (2, 1), (4, 3)])
def test_command_computed_at_tk_acts_after_the_command_delay(substeps,
                                                             delay_steps):
    """Default: one control period; configurable in plant steps."""
    T = 1e-3
    h = T / substeps
    config = _frictionless(plant_time_step_s=h, control_period_s=T,
                           command_delay_s=delay_steps * h)
    station = make_station(config)
    hold = _gravity_torque(station, Q0)
    kick = hold + np.array([5.0, 0, 0, 0, 0, 0])  # joint 1: no gravity load
    t_step = 0.010
    builder = DiagramBuilder()
    builder.AddSystem(station.diagram)
    command = builder.AddSystem(_StepCommand(T, hold, kick, t_step))
    builder.Connect(command.get_output_port(),
                    station.diagram.GetInputPort("actuation"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_context()
    state_port = station.diagram.GetOutputPort("cheat.state")

    def joint1_speed_at(t):
        simulator.AdvanceTo(t)
        return state_port.Eval(station.diagram.GetMyContextFromRoot(context))[6]

    delay = delay_steps * h
    assert abs(joint1_speed_at(t_step + delay)) < 1e-9
    assert joint1_speed_at(t_step + delay + h) > 1e-4


def test_bad_station_values_name_the_field():
    config = StationConfig(plant_time_step_s=0.0003)
    with pytest.raises(ValueError, match="plant_time_step_s"):
        make_station(config)
    config = StationConfig(command_delay_s=2e-3)
    with pytest.raises(ValueError, match="command_delay_s"):
        make_station(config)
    config = StationConfig(torque_limit_Nm=[1.0] * 5)
    with pytest.raises(ValueError, match=r"station\.torque_limit_Nm = .* has 5 "
                       r"values: allowed 6"):
        make_station(config)
    config = StationConfig()
    config.friction.preset = "sticky"
    with pytest.raises(ValueError, match=r"station\.friction\.preset = 'sticky': "
                       "allowed 'thesis', 'corke', 'none'"):
        make_station(config)
    for field, value in [("payload.mass_kg", float("nan")),
                         ("surface.stiffness_N_per_m", float("inf")),
                         ("encoders.noise_std_counts", -1.0),
                         ("robot", "kuka")]:
        config = StationConfig()
        config.surface.enabled = True
        head, _, leaf = field.rpartition(".")
        setattr(getattr(config, head) if head else config, leaf, value)
        with pytest.raises(ValueError, match=rf"station\.{field} = "):
            make_station(config)


def test_torque_limit_is_what_the_plant_applies():
    """Drake clamps at the actuators' effort limits: they follow the config."""
    config = _frictionless(torque_limit_Nm=[500.0] * 6)
    station = make_station(config)
    for index in station.plant.GetJointActuatorIndices():
        assert station.plant.get_joint_actuator(index).effort_limit() == 500.0
    u = _gravity_torque(station, Q0) + np.array([300.0, 0, 0, 0, 0, 0])
    _, root_context = simulate_with_constant_actuation(station, u, 0.01)
    station_context = station.diagram.GetMyContextFromRoot(root_context)
    applied = station.diagram.GetOutputPort("cheat.actuation_applied").Eval(
        station_context)
    np.testing.assert_allclose(applied, np.clip(u, -500, 500))
    # 300 N m on joint 1 over 10 ms: v = ∫ τ/M dt, far beyond a 97 N m clamp.
    speed = station.diagram.GetOutputPort("cheat.state").Eval(station_context)[6]
    M11 = station.plant.CalcMassMatrix(station.plant.CreateDefaultContext())[0, 0]
    assert speed == pytest.approx(300.0 * 0.01 / M11, rel=0.05)


@pytest.mark.parametrize("robot", ["puma560", "ur5e"])
def test_the_surface_is_placed_from_the_robot(robot):
    """station.surface without height_m and center_xy_m: gap_m below the
    robot's start tool tip and centred under it, in the station built (its
    X_W_surface)."""
    config = StationConfig(robot=robot)
    config.surface.enabled = True
    config.surface.gap_m = 0.003
    tip = config.start_tool_tip()
    station = make_station(config)
    np.testing.assert_allclose(station.X_W_surface.translation(),
                               [tip[0], tip[1], tip[2] - 0.003], atol=1e-12)


def test_the_thesis_surface_is_the_placement_rule():
    """The PUMA contact scenarios' written surface is the rule's: 5 mm under
    the start tip to 1e-9 m, centred under it to 0.5 mm (rounded to mm)."""
    from drake_osc.run.scenario import load_scenario

    written = load_scenario("ch8_oc_damping").station
    placed = load_scenario("ch8_oc_damping", [
        "station.surface.height_m=null",
        "station.surface.center_xy_m=null"]).station.placed_surface()
    assert placed.height_m == pytest.approx(written.surface.height_m, abs=1e-9)
    np.testing.assert_allclose(placed.center_xy_m, written.surface.center_xy_m,
                               atol=5e-4)


def test_a_surface_the_start_tip_is_not_above_is_refused():
    """The PUMA's written surface on the UR5e (its tip 165 mm under that
    face's plane and beside the face): an error naming station.surface and
    the fix; a gap of 0 is refused by name."""
    from drake_osc.run.scenario import load_scenario

    station = load_scenario("ch8_oc_damping", ["station.robot=ur5e"]).station
    with pytest.raises(ValueError, match=r"station\.surface: the ur5e's tool "
                       r"tip at its start pose, \(-0\.4919, -0\.1333, 0\.3379\)"
                       r" m, is below and beside the face .*height_m=null"):
        make_station(station)
    config = StationConfig()
    config.surface.enabled = True
    config.surface.gap_m = 0.0
    with pytest.raises(ValueError, match=r"station\.surface\.gap_m"):
        config.validate()


def test_a_placed_gap_beyond_the_approach_is_refused():
    """A surface placed further below the tip than the approach travels
    (controller.approach_max_travel_m, 50 mm) is refused by name."""
    from drake_osc.run.scenario import ScenarioError, load_scenario

    scenario = load_scenario("ur5e_ch8_oc_damping",
                             ["station.surface.gap_m=0.06"])
    with pytest.raises(ScenarioError, match=r"station\.surface\.gap_m = 0\.06"
                       r".*approach_max_travel_m = 0\.05"):
        scenario.validate()


def test_replicates_shift_a_placed_surface():
    """contact_convergence's replicate overrides shift the placed height of
    a scenario that leaves it to the robot."""
    from drake_osc.run.scenario import load_scenario
    from drake_osc.thesis.contact_convergence import (
        surface_replicate_overrides)

    (item,) = surface_replicate_overrides("ur5e_ch8_oc_damping", 1)
    placed = load_scenario("ur5e_ch8_oc_damping").station.placed_surface()
    assert item.startswith("station.surface.height_m=")
    assert float(item.split("=")[1]) > placed.height_m
