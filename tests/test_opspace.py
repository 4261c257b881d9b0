"""drake_osc.math.opspace against finite differences and against Drake's own paths.

Every check compares two independent computations: J and Jdot qdot against finite
differences of the forward kinematics, Lambda/Psi/p together against Drake's
inverse dynamics, the bilinear Psi(x, a) b against a Christoffel form built from
finite differences of A(q).
"""

import numpy as np
import pytest
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces

from drake_osc.station import puma560 as P
from drake_osc.station.robot import add_robot
from drake_osc.math.opspace import (
    OperationalSpaceModel,
    SingularConfigurationError,
    estimation_error,
    estimation_error_linearized,
    orientation_error,
    pose_error,
)
from drake_osc.math.trajectories import Circle, CircleTrajectory

# The brief's regular configuration: q5 = -0.8 rad (wrist), q3 = -2.4 rad is
# 0.88 rad from the elbow singularity q3 = atan2(a3, d4) - pi/2 = -1.524 rad, and
# the wrist centre is 0.70 m from the joint-1 axis (shoulder). cond(J) = 13.5.
Q_REGULAR = np.array([0.0, 0.6, -2.4, 0.0, -0.8, 0.0])

# Recommended start of the circle task: RTB's "nominal" qn with q5 negated, so the
# tool points straight down (tool z = -world z, q2 + q3 + q5 = -pi), elbow up,
# tool tip at (0.596, -0.150, 0.507) m. cond(J) = 7.9, smallest singular value
# 0.24; q3 is 1.62 rad from the elbow singularity, |q5| = 45 deg, and every joint
# is at least 45 deg inside its limits.
Q_CIRCLE_START = np.array([0.0, np.pi / 4, -np.pi, 0.0, -np.pi / 4, 0.0])

Q_ELBOW_SINGULARITY = np.arctan2(P.DH_A[2], P.DH_D[3]) - np.pi / 2

SINGULAR_CONFIGURATIONS = {
    # Joint 4 and joint 6 axes aligned.
    "wrist": np.array([0.0, np.pi / 4, -np.pi / 2, 0.0, 0.0, 0.0]),
    # Upper arm and forearm stretched out.
    "elbow": np.array([0.0, np.pi / 4, Q_ELBOW_SINGULARITY, 0.0, -np.pi / 4, 0.0]),
    # Wrist centre above the joint-1 axis (plane of the arm): with q3 = -pi its
    # distance is (a2 - a3) cos q2 + d4 sin q2 = 0.
    "shoulder": np.array([0.0, np.pi - np.arctan2(P.DH_A[1] - P.DH_A[2], P.DH_D[3]),
                          -np.pi, 0.0, -np.pi / 4, 0.0]),
}


def _random_regular_configurations(count, seed=5):
    """Uniform in the joint limits, kept when cond(J) < 100."""
    model = _make_model(max_condition_number=100.0)
    rng = np.random.default_rng(seed)
    configurations = []
    while len(configurations) < count:
        q = rng.uniform(P.JOINT_LOWER_LIMIT, P.JOINT_UPPER_LIMIT)
        try:
            model.evaluate(q)
        except SingularConfigurationError:
            continue
        configurations.append(q)
    return configurations


def _make_model(**kwargs):
    plant = MultibodyPlant(0.0)
    handles = add_robot(plant)
    plant.Finalize()
    return OperationalSpaceModel(plant, handles.tool_tip_frame, **kwargs)


CONFIGURATIONS = [Q_REGULAR, Q_CIRCLE_START] + _random_regular_configurations(3)
IDS = ["regular", "circle_start", "random0", "random1", "random2"]


@pytest.fixture(scope="module")
def model():
    return _make_model()


def _rotation(axis, angle):
    """Rodrigues' formula, independent of Drake."""
    u = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _vee(S):
    return np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]]) / 2


def _jacobian_by_finite_differences(model, q, h=1e-6):
    """[Jv; Jw] from central differences of p_WE(q) and of R_WE(q)."""
    _, R = model.calc_pose(q)
    J = np.zeros((6, 6))
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = h
        p_plus, R_plus = model.calc_pose(q + dq)
        p_minus, R_minus = model.calc_pose(q - dq)
        J[:3, j] = (p_plus - p_minus) / (2 * h)
        J[3:, j] = _vee((R_plus - R_minus) @ R.T / (2 * h))
    return J


def _jdot_times(model, q, a_q, b_q, h=1e-6):
    """Jdot(q, a_q) b_q = [d/ds J(q + s a_q)]_{s=0} b_q, central differences of J."""
    J_plus = model.evaluate(q + h * a_q).J
    J_minus = model.evaluate(q - h * a_q).J
    return (J_plus - J_minus) @ b_q / (2 * h)


def _christoffel_times(model, q, y, z, h=1e-6):
    """C(q, y) z with c_ijk = (dA_kj/dq_i + dA_ki/dq_j - dA_ij/dq_k) / 2, from A."""
    dA = []
    for i in range(6):
        dq = np.zeros(6)
        dq[i] = h
        dA.append((model.evaluate(q + dq).A - model.evaluate(q - dq).A) / (2 * h))
    dA = np.array(dA)  # dA[i] = dA/dq_i
    term1 = np.einsum("i,ikj,j->k", y, dA, z)
    term2 = np.einsum("j,jki,i->k", z, dA, y)
    term3 = np.einsum("kij,i,j->k", dA, y, z)
    return 0.5 * (term1 + term2 - term3)


def _relative(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


# ---------------------------------------------------------------- kinematics


@pytest.mark.parametrize("q", CONFIGURATIONS, ids=IDS)
def test_jacobian_matches_finite_differences_of_the_pose(model, q):
    state = model.evaluate(q)
    J_fd = _jacobian_by_finite_differences(model, q)
    # Linear rows [m/rad] from p_WE(q); angular rows from R(q + h e_j) R(q)^T.
    np.testing.assert_allclose(state.J[:3], J_fd[:3], atol=1e-8)
    np.testing.assert_allclose(state.J[3:], J_fd[3:], atol=1e-8)
    np.testing.assert_allclose(state.J @ state.J_inv, np.eye(6), atol=1e-10)


def test_evaluate_and_calc_pose_agree(model):
    state = model.evaluate(Q_REGULAR)
    p, R = model.calc_pose(Q_REGULAR)
    np.testing.assert_array_equal(state.p_WE, p)
    np.testing.assert_array_equal(state.R_WE, R)


def test_state_arrays_are_read_only(model):
    state = model.evaluate(Q_REGULAR)
    with pytest.raises(ValueError):
        state.Lambda[0, 0] = 1.0


# ---------------------------------------------------------------- dynamics


@pytest.mark.parametrize("q", CONFIGURATIONS, ids=IDS)
def test_lambda_is_spd_and_equals_inverse_of_J_Ainv_JT(model, q):
    state = model.evaluate(q)
    np.testing.assert_array_equal(state.Lambda, state.Lambda.T)
    eigenvalues = np.linalg.eigvalsh(state.Lambda)
    # (A.1): m1 I <= Lambda <= m2 I with finite 0 < m1 <= m2.
    assert np.all(np.isfinite(eigenvalues))
    assert eigenvalues[0] > 1e-3, eigenvalues
    assert eigenvalues[-1] < 1e4, eigenvalues
    expected = np.linalg.inv(state.J @ np.linalg.solve(state.A, state.J.T))
    assert _relative(state.Lambda, expected) < 1e-9
    np.testing.assert_allclose(state.to_joint_torque(state.p), state.g, atol=1e-9)


@pytest.mark.parametrize("q", CONFIGURATIONS, ids=IDS)
def test_operational_dynamics_reproduce_drake_inverse_dynamics(model, q):
    """Lambda xddot + Psi(x, xdot) xdot + p = J^-T tau_ID(q, qdot, qddot) (2.2).

    xdot = J qdot and xddot = J qddot + Jdot qdot with Jdot qdot from finite
    differences of J, so this checks Lambda, Psi and p at once against Drake's
    inverse dynamics with gravity.
    """
    rng = np.random.default_rng(11)
    qdot = rng.uniform(-1.0, 1.0, 6)
    qddot = rng.uniform(-2.0, 2.0, 6)
    state = model.evaluate(q)
    xdot = state.J @ qdot
    Jdot_qdot = _jdot_times(model, q, qdot, qdot)
    xddot = state.J @ qddot + Jdot_qdot
    state = model.evaluate(q)
    F = state.Lambda @ xddot + state.bias(xdot) + state.p

    plant = model.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    plant.SetVelocities(context, qdot)
    forces = MultibodyForces(plant)
    plant.CalcForceElementsContribution(context, forces)  # gravity
    tau = plant.CalcInverseDynamics(context, qddot, forces)
    F_expected = np.linalg.solve(state.J.T, tau)
    assert _relative(F, F_expected) < 1e-7
    assert _relative(state.to_joint_torque(F), tau) < 1e-7
    # The velocity terms matter here (the identity is not carried by p alone).
    assert np.linalg.norm(state.bias(xdot)) > 0.05 * np.linalg.norm(F_expected)


@pytest.mark.parametrize("q", CONFIGURATIONS, ids=IDS)
def test_jacobian_dot_times_qdot_matches_finite_differences(model, q):
    qdot = np.random.default_rng(2).uniform(-1.0, 1.0, 6)
    state = model.evaluate(q)
    expected = _jdot_times(model, q, qdot, qdot)
    assert _relative(state.jacobian_dot_times_qdot(qdot), expected) < 1e-6


def test_state_stays_valid_after_the_model_evaluates_another_q(model):
    xdot = np.array([0.1, -0.05, 0.2, 0.3, -0.2, 0.1])
    first = model.evaluate(Q_REGULAR)
    expected = first.bias(xdot)
    model.evaluate(Q_CIRCLE_START).bias(xdot)
    estimation_error(first, Q_CIRCLE_START)
    np.testing.assert_array_equal(first.bias(xdot), expected)
    other_model = _make_model()
    with pytest.raises(ValueError, match="another"):
        other_model._velocity_terms(first, np.zeros(6))


# ------------------------------------------------------- Psi(x, a) b, (A.3)

A_VECTOR = np.array([0.10, -0.05, 0.08, 0.5, -0.3, 0.4])  # [m/s; rad/s]
B_VECTOR = np.array([-0.06, 0.09, 0.04, -0.2, 0.6, 0.3])


def test_psi_times_is_bias_for_equal_vectors_and_symmetric_bilinear(model):
    state = model.evaluate(Q_REGULAR)
    a, b = A_VECTOR, B_VECTOR
    np.testing.assert_array_equal(state.psi_times(a, a.copy()), state.bias(a))
    np.testing.assert_array_equal(state.psi_times_direct(a, a), state.bias(a))
    # The polarization formula itself gives bias(a) for b = a and -bias(a) for -a.
    np.testing.assert_allclose(0.25 * (state.bias(2 * a) - state.bias(0 * a)),
                               state.bias(a), rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(state.psi_times(a, -a), -state.bias(a),
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(state.psi_times(a, b), state.psi_times(b, a),
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(state.psi_times(a, 3.0 * b),
                               3.0 * state.psi_times(a, b), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("q", CONFIGURATIONS, ids=IDS)
def test_polarization_drops_only_the_angular_antisymmetric_part(model, q):
    """Polarized Jdot(q, a) b vs the direct bilinear form, by finite differences.

    Linear rows: equal (J_v is a gradient). Angular rows: the direct form exceeds
    the polarized one by (w_a x w_b) / 2 exactly; this is what (A.3) neglects.
    Prints the size of the dropped part (run pytest -s to see it).
    """
    state = model.evaluate(q)
    a, b = A_VECTOR, B_VECTOR
    a_q, b_q = state.to_joint_velocity(a), state.to_joint_velocity(b)
    polarized = 0.25 * (state.jacobian_dot_times_qdot(a_q + b_q)
                        - state.jacobian_dot_times_qdot(a_q - b_q))
    direct = _jdot_times(model, q, a_q, b_q)
    scale = np.linalg.norm(direct)
    np.testing.assert_allclose(polarized[:3], direct[:3], atol=1e-7 * scale)
    dropped = direct[3:] - polarized[3:]
    np.testing.assert_allclose(dropped, 0.5 * np.cross(a[3:], b[3:]),
                               atol=1e-7 * scale)
    psi_direct = state.psi_times_direct(a, b)
    dropped_force = np.linalg.norm(psi_direct - state.psi_times(a, b))
    print(f"\n  cond(J) = {state.condition_number:.1f}: dropped angular part "
          f"|w_a x w_b|/2 = {np.linalg.norm(dropped):.4f} rad/s^2 of "
          f"|Jdot_w(a) b| = {np.linalg.norm(direct[3:]):.4f} rad/s^2; in "
          f"Psi(x, a) b: {dropped_force:.4f} of {np.linalg.norm(psi_direct):.4f} "
          f"(N, N m), {100 * dropped_force / np.linalg.norm(psi_direct):.0f} %")
    # Not negligible for these speeds (0.1 m/s, 0.5 rad/s): the two forms differ.
    assert np.linalg.norm(dropped) > 0.05


@pytest.mark.parametrize("q", CONFIGURATIONS[:3], ids=IDS[:3])
def test_psi_times_direct_matches_christoffel_and_jdot_from_finite_differences(
        model, q):
    """Psi(x, a) b = J^-T [C(q, a_q) b_q - A J^-1 Jdot(q, a_q) b_q] (2.3).

    C from the Christoffel symbols of finite differences of A(q), Jdot from finite
    differences of J: a path that shares nothing with CalcBiasTerm.
    """
    state = model.evaluate(q)
    a, b = A_VECTOR, B_VECTOR
    a_q, b_q = state.to_joint_velocity(a), state.to_joint_velocity(b)
    C_ab = _christoffel_times(model, q, a_q, b_q)
    Jdot_ab = _jdot_times(model, q, a_q, b_q)
    state = model.evaluate(q)
    expected = state.J_inv.T @ (C_ab - state.A @ state.J_inv @ Jdot_ab)
    assert _relative(state.psi_times_direct(a, b), expected) < 1e-6
    # The C part alone: the polarization of CalcBiasTerm is the Christoffel form.
    plant = model.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    plant.SetVelocities(context, a_q + b_q)
    C_plus = plant.CalcBiasTerm(context)
    plant.SetVelocities(context, a_q - b_q)
    C_minus = plant.CalcBiasTerm(context)
    assert _relative(0.25 * (C_plus - C_minus), C_ab) < 1e-6


# ---------------------------------------------------------------- singularities


@pytest.mark.parametrize("name", sorted(SINGULAR_CONFIGURATIONS))
def test_singular_configurations_raise(model, name):
    q = SINGULAR_CONFIGURATIONS[name]
    with pytest.raises(SingularConfigurationError) as info:
        model.evaluate(q)
    message = str(info.value)
    assert "condition number of J is" in message
    assert "max_condition_number = 1e+04" in message
    assert f"{q[1]:.4f}" in message and "rad" in message
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("q", [Q_REGULAR, Q_CIRCLE_START], ids=IDS[:2])
def test_regular_configurations_do_not_raise(model, q):
    state = model.evaluate(q)
    assert state.condition_number < 15.0
    assert abs(q[4]) > 0.7  # wrist
    assert abs(q[2] - Q_ELBOW_SINGULARITY) > 0.8  # elbow
    # Shoulder: wrist centre (link5 origin) far from the joint-1 axis.
    context = model.plant.CreateDefaultContext()
    model.plant.SetPositions(context, q)
    p_wrist = model.plant.GetBodyByName("link5").EvalPoseInWorld(
        context).translation()
    assert np.hypot(p_wrist[0], p_wrist[1]) > 0.4


def test_circle_start_points_the_tool_down_and_keeps_the_circle_regular(model):
    """From Q_CIRCLE_START the 50 mm xyz circle (3.51) stays far from singular.

    Closed-loop inverse kinematics qdot = J^-1 (xdot_d + 20 e) along one ramp and
    one period (10 s at 10 ms) of the thesis' circle.
    """
    state = model.evaluate(Q_CIRCLE_START)
    assert state.R_WE[:, 2] @ np.array([0.0, 0.0, -1.0]) > 1.0 - 1e-12
    margin = np.deg2rad(45.0) - 1e-9
    assert np.all(Q_CIRCLE_START > P.JOINT_LOWER_LIMIT + margin)
    assert np.all(Q_CIRCLE_START < P.JOINT_UPPER_LIMIT - margin)
    assert np.linalg.svd(state.J, compute_uv=False)[-1] > 0.2
    trajectory = CircleTrajectory(Circle(), state.p_WE, state.R_WE)
    q, dt, worst_condition, worst_error = Q_CIRCLE_START.copy(), 0.01, 0.0, 0.0
    for t in np.arange(0.0, 10.0, dt):
        state = model.evaluate(q)
        reference = trajectory.pose_and_derivatives(t)
        e = pose_error(state.p_WE, state.R_WE, reference.p_WEd, reference.R_WEd)
        q = q + dt * state.to_joint_velocity(reference.xdot_d + 20.0 * e)
        worst_condition = max(worst_condition, state.condition_number)
        worst_error = max(worst_error, np.linalg.norm(e))
    assert worst_condition < 10.0
    assert worst_error < 5e-3
    assert np.all(q > P.JOINT_LOWER_LIMIT) and np.all(q < P.JOINT_UPPER_LIMIT)


# ---------------------------------------------------------------- preconditions


def test_constructor_and_evaluate_reject_bad_input(model):
    plant = MultibodyPlant(0.0)
    handles = add_robot(plant)
    with pytest.raises(ValueError, match="Finalize"):
        OperationalSpaceModel(plant, handles.tool_tip_frame)
    plant.Finalize()
    with pytest.raises(ValueError, match="does not belong"):
        OperationalSpaceModel(model.plant, handles.tool_tip_frame)
    with pytest.raises(ValueError, match="max_condition_number"):
        OperationalSpaceModel(plant, handles.tool_tip_frame, max_condition_number=1)
    with pytest.raises(ValueError, match="shape"):
        model.evaluate(np.zeros(5))
    with pytest.raises(ValueError, match="finite"):
        model.evaluate([0, 0.6, np.nan, 0, -0.8, 0])


# ------------------------------------------------------- orientation error (3.58)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_orientation_error_of_a_small_rotation_is_theta_u(seed):
    rng = np.random.default_rng(seed)
    R = _rotation(rng.normal(size=3), rng.uniform(0, np.pi))
    u = rng.normal(size=3)
    u /= np.linalg.norm(u)
    theta = 1e-3
    R_d = _rotation(u, theta) @ R  # desired = current turned by theta about u (W)
    e = orientation_error(R, R_d)
    # |sin(theta) - theta| < theta^3 / 6; the factor 1/2 applied twice would give
    # theta u / 2, off by 5e-4.
    np.testing.assert_allclose(e, theta * u, atol=theta**3)
    np.testing.assert_allclose(orientation_error(R, R), np.zeros(3), atol=1e-15)


def test_orientation_error_is_sin_theta_u_and_antisymmetric():
    R = _rotation([0.3, -1.0, 0.2], 2.0)
    u = np.array([1.0, 2.0, -2.0]) / 3.0
    R_d = _rotation(u, 0.5) @ R
    np.testing.assert_allclose(orientation_error(R, R_d), np.sin(0.5) * u,
                               atol=1e-14)
    np.testing.assert_allclose(orientation_error(R_d, R),
                               -orientation_error(R, R_d), atol=1e-15)


def test_pose_error_is_desired_minus_current():
    from pydrake.math import RotationMatrix

    R = _rotation([0.0, 1.0, 0.0], 0.4)
    R_d = _rotation([0.0, 0.0, 1.0], 0.01) @ R
    e = pose_error([0.1, 0.2, 0.3], RotationMatrix(R), [0.15, 0.2, 0.25], R_d)
    np.testing.assert_allclose(e[:3], [0.05, 0.0, -0.05], atol=1e-15)
    np.testing.assert_allclose(e[3:], [0.0, 0.0, np.sin(0.01)], atol=1e-15)


# ------------------------------------------------------- estimation error (3.49)


@pytest.mark.parametrize("q", CONFIGURATIONS[:3], ids=IDS[:3])
def test_estimation_error_is_x_minus_xhat_and_linearizes_to_3_49(model, q):
    state = model.evaluate(q)
    np.testing.assert_allclose(estimation_error(state, q), np.zeros(6), atol=1e-15)
    delta = 1e-4 * np.array([1.0, -2.0, 1.5, 3.0, -1.0, 2.0])
    q_hat = q - delta
    x_tilde = estimation_error(state, q_hat)
    p_hat, _ = model.calc_pose(q_hat)
    np.testing.assert_array_equal(x_tilde[:3], state.p_WE - p_hat)
    linearized = estimation_error_linearized(state, q_hat)
    np.testing.assert_allclose(linearized, state.J @ delta, rtol=1e-9, atol=1e-15)
    # Agree to first order: the difference is O(|delta|^2) ~ 1e-8.
    assert np.linalg.norm(x_tilde - linearized) < 1e-7
    assert np.linalg.norm(x_tilde - linearized) < 1e-2 * np.linalg.norm(x_tilde)
