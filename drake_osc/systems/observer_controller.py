"""Operational-space controllers of Xia (2007).

ObserverBasedController: the observer-based controller of chapters 3–5 ((3.8),
(4.4), (5.21)); the control law is the pure function observer_based_control_law.
SI units (m, rad, s, N, N m).
"""

from typing import NamedTuple

import numpy as np

from drake_osc.common import validation
from drake_osc.kernels import laws
from drake_osc.systems.task_space_controller import TaskSpaceController


class ObserverBasedCommand(NamedTuple):
    """One tick of (3.8)/(4.4): F [N, N m], Γ = JᵀF [N m], e (3.1) [m, rad]."""

    F: np.ndarray
    Gamma: np.ndarray
    e: np.ndarray


def observer_based_control_law(state, reference, xdot_hat, x_tilde, f_hat, k_s,
                               k_nd, k_i):
    """ObserverBasedCommand(F, Γ, e) of the observer-based controller at one tick.

        e = x_d − x = [p_d − p; e_ori(R, R_d)]                   (3.1), (3.58)
        η_p = ẋ_d + k_s e − x̂̇                                   (3.10)
        w_e = Λ[ẍ_d + k_s(ẋ_d − x̂̇)] + Ψ(x, x̂̇)(ẋ_d + k_s e) + p + f̂  (3.11)/(5.24)
        F = (k_s + k_nd) η_p + w_e − k_i x̃                        (3.8)/(4.4)
        Γ = Jᵀ F

    state: the OperationalSpaceState at the measured q; reference: x_d and its
    derivatives, an OperationalReference (p_WEd, R_WEd, xdot_d, xddot_d);
    gains: 6-vectors (diagonal).
    Ψ(x, x̂̇)(ẋ_d + k_s e) is state.psi_times, the symmetric form of (A.3).
    """
    p_WEd, R_WEd, xd_dot, xd_ddot = reference
    xd_dot = np.asarray(xd_dot, dtype=float)
    e, v_ref = laws.observer_law_errors(state.p_WE, state.R_WE,
                                        np.asarray(p_WEd, dtype=float),
                                        np.asarray(R_WEd, dtype=float),
                                        xd_dot, k_s)
    F, Gamma = laws.observer_law_force(
        state.Lambda, state.p, state.J, e, v_ref, xd_dot,
        np.asarray(xd_ddot, dtype=float), xdot_hat, x_tilde, f_hat,
        state.psi_times(xdot_hat, v_ref), k_s, k_nd, k_i)
    return ObserverBasedCommand(F, Gamma, e)


class ObserverBasedController(TaskSpaceController):
    """The observer-based operational-space tracking controller.

        e = x_d − x (3.1), x = x(q_measured), orientation part (3.58)
        η_p = ẋ_d + k_s e − x̂̇                                          (3.10)
        w_e = Λ[ẍ_d + k_s(ẋ_d − x̂̇)] + Ψ(x, x̂̇)(ẋ_d + k_s e) + p (+ f̂)   (3.11)
        F = (k_s + k_nd) η_p + w_e − k_i x̃                      (3.8)/(4.4)/(5.21)
        Γ = Jᵀ F

    k_s, k_nd, k_i: diagonal gains as 6-vectors [x y z φx φy φz]. k_i = 0 is
    chapter 3 (3.8), k_i ≠ 0 chapter 4 (4.4); f̂ (the friction estimate J⁻ᵀτ̂_f
    of (5.20), compensated as in (5.24)) is zero when `f_hat` is not connected.
    x̂̇ and x̃ come from a VelocityObserver (or a BackwardDifferenceVelocity,
    whose x̃ ≡ 0); x_d, ẋ_d, ẍ_d from the reference ports (a
    TaskReferenceSource), read at the tick time t_k. The law is
    observer_based_control_law; the ports, latch and timing shared with the
    other task-space controllers are TaskSpaceController's.

    .. pydrake_system::
        name: ObserverBasedController
        input_ports:
        - TaskSpaceController's inputs (opspace, X_WEd, xdot_d, xddot_d,
          xdot_hat, f_hat (optional))
        - x_tilde
        output_ports:
        - TaskSpaceController's outputs (F_command, actuation, tracking_error)

    Outputs: F_command = F of the current tick (the force the observer
    integrates with), actuation = Γ and tracking_error = e, latched.

    Timing: updates every `time_step` (1 ms). `actuation` and `tracking_error`
    are state: the torque computed from the samples at t_k appears at t_k+ and
    the station applies it after its command delay (one period by default).
    `F_command` is NOT latched: it is the law evaluated at the current tick
    (direct feedthrough of the inputs and the time), so the observer's update
    at t_k integrates (3.4) with the F of the same tick, as the thesis'
    sequential loop (observe, control, integrate) does. With a latched F the
    observer–controller pair would close an internal loop with a one-sample
    delay, x̂̇⁺ = x̂̇ − T(k_s + k_nd)Λ⁻¹ x̂̇⁻, which is unstable whenever
    T(k_s + k_nd)/λ_min(Λ) > 1: for the thesis' wrist gains (3.62), 120 N m
    s/rad over 0.11 kg m², it is 1.1 (tests/test_controllers.py). There is no
    algebraic loop: the observer's outputs do not depend on F_command.
    """

    def __init__(self, *, time_step, k_s, k_nd, k_i=None):
        super().__init__(time_step=time_step, F_command_feedthrough=True)
        owner = "ObserverBasedController"
        self._k_s = validation.task_gains(f"{owner}.k_s", k_s)
        self._k_nd = validation.task_gains(f"{owner}.k_nd", k_nd)
        self._k_i = validation.task_gains(f"{owner}.k_i",
                                          np.zeros(6) if k_i is None else k_i)
        self._x_tilde_port = self.DeclareVectorInputPort("x_tilde", 6)
        self.DeclareCommonOutputPorts()

    def gains(self):
        """{"k_s", "k_nd", "k_i"}: the diagonal gains (read-only 6-vectors)."""
        return {"k_s": self._k_s, "k_nd": self._k_nd, "k_i": self._k_i}

    def get_input_port_x_tilde(self):
        return self._x_tilde_port

    def CalcLaw(self, context):
        return observer_based_control_law(
            self.EvalOpspace(context), self.EvalReference(context),
            self.get_input_port_xdot_hat().Eval(context),
            self._x_tilde_port.Eval(context), self.EvalFHat(context),
            self._k_s, self._k_nd, self._k_i)
