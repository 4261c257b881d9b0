"""Kernel of the backward difference (3.64) and its 2nd-order Butterworth
low-pass, one tick (systems.velocity_estimators: the coefficients, the
system and the fast path's source)."""

import numpy as np

from drake_osc.kernels import kernel


@kernel
def backward_difference_step(q, q_previous, delay_line, b, a, time_step):
    """(q̇_bd, q̇_f, the delay line at t_k + T) of one tick of (3.64) and the
    Butterworth H(z) = (b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²) per
    joint, in transposed direct form II:

        u = q̇_bd = (q_k − q_{k−1}) / T,   q̇_f = b0 u + s1,
        s1⁺ = b1 u − a1 q̇_f + s2,   s2⁺ = b2 u − a2 q̇_f

    delay_line: [s1 (6); s2 (6)]."""
    u = (q - q_previous) / time_step
    y = b[0] * u + delay_line[:6]
    return u, y, np.concatenate((b[1] * u - a[1] * y + delay_line[6:],
                                 b[2] * u - a[2] * y))
