"""The UR5e (station.robot: ur5e) against its published sources, built another
way than from the SDF, and the loops on it.

Kinematics: the URDF chain of ros-industrial/universal_robot's
ur_description/config/ur5e/default_kinematics.yaml (each joint's origin x, y,
z, roll, pitch, yaw, then its rotation about z). Dynamics: the URDF inertials
of UniversalRobots/Universal_Robots_ROS2_Description's
config/ur5e/physical_parameters.yaml (centre of mass in the URDF link frame,
the inertia frame's rotation, the tensor) on that chain, M(q) = Σ m Jvᵀ Jv +
Jωᵀ I_W Jω + diag(G² J_m) and g(q) = Σ m Jvᵀ g. The values below are those
files' (the sources of drake_osc/station/ur5e.py, which writes the model from
UR's DH table in DH frames instead).
"""

import re

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JointActuatorIndex

from drake_osc.common.resources import models_dir
from drake_osc.run.runner import run
from drake_osc.run.scenario import ScenarioError, build_closed_loop, load_scenario
from drake_osc.station import ur5e as U
from drake_osc.station.builder import StationConfig
from drake_osc.station.models import make_parser, ur5e_sdf
from drake_osc.station.robot import UR5E, robot_description

# default_kinematics.yaml: (x, y, z, roll, pitch, yaw) of each joint's origin.
KINEMATICS = [
    (0, 0, 0.1625, 0, 0, 0),
    (0, 0, 0, 1.570796327, 0, 0),
    (-0.425, 0, 0, 0, 0, 0),
    (-0.3922, 0, 0.1333, 0, 0, 0),
    (0, -0.0997, -2.044881182297852e-11, 1.570796327, 0, 0),
    (0, 0.09959999999999999, -2.042830148012698e-11, 1.570796326589793,
     3.141592653589793, 3.141592653589793),
]
# physical_parameters.yaml (ROS 2): mass, centre of mass in the URDF link
# frame, the inertial frame's roll, the tensor (ixx, ixy, ixz, iyy, iyz, izz).
INERTIALS = [
    (3.761, (0.0, -0.00193, -0.02561), 1.570796326794897,
     (0.00700210, 0.00000073, -0.00001053, 0.00648091, 0.00049994,
      0.00657286)),
    (8.058, (-0.2125, 0.0, 0.11336), 0.0,
     (0.01505885, -0.00005400, 0.00000563, 0.33388086, -0.00000181,
      0.33247207)),
    (2.846, (-0.2422, 0.0, 0.0265), 0.0,
     (0.00399632, -0.00001365, 0.00137272, 0.07879254, -0.00000660,
      0.07848510)),
    (1.37, (0.0, -0.01634, -0.0018), 1.570796326794897,
     (0.00165491, -0.00000282, -0.00000438, 0.00135962, 0.00010157,
      0.00126279)),
    (1.3, (0.0, 0.01634, -0.0018), -1.570796326794897,
     (0.00135617, -0.00000274, 0.00000444, 0.00127827, -0.00005048,
      0.00096614)),
    (0.365, (0.0, 0.0, -0.001159), 0.0,
     (0.00018694, 0.00000006, -0.00000017, 0.00018908, -0.00000092,
      0.00025756)),
]
GRAVITY = np.array([0.0, 0.0, -9.81])


def _urdf_frames(q):
    """X_W,link_i of the URDF chain at q (base at the world origin)."""
    X, frames = RigidTransform(), []
    for (x, y, z, roll, pitch, yaw), angle in zip(KINEMATICS, q):
        X = X @ RigidTransform(RollPitchYaw(roll, pitch, yaw), [x, y, z]) @ (
            RigidTransform(RotationMatrix.MakeZRotation(angle)))
        frames.append(X)
    return frames


def _urdf_mass_matrix_and_gravity(q):
    frames = _urdf_frames(q)
    origins = [X.translation() for X in frames]
    axes = [X.rotation().matrix()[:, 2] for X in frames]
    M = np.diag(U.GEAR_RATIO**2 * U.MOTOR_INERTIA)
    g = np.zeros(6)
    for i, (mass, com, roll, (ixx, ixy, ixz, iyy, iyz, izz)) in enumerate(
            INERTIALS):
        R = frames[i].rotation().matrix() @ RotationMatrix.MakeXRotation(
            roll).matrix()
        p_com = frames[i].multiply(np.asarray(com))
        Jv, Jw = np.zeros((3, 6)), np.zeros((3, 6))
        for j in range(i + 1):
            Jv[:, j] = np.cross(axes[j], p_com - origins[j])
            Jw[:, j] = axes[j]
        inertia = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        M += mass * Jv.T @ Jv + Jw.T @ (R @ inertia @ R.T) @ Jw
        g += -mass * Jv.T @ GRAVITY
    return M, g


@pytest.fixture(scope="module")
def bare_ur5e():
    plant = MultibodyPlant(0.0)
    make_parser(plant).AddModels(url="package://drake_osc/ur5e.sdf")
    plant.Finalize()
    return plant, plant.CreateDefaultContext()


def test_committed_sdf_is_generator_output():
    with open(f"{models_dir()}/ur5e.sdf") as f:
        assert f.read() == ur5e_sdf(), "run: python models/make_arm_sdfs.py"


def test_kinematics_equal_the_calibrated_urdf_chain(bare_ur5e):
    """DH frame 6 (the flange) is the URDF's wrist_3_link frame."""
    plant, context = bare_ur5e
    rng = np.random.default_rng(5)
    for _ in range(8):
        q = rng.uniform(-np.pi, np.pi, 6)
        plant.SetPositions(context, q)
        X_ours = plant.GetFrameByName("dh6").CalcPoseInWorld(context)
        X_urdf = _urdf_frames(q)[-1]
        np.testing.assert_allclose(X_ours.translation(), X_urdf.translation(),
                                   atol=1e-9)
        np.testing.assert_allclose(X_ours.rotation().matrix(),
                                   X_urdf.rotation().matrix(), atol=1e-9)


def test_dynamics_equal_the_urdf_inertials(bare_ur5e):
    plant, context = bare_ur5e
    rng = np.random.default_rng(6)
    for _ in range(8):
        q = rng.uniform(-np.pi, np.pi, 6)
        plant.SetPositions(context, q)
        M_urdf, g_urdf = _urdf_mass_matrix_and_gravity(q)
        np.testing.assert_allclose(plant.CalcMassMatrix(context), M_urdf,
                                   atol=1e-9)
        np.testing.assert_allclose(
            -plant.CalcGravityGeneralizedForces(context), g_urdf, atol=1e-9)


def test_reflected_rotor_inertia_and_limits_are_declared(bare_ur5e):
    plant, _ = bare_ur5e
    actuators = [plant.get_joint_actuator(JointActuatorIndex(i))
                 for i in range(6)]
    np.testing.assert_allclose([a.default_reflected_inertia()
                                for a in actuators],
                               U.GEAR_RATIO**2 * U.MOTOR_INERTIA, rtol=1e-12)
    np.testing.assert_allclose([a.effort_limit() for a in actuators],
                               [150, 150, 150, 28, 28, 28])


def test_the_station_takes_the_robots_own_defaults():
    config = StationConfig(robot="ur5e")
    config.validate()
    assert robot_description("ur5e") is UR5E
    np.testing.assert_array_equal(config.initial_q(), UR5E.initial_q_rad)
    np.testing.assert_array_equal(config.torque_limits(), U.PEAK_JOINT_TORQUE)
    np.testing.assert_array_equal(config.encoder_counts_per_degree(),
                                  U.ENCODER_COUNTS_PER_DEGREE)
    # The thesis' friction, scaled to the UR5e's torque limits.
    theta = config.friction.resolve(UR5E).theta()
    np.testing.assert_allclose(theta[6], 4.9 * 150 / 56)
    with pytest.raises(ValueError, match="station.robot = 'ur10'.*'puma560', "
                                         "'ur5e'"):
        StationConfig(robot="ur10").validate()


@pytest.mark.parametrize("name", ["ch4_roc", "reference_ideal"])
def test_the_issues_runs_on_the_ur5e(name):
    """`drake-osc run NAME --set station.robot=ur5e --duration 3`: ok, and
    ch4_roc within 3 mm."""
    metrics = run(load_scenario(name, ["station.robot=ur5e", "duration_s=3"]),
                  name=name).metrics
    assert metrics["status"] == "ok", metrics.get("message")
    assert max(metrics["max_abs_position_error_mm"]) < 3.0


@pytest.mark.parametrize("joint, q", [
    (5, [0.0, -1.5708, 1.5708, -1.5708, 0.0, 0.0]),    # wrist: q5 = 0
    (3, [0.0, -1.5708, 0.0, -1.5708, -1.5708, 0.0])])  # elbow: q3 = 0
def test_a_singular_start_is_refused_naming_the_joint(joint, q):
    with pytest.raises(ScenarioError, match=rf"singular, cond\(J\) = .*moving "
                                            rf"joint {joint} \(joint{joint}\)"):
        build_closed_loop(load_scenario("ch4_roc", [
            "station.robot=ur5e", f"station.initial_q_rad={q}"]))


def test_a_singularity_on_the_way_names_its_joint():
    """OperationalSpaceModel.evaluate at the UR5e's wrist singularity: the
    error gives the condition number and the joints of the lost motion
    (4 and 6, aligned)."""
    from drake_osc.math.opspace import (OperationalSpaceModel,
                                        SingularConfigurationError)
    from drake_osc.station.builder import make_control_plant

    plant, handles = make_control_plant(UR5E)
    model = OperationalSpaceModel(plant, handles.tool_tip_frame)
    with pytest.raises(SingularConfigurationError,
                       match=r"condition number of J is .*mostly joints 4, 6\."):
        model.evaluate([0.0, -1.5708, 1.5708, -1.5708, 1e-9, 0.0])


def test_a_pass_near_a_singularity_is_a_status():
    """A run whose J(q) reaches cond 100 (the UR5e's wrist at q5 = −3°:
    cond 147; reference_ideal, a joint-space law, holds it) is reported as
    status near_singular with its condition number, the time and the joints
    of the motion J nearly loses; a run far from one keeps status ok with
    its peak in metrics.json."""
    q = [0.0, -1.5708, 1.5708, -1.5708, float(np.radians(-3.0)), 0.0]
    metrics = run(load_scenario("reference_ideal", [
        "station.robot=ur5e", f"station.initial_q_rad={q}",
        "duration_s=0.2"]), name="reference_ideal").metrics
    assert metrics["status"] == "near_singular", metrics["message"]
    assert 100.0 < metrics["max_condition_number"] < 200.0
    assert re.search(r"cond\(J\) reached 1\d\d at t = 0\.\d+ s .*joints 4, 6",
                     metrics["message"]), metrics["message"]
    far = run(load_scenario("reference_ideal", [
        "station.robot=ur5e", "duration_s=0.2"]),
        name="reference_ideal").metrics
    assert far["status"] == "ok"
    assert 8.0 < far["max_condition_number"] < 20.0


def test_the_contact_task_runs_on_the_ur5e():
    """ur5e_ch8_oc_damping (the fast path) through its approach and impact:
    its surface 5 mm under the UR5e's start tool tip, reached in about
    0.5 s at the approach's 10 mm/s."""
    scenario = load_scenario("ur5e_ch8_oc_damping",
                             ["duration_s=1.0", "controller.fused=true"])
    tip = scenario.station.start_tool_tip()
    placed = scenario.station.placed_surface()
    assert placed.height_m == pytest.approx(tip[2] - 0.005, abs=1e-12)
    np.testing.assert_allclose(placed.center_xy_m, tip[:2], atol=1e-12)
    metrics = run(scenario, name="ur5e_ch8_oc_damping").metrics
    assert metrics["status"] == "ok", metrics.get("message")
    assert 0.5 < metrics["impact_time_s"] < 0.8


def test_a_fast_path_that_diverges_is_a_status_not_a_crash():
    """ch3_oc on the fast path at the UR5e's q5 = −60° with the thesis'
    gains diverges within 0.1 s; its estimate reaches the plant's
    SetVelocities, where Drake would abort the process on a NaN: the model
    refuses it first, and the run ends as a status with its message."""
    q = [0.0, -1.5708, 1.5708, -1.5708, -1.0472, 0.0]
    metrics = run(load_scenario("ch3_oc", [
        "station.robot=ur5e", f"station.initial_q_rad={q}", "duration_s=0.2",
        "controller.fused=true"]), name="ch3_oc").metrics
    assert metrics["status"] in ("error", "unstable")
    assert metrics["message"]
