"""Published PUMA 560 parameters, in one place, SI units.

Kinematics and dynamics are those of the Robotics Toolbox for Python 1.5.0,
``rtb.models.DH.Puma560()`` (Corke & Armstrong-Hélouvry, ICRA 1994, AKB86-derived):
standard (distal) DH, link i attached to DH frame i, every product of inertia zero.
tests/data/puma560_rtb_reference.json records RTB's values the tests compare
against; the encoder counts are S. Graves' (TAMU, 1990).

Two published inertias fail Drake's ``CouldBePhysicallyValid()`` check; the values
below are stand-ins that leave M(q) and g(q) unchanged or nearly so:

- link 1: m = 0 and I = diag(0, 0.35, 0). Only Iyy (about joint 1's axis) enters
  the dynamics and the COM sits on joint 1's axis, so we use m = 1 kg and
  I = diag(0.18, 0.35, 0.18): M(q) and g(q) are exactly unchanged.
- link 3: I = diag(0.066, 0.086, 0.0125) violates Ixx + Izz >= Iyy. We raise Izz to
  0.0205 kg m^2, which changes only M[0, 0], by at most 0.008 kg m^2 (< 0.5 %).
"""

import numpy as np

NUM_JOINTS = 6

# Standard DH: (d [m], a [m], alpha [rad]) per joint; all offsets 0.
DH_D = np.array([0.67183, 0.0, 0.15005, 0.4318, 0.0, 0.0])
DH_A = np.array([0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0])
DH_ALPHA = np.array([np.pi / 2, 0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, 0.0])

# Link masses [kg], COM in DH frame i [m], principal inertias about the COM with
# axes parallel to DH frame i [kg m^2]. Stand-ins for links 1 and 3 (see above).
LINK_MASS = np.array([1.0, 17.4, 4.8, 0.82, 0.34, 0.09])
LINK_MASS_PUBLISHED = np.array([0.0, 17.4, 4.8, 0.82, 0.34, 0.09])
LINK_COM = np.array([
    [0.0, 0.0, 0.0],
    [-0.3638, 0.006, 0.2275],
    [-0.0203, -0.0141, 0.070],
    [0.0, 0.019, 0.0],
    [0.0, 0.0, 0.0],
    [0.0, 0.0, 0.032],
])
LINK_INERTIA_DIAG = np.array([
    [0.18, 0.35, 0.18],
    [0.13, 0.524, 0.539],
    [0.066, 0.086, 0.0205],
    [1.8e-3, 1.3e-3, 1.8e-3],
    [0.3e-3, 0.4e-3, 0.3e-3],
    [0.15e-3, 0.15e-3, 0.04e-3],
])
LINK_INERTIA_DIAG_PUBLISHED = LINK_INERTIA_DIAG.copy()
LINK_INERTIA_DIAG_PUBLISHED[0] = [0.0, 0.35, 0.0]
LINK_INERTIA_DIAG_PUBLISHED[2] = [0.066, 0.086, 0.0125]

# Drives: motor inertia Jm [kg m^2] and gear ratio G (signed, as RTB). Drake adds
# Jm G^2 (the reflected rotor inertia) to the diagonal of M(q).
MOTOR_INERTIA = np.array([200e-6, 200e-6, 200e-6, 33e-6, 33e-6, 33e-6])
GEAR_RATIO = np.array([-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686])

# Motor-side friction of RTB (Corke & Armstrong-Hélouvry): viscous B [N m s/rad]
# and Coulomb Tc+ (qd > 0), Tc- (qd < 0) [N m]; reflected to the joint as
# viscous G^2 B and Coulomb |G| Tc.
MOTOR_VISCOUS = np.array([1.48e-3, 0.817e-3, 1.38e-3, 71.2e-6, 82.6e-6, 36.7e-6])
MOTOR_COULOMB_POSITIVE = np.array([0.395, 0.126, 0.132, 11.2e-3, 9.26e-3, 3.96e-3])
MOTOR_COULOMB_NEGATIVE = np.array(
    [-0.435, -0.071, -0.105, -16.9e-3, -14.5e-3, -10.5e-3])

# Joint limits [rad], RTB 1.5.0 (Wang & Chen 1991).
JOINT_LOWER_LIMIT = np.deg2rad([-160.0, -45.0, -225.0, -110.0, -100.0, -266.0])
JOINT_UPPER_LIMIT = np.deg2rad([160.0, 225.0, 45.0, 170.0, 100.0, 266.0])

# Peak joint torques [N m], the default torque saturation (configurable per
# scenario). RTB has no torque limits. Joint 2's 97 N m is RTB's Simulink motor
# limit (0.9 N m) times G2, the only sourced value; for joints 1 and 3 we ASSUME the
# same 0.9 N m motor limit (times |G|), and for the small wrist motors an ASSUMED
# 0.28 N m (times |G|).
PEAK_JOINT_TORQUE = np.array([56.0, 97.0, 48.0, 21.0, 20.0, 21.0])

# Encoder resolution [counts per degree of joint motion] (S. Graves, TAMU, 1990);
# equals 1000, 800, 1000, 1000, 1000, 500 counts per motor revolution times |G|/360.
ENCODER_COUNTS_PER_DEGREE = np.array([173.92, 239.59, 149.18, 211.21, 199.79, 106.51])

# Joint friction of model (2.5) as Xia identified it on this arm (thesis,
# Table 5.2), joint 1 first: tau_vis [N m s/rad], tau_cou [N m], tau_sti
# (the static excess over Coulomb) [N m]. The Stribeck decay tau_dec is not
# given there; math.friction.DEFAULT_DECAY (1 s^2/rad^2) is assumed.
IDENTIFIED_VISCOUS = (5.8, 3.7, 6.0, 0.1, 1.9, 0.7)
IDENTIFIED_COULOMB = (4.9, 4.8, 3.0, 1.0, 0.6, 1.2)
IDENTIFIED_STATIC = (4.1, 4.3, 0.6, 1.5, 0.4, 1.0)

# Named configurations [rad] (RTB).
QZ = np.zeros(6)
QR = np.array([0.0, np.pi / 2, -np.pi / 2, 0.0, 0.0, 0.0])
QS = np.array([0.0, 0.0, -np.pi / 2, 0.0, 0.0, 0.0])
QN = np.array([0.0, np.pi / 4, -np.pi, 0.0, np.pi / 4, 0.0])
