# The "ideal sensor" reference (issue 2): the thesis' circle (3.51), f = 0.2 Hz,
# 50 mm, constant initial orientation, tracked by joint-space inverse dynamics
# (Drake's InverseDynamicsController on the nominal model) on the TRUE state.
# Same simulated robot as the thesis experiments: Table 5.2 friction with
# stiction, quantized encoders (unused here), 1 ms latched command.
description: >-
  Ideal-sensor upper bound: inverse dynamics on the true state, circle (3.51)
  at 0.2 Hz, 50 mm, thesis friction.
duration_s: 10.0
station:
  plant_time_step_s: 0.001
  control_period_s: 0.001
  friction:
    preset: thesis
trajectory:
  amplitude_m: 0.05
  frequency_hz: 0.2
  axes: xyz
controller: !ReferenceIdeal
  natural_frequency_hz: 15.0
  damping_ratio: 1.0
  integral_gain: 2000.0
metrics:
  error_window_s: [5.0, -1.0]
