"""Joint velocity by Levant's second-order robust exact differentiator,
discretized for the 1 ms tick.

Math in functions (levant_step), wiring in LevantDifferentiator. SI units.
References: A. Levant, "Higher-order sliding modes, differentiation and
output-feedback control", Int. J. Control 76(9/10), 2003 (the differentiator
and its gains); M. Livne, A. Levant, "Proper discretization of homogeneous
differentiators", Automatica 50, 2014 (the Taylor term of the discrete form).
"""

import numpy as np

from drake_osc.common import validation
from drake_osc.systems.joint_velocity_source import (ACCELERATION_SCALE_RAD_S2,
                                                     ACCELERATION_TIME_S,
                                                     JointVelocitySource,
                                                     per_joint)

# Levant (2003) for n = 2, (λ2, λ1, λ0) of the z0, z1, z2 rows.
LEVANT_LAMBDA = (2.0, 1.5, 1.1)


def levant_step(z, q, L, time_step, lambdas=LEVANT_LAMBDA):
    """(z0, z1, z2) at t_{k+1} from z at t_k and the sample q_k, per joint
    (z: (3, n); L: n-vector, |q⃛| ≤ L):

        v0 = −λ2 L^{1/3} |z0 − q|^{2/3} sign(z0 − q) + z1
        v1 = −λ1 L^{1/2} |z1 − v0|^{1/2} sign(z1 − v0) + z2
        v2 = −λ0 L sign(z2 − v1)
        z0⁺ = z0 + T v0 + T²/2 z2,  z1⁺ = z1 + T v1,  z2⁺ = z2 + T v2

    (explicit Euler of Levant's differentiator plus the Taylor term T²/2 z2
    of the position row, Livne & Levant 2014, which keeps the discrete
    differentiator's accuracy on the sampling grid of order L T² for z1.)
    """
    z0, z1, z2 = z
    l2, l1, l0 = lambdas
    e0 = z0 - q
    v0 = -l2 * np.cbrt(L) * np.abs(e0) ** (2.0 / 3.0) * np.sign(e0) + z1
    e1 = z1 - v0
    v1 = -l1 * np.sqrt(L) * np.sqrt(np.abs(e1)) * np.sign(e1) + z2
    v2 = -l0 * L * np.sign(z2 - v1)
    T = time_step
    return np.array([z0 + T * v0 + 0.5 * T * T * z2, z1 + T * v1, z2 + T * v2])


class LevantDifferentiator(JointVelocitySource):
    """Joint velocity from Levant's second-order robust exact differentiator
    per joint (levant_step), q̇̂ = z1, x̂̇ = J(q_k) z1, x̃ ≡ 0:

        ż0 = −λ2 L^{1/3} |z0 − q|^{2/3} sign(z0 − q) + z1
        ż1 = −λ1 L^{1/2} |z1 − ż0|^{1/2} sign(z1 − ż0) + z2
        ż2 = −λ0 L sign(z2 − ż1),      (λ2, λ1, λ0) = (2, 1.5, 1.1)

    exact (z1 = q̇ after a finite time) for any q with |q⃛| ≤ L and no noise;
    with measurement noise |ε| its accuracy is |z1 − q̇| ≤ μ1 L^{1/3} ε^{2/3}
    (Levant 2003, μ1 a constant of the λ). Discretized by levant_step (Euler +
    the T²/2 Taylor term) at the 1 ms tick.

    Gain rule: L_j = jerk scale a/τ of joint j, the same acceleration scale a
    and time τ as the Kalman filter's process noise
    (joint_velocity_source: a = 2 rad/s², τ = 10 ms, L = 200 rad/s³): the
    smallest L for which the differentiator is exact on the loop's own
    motion, since the noise error grows as L^{1/3}. The quantization gives ε
    = Δ/2 (one count Δ), the encoder's white noise adds to it.

    Timing: updates every `time_step` (1 ms) with q_k; qdot_hat at t_k is the
    state z1_k, computed from the samples up to t_{k−1} (no direct
    feedthrough from q_measured; xdot_hat reads q_k only for J(q_k)), as in
    Levant's discrete differentiator. Initial state (initialization event):
    z = [q_0, 0, 0], at rest.

    .. pydrake_system::
        name: LevantDifferentiator
        input_ports:
        - q_measured
        - opspace
        output_ports:
        - qdot_hat
        - xdot_hat
        - x_tilde
    """

    def __init__(self, *, time_step,
                 lipschitz=ACCELERATION_SCALE_RAD_S2 / ACCELERATION_TIME_S):
        owner = "LevantDifferentiator"
        super().__init__(owner, time_step=time_step, state_size=18,
                         depends_on_q=False)
        self._L = validation.real_vector(f"{owner}.lipschitz",
                                         per_joint(lipschitz), 6, above=0.0,
                                         units="rad/s³")

    def lipschitz(self):
        """L per joint [rad/s³], the bound on |q⃛|."""
        return self._L.copy()

    def initial_state(self, q):
        return np.concatenate([q, np.zeros(12)])

    def estimate(self, s, q):
        return s[6:12]

    def step(self, s, q, context=None):
        return levant_step(s.reshape(3, 6), q, self._L,
                           self.time_step()).ravel()
