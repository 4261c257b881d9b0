"""The impact switch of the chapter 8 contact task: approach, damping control on
impact (8.46)–(8.47), and the sigmoid return to force/motion control
(8.48)–(8.51).

Math in functions (sigmoid_weight, impact_switch_step), wiring in the
LeafSystem ImpactDampingSwitch. The laws of each mode are the controller's
(drake_osc.systems.force_motion); this module only decides which mode is active and how
far the return to force control has gone. SI units.

What the thesis fixes and what it leaves open (Sec. 8.4.1):
  * fixed: "the force/motion control will be switched to damping control when
    the contact force exceeds a predefined value"; the return to force/motion
    control multiplies the force law by f_sigmoid = K(1 − e^{−at})/(1 + e^{−at})
    (8.49), (8.51), t counted from the return, K and a positive scalars.
  * open, chosen here (ImpactSwitchConfig documents each default's reason):
    the threshold; when damping ends; what happens before the first contact
    (the approach); whether a later impact re-enters damping; K and a.
"""

import dataclasses as dc
import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_osc.common import validation

APPROACH = 0
DAMPING = 1
FORCE_MOTION = 2
MODE_NAMES = {APPROACH: "approach", DAMPING: "damping",
              FORCE_MOTION: "force_motion"}


@dc.dataclass
class ImpactSwitchConfig:
    """Parameters of ImpactDampingSwitch (forces are magnitudes |f|, in N).

    contact_threshold_N: approach → damping (or → force/motion control when
      damping is disabled) when |f_contact| exceeds it. 5 N: half the task's
      10 N, far above the F/T noise of a JR3 (~0.1 N) and the tool's inertial
      reading during the circle (~0.05 N), and, on a 1e6 N/m surface, reached
      5 µm into the surface, i.e. within a tick at the approach speed.
    settle_force_N, settle_time_s: damping → force/motion control once |f_contact|
      has stayed at or below settle_force_N for settle_time_s (consecutive
      ticks): the impact's bounces are over. 15 N (1.5 |f_d|: above the
      resting force, below the bounce peaks) for 30 ms (longer than one period of
      the tool's contact oscillation, 15–25 ms on a 1e6 N/m surface, so a single
      quiet half-period between two bounces does not end damping).
    reimpact_threshold_N: force/motion control → damping again when |f_contact|
      exceeds it (a new impact after a bounce-off). 40 N = 4 |f_d|, well outside
      the regulation range; .inf disables re-entry. Only with damping enabled.
    sigmoid_gain: K of (8.51); 1 keeps the force law's gains K_pf, K_if as
      designed once the transition is over (K ≠ 1 would rescale them).
    sigmoid_rate_per_s: a of (8.51) [1/s]. f_sigmoid = K tanh(a t / 2); 20 /s
      gives 0.5 K after 55 ms and 0.9 K after 147 ms: the force command comes in
      over a few contact-force time constants, not in one step.
    """
    contact_threshold_N: float = 5.0
    settle_force_N: float = 15.0
    settle_time_s: float = 0.03
    reimpact_threshold_N: float = 40.0
    sigmoid_gain: float = 1.0
    sigmoid_rate_per_s: float = 20.0

    def validate(self, prefix="controller.impact"):
        """Raises ValueError naming the field, the value and what is allowed."""
        for name in ("contact_threshold_N", "settle_force_N", "sigmoid_gain",
                     "sigmoid_rate_per_s"):
            validation.finite_real(f"{prefix}.{name}", getattr(self, name),
                                   above=0.0)
        validation.finite_real(f"{prefix}.settle_time_s", self.settle_time_s,
                               at_least=0.0, units="s")
        reimpact = self.reimpact_threshold_N
        if not (isinstance(reimpact, (int, float)) and reimpact == math.inf):
            validation.finite_real(f"{prefix}.reimpact_threshold_N", reimpact,
                                   above=0.0, units="N (or .inf)")
        if reimpact <= self.settle_force_N:
            raise ValueError(
                f"{prefix}.reimpact_threshold_N = {reimpact}: allowed more than "
                f"settle_force_N = {self.settle_force_N}, or the switch would "
                "re-enter damping on the force that ends it")


def sigmoid_weight(t, gain, rate):
    """f_sigmoid = K(1 − e^{−at})/(1 + e^{−at}) = K tanh(a t/2) (8.51), t ≥ 0
    the time since the return to force/motion control (0 before it)."""
    if t <= 0.0:
        return 0.0
    return gain * math.tanh(0.5 * rate * t)


def impact_switch_step(mode, time_in_mode, quiet_time, force_magnitude, config,
                       *, damping_enabled, time_step):
    """(mode, time_in_mode, quiet_time, blend) at t_k + T from those at t_k and
    |f_contact(t_k)|: one tick of the switch.

        APPROACH:     |f| > contact_threshold  → DAMPING (FORCE_MOTION if damping
                                                 is disabled)
        DAMPING:      quiet_time ≥ settle_time → FORCE_MOTION, where quiet_time
                      counts the consecutive ticks with |f| ≤ settle_force
        FORCE_MOTION: |f| > reimpact_threshold → DAMPING (damping enabled only)

    time_in_mode is the time spent in the mode at t_k + T (0 on the tick a mode
    is entered); blend = sigmoid_weight(time_in_mode) in FORCE_MOTION, else 0.
    """
    mode = int(mode)
    if mode not in MODE_NAMES:
        raise ValueError(f"impact switch: mode = {mode}: allowed "
                         f"{sorted(MODE_NAMES)}")
    quiet = force_magnitude <= config.settle_force_N
    new_mode = mode
    if mode == APPROACH:
        if force_magnitude > config.contact_threshold_N:
            new_mode = DAMPING if damping_enabled else FORCE_MOTION
        quiet_time = 0.0
    elif mode == DAMPING:
        quiet_time = quiet_time + time_step if quiet else 0.0
        if quiet_time >= config.settle_time_s - 1e-6 * time_step:
            new_mode = FORCE_MOTION
    elif damping_enabled and force_magnitude > config.reimpact_threshold_N:
        new_mode = DAMPING
    if new_mode != mode:
        time_in_mode, quiet_time = 0.0, 0.0
    else:
        time_in_mode = time_in_mode + time_step
    blend = (sigmoid_weight(time_in_mode, config.sigmoid_gain,
                            config.sigmoid_rate_per_s)
             if new_mode == FORCE_MOTION else 0.0)
    return new_mode, time_in_mode, quiet_time, blend


class ImpactDampingSwitch(LeafSystem):
    """The mode of the chapter 8 contact task, decided from the F/T reading.

        |f| = |f_S| = |f_contact|   (the norm does not depend on the frame)
        APPROACH (0) → DAMPING (1)      when |f| > contact_threshold_N
        DAMPING (1)  → FORCE_MOTION (2) when |f| ≤ settle_force_N for
                                         settle_time_s
        FORCE_MOTION (2) → DAMPING (1)  when |f| > reimpact_threshold_N
        blend = f_sigmoid(t − t_2) = K(1 − e^{−a(t−t_2)})/(1 + e^{−a(t−t_2)})
                in FORCE_MOTION entered at t_2 (8.49), (8.51); 0 otherwise

    With damping_enabled = False there is no DAMPING mode: APPROACH goes straight
    to FORCE_MOTION on contact (with the same sigmoid), and stays there. The
    transitions are impact_switch_step; ImpactSwitchConfig gives the reasons for
    each parameter. The mode, the time in the mode, the quiet time and the blend
    are discrete state (never Python attributes).

    .. pydrake_system::
        name: ImpactDampingSwitch
        input_ports:
        - F_S
        output_ports:
        - mode
        - blend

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
        self._damping_enabled = bool(damping_enabled)
        self._F_S_port = self.DeclareVectorInputPort("F_S", 6)
        self._mode_index = self.DeclareDiscreteState(
            np.array([float(initial_mode)]))
        self._blend_index = self.DeclareDiscreteState(1)
        # [time in the current mode, quiet time] [s]
        self._timers_index = self.DeclareDiscreteState(2)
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

    def get_output_port_mode(self):
        return self._mode_port

    def get_output_port_blend(self):
        return self._blend_port

    def mode_state_index(self):
        return self._mode_index

    def blend_state_index(self):
        return self._blend_index

    def timers_state_index(self):
        """Discrete-state group [time in mode, quiet time] [s]."""
        return self._timers_index

    def _Update(self, context, discrete_state):
        mode = context.get_discrete_state(self._mode_index).get_value()[0]
        time_in_mode, quiet_time = context.get_discrete_state(
            self._timers_index).get_value()
        force = float(np.linalg.norm(self._F_S_port.Eval(context)[:3]))
        mode, time_in_mode, quiet_time, blend = impact_switch_step(
            round(mode), time_in_mode, quiet_time, force, self._config,
            damping_enabled=self._damping_enabled, time_step=self._time_step)
        discrete_state.set_value(self._mode_index, [float(mode)])
        discrete_state.set_value(self._blend_index, [blend])
        discrete_state.set_value(self._timers_index, [time_in_mode, quiet_time])
