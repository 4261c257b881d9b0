"""Pure math, no systems: operational-space quantities (2.3), the orientation
error (3.58), the task specification Ω/Ω̄ (8.6)-(8.9), the friction model (2.5)
and regressor (5.13), task trajectories with exact derivatives, and signal
analysis. Everything here is numpy (and Drake's multibody calculations on a
control plant) that tests call without a diagram."""
