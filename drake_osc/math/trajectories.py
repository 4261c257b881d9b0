"""Desired task trajectories (the thesis' circle, holds, waypoints) and force
profiles, with analytic derivatives.

Math only: the controllers call `trajectory.pose_and_derivatives(t)` at each
tick, which returns OperationalReference(p_WEd, R_WEd, xdot_d = [v_d; w_d],
xddot_d = [a_d; alpha_d]) in W, translation FIRST (the thesis' order, not
Drake's SpatialVelocity order). Each trajectory is built as
`Cls(config, p_W0, R_W0)` from the tool's start pose, or by
`make_trajectory(config, p_W0, R_W0)`; before t = 0 each rests at its t = 0
value. In a scenario: `trajectory: !Circle {...}`, `!Waypoints {...}` or
`!Hold {}` (an untagged mapping reads as a Circle).

Circle (CircleTrajectory), the circle of (3.51), (4.33), (5.54) (axes "xyz")
and (8.42), (9.30) (axes "xy"):

    p_d(t) = p_0 + A s(t) rho(t),   rho(t) = 1 - exp(-r t^3),
    s(t) = [sin(w t), cos(w t), cos(w t)]   ("xyz"),
    s(t) = [sin(w t), cos(w t), 0]          ("xy": z stays at p_0z, the force-
                                             controlled axis of ch. 8 and 9),

with w = 2 pi f, A = amplitude_m, r = ramp_rate, and the orientation held at the
initial R_W0 (zero desired angular velocity and acceleration). The ramp multiplies
the whole sinusoid, so p_d(0) = p_0 exactly (although s(0) = [0, 1, 1]), and
rho(0) = rho'(0) = rho''(0) = 0 gives zero initial velocity and acceleration.
Before t = 0 the trajectory rests at p_0; that extension is twice continuously
differentiable. SI units: m, s, rad.

Hold (HoldTrajectory):

    p_d(t) = p_0,  R_d(t) = R_W0,  xdot_d = xddot_d = 0.

Waypoints (WaypointsTrajectory): knots t_0 = 0 < t_1 < ... < t_N with samples
y_i = [dp_i; rpy_i] in R^6 (tool-tip offset from p_0 in W [m], roll-pitch-yaw
offset [rad]; y_0 = 0 is the start pose, prepended when times_s[0] > 0):

    p_d(t) = p_0 + dp(t),   R_d(t) = R_rpy(rpy(t)) R_W0,
    R_rpy(r, p, y) = Rz(y) Ry(p) Rx(r)   (Drake's RollPitchYaw; applied in W),
    w_d = E(rpy) rpy',   alpha_d = E(rpy) rpy'' + E'(rpy, rpy') rpy',
    E(r, p, y) = [[cp cy, -sy, 0], [cp sy, cy, 0], [-sp, 0, 1]],

and on each [t_i, t_{i+1}], tau = t - t_i, y(t) is the quintic Hermite
polynomial matching (y, y', y'') at both ends:

    y(tau) = sum_k c_k tau^k,  c_0 = y_i, c_1 = v_i, c_2 = a_i / 2, c_3..c_5
    from (y_{i+1}, v_{i+1}, a_{i+1}) at tau = h = t_{i+1} - t_i.

The knot rates are v_0 = a_0 = v_N = a_N = 0 and, at the interior knots, the
first and second derivatives of Drake's C^2 cubic spline through the same
samples (zero end velocities, PiecewisePolynomial.
CubicWithContinuousSecondDerivatives). Both sides of a knot share (y, y', y''),
so y is C^2 everywhere, through every waypoint, at rest (zero velocity and
acceleration) at the first and last knot; after t_N it holds y_N.

Task frame (TaskFrame, TaskFrameTrajectory): a scenario's `task_frame:
{rpy_deg: [r, p, y], turn_s: T}` is the frame P = (R_WP, p_0) in which the
task is given, R_WP = Rz(y) Ry(p) Rx(r) (Drake's RollPitchYaw, as
station.surface's roll_deg/pitch_deg: the same angles make P's z the
surface's outward normal and P's xy its plane). Any trajectory above
(p_i, R_i, [v_i; w_i], [a_i; alpha_i]) is read in P and turned about its start
point p_0, smoothly over [0, T]:

    R(t) = exp(theta(t) [k]x),  theta(t) = theta_P s(t / T),  k theta_P the
           axis-angle of R_WP,  s(u) = 10u^3 - 15u^4 + 6u^5 (u in [0, 1]),
           s = 0 before, 1 after (C^2, at rest at both ends),
    w_r = k theta',  alpha_r = k theta''   (R(t) k = k: k is fixed in W),
    r   = R (p_i - p_0),
    p_d = p_0 + r,                         R_d = R R_i,
    v_d = R v_i + w_r x r,                 w_d = R w_i + w_r,
    a_d = R a_i + 2 w_r x (R v_i) + alpha_r x r + w_r x (w_r x r),
    alpha_d = R alpha_i + alpha_r + w_r x (R w_i)

(exact: differentiate p_d and w_d with R' = [w_r]x R). After T, R = R_WP: the
circle "xy" lies in P's xy plane and the tool's orientation is R_WP R_W0, so
a tool that points down along -z_W at the start points along -z_P, into the
surface. The desired force of a force/motion controller is given in P too
(f_d_W = R_WP f_d_P: drake_osc.run.force_motion). rpy_deg = [0, 0, 0] (the
default) leaves every trajectory exactly as it is (make_task_trajectory
returns it unwrapped).

Force profile (force_profile_trajectory -> PiecewisePolynomial, 3 rows):
f_d(t) = piecewise linear through (t_i, f_i) [N], f_d = f_0 for t <= t_0 and
f_N for t >= t_N (Drake's value() clamps t to [start_time, end_time]); with
R_WP, f_d_W(t) = R_WP f_i interpolated (the values read in P).
"""

import copy
import dataclasses
import math
import typing
from typing import NamedTuple

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.trajectories import PiecewisePolynomial

from drake_osc.common.typed_yaml import register_tagged
from drake_osc.common.validation import choice, finite_real, real_vector
from drake_osc.kernels import trajectories as kernels
from drake_osc.math.vectors import cross3

CIRCLE_AXES = ("xyz", "xy")


@dataclasses.dataclass
class Circle:
    """The circle (3.51)/(8.42). Defaults: the thesis' 50 mm, 0.2 Hz, 0.05 s^-3.

    YAML: `trajectory: !Circle {...}` (or untagged)."""

    amplitude_m: float = 0.05
    """Radius A of the sinusoids [m], >= 0 (the thesis: 50.0 mm)."""

    frequency_hz: float = 0.2
    """f [Hz], > 0: 0.2 Hz in (3.51)/(4.33), 0.4 Hz in (5.54)/(8.42)."""

    axes: str = "xyz"
    """"xyz": x = A sin, y = A cos, z = A cos (3.51); "xy": z constant (8.42)."""

    ramp_rate: float = 0.05
    """r in the start ramp 1 - exp(-r t^3) [1/s^3], > 0 (the thesis: 0.05)."""

    def validate(self, field="trajectory"):
        """Raises ValueError naming the field (`field`.amplitude_m etc.), its
        value and what is allowed."""
        finite_real(f"{field}.amplitude_m", self.amplitude_m, at_least=0.0,
                    units="m")
        finite_real(f"{field}.frequency_hz", self.frequency_hz, above=0.0,
                    units="Hz")
        finite_real(f"{field}.ramp_rate", self.ramp_rate, above=0.0,
                    units="1/s^3")
        choice(f"{field}.axes", self.axes, CIRCLE_AXES)




class OperationalReference(NamedTuple):
    """x_d at one time, in W: p_WEd [m], R_WEd, xdot_d = [v_d; w_d] [m/s, rad/s],
    xddot_d = [a_d; alpha_d] [m/s^2, rad/s^2] (translation first)."""

    p_WEd: np.ndarray
    R_WEd: np.ndarray
    xdot_d: np.ndarray
    xddot_d: np.ndarray


def _as_vector3(value, name):
    vector = np.asarray(value, dtype=float)
    if vector.shape != (3,) or not np.all(np.isfinite(vector)):
        raise ValueError(f"{name} must be a finite 3-vector, got {value!r}")
    return vector.copy()


def _as_rotation(value, name):
    matrix = np.asarray(value.matrix() if hasattr(value, "matrix") else value,
                        dtype=float)
    if (matrix.shape != (3, 3) or not np.all(np.isfinite(matrix))
            or not np.allclose(matrix.T @ matrix, np.eye(3), atol=1e-9)
            or not np.linalg.det(matrix) > 0.0):
        raise ValueError(f"{name} must be a 3x3 rotation matrix, got {value!r}")
    return matrix.copy()


def _validated_start(config, p_W0, R_W0):
    """(a validated copy of config, read-only p_W0, read-only R_W0)."""
    config.validate()
    p_W0 = _as_vector3(p_W0, "p_W0")
    R_W0 = _as_rotation(R_W0, "R_W0")
    p_W0.setflags(write=False)
    R_W0.setflags(write=False)
    return dataclasses.replace(config), p_W0, R_W0


class CircleTrajectory:
    """x_d(t) of (3.51)/(4.33)/(5.54)/(8.42) around p_W0, holding R_W0."""

    def __init__(self, config, p_W0, R_W0):
        self.config, self.p_W0, self.R_W0 = _validated_start(config, p_W0, R_W0)
        self._omega = 2.0 * math.pi * config.frequency_hz
        self._z_on = 1.0 if config.axes == "xyz" else 0.0
        self._amplitude = float(config.amplitude_m)
        self._ramp_rate = float(config.ramp_rate)

    def evaluate(self, t):
        """(p_d [m], v_d [m/s], a_d [m/s^2]) at time t [s], by the product rule.

        p_d = p_0 + A s rho, v_d = A (s' rho + s rho'),
        a_d = A (s'' rho + 2 s' rho' + s rho''), with rho' = 3 r t^2 exp(-r t^3),
        rho'' = (6 r t - 9 r^2 t^4) exp(-r t^3).
        """
        p_d, xdot_d, xddot_d = self._reference(t)
        return p_d, xdot_d[:3].copy(), xddot_d[:3].copy()

    def _reference(self, t):
        return kernels.circle_reference(float(t), self.p_W0, self._amplitude,
                                        self._omega, self._ramp_rate,
                                        self._z_on)

    def pose_and_derivatives(self, t):
        """OperationalReference(p_d, R_W0, [v_d; 0], [a_d; 0]) at time t [s]."""
        p_d, xdot_d, xddot_d = self._reference(t)
        return OperationalReference(p_d, self.R_W0.copy(), xdot_d, xddot_d)


# --------------------------------------------------------------------------
# Hold.


@dataclasses.dataclass
class Hold:
    """Stay at the start pose. YAML: `trajectory: !Hold {}`."""

    def validate(self, field="trajectory"):
        """Nothing to check (no fields); here for a uniform interface."""


class HoldTrajectory:
    """x_d(t) = (p_W0, R_W0) for all t, zero twist and acceleration."""

    def __init__(self, config, p_W0, R_W0):
        self.config, self.p_W0, self.R_W0 = _validated_start(config, p_W0, R_W0)

    def pose_and_derivatives(self, t):
        """OperationalReference(p_W0, R_W0, 0, 0) at any time t [s]."""
        return OperationalReference(self.p_W0.copy(), self.R_W0.copy(),
                                    np.zeros(6), np.zeros(6))


# --------------------------------------------------------------------------
# Shared validation of time and vector lists.


def _list_field(field, value, what):
    """`value` as a list if it is a list, tuple or 1-or-more-D array."""
    if isinstance(value, np.ndarray) and value.ndim >= 1:
        return list(value)
    if not isinstance(value, (list, tuple)):
        raise ValueError(f"{field} = {value!r}: allowed a list of {what}")
    return list(value)


def _increasing_times(field, value):
    """A non-empty list of finite times >= 0 [s], strictly increasing."""
    items = _list_field(field, value, "times [s]")
    if not items:
        raise ValueError(f"{field} = {value!r}: allowed a list of at least "
                         "one time >= 0 [s], strictly increasing")
    times = real_vector(field, items, len(items), at_least=0.0, units="s")
    for i in range(1, len(times)):
        if not times[i] > times[i - 1]:
            raise ValueError(
                f"{field}[{i}] = {items[i]!r} (in {items!r}): allowed a time > "
                f"{field}[{i - 1}] = {items[i - 1]!r} (strictly increasing) [s]")
    return times


def _vectors3(field, value, count, count_field, units):
    """`count` finite 3-vectors, as a (count, 3) array."""
    items = _list_field(field, value, f"[x, y, z] [{units}]")
    if len(items) != count:
        raise ValueError(
            f"{field} has {len(items)} entries: allowed one 3-vector [{units}] "
            f"per entry of {count_field} ({count})")
    rows = [real_vector(f"{field}[{i}]", row, 3, units=units)
            for i, row in enumerate(items)]
    return np.array(rows, dtype=float).reshape(count, 3)


# --------------------------------------------------------------------------
# Waypoints: quintic Hermite through the knots, C^2, at rest at both ends.


@dataclasses.dataclass
class Waypoints:
    """Tool-tip waypoints relative to the start pose. YAML:
    `trajectory: !Waypoints {times_s: [2, 4], offsets_m: [[0.05, 0, 0],
    [0, 0.05, 0]]}`.

    If times_s[0] > 0 the start pose (zero offsets) is prepended at t = 0; if
    times_s[0] == 0 the first offsets must be zero. After the last time the
    last waypoint is held."""

    times_s: list[float] = dataclasses.field(default_factory=list)
    """The waypoint times [s], >= 0, strictly increasing, at least one."""

    offsets_m: list[list[float]] = dataclasses.field(default_factory=list)
    """[dx, dy, dz] tool-tip offset from the start position, in W [m], one per
    time."""

    rpy_offsets_deg: list[list[float]] = dataclasses.field(default_factory=list)
    """Empty: keep the start orientation. Else one [roll, pitch, yaw] [deg]
    per time: R_WEd = R_rpy R_W0 with R_rpy = Rz(yaw) Ry(pitch) Rx(roll)
    (Drake's RollPitchYaw), the offset rotation applied in W."""

    def validate(self, field="trajectory"):
        """Raises ValueError naming the field (`field`.times_s,
        `field`.offsets_m[2], ...), its value and what is allowed."""
        self._knots(field)

    def _knots(self, field="trajectory"):
        """(times (n,), samples (n, 6) = [offset_m, rpy_rad]) with the start
        pose prepended when times_s[0] > 0; validates on the way."""
        times = _increasing_times(f"{field}.times_s", self.times_s)
        count = len(times)
        offsets = _vectors3(f"{field}.offsets_m", self.offsets_m, count,
                            f"{field}.times_s", "m")
        rpy_items = _list_field(f"{field}.rpy_offsets_deg",
                                self.rpy_offsets_deg, "[roll, pitch, yaw] [deg]")
        if rpy_items:
            rpy_deg = _vectors3(f"{field}.rpy_offsets_deg", rpy_items, count,
                                f"{field}.times_s", "deg")
        else:
            rpy_deg = np.zeros((count, 3))
        if times[0] == 0.0:
            for name, rows, units in (("offsets_m", offsets, "m"),
                                      ("rpy_offsets_deg", rpy_deg, "deg")):
                if np.any(rows[0] != 0.0):
                    raise ValueError(
                        f"{field}.{name}[0] = {rows[0].tolist()!r}: allowed "
                        f"[0, 0, 0] [{units}] when {field}.times_s[0] = 0 (the "
                        "trajectory starts at the start pose)")
        samples = np.hstack([offsets, np.radians(rpy_deg)])
        if times[0] > 0.0:
            times = np.concatenate([[0.0], times])
            samples = np.vstack([np.zeros(6), samples])
        return np.array(times, dtype=float), samples


def quintic_hermite_coefficients(y0, v0, a0, y1, v1, a1, duration):
    """Coefficients c (6, ...) of y(tau) = sum_k c[k] tau^k, tau in [0, h],
    h = duration > 0, with y, y', y'' = (y0, v0, a0) at tau = 0 and
    (y1, v1, a1) at tau = h. Arguments: scalars or equal-shape arrays."""
    h = float(duration)
    if not (math.isfinite(h) and h > 0.0):
        raise ValueError(f"duration = {duration!r}: allowed one finite number "
                         "> 0 [s]")
    y0, v0, a0, y1, v1, a1 = (np.asarray(x, dtype=float)
                              for x in (y0, v0, a0, y1, v1, a1))
    # In s = tau / h: Y(s) = y(h s), Y' = h y', Y'' = h^2 y''.
    d = y1 - y0
    V0, V1 = h * v0, h * v1
    A0, A1 = h * h * a0, h * h * a1
    b = np.stack([
        y0,
        V0,
        0.5 * A0,
        10.0 * d - 6.0 * V0 - 4.0 * V1 - 1.5 * A0 + 0.5 * A1,
        -15.0 * d + 8.0 * V0 + 7.0 * V1 + 1.5 * A0 - A1,
        6.0 * d - 3.0 * V0 - 3.0 * V1 - 0.5 * A0 + 0.5 * A1,
    ])
    scale = h ** -np.arange(6.0)
    return b * scale.reshape((6,) + (1,) * (b.ndim - 1))


def polynomial_value_and_derivatives(coefficients, tau):
    """(y, y', y'') at tau of y(tau) = sum_k c[k] tau^k (c along axis 0), by
    Horner's rule."""
    c = np.asarray(coefficients, dtype=float)
    tau = float(tau)
    n = c.shape[0]
    y = c[n - 1].copy()
    for k in range(n - 2, -1, -1):
        y = y * tau + c[k]
    dy = (n - 1) * c[n - 1]
    for k in range(n - 2, 0, -1):
        dy = dy * tau + k * c[k]
    ddy = (n - 1) * (n - 2) * c[n - 1]
    for k in range(n - 2, 1, -1):
        ddy = ddy * tau + k * (k - 1) * c[k]
    return y, np.asarray(dy, dtype=float), np.asarray(ddy, dtype=float)


def rpy_rate_matrix(rpy):
    """E(rpy) with w_W = E(rpy) rpy' for R = Rz(y) Ry(p) Rx(r): the columns
    are Rz Ry x, Rz y, z."""
    _, p, y = rpy
    cp, sp, cy, sy = math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cp * cy, -sy, 0.0],
                     [cp * sy, cy, 0.0],
                     [-sp, 0.0, 1.0]])


def rpy_rate_matrix_dt(rpy, rpy_dot):
    """dE/dt along rpy(t) with rates rpy_dot."""
    _, p, y = rpy
    _, p_dot, y_dot = rpy_dot
    cp, sp, cy, sy = math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        [-sp * cy * p_dot - cp * sy * y_dot, -cy * y_dot, 0.0],
        [-sp * sy * p_dot + cp * cy * y_dot, -sy * y_dot, 0.0],
        [-cp * p_dot, 0.0, 0.0]])


def angular_velocity_and_acceleration_from_rpy(rpy, rpy_dot, rpy_ddot):
    """(w_W, alpha_W) of R_rpy(t) in its parent W: w = E rpy',
    alpha = dw/dt = E rpy'' + E' rpy' (exact)."""
    rpy_dot = np.asarray(rpy_dot, dtype=float)
    E = rpy_rate_matrix(rpy)
    omega = E @ rpy_dot
    alpha = E @ np.asarray(rpy_ddot, dtype=float) + rpy_rate_matrix_dt(
        rpy, rpy_dot) @ rpy_dot
    return omega, alpha


class WaypointsTrajectory:
    """x_d(t) through the Waypoints (module docstring): p_W0 + offset(t),
    R_rpy(rpy(t)) R_W0, each of the 6 coordinates a C^2 piecewise quintic."""

    def __init__(self, config, p_W0, R_W0):
        times, samples = config._knots()
        self.config = copy.deepcopy(config)
        self.p_W0 = _as_vector3(p_W0, "p_W0")
        self.R_W0 = _as_rotation(R_W0, "R_W0")
        self._rotates = bool(np.any(samples[:, 3:] != 0.0))
        n = len(times)
        velocities = np.zeros((n, 6))
        accelerations = np.zeros((n, 6))
        if n >= 3:
            spline = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
                list(times), samples.T, np.zeros((6, 1)), np.zeros((6, 1)))
            for i in range(1, n - 1):
                velocities[i] = spline.EvalDerivative(times[i], 1).ravel()
                accelerations[i] = spline.EvalDerivative(times[i], 2).ravel()
        coefficients = np.array([
            quintic_hermite_coefficients(
                samples[i], velocities[i], accelerations[i], samples[i + 1],
                velocities[i + 1], accelerations[i + 1], times[i + 1] - times[i])
            for i in range(n - 1)]).reshape(n - 1, 6, 6)
        self.knot_times = times
        """The knots [s]: 0 (start pose), then the config's times."""
        self.knot_samples = samples
        """(n, 6): [offset_m, rpy_rad] at each knot."""
        self.knot_velocities = velocities
        self.knot_accelerations = accelerations
        self.segment_coefficients = coefficients
        """(n - 1, 6, 6): [segment, power k, coordinate], in tau = t - t_i."""
        for array in (self.p_W0, self.R_W0, self.knot_times, self.knot_samples,
                      self.knot_velocities, self.knot_accelerations,
                      self.segment_coefficients):
            array.setflags(write=False)

    def coordinates_and_derivatives(self, t):
        """(y, y', y'') of y = [offset_m; rpy_rad] (6,) at time t [s]; at rest
        at the first knot for t <= 0 and at the last one after the last time."""
        t = float(t)
        times = self.knot_times
        if t <= times[0] or t >= times[-1]:
            sample = self.knot_samples[0 if t <= times[0] else -1]
            return sample.copy(), np.zeros(6), np.zeros(6)
        i = int(np.searchsorted(times, t, side="right")) - 1
        i = min(max(i, 0), len(times) - 2)
        return polynomial_value_and_derivatives(self.segment_coefficients[i],
                                                t - times[i])

    def pose_and_derivatives(self, t):
        """OperationalReference(p_WEd, R_WEd, [v; w], [a; alpha]) at t [s]."""
        y, y_dot, y_ddot = self.coordinates_and_derivatives(t)
        p = self.p_W0 + y[:3]
        if not self._rotates:
            return OperationalReference(
                p, self.R_W0.copy(), np.concatenate([y_dot[:3], np.zeros(3)]),
                np.concatenate([y_ddot[:3], np.zeros(3)]))
        rpy = y[3:]
        R = RollPitchYaw(rpy).ToRotationMatrix().matrix() @ self.R_W0
        omega, alpha = angular_velocity_and_acceleration_from_rpy(
            rpy, y_dot[3:], y_ddot[3:])
        return OperationalReference(p, R, np.concatenate([y_dot[:3], omega]),
                                    np.concatenate([y_ddot[:3], alpha]))


# --------------------------------------------------------------------------
# The union and the factory.


TrajectoryConfig = typing.Union[Circle, Waypoints, Hold]
"""The built-in trajectory configs. Circle FIRST: yaml_load_typed reads an
untagged mapping as the first member, which keeps untagged scenario files
valid. trajectory_config_type() adds those registered since."""

# config class -> trajectory class, in registration order.
_TRAJECTORIES = {}


def register_trajectory(tag, config_class, trajectory_class, *, replace=False):
    """Makes `config_class` (a dataclass with validate(field), named `tag`:
    Drake's YAML reads a tag as the class name) a trajectory a scenario names
    by `!tag`; trajectory_class(config, p_W0, R_W0) is its trajectory from
    the start pose, with pose_and_derivatives(t) -> OperationalReference; it
    checks its config, as the built-in ones do (config.validate()).
    A tag already registered is refused unless `replace`."""
    where = f"register_trajectory({tag!r})"
    if not callable(getattr(trajectory_class, "pose_and_derivatives", None)):
        raise ValueError(f"{where}: trajectory_class {trajectory_class!r} has "
                         "no pose_and_derivatives(t)")
    register_tagged(_TRAJECTORIES, tag, config_class, trajectory_class,
                    where=where, replace=replace)


def trajectory_config_type():
    """The scenario's `trajectory` field type: the Union of the registered
    configs (Circle first)."""
    return typing.Union[tuple(_TRAJECTORIES)]


def is_trajectory_config(value):
    """Whether `value` is a config of a registered trajectory."""
    return type(value) in _TRAJECTORIES


for _config, _trajectory in ((Circle, CircleTrajectory),
                             (Waypoints, WaypointsTrajectory),
                             (Hold, HoldTrajectory)):
    register_trajectory(_config.__name__, _config, _trajectory)


def make_trajectory(config, p_W0, R_W0):
    """The trajectory of a registered config (Circle: CircleTrajectory,
    Waypoints: WaypointsTrajectory, Hold: HoldTrajectory, ...), from the
    start pose (p_W0, R_W0)."""
    trajectory_class = _TRAJECTORIES.get(type(config))
    if trajectory_class is None:
        raise ValueError(
            f"trajectory = {config!r} (a {type(config).__name__}): allowed "
            + ", ".join(c.__name__ for c in _TRAJECTORIES))
    return trajectory_class(config, p_W0, R_W0)


# --------------------------------------------------------------------------
# The task frame: any trajectory read in a frame P (e.g. a tilted surface's).


TASK_FRAME_MAX_TURN_S = 60.0  # a longer turn is no task a scenario runs


@dataclasses.dataclass
class TaskFrame:
    """The task frame P of a scenario (module docstring). YAML:
    `task_frame: {rpy_deg: [10, 0, 0]}` for a surface with roll_deg: 10."""

    rpy_deg: list[float] = dataclasses.field(
        default_factory=lambda: [0.0, 0.0, 0.0])
    """[roll, pitch, yaw] of R_WP = Rz(yaw) Ry(pitch) Rx(roll) [deg], each in
    [-180, 180]; station.surface's [roll_deg, pitch_deg, 0] aligns P's z with
    the surface's outward normal."""

    turn_s: float = 0.4
    """T [s], > 0 and <= 60: the reference turns from the start orientation
    to R_WP R_W0 over [0, T] (s(t/T) of the module docstring). 0.4 s: a 20°
    turn at 1.6 rad/s peak, done before the ch. 8 approach (10 mm/s from
    5 mm above the surface) touches it."""

    def validate(self, field="task_frame"):
        """Raises ValueError naming the field (`field`.rpy_deg[1], ...), its
        value and what is allowed."""
        real_vector(f"{field}.rpy_deg", self.rpy_deg, 3, at_least=-180.0,
                    at_most=180.0, units="deg")
        finite_real(f"{field}.turn_s", self.turn_s, above=0.0,
                    at_most=TASK_FRAME_MAX_TURN_S, units="s")

    def is_identity(self):
        """True when P = W (rpy_deg all zero): nothing is turned."""
        return all(float(angle) == 0.0 for angle in self.rpy_deg)

    def rotation_or_none(self):
        """R_WP, or None when P = W (so W-frame numbers are used exactly as
        configured)."""
        return None if self.is_identity() else self.rotation()

    def rotation(self):
        """R_WP (3x3 array)."""
        return RollPitchYaw(np.radians(np.asarray(
            self.rpy_deg, dtype=float))).ToRotationMatrix().matrix()


def smooth_step(u):
    """(s, ds/du, d2s/du2) of s(u) = 10u^3 - 15u^4 + 6u^5 on [0, 1], s = 0
    below and 1 above (zero derivatives outside)."""
    if u <= 0.0:
        return 0.0, 0.0, 0.0
    if u >= 1.0:
        return 1.0, 0.0, 0.0
    u2 = u * u
    return (u2 * u * (10.0 + u * (-15.0 + 6.0 * u)),
            30.0 * u2 * (1.0 - u) ** 2,
            60.0 * u * (1.0 - u) * (1.0 - 2.0 * u))


class TaskFrameTrajectory:
    """x_d(t) of `trajectory` read in the task frame P = (R_WP, p_W0) and
    turned into it over [0, turn_s] (the module docstring's equations)."""

    def __init__(self, trajectory, R_WP, p_W0, turn_s):
        if not callable(getattr(trajectory, "pose_and_derivatives", None)):
            raise ValueError(
                "TaskFrameTrajectory: trajectory must have a method "
                "pose_and_derivatives(t), got " + type(trajectory).__name__)
        self.trajectory = trajectory
        self.R_WP = _as_rotation(R_WP, "R_WP")
        self.p_W0 = _as_vector3(p_W0, "p_W0")
        self.turn_s = finite_real("TaskFrameTrajectory.turn_s", turn_s,
                                  above=0.0, units="s")
        angle_axis = RotationMatrix(self.R_WP).ToAngleAxis()
        self.angle_rad = float(angle_axis.angle())
        self.axis_W = np.array(angle_axis.axis(), dtype=float)
        k = self.axis_W
        K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]],
                      [-k[1], k[0], 0.0]])
        self._K, self._K2 = K, K @ K
        for array in (self.R_WP, self.p_W0, self.axis_W, self._K, self._K2):
            array.setflags(write=False)

    def turn(self, t):
        """(R(t), w_r(t), alpha_r(t)): the turn's rotation, angular velocity
        and acceleration in W at time t [s]."""
        s, s_u, s_uu = smooth_step(float(t) / self.turn_s)
        if s == 1.0:
            return self.R_WP, np.zeros(3), np.zeros(3)
        theta = self.angle_rad * s
        R = (np.eye(3) + math.sin(theta) * self._K
             + (1.0 - math.cos(theta)) * self._K2)
        rate = self.angle_rad / self.turn_s
        return (R, (rate * s_u) * self.axis_W,
                (rate / self.turn_s * s_uu) * self.axis_W)

    def pose_and_derivatives(self, t):
        """OperationalReference(p_d, R_d, [v_d; w_d], [a_d; alpha_d]) at t [s],
        in W."""
        p_i, R_i, xdot_i, xddot_i = self.trajectory.pose_and_derivatives(t)
        R, w_r, alpha_r = self.turn(t)
        r = R @ (np.asarray(p_i) - self.p_W0)
        v = R @ xdot_i[:3]
        w = R @ xdot_i[3:]
        a = R @ xddot_i[:3]
        alpha = R @ xddot_i[3:]
        if w_r.any() or alpha_r.any():
            w_r_x_r = cross3(w_r, r)
            v_d = v + w_r_x_r
            w_d = w + w_r
            a_d = (a + 2.0 * cross3(w_r, v) + cross3(alpha_r, r)
                   + cross3(w_r, w_r_x_r))
            alpha_d = alpha + alpha_r + cross3(w_r, w)
        else:
            v_d, w_d, a_d, alpha_d = v, w, a, alpha
        return OperationalReference(self.p_W0 + r, R @ R_i,
                                    np.concatenate([v_d, w_d]),
                                    np.concatenate([a_d, alpha_d]))


def make_task_trajectory(trajectory, task_frame, p_W0):
    """`trajectory` read in the TaskFrame `task_frame` about p_W0 (its start
    point): a TaskFrameTrajectory, or `trajectory` itself when P = W."""
    task_frame.validate()
    if task_frame.is_identity():
        return trajectory
    return TaskFrameTrajectory(trajectory, task_frame.rotation(), p_W0,
                               task_frame.turn_s)


# --------------------------------------------------------------------------
# Force profiles, for Drake's TrajectorySource.


@dataclasses.dataclass
class ForceProfile:
    """A desired contact force f_d(t) [N], the force the tool exerts on the
    environment, piecewise linear through (times_s[i], values_N[i]), in the
    frame it is given in (a force/motion controller's desired_force_P: the
    task frame P); f_d = values_N[0] before times_s[0] and values_N[-1]
    after times_s[-1], so one point is a constant."""

    times_s: list[float] = dataclasses.field(default_factory=lambda: [0.0])
    """[s], >= 0, strictly increasing, at least one."""

    values_N: list[list[float]] = dataclasses.field(
        default_factory=lambda: [[0.0, 0.0, 0.0]])
    """[fx, fy, fz] [N] at each time."""

    def validate(self, field="force_profile"):
        """Raises ValueError naming the field (`field`.times_s,
        `field`.values_N[1], ...), its value and what is allowed."""
        self._points(field)

    def _points(self, field="force_profile"):
        times = _increasing_times(f"{field}.times_s", self.times_s)
        values = _vectors3(f"{field}.values_N", self.values_N, len(times),
                           f"{field}.times_s", "N")
        return times, values


def force_profile_trajectory(profile, field="force_profile", R_WP=None):
    """The desired wrench [f_d(t); 0] [N, N m] in W as a 6-row
    PiecewisePolynomial (FirstOrderHold: f_d piecewise linear, zero moment),
    for a TrajectorySource feeding ParallelForceMotionController.f_d_W.

    Outside [start_time(), end_time()] Drake's value(t) clamps t to the range,
    so f_d is the first value before and the last value after (checked in
    tests/test_trajectories.py; EvalDerivative clamps t too, so the first
    derivative outside is the edge segment's slope, which TrajectorySource's
    default zero_derivatives_beyond_limits=True zeroes on its derivative
    ports). A single point gives a constant: it is duplicated 1 s later, as
    FirstOrderHold needs two breaks. With R_WP (a 3x3 rotation: the task
    frame's) the profile's values are read in P: f_d_W = R_WP f_i."""
    times, values = profile._points(field)
    if R_WP is not None:
        values = values @ _as_rotation(R_WP, "R_WP").T
    if len(times) == 1:
        times = np.array([times[0], times[0] + 1.0])
        values = np.vstack([values, values])
    wrenches = np.hstack([values, np.zeros_like(values)])
    return PiecewisePolynomial.FirstOrderHold(list(times), wrenches.T)


# --------------------------------------------------------------------------
# A recorded reference: what a run saves of its task, and reads back.

REFERENCE_LOG_KEYS = ("reference.p_WEd", "reference.R_WEd", "reference.xdot_d",
                      "reference.xddot_d")
"""The log keys of a sampled reference: p_WEd (3 x N) [m], R_WEd (9 x N, the
matrix row by row), xdot_d and xddot_d (6 x N), all in W."""


def reference_logs(trajectory, times):
    """{key: (times, samples)} of `trajectory` at `times` (REFERENCE_LOG_KEYS):
    what a run's log.npz keeps of its task, so that figures and metrics read
    the reference instead of building it again."""
    times = np.asarray(times, dtype=float)
    samples = [trajectory.pose_and_derivatives(t) for t in times]
    columns = (
        [s.p_WEd for s in samples], [np.reshape(s.R_WEd, 9) for s in samples],
        [s.xdot_d for s in samples], [s.xddot_d for s in samples])
    rows = (3, 9, 6, 6)
    return {key: (times, np.array(column, dtype=float).reshape(
                      times.size, n).T)
            for key, column, n in zip(REFERENCE_LOG_KEYS, columns, rows)}


class RecordedTrajectory:
    """A trajectory of recorded samples (reference_logs): pose_and_derivatives(t)
    is the sample at the last recorded time <= t (the first before it), so
    at the recorded times it is the reference that was run, exactly."""

    def __init__(self, logs):
        missing = [key for key in REFERENCE_LOG_KEYS if key not in logs]
        if missing:
            raise ValueError(f"a recorded reference needs the log keys "
                             f"{', '.join(REFERENCE_LOG_KEYS)}; missing "
                             f"{', '.join(missing)}")
        self.times = np.asarray(logs[REFERENCE_LOG_KEYS[0]][0], dtype=float)
        if self.times.size == 0:
            raise ValueError("a recorded reference needs one sample at least")
        self._p, R, self._v, self._a = (np.asarray(logs[key][1], dtype=float)
                                        for key in REFERENCE_LOG_KEYS)
        self._R = R.T.reshape(-1, 3, 3)

    @staticmethod
    def in_logs(logs):
        """Whether `logs` hold a recorded reference."""
        return all(key in logs for key in REFERENCE_LOG_KEYS)

    def _index(self, t):
        k = np.searchsorted(self.times, t + 1e-12, side="right") - 1
        return min(max(int(k), 0), self.times.size - 1)

    def pose_and_derivatives(self, t) -> OperationalReference:
        k = self._index(t)
        return OperationalReference(self._p[:, k].copy(), self._R[k].copy(),
                                    self._v[:, k].copy(), self._a[:, k].copy())
