"""The impact switch of the chapter 8 contact task: approach, damping control on
impact (8.46)–(8.47), and the sigmoid return to force/motion control
(8.48)–(8.51).

Math in functions (sigmoid_weight, impact_switch_step: the kernels of
drake_osc.kernels.impact), wiring in the LeafSystem ImpactDampingSwitch.
The laws of each mode are the controller's (drake_osc.systems.force_motion);
this module only decides which mode is active and how far the return to
force control has gone. SI units.

What the thesis fixes and what it leaves open (Sec. 8.4.1):
  * fixed: "the force/motion control will be switched to damping control when
    the contact force exceeds a predefined value"; the return to force/motion
    control multiplies the force law by f_sigmoid = K(1 − e^{−at})/(1 + e^{−at})
    (8.49), (8.51), t counted from the return, K and a positive scalars.
  * open, chosen here (ImpactSwitchConfig documents each default's reason):
    the threshold; when damping ends; what happens before the first contact
    (the approach) and after a lost contact; K and a.

The rule, one switch per impact: damping starts on an impact, ends only while
the tool rests on the surface (the low-passed F/T reading above
in_contact_force_N and no higher than |f_d| + settle_band_N for
settle_time_s, with no flight as long as that: raw readings at or below
in_contact_force_N on settle_time_s consecutive ticks), and the force law
then comes in once through the sigmoid. The rest is judged on the low-passed
reading because damping control cannot itself quiet the raw one: the sampled
damping loop is unstable in contact at any K_d (`drake-osc stability`: a
148 Hz mode growing 0.85 % per tick), so a rule waiting for a quiet raw
reading kept the tool in damping until it bounced off, approached again and
re-impacted (measured on ch8_oc_damping: six approach-damping cycles in the
first 1.7 s after the impact, 85.8 % in contact over 8 s; with the low-passed
rest one switch per run and 98.5-99.1 % in contact, std 3.4-3.6 N, over
four runs: `drake-osc run ch8_oc_damping --duration 8`, and with
--set station.surface.height_m= the scenario's height + 2, −2, 4 µm).
Ordinary force ripple in force/motion control never re-enters damping; a
contact lost for lost_contact_time_s (in damping or in force/motion control:
the low-passed reading below in_contact_force_N) returns to the approach,
whose next impact starts damping again. A rule that
ended damping on a low force alone also ends it while the tool hovers above
the surface (measured before this rule: every one of 35 exits of a 6.6 s run
happened in the air), and a re-entry threshold on the force then chatters
between the modes.
"""

import dataclasses as dc
import math
from typing import NamedTuple

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_osc.common import validation
from drake_osc.kernels import impact as kernels

APPROACH = 0
DAMPING = 1
FORCE_MOTION = 2
MODE_NAMES = {APPROACH: "approach", DAMPING: "damping",
              FORCE_MOTION: "force_motion"}


@dc.dataclass
class ImpactSwitchConfig:
    """Parameters of ImpactDampingSwitch (forces are magnitudes |f|, in N).

    contact_threshold_N: the impact: approach → damping (or → force/motion
      control when damping is disabled) when |f_S| exceeds it. 5 N: half the
      task's 10 N, far above the F/T noise of a JR3 (~0.1 N) and the tool's
      inertial reading during the circle (~0.05 N), and reached within a
      tick of touching a 1e7 N/m surface at the approach speed.
    in_contact_force_N: the tool rests on the surface while |f_S| exceeds it,
      and has lost the contact while the low-passed |f_S| stays at or below
      it. 2 N: a fifth of the task's force, 20× the JR3's noise, and above
      what the tool's own inertia makes the sensor read while the arm
      vibrates off the surface (measured in damping control after a
      bounce-off: |f_S| 0.6–1.1 N on average, peaks of 2.9 N, hence the
      low-pass for the lost contact).
    contact_filter_time_s: τ of the first-order low-pass of |f_S| that
      decides a lost contact: level += (1 − e^{−T/τ})(|f_S| − level). 20 ms
      attenuates the arm's ~25 Hz wrist mode 3×, and lets a 10 N contact's
      level fall below 2 N within 32 ms of leaving.
    settle_band_N, settle_time_s: damping → force/motion control once the
      low-passed |f_S| (the level of contact_filter_time_s) has been in
      (in_contact_force_N, |f_d| + settle_band_N] on every tick for
      settle_time_s, the tool never off the surface (raw |f_S| ≤
      in_contact_force_N) for settle_time_s in that time: the tool rests on
      the surface and the impact's bounces (peaks far above |f_d|) are over;
      the flight condition keeps a level still decaying after a bounce-off
      from ending damping in the air. 5 N (half the task's force)
      for 30 ms (longer than a period of the tool's contact oscillation, so a
      quiet half-period between two bounces does not end damping). Below
      |f_d| is allowed: the force law brings the force to f_d through the
      sigmoid, and damping control (8.46) itself presses with only the motion
      part's σ share.
    lost_contact_time_s: damping or force/motion control → approach once
      the low-passed |f_S| ≤ in_contact_force_N on every tick for this long. 0.1 s, the
      force loop's time constant (K_pf, K_if of ForceMotionController): a
      shorter hop off the surface is the force loop's to correct, a longer
      one is a lost contact (the surface ended, or the tool was lifted).
    sigmoid_gain: K of (8.51); 1 keeps the force law's gains K_pf, K_if as
      designed once the transition is over (K ≠ 1 would rescale them).
    sigmoid_rate_per_s: a of (8.51) [1/s]. f_sigmoid = K tanh(a t / 2); 20 /s
      gives 0.5 K after 55 ms and 0.9 K after 147 ms: the force command comes in
      over a few contact-force time constants, not in one step.
    """
    contact_threshold_N: float = 5.0
    in_contact_force_N: float = 2.0
    contact_filter_time_s: float = 0.02
    settle_band_N: float = 5.0
    settle_time_s: float = 0.03
    lost_contact_time_s: float = 0.1
    sigmoid_gain: float = 1.0
    sigmoid_rate_per_s: float = 20.0

    def validate(self, prefix="controller.impact"):
        """Raises ValueError naming the field, the value and what is allowed."""
        for name in ("contact_threshold_N", "in_contact_force_N",
                     "settle_band_N", "sigmoid_gain", "sigmoid_rate_per_s"):
            validation.finite_real(f"{prefix}.{name}", getattr(self, name),
                                   above=0.0)
        for name in ("settle_time_s", "lost_contact_time_s",
                     "contact_filter_time_s"):
            validation.finite_real(f"{prefix}.{name}", getattr(self, name),
                                   at_least=0.0, units="s")
        if self.in_contact_force_N >= self.contact_threshold_N:
            raise ValueError(
                f"{prefix}.in_contact_force_N = {self.in_contact_force_N}: "
                "allowed less than contact_threshold_N = "
                f"{self.contact_threshold_N}, or an impact could be detected "
                "on a force that does not count as contact")

    def kernel_constants(self, time_step):
        """The switch's constants as kernels.impact takes them: (threshold,
        in-contact force, the low-pass's gain α = 1 − e^{−T/τ} (1 for τ = 0:
        no filter), settle band, settle time, lost-contact time, K, a)."""
        tau = self.contact_filter_time_s
        return (float(self.contact_threshold_N), float(self.in_contact_force_N),
                1.0 if tau == 0.0 else -math.expm1(-time_step / tau),
                float(self.settle_band_N), float(self.settle_time_s),
                float(self.lost_contact_time_s), float(self.sigmoid_gain),
                float(self.sigmoid_rate_per_s))


# f_sigmoid = K tanh(a t/2) (8.51), 0 for t ≤ 0: the kernel's.
sigmoid_weight = kernels.sigmoid_weight


class SwitchMemory(NamedTuple):
    """What the switch remembers from tick to tick (its discrete state)."""
    time_in_mode: float = 0.0     # [s] since the mode was entered (0 then)
    rest_time: float = 0.0        # [s] consecutive ticks settled (in DAMPING)
    air_time: float = 0.0         # [s] consecutive ticks out of contact
    flight_time: float = 0.0      # [s] consecutive ticks of raw |f| ≤ in_contact
    contact_level_N: float = 0.0  # the low-passed |f_S|


def impact_switch_step(mode, memory, force_magnitude, desired_magnitude, config,
                       *, damping_enabled, time_step):
    """(mode, memory, blend) at t_k + T from the mode and SwitchMemory at t_k,
    |f_S(t_k)| and |f_d(t_k)|: one tick of the switch.

        APPROACH:     |f| > contact_threshold                → DAMPING
                                         (FORCE_MOTION if damping is disabled)
        DAMPING:      settled for settle_time                 → FORCE_MOTION
                      level ≤ in_contact for lost_contact_time → APPROACH
        FORCE_MOTION: level ≤ in_contact for lost_contact_time → APPROACH
        settled: in_contact < level ≤ |f_d| + settle_band and flight <
                 settle_time (flight: consecutive ticks of |f| ≤ in_contact)
        level: |f| low-passed, τ = contact_filter_time_s

    Entering a mode zeroes the timers (not the level, a measurement); blend =
    sigmoid_weight(time_in_mode) in FORCE_MOTION, else 0. The tick is
    kernels.impact.impact_switch_step; this checks the mode and names the
    memory.
    """
    mode = _checked_mode(mode)
    new_mode, memory, blend = kernels.impact_switch_step(
        mode, np.asarray(memory, dtype=float), float(force_magnitude),
        float(desired_magnitude), *config.kernel_constants(time_step),
        bool(damping_enabled), float(time_step))
    return new_mode, SwitchMemory(*memory.tolist()), blend


def _checked_mode(mode):
    """int(mode), or ValueError unless it is one of MODE_NAMES."""
    mode = int(mode)
    if mode not in MODE_NAMES:
        raise ValueError(f"impact switch: mode = {mode}: allowed "
                         f"{sorted(MODE_NAMES)}")
    return mode


def impact_switch_tick(mode, memory, F_S, F_d_W, constants, *,
                       damping_enabled, time_step):
    """impact_switch_step on the readings of one tick, as arrays: (mode,
    memory [SwitchMemory's fields], blend) from the memory array, the F/T
    reading F_S and the desired wrench F_d_W (|f_S|, |f_d| the norms of
    their forces, in any frame) and `constants`, an ImpactSwitchConfig's
    kernel_constants(time_step): kernels.impact.impact_switch_tick."""
    return kernels.impact_switch_tick(
        _checked_mode(round(mode)), memory, F_S, F_d_W, *constants,
        damping_enabled, time_step)


class ImpactDampingSwitch(LeafSystem):
    """The mode of the chapter 8 contact task, decided from the F/T reading.

        |f| = |f_S| = |f_contact|   (the norm does not depend on the frame)
        APPROACH (0) → DAMPING (1)      when |f| > contact_threshold_N
        DAMPING (1)  → FORCE_MOTION (2) when in_contact_force_N < |f|
                                         low-passed ≤ |f_d| + settle_band_N
                                         for settle_time_s, without a flight
                                         (|f| ≤ in_contact_force_N) as long
        DAMPING, FORCE_MOTION → APPROACH when |f| low-passed (τ =
                                         contact_filter_time_s) ≤
                                         in_contact_force_N for
                                         lost_contact_time_s
        blend = f_sigmoid(t − t_2) = K(1 − e^{−a(t−t_2)})/(1 + e^{−a(t−t_2)})
                in FORCE_MOTION entered at t_2 (8.49), (8.51); 0 otherwise

    With damping_enabled = False there is no DAMPING mode: APPROACH goes
    straight to FORCE_MOTION on contact (with the same sigmoid). The
    transitions are impact_switch_step; ImpactSwitchConfig gives the reasons
    for each parameter. The mode, its SwitchMemory and the blend are discrete
    state (never Python attributes).

    .. pydrake_system::
        name: ImpactDampingSwitch
        input_ports:
        - F_S
        - f_d_W
        output_ports:
        - mode
        - blend

    F_S: the F/T reading (its force's norm is used); f_d_W: the desired wrench
    [f_d; τ_d] in W (its force's norm is |f_d|), the source that feeds
    ParallelForceMotionController's port of that name.

    Timing: updates every `time_step` (1 ms); both outputs are state, so the mode
    decided from the F/T sample at t_k is the controller's mode from t_k + T on
    (one sample of decision delay; the controller's torque then acts after the
    station's command delay). No direct feedthrough. Initial state:
    `initial_mode` (APPROACH by default), blend 0.
    """

    def __init__(self, *, time_step, config=None, damping_enabled=True,
                 initial_mode=APPROACH):
        super().__init__()
        time_step = validation.time_step("ImpactDampingSwitch.time_step",
                                         time_step)
        config = ImpactSwitchConfig() if config is None else dc.replace(config)
        config.validate(prefix="ImpactDampingSwitch.config")
        if initial_mode not in MODE_NAMES or (
                initial_mode == DAMPING and not damping_enabled):
            raise ValueError(f"ImpactDampingSwitch: initial_mode = "
                             f"{initial_mode!r}: allowed "
                             f"{[m for m in MODE_NAMES if damping_enabled or m != DAMPING]}")
        self._time_step = float(time_step)
        self._config = config
        self._constants = config.kernel_constants(self._time_step)
        self._damping_enabled = bool(damping_enabled)
        self._F_S_port = self.DeclareVectorInputPort("F_S", 6)
        self._F_d_port = self.DeclareVectorInputPort("f_d_W", 6)
        self._mode_index = self.DeclareDiscreteState(
            np.array([float(initial_mode)]))
        self._blend_index = self.DeclareDiscreteState(1)
        # SwitchMemory
        self._memory_index = self.DeclareDiscreteState(len(SwitchMemory._fields))
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._time_step, offset_sec=0.0, update=self._Update)
        self._mode_port = self.DeclareStateOutputPort("mode", self._mode_index)
        self._blend_port = self.DeclareStateOutputPort("blend",
                                                       self._blend_index)

    def time_step(self):
        return self._time_step

    def config(self):
        return dc.replace(self._config)

    def damping_enabled(self):
        return self._damping_enabled

    def get_input_port_F_S(self):
        return self._F_S_port

    def get_input_port_f_d_W(self):
        """The desired wrench [f_d; τ_d] in W [N, N m]."""
        return self._F_d_port

    def get_output_port_mode(self):
        return self._mode_port

    def get_output_port_blend(self):
        return self._blend_port

    def mode_state_index(self):
        return self._mode_index

    def blend_state_index(self):
        return self._blend_index

    def memory_state_index(self):
        """Discrete-state group of the SwitchMemory."""
        return self._memory_index

    def _Update(self, context, discrete_state):
        mode = context.get_discrete_state(self._mode_index).get_value()[0]
        memory = context.get_discrete_state(self._memory_index).get_value()
        mode, memory, blend = impact_switch_tick(
            mode, memory, self._F_S_port.Eval(context),
            self._F_d_port.Eval(context), self._constants,
            damping_enabled=self._damping_enabled, time_step=self._time_step)
        discrete_state.set_value(self._mode_index, [float(mode)])
        discrete_state.set_value(self._blend_index, [blend])
        discrete_state.set_value(self._memory_index, memory)
