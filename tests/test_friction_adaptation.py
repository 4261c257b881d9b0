"""Friction adaptation (5.53), (6.5), (7.43): the per-tick laws against the
formulas written out here, the standstill freeze (Remark 13), clipping at 0, a
1-DoF plant on which the law's sign decides convergence, and the
FrictionAdapter system (topology, one update per law, initialization, a
simulated run replayed by the pure functions, the closed loop without algebraic
loop). Layers (a)-(d) of STYLE.md §8."""

import math

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_osc.thesis.presets import (ADAPTIVE_K, ADAPTIVE_K_I, ADAPTIVE_K_ND,
                                     ADAPTIVE_K_S, FILTERED_K_AD, THESIS_K_AD,
                                     THESIS_K_F, adaptation_config,
                                     force_motion_controller,
                                     thesis_adaptation_config)
from drake_osc.systems.observer_controller import ObserverBasedController
from drake_osc.math.friction import friction_regressor
from drake_osc.systems.friction_adapter import (
    LAWS,
    FrictionAdaptationConfig,
    FrictionAdapter,
    adaptation_gain_vector,
    standstill_sign,
    desired_adaptation_step,
    filtered_adaptation_step,
    friction_estimate,
    mixed_friction_regressor,
    observed_adaptation_step,
    operational_friction,
)
from drake_osc.systems.velocity_estimators import VelocityObserver
from drake_osc.math.opspace import pose_error
from drake_osc.systems.opspace_dynamics import OperationalSpaceDynamics
from drake_osc.systems.reference_source import (TaskReferenceSource,
                                                connect_reference,
                                                fix_reference_inputs)
from drake_osc.station.builder import DEFAULT_INITIAL_Q

DT = 1e-3
DECAY = 1.0
Q0 = np.array(DEFAULT_INITIAL_Q)
Q = Q0 + np.array([0.02, -0.03, 0.04, 0.05, -0.06, 0.07])  # a generic pose
RNG = np.random.default_rng(20070)
THETA_HAT = RNG.uniform(0.5, 5.0, 18)
K_AD = RNG.uniform(50.0, 500.0, 18)
Q_PREVIOUS = Q - np.array([2.0, -1.0, 0.5, -3.0, 1.5, 0.8]) * 1e-4
QDOT_HAT_PREVIOUS = np.array([0.15, -0.09, 0.06, -0.3, 0.12, 0.07])
QDOT_HAT = QDOT_HAT_PREVIOUS + np.array([1.0, -2.0, 0.5, 3.0, -1.0, 2.0]) * 1e-3
QDOT_DESIRED_PREVIOUS = np.array([0.14, -0.1, 0.05, -0.28, 0.13, 0.06])
E = np.array([1.0, -0.5, 0.8, 2.0, -1.0, 0.5]) * 1e-3  # [m; rad]


def sgn(x):
    return np.array([1.0 if v > 0 else (-1.0 if v < 0 else 0.0) for v in x])


def written_out_regressor(qdot_viscous, qdot_sign, band=0.0, ramp=0.0):
    """(7.10) / (5.13) entry by entry; the sign columns 0 where |qdot_sign|
    <= band (> 0: FrictionAdaptationConfig.sign_standstill_rad_s), rising
    linearly to +/-1 at band + ramp (> 0: sign_ramp_rad_s)."""
    n = len(qdot_sign)
    W = np.zeros((n, 3 * n))
    for j in range(n):
        speed = abs(qdot_sign[j])
        if ramp > 0.0:
            share = min(max((speed - band) / ramp, 0.0), 1.0)
        else:
            share = 1.0 if speed > band else 0.0
        s = sgn([qdot_sign[j]])[0] * share
        W[j, j] = qdot_viscous[j]
        W[j, n + j] = s
        W[j, 2 * n + j] = s * math.exp(-DECAY * qdot_sign[j] ** 2)
    return W


# `model` and `trajectory` fixtures: tests/conftest.py


# --- the laws, one tick, against the formulas ---------------------------------

def test_regressors_and_estimates():
    qdot = np.array([0.5, -1.2, 0.0, 2.0, -0.01, 0.3])
    qdot_d = np.array([0.4, -1.0, 0.1, 1.9, 0.02, 0.0])
    np.testing.assert_array_equal(mixed_friction_regressor(qdot, qdot, DECAY),
                                  friction_regressor(qdot, DECAY))
    np.testing.assert_allclose(mixed_friction_regressor(qdot_d, qdot, DECAY),
                               written_out_regressor(qdot_d, qdot), rtol=1e-15)
    np.testing.assert_allclose(friction_estimate(THETA_HAT, qdot, DECAY),
                               friction_regressor(qdot, DECAY) @ THETA_HAT,
                               rtol=1e-14)                             # (5.19)
    np.testing.assert_allclose(
        friction_estimate(THETA_HAT, qdot, DECAY, qdot_viscous=qdot_d),
        written_out_regressor(qdot_d, qdot) @ THETA_HAT, rtol=1e-14)  # (7.11)
    J = RNG.normal(size=(6, 6)) + 3.0 * np.eye(6)
    tau = RNG.normal(size=6)
    np.testing.assert_allclose(operational_friction(np.linalg.inv(J), tau),
                               np.linalg.solve(J.T, tau), rtol=1e-10)  # (5.20)


def test_standstill_band_zeroes_the_sign_columns_only():
    qdot = np.array([0.5, -0.02, 0.0, 0.03, -0.2, 0.019])
    np.testing.assert_array_equal(standstill_sign(qdot), sgn(qdot))
    np.testing.assert_array_equal(standstill_sign(qdot, 0.02),
                                  [1.0, 0.0, 0.0, 1.0, -1.0, 0.0])
    qdot_d = np.array([0.4, -1.0, 0.1, 1.9, 0.02, 0.0])
    np.testing.assert_allclose(
        mixed_friction_regressor(qdot, qdot_d, DECAY, sign_standstill=0.05),
        written_out_regressor(qdot, qdot_d, band=0.05), rtol=1e-15)
    # The viscous column keeps its own velocity; the sign columns take
    # qdot_sign (sign_velocity "desired") within the band.
    np.testing.assert_allclose(
        friction_estimate(THETA_HAT, qdot, DECAY, qdot_sign=qdot_d,
                          sign_standstill=0.05),
        written_out_regressor(qdot, qdot_d, band=0.05) @ THETA_HAT,
        rtol=1e-14)
    D_q = Q - Q_PREVIOUS - QDOT_HAT_PREVIOUS * DT
    W = written_out_regressor(QDOT_HAT_PREVIOUS, QDOT_DESIRED_PREVIOUS,
                              band=0.07)
    assert 0 < np.count_nonzero(W[:, 6:12]) < 6  # the band masks some joints
    np.testing.assert_allclose(
        observed_adaptation_step(
            THETA_HAT, Q, Q_PREVIOUS, QDOT_HAT_PREVIOUS, K_ad=K_AD,
            decay=DECAY, time_step=DT, freeze_speed=0.0, nonnegative=False,
            qdot_sign_previous=QDOT_DESIRED_PREVIOUS, sign_standstill=0.07),
        THETA_HAT - K_AD * (W.T @ D_q), rtol=1e-13)


def test_sign_ramp_rises_from_the_band_to_full_compensation():
    qdot = np.array([0.5, -0.02, 0.0, 0.03, -0.045, 0.07, -0.1])
    np.testing.assert_allclose(standstill_sign(qdot, 0.02, 0.05),
                               [1.0, 0.0, 0.0, 0.2, -0.5, 1.0, -1.0],
                               rtol=1e-12)
    np.testing.assert_allclose(standstill_sign(qdot, 0.0, 0.05),
                               [1.0, -0.4, 0.0, 0.6, -0.9, 1.0, -1.0],
                               rtol=1e-12)
    qdot_d = np.array([0.4, -0.03, 0.1, 0.05, 0.02, 0.0])
    qdot6 = qdot[:6]
    W = written_out_regressor(qdot6, qdot_d, band=0.02, ramp=0.05)
    assert 0 < np.count_nonzero(np.abs(W[:, 6:12]) % 1.0) < 6  # ramped joints
    np.testing.assert_allclose(
        mixed_friction_regressor(qdot6, qdot_d, DECAY, sign_standstill=0.02,
                                 sign_ramp=0.05), W, rtol=1e-14)
    np.testing.assert_allclose(
        friction_estimate(THETA_HAT, qdot6, DECAY, qdot_sign=qdot_d,
                          sign_standstill=0.02, sign_ramp=0.05),
        W @ THETA_HAT, rtol=1e-14)
    D_q = Q - Q_PREVIOUS - QDOT_HAT_PREVIOUS * DT
    W = written_out_regressor(QDOT_DESIRED_PREVIOUS, QDOT_DESIRED_PREVIOUS,
                              band=0.01, ramp=0.2)
    np.testing.assert_allclose(
        desired_adaptation_step(
            THETA_HAT, Q, Q_PREVIOUS, QDOT_HAT_PREVIOUS,
            QDOT_DESIRED_PREVIOUS, K_ad=K_AD, decay=DECAY, time_step=DT,
            freeze_speed=0.0, nonnegative=False,
            qdot_sign_previous=QDOT_DESIRED_PREVIOUS, sign_standstill=0.01,
            sign_ramp=0.2),
        THETA_HAT - K_AD * (W.T @ D_q), rtol=1e-13)


def test_observed_step_is_5_53():
    D_q = Q - Q_PREVIOUS - QDOT_HAT_PREVIOUS * DT
    W = written_out_regressor(QDOT_HAT_PREVIOUS, QDOT_HAT_PREVIOUS)
    expected = THETA_HAT - np.diag(K_AD) @ W.T @ D_q
    actual = observed_adaptation_step(
        THETA_HAT, Q, Q_PREVIOUS, QDOT_HAT_PREVIOUS, K_ad=K_AD, decay=DECAY,
        time_step=DT, freeze_speed=0.0, nonnegative=False)
    np.testing.assert_allclose(actual, expected, rtol=1e-13)
    assert not np.allclose(actual, THETA_HAT)


def test_desired_step_is_7_43():
    D_q = Q - Q_PREVIOUS - QDOT_HAT_PREVIOUS * DT     # observed velocity in D_q
    W = written_out_regressor(QDOT_DESIRED_PREVIOUS, QDOT_HAT_PREVIOUS)
    expected = THETA_HAT - np.diag(K_AD) @ W.T @ D_q
    actual = desired_adaptation_step(
        THETA_HAT, Q, Q_PREVIOUS, QDOT_HAT_PREVIOUS, QDOT_DESIRED_PREVIOUS,
        K_ad=K_AD, decay=DECAY, time_step=DT, freeze_speed=0.0,
        nonnegative=False)
    np.testing.assert_allclose(actual, expected, rtol=1e-13)


def test_filtered_step_is_6_5_without_stiction():
    J = RNG.normal(size=(6, 6)) + 3.0 * np.eye(6)
    J_inv = np.linalg.inv(J)
    qdot_f = QDOT_HAT
    xdot_f = J @ qdot_f
    xdot_d = xdot_f + np.array([2.0, -1.0, 1.0, 0.5, -0.5, 1.0]) * 1e-3
    K_f = np.array(THESIS_K_F)
    r = (xdot_d - xdot_f) + K_f * E                                  # (6.3)-(6.4)
    increment = DT * np.diag(K_AD) @ written_out_regressor(qdot_f, qdot_f).T @ (
        J_inv @ r)                                                   # (6.5)
    increment[12:] = 0.0                                             # Remark 11
    actual = filtered_adaptation_step(
        THETA_HAT, qdot_f, xdot_f, xdot_d, E, J_inv, K_ad=K_AD, K_f=K_f,
        decay=DECAY, time_step=DT, freeze_speed=0.0, nonnegative=False)
    np.testing.assert_allclose(actual, THETA_HAT + increment, rtol=1e-13)
    np.testing.assert_array_equal(actual[12:], THETA_HAT[12:])


def test_freeze_stops_a_joint_at_rest():
    # Joints 3 and 5 (0-based 2, 4) below 1e-3 rad/s; an encoder count jump in
    # D_q on every joint.
    qdot_previous = np.array([0.2, -0.1, 5e-4, 0.3, -2e-4, 0.05])
    q = Q_PREVIOUS + 1e-4
    common = dict(K_ad=500.0, decay=DECAY, time_step=DT, nonnegative=False)
    frozen = observed_adaptation_step(THETA_HAT, q, Q_PREVIOUS, qdot_previous,
                                      freeze_speed=1e-3, **common)
    free = observed_adaptation_step(THETA_HAT, q, Q_PREVIOUS, qdot_previous,
                                    freeze_speed=0.0, **common)
    at_rest = np.tile([False, False, True, False, True, False], 3)
    np.testing.assert_array_equal(frozen[at_rest], THETA_HAT[at_rest])
    np.testing.assert_array_equal(frozen[~at_rest], free[~at_rest])
    assert np.all(free[at_rest] != THETA_HAT[at_rest])
    # Law desired freezes on the (noise-free) desired speed, not the observed.
    qdot_d = np.array([0.2, 0.0, 0.1, 0.3, 0.1, 0.05])
    frozen_d = desired_adaptation_step(THETA_HAT, q, Q_PREVIOUS, qdot_previous,
                                       qdot_d, freeze_speed=1e-3, **common)
    at_rest_d = np.tile([False, True, False, False, False, False], 3)
    np.testing.assert_array_equal(frozen_d[at_rest_d], THETA_HAT[at_rest_d])
    assert np.all(frozen_d[~at_rest_d] != THETA_HAT[~at_rest_d])


def test_nonnegative_clips_at_zero():
    theta = np.full(18, 1e-3)
    # The arm moved much further than the observer predicted (D_q > 0 with
    # qhd > 0: friction overestimated), so (5.53) lowers theta_hat, below 0.
    common = dict(K_ad=500.0, decay=DECAY, time_step=DT, freeze_speed=0.0)
    qdot = np.full(6, 0.2)
    clipped = observed_adaptation_step(theta, Q_PREVIOUS + 0.01, Q_PREVIOUS,
                                       qdot, nonnegative=True, **common)
    unclipped = observed_adaptation_step(theta, Q_PREVIOUS + 0.01, Q_PREVIOUS,
                                         qdot, nonnegative=False, **common)
    assert np.all(unclipped[:12] < 0.0)
    np.testing.assert_array_equal(clipped, np.maximum(unclipped, 0.0))


def test_gain_vector_forms():
    np.testing.assert_array_equal(adaptation_gain_vector([500.0]),
                                  np.full(18, 500.0))
    np.testing.assert_array_equal(adaptation_gain_vector([1.0, 2.0, 3.0]),
                                  np.repeat([1.0, 2.0, 3.0], 6))
    np.testing.assert_array_equal(adaptation_gain_vector(K_AD), K_AD)
    with pytest.raises(ValueError, match="K_ad has 2 values"):
        adaptation_gain_vector([1.0, 2.0])


# --- a 1-DoF plant: the sign of (5.15)/(5.53) decides convergence -------------

TOY_THETA = np.array([2.0, 3.0, 1.5])  # [N m s/rad, N m, N m]
TOY_INERTIA = 2.0  # [kg m^2]


def simulate_toy(*, law="observed", sign=1.0, K_ad=500.0, k_i=2000.0,
                 duration=40.0, quantum=0.0, freeze_speed=0.0, nonnegative=True,
                 hold_at=None, theta_hat_initial=(0.0, 0.0, 0.0), stop_norm=1e3):
    """M qdd = u - W_j(qd) theta on one joint (model (2.5), sgn(0) = 0, ten
    0.1 ms steps per tick) under the 1-DoF ch. 5 observer-controller: observer
    (5.1)-(5.2) with f_hat, control (5.21)-(5.24), gains the first entries of
    (5.55), and `sign` * K_ad in the adaptation law `law` at 1 kHz. q_d =
    sin(pi t / 2) rad, so |qd| reaches 1.57 rad/s and the Coulomb and Stribeck
    columns differ (at |qd| < 0.2 rad/s, exp(-qd^2) > 0.96 and they are almost
    collinear); or q_d = hold_at [rad] constant. Encoders round q to `quantum`
    [rad] (0: exact). Returns the theta_hat samples of every 0.1 s, shape
    (N, 3); stops early once |theta_hat| > stop_norm (or is not finite)."""
    k, k_s, k_nd, M = 108.0, 97.0, 120.0, TOY_INERTIA
    viscous, coulomb, static = TOY_THETA
    theta_hat = np.array(theta_hat_initial, dtype=float)
    q = qdot = q_hat = y = 0.0
    q_prev, qdot_hat_prev, qdot_d_prev = [0.0], [0.0], [0.0]
    substeps, h = 10, DT / 10
    omega = 0.5 * math.pi
    history = []
    for i in range(round(duration / DT)):
        t = i * DT
        if hold_at is None:
            q_d, v_d, a_d = (math.sin(omega * t), omega * math.cos(omega * t),
                             -omega**2 * math.sin(omega * t))
        else:
            q_d, v_d, a_d = hold_at, 0.0, 0.0
        q_m = round(q / quantum) * quantum if quantum else q
        x_tilde = q_m - q_hat
        qdot_hat = y + k * x_tilde                                     # (5.1)
        f_hat = float(friction_estimate(
            theta_hat, [qdot_hat], DECAY,
            qdot_viscous=[v_d] if law == "desired" else None)[0])
        e = q_d - q_m
        eta = v_d + k_s * e - qdot_hat                                 # (5.23)
        w_e = M * (a_d + k_s * (v_d - qdot_hat)) + f_hat               # (5.24)
        u = (k_s + k_nd) * eta + w_e - k_i * x_tilde                   # (5.21)
        options = dict(K_ad=sign * K_ad, decay=DECAY, time_step=DT,
                       freeze_speed=freeze_speed, nonnegative=nonnegative)
        if law == "observed":
            theta_hat = observed_adaptation_step(theta_hat, [q_m], q_prev,
                                                 qdot_hat_prev, **options)
        else:
            theta_hat = desired_adaptation_step(theta_hat, [q_m], q_prev,
                                                qdot_hat_prev, qdot_d_prev,
                                                **options)
        q_prev, qdot_hat_prev, qdot_d_prev = [q_m], [qdot_hat], [v_d]
        if not np.max(np.abs(theta_hat)) < stop_norm:
            history.append(theta_hat.copy())
            break
        q_hat += DT * qdot_hat                                         # (5.2)
        y += DT * (u - f_hat + k_i * x_tilde) / M
        for _ in range(substeps):
            s = 0.0 if qdot == 0.0 else math.copysign(1.0, qdot)
            tau_f = (viscous * qdot
                     + (coulomb + static * math.exp(-DECAY * qdot * qdot)) * s)
            qdot += h * (u - tau_f) / M
            q += h * qdot
        if i % 100 == 0:
            history.append(theta_hat.copy())
    return np.array(history)


def friction_curve_error(theta_hat):
    """max |W_j(v)(theta_hat - theta)| over 0.05 <= |v| <= 1.5 rad/s [N m]."""
    v = np.linspace(0.05, 1.5, 30)
    W = np.stack([v, np.ones_like(v), np.exp(-DECAY * v * v)], axis=1)
    return np.max(np.abs(W @ (theta_hat - TOY_THETA)))


def test_printed_sign_converges_on_a_1dof_plant():
    history = simulate_toy(duration=40.0)
    final = history[-1]
    # theta_hat(0) = 0 is off by the whole friction, max 4.5 + 1.5 * 1.5 N m.
    assert friction_curve_error(np.zeros(3)) > 5.0
    assert friction_curve_error(final) < 0.1                        # 2 % of 5
    np.testing.assert_allclose(final, TOY_THETA, rtol=0.2)
    # Monotone approach: later samples are closer.
    assert (friction_curve_error(history[-1])
            < friction_curve_error(history[len(history) // 4]))


def test_flipped_sign_runs_away_on_the_same_plant():
    history = simulate_toy(sign=-1.0, nonnegative=False, duration=10.0)
    assert len(history) < 100  # left the 1e3 ball (or overflowed) within 10 s
    assert not np.max(np.abs(history[-1])) < 1e3


@pytest.fixture(scope="module")
def long_runs():
    """60 s at 1 kHz per law, exact encoders and counts of 1e-4 rad (PUMA joint
    1: 1/173.92 deg), freeze at 1e-3 rad/s; K_ad of Sec. 5.5 / Sec. 7.5."""
    return {(law, quantum): simulate_toy(law=law, K_ad=K_ad, duration=60.0,
                                         quantum=quantum, freeze_speed=1e-3)
            for law, K_ad in (("observed", 500.0), ("desired", 100.0))
            for quantum in (0.0, 1e-4)}


@pytest.mark.parametrize("law", ["observed", "desired"])
def test_long_run_with_encoders_stays_bounded(long_runs, law):
    history = long_runs[law, 1e-4]
    assert history.shape == (600, 3)
    assert np.all(np.isfinite(history)) and np.all(history >= 0.0)
    assert np.max(history) < 3.0 * TOY_THETA.sum()
    # Within 25 % of the largest friction torque (5.9 N m at 1.5 rad/s) ...
    assert friction_curve_error(history[-1]) < 1.5
    # ... and no drift over the last 20 s.
    assert np.max(np.abs(history[-1] - history[400])) < 0.5


def test_encoder_noise_biases_the_observed_viscous_estimate_only(long_runs):
    # (5.53) multiplies the noise of qhd in the viscous column by the same
    # noise in D_q (-qhd dt): E[delta theta_vis] = +K_ad var(qhd) dt per tick.
    # (7.43) puts the noise-free qd_d there (the point of ch. 7).
    observed_bias = long_runs["observed", 1e-4][-1] - long_runs["observed", 0.0][-1]
    desired_bias = long_runs["desired", 1e-4][-1] - long_runs["desired", 0.0][-1]
    assert observed_bias[0] > 0.5
    assert abs(desired_bias[0]) < 0.1


def test_freeze_stops_the_standstill_drift_of_remark_13():
    # At rest between encoder counts, q(t) - q(t - dt) flickers (Remark 13);
    # theta_hat starts at the true theta and, without the freeze, wanders.
    def drift(law, freeze_speed):
        history = simulate_toy(law=law, K_ad=500.0 if law == "observed" else 100.0,
                               hold_at=1.05e-3, quantum=1e-4, duration=20.0,
                               freeze_speed=freeze_speed,
                               theta_hat_initial=TOY_THETA)
        return np.linalg.norm(history[-1] - TOY_THETA)

    # Law desired freezes on the noise-free qd_d = 0: exactly no drift.
    assert drift("desired", 0.0) > 0.3
    assert drift("desired", 1e-3) == 0.0
    # Law observed freezes on qhd, whose noise at rest is about k x one count
    # (108 /s x 1e-4 rad = 0.01 rad/s): 1e-3 rad/s only reduces the drift, a
    # threshold above the noise (2e-2) stops it.
    free = drift("observed", 0.0)
    assert free > 0.5
    assert drift("observed", 1e-3) < 0.3 * free
    assert drift("observed", 2e-2) < 0.1


# --- configuration ------------------------------------------------------------

@pytest.mark.parametrize("changes, match", [
    (dict(law="adaptive"),
     r"law = 'adaptive': allowed 'observed', 'filtered', 'desired'"),
    (dict(K_ad=[1.0, 2.0]),
     r"K_ad = \[1.0, 2.0\] has 2 values: allowed 1 or 3 or 18 finite values"),
    (dict(K_ad=[-1.0]), r"K_ad\[0\] = -1.0 .*: allowed .*each >= 0"),
    (dict(K_ad=500.0), r"K_ad = 500.0: allowed 1 or 3 or 18 finite values"),
    (dict(decay=0.0), r"decay = 0.0: allowed one finite number > 0"),
    (dict(K_f=[32.0] * 5),
     r"K_f = \[32.0(, 32.0){4}\] has 5 values: allowed 6 finite values"),
    (dict(K_f=[32.0] * 5 + [0.0]), r"K_f\[5\] = 0.0 .*: allowed .*each > 0"),
    (dict(theta_hat_initial=[0.0] * 17),
     r"theta_hat_initial = .* has 17 values: allowed 18"),
    (dict(theta_hat_initial=[-1.0] + [0.0] * 17),
     r"theta_hat_initial\[0\] = -1.0 .*: allowed 18 finite values, each >= 0"),
    (dict(freeze_speed_rad_s=-1e-3),
     r"freeze_speed_rad_s = -0.001: allowed one finite number >= 0"),
    (dict(nonnegative=1), r"nonnegative = 1: allowed true or false"),
    (dict(sign_velocity="observed"),
     r"sign_velocity = 'observed'.*'law', 'desired'"),
    (dict(sign_standstill_rad_s=-0.01),
     r"sign_standstill_rad_s = -0.01: allowed one finite number >= 0"),
    (dict(sign_ramp_rad_s=float("nan")),
     r"sign_ramp_rad_s = nan: allowed one finite number >= 0"),
    (dict(enabled="yes"), r"enabled = 'yes': allowed true or false"),
])
def test_bad_config_names_the_field(changes, match):
    match = r"FrictionAdaptationConfig\." + match
    config = adaptation_config(**changes)
    with pytest.raises(ValueError, match=match):
        config.validate()
    with pytest.raises(ValueError, match=match):
        FrictionAdapter(config, time_step=DT)


def test_config_yaml_and_thesis_values():
    config = yaml_load_typed(schema=FrictionAdaptationConfig, data="""
law: desired
K_ad: [100]
freeze_speed_rad_s: 0.002
""")
    config.validate()
    assert config.law == "desired" and config.K_ad == [100.0]
    with pytest.raises(RuntimeError, match="K_adapt"):
        yaml_load_typed(schema=FrictionAdaptationConfig, data="K_adapt: [1]")
    assert thesis_adaptation_config("observed").K_ad == [500.0]      # Sec. 5.5
    assert thesis_adaptation_config("desired").K_ad == [100.0]       # Sec. 7.5
    assert THESIS_K_AD == {"observed": 500.0, "desired": 100.0}
    filtered = thesis_adaptation_config("filtered")
    assert filtered.K_ad == [FILTERED_K_AD]
    assert filtered.K_f == [32.0, 37.0, 43.0, 53.0, 77.0, 50.0]      # (6.19)
    negative_start = adaptation_config(
        nonnegative=False, theta_hat_initial=[-1.0] * 18)
    negative_start.validate()
    with pytest.raises(ValueError, match="law = 'x'"):
        thesis_adaptation_config("x")


def test_laws_that_need_the_reference_read_it_on_their_inputs(model):
    """The laws "desired" and "filtered" take the task reference on inputs
    (no trajectory argument): left unconnected, the update says which."""
    for law, missing in (("desired", "xdot_d"), ("filtered", "X_WEd")):
        adapter = FrictionAdapter(adaptation_config(law=law),
                                  time_step=DT)
        context = _adapter_context(adapter, model.evaluate(Q), t=1.0,
                                   reference=None)
        with pytest.raises(RuntimeError, match=missing):
            adapter.EvalUniquePeriodicDiscreteUpdate(context)
    with pytest.raises(ValueError, match=r"FrictionAdapter\.time_step = 0: "
                                         r"allowed one finite number > 0"):
        FrictionAdapter(adaptation_config(), time_step=0)
    with pytest.raises(ValueError, match="FrictionAdaptationConfig"):
        FrictionAdapter("observed", time_step=DT)


# --- FrictionAdapter: (a) topology ---------------------------------------------

def _names(system, kind):
    count = (system.num_input_ports() if kind == "input"
             else system.num_output_ports())
    get = system.get_input_port if kind == "input" else system.get_output_port
    return [get(i).get_name() for i in range(count)]


EXPECTED_INPUTS = {
    "observed": ["q_measured", "opspace", "qdot_hat"],
    "desired": ["q_measured", "opspace", "qdot_hat", "xdot_d"],
    "filtered": ["opspace", "qdot_filtered", "X_WEd", "xdot_d"],
}


@pytest.mark.parametrize("law", LAWS)
def test_ports_per_law(law):
    adapter = FrictionAdapter(adaptation_config(law=law), time_step=DT)
    assert _names(adapter, "input") == EXPECTED_INPUTS[law]
    assert _names(adapter, "output") == ["theta_hat", "tau_f_hat", "f_hat"]
    sizes = {"theta_hat": 18, "tau_f_hat": 6, "f_hat": 6}
    for name, size in sizes.items():
        assert adapter.GetOutputPort(name).size() == size
    for name in EXPECTED_INPUTS[law]:
        if name not in ("opspace", "X_WEd"):
            assert adapter.GetInputPort(name).size() == 6
    # The reference accessors: the port of the law, None otherwise.
    assert (adapter.get_input_port_X_WEd() is None) == (law != "filtered")
    assert (adapter.get_input_port_xdot_d() is None) == (law == "observed")
    velocity = adapter.GetInputPort(
        "qdot_filtered" if law == "filtered" else "qdot_hat").get_index()
    opspace = adapter.GetInputPort("opspace").get_index()
    theta = adapter.GetOutputPort("theta_hat").get_index()
    tau = adapter.GetOutputPort("tau_f_hat").get_index()
    f_hat = adapter.GetOutputPort("f_hat").get_index()
    assert not any(adapter.HasDirectFeedthrough(i, theta)
                   for i in range(adapter.num_input_ports()))
    # The estimate uses the current velocity (and J^-T for f_hat) ...
    assert adapter.HasDirectFeedthrough(velocity, tau)
    assert adapter.HasDirectFeedthrough(velocity, f_hat)
    assert adapter.HasDirectFeedthrough(opspace, f_hat)
    # ... J^-1 xd_d for the viscous column of law desired only ...
    assert adapter.HasDirectFeedthrough(opspace, tau) == (law == "desired")
    if law == "desired":
        xdot_d = adapter.get_input_port_xdot_d().get_index()
        assert adapter.HasDirectFeedthrough(xdot_d, tau)
        assert adapter.HasDirectFeedthrough(xdot_d, f_hat)
    # ... while the filtered law reads the reference in its update only.
    if law == "filtered":
        for name in ("X_WEd", "xdot_d"):
            i = adapter.GetInputPort(name).get_index()
            assert not any(adapter.HasDirectFeedthrough(i, j)
                           for j in (theta, tau, f_hat))
    # ... and never the encoders (they enter the update only).
    if law != "filtered":
        q = adapter.GetInputPort("q_measured").get_index()
        assert not adapter.HasDirectFeedthrough(q, tau)
        assert not adapter.HasDirectFeedthrough(q, f_hat)


# --- FrictionAdapter: (b) one update per law against the formulas -------------

def _adapter_context(adapter, state, *, t=0.0, qdot=QDOT_HAT, reference=None):
    """A context with the inputs fixed; `reference` (an OperationalReference,
    e.g. trajectory.pose_and_derivatives(t)) on the reference inputs the law
    has."""
    context = adapter.CreateDefaultContext()
    context.SetTime(t)
    if reference is not None:
        fix_reference_inputs(adapter, context, reference)
    adapter.get_input_port_opspace().FixValue(context, state)
    if adapter.law() == "filtered":
        adapter.get_input_port_qdot_filtered().FixValue(context, qdot)
    else:
        adapter.get_input_port_q_measured().FixValue(context, state.q)
        adapter.get_input_port_qdot_hat().FixValue(context, qdot)
    adapter.SetThetaHat(context, THETA_HAT)
    return context


def _updated_theta(adapter, context):
    values = adapter.EvalUniquePeriodicDiscreteUpdate(context)
    return values.get_vector(adapter.theta_hat_state_index()).value().copy()


def test_system_observed_update_and_outputs(model):
    config = adaptation_config(K_ad=K_AD.tolist(), nonnegative=False,
                                      freeze_speed_rad_s=0.0)
    adapter = FrictionAdapter(config, time_step=DT)
    state = model.evaluate(Q)
    context = _adapter_context(adapter, state)
    adapter.SetPreviousSample(context, q=Q_PREVIOUS, qdot_hat=QDOT_HAT_PREVIOUS)
    D_q = Q - Q_PREVIOUS - QDOT_HAT_PREVIOUS * DT                    # (5.53)
    W_previous = written_out_regressor(QDOT_HAT_PREVIOUS, QDOT_HAT_PREVIOUS)
    values = adapter.EvalUniquePeriodicDiscreteUpdate(context)
    np.testing.assert_allclose(
        values.get_vector(adapter.theta_hat_state_index()).value(),
        THETA_HAT - K_AD * (W_previous.T @ D_q), rtol=1e-13)
    # The update stores this tick's sample for the next one.
    np.testing.assert_array_equal(
        values.get_vector(adapter.q_previous_state_index()).value(), Q)
    np.testing.assert_array_equal(
        values.get_vector(adapter.qdot_hat_previous_state_index()).value(),
        QDOT_HAT)
    # Outputs: theta_hat is state; tau_f_hat = W_j(qhd_k) theta_hat (5.19),
    # f_hat = J^-T tau_f_hat (5.20).
    tau = written_out_regressor(QDOT_HAT, QDOT_HAT) @ THETA_HAT
    np.testing.assert_array_equal(
        adapter.get_output_port_theta_hat().Eval(context), THETA_HAT)
    np.testing.assert_allclose(
        adapter.get_output_port_tau_f_hat().Eval(context), tau, rtol=1e-14)
    np.testing.assert_allclose(
        adapter.get_output_port_f_hat().Eval(context),
        np.linalg.solve(state.J.T, tau), rtol=1e-9, atol=1e-12)


def test_system_desired_update_and_outputs(model, trajectory):
    config = adaptation_config(law="desired", K_ad=K_AD.tolist(),
                                      nonnegative=False, freeze_speed_rad_s=0.0)
    adapter = FrictionAdapter(config, time_step=DT)
    state = model.evaluate(Q)
    t = 3.0
    context = _adapter_context(adapter, state, t=t,
                               reference=trajectory.pose_and_derivatives(t))
    adapter.SetPreviousSample(context, q=Q_PREVIOUS, qdot_hat=QDOT_HAT_PREVIOUS,
                              qdot_desired=QDOT_DESIRED_PREVIOUS)
    D_q = Q - Q_PREVIOUS - QDOT_HAT_PREVIOUS * DT                    # (7.43)
    W_previous = written_out_regressor(QDOT_DESIRED_PREVIOUS, QDOT_HAT_PREVIOUS)
    values = adapter.EvalUniquePeriodicDiscreteUpdate(context)
    np.testing.assert_allclose(
        values.get_vector(adapter.theta_hat_state_index()).value(),
        THETA_HAT - K_AD * (W_previous.T @ D_q), rtol=1e-13)
    qdot_d = np.linalg.solve(state.J, trajectory.pose_and_derivatives(t)[2])
    assert np.linalg.norm(qdot_d) > 0.01
    np.testing.assert_allclose(
        values.get_vector(adapter.qdot_desired_previous_state_index()).value(),
        qdot_d, rtol=1e-9, atol=1e-12)
    tau = written_out_regressor(qdot_d, QDOT_HAT) @ THETA_HAT          # (7.11)
    np.testing.assert_allclose(
        adapter.get_output_port_tau_f_hat().Eval(context), tau, rtol=1e-9)


@pytest.mark.parametrize("band, ramp", [(0.07, 0.0), (0.02, 0.1)])
def test_system_sign_at_the_desired_velocity(model, trajectory, band, ramp):
    """law observed with sign_velocity desired and a standstill band: the
    sign columns at qd_d = J^-1 xd_d (0 within the band, ramped above it),
    in the update (the previous tick's qd_d) and in tau_f_hat (this
    tick's); the viscous column and D_q stay (5.53)'s."""
    config = adaptation_config(
        K_ad=K_AD.tolist(), nonnegative=False, freeze_speed_rad_s=0.0,
        sign_velocity="desired", sign_standstill_rad_s=band,
        sign_ramp_rad_s=ramp)
    adapter = FrictionAdapter(config, time_step=DT)
    assert adapter.get_input_port_xdot_d() is not None
    xdot_d_index = adapter.get_input_port_xdot_d().get_index()
    assert adapter.HasDirectFeedthrough(
        xdot_d_index, adapter.get_output_port_tau_f_hat().get_index())
    state = model.evaluate(Q)
    t = 3.0
    context = _adapter_context(adapter, state, t=t,
                               reference=trajectory.pose_and_derivatives(t))
    with pytest.raises(ValueError, match="qdot_desired is required"):
        adapter.SetPreviousSample(context, q=Q_PREVIOUS,
                                  qdot_hat=QDOT_HAT_PREVIOUS)
    adapter.SetPreviousSample(context, q=Q_PREVIOUS, qdot_hat=QDOT_HAT_PREVIOUS,
                              qdot_desired=QDOT_DESIRED_PREVIOUS)
    D_q = Q - Q_PREVIOUS - QDOT_HAT_PREVIOUS * DT
    W_previous = written_out_regressor(QDOT_HAT_PREVIOUS,
                                       QDOT_DESIRED_PREVIOUS, band=band,
                                       ramp=ramp)
    values = adapter.EvalUniquePeriodicDiscreteUpdate(context)
    np.testing.assert_allclose(
        values.get_vector(adapter.theta_hat_state_index()).value(),
        THETA_HAT - K_AD * (W_previous.T @ D_q), rtol=1e-13)
    qdot_d = np.linalg.solve(state.J, trajectory.pose_and_derivatives(t)[2])
    np.testing.assert_allclose(
        values.get_vector(adapter.qdot_desired_previous_state_index()).value(),
        qdot_d, rtol=1e-9, atol=1e-12)
    tau = written_out_regressor(QDOT_HAT, qdot_d, band=band,
                                ramp=ramp) @ THETA_HAT
    np.testing.assert_allclose(
        adapter.get_output_port_tau_f_hat().Eval(context), tau, rtol=1e-9)
    # With the printed sign (the law's q̂̇) the estimate differs.
    assert not np.allclose(tau, written_out_regressor(QDOT_HAT, QDOT_HAT)
                           @ THETA_HAT)


def test_system_filtered_update(model, trajectory):
    config = adaptation_config(law="filtered", K_ad=K_AD.tolist(),
                                      nonnegative=False, freeze_speed_rad_s=0.0)
    adapter = FrictionAdapter(config, time_step=DT)
    state = model.evaluate(Q)
    t = 2.0
    context = _adapter_context(adapter, state, t=t,
                               reference=trajectory.pose_and_derivatives(t))
    p_WEd, R_WEd, xdot_d, _ = trajectory.pose_and_derivatives(t)
    e = pose_error(state.p_WE, state.R_WE, p_WEd, R_WEd)              # (6.1)
    r = xdot_d - state.J @ QDOT_HAT + np.array(THESIS_K_F) * e        # (6.4)
    increment = DT * K_AD * (written_out_regressor(QDOT_HAT, QDOT_HAT).T
                             @ np.linalg.solve(state.J, r))           # (6.5)
    increment[12:] = 0.0
    np.testing.assert_allclose(_updated_theta(adapter, context),
                               THETA_HAT + increment, rtol=1e-9)
    np.testing.assert_allclose(
        adapter.get_output_port_tau_f_hat().Eval(context),
        written_out_regressor(QDOT_HAT, QDOT_HAT) @ THETA_HAT, rtol=1e-14)


@pytest.mark.parametrize("law", LAWS)
def test_disabled_keeps_theta_hat(model, trajectory, law):
    config = adaptation_config(law=law, enabled=False)
    adapter = FrictionAdapter(config, time_step=DT)
    state = model.evaluate(Q)
    context = _adapter_context(adapter, state, t=2.0,
                               reference=trajectory.pose_and_derivatives(2.0))
    if law != "filtered":
        adapter.SetPreviousSample(
            context, q=Q_PREVIOUS, qdot_hat=QDOT_HAT_PREVIOUS,
            qdot_desired=QDOT_DESIRED_PREVIOUS if law == "desired" else None)
    np.testing.assert_array_equal(_updated_theta(adapter, context), THETA_HAT)
    # The no-compensation twin: zero initial theta_hat, so f_hat = 0.
    fresh = adapter.CreateDefaultContext()
    np.testing.assert_array_equal(
        adapter.get_output_port_theta_hat().Eval(fresh), np.zeros(18))


def test_opspace_must_match_q_measured(model):
    adapter = FrictionAdapter(adaptation_config(), time_step=DT)
    context = _adapter_context(adapter, model.evaluate(Q))
    adapter.get_input_port_q_measured().FixValue(context, Q + 1e-3)
    with pytest.raises(ValueError, match="OperationalSpaceState of the "
                                         "`q_measured`"):
        adapter.EvalUniquePeriodicDiscreteUpdate(context)


# --- FrictionAdapter: (d) a simulated run, replayed by the pure functions ------

class SyntheticMotion(LeafSystem):
    """q(t) = Q + a sin(w t) (rounded to 1e-4 rad counts), qhd(t) = 1.05 a w
    cos(w t + 0.02): a slightly wrong velocity estimate, so D_q != 0."""

    AMPLITUDE = np.array([0.2, -0.15, 0.1, 0.3, 0.2, -0.25])
    OMEGA = 2.0 * math.pi * 0.4

    def __init__(self):
        super().__init__()
        self.DeclareVectorOutputPort("q", 6, self._CalcQ)
        self.DeclareVectorOutputPort("qdot_hat", 6, self._CalcQdot)

    @classmethod
    def q(cls, t):
        return np.round((Q + cls.AMPLITUDE * math.sin(cls.OMEGA * t)) / 1e-4) * 1e-4

    @classmethod
    def qdot_hat(cls, t):
        return 1.05 * cls.AMPLITUDE * cls.OMEGA * math.cos(cls.OMEGA * t + 0.02)

    def _CalcQ(self, context, output):
        output.SetFromVector(self.q(context.get_time()))

    def _CalcQdot(self, context, output):
        output.SetFromVector(self.qdot_hat(context.get_time()))


def test_simulated_run_is_the_replayed_law(model):
    config = adaptation_config(theta_hat_initial=[1.0] * 18)
    builder = DiagramBuilder()
    motion = builder.AddSystem(SyntheticMotion())
    opspace = builder.AddSystem(OperationalSpaceDynamics(model))
    adapter = builder.AddSystem(FrictionAdapter(config, time_step=DT))
    builder.Connect(motion.GetOutputPort("q"), opspace.get_input_port_q_measured())
    builder.Connect(motion.GetOutputPort("q"), adapter.get_input_port_q_measured())
    builder.Connect(motion.GetOutputPort("qdot_hat"),
                    adapter.get_input_port_qdot_hat())
    builder.Connect(opspace.get_output_port_opspace(),
                    adapter.get_input_port_opspace())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = adapter.GetMyContextFromRoot(simulator.get_mutable_context())
    simulator.Initialize()
    # The initialization event: theta_hat(0) and the t = 0 sample.
    np.testing.assert_array_equal(
        adapter.get_output_port_theta_hat().Eval(context), np.ones(18))
    np.testing.assert_array_equal(
        context.get_discrete_state(adapter.q_previous_state_index()).value(),
        SyntheticMotion.q(0.0))
    ticks = 3000
    simulator.AdvanceTo(ticks * DT)
    # Replay: the updates at t = 0, dt, ..., (ticks - 1) dt.
    theta = np.ones(18)
    q_prev, qdot_prev = SyntheticMotion.q(0.0), SyntheticMotion.qdot_hat(0.0)
    K = adaptation_gain_vector(config.K_ad)
    for k in range(ticks):
        q = SyntheticMotion.q(k * DT)
        theta = observed_adaptation_step(theta, q, q_prev, qdot_prev, K_ad=K,
                                         decay=DECAY, time_step=DT,
                                         freeze_speed=1e-3)
        q_prev, qdot_prev = q, SyntheticMotion.qdot_hat(k * DT)
    simulated = adapter.get_output_port_theta_hat().Eval(context)
    np.testing.assert_allclose(simulated, theta, rtol=1e-12, atol=1e-12)
    assert not np.allclose(simulated, 1.0)
    assert np.all(np.isfinite(simulated)) and np.all(simulated >= 0.0)


# --- the ch. 5 wiring builds (no algebraic loop) and runs ----------------------

@pytest.mark.parametrize("law", ["observed", "desired"])
def test_observer_adapter_controller_loop_has_no_algebraic_loop(model,
                                                                trajectory, law):
    builder = DiagramBuilder()
    motion = builder.AddSystem(SyntheticMotion())
    opspace = builder.AddSystem(OperationalSpaceDynamics(model))
    observer = builder.AddSystem(VelocityObserver(
        time_step=DT, k=ADAPTIVE_K, k_i=ADAPTIVE_K_I))            # (5.55)
    adapter = builder.AddSystem(FrictionAdapter(
        thesis_adaptation_config(law), time_step=DT))
    controller = builder.AddSystem(ObserverBasedController(
        time_step=DT, k_s=ADAPTIVE_K_S, k_nd=ADAPTIVE_K_ND, k_i=ADAPTIVE_K_I))
    reference = builder.AddSystem(TaskReferenceSource(trajectory))
    connect_reference(builder, reference, controller)
    connect_reference(builder, reference, adapter)  # xdot_d for law desired
    q = motion.GetOutputPort("q")
    for port in (opspace.get_input_port_q_measured(),
                 observer.get_input_port_q_measured(),
                 adapter.get_input_port_q_measured()):
        builder.Connect(q, port)
    for port in (observer.get_input_port_opspace(),
                 adapter.get_input_port_opspace(),
                 controller.get_input_port_opspace()):
        builder.Connect(opspace.get_output_port_opspace(), port)
    builder.Connect(observer.get_output_port_qdot_hat(),
                    adapter.get_input_port_qdot_hat())
    builder.Connect(adapter.get_output_port_f_hat(),
                    observer.get_input_port_f_hat())
    builder.Connect(adapter.get_output_port_f_hat(),
                    controller.get_input_port_f_hat())
    builder.Connect(observer.get_output_port_xdot_hat(),
                    controller.get_input_port_xdot_hat())
    builder.Connect(observer.get_output_port_x_tilde(),
                    controller.get_input_port_x_tilde())
    builder.Connect(controller.get_output_port_F_command(),
                    observer.get_input_port_F_command())
    diagram = builder.Build()  # raises on an algebraic loop
    simulator = Simulator(diagram)
    simulator.Initialize()
    simulator.AdvanceTo(0.05)
    context = adapter.GetMyContextFromRoot(simulator.get_context())
    assert np.all(np.isfinite(adapter.get_output_port_f_hat().Eval(context)))


# --- the motion-subspace error and the adaptation gate --------------------------

import dataclasses  # noqa: E402

from drake_osc.run.wiring import with_controller_motion_axes  # noqa: E402
from drake_osc.systems.friction_adapter import (  # noqa: E402
    motion_subspace_projector)

FORCE_ON_Z = [1.0, 1.0, 0.0, 1.0, 1.0, 1.0]  # ch. 9: sigma_FZ = 0.1 < 1


def test_motion_subspace_projector_removes_the_force_axis(model):
    """P_M = J^-1 S_M J: J P_M D_q is J D_q with its component along the
    tool's force axis (T's z, here W's -z) removed, the rest unchanged; a
    projection; the identity when every axis is motion-controlled."""
    state = model.evaluate(Q)
    P = motion_subspace_projector(state.J, state.J_inv, state.R_WE, FORCE_ON_Z)
    D_q = Q - Q_PREVIOUS - QDOT_HAT_PREVIOUS * DT
    R = state.R_WE
    n_W = R[:, 2]                                # T's z axis in W
    D_x = state.J @ D_q
    expected = D_x.copy()
    expected[:3] -= n_W * (n_W @ D_x[:3])        # written out: minus the z part
    np.testing.assert_allclose(state.J @ (P @ D_q), expected, atol=1e-15)
    np.testing.assert_allclose(P @ P, P, atol=1e-12)
    np.testing.assert_allclose(
        motion_subspace_projector(state.J, state.J_inv, R, [1.0] * 6),
        np.eye(6), atol=1e-12)


def test_observed_step_with_the_motion_subspace_error(model):
    """error_projection P: theta - K_ad W_j^T(qhd_-) (P D_q), in the law and
    in the system (error_subspace "motion", one update)."""
    state = model.evaluate(Q)
    P = motion_subspace_projector(state.J, state.J_inv, state.R_WE, FORCE_ON_Z)
    D_q = Q - Q_PREVIOUS - QDOT_HAT_PREVIOUS * DT
    W_previous = written_out_regressor(QDOT_HAT_PREVIOUS, QDOT_HAT_PREVIOUS)
    expected = THETA_HAT - K_AD * (W_previous.T @ (P @ D_q))
    np.testing.assert_allclose(observed_adaptation_step(
        THETA_HAT, Q, Q_PREVIOUS, QDOT_HAT_PREVIOUS, K_ad=K_AD, decay=DECAY,
        time_step=DT, freeze_speed=0.0, nonnegative=False,
        error_projection=P), expected, rtol=1e-13)
    config = adaptation_config(
        K_ad=K_AD.tolist(), nonnegative=False, freeze_speed_rad_s=0.0,
        error_subspace="motion", motion_axes_T=FORCE_ON_Z)
    adapter = FrictionAdapter(config, time_step=DT)
    context = _adapter_context(adapter, state)
    adapter.SetPreviousSample(context, q=Q_PREVIOUS, qdot_hat=QDOT_HAT_PREVIOUS)
    np.testing.assert_allclose(_updated_theta(adapter, context), expected,
                               rtol=1e-12)
    # "full" (the default) is (5.53) as printed, whatever motion_axes_T says.
    full = FrictionAdapter(dataclasses.replace(config, error_subspace="full"),
                           time_step=DT)
    context = _adapter_context(full, state)
    full.SetPreviousSample(context, q=Q_PREVIOUS, qdot_hat=QDOT_HAT_PREVIOUS)
    np.testing.assert_allclose(_updated_theta(full, context),
                               THETA_HAT - K_AD * (W_previous.T @ D_q),
                               rtol=1e-13)


@pytest.mark.parametrize("changes, match", [
    (dict(error_subspace="force"), r"error_subspace = 'force'"),
    (dict(motion_axes_T=[1.0, 1.0, 0.5, 1.0, 1.0, 1.0]),
     r"motion_axes_T = \[1.0, 1.0, 0.5"),
    (dict(motion_axes_T=[1.0] * 5), r"motion_axes_T"),
    (dict(law="filtered", error_subspace="motion"),
     r"error_subspace = 'motion' is not allowed with law 'filtered'"),
])
def test_bad_motion_subspace_config_names_the_field(changes, match):
    with pytest.raises(ValueError, match=match):
        adaptation_config(**changes).validate()


def test_the_loop_takes_the_motion_axes_from_the_selection():
    """with_controller_motion_axes: sigma = 1 axes of a force/motion
    controller; unchanged for "full" or a controller without a selection;
    a disagreeing value is an error naming the field."""
    from drake_osc.systems.force_motion import ForceMotionParameters

    class WithSelection:
        def parameters(self):
            return ForceMotionParameters.make(**{
                **force_motion_controller().law_values(), "k_s": [1.0] * 6,
                "k_nd": [1.0] * 6, "sigma_F": (1.0, 1.0, 0.1)})

    motion = adaptation_config(error_subspace="motion")
    assert with_controller_motion_axes(
        motion, WithSelection()).motion_axes_T == FORCE_ON_Z
    assert with_controller_motion_axes(
        adaptation_config(), WithSelection()).motion_axes_T == [1.0] * 6
    assert with_controller_motion_axes(motion, object()) is motion
    agreeing = dataclasses.replace(motion, motion_axes_T=FORCE_ON_Z)
    assert with_controller_motion_axes(
        agreeing, WithSelection()).motion_axes_T == FORCE_ON_Z
    with pytest.raises(ValueError, match=r"motion_axes_T = .* disagrees"):
        with_controller_motion_axes(
            dataclasses.replace(motion, motion_axes_T=[0.0] + [1.0] * 5),
            WithSelection())


def test_adapt_gate_holds_theta_hat(model):
    """adapt_input=True declares the optional `adapt` input: 0 holds
    theta_hat (the previous sample still advances), 1 or unconnected adapts;
    without it the ports are those of the law."""
    config = adaptation_config(K_ad=K_AD.tolist(), nonnegative=False,
                                      freeze_speed_rad_s=0.0)
    assert FrictionAdapter(config, time_step=DT).get_input_port_adapt() is None
    adapter = FrictionAdapter(config, time_step=DT, adapt_input=True)
    assert _names(adapter, "input") == EXPECTED_INPUTS["observed"] + ["adapt"]
    state = model.evaluate(Q)
    D_q = Q - Q_PREVIOUS - QDOT_HAT_PREVIOUS * DT
    adapted = THETA_HAT - K_AD * (written_out_regressor(
        QDOT_HAT_PREVIOUS, QDOT_HAT_PREVIOUS).T @ D_q)
    for gate, expected in ((None, adapted), (1.0, adapted), (0.0, THETA_HAT)):
        context = _adapter_context(adapter, state)
        adapter.SetPreviousSample(context, q=Q_PREVIOUS,
                                  qdot_hat=QDOT_HAT_PREVIOUS)
        if gate is not None:
            adapter.get_input_port_adapt().FixValue(context, [gate])
        values = adapter.EvalUniquePeriodicDiscreteUpdate(context)
        np.testing.assert_allclose(
            values.get_vector(adapter.theta_hat_state_index()).value(),
            expected, rtol=1e-13)
        np.testing.assert_array_equal(
            values.get_vector(adapter.q_previous_state_index()).value(), Q)
    with pytest.raises(ValueError, match="adapt_input"):
        FrictionAdapter(config, time_step=DT, adapt_input="yes")
