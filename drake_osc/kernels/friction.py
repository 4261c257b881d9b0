"""Kernels of the adaptive friction compensation: the regressor W_j of
(5.13)/(7.10), the estimate (5.19), and one tick of the adaptation
laws (5.53), (7.43), (6.5). systems.friction_adapter wraps them with the
checks and defaults of its public functions."""

import numpy as np

from drake_osc.kernels import kernel
from drake_osc.kernels.linalg import matvec


@kernel
def standstill_sign(qdot, standstill, ramp):
    """s(q̇) = sgn(q̇) sat((|q̇| − standstill) / ramp), sat(u) = min(max(u, 0), 1);
    ramp = 0: sgn(q̇) where |q̇| > standstill, 0 elsewhere; both 0: sgn."""
    s = np.sign(qdot)
    if ramp > 0.0:
        return s * np.minimum(np.maximum((np.abs(qdot) - standstill) / ramp,
                                         0.0), 1.0)
    if standstill > 0.0:
        return np.where(np.abs(qdot) > standstill, s, 0.0)
    return s


@kernel
def regressor_columns(qdot_viscous, qdot_sign, decay, standstill, ramp):
    """The diagonals of the three blocks of W_j (5.13)/(7.10):
    q̇_viscous, s(q̇_sign), s(q̇_sign) exp(−τ_dec q̇_sign²)."""
    s = standstill_sign(qdot_sign, standstill, ramp)
    return qdot_viscous, s, s * np.exp(-decay * qdot_sign * qdot_sign)


@kernel
def regressor_transpose_times(qdot_viscous, qdot_sign, decay, v, standstill,
                              ramp):
    """W_jᵀ v, without forming W_j (its blocks are diagonal)."""
    c1, c2, c3 = regressor_columns(qdot_viscous, qdot_sign, decay, standstill,
                                   ramp)
    return np.concatenate((c1 * v, c2 * v, c3 * v))


@kernel
def friction_torque(theta_hat, qdot_viscous, qdot_sign, decay, standstill,
                    ramp):
    """τ̂_f = W_j θ̂ (5.19), (6.7), (7.11), θ̂ = [viscous; Coulomb; static]."""
    n = qdot_sign.size
    c1, c2, c3 = regressor_columns(qdot_viscous, qdot_sign, decay, standstill,
                                   ramp)
    return (c1 * theta_hat[:n] + c2 * theta_hat[n:2 * n]
            + c3 * theta_hat[2 * n:])


@kernel
def finish_step(theta_hat, increment, speed, freeze_speed, nonnegative):
    """θ̂ + increment, joint j's three entries frozen while |speed_j| <
    freeze_speed (Remark 13; 0: none), clipped at 0 when nonnegative."""
    if freeze_speed > 0.0:
        moving = np.abs(speed) >= freeze_speed
        increment = np.where(np.concatenate((moving, moving, moving)),
                             increment, 0.0)
    theta_next = theta_hat + increment
    if nonnegative:
        return np.maximum(theta_next, 0.0)
    return theta_next


@kernel
def desired_adaptation(theta_hat, q, q_previous, qdot_hat_previous,
                       qdot_desired_previous, qdot_sign_previous, projection,
                       K_ad, decay, time_step, freeze_speed, nonnegative,
                       standstill, ramp):
    """θ̂(t) by (7.43), and by (5.53) when q̇_d = q̂̇:

        D_q = P [q(t) − q(t − dt) − q̂̇(t − dt) dt]
        θ̂(t) = θ̂(t − dt) − K_ad W_jᵀ(q̇_d(t − dt), q̇_sign(t − dt)) D_q

    P: the error's projector (the identity for the full error); frozen in
    the joints whose |q̇_d(t − dt)| is below freeze_speed."""
    D_q = matvec(projection, q - q_previous - qdot_hat_previous * time_step)
    increment = -K_ad * regressor_transpose_times(
        qdot_desired_previous, qdot_sign_previous, decay, D_q, standstill,
        ramp)
    return finish_step(theta_hat, increment, qdot_desired_previous,
                       freeze_speed, nonnegative)


@kernel
def filtered_adaptation(theta_hat, qdot_filtered, qdot_sign, xdot_filtered,
                        xdot_desired, tracking_error, J_inv, K_ad, K_f, decay,
                        time_step, freeze_speed, nonnegative, standstill,
                        ramp):
    """θ̂ after one explicit Euler step of (6.5):

        r = (ẋ_d − x̂̇) + K_f e,   x̂̇ = J q̇_f             (6.3), (6.4)
        θ̂⁺ = θ̂ + dt K_ad W_jᵀ(q̇_f) J⁻¹ r                         (6.5)

    the stiction block frozen (Remark 11), and the joints whose |q̇_f| is
    below freeze_speed."""
    n = qdot_filtered.size
    r = xdot_desired - xdot_filtered + K_f * tracking_error
    increment = (time_step * K_ad) * regressor_transpose_times(
        qdot_filtered, qdot_sign, decay, matvec(J_inv, r), standstill, ramp)
    increment[2 * n:] = 0.0
    return finish_step(theta_hat, increment, qdot_filtered, freeze_speed,
                       nonnegative)
