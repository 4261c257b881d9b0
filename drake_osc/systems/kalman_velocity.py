"""Joint velocity by a steady-state Kalman filter on a constant-acceleration
kinematic model per joint, its noise set by the encoder quantization.

Math in functions (constant_acceleration_model, steady_state_kalman_gain,
kalman_correct, kalman_predict), wiring in KalmanVelocity. SI units.
"""

import math

import numpy as np
from pydrake.math import DiscreteAlgebraicRiccatiEquation

from drake_osc.common import validation
from drake_osc.systems.joint_velocity_source import (ACCELERATION_SCALE_RAD_S2,
                                                     ACCELERATION_TIME_S,
                                                     JointVelocitySource,
                                                     per_joint,
                                                     quantization_variance)

def jerk_spectral_density(acceleration_scale, acceleration_time):
    """q = a²/τ [rad²/s⁵]: the white jerk whose integral, the acceleration (a
    random walk), changes by a (one standard deviation) in τ: E[Δa²] = q τ."""
    return np.asarray(acceleration_scale, dtype=float) ** 2 / acceleration_time


def constant_acceleration_model(time_step, jerk_psd):
    """(A, C, Q) of one joint's x = [q, q̇, q̈] over one tick T, white jerk of
    spectral density q (the exact discretization):

        A = [[1, T, T²/2], [0, 1, T], [0, 0, 1]],   C = [1, 0, 0]
        Q = q [[T⁵/20, T⁴/8, T³/6], [T⁴/8, T³/3, T²/2], [T³/6, T²/2, T]]
    """
    return integrator_chain_model(time_step, jerk_psd, 3)


def integrator_chain_model(time_step, noise_psd, order):
    """(A, C, Q) of one joint's x = [q, q̇, …] (`order` states) over one tick
    T, its highest derivative driven by white noise of spectral density q
    (the exact discretization): A_ij = T^(j−i)/(j−i)!, C = [1, 0, …],
    Q_ij = q T^(2n−1−i−j) / ((n−1−i)! (n−1−j)! (2n−1−i−j)), n = order.
    order 3 is constant_acceleration_model; order 2 the constant-velocity
    model, [[T³/3, T²/2], [T²/2, T]] q."""
    n, T = order, time_step
    f = math.factorial
    A = np.array([[T ** (j - i) / f(j - i) if j >= i else 0.0
                   for j in range(n)] for i in range(n)])
    C = np.eye(1, n)
    Q = noise_psd * np.array([
        [T ** (2 * n - 1 - i - j) / (f(n - 1 - i) * f(n - 1 - j)
                                     * (2 * n - 1 - i - j))
         for j in range(n)] for i in range(n)])
    return A, C, Q


def steady_state_kalman_gain(time_step, noise_psd, measurement_variance,
                             order=3):
    """The limit K (`order`-vector) of the Kalman gain of
    integrator_chain_model (order 3: constant_acceleration_model, q the jerk
    PSD) with measurement variance r: P⁻ solves the filter's DARE
    P⁻ = A P⁻Aᵀ − A P⁻Cᵀ(C P⁻Cᵀ + r)⁻¹ C P⁻Aᵀ + Q (Drake's
    DiscreteAlgebraicRiccatiEquation of (Aᵀ, Cᵀ, Q, r)), K = P⁻Cᵀ/(C P⁻Cᵀ + r).

    Solved in the scaled state S x, S = diag(1, T, T², …), divided by r (Ã
    has entries 1/(j−i)!, Q̃ = qT^(2n−1)/r · const), because Q spans
    T⁵…T (1e-15…1e-3) and r is 1e-9 rad²: unscaled the DARE is
    ill-conditioned. K = S⁻¹ K̃.
    """
    T = time_step
    A, C, Q_unit = integrator_chain_model(1.0, 1.0, order)
    Q = Q_unit * (noise_psd * T ** (2 * order - 1) / measurement_variance)
    P = DiscreteAlgebraicRiccatiEquation(A.T, C.T, Q, np.eye(1))
    K_scaled = (P @ C.T / (C @ P @ C.T + 1.0)).ravel()
    return K_scaled / T ** np.arange(order)


def kalman_correct(x_prior, q, K):
    """x_{k|k} = x_{k|k−1} + K (q_k − x_{k|k−1}[0]); x: (3, n) rows q, q̇, q̈,
    K: (3, n) one column per joint."""
    return x_prior + K * (q - x_prior[0])


def kalman_predict(x_posterior, time_step):
    """x_{k+1|k} = A x_{k|k} (no input: the jerk is the unknown noise)."""
    T = time_step
    q, qd, qdd = x_posterior
    return np.array([q + T * qd + 0.5 * T * T * qdd, qd + T * qdd, qdd])


def validated_noise_and_gains(owner, time_step, counts_per_radian,
                              noise_std_counts, scale, acceleration_time,
                              psd_rule, order):
    """(r, q, K) of a per-joint steady-state filter, its constructor
    arguments checked (validation, fields named `owner`.<name>): r the
    quantization_variance, q = psd_rule(a, τ) from scale = (name, a) [rad/s²]
    and τ = acceleration_time [s], K (order, 6) the steady_state_kalman_gain
    columns."""
    counts = validation.real_vector(f"{owner}.counts_per_radian",
                                    counts_per_radian, 6, above=0.0,
                                    units="1/rad")
    noise = validation.finite_real(f"{owner}.noise_std_counts",
                                   noise_std_counts, at_least=0.0)
    name, value = scale
    a = validation.real_vector(f"{owner}.{name}", per_joint(value), 6,
                               above=0.0, units="rad/s²")
    tau = validation.finite_real(f"{owner}.acceleration_time",
                                 acceleration_time, above=0.0, units="s")
    r = quantization_variance(counts, noise)
    q = psd_rule(a, tau)
    K = np.column_stack([steady_state_kalman_gain(time_step, qj, rj, order)
                         for qj, rj in zip(q, r)])
    return r, q, K


class KalmanVelocity(JointVelocitySource):
    """Joint velocity from a per-joint Kalman filter on x = [q, q̇, q̈]:

        x_{k+1} = A x_k + w_k,  q_k = C x_k + v_k    (constant_acceleration_model)
        x_{k|k} = x_{k|k−1} + K (q_k − q_{k|k−1}),   q̇̂_k = x_{k|k}[1]
        x_{k+1|k} = A x_{k|k},                        x̂̇ = J(q_k) q̇̂_k,  x̃ ≡ 0

    Noise: measurement r_j = Δ_j²/12 + (σ Δ_j)², Δ_j = one count of joint j
    (1/counts_per_radian), the variance of the rounding error, uniform in
    ±Δ/2, plus the encoder's white noise σ counts (zero on the PUMA model).
    Process: white jerk of spectral density q = a²/τ (jerk_spectral_density):
    the acceleration, a random walk, may change by a = acceleration_scale in
    τ = acceleration_time. Why that rule: the filter's only tuning is the
    ratio q/r, i.e. its bandwidth (≈ (q/(rT))^{1/6}: 240–280 rad/s,
    38–45 Hz with the defaults); what limits the joint acceleration's rate
    of change in these loops is not the slow circle (≤ 0.3 rad/s² at 1 Hz)
    but the controller's response to friction and stiction, which moves the
    acceleration by a few rad/s² within its time constant (1/k_nd ≈ 5 ms at the ch. 3/4 gains); the
    defaults a = 2 rad/s², τ = 10 ms say that.

    Gain: the steady-state (Riccati-limit) gain, steady_state_kalman_gain,
    not the time-varying one: the model and the noise are time-invariant, the
    initial state (q_0 ± Δ/2, at rest) is known to the noise level, and the
    time-varying gain reaches the limit within a few filter time constants
    (tens of ms); the steady-state filter costs a multiply-add per state.

    Timing: updates every `time_step` (1 ms); qdot_hat and xdot_hat at t_k are
    the corrected estimate with q_k (a direct feedthrough from q_measured, as
    the backward difference), the state is the prediction x_{k+1|k}, set at
    t_k. Initial state (initialization event): x_{0|−1} = [q_0, 0, 0], at rest.

    .. pydrake_system::
        name: KalmanVelocity
        input_ports:
        - q_measured
        - opspace
        output_ports:
        - qdot_hat
        - xdot_hat
        - x_tilde
    """

    def __init__(self, *, time_step, counts_per_radian, noise_std_counts=0.0,
                 acceleration_scale=ACCELERATION_SCALE_RAD_S2,
                 acceleration_time=ACCELERATION_TIME_S):
        owner = "KalmanVelocity"
        super().__init__(owner, time_step=time_step, state_size=18,
                         depends_on_q=True)
        self._r, self._q_psd, self._K = validated_noise_and_gains(
            owner, self.time_step(), counts_per_radian, noise_std_counts,
            ("acceleration_scale", acceleration_scale), acceleration_time,
            jerk_spectral_density, order=3)

    def gain(self):
        """K, (3, 6): one steady-state gain column [K_q, K_q̇, K_q̈] per joint."""
        return self._K.copy()

    def measurement_variance(self):
        return self._r.copy()

    def jerk_psd(self):
        return self._q_psd.copy()

    def initial_state(self, q):
        return np.concatenate([q, np.zeros(12)])

    def estimate(self, s, q):
        return kalman_correct(s.reshape(3, 6), q, self._K)[1]

    def step(self, s, q, context=None):
        return kalman_predict(kalman_correct(s.reshape(3, 6), q, self._K),
                              self.time_step()).ravel()
