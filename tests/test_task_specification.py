"""Ω and Ω̄ of the parallel force/motion controller (2.21), (8.6), (8.9)."""

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix

from drake_osc.station.builder import DEFAULT_INITIAL_Q
from drake_osc.math.task_specification import (
    check_sigmas,
    force_selection,
    force_selection_world,
    motion_selection,
    rotate_wrench,
    selection_matrices,
    shift_wrench,
)

R_DOWN = np.diag([-1.0, 1.0, -1.0])  # the tool pointing straight down
R_TILTED = RotationMatrix(RollPitchYaw(0.3, -0.5, 1.1)).matrix()
BINARY = [([1, 1, 0], [1, 1, 1]), ([0, 1, 0], [1, 0, 1]), ([1, 1, 1], [1, 1, 1]),
          ([0, 0, 0], [0, 0, 0])]


@pytest.mark.parametrize("R", [np.eye(3), R_DOWN, R_TILTED])
@pytest.mark.parametrize("sigma_F, sigma_M", BINARY)
def test_binary_sigmas_give_complementary_orthogonal_projectors(sigma_F, sigma_M,
                                                                 R):
    Omega, _, Omega_bar_W = selection_matrices(sigma_F, sigma_M, R)
    np.testing.assert_allclose(Omega + Omega_bar_W, np.eye(6), atol=1e-15)
    for P in (Omega, Omega_bar_W):
        np.testing.assert_allclose(P, P.T, atol=1e-15)
        np.testing.assert_allclose(P @ P, P, atol=1e-14)
    np.testing.assert_allclose(Omega @ Omega_bar_W, np.zeros((6, 6)), atol=1e-14)
    assert np.trace(Omega) == pytest.approx(sum(sigma_F) + sum(sigma_M))


@pytest.mark.parametrize("R", [R_DOWN, R_TILTED])
def test_parallel_sigmas_sum_to_identity_but_are_not_projectors(R):
    """σ_FZ = 0.1 (8.43): both subspaces act along the tool's Z."""
    Omega, _, Omega_bar_W = selection_matrices([1, 1, 0.1], [1, 1, 1], R)
    np.testing.assert_allclose(Omega + Omega_bar_W, np.eye(6), atol=1e-15)
    np.testing.assert_allclose(Omega, Omega.T, atol=1e-15)
    z_T = R[:, 2]
    np.testing.assert_allclose(Omega[:3, :3] @ z_T, 0.1 * z_T, atol=1e-15)
    np.testing.assert_allclose(Omega_bar_W[:3, :3] @ z_T, 0.9 * z_T, atol=1e-15)
    assert not np.allclose(Omega @ Omega, Omega)


def test_tool_pointing_down_selects_world_z():
    """At DEFAULT_INITIAL_Q the tool points down: R_WT = diag(−1, 1, −1), so
    the tool's Z is world −Z and Ω = diag(1, 1, 0.1, 1, 1, 1) in W."""
    Omega, Omega_bar, Omega_bar_W = selection_matrices([1, 1, 0.1], [1, 1, 1],
                                                       R_DOWN)
    np.testing.assert_allclose(Omega, np.diag([1, 1, 0.1, 1, 1, 1]), atol=1e-15)
    np.testing.assert_allclose(Omega_bar_W, np.diag([0, 0, 0.9, 0, 0, 0]),
                               atol=1e-15)
    # (8.9) takes T-frame input: +1 N along the tool's Z (pointing down) is
    # −0.9 N along world Z after selection.
    f_T = np.array([0.3, -0.2, 1.0, 0.1, 0.2, 0.3])
    np.testing.assert_allclose(Omega_bar @ f_T, [0, 0, -0.9, 0, 0, 0], atol=1e-15)
    assert DEFAULT_INITIAL_Q[4] == pytest.approx(-np.pi / 4)  # the pose R_DOWN is


@pytest.mark.parametrize("R", [np.eye(3), R_DOWN, R_TILTED])
def test_8_9_is_the_world_complement_applied_to_tool_frame_vectors(R):
    sigma_F, sigma_M = [0.2, 1, 0.1], [1, 0.5, 1]
    Omega_bar = force_selection(sigma_F, sigma_M, R)
    Omega_bar_W = force_selection_world(sigma_F, sigma_M, R)
    R6 = np.kron(np.eye(2), R)
    np.testing.assert_allclose(Omega_bar, Omega_bar_W @ R6, atol=1e-15)
    np.testing.assert_allclose(motion_selection(sigma_F, sigma_M, R)
                               + Omega_bar_W, np.eye(6), atol=1e-15)
    # Ω's eigenvalues are the σ, its eigenvectors the columns of R_WT.
    Omega = motion_selection(sigma_F, sigma_M, R)
    for i in range(3):
        np.testing.assert_allclose(Omega[:3, :3] @ R[:, i], sigma_F[i] * R[:, i],
                                   atol=1e-15)
        np.testing.assert_allclose(Omega[3:, 3:] @ R[:, i], sigma_M[i] * R[:, i],
                                   atol=1e-15)


ALLOWED_SIGMA = r"allowed 3 finite values, each >= 0 and <= 1"


@pytest.mark.parametrize("sigma_F, sigma_M, match", [
    ([1, 1], [1, 1, 1], r"^sigma_F = \[1, 1\] has 2 values: "),
    ([1, 1, 1.5], [1, 1, 1], r"^sigma_F\[2\] = 1.5 \(in \[1, 1, 1.5\]\): "),
    ([1, 1, 1], [1, -0.1, 1], r"^sigma_M\[1\] = -0.1 \(in \[1, -0.1, 1\]\): "),
    ([1, 1, np.nan], [1, 1, 1], r"^sigma_F\[2\] = nan \(in \[1, 1, nan\]\): ")])
def test_bad_sigmas_are_named(sigma_F, sigma_M, match):
    for check in (lambda: motion_selection(sigma_F, sigma_M, np.eye(3)),
                  lambda: force_selection(sigma_F, sigma_M, np.eye(3)),
                  lambda: check_sigmas(sigma_F, sigma_M)):
        with pytest.raises(ValueError, match=match + ALLOWED_SIGMA):
            check()


def test_check_sigmas_returns_arrays_and_prefixes_the_field():
    sigma_F, sigma_M = check_sigmas([1, 1, 0.1], (1, 0, 1))
    assert sigma_F.dtype == float and sigma_M.dtype == float
    np.testing.assert_array_equal(sigma_F, [1.0, 1.0, 0.1])
    np.testing.assert_array_equal(sigma_M, [1.0, 0.0, 1.0])
    with pytest.raises(ValueError, match=r"^controller\.sigma_F\[2\] = 2 .*"
                                         + ALLOWED_SIGMA):
        check_sigmas([1, 1, 2], [1, 1, 1], prefix="controller")
    with pytest.raises(ValueError, match=r"^Owner\.sigma_M = .* has 4 values"):
        check_sigmas([1, 1, 1], [1, 1, 1, 1], prefix="Owner")


def test_wrench_rotation_and_moment_shift():
    f, tau = np.array([2.0, -1.0, 3.0]), np.array([0.1, 0.2, -0.3])
    np.testing.assert_allclose(rotate_wrench(R_TILTED, np.r_[f, tau]),
                               np.r_[R_TILTED @ f, R_TILTED @ tau])
    # A force f through point A: moment about O is p_OA × f; about B it is
    # p_BA × f = p_OA × f − p_OB × f.
    p_OA, p_OB = np.array([0.1, 0.0, 0.12]), np.array([0.0, 0.05, 0.12])
    shifted = shift_wrench(np.r_[f, np.cross(p_OA, f)], p_OB)
    np.testing.assert_allclose(shifted, np.r_[f, np.cross(p_OA - p_OB, f)],
                               atol=1e-15)
