"""Signal analysis for the experiments: estimate quality, lag, vibration.

Pure numpy over logged samples (uniform sample period dt):
  * rms_error(estimate, truth): root mean square of the difference, per row;
  * lag_at_frequency_s(estimate, truth, dt, f0): the delay of the estimate's
    component at f0 (the task frequency) behind the truth's, from their phases;
    robust to a bias or to noise at other frequencies;
  * high_frequency_rms(signal, dt, cutoff_hz): RMS of the part of a signal above
    a frequency (FFT, mean removed), per row; the vibration measure;
  * judged_lag(estimate, truth, dt, f0): the lag where it means something
    (LagFigures: the truth's and the error's amplitudes at f0 too);
  * reversal_times(times, x, smoothing_s): when a motion reverses, its
    vibration averaged out.
"""

import dataclasses as dc

import numpy as np


def rms_error(estimate, truth):
    """sqrt(mean((estimate − truth)²)) per row."""
    return np.sqrt(np.mean((np.asarray(estimate) - np.asarray(truth)) ** 2,
                           axis=-1))


def _component(signal, dt, frequency):
    """Complex amplitude of `signal` (rows, mean removed) at `frequency`."""
    signal = signal - signal.mean(axis=1, keepdims=True)
    t = np.arange(signal.shape[1]) * dt
    return 2.0 * signal @ np.exp(-2j * np.pi * frequency * t) / signal.shape[1]


def lag_at_frequency_s(estimate, truth, dt, frequency, *, min_amplitude=0.0):
    """Per row, τ = −∠(E(f0)/X(f0)) / (2π f0): how late the estimate's f0
    component is (positive: late). Use a window of whole periods of f0. Rows
    whose true amplitude at f0 is below `min_amplitude` give NaN (no motion at
    f0, no meaningful lag)."""
    lag, truth_amplitude, _ = _lag_and_amplitudes(estimate, truth, dt,
                                                  frequency)
    return np.where(truth_amplitude >= min_amplitude, lag, np.nan)


def _lag_and_amplitudes(estimate, truth, dt, frequency):
    """(τ, |X(f0)|, |E(f0) − X(f0)|) per row: lag_at_frequency_s's lag,
    unmasked, the truth's and the error's amplitudes at f0."""
    E = _component(np.atleast_2d(estimate), dt, frequency)
    X = _component(np.atleast_2d(truth), dt, frequency)
    with np.errstate(divide="ignore", invalid="ignore"):
        lag = -np.angle(E / X) / (2 * np.pi * frequency)
    return lag, np.abs(X), np.abs(E - X)


# A lag is judged on a joint only where the estimate's error at f0 is small
# against the joint's own motion there (|E − X| / |X| below this) and the
# motion is not negligible: elsewhere the "phase" is the error's, not a
# delay (a joint moving less than its error has no lag to speak of).
LAG_MAX_RELATIVE_ERROR = 0.1


@dc.dataclass(frozen=True)
class LagFigures:
    """Per row: lag_s (NaN where not judged), truth_amplitude and
    error_amplitude at f0 (the units of the signals), judged (bool)."""
    lag_s: np.ndarray
    truth_amplitude: np.ndarray
    error_amplitude: np.ndarray
    judged: np.ndarray


def judged_lag(estimate, truth, dt, frequency, *, min_amplitude=0.0,
               max_relative_error=LAG_MAX_RELATIVE_ERROR):
    """The lag of lag_at_frequency_s where it is judged: the truth's
    amplitude at f0 at least min_amplitude and the error's below
    max_relative_error of it. Positive: late; a negative lag is a lead,
    not a delay. Both amplitudes are returned for the report."""
    lag, truth_amplitude, error_amplitude = _lag_and_amplitudes(
        estimate, truth, dt, frequency)
    judged = (truth_amplitude >= min_amplitude) & (
        error_amplitude < max_relative_error * truth_amplitude)
    return LagFigures(np.where(judged, lag, np.nan), truth_amplitude,
                      error_amplitude, judged)


def _one_sided_power(signal, dt):
    """(frequencies, power per row) of the mean-removed rows, weighted so
    that sqrt(sum(power over a band)) is the band's RMS (Parseval)."""
    signal = np.atleast_2d(signal)
    signal = signal - signal.mean(axis=1, keepdims=True)
    n = signal.shape[1]
    power = np.abs(np.fft.rfft(signal, axis=1)) ** 2
    weights = np.full(power.shape[1], 2.0)  # one-sided spectrum
    weights[0] = 1.0
    if n % 2 == 0:
        weights[-1] = 1.0
    return np.fft.rfftfreq(n, dt), weights * power / n ** 2


def high_frequency_rms(signal, dt, cutoff_hz):
    """RMS of the spectral content above cutoff_hz, per row (Parseval)."""
    frequencies, power = _one_sided_power(signal, dt)
    return np.sqrt(np.sum(power[:, frequencies > cutoff_hz], axis=1))


def band_rms(signal, dt, edges_hz):
    """RMS of the spectral content in each band [edges_hz[i], edges_hz[i+1])
    (Parseval), per row: rows x (len(edges_hz) − 1)."""
    frequencies, power = _one_sided_power(signal, dt)
    return np.stack([np.sqrt(np.sum(power[:, (frequencies >= lo)
                                          & (frequencies < hi)], axis=1))
                     for lo, hi in zip(edges_hz[:-1], edges_hz[1:])], axis=1)



def reversal_times(times, x, smoothing_s, *, merge_s=None):
    """The times where x (one row of samples) changes sign once averaged over
    smoothing_s (a centred moving average): when a motion reverses, not
    its vibration. Sign changes closer than merge_s (default: smoothing_s)
    to the previous one count as one, at the first."""
    times = np.asarray(times, dtype=float)
    x = np.asarray(x, dtype=float)
    dt = times[1] - times[0] if times.size > 1 else 1.0
    width = max(int(round(smoothing_s / dt)), 1)
    averaged = np.convolve(x, np.ones(width) / width, mode="same")
    changes = times[np.flatnonzero(np.diff(np.sign(averaged)) != 0) + 1]
    merge_s = smoothing_s if merge_s is None else merge_s
    reversals, last = [], -np.inf
    for t in changes:
        if t - last > merge_s:
            reversals.append(float(t))
        last = t
    return np.asarray(reversals)
