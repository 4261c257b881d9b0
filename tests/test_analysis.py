"""Signal analysis used by the experiments, on signals with known answers."""

import numpy as np
import pytest

from drake_osc.math.signals import (band_rms, high_frequency_rms,
                                    reversal_times,
                                   lag_at_frequency_s, rms_error)

DT = 1e-3
T = np.arange(0, 10, DT)


def test_rms_error_of_a_constant_offset():
    truth = np.sin(T)
    assert rms_error(truth + 0.3, truth) == pytest.approx(0.3)


@pytest.mark.parametrize("delay", [0.0, 0.004, 0.0125])
def test_lag_of_a_delayed_sinusoid(delay):
    truth = np.sin(2 * np.pi * 0.5 * T)
    delayed = np.sin(2 * np.pi * 0.5 * (T - delay))
    assert lag_at_frequency_s(delayed, truth, DT, 0.5)[0] == pytest.approx(
        delay, abs=1e-6)
    leading = np.sin(2 * np.pi * 0.5 * (T + delay))
    assert lag_at_frequency_s(leading, truth, DT, 0.5)[0] == pytest.approx(
        -delay, abs=1e-6)


def test_high_frequency_rms_separates_the_bands():
    slow = 2.0 * np.sin(2 * np.pi * 1.0 * T)
    fast = 0.1 * np.sin(2 * np.pi * 120.0 * T)
    rms = high_frequency_rms(slow + fast, DT, 50.0)[0]
    assert rms == pytest.approx(0.1 / np.sqrt(2), rel=1e-6)
    assert high_frequency_rms(slow, DT, 50.0)[0] < 1e-10


def test_band_rms_puts_each_sine_in_its_band():
    signal = (2.0 * np.sin(2 * np.pi * 25.0 * T)
              + 0.5 * np.sin(2 * np.pi * 100.0 * T) + 3.0)  # the mean drops
    rms = band_rms(signal, DT, (0.5, 20.0, 30.0, 60.0, 200.0))[0]
    assert rms == pytest.approx([0.0, 2.0 / np.sqrt(2), 0.0,
                                 0.5 / np.sqrt(2)], abs=1e-9)
    assert np.sum(rms ** 2) == pytest.approx(
        high_frequency_rms(signal, DT, 0.0)[0] ** 2)


def test_lag_at_frequency_ignores_a_bias_and_noise():
    t = np.arange(0, 20, DT)  # two periods of 0.1 Hz
    truth = np.sin(2 * np.pi * 0.1 * t)
    rng = np.random.default_rng(0)
    estimate = (np.sin(2 * np.pi * 0.1 * (t - 0.003)) + 0.3
                + 0.01 * rng.standard_normal(t.size))
    assert lag_at_frequency_s(estimate, truth, DT, 0.1)[0] == pytest.approx(
        0.003, abs=5e-4)
    still = np.zeros_like(t)
    assert np.isnan(lag_at_frequency_s(still + 1e-3 * estimate, still + 1e-4 * truth,
                                       DT, 0.1, min_amplitude=0.01)[0])


def test_judged_lag_keeps_the_sign_and_judges_only_small_errors():
    """A late estimate has a positive lag, an early one a negative (a lead,
    kept as such); a joint whose error at f0 is not small against its
    motion, or that hardly moves, is not judged; both amplitudes come back."""
    from drake_osc.math import signals

    dt, f0 = 1e-3, 0.5
    t = np.arange(0.0, 4.0, dt)  # two whole periods
    truth = np.vstack([np.sin(2 * np.pi * f0 * t)] * 3 + [1e-4 * np.sin(
        2 * np.pi * f0 * t)])
    late = np.sin(2 * np.pi * f0 * (t - 0.002))
    early = np.sin(2 * np.pi * f0 * (t + 0.003))
    wrong = 0.5 * np.sin(2 * np.pi * f0 * t)     # a 50 % error at f0
    estimate = np.vstack([late, early, wrong, truth[3]])
    lag = signals.judged_lag(estimate, truth, dt, f0, min_amplitude=0.01)
    np.testing.assert_allclose(lag.lag_s[:2], [0.002, -0.003], atol=1e-6)
    assert list(lag.judged) == [True, True, False, False]
    assert np.isnan(lag.lag_s[2]) and np.isnan(lag.lag_s[3])
    np.testing.assert_allclose(lag.truth_amplitude[:3], 1.0, rtol=1e-6)
    np.testing.assert_allclose(lag.error_amplitude[2], 0.5, rtol=1e-6)


def test_reversal_times_see_the_motion_not_its_vibration():
    t = np.arange(0.0, 2.0, DT)
    motion = np.sin(2.0 * np.pi * 0.5 * t)  # reverses at 1 s (and 0, 2 s)
    vibration = 0.2 * np.sin(2.0 * np.pi * 25.0 * t)
    raw = np.flatnonzero(np.diff(np.sign(motion + vibration)) != 0)
    assert raw.size > 3  # the vibration crosses zero near each reversal
    reversals = reversal_times(t, motion + vibration, 0.04)
    assert reversals.size == 1
    assert reversals[0] == pytest.approx(1.0, abs=0.02)

