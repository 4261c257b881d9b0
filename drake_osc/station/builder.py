"""The simulated robot ("truth station") and the controllers' nominal plant.

The station is a Diagram that holds what the robot really is: a discrete
MultibodyPlant of the PUMA 560 with the F/T sensor, the tool (and a payload), with
per-link parametric perturbations, joint friction with stiction, torque
saturation, quantized encoders, the wrist F/T sensor and, optionally, a hard
surface, the sensor's axial compliance (ForceSensorConfig) and compliant
joint drives (station.joint_drives). Controllers get only `q_measured` and
`F_S`; the `cheat.*` ports carry the truth (the links' state, whatever DoF the
sensor and the drives add), for metrics and plots only.

Timing (one control period T = 1 ms, plant step h = T/N):
  Controllers update at t_k = kT and their outputs are their state. At t_k all
  discrete updates read the same pre-update context, so the plant step that
  starts at t_k still sees the command computed at t_(k-1): a command computed
  from the samples at t_k acts during [t_(k+1), t_(k+2)), one full control period
  of computation delay, as on the thesis' hardware. For N > 1 the station holds
  the command in a CommandLatch sampled at t_(k+1) − h, which keeps that same
  one-period delay for every plant step. tests/test_station.py checks it.

.. pydrake_system::
    name: station
    input_ports:
    - actuation
    output_ports:
    - q_measured
    - F_S
    - cheat.state
    - cheat.friction_torque
    - cheat.f_contact_W
    - cheat.actuation_applied
    - contact_results
    - query_object
"""

import dataclasses as dc
import functools
import typing
from typing import Optional

import numpy as np
from pydrake.geometry import (AddCompliantHydroelasticProperties,
                              AddContactMaterial,
                              AddRigidHydroelasticProperties, Box,
                              HalfSpace, ProximityProperties, RoleAssign)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import (AddMultibodyPlant, CoulombFriction,
                                     MultibodyPlant, MultibodyPlantConfig)
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import Adder, MatrixGain, Saturation

from drake_osc.common import validation
from drake_osc.math.friction import FrictionParameters
from drake_osc.station.joint_drives import (JointDriveConfig, check_step,
                                            drive_joints, elastic_torque_gain,
                                            joint_state_selector,
                                            joint_velocity_selector,
                                            set_static_equilibrium)
from drake_osc.station.joint_friction import JointFriction
from drake_osc.station.robot import (PUMA560, AxialCompliance, add_robot,
                                     robot_description)
from drake_osc.systems.command_latch import CommandLatch
from drake_osc.station.sensors import (Encoders, ForceTorqueSensor, ToolContactForce,
                               static_tool_wrench)

# The PUMA 560's start pose (robot.PUMA560.initial_q_rad), for scripts and tests.
DEFAULT_INITIAL_Q = list(PUMA560.initial_q_rad)

CONTACT_APPROXIMATIONS = ("sap", "tamsi", "similar", "lagged")
# The plant step of the contact tasks [s] (the shipped contact scenarios and
# examples): the coarsest step at which halving it changes ch8_oc_damping's
# contact figures by no more than the replicates' chaos
# (thesis.contact_convergence.figures_converged_over_replicates;
# examples/plant_step_halving.py). At 0.25 ms the same task holds the
# contact better than the converged simulation does; the JR3's axial spring
# (ForceSensorConfig) needs < 0.32 ms in any case. The free-motion tasks
# keep plant_time_step_s = the 1 ms control period.
CONTACT_PLANT_TIME_STEP_S = 6.25e-5
SURFACE_CONTACT_MODELS = ("point", "hydroelastic")
# Upper bounds of the station's physical magnitudes: far beyond any real set-up,
# below the values whose products overflow inside Drake (a payload of 1e308 kg
# aborted in SetPositions(); the bounds make such input an error that names the
# field). A payload of 1000 kg is 400x the PUMA 560's rated 2.5 kg; 1e12 N/m is
# 1e5x the Hertz stiffness of the steel tip on aluminium at 10 N; 1e13 Pa is
# 50x steel's Young's modulus.
MAX_PAYLOAD_KG = 1e3
MAX_STIFFNESS_N_PER_M = 1e12
# station.surface.gap_m's bound: 0.1 m takes the 10 mm/s approach 10 s.
MAX_SURFACE_GAP_M = 0.1
MAX_HYDROELASTIC_MODULUS_PA = 1e13
# station.surface.contact_model -> MultibodyPlantConfig.contact_model
PLANT_CONTACT_MODELS = {"point": "point",
                        "hydroelastic": "hydroelastic_with_fallback"}
# The tip sphere's Coulomb coefficient in models/ft_sensor_tool.sdf (none
# declared: Drake's default).
SDF_TIP_FRICTION = 1.0


@dc.dataclass
class FrictionConfig:
    """Joint friction of the truth plant, model (2.5).

    preset: "thesis" (the thesis' identified Table 5.2, τ_dec = 1), "corke"
      (Corke & Armstrong-Hélouvry motor values reflected to the joints) or "none".
    parameters: explicit coefficients; replace the preset when given.
    bristle_frequency_hz: stiffness of the stick–slip proxy (see JointFriction).
    """
    preset: str = "thesis"
    parameters: Optional[FrictionParameters] = None
    bristle_frequency_hz: float = 50.0

    def resolve(self, robot) -> FrictionParameters:
        """The coefficients for `robot` (a RobotDescription): the explicit
        parameters, or its preset; ValueError naming the field otherwise."""
        if self.parameters is not None:
            self.parameters.validate(prefix="station.friction.parameters",
                                     num_joints=robot.num_joints())
            return self.parameters
        validation.choice("station.friction.preset", self.preset,
                          robot.friction_presets)
        return robot.friction_preset(self.preset)


@dc.dataclass
class EncoderConfig:
    """Joint encoders: counts per degree of joint motion (None: the robot's,
    RobotDescription.encoder_counts_per_degree;
    StationConfig.encoder_counts_per_degree() resolves it), white noise in
    counts."""
    counts_per_degree: typing.Optional[list[float]] = None
    noise_std_counts: float = 0.0
    seed: int = 0


@dc.dataclass
class ForceSensorConfig:
    """The JR3-like wrist sensor.

    tare: subtract the tool's (and payload's) static weight at the initial pose.
    noise_std_force_N, noise_std_torque_Nm: white noise per plant step.
    cutoff_hz: first-order low-pass (0 = none).
    axial_stiffness_N_per_m: the sensor's stiffness along its z axis (the
      tool axis), the spring between sensor and tool (robot.AxialCompliance;
      the plant gains the tool's axial degree of freedom); None: a rigid
      sensor (the tool welded to the measuring face). The spring is explicit
      in Drake's discrete solvers: the plant step must be below
      2 √(m/k), m the mass beyond the sensor (tool and payload).
    axial_damping_N_s_per_m: the damper in parallel with it (implicit).
    """
    tare: bool = True
    noise_std_force_N: float = 0.0
    noise_std_torque_Nm: float = 0.0
    cutoff_hz: float = 0.0
    seed: int = 1
    axial_stiffness_N_per_m: Optional[float] = None
    axial_damping_N_s_per_m: float = 0.0

    def axial_compliance(self):
        """The AxialCompliance of the sensor, or None when it is rigid."""
        if self.axial_stiffness_N_per_m is None:
            return None
        return AxialCompliance(float(self.axial_stiffness_N_per_m),
                               float(self.axial_damping_N_s_per_m))


@dc.dataclass
class SurfaceConfig:
    """A flat hard surface: the top face of a table-like slab in front of the
    robot.

    height_m: height of the top face's centre in W; None (the default):
      gap_m below the tool tip at the robot's start pose
      (StationConfig.placed_surface).
    center_xy_m: the face centre's x, y in W; None (the default): under the
      tool tip at the start pose.
    gap_m: the start tip's height above the face where height_m is None
      [m]; 5 mm, the thesis scenarios' gap.
    The start pose is the robot's (StationConfig.initial_q()), the tip the
    nominal model's tool tip there: a contact task placed this way moves
    with the robot (station.robot). The thesis' PUMA scenarios write the two
    numbers out, the rule's height to 1e-9 m and its centre rounded to the
    mm (tests/test_station.py), so that their recorded results stay the
    runs of these files.
    size_m: the slab's length (along the face's x), width (y) and thickness;
      the default 0.6 m × 0.8 m × 0.05 m slab centred under the PUMA's start
      tool tip spans x = 0.30 … 0.90 m, clear of the pedestal and of every
      link along the thesis' tasks (tests/test_scene.py).
    legs: draw four table legs down to the floor (visual geometry only).
    roll_deg, pitch_deg: tilt of the face about W's x and y axes.
    stiffness_N_per_m: the surface's point-contact stiffness; in series with
      the tip's tip_point_stiffness_N_per_m (Drake combines k₁k₂/(k₁ + k₂)).
      The defaults, 2e7 each, give 1e7 N/m: the Hertz tangent stiffness
      (6 F R E*²)^(1/3) of the tool's 5 mm steel ball on aluminium at the
      thesis' 10 N (drake_osc.math.contact_stiffness: 9.9e6 N/m; 4.6e6 at
      1 N, 2.7e7 at 200 N, which contact_model "hydroelastic" follows).
    dissipation_s_per_m: Hunt–Crossley dissipation, of the point contact and
      (contact_model "hydroelastic") of the tip's compliant hydroelastic
      representation.
    friction_coefficient: Coulomb friction of the surface.
    tip_friction_coefficient: the tool tip's own. Drake combines the two as
      2 μ_s μ_t / (μ_s + μ_t); None (the default) makes it friction_coefficient,
      which is then the contact's μ. 1.0 with tip_point_stiffness_N_per_m
      None is the SDF's own tip (Drake's default material: 0.2 then acts as
      μ = 1/3), left untouched.
    contact_model: "point" (the default: a point contact of stiffness_N_per_m)
      or "hydroelastic": the plant's contact model becomes Drake's
      "hydroelastic_with_fallback", the tip sphere a compliant hydroelastic
      body (hydroelastic_modulus_Pa, tessellated at
      hydroelastic_resolution_hint_m) and the slab a rigid hydroelastic one.
    hydroelastic_modulus_Pa: the tip's hydroelastic modulus E. Drake's
      sphere field p = E (1 − r/R) pressed δ into a rigid plane gives
      f = π E δ² (stiffness 2 √(π E f)). 5.8e10 Pa is the Hertz effective
      modulus E* = [(1 − ν₁²)/E₁ + (1 − ν₂²)/E₂]⁻¹ of a steel tip (E = 200
      GPa, ν = 0.30) on aluminium (E = 69 GPa, ν = 0.33; handbook values,
      e.g. ASM, MatWeb): at 10 N, δ = 7.4 µm and 2.7e6 N/m (Hertz for the
      same 5 mm ball: 1.5 µm, 1.0e7 N/m; the pressure field is softer).
    hydroelastic_resolution_hint_m: the tip sphere's mesh edge length. The
      10 N patch has radius √(2Rδ) ≈ 0.27 mm; 0.2 mm resolves it (f within
      ~12 % of π E δ² at 8 µm; 1 mm gives 30× less force at the same δ).
    tip_point_stiffness_N_per_m: the tip sphere's own point-contact stiffness
      (contact_model "point"), with dissipation_s_per_m, in series with
      stiffness_N_per_m; None: Drake's default (which gave the
      earlier station's 1e6 surface about 5.6e5 N/m); a large value
      (1e9) makes the contact's stiffness that of the surface.
    """
    enabled: bool = False
    height_m: Optional[float] = None
    center_xy_m: Optional[list[float]] = None
    gap_m: float = 0.005
    size_m: list[float] = dc.field(default_factory=lambda: [0.6, 0.8, 0.05])
    legs: bool = True
    roll_deg: float = 0.0
    pitch_deg: float = 0.0
    stiffness_N_per_m: float = 2.0e7
    dissipation_s_per_m: float = 5.0
    friction_coefficient: float = 0.2
    contact_model: str = "point"
    hydroelastic_modulus_Pa: float = 5.8e10
    hydroelastic_resolution_hint_m: float = 2.0e-4
    tip_point_stiffness_N_per_m: Optional[float] = 2.0e7
    tip_friction_coefficient: Optional[float] = None

    def tip_mu(self):
        """The tip's Coulomb coefficient (tip_friction_coefficient)."""
        return (self.friction_coefficient if self.tip_friction_coefficient
                is None else self.tip_friction_coefficient)

    def contact_mu(self):
        """The Coulomb coefficient Drake applies at the tip–surface contact,
        2 μ_s μ_t / (μ_s + μ_t) (0 when both are 0)."""
        mu_s, mu_t = self.friction_coefficient, self.tip_mu()
        return 0.0 if mu_s + mu_t == 0 else 2.0 * mu_s * mu_t / (mu_s + mu_t)

    def tip_is_sdf_default(self):
        """Whether the tip keeps the SDF's own material (μ 1.0, Drake's
        default stiffness and dissipation): nothing set differs from it."""
        return (self.tip_point_stiffness_N_per_m is None
                and self.tip_mu() == SDF_TIP_FRICTION)


@dc.dataclass
class PayloadConfig:
    """A payload welded to the tool: mass (0 = none; the thesis used 1.5 kg) and
    its centre in the tool frame."""
    mass_kg: float = 0.0
    p_TC_m: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.06])


@dc.dataclass
class UncertaintyConfig:
    """Parametric uncertainty of the truth plant against the nominal model.

    Per-link scale factors on mass, COM position and rotational inertia; if
    random_relative > 0 each factor is further multiplied by a draw uniform in
    [1 − random_relative, 1 + random_relative] from `seed`.
    """
    mass_scale: list[float] = dc.field(default_factory=lambda: [1.0] * 6)
    com_scale: list[float] = dc.field(default_factory=lambda: [1.0] * 6)
    inertia_scale: list[float] = dc.field(default_factory=lambda: [1.0] * 6)
    random_relative: float = 0.0
    seed: int = 0

    def scales(self):
        """(mass, com, inertia) scale vectors, random draws included."""
        scales = [np.asarray(s, dtype=float) for s in
                  (self.mass_scale, self.com_scale, self.inertia_scale)]
        if self.random_relative > 0.0:
            rng = np.random.default_rng(self.seed)
            scales = [s * rng.uniform(1.0 - self.random_relative,
                                      1.0 + self.random_relative, s.size)
                      for s in scales]
        return tuple(scales)

    def is_nominal(self):
        return all(np.all(s == 1.0) for s in self.scales())


@dc.dataclass
class StationConfig:
    """The simulated robot. SI units; see each nested config.

    robot: the RobotDescription's name (drake_osc.station.robot.ROBOTS).
    initial_q_rad, torque_limit_Nm (and encoders.counts_per_degree): per
      joint; None (the default) is the robot's own (its RobotDescription),
      as initial_q(), torque_limits() and encoder_counts_per_degree() give
      them.
    discrete_contact_approximation: Drake's discrete contact approximation
      ("lagged", "similar", "sap", "tamsi"). "lagged" by default: Drake's
      `similar` and `sap` approximations lift a sliding contact by about
      μ h v_t (their documented "gliding", proportional to the step h),
      which for the sliding steel tip (μ 0.2, h 0.25 ms, v_t 40 mm/s: 2 µm)
      exceeds the tip's 1 µm indentation at 10 N; `lagged` has no such lift
      (experiment contact_modes, study A: `similar`'s lift measured at
      1.04–1.12 × μ h v_t at every μ, h; contact losses up to 500 a second).
      Without contact the choice does not matter (the same SAP problem).
    """
    plant_time_step_s: float = 1e-3
    control_period_s: float = 1e-3
    command_delay_s: float = 1e-3
    robot: str = PUMA560.name
    initial_q_rad: typing.Optional[list[float]] = None
    torque_limit_Nm: typing.Optional[list[float]] = None
    discrete_contact_approximation: str = "lagged"
    friction: FrictionConfig = dc.field(default_factory=FrictionConfig)
    encoders: EncoderConfig = dc.field(default_factory=EncoderConfig)
    force_sensor: ForceSensorConfig = dc.field(default_factory=ForceSensorConfig)
    surface: SurfaceConfig = dc.field(default_factory=SurfaceConfig)
    payload: PayloadConfig = dc.field(default_factory=PayloadConfig)
    uncertainty: UncertaintyConfig = dc.field(default_factory=UncertaintyConfig)
    joint_drives: JointDriveConfig = dc.field(default_factory=JointDriveConfig)

    def steps_per_control_period(self):
        return int(round(self.control_period_s / self.plant_time_step_s))

    def delay_steps(self):
        return int(round(self.command_delay_s / self.plant_time_step_s))

    def robot_description(self):
        return robot_description(self.robot)

    def initial_q(self):
        """q(0) [rad]: initial_q_rad, or the robot's start pose."""
        return np.array(self.robot_description().initial_q_rad
                        if self.initial_q_rad is None else self.initial_q_rad,
                        dtype=float)

    def torque_limits(self):
        """[N m]: torque_limit_Nm, or the robot's peak torques."""
        return np.array(self.robot_description().torque_limits_Nm
                        if self.torque_limit_Nm is None
                        else self.torque_limit_Nm, dtype=float)

    def start_tool_tip(self):
        """p_WE(q(0)) [m]: the nominal model's tool tip at initial_q()."""
        return np.array(start_tool_tip(self.robot_description(),
                                       tuple(self.initial_q())))

    def placed_surface(self):
        """The SurfaceConfig with its face placed: height_m and center_xy_m
        as given, or (None) gap_m below and under the start tool tip
        (start_tool_tip). ValueError naming station.surface when the start
        tip is not above the face."""
        surface, tip = self.surface, self.start_tool_tip()
        if surface.height_m is not None and surface.center_xy_m is not None:
            placed = surface
        else:
            placed = dc.replace(
                surface,
                height_m=(float(tip[2] - surface.gap_m)
                          if surface.height_m is None else surface.height_m),
                center_xy_m=(tip[:2].tolist() if surface.center_xy_m is None
                             else list(surface.center_xy_m)))
        check_tip_above_face(placed, tip, self.robot)
        return placed

    def encoder_counts_per_degree(self):
        """encoders.counts_per_degree, or the robot's encoders'."""
        counts = self.encoders.counts_per_degree
        return np.array(self.robot_description().encoder_counts_per_degree
                        if counts is None else counts, dtype=float)

    def validate(self):
        """Raises ValueError naming the field, the value and what is allowed."""
        robot = self.robot_description()
        n = robot.num_joints()
        h = validation.time_step("station.plant_time_step_s",
                                 self.plant_time_step_s)
        T = validation.time_step("station.control_period_s",
                                 self.control_period_s)
        steps = self.steps_per_control_period()
        if steps < 1 or abs(steps * h - T) > 1e-12:
            raise ValueError(
                f"station.plant_time_step_s = {h}: allowed the control period "
                f"{T} s or an integer divisor of it")
        delay = validation.time_step("station.command_delay_s",
                                     self.command_delay_s)
        m = self.delay_steps()
        if not 1 <= m <= steps or abs(m * h - delay) > 1e-12:
            raise ValueError(
                f"station.command_delay_s = {delay}: allowed a multiple of the "
                f"plant step {h} s between one plant step and the control "
                f"period {T} s")
        q0 = validation.real_vector("station.initial_q_rad", self.initial_q(),
                                    n, units="rad")
        lower = np.asarray(robot.joint_lower_limits_rad)
        upper = np.asarray(robot.joint_upper_limits_rad)
        if np.any(q0 < lower) or np.any(q0 > upper):
            raise ValueError(
                f"station.initial_q_rad = {q0.tolist()}: outside the "
                f"joint limits [{np.round(lower, 3).tolist()}, "
                f"{np.round(upper, 3).tolist()}] of {robot.name}")
        validation.real_vector("station.torque_limit_Nm", self.torque_limits(),
                               n, above=0.0, units="N m")
        validation.choice("station.discrete_contact_approximation",
                          self.discrete_contact_approximation,
                          CONTACT_APPROXIMATIONS)
        self.friction.resolve(robot)
        validation.finite_real("station.friction.bristle_frequency_hz",
                               self.friction.bristle_frequency_hz, above=0.0,
                               units="Hz")
        encoders = self.encoders
        validation.real_vector("station.encoders.counts_per_degree",
                               self.encoder_counts_per_degree(), n, above=0.0)
        validation.finite_real("station.encoders.noise_std_counts",
                               encoders.noise_std_counts, at_least=0.0)
        validation.integer("station.encoders.seed", encoders.seed, at_least=0)
        sensor = self.force_sensor
        validation.boolean("station.force_sensor.tare", sensor.tare)
        for name in ("noise_std_force_N", "noise_std_torque_Nm", "cutoff_hz"):
            validation.finite_real(f"station.force_sensor.{name}",
                                   getattr(sensor, name), at_least=0.0)
        validation.integer("station.force_sensor.seed", sensor.seed, at_least=0)
        if sensor.axial_stiffness_N_per_m is not None:
            validation.finite_real("station.force_sensor.axial_stiffness_N_per_m",
                                   sensor.axial_stiffness_N_per_m, above=0.0,
                                   at_most=MAX_STIFFNESS_N_PER_M, units="N/m")
        validation.finite_real("station.force_sensor.axial_damping_N_s_per_m",
                               sensor.axial_damping_N_s_per_m, at_least=0.0,
                               units="N s/m")
        uncertainty = self.uncertainty
        for name in ("mass_scale", "com_scale", "inertia_scale"):
            validation.real_vector(f"station.uncertainty.{name}",
                                   getattr(uncertainty, name), n, above=0.0)
        validation.finite_real("station.uncertainty.random_relative",
                               uncertainty.random_relative, at_least=0.0,
                               below=1.0)
        validation.integer("station.uncertainty.seed", uncertainty.seed,
                           at_least=0)
        self.joint_drives.validate(n)
        if robot.perturbed_model_sdf is None:
            if not uncertainty.is_nominal():
                field = ("random_relative" if uncertainty.random_relative > 0
                         else "mass_scale, com_scale, inertia_scale")
                raise ValueError(
                    f"station.uncertainty.{field}: not nominal, and "
                    f"{robot.name} has no model generator, so its truth plant "
                    "cannot be perturbed; allowed random_relative 0 and scales "
                    "of 1 (e.g. --set station.uncertainty.random_relative=0)")
            if self.joint_drives.any_compliant():
                raise ValueError(
                    f"station.joint_drives: {robot.name} has no model "
                    "generator; allowed rigid drives (stiffness 0)")
        validation.finite_real("station.payload.mass_kg", self.payload.mass_kg,
                               at_least=0.0, at_most=MAX_PAYLOAD_KG, units="kg")
        validation.real_vector("station.payload.p_TC_m", self.payload.p_TC_m, 3,
                               units="m")
        surface = self.surface
        validation.boolean("station.surface.enabled", surface.enabled)
        if surface.enabled:
            for name in ("roll_deg", "pitch_deg"):
                validation.finite_real(f"station.surface.{name}",
                                       getattr(surface, name), units="deg")
            if surface.height_m is not None:
                validation.finite_real("station.surface.height_m",
                                       surface.height_m, units="m")
            if surface.center_xy_m is not None:
                validation.real_vector("station.surface.center_xy_m",
                                       surface.center_xy_m, 2, units="m")
            validation.finite_real("station.surface.gap_m", surface.gap_m,
                                   above=0.0, at_most=MAX_SURFACE_GAP_M,
                                   units="m")
            validation.real_vector("station.surface.size_m", surface.size_m,
                                   3, above=0.0, units="m")
            validation.boolean("station.surface.legs", surface.legs)
            validation.finite_real("station.surface.stiffness_N_per_m",
                                   surface.stiffness_N_per_m, above=0.0,
                                   at_most=MAX_STIFFNESS_N_PER_M, units="N/m")
            for name in ("dissipation_s_per_m", "friction_coefficient"):
                validation.finite_real(f"station.surface.{name}",
                                       getattr(surface, name), at_least=0.0)
            validation.choice("station.surface.contact_model",
                              surface.contact_model, SURFACE_CONTACT_MODELS)
            validation.finite_real("station.surface.hydroelastic_modulus_Pa",
                                   surface.hydroelastic_modulus_Pa, above=0.0,
                                   at_most=MAX_HYDROELASTIC_MODULUS_PA,
                                   units="Pa")
            validation.finite_real(
                "station.surface.hydroelastic_resolution_hint_m",
                surface.hydroelastic_resolution_hint_m, above=0.0,
                at_most=0.005, units="m")
            if surface.tip_friction_coefficient is not None:
                validation.finite_real("station.surface.tip_friction_coefficient",
                                       surface.tip_friction_coefficient,
                                       at_least=0.0)
            if surface.tip_point_stiffness_N_per_m is not None:
                validation.finite_real(
                    "station.surface.tip_point_stiffness_N_per_m",
                    surface.tip_point_stiffness_N_per_m, above=0.0,
                    at_most=MAX_STIFFNESS_N_PER_M, units="N/m")


@functools.lru_cache(maxsize=16)
def start_tool_tip(robot, q0):
    """p_WE [m] of `robot`'s (a RobotDescription) nominal tool tip at q0 (a
    tuple of joint angles [rad])."""
    plant, handles = make_control_plant(robot)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, np.asarray(q0, dtype=float))
    return handles.tool_tip_frame.CalcPoseInWorld(context).translation().copy()


def check_tip_above_face(surface, p_WE, robot_name):
    """ValueError naming station.surface unless the point p_WE (the start
    tool tip) is above the placed `surface`'s top face and over it: a
    contact task whose tool starts beside or under its surface cannot reach
    it (a scenario's placement written for another robot, say)."""
    X_SW = surface_pose(surface).inverse()
    p_S = X_SW.multiply(np.asarray(p_WE, dtype=float))
    half = 0.5 * np.asarray(surface.size_m[:2], dtype=float)
    if p_S[2] > 0.0 and np.all(np.abs(p_S[:2]) <= half):
        return
    tip = ", ".join(f"{v:.4f}" for v in p_WE)
    sides = [side for side, off in (("below", p_S[2] <= 0.0), (
        "beside", np.any(np.abs(p_S[:2]) > half))) if off]
    where = " and ".join(sides) + " the face"
    raise ValueError(
        f"station.surface: the {robot_name}'s tool tip at its start pose, "
        f"({tip}) m, is {where} (height_m {surface.height_m!r}, center_xy_m "
        f"{list(surface.center_xy_m)!r}, size_m {list(surface.size_m)!r}, "
        f"the tip {abs(p_S[2]) * 1e3:.1f} mm "
        f"{'above' if p_S[2] > 0 else 'below'} its plane); allowed: a face under "
        "the start tip. Leave height_m and center_xy_m unset (null) to place "
        "it gap_m below the tip: --set station.surface.height_m=null --set "
        "station.surface.center_xy_m=null (drake-osc run --robot does it, "
        "and carries the gains)")


def make_control_plant(robot=PUMA560):
    """The controllers' nominal model: the arm of `robot` (a RobotDescription)
    + sensor + tool, continuous, no payload, no friction, no perturbation.
    Returns (plant, RobotHandles)."""
    plant = MultibodyPlant(0.0)
    handles = add_robot(plant, robot)
    plant.Finalize()
    return plant, handles


SURFACE_RGBA = [0.55, 0.56, 0.62, 0.55]  # translucent: the tool tip shows
TABLE_LEG_RGBA = [0.30, 0.30, 0.33, 1.0]
TABLE_LEG_SIZE_M = 0.04


def _surface_tilt(config: SurfaceConfig):
    """R_WS of the top face: its roll_deg, pitch_deg (the face need not be
    placed)."""
    return RollPitchYaw(np.deg2rad([config.roll_deg, config.pitch_deg, 0.0]))


def surface_normal(config: SurfaceConfig):
    """n_W: the outward normal of the surface's top face (its tilt alone)."""
    return _surface_tilt(config).ToRotationMatrix().matrix()[:, 2]


def surface_pose(config: SurfaceConfig):
    """X_WS: the placed surface's top face (its centre; z its outward
    normal); config a StationConfig.placed_surface()."""
    return RigidTransform(
        _surface_tilt(config),
        [config.center_xy_m[0], config.center_xy_m[1], config.height_m])


def surface_slab(config: SurfaceConfig):
    """(X_WB, Box): the slab, its top face at surface_pose(config)."""
    length, width, thickness = (float(v) for v in config.size_m)
    X_WB = surface_pose(config).multiply(
        RigidTransform([0.0, 0.0, -thickness / 2]))
    return X_WB, Box(length, width, thickness)


def add_surface(plant, config: SurfaceConfig, *, collision=True,
                rgba=SURFACE_RGBA):
    """Registers the slab on the world body: its collision geometry (the
    surface's contact material; `collision`) and its visual, with table legs
    if config.legs. Returns X_WS (surface_pose)."""
    X_WB, box = surface_slab(config)
    if collision:
        props = ProximityProperties()
        AddContactMaterial(
            dissipation=config.dissipation_s_per_m,
            point_stiffness=config.stiffness_N_per_m,
            friction=CoulombFriction(config.friction_coefficient,
                                     config.friction_coefficient),
            properties=props)
        if config.contact_model == "hydroelastic":
            # A rigid half space at the top face: Drake intersects a compliant
            # mesh with it on a fast path (only the tip's tetrahedra that
            # cross the plane), ~100× faster than against the rigid box's
            # mesh; the tip never reaches the slab's edges.
            AddRigidHydroelasticProperties(properties=props)
            plant.RegisterCollisionGeometry(plant.world_body(),
                                            surface_pose(config), HalfSpace(),
                                            "surface", props)
        else:
            plant.RegisterCollisionGeometry(plant.world_body(), X_WB, box,
                                            "surface", props)
    plant.RegisterVisualGeometry(plant.world_body(), X_WB, box, "surface",
                                 rgba)
    if config.legs:
        inset = TABLE_LEG_SIZE_M
        for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
            p_BC = [sx * (box.width() / 2 - inset),
                    sy * (box.depth() / 2 - inset), -box.height() / 2]
            x, y, z = X_WB.multiply(np.array(p_BC, float))
            if z > TABLE_LEG_SIZE_M:  # a leg from the floor to the corner
                plant.RegisterVisualGeometry(
                    plant.world_body(), RigidTransform([x, y, z / 2]),
                    Box(TABLE_LEG_SIZE_M, TABLE_LEG_SIZE_M, z),
                    f"surface_leg{i}", TABLE_LEG_RGBA)
    return surface_pose(config)


def _replace_tip_properties(plant, scene_graph, tool_body, config, **material):
    """Replaces the proximity properties of `tool_body`'s collision geometry
    (the tip sphere) by a contact material of Hunt–Crossley dissipation
    config.dissipation_s_per_m and Coulomb friction config.tip_mu() plus
    `material` (AddContactMaterial's other arguments); returns them per
    geometry id for further properties. Call before plant.Finalize()."""
    mu = config.tip_mu()
    replaced = {}
    for geometry_id in plant.GetCollisionGeometriesForBody(tool_body):
        props = ProximityProperties()
        AddContactMaterial(
            dissipation=config.dissipation_s_per_m,
            friction=CoulombFriction(mu, mu),
            properties=props, **material)
        replaced[geometry_id] = props
    return replaced


def _assign(plant, scene_graph, replaced):
    for geometry_id, props in replaced.items():
        scene_graph.AssignRole(plant.get_source_id(), geometry_id, props,
                               RoleAssign.kReplace)


def set_tip_point_material(plant, scene_graph, tool_body,
                           config: SurfaceConfig):
    """Gives `tool_body`'s collision geometry (the tip sphere) the point
    stiffness config.tip_point_stiffness_N_per_m (None: Drake's default),
    the dissipation config.dissipation_s_per_m and the Coulomb coefficient
    config.tip_mu(). Call before plant.Finalize()."""
    stiffness = config.tip_point_stiffness_N_per_m
    material = {} if stiffness is None else {"point_stiffness": stiffness}
    _assign(plant, scene_graph, _replace_tip_properties(
        plant, scene_graph, tool_body, config, **material))


def make_tip_hydroelastic(plant, scene_graph, tool_body,
                          config: SurfaceConfig):
    """Replaces the proximity properties of `tool_body`'s collision geometry
    (the tip sphere) by a compliant hydroelastic representation of modulus
    config.hydroelastic_modulus_Pa at config.hydroelastic_resolution_hint_m,
    with Hunt–Crossley dissipation config.dissipation_s_per_m and the Coulomb
    coefficient config.tip_mu().
    Call before plant.Finalize()."""
    replaced = _replace_tip_properties(plant, scene_graph, tool_body, config)
    for props in replaced.values():
        AddCompliantHydroelasticProperties(
            resolution_hint=config.hydroelastic_resolution_hint_m,
            hydroelastic_modulus=config.hydroelastic_modulus_Pa,
            properties=props)
    _assign(plant, scene_graph, replaced)


def _check_axial_spring_step(plant, handles, compliance, h):
    """ValueError unless the explicit axial spring is stable at step h:
    h < 2 √(m/k), m the mass beyond the sensor."""
    mass, _ = handles.mass_beyond_sensor(plant.CreateDefaultContext())
    limit = 2.0 * np.sqrt(mass / compliance.stiffness_N_per_m)
    if not h < limit:
        raise ValueError(
            f"station.force_sensor.axial_stiffness_N_per_m = "
            f"{compliance.stiffness_N_per_m:g}: with {mass:g} kg beyond the "
            f"sensor the explicit spring needs a plant step below "
            f"2 sqrt(m/k) = {limit:.4g} s; station.plant_time_step_s is {h:g} "
            "s: allowed a smaller step or a softer sensor")


@dc.dataclass
class Station:
    """The built station (make_station): `diagram`, the truth, plus the handles
    tests and metrics need, and the StationConfig it was built from.

    The diagram's ports (units SI; the controller may read only the first two):

    | port | direction | size | meaning |
    |---|---|---|---|
    | q_measured | output | 6 | encoder joint angles [rad]: quantized to encoders.counts_per_degree, with encoders.noise_std_counts of noise redrawn each control period |
    | F_S | output | 6 | the wrist F/T sensor's [f; m] [N, N m] in its frame S: the force the tool exerts on the sensor, tool inertia included, tared at the start pose (force_sensor.tare) |
    | actuation | input | 6 | joint torque command [N m], held for command_delay_s and saturated at torque_limit_Nm |
    | cheat.state | output | 12 | the true link [q; v] [rad, rad/s] |
    | cheat.friction_torque | output | 6 | the true joint friction torque [N m] |
    | cheat.f_contact_W | output | 3 | the true contact force on the tool [N] in W |
    | cheat.actuation_applied | output | 6 | the torque the drives applied, after saturation [N m] |
    | contact_results | output | abstract | the plant's ContactResults |
    | query_object | output | abstract | the scene graph's QueryObject (visualizers) |

    The "cheat." ports are the simulation's truth, for metrics and plots, never
    for a controller."""
    diagram: object
    plant: object
    handles: object
    friction: object
    encoders: object
    ft_sensor: object
    friction_parameters: FrictionParameters
    X_W_surface: object
    config: StationConfig


def make_station(config: StationConfig, *, builder=None) -> Station:
    """Builds the truth station as a Diagram (added to `builder` if given),
    after config.validate()."""
    config.validate()
    return build_station(config, builder=builder)


def build_station(config: StationConfig, *, builder=None) -> Station:
    """make_station for a config validated already (build_closed_loop's,
    whose Scenario.validate() checked it): the same station, one check less."""
    h = config.plant_time_step_s
    station_builder = DiagramBuilder()
    plant_config = MultibodyPlantConfig(
        time_step=h,
        contact_model=PLANT_CONTACT_MODELS[config.surface.contact_model],
        discrete_contact_approximation=config.discrete_contact_approximation,
        # The plant steps in a discrete update, so a controller updating at t_k
        # reads q(t_k), the state before that step (tests/test_controllers.py).
        use_sampled_output_ports=False)
    plant, scene_graph = AddMultibodyPlant(plant_config, station_builder)
    plant.set_name("truth_plant")
    robot = config.robot_description()
    mass_scale, com_scale, inertia_scale = config.uncertainty.scales()
    drive_config = config.joint_drives
    sdf_text = (None if config.uncertainty.is_nominal()
                and not drive_config.any_compliant()
                else robot.perturbed_model_sdf(
                    mass_scale, com_scale, inertia_scale,
                    compliant_joints=drive_config.compliant_joints()))
    compliance = config.force_sensor.axial_compliance()
    handles = add_robot(plant, robot, model_sdf_text=sdf_text,
                        payload_mass=config.payload.mass_kg,
                        payload_p_TC=config.payload.p_TC_m,
                        ft_compliance=compliance)
    X_W_surface = (add_surface(plant, config.placed_surface())
                   if config.surface.enabled else None)
    if config.surface.enabled and config.surface.contact_model == "hydroelastic":
        make_tip_hydroelastic(plant, scene_graph, handles.tool_body,
                              config.surface)
    elif config.surface.enabled and not config.surface.tip_is_sdf_default():
        set_tip_point_material(plant, scene_graph, handles.tool_body,
                               config.surface)
    # Drake's discrete solver clamps actuation at the actuators' effort limits
    # (from the SDF); make them the configured limits, so the Saturation below
    # (whose output is the cheat.actuation_applied port) is the one that acts.
    limit = config.torque_limits()
    for index, effort in zip(plant.GetJointActuatorIndices(), limit):
        plant.get_mutable_joint_actuator(index).set_effort_limit(effort)
    plant.Finalize()
    if compliance is not None:
        _check_axial_spring_step(plant, handles, compliance, h)
    q0 = config.initial_q()
    links, drives = drive_joints(plant, handles.arm, robot.joint_names)
    for joint, angle in zip(links, q0):
        joint.set_default_angle(angle)
    if drive_config.any_compliant():
        context = plant.CreateDefaultContext()
        set_static_equilibrium(plant, context, links, drives, drive_config)
        check_step(plant, context, links, drives, drive_config, h)
        for drive in drives:
            drive.set_default_angle(drive.get_angle(context))
    # the arm alone, or with the sensor's and the drives' degrees of freedom
    arm_only = plant.num_velocities() == robot.num_joints()
    if arm_only:
        link_state = drive_state = plant.get_state_output_port()
    else:  # [q; v] of the links (truth) and of the drives (sensed, driven)
        link_state, drive_state = (
            station_builder.AddNamedSystem(name, MatrixGain(
                joint_state_selector(plant, joints))).get_output_port()
            for name, joints in (("link_state", links),
                                 ("drive_state", drives)))
        for name in ("link_state", "drive_state"):
            station_builder.Connect(plant.get_state_output_port(),
                                    station_builder.GetSubsystemByName(
                                        name).get_input_port())

    # Actuation: (hold) → saturation → plant.
    saturation = station_builder.AddNamedSystem(
        "torque_saturation", Saturation(-limit, limit))
    station_builder.Connect(saturation.get_output_port(),
                            plant.get_actuation_input_port())
    delay_steps = config.delay_steps()
    if delay_steps > 1:
        hold = station_builder.AddNamedSystem(
            "command_hold", CommandLatch(robot.num_joints(),
                                         period=config.control_period_s,
                                         offset=(delay_steps - 1) * h))
        station_builder.Connect(hold.get_output_port_y(),
                                saturation.get_input_port())
        station_builder.ExportInput(hold.get_input_port_u(), "actuation")
    else:
        station_builder.ExportInput(saturation.get_input_port(), "actuation")

    friction_parameters = config.friction.resolve(robot)
    reflected = np.array([
        plant.get_joint_actuator(index).default_reflected_inertia()
        for index in plant.GetJointActuatorIndices()])
    friction = station_builder.AddNamedSystem(
        "joint_friction", JointFriction(
            friction_parameters, time_step=h, reflected_inertia=reflected,
            bristle_frequency_hz=config.friction.bristle_frequency_hz))
    station_builder.Connect(drive_state, friction.get_input_port_state())
    if arm_only:
        station_builder.Connect(friction.get_output_port_generalized_force(),
                                plant.get_applied_generalized_force_input_port())
    else:  # friction on the drives' entries, plus the drives' springs
        to_plant = station_builder.AddNamedSystem(
            "friction_to_plant", MatrixGain(joint_velocity_selector(
                plant, drives)))
        station_builder.Connect(friction.get_output_port_generalized_force(),
                                to_plant.get_input_port())
        generalized_force = to_plant.get_output_port()
        if drive_config.any_compliant():
            springs = station_builder.AddNamedSystem(
                "joint_drive_springs", MatrixGain(elastic_torque_gain(
                    plant, links, drives, drive_config)))
            station_builder.Connect(plant.get_state_output_port(),
                                    springs.get_input_port())
            total = station_builder.AddNamedSystem(
                "applied_generalized_force", Adder(2, plant.num_velocities()))
            station_builder.Connect(generalized_force, total.get_input_port(0))
            station_builder.Connect(springs.get_output_port(),
                                    total.get_input_port(1))
            generalized_force = total.get_output_port()
        station_builder.Connect(generalized_force,
                                plant.get_applied_generalized_force_input_port())

    encoders = station_builder.AddNamedSystem(
        "encoders", Encoders(config.encoder_counts_per_degree(),
                             noise_std_counts=config.encoders.noise_std_counts,
                             seed=config.encoders.seed,
                             noise_period=config.control_period_s))
    station_builder.Connect(drive_state, encoders.get_input_port_state())

    tare = None
    if config.force_sensor.tare:
        context = plant.CreateDefaultContext()
        tare = static_tool_wrench(plant, context, handles)
    ft = config.force_sensor
    ft_sensor = station_builder.AddNamedSystem(
        "ft_sensor", ForceTorqueSensor(
            joint_index=handles.ft_measurement_joint.index(), time_step=h,
            tare_wrench=tare, noise_std_force=ft.noise_std_force_N,
            noise_std_torque=ft.noise_std_torque_Nm, cutoff_hz=ft.cutoff_hz,
            seed=ft.seed))
    station_builder.Connect(plant.get_reaction_forces_output_port(),
                            ft_sensor.get_input_port_reaction_forces())
    contact_force = station_builder.AddNamedSystem(
        "tool_contact_force", ToolContactForce(
            handles.tool_body.index(),
            tool_geometry_ids=plant.GetCollisionGeometriesForBody(
                handles.tool_body)))
    station_builder.Connect(plant.get_contact_results_output_port(),
                            contact_force.get_input_port_contact_results())

    station_builder.ExportOutput(encoders.get_output_port_q_measured(),
                                 "q_measured")
    station_builder.ExportOutput(ft_sensor.get_output_port_F_S(), "F_S")
    station_builder.ExportOutput(link_state, "cheat.state")
    station_builder.ExportOutput(friction.get_output_port_friction_torque(),
                                 "cheat.friction_torque")
    station_builder.ExportOutput(contact_force.get_output_port_f_contact_W(),
                                 "cheat.f_contact_W")
    station_builder.ExportOutput(saturation.get_output_port(),
                                 "cheat.actuation_applied")
    station_builder.ExportOutput(plant.get_contact_results_output_port(),
                                 "contact_results")
    station_builder.ExportOutput(scene_graph.get_query_output_port(),
                                 "query_object")
    diagram = station_builder.Build()
    diagram.set_name("station")
    if builder is not None:
        builder.AddSystem(diagram)
    return Station(diagram, plant, handles, friction, encoders, ft_sensor,
                   friction_parameters, X_W_surface, config)
