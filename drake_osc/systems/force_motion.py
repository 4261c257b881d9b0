"""The parallel force/motion controller of chapter 8 (observed velocity, damping
control on impact, sigmoid return).

Math in functions (parallel_force_motion_law, force_integral_step,
approach_offset_step, sensor_wrench_at_tool), wiring in the LeafSystem
ParallelForceMotionController. The motion part is the chapter 4 robust
observer-controller law, controllers.observer_based_control_law, reused as is.
Equation numbers are those of Xia (2007). SI units (m, rad, s, N, N m).

Sign convention (drake_osc.station.sensors, thesis (2.16)): f_sensor is the wrench the
environment exerts on the tool (the tared F/T reading F_S), f_contact = −f_sensor
the wrench the robot exerts on the environment. Pressing down on the table gives
f_contact_z < 0: the task's f_d = [0, 0, −10] N presses with 10 N.

The sensor feed-forward, derived. With contact the arm's operational-space
dynamics are (2.17)

    Λ ẍ + μ + p = f − f_contact = f + f_sensor,

so a command f = Ω f*_motion + Λ̂ Ω̄ f*_force + f_ff gives, along the
force-controlled axes (Ω̄ projects on them, Ω̄ f*_motion's share aside),

    Λ ẍ = Λ̂ Ω̄ f*_force + (f_ff + Ω̄ f_sensor) + ...

The contact force is cancelled, and the force axis obeys the designed
Λ ẍ = Λ̂ Ω̄ f*_force, only for f_ff = −Ω̄ f_sensor = +Ω̄ f_contact: Khatib's
(2.14)/(2.20), "cancel_contact", the default. Ch. 8 prints (8.3), (8.48) with
+Ω̄ f_sensor, but writes its task with the reading of the force ON the
environment (f_d = −10 N presses, the force was "maintained around −8.6 N", a
rebound is "a positive sensor reading"), and with that reading (8.4) is
negative feedback for positive gains: ch. 8's f_sensor is our f_contact and
(8.3) is (2.20). Read with the code's f_sensor, +Ω̄ f_sensor doubles the
contact force instead ("double_contact", kept only to show that it fails: the
force loop's spectral radius exceeds 1 for every K_pf ≥ 0,
drake_osc.analysis.force_loop).

The observer's force, derived. The observer (8.10)–(8.11) integrates a model
Λ̂ d/dt x̂̇ = F_obs − μ̂ − p̂ + ..., which must be driven by the force that
accelerates the arm, f + f_sensor (the command and the measured contact
wrench): "total", the default. The literal (8.11) drives it with f*_motion
alone ("motion_only"): in contact the surface blocks the tool while the
frozen approach reference stays below it, so that model has no equilibrium:
its velocity is biased and x̃ grows without bound (measured: x̃_z 53 mm after
6.6 s).
"""

import dataclasses as dc
import functools
import math
from typing import NamedTuple

import numpy as np
from pydrake.math import RigidTransform

from drake_osc.common import validation
from drake_osc.kernels import force_motion as kernels
from drake_osc.systems.impact import APPROACH, MODE_NAMES
from drake_osc.systems.observer_controller import observer_based_control_law
from drake_osc.systems.task_space_controller import TaskSpaceController
from drake_osc.math.task_specification import check_sigmas
from drake_osc.math.trajectories import OperationalReference

GRAVITY_COMPENSATIONS = ("full", "selected")
# The sign s of the feed-forward s Ω̄ f_sensor (the module docstring derives it).
SENSOR_FEEDFORWARD_SIGNS = {"cancel_contact": -1.0, "none": 0.0,
                            "double_contact": 1.0}
SENSOR_FEEDFORWARDS = tuple(SENSOR_FEEDFORWARD_SIGNS)
OBSERVER_FORCES = ("total", "motion_only")


@dc.dataclass(frozen=True, eq=False)
class ForceMotionParameters:
    """The constants of the parallel force/motion law (6-vectors are diagonal
    gains [x y z φx φy φz]; force-law vectors are in the tool frame T).

    k_s, k_nd, k_i: the observer-controller's gains (8.12)–(8.15) [1/s].
    sigma_F, sigma_M: σ of Σ_F, Σ_M (8.7)–(8.8), in [0, 1] (1 = motion control).
    force_k_p, force_k_i: K_pf [1/kg], K_if [1/(kg s)] of (8.4): f*_force is an
      acceleration, Λ̂ turns it into a force.
    force_integral_limit_Ns: anti-windup bound on each component of ∫e_force dt.
    damping_gain_per_s: K_d of (8.47) [1/s].
    approach_speed_m_per_s, approach_max_travel_m: the approach (mode 0): the
      motion reference descends along f_d's direction at this speed, at most
      this far.
    approach_acceleration_m_per_s2: the approach starts from rest and reaches
      its speed at this constant acceleration (approach_speed): a velocity
      step instead makes the motion law accelerate the tool so hard that
      the F/T sensor reads its inertia above the impact threshold (measured:
      at 100 mm/s the switch saw an impact at t = 3 ms, in the air). 2 m/s²:
      the 0.5 kg tool then reads ≈ 1 N, a fifth of the 5 N threshold.
    gravity_compensation: "full": p̂ is compensated once, outside Ω; "selected":
      the literal Ω f*_motion of (8.2), which also scales p̂ (inside f*_motion)
      by σ.
    sensor_feedforward: "cancel_contact": −Ω̄ f_sensor = +Ω̄ f_contact, (2.20)
      and ch. 8's (8.3) read with its own sign of the reading (the module
      docstring); "none"; "double_contact": +Ω̄ f_sensor with f_sensor the
      force on the tool, which doubles the contact force (unstable).
    observer_force: "total": the observer is driven by the total command
      minus the measured contact wrench, f − f_contact = f + f_sensor (the
      force that really accelerates the arm); "motion_only": by f*_motion
      alone, the literal (8.11), which has no equilibrium in contact.
    """
    k_s: np.ndarray
    k_nd: np.ndarray
    k_i: np.ndarray
    sigma_F: np.ndarray
    sigma_M: np.ndarray
    force_k_p: np.ndarray
    force_k_i: np.ndarray
    force_integral_limit_Ns: float
    damping_gain_per_s: float
    approach_speed_m_per_s: float
    approach_acceleration_m_per_s2: float
    approach_max_travel_m: float
    gravity_compensation: str = "full"
    sensor_feedforward: str = "cancel_contact"
    observer_force: str = "total"

    @classmethod
    def make(cls, *, k_s, k_nd, k_i, sigma_F, sigma_M,
             force_k_p, force_k_i, force_integral_limit_Ns, damping_gain_per_s,
             approach_speed_m_per_s, approach_acceleration_m_per_s2,
             approach_max_travel_m, gravity_compensation, sensor_feedforward,
             observer_force, owner="ParallelForceMotionController"):
        """Validated parameters; ValueError naming the field ("{owner}.{name}")
        otherwise. No defaults here: the one place they are given is the
        YAML-facing config (run.force_motion.ForceMotionController, whose
        law_values() are these arguments)."""
        def gains(name, value):
            return validation.task_gains(f"{owner}.{name}", value)

        def nonnegative(name, value):
            return validation.finite_real(f"{owner}.{name}", value, at_least=0.0)

        sigma_F, sigma_M = check_sigmas(sigma_F, sigma_M, prefix=owner)
        return cls(
            k_s=gains("k_s", k_s), k_nd=gains("k_nd", k_nd),
            k_i=gains("k_i", k_i),
            sigma_F=sigma_F, sigma_M=sigma_M,
            force_k_p=validation.real_vector(
                f"{owner}.force_k_p", force_k_p, 6, at_least=0.0, units="1/kg"),
            force_k_i=validation.real_vector(
                f"{owner}.force_k_i", force_k_i, 6, at_least=0.0,
                units="1/(kg s)"),
            force_integral_limit_Ns=nonnegative("force_integral_limit_Ns",
                                                force_integral_limit_Ns),
            damping_gain_per_s=nonnegative("damping_gain_per_s",
                                           damping_gain_per_s),
            approach_speed_m_per_s=nonnegative("approach_speed_m_per_s",
                                               approach_speed_m_per_s),
            approach_acceleration_m_per_s2=validation.finite_real(
                f"{owner}.approach_acceleration_m_per_s2",
                approach_acceleration_m_per_s2, above=0.0, units="m/s²"),
            approach_max_travel_m=nonnegative("approach_max_travel_m",
                                              approach_max_travel_m),
            gravity_compensation=validation.choice(
                f"{owner}.gravity_compensation", gravity_compensation,
                GRAVITY_COMPENSATIONS),
            sensor_feedforward=validation.choice(
                f"{owner}.sensor_feedforward", sensor_feedforward,
                SENSOR_FEEDFORWARDS),
            observer_force=validation.choice(
                f"{owner}.observer_force", observer_force, OBSERVER_FORCES))

    @functools.cached_property
    def kernel_constants(self):
        """The law's constants as kernels.force_motion.force_motion_force
        takes them: (σ_F, σ_M, K_pf, K_if, K_d, full gravity, the
        feed-forward's sign, the observer's total force)."""
        return (self.sigma_F, self.sigma_M, self.force_k_p, self.force_k_i,
                float(self.damping_gain_per_s),
                self.gravity_compensation == "full",
                SENSOR_FEEDFORWARD_SIGNS[self.sensor_feedforward],
                self.observer_force == "total")

    @functools.cached_property
    def approach_constants(self):
        """(v, a, maximum travel) of the approach as kernels.force_motion's
        approach kernels take them."""
        return (float(self.approach_speed_m_per_s),
                float(self.approach_acceleration_m_per_s2),
                float(self.approach_max_travel_m))

    @functools.cached_property
    def latch_constants(self):
        """(force_axes(), ∫e_force's limit, v, a, maximum travel) as
        kernels.force_motion.force_motion_latch takes them."""
        return (self.force_axes(), float(self.force_integral_limit_Ns),
                *self.approach_constants)

    def force_axes(self):
        """1 on the axes of T with a force-control share (σ < 1), else 0."""
        return np.concatenate([self.sigma_F < 1.0, self.sigma_M < 1.0]).astype(
            float)


def approach_direction_W(F_d_W):
    """n = f_d / |f_d| of the desired wrench's force: the approach moves the
    tool toward the surface it is to press on (zero if f_d = 0)."""
    return kernels.approach_direction(np.asarray(F_d_W, dtype=float))


class ForceMotionCommand(NamedTuple):
    """One tick of parallel_force_motion_law; wrenches [force; moment]."""
    F: np.ndarray               # f = f_motion + f_force (W, at E) [N, N m]
    Gamma: np.ndarray           # Γ = Jᵀ f [N m]
    e: np.ndarray               # x_d − x against the reference used [m, rad]
    F_motion_star: np.ndarray   # f*_motion (8.12) (W)
    F_observer: np.ndarray      # what the observer integrates with (W)
    e_force_T: np.ndarray       # f_d − f_contact in T (8.5)
    f_contact_W: np.ndarray     # −f_sensor, at E, in W
    f_sensor_T: np.ndarray      # the environment's wrench on the tool, at E, in T
    e_force_W: np.ndarray       # f_d − f_contact in W
    approach_offset: float      # the approach offset d used [m]
    approach_time: float        # t_a used: time since the approach started [s]


def sensor_wrench_at_tool(F_S, R_WT, X_TS):
    """(f_sensor_T, f_sensor_W): the F/T reading F_S (in S, moment about S's
    origin) as the wrench at the operational point E = origin of T, in T and W.

        f_T = R_TS f_S,  τ_T = R_TS τ_S − p_SE × f_T,  p_SE = −p_TS (in T)

    (kernels.force_motion.sensor_wrench_at_tool, given X_TS.)"""
    return kernels.sensor_wrench_at_tool(
        np.asarray(F_S, dtype=float), X_TS.rotation().matrix(),
        X_TS.translation(), np.asarray(R_WT, dtype=float))


def approach_speed(params, mode, approach_offset, approach_time):
    """(ḋ, d̈) of the approach offset: ḋ = min(v, a t_a), d̈ = a while it
    ramps, t_a the time since the approach started (v, a:
    approach_speed_m_per_s, approach_acceleration_m_per_s2); (0, 0) out of
    the approach or beyond approach_max_travel_m (kernels.force_motion)."""
    return kernels.approach_speed(int(mode), float(approach_offset),
                                  float(approach_time),
                                  *params.approach_constants)


def approach_reference(reference, params, mode, approach_offset, F_d_W,
                       approach_time=math.inf):
    """x_d shifted along n = approach_direction_W(F_d_W) by the approach offset
    d: p_d + d n, ẋ_d + ḋ n, ẍ_d + d̈ n, with (ḋ, d̈) = approach_speed (the
    ramp from rest at t_a = approach_time, then the approach speed; 0 out of
    the approach and beyond its maximum travel)."""
    speed, acceleration = approach_speed(params, mode, approach_offset,
                                         approach_time)
    p, R, xdot, xddot = reference
    p, xdot, xddot = kernels.approach_shift(
        np.asarray(p, dtype=float), np.asarray(xdot, dtype=float),
        np.asarray(xddot, dtype=float), np.asarray(F_d_W, dtype=float),
        float(approach_offset), float(speed), float(acceleration))
    return OperationalReference(p, R, xdot, xddot)


def approach_restart_offset(p_WE, reference, F_d_W):
    """d = n · (p_WE − p_d): the approach offset that puts the approach
    reference where the tool is along n = approach_direction_W(F_d_W). A
    lost contact restarts the guarded move from there (at the approach speed)
    instead of from the reference frozen at the last impact, which lies below
    the surface and would drive the tool back into it at full motion-control
    stiffness."""
    n = approach_direction_W(F_d_W)
    return float(n @ (np.asarray(p_WE) - np.asarray(reference[0])))


def parallel_force_motion_law(state, reference, xdot_hat, x_tilde, f_hat, F_S,
                              mode, blend, force_integral_T, approach_offset,
                              params, X_TS, F_d_W, approach_time=math.inf):
    """The chapter 8 command at one tick, a ForceMotionCommand.

    T is the operational frame E (R_WT = state.R_WE); Ω, Ω̄ of (8.6), (8.9).
    x_d is `reference` moved by the approach offset (approach_reference).
    F_d_W = [f_d; τ_d]: the desired wrench of the robot on the environment,
    in W (the thesis' f_d, with τ_d = 0).

        f*_motion = (k_s + k_nd)η_p + w_e − k_i x̃                     (8.12)
        f_motion  = Ω f*_motion                  ("selected": (8.2) literally)
                  = Ω (f*_motion − p̂) + p̂       ("full": p̂ once, see below)
        f_sensor  = F_S at E, in T;  f_contact = −f_sensor             (2.16)
        e_force   = f_d − f_contact  (in T, f_d = R_TW F_d_W)          (8.5)
      mode 2, force/motion control:
        f*_force  = f_sigmoid (K_pf e_force + K_if ∫e_force dt)  (8.4), (8.49)
        f_force   = Λ̂ Ω̄ f*_force + s Ω̄ f_sensor    (8.3)/(8.48), (2.20)
                    s = −1 ("cancel_contact"), 0 ("none"), +1 ("double_contact")
      mode 1, damping control (8.46)–(8.47), along the force-controlled axes:
        f_force   = Λ̂ Ω̄ f*_damp,   f*_damp = −K_d x̂̇_T
        f = f_motion + f_force,   Γ = Jᵀ f                             (8.1)
      mode 0, approach (free motion): the chapter 4 law on every axis, toward
        x_d moving at ḋ along n:  f = f*_motion,  Γ = Jᵀ f

    The observer's force: f − f_contact = f + f_sensor ("total") or f*_motion
    ("motion_only", the literal (8.11)). f_sigmoid = `blend` (the
    ImpactDampingSwitch's output).

    Why "full" is the default: f*_motion contains p̂ (8.15), so (8.2) read
    literally compensates only σ_FZ = 10 % of the arm's weight along the tool's
    Z (p̂_z = 62 N at the start pose) and leaves 55 N to the force integral;
    the thesis says the gravity terms "only need to be compensated once", and
    its damping law (8.46) adds p̂ in full. With "selected" the uncompensated
    weight presses the tool onto the surface during damping control, so the
    contact force never falls below the switch's settle force (seen in the
    simulation: the mode stays in damping).
    """
    if mode not in MODE_NAMES:
        raise ValueError(f"parallel_force_motion_law: mode = {mode!r}: allowed "
                         f"{sorted(MODE_NAMES)}")
    ref = approach_reference(reference, params, mode, approach_offset, F_d_W,
                             approach_time)
    F_m, _, e = observer_based_control_law(
        state, ref, xdot_hat, x_tilde, f_hat, params.k_s, params.k_nd,
        params.k_i)
    F, Gamma, F_observer, e_force_T, f_sensor_T, f_sensor_W = (
        kernels.force_motion_force(
            F_m, state.p, state.Lambda, state.J, state.R_WE, xdot_hat,
            np.asarray(F_S, dtype=float), X_TS.rotation().matrix(),
            X_TS.translation(), np.asarray(F_d_W, dtype=float), mode, blend,
            np.asarray(force_integral_T, dtype=float),
            *params.kernel_constants))
    return ForceMotionCommand(
        F=F, Gamma=Gamma, e=e, F_motion_star=F_m, F_observer=F_observer,
        e_force_T=e_force_T, f_contact_W=-f_sensor_W, f_sensor_T=f_sensor_T,
        e_force_W=F_d_W + f_sensor_W, approach_offset=approach_offset,
        approach_time=approach_time)


def force_integral_step(integral_T, e_force_T, mode, params, time_step):
    """∫e_force dt at t_k + T (8.4), with anti-windup.

    Integrates only in force/motion control (mode 2) and only on the axes with a
    force-control share (σ < 1); elsewhere it is reset to zero, so every return
    from damping starts the PI from zero, as the sigmoid (8.49) does. Each
    component is clamped to ±force_integral_limit_Ns (the integral term's force
    is Λ̂ Ω̄ K_if ∫e, e.g. 14 kg · 0.9 · 2 /(kg s) · 2 N s = 50 N along the
    PUMA's Z at the start pose). kernels.force_motion.force_integral_step.
    """
    force_axes, limit = params.latch_constants[:2]
    return kernels.force_integral_step(
        np.asarray(integral_T, dtype=float), np.asarray(e_force_T, dtype=float),
        int(mode), force_axes, limit, float(time_step))


def approach_offset_step(offset, mode, params, time_step,
                         approach_time=math.inf):
    """d at t_k + T: d + T ḋ(t_a) while approaching (approach_speed), capped
    at approach_max_travel_m; held in contact (damping, force/motion
    control). (A return to the approach restarts d at
    approach_restart_offset and t_a at 0.) kernels.force_motion."""
    return kernels.approach_offset_step(
        float(offset), int(mode), float(approach_time),
        *params.approach_constants, float(time_step))


def approach_of_tick(params, mode, previous_mode, approach_offset,
                     approach_time, p_WE, reference, F_d_W):
    """(d, t_a) of the tick: the stored approach offset and time, except on
    a return to the approach (mode APPROACH after another mode), which
    restarts from the tool: d = approach_restart_offset (at most
    approach_max_travel_m), t_a = 0."""
    if mode == APPROACH and previous_mode != APPROACH:
        return (min(approach_restart_offset(p_WE, reference, F_d_W),
                    params.approach_max_travel_m), 0.0)
    return approach_offset, approach_time


def force_motion_latch_step(params, command, force_integral_T, mode,
                            time_step):
    """(∫e_force dt, d, t_a) at t_k + T from the tick's ForceMotionCommand
    in `mode`: force_integral_step, approach_offset_step, and t_a + T while
    approaching (0 otherwise), in one kernel call
    (kernels.force_motion.force_motion_latch)."""
    return kernels.force_motion_latch(
        np.asarray(force_integral_T, dtype=float), command.e_force_T, int(mode),
        float(command.approach_offset), float(command.approach_time),
        *params.latch_constants, float(time_step))


def check_force_motion_arguments(owner, parameters, X_TS):
    """ValueError unless `parameters` are ForceMotionParameters and X_TS a
    RigidTransform."""
    if not isinstance(parameters, ForceMotionParameters):
        raise ValueError(f"{owner}: parameters must be ForceMotionParameters "
                         "(ForceMotionParameters.make(...)), got "
                         f"{type(parameters).__name__}")
    if not isinstance(X_TS, RigidTransform):
        raise ValueError(f"{owner}: X_TS must be a RigidTransform (the F/T "
                         "frame in the tool frame: "
                         "sensor_pose_in_tool_frame(handles))")


def check_approach_ramp(owner, parameters, time_step):
    """ValueError unless the approach's ramp to its speed lasts at least one
    tick of `time_step` (a shorter one is a velocity step)."""
    ramp_limit = parameters.approach_speed_m_per_s / time_step
    if 0.0 < ramp_limit < parameters.approach_acceleration_m_per_s2:
        raise ValueError(
            f"{owner}.approach_acceleration_m_per_s2 = "
            f"{parameters.approach_acceleration_m_per_s2}: allowed at most "
            f"approach_speed_m_per_s / time_step = {ramp_limit:g} m/s² "
            "(the ramp to the approach speed lasts at least one tick; "
            "that value is a velocity step)")


def sensor_pose_in_tool_frame(handles):
    """X_TS: the pose of the F/T measuring frame S (the tool body's frame) in the
    tool frame T = the operational frame E (the tool tip) of the control plant."""
    tip = handles.tool_tip_frame
    if tip.body().index() != handles.tool_body.index():
        raise ValueError("the tool tip frame must be attached to the tool body")
    return tip.GetFixedPoseInBodyFrame().inverse()


class ParallelForceMotionController(TaskSpaceController):
    """Parallel force/motion control with observed velocity (Sec. 8.2, 8.4).

    The thesis' command (8.1)–(8.3), (8.12), for the task of Sec. 8.4 (force
    control along Z, σ of (8.43)–(8.44)):

        Γ = Jᵀ [Ω f*_motion + Λ̂(x) Ω̄ f*_force + Ω̄ f_contact]   (8.1)–(8.3)
        (ch. 8's f_sensor is the force on the environment, our f_contact =
        −f_sensor: the module docstring derives the cancelling sign)
        Ω  = blockdiag(R_WT Σ_F R_TW, R_WT Σ_M R_TW),  Ω̄ = blockdiag(R_WT Σ̄_F,
             R_WT Σ̄_M),  Σ_F = diag(1, 1, 0.1), Σ_M = I: Σ̄_F = diag(0, 0, 0.9)
        f*_motion = (k_s + k_nd)η_p + w_e − k_i x̃                     (8.12)
        f*_force = K_pf e_force + K_if ∫e_force dt,  e_force = f_d − f_contact
        f_contact = −f_sensor = −(F_S at the tool tip),  f_d = [0, 0, −10] N

    With the tool pointing down (R_WT = diag(−1, 1, −1)) Ω = diag(1, 1, 0.1, 1,
    1, 1) in W, and Ω̄ maps the tool-frame Z (world −Z) force law to world Z
    with weight 0.9. Impact handling (ImpactDampingSwitch's `mode`): 0 approach
    (free motion: the chapter 4 law on every axis, toward a reference that
    descends along f_d at approach_speed_m_per_s), 1 damping control
    (8.46)–(8.47) along the force-controlled axes, motion control on the
    others, 2 force/motion control with f*_force multiplied by the switch's
    sigmoid `blend` (8.49). Sign convention: the module docstring's (f_contact =
    −f_sensor, pressing down is f_contact_z < 0). parallel_force_motion_law
    writes out every mode and the places where the thesis is ambiguous
    (gravity_compensation, sensor_feedforward, observer_force).
    With σ = 1 on every axis (Ω = I, Ω̄ = 0) it is the chapter 4 law
    observer_based_control_law exactly.

    .. pydrake_system::
        name: ParallelForceMotionController
        input_ports:
        - TaskSpaceController's inputs (opspace, X_WEd, xdot_d, xddot_d,
          xdot_hat, f_hat (optional))
        - x_tilde
        - F_S
        - mode
        - blend
        - f_d_W
        output_ports:
        - TaskSpaceController's outputs (F_command, actuation, tracking_error)
        - F_observer
        - force_error
        - f_contact

    x_d, ẋ_d, ẍ_d come from the reference ports (a TaskReferenceSource), the
    desired wrench [f_d; τ_d] in W [N, N m] from `f_d_W` (the one place the
    desired force is given: a TrajectorySource of a force profile, or a
    ConstantVectorSource). The approach direction follows the current f_d.

    Outputs: F_command = f and F_observer (f − f_contact, or f*_motion, per
    observer_force) of the current tick; actuation = Γ, tracking_error = e
    (against the approach-shifted reference), force_error = f_d − f_contact and
    f_contact (both in W, at E), latched.

    State: Γ, e, the force error and contact wrench (latched outputs), ∫e_force
    (in T, force_integral_step: integrates in mode 2 only, clamped, reset in
    modes 0 and 1), the approach offset d (approach_offset_step; restarted at
    approach_restart_offset on a return to the approach after a lost contact)
    and the previous tick's mode.

    Timing: as ObserverBasedController (ports, latch and law cache are
    TaskSpaceController's). Updates every `time_step` (1 ms); the
    law is evaluated once per tick in a cache entry (inputs, time, state);
    `F_command` and `F_observer` are its direct feedthrough (the observer's
    update at t_k integrates with the F of the same tick), `actuation` is
    latched state that the station applies after its command delay. No
    algebraic loop: the observer's outputs do not depend on F_observer, and the
    switch's `mode` and `blend` are state (so a mode decided from the F/T sample
    at t_k is used from t_k + T on). An initialization event latches the law at
    t = 0 without advancing ∫e_force or d.
    """

    def __init__(self, *, time_step, parameters, X_TS):
        super().__init__(time_step=time_step, F_command_feedthrough=True)
        owner = "ParallelForceMotionController"
        check_force_motion_arguments(owner, parameters, X_TS)
        check_approach_ramp(owner, parameters, self.time_step())
        self._params = parameters
        self._X_TS = RigidTransform(X_TS)

        self._x_tilde_port = self.DeclareVectorInputPort("x_tilde", 6)
        self._F_S_port = self.DeclareVectorInputPort("F_S", 6)
        self._mode_port = self.DeclareVectorInputPort("mode", 1)
        self._blend_port = self.DeclareVectorInputPort("blend", 1)
        self._F_d_port = self.DeclareVectorInputPort("f_d_W", 6)

        self._force_error_index = self.DeclareDiscreteState(6)
        self._f_contact_index = self.DeclareDiscreteState(6)
        self._integral_index = self.DeclareDiscreteState(6)
        self._offset_index = self.DeclareDiscreteState(1)
        self._previous_mode_index = self.DeclareDiscreteState(
            np.array([float(APPROACH)]))
        # t_a: the time since the approach (re)started [s]
        self._approach_time_index = self.DeclareDiscreteState(1)

        self.DeclareCommonOutputPorts()
        self._F_observer_port = self.DeclareVectorOutputPort(
            "F_observer", 6,
            lambda context, output: output.SetFromVector(
                self.EvalLaw(context).F_observer),
            {self.law_ticket()})
        self._force_error_port = self.DeclareStateOutputPort(
            "force_error", self._force_error_index)
        self._f_contact_port = self.DeclareStateOutputPort(
            "f_contact", self._f_contact_index)

    # Accessors.
    def parameters(self):
        return self._params

    def get_input_port_x_tilde(self):
        return self._x_tilde_port

    def get_input_port_F_S(self):
        return self._F_S_port

    def get_input_port_mode(self):
        return self._mode_port

    def get_input_port_blend(self):
        return self._blend_port

    def get_input_port_f_d_W(self):
        """The desired wrench [f_d; τ_d] in W (optional)."""
        return self._F_d_port

    def get_output_port_F_observer(self):
        return self._F_observer_port

    def get_output_port_force_error(self):
        return self._force_error_port

    def get_output_port_f_contact(self):
        return self._f_contact_port

    def force_integral_state_index(self):
        """Discrete-state group of ∫e_force dt, in T [N s]."""
        return self._integral_index

    def approach_offset_state_index(self):
        """Discrete-state group of the approach offset d [m]."""
        return self._offset_index

    def approach_time_state_index(self):
        """Discrete-state group of t_a, the time since the approach started
        [s] (approach_speed)."""
        return self._approach_time_index

    # The law.
    def _mode(self, context):
        value = float(self._mode_port.Eval(context)[0])
        mode = round(value)
        if mode not in MODE_NAMES or abs(value - mode) > 1e-9:
            raise ValueError(f"ParallelForceMotionController: mode = {value}: "
                             f"allowed {sorted(MODE_NAMES)} (connect "
                             "ImpactDampingSwitch.mode)")
        return mode

    def CalcLaw(self, context):
        state, reference = self.EvalOpspace(context), self.EvalReference(context)
        mode, F_d_W = self._mode(context), self._F_d_port.Eval(context)
        offset, approach_time = approach_of_tick(
            self._params, mode,
            context.get_discrete_state(
                self._previous_mode_index).get_value()[0],
            float(context.get_discrete_state(
                self._offset_index).get_value()[0]),
            float(context.get_discrete_state(
                self._approach_time_index).get_value()[0]),
            state.p_WE, reference, F_d_W)
        return parallel_force_motion_law(
            state, reference, self.get_input_port_xdot_hat().Eval(context),
            self._x_tilde_port.Eval(context), self.EvalFHat(context),
            self._F_S_port.Eval(context), mode,
            float(self._blend_port.Eval(context)[0]),
            context.get_discrete_state(self._integral_index).get_value(),
            offset, self._params, self._X_TS, F_d_W, approach_time)

    def DoLatch(self, context, discrete_state, command, *, initializing):
        discrete_state.set_value(self._force_error_index, command.e_force_W)
        discrete_state.set_value(self._f_contact_index, command.f_contact_W)
        if initializing:  # t = 0: latch the law without advancing ∫e_force, d
            return
        mode = self._mode(context)
        integral, offset, approach_time = force_motion_latch_step(
            self._params, command,
            context.get_discrete_state(self._integral_index).get_value(),
            mode, self.time_step())
        discrete_state.set_value(self._integral_index, integral)
        discrete_state.set_value(self._offset_index, [offset])
        discrete_state.set_value(self._approach_time_index, [approach_time])
        discrete_state.set_value(self._previous_mode_index, [float(mode)])
