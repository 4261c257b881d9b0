# The ch. 8 contact task on the UR5e: ch8_oc_damping's task and set-up, its
# thesis gains carried to the UR5e by drake_osc.analysis.gain_transfer
# (`drake-osc gains ch8_oc_damping --robot ur5e`, 4 significant digits;
# `drake-osc run ch8_oc_damping --robot ur5e` runs the same): k_s + k_nd per
# block scaled by the block's smallest Λ eigenvalue (iso-rate), K_pf and K_if
# each at the fraction of its stability limit the thesis' gain has on the
# PUMA (iso-margin). K_d and the observer's orientation gain k_phi stay the
# thesis' (100 /s, 32 /s): on the PUMA both lie on the unstable side of
# their limits in the linear analysis (the rule keeps such gains). Every
# other field is ch8_oc_damping's (tests/test_gain_transfer.py checks both).
# The surface is placed from the robot: station.surface.gap_m (5 mm) below
# the UR5e's start tool tip and centred under it (StationConfig.placed_surface).
description: >-
  The ch. 8 contact task (ch8_oc_damping) on the UR5e, its gains carried by drake_osc.analysis.gain_transfer.
duration_s: 15.0
station:
  robot: ur5e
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
trajectory:
  amplitude_m: 0.05
  frequency_hz: 0.2
  axes: xy
metrics:
  error_window_s: [7.5, -1.0]
controller: !ForceMotionController
  velocity_source: observer
  k_nd: [137.4, 137.4, 137.4, 2.988, 2.988, 2.988]
  k: [108, 108, 108, 32, 32, 32]
  k_s: [97, 97, 97, 30, 30, 30]
  k_i: [2000, 2000, 2000, 3000, 3000, 3000]
  # Ch. 8 runs ch. 4's robust observer (Sec. 8.2.1 "as with before"), which
  # the thesis integrated by Euler (Remark 10).
  integrator: euler
  desired_force_P: {times_s: [0.0], values_N: [[0.0, 0.0, -10.0]]}
  sigma_F: [1.0, 1.0, 0.1]
  sigma_M: [1.0, 1.0, 1.0]
  damping_enabled: true
  force_k_p: [0.05593, 0.05593, 0.05593, 0.0, 0.0, 0.0]
  force_k_i: [2.512, 2.512, 2.512, 0.0, 0.0, 0.0]
