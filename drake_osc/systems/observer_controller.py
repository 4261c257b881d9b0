"""Operational-space controllers of Xia (2007).

ObserverBasedController: the observer-based controller of chapters 3–5 ((3.8),
(4.4), (5.21)); the control law is the pure function observer_based_control_law.
SI units (m, rad, s, N, N m).
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_osc.math.opspace import pose_error
from drake_osc.systems.opspace_dynamics import eval_opspace, opspace_value


def _gain_vector(name, value):
    vector = np.asarray(value, dtype=float)
    if vector.shape != (6,):
        raise ValueError(
            f"ObserverBasedController: {name} = {np.asarray(value).tolist()} must "
            f"be 6 diagonal gains [x y z φx φy φz], got length {vector.size}")
    if not np.all(np.isfinite(vector) & (vector >= 0.0)):
        raise ValueError(f"ObserverBasedController: {name} = {vector.tolist()}: "
                         "each gain must be finite and >= 0")
    vector = vector.copy()
    vector.setflags(write=False)
    return vector


def observer_based_control_law(state, reference, xdot_hat, x_tilde, f_hat, k_s,
                               k_nd, k_i):
    """(F, Γ, e) of the observer-based controller at one tick.

        e = x_d − x = [p_d − p; e_ori(R, R_d)]                   (3.1), (3.58)
        η_p = ẋ_d + k_s e − x̂̇                                   (3.10)
        w_e = Λ[ẍ_d + k_s(ẋ_d − x̂̇)] + Ψ(x, x̂̇)(ẋ_d + k_s e) + p + f̂  (3.11)/(5.24)
        F = (k_s + k_nd) η_p + w_e − k_i x̃                        (3.8)/(4.4)
        Γ = Jᵀ F

    state: the OperationalSpaceState at the measured q; reference: x_d and its
    derivatives (p_WEd, R_WEd, xdot_d, xddot_d) as from
    CircleTrajectory.pose_and_derivatives(t); gains: 6-vectors (diagonal).
    Ψ(x, x̂̇)(ẋ_d + k_s e) is state.psi_times, the symmetric form of (A.3).
    """
    p_WEd, R_WEd, xd_dot, xd_ddot = reference
    e = pose_error(state.p_WE, state.R_WE, p_WEd, R_WEd)
    xd_dot = np.asarray(xd_dot, dtype=float)
    xd_ddot = np.asarray(xd_ddot, dtype=float)
    v_ref = xd_dot + k_s * e
    eta_p = v_ref - xdot_hat
    w_e = (state.Lambda @ (xd_ddot + k_s * (xd_dot - xdot_hat))
           + state.psi_times(xdot_hat, v_ref) + state.p + f_hat)
    F = (k_s + k_nd) * eta_p + w_e - k_i * x_tilde
    return F, state.J.T @ F, e


class ObserverBasedController(LeafSystem):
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
    whose x̃ ≡ 0); x_d(t) from `trajectory.pose_and_derivatives(t)`, evaluated
    at the tick time t_k. The law is observer_based_control_law.

    .. pydrake_system::
        name: ObserverBasedController
        input_ports:
        - opspace
        - xdot_hat
        - x_tilde
        - f_hat (optional)
        output_ports:
        - F_command
        - actuation
        - tracking_error

    Outputs: F_command = F of the current tick (the force the observer
    integrates with), actuation = Γ and tracking_error = e, latched.

    Timing: updates every `time_step` (1 ms). `actuation` and `tracking_error`
    are state: the torque computed from the samples at t_k appears at t_k+ and
    the station applies it after its command delay (one period by default).
    `F_command` is NOT latched: it is the law evaluated at the current tick
    (direct feedthrough of opspace, xdot_hat, x_tilde, f_hat and the time), so
    the observer's update at t_k integrates (3.4) with the F of the same tick,
    as the thesis' sequential loop (observe, control, integrate) does. With a
    latched F the observer–controller pair would close an internal loop with a
    one-sample delay, x̂̇⁺ = x̂̇ − T(k_s + k_nd)Λ⁻¹ x̂̇⁻, which is unstable
    whenever T(k_s + k_nd)/λ_min(Λ) > 1: for the thesis' wrist gains (3.62),
    120 N m s/rad over 0.11 kg m², it is 1.1 (tests/test_controllers.py). There
    is no algebraic loop: the observer's outputs do not depend on F_command.
    The law is computed once per tick in a cache entry that both the output
    and the update read. An initialization event (a discrete update, which
    Drake runs after the velocity sources' unrestricted-update initialization)
    latches the law at t = 0, so the first plant step does not start from zero
    torque.
    """

    def __init__(self, *, time_step, k_s, k_nd, trajectory, k_i=None):
        super().__init__()
        if not (isinstance(time_step, (int, float)) and np.isfinite(time_step)
                and time_step > 0):
            raise ValueError(f"ObserverBasedController: time_step = {time_step!r} "
                             "must be a finite number > 0 [s]")
        if not callable(getattr(trajectory, "pose_and_derivatives", None)):
            raise ValueError(
                "ObserverBasedController: trajectory must have a method "
                "pose_and_derivatives(t) -> (p_WEd, R_WEd, xdot_d, xddot_d), e.g. "
                f"a CircleTrajectory; got {type(trajectory).__name__}")
        self._time_step = float(time_step)
        self._k_s = _gain_vector("k_s", k_s)
        self._k_nd = _gain_vector("k_nd", k_nd)
        self._k_i = _gain_vector("k_i", np.zeros(6) if k_i is None else k_i)
        self._trajectory = trajectory
        self._zero6 = np.zeros(6)

        self._opspace_port = self.DeclareAbstractInputPort(
            "opspace", opspace_value())
        self._xdot_hat_port = self.DeclareVectorInputPort("xdot_hat", 6)
        self._x_tilde_port = self.DeclareVectorInputPort("x_tilde", 6)
        self._f_hat_port = self.DeclareVectorInputPort("f_hat", 6)

        self._law = self.DeclareCacheEntry(
            "observer-based control law (F, Γ, e)",
            ValueProducer(allocate=lambda: AbstractValue.Make((None, None, None)),
                          calc=self._CalcLaw),
            {self.time_ticket(), self._opspace_port.ticket(),
             self._xdot_hat_port.ticket(), self._x_tilde_port.ticket(),
             self._f_hat_port.ticket()})
        self._actuation_index = self.DeclareDiscreteState(6)
        self._error_index = self.DeclareDiscreteState(6)
        self.DeclareInitializationDiscreteUpdateEvent(self._Update)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self._time_step, offset_sec=0.0, update=self._Update)
        self._F_port = self.DeclareVectorOutputPort(
            "F_command", 6, self._CalcF, {self._law.ticket()})
        self._actuation_port = self.DeclareStateOutputPort(
            "actuation", self._actuation_index)
        self._error_port = self.DeclareStateOutputPort(
            "tracking_error", self._error_index)

    def time_step(self):
        return self._time_step

    def gains(self):
        """{"k_s", "k_nd", "k_i"}: the diagonal gains (read-only 6-vectors)."""
        return {"k_s": self._k_s, "k_nd": self._k_nd, "k_i": self._k_i}

    def get_input_port_opspace(self):
        return self._opspace_port

    def get_input_port_xdot_hat(self):
        return self._xdot_hat_port

    def get_input_port_x_tilde(self):
        return self._x_tilde_port

    def get_input_port_f_hat(self):
        return self._f_hat_port

    def get_output_port_F_command(self):
        return self._F_port

    def get_output_port_actuation(self):
        return self._actuation_port

    def get_output_port_tracking_error(self):
        return self._error_port

    def _CalcLaw(self, context, value):
        state = eval_opspace(self._opspace_port, context,
                             "ObserverBasedController")
        f_hat = (self._f_hat_port.Eval(context)
                 if self._f_hat_port.HasValue(context) else self._zero6)
        value.set_value(observer_based_control_law(
            state, self._trajectory.pose_and_derivatives(context.get_time()),
            self._xdot_hat_port.Eval(context), self._x_tilde_port.Eval(context),
            f_hat, self._k_s, self._k_nd, self._k_i))

    def _CalcF(self, context, output):
        output.SetFromVector(self._law.Eval(context)[0])

    def _Update(self, context, discrete_state):
        _, Gamma, e = self._law.Eval(context)
        discrete_state.set_value(self._actuation_index, Gamma)
        discrete_state.set_value(self._error_index, e)
