"""The adaptive closed loops of chapters 5-7: friction identification and
compensation. Scenario tags `!AdaptiveObserverController` (ch. 5, 7) and
`!FilteredAdaptiveController` (ch. 6).

Ch. 5 / ch. 7 (add_adaptive_observer_controller): the ch. 4 loop of
observer_based.add_observer_controller plus a FrictionAdapter whose f̂ enters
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
import typing

from drake_osc.common import validation
from drake_osc.run.front_end import check_filter_cutoff
from drake_osc.run.observer_based import (ObserverController,
                                          add_fused_observer_controller,
                                          add_observer_controller)
from drake_osc.run.wiring import (add_friction_adapter, add_fused_controller,
                                  add_task_space_controller,
                                  attach_observer_friction_adapter,
                                  check_friction_config)
from drake_osc.systems.filtered_controller import (
    FilteredVelocityAdaptiveController)
from drake_osc.systems.friction_adapter import (FrictionAdaptation,
                                                FrictionAdaptationConfig)
from drake_osc.systems.fused_controller import (FilteredAdaptiveLaw,
                                               FilteredFriction)
from drake_osc.systems.velocity_estimators import BackwardDifferenceSource

OBSERVER_LAWS = ("observed", "desired")


@dc.dataclass
class AdaptiveObserverController:
    """The adaptive observer-controller of ch. 5 ((5.1)-(5.2), (5.21)-(5.24),
    (5.53)) and ch. 7 ((7.1)-(7.2), (7.13)-(7.16), (7.43)): the robust
    observer-controller of ch. 4 with the friction estimate f̂ in the observer
    and in w_e. Diagonal gains as 6-vectors [x y z φx φy φz] in 1/s, no
    defaults: the thesis' (5.55) = (7.45) and friction settings are presets
    (thesis.presets.thesis_adaptive_observer_controller).

    k_nd, k_s: controller gains (5.21)-(5.24); k: observer gain (5.1);
    k_i: the robust terms +k_i x̃ (5.2) and −k_i x̃ (5.21).
    integrator, estimation_error, initial_q_hat_offset_rad: as
      ObserverController (the observer is the ch. 4 one). integrator defaults
      to "euler": ch. 5 builds on ch. 4, whose experiments used Euler
      (Remark 10); ch. 5 and 7 do not say.
    friction (required): the FrictionAdapter's configuration; law "observed"
      (ch. 5, K_ad = 500) or "desired" (ch. 7, K_ad = 100); enabled: false is
      the "without friction compensation" twin (same wiring, f̂ = 0).
    fused: the fast path (ObserverController.fused), the adaptation inside
      the one system; equal to the composed loop (tests/test_fused.py).
    """
    k_nd: typing.Optional[list[float]] = None
    k_s: typing.Optional[list[float]] = None
    k: typing.Optional[list[float]] = None
    k_i: list[float] = dc.field(default_factory=lambda: [0.0] * 6)
    integrator: str = "euler"
    estimation_error: str = "linearized"
    initial_q_hat_offset_rad: list[float] = dc.field(
        default_factory=lambda: [0.0] * 6)
    friction: typing.Optional[FrictionAdaptationConfig] = None
    fused: bool = False

    def observer_controller(self) -> ObserverController:
        """The ch. 4 loop this loop extends (velocity source "observer")."""
        return ObserverController(
            velocity_source="observer", k_nd=_copied(self.k_nd),
            k_s=_copied(self.k_s), k=_copied(self.k), k_i=list(self.k_i),
            integrator=self.integrator,
            estimation_error=self.estimation_error,
            initial_q_hat_offset_rad=list(self.initial_q_hat_offset_rad),
            fused=self.fused)

    def validate(self):
        """Raises ValueError naming the field (controller.<field>)."""
        self.observer_controller().validate()
        check_friction_config(self.friction, OBSERVER_LAWS, "AdaptiveObserverController")


def _copied(values):
    return None if values is None else list(values)


@dc.dataclass
class FilteredAdaptiveController:
    """The adaptive controller with filtered velocity of ch. 6: (6.3)-(6.9),
    with θ̂ by (6.5).

    Every field is required (the thesis' Sec. 6.4 settings are a preset,
    thesis.presets.thesis_filtered_adaptive_controller):
    k: the scalar gain of kΛr in (6.9) [1/s], > 0 (the thesis: 50).
    K_f: the diagonal of K_f in (6.4), (6.9) [1/s], 6 values > 0 (6.19).
    filter_cutoff_hz: the backward difference's 2nd-order Butterworth low-pass
      (3.64) [Hz], in (0, 500) (100: the thesis' ch. 3-4 value, ASSUMED for
      ch. 6, which does not state it).
    friction: the FrictionAdapter's configuration, law "filtered"; its K_f
      must equal K_f (r of (6.4) is shared by (6.5) and (6.9)). K_ad is not
      given in ch. 6: the preset's thesis.presets.FILTERED_K_AD = 100 is an
      assumption. enabled: false is the "without friction compensation" twin
      (f̂_f = 0, Sec. 6.4.1).
    fused: the fast path (ObserverController.fused): the backward
      difference, the law (6.9) and the adaptation (6.5) in one system,
      equal to the composed loop (tests/test_fused.py).
    """
    k: typing.Optional[float] = None
    K_f: typing.Optional[list[float]] = None
    filter_cutoff_hz: typing.Optional[float] = None
    friction: typing.Optional[FrictionAdaptationConfig] = None
    fused: bool = False

    def validate(self):
        """Raises ValueError naming the field (controller.<field>)."""
        for name in ("k", "K_f"):
            if getattr(self, name) is None:
                raise ValueError(f"controller.{name} is missing: "
                                 + ("one gain > 0 [1/s]" if name == "k" else
                                    "6 values > 0 [1/s]"))
        validation.finite_real("controller.k", self.k, above=0.0, units="1/s")
        values = validation.real_vector("controller.K_f", self.K_f, 6,
                                        above=0.0, units="1/s").tolist()
        check_filter_cutoff(self.filter_cutoff_hz)
        validation.boolean("controller.fused", self.fused)
        check_friction_config(self.friction, ("filtered",), "FilteredAdaptiveController")
        if [float(v) for v in self.friction.K_f] != [float(v) for v in values]:
            raise ValueError(
                f"controller.friction.K_f = {list(self.friction.K_f)} differs from "
                f"controller.K_f = {values}: they must be equal (r = ė + K_f e of "
                "(6.4) is shared by the adaptation (6.5) and the law (6.9)); set "
                "both")


def add_adaptive_observer_controller(builder, parts,
                                     config: AdaptiveObserverController):
    """Adds the ch. 5 / ch. 7 adaptive observer-controller loop to `builder`.

    add_observer_controller(config.observer_controller()) adds and names
    "opspace", "observer" and "controller"; this adds "friction_adapter" (a
    FrictionAdapter with config.friction) and connects q_measured, opspace and
    observer.qdot_hat to it, and its f_hat to observer.f_hat (5.2)/(7.2) and
    controller.f_hat (5.24)/(7.16). parts: a scenario.LoopParts (the station
    already in `builder`).

    With config.fused, add_fused_observer_controller's systems instead.

    Returns add_observer_controller's dict (named systems, "logged_outputs",
    "velocity_estimate" = "observer.qdot_hat") plus "friction_adapter",
    its theta_hat, tau_f_hat and f_hat in "logged_outputs", and
    "friction_parameter_estimate" / "friction_torque_estimate": the logged
    θ̂ and τ̂_f as "<system>.<port>".
    """
    if config.fused:
        return add_fused_observer_controller(
            builder, parts, config.observer_controller(), config.friction)
    systems = add_observer_controller(builder, parts, config.observer_controller())
    return attach_observer_friction_adapter(builder, parts, systems,
                                            config.friction)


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
    With config.fused, wiring.add_fused_controller's systems instead.
    """
    if config.fused:
        T = parts.control_period()
        return add_fused_controller(
            builder, parts, FilteredAdaptiveLaw(k=config.k, K_f=config.K_f),
            BackwardDifferenceSource(cutoff_hz=config.filter_cutoff_hz,
                                     time_step=T),
            FilteredFriction(FrictionAdaptation(config.friction, T)))
    systems = add_task_space_controller(
        builder, parts, FilteredVelocityAdaptiveController(
            time_step=parts.control_period(), k=config.k, K_f=config.K_f),
        velocity_source="backward_difference", config=config,
        logged=["F_command", "tracking_error", "filtered_tracking_error"])
    systems = add_friction_adapter(builder, systems, parts, config.friction)
    builder.Connect(
        systems["backward_difference"].get_output_port_qdot_filtered(),
        systems["friction_adapter"].get_input_port_qdot_filtered())
    return systems
