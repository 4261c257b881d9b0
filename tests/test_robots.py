"""Every stack on both robots: each thesis stack carried to the PUMA 560 and
to the UR5e (analysis.gain_transfer.scenario_on_robot, what `drake-osc run
NAME --robot ROBOT` runs), on the fast path (equal to the composed loop,
tests/test_fused.py).

Free motion: status ok and the 50 mm circle followed within 10 mm over the
second half of 2 s.
Contact (1 s: the approach, the impact at ~0.6 s, damping, the return):
status ok, the impact inside the run, the surface 5 mm under each robot's
own start tool tip. Whether the UR5e holds the contact over a whole task
is a result, not a test: docs/RESULTS.md, "the UR5e".
"""

import pytest

from drake_osc.analysis.gain_transfer import scenario_on_robot
from drake_osc.run.runner import run
from drake_osc.run.scenario import load_scenario

ROBOTS = ["puma560", "ur5e"]
FREE_MOTION = ["reference_ideal", "ch3_oc", "ch3_bd", "ch4_roc", "ch4_bd",
               "ch5_adaptive", "ch6_adaptive", "ch7_adaptive"]
CONTACT = ["ch8_oc_damping", "ch8_bd_damping", "ch8_oc_tilted10", "ch9_adaptive",
           "ch9_adaptive_desired_sign"]


def _carried(name, robot, duration):
    overrides = [f"duration_s={duration}"]
    if name != "reference_ideal":
        overrides.append("controller.fused=true")
    scenario, _ = scenario_on_robot(load_scenario(name, overrides), robot)
    return scenario


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("name", FREE_MOTION)
def test_every_free_motion_stack_on_both_robots(name, robot):
    metrics = run(_carried(name, robot, 2.0), name=name).metrics
    assert metrics["status"] == "ok", metrics.get("message")
    assert max(metrics["max_abs_position_error_mm"]) < 10.0


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("name", CONTACT)
def test_every_contact_stack_on_both_robots(name, robot):
    scenario = _carried(name, robot, 1.0)
    tip = scenario.station.start_tool_tip()
    assert scenario.station.placed_surface().height_m == pytest.approx(
        tip[2] - 0.005, abs=1e-12)
    metrics = run(scenario, name=name).metrics
    assert metrics["status"] == "ok", metrics.get("message")
    assert metrics["impact_time_s"] is not None
    assert 0.4 < metrics["impact_time_s"] < 0.9
