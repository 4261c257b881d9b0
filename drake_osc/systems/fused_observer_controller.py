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

from typing import NamedTuple

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_osc.common import validation
from drake_osc.systems.friction_adapter import (FrictionAdaptation,
                                                operational_friction)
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

    def step(self, state, q, values, estimate, F, f_hat):
        """[q̂; y] at t_k + T: observer_step with this tick's F and f̂."""
        q_hat, y = observer_step(
            state, values[:6], values[6:], F, f_hat, self.k, self.k_i,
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

    def step(self, state, q, values, estimate, F, f_hat):
        _, _, delay_line = backward_difference_step(
            q, values[:6], values[6:], self._b, self._a, self._time_step)
        return np.concatenate([q, delay_line])


class ObservedFriction:
    """The FrictionAdapter of ch. 5 and 7 (laws "observed" (5.53) and
    "desired" (7.43)): its state [θ̂; q_{k−1}; q̇̂_{k−1} (; q̇_d,k−1)] and tick,
    by the adapter's own FrictionAdaptation. f̂ = J⁻ᵀ W θ̂ (5.20)/(7.12)
    feeds the observer and the law of the same tick."""

    def __init__(self, adaptation):
        if not (isinstance(adaptation, FrictionAdaptation)
                and adaptation.uses_observer):
            raise ValueError(f"ObservedFriction: adaptation = {adaptation!r}: "
                             "allowed a FrictionAdaptation of law 'observed' "
                             "or 'desired'")
        self.adaptation = adaptation
        self.size = 3 * 6 + 12 + (6 if adaptation.uses_desired else 0)

    def desired_joint_velocity(self, state, reference):
        """q̇_d = J⁻¹ẋ_d when the law reads it, else None."""
        return (state.J_inv @ reference.xdot_d if self.adaptation.uses_desired
                else None)

    @staticmethod
    def _pack(theta, q, qdot_hat, qdot_desired):
        return np.concatenate([theta, q, qdot_hat] + (
            [] if qdot_desired is None else [qdot_desired]))

    def initial(self, q, qdot_hat, qdot_desired):
        """θ̂(0) and the t = 0 sample as the previous one."""
        return self._pack(self.adaptation.theta_initial, q, qdot_hat,
                          qdot_desired)

    def estimate(self, state, values, qdot_hat, qdot_desired):
        """(τ̂_f, f̂) at this tick."""
        tau = self.adaptation.estimate(values[:18], qdot_hat, qdot_desired)
        return tau, operational_friction(state.J_inv, tau)

    def step(self, state, q, values, qdot_hat, qdot_desired):
        """θ̂ at t_k + T (held when the adaptation is disabled) and this
        tick's sample as the previous one."""
        theta = values[:18]
        if self.adaptation.enabled:
            theta = self.adaptation.observer_step(
                theta, state, q, values[18:24], values[24:30],
                values[30:36] if qdot_desired is not None else None)
        return self._pack(theta, q, qdot_hat, qdot_desired)


class Tick(NamedTuple):
    """What one tick computes: the OperationalSpaceState, q_k, the source's
    (x̂̇, x̃, q̇̂), q̇_d = J⁻¹ẋ_d (or None), τ̂_f and f̂ (zeros without
    friction), the law's command (F, Γ, e)."""
    state: object
    q: np.ndarray
    estimate: tuple
    qdot_desired: object
    tau_f_hat: np.ndarray
    f_hat: np.ndarray
    command: object


class FusedObserverController(LeafSystem):
    """A velocity source (the observer (3.3)–(3.4)/(4.1)–(4.2)/(5.1)–(5.2), or
    the backward difference + Butterworth (3.64)), the observer-based
    controller (3.8)/(4.4)/(5.21) and, for ch. 5 and 7, the friction
    adaptation (5.53)/(7.43) with its f̂ in the observer and the law, of one
    OperationalSpaceModel and one task trajectory, in one system (module
    docstring for the tick).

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
        - theta_hat (with friction)
        - tau_f_hat (with friction)
        - f_hat (with friction)

    model: the controllers' OperationalSpaceModel; trajectory: any object
    with pose_and_derivatives(t); k_s, k_nd, k_i: ObserverBasedController's
    gains; source: an ObserverSource (its k_i is the controller's) or a
    BackwardDifferenceSource; friction: None, or an ObservedFriction (with
    an ObserverSource).

    Outputs as the composed systems': actuation = Γ and tracking_error = e,
    latched state (the station applies Γ after its command delay);
    F_command, xdot_hat, qdot_hat (the joint velocity estimate: J⁻¹x̂̇, or
    q̇_f), x_tilde, tau_f_hat, f_hat: this tick's, from the state and
    q_measured (direct feedthrough of q_measured and the time; nothing
    feeds back into q_measured within a tick); theta_hat: state.

    Timing: an initialization event sets the source's initial state (at
    rest), θ̂(0) and the previous sample, and latches Γ, e at t = 0; the
    periodic update every `time_step` (offset 0) latches Γ, e of the tick
    and advances the source (the observer with this tick's F and f̂) and
    θ̂ to t_k + T.
    """

    def __init__(self, *, time_step, model, trajectory, k_s, k_nd, k_i=None,
                 source, friction=None):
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
        if friction is not None and not (isinstance(friction, ObservedFriction)
                                         and isinstance(source, ObserverSource)):
            raise ValueError(f"{owner}: friction = {friction!r}: allowed None, "
                             "or an ObservedFriction with an ObserverSource")
        self._trajectory = trajectory
        self._source = source
        self._friction = friction
        self._k_s = validation.task_gains(f"{owner}.k_s", k_s)
        self._k_nd = validation.task_gains(f"{owner}.k_nd", k_nd)
        self._k_i = validation.task_gains(f"{owner}.k_i",
                                          np.zeros(6) if k_i is None else k_i)
        self._zero6 = np.zeros(6)

        self._q_port = self.DeclareVectorInputPort("q_measured", 6)
        self._source_index = self.DeclareDiscreteState(source.size)
        self._friction_index = (None if friction is None
                                else self.DeclareDiscreteState(friction.size))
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
        picks = [("F_command", lambda tick: tick.command.F),
                 ("xdot_hat", lambda tick: tick.estimate[0]),
                 ("qdot_hat", lambda tick: tick.estimate[2]),
                 ("x_tilde", lambda tick: tick.estimate[1])]
        if friction is not None:
            self.DeclareVectorOutputPort(
                "theta_hat", 18, lambda context, output: output.SetFromVector(
                    context.get_discrete_state(
                        self._friction_index).value()[:18]),
                prerequisites_of_calc={self.xd_ticket()})
            picks += [("tau_f_hat", lambda tick: tick.tau_f_hat),
                      ("f_hat", lambda tick: tick.f_hat)]
        for name, pick in picks:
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

    def _values(self, context, index):
        return (None if index is None
                else context.get_discrete_state(index).value())

    def _calc_tick(self, context):
        return self._law(self._opspace.Eval(context), self._q_port.Eval(context),
                         self._values(context, self._source_index),
                         self._values(context, self._friction_index),
                         context.get_time())

    def _law(self, state, q, source_values, friction_values, t):
        reference = self._trajectory.pose_and_derivatives(t)
        estimate = self._source.estimate(state, q, source_values)
        xdot_hat, x_tilde, qdot_hat = estimate
        qdot_desired, tau, f_hat = None, self._zero6, self._zero6
        if self._friction is not None:
            qdot_desired = self._friction.desired_joint_velocity(state,
                                                                 reference)
            tau, f_hat = self._friction.estimate(state, friction_values,
                                                 qdot_hat, qdot_desired)
        command = observer_based_control_law(
            state, reference, xdot_hat, x_tilde, f_hat, self._k_s, self._k_nd,
            self._k_i)
        return Tick(state, q, estimate, qdot_desired, tau, f_hat, command)

    def _Initialize(self, context, discrete):
        state = self._opspace.Eval(context)
        q = self._q_port.Eval(context)
        source_values = self._source.initial(state, q)
        friction_values = None
        stored = discrete.get_mutable_discrete_state()
        if self._friction is not None:
            reference = self._trajectory.pose_and_derivatives(context.get_time())
            friction_values = self._friction.initial(
                q, self._source.estimate(state, q, source_values)[2],
                self._friction.desired_joint_velocity(state, reference))
            stored.set_value(self._friction_index, friction_values)
        command = self._law(state, q, source_values, friction_values,
                            context.get_time()).command
        stored.set_value(self._source_index, source_values)
        stored.set_value(self._actuation_index, command.Gamma)
        stored.set_value(self._error_index, command.e)

    def _Update(self, context, discrete_state):
        tick = self._tick.Eval(context)
        discrete_state.set_value(self._source_index, self._source.step(
            tick.state, tick.q, self._values(context, self._source_index),
            tick.estimate, tick.command.F, tick.f_hat))
        if self._friction is not None:
            discrete_state.set_value(self._friction_index, self._friction.step(
                tick.state, tick.q, self._values(context, self._friction_index),
                tick.estimate[2], tick.qdot_desired))
        discrete_state.set_value(self._actuation_index, tick.command.Gamma)
        discrete_state.set_value(self._error_index, tick.command.e)
