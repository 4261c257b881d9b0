"""The thesis' desired task trajectories, with analytic derivatives.

Math only: the controllers call CircleTrajectory.evaluate(t) (or
pose_and_derivatives(t), the 6-vector form) at each tick.

The circle of (3.51), (4.33), (5.54) (axes "xyz") and (8.42), (9.30) (axes "xy"):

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
"""

import dataclasses
import math
from typing import NamedTuple

import numpy as np

CIRCLE_AXES = ("xyz", "xy")


@dataclasses.dataclass
class CircleTrajectoryConfig:
    """The circle (3.51)/(8.42). Defaults: the thesis' 50 mm, 0.2 Hz, 0.05 s^-3."""

    amplitude_m: float = 0.05
    """Radius A of the sinusoids [m], >= 0 (the thesis: 50.0 mm)."""

    frequency_hz: float = 0.2
    """f [Hz], > 0: 0.2 Hz in (3.51)/(4.33), 0.4 Hz in (5.54)/(8.42)."""

    axes: str = "xyz"
    """"xyz": x = A sin, y = A cos, z = A cos (3.51); "xy": z constant (8.42)."""

    ramp_rate: float = 0.05
    """r in the start ramp 1 - exp(-r t^3) [1/s^3], > 0 (the thesis: 0.05)."""

    def validate(self):
        """Raises ValueError naming the field, its value and what is allowed."""
        _check_real("amplitude_m", self.amplitude_m, "a finite number >= 0 [m]",
                    lambda v: v >= 0.0)
        _check_real("frequency_hz", self.frequency_hz, "a finite number > 0 [Hz]",
                    lambda v: v > 0.0)
        _check_real("ramp_rate", self.ramp_rate, "a finite number > 0 [1/s^3]",
                    lambda v: v > 0.0)
        if self.axes not in CIRCLE_AXES:
            raise ValueError(f"CircleTrajectoryConfig.axes = {self.axes!r} is not "
                             f"allowed; use one of {', '.join(CIRCLE_AXES)}")


def _check_real(name, value, allowed, condition):
    ok = (isinstance(value, (int, float, np.floating, np.integer))
          and not isinstance(value, bool) and math.isfinite(value)
          and condition(float(value)))
    if not ok:
        raise ValueError(f"CircleTrajectoryConfig.{name} = {value!r} is not "
                         f"allowed; it must be {allowed}")


class OperationalReference(NamedTuple):
    """x_d at one time: p_WEd [m], R_WEd, xdot_d = [v_d; 0], xddot_d = [a_d; 0]."""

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


class CircleTrajectory:
    """x_d(t) of (3.51)/(4.33)/(5.54)/(8.42) around p_W0, holding R_W0."""

    def __init__(self, config, p_W0, R_W0):
        config.validate()
        self.config = dataclasses.replace(config)
        self.p_W0 = _as_vector3(p_W0, "p_W0")
        self.R_W0 = _as_rotation(R_W0, "R_W0")
        self.p_W0.setflags(write=False)
        self.R_W0.setflags(write=False)
        self._omega = 2.0 * math.pi * config.frequency_hz
        self._z_on = 1.0 if config.axes == "xyz" else 0.0

    def evaluate(self, t):
        """(p_d [m], v_d [m/s], a_d [m/s^2]) at time t [s], by the product rule.

        p_d = p_0 + A s rho, v_d = A (s' rho + s rho'),
        a_d = A (s'' rho + 2 s' rho' + s rho''), with rho' = 3 r t^2 exp(-r t^3),
        rho'' = (6 r t - 9 r^2 t^4) exp(-r t^3).
        """
        t = float(t)
        if t <= 0.0:
            return self.p_W0.copy(), np.zeros(3), np.zeros(3)
        A, w, r = self.config.amplitude_m, self._omega, self.config.ramp_rate
        decay = math.exp(-r * t**3)
        rho = 1.0 - decay
        rho_dot = 3.0 * r * t**2 * decay
        rho_ddot = (6.0 * r * t - 9.0 * r**2 * t**4) * decay
        sin_wt, cos_wt = math.sin(w * t), math.cos(w * t)
        z = self._z_on
        s = np.array([sin_wt, cos_wt, z * cos_wt])
        s_dot = w * np.array([cos_wt, -sin_wt, -z * sin_wt])
        s_ddot = -w**2 * s
        p_d = self.p_W0 + A * rho * s
        v_d = A * (s_dot * rho + s * rho_dot)
        a_d = A * (s_ddot * rho + 2.0 * s_dot * rho_dot + s * rho_ddot)
        return p_d, v_d, a_d

    def pose_and_derivatives(self, t):
        """OperationalReference(p_d, R_W0, [v_d; 0], [a_d; 0]) at time t [s]."""
        p_d, v_d, a_d = self.evaluate(t)
        zero = np.zeros(3)
        return OperationalReference(p_d, self.R_W0.copy(),
                                    np.concatenate([v_d, zero]),
                                    np.concatenate([a_d, zero]))
