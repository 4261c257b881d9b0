"""Justifies the plant step: halving it changes a closed-loop result by little.

The station steps the plant at h = 1 ms, the control period (the fastest choice,
RTF > 5 on 2 cores). Here the ideal-sensor reference runs the thesis' circle with
h = 1 ms and h = 0.5 ms (the command delay is one control period in both, see
drake_osc/station.py); the steady-state maximum errors must agree to within
0.05 mm and 0.005 deg, a tenth of the smallest error the thesis reports (0.27 mm,
0.03 deg).
"""

import numpy as np

from drake_osc.run.runner import run
from drake_osc.run.scenario import load_scenario


def _max_errors(plant_time_step):
    scenario = load_scenario("reference_ideal", [
        "duration_s=4.0", "metrics.error_window_s=[2.0, -1.0]",
        f"station.plant_time_step_s={plant_time_step}"])
    metrics = run(scenario, name="reference_ideal").metrics
    assert metrics["status"] == "ok"
    return (np.array(metrics["max_abs_position_error_mm"]),
            np.array(metrics["max_abs_orientation_error_deg"]))


def test_halving_the_plant_step_changes_the_tracking_errors_by_little():
    position_1ms, orientation_1ms = _max_errors(1e-3)
    position_half, orientation_half = _max_errors(5e-4)
    assert np.all(position_1ms > 0.01)  # a real, nonzero error to compare
    np.testing.assert_allclose(position_1ms, position_half, atol=0.05)
    np.testing.assert_allclose(orientation_1ms, orientation_half, atol=0.005)
