"""Kernels of the chapter 8 impact switch, one tick: the mode, the switch's
memory and the sigmoid's blend (8.46)–(8.51). systems.impact is their
readable caller: impact_switch_step, ImpactDampingSwitch, and
ImpactSwitchConfig, which gives each threshold's reason and packs them as
these kernels take them (kernel_constants).

Modes, as systems.impact: 0 approach, 1 damping, 2 force/motion control.
The memory, as systems.impact.SwitchMemory: [time in mode, rest time, air
time, flight time, low-passed |f_S|].
"""

import math

import numpy as np

from drake_osc.kernels import kernel


@kernel
def sigmoid_weight(t, gain, rate):
    """f_sigmoid = K(1 − e^{−at})/(1 + e^{−at}) = K tanh(a t/2) (8.51), t ≥ 0
    the time since the return to force/motion control (0 before it)."""
    if t <= 0.0:
        return 0.0
    return gain * math.tanh(0.5 * rate * t)


@kernel
def impact_switch_step(mode, memory, force_magnitude, desired_magnitude,
                       contact_threshold, in_contact_force, filter_gain,
                       settle_band, settle_time, lost_contact_time,
                       sigmoid_gain, sigmoid_rate, damping_enabled, time_step):
    """(mode, memory, blend) at t_k + T from the mode and memory at t_k and
    |f| = |f_S(t_k)|, |f_d(t_k)|:

        level  = level + α (|f| − level)      (α = filter_gain: 1 − e^{−T/τ})
        flight = flight + T if |f| ≤ in_contact else 0
        rest   = rest + T if damping, in_contact < level ≤ |f_d| + band
                 and flight < settle_time, else 0
        air    = air + T if not approaching and level ≤ in_contact, else 0
        approach → damping (force/motion without damping) if |f| > threshold
        damping, force/motion → approach if air ≥ lost_contact_time
        damping → force/motion if rest ≥ settle_time
        blend  = K tanh(a t/2) in force/motion (t: time in mode), else 0

    A new mode zeroes the timers and keeps the level; the time comparisons
    allow 1e-6 T of rounding."""
    level = memory[4] + filter_gain * (force_magnitude - memory[4])
    tolerance = 1e-6 * time_step
    flight = (memory[3] + time_step if force_magnitude <= in_contact_force
              else 0.0)
    settled = in_contact_force < level <= desired_magnitude + settle_band
    rest = (memory[1] + time_step
            if mode == 1 and settled and flight < settle_time - tolerance
            else 0.0)
    air = (memory[2] + time_step if mode != 0 and level <= in_contact_force
           else 0.0)
    new_mode = mode
    if mode == 0:
        if force_magnitude > contact_threshold:
            new_mode = 1 if damping_enabled else 2
    elif air >= lost_contact_time - tolerance:
        new_mode = 0
    elif mode == 1 and rest >= settle_time - tolerance:
        new_mode = 2
    next_memory = np.zeros(5)
    next_memory[4] = level
    if new_mode == mode:
        next_memory[0] = memory[0] + time_step
        next_memory[1] = rest
        next_memory[2] = air
        next_memory[3] = flight
    blend = (sigmoid_weight(next_memory[0], sigmoid_gain, sigmoid_rate)
             if new_mode == 2 else 0.0)
    return new_mode, next_memory, blend


@kernel
def impact_switch_tick(mode, memory, F_S, F_d_W, contact_threshold,
                       in_contact_force, filter_gain, settle_band, settle_time,
                       lost_contact_time, sigmoid_gain, sigmoid_rate,
                       damping_enabled, time_step):
    """impact_switch_step on the readings of one tick: |f| the norm of the
    F/T reading F_S's force, |f_d| that of the desired wrench F_d_W's (in
    any frame: the norm does not depend on it)."""
    force = math.sqrt(F_S[0] * F_S[0] + F_S[1] * F_S[1] + F_S[2] * F_S[2])
    desired = math.sqrt(F_d_W[0] * F_d_W[0] + F_d_W[1] * F_d_W[1]
                        + F_d_W[2] * F_d_W[2])
    return impact_switch_step(mode, memory, force, desired, contact_threshold,
                              in_contact_force, filter_gain, settle_band,
                              settle_time, lost_contact_time, sigmoid_gain,
                              sigmoid_rate, damping_enabled, time_step)
