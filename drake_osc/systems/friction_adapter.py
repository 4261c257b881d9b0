"""Adaptive friction identification: the laws (5.53), (6.5) and (7.43).

Math in functions, one per law, each returning theta_hat after one tick; wiring
in the LeafSystem FrictionAdapter. Equation numbers are those of Xia (2007);
SI units (rad, s, N m). theta = [tau_vis; tau_cou; tau_sti] (5.14), 3n = 18
entries, joint 1 first in each block; tau_dec (`decay`) is known (Sec. 5.2.2).

    observed (ch. 5)  theta+ = theta - K_ad W_j^T(qhd_-) D_q                (5.53)
                      D_q = q - q_- - qhd_- dt
    filtered (ch. 6)  theta+ = theta + dt K_ad W_j^T(qd_f) J^-1 r      (6.5), Euler
                      r = (xd_d - J qd_f) + K_f e                      (6.3), (6.4)
    desired  (ch. 7)  theta+ = theta - K_ad W_j^T(qhd_-, qd_d-) D_q            (7.43)

(`_-`: the previous tick; qhd: the observer's joint velocity, qd_f: the filtered
backward difference, qd_d = J^-1 xd_d: the desired joint velocity.)
tau_f_hat = W_j theta_hat (5.19)/(6.7)/(7.11), f_hat = J^-T tau_f_hat (5.20).

The sign of (5.15)/(5.53) (checked; the printed sign is the convergent one)
-------------------------------------------------------------------------
With friction on the left of the dynamics, A qdd + B qd + g + tau_f = Gamma
(2.4), f = J^-T tau_f (2.7)-(2.8), and the observer (5.2) subtracting f_hat,
the observer error obeys (5.35):
    Lambda xtdd + (Psi + Psi_hat + k Lambda) xtd + k_i xt = -(f - f_hat).
With theta_tilde = theta - theta_hat, f - f_hat ~ J^-T W_j theta_tilde (W_j
taken at qhd for both, as the thesis does implicitly), and V_0 of (5.29), the
cross terms of V_0' are  -xtd^T J^-T W_j theta_tilde - theta_tilde^T K_ad^-1
theta_hat' = -theta_tilde^T (W_j^T qt + K_ad^-1 theta_hat'), qt = J^-1 xtd =
qd - qhd (5.16). They cancel for theta_hat' = -K_ad W_j^T qt: exactly (5.15).
(5.52)-(5.53) integrate it over one tick (int qd dt = q - q_-), same sign.
Physically: friction underestimated -> the arm is slower than the observer's
model -> qt has the sign opposite to the motion -> W_j^T qt < 0 -> theta_hat
grows. tests/test_friction_adaptation.py checks it on a 1-DoF plant (the
printed sign converges, the flipped one runs away).

Note that D_q = (q - qh) - (q_- - qh_-) for an Euler observer (qh = qh_- +
qhd_- dt): the law integrates the change of the observer's *position* error.
It therefore needs the observer (with f_hat in (5.2)) to mean anything: with
"the true qd delayed" in place of qhd, D_q = qdd dt^2 / 2 carries no friction
information. On the 1-DoF plant of the tests (gains of (5.55), k_i = 2000,
K_ad = 500, |qd| up to 1.6 rad/s) theta_hat reaches the true theta within
~7 % for tau_vis, tau_cou and ~14 % for tau_sti in 40 s. At the thesis'
speeds (|qd| < 0.2 rad/s) exp(-tau_dec qd^2) > 0.96, so the Coulomb and
Stribeck columns are nearly collinear and only their sum is identifiable;
with equal gains and zero start both get nearly equal estimates (compare
Tables 6.3 and 7.2, where tau_cou ~ tau_sti).

Choices where the thesis is silent or ambiguous
-----------------------------------------------
* ch. 6, stiction column (Remark 11: "we do not include stiction term"): theta
  keeps 18 entries (same ports, metrics and logs for every law) and the third
  block is FROZEN at its initial value (zeros by default, i.e. no stiction
  compensation). Table 6.3 nevertheless lists identified tau_sti values; we
  follow the remark, not the table.
* ch. 7, which velocity goes where (7.9)-(7.11), (7.43): the viscous column
  diag(qd_d) uses the desired joint velocity qd_d = J^-1(q) xd_d(t) (the
  thesis' "qhd_d"), the sgn and Stribeck columns the observed qhd; D_q is the
  one of (5.53), with the observed qhd (the printed "qd(t - dt)" in (7.43) and
  "dq/dt - qd" in (7.42) can only be the observed velocity: qd is not
  measured). All regressor velocities are those of the previous tick.
* Standstill freeze (Remark 13, ch. 7: "temporarily stop friction adaptation
  ... when a robot is close to a standstill"): per joint j, the three
  parameters of joint j are not adapted while |v_j| < freeze_speed, v being
  the velocity of the law's viscous column: qhd_- (observed), qd_f
  (filtered), qd_d- (desired; noise-free, so the freeze itself does not
  chatter with encoder noise). 0 disables it. Applied to every law (the thesis
  states it for ch. 7 only). The friction *estimate* is not frozen. Size it
  to the velocity it watches: on a 1-DoF plant with 1e-4 rad counts (tests),
  the desired law's freeze stops the standstill drift exactly at any
  threshold > 0 (qd_d = 0 exactly), while the observed law's qhd is noisy at
  rest (~ k x one count, 0.01 rad/s at k = 108 /s): 1e-3 rad/s reduces the
  drift five-fold, 2e-2 stops it, and thresholds inside the noise band (3e-3
  to 1e-2) make it WORSE (freezing only the ticks where the noise is small
  rectifies it).
* Encoder noise biases the observed law's viscous column: the noise n of qhd
  appears both in W_j (diag(qhd)) and in D_q (-qhd dt), so E[delta tau_vis] =
  +K_ad var(n) dt per tick (tests: +1 N m s/rad on a 2 N m s/rad joint with
  1e-4 rad counts). The desired law (qd_d in that column) has no such bias;
  that is the motivation of ch. 7.
* Nonnegativity (NOT in the thesis): optionally theta_hat+ = max(theta_hat+, 0)
  after each tick. With a diagonal K_ad this is the projection onto the
  nonnegative orthant in the K_ad^-1 metric of V_0, so it never increases
  theta_tilde^T K_ad^-1 theta_tilde when the true theta >= 0.
"""

import copy
import dataclasses
import typing

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from drake_osc.common import validation
from drake_osc.kernels import friction as kernels
from drake_osc.kernels.linalg import matmul, matTvec, matvec
from drake_osc.math.friction import DEFAULT_DECAY
from drake_osc.math.opspace import pose_error
from drake_osc.math.task_specification import motion_selection
from drake_osc.systems.opspace_dynamics import eval_opspace, opspace_value

NUM_JOINTS = 6
NUM_PARAMETERS = 3 * NUM_JOINTS
LAWS = ("observed", "filtered", "desired")
# FrictionAdaptationConfig.sign_velocity: the law's own velocity, or qd_d.
SIGN_VELOCITIES = ("law", "desired")
ERROR_SUBSPACES = ("full", "motion")

DEFAULT_FREEZE_SPEED = 1e-3  # [rad/s]


# ---------------------------------------------------------------------------
# Regressor, estimate, gains.
# ---------------------------------------------------------------------------

def standstill_sign(qdot, standstill=0.0, ramp=0.0):
    """sgn(qd) of (2.6) with a standstill band and a ramp [rad/s] (each >= 0):

        s(qd) = sgn(qd) sat((|qd| - standstill) / ramp),  sat(u) = min(max(u, 0), 1)

    ramp = 0: the step, s = sgn(qd) where |qd| > standstill, 0 elsewhere;
    both 0: the printed sgn (0 only at qd = 0 exactly). The ramp spreads the
    Coulomb and Stribeck compensation's reversal over the velocity range
    (standstill, standstill + ramp] instead of a step at one velocity (a
    smooth friction compensation in the sense of the thesis' reference
    [34])."""
    return kernels.standstill_sign(_array(qdot), float(standstill), float(ramp))


def _array(value):
    """`value` as a float array (no copy when it is one)."""
    return np.asarray(value, dtype=float)


def _scalar_or_array(value):
    """A gain as the kernels take it: a float, or its values per entry (τ_dec
    one per joint, K_ad its diagonal)."""
    return float(value) if np.ndim(value) == 0 else _array(value)


def mixed_friction_regressor(qdot_viscous, qdot_sign, decay, *,
                             sign_standstill=0.0, sign_ramp=0.0):
    """W_j(qhd, qd_d) of (7.10), n x 3n:
    [diag(qd_viscous), diag(sgn qd_sign), diag(sgn(qd_sign) exp(-tau_dec qd_sign^2))].

    With qdot_viscous = qdot_sign = qd it is W_j(qd) of (5.13)
    (friction.friction_regressor). sign_standstill, sign_ramp: the sign's
    band and ramp (standstill_sign).
    """
    c1, c2, c3 = kernels.regressor_columns(
        _array(qdot_viscous), _array(qdot_sign), _scalar_or_array(decay),
        float(sign_standstill), float(sign_ramp))
    return np.hstack([np.diag(c1), np.diag(c2), np.diag(c3)])


def friction_estimate(theta_hat, qdot, decay, *, qdot_viscous=None,
                      qdot_sign=None, sign_standstill=0.0, sign_ramp=0.0):
    """tau_f_hat = W_j(qd) theta_hat (5.19), (6.7) [N m].

    qdot_viscous: the velocity of the viscous column if it differs from qdot,
    i.e. (7.11) tau_f_hat = W_j(qhd, qd_d) theta_hat with qdot = qhd and
    qdot_viscous = qd_d. qdot_sign: the velocity of the sign (Coulomb and
    Stribeck) columns if it differs from qdot (sign_velocity "desired": qd_d);
    sign_standstill, sign_ramp: those columns' band and ramp
    (standstill_sign). theta_hat: 3n; qdot: n.
    """
    qdot = _array(qdot)
    return kernels.friction_torque(
        _array(theta_hat),
        qdot if qdot_viscous is None else _array(qdot_viscous),
        qdot if qdot_sign is None else _array(qdot_sign),
        _scalar_or_array(decay), float(sign_standstill), float(sign_ramp))


def desired_joint_velocity(J_inv, xdot_d):
    """q̇_d = J⁻¹ẋ_d, the desired joint velocity of laws "desired" (7.43)
    and of sign_velocity desired (by the written-out product)."""
    return matvec(J_inv, np.asarray(xdot_d, dtype=float))


def operational_friction(J_inv, tau_f_hat):
    """f_hat = J^-T tau_f_hat (5.20), (6.8), (7.12) [N, N m] (by the
    written-out product: one compiled call in the 1 ms loop, where numpy's
    `@` on a 6×6 costs some 10 µs)."""
    return matTvec(np.asarray(J_inv, dtype=float),
                   np.asarray(tau_f_hat, dtype=float))


def adaptation_gain_vector(K_ad, n=NUM_JOINTS):
    """The diagonal of K_ad (3n) from 1 value (all), 3 (per block [viscous,
    Coulomb, static]) or 3n values."""
    gains = np.asarray(K_ad, dtype=float).reshape(-1)
    if gains.size == 1:
        return np.full(3 * n, gains[0])
    if gains.size == 3:
        return np.repeat(gains, n)
    if gains.size == 3 * n:
        return gains.copy()
    raise ValueError(f"K_ad has {gains.size} values; allowed: 1 (all), 3 (per "
                     f"block [viscous, Coulomb, static]) or {3 * n}")


def motion_subspace_projector(J, J_inv, R_WT, motion_axes_T):
    """P_M = J^-1 S_M J (6 x 6): a joint displacement D_q keeps only the
    Cartesian components J D_q along the motion-controlled axes.

        S_M = blockdiag(R_WT M_F R_TW, R_WT M_M R_TW),  M = diag(motion_axes_T)

    motion_axes_T: 6 values in {0, 1} [x y z phix phiy phiz] of the tool frame
    T (= E, R_WT = R_WE): 1 on the axes under motion control (sigma = 1), 0 on
    those with a force-control share (sigma < 1). S_M is Omega of (8.6) with
    sigma replaced by that mask, so it is a projection (S_M^2 = S_M) and so is
    P_M. All ones: P_M = I, (5.53) unchanged."""
    mask = np.asarray(motion_axes_T, dtype=float)
    return matmul(matmul(np.asarray(J_inv, dtype=float),
                         motion_selection(mask[:3], mask[3:], R_WT)),
                  np.asarray(J, dtype=float))


# ---------------------------------------------------------------------------
# The three laws, one tick each.
# ---------------------------------------------------------------------------

def observed_adaptation_step(theta_hat, q, q_previous, qdot_hat_previous, *,
                             K_ad, decay, time_step,
                             freeze_speed=DEFAULT_FREEZE_SPEED, nonnegative=True,
                             error_projection=None, qdot_sign_previous=None,
                             sign_standstill=0.0, sign_ramp=0.0):
    """theta_hat(t) by (5.53), chapter 5, from theta_hat(t - dt):

        D_q = q(t) - q(t - dt) - qhd(t - dt) dt
        theta_hat(t) = theta_hat(t - dt) - K_ad W_j^T(qhd(t - dt)) D_q

    q, q_previous: encoder readings q(t), q(t - dt) [rad]; qdot_hat_previous:
    the observer's joint velocity qhd(t - dt) = J^-1 xhd (5.17) [rad/s].
    K_ad: scalar or 3n diagonal; decay: tau_dec [s^2/rad^2]; time_step: dt [s].
    Freeze (joint j not adapted while |qhd_j(t - dt)| < freeze_speed) and
    clipping at 0 (nonnegative) as in the module doc. The sign is (5.15)'s,
    derived there. It is desired_adaptation_step with qhd in the viscous
    column too. error_projection: None, or a 6 x 6 P applied to the error,
    D_q -> P D_q (motion_subspace_projector: the motion-subspace error of
    FrictionAdaptationConfig.error_subspace = "motion"). qdot_sign_previous:
    None (the sign columns at qhd(t - dt), as printed) or the velocity they
    take instead (sign_velocity "desired": qd_d(t - dt)); sign_standstill,
    sign_ramp: those columns' band and ramp in that velocity
    (standstill_sign).
    """
    return desired_adaptation_step(
        theta_hat, q, q_previous, qdot_hat_previous, qdot_hat_previous,
        K_ad=K_ad, decay=decay, time_step=time_step, freeze_speed=freeze_speed,
        nonnegative=nonnegative, error_projection=error_projection,
        qdot_sign_previous=qdot_sign_previous, sign_standstill=sign_standstill,
        sign_ramp=sign_ramp)


def desired_adaptation_step(theta_hat, q, q_previous, qdot_hat_previous,
                            qdot_desired_previous, *, K_ad, decay, time_step,
                            freeze_speed=DEFAULT_FREEZE_SPEED, nonnegative=True,
                            error_projection=None, qdot_sign_previous=None,
                            sign_standstill=0.0, sign_ramp=0.0):
    """theta_hat(t) by (7.43), chapter 7, from theta_hat(t - dt):

        D_q = q(t) - q(t - dt) - qhd(t - dt) dt                  (as (5.53))
        theta_hat(t) = theta_hat(t - dt) - K_ad W_j^T(qhd(t - dt), qd_d(t - dt)) D_q
        W_j(qhd, qd_d) = [diag(qd_d), diag(sgn qhd), diag(sgn(qhd) e^(-tau_dec qhd^2))]

    qdot_desired_previous: qd_d(t - dt) = J^-1(q) xd_d [rad/s], the desired
    joint velocity (the viscous column); qdot_hat_previous: the observer's
    qhd(t - dt) (the sign columns and D_q). Joint j is frozen while
    |qd_d,j(t - dt)| < freeze_speed (Remark 13). Other arguments (and
    error_projection: D_q -> P D_q, qdot_sign_previous, sign_standstill,
    sign_ramp) as observed_adaptation_step.
    """
    qdot_prev = _array(qdot_hat_previous)
    projection = (np.eye(qdot_prev.size) if error_projection is None
                  else _array(error_projection))
    return kernels.desired_adaptation(
        _array(theta_hat), _array(q), _array(q_previous), qdot_prev,
        _array(qdot_desired_previous),
        qdot_prev if qdot_sign_previous is None else _array(qdot_sign_previous),
        projection, _scalar_or_array(K_ad), _scalar_or_array(decay),
        float(time_step), float(freeze_speed), bool(nonnegative),
        float(sign_standstill), float(sign_ramp))


def filtered_adaptation_step(theta_hat, qdot_filtered, xdot_filtered,
                             xdot_desired, tracking_error, J_inv, *, K_ad, K_f,
                             decay, time_step, freeze_speed=DEFAULT_FREEZE_SPEED,
                             nonnegative=True, qdot_sign=None,
                             sign_standstill=0.0, sign_ramp=0.0):
    """theta_hat after one explicit Euler step of (6.5), chapter 6:

        r = (xd_d - xhd) + K_f e,   xhd = J qd_f                 (6.3), (6.4)
        theta_hat+ = theta_hat + dt K_ad W_j^T(qd_f) J^-1 r      (6.5)

    with the stiction block (entries 2n..3n-1) frozen (Remark 11). All inputs at
    the current tick: qdot_filtered qd_f [rad/s] (backward difference +
    low-pass), xdot_filtered xhd = J qd_f, xdot_desired xd_d, tracking_error
    e = x_d - x (6.1) [m; rad], J_inv = J^-1(q); K_f: 6-vector (diagonal) [1/s].
    Joint j is frozen while |qd_f,j| < freeze_speed. qdot_sign: None (the
    sign column at qd_f, as printed) or the velocity it takes instead
    (sign_velocity "desired": qd_d). Other arguments as
    observed_adaptation_step. Sign: (6.15) with theta_tilde = theta - theta_hat.
    """
    qdot_f = _array(qdot_filtered)
    return kernels.filtered_adaptation(
        _array(theta_hat), qdot_f,
        qdot_f if qdot_sign is None else _array(qdot_sign),
        _array(xdot_filtered), _array(xdot_desired), _array(tracking_error),
        _array(J_inv), _scalar_or_array(K_ad), _array(K_f),
        _scalar_or_array(decay), float(time_step), float(freeze_speed),
        bool(nonnegative), float(sign_standstill), float(sign_ramp))


# ---------------------------------------------------------------------------
# Configuration.
# ---------------------------------------------------------------------------

@dataclasses.dataclass
class FrictionAdaptationConfig:
    """Parameters of FrictionAdapter. No default for the gains (K_ad; K_f for
    the law "filtered"): the thesis' are presets
    (thesis.presets.thesis_adaptation_config)."""

    law: str = "observed"
    """"observed" (5.53), "filtered" (6.5) or "desired" (7.43)."""

    K_ad: typing.Optional[list[float]] = None
    """Diagonal of the 3n x 3n adaptation gain: 1 value (all 18 parameters, the
    thesis' form), 3 (per block [viscous, Coulomb, static]) or 18, each >= 0
    (0 freezes that parameter; the thesis requires > 0). In every law
    theta' = -/+ K_ad W_j^T v with v a joint velocity error [rad/s] (qt, or
    J^-1 r), so K_ad is in (N m s/rad)/(rad^2/s^2) . 1/s for the viscous
    entries and (N m)/(rad/s) . 1/s for the others. Thesis: [500] (Sec. 5.5),
    [100] (Sec. 7.5); ch. 6 gives none (thesis.presets.FILTERED_K_AD = 100
    is an assumption)."""

    decay: float = DEFAULT_DECAY
    """tau_dec of (2.5) [s^2/rad^2], > 0, known (Sec. 5.2.2); 1 in Secs. 5.5,
    6.4.2, 7.5."""

    K_f: typing.Optional[list[float]] = None
    """Law "filtered" only (required there): K_f of (6.4) [1/s], 6 values > 0
    [x y z phix phiy phiz]; the thesis' is (6.19). Must equal the ch. 6
    controller's K_f (6.9)."""

    theta_hat_initial: list[float] = dataclasses.field(
        default_factory=lambda: [0.0] * NUM_PARAMETERS)
    """theta_hat(0) = [tau_vis; tau_cou; tau_sti], 18 values [N m s/rad, N m,
    N m] (>= 0 when nonnegative); zeros as in the thesis."""

    freeze_speed_rad_s: float = DEFAULT_FREEZE_SPEED
    """Remark 13: joint j is not adapted while the law's viscous-column speed
    |v_j| is below this [rad/s], >= 0; 0 disables the freeze."""

    sign_velocity: str = "law"
    """The velocity whose sign the Coulomb and Stribeck columns of W_j take,
    in tau_f_hat and in the law alike: "law" (the law's own, as printed:
    qhd (5.13)/(7.10), qd_f (6.7)) or "desired" (qd_d = J^-1 xd_d, the
    desired joint velocity; NOT in the thesis: the compensation torque then
    follows the intended motion and never flips on estimate noise or on a
    joint's own oscillation; see sign_standstill_rad_s)."""

    sign_standstill_rad_s: float = 0.0
    """The Coulomb and Stribeck columns are 0 for a joint whose sign_velocity
    is at most this [rad/s], >= 0 (standstill_sign; 0: the printed sgn).
    NOT in the thesis; Remark 13's standstill applied to the compensation
    as well as to the adaptation: a joint meant to be still is held by
    friction of unknown level, anything in [-L, L], so +/- L is no estimate
    of it. Measured in contact (examples/ch9_adaptation_in_contact.py,
    rows fixed_truth and fixed_truth_standstill): with the printed sgn,
    compensating the TRUE Coulomb + static friction breaks the ch. 9
    contact; a band of 0.02 rad/s restores it (with the observer's
    orientation gain above the limit drake-osc stability prints)."""

    sign_ramp_rad_s: float = 0.0
    """The Coulomb and Stribeck columns rise linearly from 0 at
    sign_standstill_rad_s to +/-1 at sign_standstill_rad_s + this [rad/s],
    >= 0 (standstill_sign; 0: a step at the band's edge). NOT in the thesis:
    a smooth friction compensation (the thesis' reference [34]). The step
    reverses the whole dry compensation within one tick; the ramp spreads
    it over the time the sign velocity takes to cross the ramp."""

    nonnegative: bool = True
    """Clip theta_hat at 0 after each tick (not in the thesis)."""

    enabled: bool = True
    """False: theta_hat stays theta_hat_initial (the "no compensation" twin with
    the same wiring: with zero theta_hat_initial, f_hat = 0)."""

    error_subspace: str = "full"
    """"full": D_q of (5.53)/(7.43) as printed; "motion" (laws observed and
    desired): D_q -> P_M D_q, P_M = J^-1 S_M J, S_M keeping the Cartesian
    components of J D_q along motion_axes_T only (motion_subspace_projector):
    the candidate remedy for a contact's constraint read as friction along
    the force axis. Measured on ch9_adaptive it does not help
    (examples/ch9_adaptation_in_contact.py, variant motion_subspace)."""

    motion_axes_T: list[float] = dataclasses.field(
        default_factory=lambda: [1.0] * NUM_JOINTS)
    """error_subspace "motion": 6 values in {0, 1} [x y z phix phiy phiz] of
    the tool frame T, 1 = motion-controlled (sigma = 1). In a
    ForceMotionController loop the wiring sets them from Sigma_F, Sigma_M
    (a value given there must agree)."""

    def validate(self):
        """Raises ValueError naming the field, the value and what is allowed."""
        owner = "FrictionAdaptationConfig"
        validation.choice(f"{owner}.law", self.law, LAWS)
        if self.K_ad is None:
            raise ValueError(f"{owner}.K_ad is missing: 1, 3 or 18 values >= 0 "
                             "(the thesis': [500] in ch. 5, [100] in ch. 7)")
        validation.real_vector(f"{owner}.K_ad", self.K_ad, (1, 3, NUM_PARAMETERS),
                               at_least=0.0)
        validation.finite_real(f"{owner}.decay", self.decay, above=0.0,
                               units="s^2/rad^2")
        if self.law == "filtered" and self.K_f is None:
            raise ValueError(f"{owner}.K_f is missing: the law 'filtered' needs "
                             "K_f of (6.4), 6 values > 0 [1/s]")
        if self.K_f is not None:
            validation.real_vector(f"{owner}.K_f", self.K_f, NUM_JOINTS,
                                   above=0.0, units="1/s")
        for name in ("nonnegative", "enabled"):
            validation.boolean(f"{owner}.{name}", getattr(self, name))
        validation.real_vector(f"{owner}.theta_hat_initial",
                               self.theta_hat_initial, NUM_PARAMETERS,
                               at_least=0.0 if self.nonnegative else None)
        validation.finite_real(f"{owner}.freeze_speed_rad_s",
                               self.freeze_speed_rad_s, at_least=0.0,
                               units="rad/s")
        validation.choice(f"{owner}.sign_velocity", self.sign_velocity,
                          SIGN_VELOCITIES)
        for name in ("sign_standstill_rad_s", "sign_ramp_rad_s"):
            validation.finite_real(f"{owner}.{name}", getattr(self, name),
                                   at_least=0.0, units="rad/s")
        validation.choice(f"{owner}.error_subspace", self.error_subspace,
                          ERROR_SUBSPACES)
        axes = validation.real_vector(f"{owner}.motion_axes_T",
                                      self.motion_axes_T, NUM_JOINTS,
                                      at_least=0.0, at_most=1.0)
        if not np.all((axes == 0.0) | (axes == 1.0)):
            raise ValueError(f"{owner}.motion_axes_T = {list(self.motion_axes_T)}"
                             ": allowed 6 values, each 0 (force share) or 1 "
                             "(motion-controlled)")
        if self.error_subspace == "motion" and self.law == "filtered":
            raise ValueError(f"{owner}.error_subspace = 'motion' is not allowed "
                             "with law 'filtered'; use 'full' (the projection "
                             "is of the observer's D_q, laws 'observed' and "
                             "'desired')")


# ---------------------------------------------------------------------------
# The system.
# ---------------------------------------------------------------------------

class FrictionAdaptation:
    """The per-tick arithmetic of a FrictionAdapter of `config` (validated),
    as plain functions of arrays: what the system's outputs and update
    compute, shared by the system and the fast path
    (systems.fused_controller).

    estimate(theta, qdot, qdot_desired) -> tau_f_hat (5.19)/(6.7)/(7.11);
    observer_step(...) -> theta_hat at t_k + T by (5.53)/(7.43);
    filtered_step(...) -> theta_hat at t_k + T by (6.5).
    qdot_desired = J⁻¹ẋ_d, needed (else None) when uses_desired."""

    def __init__(self, config, time_step):
        if not isinstance(config, FrictionAdaptationConfig):
            raise ValueError(f"FrictionAdaptation: config = {config!r}; "
                             "allowed: a FrictionAdaptationConfig")
        config.validate()
        validation.time_step("FrictionAdaptation.time_step", time_step)
        self.law = config.law
        self.time_step = float(time_step)
        self.K_ad = adaptation_gain_vector(config.K_ad)
        self.K_f = (None if config.K_f is None
                    else np.asarray(config.K_f, dtype=float))
        self.decay = float(config.decay)
        self.freeze = float(config.freeze_speed_rad_s)
        self.nonnegative = bool(config.nonnegative)
        self.enabled = config.enabled
        self._identity = np.eye(NUM_JOINTS)
        self.theta_initial = np.asarray(config.theta_hat_initial, dtype=float)
        self.motion_axes_T = (np.asarray(config.motion_axes_T, dtype=float)
                              if config.error_subspace == "motion" else None)
        self.sign_desired = config.sign_velocity == "desired"
        self.sign_standstill = float(config.sign_standstill_rad_s)
        self.sign_ramp = float(config.sign_ramp_rad_s)
        # qd_d = J^-1 xd_d is read for the viscous column (law desired) or
        # for the sign columns (sign_velocity desired).
        self.uses_desired = self.law == "desired" or self.sign_desired
        self.uses_observer = self.law in ("observed", "desired")

    def estimate(self, theta, qdot, qdot_desired):
        """tau_f_hat = W_j theta_hat at this tick's velocity (friction_estimate,
        by its kernel)."""
        return kernels.friction_torque(
            theta, qdot_desired if self.law == "desired" else qdot,
            qdot_desired if self.sign_desired else qdot, self.decay,
            self.sign_standstill, self.sign_ramp)

    def observer_step(self, theta, state, q, q_previous, qdot_hat_previous,
                      qdot_desired_previous):
        """theta_hat at t_k + T, laws observed (5.53) and desired (7.43), from
        the samples at t_k and t_{k−1} (state: the OperationalSpaceState at q,
        for the motion subspace's projector): desired_adaptation_step, by its
        kernel (observed_adaptation_step is it with q̇̂ in the viscous column)."""
        projection = (self._identity if self.motion_axes_T is None else
                      motion_subspace_projector(state.J, state.J_inv, state.R_WE,
                                                self.motion_axes_T))
        return kernels.desired_adaptation(
            theta, q, q_previous, qdot_hat_previous,
            qdot_hat_previous if self.law == "observed" else qdot_desired_previous,
            qdot_desired_previous if self.sign_desired else qdot_hat_previous,
            projection, self.K_ad, self.decay, self.time_step, self.freeze,
            self.nonnegative, self.sign_standstill, self.sign_ramp)

    def filtered_step(self, theta, state, qdot_filtered, xdot_d, e,
                      qdot_desired):
        """theta_hat at t_k + T by (6.5), from the samples at t_k
        (filtered_adaptation_step, by its kernel)."""
        return kernels.filtered_adaptation(
            theta, qdot_filtered,
            qdot_desired if self.sign_desired else qdot_filtered,
            matvec(state.J, qdot_filtered), xdot_d, e, state.J_inv, self.K_ad,
            self.K_f, self.decay, self.time_step, self.freeze, self.nonnegative,
            self.sign_standstill, self.sign_ramp)


class FrictionAdapter(LeafSystem):
    """Adaptive friction identification and its estimate, one law per instance.

        observed  theta+ = theta - K_ad W_j^T(qhd_-) D_q, D_q = q - q_- - qhd_- dt
                                                                        (5.53)
        filtered  theta+ = theta + dt K_ad W_j^T(qd_f) J^-1 r,
                  r = xd_d - J qd_f + K_f e, stiction block frozen  (6.4), (6.5)
        desired   theta+ = theta - K_ad W_j^T(qhd_-, J^-1 xd_d-) D_q       (7.43)
        tau_f_hat = W_j theta_hat            (5.19), (6.7), (7.11): W_j(qhd),
                                              W_j(qd_f), W_j(qhd, J^-1 xd_d)
        f_hat = J^-T tau_f_hat                              (5.20), (6.8), (7.12)

    (`_-`: the previous tick.) The math is observed_adaptation_step,
    filtered_adaptation_step, desired_adaptation_step, friction_estimate and
    operational_friction; the sign derivation, the standstill freeze (Remark
    13), the clipping at 0 and the choices for ch. 6/7 are in the module doc.

    .. pydrake_system::
        name: FrictionAdapter
        input_ports:
        - q_measured (observed, desired)
        - opspace
        - qdot_hat (observed, desired)
        - qdot_filtered (filtered)
        - X_WEd (filtered)
        - xdot_d (desired, filtered; any law with sign_velocity desired)
        output_ports:
        - theta_hat
        - tau_f_hat
        - f_hat

    Only the inputs of config.law (and sign_velocity) are declared. q_measured: the encoders [rad];
    opspace: the OperationalSpaceState at q_measured (J, J^-1, x(q)); qdot_hat:
    the VelocityObserver's joint velocity; qdot_filtered: the
    BackwardDifferenceVelocity's qdot_filtered (xhd = J qd_f is formed here).
    X_WEd, xdot_d: the task reference of the controller (the same
    TaskReferenceSource's outputs, read at the tick time): xd_d, and (law
    filtered) e = x_d - x(q) with the controller's pose_error, so no
    one-tick-old e. Ch. 5/7 wiring: q_measured
    and opspace as the observer's, qdot_hat <- VelocityObserver.qdot_hat,
    f_hat -> VelocityObserver.f_hat and ObserverBasedController.f_hat (tested
    in tests/test_friction_adaptation.py).

    Outputs: theta_hat (3n = 18, state); tau_f_hat (6) and f_hat (6), computed
    from theta_hat and the CURRENT velocity input (and, for desired, opspace and
    xdot_d; f_hat also opspace): direct feedthrough of qdot_hat /
    qdot_filtered, never of anything downstream. No algebraic loop: the
    observer's and the backward difference's outputs do not depend on f_hat
    (the observer reads it in its update only), the controller's outputs are
    its state.

    Timing: updates every `time_step` (1 ms), offset 0. The update at t_k forms
    theta_hat(t_k) from q_k, q_(k-1), qhd_(k-1) (5.53)/(7.43), or from the
    samples at t_k (6.5); as state it appears at t_k+, so f_hat at t_k uses
    W_j(qhd_k) theta_hat(t_(k-1)): one sample of lag on theta_hat only.
    State: theta_hat (18) and, for observed/desired, q_previous (6),
    qdot_hat_previous (6), for desired also qdot_desired_previous (6). An
    initialization event (a discrete update, after the observer's
    unrestricted-update initialization) sets theta_hat = theta_hat_initial and
    the previous sample to the t = 0 values; without a Simulator use the
    Set* methods.
    """

    def __init__(self, config: FrictionAdaptationConfig, *, time_step,
                 adapt_input=False):
        super().__init__()
        owner = "FrictionAdapter"
        if not isinstance(config, FrictionAdaptationConfig):
            raise ValueError(f"{owner}: config = {config!r}; allowed: a "
                             "FrictionAdaptationConfig")
        validation.time_step(f"{owner}.time_step", time_step)
        law = config.law
        self._config = copy.deepcopy(config)
        self._law = law
        self._time_step = float(time_step)
        self._adaptation = FrictionAdaptation(config, time_step)  # validates
        self._theta_initial = self._adaptation.theta_initial
        self._sign_desired = self._adaptation.sign_desired
        uses_desired = self._adaptation.uses_desired

        # Inputs: only those of the law.
        uses_observer = law in ("observed", "desired")
        self._q_port = (self.DeclareVectorInputPort("q_measured", NUM_JOINTS)
                        if uses_observer else None)
        self._opspace_port = self.DeclareAbstractInputPort(
            "opspace", opspace_value())
        self._qdot_hat_port = (self.DeclareVectorInputPort("qdot_hat", NUM_JOINTS)
                               if uses_observer else None)
        self._qdot_filtered_port = (
            None if uses_observer
            else self.DeclareVectorInputPort("qdot_filtered", NUM_JOINTS))
        self._velocity_port = (self._qdot_hat_port if uses_observer
                               else self._qdot_filtered_port)
        self._X_WEd_port = (
            self.DeclareAbstractInputPort("X_WEd",
                                          AbstractValue.Make(RigidTransform()))
            if law == "filtered" else None)
        self._xdot_d_port = (self.DeclareVectorInputPort("xdot_d", 6)
                             if law == "filtered" or uses_desired else None)
        validation.boolean(f"{owner}.adapt_input", adapt_input)
        self._adapt_port = (self.DeclareVectorInputPort("adapt", 1)
                            if adapt_input else None)

        # State.
        self._theta_index = self.DeclareDiscreteState(self._theta_initial)
        self._q_previous_index = self._qdot_hat_previous_index = None
        self._qdot_desired_previous_index = None
        if uses_observer:
            self._q_previous_index = self.DeclareDiscreteState(NUM_JOINTS)
            self._qdot_hat_previous_index = self.DeclareDiscreteState(NUM_JOINTS)
        if uses_desired and uses_observer:
            self._qdot_desired_previous_index = self.DeclareDiscreteState(
                NUM_JOINTS)
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._time_step, offset_sec=0.0, update=self._Update)

        # Outputs.
        self._theta_port = self.DeclareStateOutputPort("theta_hat",
                                                       self._theta_index)
        opspace_ticket = self.input_port_ticket(self._opspace_port.get_index())
        tau_prerequisites = {self.xd_ticket(), self.input_port_ticket(
            self._velocity_port.get_index())}
        if uses_desired:
            tau_prerequisites |= {opspace_ticket, self.input_port_ticket(
                self._xdot_d_port.get_index())}
        self._tau_port = self.DeclareVectorOutputPort(
            "tau_f_hat", NUM_JOINTS, self._CalcTauFHat,
            prerequisites_of_calc=tau_prerequisites)
        self._f_hat_port = self.DeclareVectorOutputPort(
            "f_hat", NUM_JOINTS, self._CalcFHat,
            prerequisites_of_calc=tau_prerequisites | {opspace_ticket})
        # q̇_d = J⁻¹ẋ_d once a tick: the estimate and the update read it.
        self._qdot_desired = (None if self._xdot_d_port is None else
                              self.DeclareCacheEntry(
            "qdot_desired", ValueProducer(
                allocate=lambda: AbstractValue.Make(None),
                calc=lambda context, value: value.set_value(
                    desired_joint_velocity(self._opspace(context).J_inv,
                                           self._xdot_d_port.Eval(context)))),
            {opspace_ticket, self.input_port_ticket(
                self._xdot_d_port.get_index())}))

    # Accessors.
    def law(self):
        return self._law

    def config(self):
        """A copy of the (validated) configuration."""
        return copy.deepcopy(self._config)

    def time_step(self):
        return self._time_step

    def adaptation_gains(self):
        """The diagonal of K_ad (18)."""
        return self._adaptation.K_ad.copy()

    def get_input_port_q_measured(self):
        """Laws observed and desired (None for filtered)."""
        return self._q_port

    def get_input_port_opspace(self):
        return self._opspace_port

    def get_input_port_qdot_hat(self):
        """Laws observed and desired (None for filtered)."""
        return self._qdot_hat_port

    def get_input_port_qdot_filtered(self):
        """Law filtered (None for observed and desired)."""
        return self._qdot_filtered_port

    def get_input_port_X_WEd(self):
        """Law filtered (None for observed and desired): the desired pose."""
        return self._X_WEd_port

    def get_input_port_xdot_d(self):
        """Laws desired and filtered (None for observed): the desired twist."""
        return self._xdot_d_port

    def get_input_port_adapt(self):
        """The gate (adapt_input=True, else None): > 0.5 adapts at this tick,
        else theta_hat is held; unconnected: adapt at every tick."""
        return self._adapt_port

    def get_output_port_theta_hat(self):
        return self._theta_port

    def get_output_port_tau_f_hat(self):
        return self._tau_port

    def get_output_port_f_hat(self):
        return self._f_hat_port

    def theta_hat_state_index(self):
        return self._theta_index

    def q_previous_state_index(self):
        """q(t - dt) [rad] (observed, desired; None for filtered)."""
        return self._q_previous_index

    def qdot_hat_previous_state_index(self):
        """qhd(t - dt) [rad/s] (observed, desired; None for filtered)."""
        return self._qdot_hat_previous_index

    def qdot_desired_previous_state_index(self):
        """qd_d(t - dt) = J^-1 xd_d [rad/s] (desired only, else None)."""
        return self._qdot_desired_previous_index

    # State setters (for contexts that no Simulator initializes).
    def SetThetaHat(self, context, theta_hat):
        theta = np.asarray(theta_hat, dtype=float)
        if theta.shape != (NUM_PARAMETERS,):
            raise ValueError(f"theta_hat has shape {theta.shape}; allowed: "
                             f"({NUM_PARAMETERS},)")
        context.SetDiscreteState(self._theta_index, theta)

    def SetPreviousSample(self, context, *, q, qdot_hat, qdot_desired=None):
        """q(t - dt), qhd(t - dt) and (law desired, or sign_velocity
        desired) qd_d(t - dt)."""
        if self._q_previous_index is None:
            raise ValueError("law 'filtered' keeps no previous sample")
        if (qdot_desired is None) != (self._qdot_desired_previous_index is None):
            raise ValueError("qdot_desired is required for law 'desired' or "
                             "sign_velocity 'desired', and allowed for them "
                             "only")
        context.SetDiscreteState(self._q_previous_index, q)
        context.SetDiscreteState(self._qdot_hat_previous_index, qdot_hat)
        if qdot_desired is not None:
            context.SetDiscreteState(self._qdot_desired_previous_index,
                                     qdot_desired)

    # Callbacks.
    def _opspace(self, context):
        return eval_opspace(self._opspace_port, context, "FrictionAdapter")

    def _measurement(self, context):
        state = self._opspace(context)
        q = self._q_port.Eval(context)
        if not (state.q == q).all():
            raise ValueError(
                "FrictionAdapter: the `opspace` input must be the "
                "OperationalSpaceState of the `q_measured` input (connect "
                "OperationalSpaceDynamics to the same q_measured)")
        return state, q

    def _desired_joint_velocity(self, context):
        """q̇_d = J⁻¹ẋ_d at the opspace input's state (cached)."""
        return self._qdot_desired.Eval(context)

    def _CalcTauFHat(self, context, output: BasicVector):
        qdot_desired = (self._desired_joint_velocity(context)
                        if self._adaptation.uses_desired else None)
        output.SetFromVector(self._adaptation.estimate(
            context.get_discrete_state(self._theta_index).value(),
            self._velocity_port.Eval(context), qdot_desired))

    def _CalcFHat(self, context, output: BasicVector):
        output.SetFromVector(operational_friction(
            self._opspace(context).J_inv, self._tau_port.Eval(context)))

    def _Initialize(self, context, discrete_state):
        discrete_state.set_value(self._theta_index, self._theta_initial)
        if self._law == "filtered":
            return
        state, q = self._measurement(context)
        discrete_state.set_value(self._q_previous_index, q)
        discrete_state.set_value(self._qdot_hat_previous_index,
                                 self._qdot_hat_port.Eval(context))
        if self._qdot_desired_previous_index is not None:
            discrete_state.set_value(self._qdot_desired_previous_index,
                                     self._desired_joint_velocity(context))

    def _adapting(self, context):
        """config.enabled and the optional `adapt` gate (unconnected: open)."""
        if not self._adaptation.enabled:
            return False
        gate = self._adapt_port
        return (gate is None or not gate.HasValue(context)
                or float(gate.Eval(context)[0]) > 0.5)

    def _Update(self, context, discrete_state):
        theta = context.get_discrete_state(self._theta_index).value()
        adapting = self._adapting(context)
        if self._law == "filtered":
            if adapting:
                state = self._opspace(context)
                X_WEd = self._X_WEd_port.Eval(context)
                e = pose_error(state.p_WE, state.R_WE, X_WEd.translation(),
                               X_WEd.rotation().matrix())
                theta = self._adaptation.filtered_step(
                    theta, state, self._qdot_filtered_port.Eval(context),
                    self._xdot_d_port.Eval(context), e,
                    (self._desired_joint_velocity(context)
                     if self._sign_desired else None))
            discrete_state.set_value(self._theta_index, theta)
            return

        state, q = self._measurement(context)
        qdot_hat = self._qdot_hat_port.Eval(context)
        xd = context.get_discrete_state()
        qdot_desired_previous = None
        if self._qdot_desired_previous_index is not None:
            qdot_desired_previous = xd.get_vector(
                self._qdot_desired_previous_index).value().copy()
            discrete_state.set_value(self._qdot_desired_previous_index,
                                     self._desired_joint_velocity(context))
        if adapting:
            theta = self._adaptation.observer_step(
                theta, state, q, xd.get_vector(self._q_previous_index).value(),
                xd.get_vector(self._qdot_hat_previous_index).value(),
                qdot_desired_previous)
        discrete_state.set_value(self._theta_index, theta)
        discrete_state.set_value(self._q_previous_index, q)
        discrete_state.set_value(self._qdot_hat_previous_index, qdot_hat)
