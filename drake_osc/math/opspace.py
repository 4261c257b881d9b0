"""Operational-space quantities of a non-redundant arm, over a control plant.

Math only (no LeafSystems): the controllers, the observers and the tests call
these functions at each 1 ms tick. Equation numbers are those of Xia (2007).

Conventions
-----------
* Operational point E: a frame of the control plant (the tool tip).
* Operational coordinates x = [p_WE (3); phi (3)], the thesis' e = [e_x e_y e_z
  e_phix e_phiy e_phiz] (3.52): LINEAR FIRST. phi has no global coordinates (the
  orientation is the rotation matrix R_WE); only its differentials and the
  orientation error (3.58) are used.
* Operational velocities xdot = [v_WE; w_WE] and forces F = [f_E; tau_E], linear
  first, all expressed in the world frame W; F is applied at E.
* J (6x6) is the basic Jacobian, rows [Jv; Jw], from Drake's
  CalcJacobianSpatialVelocity (whose rows are [w; v]: we reorder), with respect to
  the generalized velocities v = qdot (revolute joints).
* A(q) = CalcMassMatrix (including the reflected rotor inertia), g(q) =
  -CalcGravityGeneralizedForces (the torque that holds the arm, the thesis' g),
  C(q, qdot) qdot = CalcBiasTerm (Drake's Coriolis/centrifugal term; the thesis'
  B(q, qdot) qdot). For an arm of revolute and weld joints these terms (and
  J, Jdot qdot, x(q)) are computed by compiled kernels from the plant's
  parameters (math.serial_chain; equal to Drake's calls to ~1e-15,
  tests/test_serial_chain.py); OperationalSpaceModel(..., dynamics="drake")
  makes Drake's calls instead.
* (2.3): Lambda = J^-T A J^-1, p = J^-T g, Gamma = J^T F and
  Psi(x, xdot) xdot = J^-T [C qdot - A J^-1 Jdot qdot], qdot = J^-1 xdot (B.6).
* SI units throughout: m, rad, s, N, N m.
"""

import dataclasses
import math

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from drake_osc.kernels import opspace as kernels
from drake_osc.kernels.linalg import matvec
from drake_osc.math.serial_chain import SerialChain, UnsupportedChain

NUM_OPERATIONAL_COORDINATES = 6


class SingularConfigurationError(ValueError):
    """J(q) is singular or too badly conditioned for J^-1 (2.3) to be used."""


def condition_number_of(J):
    singular_values = np.linalg.svd(J, compute_uv=False)
    return (singular_values[0] / singular_values[-1]
            if singular_values[-1] > 0.0 else np.inf)


def singular_motion_joints(J):
    """The joints (indices) of the motion J nearly loses: the entries of J's
    last right singular vector of at least half its largest (at a wrist
    singularity, q5 = 0 of the PUMA or the UR5e, joints 4 and 6 turning
    against each other)."""
    v = np.abs(np.linalg.svd(J)[2][-1])
    return [int(i) for i in np.flatnonzero(v >= 0.5 * v.max())]


# [ω; v] (Drake's spatial rows) to [v; ω] (translation first).
_LINEAR_FIRST = np.array([3, 4, 5, 0, 1, 2])


def _skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _not_finite(vector, name):
    """The ValueError of a non-finite q or q̇ given to the unchecked plant
    calls (plant_terms, velocity_terms): Drake's SetPositions and
    SetVelocities abort the process on a NaN (a diverged loop's estimate)
    instead of raising, so those calls test Σv first (NaN and ±inf make it
    non-finite, and so does an overflow of the sum, which only a diverged
    estimate reaches)."""
    return ValueError(f"{name} must be finite, got {vector}")


def _as_vector(value, size, name):
    vector = np.asarray(value, dtype=float)
    if vector.shape != (size,):
        raise ValueError(
            f"{name} must have shape ({size},), got shape {vector.shape}")
    # v·v is finite for every finite v below 1e154; the elementwise test only
    # runs when it is not (a 1 ms loop calls this thousands of times a second).
    if not math.isfinite(vector @ vector) and not np.all(np.isfinite(vector)):
        raise ValueError(f"{name} must be finite, got {vector}")
    return vector


def _as_rotation(value, name):
    matrix = value.matrix() if hasattr(value, "matrix") else value
    matrix = np.asarray(matrix, dtype=float)
    if matrix.shape != (3, 3):
        raise ValueError(f"{name} must be a 3x3 rotation matrix, got shape "
                         f"{matrix.shape}")
    return matrix


def orientation_error(R_WE, R_WEd):
    """e_ori = 1/2 (n x n_d + o x o_d + a x a_d) (3.56)-(3.61), in W [rad].

    n, o, a are the columns of R_WE (current) and n_d, o_d, a_d those of R_WEd
    (desired); s1 n_d = n x n_d is the skew-matrix form of (3.58). The thesis'
    (3.59)-(3.61) repeat the factor 1/2 that (3.58) already has; we take it ONCE,
    because then e_ori = sin(theta) u exactly, where R_WEd R_WE^T is the rotation
    by theta about the unit axis u (in W): for small errors e_ori = theta u, in
    rad, the unit the thesis reports it in. Applying 1/2 twice would give
    theta u / 2. Sign as e = x_d - x (3.1): e_ori points from the current toward
    the desired orientation. e_ori(R, R_d) = -e_ori(R_d, R) exactly.
    Accepts numpy 3x3 arrays or pydrake RotationMatrix.
    """
    # Σᵢ rᵢ × dᵢ = vee(R_d Rᵀ − R R_dᵀ), since a × b = vee(b aᵀ − a bᵀ).
    return kernels.orientation_error(_as_rotation(R_WE, "R_WE"),
                                     _as_rotation(R_WEd, "R_WEd"))


def pose_error(p_WE, R_WE, p_WEd, R_WEd):
    """e = x_d - x = [p_WEd - p_WE; e_ori(R_WE, R_WEd)] (3.1), (3.55), (3.58)."""
    return kernels.pose_error(_as_vector(p_WE, 3, "p_WE"),
                              _as_rotation(R_WE, "R_WE"),
                              _as_vector(p_WEd, 3, "p_WEd"),
                              _as_rotation(R_WEd, "R_WEd"))


@dataclasses.dataclass(frozen=True, eq=False)
class OperationalSpaceState:
    """The operational-space model at one configuration q, computed once (2.3).

    Returned by OperationalSpaceModel.evaluate(q); every system of the same tick
    can share it. The arrays are read-only. The velocity-dependent terms are
    methods, so they cost nothing unless called.

    Fields: q [rad]; p_WE [m]; R_WE (3x3); J, J_inv (6x6, rows [linear; angular]);
    A (6x6) [kg m^2]; g (6) [N m]; Lambda = J^-T A J^-1 (6x6); p = J^-T g (6).
    Computed on first use and kept: condition_number (the 2-norm condition
    number of J, mixed units m, rad) and Lambda_inv = J A^-1 J^T.
    """

    model: "OperationalSpaceModel" = dataclasses.field(repr=False)
    q: np.ndarray
    p_WE: np.ndarray
    R_WE: np.ndarray
    J: np.ndarray
    J_inv: np.ndarray
    A: np.ndarray
    g: np.ndarray
    Lambda: np.ndarray
    p: np.ndarray
    _token: int = dataclasses.field(repr=False, default=-1)
    _cache: dict = dataclasses.field(repr=False, default_factory=dict)

    @property
    def condition_number(self):
        """The 2-norm condition number of J (an SVD, on first use)."""
        if "condition_number" not in self._cache:
            self._cache["condition_number"] = condition_number_of(self.J)
        return self._cache["condition_number"]

    def Lambda_inv(self):
        """Λ⁻¹ = J A⁻¹ Jᵀ (2.3), without inverting Λ; computed once per state."""
        if "Lambda_inv" not in self._cache:
            value = kernels.inverse_task_inertia(self.J, self.A)
            value.setflags(write=False)
            self._cache["Lambda_inv"] = value
        return self._cache["Lambda_inv"]

    def to_joint_velocity(self, xdot):
        """qdot = J^-1 xdot (3.45), (3.46)."""
        return self.J_inv @ _as_vector(xdot, 6, "xdot")

    def to_joint_torque(self, F):
        """Gamma = J^T F (2.3)."""
        return self.J.T @ _as_vector(F, 6, "F")

    def jacobian_dot_times_qdot(self, qdot):
        """Jdot(q, qdot) qdot as [linear; angular] [m/s^2, rad/s^2], qdot in rad/s.

        The velocity-product part of xddot = J qddot + Jdot qdot (Drake's
        CalcBiasSpatialAcceleration of E in W, reordered).
        """
        _, bias_spatial = self.model._velocity_terms(
            self, _as_vector(qdot, 6, "qdot"))
        return bias_spatial[_LINEAR_FIRST]

    def coriolis_times_qdot(self, qdot):
        """C(q, qdot) qdot [N m] at this state's q, qdot in rad/s (Drake's
        CalcBiasTerm)."""
        C_qdot, _ = self.model._velocity_terms(self, _as_vector(qdot, 6, "qdot"))
        return C_qdot

    def velocity_terms(self, qdot):
        """(C(q, q̇)q̇ [N m], Drake's spatial bias acceleration of E in W,
        [ω̇; v̇] rows) at this state's q, q̇ in rad/s: the plant's terms behind
        bias(), unchecked (OperationalSpaceModel.velocity_terms)."""
        return self.model._velocity_terms(self, qdot)

    def chain_arguments(self):
        """The compiled model's kernel arguments (SerialChain.kernel_arguments)
        with its kinematics at this state's q, for kernels that compute the
        velocity terms themselves; None with Drake's calls."""
        return self.model._chain_arguments(self)

    def bias(self, xdot):
        """Psi(x, xdot) xdot = J^-T [C(q, qdot) qdot - A J^-1 Jdot qdot] (2.3), (B.6).

        qdot = J^-1 xdot. [N, N m]. Quadratic in xdot.
        """
        C_qdot, bias_spatial = self.velocity_terms(
            matvec(self.J_inv, _as_vector(xdot, 6, "xdot")))
        return kernels.spatial_task_bias(self.J_inv, self.A, C_qdot,
                                         bias_spatial)

    def psi_times(self, a, b):
        """Psi(x, a) b := [bias(a + b) - bias(a - b)] / 4, symmetric in a, b (A.3).

        The polarization of the quadratic form bias(), i.e. the unique symmetric
        bilinear form with psi_times(a, a) = bias(a) (returned exactly, with one
        bias() call, when a == b); otherwise two bias() calls. Used for
        Psi(x, xhat_dot)(xd_dot + k_s e) in (3.11).

        How exact: the C(q, .) part is the Christoffel form, which is symmetric
        (Property 2), so it is reproduced exactly. In Jdot(q, a) b the linear rows
        are symmetric in a, b (J_v is the gradient of p_WE(q)), but the angular
        rows are not: J_w is the gradient of no orientation coordinates, and for a
        serial chain Jdot_w(q, a) b - Jdot_w(q, b) a = w_a x w_b, the cross product
        of the angular parts of a and b. Polarization drops half of it, so
        psi_times(a, b) = psi_times_direct(a, b) + Lambda [0; (w_a x w_b) / 2]:
        this is exactly the symmetry the thesis assumes in (A.3). Size (PUMA 560,
        tests/test_opspace.py): for 0.5 rad/s angular parts the dropped force is
        as large as Psi(x, a) b itself; at the circle task's speeds it is about
        2e-3 (N, N m), under 0.3 % of Psi(x, a) b and 3e-5 of |p|.
        """
        a = _as_vector(a, 6, "a")
        b = _as_vector(b, 6, "b")
        if a is b or (a == b).all():
            return self.bias(a)
        qdot_plus, qdot_minus = kernels.psi_velocities(self.J_inv, a, b)
        return kernels.psi_term(self.J_inv, self.A,
                                *self.velocity_terms(qdot_plus),
                                *self.velocity_terms(qdot_minus), False)

    def psi_times_direct(self, a, b):
        """Psi(x, a) b = J^-T [C(q, a_q) b_q - A J^-1 Jdot(q, a_q) b_q] of (2.3).

        a_q = J^-1 a, b_q = J^-1 b, C the Christoffel form. Computed as
        psi_times(a, b) - Lambda [0; (w_a x w_b) / 2] (see psi_times); NOT
        symmetric in a, b, so it does not satisfy (A.3). Equals bias(a) when a == b.
        """
        a = _as_vector(a, 6, "a")
        b = _as_vector(b, 6, "b")
        dropped = np.concatenate([np.zeros(3), 0.5 * np.cross(a[3:], b[3:])])
        return self.psi_times(a, b) - self.Lambda @ dropped


class OperationalSpaceModel:
    """x(q), J, J^-1, Lambda, p, Psi of (2.3) at the operational frame E.

    Built once over a finalized control plant (the nominal model, no payload, no
    friction) that has exactly 6 generalized velocities; owns its plant contexts,
    created once. evaluate(q) sets the positions and computes each dynamics
    quantity once for that q.

    max_condition_number: evaluate(q) raises SingularConfigurationError when the
    2-norm condition number of J(q) exceeds it (J mixes m and rad: for the PUMA
    560 away from singularities it is about 5-20).

    dynamics: where x(q), J, A, g, C q̇ and J̇q̇ come from. "compiled":
    kernels.serial_chain over the plant's parameters, read once
    (math.serial_chain.SerialChain; an arm of revolute and weld joints);
    "drake": the plant's own calls on the model's contexts (any arm); None
    (the default): compiled where the plant allows it, else Drake's. The
    two agree to ~1e-15 (tests/test_serial_chain.py); compiled costs a few
    µs a tick where Drake's calls cost some 100 µs in the 1 ms loop
    (benchmarks/tick_anatomy.py). `self.dynamics` says which was taken.
    """

    DYNAMICS = ("compiled", "drake")

    def __init__(self, plant, frame_E, max_condition_number=1e4,
                 dynamics=None):
        if not plant.is_finalized():
            raise ValueError("plant must be finalized: call plant.Finalize() "
                             "before OperationalSpaceModel(plant, frame_E)")
        if (plant.num_velocities() != NUM_OPERATIONAL_COORDINATES
                or plant.num_positions() != NUM_OPERATIONAL_COORDINATES):
            raise ValueError(
                "OperationalSpaceModel needs a non-redundant arm with 6 positions "
                f"and 6 velocities; the plant has {plant.num_positions()} and "
                f"{plant.num_velocities()} (use a control plant holding only the "
                "arm, with the tool welded)")
        if frame_E.GetParentPlant() is not plant:
            raise ValueError(f"frame_E ({frame_E.scoped_name()}) does not belong "
                             "to this plant")
        max_condition_number = float(max_condition_number)
        if not (np.isfinite(max_condition_number) and max_condition_number > 1.0):
            raise ValueError("max_condition_number must be finite and > 1, got "
                             f"{max_condition_number}")
        if dynamics not in (None, *self.DYNAMICS):
            raise ValueError(f"dynamics must be one of {self.DYNAMICS} or None "
                             f"(compiled where the plant allows), got "
                             f"{dynamics!r}")
        self.plant = plant
        self.frame_E = frame_E
        self.max_condition_number = max_condition_number
        # Two chains, as two contexts: the dynamics' and forward kinematics'.
        self._chain = self._pose_chain = None
        if dynamics != "drake":
            try:
                self._chain = SerialChain.from_plant(plant, frame_E)
            except UnsupportedChain:
                if dynamics == "compiled":
                    raise
            else:
                self._pose_chain = self._chain.another()
        self.dynamics = "drake" if self._chain is None else "compiled"
        self._frame_W = plant.world_frame()
        self._context = plant.CreateDefaultContext()
        # Forward kinematics of other configurations (q_hat), without disturbing
        # the positions of the dynamics context.
        self._kinematics_context = plant.CreateDefaultContext()
        self._positions_token = -1
        self._next_token = 0
        self._zero3 = np.zeros(3)

    @property
    def serial_chain(self):
        """The compiled terms' SerialChain (its kinematics at the last
        plant_terms' q), or None with Drake's calls."""
        return self._chain

    def calc_pose(self, q):
        """(p_WE [m], R_WE 3x3) = forward kinematics x(q); no singularity check."""
        q = _as_vector(q, 6, "q")
        if self._pose_chain is not None:
            p_WE, R_WE, *_ = self._pose_chain.plant_terms(q)
            return p_WE, R_WE
        self.plant.SetPositions(self._kinematics_context, q)
        X_WE = self.frame_E.CalcPoseInWorld(self._kinematics_context)
        return X_WE.translation().copy(), X_WE.rotation().matrix().copy()

    def _jacobian(self, context):
        """J = [J_v; J_w] (2.2) at the context's positions, translation first."""
        J_spatial = self.plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, self.frame_E, self._zero3,
            self._frame_W, self._frame_W)
        return J_spatial[_LINEAR_FIRST]

    def jacobian(self, q):
        """J(q) (2.3), translation rows first; q checked as a finite
        6-vector, J's conditioning not."""
        q = _as_vector(q, 6, "q")
        if self._pose_chain is not None:
            return self._pose_chain.plant_terms(q)[2][_LINEAR_FIRST]
        self.plant.SetPositions(self._kinematics_context, q)
        return self._jacobian(self._kinematics_context)

    def condition_number(self, q):
        """The 2-norm condition number of J(q) (inf at a singularity); no
        check."""
        return condition_number_of(self.jacobian(q))

    def plant_terms(self, q):
        """(p_WE, R_WE, J_spatial, A, g) at q: the plant's quantities behind
        evaluate(q), unchecked, with the dynamics context's positions set to
        q (so velocity_terms works at q). J_spatial is Drake's
        [J_ω; J_v] (kernels.opspace.operational_space_terms reorders it); g =
        −(Drake's gravity generalized forces), the thesis' sign. For compiled
        ticks (systems.fused_controller); evaluate(q) is the checked form.
        The compiled terms need no finite test: a NaN in q gives NaN terms
        (Drake's calls would abort the process: _not_finite)."""
        self._positions_token = -1  # no evaluated state's positions now
        if self._chain is not None:
            return self._chain.plant_terms(q)
        plant, context = self.plant, self._context
        if not math.isfinite(q.sum()):  # Drake aborts on a NaN: _not_finite
            raise _not_finite(q, "q")
        plant.SetPositions(context, q)
        X_WE = self.frame_E.CalcPoseInWorld(context)
        J_spatial = plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kV, self.frame_E, self._zero3,
            self._frame_W, self._frame_W)
        return (X_WE.translation().copy(), X_WE.rotation().matrix().copy(),
                J_spatial, plant.CalcMassMatrix(context),
                -plant.CalcGravityGeneralizedForces(context))

    def velocity_terms(self, qdot):
        """(C(q, q̇)q̇ [N m], Drake's spatial bias acceleration of E in W,
        [ω̇; v̇] rows) at the positions of the last plant_terms or velocity
        product, q̇ in rad/s; unchecked (plant_terms)."""
        if self._chain is not None:
            return self._chain.velocity_terms(qdot)
        plant, context = self.plant, self._context
        if not math.isfinite(qdot.sum()):
            raise _not_finite(qdot, "qdot")
        plant.SetVelocities(context, qdot)
        return (plant.CalcBiasTerm(context),
                plant.CalcBiasSpatialAcceleration(
                    context, JacobianWrtVariable.kV, self.frame_E, self._zero3,
                    self._frame_W, self._frame_W).get_coeffs())

    def velocity_terms_at(self, *qdots):
        """velocity_terms(q̇) at each q̇ of qdots as the rows of one array,
        row i = [C q̇; spatial bias] at qdots[i] (the bias its last 6):
        one compiled call (SerialChain.velocity_terms_at), or Drake's calls
        one after the other. What a tick that wants the terms at several
        velocities calls."""
        if self._chain is None:
            return np.array([np.concatenate(self.velocity_terms(qdot))
                             for qdot in qdots])
        return self._chain.velocity_terms_at(np.array(qdots))

    def evaluate(self, q):
        """x(q), J, J^-1, A, g, Lambda = J^-T A J^-1, p = J^-T g (2.3), at q [rad].

        Raises SingularConfigurationError if cond(J) > max_condition_number.
        """
        q = _as_vector(q, 6, "q").copy()
        p_WE, R_WE, J_spatial, A, g = self.plant_terms(q)
        token = self._next_token
        self._next_token += 1
        self._positions_token = token
        try:
            J, J_inv, Lambda, p, bound = kernels.operational_space_terms(
                J_spatial, A, g)
        except np.linalg.LinAlgError:
            J, J_inv, bound = J_spatial[_LINEAR_FIRST], None, np.inf
        # The SVD only where the cheap bound κ_F ≥ κ₂ does not settle it.
        condition_number = (bound if bound <= self.max_condition_number
                            else condition_number_of(J))
        if not condition_number <= self.max_condition_number:
            raise SingularConfigurationError(
                "J(q) is (near) singular at q = ["
                + ", ".join(f"{value:.4f}" for value in q)
                + f"] rad: condition number of J is {condition_number:.4g}, above "
                f"the allowed maximum max_condition_number = "
                f"{self.max_condition_number:.4g}; the joint motion J nearly "
                "loses is mostly joints "
                + ", ".join(str(i + 1) for i in singular_motion_joints(J))
                + ". Keep the task away from the arm's singularities, or "
                "raise max_condition_number.")
        if J_inv is None:  # inv failed, yet the SVD passed: let inv say why
            J_inv = np.linalg.inv(J)
        arrays = dict(q=q, p_WE=p_WE, R_WE=R_WE, J=J, J_inv=J_inv, A=A, g=g,
                      Lambda=Lambda, p=p)
        for array in arrays.values():
            array.setflags(write=False)
        return OperationalSpaceState(model=self, _token=token, **arrays)

    def _velocity_terms(self, state, qdot):
        """velocity_terms(qdot) at state.q."""
        self._set_positions_of(state)
        return self.velocity_terms(qdot)

    def _chain_arguments(self, state):
        """The SerialChain's kernel arguments at state.q (None without)."""
        if self._chain is None:
            return None
        self._set_positions_of(state)
        return self._chain.kernel_arguments()

    def _set_positions_of(self, state):
        """state.q in the context (or the compiled kinematics), set again if
        another state's or plant_terms' are there."""
        if self._positions_token != state._token:
            if state.model is not self:
                raise ValueError("state was evaluated by another "
                                 "OperationalSpaceModel")
            if self._chain is not None:
                self._chain.set_positions(state.q)
            else:
                self.plant.SetPositions(self._context, state.q)
            self._positions_token = state._token


def estimation_error(state, q_hat):
    """x_tilde = x(q) - x_hat(q_hat) = [p(q) - p(q_hat); e_ori(R(q_hat), R(q))].

    The exact form behind (3.49): the thesis writes x_tilde = x - x_hat (3.5) but,
    for lack of orientation coordinates, implements its first-order form
    x_tilde = J(q)(q - q_hat) (3.48)-(3.50) (see estimation_error_linearized).
    Here the position part is the difference of forward kinematics and the
    orientation part the orientation error (3.58) from R_WE(q_hat) to R_WE(q),
    i.e. the rotation that takes the estimate to the measurement (sign of
    x - x_hat). The two forms agree to first order in q - q_hat; the orientation
    part is sin(theta) u of the rotation R(q) R(q_hat)^T. Uses the model's second
    context, so `state` stays valid. [m; rad]
    """
    p_WEhat, R_WEhat = state.model.calc_pose(q_hat)
    return np.concatenate([state.p_WE - p_WEhat,
                           orientation_error(R_WEhat, state.R_WE)])


def estimation_error_linearized(state, q_hat):
    """x_tilde = J(q)(q - q_hat) (3.49), the thesis' implemented form. [m; rad]"""
    return state.J @ (state.q - _as_vector(q_hat, 6, "q_hat"))
