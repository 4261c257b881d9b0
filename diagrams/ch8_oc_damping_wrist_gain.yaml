# Ch. 8 as ch8_oc_damping (its header below), with the orientation observer
# gain the stability analysis recommends instead of the thesis' 32 /s (NOT the
# thesis' printed gains): `drake-osc stability ch8_oc_damping` prints "wrist
# observer (six axes, no joint friction, force_motion): stable for
# k_phi >= 42.4 /s; k_phi 32 /s is x0.75 of it"; below that limit the mode
# (26.4 Hz) is held only by the arm's joint friction. k_phi = 64 /s is 1.5x
# the limit, as in ch9_adaptive_desired_sign. At the converged plant step
# the thesis' gains do not meet issue 20's contact targets and these do, on
# the mean of three replicates (python examples/ch9_adaptation_in_contact.py
# --only ch8 --replicates 3 --duration 15, with and without --set
# "controller.k=[108,108,108,64,64,64]").
# Ch. 8 parallel force/motion control, observed velocity, damping control on impact; Fig. 8.1-8.2, Table 8.1.
# Thesis: (8.1)-(8.15), task of Sec. 8.4: force control along Z with
# f_d = -10 N (the tool presses with 10 N), sigma_F = diag(1, 1, 0.1),
# sigma_M = I (8.43)-(8.44), the XY circle (8.42): 50 mm, 0.2 Hz
# (sin(0.4 pi t)), constant orientation; gains (8.45).
# Task set-up the thesis does not give (drake_osc choices, see
# drake_osc/run/force_motion.py and systems/impact.py): the tool tip starts 5 mm above a
# hard surface (the station's defaults: a point contact of 1e7 N/m, the Hertz
# stiffness of the 5 mm steel tip on aluminium at 10 N, Coulomb friction 0.2)
# and approaches it in free motion, its reference descending along -Z at 10 mm/s, until the F/T force exceeds 5 N; then damping control
# (8.46)-(8.47) until the bounces are over, then force/motion control through
# the sigmoid (8.49)-(8.51).
# Plant step 0.0625 ms (station.builder.CONTACT_PLANT_TIME_STEP_S): the
# coarsest step the replicated halving rule calls converged (python
# examples/plant_step_halving.py ch8_oc_damping --replicates 5 --steps-ms
# 0.25 0.125 0.0625 0.03125 --jobs 2: 0.125 -> 0.0625 ms not converged, force
# std and contact losses; 0.0625 -> 0.03125 ms converged). The coarser steps
# hold the contact better than the converged simulation does. The sensor's
# axial spring also needs < 0.32 ms.
description: >-
  Ch. 8 parallel force/motion control, observed velocity, damping control on impact, with the orientation observer gain of the stability analysis (k_phi 64 /s, not the thesis' 32).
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
