# Ch. 9 with the remedy for the friction compensation in contact (NOT the
# thesis' printed controller; ch9_adaptive is that). Measured in
# examples/ch9_adaptation_in_contact.py: compensating the TRUE Coulomb +
# static friction by sgn(qhd) (or by sgn(qd_d)) breaks the ch. 9 contact,
# compensating the viscous part alone does not, and a standstill band on the
# sign restores it (the study's fixed_truth_* rows). Five changes, each a
# configuration of the library:
#  * friction.law desired: ch. 7's (7.43), the viscous column at qd_d;
#  * friction.sign_velocity desired: the Coulomb and Stribeck columns at
#    qd_d = J^-1 xd_d too (noise-free: no flip on estimate noise);
#  * friction.sign_standstill_rad_s 0.02: those columns 0 for a joint meant
#    to be still (Remark 13's standstill applied to the compensation; twice
#    the observed velocity's noise at rest, ~0.01 rad/s);
#  * friction.sign_ramp_rad_s 0.05: those columns rise linearly from 0 at
#    0.02 rad/s to +/-1 at 0.07 rad/s instead of stepping (a smooth
#    compensation, the thesis' ref. [34]). Judged by a rule fixed before
#    its rows ran (ramp_finding): python
#    examples/ch9_adaptation_in_contact.py --replicates 3 --duration 15
#    --only desired_standstill desired_standstill_ramp --set
#    "controller.k=[108,108,108,64,64,64]" prints "the ramp helps" (in
#    contact 95.0 -> 96.8 %, std 7.06 -> 4.77 N, min -218.7 -> -141.5 N);
#    the min target (-44 N) is still not met;
#  * the observer's orientation gain k 32 -> 64 /s: with its friction
#    compensated, the wrist's observer mode is unstable at the thesis' 32
#    (drake-osc stability ch9_adaptive --arm-axes all: rho 1.005 at 26 Hz;
#    the boundary is k = 42.4 /s, so 64 has a 1.5x margin). 85 /s, the 2x
#    margin, screened worse in contact over three replicates: python
#    examples/ch9_adaptation_in_contact.py --only desired_standstill
#    --replicates 3 --set "controller.k=[108,108,108,85,85,85]" (and 64).
# Otherwise as ch9_adaptive (its header): the ch. 8 parallel force/motion
# controller (observed velocity, damping
# control on impact) with the ch. 5 friction adaptation (5.53); Figs. 9.1-9.2,
# Table 9.1. Gains (9.31) = (8.45); K_ad = 500, tau_dec = 1, theta_hat(0) = 0.
# The rest as ch8_oc_damping:
# Thesis: (8.1)-(8.15), task of Sec. 8.4: force control along Z with
# f_d = -10 N (the tool presses with 10 N), sigma_F = diag(1, 1, 0.1),
# sigma_M = I (8.43)-(8.44), the XY circle (8.42): 50 mm, 0.2 Hz
# (sin(0.4 pi t)), constant orientation; gains (8.45).
# Task set-up the thesis does not give (drake_osc choices, see
# drake_osc/run/force_motion.py and systems/impact.py): the tool tip starts 5 mm above a
# hard surface (the station's defaults: a point contact of 1e7 N/m, the Hertz
# stiffness of the 5 mm steel tip on aluminium at 10 N, Coulomb friction 0.2) and approaches it in free motion, its reference descending along -Z
# at 10 mm/s, until the F/T force exceeds 5 N; then damping control
# (8.46)-(8.47) until the bounces are over, then force/motion control through
# the sigmoid (8.49)-(8.51).
# Plant step 0.0625 ms (station.builder.CONTACT_PLANT_TIME_STEP_S), as
# ch8_oc_damping (its comment: the coarsest step its halving converges at).
# Its own halving converges there over replicates: python
# examples/plant_step_halving.py ch9_adaptive_desired_sign --replicates 5
# --steps-ms 0.0625 0.03125 prints "0.0625 -> 0.03125 ms: ... over
# replicates: converged" (in contact 96.8 -> 96.5 %, std 5.41 -> 5.58 N,
# min -144.7 -> -147.2 N; at 552baeb). Without the sign ramp it did not
# (force std and min moved more than the replicates' chaos).
description: >-
  Ch. 9 adaptive force/motion control with the contact remedy: ch. 7's law, the friction's sign at the desired velocity with a standstill band and a ramp, the wrist observer gain from the stability analysis (not the thesis' printed controller).
duration_s: 15.0
station:
  plant_time_step_s: 6.25e-05
  friction:
    preset: thesis
  force_sensor:
    # The JR3's compliance along the tool axis: k of the order of JR3/ATI
    # catalogue values for sensors of this size (1e7-5e7 N/m, recalled; not
    # checked against a data sheet here), 2 % structural damping
    # (c = 2 zeta sqrt(k m), m = 0.5 kg tool); needs h < 2 sqrt(m/k) = 0.32 ms.
    axial_stiffness_N_per_m: 2.0e7
    axial_damping_N_s_per_m: 126.0
  surface:
    enabled: true
    # Tool-tip height at DEFAULT_INITIAL_Q from the model (0.5074757323 m) minus
    # the 5 mm gap (tests/test_force_motion.py recomputes it).
    height_m: 0.5024757323
    center_xy_m: [0.596, -0.150]
trajectory:
  amplitude_m: 0.05
  frequency_hz: 0.2
  axes: xy
metrics:
  error_window_s: [7.5, -1.0]
controller: !ForceMotionController
  velocity_source: observer
  k_nd: [120, 120, 120, 35, 35, 35]
  k: [108, 108, 108, 64, 64, 64]
  k_s: [97, 97, 97, 30, 30, 30]
  k_i: [2000, 2000, 2000, 3000, 3000, 3000]
  # Ch. 8 runs ch. 4's robust observer (Sec. 8.2.1 "as with before"), which
  # the thesis integrated by Euler (Remark 10).
  integrator: euler
  desired_force_P: {times_s: [0.0], values_N: [[0.0, 0.0, -10.0]]}
  sigma_F: [1.0, 1.0, 0.1]
  sigma_M: [1.0, 1.0, 1.0]
  damping_enabled: true
  friction:
    law: desired
    sign_velocity: desired
    sign_standstill_rad_s: 0.02
    sign_ramp_rad_s: 0.05
    K_ad: [500.0]
    decay: 1.0
