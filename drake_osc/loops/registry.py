"""The controller kinds a scenario can name, in one place.

    controller: !ObserverController {...}      -> add_observer_controller

Each entry maps a controller config dataclass (its class name is the YAML
tag) to the function that adds its loop to a DiagramBuilder:
add(builder, parts: wiring.LoopParts, config) -> dict of the named systems,
with "logged_outputs" ({system: [output ports]}) and, where it applies,
"velocity_estimate", "friction_parameter_estimate",
"friction_torque_estimate" ("<system>.<port>" of logged signals).
To add a controller kind: write its system (drake_osc.systems), its config
dataclass and add function (drake_osc.loops), and add one line here.
"""

import typing

from drake_osc.loops.adaptive import (AdaptiveObserverController,
                                      FilteredAdaptiveController,
                                      add_adaptive_observer_controller,
                                      add_filtered_adaptive_controller)
from drake_osc.loops.force_motion import (ForceMotionController,
                                          add_force_motion_controller)
from drake_osc.loops.observer_based import (ObserverController,
                                            add_observer_controller)
from drake_osc.loops.reference_ideal import ReferenceIdeal, add_reference_ideal

CONTROLLER_KINDS = {
    ReferenceIdeal: add_reference_ideal,
    ObserverController: add_observer_controller,
    ForceMotionController: add_force_motion_controller,
    AdaptiveObserverController: add_adaptive_observer_controller,
    FilteredAdaptiveController: add_filtered_adaptive_controller,
}

# The scenario's `controller` field: one of the kinds (the first is the
# default of an untagged mapping).
ControllerConfig = typing.Union[tuple(CONTROLLER_KINDS)]
