"""drake_osc.math.trajectories: the circle (3.51)/(8.42) and its analytic derivatives."""

import dataclasses

import numpy as np
import pytest

from drake_osc.math.trajectories import (
    CircleTrajectory,
    CircleTrajectoryConfig,
    OperationalReference,
)

P_W0 = np.array([0.596, -0.150, 0.507])
R_W0 = np.diag([1.0, -1.0, -1.0])  # tool pointing down


def _circle(**fields):
    return CircleTrajectory(CircleTrajectoryConfig(**fields), P_W0, R_W0)


def test_defaults_are_the_thesis_values():
    config = CircleTrajectoryConfig()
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
    config = dataclasses.replace(CircleTrajectoryConfig(), **{field: value})
    with pytest.raises(ValueError) as info:
        config.validate()
    message = str(info.value)
    assert field in message and repr(value) in message
    with pytest.raises(ValueError):
        CircleTrajectory(config, P_W0, R_W0)


def test_rejects_a_bad_initial_pose():
    with pytest.raises(ValueError, match="p_W0"):
        CircleTrajectory(CircleTrajectoryConfig(), [0.0, 0.0], R_W0)
    with pytest.raises(ValueError, match="R_W0"):
        CircleTrajectory(CircleTrajectoryConfig(), P_W0, 2.0 * np.eye(3))
    with pytest.raises(ValueError, match="R_W0"):
        CircleTrajectory(CircleTrajectoryConfig(), P_W0, np.diag([1.0, 1.0, -1.0]))


def test_keeps_its_own_copies():
    config = CircleTrajectoryConfig()
    p0 = P_W0.copy()
    trajectory = CircleTrajectory(config, p0, R_W0)
    config.amplitude_m = 1.0
    p0[0] = 10.0
    p_d = trajectory.evaluate(20.0)[0]
    assert np.linalg.norm(p_d - P_W0) < 0.05 * np.sqrt(3) + 1e-12
