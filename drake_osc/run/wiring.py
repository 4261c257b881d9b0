"""The wiring every closed loop of a scenario shares: its parts, the
task-space front end with a controller (drake_osc.run.front_end) and the
friction adapter, each added, named and connected in one place.

Each function adds systems to a DiagramBuilder that already holds the station
(parts.station.diagram) and returns what it added; the loop builders
(observer_based, adaptive, force_motion) compose them.
"""

import dataclasses

import numpy as np

from drake_osc.run.front_end import (VELOCITY_SOURCES, TaskSpaceSetup,
                                     VelocitySourceTuning, add_opspace,
                                     add_task_space_front_end,
                                     add_velocity_source,
                                     connect_task_space_controller,
                                     velocity_source_config)
from drake_osc.systems.friction_adapter import (FrictionAdaptationConfig,
                                                FrictionAdapter)
from drake_osc.systems.fused_controller import FusedTaskSpaceController
from drake_osc.systems.reference_source import connect_reference

__all__ = ["VELOCITY_SOURCES", "VelocitySourceTuning", "LoopParts",
           "add_task_space_controller", "add_fused_controller",
           "check_friction_config",
           "add_friction_adapter", "attach_observer_friction_adapter",
           "with_controller_motion_axes", "with_motion_axes"]

# How a loop's returned dict names the logged friction estimates
# ("<system>.<port>"), for the runner's metrics.
THETA_HAT_LOG = "friction_adapter.theta_hat"
TAU_F_HAT_LOG = "friction_adapter.tau_f_hat"


@dataclasses.dataclass
class LoopParts(TaskSpaceSetup):
    """What a controller builder of a scenario needs: the TaskSpaceSetup
    (station already in the builder, its configuration, the nominal control
    plant and its handles, the operational-space model, the task trajectory
    and the first encoder sample) and the scenario itself."""
    scenario: object = None


def add_task_space_controller(builder, parts, controller, *, velocity_source,
                              config, observer_force=None, logged):
    """Adds the loop every task-space controller sits in and returns its systems.

    Adds the front end of parts (front_end.add_task_space_front_end: "opspace",
    "task_reference" and the velocity source `velocity_source` with the
    velocity gains of `config`, front_end.velocity_source_config) and
    "controller" (`controller`, a TaskSpaceController), and connects them
    (front_end.connect_task_space_controller; a force-driven source
    integrates the controller's output port `observer_force`).

    Returns {"opspace", "task_reference", "controller", <source name>: the
    systems, "logged_outputs": {source: its logs, "controller": `logged`},
    "velocity_estimate": "<source>.<port>" of the joint velocity estimate}.
    """
    front_end = add_task_space_front_end(
        builder, parts.station, setup=parts,
        velocity=velocity_source_config(config, velocity_source))
    controller = builder.AddNamedSystem("controller", controller)
    connect_task_space_controller(builder, front_end, controller,
                                  observer_force=observer_force or "F_command")
    return {**front_end.systems, "controller": controller,
            "logged_outputs": {**front_end.logged_outputs,
                               "controller": list(logged)},
            "velocity_estimate": front_end.velocity_estimate}


def add_fused_controller(builder, parts, law, source, friction=None, *,
                         monitor=None, system=FusedTaskSpaceController):
    """Adds "controller", a FusedTaskSpaceController (or the subclass
    `system`) of parts.model and parts.trajectory with `law`, `source` and
    `friction` (systems.fused_controller), between the station's q_measured and
    actuation, and, given `monitor` (a VelocitySourceConfig), "opspace" and
    that velocity source as "bd_monitor", outside the loop. Returns the
    systems, "logged_outputs" (every output of the controller but its
    actuation: its logged_layout(), which build_closed_loop logs as one
    output), "velocity_estimate" ("controller.qdot_hat") and, with
    friction, the "friction_parameter_estimate" and
    "friction_torque_estimate" logs: what the composed loop's add function
    returns."""
    station = parts.station.diagram
    controller = builder.AddNamedSystem("controller", system(
        time_step=parts.control_period(), model=parts.model,
        trajectory=parts.trajectory, law=law, source=source,
        friction=friction))
    builder.Connect(station.GetOutputPort("q_measured"),
                    controller.get_input_port_q_measured())
    builder.Connect(controller.get_output_port_actuation(),
                    station.GetInputPort("actuation"))
    systems = {"controller": controller,
               "logged_outputs": {"controller": list(
                   controller.logged_layout())},
               "velocity_estimate": "controller.qdot_hat"}
    if friction is not None:
        systems["friction_parameter_estimate"] = "controller.theta_hat"
        systems["friction_torque_estimate"] = "controller.tau_f_hat"
    if monitor is not None:
        opspace = add_opspace(builder, parts)
        name, system, logs, _ = add_velocity_source(builder, parts, monitor,
                                                    opspace, name="bd_monitor")
        systems.update({"opspace": opspace, name: system})
        systems["logged_outputs"][name] = logs
    return systems


def check_friction_config(config, allowed_laws, tag):
    """Validates controller.friction for the loop of YAML tag `tag`, which
    allows the adaptation laws `allowed_laws`."""
    if not isinstance(config, FrictionAdaptationConfig):
        raise ValueError(f"controller.friction = {config!r}; allowed: a "
                         "FrictionAdaptationConfig mapping (law, K_ad, ...)")
    if config.law not in allowed_laws:
        raise ValueError(
            f"controller.friction.law = {config.law!r} is not allowed in !{tag}; "
            f"use {' or '.join(repr(law) for law in allowed_laws)} (the law "
            "'filtered' (6.5) belongs to !FilteredAdaptiveController, 'observed' "
            "(5.53) and 'desired' (7.43) to !AdaptiveObserverController and "
            "!ForceMotionController)")
    try:
        config.validate()
    except ValueError as e:
        raise ValueError(f"controller.friction: {e}") from e


def add_friction_adapter(builder, systems, parts, config, *,
                         adapt_input=False, f_hat_to=("controller",)):
    """Adds "friction_adapter" (a FrictionAdapter with `config`, and its
    optional `adapt` gate input if adapt_input) fed by systems["opspace"]
    and, for the laws that need them, the task reference
    (systems["task_reference"]); its f_hat feeds the systems named in
    f_hat_to (systems["controller"] by default). Returns `systems` with the
    adapter, its logged outputs and the names of the logged friction
    estimates added (the wiring of its velocity input is the caller's)."""
    adapter = builder.AddNamedSystem("friction_adapter", FrictionAdapter(
        config, time_step=parts.control_period(), adapt_input=adapt_input))
    builder.Connect(systems["opspace"].get_output_port_opspace(),
                    adapter.get_input_port_opspace())
    connect_reference(builder, systems["task_reference"], adapter)
    for consumer in f_hat_to:
        builder.Connect(adapter.get_output_port_f_hat(),
                        systems[consumer].get_input_port_f_hat())
    systems["friction_adapter"] = adapter
    systems["logged_outputs"]["friction_adapter"] = ["theta_hat", "tau_f_hat",
                                                     "f_hat"]
    systems["friction_parameter_estimate"] = THETA_HAT_LOG
    systems["friction_torque_estimate"] = TAU_F_HAT_LOG
    return systems


def attach_observer_friction_adapter(builder, parts, systems, friction):
    """Adds "friction_adapter" (law "observed" or "desired") to a loop with an
    "observer" and a "controller" that both take `f_hat`: q_measured, opspace
    and observer.qdot_hat feed the adapter, its f_hat feeds the observer
    (5.2)/(7.2)/(9.2) and the controller (5.24)/(7.16). Returns `systems` with
    the adapter and its logged outputs added.

    With friction.error_subspace "motion" and a controller with a selection
    (ParallelForceMotionController, ch. 9), the adapter's motion_axes_T are
    the controller's axes with sigma = 1 (1 - parameters().force_axes()); a
    friction.motion_axes_T given otherwise than all ones must equal them."""
    friction = with_controller_motion_axes(friction, systems["controller"])
    systems = add_friction_adapter(builder, systems, parts, friction,
                                   f_hat_to=("controller", "observer"))
    adapter = systems["friction_adapter"]
    builder.Connect(parts.station.diagram.GetOutputPort("q_measured"),
                    adapter.get_input_port_q_measured())
    builder.Connect(systems["observer"].get_output_port_qdot_hat(),
                    adapter.get_input_port_qdot_hat())
    return systems


def with_controller_motion_axes(friction, controller):
    """`friction` (a FrictionAdaptationConfig) with motion_axes_T from
    `controller`'s selection (with_motion_axes of its parameters()'
    force_axes()), as attach_observer_friction_adapter uses it: unchanged for
    a controller without a selection."""
    parameters = getattr(controller, "parameters", None)
    force_axes = getattr(parameters() if callable(parameters) else None,
                         "force_axes", None)
    if force_axes is None:
        return friction
    return with_motion_axes(friction, force_axes())


def with_motion_axes(friction, force_axes):
    """`friction` with motion_axes_T = 1 − force_axes (the axes with
    sigma = 1) for error_subspace "motion"; unchanged for "full". A
    friction.motion_axes_T given otherwise than all ones must equal them."""
    if friction.error_subspace != "motion":
        return friction
    axes = (1.0 - np.asarray(force_axes, dtype=float)).tolist()
    given = [float(value) for value in friction.motion_axes_T]
    if given != [1.0] * len(given) and given != axes:
        raise ValueError(
            f"controller.friction.motion_axes_T = {given} disagrees with the "
            f"controller's selection (sigma = 1 on {axes}); leave it out (the "
            "loop sets it from sigma_F, sigma_M) or give those values")
    return dataclasses.replace(friction, motion_axes_T=axes)
