"""drake_osc.math.trajectories: the circle (3.51)/(8.42), hold, waypoints and
force profiles, and their analytic derivatives."""

import dataclasses
import typing

import numpy as np
import pytest
from pydrake.common.yaml import yaml_load_typed
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_osc.math.trajectories import (
    Circle,
    CircleTrajectory,
    ForceProfile,
    Hold,
    HoldTrajectory,
    OperationalReference,
    TrajectoryConfig,
    Waypoints,
    WaypointsTrajectory,
    angular_velocity_and_acceleration_from_rpy,
    force_profile_trajectory,
    make_trajectory,
    polynomial_value_and_derivatives,
    quintic_hermite_coefficients,
    rpy_rate_matrix,
)

P_W0 = np.array([0.596, -0.150, 0.507])
R_W0 = np.diag([1.0, -1.0, -1.0])  # tool pointing down


def _circle(**fields):
    return CircleTrajectory(Circle(**fields), P_W0, R_W0)


def test_defaults_are_the_thesis_values():
    config = Circle()
    assert (config.amplitude_m, config.frequency_hz, config.axes,
            config.ramp_rate) == (0.05, 0.2, "xyz", 0.05)
    config.validate()


@pytest.mark.parametrize("axes", ["xyz", "xy"])
def test_starts_at_rest_at_the_initial_pose(axes):
    trajectory = _circle(axes=axes, frequency_hz=0.4)
    p_d, v_d, a_d = trajectory.evaluate(0.0)
    np.testing.assert_array_equal(p_d, P_W0)
    np.testing.assert_array_equal(v_d, np.zeros(3))
    np.testing.assert_array_equal(a_d, np.zeros(3))
    # Just after the start: |p - p0| ~ A r t^3, |v| ~ 3 A r t^2, |a| ~ 6 A r t.
    t = 1e-2
    p_d, v_d, a_d = trajectory.evaluate(t)
    A, r = 0.05, 0.05
    norm_s = 1.0 if axes == "xy" else np.sqrt(2.0)  # |s(0)| = |[0, 1, 1 or 0]|
    assert np.linalg.norm(p_d - P_W0) == pytest.approx(A * r * t**3 * norm_s,
                                                       rel=0.02)
    assert np.linalg.norm(v_d) == pytest.approx(3 * A * r * t**2 * norm_s, rel=0.02)
    assert np.linalg.norm(a_d) == pytest.approx(6 * A * r * t * norm_s, rel=0.02)
    # Before t = 0 it rests at p0 (a C^2 extension).
    np.testing.assert_array_equal(trajectory.evaluate(-1.0)[0], P_W0)


@pytest.mark.parametrize("axes", ["xyz", "xy"])
@pytest.mark.parametrize("t", [0.3, 1.7, 3.2, 6.0, 12.5])
def test_derivatives_match_finite_differences(axes, t):
    trajectory = _circle(axes=axes, frequency_hz=0.4)
    h = 1e-5
    p_plus, v_plus, _ = trajectory.evaluate(t + h)
    p_minus, v_minus, _ = trajectory.evaluate(t - h)
    _, v_d, a_d = trajectory.evaluate(t)
    # Central differences: truncation ~ h^2 |third derivative| ~ 1e-11 here.
    np.testing.assert_allclose(v_d, (p_plus - p_minus) / (2 * h), atol=1e-9)
    np.testing.assert_allclose(a_d, (v_plus - v_minus) / (2 * h), atol=1e-9)


def test_follows_the_thesis_formula_after_the_ramp():
    """After the ramp (r t^3 > 36): p_d = p0 + A [sin wt, cos wt, cos wt] (3.51)."""
    trajectory = _circle()
    w = 2 * np.pi * 0.2
    for t in [10.0, 11.3, 14.9]:
        p_d, v_d, a_d = trajectory.evaluate(t)
        s = np.array([np.sin(w * t), np.cos(w * t), np.cos(w * t)])
        np.testing.assert_allclose(p_d, P_W0 + 0.05 * s, atol=1e-15)
        np.testing.assert_allclose(
            v_d, 0.05 * w * np.array([np.cos(w * t), -np.sin(w * t),
                                      -np.sin(w * t)]), atol=1e-15)
        np.testing.assert_allclose(a_d, -0.05 * w**2 * s, atol=1e-15)
    # The peak speed of the circle: A w sqrt(1 + sin^2) <= 0.0889 m/s.
    speeds = [np.linalg.norm(trajectory.evaluate(t)[1])
              for t in np.linspace(10, 15, 501)]
    assert max(speeds) == pytest.approx(0.05 * w * np.sqrt(2), rel=1e-4)


def test_xy_circle_keeps_z_and_orientation_constant():
    trajectory = _circle(axes="xy", frequency_hz=0.4)
    for t in np.linspace(0.0, 10.0, 41):
        reference = trajectory.pose_and_derivatives(t)
        assert isinstance(reference, OperationalReference)
        assert reference.p_WEd[2] == P_W0[2]
        np.testing.assert_array_equal(reference.R_WEd, R_W0)
        assert reference.xdot_d.shape == (6,) and reference.xddot_d.shape == (6,)
        np.testing.assert_array_equal(reference.xdot_d[2:], np.zeros(4))
        np.testing.assert_array_equal(reference.xddot_d[2:], np.zeros(4))
    # After the ramp the xy radius is the amplitude.
    p_d = trajectory.evaluate(20.0)[0]
    assert np.hypot(*(p_d - P_W0)[:2]) == pytest.approx(0.05, rel=1e-12)


def test_pose_and_derivatives_stacks_linear_first():
    trajectory = _circle()
    p_d, v_d, a_d = trajectory.evaluate(2.5)
    reference = trajectory.pose_and_derivatives(2.5)
    np.testing.assert_array_equal(reference.p_WEd, p_d)
    np.testing.assert_array_equal(reference.xdot_d, np.concatenate([v_d, [0, 0, 0]]))
    np.testing.assert_array_equal(reference.xddot_d,
                                  np.concatenate([a_d, [0, 0, 0]]))


@pytest.mark.parametrize("field, value", [
    ("amplitude_m", -0.01),
    ("amplitude_m", float("nan")),
    ("frequency_hz", 0.0),
    ("frequency_hz", "0.2"),
    ("ramp_rate", -1.0),
    ("ramp_rate", float("inf")),
    ("axes", "xz"),
])
def test_validate_names_the_field_and_value(field, value):
    config = dataclasses.replace(Circle(), **{field: value})
    with pytest.raises(ValueError) as info:
        config.validate()
    message = str(info.value)
    assert field in message and repr(value) in message
    with pytest.raises(ValueError):
        CircleTrajectory(config, P_W0, R_W0)


def test_rejects_a_bad_initial_pose():
    with pytest.raises(ValueError, match="p_W0"):
        CircleTrajectory(Circle(), [0.0, 0.0], R_W0)
    with pytest.raises(ValueError, match="R_W0"):
        CircleTrajectory(Circle(), P_W0, 2.0 * np.eye(3))
    with pytest.raises(ValueError, match="R_W0"):
        CircleTrajectory(Circle(), P_W0, np.diag([1.0, 1.0, -1.0]))


def test_keeps_its_own_copies():
    config = Circle()
    p0 = P_W0.copy()
    trajectory = CircleTrajectory(config, p0, R_W0)
    config.amplitude_m = 1.0
    p0[0] = 10.0
    p_d = trajectory.evaluate(20.0)[0]
    assert np.linalg.norm(p_d - P_W0) < 0.05 * np.sqrt(3) + 1e-12


# --------------------------------------------------------------------------
# Circle: the new name, its validation field names, the factory.


def test_circle_is_the_old_config_and_the_factory_builds_it_unchanged():
    assert Circle is Circle
    config = Circle(axes="xy", frequency_hz=0.4)
    made = make_trajectory(config, P_W0, R_W0)
    assert type(made) is CircleTrajectory
    direct = CircleTrajectory(config, P_W0, R_W0)
    for t in [-1.0, 0.0, 0.3, 2.5, 7.1, 20.0]:
        for a, b in zip(made.pose_and_derivatives(t),
                        direct.pose_and_derivatives(t)):
            np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("field, value, allowed", [
    ("amplitude_m", -0.01, ">= 0 [m]"),
    ("frequency_hz", 0.0, "> 0 [Hz]"),
    ("ramp_rate", float("inf"), "> 0 [1/s^3]"),
    ("axes", "xz", "'xyz', 'xy'"),
])
def test_circle_validate_uses_the_scenario_field_names(field, value, allowed):
    config = dataclasses.replace(Circle(), **{field: value})
    with pytest.raises(ValueError, match=rf"^trajectory\.{field} = .*allowed"):
        config.validate()
    with pytest.raises(ValueError) as info:
        config.validate()
    assert allowed in str(info.value)


# --------------------------------------------------------------------------
# Hold.


def test_hold_stays_at_the_start_pose_at_rest():
    trajectory = make_trajectory(Hold(), P_W0, R_W0)
    assert type(trajectory) is HoldTrajectory
    for t in [-3.0, 0.0, 1e-9, 2.0, 1e4]:
        reference = trajectory.pose_and_derivatives(t)
        np.testing.assert_array_equal(reference.p_WEd, P_W0)
        np.testing.assert_array_equal(reference.R_WEd, R_W0)
        np.testing.assert_array_equal(reference.xdot_d, np.zeros(6))
        np.testing.assert_array_equal(reference.xddot_d, np.zeros(6))
    # The returned arrays are copies: changing one changes nothing.
    trajectory.pose_and_derivatives(0.0).p_WEd[0] = 5.0
    np.testing.assert_array_equal(trajectory.pose_and_derivatives(0.0).p_WEd,
                                  P_W0)


# --------------------------------------------------------------------------
# The pure math of the waypoints.


def test_quintic_hermite_coefficients_meet_both_ends():
    rng = np.random.default_rng(7)
    for duration in [0.01, 0.7, 3.0]:
        y0, v0, a0, y1, v1, a1 = rng.normal(size=(6, 4))
        c = quintic_hermite_coefficients(y0, v0, a0, y1, v1, a1, duration)
        assert c.shape == (6, 4)
        for tau, expected in [(0.0, (y0, v0, a0)), (duration, (y1, v1, a1))]:
            got = polynomial_value_and_derivatives(c, tau)
            for g, e in zip(got, expected):
                np.testing.assert_allclose(g, e, rtol=0, atol=1e-9)
    # Scalars too; rest to rest over h: the minimum-jerk profile, whose middle
    # is half way with the peak speed 15/8 (y1 - y0) / h.
    c = quintic_hermite_coefficients(0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 4.0)
    y, dy, ddy = polynomial_value_and_derivatives(c, 2.0)
    assert (float(y), float(dy), float(ddy)) == pytest.approx(
        (1.0, 15 / 8 * 2.0 / 4.0, 0.0), abs=1e-14)
    with pytest.raises(ValueError, match="duration"):
        quintic_hermite_coefficients(0, 0, 0, 1, 0, 0, 0.0)


def test_polynomial_value_and_derivatives_matches_numpy():
    c = np.array([0.3, -1.0, 2.0, 0.5, -0.25, 0.125])
    poly = np.polynomial.Polynomial(c)
    for tau in [-1.3, 0.0, 0.4, 2.2]:
        y, dy, ddy = polynomial_value_and_derivatives(c, tau)
        assert float(y) == pytest.approx(poly(tau), rel=1e-14, abs=1e-14)
        assert float(dy) == pytest.approx(poly.deriv(1)(tau), rel=1e-14,
                                          abs=1e-14)
        assert float(ddy) == pytest.approx(poly.deriv(2)(tau), rel=1e-14,
                                           abs=1e-14)


def test_rpy_rates_give_drakes_angular_velocity_and_acceleration():
    rng = np.random.default_rng(3)
    for _ in range(50):
        rpy = rng.uniform(-1.4, 1.4, 3)  # |pitch| < pi/2: Drake's inverse exists
        rpy_dot, rpy_ddot = rng.normal(size=(2, 3))
        omega, alpha = angular_velocity_and_acceleration_from_rpy(
            rpy, rpy_dot, rpy_ddot)
        drake_rpy = RollPitchYaw(rpy)
        np.testing.assert_allclose(
            omega, drake_rpy.CalcAngularVelocityInParentFromRpyDt(rpy_dot),
            rtol=0, atol=1e-13)
        np.testing.assert_allclose(rpy_rate_matrix(rpy) @ rpy_dot, omega,
                                   rtol=0, atol=1e-15)
        # Drake's inverse map, from alpha back to rpy'': must give rpy_ddot.
        np.testing.assert_allclose(
            drake_rpy.CalcRpyDDtFromRpyDtAndAngularAccelInParent(rpy_dot, alpha),
            rpy_ddot, rtol=0, atol=1e-9)


# --------------------------------------------------------------------------
# Waypoints.

WAYPOINTS = Waypoints(
    times_s=[1.0, 2.5, 3.0, 5.0],
    offsets_m=[[0.05, 0.0, 0.0], [0.05, 0.05, 0.02], [0.0, 0.05, -0.01],
               [0.0, 0.0, 0.0]],
    rpy_offsets_deg=[[10.0, 0.0, 0.0], [10.0, -20.0, 30.0], [0.0, 15.0, -40.0],
                     [5.0, 5.0, 5.0]])


def _waypoints(config=WAYPOINTS):
    return WaypointsTrajectory(config, P_W0, R_W0)


def _log(R):
    """The rotation vector (angle * axis) of R."""
    angle_axis = RotationMatrix(R).ToAngleAxis()
    return angle_axis.angle() * angle_axis.axis()


def _rpy_offset(rpy_deg):
    return RollPitchYaw(np.radians(rpy_deg)).ToRotationMatrix().matrix()


def test_waypoints_pass_through_every_waypoint_from_the_start_pose():
    trajectory = make_trajectory(WAYPOINTS, P_W0, R_W0)
    assert type(trajectory) is WaypointsTrajectory
    np.testing.assert_array_equal(trajectory.knot_times, [0.0, 1.0, 2.5, 3.0, 5.0])
    start = trajectory.pose_and_derivatives(0.0)
    np.testing.assert_array_equal(start.p_WEd, P_W0)
    np.testing.assert_allclose(start.R_WEd, R_W0, rtol=0, atol=1e-15)
    for t, offset, rpy_deg in zip(WAYPOINTS.times_s, WAYPOINTS.offsets_m,
                                  WAYPOINTS.rpy_offsets_deg):
        reference = trajectory.pose_and_derivatives(t)
        np.testing.assert_allclose(reference.p_WEd, P_W0 + offset, rtol=0,
                                   atol=1e-15)
        # The offset rotation is applied in W: R_WEd = R_rpy R_W0.
        np.testing.assert_allclose(reference.R_WEd, _rpy_offset(rpy_deg) @ R_W0,
                                   rtol=0, atol=1e-14)
    # The interpolation does not stop at the interior waypoints.
    for t in WAYPOINTS.times_s[:-1]:
        assert np.linalg.norm(trajectory.pose_and_derivatives(t).xdot_d) > 0.01


def test_waypoints_rest_at_the_first_and_last_waypoint_and_beyond():
    trajectory = _waypoints()
    first, last = trajectory.pose_and_derivatives(0.0), \
        trajectory.pose_and_derivatives(5.0)
    for t in [-10.0, -1e-9, 0.0]:
        reference = trajectory.pose_and_derivatives(t)
        for a, b in zip(reference, first):
            np.testing.assert_array_equal(a, b)
    for t in [5.0, 5.0 + 1e-9, 7.0, 1e3]:
        reference = trajectory.pose_and_derivatives(t)
        for a, b in zip(reference, last):
            np.testing.assert_array_equal(a, b)
    for reference in (first, last):
        np.testing.assert_array_equal(reference.xdot_d, np.zeros(6))
        np.testing.assert_array_equal(reference.xddot_d, np.zeros(6))
    # The polynomials themselves (the limits from inside) are at rest there.
    coefficients = trajectory.segment_coefficients
    h_last = trajectory.knot_times[-1] - trajectory.knot_times[-2]
    for c, tau in [(coefficients[0], 0.0), (coefficients[-1], h_last)]:
        _, dy, ddy = polynomial_value_and_derivatives(c, tau)
        np.testing.assert_allclose(dy, np.zeros(6), rtol=0, atol=1e-13)
        np.testing.assert_allclose(ddy, np.zeros(6), rtol=0, atol=1e-12)
    # Near the ends |v| ~ |jerk| e^2 / 2 and |a| ~ |jerk| e (not ~ e, ~ 1).
    for t in [1e-4, 5.0 - 1e-4]:
        reference = trajectory.pose_and_derivatives(t)
        assert np.abs(reference.xdot_d).max() < 1e-6
        assert np.abs(reference.xddot_d).max() < 1e-2


def test_waypoints_are_c2_at_the_interior_knots():
    trajectory = _waypoints()
    times = trajectory.knot_times
    coefficients = trajectory.segment_coefficients
    for k in range(1, len(times) - 1):
        left = polynomial_value_and_derivatives(coefficients[k - 1],
                                                times[k] - times[k - 1])
        right = polynomial_value_and_derivatives(coefficients[k], 0.0)
        for order, tol in [(0, 1e-14), (1, 1e-12), (2, 1e-10)]:
            np.testing.assert_allclose(left[order], right[order], rtol=0,
                                       atol=tol, err_msg=f"knot {k} order {order}")
        # Through the public interface: the limits from both sides agree, up to
        # |jerk| e for the acceleration.
        e = 1e-9
        before = trajectory.pose_and_derivatives(times[k] - e)
        after = trajectory.pose_and_derivatives(times[k] + e)
        np.testing.assert_allclose(before.p_WEd, after.p_WEd, rtol=0, atol=1e-9)
        np.testing.assert_allclose(before.R_WEd, after.R_WEd, rtol=0, atol=1e-8)
        np.testing.assert_allclose(before.xdot_d, after.xdot_d, rtol=0,
                                   atol=1e-7)
        np.testing.assert_allclose(before.xddot_d, after.xddot_d, rtol=0,
                                   atol=1e-6)
    # The jerk does jump at a knot (the interpolation is C^2, not C^3): a
    # check that the one-sided evaluation above really compares two pieces.
    jerk_left = 6 * coefficients[0][3] + 24 * coefficients[0][4] * times[1] \
        + 60 * coefficients[0][5] * times[1] ** 2
    jerk_right = 6 * coefficients[1][3]
    assert np.abs(jerk_left - jerk_right).max() > 1e-3


def test_waypoints_interior_rates_are_the_c2_cubic_splines():
    trajectory = _waypoints()
    spline = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
        list(trajectory.knot_times), trajectory.knot_samples.T, np.zeros((6, 1)),
        np.zeros((6, 1)))
    for k, t in enumerate(trajectory.knot_times[1:-1], start=1):
        y, dy, ddy = trajectory.coordinates_and_derivatives(t)
        np.testing.assert_allclose(dy, spline.EvalDerivative(t, 1).ravel(),
                                   rtol=0, atol=1e-12)
        np.testing.assert_allclose(ddy, spline.EvalDerivative(t, 2).ravel(),
                                   rtol=0, atol=1e-10)


def _finite_difference_times(trajectory):
    knots = trajectory.knot_times
    return np.concatenate([np.linspace(-0.5, 6.0, 131), knots, knots + 1e-3,
                           knots - 1e-3, knots + 1e-5, knots - 1e-5])


def test_waypoints_derivatives_match_finite_differences():
    """v = dp/dt, a = dv/dt, w = log(R(t+h) R(t-h)^T) / 2h, alpha = dw/dt.

    h = 1e-6: truncation ~ h^2 |snap| and rounding ~ 1e-16 / h stay < 1e-9
    (the scales: |v| ~ 0.1 m/s, |a| ~ 0.2 m/s^2, |w| ~ 3 rad/s, |alpha| ~ 6
    rad/s^2; a wrong term is off by ~ 1). Exactly at a knot the jerk jumps, so
    the central difference D(h) of v (or w) is off by h |jump| / 4 + O(h^2):
    there the Richardson value 2 D(H/2) - D(H) is compared instead, with
    H = 1e-5 (its rounding ~ 3e-16 / H, its truncation ~ H^2 |snap| / 24)."""
    trajectory = _waypoints()
    h = 1e-6

    def central(f, t, step):
        return (f(t + step) - f(t - step)) / (2 * step)

    def translation_rate(t):
        return trajectory.pose_and_derivatives(t).xdot_d[:3]

    def rotation_rate(t):
        return trajectory.pose_and_derivatives(t).xdot_d[3:]

    checked_rotation = 0
    for t in _finite_difference_times(trajectory):
        at_knot = np.min(np.abs(trajectory.knot_times - t)) < 1e-12
        before = trajectory.pose_and_derivatives(t - h)
        now = trajectory.pose_and_derivatives(t)
        after = trajectory.pose_and_derivatives(t + h)
        a_fd, alpha_fd = (central(f, t, h) for f in (translation_rate,
                                                      rotation_rate))
        if at_knot:
            H = 1e-5
            a_fd, alpha_fd = (2 * central(f, t, H / 2) - central(f, t, H)
                              for f in (translation_rate, rotation_rate))
        np.testing.assert_allclose(now.xdot_d[:3],
                                   (after.p_WEd - before.p_WEd) / (2 * h),
                                   rtol=0, atol=1e-9, err_msg=f"v at t={t}")
        np.testing.assert_allclose(now.xddot_d[:3], a_fd, rtol=0, atol=1e-8,
                                   err_msg=f"a at t={t}")
        np.testing.assert_allclose(now.xdot_d[3:],
                                   _log(after.R_WEd @ before.R_WEd.T) / (2 * h),
                                   rtol=0, atol=1e-8, err_msg=f"w at t={t}")
        np.testing.assert_allclose(now.xddot_d[3:], alpha_fd, rtol=0, atol=1e-8,
                                   err_msg=f"alpha at t={t}")
        np.testing.assert_allclose(now.R_WEd.T @ now.R_WEd, np.eye(3), rtol=0,
                                   atol=1e-14)
        checked_rotation += np.linalg.norm(now.xdot_d[3:]) > 0.1
    assert checked_rotation > 50  # the orientation really moves


def test_the_edot_term_of_alpha_matters_here():
    """Without E' rpy' the angular acceleration would be off by > 0.1 rad/s^2
    somewhere on this path: the check above can fail."""
    trajectory = _waypoints()
    worst = 0.0
    for t in np.linspace(0.0, 5.0, 201):
        y, dy, ddy = trajectory.coordinates_and_derivatives(t)
        _, alpha = angular_velocity_and_acceleration_from_rpy(y[3:], dy[3:],
                                                              ddy[3:])
        worst = max(worst, np.abs(alpha - rpy_rate_matrix(y[3:]) @ ddy[3:]).max())
    assert worst > 0.1


def test_waypoints_without_rpy_keep_the_start_orientation_exactly():
    config = Waypoints(times_s=[0.0, 2.0], offsets_m=[[0, 0, 0], [0.0, 0.0, 0.1]])
    trajectory = _waypoints(config)
    np.testing.assert_array_equal(trajectory.knot_times, [0.0, 2.0])  # no prepend
    for t in np.linspace(-1.0, 3.0, 17):
        reference = trajectory.pose_and_derivatives(t)
        np.testing.assert_array_equal(reference.R_WEd, R_W0)
        np.testing.assert_array_equal(reference.xdot_d[3:], np.zeros(3))
        np.testing.assert_array_equal(reference.xddot_d[3:], np.zeros(3))
        np.testing.assert_array_equal(reference.p_WEd[:2], P_W0[:2])
    # One segment, rest to rest: the minimum-jerk profile.
    middle = trajectory.pose_and_derivatives(1.0)
    assert middle.p_WEd[2] == pytest.approx(P_W0[2] + 0.05, abs=1e-15)
    assert middle.xdot_d[2] == pytest.approx(15 / 8 * 0.1 / 2.0, rel=1e-13)
    assert middle.xddot_d[2] == pytest.approx(0.0, abs=1e-14)


def test_one_waypoint_at_zero_is_a_hold():
    trajectory = _waypoints(Waypoints(times_s=[0.0], offsets_m=[[0.0, 0.0, 0.0]]))
    for t in [-1.0, 0.0, 3.0]:
        reference = trajectory.pose_and_derivatives(t)
        np.testing.assert_array_equal(reference.p_WEd, P_W0)
        np.testing.assert_array_equal(reference.R_WEd, R_W0)
        np.testing.assert_array_equal(reference.xdot_d, np.zeros(6))
        np.testing.assert_array_equal(reference.xddot_d, np.zeros(6))


def test_waypoints_keep_their_own_copies():
    config = Waypoints(times_s=[1.0], offsets_m=[[0.1, 0.0, 0.0]])
    p0 = P_W0.copy()
    trajectory = WaypointsTrajectory(config, p0, R_W0)
    config.offsets_m[0][0] = 9.0
    p0[0] = 10.0
    np.testing.assert_allclose(trajectory.pose_and_derivatives(2.0).p_WEd,
                               P_W0 + [0.1, 0.0, 0.0], rtol=0, atol=1e-15)


@pytest.mark.parametrize("fields, match", [
    (dict(times_s=[], offsets_m=[]), r"^trajectory\.times_s = \[\]: allowed"),
    (dict(times_s="1.0", offsets_m=[[0, 0, 0]]), r"^trajectory\.times_s = '1\.0'"),
    (dict(times_s=[-1.0], offsets_m=[[0, 0, 0]]), r"^trajectory\.times_s\[0\] = -1\.0"),
    (dict(times_s=[1.0, float("nan")], offsets_m=[[0, 0, 0]] * 2),
     r"^trajectory\.times_s\[1\] = nan"),
    (dict(times_s=[1.0, 2.0, 2.0], offsets_m=[[0, 0, 0]] * 3),
     r"^trajectory\.times_s\[2\] = 2\.0 .*strictly increasing"),
    (dict(times_s=[1.0, 2.0], offsets_m=[[0, 0, 0]]),
     r"^trajectory\.offsets_m has 1 entries: .*trajectory\.times_s \(2\)"),
    (dict(times_s=[1.0, 2.0, 3.0], offsets_m=[[0, 0, 0], [0, 0, 0], [0, 0]]),
     r"^trajectory\.offsets_m\[2\] = \[0, 0\] has 2 values"),
    (dict(times_s=[1.0, 2.0], offsets_m=[[0, 0, 0], [0, float("inf"), 0]]),
     r"^trajectory\.offsets_m\[1\]\[1\] = inf"),
    (dict(times_s=[0.0, 2.0], offsets_m=[[0, 0, 0.1], [0, 0, 0]]),
     r"^trajectory\.offsets_m\[0\] = \[0\.0, 0\.0, 0\.1\]: allowed \[0, 0, 0\] "
     r"\[m\] when trajectory\.times_s\[0\] = 0"),
    (dict(times_s=[1.0, 2.0], offsets_m=[[0, 0, 0]] * 2,
          rpy_offsets_deg=[[0, 0, 0]]), r"^trajectory\.rpy_offsets_deg has 1"),
    (dict(times_s=[1.0, 2.0], offsets_m=[[0, 0, 0]] * 2,
          rpy_offsets_deg=[[0, 0, 0], [0, "x", 0]]),
     r"^trajectory\.rpy_offsets_deg\[1\]\[1\] = 'x'"),
    (dict(times_s=[0.0, 2.0], offsets_m=[[0, 0, 0]] * 2,
          rpy_offsets_deg=[[0, 5, 0], [0, 0, 0]]),
     r"^trajectory\.rpy_offsets_deg\[0\] = .*when trajectory\.times_s\[0\] = 0"),
])
def test_waypoints_validate_names_the_field(fields, match):
    config = Waypoints(**fields)
    with pytest.raises(ValueError, match=match):
        config.validate()
    with pytest.raises(ValueError, match=match):
        WaypointsTrajectory(config, P_W0, R_W0)


def test_make_trajectory_rejects_other_types():
    with pytest.raises(ValueError, match="allowed Circle, Waypoints, Hold"):
        make_trajectory({"amplitude_m": 0.05}, P_W0, R_W0)


def test_trajectory_config_reads_from_yaml():
    @dataclasses.dataclass
    class Holder:
        trajectory: TrajectoryConfig = dataclasses.field(default_factory=Circle)

    assert typing.get_args(TrajectoryConfig)[0] is Circle
    untagged = yaml_load_typed(schema=Holder, data="trajectory: {amplitude_m: 0.1}")
    assert untagged.trajectory == Circle(amplitude_m=0.1)
    tagged = yaml_load_typed(schema=Holder, data="trajectory: !Circle {axes: xy}")
    assert tagged.trajectory == Circle(axes="xy")
    assert yaml_load_typed(schema=Holder,
                           data="trajectory: !Hold {}").trajectory == Hold()
    waypoints = yaml_load_typed(schema=Holder, data=(
        "trajectory: !Waypoints\n"
        "  times_s: [1, 2.5]\n"
        "  offsets_m: [[0.05, 0, 0], [0, 0.05, 0]]\n")).trajectory
    assert waypoints == Waypoints(times_s=[1.0, 2.5],
                                  offsets_m=[[0.05, 0.0, 0.0], [0.0, 0.05, 0.0]])
    waypoints.validate()


# --------------------------------------------------------------------------
# Force profiles.


def test_force_profile_is_linear_between_and_holds_outside_its_knots():
    profile = ForceProfile(times_s=[1.0, 3.0, 4.0],
                           values_N=[[0.0, 0.0, -5.0], [2.0, 0.0, -10.0],
                                     [2.0, 1.0, -10.0]])
    trajectory = force_profile_trajectory(profile)
    assert trajectory.rows() == 6 and trajectory.cols() == 1
    expected = {
        -2.0: [0.0, 0.0, -5.0], 0.0: [0.0, 0.0, -5.0],     # before: the first
        1.0: [0.0, 0.0, -5.0], 2.0: [1.0, 0.0, -7.5],      # at, between
        2.5: [1.5, 0.0, -8.75], 3.0: [2.0, 0.0, -10.0],
        3.25: [2.0, 0.25, -10.0], 4.0: [2.0, 1.0, -10.0],
        4.5: [2.0, 1.0, -10.0], 100.0: [2.0, 1.0, -10.0],  # after: the last
    }
    expected = {t: value + [0.0, 0.0, 0.0] for t, value in expected.items()}
    for t, value in expected.items():  # [f_d; zero moment]
        np.testing.assert_allclose(trajectory.value(t).ravel(), value, rtol=0,
                                   atol=1e-14, err_msg=f"t = {t}")
    # Fed to TrajectorySource, the same values come out of the diagram port.
    source = TrajectorySource(trajectory)
    context = source.CreateDefaultContext()
    for t, value in expected.items():
        context.SetTime(t)
        np.testing.assert_allclose(source.get_output_port().Eval(context), value,
                                   rtol=0, atol=1e-14)


def test_a_single_point_force_profile_is_constant():
    trajectory = force_profile_trajectory(
        ForceProfile(times_s=[2.0], values_N=[[0.0, 0.0, -8.0]]))
    for t in [-1.0, 0.0, 2.0, 2.5, 3.0, 50.0]:
        np.testing.assert_array_equal(trajectory.value(t).ravel(),
                                      [0.0, 0.0, -8.0, 0.0, 0.0, 0.0])
        np.testing.assert_array_equal(trajectory.EvalDerivative(t, 1).ravel(),
                                      np.zeros(6))


@pytest.mark.parametrize("fields, match", [
    (dict(times_s=[], values_N=[]), r"^force_profile\.times_s = \[\]"),
    (dict(times_s=[1.0, 0.5], values_N=[[0, 0, 0]] * 2),
     r"^force_profile\.times_s\[1\] = 0\.5 .*strictly increasing"),
    (dict(times_s=[-0.1], values_N=[[0, 0, 0]]), r"^force_profile\.times_s\[0\]"),
    (dict(times_s=[0.0, 1.0], values_N=[[0, 0, 0]]),
     r"^force_profile\.values_N has 1 entries"),
    (dict(times_s=[0.0, 1.0], values_N=[[0, 0, 0], [0, 0, float("nan")]]),
     r"^force_profile\.values_N\[1\]\[2\] = nan"),
    (dict(times_s=[0.0], values_N=[[1.0, 2.0]]),
     r"^force_profile\.values_N\[0\] = \[1\.0, 2\.0\] has 2 values"),
])
def test_force_profile_validate_names_the_field(fields, match):
    profile = ForceProfile(**fields)
    with pytest.raises(ValueError, match=match):
        profile.validate()
    with pytest.raises(ValueError, match=match):
        force_profile_trajectory(profile)
    with pytest.raises(ValueError, match=match.replace("force_profile",
                                                       r"controller\.force")):
        profile.validate("controller.force")
