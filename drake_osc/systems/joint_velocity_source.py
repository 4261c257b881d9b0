"""The common frame of the per-joint velocity sources that, like
BackwardDifferenceVelocity, see only the encoder samples: the Kalman filter
(kalman_velocity) and Levant's differentiator (levant_differentiator).

    q̇̂_k = estimate(s_k, q_k),  s_0 = initial(q_0),
    s_{k+1} = step(s_k, q_k[, other inputs])
    x̂̇_k = J(q_k) q̇̂_k,  x̃ ≡ 0

Ports, as BackwardDifferenceVelocity's: inputs q_measured, opspace; outputs
qdot_hat (joint velocity estimate), xdot_hat = J q̇̂, x_tilde ≡ 0 (no position
estimate, so no estimation error: a controller's k_i x̃ terms vanish, as with
the backward difference). Timing: one periodic discrete update every
`time_step` (1 ms) at offset 0 that reads q_k; the state (one vector) is set
by an unrestricted-update initialization event from q_measured(0).
`depends_on_q`: whether qdot_hat at t_k uses q_k (a direct feedthrough from
q_measured, as the backward difference) or only the state (samples up to
t_{k−1}).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_osc.common import validation
from drake_osc.systems.opspace_dynamics import opspace_value
from drake_osc.systems.velocity_estimators import _measurement

# The tuning rule the Kalman filter and Levant's differentiator share: the
# acceleration a joint of the ch. 3/4 loops may gain or lose [rad/s²], and the
# time in which it may do so [s]: a jerk scale a/τ = 200 rad/s³. Not the
# circle's (≤ 0.3 rad/s² at 1 Hz): the controller's response to friction and
# stiction moves the acceleration by a few rad/s² within its time constant
# (1/k_nd ≈ 5 ms at the ch. 3/4 gains).
ACCELERATION_SCALE_RAD_S2 = 2.0
ACCELERATION_TIME_S = 0.01


class JointVelocitySource(LeafSystem):
    """Base LeafSystem; subclasses define initial_state(q), estimate(s, q)
    and step(s, q, context=None) (numpy in, numpy out; `context` for the
    sources that read more inputs, e.g. the model-based filter's force)."""

    def __init__(self, owner, *, time_step, state_size, depends_on_q):
        super().__init__()
        self._owner = owner
        self._time_step = validation.time_step(f"{owner}.time_step", time_step)
        self._q_port = self.DeclareVectorInputPort("q_measured", 6)
        self._opspace_port = self.DeclareAbstractInputPort(
            "opspace", opspace_value())
        self._state_index = self.DeclareDiscreteState(state_size)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._Initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._time_step, offset_sec=0.0, update=self._Update)
        q_ticket = self.input_port_ticket(self._q_port.get_index())
        tickets = {self.xd_ticket(), q_ticket} if depends_on_q else {
            self.xd_ticket()}
        self._qdot_hat_port = self.DeclareVectorOutputPort(
            "qdot_hat", 6, self._CalcQdotHat, prerequisites_of_calc=tickets)
        self._xdot_hat_port = self.DeclareVectorOutputPort(
            "xdot_hat", 6, self._CalcXdotHat,
            prerequisites_of_calc=tickets | {
                q_ticket, self.input_port_ticket(self._opspace_port.get_index())})
        self._x_tilde_port = self.DeclareVectorOutputPort(
            "x_tilde", 6, lambda context, output: output.SetFromVector(
                np.zeros(6)), prerequisites_of_calc={self.nothing_ticket()})

    # Accessors (the names of BackwardDifferenceVelocity's).
    def time_step(self):
        return self._time_step

    def get_input_port_q_measured(self):
        return self._q_port

    def get_input_port_opspace(self):
        return self._opspace_port

    def get_output_port_qdot_hat(self):
        return self._qdot_hat_port

    def get_output_port_xdot_hat(self):
        return self._xdot_hat_port

    def get_output_port_x_tilde(self):
        return self._x_tilde_port

    def state_index(self):
        """Discrete-state group index of the estimator's state s."""
        return self._state_index

    # Callbacks.
    def _state(self, context):
        return context.get_discrete_state(self._state_index).value()

    def _CalcQdotHat(self, context, output):
        output.SetFromVector(self.estimate(self._state(context),
                                           self._q_port.Eval(context)))

    def _CalcXdotHat(self, context, output):
        state, _ = _measurement(self._q_port, self._opspace_port, context,
                                self._owner)
        output.SetFromVector(state.J @ self._qdot_hat_port.Eval(context))

    def _Initialize(self, context, state):
        state.get_mutable_discrete_state().set_value(
            self._state_index, self.initial_state(self._q_port.Eval(context)))

    def _Update(self, context, discrete_state):
        discrete_state.set_value(self._state_index, self.step(
            self._state(context), self._q_port.Eval(context), context))


def quantization_variance(counts_per_radian, noise_std_counts=0.0):
    """Per joint, the variance [rad²] of an encoder reading's error: the
    rounding to one count Δ = 1/counts_per_radian, uniform in ±Δ/2, Δ²/12,
    plus the encoder's white noise (noise_std_counts Δ)²."""
    delta = 1.0 / np.asarray(counts_per_radian, dtype=float)
    return delta ** 2 / 12.0 + (noise_std_counts * delta) ** 2


def per_joint(value):
    """A scalar repeated for the 6 joints; anything else as given (for the
    constructors' validation.real_vector checks)."""
    return [value] * 6 if np.ndim(value) == 0 else value
