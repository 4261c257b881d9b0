"""Task specification of the parallel force/motion controller: Ω and Ω̄.

Math only (no LeafSystems); equation numbers are those of Xia (2007).

Frames (Fig. 2.2): W (the thesis' {O}) is the world frame; {P} is parallel to W
at the operational point, so a vector's P and W coordinates are the same; the
tool frame T is attached to the end-effector. In drake_osc T is the operational
frame E (the tool tip), so R_WT = R_WE of the OperationalSpaceState: the
thesis' ᵀR_P = R_TW = R_WTᵀ, and ᵀR_Pᵀ = R_WT.

    Σ_F = diag(σ_FX, σ_FY, σ_FZ),  Σ_M = diag(σ_MX, σ_MY, σ_MZ)   (8.7), (8.8)
    Σ̄ = I − Σ                                       (the complements, Sec. 8.2)

    Ω = [R_WT Σ_F R_TW, 0; 0, R_WT Σ_M R_TW]                    (2.21), (8.6)
    Ω̄ = [R_WT Σ̄_F, 0; 0, R_WT Σ̄_M]                              (8.9)

σ = 1 is pure motion control along that axis of T, σ = 0 pure force control;
values in [0, 1] are the thesis' parallel scheme (Sec. 8.2: e.g. σ_FZ = 0.1,
(8.43)), a weak motion control kept along the force-controlled axis.

Ω acts on W-frame vectors (f*_motion) and returns W-frame vectors. Ω̄ of (8.9)
acts on T-frame vectors (the thesis' desired force and sensor readings are in
T) and returns W-frame vectors. The same operator on W-frame input is
Ω̄_W = Ω̄ blockdiag(R_TW, R_TW) = [R_WT Σ̄_F R_TW, 0; 0, R_WT Σ̄_M R_TW], the
complement of (2.21): Ω + Ω̄_W = I for any σ, both are symmetric, and for binary
σ they are complementary orthogonal projectors.
"""

import numpy as np

from drake_osc.common import validation
from drake_osc.math.vectors import cross3


def _rotation(R_WT):
    R = np.asarray(R_WT.matrix() if hasattr(R_WT, "matrix") else R_WT,
                   dtype=float)
    if R.shape != (3, 3):
        raise ValueError(f"R_WT must be a 3x3 rotation matrix, got shape "
                         f"{R.shape}")
    return R


def _block_diagonal(A, B):
    out = np.zeros((6, 6))
    out[:3, :3] = A
    out[3:, 3:] = B
    return out


def _is_sigma_vector(values):
    return (type(values) is np.ndarray and values.shape == (3,)
            and values.dtype == np.float64
            and 0.0 <= values.min() and values.max() <= 1.0)  # NaN: False


def check_sigmas(sigma_F, sigma_M, *, prefix=None):
    """(σ_F, σ_M) as float arrays, 3 values [x y z] of the tool frame T, each
    in [0, 1] (1 = motion control, 0 = force control); ValueError naming the
    field ("{prefix}.sigma_F") otherwise."""
    if all(_is_sigma_vector(values) for values in (sigma_F, sigma_M)):
        return sigma_F, sigma_M  # already checked (the 1 ms loop's case)
    head = f"{prefix}." if prefix else ""
    return tuple(validation.real_vector(f"{head}{name}", values, 3, at_least=0.0,
                                        at_most=1.0)
                 for name, values in (("sigma_F", sigma_F), ("sigma_M", sigma_M)))


def motion_selection(sigma_F, sigma_M, R_WT):
    """Ω = blockdiag(R_WT Σ_F R_TW, R_WT Σ_M R_TW) (2.21)/(8.6), W → W."""
    # R diag(σ) = R * σ (column scaling), the same numbers without np.diag.
    return motion_and_force_selection(sigma_F, sigma_M, R_WT)[0]


def force_selection(sigma_F, sigma_M, R_WT):
    """Ω̄ = blockdiag(R_WT Σ̄_F, R_WT Σ̄_M) (8.9): takes a T-frame wrench (the
    thesis' f*_force and f_sensor) to the W frame, keeping its force-controlled
    part."""
    return motion_and_force_selection(sigma_F, sigma_M, R_WT)[1]


def force_selection_world(sigma_F, sigma_M, R_WT):
    """Ω̄_W = Ω̄ blockdiag(R_TW, R_TW) = I − Ω: (8.9) for W-frame input."""
    sigma_F, sigma_M = check_sigmas(sigma_F, sigma_M)
    R = _rotation(R_WT)
    return _block_diagonal((R * (1.0 - sigma_F)) @ R.T,
                           (R * (1.0 - sigma_M)) @ R.T)


def motion_and_force_selection(sigma_F, sigma_M, R_WT):
    """(Ω, Ω̄) of (8.6), (8.9) at R_WT: motion_selection and force_selection
    with one check of the arguments (the force/motion law's per-tick call)."""
    sigma_F, sigma_M = check_sigmas(sigma_F, sigma_M)
    R = _rotation(R_WT)
    return (_block_diagonal((R * sigma_F) @ R.T, (R * sigma_M) @ R.T),
            _block_diagonal(R * (1.0 - sigma_F), R * (1.0 - sigma_M)))


def selection_matrices(sigma_F, sigma_M, R_WT):
    """(Ω, Ω̄, Ω̄_W) of (8.6), (8.9) at the tool orientation R_WT."""
    return (motion_selection(sigma_F, sigma_M, R_WT),
            force_selection(sigma_F, sigma_M, R_WT),
            force_selection_world(sigma_F, sigma_M, R_WT))


def rotate_wrench(R_AB, wrench_B):
    """[R_AB f; R_AB τ]: a 6-vector [force; moment] re-expressed from B to A."""
    R = _rotation(R_AB)
    w = np.asarray(wrench_B, dtype=float)
    return (w.reshape(2, 3) @ R.T).ravel()


def shift_wrench(wrench, p_from_to):
    """The same wrench [f; τ] with its moment taken about another point.

    τ_new = τ − p × f with p the position of the new point relative to the old
    one (both expressed in the wrench's frame).
    """
    w = np.asarray(wrench, dtype=float)
    return np.concatenate([w[:3], w[3:] - cross3(p_from_to, w[:3])])
