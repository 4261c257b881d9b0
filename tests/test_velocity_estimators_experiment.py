"""The `velocity_estimators` experiment (issue 15): its open-loop replay
reproduces the closed loop's own estimate bit for bit, and its quick mode
runs and reports every source of wiring.VELOCITY_SOURCES."""

import json
import os
import time

import numpy as np
import pytest

from drake_osc.experiments import velocity_estimators
from drake_osc.loops import runner
from drake_osc.loops.scenario import load_scenario
from drake_osc.loops.wiring import VELOCITY_SOURCES


@pytest.mark.parametrize("kind", ["observer", "kalman", "levant", "model_kalman"])
def test_replay_of_the_logged_samples_is_the_closed_loop_estimate(kind):
    # The source that drove the loop, fed the loop's logged q_measured (and
    # F_command) in the replay diagram, gives the logged estimate exactly:
    # the open-loop comparison feeds every source what the loop saw.
    result = runner.run(load_scenario("ch4_roc", [
        "duration_s=0.5", f"controller.velocity_source={kind}"]), name=kind)
    estimates, t, _ = velocity_estimators.replay_estimates(result,
                                                           kinds=[kind])
    logged_t, logged = result.logs[result.loop.systems["velocity_estimate"]]
    np.testing.assert_array_equal(t, logged_t)
    np.testing.assert_array_equal(estimates[kind], logged)


def test_quick_mode_reports_every_source(tmp_path):
    start = time.perf_counter()
    summary = velocity_estimators.run(str(tmp_path), quick=True)
    assert time.perf_counter() - start < 60.0  # ~13 s here
    assert summary["quick"] is True
    case = summary["cases"]["f0.5"]
    assert set(case["open_loop"]) == set(VELOCITY_SOURCES)
    for kind, figures in case["open_loop"].items():
        for key in ("rms_error_rad_s", "bias_rad_s", "ripple_rad_s"):
            assert len(figures[key]) == 6 and np.all(np.isfinite(figures[key]))
        assert np.any(np.isfinite(figures["lag_ms"])), kind
        assert figures["us_per_tick"] > 0.0
        # the closed loop driven by the observer is the open-loop base run
    np.testing.assert_allclose(
        case["open_loop"]["observer"]["rms_error_rad_s"],
        case["closed_loop"]["observer"]["rms_error_rad_s"], rtol=1e-12)
    assert set(case["closed_loop"]) == set(VELOCITY_SOURCES)
    text = (tmp_path / "results.md").read_text()
    for kind in VELOCITY_SOURCES:
        assert f"| f0.5 | {kind} |" in text
    assert os.path.isfile(tmp_path / case["figure"])
    saved = json.loads((tmp_path / "results.json").read_text())
    assert saved["cases"]["f0.5"]["figure"] == case["figure"]
