# Ch. 3 backward-difference controller (BD), parametric uncertainty; Table 3.1.
# Thesis: (3.64) + 100 Hz Butterworth in (3.8)-(3.11), gains (3.63). Trajectory (4.33)/(3.51): 50 mm circle in X, Y, Z at
# f = 0.1 Hz (sin(0.2 pi t)); ch. 3 gives no f, but its BD row of Table 3.1
# is identical to Table 4.1's, so both chapters ran the same trajectory.
# Parametric uncertainty: every link's mass, COM and inertia of the truth
# plant scaled by a seeded uniform factor in [0.9, 1.1] (the controller
# keeps the nominal model).
description: >-
  Ch. 3 backward-difference controller (BD), parametric uncertainty; Table 3.1.
duration_s: 30.0
station:
  friction:
    preset: thesis
  uncertainty:
    random_relative: 0.1
    seed: 2007
trajectory:
  amplitude_m: 0.05
  frequency_hz: 0.1
  axes: xyz
controller: !ObserverController
  velocity_source: backward_difference
  # (3.64): the backward difference through a 2nd-order 100 Hz Butterworth.
  filter_cutoff_hz: 100.0
  k_nd: [20, 20, 20, 12, 12, 12]
  k_s: [90, 90, 90, 30, 30, 30]
metrics:
  error_window_s: [10.0, -1.0]
