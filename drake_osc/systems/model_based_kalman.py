"""Joint velocity by a model-based Kalman filter: the nominal rigid-body
dynamics and the applied torque in the prediction, a fixed (steady-state)
gain, friction unmodelled. The fair counterpart of the model-based observer.

Math in functions (model_based_predict, friction_acceleration_scale), wiring
in ModelBasedKalmanVelocity. SI units.
"""

import numpy as np

from drake_osc.systems.joint_velocity_source import (ACCELERATION_TIME_S,
                                                     JointVelocitySource)
from drake_osc.systems.kalman_velocity import validated_noise_and_gains


def joint_acceleration(state, qdot, F):
    """q̈ = A(q)⁻¹[JᵀF − C(q, q̇)q̇ − g(q)] of the nominal model at state.q
    (an OperationalSpaceState), the torque Γ = JᵀF (2.3)."""
    return np.linalg.solve(state.A, state.J.T @ F - state.coriolis_times_qdot(qdot)
                           - state.g)


def model_based_predict(q, qdot, qddot, time_step):
    """(q⁻, q̇⁻) at t_{k+1} from the corrected (q, q̇) at t_k and the model's
    q̈ held over the tick: q⁻ = q + T q̇ + T²/2 q̈, q̇⁻ = q̇ + T q̈."""
    T = time_step
    return q + T * qdot + 0.5 * T * T * qddot, qdot + T * qddot


def acceleration_spectral_density(unmodelled_acceleration, acceleration_time):
    """q = a_u² τ [rad²/s³]: white acceleration whose velocity random walk,
    √(q τ) in τ, is the velocity error a_u τ that the unmodelled
    acceleration a_u builds in τ."""
    return np.asarray(unmodelled_acceleration, dtype=float) ** 2 \
        * acceleration_time


def friction_acceleration_scale(state, coulomb):
    """a_u,j = τ_C,j / A_jj(q) [rad/s²]: the joint acceleration of the
    largest unmodelled torque, the Coulomb friction `coulomb` [N m] (6; in
    the front end's "model_kalman", the robot description's identified
    friction: the PUMA's Table 5.2)."""
    return np.asarray(coulomb, dtype=float) / np.diag(state.A)


class ModelBasedKalmanVelocity(JointVelocitySource):
    """Joint velocity from a Kalman filter on x = [q, q̇] per joint whose
    prediction is the nominal dynamics driven by the applied torque:

        correct:  [q, q̇]_{k|k} = [q, q̇]_{k|k−1} + K (q_k − q_{k|k−1}),
                  q̇̂_k = q̇_{k|k},  x̂̇ = J(q_k) q̇̂_k,  x̃ ≡ 0
        predict:  q̈_k = A(q_k)⁻¹[J(q_k)ᵀF_k − C(q_k, q̇̂_k)q̇̂_k − g(q_k)]
                  q_{k+1|k} = q + T q̇ + T²/2 q̈_k,  q̇_{k+1|k} = q̇ + T q̈_k

    A, C, g: the nominal model (the controller's OperationalSpaceModel, as
    the observer's), at the measured q_k, held over the tick with F_k (the
    controller's force command of the same tick, as the observer integrates
    it). Friction is NOT modelled: it is the process noise, with the
    ±10 % parametric error.

    Noise: measurement r_j = Δ_j²/12 + (σ Δ_j)² (quantization, as
    KalmanVelocity). Process: white acceleration of spectral density
    q_j = a_u,j² τ, a_u,j = τ_C,j / A_jj(q_0) (friction_acceleration_scale:
    the Coulomb friction of Table 5.2 the model lacks, as an acceleration),
    τ = 10 ms: the velocity error the unmodelled friction builds in τ, a_u τ,
    is the noise's standard deviation over τ, √(q τ). At the ch. 3/4 start
    pose a_u = 1.2, 1.0, 2.7, 5.1, 3.4, 6.2 rad/s², a bandwidth
    (q/(rT))^{1/4} of 58–131 Hz.

    Gain: the steady-state gain of the constant-velocity model
    (steady_state_kalman_gain, order 2), i.e. the covariance is propagated
    with the kinematic part of the linearization only; the dynamics'
    Jacobian T ∂q̈/∂(q, q̇) (gravity stiffness and Coriolis over A, ≲ 0.05
    per tick here) is dropped: the model enters the prediction, not the
    gain. Not an EKF, say so: an EKF would re-solve the Riccati step each tick.

    Timing: updates every `time_step` (1 ms); qdot_hat and xdot_hat at t_k
    are the corrected estimate with q_k (direct feedthrough from q_measured,
    none from F_command: no algebraic loop with the controller); the update
    at t_k predicts with F_k. Initial state (initialization event):
    [q_0, 0], at rest.

    .. pydrake_system::
        name: ModelBasedKalmanVelocity
        input_ports:
        - q_measured
        - opspace
        - F_command
        output_ports:
        - qdot_hat
        - xdot_hat
        - x_tilde
    """

    def __init__(self, *, time_step, counts_per_radian, unmodelled_acceleration,
                 noise_std_counts=0.0, acceleration_time=ACCELERATION_TIME_S):
        owner = "ModelBasedKalmanVelocity"
        super().__init__(owner, time_step=time_step, state_size=12,
                         depends_on_q=True)
        self._r, self._q_psd, self._K = validated_noise_and_gains(
            owner, self.time_step(), counts_per_radian, noise_std_counts,
            ("unmodelled_acceleration", unmodelled_acceleration),
            acceleration_time, acceleration_spectral_density, order=2)
        self._F_port = self.DeclareVectorInputPort("F_command", 6)

    def get_input_port_F_command(self):
        return self._F_port

    def gain(self):
        """K, (2, 6): one steady-state gain column [K_q, K_q̇] per joint."""
        return self._K.copy()

    def acceleration_psd(self):
        return self._q_psd.copy()

    def measurement_variance(self):
        return self._r.copy()

    def initial_state(self, q):
        return np.concatenate([q, np.zeros(6)])

    def estimate(self, s, q):
        return s[6:] + self._K[1] * (q - s[:6])

    def step(self, s, q, context=None):
        innovation = q - s[:6]
        q_post = s[:6] + self._K[0] * innovation
        qdot_post = s[6:] + self._K[1] * innovation
        state = self.get_input_port_opspace().Eval(context)
        qddot = joint_acceleration(state, qdot_post,
                                   self._F_port.Eval(context))
        return np.concatenate(model_based_predict(q_post, qdot_post, qddot,
                                                  self.time_step()))
