"""The chapter 8 force loop, linearized and sampled: stability, gain margins.

A linear model of the parallel force/motion loop (ParallelForceMotionController
in contact) about its equilibrium in contact at the start pose, sampled at the
control period T with the station's command delay. Pure numpy (and the
control plant's Λ̂ in force_loop_parameters); SI units (m, rad, s, kg, N).

The loop, in deviations from the equilibrium (gravity, f_d, the frozen
reference's offset and the integral's resting value drop out):

  Plant (continuous between ticks): the arm's operational coordinates
  ξ = B ξ_r and the tool on the F/T sensor's axial spring over the contact,
  a 2-mass chain along the tool axis:

        M ξ̈_r = u + g s + h f_c,        m_t z̈_t = f_c − s
        s   = k_s δ + c_s δ̇,  δ = z_t − gᵀξ_r       (the F/T reading along u)
        f_c = −k_c z_t − c_c ż_t                      (the normal contact force)
        M = Bᵀ(Λ − m_t a aᵀ)B,  g = Bᵀa,  a = [u; 0],  u = −z_T (W),
        h = Bᵀ[μ_W; 0] (the tip's sliding friction per newton of f_c; 0 unless set)

  Λ is the arm's operational-space inertia with the tool rigid (the control
  plant's Λ̂ at q(0), plus a payload); the chain moves the tool's m_t onto
  the spring. k_c: the tip's and the surface's point stiffness in series,
  c_c = d_HC |f_d| Drake's Hunt–Crossley dissipation linearized at the set
  point. B picks the modelled arm axes (arm_axes):
    "translation" (the default): B = [I₃; 0], the three translations, the
      tool's orientation held (the wrist's loop is the motion controller's);
    "force_axis": B = [−u; 0], the arm constrained to the force axis
      (M = Λ_zz − m_t);
    "all": B = I₆.
  With q = [ξ_r; z_t], p = [q; q̇] (mechanical_model, continuous_plant):

        M_q q̈ = B_u u − (K_e + K_i) q − D_i q̇
        A = [[0, I], [−M_q⁻¹(K_e + K_i), −M_q⁻¹D_i]],  B = [0; M_q⁻¹B_u]
        K_e = k_s d dᵀ (d = [−g; 1]),  K_i = k_c [h; 1] e_tᵀ,
        D_i = c_s d dᵀ + c_c [h; 1] e_tᵀ   (e_t picks z_t)

  A rigid sensor (axial stiffness None) drops z_t: M = BᵀΛB, f_c acts on the
  arm along g + h, and the sensor reads s = f_c − m_t gᵀξ̈_r (the tool's own
  inertia), a feedthrough of the applied command.

  Sampling: the command u_k computed from the samples at t_k acts during
  [t_k + τ, t_{k+1} + τ), τ = command_delay_s (one period T by default,
  station.builder):

        p_{k+1} = Φ(T) p_k + Φ(T − τ) Γ(τ) d_k + Γ(T − τ) u_k,   d_{k+1} = u_k
        Φ(t) = e^{A t},  Γ(t) = ∫₀ᵗ e^{A r} dr B       (d_k = u_{k−1})

  exactly (plant_discretization "exact", zero-order hold), or as Drake's
  discrete solver steps it at h ("drake", drake_step: the sensor spring
  explicit, the contact and the dampers implicit, which damps the contact
  modes by ≈ ω h/2).

  Controller at t_k (W-frame wrenches at E; module systems.force_motion):

        e = −ξ,  e_T = R_TW a s                     (x_d frozen; (8.5))
        f*_motion = −(k_s + k_nd) k_s ξ − [(k_s + k_nd) + Λ̂ k_s] x̂̇ − k_i x̃
        mode 2: f = Ω f*_motion + Λ̂ Ω̄ b (K_pf e_T + K_if ι) + σ_ff Ω̄ R_TW a s
                ι_{k+1} = ι_k + T e_T               (force_integral_step)
        mode 1: f = Ω f*_motion − Λ̂ Ω̄ K_d R_TW x̂̇   ((8.46)–(8.47); damping_law
                f = f*_motion − Λ̂ Ω̄ K_d R_TW x̂̇      "hold_contact": this, + Ω̄ f_d)
        u_k = Bᵀ f

  (Ω, Ω̄ of (8.6), (8.9) at R_WT; b the sigmoid's final value K (8.51);
  σ_ff = −1 cancels the contact force, 0 none, +1 doubles it; the Ψ terms,
  bilinear in x̂̇ and the small e, are dropped.) Velocity estimate x̂̇:
    * "observer", observer_model "dynamic" (the default), (8.10)–(8.11):
        x̃ = ξ_r − x̂,  x̂̇ = y + k x̃,
        y_{k+1} = y_k + T Λ̂_r⁻¹ (Bᵀ f_obs + k_i x̃),  Λ̂_r = BᵀΛ̂B
        x̂_{k+1} = x̂_k + T x̂̇ (+ T²/2 ẏ, "rk4"),
        f_obs = f + a s ("total") or f*_motion ("motion_only");
      it integrates the command of the same tick, which the plant feels one
      delay later;
    * "observer", observer_model "ideal": x̂̇ = ξ̇_r(t_k), x̃ = 0;
    * "backward_difference" (3.64): v_k = (ξ_k − ξ_{k−1})/T through the
      Butterworth of butterworth2_coefficients (transposed direct form II),
      x̃ = 0.

  Closed loop (closed_loop): w_{k+1} = A_cl w_k + G n_k, w = [p; d; c], n_k
  the encoder quantization on ξ_r, white, covariance BᵀJ diag(Δ²/12)JᵀB.

Left out: joint friction (Coulomb, Stribeck; its viscous part barely
matters), the anti-windup clamp, the F/T filter (off in the scenarios),
parametric uncertainty, the ch. 9 friction adapter's f̂ (an exogenous
input here), contact loss (the linear contact pulls as well as pushes).

Checked against the repository's laws (tests/test_stability.py: the
linear controller is parallel_force_motion_law + observer_step to first
order; the sampled loop is a fine time integration of the plant) and
against the simulation of ch8_oc_damping (cancel_contact, total, lagged):
K_pf's limit ×2.23 ("exact"; ×2.64 "drake") against a contact that
degrades from ×2.6 (97 % in contact) and is lost at ×3 (61 %), at 136–141
Hz against ~155 Hz; K_if's ×11.7 at 67 Hz against a run without encoder
quantization that holds at ×6.5 and diverges at 65 Hz at ×8: 1.5×
optimistic on K_if (×8.4 with the tip's friction sliding along +x, ×7.0
with the arm constrained to the force axis). With all six axes free the
observer-controller's own wrist modes (23–26 Hz) are unstable without
friction (the simulation without joint friction diverges in free motion;
with it they come and go in bursts): "translation" keeps them out of the
force gains' margins.
"""

import dataclasses as dc
import math
import typing

import numpy as np

from drake_osc.common import validation
from drake_osc.math.task_specification import motion_and_force_selection
from drake_osc.systems.velocity_estimators import butterworth2_coefficients

# The sign σ_ff of the feed-forward σ_ff Ω̄ f_sensor, by option value (the
# names of ForceMotionController.sensor_feedforward, old and new).
FEEDFORWARD_SIGNS = {"cancel_contact": -1.0, "minus_f_sensor": -1.0,
                     "none": 0.0,
                     "double_contact": 1.0, "plus_f_sensor": 1.0}
# ForceMotionController.observer_force, old and new names -> the model's.
OBSERVER_FORCES = {"total": "total", "motion_only": "motion_only",
                   "motion": "motion_only"}
VELOCITY_SOURCES = ("observer", "backward_difference")
OBSERVER_MODELS = ("dynamic", "ideal")
OBSERVER_INTEGRATORS = ("euler", "rk4")
# Damping control's motion part: "literal" (8.46), Ω f*_motion, the
# controller's law; "hold_contact", f*_motion on every axis (a variant; read
# from a ForceMotionController.damping_law where the config has one).
DAMPING_LAWS = ("literal", "hold_contact")
ARM_AXES = ("all", "translation", "force_axis")
PLANT_DISCRETIZATIONS = ("exact", "drake")
FORCE_MOTION = "force_motion"
DAMPING = "damping"
MODES = (FORCE_MOTION, DAMPING)
# The gains a margin is computed for, and the mode each acts in.
MARGIN_GAINS = {"force_k_p": FORCE_MOTION, "force_k_i": FORCE_MOTION,
                "damping_gain_per_s": DAMPING}
GAIN_LABELS = {"force_k_p": "K_pf", "force_k_i": "K_if",
               "damping_gain_per_s": "K_d"}
# The gain factors a margin search spans: beyond them a margin is inf.
MAX_MARGIN = 1e3
# A margin is the factor at which the spectral radius reaches 1, to this
# relative accuracy.
MARGIN_RELATIVE_TOLERANCE = 1e-4


def feedforward_sign(option):
    """σ_ff of a sensor_feedforward option value (the old names plus_f_sensor,
    minus_f_sensor and the new double_contact, cancel_contact; none), or a
    number −1, 0, +1 as given; ValueError listing the names otherwise."""
    if isinstance(option, str):
        if option not in FEEDFORWARD_SIGNS:
            raise ValueError(
                f"controller.sensor_feedforward = {option!r}: allowed "
                + ", ".join(repr(name) for name in FEEDFORWARD_SIGNS))
        return FEEDFORWARD_SIGNS[option]
    return validation.finite_real("sensor_feedforward_sign", option,
                                  at_least=-1.0, at_most=1.0)


def feedforward_name(sign):
    """The option name (today's) of a feed-forward sign."""
    return {-1.0: "cancel_contact", 0.0: "none", 1.0: "double_contact"}.get(
        float(sign), f"{sign:+g}")


def observer_force_name(option):
    """"total" or "motion_only" for an observer_force option value (old
    "motion" included); ValueError otherwise."""
    if option not in OBSERVER_FORCES:
        raise ValueError(f"controller.observer_force = {option!r}: allowed "
                         + ", ".join(repr(name) for name in OBSERVER_FORCES))
    return OBSERVER_FORCES[option]


@dc.dataclass(frozen=True, eq=False)
class ForceLoopParameters:
    """The linear force loop's inputs (make() validates them). 6-vectors are
    diagonal gains [x y z φx φy φz] in W (motion) or T (force law).

    control_period_s: T [s]. command_delay_s: τ in (0, T] [s], from the
      samples at t_k to the command's start.
    plant_time_step_s: h [s] (reported only: the plant is integrated exactly).
    Lambda_hat: the controller's Λ̂ at the start pose (6x6) [kg, kg m, kg m²].
    Lambda: the true arm's, the tool rigid (6x6); Λ̂ plus a payload.
    R_WT: the tool frame's orientation (3x3); the force axis is its z.
    tool_mass_kg: m_t, the mass beyond the F/T sensor [kg].
    sensor_stiffness_N_per_m: k_s of the sensor's axial spring [N/m]; None:
      a rigid sensor. sensor_damping_N_s_per_m: c_s [N s/m].
    contact_stiffness_N_per_m: k_c [N/m]; contact_damping_N_s_per_m: c_c
      [N s/m].
    friction_W: the tangential force on the tool per newton of normal
      contact force, in W (−μ times the sliding direction; zero: none).
    k_s, k_nd, k_i, k: the observer-controller's gains [1/s, 1/s, 1/s², 1/s].
    sigma_F, sigma_M: Σ_F, Σ_M (3 each, in T).
    force_k_p [1/kg], force_k_i [1/(kg s)]: K_pf, K_if (6, in T).
    damping_gain_per_s: K_d [1/s]. blend: the sigmoid's final value K.
    sensor_feedforward_sign: σ_ff (−1 cancel, 0 none, +1 double).
    velocity_source: "observer" or "backward_difference".
    observer_model: "dynamic" (the observer's own dynamics) or "ideal"
      (x̂̇ = ẋ, x̃ = 0). observer_force: "total" or "motion_only".
    damping_law: damping control's motion part, "literal" (Ω f*_motion,
      (8.46)) or "hold_contact" (f*_motion on every axis).
    observer_integrator: "euler" or "rk4". filter_cutoff_hz: the
      backward difference's Butterworth cutoff [Hz].
    arm_axes: "translation" (the arm's three translations, its orientation
      held), "force_axis" (the arm constrained to the force axis: M = Λ_zz
      − m_t) or "all" (the six operational axes).
    plant_discretization: "exact" (zero-order hold of the continuous plant)
      or "drake" (Drake's discrete step at h, drake_step).
    encoder_noise_cov: the operational-space covariance of one encoder
      sample's quantization error, J diag(Δ²/12) Jᵀ (6x6) [m², m rad, rad²].
    encoder_count_z_m: the Cartesian size of one count along the force
      axis, √(Σ_j (J_zj Δ_j)²) [m] (reported).
    desired_force_N: |f_d| [N] (reported; c_c was linearized there).
    damping_enabled: whether the controller uses damping control (reported).
    """
    control_period_s: float
    command_delay_s: float
    plant_time_step_s: float
    Lambda_hat: np.ndarray
    Lambda: np.ndarray
    R_WT: np.ndarray
    tool_mass_kg: float
    sensor_stiffness_N_per_m: typing.Optional[float]
    sensor_damping_N_s_per_m: float
    contact_stiffness_N_per_m: float
    contact_damping_N_s_per_m: float
    friction_W: np.ndarray
    k_s: np.ndarray
    k_nd: np.ndarray
    k_i: np.ndarray
    k: np.ndarray
    sigma_F: np.ndarray
    sigma_M: np.ndarray
    force_k_p: np.ndarray
    force_k_i: np.ndarray
    damping_gain_per_s: float
    blend: float
    sensor_feedforward_sign: float
    velocity_source: str
    observer_model: str
    observer_force: str
    damping_law: str
    observer_integrator: str
    filter_cutoff_hz: float
    arm_axes: str
    plant_discretization: str
    encoder_noise_cov: np.ndarray
    encoder_count_z_m: float
    desired_force_N: float
    damping_enabled: bool

    @classmethod
    def make(cls, *, Lambda_hat, R_WT=None, Lambda=None, control_period_s=1e-3,
             command_delay_s=None, plant_time_step_s=None, tool_mass_kg=0.5,
             sensor_stiffness_N_per_m=2e7, sensor_damping_N_s_per_m=126.0,
             contact_stiffness_N_per_m=1e7, contact_damping_N_s_per_m=50.0,
             friction_W=(0.0, 0.0, 0.0), k_s, k_nd, k_i=(0.0,) * 6, k,
             sigma_F, sigma_M, force_k_p=(0.05,) * 3 + (0.0,) * 3,
             force_k_i=(2.0,) * 3 + (0.0,) * 3, damping_gain_per_s=100.0,
             blend=1.0, sensor_feedforward_sign=-1.0,
             velocity_source="observer", observer_model="dynamic",
             observer_force="total", damping_law="literal",
             observer_integrator="euler",
             filter_cutoff_hz=None, arm_axes="translation",
             plant_discretization="exact", encoder_noise_cov=None,
             encoder_count_z_m=0.0, desired_force_N,
             damping_enabled=True):
        """Validated parameters; ValueError naming the field. The controller's
        gains (k_s, k_nd, k, sigma_F, sigma_M), the desired force and, with the
        backward difference, filter_cutoff_hz have no defaults (the thesis'
        are presets: force_loop_parameters reads them from a scenario); the
        plant's defaults are the station's contact scenarios'."""
        owner = "ForceLoopParameters"

        def matrix6(name, value):
            value = np.array(value, dtype=float)
            if value.shape != (6, 6) or not np.all(np.isfinite(value)):
                raise ValueError(f"{owner}.{name}: allowed a finite 6x6 matrix, "
                                 f"got shape {value.shape}")
            value.setflags(write=False)
            return value

        def positive(name, value, units):
            return validation.finite_real(f"{owner}.{name}", value, above=0.0,
                                          units=units)

        def nonnegative(name, value, units=None):
            return validation.finite_real(f"{owner}.{name}", value,
                                          at_least=0.0, units=units)

        def gains(name, value, units):
            return validation.real_vector(f"{owner}.{name}", value, 6,
                                          at_least=0.0, units=units)

        Lambda_hat = matrix6("Lambda_hat", Lambda_hat)
        Lambda = Lambda_hat if Lambda is None else matrix6("Lambda", Lambda)
        R_WT = np.diag([-1.0, 1.0, -1.0]) if R_WT is None else np.array(
            R_WT, dtype=float)
        if R_WT.shape != (3, 3) or not np.allclose(R_WT.T @ R_WT, np.eye(3),
                                                   atol=1e-9):
            raise ValueError(f"{owner}.R_WT: allowed a 3x3 rotation matrix")
        T = positive("control_period_s", control_period_s, "s")
        tau = T if command_delay_s is None else validation.finite_real(
            f"{owner}.command_delay_s", command_delay_s, above=0.0,
            at_most=T * (1 + 1e-12), units="s, at most the control period")
        h = T if plant_time_step_s is None else positive(
            "plant_time_step_s", plant_time_step_s, "s")
        k_sensor = (None if sensor_stiffness_N_per_m is None else positive(
            "sensor_stiffness_N_per_m", sensor_stiffness_N_per_m, "N/m"))
        sigma_F = validation.real_vector(f"{owner}.sigma_F", sigma_F, 3,
                                         at_least=0.0, at_most=1.0)
        sigma_M = validation.real_vector(f"{owner}.sigma_M", sigma_M, 3,
                                         at_least=0.0, at_most=1.0)
        noise = (np.zeros((6, 6)) if encoder_noise_cov is None
                 else matrix6("encoder_noise_cov", encoder_noise_cov))
        return cls(
            control_period_s=T, command_delay_s=min(tau, T),
            plant_time_step_s=h, Lambda_hat=Lambda_hat, Lambda=Lambda,
            R_WT=R_WT,
            tool_mass_kg=(nonnegative("tool_mass_kg", tool_mass_kg, "kg")
                          if k_sensor is None else
                          positive("tool_mass_kg", tool_mass_kg, "kg")),
            sensor_stiffness_N_per_m=k_sensor,
            sensor_damping_N_s_per_m=nonnegative(
                "sensor_damping_N_s_per_m", sensor_damping_N_s_per_m, "N s/m"),
            contact_stiffness_N_per_m=nonnegative(
                "contact_stiffness_N_per_m", contact_stiffness_N_per_m, "N/m"),
            contact_damping_N_s_per_m=nonnegative(
                "contact_damping_N_s_per_m", contact_damping_N_s_per_m,
                "N s/m"),
            friction_W=validation.real_vector(f"{owner}.friction_W",
                                              friction_W, 3),
            k_s=gains("k_s", k_s, "1/s"), k_nd=gains("k_nd", k_nd, "1/s"),
            k_i=gains("k_i", k_i, "1/s^2"), k=gains("k", k, "1/s"),
            sigma_F=sigma_F, sigma_M=sigma_M,
            force_k_p=gains("force_k_p", force_k_p, "1/kg"),
            force_k_i=gains("force_k_i", force_k_i, "1/(kg s)"),
            damping_gain_per_s=nonnegative("damping_gain_per_s",
                                           damping_gain_per_s, "1/s"),
            blend=nonnegative("blend", blend),
            sensor_feedforward_sign=feedforward_sign(sensor_feedforward_sign),
            velocity_source=validation.choice(
                f"{owner}.velocity_source", velocity_source, VELOCITY_SOURCES),
            observer_model=validation.choice(
                f"{owner}.observer_model", observer_model, OBSERVER_MODELS),
            observer_force=observer_force_name(observer_force),
            damping_law=validation.choice(f"{owner}.damping_law", damping_law,
                                          DAMPING_LAWS),
            observer_integrator=validation.choice(
                f"{owner}.observer_integrator", observer_integrator,
                OBSERVER_INTEGRATORS),
            filter_cutoff_hz=(None if filter_cutoff_hz is None
                              and velocity_source != "backward_difference"
                              else positive("filter_cutoff_hz",
                                            filter_cutoff_hz, "Hz")),
            arm_axes=validation.choice(f"{owner}.arm_axes", arm_axes, ARM_AXES),
            plant_discretization=validation.choice(
                f"{owner}.plant_discretization", plant_discretization,
                PLANT_DISCRETIZATIONS),
            encoder_noise_cov=noise,
            encoder_count_z_m=nonnegative("encoder_count_z_m",
                                          encoder_count_z_m, "m"),
            desired_force_N=nonnegative("desired_force_N", desired_force_N,
                                        "N"),
            damping_enabled=validation.boolean(f"{owner}.damping_enabled",
                                               damping_enabled))

    def replace(self, **changes):
        """A copy with `changes` (field: value), validated again."""
        fields = {f.name: getattr(self, f.name) for f in dc.fields(self)}
        fields.update(changes)
        return ForceLoopParameters.make(**fields)

    def scaled(self, gain, factor):
        """A copy with `gain` (a MARGIN_GAINS name) multiplied by `factor`."""
        if gain not in MARGIN_GAINS:
            raise ValueError(f"gain = {gain!r}: allowed "
                             + ", ".join(repr(g) for g in MARGIN_GAINS))
        return self.replace(**{gain: np.asarray(getattr(self, gain)) * factor})

    def force_axis_W(self):
        """z_T in W: the force-controlled axis (the tool's z)."""
        return self.R_WT[:, 2].copy()

    def force_axis_gains(self):
        """(K_pf, K_if) along the tool's z [1/kg, 1/(kg s)]."""
        return float(self.force_k_p[2]), float(self.force_k_i[2])


# ---------------------------------------------------------------------------
# Linear algebra: the matrix exponential and the discrete Lyapunov equation
# (numpy only).
# ---------------------------------------------------------------------------

def expm(matrix):
    """e^M by scaling and squaring of the Taylor series (to machine
    precision: ‖M/2^s‖₁ ≤ 1/2, 30 terms)."""
    matrix = np.asarray(matrix, dtype=float)
    norm = np.linalg.norm(matrix, 1)
    squarings = max(0, int(math.ceil(math.log2(norm / 0.5)))) if norm > 0 else 0
    scaled = matrix / 2.0 ** squarings
    result = np.eye(matrix.shape[0])
    term = np.eye(matrix.shape[0])
    for n in range(1, 31):
        term = term @ scaled / n
        result = result + term
    for _ in range(squarings):
        result = result @ result
    return result


def zero_order_hold(A, B, t):
    """(Φ, Γ) = (e^{A t}, ∫₀ᵗ e^{A r} dr B): the exact sampling of ẋ = A x +
    B u with u held over t [s] (the exponential of [[A, B], [0, 0]] t)."""
    n, m = B.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = A
    block[:n, n:] = B
    exponential = expm(block * t)
    return exponential[:n, :n], exponential[:n, n:]


def discrete_lyapunov(A, Q, *, max_doublings=64):
    """X = Σ_k A^k Q (A^k)ᵀ, the solution of X = A X Aᵀ + Q (ρ(A) < 1), by
    doubling; inf when ρ(A) ≥ 1."""
    if spectral_radius_of(A) >= 1.0:
        return np.full_like(Q, np.inf)
    X, power = np.array(Q, dtype=float), np.array(A, dtype=float)
    for _ in range(max_doublings):
        increment = power @ X @ power.T
        X = X + increment
        power = power @ power
        if np.max(np.abs(increment)) <= 1e-15 * np.max(np.abs(X)):
            break
    return 0.5 * (X + X.T)


def spectral_radius_of(A):
    """max |λ| of the square matrix A."""
    return float(np.max(np.abs(np.linalg.eigvals(A)))) if A.size else 0.0


# ---------------------------------------------------------------------------
# The model.
# ---------------------------------------------------------------------------

def reduced_basis(params):
    """B (6 x n): the arm's modelled operational directions in W (arm_axes):
    I₆, the translations [I₃; 0], or the force axis [z_T; 0] alone."""
    if params.arm_axes == "all":
        return np.eye(6)
    if params.arm_axes == "translation":
        return np.eye(6)[:, :3]
    basis = np.zeros((6, 1))
    basis[:3, 0] = params.force_axis_W()
    return basis


def contact_direction(params):
    """a = [u; 0], u = −z_T in W: the surface's outward normal (the contact
    pushes the tool along it), the direction of s and f_c."""
    a = np.zeros(6)
    a[:3] = -params.force_axis_W()
    return a


@dc.dataclass(frozen=True)
class MechanicalModel:
    """The plant as M q̈ = B_u u − (K_e + K_i) q − D_i q̇ in the generalized
    coordinates q = [ξ_r; z_t] (or ξ_r, rigid sensor): K_e the sensor
    spring (explicit in Drake's discrete step), K_i the contact stiffness and
    D_i the sensor's and the contact's damping (implicit there). Readings:
    s = S_q q + S_v q̇ (+ S_a q̈: the tool's inertia, rigid sensor) and
    f_c = C_q q + C_v q̇."""
    M: np.ndarray
    K_e: np.ndarray
    K_i: np.ndarray
    D_i: np.ndarray
    B_u: np.ndarray
    S_q: np.ndarray
    S_v: np.ndarray
    S_a: np.ndarray
    C_q: np.ndarray
    C_v: np.ndarray
    n_arm: int


def mechanical_model(params):
    """The MechanicalModel of the module docstring's 2-mass chain (compliant
    sensor) or of the rigid arm + tool (sensor_stiffness_N_per_m None)."""
    basis = reduced_basis(params)
    n = basis.shape[1]
    a = contact_direction(params)
    g = basis.T @ a
    h = basis.T @ np.concatenate([params.friction_W, np.zeros(3)])
    k_c, c_c = params.contact_stiffness_N_per_m, params.contact_damping_N_s_per_m
    m_t = params.tool_mass_kg
    if params.sensor_stiffness_N_per_m is None:
        M = basis.T @ params.Lambda @ basis
        # f_c = −k_c gᵀξ − c_c gᵀξ̇ acts on the arm along g + h
        K_i = k_c * np.outer(g + h, g)
        D_i = c_c * np.outer(g + h, g)
        return MechanicalModel(
            M=M, K_e=np.zeros((n, n)), K_i=K_i, D_i=D_i, B_u=np.eye(n),
            S_q=-k_c * g, S_v=-c_c * g, S_a=-m_t * g, C_q=-k_c * g,
            C_v=-c_c * g, n_arm=n)
    k_s, c_s = params.sensor_stiffness_N_per_m, params.sensor_damping_N_s_per_m
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = basis.T @ (params.Lambda - m_t * np.outer(a, a)) @ basis
    M[n, n] = m_t
    # δ = z_t − gᵀξ = d·q with d = [−g; 1]; the spring k_s δ pulls the arm
    # along g and the tool back: generalized force −k_s d (d·q).
    d = np.concatenate([-g, [1.0]])
    contact = np.concatenate([h, [1.0]])   # where f_c acts
    tool = np.zeros(n + 1)
    tool[n] = 1.0
    B_u = np.zeros((n + 1, n))
    B_u[:n] = np.eye(n)
    return MechanicalModel(
        M=M, K_e=k_s * np.outer(d, d),
        K_i=k_c * np.outer(contact, tool),
        D_i=c_s * np.outer(d, d) + c_c * np.outer(contact, tool), B_u=B_u,
        S_q=k_s * d, S_v=c_s * d, S_a=np.zeros(n + 1), C_q=-k_c * tool,
        C_v=-c_c * tool, n_arm=n)


@dc.dataclass(frozen=True)
class PlantModel:
    """The continuous plant ṗ = A p + B u, p = [q; q̇], and its readings at a
    sample: ξ_r = C_x p, ξ̇_r = C_v p, s = C_s p + D_s u_applied, f_c = C_f p."""
    A: np.ndarray
    B: np.ndarray
    C_x: np.ndarray
    C_v: np.ndarray
    C_s: np.ndarray
    D_s: np.ndarray
    C_f: np.ndarray


def continuous_plant(params):
    """The PlantModel of mechanical_model(params):

        A = [[0, I], [−M⁻¹(K_e + K_i), −M⁻¹D_i]],  B = [0; M⁻¹B_u]
    """
    mech = mechanical_model(params)
    n_q, n = mech.M.shape[0], mech.n_arm
    M_inv = np.linalg.inv(mech.M)
    A = np.block([[np.zeros((n_q, n_q)), np.eye(n_q)],
                  [-M_inv @ (mech.K_e + mech.K_i), -M_inv @ mech.D_i]])
    B = np.vstack([np.zeros((n_q, n)), M_inv @ mech.B_u])
    select = np.zeros((n, n_q))
    select[:, :n] = np.eye(n)
    zeros = np.zeros((n, n_q))
    C_s = np.concatenate([mech.S_q, mech.S_v])[None, :] + (
        mech.S_a[None, :] @ A[n_q:])
    D_s = mech.S_a[None, :] @ B[n_q:]
    return PlantModel(A=A, B=B, C_x=np.hstack([select, zeros]),
                      C_v=np.hstack([zeros, select]), C_s=C_s, D_s=D_s,
                      C_f=np.concatenate([mech.C_q, mech.C_v])[None, :])


def drake_step(params):
    """(F, G): one plant step of h as Drake's discrete solvers take it, p⁺ =
    F p + G u, p = [q; q̇]: the sensor spring explicit, contact stiffness and
    all damping implicit (semi-implicit Euler),

        (M + h D_i + h² K_i) q̇⁺ = M q̇ + h(B_u u − (K_e + K_i) q),  q⁺ = q + h q̇⁺
    """
    mech = mechanical_model(params)
    h = params.plant_time_step_s
    n_q = mech.M.shape[0]
    lhs = mech.M + h * mech.D_i + h * h * mech.K_i
    v_from_q = -h * np.linalg.solve(lhs, mech.K_e + mech.K_i)
    v_from_v = np.linalg.solve(lhs, mech.M)
    v_from_u = h * np.linalg.solve(lhs, mech.B_u)
    F = np.block([[np.eye(n_q) + h * v_from_q, h * v_from_v],
                  [v_from_q, v_from_v]])
    G = np.vstack([h * v_from_u, v_from_u])
    return F, G


@dc.dataclass(frozen=True)
class SampledPlant:
    """P_{k+1} = A P_k + B u_k, P = [p; d] (d = u_{k−1}); the samples at t_k
    ξ_r = C_x P, ξ̇_r = C_v P, s = C_s P, f_c = C_f P."""
    A: np.ndarray
    B: np.ndarray
    C_x: np.ndarray
    C_v: np.ndarray
    C_s: np.ndarray
    C_f: np.ndarray


def sampled_plant(params):
    """The plant sampled at T with the command delay τ (module docstring):

        [p; d]_{k+1} = [[Φ(T), Φ(T − τ)Γ(τ)], [0, 0]] [p; d]_k
                       + [Γ(T − τ); I] u_k

    plant_discretization "exact": Φ, Γ of the continuous plant (zero-order
    hold); "drake": the products of drake_step over the T/h plant steps,
    the first τ/h of them driven by d."""
    plant = continuous_plant(params)
    T, tau = params.control_period_s, params.command_delay_s
    n_p, n = plant.B.shape
    if params.plant_discretization == "exact":
        Phi, _ = zero_order_hold(plant.A, plant.B, T)
        Phi_late, Gamma_late = zero_order_hold(plant.A, plant.B, T - tau)
        _, Gamma_tau = zero_order_hold(plant.A, plant.B, tau)
        from_d = Phi_late @ Gamma_tau
    else:
        F, G = drake_step(params)
        steps = int(round(T / params.plant_time_step_s))
        delayed = int(round(tau / params.plant_time_step_s))
        Phi, from_d, Gamma_late = np.eye(n_p), np.zeros((n_p, n)), np.zeros(
            (n_p, n))
        for step in range(steps):
            Phi, from_d, Gamma_late = F @ Phi, F @ from_d, F @ Gamma_late
            if step < delayed:
                from_d = from_d + G
            else:
                Gamma_late = Gamma_late + G
    A = np.zeros((n_p + n, n_p + n))
    A[:n_p, :n_p] = Phi
    A[:n_p, n_p:] = from_d
    B = np.vstack([Gamma_late, np.eye(n)])
    # At t_k the plant is driven by d_k = u_{k−1} (also for τ < T).
    zeros = np.zeros((n, n))
    return SampledPlant(A, B, np.hstack([plant.C_x, zeros]),
                        np.hstack([plant.C_v, zeros]),
                        np.hstack([plant.C_s, plant.D_s]),
                        np.hstack([plant.C_f, np.zeros((1, n))]))


def _rotation6(R):
    out = np.zeros((6, 6))
    out[:3, :3] = R
    out[3:, 3:] = R
    return out


@dc.dataclass(frozen=True)
class ControllerModel:
    """c_{k+1} = A c_k + B m_k, u_k = C c_k + D m_k, with the samples m_k =
    [ξ_r (n); ξ̇_r (n); s (1)]; state_names name c."""
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple


def force_axis_mask(params):
    """The axes of T with a force-control share (σ < 1), as indices."""
    return np.flatnonzero(np.concatenate([params.sigma_F < 1.0,
                                          params.sigma_M < 1.0]))


def controller_model(params, mode):
    """The ControllerModel of `mode` ("force_motion" or "damping"): the
    parallel force/motion law's linear part (module docstring) with its
    velocity source and the force integral ι (force mode only)."""
    if mode not in MODES:
        raise ValueError(f"mode = {mode!r}: allowed {', '.join(MODES)}")
    T = params.control_period_s
    basis = reduced_basis(params)
    n = basis.shape[1]
    a = contact_direction(params)
    Lambda_hat = params.Lambda_hat
    Omega, Omega_bar = motion_and_force_selection(params.sigma_F,
                                                  params.sigma_M, params.R_WT)
    R_TW6 = _rotation6(params.R_WT.T)
    axes = force_axis_mask(params) if mode == FORCE_MOTION else np.array(
        [], dtype=int)
    n_i = axes.size
    # Controller state c = [ι (n_i); velocity-source states].
    if params.velocity_source == "backward_difference":
        source_names = ("x_previous", "filter_s1", "filter_s2")
    elif params.observer_model == "dynamic":
        source_names = ("x_hat", "y")
    else:
        source_names = ()
    n_source = n * len(source_names)
    n_c = n_i + n_source
    n_m = 2 * n + 1
    n_w = n_c + n_m
    # Linear maps of w = [c; m] (rows: the quantity, columns: w).
    xi = np.zeros((n, n_w))
    xi[:, n_c:n_c + n] = np.eye(n)
    xi_dot = np.zeros((n, n_w))
    xi_dot[:, n_c + n:n_c + 2 * n] = np.eye(n)
    s = np.zeros((1, n_w))
    s[0, n_c + 2 * n] = 1.0
    iota = np.zeros((n_i, n_w))
    iota[:, :n_i] = np.eye(n_i)

    def source_state(j):
        block = np.zeros((n, n_w))
        start = n_i + j * n
        block[:, start:start + n] = np.eye(n)
        return block

    gains = {name: basis.T @ np.diag(getattr(params, name)) @ basis
             for name in ("k_s", "k_nd", "k_i", "k")}
    updates = []  # the source states' next values, in source_names' order
    if params.velocity_source == "backward_difference":
        b, a_f = butterworth2_coefficients(params.filter_cutoff_hz, T)
        x_previous, s1, s2 = (source_state(j) for j in range(3))
        v_bd = (xi - x_previous) / T
        xdot_hat = b[0] * v_bd + s1
        x_tilde = np.zeros((n, n_w))
        updates = [xi, b[1] * v_bd - a_f[1] * xdot_hat + s2,
                   b[2] * v_bd - a_f[2] * xdot_hat]
    elif params.observer_model == "dynamic":
        x_hat, y = source_state(0), source_state(1)
        x_tilde = xi - x_hat
        xdot_hat = y + gains["k"] @ x_tilde
    else:
        xdot_hat = xi_dot
        x_tilde = np.zeros((n, n_w))

    # f*_motion = (k_s + k_nd)(k_s e − x̂̇) + Λ̂ k_s(−x̂̇) − k_i x̃, e = −ξ.
    k_s6, k_nd6, k_i6 = (np.diag(getattr(params, name))
                         for name in ("k_s", "k_nd", "k_i"))
    F_motion_star = (-(k_s6 + k_nd6) @ k_s6 @ basis @ xi
                     - (k_s6 + k_nd6 + Lambda_hat @ k_s6) @ basis @ xdot_hat
                     - k_i6 @ basis @ x_tilde)
    f_sensor_T = R_TW6 @ np.outer(a, s[0])   # (6 x n_w)
    if mode == FORCE_MOTION:
        e_force_T = f_sensor_T                # e_T = f_d + f_sensor_T
        integral_T = np.zeros((6, n_w))
        integral_T[axes] = iota
        f_star = params.blend * (np.diag(params.force_k_p) @ e_force_T
                                 + np.diag(params.force_k_i) @ integral_T)
        F = (Omega @ F_motion_star + Lambda_hat @ Omega_bar @ f_star
             + params.sensor_feedforward_sign * Omega_bar @ f_sensor_T)
        iota_next = iota + T * e_force_T[axes]
    else:
        f_star = -params.damping_gain_per_s * R_TW6 @ basis @ xdot_hat
        motion = (Omega @ F_motion_star if params.damping_law == "literal"
                  else F_motion_star)
        F = motion + Lambda_hat @ Omega_bar @ f_star
        iota_next = np.zeros((0, n_w))
    if params.velocity_source == "observer" and params.observer_model == \
            "dynamic":
        F_observer = (F + np.outer(a, s[0]) if params.observer_force == "total"
                      else F_motion_star)
        y_dot = np.linalg.solve(basis.T @ Lambda_hat @ basis,
                                basis.T @ F_observer + gains["k_i"] @ x_tilde)
        x_hat_next = x_hat + T * xdot_hat
        if params.observer_integrator == "rk4":
            x_hat_next = x_hat_next + 0.5 * T * T * y_dot
        updates = [x_hat_next, y + T * y_dot]
    u = basis.T @ F
    next_state = np.vstack([iota_next] + updates) if n_c else np.zeros(
        (0, n_w))
    names = tuple(f"iota{axis}" for axis in axes) + tuple(
        f"{name}{i}" for name in source_names for i in range(n))
    return ControllerModel(A=next_state[:, :n_c], B=next_state[:, n_c:],
                           C=u[:, :n_c], D=u[:, n_c:], state_names=names)


@dc.dataclass(frozen=True)
class ClosedLoopModel:
    """w_{k+1} = A w_k + G n_k, w = [p; d; c]; f_c = C_f w, s = C_s w (the
    contact force and the F/T reading along the normal) and ξ_r = C_x w;
    n_k the measurement noise on ξ_r."""
    A: np.ndarray
    G: np.ndarray
    C_f: np.ndarray
    C_s: np.ndarray
    C_x: np.ndarray
    mode: str


def closed_loop(params, mode):
    """The sampled closed loop of `mode` (module docstring):

        A_cl = [[A_P + B_P D C_m, B_P C], [B C_m, A]],   G = [B_P D E; B E]

    (A_P, B_P, C_m the sampled plant and its samples m = C_m P + E n; A, B,
    C, D the controller's)."""
    plant = sampled_plant(params)
    controller = controller_model(params, mode)
    C_m = np.vstack([plant.C_x, plant.C_v, plant.C_s])
    n = plant.C_x.shape[0]
    E = np.zeros((C_m.shape[0], n))
    E[:n] = np.eye(n)
    n_P, n_c = plant.A.shape[0], controller.A.shape[0]
    A = np.zeros((n_P + n_c, n_P + n_c))
    A[:n_P, :n_P] = plant.A + plant.B @ controller.D @ C_m
    A[:n_P, n_P:] = plant.B @ controller.C
    A[n_P:, :n_P] = controller.B @ C_m
    A[n_P:, n_P:] = controller.A
    G = np.vstack([plant.B @ controller.D @ E, controller.B @ E])
    pad = np.zeros((1, n_c))
    return ClosedLoopModel(A=A, G=G, C_f=np.hstack([plant.C_f, pad]),
                           C_s=np.hstack([plant.C_s, pad]),
                           C_x=np.hstack([plant.C_x, np.zeros((n, n_c))]),
                           mode=mode)


def spectral_radius(params, mode):
    """ρ(A_cl) of `mode`: the loop is stable (per tick) iff ρ < 1."""
    return spectral_radius_of(closed_loop(params, mode).A)


@dc.dataclass(frozen=True)
class Mode:
    """A discrete pole z as a continuous mode: s = ln(z)/T, damping ratio
    ζ = −Re s/|s|, frequency |Im s|/2π [Hz], |z|."""
    magnitude: float
    damping_ratio: float
    frequency_hz: float


def pole_mode(z, T):
    """The Mode of the discrete pole z at the sampling period T [s]
    (z = 0: infinitely fast, ζ = 1)."""
    z = complex(z)
    if abs(z) == 0.0:
        return Mode(0.0, 1.0, math.inf)
    s = complex(math.log(abs(z)), math.atan2(z.imag, z.real)) / T
    return Mode(abs(z), -s.real / abs(s) if abs(s) > 0 else 0.0,
                abs(s.imag) / (2.0 * math.pi))


@dc.dataclass(frozen=True)
class ModeAnalysis:
    """One mode of the switch ("force_motion" or "damping"): ρ, its dominant
    (largest |z|) and least damped oscillatory poles, the gains' margins
    {gain: (up, down)} (factors, inf: none within MAX_MARGIN or down to
    zero; None: unstable at ×1) and the rms responses to the encoder
    quantization [N, N, m] (inf if unstable)."""
    mode: str
    spectral_radius: float
    dominant: Mode
    least_damped: typing.Optional[Mode]
    margins: dict
    quantization_rms_contact_force_N: float
    quantization_rms_sensor_force_N: float
    quantization_rms_position_m: float

    @property
    def stable(self):
        return self.spectral_radius < 1.0


@dc.dataclass(frozen=True)
class ForceLoopAnalysis:
    """The force loop's result: its parameters and each mode's ModeAnalysis."""
    parameters: ForceLoopParameters
    modes: dict

    @property
    def stable(self):
        return all(mode.stable for mode in self.modes.values())


def _stable(params, gain, factor, mode):
    return spectral_radius(params.scaled(gain, factor), mode) < 1.0


def _bisect_stability(stable, stable_factor, unstable_factor):
    """(stable end, unstable end) of the factor interval where stable(f)
    switches, narrowed to MARGIN_RELATIVE_TOLERANCE (geometric bisection)."""
    good, bad = stable_factor, unstable_factor
    while abs(bad / good - 1.0) > MARGIN_RELATIVE_TOLERANCE:
        middle = math.sqrt(good * bad)
        if stable(middle):
            good = middle
        else:
            bad = middle
    return good, bad


def _boundary(params, gain, mode, stable_factor, unstable_factor):
    """The factor between a stable and an unstable one where ρ crosses 1
    (bisection, geometric)."""
    good, bad = _bisect_stability(
        lambda factor: _stable(params, gain, factor, mode), stable_factor,
        unstable_factor)
    return math.sqrt(good * bad)


def gain_margin(params, gain, *, mode=None, step=1.25):
    """(up, down): the factors by which `gain` (a MARGIN_GAINS name) can be
    multiplied (up) or divided (down) before the spectral radius of its mode
    reaches 1, i.e. the loop is stable for gain × f, f in [1/down, up].
    Scanned in steps of `step` up to MAX_MARGIN (inf beyond, or down to a
    zero gain that is itself stable), then bisected. None, None when the
    loop is unstable at ×1."""
    mode = MARGIN_GAINS[gain] if mode is None else mode
    if not _stable(params, gain, 1.0, mode):
        return None, None
    margins = []
    for direction in (step, 1.0 / step):
        factor, margin = 1.0, math.inf
        while 1.0 / MAX_MARGIN <= factor * direction <= MAX_MARGIN:
            previous, factor = factor, factor * direction
            if not _stable(params, gain, factor, mode):
                boundary = _boundary(params, gain, mode, previous, factor)
                margin = boundary if direction > 1 else 1.0 / boundary
                break
        margins.append(margin)
    return tuple(margins)


def stability_limit(params, gain, *, step=1.25):
    """(L, stable): L the value of `gain` (a MARGIN_GAINS name) along the
    force axis at which its mode's spectral radius reaches 1, and whether
    the loop is stable at the current value. Stable: L above it (gain × its
    up margin; inf where no factor up to MAX_MARGIN destabilizes the loop).
    Unstable: the nearest boundary below it (the largest stable value under
    the current one), None where no factor down to 1/MAX_MARGIN stabilizes
    the loop."""
    value = gain_value(params, gain)
    mode = MARGIN_GAINS[gain]
    up, _ = gain_margin(params, gain, step=step)
    if up is not None:
        return value * up, True
    factor = 1.0
    while factor / step >= 1.0 / MAX_MARGIN:
        previous, factor = factor, factor / step
        if _stable(params, gain, factor, mode):
            return value * _boundary(params, gain, mode, factor, previous), \
                False
    return None, False


def _with_orientation_observer_gain(params, factor):
    k = np.array(params.k, dtype=float)
    k[3:] *= factor
    return params.replace(k=k)


def orientation_observer_gain_limit(params, mode=FORCE_MOTION, *, step=1.25):
    """k_φ,min [1/s, 3]: the observer's orientation gains k[3:] of (8.10),
    scaled together, below which `mode` of the six-axis model (arm_axes
    "all", the other gains as given) is unstable: the wrist's observer mode,
    underdamped at ζ ≈ k_φ/(2 √(k_i,φ/Λ̂_φ)) and destabilized by the
    command delay. The model has no joint friction; on the arm, stiction
    damps this mode, so a controller that compensates the friction (ch. 9)
    needs k_φ above the limit. None for a velocity source other than the
    dynamic observer, or when no factor in [1/MAX_MARGIN, MAX_MARGIN] of
    the current k_φ is stable; zeros when every factor down to
    1/MAX_MARGIN is."""
    if params.velocity_source != "observer" or params.observer_model != \
            "dynamic":
        return None
    six = params.replace(arm_axes="all")

    def stable(factor):
        return spectral_radius(_with_orientation_observer_gain(six, factor),
                               mode) < 1.0

    direction = 1.0 / step if stable(1.0) else step
    factor = 1.0
    while 1.0 / MAX_MARGIN <= factor * direction <= MAX_MARGIN:
        previous, factor = factor, factor * direction
        if stable(factor) != stable(previous):
            unstable, good = sorted((previous, factor))  # stable above
            good, _ = _bisect_stability(stable, good, unstable)
            return np.array(params.k[3:], dtype=float) * good
    return None if direction > 1.0 else np.zeros(3)


def quantization_response(params, mode):
    """(rms f_c, rms s, rms ξ along the force axis): the stationary response
    [N, N, m] of the closed loop to white encoder quantization noise of
    covariance Bᵀ encoder_noise_cov B (inf when unstable)."""
    loop = closed_loop(params, mode)
    basis = reduced_basis(params)
    noise = basis.T @ params.encoder_noise_cov @ basis
    X = discrete_lyapunov(loop.A, loop.G @ noise @ loop.G.T)
    if not np.all(np.isfinite(X)):
        return math.inf, math.inf, math.inf
    axis = np.zeros(6)
    axis[:3] = params.force_axis_W()
    position = (basis.T @ axis)[None, :] @ loop.C_x
    return tuple(float(math.sqrt(max(0.0, (C @ X @ C.T)[0, 0])))
                 for C in (loop.C_f, loop.C_s, position))


def analyse_mode(params, mode, *, margins=True):
    """The ModeAnalysis of `mode`; the margins of the gains acting in it."""
    A = closed_loop(params, mode).A
    poles = np.linalg.eigvals(A)
    T = params.control_period_s
    dominant = pole_mode(poles[np.argmax(np.abs(poles))], T)
    oscillatory = [pole_mode(z, T) for z in poles if z.imag > 1e-12]
    least_damped = (min(oscillatory, key=lambda m: m.damping_ratio)
                    if oscillatory else None)
    gains = {gain: gain_margin(params, gain) for gain, in_mode in
             MARGIN_GAINS.items() if in_mode == mode} if margins else {}
    rms = quantization_response(params, mode)
    return ModeAnalysis(mode, float(np.max(np.abs(poles))), dominant,
                        least_damped, gains, *rms)


def analyse_force_loop(params, *, margins=True):
    """The ForceLoopAnalysis of both modes (force/motion and damping)."""
    return ForceLoopAnalysis(params, {mode: analyse_mode(params, mode,
                                                          margins=margins)
                                      for mode in MODES})


# ---------------------------------------------------------------------------
# Gain rule: the thesis task's gains with a margin on each.
# ---------------------------------------------------------------------------

@dc.dataclass(frozen=True)
class GainRecommendation:
    """recommend_force_gains' result. gains, current: {gain: value along the
    force axis}; margins: {gain: (up, down)} at the recommended gains;
    met: {gain: whether the current value already had the margin}; notes:
    one sentence per gain that was moved or that no value gives the
    margin."""
    parameters: ForceLoopParameters
    gains: dict
    current: dict
    margins: dict
    met: dict
    notes: tuple

    @property
    def all_met(self):
        """Whether the current gains already had the margin."""
        return all(self.met.values())


def gain_value(params, gain):
    """The value of a MARGIN_GAINS gain along the force axis (K_pf, K_if of
    T's z; K_d)."""
    value = getattr(params, gain)
    return float(value[2]) if np.ndim(value) else float(value)


def _has_margin(up, down, margin):
    return up is not None and up >= margin and down >= margin


def _stabilizing_factor(params, gain, step=1.25):
    """The factor closest to 1 (down first) at which the loop of `gain`'s
    mode is stable, 0.0 if only the zero gain is, None if none is."""
    mode = MARGIN_GAINS[gain]
    for direction in (1.0 / step, step):
        factor = 1.0
        while 1.0 / MAX_MARGIN <= factor * direction <= MAX_MARGIN:
            factor *= direction
            if _stable(params, gain, factor, mode):
                return factor
    return 0.0 if _stable(params, gain, 0.0, mode) else None


def _margin_factor(up, down, margin):
    """The factor that gives a gain with margins (up, down) the margin on
    both sides (1 if it has it); the geometric middle of its stable range
    when that range is narrower than margin²."""
    if up * down < margin * margin:
        return math.sqrt(up / down)
    if up < margin:
        return up / margin
    if down < margin:
        return margin / down
    return 1.0


def recommend_force_gains(params, *, margin=2.0, max_rounds=8):
    """The gains K_pf, K_if, K_d closest to the current ones (params') with a
    margin of at least `margin` on each, up and down (gain_margin): a gain
    that already has it is kept; one short of it is moved by the missing
    factor (down when the up margin is short, up when the down margin is),
    until every gain has it (K_pf and K_if interact: repeated up to
    max_rounds times). A gain whose loop is unstable at its current value
    is first moved to the nearest stable value. A GainRecommendation; its
    notes say, per gain moved, from which margins to which, or that no
    value has the margin."""
    current = {gain: gain_value(params, gain) for gain in MARGIN_GAINS}
    start = {gain: gain_margin(params, gain) for gain in MARGIN_GAINS}
    met = {gain: _has_margin(*start[gain], margin) for gain in MARGIN_GAINS}
    impossible = set()
    for _ in range(max_rounds):
        changed = False
        for gain in MARGIN_GAINS:
            if gain in impossible:
                continue
            up, down = gain_margin(params, gain)
            if up is None:
                factor = _stabilizing_factor(params, gain)
                if factor is None:
                    impossible.add(gain)
                    continue
            else:
                factor = _margin_factor(up, down, margin)
            if abs(factor - 1.0) > MARGIN_RELATIVE_TOLERANCE:
                params = params.scaled(gain, factor)
                changed = True
        if not changed:
            break
    gains = {gain: gain_value(params, gain) for gain in MARGIN_GAINS}
    margins = {gain: gain_margin(params, gain) for gain in MARGIN_GAINS}
    notes = []
    for gain in MARGIN_GAINS:
        label, mode = GAIN_LABELS[gain], MARGIN_GAINS[gain]
        before, after = start[gain], margins[gain]
        if gain in impossible or after[0] is None:
            notes.append(f"{label}: the {mode} loop is unstable for every "
                         f"{label} from ×{1 / MAX_MARGIN:g} to ×{MAX_MARGIN:g}"
                         " of the current value: no value has the margin")
        elif not _has_margin(*after, margin):
            notes.append(f"{label}: no value has ×{margin:g}; the widest "
                         f"stable range, ×{1 / after[1]:.3g} … ×{after[0]:.3g}"
                         f" around {gains[gain]:.3g}, is narrower")
        elif not met[gain]:
            was = ("unstable" if before[0] is None else
                   f"×{before[0]:.3g} / ×{before[1]:.3g}")
            notes.append(f"{label}: {was} at {current[gain]:g}, "
                         f"×{after[0]:.3g} / ×{after[1]:.3g} at "
                         f"{gains[gain]:.3g}")
    return GainRecommendation(params, gains, current, margins, met,
                              tuple(notes))


# ---------------------------------------------------------------------------
# From a scenario.
# ---------------------------------------------------------------------------

def _series(k1, k2):
    return k1 * k2 / (k1 + k2)


def contact_stiffness(surface, force_N):
    """(k_c [N/m], c_c [N s/m]) of a station SurfaceConfig at the normal
    force |f| = force_N: point contact, the tip's and the surface's point
    stiffness in series (Drake's k₁k₂/(k₁ + k₂)); hydroelastic, the tip's
    sphere field on the rigid slab, f = π E δ², k = 2 √(π E f). Hunt–Crossley
    dissipation d (tip and surface share it), linearized: c_c = d |f|."""
    damping = surface.dissipation_s_per_m * force_N
    if surface.contact_model == "hydroelastic":
        return 2.0 * math.sqrt(math.pi * surface.hydroelastic_modulus_Pa
                               * force_N), damping
    if surface.tip_point_stiffness_N_per_m is None:
        raise ValueError(
            "station.surface.tip_point_stiffness_N_per_m = None: the tip keeps "
            "Drake's default stiffness, which the force-loop analysis does not "
            "know; allowed a stiffness [N/m] (the default 2e7)")
    return _series(surface.stiffness_N_per_m,
                   surface.tip_point_stiffness_N_per_m), damping


def _desired_force_magnitude(controller):
    """|f_d| at the end of the desired-force profile: the set point held."""
    return float(np.linalg.norm(controller.desired_force_P.values_N[-1]))


def start_state(station):
    """(control plant, its handles, the OperationalSpaceState) of a
    StationConfig at its start pose as the encoders read it (q(0) quantized
    to their counts), where the controller starts and the analysis
    linearizes."""
    from drake_osc.math.opspace import OperationalSpaceModel
    from drake_osc.station.builder import make_control_plant
    from drake_osc.station.sensors import counts_per_radian, quantize

    plant, handles = make_control_plant(station.robot_description())
    model = OperationalSpaceModel(plant, handles.tool_tip_frame)
    q0 = quantize(station.initial_q(),
                  counts_per_radian(station.encoder_counts_per_degree()))
    return plant, handles, model.evaluate(q0)


def force_loop_parameters(scenario, *, arm_axes="translation",
                          observer_model="dynamic",
                          plant_discretization="exact",
                          sliding_direction_deg=None):
    """The ForceLoopParameters of a loaded, validated Scenario whose
    controller is a ForceMotionController (ValueError naming the field
    otherwise), linearized at its start pose (the encoders' q(0)):

      T, τ, h from station (control_period_s, command_delay_s,
      plant_time_step_s); Λ̂, R_WT = R_WE from the control plant at q(0)
      (Λ adds a payload as a point mass at E); m_t the mass beyond the sensor
      (RobotHandles.mass_beyond_sensor, plus the payload); k_s, c_s from
      station.force_sensor; k_c, c_c from station.surface
      (contact_stiffness, at |f_d|); the controller's gains, σ, velocity
      source, observer force and integrator, damping law (sensor_feedforward,
      both the old and the new names: FEEDFORWARD_SIGNS; damping_law
      "literal" where the controller has none); b = impact.sigmoid_gain; the
      quantization covariance J diag(Δ²/12 + (σ_n Δ)²) Jᵀ of the encoders.
    sliding_direction_deg: None (no tangential friction), or the direction
      [deg] in W's xy plane the tool slides in (the friction −μ t̂ f_c with
      μ = station.surface.contact_mu()).

    A task frame other than W turns the tool before the contact; the
    analysis still uses the start pose, with the contact along the tool's
    axis.
    """
    from drake_osc.run.force_motion import ForceMotionController
    from drake_osc.station.sensors import counts_per_radian
    from drake_osc.systems.joint_velocity_source import quantization_variance

    controller = scenario.controller
    if not isinstance(controller, ForceMotionController):
        raise ValueError(
            f"controller: !{type(controller).__name__}: the force-loop "
            "analysis needs a !ForceMotionController (a ch. 8/9 scenario)")
    scenario.validate()  # its gains are required: a missing one by name
    if controller.velocity_source not in VELOCITY_SOURCES:
        raise ValueError(
            f"controller.velocity_source = {controller.velocity_source!r}: the "
            "force-loop analysis models " + ", ".join(
                repr(name) for name in VELOCITY_SOURCES))
    station = scenario.station
    if not station.surface.enabled:
        raise ValueError("station.surface.enabled = false: the force loop "
                         "needs a contact (allowed: true)")
    plant, handles, state = start_state(station)
    counts = counts_per_radian(station.encoder_counts_per_degree())
    tool_mass, _ = handles.mass_beyond_sensor(plant.CreateDefaultContext())
    payload = float(station.payload.mass_kg)
    Lambda = np.array(state.Lambda)
    Lambda[:3, :3] += payload * np.eye(3)
    force = _desired_force_magnitude(controller)
    k_c, c_c = contact_stiffness(station.surface, force)
    friction = np.zeros(3)
    if sliding_direction_deg is not None:
        angle = math.radians(validation.finite_real(
            "sliding_direction_deg", sliding_direction_deg, units="deg"))
        friction = -station.surface.contact_mu() * np.array(
            [math.cos(angle), math.sin(angle), 0.0])
    variance = quantization_variance(counts,
                                     station.encoders.noise_std_counts)
    J = state.J
    sensor = station.force_sensor
    return ForceLoopParameters.make(
        control_period_s=station.control_period_s,
        command_delay_s=station.command_delay_s,
        plant_time_step_s=station.plant_time_step_s,
        Lambda_hat=state.Lambda, Lambda=Lambda, R_WT=state.R_WE,
        tool_mass_kg=tool_mass + payload,
        sensor_stiffness_N_per_m=sensor.axial_stiffness_N_per_m,
        sensor_damping_N_s_per_m=sensor.axial_damping_N_s_per_m,
        contact_stiffness_N_per_m=k_c, contact_damping_N_s_per_m=c_c,
        friction_W=friction, k_s=controller.k_s, k_nd=controller.k_nd,
        k_i=controller.k_i,
        # k, the observer's gain: unused (and not given) with the backward
        # difference.
        k=controller.k if controller.k is not None else np.zeros(6),
        sigma_F=controller.sigma_F,
        sigma_M=controller.sigma_M, force_k_p=controller.force_k_p,
        force_k_i=controller.force_k_i,
        damping_gain_per_s=controller.damping_gain_per_s,
        blend=controller.impact.sigmoid_gain,
        sensor_feedforward_sign=feedforward_sign(controller.sensor_feedforward),
        velocity_source=controller.velocity_source,
        observer_model=observer_model,
        observer_force=observer_force_name(controller.observer_force),
        damping_law=getattr(controller, "damping_law", "literal"),
        observer_integrator=controller.integrator,
        filter_cutoff_hz=controller.filter_cutoff_hz, arm_axes=arm_axes,
        plant_discretization=plant_discretization,
        encoder_noise_cov=J @ np.diag(variance) @ J.T,
        encoder_count_z_m=float(np.sqrt(np.sum(
            (state.R_WE[:, 2] @ J[:3] / counts) ** 2))),
        desired_force_N=force, damping_enabled=controller.damping_enabled)


# ---------------------------------------------------------------------------
# The report (drake-osc stability).
# ---------------------------------------------------------------------------

def effective_force_axis_mass(params):
    """1/(nᵀ M⁻¹ n) [kg]: the arm's mass (tool moved to the spring) along the
    force axis, the other modelled axes free (Λ_zz − m_t for force_axis)."""
    basis = reduced_basis(params)
    a = contact_direction(params)
    M = basis.T @ (params.Lambda - params.tool_mass_kg * np.outer(a, a)) @ basis
    g = basis.T @ a
    return float(1.0 / (g @ np.linalg.solve(M, g)))


def _margin_text(margin):
    up, down = margin
    if up is None:
        return "unstable at ×1"
    show = lambda f: "inf" if math.isinf(f) else f"{f:.3g}"  # noqa: E731
    return f"×{show(up)} / ×{show(down)}"


def _mode_text(mode, T):
    text = (f"ζ {mode.damping_ratio:.3f} at {mode.frequency_hz:.1f} Hz "
            f"(|z| {mode.magnitude:.4f}")
    if mode.frequency_hz == 0.0 and 0.0 < mode.magnitude < 1.0:
        text += f", time constant {-T / math.log(mode.magnitude):.3g} s"
    return text + ")"


def report_lines(analysis, *, name=""):
    """The text of `drake-osc stability`: the model's inputs, then per mode
    its spectral radius, dominant and least damped modes, margins and
    quantization response (unstable_lines says which modes are unstable)."""
    p = analysis.parameters
    K_pf, K_if = p.force_axis_gains()
    axis = p.force_axis_W()
    Lambda_axis = float(axis @ p.Lambda_hat[:3, :3] @ axis)
    sensor = ("rigid" if p.sensor_stiffness_N_per_m is None else
              f"k {p.sensor_stiffness_N_per_m:.3g} N/m, c "
              f"{p.sensor_damping_N_s_per_m:.3g} N s/m")
    source = p.velocity_source
    if source == "observer":
        source += (f" ({p.observer_model}, {p.observer_integrator}, force "
                   f"{p.observer_force})")
    else:
        source += f" (Butterworth {p.filter_cutoff_hz:g} Hz)"
    sigma = float(p.sigma_F[2])
    lines = [
        f"force loop{' of ' + name if name else ''}: linearized at the start "
        f"pose, arm axes {p.arm_axes}, plant {p.plant_discretization} between "
        "ticks",
        f"  T {p.control_period_s * 1e3:g} ms, command delay "
        f"{p.command_delay_s * 1e3:g} ms, plant step "
        f"{p.plant_time_step_s * 1e3:g} ms",
        f"  Λ_zz {Lambda_axis:.2f} kg (arm along the force axis, other axes "
        f"free: {effective_force_axis_mass(p):.2f} kg), tool "
        f"{p.tool_mass_kg:.3g} kg, sensor {sensor}",
        f"  contact k {p.contact_stiffness_N_per_m:.3g} N/m, c "
        f"{p.contact_damping_N_s_per_m:.3g} N s/m (at |f_d| "
        f"{p.desired_force_N:g} N)",
        f"  σ_Fz {sigma:g} (σ̄ {1 - sigma:g}), K_pf {K_pf:g} /kg, K_if "
        f"{K_if:g} /(kg s), K_d {p.damping_gain_per_s:g} /s, sigmoid "
        f"{p.blend:g}",
        f"  feed-forward {p.sensor_feedforward_sign:+g} "
        f"({feedforward_name(p.sensor_feedforward_sign)}), velocity source "
        f"{source}",
        f"  encoder count along z {p.encoder_count_z_m * 1e6:.3g} µm"]
    for mode_name, mode in analysis.modes.items():
        unused = (" (not used: damping_enabled is false)"
                  if mode_name == DAMPING and not p.damping_enabled else "")
        lines.append(f"{mode_name}: spectral radius {mode.spectral_radius:.4f} "
                     f"per tick{unused}")
        T = p.control_period_s
        lines.append(f"  dominant mode {_mode_text(mode.dominant, T)}")
        if mode.least_damped not in (None, mode.dominant):
            lines.append(f"  least damped {_mode_text(mode.least_damped, T)}")
        if mode.margins:
            lines.append("  margins (×up / ×down): " + ", ".join(
                f"{GAIN_LABELS[gain]} {_margin_text(margin)}"
                for gain, margin in mode.margins.items()))
        if math.isfinite(mode.quantization_rms_contact_force_N):
            lines.append(
                "  encoder quantization: rms contact force "
                f"{mode.quantization_rms_contact_force_N:.3g} N, F/T "
                f"{mode.quantization_rms_sensor_force_N:.3g} N, position "
                f"{mode.quantization_rms_position_m * 1e6:.3g} µm")
    return lines


def unstable_lines(analysis):
    """One line `unstable: spectral radius X > 1 in <mode>` per unstable
    mode of `analysis` that the controller uses (damping only with
    damping_enabled)."""
    used = [name for name in analysis.modes
            if name != DAMPING or analysis.parameters.damping_enabled]
    return [f"unstable: spectral radius {analysis.modes[name].spectral_radius:.4f}"
            f" > 1 in {name}" for name in used
            if not analysis.modes[name].stable]


def cross_check_lines(params, arm_axes=None):
    """One line per other arm model (arm_axes, default: the ARM_AXES other
    than params'): each mode's spectral radius and its gains' up margins,
    or the frequency of its unstable mode."""
    lines = []
    for axes in arm_axes or [a for a in ARM_AXES if a != params.arm_axes]:
        other = params.replace(arm_axes=axes)
        parts = []
        for mode in MODES:
            A = closed_loop(other, mode).A
            poles = np.linalg.eigvals(A)
            radius = float(np.max(np.abs(poles)))
            if radius >= 1.0:
                worst = pole_mode(poles[np.argmax(np.abs(poles))],
                                  other.control_period_s)
                detail = f"unstable at {worst.frequency_hz:.1f} Hz"
            else:
                detail = ", ".join(
                    f"{GAIN_LABELS[gain]} ×"
                    + _margin_text(gain_margin(other, gain)).split(" / ")[0]
                    .lstrip("×") for gain, in_mode in MARGIN_GAINS.items()
                    if in_mode == mode)
            parts.append(f"{mode} ρ {radius:.4f} ({detail})")
        lines.append(f"cross-check, arm axes {axes}: " + "; ".join(parts))
    return lines


def orientation_observer_lines(params):
    """The line on orientation_observer_gain_limit (none without a dynamic
    observer): the limit, the current k_φ and its ratio to the limit."""
    limit = orientation_observer_gain_limit(params)
    if limit is None:
        return []
    k = np.array(params.k[3:], dtype=float)
    head = "wrist observer (six axes, no joint friction, force_motion): "
    if not np.any(limit):
        return [head + f"stable at every k_φ down to k/{MAX_MARGIN:g}"]
    ratio = float(k[0] / limit[0])
    verdict = ("below it: unstable without joint friction, which alone "
               "can hold this mode on the arm" if ratio < 1.0
               else f"a ×{ratio:.2f} margin over it")
    return [head + f"stable for k_φ ≥ {limit[0]:.3g} /s; k_φ "
            f"{k[0]:g} /s is ×{ratio:.2f} of it, {verdict}"]


def recommendation_lines(recommendation, margin=2.0):
    """The text of a GainRecommendation."""
    r = recommendation
    lines = [f"recommended for ≥ {margin:g}× margins: " + ", ".join(
        f"{GAIN_LABELS[gain]} {value:.3g}" for gain, value in r.gains.items())
        + (" (the current gains)" if r.all_met else "")]
    lines.append("  margins there (×up / ×down): " + ", ".join(
        f"{GAIN_LABELS[gain]} {_margin_text(margin_)}"
        for gain, margin_ in r.margins.items()))
    lines.extend(f"  {note}" for note in r.notes)
    return lines
