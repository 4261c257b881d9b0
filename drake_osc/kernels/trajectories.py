"""Kernel of the thesis' circle task (3.51)/(4.33)/(5.54)/(8.42), one tick
(math.trajectories.CircleTrajectory: the configuration and its checks)."""

import math

import numpy as np

from drake_osc.kernels import kernel


@kernel
def circle_reference(t, p_W0, amplitude, omega, ramp_rate, z_on):
    """(p_d [m], ẋ_d, ẍ_d) at t [s], ẋ_d = [v_d; 0], ẍ_d = [a_d; 0]:

        p_d = p_0 + A ρ s,  v_d = A (ṡ ρ + s ρ̇),  a_d = A (s̈ ρ + 2 ṡ ρ̇ + s ρ̈)
        s = [sin ωt, cos ωt, z cos ωt],  ρ = 1 − e^{−r t³},
        ρ̇ = 3 r t² e^{−r t³},  ρ̈ = (6 r t − 9 r² t⁴) e^{−r t³}

    (z = z_on: 1 for the xyz circle, 0 for xy); at rest at p_0 for t ≤ 0."""
    xdot_d = np.zeros(6)
    xddot_d = np.zeros(6)
    if t <= 0.0:
        return p_W0.copy(), xdot_d, xddot_d
    decay = math.exp(-ramp_rate * t**3)
    rho = 1.0 - decay
    rho_dot = 3.0 * ramp_rate * t**2 * decay
    rho_ddot = (6.0 * ramp_rate * t - 9.0 * ramp_rate**2 * t**4) * decay
    sin_wt, cos_wt = math.sin(omega * t), math.cos(omega * t)
    s = np.array([sin_wt, cos_wt, z_on * cos_wt])
    s_dot = omega * np.array([cos_wt, -sin_wt, -z_on * sin_wt])
    s_ddot = -omega**2 * s
    xdot_d[:3] = amplitude * (s_dot * rho + s * rho_dot)
    xddot_d[:3] = amplitude * (s_ddot * rho + 2.0 * s_dot * rho_dot
                               + s * rho_ddot)
    return p_W0 + amplitude * rho * s, xdot_d, xddot_d
