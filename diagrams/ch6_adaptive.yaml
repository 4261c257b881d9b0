# Ch. 6 adaptive controller with filtered velocity; Tables 6.2, 6.3.
# Thesis: controller (6.9) F = Lambda[xdd_d + K_f edot] + k Lambda r
# + Psi(x, xhd)(xhd + r) + p + f_hat_f, edot = xd_d - xhd (6.3), r = edot + K_f e
# (6.4), xhd = J qd_f with qd_f the backward difference (3.64) + 2nd-order
# Butterworth (100 Hz as ch. 3-4; ch. 6 does not state it); theta_hat by (6.5),
# f_hat_f = J^-T W_j(qd_f) theta_hat (6.7)-(6.8), the stiction column not adapted
# (Remark 11). Sec. 6.4: k = 50, K_f (6.19), tau_dec = 1, theta_hat(0) = 0.
# ASSUMED: K_ad = 100 on every parameter (ch. 6 gives no K_ad).
# Trajectory (6.18): 50 mm circle in X, Y, Z at f = 0.2 Hz, ramp
# 1 - exp(-0.05 t^3); "after the robot ran for about 90 seconds": 90 s, max
# errors over the last 10 s (two circles).
# Truth: the thesis' friction (Table 5.2, tau_dec = 1) with stiction; parametric
# uncertainty as ch. 3-4 (links scaled by seeded factors in [0.9, 1.1]); no
# payload.
# Not in the thesis: the standstill freeze (1e-3 rad/s) and the clipping of
# theta_hat at 0 (FrictionAdaptationConfig).
description: >-
  Ch. 6 adaptive controller with filtered velocity (friction law (6.5)),
  parametric uncertainty; Tables 6.2, 6.3.
duration_s: 90.0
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
controller: !FilteredAdaptiveController
  k: 50.0
  K_f: [32, 37, 43, 53, 77, 50]
  filter_cutoff_hz: 100.0
  friction:
    law: filtered
    K_ad: [100]
    K_f: [32, 37, 43, 53, 77, 50]
    decay: 1.0
    freeze_speed_rad_s: 0.001
    nonnegative: true
    enabled: true
metrics:
  error_window_s: [80.0, -1.0]
