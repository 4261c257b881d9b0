# Ch. 7 adaptive observer-controller using observed AND desired velocity;
# Tables 7.1, 7.2.
# Thesis: observer (7.1)-(7.2) and controller (7.13)-(7.16), i.e. ch. 5's, with
# the friction estimate f_hat = J^-T W_j(qhd, qd_d) theta_hat (7.11)-(7.12) and
# theta_hat by (7.43): the viscous column of W_j uses the desired joint velocity
# qd_d = J^-1(q) xd_d, the sign and Stribeck columns and D_q the observed one
# (law "desired"); gains (7.45) = (5.55); K_ad = 100 on all 18 parameters,
# tau_dec = 1, theta_hat(0) = 0 (Sec. 7.5); Euler observer (as ch. 4-5).
# Trajectory (7.44): 50 mm circle in X, Y, Z, sin(0.4 pi t), i.e. f = 0.2 Hz,
# ramp 1 - exp(-0.05 t^3); "about two minutes": 120 s, max errors over the last
# 10 s (two circles).
# Truth: the thesis' friction (Table 5.2, tau_dec = 1) with stiction; parametric
# uncertainty as ch. 3-4 (links scaled by seeded factors in [0.9, 1.1]); no
# payload.
# The standstill freeze of Remark 13 (1e-3 rad/s on |qd_d|) is on; the clipping
# of theta_hat at 0 is not in the thesis (FrictionAdaptationConfig).
description: >-
  Ch. 7 adaptive observer-controller (friction law (7.43), observed and desired
  velocity), parametric uncertainty; Tables 7.1, 7.2.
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
    law: desired
    K_ad: [100]
    decay: 1.0
    freeze_speed_rad_s: 0.001
    nonnegative: true
    enabled: true
metrics:
  error_window_s: [110.0, -1.0]
