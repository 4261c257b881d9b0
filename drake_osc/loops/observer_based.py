"""The chapter 3–4 closed loop: velocity source + observer-controller.

    q_measured ─► OperationalSpaceDynamics ─► opspace ─┬─► VelocityObserver ──┐ x̂̇, x̃
                                                        │  (or BackwardDifference)
                                                        └─► ObserverController ◄┘
                                                               │ F (this tick) ─► observer
                                                               └ Γ = JᵀF ─► station actuation
"""

import dataclasses as dc
import math

from drake_osc.systems.observer_controller import ObserverBasedController
from drake_osc.systems.velocity_estimators import BackwardDifferenceVelocity, VelocityObserver
from drake_osc.systems.opspace_dynamics import OperationalSpaceDynamics

# (3.62): the observer-controller's gains [1/s]; (4.34): k_i; (3.63)/(4.35): the
# backward-difference controller's gains.
OC_K_ND = [220.0, 220.0, 220.0, 66.0, 66.0, 66.0]
OC_K = [200.0, 200.0, 200.0, 60.0, 60.0, 60.0]
OC_K_S = [180.0, 180.0, 180.0, 54.0, 54.0, 54.0]
ROC_K_I = [2000.0, 2000.0, 2000.0, 3000.0, 3000.0, 3000.0]
BD_K_ND = [20.0, 20.0, 20.0, 12.0, 12.0, 12.0]
BD_K_S = [90.0, 90.0, 90.0, 30.0, 30.0, 30.0]

VELOCITY_SOURCES = ("observer", "backward_difference")
INTEGRATORS = ("rk4", "euler")
ESTIMATION_ERRORS = ("linearized", "exact")


@dc.dataclass
class ObserverController:
    """Gains and options of the ch. 3 / ch. 4 loop (diagonal gains, 6-vectors,
    [x y z φx φy φz], in 1/s as the thesis).

    velocity_source: "observer" (3.3)–(3.4)/(4.1)–(4.2) or "backward_difference"
      (3.64) + a 2nd-order Butterworth low-pass at filter_cutoff_hz.
    k_nd, k_s: controller gains (3.8)–(3.11); k: observer gain (3.3);
    k_i: the robust terms +k_i x̃ in (4.2) and −k_i x̃ in (4.4) (zeros: ch. 3).
    integrator: "rk4" (Remark 8) or "euler" over each 1 ms tick.
    estimation_error: "linearized" x̃ = J(q)(q − q̂) (3.49), the thesis' choice,
      or "exact" x(q) − x̂(q̂) by forward kinematics.
    monitor_backward_difference: also compute (and log, as "bd_monitor") the
      backward-difference + Butterworth velocity from the same encoder samples,
      outside the loop, as the thesis did for Figs. 3.5–3.8 and 4.3–4.8.
    initial_q_hat_offset_rad: q̂(0) − q_measured(0) [rad] per joint (zeros: the
      observer starts at the measurement; non-zero to test convergence from a
      wrong initial estimate). Observer only.
    """
    velocity_source: str = "observer"
    k_nd: list[float] = dc.field(default_factory=lambda: list(OC_K_ND))
    k_s: list[float] = dc.field(default_factory=lambda: list(OC_K_S))
    k: list[float] = dc.field(default_factory=lambda: list(OC_K))
    k_i: list[float] = dc.field(default_factory=lambda: [0.0] * 6)
    integrator: str = "rk4"
    estimation_error: str = "linearized"
    filter_cutoff_hz: float = 100.0
    monitor_backward_difference: bool = False
    initial_q_hat_offset_rad: list[float] = dc.field(
        default_factory=lambda: [0.0] * 6)

    def validate(self):
        for name in ("k_nd", "k_s", "k", "k_i"):
            values = getattr(self, name)
            if len(values) != 6:
                raise ValueError(f"controller.{name} = {list(values)}: expected 6 "
                                 f"gains [x y z φx φy φz], got {len(values)}")
            if any(not v >= 0 for v in values):
                raise ValueError(f"controller.{name} = {list(values)}: gains must "
                                 "be >= 0")
        for name, allowed in (("velocity_source", VELOCITY_SOURCES),
                              ("integrator", INTEGRATORS),
                              ("estimation_error", ESTIMATION_ERRORS)):
            if getattr(self, name) not in allowed:
                raise ValueError(f"controller.{name} = {getattr(self, name)!r}: "
                                 f"allowed {allowed}")
        if not 0 < self.filter_cutoff_hz < 500:
            raise ValueError(f"controller.filter_cutoff_hz = {self.filter_cutoff_hz}"
                             ": allowed (0, 500) Hz (below Nyquist at 1 kHz)")
        offset = self.initial_q_hat_offset_rad
        if len(offset) != 6 or any(not math.isfinite(v) for v in offset):
            raise ValueError(
                f"controller.initial_q_hat_offset_rad = {list(offset)}: expected "
                f"6 finite joint offsets [rad], got {len(offset)} values")


def add_opspace(builder, parts):
    """Adds "opspace" (OperationalSpaceDynamics) fed by the station's q_measured."""
    opspace = builder.AddNamedSystem("opspace",
                                     OperationalSpaceDynamics(parts.model))
    builder.Connect(parts.station.diagram.GetOutputPort("q_measured"),
                    opspace.get_input_port_q_measured())
    return opspace


def add_velocity_source(builder, parts, kind, config, opspace, force_port=None,
                        *, name=None):
    """Adds the velocity source `kind` fed by q_measured and opspace.

    kind "observer": a VelocityObserver named "observer" with config.k, k_i,
    estimation_error, integrator (and initial_q_hat_offset_rad if the config
    has one), integrating the force of `force_port`; kind
    "backward_difference": a BackwardDifferenceVelocity at
    config.filter_cutoff_hz. Returns (name, system, output ports to log,
    "<name>.<port>" of the joint velocity estimate). `name` defaults to kind.
    """
    time_step = parts.scenario.station.control_period_s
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


def add_observer_controller(builder, parts, config: ObserverController):
    """Adds the ch. 3 / ch. 4 observer-controller loop to `builder`.

    Adds and names "opspace" (OperationalSpaceDynamics), the velocity source
    ("observer", a VelocityObserver, or "backward_difference", a
    BackwardDifferenceVelocity) and "controller" (ObserverBasedController), and
    connects them to parts.station.diagram's "q_measured" and "actuation" ports
    (the station must already be in `builder`). parts: a scenario.LoopParts.

    Returns the named systems plus
      "logged_outputs": {system name: [output port names to log]},
      "velocity_estimate": "<system>.<port>" of the logged JOINT velocity
        estimate (observer.qdot_hat or backward_difference.qdot_filtered).
    """
    config.validate()
    station = parts.station.diagram
    time_step = parts.scenario.station.control_period_s

    opspace = add_opspace(builder, parts)
    controller = builder.AddNamedSystem("controller", ObserverBasedController(
        time_step=time_step, k_s=config.k_s, k_nd=config.k_nd, k_i=config.k_i,
        trajectory=parts.trajectory))
    builder.Connect(opspace.get_output_port_opspace(),
                    controller.get_input_port_opspace())
    builder.Connect(controller.get_output_port_actuation(),
                    station.GetInputPort("actuation"))
    source_name, source, source_logs, velocity_estimate = add_velocity_source(
        builder, parts, config.velocity_source, config, opspace,
        controller.get_output_port_F_command())
    builder.Connect(source.get_output_port_xdot_hat(),
                    controller.get_input_port_xdot_hat())
    builder.Connect(source.get_output_port_x_tilde(),
                    controller.get_input_port_x_tilde())

    systems = {
        "opspace": opspace,
        source_name: source,
        "controller": controller,
        "logged_outputs": {
            source_name: source_logs,
            "controller": ["F_command", "tracking_error"],
        },
        "velocity_estimate": velocity_estimate,
    }
    if config.monitor_backward_difference and source_name != "backward_difference":
        name, monitor, logs, _ = add_velocity_source(
            builder, parts, "backward_difference", config, opspace,
            name="bd_monitor")
        systems[name] = monitor
        systems["logged_outputs"][name] = logs
    return systems
