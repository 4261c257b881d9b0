"""The rigid-body terms of an arm of revolute joints, compiled: what
OperationalSpaceModel otherwise asks Drake's MultibodyPlant for each tick.

    X_WB = X_WP X_PF R(â_F, q_j) X_MB               (forward kinematics)
    J_P = [â_j ; â_j × (p_P − o_j)]_j               (the joints under P)
    M(q) = Σ_B m_B J_cBᵀ J_cB + J_ωBᵀ I_B J_ωB + diag(reflected rotor inertia)
    g(q) = −Σ_B m_B J_cBᵀ g_W                       (−Drake's gravity forces)
    C(q, q̇)q̇ = Σ_B J_cBᵀ m_B a_cB + J_ωBᵀ (I_B α_B + ω_B × I_B ω_B)
    J̇q̇ of E = [α_E ; a_E]                          (all at q̈ = 0)

with ω, α, a the body velocities and their q̈ = 0 accelerations, carried out
from the world along the tree (Newton–Euler), everything expressed in W. A
body's inboard joint is a revolute (axis â_F in its frame F on the parent,
X_FM = R(â_F, q)) or a weld (X_FM fixed, folded into X_PF at extraction:
math.serial_chain). The arrays are those of math.serial_chain.SerialChain;
tests/test_serial_chain.py compares every term with Drake's to 1e-12 on
the PUMA 560, the UR5e and a bring-your-own arm.

Why: in the 1 ms loop each of Drake's calls costs 10–20 µs of Python and
cold caches (benchmarks/tick_anatomy.py); these kernels make the four
calls of plant_terms one call, and the two of velocity_terms one.
"""

import numpy as np

from drake_osc.kernels import kernel

# Inside the kernels a 3-vector is a tuple (no allocation per operation) and
# a 3×3 matrix is 9 entries, row-major, from an offset in a 1-D row (a view
# of a 3×3 costs some 70 ns in numba; an index, one).


@kernel
def _row(array, i):
    return (array[i, 0], array[i, 1], array[i, 2])


@kernel
def _vector(row, at):
    return (row[at], row[at + 1], row[at + 2])


@kernel
def _store(row, at, a):
    row[at], row[at + 1], row[at + 2] = a[0], a[1], a[2]


@kernel
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0])


@kernel
def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@kernel
def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@kernel
def _scale(s, a):
    return (s * a[0], s * a[1], s * a[2])


@kernel
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@kernel
def _rotate(R, at, a):
    """R a, R the 3×3 at R[at:at + 9]."""
    return (R[at] * a[0] + R[at + 1] * a[1] + R[at + 2] * a[2],
            R[at + 3] * a[0] + R[at + 4] * a[1] + R[at + 5] * a[2],
            R[at + 6] * a[0] + R[at + 7] * a[1] + R[at + 8] * a[2])


@kernel
def _compose(out, out_at, A, A_at, B, B_at):
    """out = A B, 3×3 each at its offset."""
    for r in range(3):
        a0, a1, a2 = A[A_at + 3 * r], A[A_at + 3 * r + 1], A[A_at + 3 * r + 2]
        for c in range(3):
            out[out_at + 3 * r + c] = (a0 * B[B_at + c] + a1 * B[B_at + 3 + c]
                                       + a2 * B[B_at + 6 + c])


@kernel
def _rotation_about(axis, angle, out):
    """out[:9] = R(â, θ) = cos θ I + sin θ [â]× + (1 − cos θ) â âᵀ (â a unit
    3-tuple)."""
    c, s = np.cos(angle), np.sin(angle)
    x, y, z = axis
    t = 1.0 - c
    out[0], out[1], out[2] = c + t * x * x, t * x * y - s * z, t * x * z + s * y
    out[3], out[4], out[5] = t * x * y + s * z, c + t * y * y, t * y * z - s * x
    out[6], out[7], out[8] = t * x * z - s * y, t * y * z + s * x, c + t * z * z


@kernel
def _world_inertia(R, R_at, I_B, I_at, out):
    """out[:9] = R I_B Rᵀ."""
    for r in range(3):
        for c in range(3):
            s = 0.0
            for a in range(3):
                Ra = R[R_at + 3 * r + a]
                for b in range(3):
                    s += Ra * I_B[I_at + 3 * a + b] * R[R_at + 3 * c + b]
            out[3 * r + c] = s


# Column offsets of the packed arrays (math.serial_chain.SerialChain packs
# them): one array per kind, so that a call passes six arguments, not
# seventeen (numba's dispatch costs about 0.2 µs an argument).
# body (n, BODY_WIDTH), per body B and its inboard joint (frames F on the
# parent P, M on B): X_PF (a weld's X_FM folded in), the unit axis â_F (0
# for a weld), X_MB, the mass, p_BoBcm_B and the inertia about Bcm.
R_PF, P_PF, AXIS_F, R_MB, P_MB, MASS, COM_B, I_CM_B = 0, 9, 12, 15, 24, 27, 28, 31
BODY_WIDTH = 40
# topology (n, SUPPORTS + nv) int: the parent (−1: W), the joint's velocity
# (−1: a weld), and supports[k] (joint k moves B).
PARENT, DOF, SUPPORTS = 0, 1, 2
# tip (REFLECTED + nv): X_BE of E in its body, g_W, the reflected rotor
# inertia of each joint.
R_BE, P_BE, GRAVITY_W, REFLECTED = 0, 9, 12, 15
# kinematics (n, KINEMATICS_WIDTH), written by chain_kinematics: R_WB, p_WB,
# the joint's axis â_W (0 for a weld) and origin o_W.
R_WB, P_WB, AXIS_W, ORIGIN_W = 0, 9, 12, 15
KINEMATICS_WIDTH = 18


@kernel
def chain_kinematics(q, body, topology, kinematics):
    """Writes every body's R_WB, p_WB, â_W, o_W at q into `kinematics` (and
    returns it): its pose in W, and its inboard joint's axis and origin in
    W. Bodies are in topological order (a parent before its children).

        X_WB = X_WP X_PF X_FM(q) X_MB,   X_FM = R(â_F, q_J) (weld: I)"""
    R_WF = np.empty(9)
    R_WM = np.empty(9)
    R_FM = np.empty(9)
    for i in range(body.shape[0]):
        b, x = body[i], kinematics[i]
        P = topology[i, PARENT]
        if P < 0:
            R_WF[:] = b[R_PF:R_PF + 9]
            p_WF = _vector(b, P_PF)
        else:
            xp = kinematics[P]
            _compose(R_WF, 0, xp, R_WB, b, R_PF)
            p_WF = _add(_vector(xp, P_WB), _rotate(xp, R_WB, _vector(b, P_PF)))
        if topology[i, DOF] >= 0:
            axis = _vector(b, AXIS_F)
            _rotation_about(axis, q[topology[i, DOF]], R_FM)
            _compose(R_WM, 0, R_WF, 0, R_FM, 0)
            _store(x, AXIS_W, _rotate(R_WF, 0, axis))
        else:
            R_WM[:] = R_WF
            _store(x, AXIS_W, (0.0, 0.0, 0.0))
        _compose(x, R_WB, R_WM, 0, b, R_MB)
        _store(x, P_WB, _add(p_WF, _rotate(R_WM, 0, _vector(b, P_MB))))
        _store(x, ORIGIN_W, p_WF)
    return kinematics


@kernel
def _joint_bodies(topology, nv):
    """The body whose inboard joint has velocity k, for every k."""
    joint_body = np.zeros(nv, dtype=np.int64)
    for i in range(topology.shape[0]):
        if topology[i, DOF] >= 0:
            joint_body[topology[i, DOF]] = i
    return joint_body


@kernel
def chain_plant_terms(q, body, topology, tip, body_E, kinematics):
    """[p_WE (3), R_WE (9, row-major), J_spatial (6 nv), M (nv²), g (nv)] at
    q, one array: E's pose, Drake's [J_ω; J_v] of E at Eo, the mass matrix
    with the reflected rotor inertia R and g = −(gravity generalized
    forces); `kinematics` is written at q (chain_kinematics), for
    chain_velocity_terms.

        J_P = [â_j ; â_j × (p_P − o_j)]_j,  M = Σ_B m_B J_cBᵀ J_cB + J_ωBᵀ I_B J_ωB + R
        g = −Σ_B m_B J_cBᵀ g_W"""
    chain_kinematics(q, body, topology, kinematics)
    n, nv = body.shape[0], topology.shape[1] - SUPPORTS
    joint_body = _joint_bodies(topology, nv)
    out = np.zeros(12 + 7 * nv + nv * nv)
    J_at, M_at = 12, 12 + 6 * nv
    g_at = M_at + nv * nv
    Jv = np.zeros((nv, 3))  # rows: the columns of J_v, J_ω of a body
    Jw = np.zeros((nv, 3))
    I_W = np.empty(9)
    weight = _vector(tip, GRAVITY_W)
    for i in range(n):
        b, x = body[i], kinematics[i]
        m = b[MASS]
        if m == 0.0:
            continue
        c = _add(_vector(x, P_WB), _rotate(x, R_WB, _vector(b, COM_B)))
        _world_inertia(x, R_WB, b, I_CM_B, I_W)
        for k in range(nv):
            if topology[i, SUPPORTS + k]:
                xj = kinematics[joint_body[k]]
                axis = _vector(xj, AXIS_W)
                _store(Jw[k], 0, axis)
                _store(Jv[k], 0, _cross(axis, _sub(c, _vector(xj, ORIGIN_W))))
        for k in range(nv):
            if not topology[i, SUPPORTS + k]:
                continue
            Jv_k = _row(Jv, k)
            IJw_k = _rotate(I_W, 0, _row(Jw, k))
            out[g_at + k] -= m * _dot(Jv_k, weight)
            for l in range(k, nv):
                if topology[i, SUPPORTS + l]:
                    out[M_at + nv * k + l] += (m * _dot(Jv_k, _row(Jv, l))
                                               + _dot(IJw_k, _row(Jw, l)))
    for k in range(nv):
        out[M_at + nv * k + k] += tip[REFLECTED + k]
        for l in range(k):
            out[M_at + nv * k + l] = out[M_at + nv * l + k]
    x = kinematics[body_E]
    _compose(out, 3, x, R_WB, tip, R_BE)
    p = _add(_vector(x, P_WB), _rotate(x, R_WB, _vector(tip, P_BE)))
    _store(out, 0, p)
    for k in range(nv):
        if topology[body_E, SUPPORTS + k]:
            xj = kinematics[joint_body[k]]
            axis = _vector(xj, AXIS_W)
            v = _cross(axis, _sub(p, _vector(xj, ORIGIN_W)))
            for r in range(3):
                out[J_at + nv * r + k] = axis[r]
                out[J_at + nv * (3 + r) + k] = v[r]
    return out


@kernel
def chain_velocity_terms(qdot, body, topology, tip, body_E, kinematics):
    """[C(q, q̇)q̇ (nv), α_E, a_E] at the kinematics of chain_plant_terms, one
    array (_velocity_terms_into)."""
    out = np.zeros(topology.shape[1] - SUPPORTS + 6)
    _velocity_terms_into(out, qdot, body, topology, tip, body_E, kinematics)
    return out


@kernel
def chain_velocity_terms_at(qdots, body, topology, tip, body_E, kinematics):
    """chain_velocity_terms at each row of qdots (k × nv), one call: row i
    of the (k × (nv + 6)) result is chain_velocity_terms(qdots[i]), to the
    bit."""
    out = np.zeros((qdots.shape[0], topology.shape[1] - SUPPORTS + 6))
    for i in range(qdots.shape[0]):
        _velocity_terms_into(out[i], qdots[i], body, topology, tip, body_E,
                             kinematics)
    return out


@kernel
def _velocity_terms_into(out, qdot, body, topology, tip, body_E, kinematics):
    """out = [C(q, q̇)q̇ (nv), α_E, a_E] at the kinematics of chain_plant_terms:
    the generalized forces that the velocities alone ask for (Drake's
    bias term) and E's spatial acceleration at q̈ = 0 (Drake's bias spatial
    acceleration, rotational rows first). Outward, with q̈ = 0:

        ω_B = ω_P + â q̇_J,   α_B = α_P + ω_P × â q̇_J
        a_Q = a_O + α_B × r_OQ + ω_B × (ω_B × r_OQ)   (Q, O points of B)
        C q̇ = Σ_B J_cBᵀ m_B a_cB + J_ωBᵀ (I_B α_B + ω_B × I_B ω_B)"""
    n, nv = body.shape[0], topology.shape[1] - SUPPORTS
    joint_body = _joint_bodies(topology, nv)
    w = np.zeros((n, 3))
    alpha = np.zeros((n, 3))
    a_B = np.zeros((n, 3))
    I_W = np.empty(9)
    zero = (0.0, 0.0, 0.0)
    for i in range(n):
        b, x = body[i], kinematics[i]
        P = topology[i, PARENT]
        if P < 0:
            w_P, alpha_P, a_P, p_P = zero, zero, zero, zero
        else:
            w_P, alpha_P = _row(w, P), _row(alpha, P)
            a_P, p_P = _row(a_B, P), _vector(kinematics[P], P_WB)
        o = _vector(x, ORIGIN_W)
        r = _sub(o, p_P)
        a_o = _add(_add(a_P, _cross(alpha_P, r)), _cross(w_P, _cross(w_P, r)))
        if topology[i, DOF] >= 0:
            h = _scale(qdot[topology[i, DOF]], _vector(x, AXIS_W))
            w_i = _add(w_P, h)
            alpha_i = _add(alpha_P, _cross(w_P, h))
        else:
            w_i, alpha_i = w_P, alpha_P
        p_B = _vector(x, P_WB)
        r = _sub(p_B, o)
        a_i = _add(_add(a_o, _cross(alpha_i, r)), _cross(w_i, _cross(w_i, r)))
        _store(w[i], 0, w_i)
        _store(alpha[i], 0, alpha_i)
        _store(a_B[i], 0, a_i)
        m = b[MASS]
        if m == 0.0:
            continue
        r = _rotate(x, R_WB, _vector(b, COM_B))
        c = _add(p_B, r)
        a_c = _add(_add(a_i, _cross(alpha_i, r)), _cross(w_i, _cross(w_i, r)))
        _world_inertia(x, R_WB, b, I_CM_B, I_W)
        f = _scale(m, a_c)
        n_c = _add(_rotate(I_W, 0, alpha_i), _cross(w_i, _rotate(I_W, 0, w_i)))
        for k in range(nv):
            if topology[i, SUPPORTS + k]:
                xj = kinematics[joint_body[k]]
                moment = _add(_cross(_sub(c, _vector(xj, ORIGIN_W)), f), n_c)
                out[k] += _dot(_vector(xj, AXIS_W), moment)
    x = kinematics[body_E]
    r = _rotate(x, R_WB, _vector(tip, P_BE))
    w_E, alpha_E = _row(w, body_E), _row(alpha, body_E)
    a_E = _add(_add(_row(a_B, body_E), _cross(alpha_E, r)),
               _cross(w_E, _cross(w_E, r)))
    _store(out, nv, alpha_E)
    _store(out, nv + 3, a_E)
