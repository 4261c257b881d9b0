"""The fast path's tick (systems.fused_controller): the kernels of the
composed systems, in two compiled calls around the plant's Ψ terms. For the
observer-based stacks:

    observer_tick_begin:  operational_space_terms, linearized_estimate,
                          observer_law_errors, and the joint velocities at
                          which the plant's C(q, q̇)q̇ and J̇q̇ are wanted
    (the plant: C q̇ and J̇q̇ at J⁻¹(x̂̇ + v), J⁻¹(x̂̇ − v) and q̇̂ = J⁻¹x̂̇)
    observer_tick_end:    observer_law_end, held_terms, inverse_task_inertia,
                          observer_stage (the observer's first stage) and,
                          for Euler, euler_update

For the backward-difference stacks: backward_difference_tick_begin, then
observer_law_end or filtered_law_end. For the chapter 8/9 stacks the same
begin calls, then force_motion_observer_tick_end (observer) or
force_motion_law_end (backward difference): the observer-based law against
the approach reference, the force law of the mode
(kernels.force_motion), and the observer driven by F_observer. Each is the composed systems' sequence
of kernels, in their order, so the fast path computes what they compute
(tests/test_fused.py)."""

import numpy as np

from drake_osc.kernels import kernel
from drake_osc.kernels.backward_difference import backward_difference_step
from drake_osc.kernels.force_motion import force_motion_force
from drake_osc.kernels.laws import (filtered_law_errors, filtered_law_force,
                                    observer_law_errors, observer_law_force)
from drake_osc.kernels.linalg import matvec
from drake_osc.kernels.observer import (euler_update, held_terms,
                                        linearized_estimate, observer_stage)
from drake_osc.kernels.opspace import (inverse_task_inertia,
                                       operational_space_terms, psi_term,
                                       psi_velocities)
from drake_osc.kernels.serial_chain import chain_velocity_terms_at


@kernel
def observer_tick_begin(J_spatial, A, g, p_WE, R_WE, q, q_hat, y, k, p_WEd,
                        R_WEd, xdot_d, k_s):
    """(J, J⁻¹, Λ, p, κ_F, x̂̇, x̃, q̇̂, e, v, q̇₊, q̇₋) at q: the terms of
    (2.3), the estimate (3.3), (3.45), (3.49), e and v = ẋ_d + k_s e of
    (3.10)–(3.11), and q̇± = J⁻¹(x̂̇ ± v), where Ψ(x, x̂̇)v =
    [bias(x̂̇ + v) − bias(x̂̇ − v)]/4 (A.3) needs the plant's terms."""
    J, J_inv, Lambda, p, bound = operational_space_terms(J_spatial, A, g)
    xdot_hat, x_tilde, qdot_hat = linearized_estimate(J, J_inv, q, q_hat, y, k)
    e, v_ref = observer_law_errors(p_WE, R_WE, p_WEd, R_WEd, xdot_d, k_s)
    qdot_plus, qdot_minus = psi_velocities(J_inv, xdot_hat, v_ref)
    return (J, J_inv, Lambda, p, bound, xdot_hat, x_tilde, qdot_hat, e, v_ref,
            qdot_plus, qdot_minus)


@kernel
def psi_velocity_terms(xdot_hat, v_ref, qdot_plus, qdot_minus, qdot_hat, body,
                       topology, tip, body_E, kinematics):
    """The compiled model's [C q̇; J̇q̇] rows (kernels.serial_chain) that the
    tick's Ψ terms want: at q̇₊, q̇₋ and q̇̂ (three rows), or, when x̂̇ = v,
    at q̇̂ alone (one row: Ψ(x, x̂̇)v is then bias(x̂̇), psi_term)."""
    if np.all(xdot_hat == v_ref):
        qdots = qdot_hat.reshape(1, -1)
    else:
        qdots = np.empty((3, qdot_hat.shape[0]))
        qdots[0], qdots[1], qdots[2] = qdot_plus, qdot_minus, qdot_hat
    return chain_velocity_terms_at(qdots, body, topology, tip, body_E,
                                   kinematics)


@kernel
def observer_tick_begin_with_terms(J_spatial, A, g, p_WE, R_WE, q, q_hat, y,
                                   k, p_WEd, R_WEd, xdot_d, k_s, body,
                                   topology, tip, body_E, kinematics):
    """observer_tick_begin and its psi_velocity_terms, in one call (the
    compiled model's arrays, its kinematics at q)."""
    results = observer_tick_begin(J_spatial, A, g, p_WE, R_WE, q, q_hat, y, k,
                                  p_WEd, R_WEd, xdot_d, k_s)
    return results + (psi_velocity_terms(
        results[5], results[9], results[10], results[11], results[7], body,
        topology, tip, body_E, kinematics),)


@kernel
def observer_tick_end(J, J_inv, A, Lambda, p, e, v_ref, xdot_d, xddot_d,
                      xdot_hat, x_tilde, f_hat, C_plus, bias_plus, C_minus,
                      bias_minus, C_hat, bias_hat, psi_is_bias, k_s, k_nd,
                      k_i, k, k_i_observer, q_hat, y, time_step, euler):
    """(F, Γ, Λ⁻¹, F − p + k_i x̃ − f̂, k x̃, ẏ₁, q̂⁺, y⁺): the law (3.8)/(4.4)
    with Ψ(x, x̂̇)v from the plant's C q̇ and spatial bias accelerations at
    q̇₊ and q̇₋ (psi_term), and the observer's first stage
    ẏ₁ = Λ⁻¹[F − p + k_i x̃ − f̂ − Ψ(x, x̂̇)x̂̇], its Ψ(x, x̂̇)x̂̇ from the terms
    at q̇̂, with its Euler tick (q̂⁺, y⁺; the inputs q̂, y when not
    `euler`)."""
    F, Gamma = observer_law_end(J, J_inv, A, Lambda, p, e, v_ref, xdot_d,
                                xddot_d, xdot_hat, x_tilde, f_hat, C_plus,
                                bias_plus, C_minus, bias_minus, psi_is_bias,
                                k_s, k_nd, k_i)
    return (F, Gamma) + observer_first_stage(
        F, J, J_inv, A, p, x_tilde, f_hat, C_hat, bias_hat, k, k_i_observer,
        q_hat, y, time_step, euler)


@kernel
def observer_first_stage(F, J, J_inv, A, p, x_tilde, f_hat, C_hat, bias_hat,
                         k, k_i_observer, q_hat, y, time_step, euler):
    """(Λ⁻¹, F − p + k_i x̃ − f̂, k x̃, ẏ₁, q̂⁺, y⁺): the observer's first
    stage ẏ₁ = Λ⁻¹[F − p + k_i x̃ − f̂ − Ψ(x, x̂̇)x̂̇] driven by the force F,
    its Ψ(x, x̂̇)x̂̇ from the plant's terms at q̇̂, with its Euler tick (q̂⁺,
    y⁺; the inputs q̂, y when not `euler`)."""
    held_force, k_x_tilde = held_terms(F, p, k_i_observer, x_tilde, f_hat, k)
    Lambda_inv = inverse_task_inertia(J, A)
    dy = observer_stage(Lambda_inv, held_force, J_inv, A, C_hat, bias_hat)
    if euler:
        q_hat, y = euler_update(q_hat, y, dy, k_x_tilde, J_inv, time_step)
    return Lambda_inv, held_force, k_x_tilde, dy, q_hat, y


@kernel
def backward_difference_tick_begin(J_spatial, A, g, p_WE, R_WE, q, q_previous,
                                   delay_line, b, a, time_step, p_WEd, R_WEd,
                                   xdot_d, gain, filtered_law):
    """The tick of a backward-difference stack up to its Ψ terms: the terms of
    (2.3), q̇_f and the delay line at t_k + T (3.64), x̂̇ = J q̇_f, q̇̂ = J⁻¹x̂̇,
    and the law's errors with the velocity Ψ(x, x̂̇) acts on:

      observer-based law (gain k_s):   e, v = ẋ_d + k_s e          (3.10)
      filtered law (gain K_f):         e, ė, r, v = x̂̇ + r    (6.1)–(6.4)

    Returns (J, J⁻¹, Λ, p, κ_F, x̂̇, q̇_f, q̇̂, delay line⁺, e, v, ė, r,
    q̇₊ = J⁻¹(x̂̇ + v), q̇₋ = J⁻¹(x̂̇ − v)); ė and r are zeros for the
    observer-based law."""
    J, J_inv, Lambda, p, bound = operational_space_terms(J_spatial, A, g)
    _, qdot_f, delay_next = backward_difference_step(q, q_previous, delay_line,
                                                     b, a, time_step)
    xdot_hat = matvec(J, qdot_f)
    if filtered_law:
        e, e_dot, r, v_ref = filtered_law_errors(p_WE, R_WE, p_WEd, R_WEd,
                                                 xdot_d, xdot_hat, gain)
    else:
        e, v_ref = observer_law_errors(p_WE, R_WE, p_WEd, R_WEd, xdot_d, gain)
        e_dot, r = np.zeros(6), np.zeros(6)
    qdot_plus, qdot_minus = psi_velocities(J_inv, xdot_hat, v_ref)
    return (J, J_inv, Lambda, p, bound, xdot_hat, qdot_f,
            matvec(J_inv, xdot_hat), delay_next, e, v_ref, e_dot, r,
            qdot_plus, qdot_minus)


@kernel
def backward_difference_tick_begin_with_terms(
        J_spatial, A, g, p_WE, R_WE, q, q_previous, delay_line, b, a,
        time_step, p_WEd, R_WEd, xdot_d, gain, filtered_law, body, topology,
        tip, body_E, kinematics):
    """backward_difference_tick_begin and its psi_velocity_terms (the last
    of its three rows unused), in one call."""
    results = backward_difference_tick_begin(
        J_spatial, A, g, p_WE, R_WE, q, q_previous, delay_line, b, a,
        time_step, p_WEd, R_WEd, xdot_d, gain, filtered_law)
    return results + (psi_velocity_terms(
        results[5], results[10], results[13], results[14], results[7], body,
        topology, tip, body_E, kinematics),)


@kernel
def observer_law_end(J, J_inv, A, Lambda, p, e, v_ref, xdot_d, xddot_d,
                     xdot_hat, x_tilde, f_hat, C_plus, bias_plus, C_minus,
                     bias_minus, psi_is_bias, k_s, k_nd, k_i):
    """(F, Γ) of the observer-based law (3.8)/(4.4) with Ψ(x, x̂̇)v by
    psi_term: a stack without the observer (x̃ = 0 for the backward
    difference)."""
    psi_v = psi_term(J_inv, A, C_plus, bias_plus, C_minus, bias_minus,
                     psi_is_bias)
    return observer_law_force(Lambda, p, J, e, v_ref, xdot_d, xddot_d,
                              xdot_hat, x_tilde, f_hat, psi_v, k_s, k_nd, k_i)


@kernel
def filtered_law_end(J, J_inv, A, Lambda, p, xddot_d, e_dot, r, f_hat, C_plus,
                     bias_plus, C_minus, bias_minus, psi_is_bias, k, K_f):
    """(F, Γ) of the filtered-velocity law (6.9) with Ψ(x, x̂̇)(x̂̇ + r) by
    psi_term."""
    psi_r = psi_term(J_inv, A, C_plus, bias_plus, C_minus, bias_minus,
                     psi_is_bias)
    return filtered_law_force(Lambda, p, J, xddot_d, e_dot, r, psi_r, f_hat, k,
                              K_f)


@kernel
def force_motion_law_end(J, J_inv, A, Lambda, p, e, v_ref, xdot_d, xddot_d,
                         xdot_hat, x_tilde, f_hat, C_plus, bias_plus, C_minus,
                         bias_minus, psi_is_bias, k_s, k_nd, k_i, R_WE, F_S,
                         R_TS, p_TS, F_d_W, mode, blend, force_integral_T,
                         sigma_F, sigma_M, force_k_p, force_k_i, damping_gain,
                         full_gravity, feedforward_sign, total_observer_force):
    """(f*_motion, F, Γ, F_observer, e_force_T, f_sensor_T, f_sensor_W) of
    the chapter 8 law: its motion part (8.12) is the observer-based law
    (observer_law_end's arguments, against the approach reference), the
    rest force_motion.force_motion_force's (R_WE and after)."""
    F_motion_star, _ = observer_law_end(
        J, J_inv, A, Lambda, p, e, v_ref, xdot_d, xddot_d, xdot_hat, x_tilde,
        f_hat, C_plus, bias_plus, C_minus, bias_minus, psi_is_bias, k_s, k_nd,
        k_i)
    return (F_motion_star,) + force_motion_force(
        F_motion_star, p, Lambda, J, R_WE, xdot_hat, F_S, R_TS, p_TS, F_d_W,
        mode, blend, force_integral_T, sigma_F, sigma_M, force_k_p, force_k_i,
        damping_gain, full_gravity, feedforward_sign, total_observer_force)


@kernel
def force_motion_observer_tick_end(
        J, J_inv, A, Lambda, p, e, v_ref, xdot_d, xddot_d, xdot_hat, x_tilde,
        f_hat, C_plus, bias_plus, C_minus, bias_minus, C_hat, bias_hat,
        psi_is_bias, k_s, k_nd, k_i, k, k_i_observer, q_hat, y, time_step,
        euler, R_WE, F_S, R_TS, p_TS, F_d_W, mode, blend, force_integral_T,
        sigma_F, sigma_M, force_k_p, force_k_i, damping_gain, full_gravity,
        feedforward_sign, total_observer_force):
    """force_motion_law_end, then observer_first_stage driven by its
    F_observer (observer_tick_end's arguments, then the force law's):
    (f*_motion, F, Γ, F_observer, e_force_T, f_sensor_T, f_sensor_W, Λ⁻¹,
    held force, k x̃, ẏ₁, q̂⁺, y⁺)."""
    law = force_motion_law_end(
        J, J_inv, A, Lambda, p, e, v_ref, xdot_d, xddot_d, xdot_hat, x_tilde,
        f_hat, C_plus, bias_plus, C_minus, bias_minus, psi_is_bias, k_s, k_nd,
        k_i, R_WE, F_S, R_TS, p_TS, F_d_W, mode, blend, force_integral_T,
        sigma_F, sigma_M, force_k_p, force_k_i, damping_gain, full_gravity,
        feedforward_sign, total_observer_force)
    return law + observer_first_stage(
        law[3], J, J_inv, A, p, x_tilde, f_hat, C_hat, bias_hat, k,
        k_i_observer, q_hat, y, time_step, euler)
