"""The F/T reading with the tool's weight removed at every orientation.

Math in drake_osc.math.tool_weight (static_weight_wrench,
weight_compensated_wrench); this module only wires it.
"""

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

from drake_osc.math.tool_weight import (ToolWeight, static_weight_wrench,
                                        weight_compensated_wrench)
from drake_osc.systems.opspace_dynamics import eval_opspace, opspace_value


class ToolWeightCompensation(LeafSystem):
    """The tared F/T reading compensated for the tool's (and payload's) weight.

        F_S,comp = F_S − (W_S(R_WS(q)) − W_S(R_WS(q0))),
        W_S(R) = [Rᵀ m g_W; p_SC × Rᵀ m g_W],   R_WS(q) = R_WE(q) R_TS

    with R_WE(q) of the `opspace` input (the measured q: what the encoders
    say), R_TS the fixed pose of the sensor frame S in the tool frame T = E
    (force_motion.sensor_pose_in_tool_frame), q0 the tare pose and (m, p_SC,
    g_W) the controller's nominal ToolWeight (tool_weight.nominal_tool_weight).
    At the tare pose the output is F_S; out of contact and at rest it is zero
    at every orientation if the nominal weight is the true one.

    .. pydrake_system::
        name: ToolWeightCompensation
        input_ports:
        - F_S
        - opspace
        output_ports:
        - F_S_compensated

    Timing: no state; the output is a function of the current inputs (direct
    feedthrough: it adds no delay to the F/T sample), evaluated once per
    context and shared by its readers (the impact switch and the force
    controller).
    """

    def __init__(self, *, weight, X_TS, R_WE_tare):
        super().__init__()
        owner = "ToolWeightCompensation"
        if not isinstance(weight, ToolWeight):
            raise ValueError(f"{owner}: weight must be a ToolWeight "
                             "(tool_weight.nominal_tool_weight(...)), got "
                             f"{type(weight).__name__}")
        if not isinstance(X_TS, RigidTransform):
            raise ValueError(f"{owner}: X_TS must be a RigidTransform (the F/T "
                             "frame in the tool frame)")
        R_WE_tare = np.asarray(R_WE_tare, dtype=float)
        if R_WE_tare.shape != (3, 3) or not np.all(np.isfinite(R_WE_tare)):
            raise ValueError(f"{owner}: R_WE_tare must be a finite 3x3 rotation "
                             f"(the tool's orientation at the tare pose), got "
                             f"shape {R_WE_tare.shape}")
        self._weight = weight
        self._R_TS = X_TS.rotation().matrix().copy()
        self._tare = static_weight_wrench(R_WE_tare @ self._R_TS, weight)
        self._F_S_port = self.DeclareVectorInputPort("F_S", 6)
        self._opspace_port = self.DeclareAbstractInputPort("opspace",
                                                           opspace_value())
        self._output_port = self.DeclareVectorOutputPort(
            "F_S_compensated", 6, self._CalcCompensated)

    def weight(self):
        return self._weight

    def tare_wrench(self):
        """W_S(R_WS(q0)) of the nominal weight [N, N m]."""
        return self._tare.copy()

    def get_input_port_F_S(self):
        return self._F_S_port

    def get_input_port_opspace(self):
        return self._opspace_port

    def get_output_port_F_S_compensated(self):
        return self._output_port

    def _CalcCompensated(self, context, output):
        R_WE = eval_opspace(self._opspace_port, context,
                            "ToolWeightCompensation").R_WE
        output.SetFromVector(weight_compensated_wrench(
            self._F_S_port.Eval(context), R_WE @ self._R_TS, self._weight,
            self._tare))
