# Ch. 4 robust observer-controller (ROC), payload 1.5 kg; Table 4.2.
# Thesis: (4.1)-(4.4), gains (3.62) + k_i (4.34), Euler (Remark 10). Trajectory (4.33)/(3.51): 50 mm circle in X, Y, Z at
# f = 0.1 Hz (sin(0.2 pi t)); ch. 3 gives no f, but its BD row of Table 3.1
# is identical to Table 4.1's, so both chapters ran the same trajectory.
# Parametric uncertainty: every link's mass, COM and inertia of the truth
# plant scaled by a seeded uniform factor in [0.9, 1.1] (the controller
# keeps the nominal model). Payload: 1.5 kg on the tool.
description: >-
  Ch. 4 robust observer-controller (ROC), payload 1.5 kg; Table 4.2.
duration_s: 30.0
station:
  friction:
    preset: thesis
  uncertainty:
    random_relative: 0.1
    seed: 2007
  payload:
    mass_kg: 1.5
trajectory:
  amplitude_m: 0.05
  frequency_hz: 0.1
  axes: xyz
controller: !ObserverController
  # The thesis' filtered velocity beside the observer (monitor_backward_difference,
  # Figs. 3.5-3.8, 4.3-4.8): the backward difference through 100 Hz (3.64).
  filter_cutoff_hz: 100.0
  velocity_source: observer
  k_nd: [220, 220, 220, 66, 66, 66]
  k: [200, 200, 200, 60, 60, 60]
  k_s: [180, 180, 180, 54, 54, 54]
  k_i: [2000, 2000, 2000, 3000, 3000, 3000]
  integrator: euler
metrics:
  error_window_s: [10.0, -1.0]
