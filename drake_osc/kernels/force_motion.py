"""Kernels of the chapter 8 parallel force/motion law around its motion part:
the F/T reading at the tool tip, the selections Ω, Ω̄ (8.6), (8.9), the
force law of each mode (8.3)–(8.4), (8.46)–(8.49) and the observer's force.
systems.force_motion.parallel_force_motion_law is their readable caller
and documents the choices (gravity_compensation, sensor_feedforward,
observer_force).

Modes, as systems.impact: 0 approach, 1 damping, 2 force/motion control.
"""

import math

import numpy as np

from drake_osc.kernels import kernel
from drake_osc.kernels.linalg import matTvec, matvec


@kernel
def approach_direction(F_d_W):
    """n = f_d / |f_d| of the desired wrench [f_d; τ_d]: the direction the
    approach moves the tool (zero if f_d = 0)."""
    f = F_d_W[:3]
    norm = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
    return f / norm if norm > 0.0 else np.zeros(3)


@kernel
def approach_shift(p_WEd, xdot_d, xddot_d, F_d_W, offset, speed,
                   acceleration):
    """(p_d + d n, ẋ_d + ḋ n, ẍ_d + d̈ n): the reference moved along
    n = approach_direction(F_d_W) by the offset d, at the speed ḋ and the
    acceleration d̈ (translation rows of the twists)."""
    n = approach_direction(F_d_W)
    xdot = xdot_d.copy()
    xdot[:3] += speed * n
    xddot = xddot_d.copy()
    xddot[:3] += acceleration * n
    return p_WEd + offset * n, xdot, xddot


@kernel
def rotate_wrench(R_AB, wrench_B):
    """[R_AB f; R_AB τ]: a wrench [force; moment] re-expressed from B in A."""
    out = np.empty(6)
    out[:3] = matvec(R_AB, wrench_B[:3])
    out[3:] = matvec(R_AB, wrench_B[3:])
    return out


@kernel
def sensor_wrench_at_tool(F_S, R_TS, p_TS, R_WT):
    """(f_sensor_T, f_sensor_W): the F/T reading F_S (in S, its moment about
    S's origin) as the wrench at the tool tip E = origin of T, in T and W:

        f_T = R_TS f_S,   τ_T = R_TS τ_S + p_TS × f_T   (p_TS: S's origin in T)
    """
    f_T = matvec(R_TS, F_S[:3])
    tau_T = matvec(R_TS, F_S[3:])
    wrench_T = np.empty(6)
    wrench_T[:3] = f_T
    wrench_T[3] = tau_T[0] + p_TS[1] * f_T[2] - p_TS[2] * f_T[1]
    wrench_T[4] = tau_T[1] + p_TS[2] * f_T[0] - p_TS[0] * f_T[2]
    wrench_T[5] = tau_T[2] + p_TS[0] * f_T[1] - p_TS[1] * f_T[0]
    return wrench_T, rotate_wrench(R_WT, wrench_T)


@kernel
def motion_selected(R_WT, sigma_F, sigma_M, wrench_W):
    """Ω w = blockdiag(R Σ_F Rᵀ, R Σ_M Rᵀ) w (8.6), R = R_WT, w in W."""
    R_TW = R_WT.T
    out = np.empty(6)
    out[:3] = matvec(R_WT, sigma_F * matvec(R_TW, wrench_W[:3]))
    out[3:] = matvec(R_WT, sigma_M * matvec(R_TW, wrench_W[3:]))
    return out


@kernel
def force_selected(R_WT, sigma_F, sigma_M, wrench_T):
    """Ω̄ w = blockdiag(R Σ̄_F, R Σ̄_M) w (8.9), Σ̄ = I − Σ: a wrench of the
    force law in T, its force-controlled share in W."""
    out = np.empty(6)
    out[:3] = matvec(R_WT, (1.0 - sigma_F) * wrench_T[:3])
    out[3:] = matvec(R_WT, (1.0 - sigma_M) * wrench_T[3:])
    return out


@kernel
def force_motion_force(F_motion_star, p, Lambda, J, R_WT, xdot_hat, F_S, R_TS,
                       p_TS, F_d_W, mode, blend, force_integral_T, sigma_F,
                       sigma_M, force_k_p, force_k_i, damping_gain,
                       full_gravity, feedforward_sign, total_observer_force):
    """(F, Γ, F_observer, e_force_T, f_sensor_T, f_sensor_W) of the chapter 8
    law at one tick, from its motion part f*_motion (8.12):

        f_motion = Ω (f*_motion − p̂) + p̂   (full_gravity)   else Ω f*_motion
        f_sensor = F_S at E (sensor_wrench_at_tool);  f_contact = −f_sensor
        e_force  = R_TW f_d − f_contact  (in T)                        (8.5)
        mode 0:  F = f*_motion
        mode 1:  F = f_motion + Λ̂ Ω̄ (−K_d R_TW x̂̇)                (8.46)–(8.47)
        mode 2:  F = f_motion + Λ̂ Ω̄ blend (K_pf e_force + K_if ∫e_force)
                     + s Ω̄ f_sensor                    (8.3)–(8.4), (8.49)
        Γ = Jᵀ F;  F_observer = F + f_sensor_W (total_observer_force)
                   else f*_motion

    s = feedforward_sign (−1 cancels the contact force, (2.20))."""
    R_TW = R_WT.T
    f_sensor_T, f_sensor_W = sensor_wrench_at_tool(F_S, R_TS, p_TS, R_WT)
    e_force_T = rotate_wrench(R_TW, F_d_W) + f_sensor_T
    if mode == 0:
        F = F_motion_star.copy()
    else:
        if full_gravity:
            f_motion = motion_selected(R_WT, sigma_F, sigma_M,
                                       F_motion_star - p) + p
        else:
            f_motion = motion_selected(R_WT, sigma_F, sigma_M, F_motion_star)
        if mode == 1:
            f_star = -damping_gain * rotate_wrench(R_TW, xdot_hat)
        else:
            f_star = blend * (force_k_p * e_force_T
                              + force_k_i * force_integral_T)
        F = f_motion + matvec(Lambda, force_selected(R_WT, sigma_F, sigma_M,
                                                     f_star))
        if mode == 2:
            F = F + feedforward_sign * force_selected(R_WT, sigma_F, sigma_M,
                                                      f_sensor_T)
    F_observer = F + f_sensor_W if total_observer_force else F_motion_star
    return F, matTvec(J, F), F_observer, e_force_T, f_sensor_T, f_sensor_W


@kernel
def approach_speed(mode, offset, approach_time, speed, acceleration,
                   max_travel):
    """(ḋ, d̈) of the approach offset d: ḋ = min(v, a t_a), d̈ = a while it
    ramps (t_a: the time since the approach started; v = speed, a =
    acceleration); (0, 0) out of the approach (mode ≠ 0), for v ≤ 0 and
    beyond max_travel."""
    if mode != 0 or speed <= 0.0 or offset >= max_travel:
        return 0.0, 0.0
    if acceleration * approach_time < speed:
        return acceleration * approach_time, acceleration
    return speed, 0.0


@kernel
def force_integral_step(integral_T, e_force_T, mode, force_axes, limit,
                        time_step):
    """∫e_force dt at t_k + T (8.4): in force/motion control (mode 2)
    clamp(∫e + T a ∘ e_force, −limit, limit), a = force_axes (1 on the axes
    with a force-control share); zero in the other modes."""
    if mode != 2:
        return np.zeros(6)
    return np.minimum(np.maximum(
        integral_T + time_step * force_axes * e_force_T, -limit), limit)


@kernel
def approach_offset_step(offset, mode, approach_time, speed, acceleration,
                         max_travel, time_step):
    """d at t_k + T: min(d + T ḋ(t_a), max_travel) in the approach (mode 0,
    approach_speed), else d (held in contact)."""
    if mode != 0:
        return offset
    rate, _ = approach_speed(mode, offset, approach_time, speed, acceleration,
                             max_travel)
    return min(offset + time_step * rate, max_travel)


@kernel
def force_motion_latch(integral_T, e_force_T, mode, offset, approach_time,
                       force_axes, limit, speed, acceleration, max_travel,
                       time_step):
    """(∫e_force, d, t_a) at t_k + T of a tick in `mode`:
    force_integral_step, approach_offset_step, and t_a + T in the approach
    (0 in the other modes)."""
    return (force_integral_step(integral_T, e_force_T, mode, force_axes,
                                limit, time_step),
            approach_offset_step(offset, mode, approach_time, speed,
                                 acceleration, max_travel, time_step),
            approach_time + time_step if mode == 0 else 0.0)
