"""The 1 ms latch that gives every command the hardware's one-period delay.

Drake's ZeroOrderHold starts from a fixed default value; CommandLatch also
latches its input at initialization, so the very first plant steps already
receive the controller's initial command instead of zero torque.
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_osc.common import validation


class CommandLatch(LeafSystem):
    """y = u(t_latch), latched at initialization and every `period` from `offset`.

        y⁺ = u   at t = 0 (initialization) and at t = offset + k·period

    Output is state, so it changes only at the latch instants; an input computed
    by a discrete system at the same instant is seen one latch later.

    .. pydrake_system::
        name: CommandLatch
        input_ports:
        - u
        output_ports:
        - y
    """

    def __init__(self, size, *, period, offset=0.0):
        super().__init__()
        period = validation.time_step("CommandLatch.period", period)
        validation.finite_real("CommandLatch.offset", offset, at_least=0.0,
                               below=period, units="s")
        self._u_port = self.DeclareVectorInputPort("u", size)
        self._state = self.DeclareDiscreteState(np.zeros(size))
        self.DeclareInitializationDiscreteUpdateEvent(self._Latch)
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=period,
                                                offset_sec=offset,
                                                update=self._Latch)
        self._y_port = self.DeclareStateOutputPort("y", self._state)

    def get_input_port_u(self):
        return self._u_port

    def get_output_port_y(self):
        return self._y_port

    def _Latch(self, context, discrete_state):
        discrete_state.set_value(self._state, self._u_port.Eval(context))
