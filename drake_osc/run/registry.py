"""The open registries: the controller kinds a scenario can name, and (from
drake_osc.run.front_end and drake_osc.math.trajectories) the velocity
sources and the trajectories.

    controller: !ObserverController {...}      -> add_observer_controller

A controller kind is a config dataclass (its class name is the YAML tag) and
the function that adds its loop to a DiagramBuilder:
add(builder, parts: wiring.LoopParts, config) -> dict of the named systems,
with "controller" and "logged_outputs" ({system: [output ports]}) and, where
it applies, "velocity_estimate", "friction_parameter_estimate",
"friction_torque_estimate" ("<system>.<port>" of logged signals). The config
class needs validate() (raising ValueError naming the field). Your own:

    register_controller("MyController", MyController, add_my_controller)

after which a scenario may say `controller: !MyController {...}` in the
process that registered it. The Dask workers of `sweep` and `reproduce
--jobs` are other processes and do not see it (not supported yet).
"""

import typing

from drake_osc.common.typed_yaml import register_tagged
from drake_osc.run.adaptive import (AdaptiveObserverController,
                                      FilteredAdaptiveController,
                                      add_adaptive_observer_controller,
                                      add_filtered_adaptive_controller)
from drake_osc.run.force_motion import (ForceMotionController,
                                          add_force_motion_controller)
from drake_osc.run.front_end import register_velocity_source
from drake_osc.run.observer_based import (ObserverController,
                                            add_observer_controller)
from drake_osc.run.reference_ideal import ReferenceIdeal, add_reference_ideal
from drake_osc.math.trajectories import register_trajectory

__all__ = ["register_controller", "register_velocity_source",
           "register_trajectory", "controller_kinds", "controller_config_type",
           "add_function_of"]

# config class -> add function, in registration order (the first is the
# default of an untagged `controller:` mapping).
_CONTROLLERS = {}


def register_controller(tag, config_class, add_function, *, replace=False):
    """Makes `config_class` a controller kind a scenario names by the YAML tag
    `!tag` (which must be the class's name: Drake's YAML reads a tag as the
    class name), its loop added by add_function(builder, parts, config).
    add_function is given a config validated already: build_closed_loop
    checks the Scenario once, config.validate() with it, before it builds.
    A tag already registered is refused unless `replace`."""
    where = f"register_controller({tag!r})"
    if not callable(getattr(config_class, "validate", None)):
        raise ValueError(f"{where}: {config_class!r} has no validate() method "
                         "(raise ValueError naming the field)")
    if not callable(add_function):
        raise ValueError(f"{where}: add_function = {add_function!r}; allowed: "
                         "a callable add(builder, parts, config) -> dict")
    register_tagged(_CONTROLLERS, tag, config_class, add_function, where=where,
                    replace=replace)


def controller_kinds():
    """{config class: add function} of every registered kind (a copy)."""
    return dict(_CONTROLLERS)


def controller_config_type():
    """The scenario's `controller` field type: the Union of the registered
    config classes (the first, ReferenceIdeal, is an untagged mapping's)."""
    return typing.Union[tuple(_CONTROLLERS)]


def add_function_of(config):
    """The add function registered for `config`'s class; a ValueError naming
    the registered tags otherwise."""
    try:
        return _CONTROLLERS[type(config)]
    except KeyError:
        raise ValueError(
            f"controller = {type(config).__name__}: not a registered controller "
            "kind; registered: " + ", ".join(
                f"!{c.__name__}" for c in _CONTROLLERS)
            + " (drake_osc.run.registry.register_controller)") from None


for _config_class, _add in ((ReferenceIdeal, add_reference_ideal),
                            (ObserverController, add_observer_controller),
                            (ForceMotionController, add_force_motion_controller),
                            (AdaptiveObserverController,
                             add_adaptive_observer_controller),
                            (FilteredAdaptiveController,
                             add_filtered_adaptive_controller)):
    register_controller(_config_class.__name__, _config_class, _add)
