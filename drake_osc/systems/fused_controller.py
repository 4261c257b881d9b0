"""The thesis' free-motion stacks as one LeafSystem each: the fast path.

One periodic update per 1 ms tick computes what a composed loop's
OperationalSpaceDynamics, TaskReferenceSource, velocity source, controller
and (ch. 5–7) FrictionAdapter compute, by the same functions in the same
order:

    state      = model.evaluate(q_k)                                  (2.3)
    x_d, ẋ_d, ẍ_d = trajectory.pose_and_derivatives(t_k)
    x̂̇_k, x̃_k, q̇̂_k = the velocity source at q_k (ObserverSource: (3.49),
                 (3.3); BackwardDifferenceSource: (3.64), x̂̇ = J q̇_f, x̃ = 0)
    τ̂_f, f̂     = the friction estimate of θ̂_k (5.19)–(5.20), (6.7)–(6.8),
                 (7.11)–(7.12), or zeros (ObservedFriction, FilteredFriction)
    F, Γ, e    = the law (ObserverBasedLaw (3.8)/(4.4)/(5.21);
                 FilteredAdaptiveLaw (6.9))
    at t_k + T: the source's state (the observer with this tick's F and f̂),
                 θ̂ by (5.53)/(7.43) or (6.5)

and latches Γ and e (and, as the ch. 6 controller does, F and r), so its
runs equal the composed loop's (tests/test_fused.py).

The compiled tick: for the observer with the linearized x̃ (3.49) and for the
backward difference, the tick is two compiled calls (kernels.fused) around
the model's terms (OperationalSpaceModel.plant_terms, velocity_terms: M, g,
J, the pose, and C q̇, J̇q̇ at three velocities; compiled too, or Drake's
14 calls with dynamics "drake"), each call the composed
systems' kernels in their order; it also computes the source's state at
t_k + T, which the update stores. In the simulator a Python-level call costs
two to four times what it costs alone (the caches are cold after the plant's
step), so the count of calls per tick is what sets the speed. The observer
with the exact x̃ ticks through the systems' functions. The composed systems
stay the API and the default: they are what a user rewires, replaces or
reads port by port; this system is what a scenario selects with
`controller.fused: true` when only the speed matters (one Python callback
per tick instead of the composed loop's dozen).
"""

from typing import NamedTuple

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_osc.common import validation
from drake_osc.kernels import fused as kernels
from drake_osc.systems.filtered_controller import (
    FilteredAdaptiveCommand, filtered_velocity_adaptive_law)
from drake_osc.systems.friction_adapter import (FrictionAdaptation,
                                                desired_joint_velocity,
                                                operational_friction)
from drake_osc.systems.observer_controller import (ObserverBasedCommand,
                                                   observer_based_control_law)
from drake_osc.systems.velocity_estimators import (BackwardDifferenceSource,
                                                   ObserverSource,
                                                   rk4_observer_step)


# ---------------------------------------------------------------------------
# The laws.
# ---------------------------------------------------------------------------

class ObserverBasedLaw:
    """ObserverBasedController's law (3.8)/(4.4)/(5.21); F is this tick's
    (the observer integrates it), Γ and e latched."""

    latches_force = False

    def __init__(self, *, k_s, k_nd, k_i=None):
        owner = "ObserverBasedLaw"
        self.k_s = validation.task_gains(f"{owner}.k_s", k_s)
        self.k_nd = validation.task_gains(f"{owner}.k_nd", k_nd)
        self.k_i = validation.task_gains(f"{owner}.k_i",
                                         np.zeros(6) if k_i is None else k_i)

    def command(self, state, reference, xdot_hat, x_tilde, f_hat):
        return observer_based_control_law(state, reference, xdot_hat, x_tilde,
                                          f_hat, self.k_s, self.k_nd, self.k_i)


class FilteredAdaptiveLaw:
    """FilteredVelocityAdaptiveController's law (6.9); F, Γ, e and r
    latched, as that controller latches them."""

    latches_force = True

    def __init__(self, *, k, K_f):
        owner = "FilteredAdaptiveLaw"
        self.k = validation.finite_real(f"{owner}.k", k, above=0.0, units="1/s")
        self.K_f = validation.real_vector(f"{owner}.K_f", K_f, 6, above=0.0,
                                          units="1/s")

    def command(self, state, reference, xdot_hat, x_tilde, f_hat):
        return filtered_velocity_adaptive_law(state, reference, xdot_hat,
                                              f_hat, self.k, self.K_f)


# ---------------------------------------------------------------------------
# The friction adaptation, by the FrictionAdapter's own FrictionAdaptation.
# ---------------------------------------------------------------------------

class FrictionStage:
    """What the two friction stages share: the FrictionAdaptation of one of
    `laws`, q̇_d = J⁻¹ẋ_d when it reads it, and the estimate (τ̂_f, f̂)."""

    def __init__(self, adaptation, laws, name):
        if not (isinstance(adaptation, FrictionAdaptation)
                and adaptation.law in laws):
            raise ValueError(f"{name}: adaptation = {adaptation!r}: allowed a "
                             "FrictionAdaptation of law "
                             + " or ".join(map(repr, laws)))
        self.adaptation = adaptation

    def desired_joint_velocity(self, state, reference):
        """q̇_d = J⁻¹ẋ_d when the law reads it, else None."""
        return (desired_joint_velocity(state.J_inv, reference.xdot_d)
                if self.adaptation.uses_desired else None)

    def estimate(self, state, values, joint_velocity, qdot_desired):
        """(τ̂_f, f̂) at this tick, from θ̂ = values[:18]."""
        tau = self.adaptation.estimate(values[:18], joint_velocity,
                                       qdot_desired)
        return tau, operational_friction(state.J_inv, tau)


class ObservedFriction(FrictionStage):
    """Laws "observed" (5.53) and "desired" (7.43) of ch. 5 and 7: state
    [θ̂; q_{k−1}; q̇̂_{k−1} (; q̇_d,k−1)]; f̂ = J⁻ᵀ W θ̂ (5.20)/(7.12) feeds
    the observer and the law of the same tick."""

    def __init__(self, adaptation):
        super().__init__(adaptation, ("observed", "desired"), "ObservedFriction")
        self.size = 18 + 12 + (6 if adaptation.uses_desired else 0)

    @staticmethod
    def _pack(theta, q, qdot_hat, qdot_desired):
        return np.concatenate([theta, q, qdot_hat] + (
            [] if qdot_desired is None else [qdot_desired]))

    def initial(self, q, joint_velocity, qdot_desired):
        """θ̂(0) and the t = 0 sample as the previous one."""
        return self._pack(self.adaptation.theta_initial, q, joint_velocity,
                          qdot_desired)

    def step(self, state, q, values, joint_velocity, qdot_desired, reference,
             e):
        """θ̂ at t_k + T (held when the adaptation is disabled) and this
        tick's sample as the previous one."""
        theta = values[:18]
        if self.adaptation.enabled:
            theta = self.adaptation.observer_step(
                theta, state, q, values[18:24], values[24:30],
                values[30:36] if qdot_desired is not None else None)
        return self._pack(theta, q, joint_velocity, qdot_desired)


class FilteredFriction(FrictionStage):
    """Law "filtered" (6.5) of ch. 6: state θ̂; f̂_f = J⁻ᵀ W(q̇_f) θ̂ (6.8)
    feeds the law."""

    size = 18

    def __init__(self, adaptation):
        super().__init__(adaptation, ("filtered",), "FilteredFriction")

    def initial(self, q, joint_velocity, qdot_desired):
        return self.adaptation.theta_initial.copy()

    def step(self, state, q, values, joint_velocity, qdot_desired, reference,
             e):
        """θ̂ at t_k + T by (6.5) from this tick's q̇_f, ẋ_d and e."""
        if not self.adaptation.enabled:
            return values
        return self.adaptation.filtered_step(values, state, joint_velocity,
                                             reference.xdot_d, e, qdot_desired)


# ---------------------------------------------------------------------------
# The system.
# ---------------------------------------------------------------------------

class Tick(NamedTuple):
    """What one tick computes: the OperationalSpaceState (TickTerms on the
    compiled tick), q_k, the reference, the source's (x̂̇, x̃, joint
    velocity), q̇_d = J⁻¹ẋ_d (or None), τ̂_f and f̂ (zeros without
    friction), the law's command (F, Γ, e, ...), and the source's state at
    t_k + T when the tick has computed it (the compiled tick), else None."""
    state: object
    q: np.ndarray
    reference: object
    estimate: tuple
    qdot_desired: object
    tau_f_hat: np.ndarray
    f_hat: np.ndarray
    command: object
    next_source: object = None


class TickTerms(NamedTuple):
    """The operational-space terms of the compiled tick at q (2.3), under
    the names of OperationalSpaceState's fields that the friction stages
    read."""
    q: np.ndarray
    p_WE: np.ndarray
    R_WE: np.ndarray
    J: np.ndarray
    J_inv: np.ndarray
    A: np.ndarray
    Lambda: np.ndarray
    p: np.ndarray


# Where v, q̇₊ and q̇₋ are among each begin kernel's results.
_PSI_VELOCITIES = {kernels.observer_tick_begin: (9, 10, 11),
                   kernels.backward_difference_tick_begin: (10, 13, 14)}


class FusedTaskSpaceController(LeafSystem):
    """A velocity source, a law and optionally the friction adaptation of one
    OperationalSpaceModel and one task trajectory, in one system (module
    docstring for the tick):

      ch. 3/4:  ObserverBasedLaw + ObserverSource or BackwardDifferenceSource
      ch. 5/7:  ObserverBasedLaw + ObserverSource + ObservedFriction
      ch. 6:    FilteredAdaptiveLaw + BackwardDifferenceSource
                + FilteredFriction

    .. pydrake_system::
        name: FusedTaskSpaceController
        input_ports:
        - q_measured
        output_ports:
        - actuation
        - tracking_error
        - F_command
        - filtered_tracking_error (FilteredAdaptiveLaw)
        - xdot_hat
        - qdot_hat
        - x_tilde
        - theta_hat (with friction)
        - tau_f_hat (with friction)
        - f_hat (with friction)

    model: the controllers' OperationalSpaceModel; trajectory: any object
    with pose_and_derivatives(t); law, source, friction: as above (the
    observer's k_i is the law's).

    Outputs as the composed systems': actuation = Γ and tracking_error = e
    latched state (the station applies Γ after its command delay), and
    F_command and filtered_tracking_error too for the ch. 6 law; F_command
    of the observer-based law, xdot_hat, qdot_hat (the joint velocity
    estimate: J⁻¹x̂̇, or q̇_f), x_tilde, tau_f_hat, f_hat: this tick's, from
    the state and q_measured (direct feedthrough of q_measured and the time;
    nothing feeds back into q_measured within a tick); theta_hat: state.

    Timing: an initialization event sets the source's initial state (at
    rest), θ̂(0) and the previous sample, and latches the law at t = 0 (a
    discrete update, as the composed controllers' latch at t = 0: a
    station's command hold, which latches at t = 0 too, sees the same
    command as in the composed loop: see drake_osc.systems.command_latch); the
    periodic update every `time_step` (offset 0) latches the law of the tick
    and advances the source (the observer with this tick's F and f̂) and θ̂
    to t_k + T.
    """

    # {law type: (the velocity sources, the friction stages it takes)}
    LAWS = {ObserverBasedLaw: ((ObserverSource, BackwardDifferenceSource),
                               (ObservedFriction,)),
            FilteredAdaptiveLaw: ((BackwardDifferenceSource,),
                                  (FilteredFriction,))}

    def __init__(self, *, time_step, model, trajectory, law, source,
                 friction=None):
        super().__init__()
        owner = type(self).__name__
        self._time_step = validation.time_step(f"{owner}.time_step", time_step)
        self._model = model
        if not callable(getattr(trajectory, "pose_and_derivatives", None)):
            raise ValueError(f"{owner}: trajectory = {trajectory!r} has no "
                             "pose_and_derivatives(t)")
        allowed = self.LAWS
        if type(law) not in allowed:
            raise ValueError(f"{owner}: law = {law!r}: allowed "
                             + " or ".join(c.__name__ for c in allowed))
        sources, frictions = allowed[type(law)]
        if not isinstance(source, sources):
            raise ValueError(f"{owner}: source = {source!r}: allowed with "
                             f"{type(law).__name__} "
                             + " or ".join(c.__name__ for c in sources))
        if friction is not None and not (
                isinstance(friction, frictions)
                and (not isinstance(friction, ObservedFriction)
                     or isinstance(source, ObserverSource))):
            raise ValueError(f"{owner}: friction = {friction!r}: allowed None "
                             f"or, with {type(law).__name__} and "
                             f"{type(source).__name__}, "
                             + " or ".join(c.__name__ for c in frictions)
                             + " (ObservedFriction needs the ObserverSource)")
        self._trajectory = trajectory
        self._law_of_tick = law
        self._source = source
        self._friction = friction
        self._zero6 = np.zeros(6)
        # The compiled tick (kernels.fused) of every stack but the observer
        # with the exact estimation error, which ticks through the systems'
        # functions.
        self._compiled = (
            self._observer_tick if isinstance(source, ObserverSource)
            and source.estimation_error == "linearized" else
            self._backward_difference_tick
            if isinstance(source, BackwardDifferenceSource) else None)

        self._q_port = self.DeclareVectorInputPort("q_measured", 6)
        self._source_index = self.DeclareDiscreteState(source.size)
        self._friction_index = (None if friction is None
                                else self.DeclareDiscreteState(friction.size))
        self._actuation_index = self.DeclareDiscreteState(6)
        self._error_index = self.DeclareDiscreteState(6)
        self._F_index = self._r_index = None
        if law.latches_force:
            self._F_index = self.DeclareDiscreteState(6)
            self._r_index = self.DeclareDiscreteState(6)

        q_ticket = self.input_port_ticket(self._q_port.get_index())
        law_tickets = self.DeclareLawInputs()
        self._opspace = self.DeclareCacheEntry(
            f"{owner} opspace", ValueProducer(
                allocate=lambda: AbstractValue.Make(None),
                calc=self._CalcOpspace), {q_ticket})
        self._tick = self.DeclareCacheEntry(
            f"{owner} tick", ValueProducer(
                allocate=lambda: AbstractValue.Make(None),
                calc=self._CalcTick),
            {self.time_ticket(), q_ticket, self.xd_ticket(), *law_tickets})
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._time_step, offset_sec=0.0, update=self._Update)

        self._actuation_port = self.DeclareStateOutputPort(
            "actuation", self._actuation_index)
        # Every other output is also a block of the output "logged" (their
        # concatenation, logged_layout()): a run logs it with one logger, one
        # Python callback a tick instead of one per output.
        self._logged = []
        self._error_port = self.DeclareLoggedState("tracking_error",
                                                   self._error_index)
        if law.latches_force:
            self.DeclareLoggedState("F_command", self._F_index)
            self.DeclareLoggedState("filtered_tracking_error", self._r_index)
        else:
            self.DeclareLoggedTickOutput("F_command", lambda tick: tick.command.F)
        self.DeclareLoggedTickOutput("xdot_hat", lambda tick: tick.estimate[0])
        self.DeclareLoggedTickOutput("qdot_hat", lambda tick: tick.estimate[2])
        self.DeclareLoggedTickOutput("x_tilde", lambda tick: tick.estimate[1])
        if friction is not None:
            self.DeclareLoggedOutput(
                "theta_hat", 18, lambda context: context.get_discrete_state(
                    self._friction_index).value()[:18], {self.xd_ticket()})
            self.DeclareLoggedTickOutput("tau_f_hat",
                                         lambda tick: tick.tau_f_hat)
            self.DeclareLoggedTickOutput("f_hat", lambda tick: tick.f_hat)
        self.DeclareLawOutputs()
        self._log_rows, start = {}, 0
        for name, size, _, _ in self._logged:
            self._log_rows[name] = slice(start, start + size)
            start += size
        self.DeclareVectorOutputPort(
            "logged", start, self._CalcLogged,
            prerequisites_of_calc={self._tick.ticket(), self.xd_ticket()})

    # The outputs: each also a block of "logged".
    def DeclareLoggedOutput(self, name, size, value, prerequisites, pick=None):
        """The vector output `name` (size) = value(context), which depends
        on `prerequisites` (tickets), and its block of "logged"; pick: the
        same value as a function of this tick's Tick, when it is one (the
        "logged" output then evaluates the tick once for all its blocks)."""
        self._logged.append((name, size, value, pick))
        return self.DeclareVectorOutputPort(
            name, size, lambda context, output: output.SetFromVector(
                value(context)), prerequisites_of_calc=set(prerequisites))

    def DeclareLoggedTickOutput(self, name, pick):
        """The 6-vector output `name` = pick(this tick's Tick)."""
        return self.DeclareLoggedOutput(
            name, 6, lambda context: pick(self._tick.Eval(context)),
            {self._tick.ticket()}, pick)

    def DeclareLoggedState(self, name, index):
        """The state output `name` of discrete-state group `index`."""
        port = self.DeclareStateOutputPort(name, index)
        self._logged.append((name, port.size(), lambda context:
                             context.get_discrete_state(index).value(), None))
        return port

    def logged_layout(self):
        """{output name: its rows in the output "logged"}: every output but
        the actuation."""
        return dict(self._log_rows)

    def DeclareLawOutputs(self):
        """Declares the law's outputs beyond the base's (called at the end
        of __init__, before "logged"), by DeclareLoggedOutput."""

    # What a subclass with a law of more inputs than q_measured changes.
    def DeclareLawInputs(self):
        """Declares the law's input ports beyond q_measured (called in
        __init__ before the tick's cache entry); returns their tickets."""
        return []

    def CalcLawCommand(self, context, state, reference, xdot_hat, x_tilde,
                       f_hat):
        """The law's command at the tick of `context` (the generic tick:
        the systems' functions)."""
        return self._law_of_tick.command(state, reference, xdot_hat, x_tilde,
                                         f_hat)

    def ObserverForce(self, command):
        """The force the observer integrates: the law's F."""
        return command.F

    def TrackedReference(self, context, plant, reference):
        """(the arrays p_WEd, R_WEd, ẋ_d, ẍ_d of the reference the law
        tracks at the compiled tick, the law's inputs of the tick) given
        the plant's terms (p_WE, R_WE, J, A, g) and the task reference: the
        task's, and None."""
        p_WEd, R_WEd, xdot_d, xddot_d = reference
        return (np.asarray(p_WEd, dtype=float), np.asarray(R_WEd, dtype=float),
                np.asarray(xdot_d, dtype=float),
                np.asarray(xddot_d, dtype=float)), None

    def ObserverLawEnd(self, arguments, e, law_inputs):
        """(the command, Λ⁻¹, F − p + k_i x̃ − f̂, k x̃, ẏ₁, q̂⁺, y⁺): the
        second compiled call of an observer tick, given the arguments of
        kernels.fused.observer_tick_end."""
        F, Gamma, *stage = kernels.observer_tick_end(*arguments)
        return (ObserverBasedCommand(F, Gamma, e), *stage)

    def BackwardDifferenceLawEnd(self, arguments, e, law_inputs):
        """The command of an observer-based law's backward-difference tick,
        given the arguments of kernels.fused.observer_law_end."""
        return ObserverBasedCommand(*kernels.observer_law_end(*arguments), e)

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

    # Calc*: the names the bench's per-system breakdown times.
    def _CalcLogged(self, context, output):
        """"logged": every block, the tick's from one evaluation of it."""
        tick = self._tick.Eval(context)
        output.SetFromVector(np.concatenate([
            value(context) if pick is None else pick(tick)
            for _, _, value, pick in self._logged]))

    def _CalcOpspace(self, context, value):
        value.set_value(self._model.evaluate(self._q_port.Eval(context)))

    def _CalcTick(self, context, value):
        if self._compiled is not None:
            value.set_value(self._compiled(context))
            return
        value.set_value(self._law(context, self._opspace.Eval(context),
                                  self._q_port.Eval(context),
                                  self._values(context, self._source_index),
                                  self._values(context, self._friction_index)))

    def _tick_inputs(self, context):
        """(q, the plant's terms at q, the task reference, the reference the
        law tracks and the law's inputs (TrackedReference), the source's
        state) of a compiled tick."""
        q = self._q_port.Eval(context)
        plant = self._model.plant_terms(q)
        reference = self._trajectory.pose_and_derivatives(context.get_time())
        tracked, law_inputs = self.TrackedReference(context, plant, reference)
        return (q, plant, reference, tracked, law_inputs,
                self._values(context, self._source_index))

    def _begin(self, begin, q, *args):
        """begin(*args) (a kernels.fused ..._begin), with evaluate's
        singularity check when its bound κ_F does not settle it."""
        model = self._model
        try:
            results = begin(*args)
            bound = results[4]
        except np.linalg.LinAlgError:
            bound = np.inf
        if not bound <= model.max_condition_number:
            # Raises SingularConfigurationError, or passes by the SVD (with
            # the context's positions at q, as velocity_terms needs them).
            model.evaluate(q)
        return results

    def _friction_estimate(self, context, terms, reference, joint_velocity):
        """(q̇_d or None, τ̂_f, f̂) of the friction stage (zeros without)."""
        if self._friction is None:
            return None, self._zero6, self._zero6
        qdot_desired = self._friction.desired_joint_velocity(terms, reference)
        tau, f_hat = self._friction.estimate(
            terms, self._values(context, self._friction_index), joint_velocity,
            qdot_desired)
        return qdot_desired, tau, f_hat

    def _psi_rows(self, rows):
        """(the Ψ terms of kernels.fused.psi_term, (C q̇̂, bias) at q̇̂) of
        the velocity terms' rows [C q̇; spatial bias] at q̇₊, q̇₋ and q̇̂, or
        of one row, at q̇̂, when x̂̇ = v (Ψ's polarization then needs the
        terms at J⁻¹x̂̇ alone: the flag)."""
        if len(rows) == 1:
            hat = (rows[0, :-6], rows[0, -6:])
            return (*hat, self._zero6, self._zero6, True), hat
        return ((rows[0, :-6], rows[0, -6:], rows[1, :-6], rows[1, -6:], False),
                (rows[2, :-6], rows[2, -6:]))

    def _begin_with_terms(self, begin, begin_with_terms, q, *args):
        """(begin's results, the Ψ terms of kernels.fused.psi_term, the terms
        at q̇̂) from the velocity terms' rows (_psi_rows): those of one
        compiled call when the model's terms are compiled (begin_with_terms,
        its psi_velocity_terms rows), else begin's and the model's
        velocity_terms_at (Drake's calls) at q̇₊, q̇₋, q̇̂, or at q̇̂ alone
        when x̂̇ = v. `args` are begin's; x̂̇ and q̇̂ are its results 5 and
        7, v, q̇₊, q̇₋ those of _PSI_VELOCITIES."""
        chain = self._model.serial_chain
        if chain is None:
            results = self._begin(begin, q, *args)
            v, plus, minus = (results[i] for i in _PSI_VELOCITIES[begin])
            qdot_hat = results[7]
            rows = (self._model.velocity_terms_at(qdot_hat)
                    if (results[5] == v).all() else
                    self._model.velocity_terms_at(plus, minus, qdot_hat))
        else:
            *results, rows = self._begin(begin_with_terms, q, *args,
                                         *chain.kernel_arguments())
        return (results, *self._psi_rows(rows))

    def _backward_difference_tick(self, context):
        """The tick of a backward-difference stack (ch. 3 BD, ch. 6) in two
        compiled calls around the plant's terms (kernels.fused)."""
        law, source = self._law_of_tick, self._source
        q, (p_WE, R_WE, J_spatial, A, g), reference, (
            p_WEd, R_WEd, xdot_d, xddot_d), law_inputs, values = (
                self._tick_inputs(context))
        filtered = isinstance(law, FilteredAdaptiveLaw)
        (J, J_inv, Lambda, p, _, xdot_hat, qdot_f, qdot_hat, delay_next, e,
         v_ref, e_dot, r, qdot_plus, qdot_minus), psi, _ = (
            self._begin_with_terms(
                kernels.backward_difference_tick_begin,
                kernels.backward_difference_tick_begin_with_terms, q,
                J_spatial, A, g, p_WE, R_WE, q, values[:6], values[6:],
                source.b, source.a, source.time_step, p_WEd, R_WEd, xdot_d,
                law.K_f if filtered else law.k_s, filtered))
        terms = TickTerms(q, p_WE, R_WE, J, J_inv, A, Lambda, p)
        qdot_desired, tau, f_hat = self._friction_estimate(context, terms,
                                                           reference, qdot_f)
        if filtered:
            F, Gamma = kernels.filtered_law_end(
                J, J_inv, A, Lambda, p, xddot_d, e_dot, r, f_hat, *psi,
                law.k, law.K_f)
            command = FilteredAdaptiveCommand(F, Gamma, e, r)
        else:
            command = self.BackwardDifferenceLawEnd(
                (J, J_inv, A, Lambda, p, e, v_ref, xdot_d, xddot_d, xdot_hat,
                 self._zero6, f_hat, *psi, law.k_s, law.k_nd, law.k_i), e,
                law_inputs)
        return Tick(terms, q, reference, (xdot_hat, self._zero6, qdot_f),
                    qdot_desired, tau, f_hat, command,
                    np.concatenate([q, delay_next]))

    def _observer_tick(self, context):
        """The tick of an observer-based stack in two compiled calls around
        the plant's terms (kernels.fused), with the source's next state."""
        model, law, source = self._model, self._law_of_tick, self._source
        q, (p_WE, R_WE, J_spatial, A, g), reference, (
            p_WEd, R_WEd, xdot_d, xddot_d), law_inputs, values = (
                self._tick_inputs(context))
        q_hat, y = values[:6], values[6:]
        # Ψ(x, x̂̇)x̂̇ of the observer: the terms at q̇̂ too (when x̂̇ = v, those
        # that Ψ's polarization already has).
        (J, J_inv, Lambda, p, _, xdot_hat, x_tilde, qdot_hat, e, v_ref,
         qdot_plus, qdot_minus), psi, (C_hat, bias_hat) = (
            self._begin_with_terms(
                kernels.observer_tick_begin,
                kernels.observer_tick_begin_with_terms, q, J_spatial, A, g,
                p_WE, R_WE, q, q_hat, y, source.k, p_WEd, R_WEd, xdot_d,
                law.k_s))
        terms = TickTerms(q, p_WE, R_WE, J, J_inv, A, Lambda, p)
        qdot_desired, tau, f_hat = self._friction_estimate(context, terms,
                                                           reference, qdot_hat)
        T = source.time_step
        euler = source.integrator == "euler"
        (command, Lambda_inv, held_force, k_x_tilde, dy1, q_hat_next,
         y_next) = self.ObserverLawEnd(
            (J, J_inv, A, Lambda, p, e, v_ref, xdot_d, xddot_d, xdot_hat,
             x_tilde, f_hat, *psi[:4], C_hat, bias_hat, psi[4], law.k_s,
             law.k_nd, law.k_i, source.k, source.k_i, q_hat, y, T, euler), e,
            law_inputs)
        if not euler:  # RK4: the three more stages of observer_step
            chain = model.serial_chain
            q_hat_next, y_next = rk4_observer_step(
                q_hat, y, dy1, held_force, k_x_tilde, Lambda_inv, J_inv, A, T,
                model.velocity_terms,
                None if chain is None else chain.kernel_arguments())
        return Tick(terms, q, reference, (xdot_hat, x_tilde, qdot_hat),
                    qdot_desired, tau, f_hat, command,
                    np.concatenate([q_hat_next, y_next]))

    def _law(self, context, state, q, source_values, friction_values):
        reference = self._trajectory.pose_and_derivatives(context.get_time())
        estimate = self._source.estimate(state, q, source_values)
        xdot_hat, x_tilde, joint_velocity = estimate
        qdot_desired, tau, f_hat = None, self._zero6, self._zero6
        if self._friction is not None:
            qdot_desired = self._friction.desired_joint_velocity(state,
                                                                 reference)
            tau, f_hat = self._friction.estimate(state, friction_values,
                                                 joint_velocity, qdot_desired)
        command = self.CalcLawCommand(context, state, reference, xdot_hat,
                                      x_tilde, f_hat)
        return Tick(state, q, reference, estimate, qdot_desired, tau, f_hat,
                    command)

    def _latch(self, values, command):
        values.set_value(self._actuation_index, command.Gamma)
        values.set_value(self._error_index, command.e)
        if self._F_index is not None:
            values.set_value(self._F_index, command.F)
            values.set_value(self._r_index, command.r)

    def _Initialize(self, context, stored):
        state = self._opspace.Eval(context)
        q = self._q_port.Eval(context)
        source_values = self._source.initial(state, q)
        friction_values = None
        if self._friction is not None:
            reference = self._trajectory.pose_and_derivatives(context.get_time())
            friction_values = self._friction.initial(
                q, self._source.estimate(state, q, source_values)[2],
                self._friction.desired_joint_velocity(state, reference))
            stored.set_value(self._friction_index, friction_values)
        stored.set_value(self._source_index, source_values)
        self._latch(stored, self._law(context, state, q, source_values,
                                      friction_values).command)

    def _Update(self, context, discrete_state):
        tick = self._tick.Eval(context)
        discrete_state.set_value(self._source_index, tick.next_source
                                 if tick.next_source is not None else
                                 self._source.step(
            tick.state, tick.q, self._values(context, self._source_index),
            tick.estimate, self.ObserverForce(tick.command), tick.f_hat))
        if self._friction is not None:
            discrete_state.set_value(self._friction_index, self._friction.step(
                tick.state, tick.q, self._values(context, self._friction_index),
                tick.estimate[2], tick.qdot_desired, tick.reference,
                tick.command.e))
        self._latch(discrete_state, tick.command)
