"""Signal analysis for the experiments: estimate quality, lag, vibration.

Pure numpy over logged samples (uniform sample period dt):
  * rms_error(estimate, truth): root mean square of the difference, per row;
  * lag_s(estimate, truth, dt): the delay that best aligns the estimate with the
    truth (peak of the cross-correlation, refined by a parabola), per row;
  * high_frequency_rms(signal, dt, cutoff_hz): RMS of the part of a signal above
    a frequency (FFT, mean removed), per row; the vibration measure.
"""

import numpy as np


def rms_error(estimate, truth):
    """sqrt(mean((estimate − truth)²)) per row."""
    return np.sqrt(np.mean((np.asarray(estimate) - np.asarray(truth)) ** 2,
                           axis=-1))


def lag_s(estimate, truth, dt, max_lag_s=0.05):
    """Per row, the τ in [−max_lag, max_lag] maximizing Σ estimate(t) truth(t − τ).

    Positive τ: the estimate lags the truth. Sub-sample resolution by fitting a
    parabola through the correlation peak and its neighbours.
    """
    estimate = np.atleast_2d(estimate)
    truth = np.atleast_2d(truth)
    max_lag = int(round(max_lag_s / dt))
    lags = np.arange(-max_lag, max_lag + 1)
    result = []
    for e, x in zip(estimate, truth):
        e = e - e.mean()
        x = x - x.mean()
        n = e.size
        corr = np.array([np.dot(e[max(0, k):n + min(0, k)],
                                x[max(0, -k):n - max(0, k)]) for k in lags])
        i = int(np.argmax(corr))
        shift = 0.0
        if 0 < i < lags.size - 1:
            c0, c1, c2 = corr[i - 1], corr[i], corr[i + 1]
            denominator = c0 - 2 * c1 + c2
            if denominator != 0:
                shift = 0.5 * (c0 - c2) / denominator
        result.append((lags[i] + shift) * dt)
    return np.array(result)


def high_frequency_rms(signal, dt, cutoff_hz):
    """RMS of the spectral content above cutoff_hz, per row (Parseval)."""
    signal = np.atleast_2d(signal)
    signal = signal - signal.mean(axis=1, keepdims=True)
    n = signal.shape[1]
    spectrum = np.fft.rfft(signal, axis=1)
    frequencies = np.fft.rfftfreq(n, dt)
    power = np.abs(spectrum) ** 2
    weights = np.full(frequencies.size, 2.0)  # one-sided spectrum
    weights[0] = 1.0
    if n % 2 == 0:
        weights[-1] = 1.0
    above = frequencies > cutoff_hz
    return np.sqrt(np.sum(weights[above] * power[:, above], axis=1)) / n
