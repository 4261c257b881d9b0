"""The ch. 3–4 observer-controller stack as one LeafSystem: the fast path.

One periodic update per 1 ms tick computes what the composed loop's
OperationalSpaceDynamics, TaskReferenceSource, velocity source
(VelocityObserver or BackwardDifferenceVelocity) and ObserverBasedController
compute, by the same functions in the same order:

    state      = model.evaluate(q_k)                                  (2.3)
    x̂̇_k, x̃_k   = the velocity source's estimate at q_k:
                 observer     x̃ = J(q_k)(q_k − q̂_k) (3.49), x̂̇ = y_k + k x̃ (3.3)
                 backward difference + Butterworth (3.64): x̂̇ = J q̇_f, x̃ = 0
    x_d, ẋ_d, ẍ_d = trajectory.pose_and_derivatives(t_k)
    F, Γ, e    = observer_based_control_law(state, x_d, x̂̇_k, x̃_k, 0,
                                            k_s, k_nd, k_i)   (3.8)/(4.4)
    source state at t_k + T: observer_step (3.4)/(4.2) with this tick's F,
                 or backward_difference_step

and latches Γ and e, so its runs equal the composed loop's
(tests/test_fused.py). The composed systems stay the API and the default:
they are what a user rewires, replaces or reads port by port; this system is
what a scenario selects with `controller.fused: true` when only the speed
matters (one Python callback per tick instead of the composed loop's dozen).
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_osc.common import validation
from drake_osc.systems.observer_controller import observer_based_control_law
from drake_osc.systems.velocity_estimators import (
    ESTIMATION_ERRORS, INTEGRATORS, backward_difference_step,
    butterworth2_coefficients, observer_estimation_error, observer_step)


class ObserverSource:
    """The VelocityObserver's state [q̂; y] and tick (its docstring)."""

    size = 12

    def __init__(self, *, k, k_i=None, estimation_error="linearized",
                 integrator="rk4", initial_q_hat_offset=None, time_step):
        owner = "ObserverSource"
        self.k = validation.task_gains(f"{owner}.k", k)
        self.k_i = validation.task_gains(f"{owner}.k_i",
                                         np.zeros(6) if k_i is None else k_i)
        self._kind = validation.choice(f"{owner}.estimation_error",
                                       estimation_error, ESTIMATION_ERRORS)
        self._integrator = validation.choice(f"{owner}.integrator", integrator,
                                             INTEGRATORS)
        self._offset = validation.real_vector(
            f"{owner}.initial_q_hat_offset",
            np.zeros(6) if initial_q_hat_offset is None else initial_q_hat_offset,
            6, units="rad")
        self._time_step = validation.time_step(f"{owner}.time_step", time_step)
        self._zero6 = np.zeros(6)

    def initial(self, state, q):
        """[q̂(0); y(0)]: q̂ = q + offset, y = −k x̃ (x̂̇(0) = 0)."""
        q_hat = q + self._offset
        return np.concatenate(
            [q_hat, -self.k * observer_estimation_error(state, q_hat,
                                                        self._kind)])

    def estimate(self, state, q, values):
        """(x̂̇, x̃, q̇̂) at this tick."""
        x_tilde = observer_estimation_error(state, values[:6], self._kind)
        xdot_hat = values[6:] + self.k * x_tilde
        return xdot_hat, x_tilde, state.J_inv @ xdot_hat

    def step(self, state, q, values, estimate, F):
        """[q̂; y] at t_k + T: observer_step with this tick's F."""
        q_hat, y = observer_step(
            state, values[:6], values[6:], F, self._zero6, self.k, self.k_i,
            self._time_step, integrator=self._integrator, kind=self._kind,
            x_tilde=estimate[1])
        return np.concatenate([q_hat, y])


class BackwardDifferenceSource:
    """The BackwardDifferenceVelocity's state [q_{k−1}; s1; s2] and tick."""

    size = 18

    def __init__(self, *, cutoff_hz, time_step):
        self._time_step = validation.time_step(
            "BackwardDifferenceSource.time_step", time_step)
        try:
            self._b, self._a = butterworth2_coefficients(cutoff_hz,
                                                         self._time_step)
        except ValueError as e:
            raise ValueError(f"BackwardDifferenceSource: {e}") from e
        self._zero6 = np.zeros(6)

    def initial(self, state, q):
        """At rest at q(0): q_{−1} = q(0), s1 = s2 = 0."""
        return np.concatenate([q, np.zeros(12)])

    def estimate(self, state, q, values):
        """(x̂̇ = J q̇_f, x̃ = 0, q̇_f) at this tick."""
        _, qdot_f, _ = backward_difference_step(
            q, values[:6], values[6:], self._b, self._a, self._time_step)
        return state.J @ qdot_f, self._zero6, qdot_f

    def step(self, state, q, values, estimate, F):
        _, _, delay_line = backward_difference_step(
            q, values[:6], values[6:], self._b, self._a, self._time_step)
        return np.concatenate([q, delay_line])


class FusedObserverController(LeafSystem):
    """A velocity source (the observer (3.3)–(3.4)/(4.1)–(4.2), or the
    backward difference + Butterworth (3.64)) and the observer-based
    controller (3.8)/(4.4) of one OperationalSpaceModel and one task
    trajectory, in one system (module docstring for the tick).

    .. pydrake_system::
        name: FusedObserverController
        input_ports:
        - q_measured
        output_ports:
        - actuation
        - tracking_error
        - F_command
        - xdot_hat
        - qdot_hat
        - x_tilde

    model: the controllers' OperationalSpaceModel; trajectory: any object
    with pose_and_derivatives(t); k_s, k_nd, k_i: ObserverBasedController's
    gains; source: an ObserverSource (its k_i is the controller's) or a
    BackwardDifferenceSource.

    Outputs as the composed systems': actuation = Γ and tracking_error = e,
    latched state (the station applies Γ after its command delay);
    F_command, xdot_hat, qdot_hat (the joint velocity estimate: J⁻¹x̂̇, or
    q̇_f), x_tilde: this tick's, from the state and q_measured (direct
    feedthrough of q_measured and the time; nothing feeds back into
    q_measured within a tick).

    Timing: an initialization event sets the source's initial state (at
    rest) and latches Γ, e at t = 0; the periodic update every `time_step`
    (offset 0) latches Γ, e of the tick and advances the source's state to
    t_k + T (the observer with the F of the same tick).
    """

    def __init__(self, *, time_step, model, trajectory, k_s, k_nd, k_i=None,
                 source):
        super().__init__()
        owner = "FusedObserverController"
        self._time_step = validation.time_step(f"{owner}.time_step", time_step)
        self._model = model
        if not callable(getattr(trajectory, "pose_and_derivatives", None)):
            raise ValueError(f"{owner}: trajectory = {trajectory!r} has no "
                             "pose_and_derivatives(t)")
        if not isinstance(source, (ObserverSource, BackwardDifferenceSource)):
            raise ValueError(f"{owner}: source = {source!r}: allowed an "
                             "ObserverSource or a BackwardDifferenceSource")
        self._trajectory = trajectory
        self._source = source
        self._k_s = validation.task_gains(f"{owner}.k_s", k_s)
        self._k_nd = validation.task_gains(f"{owner}.k_nd", k_nd)
        self._k_i = validation.task_gains(f"{owner}.k_i",
                                          np.zeros(6) if k_i is None else k_i)
        self._zero6 = np.zeros(6)

        self._q_port = self.DeclareVectorInputPort("q_measured", 6)
        self._source_index = self.DeclareDiscreteState(source.size)
        self._actuation_index = self.DeclareDiscreteState(6)
        self._error_index = self.DeclareDiscreteState(6)

        q_ticket = self.input_port_ticket(self._q_port.get_index())
        self._opspace = self.DeclareCacheEntry(
            f"{owner} opspace", ValueProducer(
                allocate=lambda: AbstractValue.Make(None),
                calc=lambda context, value: value.set_value(
                    self._model.evaluate(self._q_port.Eval(context)))),
            {q_ticket})
        self._tick = self.DeclareCacheEntry(
            f"{owner} tick", ValueProducer(
                allocate=lambda: AbstractValue.Make(None),
                calc=lambda context, value: value.set_value(
                    self._calc_tick(context))),
            {self.time_ticket(), q_ticket, self.xd_ticket()})
        self.DeclareInitializationUnrestrictedUpdateEvent(self._Initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._time_step, offset_sec=0.0, update=self._Update)

        self._actuation_port = self.DeclareStateOutputPort(
            "actuation", self._actuation_index)
        self._error_port = self.DeclareStateOutputPort(
            "tracking_error", self._error_index)
        for name, pick in (("F_command", lambda tick: tick[3].F),
                           ("xdot_hat", lambda tick: tick[2][0]),
                           ("qdot_hat", lambda tick: tick[2][2]),
                           ("x_tilde", lambda tick: tick[2][1])):
            self.DeclareVectorOutputPort(
                name, 6, lambda context, output, pick=pick:
                output.SetFromVector(pick(self._tick.Eval(context))),
                prerequisites_of_calc={self._tick.ticket()})

    def time_step(self):
        return self._time_step

    def get_input_port_q_measured(self):
        return self._q_port

    def get_output_port_actuation(self):
        return self._actuation_port

    def get_output_port_tracking_error(self):
        return self._error_port

    def source_state_index(self):
        """Discrete-state group of the velocity source's state."""
        return self._source_index

    def _calc_tick(self, context):
        """(state, q, the source's estimate, the law's command) of this tick."""
        state = self._opspace.Eval(context)
        q = self._q_port.Eval(context)
        return self._law(state, q, context.get_discrete_state(
            self._source_index).value(), context.get_time())

    def _law(self, state, q, values, t):
        estimate = self._source.estimate(state, q, values)
        xdot_hat, x_tilde, _ = estimate
        command = observer_based_control_law(
            state, self._trajectory.pose_and_derivatives(t), xdot_hat, x_tilde,
            self._zero6, self._k_s, self._k_nd, self._k_i)
        return state, q, estimate, command

    def _Initialize(self, context, discrete):
        state = self._opspace.Eval(context)
        q = self._q_port.Eval(context)
        values = self._source.initial(state, q)
        command = self._law(state, q, values, context.get_time())[3]
        stored = discrete.get_mutable_discrete_state()
        stored.set_value(self._source_index, values)
        stored.set_value(self._actuation_index, command.Gamma)
        stored.set_value(self._error_index, command.e)

    def _Update(self, context, discrete_state):
        state, q, estimate, command = self._tick.Eval(context)
        discrete_state.set_value(self._source_index, self._source.step(
            state, q, context.get_discrete_state(self._source_index).value(),
            estimate, command.F))
        discrete_state.set_value(self._actuation_index, command.Gamma)
        discrete_state.set_value(self._error_index, command.e)
