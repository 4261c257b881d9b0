"""The chapter 8/9 contact stacks as one LeafSystem each: the fast path of
the parallel force/motion loop.

One periodic update per 1 ms tick computes what the composed loop's
OperationalSpaceDynamics, TaskReferenceSource, velocity source,
ParallelForceMotionController, ImpactDampingSwitch and (ch. 9)
FrictionAdapter compute, by the same functions in the same order:

    mode, blend   = the switch's state (decided at t_k − T)
    d, t_a        = approach_of_tick (a return to the approach restarts them)
    x_d, ẋ_d, ẍ_d = the task reference moved by the approach (approach_reference)
    x̂̇, x̃, q̇̂      = the velocity source at q_k (ObserverSource, or the
                    BackwardDifferenceSource: x̃ = 0)
    τ̂_f, f̂        = the ch. 5 friction estimate (ch. 9), or zeros
    F, Γ, e, ...  = parallel_force_motion_law (8.1)–(8.4), (8.12), (8.46)
    at t_k + T:     the source's state (the observer driven by F_observer,
                    (8.10)–(8.11)), θ̂ (5.53)/(7.43), ∫e_force, d, t_a
                    (force_motion_latch_step), and the switch's mode, blend
                    and memory (impact_switch_step, from F_S(t_k))

The compiled tick (kernels.fused): observer_tick_begin or
backward_difference_tick_begin, the plant's Ψ terms, then
force_motion_observer_tick_end or force_motion_law_end. It equals the
composed loop (tests/test_fused.py): the composed systems call the same
kernels. What differs is what the run logs: the switch's mode and blend are
this system's outputs "mode" and "blend" (composed: impact_switch.mode,
.blend), the estimates its xdot_hat, qdot_hat and x_tilde.
"""

import dataclasses as dc
from typing import NamedTuple

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import ValueProducer

from drake_osc.common import validation
from drake_osc.kernels import fused as kernels
from drake_osc.systems.force_motion import (ForceMotionCommand,
                                            approach_of_tick,
                                            approach_reference,
                                            check_approach_ramp,
                                            check_force_motion_arguments,
                                            force_motion_latch_step,
                                            parallel_force_motion_law)
from drake_osc.systems.fused_controller import (FusedTaskSpaceController,
                                                ObservedFriction)
from drake_osc.systems.impact import (APPROACH, ImpactSwitchConfig,
                                      SwitchMemory, impact_switch_tick)
from drake_osc.systems.velocity_estimators import (BackwardDifferenceSource,
                                                   ObserverSource)


class ForceMotionLaw:
    """ParallelForceMotionController's law and ImpactDampingSwitch's rule:
    the ForceMotionParameters, X_TS (the F/T frame in the tool frame:
    sensor_pose_in_tool_frame), the switch's ImpactSwitchConfig and whether
    damping control follows an impact. F (the command) and F_observer are
    this tick's; Γ, e, the force error and the contact wrench latched."""

    latches_force = False

    def __init__(self, *, parameters, X_TS, impact=None, damping_enabled):
        owner = "ForceMotionLaw"
        check_force_motion_arguments(owner, parameters, X_TS)
        impact = ImpactSwitchConfig() if impact is None else dc.replace(impact)
        impact.validate(prefix=f"{owner}.impact")
        self.parameters = parameters
        self.k_s, self.k_nd, self.k_i = (parameters.k_s, parameters.k_nd,
                                         parameters.k_i)
        self.X_TS = RigidTransform(X_TS)
        self.R_TS = X_TS.rotation().matrix()
        self.p_TS = X_TS.translation().copy()
        self.impact = impact
        self.damping_enabled = validation.boolean(f"{owner}.damping_enabled",
                                                  damping_enabled)


class FusedForceMotionController(FusedTaskSpaceController):
    """The chapter 8 loop (ch. 9 with ObservedFriction) in one system
    (module docstring for the tick):

      ForceMotionLaw + ObserverSource or BackwardDifferenceSource
      (+ ObservedFriction, with the ObserverSource)

    .. pydrake_system::
        name: FusedForceMotionController
        input_ports:
        - q_measured
        - F_S
        - f_d_W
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
        - F_observer
        - force_error
        - f_contact
        - mode
        - blend

    Inputs and outputs as the composed systems' (ParallelForceMotionController,
    ImpactDampingSwitch, FusedTaskSpaceController): F_S the F/T reading (or
    the tool-weight-compensated one), f_d_W the desired wrench in W;
    F_command, F_observer this tick's (direct feedthrough of q_measured,
    F_S, f_d_W and the time); actuation, tracking_error, force_error,
    f_contact, mode and blend state. The switch starts in the approach.
    """

    LAWS = {ForceMotionLaw: ((ObserverSource, BackwardDifferenceSource),
                             (ObservedFriction,))}

    def __init__(self, *, time_step, model, trajectory, law, source,
                 friction=None):
        super().__init__(time_step=time_step, model=model,
                         trajectory=trajectory, law=law, source=source,
                         friction=friction)
        check_approach_ramp(type(self).__name__, law.parameters,
                            self.time_step())
        self._params = law.parameters
        self._switch_constants = law.impact.kernel_constants(self.time_step())

    def DeclareLawInputs(self):
        self._F_S_port = self.DeclareVectorInputPort("F_S", 6)
        self._F_d_port = self.DeclareVectorInputPort("f_d_W", 6)
        # One state group for the switch's and the controller's memory
        # (ContactState), one for the latched wrenches [f_d − f_contact;
        # f_contact]: two reads and two writes per tick.
        self._contact_index = self.DeclareDiscreteState(ContactState().pack())
        self._wrenches_index = self.DeclareDiscreteState(12)
        # Unpacked once per state: read by the tick and by the update.
        self._contact = self.DeclareCacheEntry(
            "contact state", ValueProducer(
                allocate=lambda: AbstractValue.Make(None),
                calc=lambda context, value: value.set_value(
                    ContactState.unpack(context.get_discrete_state(
                        self._contact_index).get_value()))),
            {self.xd_ticket()})
        return [self.input_port_ticket(port.get_index())
                for port in (self._F_S_port, self._F_d_port)]

    def DeclareLawOutputs(self):
        self.DeclareLoggedTickOutput("F_observer",
                                     lambda tick: tick.command.F_observer)
        for name, index, rows in (
                ("force_error", self._wrenches_index, slice(0, 6)),
                ("f_contact", self._wrenches_index, slice(6, 12)),
                ("mode", self._contact_index, slice(0, 1)),
                ("blend", self._contact_index, slice(1, 2))):
            self.DeclareLoggedOutput(
                name, rows.stop - rows.start,
                lambda context, index=index, rows=rows:
                context.get_discrete_state(index).get_value()[rows],
                {self.xd_ticket()})

    def get_input_port_F_S(self):
        return self._F_S_port

    def get_input_port_f_d_W(self):
        return self._F_d_port

    def ObserverForce(self, command):
        return command.F_observer

    def _contact_state(self, context):
        return self._contact.Eval(context)

    def _tick_law_inputs(self, context, p_WE, reference):
        """(mode, blend, d, t_a, F_S, f_d_W, ∫e_force) of the tick, the
        tool at p_WE."""
        stored = self._contact_state(context)
        F_d_W = self._F_d_port.Eval(context)
        offset, approach_time = approach_of_tick(
            self._params, stored.mode, stored.previous_mode, stored.offset,
            stored.approach_time, p_WE, reference, F_d_W)
        return (stored.mode, stored.blend, offset, approach_time,
                self._F_S_port.Eval(context), F_d_W, stored.integral)

    def CalcLawCommand(self, context, state, reference, xdot_hat, x_tilde,
                       f_hat):
        mode, blend, offset, approach_time, F_S, F_d_W, integral = (
            self._tick_law_inputs(context, state.p_WE, reference))
        law = self._law_of_tick
        return parallel_force_motion_law(
            state, reference, xdot_hat, x_tilde, f_hat, F_S, mode, blend,
            integral, offset, self._params, law.X_TS, F_d_W, approach_time)

    def TrackedReference(self, context, plant, reference):
        """The approach reference (approach_reference at the tick's d, t_a),
        and the law's inputs: R_WE and _tick_law_inputs."""
        law_inputs = self._tick_law_inputs(context, plant[0], reference)
        mode, _, offset, approach_time, _, F_d_W, _ = law_inputs
        p_WEd, R_WEd, xdot_d, xddot_d = approach_reference(
            reference, self._params, mode, offset, F_d_W, approach_time)
        return (np.asarray(p_WEd, dtype=float), np.asarray(R_WEd, dtype=float),
                xdot_d, xddot_d), (plant[1], law_inputs)

    def ObserverLawEnd(self, arguments, e, law_inputs):
        results = kernels.force_motion_observer_tick_end(
            *arguments, *self._force_law_arguments(law_inputs))
        return (self._command(e, law_inputs[1], results[:7]), *results[7:])

    def BackwardDifferenceLawEnd(self, arguments, e, law_inputs):
        return self._command(e, law_inputs[1], kernels.force_motion_law_end(
            *arguments, *self._force_law_arguments(law_inputs)))

    def _force_law_arguments(self, law_inputs):
        """R_WE and the force law's arguments of kernels.fused's
        force_motion_ kernels."""
        R_WE, (mode, blend, _, _, F_S, F_d_W, integral) = law_inputs
        law = self._law_of_tick
        return (R_WE, F_S, law.R_TS, law.p_TS, F_d_W, mode, blend, integral,
                *self._params.kernel_constants)

    def _command(self, e, law_inputs, results):
        """The ForceMotionCommand of force_motion_law_end's results."""
        F_m, F, Gamma, F_observer, e_force_T, f_sensor_T, f_sensor_W = results
        _, _, offset, approach_time, _, F_d_W, _ = law_inputs
        return ForceMotionCommand(
            F=F, Gamma=Gamma, e=e, F_motion_star=F_m, F_observer=F_observer,
            e_force_T=e_force_T, f_contact_W=-f_sensor_W, f_sensor_T=f_sensor_T,
            e_force_W=F_d_W + f_sensor_W, approach_offset=offset,
            approach_time=approach_time)

    def _latch(self, values, command):
        super()._latch(values, command)
        values.set_value(self._wrenches_index,
                         np.concatenate([command.e_force_W, command.f_contact_W]))

    def _Update(self, context, discrete_state):
        super()._Update(context, discrete_state)
        tick = self._tick.Eval(context)
        law, T = self._law_of_tick, self.time_step()
        stored = self._contact_state(context)
        integral, offset, approach_time = force_motion_latch_step(
            self._params, tick.command, stored.integral, stored.mode, T)
        mode, memory, blend = impact_switch_tick(
            stored.mode, stored.memory, self._F_S_port.Eval(context),
            self._F_d_port.Eval(context), self._switch_constants,
            damping_enabled=law.damping_enabled, time_step=T)
        discrete_state.set_value(self._contact_index, ContactState(
            mode, blend, memory, integral, offset, stored.mode,
            approach_time).pack())


class ContactState(NamedTuple):
    """The contact loop's memory from tick to tick, one state vector: the
    switch's mode, blend and SwitchMemory (ImpactDampingSwitch's state), and
    the controller's ∫e_force (in T), approach offset d, previous mode and
    t_a (ParallelForceMotionController's)."""
    mode: int = APPROACH
    blend: float = 0.0
    memory: np.ndarray = np.zeros(len(SwitchMemory._fields))
    integral: np.ndarray = np.zeros(6)
    offset: float = 0.0
    previous_mode: int = APPROACH
    approach_time: float = 0.0

    def pack(self):
        return np.concatenate([[self.mode, self.blend], self.memory,
                               self.integral, [self.offset, self.previous_mode,
                                               self.approach_time]])

    @classmethod
    def unpack(cls, values):
        n = len(SwitchMemory._fields)
        v = values.tolist()  # Python floats: cheaper to read than numpy's
        return cls(round(v[0]), v[1], np.array(v[2:2 + n]),
                   np.array(v[2 + n:8 + n]), v[8 + n], round(v[9 + n]),
                   v[10 + n])
