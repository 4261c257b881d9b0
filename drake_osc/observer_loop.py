"""The chapter 3–4 closed loop: velocity source + observer-controller.

    q_measured ─► OperationalSpaceDynamics ─► opspace ─┬─► VelocityObserver ──┐ x̂̇, x̃
                                                        │  (or BackwardDifference)
                                                        └─► ObserverController ◄┘
                                                               │ F (latched) ─► observer
                                                               └ Γ = JᵀF ─► station actuation
"""

import dataclasses as dc

# (3.62): the observer-controller's gains [1/s]; (4.34): k_i; (3.63)/(4.35): the
# backward-difference controller's gains.
OC_K_ND = [220.0, 220.0, 220.0, 66.0, 66.0, 66.0]
OC_K = [200.0, 200.0, 200.0, 60.0, 60.0, 60.0]
OC_K_S = [180.0, 180.0, 180.0, 54.0, 54.0, 54.0]
ROC_K_I = [2000.0, 2000.0, 2000.0, 3000.0, 3000.0, 3000.0]
BD_K_ND = [20.0, 20.0, 20.0, 12.0, 12.0, 12.0]
BD_K_S = [90.0, 90.0, 90.0, 30.0, 30.0, 30.0]

VELOCITY_SOURCES = ("observer", "backward_difference")
INTEGRATORS = ("rk4", "euler")
ESTIMATION_ERRORS = ("linearized", "exact")


@dc.dataclass
class ObserverController:
    """Gains and options of the ch. 3 / ch. 4 loop (diagonal gains, 6-vectors,
    [x y z φx φy φz], in 1/s as the thesis).

    velocity_source: "observer" (3.3)–(3.4)/(4.1)–(4.2) or "backward_difference"
      (3.64) + a 2nd-order Butterworth low-pass at filter_cutoff_hz.
    k_nd, k_s: controller gains (3.8)–(3.11); k: observer gain (3.3);
    k_i: the robust terms +k_i x̃ in (4.2) and −k_i x̃ in (4.4) (zeros: ch. 3).
    integrator: "rk4" (Remark 8) or "euler" over each 1 ms tick.
    estimation_error: "linearized" x̃ = J(q)(q − q̂) (3.49), the thesis' choice,
      or "exact" x(q) − x̂(q̂) by forward kinematics.
    """
    velocity_source: str = "observer"
    k_nd: list[float] = dc.field(default_factory=lambda: list(OC_K_ND))
    k_s: list[float] = dc.field(default_factory=lambda: list(OC_K_S))
    k: list[float] = dc.field(default_factory=lambda: list(OC_K))
    k_i: list[float] = dc.field(default_factory=lambda: [0.0] * 6)
    integrator: str = "rk4"
    estimation_error: str = "linearized"
    filter_cutoff_hz: float = 100.0

    def validate(self):
        for name in ("k_nd", "k_s", "k", "k_i"):
            values = getattr(self, name)
            if len(values) != 6:
                raise ValueError(f"controller.{name} = {list(values)}: expected 6 "
                                 f"gains [x y z φx φy φz], got {len(values)}")
            if any(not v >= 0 for v in values):
                raise ValueError(f"controller.{name} = {list(values)}: gains must "
                                 "be >= 0")
        for name, allowed in (("velocity_source", VELOCITY_SOURCES),
                              ("integrator", INTEGRATORS),
                              ("estimation_error", ESTIMATION_ERRORS)):
            if getattr(self, name) not in allowed:
                raise ValueError(f"controller.{name} = {getattr(self, name)!r}: "
                                 f"allowed {allowed}")
        if not 0 < self.filter_cutoff_hz < 500:
            raise ValueError(f"controller.filter_cutoff_hz = {self.filter_cutoff_hz}"
                             ": allowed (0, 500) Hz (below Nyquist at 1 kHz)")
