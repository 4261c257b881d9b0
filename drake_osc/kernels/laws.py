"""Kernels of the task-space control laws: the observer-based law (3.8),
(3.10)–(3.11), (4.4), (5.21) around its Ψ term, and the filtered-velocity
law (6.9)."""

from drake_osc.kernels import kernel
from drake_osc.kernels.linalg import matTvec, matvec
from drake_osc.kernels.opspace import pose_error


@kernel
def observer_law_errors(p_WE, R_WE, p_WEd, R_WEd, xdot_d, k_s):
    """(e, v) with e = x_d − x (3.1), (3.58) and v = ẋ_d + k_s e, the
    velocity Ψ(x, x̂̇) acts on in (3.11)."""
    e = pose_error(p_WE, R_WE, p_WEd, R_WEd)
    return e, xdot_d + k_s * e


@kernel
def observer_law_force(Lambda, p, J, e, v_ref, xdot_d, xddot_d, xdot_hat,
                       x_tilde, f_hat, psi_v, k_s, k_nd, k_i):
    """(F, Γ) of the observer-based law, psi_v = Ψ(x, x̂̇)(ẋ_d + k_s e):

        η_p = ẋ_d + k_s e − x̂̇                                        (3.10)
        w_e = Λ[ẍ_d + k_s(ẋ_d − x̂̇)] + Ψ(x, x̂̇)(ẋ_d + k_s e) + p + f̂  (3.11)
        F = (k_s + k_nd) η_p + w_e − k_i x̃,   Γ = Jᵀ F          (3.8)/(4.4)"""
    eta_p = v_ref - xdot_hat
    w_e = matvec(Lambda, xddot_d + k_s * (xdot_d - xdot_hat)) + psi_v + p + f_hat
    F = (k_s + k_nd) * eta_p + w_e - k_i * x_tilde
    return F, matTvec(J, F)


@kernel
def filtered_law_errors(p_WE, R_WE, p_WEd, R_WEd, xdot_d, xdot_filtered, K_f):
    """(e, ė, r, x̂̇ + r) of the filtered-velocity law: e = x_d − x (6.1),
    ė = ẋ_d − x̂̇ (6.3), r = ė + K_f e (6.4); Ψ(x, x̂̇) acts on x̂̇ + r in (6.9)."""
    e = pose_error(p_WE, R_WE, p_WEd, R_WEd)
    e_dot = xdot_d - xdot_filtered
    r = e_dot + K_f * e
    return e, e_dot, r, xdot_filtered + r


@kernel
def filtered_law_force(Lambda, p, J, xddot_d, e_dot, r, psi_r, f_hat, k, K_f):
    """(F, Γ) of (6.9), psi_r = Ψ(x, x̂̇)(x̂̇ + r):

        F = Λ[ẍ_d + K_f ė] + kΛr + Ψ(x, x̂̇)(x̂̇ + r) + p + f̂_f,   Γ = Jᵀ F"""
    F = matvec(Lambda, xddot_d + K_f * e_dot + k * r) + psi_r + p + f_hat
    return F, matTvec(J, F)
