"""The `velocity_estimators` experiment: its open-loop replay
reproduces the closed loop's own estimate bit for bit, and its quick mode
runs and reports every source of front_end.VELOCITY_SOURCES."""

import json
import os
import time

import numpy as np
import pytest

from drake_osc.math import signals
from drake_osc.thesis import velocity_estimators, verdicts
from drake_osc.run import runner
from drake_osc.run.scenario import load_scenario
from drake_osc.run.wiring import VELOCITY_SOURCES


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
    assert time.perf_counter() - start < 150.0  # ~45 s here (12 runs of 3 s)
    assert summary["quick"] is True
    assert set(summary["cases"]) == {"f0.5", "f0.5_payload"}
    case = summary["cases"]["f0.5"]
    assert set(case["open_loop"]) == set(velocity_estimators.SOURCES)
    # the ch. 5 observer: replayed, or its own run, and said which
    assert case["open_loop"]["observer_ch5"]["data"] == case["ch5_data"]
    for kind, figures in case["open_loop"].items():
        for key in ("rms_error_rad_s", "bias_rad_s", "ripple_rad_s"):
            assert len(figures[key]) == 6 and np.all(np.isfinite(figures[key]))
        # the lag is judged exactly where the joint moves at f0 and the
        # error there is small against that motion (math.signals.judged_lag)
        truth = np.asarray(figures["f0_truth_amplitude_rad_s"])
        error = np.asarray(figures["f0_error_amplitude_rad_s"])
        judged = (truth >= velocity_estimators.MIN_LAG_AMPLITUDE) & (
            error < signals.LAG_MAX_RELATIVE_ERROR * truth)
        np.testing.assert_array_equal(
            np.isfinite(np.asarray(figures["lag_ms"], dtype=float)), judged)
        assert figures["us_per_tick"] > 0.0
        # the closed loop driven by the observer is the open-loop base run
    np.testing.assert_allclose(
        case["open_loop"]["observer"]["rms_error_rad_s"],
        case["closed_loop"]["observer"]["rms_error_rad_s"], rtol=1e-12)
    assert set(case["closed_loop"]) == set(velocity_estimators.SOURCES)
    assert all(e["status"] == "ok" for e in case["closed_loop"].values())
    text = (tmp_path / "results.md").read_text()
    for kind in VELOCITY_SOURCES:
        assert f"| f0.5 | {kind} |" in text
    # Remarks 5-6: one three-level claim per thesis observer, alternative
    claims = summary["claims"]
    assert len(claims) == 2 * 2 * len(velocity_estimators.ALTERNATIVES)
    assert {c["verdict"] for c in claims} <= set(verdicts.LEVELS)
    assert all(set(c["per_case"]) == {"f0.5", "f0.5_payload"} for c in claims)
    # docs/RESULTS.md's section: a row per case and source, the figures, a paragraph
    readme = summary["readme"]
    rows = [line for line in readme["lines"] if line.startswith("| f0.5")]
    assert len(rows) == 2 * len(velocity_estimators.SOURCES)
    assert "quick runs" in readme["lines"][0]
    assert [f["path"] for f in readme["figures"]] == [
        "error_f0.5.png", "error_f0.5_payload.png"]
    assert os.path.isfile(tmp_path / case["figure"])
    saved = json.loads((tmp_path / "results.json").read_text())
    assert saved["cases"]["f0.5"]["figure"] == case["figure"]


def test_remark_outcomes_on_hand_made_figures():
    def figures(ripple, lag):
        return {"ripple_rad_s": ripple, "lag_ms": lag}
    case = {"observer": figures([1.0] * 6, [0.1, 0.2, None, 0.3, 0.1, 0.4]),
            "kalman": figures([2.0] * 6, [1.2, 1.2, 1.2, None, 1.2, 1.2]),
            "levant": figures([2.0] * 5 + [0.5], [0.6, 0.7, 0.8, 0.9, 0.05, 1.0])}
    five, six = velocity_estimators.remark_outcomes(case, "observer", "kalman")
    assert five.level == verdicts.CONFIRMED  # lower on 6/6, no size claimed
    assert six.level == verdicts.CONFIRMED  # 4 judged joints: < 0.5 vs > 1 ms
    assert six.axes_smaller == 4
    five, six = velocity_estimators.remark_outcomes(case, "observer", "levant")
    assert five.level == verdicts.NOT_CONFIRMED and five.axes_smaller == 5
    assert six.level == verdicts.NOT_CONFIRMED  # J5: 0.1 vs 0.05
    case["observer"]["lag_ms"] = [0.6, 0.6, None, 0.3, 0.1, 0.4]
    _, six = velocity_estimators.remark_outcomes(case, "observer", "kalman")
    assert six.level == verdicts.DIRECTION  # less late, but not < 0.5 ms
    # A lead is no delay (signed, not |lag|); an alternative that is not
    # late leaves the claim's magnitude unmet.
    case["observer"]["lag_ms"] = [-1.0] * 6
    _, six = velocity_estimators.remark_outcomes(case, "observer", "kalman")
    assert six.level == verdicts.CONFIRMED
    case["kalman"]["lag_ms"] = [0.8] * 6
    _, six = velocity_estimators.remark_outcomes(case, "observer", "kalman")
    assert six.level == verdicts.DIRECTION
    assert verdicts.weakest([verdicts.CONFIRMED, verdicts.DIRECTION]) == \
        verdicts.DIRECTION
    assert verdicts.weakest([]) == verdicts.NOT_CONFIRMED
    assert verdicts.bound_claim([None] * 2, [1.0, 1.0], 0.5).reason == \
        "no axis measured"
