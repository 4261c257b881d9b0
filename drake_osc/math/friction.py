"""Joint friction, math only: the thesis' model (2.5) and its regressor (5.13).

The math lives in numpy functions, vectorized over the joints:

- `stribeck_friction`: model (2.5)-(2.6),
  tau_f = tau_vis qd + [tau_cou + tau_sti exp(-tau_dec qd^2)] sgn(qd), sgn(0) = 0;
- `friction_regressor`: W_j(qd) of (5.13), so that tau_f = W_j(qd) theta with
  theta = [tau_vis; tau_cou; tau_sti] as in (5.12), (5.14);
- `elastoplastic_friction_step`: one fixed step of the proxy (bristle) stick-slip
  model that drake_osc.station.joint_friction.JointFriction applies to the
  simulated plant.

`FrictionParameters` holds the coefficients (one dataclass, units in the field
docs); the robot's named sets are drake_osc.station.joint_friction's presets.
"""

import dataclasses
import typing

import numpy as np

from drake_osc.common import validation
from drake_osc.kernels import joint_friction as kernels

# tau_dec [s^2/rad^2]: assumed known (the thesis, Sec. 5.2.2, uses 1 and
# gives no identified value).
DEFAULT_DECAY = 1.0


def _sgn(x):
    """sgn of (2.6): +1, 0, -1 (numpy's sign, with sgn(0) = 0)."""
    return np.sign(x)


def stribeck_level(qdot, coulomb, static, decay):
    """L(qd) = tau_cou + tau_sti exp(-tau_dec qd^2): the dry-friction magnitude.

    At rest this is the breakaway torque tau_cou + tau_sti; at speed it decays to
    tau_cou (the Stribeck effect of (2.5)).
    """
    qdot = np.asarray(qdot, dtype=float)
    return np.asarray(coulomb) + np.asarray(static) * np.exp(
        -np.asarray(decay) * qdot * qdot)


def stribeck_friction(qdot, viscous, coulomb, static, decay):
    """The thesis' friction model (2.5) with sgn of (2.6), per joint [N m].

    tau_f = tau_vis qd + [tau_cou + tau_sti exp(-tau_dec qd^2)] sgn(qd).

    Every argument broadcasts (a scalar `decay` applies to all joints). Note that
    at qd = 0 this static map is 0 whatever the load: it has no stiction. The
    truth-side system `JointFriction` sticks (see there).
    """
    qdot = np.asarray(qdot, dtype=float)
    return (np.asarray(viscous) * qdot
            + stribeck_level(qdot, coulomb, static, decay) * _sgn(qdot))


def friction_regressor(qdot, decay):
    """W_j(qd) of (5.13), n x 3n, so that tau_f = W_j(qd) theta (5.12).

    W_j = [diag(qd), diag(sgn qd), diag(sgn(qd) exp(-tau_dec qd^2))] and
    theta = [tau_vis; tau_cou; tau_sti] (5.14), see FrictionParameters.theta().
    `decay` (tau_dec, s^2/rad^2) is a scalar or an n-vector.
    """
    qdot = np.asarray(qdot, dtype=float).reshape(-1)
    s = _sgn(qdot)
    return np.hstack([
        np.diag(qdot),
        np.diag(s),
        np.diag(s * np.exp(-np.asarray(decay, dtype=float) * qdot * qdot)),
    ])


@dataclasses.dataclass
class FrictionParameters:
    """The coefficients of (2.5), one entry per joint (joint 1 first).

    No defaults for the coefficients (None until given; validate() names a
    missing one): a robot's friction is data, e.g. the PUMA 560's as
    identified in the thesis (station.joint_friction.friction_preset
    "thesis", from station.puma560.IDENTIFIED_*). tau_dec defaults to the
    assumed DEFAULT_DECAY.
    """

    # tau_vis: viscous coefficients [N m s/rad], >= 0.
    viscous: typing.Optional[list[float]] = None
    # tau_cou: Coulomb levels [N m], >= 0.
    coulomb: typing.Optional[list[float]] = None
    # tau_sti: static (Stribeck) excess over Coulomb [N m], >= 0; the breakaway
    # torque at rest is coulomb + static.
    static: typing.Optional[list[float]] = None
    # tau_dec: Stribeck decay [s^2/rad^2], > 0, the same for every joint.
    decay: float = DEFAULT_DECAY

    _UNITS = {"viscous": "N m s/rad", "coulomb": "N m", "static": "N m"}

    def theta(self) -> np.ndarray:
        """theta of (5.14): [tau_vis; tau_cou; tau_sti], a 3n vector."""
        return np.concatenate([np.asarray(self.viscous, dtype=float),
                               np.asarray(self.coulomb, dtype=float),
                               np.asarray(self.static, dtype=float)])

    def validate(self, prefix="FrictionParameters", num_joints=6) -> None:
        """Raises ValueError naming the field, the value and what is allowed:
        `num_joints` entries in each list, finite and >= 0; decay finite and
        > 0."""
        for name, unit in self._UNITS.items():
            if getattr(self, name) is None:
                raise ValueError(f"{prefix}.{name} is missing: {num_joints} "
                                 f"values >= 0 [{unit}], one per joint")
            validation.real_vector(f"{prefix}.{name}", getattr(self, name),
                                   num_joints, at_least=0.0, units=unit)
        validation.finite_real(f"{prefix}.decay", self.decay, above=0.0,
                               units="s^2/rad^2")


def bristle_gains(reflected_inertia, bristle_frequency_hz, bristle_damping_ratio):
    """Bristle stiffness K = m w_b^2 [N m/rad] and damping D = 2 zeta m w_b
    [N m s/rad] per joint, with w_b = 2 pi bristle_frequency_hz."""
    m = np.asarray(reflected_inertia, dtype=float)
    omega_b = 2.0 * np.pi * bristle_frequency_hz
    return m * omega_b**2, 2.0 * bristle_damping_ratio * m * omega_b


def elastoplastic_friction_step(q, qdot, proxy, *, viscous, coulomb, static, decay,
                                stiffness, damping):
    """One fixed step of the proxy (bristle) stick-slip model.

    With proxy position p, bristle stiffness K and damping D, per joint:

        tau_b  = K (q - p) + D qd                 bristle torque wanted
        L      = tau_cou + tau_sti exp(-tau_dec qd^2)
        tau_dry = clamp(tau_b, -L, L)
        tau_f  = tau_vis qd + tau_dry             friction torque, as in (2.4)
        p_next = q - (tau_dry - D qd) / K

    While |tau_b| <= L (sticking) p_next = p; while slipping the proxy is dragged
    so that K (q - p_next) + D qd = tau_dry. Returns (tau_f, p_next).
    """
    return kernels.elastoplastic_friction_step(
        np.asarray(q, dtype=float), np.asarray(qdot, dtype=float),
        np.asarray(proxy, dtype=float), viscous, coulomb, static, decay,
        stiffness, damping)
