# Ch. 5 observer-controller WITHOUT friction compensation; Table 5.3.
# The twin of ch5_adaptive: same wiring, the adapter disabled (theta_hat = 0, so
# f_hat = 0), "the same controllers gains listed in (5.55)" (Sec. 5.5.1).
# Thesis: observer (5.1)-(5.2) and controller (5.21)-(5.24) with the friction
# estimate f_hat = J^-T W_j(qhd) theta_hat (5.19)-(5.20), theta_hat by (5.53);
# gains (5.55); K_ad = 500 on all 18 parameters, tau_dec = 1, theta_hat(0) = 0
# (Sec. 5.5); Euler observer (as ch. 4, Remark 10; ch. 5 does not say).
# Trajectory (5.54): 50 mm circle in X, Y, Z, sin(0.4 pi t), i.e. f = 0.2 Hz
# (the printed "cos(0.4 pi f t)" of p_y, p_z is a typo), ramp 1 - exp(-0.05 t^3);
# "after the robot ran for about two minutes": 120 s, max errors over the last
# 10 s (two circles).
# Truth: the thesis' friction (Table 5.2, tau_dec = 1) with stiction; parametric
# uncertainty as ch. 3-4: every link's mass, COM and inertia scaled by a seeded
# uniform factor in [0.9, 1.1] (the controller keeps the nominal model); no
# payload.
# Not in the thesis: the standstill freeze (Remark 13, 1e-3 rad/s) and the
# clipping of theta_hat at 0 (FrictionAdaptationConfig).
description: >-
  Ch. 5 observer-controller without friction compensation (ch5_adaptive with
  the adapter disabled), parametric uncertainty; Table 5.3.
duration_s: 120.0
station:
  friction:
    preset: thesis
  uncertainty:
    random_relative: 0.1
    seed: 2007
trajectory:
  amplitude_m: 0.05
  frequency_hz: 0.2
  axes: xyz
controller: !AdaptiveObserverController
  k_nd: [120, 120, 120, 35, 35, 35]
  k: [108, 108, 108, 32, 32, 32]
  k_s: [97, 97, 97, 30, 30, 30]
  k_i: [2000, 2000, 2000, 3000, 3000, 3000]
  integrator: euler
  friction:
    law: observed
    K_ad: [500]
    decay: 1.0
    freeze_speed_rad_s: 0.001
    nonnegative: true
    enabled: false
metrics:
  error_window_s: [110.0, -1.0]
