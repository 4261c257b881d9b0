"""The simulated robot ("truth station"): the robot description (the PUMA 560
by default), its model files and SDF generator, the discrete MultibodyPlant
with joint friction with stiction, quantized encoders, the JR3-like wrist F/T
sensor, payload, parametric uncertainty and a hard surface, and the nominal
control plant the controllers hold. Controllers see only `q_measured` and
`F_S`; the truth leaves on `cheat.*` ports."""
