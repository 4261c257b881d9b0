"""Tests of drake_osc.math.friction (model (2.5), regressor (5.13), parameters)
and drake_osc.station.joint_friction (presets and the truth-side JointFriction:
topology, one update by hand, stick/slip on the PUMA)."""

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_osc.thesis import presets as thesis
from drake_osc.station import puma560 as P
from drake_osc.math.friction import (
    FrictionParameters,
    elastoplastic_friction_step,
    friction_regressor,
    stribeck_friction,
)
from drake_osc.station.joint_friction import (
    FRICTION_PRESETS,
    JointFriction,
    friction_preset,
    puma560_reflected_inertia,
)
from drake_osc.station.robot import add_robot

H = 1e-3  # plant step [s]
Q0 = np.array([0.0, 0.6, -2.4, 0.0, -0.8, 0.0])  # non-singular pose [rad]
THESIS = friction_preset("thesis")
BREAKAWAY = np.array(THESIS.coulomb) + np.array(THESIS.static)  # [N m]


def counts(dq, joint=None):
    """|dq| [rad] in encoder counts: dq is (6, N) (all joints, per sample), or
    samples of one `joint` (0-based)."""
    per_degree = (P.ENCODER_COUNTS_PER_DEGREE[:, None] if joint is None
                  else P.ENCODER_COUNTS_PER_DEGREE[joint])
    return np.rad2deg(np.abs(dq)) * per_degree


# --- model (2.5) and regressor (5.13) -------------------------------------------

def test_regressor_shape_and_values():
    qdot = np.array([0.5, -1.2, 0.0, 2.0, -0.01, 0.0])
    W = friction_regressor(qdot, 1.0)
    assert W.shape == (6, 18)
    expected = np.zeros((6, 18))
    for j, v in enumerate(qdot):
        s = 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)
        expected[j, j] = v
        expected[j, 6 + j] = s
        expected[j, 12 + j] = s * np.exp(-1.0 * v * v)
    np.testing.assert_array_equal(W, expected)
    # sgn(0) = 0 (2.6): a joint at rest has an all-zero row.
    np.testing.assert_array_equal(W[2], np.zeros(18))
    np.testing.assert_array_equal(W[5], np.zeros(18))
    # Two values by hand.
    assert W[0, 12] == pytest.approx(np.exp(-0.25))
    assert W[1, 13] == pytest.approx(-np.exp(-1.44))


def test_stribeck_by_hand():
    # Joint 1 of Table 5.2 at qd = 0.5 rad/s: 5.8 * 0.5 + 4.9 + 4.1 exp(-0.25).
    tau = stribeck_friction(0.5, 5.8, 4.9, 4.1, 1.0)
    assert tau == pytest.approx(2.9 + 4.9 + 4.1 * np.exp(-0.25))
    assert stribeck_friction(-0.5, 5.8, 4.9, 4.1, 1.0) == pytest.approx(-tau)
    assert stribeck_friction(0.0, 5.8, 4.9, 4.1, 1.0) == 0.0


@pytest.mark.parametrize("decay", [1.0, 0.3, np.array([1.0, 2.0, 0.5, 1.0, 3.0, 0.1])])
def test_regressor_times_theta_is_stribeck(decay):
    rng = np.random.default_rng(0)
    params = FrictionParameters(viscous=rng.uniform(0, 6, 6).tolist(),
                                coulomb=rng.uniform(0, 5, 6).tolist(),
                                static=rng.uniform(0, 4, 6).tolist(), decay=1.0)
    for qdot in [rng.normal(0, 1.5, 6), np.array([0.0, 1e-9, -1e-9, 3.0, -3.0, 0.0])]:
        from_regressor = friction_regressor(qdot, decay) @ params.theta()
        direct = stribeck_friction(qdot, params.viscous, params.coulomb,
                                   params.static, decay)
        np.testing.assert_allclose(from_regressor, direct, rtol=1e-14, atol=1e-14)


def test_theta_order_is_5_14():
    theta = THESIS.theta()
    assert theta.shape == (18,)
    np.testing.assert_array_equal(theta[:6], thesis.THESIS_VISCOUS)
    np.testing.assert_array_equal(theta[6:12], thesis.THESIS_COULOMB)
    np.testing.assert_array_equal(theta[12:], thesis.THESIS_STATIC)


# --- parameters and presets ------------------------------------------------------

def test_thesis_preset_is_table_5_2():
    p = friction_preset("thesis")
    np.testing.assert_array_equal(p.viscous, [5.8, 3.7, 6.0, 0.1, 1.9, 0.7])
    np.testing.assert_array_equal(p.coulomb, [4.9, 4.8, 3.0, 1.0, 0.6, 1.2])
    np.testing.assert_array_equal(p.static, [4.1, 4.3, 0.6, 1.5, 0.4, 1.0])
    assert p.decay == 1.0 == thesis.THESIS_DECAY
    with pytest.raises(ValueError, match=r"\.viscous is missing"):
        FrictionParameters().validate()  # a robot's friction is data
    p.validate()


def test_corke_preset_is_reflected_rtb_friction():
    p = friction_preset("corke")
    G, B = P.GEAR_RATIO, P.MOTOR_VISCOUS
    for j in range(6):
        assert p.viscous[j] == pytest.approx(G[j] ** 2 * B[j], rel=1e-12)
        mean_tc = (abs(P.MOTOR_COULOMB_POSITIVE[j])
                   + abs(P.MOTOR_COULOMB_NEGATIVE[j])) / 2
        assert p.coulomb[j] == pytest.approx(abs(G[j]) * mean_tc, rel=1e-12)
    # Joint 1 by hand: 62.6111^2 * 1.48e-3 and 62.6111 * (0.395 + 0.435) / 2.
    assert p.viscous[0] == pytest.approx(5.8018, abs=1e-4)
    assert p.coulomb[0] == pytest.approx(25.9836, abs=1e-4)
    assert p.static == [0.0] * 6 and p.decay == 1.0
    p.validate()


def test_none_preset_and_unknown_name():
    p = friction_preset("none")
    assert not np.any(p.theta())
    p.validate()
    with pytest.raises(ValueError) as info:
        friction_preset("thesys")
    for name in FRICTION_PRESETS:
        assert name in str(info.value)
    assert "thesys" in str(info.value)


@pytest.mark.parametrize("field, value, words", [
    ("viscous", [1.0] * 5,
     ["FrictionParameters.viscous = [1.0, 1.0, 1.0, 1.0, 1.0] has 5 values",
      "allowed 6"]),
    ("coulomb", [1.0] * 5,
     ["FrictionParameters.coulomb = [1.0, 1.0, 1.0, 1.0, 1.0] has 5 values",
      "allowed 6"]),
    ("coulomb", [1.0, -0.5, 1.0, 1.0, 1.0, 1.0],
     ["FrictionParameters.coulomb[1] = -0.5", "allowed", ">= 0"]),
    ("static", [1.0, 1.0, float("nan"), 1.0, 1.0, 1.0],
     ["FrictionParameters.static[2] = nan", "allowed", "finite"]),
    ("decay", 0.0, ["FrictionParameters.decay = 0.0", "allowed", "> 0"]),
    ("decay", [1.0] * 6,
     ["FrictionParameters.decay = [1.0", "allowed one finite number"]),
])
def test_validate_names_field_value_and_allowed(field, value, words):
    params = friction_preset("thesis")
    setattr(params, field, value)
    with pytest.raises(ValueError) as info:
        params.validate()
    for word in words:
        assert word in str(info.value)


def test_yaml_is_strict():
    params = yaml_load_typed(schema=FrictionParameters,
                             data="viscous: [1, 2, 3, 4, 5, 6]\ndecay: 2.0\n")
    assert params.viscous == [1, 2, 3, 4, 5, 6] and params.decay == 2.0
    assert params.coulomb is None  # not given: missing, not a silent default
    with pytest.raises(ValueError, match=r"\.coulomb is missing"):
        params.validate()
    with pytest.raises(RuntimeError, match="viscos"):
        yaml_load_typed(schema=FrictionParameters, data="viscos: [1, 2, 3, 4, 5, 6]\n")


def test_reflected_inertia_is_a_lower_bound_of_the_mass_matrix():
    """The docstring's argument: M(q) - diag(G^2 Jm) is positive semidefinite."""
    plant = MultibodyPlant(H)
    add_robot(plant)
    plant.Finalize()
    m = puma560_reflected_inertia()
    for j in range(6):
        actuator = plant.get_joint_actuator(plant.GetJointActuatorIndices()[j])
        assert actuator.default_reflected_inertia() == pytest.approx(m[j], rel=1e-9)
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(1)
    for q in [Q0, *rng.uniform(P.JOINT_LOWER_LIMIT, P.JOINT_UPPER_LIMIT, (5, 6))]:
        plant.SetPositions(context, q)
        M = plant.CalcMassMatrix(context)
        assert np.linalg.eigvalsh(M - np.diag(m)).min() > -1e-9


# --- JointFriction: topology and one update by hand ------------------------------

def make_friction(**kwargs):
    return JointFriction(THESIS, H, puma560_reflected_inertia(), **kwargs)


def test_topology():
    friction = make_friction()
    assert friction.num_input_ports() == 1
    assert friction.get_input_port_state().get_name() == "state"
    assert friction.get_input_port_state().size() == 12
    assert friction.num_output_ports() == 2
    force_port = friction.get_output_port_generalized_force()
    torque_port = friction.get_output_port_friction_torque()
    assert force_port.get_name() == "generalized_force" and force_port.size() == 6
    assert torque_port.get_name() == "friction_torque" and torque_port.size() == 6
    # Outputs feed through from the plant state (no loop with a discrete plant).
    assert friction.HasAnyDirectFeedthrough()
    for i in range(2):
        assert friction.HasDirectFeedthrough(0, i)
    context = friction.CreateDefaultContext()
    assert context.num_discrete_state_groups() == 1
    assert context.get_discrete_state(0).size() == 6
    assert context.num_continuous_states() == 0
    event = friction.GetUniquePeriodicDiscreteUpdateAttribute()
    assert event.period_sec() == H and event.offset_sec() == 0.0
    omega_b = 2 * np.pi * 50.0
    m = puma560_reflected_inertia()
    np.testing.assert_allclose(friction.bristle_stiffness(), m * omega_b**2)
    np.testing.assert_allclose(friction.bristle_damping(), 2 * 1.0 * m * omega_b)


def test_one_update_by_hand():
    friction = make_friction()
    context = friction.CreateDefaultContext()
    m = puma560_reflected_inertia()
    omega_b = 2 * np.pi * 50.0
    K, D = m * omega_b**2, 2 * m * omega_b
    vis, cou, sti = (np.array(THESIS.viscous), np.array(THESIS.coulomb),
                     np.array(THESIS.static))
    p = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6])
    # Joints 1, 3, 5 stick (bristle torque below breakaway), joints 2, 4, 6 slip
    # (at both signs of the bristle torque).
    q = p + np.array([1e-5, 5e-4, -2e-5, -3e-4, 1e-5, 2e-3])
    qdot = np.array([1e-3, 0.2, -2e-3, -0.5, 0.0, 1.0])
    x = np.concatenate([q, qdot])
    friction.get_input_port_state().FixValue(context, x)
    friction.SetProxyPosition(context, p)

    tau_b = K * (q - p) + D * qdot
    level = cou + sti * np.exp(-1.0 * qdot**2)
    sticking = np.abs(tau_b) <= level
    np.testing.assert_array_equal(sticking, [True, False, True, False, True, False])
    tau_dry = np.where(sticking, tau_b, np.sign(tau_b) * level)
    tau_f = vis * qdot + tau_dry
    p_next = q - (tau_dry - D * qdot) / K

    np.testing.assert_allclose(
        friction.get_output_port_friction_torque().Eval(context), tau_f, rtol=1e-12)
    np.testing.assert_allclose(
        friction.get_output_port_generalized_force().Eval(context), -tau_f,
        rtol=1e-12)
    update = friction.EvalUniquePeriodicDiscreteUpdate(context).get_vector(0).value()
    np.testing.assert_allclose(update, p_next, rtol=0, atol=1e-15)
    # Sticking: proxy unchanged. Slipping: dragged, bristle torque = +-L.
    np.testing.assert_array_equal(update[sticking], p[sticking])
    assert np.all(np.abs(update[~sticking] - p[~sticking]) > 1e-5)
    np.testing.assert_allclose((K * (q - update) + D * qdot)[~sticking],
                               (np.sign(tau_b) * level)[~sticking], rtol=1e-9)
    # In the slipping joints tau_f is exactly model (2.5).
    np.testing.assert_allclose(
        tau_f[~sticking],
        stribeck_friction(qdot, vis, cou, sti, 1.0)[~sticking], rtol=1e-12)
    # The pure function agrees with the system.
    f, pn = elastoplastic_friction_step(
        q, qdot, p, viscous=vis, coulomb=cou, static=sti, decay=1.0,
        stiffness=K, damping=D)
    np.testing.assert_allclose(f, tau_f, rtol=1e-12)
    np.testing.assert_allclose(pn, p_next, rtol=0, atol=1e-15)


# --- JointFriction: preconditions ------------------------------------------------

def test_too_stiff_bristles_raise():
    # h w_b = 1e-3 * 2 pi * 100 = 0.63 > 0.5.
    with pytest.raises(ValueError, match="bristle_frequency_hz") as info:
        make_friction(bristle_frequency_hz=100.0)
    assert "0.5" in str(info.value) and "time_step" in str(info.value)
    make_friction(bristle_frequency_hz=79.0)  # h w_b = 0.496: allowed


@pytest.mark.parametrize("kwargs, word", [
    (dict(bristle_damping_ratio=1.5), "bristle_damping_ratio"),
    (dict(bristle_damping_ratio=0.0), "bristle_damping_ratio"),
    (dict(bristle_frequency_hz=-1.0), "bristle_frequency_hz"),
])
def test_bad_bristle_arguments_raise(kwargs, word):
    with pytest.raises(ValueError, match=word):
        make_friction(**kwargs)


def test_bad_constructor_arguments_raise():
    m = puma560_reflected_inertia()
    with pytest.raises(ValueError, match="reflected_inertia"):
        JointFriction(THESIS, H, m[:5])
    with pytest.raises(ValueError, match="reflected_inertia"):
        JointFriction(THESIS, H, -m)
    with pytest.raises(ValueError, match="time_step"):
        JointFriction(THESIS, 0.0, m)
    bad = friction_preset("thesis")
    bad.static[3] = -1.0
    with pytest.raises(ValueError, match=r"static\[3\]"):
        JointFriction(bad, H, m)
    sticky = friction_preset("thesis")
    sticky.viscous[3] = 200.0  # 200 * 1e-3 / 0.19 > 0.5
    with pytest.raises(ValueError, match=r"viscous\[3\]"):
        JointFriction(sticky, H, m)


# --- JointFriction on the PUMA: stick and slip -----------------------------------

class Rig:
    """Discrete PUMA (h = 1 ms) + JointFriction, gravity-holding actuation at Q0
    plus `extra` [N m]; logs the state and the friction torque every step."""

    def __init__(self, extra=np.zeros(6), bristle_frequency_hz=50.0):
        builder = DiagramBuilder()
        self.plant = builder.AddNamedSystem("plant", MultibodyPlant(H))
        add_robot(self.plant)
        self.plant.Finalize()
        self.friction = builder.AddNamedSystem("friction", JointFriction(
            THESIS, H, puma560_reflected_inertia(),
            bristle_frequency_hz=bristle_frequency_hz))
        builder.Connect(self.plant.get_state_output_port(),
                        self.friction.get_input_port_state())
        builder.Connect(self.friction.get_output_port_generalized_force(),
                        self.plant.get_applied_generalized_force_input_port())
        self.state_log = LogVectorOutput(self.plant.get_state_output_port(), builder, H)
        self.friction_log = LogVectorOutput(
            self.friction.get_output_port_friction_torque(), builder, H)
        self.diagram = builder.Build()
        self.simulator = Simulator(self.diagram)
        self.context = self.simulator.get_mutable_context()
        self.plant_context = self.plant.GetMyMutableContextFromRoot(self.context)
        self.plant.SetPositions(self.plant_context, Q0)
        self.hold = -self.plant.CalcGravityGeneralizedForces(self.plant_context)
        self.set_extra(extra)
        self.simulator.Initialize()

    def set_extra(self, extra):
        B = self.plant.MakeActuationMatrix()
        u = np.linalg.solve(B, self.hold + np.asarray(extra, float))
        self.plant.get_actuation_input_port().FixValue(self.plant_context, u)

    def run(self, duration):
        self.simulator.AdvanceTo(self.context.get_time() + duration)
        states = self.state_log.FindLog(self.context)
        torques = self.friction_log.FindLog(self.context)
        return states.sample_times(), states.data(), torques.data()


def unit(j):
    e = np.zeros(6)
    e[j] = 1.0
    return e


def test_initialization_sets_proxy_to_q0():
    rig = Rig()
    friction_context = rig.friction.GetMyContextFromRoot(rig.context)
    np.testing.assert_array_equal(rig.friction.get_proxy_position(friction_context), Q0)
    np.testing.assert_array_equal(
        rig.friction.get_output_port_friction_torque().Eval(friction_context),
        np.zeros(6))


def test_gravity_holding_arm_stays_put():
    """No actuation difference: the friction model itself adds no drift."""
    _, x, tau_f = Rig().run(2.0)
    assert counts(x[:6] - Q0[:, None]).max() < 1e-6
    assert np.abs(x[6:]).max() < 1e-9
    assert np.abs(tau_f).max() < 1e-6


def test_friction_holds_wrist_against_its_weight():
    """Joint 5's gravity torque (0.24 N m at Q0) is below its 1.0 N m breakaway:
    with no holding torque on joint 5 the stuck wrist still does not fall."""
    rig = Rig()
    gravity_5 = rig.hold[4]
    assert 0.1 < abs(gravity_5) < 0.5 * BREAKAWAY[4]
    _, x, tau_f = rig.run(0.0)
    rig.set_extra(-gravity_5 * unit(4))
    _, x, tau_f = rig.run(2.0)
    assert counts(x[4] - Q0[4], joint=4).max() < 1.0
    np.testing.assert_allclose(tau_f[4, -1], -gravity_5, rtol=1e-3)


@pytest.mark.parametrize("joint, bristle_frequency_hz",
                         [(0, 50.0), (3, 50.0), (3, 79.0)])
def test_stick_below_breakaway(joint, bristle_frequency_hz):
    """0.7 x breakaway on one joint: it stays within 2 encoder counts for 2 s,
    the others within one count, and it comes to rest."""
    extra = 0.7 * BREAKAWAY[joint] * unit(joint)
    rig = Rig(extra, bristle_frequency_hz)
    _, x, tau_f = rig.run(2.0)
    deflection = counts(x[:6] - Q0[:, None]).max(axis=1)
    assert deflection[joint] < 2.0
    assert np.delete(deflection, joint).max() < 1.0
    assert np.abs(x[6:, -100:]).max() < 1e-6  # at rest at the end
    # The static deflection is extra / K (the bristle spring), well under breakaway.
    K = rig.friction.bristle_stiffness()[joint]
    assert x[joint, -1] - Q0[joint] == pytest.approx(extra[joint] / K, rel=0.05)
    assert tau_f[joint, -1] == pytest.approx(extra[joint], rel=1e-3)


def test_slip_above_breakaway_follows_stribeck():
    """1.3 x breakaway on joint 1 (gravity free): it slips, the friction torque
    during slip is model (2.5) at the slipping speed, and the speed follows the
    1-DoF dynamics M11 qdd = extra - tau_f(qd) (the other joints stay stuck)."""
    joint = 0
    extra = 1.3 * BREAKAWAY[joint]
    rig = Rig(extra * unit(joint))
    M11 = rig.plant.CalcMassMatrix(rig.plant_context)[0, 0]
    t, x, tau_f = rig.run(2.0)
    q1, v1 = x[0], x[6]
    assert q1[-1] - Q0[0] > 0.5  # rad: it slips (about 0.66 rad in 2 s)
    slipping = v1 > 0.02
    assert slipping.sum() > 1900
    model = stribeck_friction(v1, THESIS.viscous[0], THESIS.coulomb[0],
                              THESIS.static[0], THESIS.decay)
    np.testing.assert_allclose(tau_f[0, slipping], model[slipping], rtol=1e-9)
    # The other joints stay stuck (Coriolis / inertial coupling < breakaway).
    assert counts(x[:6] - Q0[:, None])[1:].max() < 2.0
    # The 1-DoF reference with the plant's symplectic Euler step.
    v_ref = np.zeros_like(v1)
    for k in range(len(v1) - 1):
        drag = stribeck_friction(v_ref[k], 5.8, 4.9, 4.1, 1.0)
        v_ref[k + 1] = v_ref[k] + H * (extra - drag) / M11
    assert v1[-1] == pytest.approx(v_ref[-1], rel=0.01)
    assert np.abs(v1 - v_ref).max() < 0.01  # rad/s


def test_slip_then_stick_again():
    """After the extra torque is removed the slipping joint stops and sticks:
    zero speed, no creep (the static map (2.5) would chatter about qd = 0)."""
    joint = 0
    rig = Rig(1.3 * BREAKAWAY[joint] * unit(joint))
    rig.run(1.0)
    rig.set_extra(np.zeros(6))
    t, x, tau_f = rig.run(1.0)
    last = t > t[-1] - 0.5
    assert np.abs(x[6:, last]).max() < 1e-6
    assert counts(x[joint, last] - x[joint, last][-1], joint=joint).max() < 0.05
    # Unloaded again: the residual friction torque is below breakaway (here ~0).
    assert np.abs(tau_f[joint, last]).max() < 0.05 * BREAKAWAY[joint]
