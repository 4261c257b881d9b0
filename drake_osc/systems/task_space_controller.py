"""What every task-space controller shares: its ports, its 1 ms latch, its law
evaluated once per tick.

    command_k = law(opspace(q_k), x_d(t_k), ẋ_d(t_k), ẍ_d(t_k), x̂̇_k, f̂_k, ...)
    Γ⁺ = command_k.Gamma,  e⁺ = command_k.e        at t = 0 and every time_step

A subclass declares its own inputs and state after calling this constructor,
then implements CalcLaw(context) -> command (a NamedTuple with at least F,
Gamma and e) and, if it latches more than Γ and e, DoLatch. Drake's
state_feedback_controller_interface.h gives its controllers one port
vocabulary in the same way.
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_osc.common import validation
from drake_osc.systems.opspace_dynamics import eval_opspace, opspace_value
from drake_osc.systems.reference_source import reference_from_ports


class TaskSpaceController(LeafSystem):
    """Base of the task-space controllers (ch. 3-9).

    .. pydrake_system::
        name: TaskSpaceController
        input_ports:
        - opspace
        - X_WEd
        - xdot_d
        - xddot_d
        - xdot_hat
        - f_hat (optional)
        output_ports:
        - F_command
        - actuation
        - tracking_error

    opspace: the OperationalSpaceState at the measured q (OperationalSpaceDynamics);
    X_WEd, xdot_d, xddot_d: the task reference (a TaskReferenceSource or any
    system with those outputs; twists translation first, in W); xdot_hat: the
    task velocity estimate [v; ω]; f_hat: the friction estimate J⁻ᵀτ̂_f (5.20),
    zero when not connected.

    Outputs: F_command = F of the law; actuation = Γ = JᵀF and
    tracking_error = e = x_d − x, latched state.

    Timing: the law is a cache entry of the inputs, the time and the discrete
    state, so every reader of one tick shares one evaluation. An
    initialization event (a discrete update, which Drake runs after the
    velocity sources' unrestricted-update initialization) latches it at t = 0,
    so the first plant step does not start from zero torque; a periodic
    discrete update latches it every time_step (offset 0). The station applies
    Γ after its command delay. With `F_command_feedthrough` (the observer-based
    controllers) F_command is the law of the current tick, because the
    velocity observer integrates (3.4) with the F of the same tick; otherwise
    F_command is latched like Γ and nothing feeds through.
    """

    def __init__(self, *, time_step, F_command_feedthrough):
        super().__init__()
        name = type(self).__name__
        self._time_step = validation.time_step(f"{name}.time_step", time_step)
        self._zero6 = np.zeros(6)

        self._opspace_port = self.DeclareAbstractInputPort(
            "opspace", opspace_value())
        self._X_WEd_port = self.DeclareAbstractInputPort(
            "X_WEd", AbstractValue.Make(RigidTransform()))
        self._xdot_d_port = self.DeclareVectorInputPort("xdot_d", 6)
        self._xddot_d_port = self.DeclareVectorInputPort("xddot_d", 6)
        self._xdot_hat_port = self.DeclareVectorInputPort("xdot_hat", 6)
        self._f_hat_port = self.DeclareVectorInputPort("f_hat", 6)

        self._actuation_index = self.DeclareDiscreteState(6)
        self._error_index = self.DeclareDiscreteState(6)
        self._F_index = (None if F_command_feedthrough
                         else self.DeclareDiscreteState(6))
        self._F_command_feedthrough = F_command_feedthrough
        self._law = self.DeclareCacheEntry(
            f"{name} law", ValueProducer(
                allocate=lambda: AbstractValue.Make(None),
                calc=lambda context, value: value.set_value(
                    self.CalcLaw(context))),
            {self.time_ticket(), self.all_input_ports_ticket(),
             self.xd_ticket()})
        self.DeclareInitializationDiscreteUpdateEvent(self._Initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._time_step, offset_sec=0.0, update=self._Update)

    def DeclareCommonOutputPorts(self):
        """Declares F_command, actuation and tracking_error (call once, after
        the subclass's inputs, so the port order is inputs then outputs)."""
        if self._F_command_feedthrough:
            self._F_port = self.DeclareVectorOutputPort(
                "F_command", 6,
                lambda context, output: output.SetFromVector(
                    self.EvalLaw(context).F),
                {self.law_ticket()})
        else:
            self._F_port = self.DeclareStateOutputPort("F_command",
                                                       self._F_index)
        self._actuation_port = self.DeclareStateOutputPort(
            "actuation", self._actuation_index)
        self._error_port = self.DeclareStateOutputPort(
            "tracking_error", self._error_index)

    # The law, for subclasses.
    def CalcLaw(self, context):
        """The command of this tick; subclasses implement it."""
        raise NotImplementedError(type(self).__name__ + ".CalcLaw")

    def DoLatch(self, context, discrete_state, command, *, initializing):
        """Latches what the subclass keeps beyond Γ, e (and a latched F)."""

    def EvalLaw(self, context):
        """The command of this tick (cached)."""
        return self._law.Eval(context)

    def law_ticket(self):
        """The dependency ticket of the law's cache entry (for subclasses'
        feedthrough outputs of the law)."""
        return self._law.ticket()

    def EvalOpspace(self, context):
        return eval_opspace(self._opspace_port, context, type(self).__name__)

    def EvalReference(self, context):
        """x_d at this tick as an OperationalReference (p, R, ẋ_d, ẍ_d)."""
        return reference_from_ports(self._X_WEd_port.Eval(context),
                                    self._xdot_d_port.Eval(context),
                                    self._xddot_d_port.Eval(context))

    def EvalFHat(self, context):
        """f̂ on its port, zeros when it is not connected."""
        return (self._f_hat_port.Eval(context)
                if self._f_hat_port.HasValue(context) else self._zero6)

    # Accessors.
    def time_step(self):
        return self._time_step

    def get_input_port_opspace(self):
        return self._opspace_port

    def get_input_port_X_WEd(self):
        return self._X_WEd_port

    def get_input_port_xdot_d(self):
        return self._xdot_d_port

    def get_input_port_xddot_d(self):
        return self._xddot_d_port

    def get_input_port_xdot_hat(self):
        return self._xdot_hat_port

    def get_input_port_f_hat(self):
        return self._f_hat_port

    def get_output_port_F_command(self):
        return self._F_port

    def get_output_port_actuation(self):
        return self._actuation_port

    def get_output_port_tracking_error(self):
        return self._error_port

    # Events.
    def _latch(self, context, discrete_state, *, initializing):
        command = self.EvalLaw(context)
        discrete_state.set_value(self._actuation_index, command.Gamma)
        discrete_state.set_value(self._error_index, command.e)
        if self._F_index is not None:
            discrete_state.set_value(self._F_index, command.F)
        self.DoLatch(context, discrete_state, command, initializing=initializing)

    def _Initialize(self, context, discrete_state):
        self._latch(context, discrete_state, initializing=True)

    def _Update(self, context, discrete_state):
        self._latch(context, discrete_state, initializing=False)
