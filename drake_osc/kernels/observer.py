"""Kernels of the velocity observer (3.3)–(3.4), (3.45), (3.49): its estimate
and the arithmetic of one Euler or RK4 tick between the plant's Ψ terms
(systems.velocity_estimators.observer_step strings them together), and the
RK4 tick's three later stages in one call on the compiled model's terms
(rk4_stages_with_terms)."""

from drake_osc.kernels import kernel
from drake_osc.kernels.linalg import matvec
from drake_osc.kernels.opspace import spatial_task_bias
from drake_osc.kernels.serial_chain import chain_velocity_terms


@kernel
def linearized_estimate(J, J_inv, q, q_hat, y, k):
    """(x̂̇, x̃, q̇̂) of one tick: x̃ = J(q)(q − q̂) (3.49),
    x̂̇ = y + k x̃ (3.3), q̇̂ = J⁻¹(q) x̂̇ (3.45)."""
    x_tilde = matvec(J, q - q_hat)
    xdot_hat = y + k * x_tilde
    return xdot_hat, x_tilde, matvec(J_inv, xdot_hat)


@kernel
def held_terms(F, p, k_i, x_tilde, f_hat, k):
    """What (3.4) holds over the tick, F − p + k_i x̃ − f̂, and k x̃, the part
    of x̂̇ = y + k x̃ that does not move within it."""
    return F - p + k_i * x_tilde - f_hat, k * x_tilde


@kernel
def rate(Lambda_inv, held_force, bias):
    """ẏ = Λ⁻¹[held_force − Ψ(x, x̂̇)x̂̇] (3.4)/(4.2)/(5.2); bias = Ψ(x, x̂̇)x̂̇."""
    return matvec(Lambda_inv, held_force - bias)


@kernel
def euler_update(q_hat, y, dy, k_x_tilde, J_inv, time_step):
    """(q̂ + T J⁻¹(y + k x̃), y + T ẏ): the Euler tick."""
    return (q_hat + time_step * matvec(J_inv, y + k_x_tilde),
            y + time_step * dy)


@kernel
def rk4_update(q_hat, y, y2, y3, y4, dy1, dy2, dy3, dy4, k_x_tilde, J_inv,
               time_step):
    """The classical RK4 tick of ẏ in y with stages y, y2, y3, y4 and their
    rates; q̂ accumulates the stages' q̂̇ = J⁻¹(y_s + k x̃), which is affine
    in y_s, so one J⁻¹ product serves the four."""
    xdot_hat_mean = (y + 2.0 * y2 + 2.0 * y3 + y4) / 6.0 + k_x_tilde
    return (q_hat + time_step * matvec(J_inv, xdot_hat_mean),
            y + time_step / 6.0 * (dy1 + 2.0 * dy2 + 2.0 * dy3 + dy4))


@kernel
def observer_stage(Lambda_inv, held_force, J_inv, A, C_qdot, bias_spatial):
    """ẏ of one RK4 stage, from the plant's C q̇ and spatial bias
    acceleration at that stage's q̇̂ (rate, spatial_task_bias)."""
    return rate(Lambda_inv, held_force,
                spatial_task_bias(J_inv, A, C_qdot, bias_spatial))


@kernel
def stage_velocity(y, h, dy, k_x_tilde, J_inv):
    """(y_s = y + h ẏ, q̇̂_s = J⁻¹(y_s + k x̃)): the next RK4 stage."""
    y_stage = y + h * dy
    return y_stage, matvec(J_inv, y_stage + k_x_tilde)


@kernel
def rk4_stages_with_terms(q_hat, y, dy1, held_force, k_x_tilde, Lambda_inv,
                          J_inv, A, time_step, body, topology, tip, body_E,
                          kinematics):
    """(q̂, y) at t_k + T by the RK4 tick from its first stage's rate ẏ₁:
    the stages y + (T/2) ẏ₁, y + (T/2) ẏ₂, y + T ẏ₃ (stage_velocity), each
    rate from the compiled model's C q̇ and J̇q̇ at the stage's q̇̂
    (chain_velocity_terms, its kinematics at q_k; observer_stage), then
    rk4_update: systems.velocity_estimators.rk4_observer_step in one call."""
    nv = J_inv.shape[0]
    y2, qdot2 = stage_velocity(y, 0.5 * time_step, dy1, k_x_tilde, J_inv)
    terms = chain_velocity_terms(qdot2, body, topology, tip, body_E, kinematics)
    dy2 = observer_stage(Lambda_inv, held_force, J_inv, A, terms[:nv],
                         terms[nv:])
    y3, qdot3 = stage_velocity(y, 0.5 * time_step, dy2, k_x_tilde, J_inv)
    terms = chain_velocity_terms(qdot3, body, topology, tip, body_E, kinematics)
    dy3 = observer_stage(Lambda_inv, held_force, J_inv, A, terms[:nv],
                         terms[nv:])
    y4, qdot4 = stage_velocity(y, time_step, dy3, k_x_tilde, J_inv)
    terms = chain_velocity_terms(qdot4, body, topology, tip, body_E, kinematics)
    dy4 = observer_stage(Lambda_inv, held_force, J_inv, A, terms[:nv],
                         terms[nv:])
    return rk4_update(q_hat, y, y2, y3, y4, dy1, dy2, dy3, dy4, k_x_tilde,
                      J_inv, time_step)
