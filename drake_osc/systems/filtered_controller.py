"""The adaptive operational-space controller with filtered velocity of Xia (2007),
chapter 6: the law (6.9) is the pure function filtered_velocity_adaptive_law,
the LeafSystem FilteredVelocityAdaptiveController only assembles it.

Equation numbers are the thesis'; SI units (m, rad, s, N, N m).

Printed typos read as follows (the Lyapunov argument (6.10)-(6.16) needs them so):
* (6.9) prints Ψ(x, x̂)(x̂ + r) and Λ(x)[ẍ_d + K_f ė]: the hats are on the filtered
  VELOCITY, Ψ(x, x̂̇)(x̂̇ + r) with x̂̇ + r = ẋ_d + K_f e. With the true velocity in
  place of x̂̇, (6.9) in Λẍ + Ψ(x, ẋ)ẋ + p + f = F (2.7) gives
  Λṙ = −Ψ(x, ẋ) r − kΛr + (f − f̂_f), the printed (6.14).
* (6.13)-(6.15) print W_jᵀ(q̇) J⁻¹ θ where J⁻ᵀ W_j(q̇) θ = f (2.8), (5.12) is meant;
  the adaptation (6.5), θ̂̇ = K_ad W_jᵀ J⁻¹ r, is the one that cancels
  rᵀ J⁻ᵀ W_j θ̃ in V̇ (friction_adapter.filtered_adaptation_step).
"""

from typing import NamedTuple

import numpy as np

from drake_osc.common import validation
from drake_osc.kernels import laws
from drake_osc.systems.task_space_controller import TaskSpaceController

OWNER = "FilteredVelocityAdaptiveController"


class FilteredAdaptiveCommand(NamedTuple):
    """One tick of (6.9): F [N, N m], Γ = JᵀF [N m], e (6.1) [m, rad],
    r (6.4) [m/s, rad/s]."""

    F: np.ndarray
    Gamma: np.ndarray
    e: np.ndarray
    r: np.ndarray


def filtered_velocity_adaptive_law(state, reference, xdot_filtered, f_hat, k, K_f):
    """(F, Γ, e, r) of the chapter 6 controller at one tick.

        e = x_d − x = [p_d − p; e_ori(R, R_d)]                    (6.1), (3.58)
        ė = ẋ_d − x̂̇,   x̂̇ = J(q) q̇_f (filtered)                         (6.3)
        r = ė + K_f e                                                    (6.4)
        F = Λ[ẍ_d + K_f ė] + kΛr + Ψ(x, x̂̇)(x̂̇ + r) + p + f̂_f             (6.9)
        Γ = Jᵀ F

    state: the OperationalSpaceState at the measured q; reference: an
    OperationalReference (p_WEd, R_WEd, xdot_d, xddot_d);
    xdot_filtered: x̂̇ = J q̇_f (BackwardDifferenceVelocity.xdot_hat); f_hat:
    f̂_f = J⁻ᵀ W_j(q̇_f) θ̂ (6.8) (zeros: no compensation); k: the scalar gain
    [1/s]; K_f: 6-vector (the diagonal of K_f) [1/s]. Ψ(x, x̂̇)(x̂̇ + r) is
    state.psi_times, the symmetric form of (A.3), as in the observer-based
    controller's Ψ(x, x̂̇)(ẋ_d + k_s e); x̂̇ + r = ẋ_d + K_f e.
    """
    p_WEd, R_WEd, xd_dot, xd_ddot = reference
    xdot_filtered = np.asarray(xdot_filtered, dtype=float)
    K_f = np.asarray(K_f, dtype=float)
    e, e_dot, r, psi_velocity = laws.filtered_law_errors(
        state.p_WE, state.R_WE, np.asarray(p_WEd, dtype=float),
        np.asarray(R_WEd, dtype=float), np.asarray(xd_dot, dtype=float),
        xdot_filtered, K_f)
    F, Gamma = laws.filtered_law_force(
        state.Lambda, state.p, state.J, np.asarray(xd_ddot, dtype=float),
        e_dot, r, state.psi_times(xdot_filtered, psi_velocity),
        np.asarray(f_hat, dtype=float), float(k), K_f)
    return FilteredAdaptiveCommand(F, Gamma, e, r)


class FilteredVelocityAdaptiveController(TaskSpaceController):
    """The adaptive operational-space controller with filtered velocity (ch. 6).

        e = x_d − x (6.1), x = x(q_measured), orientation part (3.58)
        ė = ẋ_d − x̂̇ (6.3),   x̂̇ = J(q) q̇_f, the filtered backward difference
        r = ė + K_f e                                                    (6.4)
        F = Λ[ẍ_d + K_f ė] + kΛr + Ψ(x, x̂̇)(x̂̇ + r) + p + f̂_f             (6.9)
        Γ = Jᵀ F

    k: scalar gain [1/s]; K_f: diagonal gain as a 6-vector [x y z φx φy φz]
    [1/s]. x̂̇ comes from a BackwardDifferenceVelocity (3.64) (its xdot_hat
    output), f̂_f = J⁻ᵀ W_j(q̇_f) θ̂ (6.7)-(6.8) from a FrictionAdapter with law
    "filtered" (6.5), whose K_f must be this K_f (r is shared); f̂_f is zero
    when `f_hat` is not connected (Sec. 6.4.1, "no friction compensation").
    x_d, ẋ_d, ẍ_d come from the reference ports (a TaskReferenceSource), read
    at the tick time t_k. The law is filtered_velocity_adaptive_law; the module
    doc lists the thesis' typos and how they are read; ports, latch and timing
    shared with the other task-space controllers are TaskSpaceController's.

    .. pydrake_system::
        name: FilteredVelocityAdaptiveController
        input_ports:
        - TaskSpaceController's inputs (opspace, X_WEd, xdot_d, xddot_d,
          xdot_hat, f_hat (optional))
        output_ports:
        - TaskSpaceController's outputs (F_command, actuation, tracking_error)
        - filtered_tracking_error

    Outputs, all latched state of the last update: F_command = F,
    actuation = Γ, tracking_error = e, filtered_tracking_error = r.

    Timing: updates every `time_step` (1 ms), offset 0; every output is state,
    so nothing feeds through (HasAnyDirectFeedthrough() is false): the torque
    computed from the samples at t_k (q_k, the filtered velocity of t_k, f̂_f
    from θ̂(t_(k−1))) appears at t_k+ and the station applies it after its
    command delay (one period by default), as on the hardware. Unlike
    ObserverBasedController, F_command is latched too: its feedthrough exists
    there only because the velocity observer integrates with the F of the same
    tick; this loop has no observer. An initialization event (a discrete
    update, which Drake runs after the backward difference's
    unrestricted-update initialization) latches the law at t = 0, so the first
    plant step does not start from zero torque.
    """

    def __init__(self, *, time_step, k, K_f):
        super().__init__(time_step=time_step, F_command_feedthrough=False)
        self._k = validation.finite_real(f"{OWNER}.k", k, above=0.0, units="1/s")
        self._K_f = validation.real_vector(f"{OWNER}.K_f", K_f, 6, above=0.0,
                                           units="1/s")
        self._r_index = self.DeclareDiscreteState(6)
        self.DeclareCommonOutputPorts()
        self._r_port = self.DeclareStateOutputPort(
            "filtered_tracking_error", self._r_index)

    def gains(self):
        """{"k": scalar, "K_f": read-only 6-vector}."""
        return {"k": self._k, "K_f": self._K_f}

    def get_output_port_filtered_tracking_error(self):
        return self._r_port

    def CalcLaw(self, context):
        return filtered_velocity_adaptive_law(
            self.EvalOpspace(context), self.EvalReference(context),
            self.get_input_port_xdot_hat().Eval(context), self.EvalFHat(context),
            self._k, self._K_f)

    def DoLatch(self, context, discrete_state, command, *, initializing):
        discrete_state.set_value(self._r_index, command.r)
