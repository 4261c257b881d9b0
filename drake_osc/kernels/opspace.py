"""Kernels of the operational-space model (2.3) and the pose error (3.1),
(3.58): what math.opspace computes between its plant calls."""

import numpy as np

from drake_osc.kernels import kernel
from drake_osc.kernels.linalg import (cholesky_solve, inverse, matmul, matTvec,
                                      matvec)


@kernel
def operational_space_terms(J_spatial, A, g):
    """(J, J⁻¹, Λ, p, κ_F) of (2.3) from the plant's terms at one q:

        J = [J_v; J_ω]     (J_spatial is Drake's [J_ω; J_v], rows swapped)
        Λ = J⁻ᵀ A J⁻¹      (made exactly symmetric: (Λ + Λᵀ)/2)
        p = J⁻ᵀ g
        κ_F = ‖J‖_F ‖J⁻¹‖_F ≥ κ₂(J), the condition bound that spares an SVD

    A: the mass matrix M(q); g: the gravity torques. Raises numpy's
    LinAlgError when J is singular (linalg.inverse)."""
    J = np.concatenate((J_spatial[3:], J_spatial[:3]))
    J_inv = inverse(J)
    Lambda = matmul(J_inv.T, matmul(A, J_inv))
    Lambda = 0.5 * (Lambda + Lambda.T)
    p = matTvec(J_inv, g)
    bound = np.sqrt(np.sum(J * J) * np.sum(J_inv * J_inv))
    return J, J_inv, Lambda, p, bound


@kernel
def inverse_task_inertia(J, A):
    """Λ⁻¹ = J A⁻¹ Jᵀ (2.3), by one Cholesky solve with A (Λ is not
    inverted)."""
    return matmul(J, cholesky_solve(A, J.T))


@kernel
def task_bias(J_inv, A, C_qdot, Jdot_qdot):
    """Ψ(x, ẋ)ẋ = J⁻ᵀ[C(q, q̇)q̇ − A J⁻¹ J̇q̇] (2.3), (B.6), from the plant's
    C(q, q̇)q̇ and J̇q̇ ([linear; angular]) at q̇ = J⁻¹ẋ. [N, N m]"""
    return matTvec(J_inv, C_qdot - matvec(A, matvec(J_inv, Jdot_qdot)))


@kernel
def linear_first(spatial):
    """Drake's [ω; v] rows as [v; ω] (translation first)."""
    return np.concatenate((spatial[3:], spatial[:3]))


@kernel
def spatial_task_bias(J_inv, A, C_qdot, bias_spatial):
    """task_bias with J̇q̇ as Drake gives it: the spatial bias acceleration
    of E in W, [ω̇; v̇] rows."""
    return task_bias(J_inv, A, C_qdot, linear_first(bias_spatial))


@kernel
def psi_velocities(J_inv, a, b):
    """(J⁻¹(a + b), J⁻¹(a − b)): the joint velocities of the polarization
    Ψ(x, a)b = [bias(a + b) − bias(a − b)]/4 (A.3)."""
    return matvec(J_inv, a + b), matvec(J_inv, a - b)


@kernel
def psi_term(J_inv, A, C_plus, bias_plus, C_minus, bias_minus, psi_is_bias):
    """Ψ(x, a)b = [bias(a + b) − bias(a − b)]/4 (A.3) from the plant's C q̇
    and spatial bias accelerations at J⁻¹(a ± b); bias(a) itself, from the
    `plus` terms at J⁻¹a, when a = b (psi_is_bias), as
    OperationalSpaceState.psi_times."""
    if psi_is_bias:
        return spatial_task_bias(J_inv, A, C_plus, bias_plus)
    return 0.25 * (spatial_task_bias(J_inv, A, C_plus, bias_plus)
                   - spatial_task_bias(J_inv, A, C_minus, bias_minus))


@kernel
def orientation_error(R_WE, R_WEd):
    """e_ori = vee(R_d Rᵀ − R R_dᵀ) / 2 = ½ Σᵢ rᵢ × r_d,i (3.58) [rad]
    (math.opspace.orientation_error: the convention and why ½ once)."""
    M = matmul(R_WEd, R_WE.T)
    return 0.5 * np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0],
                           M[1, 0] - M[0, 1]])


@kernel
def pose_error(p_WE, R_WE, p_WEd, R_WEd):
    """e = x_d − x = [p_WEd − p_WE; e_ori(R_WE, R_WEd)] (3.1), (3.58)."""
    return np.concatenate((p_WEd - p_WE, orientation_error(R_WE, R_WEd)))
