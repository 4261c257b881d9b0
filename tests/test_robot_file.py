"""Your own arm from a robot description file (station.robot: my_arm.yaml,
drake_osc.station.robot_file): a description written here, on the example's
URDF (examples/my_arm/my_arm.urdf, the UR5e's published data with its own
names): it loads, equals the built-in UR5e, runs a stack, and bad files are
errors that name the file and the field."""

import os

import numpy as np
import pytest

from drake_osc.run.runner import run
from drake_osc.run.scenario import ScenarioError, load_scenario
from drake_osc.station.builder import StationConfig, make_control_plant
from drake_osc.station.robot import UR5E, robot_description
from drake_osc.station.robot_file import load_robot_file

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
URDF = os.path.join(ROOT, "examples", "my_arm", "my_arm.urdf")
JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
          "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]


def _description(tmp_path, **changes):
    fields = {"name": "test_arm", "model": URDF,
              "flange_frame": "wrist_3_link", "joint_names": JOINTS,
              "initial_q_rad": [0.0, -1.5707963, 1.5707963, -1.5707963,
                                -1.5707963, 0.0],
              "encoder_counts_per_degree": [1000.0] * 6,
              "friction": {"viscous": [1.0] * 6, "coulomb": [0.5] * 6,
                           "static": [0.2] * 6}}
    fields.update(changes)
    lines = []
    for key, value in fields.items():
        if value is None:
            continue
        if isinstance(value, dict):
            lines.append(f"{key}:")
            lines += [f"  {k}: {v}" for k, v in value.items()]
        elif isinstance(value, list) and value and isinstance(value[0], str):
            lines.append(f"{key}: [{', '.join(value)}]")
        else:
            lines.append(f"{key}: {value}")
    path = tmp_path / f"{fields['name']}.yaml"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def test_a_description_file_is_a_robot(tmp_path):
    robot = robot_description(_description(tmp_path))
    assert robot.name == "test_arm" and list(robot.joint_names) == JOINTS
    # From the model: effort limits, joint limits, reflected rotor inertia.
    assert robot.torque_limits_Nm == (150.0, 150.0, 150.0, 28.0, 28.0, 28.0)
    np.testing.assert_allclose(robot.joint_lower_limits_rad[2], -np.pi,
                               atol=1e-9)
    np.testing.assert_allclose(robot.reflected_inertia_kg_m2,
                               UR5E.reflected_inertia_kg_m2, rtol=1e-12)
    assert robot.friction_preset("identified").coulomb == [0.5] * 6
    # Its station's per-joint defaults are its own.
    config = StationConfig(robot=_description(tmp_path))
    config.friction.preset = "identified"
    config.validate()
    np.testing.assert_array_equal(config.encoder_counts_per_degree(), 1000.0)


def test_the_urdf_arm_equals_the_built_in_ur5e(tmp_path):
    """The same published data through a URDF and through the DH generator:
    the same tool-tip pose and mass matrix at any configuration."""
    plants = [make_control_plant(robot) for robot in
              (load_robot_file(_description(tmp_path)), UR5E)]
    contexts = [plant.CreateDefaultContext() for plant, _ in plants]
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 6)
        poses, masses = [], []
        for (plant, handles), context in zip(plants, contexts):
            plant.SetPositions(context, q)
            poses.append(handles.tool_tip_frame.CalcPoseInWorld(context)
                         .GetAsMatrix4())
            masses.append(plant.CalcMassMatrix(context))
        np.testing.assert_allclose(poses[0], poses[1], atol=1e-9)
        np.testing.assert_allclose(masses[0], masses[1], atol=1e-9)


def test_a_stack_runs_on_the_described_arm(tmp_path):
    metrics = run(load_scenario("ch4_roc", [
        f"station.robot={_description(tmp_path)}",
        "station.friction.preset=identified",
        "station.uncertainty.random_relative=0", "duration_s=1.5"]),
        name="ch4_roc").metrics
    assert metrics["status"] == "ok", metrics.get("message")
    assert max(metrics["max_abs_position_error_mm"]) < 3.0


@pytest.mark.parametrize("changes, expected", [
    ({"flange_frame": None}, r"test_arm\.yaml\.flange_frame is missing"),
    ({"flange_frame": "tool9"}, r"flange_frame = 'tool9': no such frame"),
    ({"joint_names": JOINTS[:5]}, r"joint_names: 5 names; allowed 6"),
    ({"joint_names": JOINTS[:5] + ["shoulder_pan"]},
     r"joint_names\[5\] = 'shoulder_pan': no such joint"),
    ({"joint_names": [JOINTS[1], JOINTS[0]] + JOINTS[2:]},
     r"joint_names\[0\] = 'shoulder_lift_joint': the model's position 1"),
    ({"model": "nowhere.urdf"}, r"\.model = .*nowhere\.urdf.*could not parse"),
    ({"encoder_counts_per_degree": [0.0] * 6},
     r"encoder_counts_per_degree\[0\]"),
    ({"friction": {"viscous": [1.0] * 5, "coulomb": [0.5] * 6,
                   "static": [0.2] * 6}}, r"friction\.viscous"),
])
def test_a_bad_description_names_the_file_and_field(tmp_path, changes,
                                                    expected):
    with pytest.raises(ValueError, match=expected):
        load_robot_file(_description(tmp_path, **changes))


def test_actuators_out_of_joint_order_are_refused(tmp_path):
    """The station's actuation is in actuator order: a model whose first two
    transmissions are swapped is named, not run with swapped torques."""
    text = open(URDF).read()
    first = text.index('  <transmission type="SimpleTransmission" '
                       'name="shoulder_pan_joint_transmission">')
    second = text.index('  <transmission type="SimpleTransmission" '
                        'name="shoulder_lift_joint_transmission">')
    third = text.index('  <transmission type="SimpleTransmission" '
                       'name="elbow_joint_transmission">')
    swapped = (text[:first] + text[second:third] + text[first:second]
               + text[third:])
    model = tmp_path / "swapped.urdf"
    model.write_text(swapped)
    with pytest.raises(ValueError, match=r"actuators drive \['shoulder_lift_"
                                         r"joint', 'shoulder_pan_joint'"):
        load_robot_file(_description(tmp_path, model=str(model)))


def test_the_scenario_error_names_what_a_described_arm_lacks(tmp_path):
    """No model generator: no parametric uncertainty; and a preset it has
    not: both named."""
    robot = f"station.robot={_description(tmp_path)}"
    with pytest.raises(ScenarioError, match="station.uncertainty.random_"
                                            "relative.*no model generator"):
        load_scenario("ch4_roc", [robot, "station.friction.preset=identified"]
                      ).validate()
    with pytest.raises(ScenarioError, match="station.friction.preset.*"
                                            "'identified'"):
        load_scenario("ch4_roc", [robot, "station.uncertainty.random_relative=0"]
                      ).validate()
    with pytest.raises(ScenarioError, match="no such robot description file"):
        load_scenario("ch4_roc", ["station.robot=/no/such/arm.yaml"]).validate()


def test_the_gains_carry_to_a_described_arm(tmp_path):
    """`--robot my_arm.yaml` (gain_transfer.scenario_on_robot) on a
    description written here: the same block inertias as the built-in UR5e
    (the same arm), so the same carried gains, and the stack runs."""
    from drake_osc.analysis.gain_transfer import scenario_on_robot

    path = _description(tmp_path)
    base = load_scenario("ch4_roc", ["station.friction.preset=identified",
                                     "station.uncertainty.random_relative=0",
                                     "duration_s=0.5"])
    carried, transfer = scenario_on_robot(base, path)
    _, built_in = scenario_on_robot(load_scenario("ch4_roc"), "ur5e")
    np.testing.assert_allclose(transfer.motion_ratios,
                               built_in.motion_ratios, rtol=1e-6)
    assert carried.station.robot == path
    metrics = run(carried, name="ch4_roc").metrics
    assert metrics["status"] == "ok", metrics.get("message")
