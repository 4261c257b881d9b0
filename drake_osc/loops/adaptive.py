"""The adaptive closed loops of chapters 5-7: friction identification and
compensation. Scenario tags `!AdaptiveObserverController` (ch. 5, 7) and
`!FilteredAdaptiveController` (ch. 6).

Ch. 5 / ch. 7 (add_adaptive_observer_controller): the ch. 4 loop of
observer_loop.add_observer_controller plus a FrictionAdapter whose f̂ enters
the observer (5.2)/(7.2) and the controller's w_e (5.24)/(7.16):

    q_measured ─► opspace ─┬─► observer ── x̂̇, x̃ ──► controller ── Γ ─► station
                           │     │ q̂̇  ▲ F, f̂          ▲ f̂   (5.21)/(7.13)
                           └─► friction_adapter ── f̂ ──┘
                               law "observed" (5.53) | "desired" (7.43)

(the observer integrates (5.2)/(7.2) with the controller's F of the same tick
and the adapter's f̂; q_measured also feeds the observer and the adapter).

Ch. 6 (add_filtered_adaptive_controller): no observer; the filtered backward
difference drives the controller (6.9) and the adaptation (6.5):

    q_measured ─► opspace ─┬─► backward_difference ─ J q̇_f ─► controller ─ Γ ─► station
                           │        │ q̇_f                       ▲ f̂_f  (6.9)
                           └─► friction_adapter (law "filtered") ┘

"No compensation" is the same wiring with `friction.enabled: false`: θ̂ stays
at θ̂(0) = 0, so f̂ = 0 (Table 5.3, Sec. 6.4.1, Table 7.3).
"""

import dataclasses as dc
import math

from drake_osc.systems.filtered_controller import FilteredVelocityAdaptiveController
from drake_osc.systems.friction_adapter import (
    THESIS_K_F,
    FrictionAdaptationConfig,
    FrictionAdapter,
    thesis_adaptation_config,
)
from drake_osc.loops.observer_based import (ObserverController, add_observer_controller,
                                     add_opspace, add_velocity_source)

# (5.55) = (7.45): the adaptive observer-controller's gains [1/s].
ADAPTIVE_K_ND = [120.0, 120.0, 120.0, 35.0, 35.0, 35.0]
ADAPTIVE_K = [108.0, 108.0, 108.0, 32.0, 32.0, 32.0]
ADAPTIVE_K_S = [97.0, 97.0, 97.0, 30.0, 30.0, 30.0]
ADAPTIVE_K_I = [2000.0, 2000.0, 2000.0, 3000.0, 3000.0, 3000.0]
# Sec. 6.4: k = 50, K_f of (6.19); the backward difference's low-pass as in
# ch. 3-4 (Sec. 3.5.2: 100 Hz; ch. 6 does not repeat it).
FILTERED_K = 50.0
FILTERED_CUTOFF_HZ = 100.0

OBSERVER_LAWS = ("observed", "desired")

# How a loop's returned dict names the logged friction estimates
# ("<system>.<port>"), for the runner's metrics.
THETA_HAT_LOG = "friction_adapter.theta_hat"
TAU_F_HAT_LOG = "friction_adapter.tau_f_hat"


def check_friction_config(config, allowed_laws, tag):
    if not isinstance(config, FrictionAdaptationConfig):
        raise ValueError(f"controller.friction = {config!r}; allowed: a "
                         "FrictionAdaptationConfig mapping (law, K_ad, ...)")
    if config.law not in allowed_laws:
        raise ValueError(
            f"controller.friction.law = {config.law!r} is not allowed in !{tag}; "
            f"use {' or '.join(repr(law) for law in allowed_laws)} (the law "
            "'filtered' (6.5) belongs to !FilteredAdaptiveController, 'observed' "
            "(5.53) and 'desired' (7.43) to !AdaptiveObserverController)")
    try:
        config.validate()
    except ValueError as e:
        raise ValueError(f"controller.friction: {e}") from e


@dc.dataclass
class AdaptiveObserverController:
    """The adaptive observer-controller of ch. 5 ((5.1)-(5.2), (5.21)-(5.24),
    (5.53)) and ch. 7 ((7.1)-(7.2), (7.13)-(7.16), (7.43)): the robust
    observer-controller of ch. 4 with the friction estimate f̂ in the observer
    and in w_e. Diagonal gains as 6-vectors [x y z φx φy φz] in 1/s; defaults
    (5.55) = (7.45).

    k_nd, k_s: controller gains (5.21)-(5.24); k: observer gain (5.1);
    k_i: the robust terms +k_i x̃ (5.2) and −k_i x̃ (5.21).
    integrator, estimation_error, initial_q_hat_offset_rad: as
      ObserverController (the observer is the ch. 4 one). integrator defaults
      to "euler": ch. 5 builds on ch. 4, whose experiments used Euler
      (Remark 10); ch. 5 and 7 do not say.
    friction: the FrictionAdapter's configuration; law "observed" (ch. 5,
      K_ad = 500) or "desired" (ch. 7, K_ad = 100); enabled: false is the
      "without friction compensation" twin (same wiring, f̂ = 0).
    """
    k_nd: list[float] = dc.field(default_factory=lambda: list(ADAPTIVE_K_ND))
    k_s: list[float] = dc.field(default_factory=lambda: list(ADAPTIVE_K_S))
    k: list[float] = dc.field(default_factory=lambda: list(ADAPTIVE_K))
    k_i: list[float] = dc.field(default_factory=lambda: list(ADAPTIVE_K_I))
    integrator: str = "euler"
    estimation_error: str = "linearized"
    initial_q_hat_offset_rad: list[float] = dc.field(
        default_factory=lambda: [0.0] * 6)
    friction: FrictionAdaptationConfig = dc.field(
        default_factory=lambda: thesis_adaptation_config("observed"))

    def observer_controller(self) -> ObserverController:
        """The ch. 4 loop this loop extends (velocity source "observer")."""
        return ObserverController(
            velocity_source="observer", k_nd=list(self.k_nd), k_s=list(self.k_s),
            k=list(self.k), k_i=list(self.k_i), integrator=self.integrator,
            estimation_error=self.estimation_error,
            initial_q_hat_offset_rad=list(self.initial_q_hat_offset_rad))

    def validate(self):
        """Raises ValueError naming the field (controller.<field>)."""
        self.observer_controller().validate()
        check_friction_config(self.friction, OBSERVER_LAWS, "AdaptiveObserverController")


def thesis_adaptive_observer_controller(law, *, enabled=True):
    """The thesis' ch. 5 (law "observed") or ch. 7 (law "desired") controller:
    gains (5.55) = (7.45), thesis_adaptation_config(law); enabled=False for the
    no-compensation twin."""
    friction = thesis_adaptation_config(law)
    friction.enabled = enabled
    config = AdaptiveObserverController(friction=friction)
    config.validate()
    return config


@dc.dataclass
class FilteredAdaptiveController:
    """The adaptive controller with filtered velocity of ch. 6: (6.3)-(6.9),
    with θ̂ by (6.5). Defaults: Sec. 6.4.

    k: the scalar gain of kΛr in (6.9) [1/s], > 0 (50).
    K_f: the diagonal of K_f in (6.4), (6.9) [1/s], 6 values > 0 (6.19).
    filter_cutoff_hz: the backward difference's 2nd-order Butterworth low-pass
      (3.64) [Hz], in (0, 500) (100: the thesis' ch. 3-4 value, ASSUMED for
      ch. 6, which does not state it).
    friction: the FrictionAdapter's configuration, law "filtered"; its K_f
      must equal K_f (r of (6.4) is shared by (6.5) and (6.9)). K_ad is not
      given in ch. 6: the default FILTERED_K_AD = 100 is an assumption.
      enabled: false is the "without friction compensation" twin (f̂_f = 0,
      Sec. 6.4.1).
    """
    k: float = FILTERED_K
    K_f: list[float] = dc.field(default_factory=lambda: list(THESIS_K_F))
    filter_cutoff_hz: float = FILTERED_CUTOFF_HZ
    friction: FrictionAdaptationConfig = dc.field(
        default_factory=lambda: thesis_adaptation_config("filtered"))

    def validate(self):
        """Raises ValueError naming the field (controller.<field>)."""
        if not (isinstance(self.k, (int, float)) and not isinstance(self.k, bool)
                and math.isfinite(self.k) and self.k > 0):
            raise ValueError(f"controller.k = {self.k!r}: allowed one finite "
                             "number > 0 [1/s] (the gain of kΛr in (6.9))")
        values = list(self.K_f)
        if len(values) != 6:
            raise ValueError(f"controller.K_f = {values}: expected 6 gains "
                             f"[x y z φx φy φz], got {len(values)}")
        if any(isinstance(v, bool) or not isinstance(v, (int, float))
               or not (math.isfinite(v) and v > 0) for v in values):
            raise ValueError(f"controller.K_f = {values}: each gain must be "
                             "finite and > 0 [1/s]")
        cutoff = self.filter_cutoff_hz
        if not (isinstance(cutoff, (int, float)) and not isinstance(cutoff, bool)
                and 0 < cutoff < 500):
            raise ValueError(f"controller.filter_cutoff_hz = {cutoff!r}: allowed "
                             "(0, 500) Hz (below Nyquist at 1 kHz)")
        check_friction_config(self.friction, ("filtered",), "FilteredAdaptiveController")
        if [float(v) for v in self.friction.K_f] != [float(v) for v in values]:
            raise ValueError(
                f"controller.friction.K_f = {list(self.friction.K_f)} differs from "
                f"controller.K_f = {values}: they must be equal (r = ė + K_f e of "
                "(6.4) is shared by the adaptation (6.5) and the law (6.9)); set "
                "both")


def thesis_filtered_adaptive_controller(*, enabled=True):
    """The thesis' ch. 6 controller (Sec. 6.4: k = 50, K_f (6.19), 100 Hz,
    K_ad = FILTERED_K_AD assumed); enabled=False for the no-compensation twin."""
    friction = thesis_adaptation_config("filtered")
    friction.enabled = enabled
    config = FilteredAdaptiveController(friction=friction)
    config.validate()
    return config


def _add_friction_adapter(builder, parts, config, opspace):
    adapter = builder.AddNamedSystem("friction_adapter", FrictionAdapter(
        config, time_step=parts.scenario.station.control_period_s,
        trajectory=parts.trajectory))
    builder.Connect(opspace.get_output_port_opspace(),
                    adapter.get_input_port_opspace())
    return adapter


def _with_adapter(systems, adapter):
    systems["friction_adapter"] = adapter
    systems["logged_outputs"]["friction_adapter"] = ["theta_hat", "tau_f_hat",
                                                     "f_hat"]
    systems["friction_parameter_estimate"] = THETA_HAT_LOG
    systems["friction_torque_estimate"] = TAU_F_HAT_LOG
    return systems


def add_adaptive_observer_controller(builder, parts,
                                     config: AdaptiveObserverController):
    """Adds the ch. 5 / ch. 7 adaptive observer-controller loop to `builder`.

    add_observer_controller(config.observer_controller()) adds and names
    "opspace", "observer" and "controller"; this adds "friction_adapter" (a
    FrictionAdapter with config.friction) and connects q_measured, opspace and
    observer.qdot_hat to it, and its f_hat to observer.f_hat (5.2)/(7.2) and
    controller.f_hat (5.24)/(7.16). parts: a scenario.LoopParts (the station
    already in `builder`).

    Returns add_observer_controller's dict (named systems, "logged_outputs",
    "velocity_estimate" = "observer.qdot_hat") plus "friction_adapter",
    its theta_hat, tau_f_hat and f_hat in "logged_outputs", and
    "friction_parameter_estimate" / "friction_torque_estimate": the logged
    θ̂ and τ̂_f as "<system>.<port>".
    """
    config.validate()
    systems = add_observer_controller(builder, parts, config.observer_controller())
    return attach_observer_friction_adapter(builder, parts, systems,
                                            config.friction)


def attach_observer_friction_adapter(builder, parts, systems, friction):
    """Adds "friction_adapter" (law "observed" or "desired") to a loop with an
    "observer" and a "controller" that both take `f_hat`: q_measured, opspace
    and observer.qdot_hat feed the adapter, its f_hat feeds the observer
    (5.2)/(7.2)/(9.2) and the controller (5.24)/(7.16). Returns `systems` with
    the adapter and its logged outputs added."""
    observer, controller = systems["observer"], systems["controller"]
    adapter = _add_friction_adapter(builder, parts, friction, systems["opspace"])
    builder.Connect(parts.station.diagram.GetOutputPort("q_measured"),
                    adapter.get_input_port_q_measured())
    builder.Connect(observer.get_output_port_qdot_hat(),
                    adapter.get_input_port_qdot_hat())
    builder.Connect(adapter.get_output_port_f_hat(),
                    observer.get_input_port_f_hat())
    builder.Connect(adapter.get_output_port_f_hat(),
                    controller.get_input_port_f_hat())
    return _with_adapter(systems, adapter)


def add_filtered_adaptive_controller(builder, parts,
                                     config: FilteredAdaptiveController):
    """Adds the ch. 6 adaptive loop with filtered velocity to `builder`.

    Adds and names "opspace" (OperationalSpaceDynamics), "backward_difference"
    (BackwardDifferenceVelocity at config.filter_cutoff_hz), "controller"
    (FilteredVelocityAdaptiveController) and "friction_adapter" (FrictionAdapter,
    law "filtered"); connects q_measured → opspace, backward_difference;
    backward_difference.xdot_hat → controller; backward_difference.qdot_filtered
    → friction_adapter; friction_adapter.f_hat → controller.f_hat (6.9);
    controller.actuation → the station's actuation. parts: a scenario.LoopParts.

    Returns the named systems plus "logged_outputs", "velocity_estimate" =
    "backward_difference.qdot_filtered", "friction_parameter_estimate" and
    "friction_torque_estimate", as add_adaptive_observer_controller.
    """
    config.validate()
    station = parts.station.diagram
    time_step = parts.scenario.station.control_period_s

    opspace = add_opspace(builder, parts)
    _, velocity, velocity_logs, velocity_estimate = add_velocity_source(
        builder, parts, "backward_difference", config, opspace)
    controller = builder.AddNamedSystem(
        "controller", FilteredVelocityAdaptiveController(
            time_step=time_step, k=config.k, K_f=config.K_f,
            trajectory=parts.trajectory))
    builder.Connect(opspace.get_output_port_opspace(),
                    controller.get_input_port_opspace())
    builder.Connect(velocity.get_output_port_xdot_hat(),
                    controller.get_input_port_xdot_hat())
    builder.Connect(controller.get_output_port_actuation(),
                    station.GetInputPort("actuation"))
    adapter = _add_friction_adapter(builder, parts, config.friction, opspace)
    builder.Connect(velocity.get_output_port_qdot_filtered(),
                    adapter.get_input_port_qdot_filtered())
    builder.Connect(adapter.get_output_port_f_hat(),
                    controller.get_input_port_f_hat())

    systems = {
        "opspace": opspace,
        "backward_difference": velocity,
        "controller": controller,
        "logged_outputs": {
            "backward_difference": velocity_logs,
            "controller": ["F_command", "tracking_error",
                           "filtered_tracking_error"],
        },
        "velocity_estimate": velocity_estimate,
    }
    return _with_adapter(systems, adapter)
