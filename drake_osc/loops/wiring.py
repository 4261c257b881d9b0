"""The wiring every closed loop shares: its parts, the per-tick
operational-space model, the task reference, the velocity source and the
friction adapter, each added, named and connected in one place.

Each function adds systems to a DiagramBuilder that already holds the station
(parts.station.diagram) and returns what it added; the loop builders
(observer_based, adaptive, force_motion) compose them.
"""

import dataclasses

import numpy as np

from drake_osc.common import validation
from drake_osc.station.sensors import counts_per_radian
from drake_osc.systems.friction_adapter import (FrictionAdaptationConfig,
                                                FrictionAdapter)
from drake_osc.systems.joint_velocity_source import (ACCELERATION_SCALE_RAD_S2,
                                                     ACCELERATION_TIME_S)
from drake_osc.systems.kalman_velocity import KalmanVelocity
from drake_osc.systems.levant_differentiator import LevantDifferentiator
from drake_osc.systems.model_based_kalman import (ModelBasedKalmanVelocity,
                                                  friction_acceleration_scale)
from drake_osc.systems.opspace_dynamics import OperationalSpaceDynamics
from drake_osc.systems.reference_source import (TaskReferenceSource,
                                                connect_reference)
from drake_osc.systems.velocity_estimators import (BackwardDifferenceVelocity,
                                                   VelocityObserver)

VELOCITY_SOURCES = ("observer", "backward_difference", "kalman", "levant",
                    "model_kalman")


@dataclasses.dataclass
class VelocitySourceTuning:
    """The tuning rule of the "kalman", "levant" and "model_kalman" velocity
    sources (YAML `controller.velocity_source_tuning`): a joint may gain or
    lose acceleration_scale_rad_s2 within acceleration_time_s.

    kalman: white jerk of PSD (a/τ)² τ (KalmanVelocity); levant: Lipschitz
    constant L = a/τ of the second derivative (LevantDifferentiator);
    model_kalman: the unmodelled acceleration's correlation time τ (its size
    comes from the Coulomb friction at the start pose). The defaults are
    joint_velocity_source's (200 rad/s³): see there for why.
    """
    acceleration_scale_rad_s2: float = ACCELERATION_SCALE_RAD_S2
    acceleration_time_s: float = ACCELERATION_TIME_S

    def validate(self, prefix="controller.velocity_source_tuning"):
        validation.finite_real(f"{prefix}.acceleration_scale_rad_s2",
                               self.acceleration_scale_rad_s2, above=0.0,
                               at_most=1e4, units="rad/s^2")
        validation.finite_real(f"{prefix}.acceleration_time_s",
                               self.acceleration_time_s, above=0.0,
                               at_most=10.0, units="s")

# How a loop's returned dict names the logged friction estimates
# ("<system>.<port>"), for the runner's metrics.
THETA_HAT_LOG = "friction_adapter.theta_hat"
TAU_F_HAT_LOG = "friction_adapter.tau_f_hat"


@dataclasses.dataclass
class LoopParts:
    """What a controller builder needs: the scenario, the station (already in
    the builder), the nominal control plant and its handles, the
    operational-space model, the task trajectory and the first encoder
    sample."""
    scenario: object
    station: object
    control_plant: object
    handles: object
    model: object
    trajectory: object
    q0_measured: object

    def control_period(self):
        return self.scenario.station.control_period_s


def add_opspace(builder, parts):
    """Adds "opspace" (OperationalSpaceDynamics) fed by the station's q_measured."""
    opspace = builder.AddNamedSystem("opspace",
                                     OperationalSpaceDynamics(parts.model))
    builder.Connect(parts.station.diagram.GetOutputPort("q_measured"),
                    opspace.get_input_port_q_measured())
    return opspace


def add_task_reference(builder, parts, *systems):
    """Adds "task_reference" (a TaskReferenceSource of parts.trajectory) and
    connects its X_WEd, xdot_d, xddot_d to those inputs of each of `systems`."""
    source = builder.AddNamedSystem("task_reference",
                                    TaskReferenceSource(parts.trajectory))
    for system in systems:
        connect_reference(builder, source, system)
    return source


def add_velocity_source(builder, parts, kind, config, opspace, force_port=None,
                        *, name=None):
    """Adds the velocity source `kind` fed by q_measured and opspace.

    kind "observer": a VelocityObserver named "observer" with config.k, k_i,
    estimation_error, integrator (and initial_q_hat_offset_rad if the config
    has one), integrating the force of `force_port`; kind
    "backward_difference": a BackwardDifferenceVelocity at
    config.filter_cutoff_hz; kind "kalman": a KalmanVelocity, its
    measurement noise from the scenario's encoders (counts, noise); kind
    "levant": a LevantDifferentiator; kind "model_kalman": a
    ModelBasedKalmanVelocity, integrating the force of `force_port`, its
    process noise from the Coulomb friction at the start pose
    (friction_acceleration_scale). The three take their tuning from
    config.velocity_source_tuning (a VelocitySourceTuning; its defaults when
    the config has none).
    Returns (name, system, output ports to log,
    "<name>.<port>" of the joint velocity estimate). `name` defaults to kind.
    """
    time_step = parts.control_period()
    name = name or kind
    if kind == "observer":
        source = builder.AddNamedSystem(name, VelocityObserver(
            time_step=time_step, k=config.k, k_i=config.k_i,
            estimation_error=config.estimation_error,
            integrator=config.integrator,
            initial_q_hat_offset=getattr(config, "initial_q_hat_offset_rad",
                                         None)))
        builder.Connect(force_port, source.get_input_port_F_command())
        logs, estimate = ["xdot_hat", "qdot_hat", "x_tilde"], "qdot_hat"
    elif kind in ("kalman", "levant", "model_kalman"):
        encoders = parts.scenario.station.encoders
        noise = dict(counts_per_radian=counts_per_radian(
                         encoders.counts_per_degree),
                     noise_std_counts=encoders.noise_std_counts)
        tuning = (getattr(config, "velocity_source_tuning", None)
                  or VelocitySourceTuning())
        scale, tau = (tuning.acceleration_scale_rad_s2,
                      tuning.acceleration_time_s)
        if kind == "kalman":
            system = KalmanVelocity(time_step=time_step, **noise,
                                    acceleration_scale=scale,
                                    acceleration_time=tau)
        elif kind == "model_kalman":
            system = ModelBasedKalmanVelocity(
                time_step=time_step, **noise,
                unmodelled_acceleration=friction_acceleration_scale(
                    parts.model.evaluate(parts.q0_measured)),
                acceleration_time=tau)
        else:
            system = LevantDifferentiator(time_step=time_step,
                                          lipschitz=scale / tau)
        source = builder.AddNamedSystem(name, system)
        if kind == "model_kalman":
            builder.Connect(force_port, source.get_input_port_F_command())
        logs, estimate = ["xdot_hat", "qdot_hat", "x_tilde"], "qdot_hat"
    else:
        source = builder.AddNamedSystem(name, BackwardDifferenceVelocity(
            time_step=time_step, cutoff_hz=config.filter_cutoff_hz))
        logs = ["xdot_hat", "qdot_filtered", "qdot_backward_difference",
                "x_tilde"]
        estimate = "qdot_filtered"
    builder.Connect(parts.station.diagram.GetOutputPort("q_measured"),
                    source.get_input_port_q_measured())
    builder.Connect(opspace.get_output_port_opspace(),
                    source.get_input_port_opspace())
    return name, source, logs, f"{name}.{estimate}"


def add_task_space_controller(builder, parts, controller, *, velocity_source,
                              config, observer_force=None, logged):
    """Adds the loop every task-space controller sits in and returns its systems.

    Adds and names "opspace" (OperationalSpaceDynamics of q_measured),
    "controller" (`controller`, a TaskSpaceController), "task_reference"
    (TaskReferenceSource of parts.trajectory) and the velocity source
    `velocity_source` ("observer", integrating the controller's output port
    `observer_force`, or "backward_difference"; add_velocity_source with
    `config`); connects opspace, the reference, x̂̇ (and x̃, if the controller
    takes it) to the controller and its actuation to the station.

    Returns {"opspace", "task_reference", "controller", <source name>: the
    systems, "logged_outputs": {source: its logs, "controller": `logged`},
    "velocity_estimate": "<source>.<port>" of the joint velocity estimate}.
    """
    opspace = add_opspace(builder, parts)
    controller = builder.AddNamedSystem("controller", controller)
    reference = add_task_reference(builder, parts, controller)
    builder.Connect(opspace.get_output_port_opspace(),
                    controller.get_input_port_opspace())
    builder.Connect(controller.get_output_port_actuation(),
                    parts.station.diagram.GetInputPort("actuation"))
    force_port = (controller.GetOutputPort(observer_force)
                  if observer_force is not None else None)
    name, source, logs, estimate = add_velocity_source(
        builder, parts, velocity_source, config, opspace, force_port)
    builder.Connect(source.get_output_port_xdot_hat(),
                    controller.get_input_port_xdot_hat())
    if controller.HasInputPort("x_tilde"):
        builder.Connect(source.get_output_port_x_tilde(),
                        controller.GetInputPort("x_tilde"))
    return {"opspace": opspace, "task_reference": reference, name: source,
            "controller": controller,
            "logged_outputs": {name: logs, "controller": list(logged)},
            "velocity_estimate": estimate}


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
    `controller`'s selection, as attach_observer_friction_adapter uses it:
    unchanged for error_subspace "full" or a controller without a selection
    (no parameters().force_axes())."""
    if friction.error_subspace != "motion":
        return friction
    parameters = getattr(controller, "parameters", None)
    force_axes = getattr(parameters() if callable(parameters) else None,
                         "force_axes", None)
    if force_axes is None:
        return friction
    axes = (1.0 - np.asarray(force_axes(), dtype=float)).tolist()
    given = [float(value) for value in friction.motion_axes_T]
    if given != [1.0] * len(given) and given != axes:
        raise ValueError(
            f"controller.friction.motion_axes_T = {given} disagrees with the "
            f"controller's selection (sigma = 1 on {axes}); leave it out (the "
            "loop sets it from sigma_F, sigma_M) or give those values")
    return dataclasses.replace(friction, motion_axes_T=axes)
