"""The compiled rigid-body terms (math.serial_chain, kernels.serial_chain)
equal Drake's calls on the same plant, and OperationalSpaceModel takes
them where the plant allows and Drake's calls where it does not."""

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (JacobianWrtVariable, PrismaticJoint,
                                    RevoluteJoint, RotationalInertia, SpatialInertia,
                                    WeldJoint)
from pydrake.math import RigidTransform, RollPitchYaw

from drake_osc.math.opspace import OperationalSpaceModel
from drake_osc.math.serial_chain import SerialChain, UnsupportedChain
from drake_osc.station.builder import make_control_plant
from drake_osc.station.robot import robot_description
from drake_osc.station.robot_file import load_robot_file
from tests.conftest import Q0

EXAMPLE_ARM = "examples/my_arm/my_arm.yaml"
TOLERANCE = 1e-12  # of each term's largest entry (at least 1)


def _drake_terms(plant, frame_E, q, qdot):
    """{term: value} from Drake's own calls at (q, q̇)."""
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    plant.SetVelocities(context, qdot)
    W = plant.world_frame()
    X_WE = frame_E.CalcPoseInWorld(context)
    return dict(
        p_WE=X_WE.translation(), R_WE=X_WE.rotation().matrix(),
        J_spatial=plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, frame_E, np.zeros(3), W, W),
        A=plant.CalcMassMatrix(context),
        g=-plant.CalcGravityGeneralizedForces(context),
        C_qdot=plant.CalcBiasTerm(context),
        bias=plant.CalcBiasSpatialAcceleration(
            context, JacobianWrtVariable.kV, frame_E, np.zeros(3), W,
            W).get_coeffs())


def _chain_terms(chain, q, qdot):
    p_WE, R_WE, J_spatial, A, g = chain.plant_terms(q)
    C_qdot, bias = chain.velocity_terms(qdot)
    return dict(p_WE=p_WE, R_WE=R_WE, J_spatial=J_spatial, A=A, g=g,
                C_qdot=C_qdot, bias=bias)


def _assert_terms_equal(actual, expected, where):
    for name, value in expected.items():
        scale = max(1.0, float(np.max(np.abs(value))))
        np.testing.assert_allclose(actual[name], value, rtol=0.0,
                                   atol=TOLERANCE * scale,
                                   err_msg=f"{name} {where}")


def _plant(robot):
    if robot.endswith(".yaml"):
        return make_control_plant(load_robot_file(robot))
    return make_control_plant(robot_description(robot))


@pytest.mark.parametrize("robot", ["puma560", "ur5e", EXAMPLE_ARM])
def test_every_term_equals_drakes(robot):
    """At 20 random configurations and joint velocities (angles over
    ±π, velocities to 3 rad/s): x(q), J, A, g, C q̇ and J̇q̇ of the tool
    tip to 1e-12 of each term's size."""
    plant, handles = _plant(robot)
    chain = SerialChain.from_plant(plant, handles.tool_tip_frame)
    rng = np.random.default_rng(2007)
    for trial in range(20):
        q, qdot = rng.uniform(-np.pi, np.pi, 6), rng.uniform(-3.0, 3.0, 6)
        _assert_terms_equal(_chain_terms(chain, q, qdot),
                            _drake_terms(plant, handles.tool_tip_frame, q,
                                         qdot),
                            f"on {robot}, trial {trial}")


def _odd_arm(prismatic=False, links=3):
    """`links` links whose joints have rotated frames on both sides, a tilted
    non-unit axis, a weld with its own X_FM, a massless frame body and a
    reflected inertia: what the PUMA and UR5e files do not exercise."""
    plant = MultibodyPlant(0.0)
    rpy = RollPitchYaw
    parent = plant.world_body()
    bodies = []
    for i in range(links):
        body = plant.AddRigidBody(
            f"link{i}", SpatialInertia.MakeFromCentralInertia(
                mass=2.0 - 0.2 * i, p_PScm_E=[0.1, -0.05 * i, 0.2],
                I_SScm_E=RotationalInertia(0.05, 0.04 + 0.003 * i, 0.03, 0.002,
                                           -0.001, 0.003)))
        X_PF = RigidTransform(rpy(0.3 * i, -0.2, 0.1), [0.0, 0.1 * i, 0.4])
        X_BM = RigidTransform(rpy(-0.1, 0.2 * i, 0.4), [0.02, 0.0, -0.03])
        frame_F = plant.AddFrame(_fixed(f"F{i}", parent, X_PF))
        frame_M = plant.AddFrame(_fixed(f"M{i}", body, X_BM))
        if prismatic and i == 1:
            joint = PrismaticJoint(f"joint{i}", frame_F, frame_M, [0, 0, 1])
        else:
            joint = RevoluteJoint(f"joint{i}", frame_F, frame_M,
                                  [0.3, 1.0 + i, -0.5])
        joint = plant.AddJoint(joint)
        actuator = plant.AddJointActuator(f"motor{i}", joint)
        actuator.set_default_rotor_inertia(1e-4 * (i + 1))
        actuator.set_default_gear_ratio(50.0 + 10 * i)
        parent = body
        bodies.append(body)
    tool = plant.AddRigidBody("tool", SpatialInertia.SolidSphereWithMass(
        0.5, 0.03).Shift([0.0, 0.0, -0.05]))
    plant.AddJoint(WeldJoint("tool_weld", parent.body_frame(),
                             tool.body_frame(),
                             RigidTransform(rpy(0.5, 0.0, -0.3),
                                            [0.0, 0.0, 0.1])))
    frame_E = plant.AddFrame(_fixed("tip", tool, RigidTransform(
        rpy(0.0, 0.2, 0.0), [0.01, 0.02, 0.12])))
    plant.Finalize()
    return plant, frame_E


def _fixed(name, body, X):
    from pydrake.multibody.tree import FixedOffsetFrame
    return FixedOffsetFrame(name, body.body_frame(), X)


def test_an_arm_of_rotated_frames_and_welds_equals_drakes():
    plant, frame_E = _odd_arm()
    chain = SerialChain.from_plant(plant, frame_E)
    rng = np.random.default_rng(5)
    for trial in range(20):
        q, qdot = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-3.0, 3.0, 3)
        _assert_terms_equal(_chain_terms(chain, q, qdot),
                            _drake_terms(plant, frame_E, q, qdot),
                            f"trial {trial}")


def test_another_joint_type_is_refused_naming_it():
    plant, frame_E = _odd_arm(prismatic=True)
    with pytest.raises(UnsupportedChain, match="'joint1' is a prismatic"):
        SerialChain.from_plant(plant, frame_E)


def test_the_model_takes_the_compiled_terms_and_agrees_with_drakes():
    """OperationalSpaceModel's default is compiled on the PUMA, and its
    evaluate() and velocity products equal those of dynamics="drake"."""
    plant, handles = make_control_plant()
    compiled = OperationalSpaceModel(plant, handles.tool_tip_frame)
    drake = OperationalSpaceModel(plant, handles.tool_tip_frame,
                                  dynamics="drake")
    assert (compiled.dynamics, drake.dynamics) == ("compiled", "drake")
    q, xdot = Q0 + 0.1, np.array([0.1, -0.05, 0.02, 0.3, -0.2, 0.1])
    a, b = compiled.evaluate(q), drake.evaluate(q)
    for name in ("p_WE", "R_WE", "J", "J_inv", "A", "g", "Lambda", "p"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name),
                                   rtol=1e-12, atol=1e-12, err_msg=name)
    drake.evaluate(Q0)  # another state's positions in the context since
    compiled.evaluate(Q0)
    np.testing.assert_allclose(a.bias(xdot), b.bias(xdot), rtol=1e-12,
                               atol=1e-12)
    np.testing.assert_allclose(compiled.calc_pose(q)[0], drake.calc_pose(q)[0],
                               rtol=0.0, atol=1e-15)
    np.testing.assert_allclose(compiled.jacobian(q), drake.jacobian(q),
                               rtol=0.0, atol=1e-14)


def test_the_model_keeps_drakes_calls_where_the_chain_is_unsupported():
    plant, frame_E = _odd_arm(prismatic=True, links=6)
    assert OperationalSpaceModel(plant, frame_E).dynamics == "drake"
    with pytest.raises(UnsupportedChain, match="prismatic"):
        OperationalSpaceModel(plant, frame_E, dynamics="compiled")
    plant, handles = make_control_plant()
    with pytest.raises(ValueError, match="dynamics must be one of"):
        OperationalSpaceModel(plant, handles.tool_tip_frame, dynamics="numba")


def test_a_nan_in_the_compiled_terms_is_a_nan_not_a_crash():
    """Drake's SetPositions aborts on a NaN; the compiled terms return NaN
    (the loop's divergence checks then report it)."""
    plant, handles = make_control_plant()
    chain = SerialChain.from_plant(plant, handles.tool_tip_frame)
    q = Q0.copy()
    q[2] = np.nan
    assert np.isnan(chain.plant_terms(q)[3]).any()
    assert np.isnan(chain.velocity_terms(np.full(6, np.nan))[0]).all()


def test_the_terms_at_several_velocities_are_those_at_each_to_the_bit():
    """OperationalSpaceModel.velocity_terms_at (one compiled call) gives
    velocity_terms at each velocity exactly: the fast path, which calls
    it, and the composed systems, which call velocity_terms, stay equal."""
    plant, handles = make_control_plant()
    model = OperationalSpaceModel(plant, handles.tool_tip_frame)
    model.plant_terms(Q0 + 0.2)
    qdots = np.random.default_rng(3).uniform(-2.0, 2.0, (3, 6))
    rows = model.velocity_terms_at(*qdots)
    assert rows.shape == (3, 12)
    for row, qdot in zip(rows, qdots):
        C_one, bias_one = model.velocity_terms(qdot)
        np.testing.assert_array_equal(row[:-6], C_one)
        np.testing.assert_array_equal(row[-6:], bias_one)
