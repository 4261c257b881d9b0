"""Velocity sources of the observer-controllers: the model-based velocity observer
of chapters 3–5 and 7–9, and the backward difference + Butterworth low-pass (3.64)
it is compared with.

Math in functions (observer_step, observer_estimation_error,
butterworth2_coefficients, ...), wiring in the two LeafSystems. Equation numbers
are those of Xia (2007); SI units (m, rad, s, N, N m).
"""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_osc.common import validation
from drake_osc.kernels import observer as kernels
from drake_osc.kernels.backward_difference import backward_difference_step
from drake_osc.kernels.linalg import matvec
from drake_osc.math.opspace import estimation_error, estimation_error_linearized
from drake_osc.systems.opspace_dynamics import eval_opspace, opspace_value

INTEGRATORS = ("rk4", "euler")
ESTIMATION_ERRORS = ("linearized", "exact")


def _measurement(q_port, opspace_port, context, owner):
    """(OperationalSpaceState, q) of this tick; they must be the same sample."""
    state = opspace_port.Eval(context)
    q = q_port.Eval(context)
    if state is None or not (state.q == q).all():
        raise ValueError(
            f"{owner}: the `opspace` input must be the OperationalSpaceState of "
            "the `q_measured` input (connect OperationalSpaceDynamics to the same "
            "q_measured)")
    return state, q


# ---------------------------------------------------------------------------
# The velocity observer (3.3)-(3.4), (4.1)-(4.2), (5.1)-(5.2), in joint form.
# ---------------------------------------------------------------------------

def observer_estimation_error(state, q_hat, kind="linearized"):
    """x̃ = J(q)(q − q̂) (3.49) for "linearized", x(q) − x̂(q̂) for "exact". [m; rad]"""
    if kind == "linearized":
        return estimation_error_linearized(state, q_hat)
    return estimation_error(state, q_hat)


def observer_step(state, q_hat, y, F, f_hat, k, k_i, time_step, *,
                  integrator="rk4", kind="linearized", x_tilde=None):
    """(q̂, y) at t_k + T from (q̂, y) at t_k: one tick of the observer

        x̂̇ = y + k x̃ (3.3),   q̂̇ = J⁻¹(q) x̂̇ (3.45)
        ẏ = Λ⁻¹[F − Ψ(x, x̂̇)x̂̇ − p + k_i x̃ − f̂] (3.4)/(4.2)/(5.2)

    (k, k_i: 6-vectors, diagonal gains). The measurement enters through x̃_k = x̃(q_k, q̂_k) (observer_estimation_error)
    and J, J⁻¹, Λ, p, the q of Ψ, all taken at t_k and held over the tick with
    the inputs F, f̂ (the hardware's sample-and-hold). "euler":
    q̂ + T q̂̇, y + T ẏ. "rk4" (Remarks 8, 10): the classical 4th-order
    Runge–Kutta step of ẏ in y (q̂ accumulates the stages' q̂̇), with the
    innovation x̃_k held.

    Why x̃ and not q is held inside the RK4 step: with q held, x̃ = J(q_k − q̂(τ))
    would shrink during the step as q̂ moves on towards a measurement that in
    reality keeps moving too, and the feedback k x̃ would bias the estimate:
    in steady motion x̂̇ ≈ ẋ / (1 − kT/2), about +10 % at k = 200 /s, T = 1 ms
    (seen in the closed loop). Holding the innovation keeps the steady state unbiased
    (q̂ advances by q̇T per tick). Both readings give the same Euler step.
    x_tilde: x̃_k if already computed (the system's x_tilde output), else it is
    computed here from `kind`.
    """
    Lambda_inv = state.Lambda_inv()  # Λ⁻¹ = J A⁻¹ Jᵀ (2.3), once per state
    if x_tilde is None:
        x_tilde = observer_estimation_error(state, q_hat, kind)
    # What (3.4) holds over the tick, F − p + k_i x̃ − f̂, and the part of
    # x̂̇ = y + k x̃ that does not move, are formed once; the stages differ in y.
    held_force, k_x_tilde = kernels.held_terms(F, state.p, k_i, x_tilde, f_hat, k)
    T = time_step

    dy1 = kernels.rate(Lambda_inv, held_force, state.bias(y + k_x_tilde))
    if integrator == "euler":
        return kernels.euler_update(q_hat, y, dy1, k_x_tilde, state.J_inv, T)
    return rk4_observer_step(q_hat, y, dy1, held_force, k_x_tilde, Lambda_inv,
                             state.J_inv, state.A, T, state.velocity_terms,
                             state.chain_arguments())


def rk4_observer_step(q_hat, y, dy1, held_force, k_x_tilde, Lambda_inv, J_inv,
                      A, time_step, velocity_terms, chain_arguments=None):
    """(q̂, y) at t_k + T by the RK4 step of observer_step, from its first
    stage's rate ẏ₁: the stages y + (T/2) ẏ₁, y + (T/2) ẏ₂, y + T ẏ₃, each
    rate from the plant's terms at the stage's q̇̂ = J⁻¹(y_s + k x̃)
    (velocity_terms(q̇) -> (C q̇, spatial bias acceleration): the
    OperationalSpaceState's, or the model's in a compiled tick). With the
    compiled model's kernel arguments (chain_arguments, its kinematics at
    q_k), the three stages are one compiled call
    (kernels.observer.rk4_stages_with_terms) that computes the same terms."""
    if chain_arguments is not None:
        return kernels.rk4_stages_with_terms(
            q_hat, y, dy1, held_force, k_x_tilde, Lambda_inv, J_inv, A,
            time_step, *chain_arguments)
    stages, rates = [], [dy1]
    for h in (0.5 * time_step, 0.5 * time_step, time_step):
        y_stage, qdot_stage = kernels.stage_velocity(y, h, rates[-1], k_x_tilde,
                                                     J_inv)
        stages.append(y_stage)
        rates.append(kernels.observer_stage(Lambda_inv, held_force, J_inv, A,
                                            *velocity_terms(qdot_stage)))
    return kernels.rk4_update(q_hat, y, *stages, *rates, k_x_tilde, J_inv,
                              time_step)


class ObserverSource:
    """The observer's parameters, state [q̂; y] and tick, as plain arrays:
    what VelocityObserver (its docstring) and the fast path
    (systems.fused_controller) share. estimate() -> (x̂̇, x̃, q̇̂).
    owner: the name that opens each error message."""

    size = 12

    def __init__(self, *, k, k_i=None, estimation_error="linearized",
                 integrator="rk4", initial_q_hat_offset=None, time_step,
                 owner="ObserverSource"):
        self.time_step = validation.time_step(f"{owner}.time_step", time_step)
        self.k = validation.task_gains(f"{owner}.k", k)
        self.k_i = validation.task_gains(f"{owner}.k_i",
                                         np.zeros(6) if k_i is None else k_i)
        self.estimation_error = validation.choice(
            f"{owner}.estimation_error", estimation_error, ESTIMATION_ERRORS)
        self.integrator = validation.choice(f"{owner}.integrator", integrator,
                                            INTEGRATORS)
        self.initial_q_hat_offset = validation.real_vector(
            f"{owner}.initial_q_hat_offset",
            np.zeros(6) if initial_q_hat_offset is None else initial_q_hat_offset,
            6, units="rad")
        self._zero6 = np.zeros(6)

    def initial(self, state, q):
        """[q̂(0); y(0)]: q̂ = q + offset, y = −k x̃ (x̂̇(0) = 0)."""
        q_hat = q + self.initial_q_hat_offset
        return np.concatenate(
            [q_hat, -self.k * observer_estimation_error(state, q_hat,
                                                        self.estimation_error)])

    def estimate(self, state, q, values):
        """(x̂̇, x̃, q̇̂) at this tick."""
        if self.estimation_error == "linearized":
            return kernels.linearized_estimate(state.J, state.J_inv, q,
                                               values[:6], values[6:], self.k)
        x_tilde = observer_estimation_error(state, values[:6], self.estimation_error)
        xdot_hat = values[6:] + self.k * x_tilde
        return xdot_hat, x_tilde, matvec(state.J_inv, xdot_hat)

    def step(self, state, q, values, estimate, F, f_hat):
        """[q̂; y] at t_k + T: observer_step with this tick's F and f̂."""
        q_hat, y = observer_step(
            state, values[:6], values[6:], F, f_hat, self.k, self.k_i,
            self.time_step, integrator=self.integrator, kind=self.estimation_error,
            x_tilde=estimate[1])
        return np.concatenate([q_hat, y])


class VelocityObserver(LeafSystem):
    """The model-based operational-space velocity observer.

        x̂̇ = y + k x̃,  y(0) = −k x̃(0)                        (3.3)/(4.1)/(5.1)
        ẏ = Λ⁻¹[F − Ψ(x, x̂̇)x̂̇ − p(x) + k_i x̃ − f̂]          (3.4)/(4.2)/(5.2)

    implemented, as in the thesis' experiments (Sec. 3.4), in joint form through
    the estimated joint positions q̂:

        q̂̇ = J⁻¹(q)[y + k x̃]                                   (3.45)
        x̃ = J(q)(q − q̂)   ("linearized", (3.49), the thesis' choice)
        x̃ = x(q) − x̂(q̂)   ("exact": forward kinematics; the orientation part is
                            the error (3.58) from R(q̂) to R(q))

    k, k_i: diagonal gains as 6-vectors [x y z φx φy φz]; k_i = 0 is chapter 3
    (3.4), k_i ≠ 0 chapter 4 (4.2). F is the controller's force command, f̂ the
    operational-space friction estimate J⁻ᵀτ̂_f of (5.20) (zero when the port is
    not connected). State: (q̂, y). Initial state (an initialization event,
    reading the inputs): q̂(0) = q_measured(0) + initial_q_hat_offset,
    y(0) = −k x̃(0), so x̂̇(0) = 0, a robot starting from rest. Over each tick the
    ODE is integrated by "rk4" (Remarks 8, 10) or "euler" with the measurement
    (x̃_k, and J, Λ, p at q_k) and F, f̂ held at their t_k values (observer_step
    explains why the innovation x̃, not q, is what RK4 holds).

    .. pydrake_system::
        name: VelocityObserver
        input_ports:
        - q_measured
        - opspace
        - F_command
        - f_hat (optional)
        output_ports:
        - xdot_hat
        - qdot_hat
        - x_tilde
        - q_hat

    Outputs: x_tilde = x̃(q_k, q̂_k), xdot_hat = y_k + k x̃_k, qdot_hat =
    J⁻¹(q_k) x̂̇_k, q_hat = q̂_k.

    Timing (updates every `time_step`, 1 ms). Unlike the usual "every output
    of a 1 ms system is state", the outputs are computed from the state (q̂_k, y_k) AND the current
    measurement q_k (x̃_k needs q_k): the controller at t_k uses the estimate at
    t_k with no artificial extra sample of lag, as on the thesis' hardware, where
    observer and controller run in the same tick. The outputs depend only on the
    state, `q_measured` and `opspace` (declared prerequisites), NOT on `F_command`
    or `f_hat`: there is no algebraic loop. The update at t_k integrates (q̂, y)
    from t_k to t_k + T with the controller's F_command of the SAME tick (the
    controller computes it from this tick's x̂̇ as a feedthrough output), as the
    thesis' sequential loop does: observe, compute F, integrate (3.4) with it.
    The station applies the matching torque one command delay later; that
    mismatch is the hardware's too (its computation delay), and feeding the
    observer the previous tick's F instead would put a one-sample delay inside
    the observer–controller loop that the thesis' wrist gains do not survive
    (ObserverBasedController docstring). This assumes what station.builder
    documents: q_measured at t_k is the state BEFORE the plant's step at t_k.

    The initial state is set by an unrestricted-update initialization event:
    Drake runs those before the discrete-update initialization events, so the
    controller's own initialization (ObserverBasedController) already sees
    x̂̇(0) = 0 and x̃(0).
    """

    def __init__(self, *, time_step, k, k_i=None, estimation_error="linearized",
                 integrator="rk4", initial_q_hat_offset=None):
        super().__init__()
        self._source = source = ObserverSource(
            k=k, k_i=k_i, estimation_error=estimation_error,
            integrator=integrator, initial_q_hat_offset=initial_q_hat_offset,
            time_step=time_step, owner="VelocityObserver")
        self._time_step = source.time_step
        self._zero6 = np.zeros(6)

        self._q_port = self.DeclareVectorInputPort("q_measured", 6)
        self._opspace_port = self.DeclareAbstractInputPort(
            "opspace", opspace_value())
        self._F_port = self.DeclareVectorInputPort("F_command", 6)
        self._f_hat_port = self.DeclareVectorInputPort("f_hat", 6)

        self._q_hat_index = self.DeclareDiscreteState(6)
        self._y_index = self.DeclareDiscreteState(6)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._Initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._time_step, offset_sec=0.0, update=self._Update)

        measurement_and_state = {
            self.xd_ticket(),
            self.input_port_ticket(self._q_port.get_index()),
            self.input_port_ticket(self._opspace_port.get_index())}
        # ObserverSource.estimate of this tick, (x̂̇, x̃, q̇̂), once for the
        # three outputs and the update.
        self._estimate = self.DeclareCacheEntry(
            "observer estimate", ValueProducer(
                allocate=lambda: AbstractValue.Make(None),
                calc=self._CalcEstimate), measurement_and_state)
        after_estimate = {self._estimate.ticket()}
        self._xdot_hat_port = self.DeclareVectorOutputPort(
            "xdot_hat", 6, self._CalcXdotHat, prerequisites_of_calc=after_estimate)
        self._qdot_hat_port = self.DeclareVectorOutputPort(
            "qdot_hat", 6, self._CalcQdotHat, prerequisites_of_calc=after_estimate)
        self._x_tilde_port = self.DeclareVectorOutputPort(
            "x_tilde", 6, self._CalcXTilde, prerequisites_of_calc=after_estimate)
        self._q_hat_port = self.DeclareStateOutputPort("q_hat", self._q_hat_index)

    # Accessors.
    def time_step(self):
        return self._time_step

    def get_input_port_q_measured(self):
        return self._q_port

    def get_input_port_opspace(self):
        return self._opspace_port

    def get_input_port_F_command(self):
        return self._F_port

    def get_input_port_f_hat(self):
        return self._f_hat_port

    def get_output_port_xdot_hat(self):
        return self._xdot_hat_port

    def get_output_port_qdot_hat(self):
        return self._qdot_hat_port

    def get_output_port_x_tilde(self):
        return self._x_tilde_port

    def get_output_port_q_hat(self):
        return self._q_hat_port

    def k(self):
        """The observer gain k (6-vector, diagonal) [1/s]."""
        return self._source.k.copy()

    def k_i(self):
        """The robust term's gain k_i (6-vector, diagonal); zeros in ch. 3."""
        return self._source.k_i.copy()

    def q_hat_state_index(self):
        """Discrete-state group index of q̂ (rad)."""
        return self._q_hat_index

    def y_state_index(self):
        """Discrete-state group index of y (m/s, rad/s)."""
        return self._y_index

    # Callbacks.
    def _measurement(self, context):
        return _measurement(self._q_port, self._opspace_port, context,
                            "VelocityObserver")

    # The estimate reads the measurement from `opspace` (its q is q_measured's
    # sample: checked by every update, _measurement).
    def _CalcEstimate(self, context, value):
        state = eval_opspace(self._opspace_port, context, "VelocityObserver")
        value.set_value(self._source.estimate(
            state, state.q, self._source_values(context)))

    def _source_values(self, context):
        return np.concatenate([
            context.get_discrete_state(self._q_hat_index).value(),
            context.get_discrete_state(self._y_index).value()])

    def _CalcXdotHat(self, context, output):
        output.SetFromVector(self._estimate.Eval(context)[0])

    def _CalcXTilde(self, context, output):
        output.SetFromVector(self._estimate.Eval(context)[1])

    def _CalcQdotHat(self, context, output):
        output.SetFromVector(self._estimate.Eval(context)[2])

    def _Initialize(self, context, state):
        values = self._source.initial(*self._measurement(context))
        discrete = state.get_mutable_discrete_state()
        discrete.set_value(self._q_hat_index, values[:6])
        discrete.set_value(self._y_index, values[6:])

    def _Update(self, context, discrete_state):
        opspace, q = self._measurement(context)
        f_hat = (self._f_hat_port.Eval(context)
                 if self._f_hat_port.HasValue(context) else self._zero6)
        values = self._source.step(opspace, q, self._source_values(context),
                                   self._estimate.Eval(context),
                                   self._F_port.Eval(context), f_hat)
        discrete_state.set_value(self._q_hat_index, values[:6])
        discrete_state.set_value(self._y_index, values[6:])


# ---------------------------------------------------------------------------
# Backward difference (3.64) + second-order Butterworth low-pass.
# ---------------------------------------------------------------------------

def butterworth2_coefficients(cutoff_hz, sample_period):
    """(b, a) of the 2nd-order Butterworth low-pass, bilinear transform with
    prewarping, H(z) = (b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²).

    Analog prototype H(s) = ω_a² / (s² + √2 ω_a s + ω_a²) with the cutoff
    prewarped, ω_a = (2/T) tan(ω_c T/2), ω_c = 2π f_c; s = (2/T)(1 − z⁻¹)/(1 + z⁻¹).
    With K = tan(π f_c T), D = 1 + √2 K + K²:

        b0 = b2 = K²/D,  b1 = 2K²/D,  a1 = 2(K² − 1)/D,  a2 = (1 − √2 K + K²)/D.

    Then H(1) = 1 (DC gain), |H(e^{jω_c T})| = 1/√2 exactly at the cutoff, and
    H(e^{jωT}) equals the analog prototype at Ω = (2/T) tan(ωT/2). Returns two
    numpy arrays b = [b0, b1, b2], a = [1, a1, a2].
    """
    cutoff_hz = float(cutoff_hz)
    sample_period = float(sample_period)
    if not (math.isfinite(sample_period) and sample_period > 0.0):
        raise ValueError(f"sample_period = {sample_period}: must be > 0 [s]")
    nyquist = 0.5 / sample_period
    if not (math.isfinite(cutoff_hz) and 0.0 < cutoff_hz < nyquist):
        raise ValueError(f"cutoff_hz = {cutoff_hz}: must be in (0, {nyquist:g}) Hz, "
                         "below the Nyquist frequency 1/(2T)")
    K = math.tan(math.pi * cutoff_hz * sample_period)
    root2 = math.sqrt(2.0)
    D = 1.0 + root2 * K + K * K
    b0 = K * K / D
    b = np.array([b0, 2.0 * b0, b0])
    a = np.array([1.0, 2.0 * (K * K - 1.0) / D, (1.0 - root2 * K + K * K) / D])
    return b, a


class BackwardDifferenceSource:
    """The backward difference's parameters, state [q_{k−1}; s1; s2] and
    tick, as plain arrays: what BackwardDifferenceVelocity (its docstring)
    and the fast path share. estimate() -> (x̂̇ = J q̇_f, x̃ = 0, q̇_f).
    owner: the name that opens each error message."""

    size = 18

    def __init__(self, *, cutoff_hz, time_step,
                 owner="BackwardDifferenceSource"):
        self.time_step = validation.time_step(f"{owner}.time_step", time_step)
        try:
            self.b, self.a = butterworth2_coefficients(cutoff_hz,
                                                       self.time_step)
        except ValueError as e:
            raise ValueError(f"{owner}: {e}") from e
        self.cutoff_hz = float(cutoff_hz)
        self._zero6 = np.zeros(6)

    def initial(self, state, q):
        """At rest at q(0): q_{−1} = q(0), s1 = s2 = 0."""
        return np.concatenate([q, np.zeros(12)])

    def estimate(self, state, q, values):
        """(x̂̇ = J q̇_f, x̃ = 0, q̇_f) at this tick."""
        _, qdot_f, _ = backward_difference_step(
            q, values[:6], values[6:], self.b, self.a, self.time_step)
        return matvec(state.J, qdot_f), self._zero6, qdot_f

    def step(self, state, q, values, estimate, F, f_hat):
        _, _, delay_line = backward_difference_step(
            q, values[:6], values[6:], self.b, self.a, self.time_step)
        return np.concatenate([q, delay_line])


class BackwardDifferenceVelocity(LeafSystem):
    """Joint velocity by backward difference (3.64) and a Butterworth low-pass.

        q̇_bd(kT) = [q(kT) − q((k−1)T)] / T                            (3.64)
        q̇_f = H(z) q̇_bd per joint, H the 2nd-order Butterworth low-pass at
              cutoff_hz (100 Hz in the thesis), butterworth2_coefficients
        x̂̇ = J(q) q̇_f,    x̃ ≡ 0

    The thesis' "backwards difference controller" is its observer-controller
    with x̂̇ replaced by this filtered velocity (Sec. 3.5.2, 4.3.1). It leaves x̃
    undefined for it; with no position estimate there is no estimation error,
    so x̃ ≡ 0: the robust term −k_i x̃ of (4.4) vanishes and the controller runs
    (3.8)/(4.4) with x̂̇ = J q̇_f. The filter is the transposed direct form II,
    per joint: q̇_f = b0 u + s1, s1⁺ = b1 u − a1 q̇_f + s2, s2⁺ = b2 u − a2 q̇_f
    (u = q̇_bd). State: the previous measurement q((k−1)T) and the delay line
    (s1, s2). Initial state (an initialization event): at rest at
    q_measured(0), i.e. q((−1)T) = q(0) and s1 = s2 = 0. Equivalent to Drake's
    DiscreteDerivative followed by a discrete LinearSystem; one LeafSystem here
    so that it is a drop-in replacement of the VelocityObserver's ports.

    .. pydrake_system::
        name: BackwardDifferenceVelocity
        input_ports:
        - q_measured
        - opspace
        output_ports:
        - qdot_filtered
        - qdot_backward_difference
        - xdot_hat
        - x_tilde

    Timing (updates every `time_step`, 1 ms): like the observer's, the outputs
    are computed from the state and the CURRENT measurement q_k (direct
    feedthrough of q_measured, and of opspace for xdot_hat), so the controller
    at t_k gets the velocity of t_k with no extra sample of lag; the update
    stores q_k and advances the delay line. The estimate still lags: the
    difference (3.64) is the mean velocity over [t_k−1, t_k] (T/2 behind the
    velocity at t_k), and the filter adds its group delay, at low frequencies
    (√2/ω_c)·πf_cT/tan(πf_cT) = 2.18 ms for 100 Hz at 1 kHz.
    """

    def __init__(self, *, time_step, cutoff_hz):
        super().__init__()
        source = BackwardDifferenceSource(cutoff_hz=cutoff_hz,
                                          time_step=time_step,
                                          owner="BackwardDifferenceVelocity")
        self._time_step, self._b, self._a = source.time_step, source.b, source.a
        self._cutoff_hz = source.cutoff_hz

        self._q_port = self.DeclareVectorInputPort("q_measured", 6)
        self._opspace_port = self.DeclareAbstractInputPort(
            "opspace", opspace_value())
        self._q_previous_index = self.DeclareDiscreteState(6)
        self._filter_index = self.DeclareDiscreteState(12)  # [s1; s2]
        self.DeclareInitializationUnrestrictedUpdateEvent(self._Initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._time_step, offset_sec=0.0, update=self._Update)

        q_ticket = self.input_port_ticket(self._q_port.get_index())
        # backward_difference_step of this tick, once for outputs and update.
        self._step = self.DeclareCacheEntry(
            "backward difference step", ValueProducer(
                allocate=lambda: AbstractValue.Make(None), calc=self._CalcStep),
            {self.xd_ticket(), q_ticket})
        self._qdot_filtered_port = self.DeclareVectorOutputPort(
            "qdot_filtered", 6, self._CalcFiltered,
            prerequisites_of_calc={self.xd_ticket(), q_ticket})
        self._qdot_bd_port = self.DeclareVectorOutputPort(
            "qdot_backward_difference", 6, self._CalcBackwardDifference,
            prerequisites_of_calc={self.xd_ticket(), q_ticket})
        self._xdot_hat_port = self.DeclareVectorOutputPort(
            "xdot_hat", 6, self._CalcXdotHat,
            prerequisites_of_calc={
                self.xd_ticket(), q_ticket,
                self.input_port_ticket(self._opspace_port.get_index())})
        self._x_tilde_port = self.DeclareVectorOutputPort(
            "x_tilde", 6, self._CalcXTilde,
            prerequisites_of_calc={self.nothing_ticket()})

    def time_step(self):
        return self._time_step

    def cutoff_hz(self):
        return self._cutoff_hz

    def filter_coefficients(self):
        """(b, a) of butterworth2_coefficients(cutoff_hz, time_step)."""
        return self._b.copy(), self._a.copy()

    def get_input_port_q_measured(self):
        return self._q_port

    def get_input_port_opspace(self):
        return self._opspace_port

    def get_output_port_qdot_filtered(self):
        return self._qdot_filtered_port

    def get_output_port_qdot_backward_difference(self):
        return self._qdot_bd_port

    def get_output_port_xdot_hat(self):
        return self._xdot_hat_port

    def get_output_port_x_tilde(self):
        return self._x_tilde_port

    def q_previous_state_index(self):
        return self._q_previous_index

    def filter_state_index(self):
        """Discrete-state group [s1 (6); s2 (6)] of the filter's delay line."""
        return self._filter_index

    def _CalcStep(self, context, value):
        value.set_value(backward_difference_step(
            self._q_port.Eval(context),
            context.get_discrete_state(self._q_previous_index).value(),
            context.get_discrete_state(self._filter_index).value(), self._b,
            self._a, self._time_step))

    def _CalcBackwardDifference(self, context, output):
        output.SetFromVector(self._step.Eval(context)[0])

    def _CalcFiltered(self, context, output):
        output.SetFromVector(self._step.Eval(context)[1])

    def _CalcXdotHat(self, context, output):
        state, _ = _measurement(self._q_port, self._opspace_port, context,
                                "BackwardDifferenceVelocity")
        output.SetFromVector(matvec(state.J,
                                    self._qdot_filtered_port.Eval(context)))

    def _CalcXTilde(self, context, output):
        output.SetFromVector(np.zeros(6))

    def _Initialize(self, context, state):
        discrete = state.get_mutable_discrete_state()
        discrete.set_value(self._q_previous_index, self._q_port.Eval(context))
        discrete.set_value(self._filter_index, np.zeros(12))

    def _Update(self, context, discrete_state):
        discrete_state.set_value(self._filter_index, self._step.Eval(context)[2])
        discrete_state.set_value(self._q_previous_index,
                                 self._q_port.Eval(context))
