"""The operational-space model of the current tick, as one cached output port.

Every controller-side system of a tick needs the same quantities at the measured
configuration: x(q), J, J⁻¹, Λ, p (2.3). OperationalSpaceDynamics computes them
once, as its output port `opspace`; Drake caches an output port's value in the
context until its input changes, so the observer's outputs, the observer's update
and the controller's update of the same tick (and the loggers) share one
OperationalSpaceModel.evaluate() call.
"""

import copyreg

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from drake_osc.math.opspace import OperationalSpaceModel, OperationalSpaceState


def _share_when_copied(state):
    # copy.deepcopy(state) returns `state` itself (see below).
    return (lambda: state), ()


# Drake clones a Context by deep-copying its cached values, so a Context that
# holds an evaluated `opspace` output could not be cloned: the state refers to
# its model (the control plant), which cannot be copied. An
# OperationalSpaceState is immutable (frozen, read-only arrays), so sharing it
# is the correct copy, as for a tuple of immutables. (Could move into opspace.py
# as OperationalSpaceState.__deepcopy__; that class has none today.)
if (OperationalSpaceState not in copyreg.dispatch_table
        and not hasattr(OperationalSpaceState, "__deepcopy__")):
    copyreg.dispatch_table[OperationalSpaceState] = _share_when_copied


def opspace_value(state=None):
    """An AbstractValue holding an OperationalSpaceState (or None): the model
    value of every `opspace` port, and what FixValue(context, ...) takes.

    Importing this module makes such values clonable (see above)."""
    return AbstractValue.Make(state)


class OperationalSpaceDynamics(LeafSystem):
    """opspace = OperationalSpaceModel.evaluate(q_measured): x(q), J, J⁻¹, A, g,
    Λ = J⁻ᵀAJ⁻¹, p = J⁻ᵀg at the measured q (2.3), once per tick.

    The output is an abstract OperationalSpaceState (drake_osc.math.opspace), whose
    velocity terms (bias(), psi_times()) are methods evaluated on demand. It
    depends only on `q_measured` (its calc's only prerequisite), so it is
    recomputed only when the measurement changes: the systems that read it in the
    same context share one evaluation.

    .. pydrake_system::
        name: OperationalSpaceDynamics
        input_ports:
        - q_measured
        output_ports:
        - opspace

    Timing: a pure function of the current measurement (direct feedthrough, no
    state, no delay). Raises opspace.SingularConfigurationError (a ValueError)
    when J(q_measured) is too badly conditioned.
    """

    def __init__(self, model: OperationalSpaceModel):
        super().__init__()
        if not isinstance(model, OperationalSpaceModel):
            raise ValueError(
                "OperationalSpaceDynamics(model): model must be an "
                f"OperationalSpaceModel over the control plant, got {type(model)}")
        self._model = model
        self._q_port = self.DeclareVectorInputPort("q_measured", 6)
        # The model value is only allocated (cloned), never read.
        self._opspace_port = self.DeclareAbstractOutputPort(
            "opspace", alloc=opspace_value,
            calc=self._CalcOpspace,
            prerequisites_of_calc={
                self.input_port_ticket(self._q_port.get_index())})

    def model(self):
        """The OperationalSpaceModel this system evaluates."""
        return self._model

    def get_input_port_q_measured(self):
        return self._q_port

    def get_output_port_opspace(self):
        return self._opspace_port

    def _CalcOpspace(self, context, output):
        output.set_value(self._model.evaluate(self._q_port.Eval(context)))


def eval_opspace(port, context, owner):
    """The OperationalSpaceState on an `opspace` input port; a clear error when
    the port carries none (OperationalSpaceDynamics not connected)."""
    state = port.Eval(context)
    if state is None:
        raise ValueError(f"{owner}: the `opspace` input must be an "
                         "OperationalSpaceState (connect OperationalSpaceDynamics)")
    return state
