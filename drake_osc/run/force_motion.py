"""The chapter 8 closed loop: parallel force/motion control with an impact switch.

    q_measured ─► OperationalSpaceDynamics ─► opspace ─┬─► VelocityObserver ──┐ x̂̇, x̃
                                                        │  (or BackwardDifference)
    F_S ─(ToolWeightCompensation)─► ImpactDampingSwitch ── mode, blend ──┤   │
        └──────────────────────────────────────────────►└─► ParallelForceMotion ◄┘
    task_reference ── X_WEd, xdot_d, xddot_d ─────────────────►│ F_observer (this tick) ─► observer
    desired_force (desired_force_P) ── f_d_W ─────────────────►└ Γ = Jᵀf ─► station actuation

The task frame P (the scenario's `task_frame`, drake_osc.math.trajectories.
TaskFrame; W by default) turns the whole task: the reference (trajectory
read in P, tool turned to R_WP R_W0), the desired force f_d_W = R_WP f_d_P
(desired_force_P: a profile, or one point for a constant), hence the
approach along f_d_W; Σ_F, Σ_M are in the tool frame T (R_WT = R_WE), which
the turned reference aligns with P up to the tool's start orientation. With tool_weight_compensation the switch and
the controller read F_S − (W_S(R_WS(q)) − W_S(R_WS(q0))) instead of F_S
(drake_osc.math.tool_weight).
"""

import dataclasses as dc
import typing

import numpy as np
from pydrake.systems.primitives import TrajectorySource

from drake_osc.common import validation
from drake_osc.run.front_end import (VelocitySourceTuning, add_opspace,
                                     check_velocity_source_fields,
                                     velocity_source_kinds)
from drake_osc.run.observer_based import (check_fused_velocity_source,
                                          fused_velocity_source)
from drake_osc.run.wiring import (add_fused_controller,
                                  add_task_space_controller,
                                  attach_observer_friction_adapter,
                                  check_friction_config, with_motion_axes)
from drake_osc.math.tool_weight import nominal_tool_weight
from drake_osc.math.trajectories import ForceProfile, force_profile_trajectory
from drake_osc.systems.force_motion import (ForceMotionParameters,
                                            ParallelForceMotionController,
                                            sensor_pose_in_tool_frame)
from drake_osc.systems.friction_adapter import (FrictionAdaptation,
                                                FrictionAdaptationConfig)
from drake_osc.systems.fused_controller import ObservedFriction
from drake_osc.systems.fused_force_motion import (FusedForceMotionController,
                                                  ForceMotionLaw)
from drake_osc.systems.impact import ImpactDampingSwitch, ImpactSwitchConfig
from drake_osc.systems.tool_weight_compensation import ToolWeightCompensation

# The heaviest payload a compensation may declare [kg] (the PUMA 560 carries
# 2.5 kg; 10 kg is far beyond any task here).
MAX_PAYLOAD_KG = 10.0
# The farthest payload centre from the sensor frame [m].
MAX_PAYLOAD_OFFSET_M = 1.0


@dc.dataclass
class ToolWeightCompensationConfig:
    """The load the controller removes from the F/T reading at every
    orientation (YAML: `tool_weight_compensation: {}` turns it on with the
    nominal tool alone; drake_osc.math.tool_weight):

        F_S,comp = F_S − (W_S(R_WS(q)) − W_S(R_WS(q0))),
        W_S(R) = [Rᵀ m g_W; p_SC × Rᵀ m g_W]

    m, p_SC: the control plant's nominal tool (make_control_plant: the 0.50 kg
    probe, its centre 50 mm beyond S) plus the payload declared here (what
    the user tells the controller, as an industrial arm's "tool load"; the
    station's true payload, station.payload, is never read). q0: the first
    encoder sample (the station tares at the start pose).

    payload_mass_kg: the declared payload [kg], in [0, 10].
    payload_p_TC_m: its centre in the tool body's frame (= the F/T frame S,
      as station.payload.p_TC_m) [m], each component in [-1, 1].
    """
    payload_mass_kg: float = 0.0
    payload_p_TC_m: list[float] = dc.field(
        default_factory=lambda: [0.0, 0.0, 0.06])

    def validate(self, prefix="controller.tool_weight_compensation"):
        """Raises ValueError naming the field, its value and what is allowed."""
        validation.finite_real(f"{prefix}.payload_mass_kg", self.payload_mass_kg,
                               at_least=0.0, at_most=MAX_PAYLOAD_KG, units="kg")
        validation.real_vector(f"{prefix}.payload_p_TC_m", self.payload_p_TC_m, 3,
                               at_least=-MAX_PAYLOAD_OFFSET_M,
                               at_most=MAX_PAYLOAD_OFFSET_M, units="m")


@dc.dataclass
class ForceMotionController:
    """The ch. 8 loop (YAML `!ForceMotionController`). Diagonal gains are
    6-vectors [x y z φx φy φz]; force-law vectors are in the tool frame T.

    velocity_source: "observer" (8.10)–(8.11) or "backward_difference" (3.64) +
      a 2nd-order Butterworth at filter_cutoff_hz (the thesis' filtered-velocity
      controller; its x̃ ≡ 0, so k_i has no effect there).
    k_nd, k_s, k, k_i [1/s]: no defaults but k_i (zeros): the thesis' (8.45),
      and (8.52) for the BD controller, are presets (thesis.presets); k is
      needed with the observer only.
    integrator, estimation_error: the observer's, as in ObserverController.
    velocity_source_tuning: the "kalman"/"levant"/"model_kalman" sources'
      tuning rule (front_end.VelocitySourceTuning), as in ObserverController.
    desired_force_P (required): f_d(t) [N] in the scenario's task frame P
      (task_frame; W by default), the force the tool exerts on the surface
      (pressing down, or into a surface whose outward normal is P's z:
      z < 0): a ForceProfile, piecewise linear through {times_s, values_N},
      held before the first and after the last time; one point is a
      constant, `{times_s: [0.0], values_N: [[0.0, 0.0, -10.0]]}`. The
      desired moment is zero. A TrajectorySource ("desired_force") feeds
      f_d_W = R_WP f_d to the controller and the impact switch: the one
      place the desired force enters the loop.
    sigma_F, sigma_M: Σ_F, Σ_M (8.43)–(8.44), σ in [0, 1], 1 = motion control.
    force_k_p [1/kg], force_k_i [1/(kg s)]: K_pf, K_if of (8.4).
    force_integral_limit_Ns: anti-windup clamp on each component of ∫e_force.
    damping_enabled: damping control (8.46)–(8.47) on impact (the thesis'
      ch. 8 and 9 runs: their scenarios set it), or straight from the
      approach to force/motion control through the sigmoid (False, the
      default). Why off by default: the sampled damping loop is unstable in
      contact (`drake-osc stability ch8_oc_damping`: spectral radius 1.0085
      per tick, a 148 Hz contact mode that 1.5 ticks of lag leave undamped,
      at every K_d above 3.3 /s, `--recommend`'s boundary, far below what
      damps an impact; with the backward difference even at K_d = 0), and, having
      no force feedback, it cannot bring back a tool that the impact's
      rebound left a few µm above the surface, held there by the joints'
      friction: the tilted ch8_oc_tilted10 task was in contact 49–57 % of
      the time with damping, 98 % without (8 s runs).
    damping_gain_per_s: K_d of (8.47) [1/s]. 100 /s: Λ̂ K_d ≈ 1.4 kN s/m along
      the PUMA's Z at the start pose (the sampled damping loop in contact is
      stable only below 3.3 /s: drake_osc.analysis.force_loop).
    approach_acceleration_m_per_s2: the approach's start from rest to its
      speed (ForceMotionParameters: a velocity step reads as an impact).
    approach_speed_m_per_s, approach_max_travel_m: the approach before contact
      (mode 0, free motion: the ch. 4 law on every axis): the reference descends
      along f_d at this speed, at most this far. 10 mm/s: a guarded move whose
      impact momentum (≈ 8 kg × 10 mm/s) a 1e6 N/m surface turns into a
      ~20 N peak.
    force_k_p, force_k_i defaults: 0.05 /kg and 2 /(kg s): with Λ̂_zz ≈ 14 kg
      and σ_FZ = 0.1 the proportional term adds 0.9·14·0.05 ≈ 0.6 to the
      contact's own force feedback (so it does not dominate the ~56 Hz contact
      mode), and the integral gives the force loop a time constant of
      (1.9 + 0.6)/(0.9·14·2) ≈ 0.1 s.
    gravity_compensation: "full" (p̂ once, outside Ω) or "selected" (the
      literal Ω f*_motion of (8.2)).
    sensor_feedforward: "cancel_contact" (the default: (2.20), and (8.3) read
      with ch. 8's sign of the reading), "none", or "double_contact" (the
      literal (8.3) with f_sensor the force on the tool: unstable; for the
      study). drake_osc.systems.force_motion's docstring derives the sign.
    observer_force: "total" (the default): the observer integrates the total
      command plus the measured contact wrench; "motion_only": f*_motion
      alone, the literal (8.11), which has no equilibrium in contact.
    impact: the switch's thresholds, settling rule and sigmoid (8.51).
    friction: ch. 9 — the ch. 5 friction adaptation (5.53) feeding f̂ into the
      observer (9.2) and the motion law (none: ch. 8).
    fused: the fast path (systems.fused_force_motion): opspace, the
      reference, the velocity source, the controller, the impact switch
      and (ch. 9) the friction adaptation as one system with one update
      per tick, equal to the composed loop (tests/test_fused.py);
      velocity_source "observer" or "backward_difference". Its log names
      the switch's mode and blend controller.mode, controller.blend.
      False (the default): the composed systems.
    tool_weight_compensation: None (the default: the thesis' tared reading,
      exact only at the tare pose) or the ToolWeightCompensationConfig of the
      load removed from F_S at every orientation (for the switch and the
      force law). Off by default: on, it changes the thesis runs' F_S by the
      weight change of their small orientation errors (~0.01 N), beyond the
      1e-9 of tests/test_results_unchanged.py.
    """
    velocity_source: str = "observer"
    k_nd: typing.Optional[list[float]] = None
    k_s: typing.Optional[list[float]] = None
    k: typing.Optional[list[float]] = None
    k_i: list[float] = dc.field(default_factory=lambda: [0.0] * 6)
    integrator: str = "rk4"
    estimation_error: str = "linearized"
    filter_cutoff_hz: typing.Optional[float] = None
    velocity_source_tuning: VelocitySourceTuning = dc.field(
        default_factory=VelocitySourceTuning)
    desired_force_P: typing.Optional[ForceProfile] = None
    sigma_F: typing.Optional[list[float]] = None
    sigma_M: typing.Optional[list[float]] = None
    force_k_p: list[float] = dc.field(
        default_factory=lambda: [0.05, 0.05, 0.05, 0.0, 0.0, 0.0])
    force_k_i: list[float] = dc.field(
        default_factory=lambda: [2.0, 2.0, 2.0, 0.0, 0.0, 0.0])
    force_integral_limit_Ns: float = 2.0
    damping_enabled: bool = False
    damping_gain_per_s: float = 100.0
    approach_speed_m_per_s: float = 0.01
    approach_acceleration_m_per_s2: float = 2.0
    approach_max_travel_m: float = 0.05
    gravity_compensation: str = "full"
    sensor_feedforward: str = "cancel_contact"
    observer_force: str = "total"
    friction: typing.Optional[FrictionAdaptationConfig] = None
    impact: ImpactSwitchConfig = dc.field(default_factory=ImpactSwitchConfig)
    tool_weight_compensation: typing.Optional[ToolWeightCompensationConfig] = None
    fused: bool = False

    def validate(self):
        """Raises ValueError naming the field (controller.<field>); the law's
        constants are checked where they are used, by law_parameters()."""
        for name, needs in (("desired_force_P", "a ForceProfile {times_s, "
                             "values_N} [s, N] of the force the tool exerts, "
                             "in the task frame P (one point: a constant)"),
                            ("sigma_F", "3 values in [0, 1] (1: motion control)"),
                            ("sigma_M", "3 values in [0, 1] (1: motion control)")):
            if getattr(self, name) is None:
                raise ValueError(f"controller.{name} is missing: {needs}")
        self.desired_force_P.validate("controller.desired_force_P")
        self.law_parameters()
        validation.choice("controller.velocity_source", self.velocity_source,
                          velocity_source_kinds())
        if self.friction is not None:
            if self.velocity_source != "observer":
                raise ValueError(
                    "controller.friction: ch. 9 adapts with the observed velocity;"
                    " needs velocity_source 'observer', got "
                    f"{self.velocity_source!r}")
            check_friction_config(self.friction, ("observed", "desired"),
                                  "ForceMotionController")
        check_velocity_source_fields(self)
        validation.boolean("controller.damping_enabled", self.damping_enabled)
        self.impact.validate(prefix="controller.impact")
        if self.tool_weight_compensation is not None:
            self.tool_weight_compensation.validate()
        check_fused_velocity_source(self)

    def desired_force_W(self, times, R_WP=None):
        """f_d [N] in W at `times` (3 x N): desired_force_P read in the task
        frame R_WP (3x3; None: W)."""
        return desired_force_W(self, times, R_WP)

    def law_parameters(self):
        """The ForceMotionParameters of this configuration (the desired force
        is not one: it comes on the controller's f_d_W input)."""
        return ForceMotionParameters.make(**self.law_values(), owner="controller")

    def law_values(self):
        """The arguments of ForceMotionParameters.make for this configuration
        (a dict)."""
        return dict(
            k_s=self.k_s, k_nd=self.k_nd, k_i=self.k_i, sigma_F=self.sigma_F,
            sigma_M=self.sigma_M,
            force_k_p=self.force_k_p, force_k_i=self.force_k_i,
            force_integral_limit_Ns=self.force_integral_limit_Ns,
            damping_gain_per_s=self.damping_gain_per_s,
            approach_speed_m_per_s=self.approach_speed_m_per_s,
            approach_acceleration_m_per_s2=self.approach_acceleration_m_per_s2,
            approach_max_travel_m=self.approach_max_travel_m,
            gravity_compensation=self.gravity_compensation,
            sensor_feedforward=self.sensor_feedforward,
            observer_force=self.observer_force)


def add_force_motion_controller(builder, parts, config: ForceMotionController):
    """Adds the ch. 8 parallel force/motion loop to `builder`.

    Adds and names "opspace" (OperationalSpaceDynamics), the velocity source
    ("observer", a VelocityObserver, or "backward_difference"), "impact_switch"
    (ImpactDampingSwitch) and "controller" (ParallelForceMotionController), and
    connects them to parts.station.diagram's "q_measured", "F_S" and
    "actuation" ports (the station must already be in `builder`). The
    observer integrates the controller's F_observer. parts: a
    scenario.LoopParts.

    Returns the named systems plus
      "logged_outputs": {system name: [output port names to log]},
      "velocity_estimate": "<system>.<port>" of the logged JOINT velocity
        estimate.
    With config.fused, add_fused_force_motion_controller's systems instead.
    """
    if config.fused:
        return add_fused_force_motion_controller(builder, parts, config)
    time_step = parts.control_period()
    R_WP = task_frame_rotation(parts.scenario)
    X_TS = sensor_pose_in_tool_frame(parts.handles)

    controller = ParallelForceMotionController(
        time_step=time_step, parameters=config.law_parameters(), X_TS=X_TS)
    systems = add_task_space_controller(
        builder, parts, controller, velocity_source=config.velocity_source,
        config=config, observer_force="F_observer",
        logged=["F_command", "F_observer", "tracking_error", "force_error",
                "f_contact"])
    switch = builder.AddNamedSystem("impact_switch", ImpactDampingSwitch(
        time_step=time_step, config=config.impact,
        damping_enabled=config.damping_enabled))
    F_S = loop_F_S(builder, parts, config, systems, X_TS)
    builder.Connect(F_S, switch.get_input_port_F_S())
    builder.Connect(F_S, controller.get_input_port_F_S())
    builder.Connect(switch.get_output_port_mode(),
                    controller.get_input_port_mode())
    builder.Connect(switch.get_output_port_blend(),
                    controller.get_input_port_blend())
    systems["impact_switch"] = switch
    systems["logged_outputs"]["impact_switch"] = ["mode", "blend"]
    systems["desired_force"] = add_force_profile(
        builder, config.desired_force_P, [controller, switch], R_WP)
    if config.friction is not None:
        # Ch. 9: the ch. 8 loop with the ch. 5 friction adaptation.
        systems = attach_observer_friction_adapter(builder, parts, systems,
                                                   config.friction)
    return systems


def add_fused_force_motion_controller(builder, parts,
                                      config: ForceMotionController):
    """The fast path of add_force_motion_controller: "controller", a
    FusedForceMotionController (wiring.add_fused_controller) with config's
    ForceMotionLaw, velocity source and (ch. 9) ObservedFriction, fed by the
    station's F_S (or "tool_weight_compensation"'s, with its "opspace") and
    "desired_force"."""
    T = parts.control_period()
    X_TS = sensor_pose_in_tool_frame(parts.handles)
    parameters = config.law_parameters()
    law = ForceMotionLaw(parameters=parameters, X_TS=X_TS,
                         impact=config.impact,
                         damping_enabled=config.damping_enabled)
    friction = None if config.friction is None else ObservedFriction(
        FrictionAdaptation(with_motion_axes(config.friction,
                                            parameters.force_axes()), T))
    systems = add_fused_controller(builder, parts, law,
                                   fused_velocity_source(config, T), friction,
                                   system=FusedForceMotionController)
    controller = systems["controller"]
    if config.tool_weight_compensation is not None:
        systems["opspace"] = add_opspace(builder, parts)
    builder.Connect(loop_F_S(builder, parts, config, systems, X_TS),
                    controller.get_input_port_F_S())
    systems["desired_force"] = add_force_profile(
        builder, config.desired_force_P, [controller],
        task_frame_rotation(parts.scenario))
    return systems


def loop_F_S(builder, parts, config, systems, X_TS):
    """The F/T reading the loop's switch and law read: the station's F_S,
    or, with config.tool_weight_compensation, "tool_weight_compensation"'s
    (added, fed by systems["opspace"], and its output logged)."""
    if config.tool_weight_compensation is None:
        return parts.station.diagram.GetOutputPort("F_S")
    compensation = add_tool_weight_compensation(
        builder, parts, config.tool_weight_compensation, systems["opspace"],
        X_TS)
    systems["tool_weight_compensation"] = compensation
    systems["logged_outputs"]["tool_weight_compensation"] = ["F_S_compensated"]
    return compensation.get_output_port_F_S_compensated()


def task_frame_rotation(scenario):
    """R_WP of the scenario's task frame, or None when P = W (so the thesis'
    numbers are used exactly as configured)."""
    task_frame = getattr(scenario, "task_frame", None)
    return None if task_frame is None else task_frame.rotation_or_none()


def add_tool_weight_compensation(builder, parts, config, opspace, X_TS):
    """Adds "tool_weight_compensation" (a ToolWeightCompensation of the
    control plant's nominal tool plus config's declared payload, tared at
    the first encoder sample parts.q0_measured) fed by the station's F_S and
    `opspace`; returns it (its output replaces F_S for the loop)."""
    weight = nominal_tool_weight(
        parts.control_plant, parts.handles,
        payload_mass_kg=config.payload_mass_kg,
        payload_p_SC_m=config.payload_p_TC_m)
    R_WE_tare = parts.start.R_WE
    compensation = builder.AddNamedSystem(
        "tool_weight_compensation",
        ToolWeightCompensation(weight=weight, X_TS=X_TS, R_WE_tare=R_WE_tare))
    builder.Connect(parts.station.diagram.GetOutputPort("F_S"),
                    compensation.get_input_port_F_S())
    builder.Connect(opspace.get_output_port_opspace(),
                    compensation.get_input_port_opspace())
    return compensation


def add_force_profile(builder, profile, consumers, R_WP=None):
    """Adds "desired_force", a TrajectorySource of the piecewise-linear desired
    wrench [f_d(t); 0] of `profile` (its values read in the task frame R_WP:
    f_d_W = R_WP f_i; None: W), feeding the f_d_W input of each of
    `consumers` (the controller and the impact switch)."""
    source = builder.AddNamedSystem("desired_force", TrajectorySource(
        force_profile_trajectory(profile, R_WP=R_WP)))
    for consumer in consumers:
        builder.Connect(source.get_output_port(),
                        consumer.get_input_port_f_d_W())
    return source


def desired_force_W(config, times, R_WP=None):
    """f_d [N] in W at `times` (3 x N) of a ForceMotionController config: its
    desired_force_P read in the task frame R_WP (3x3; None: W,
    task_frame_rotation(scenario) gives it), as the loop's "desired_force"
    source gives it."""
    times = np.asarray(times, dtype=float)
    profile = force_profile_trajectory(config.desired_force_P,
                                       "controller.desired_force_P", R_WP)
    return np.array([profile.value(t)[:3, 0] for t in times]).reshape(
        times.size, 3).T
