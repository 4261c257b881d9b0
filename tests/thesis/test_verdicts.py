"""Every verdict function on hand-made results: the statistics
(thesis.verdicts), each experiment's claims, the report's claims table
with the seed statistics, and one short seed sweep end to end."""

import json
import math
import os
from types import SimpleNamespace

import numpy as np
import pytest

from drake_osc.thesis import (
    contact_tables,
    friction_ch7,
    friction_chapters,
    gain_vibration,
    report,
    reproduce,
    seeds,
    tracking_tables,
    velocity_quality,
)
from drake_osc.thesis import verdicts as V


def metrics(errors, status="ok"):
    """Hand-made run metrics with max errors [mm x3, deg x3] (None: none)."""
    m = {"status": status, "message": "", "scenario": "x"}
    if errors is not None:
        m["max_abs_position_error_mm"] = list(errors[:3])
        m["max_abs_orientation_error_deg"] = list(errors[3:])
    return m


# ---------------------------------------------------------------------------
# Statistics.
# ---------------------------------------------------------------------------

def test_wilson_interval_known_values():
    assert V.wilson_interval(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert V.wilson_interval(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert V.wilson_interval(10, 10) == pytest.approx((0.7225, 1.0), abs=1e-4)
    assert V.wilson_interval(21, 30)[0] == pytest.approx(0.5212, abs=1e-4)
    assert V.wilson_interval(20, 30)[0] < 0.5 < V.wilson_interval(21, 30)[0]
    assert V.wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError):
        V.wilson_interval(3, 2)


def test_inside_includes_the_bounds_and_excludes_missing_values():
    lo, hi = 1.02 / 0.68, 3.5  # a bound computed from the thesis' numbers
    assert V.inside([1.02 / 0.68, 3.5, 2.0], lo, hi).tolist() == [True] * 3
    assert V.inside([lo * (1 - 1e-6), hi * (1 + 1e-6)], lo, hi).tolist() == [
        False, False]
    assert V.inside([np.nan, None, np.inf], lo, hi).tolist() == [False] * 3


def test_ratios_and_the_reports_ratio_range_with_missing_values():
    r = V.ratios([1, 2, None, 0, np.nan, 1], [2, 2, 1, 1, 1, np.inf])
    assert r[:2].tolist() == [2.0, 1.0] and np.all(np.isnan(r[2:]))
    lo, hi, per_axis = report.ratio_range([1, 2, np.nan], [3, 3, 1])
    assert (lo, hi) == (1.5, 3.0) and math.isnan(per_axis[2])
    lo, hi, _ = report.ratio_range([np.nan] * 2, [1, 1])
    assert math.isnan(lo) and math.isnan(hi)


def test_ratio_claim_three_levels():
    better = [1.0] * 6
    inside = V.ratio_claim(better, [2.0] * 6, 1.5, 3.0)
    assert (inside.level, inside.confirmed) == (V.CONFIRMED, True)
    at_bounds = V.ratio_claim(better, [1.5, 3.0, 1.5, 3.0, 2, 2], 1.5, 3.0)
    assert at_bounds.level == V.CONFIRMED and at_bounds.axes_inside == 6
    too_good = V.ratio_claim(better, [2, 2, 2, 2, 2, 109], 1.5, 3.0)
    assert (too_good.level, too_good.axes_smaller, too_good.axes_inside) == (
        V.DIRECTION, 6, 5)
    one_worse = V.ratio_claim(better, [2, 2, 2, 2, 2, 0.9], 1.5, 3.0)
    assert one_worse.level == V.NOT_CONFIRMED and one_worse.axes_smaller == 5
    equal = V.ratio_claim(better, [2, 2, 2, 2, 2, 1.0], 1.0, 3.0)
    assert equal.level == V.NOT_CONFIRMED  # a ratio of 1 is not smaller
    majority = V.ratio_claim(better, [2, 2, 2, 2, 0.5, 0.5], 1.5, 3.0,
                             min_axes=4)
    assert majority.level == V.CONFIRMED


def test_ratio_claim_missing_values_and_failed_runs():
    missing = V.ratio_claim([1, 1, 1, np.nan, 1, 1], [2] * 6, 1.5, 3.0)
    assert missing.level == V.NOT_CONFIRMED and "1 axis value(s) missing" in \
        missing.reason
    assert V.ratio_claim([1] * 6, [2] * 6, 1.5, 3.0,
                         better_status="unstable").level == V.NOT_CONFIRMED
    assert V.ratio_claim([1] * 6, [2] * 6, 1.5, 3.0,
                         better_status=None).reason == "the better run is missing"
    # A diverged worse run is no evidence for a claim about error sizes.
    diverged = V.ratio_claim([1] * 6, [np.nan] * 6, 1.5, 3.0,
                             worse_status="unstable")
    assert diverged.level == V.NOT_CONFIRMED and not diverged.direction
    assert "diverged" in diverged.reason
    assert V.ratio_claim([1] * 6, [2] * 6, 1.5, 3.0,
                         worse_status="error").level == V.NOT_CONFIRMED


def test_percentiles_and_seed_verdict_levels():
    p = V.percentiles([[1, np.nan], [2, np.nan], [3, 5.0]])
    assert p["median"] == [2.0, 5.0] and p["n"] == [3, 1]
    assert p["p5"][0] == pytest.approx(1.1) and p["p95"][0] == pytest.approx(2.9)
    assert V.percentiles([[np.nan]])["median"] == [None]

    def outcomes(rows):
        return [V.ratio_claim([1] * 6, row, 1.5, 3.0) for row in rows]

    assert V.seed_verdict([], 1.5, 3.0)["verdict"] == V.NOT_CONFIRMED
    one = outcomes([[2] * 6])
    assert V.seed_verdict(one, 1.5, 3.0)["verdict"] == V.CONFIRMED
    # 25 of 30 robots smaller everywhere, medians inside: confirmed.
    rows = [[2] * 6] * 25 + [[0.5] * 6] * 5
    stats = V.seed_verdict(outcomes(rows), 1.5, 3.0)
    assert stats["verdict"] == V.CONFIRMED and stats["direction"]["k"] == 25
    assert stats["direction"]["wilson_95"][0] > 0.5
    assert stats["ratio"]["median"] == [2.0] * 6
    # Smaller everywhere on every robot, but 10x: direction only.
    stats = V.seed_verdict(outcomes([[10] * 6] * 30), 1.5, 3.0)
    assert stats["verdict"] == V.DIRECTION and stats["magnitude"]["k"] == 0
    # 20 of 30 is not "most robots" with 95 % confidence.
    stats = V.seed_verdict(outcomes([[2] * 6] * 20 + [[0.5] * 6] * 10), 1.5, 3.0)
    assert stats["verdict"] == V.NOT_CONFIRMED
    text = V.seed_text(stats, report.AXES)
    assert "30 seeds: holds on 20/30 = 0.67 [0.49, 0.81]" in text
    assert "e_x [mm] 2 (0.5–2)" in text and text.endswith(V.NOT_CONFIRMED)
    # Failed runs count as not holding and are counted.
    failed = [V.ratio_claim([1] * 6, [2] * 6, 1.5, 3.0, better_status="error")]
    stats = V.seed_verdict(outcomes([[2] * 6] * 4) + failed, 1.5, 3.0)
    assert stats["failed"] == 1 and stats["direction"]["k"] == 4


# ---------------------------------------------------------------------------
# The experiments' claims.
# ---------------------------------------------------------------------------

def _tracking_metrics(scale_bd=2.0, **changes):
    m = {}
    for table, rows in tracking_tables.TRACKING_TABLES.items():
        for row in rows:
            factor = scale_bd if row == "BD" else 1.0
            m[f"{table}_{row}"] = metrics([factor] * 6)
    m["4.1_ROC"] = metrics([0.7] * 6)  # ROC / OC = 1/0.7 = 1.43, inside
    m["4.2_ROC"] = metrics([0.7] * 6)
    m.update(changes)
    return m


def test_tracking_tables_verdicts_on_hand_made_runs():
    lines, summary = tracking_tables.report(_tracking_metrics(), quick=True)
    claims = {c["id"]: c for c in summary["claims"]}
    assert list(claims) == ["table_3.1", "table_3.2", "table_4.1", "table_4.2",
                            "roc_better_than_oc_parametric",
                            "roc_better_than_oc_payload"]
    assert claims["table_3.1"]["verdict"] == V.CONFIRMED  # 2 in 1.42-3.5
    assert claims["table_3.2"]["verdict"] == V.DIRECTION  # 2 below 2.64
    assert claims["table_4.1"]["verdict"] == V.CONFIRMED  # 2/0.7 = 2.86 in 1.7-5
    assert claims["roc_better_than_oc_parametric"]["verdict"] == V.CONFIRMED
    assert summary["tables"]["3.2"]["confirmed"] is False
    assert any("**direction confirmed, magnitude outside it**" in line
               for line in lines)
    # A missing run and a diverged BD.
    m = _tracking_metrics()
    del m["3.1_OC"]
    m["4.1_BD"] = metrics(None, "unstable")
    _, summary = tracking_tables.report(m, quick=True)
    claims = {c["id"]: c for c in summary["claims"]}
    assert claims["table_3.1"]["verdict"] == V.NOT_CONFIRMED
    assert "the better run is missing" in claims["table_3.1"]["simulation"]
    # A diverged worse run is no evidence about error sizes.
    assert claims["table_4.1"]["verdict"] == V.NOT_CONFIRMED
    assert "diverged" in claims["table_4.1"]["simulation"]
    assert claims["roc_better_than_oc_parametric"]["verdict"] == V.NOT_CONFIRMED


@pytest.mark.parametrize("without,level", [
    ([3.0] * 6, V.CONFIRMED), ([2.0] * 6, V.CONFIRMED),  # 2 is the bound
    ([50.0] * 6, V.DIRECTION), ([3, 3, 3, 3, 3, 0.9], V.NOT_CONFIRMED)])
def test_friction_tracking_claim_checks_the_claimed_size(without, level):
    results = {"adaptive": SimpleNamespace(metrics=metrics([1.0] * 6)),
               "no_compensation": SimpleNamespace(metrics=metrics(without))}
    lines, summary = friction_chapters.tracking_section("ch5", results)
    assert summary["verdict"] == level
    assert summary["confirmed"] is (level == V.CONFIRMED)
    assert summary["claim"]["id"] == "ch5_tracking"
    assert f"**{level}**" in "\n".join(lines)


def test_friction_tracking_claim_with_a_failed_run():
    results = {"adaptive": SimpleNamespace(metrics=metrics(None, "error")),
               "no_compensation": SimpleNamespace(metrics=metrics([3.0] * 6))}
    _, summary = friction_chapters.tracking_section("ch6", results)
    assert summary["verdict"] == V.NOT_CONFIRMED


def test_friction_ch7_beats_ch6_and_smoothness():
    claims = {c.id: c for c in friction_ch7.beats_comparisons()}
    assert set(claims) == {"ch5_beats_ch6", "ch7_beats_ch6"}
    assert claims["ch5_beats_ch6"].min_axes == 4
    lo, hi = claims["ch5_beats_ch6"].range
    assert lo == pytest.approx(1.0) and hi == pytest.approx(0.65 / 0.37)
    runs = {"ch5_adaptive": metrics([1.0] * 6), "ch6_adaptive": metrics([1.5] * 6),
            "adaptive": metrics([1, 1, 1, 2, 2, 2])}
    assert V.comparison_outcome(claims["ch5_beats_ch6"], runs).level == V.CONFIRMED
    assert V.comparison_outcome(claims["ch7_beats_ch6"], runs).level == \
        V.NOT_CONFIRMED  # smaller on 3/6 only
    assert friction_ch7.smoother([1, 1, 1], [2, 2, 2]) == (True,
                                                           "smaller in 3/3 blocks")
    assert friction_ch7.smoother([1, 3, 1], [2, 2, 2])[0] is False
    assert friction_ch7.smoother(None, [2, 2, 2]) == (False, "a run has no θ̂ log")
    assert friction_ch7.smoother([1, np.nan, 1], [2, 2, 2]) == (False,
                                                                "missing values")


def _contact_runs():
    def run(status="ok", impact=(1.0, 1.0), swing=(5.0, -50.0)):
        return {"status": status, "impact_errors_mm_deg": list(impact) + [0.1] * 4,
                "force_max_N": swing[0], "force_min_N": swing[1]}
    return {"ch8_oc_damping": run(), "ch8_oc_no_damping": run("unstable"),
            "ch8_bd_damping": run(impact=(2.0, 2.0), swing=(10.0, -70.0)),
            "ch9_adaptive": run(impact=(0.5, 0.5))}


def test_contact_claims_on_hand_made_runs():
    claims = contact_tables.contact_claims(_contact_runs())
    assert [c["confirmed"] for c in claims] == [True, True, True, True]
    assert "55.0 N (ch8_oc_damping) vs 80.0 N" in claims[2]["simulation"]


def test_contact_claims_check_status_missing_values_and_missing_scenarios():
    runs = _contact_runs()
    runs["ch8_bd_damping"]["status"] = "unstable"  # BD diverged: not compared
    runs["ch8_oc_damping"]["force_min_N"] = None
    del runs["ch9_adaptive"]  # its scenario file is missing
    runs["ch8_oc_no_damping"]["status"] = "ok"
    claims = contact_tables.contact_claims(runs)
    assert len(claims) == 4  # none disappears
    assert [c["confirmed"] for c in claims] == [False] * 4
    assert claims[0]["simulation"] == "ch8_oc_no_damping: ok"
    assert "ch8_bd_damping: unstable" in claims[1]["simulation"]
    assert "ch8_bd_damping: unstable" in claims[2]["simulation"]
    assert "ch9_adaptive: scenario missing" in claims[3]["simulation"]
    runs = _contact_runs()
    runs["ch8_oc_damping"]["force_max_N"] = None  # was a swing of 0, and won
    assert contact_tables.contact_claims(runs)[2] == {
        "claim": "observed velocity: smaller force swing than filtered",
        "simulation": "not compared: force max/min missing", "confirmed": False}
    runs["ch8_oc_damping"]["impact_errors_mm_deg"] = [np.nan] * 6  # no impact
    assert "impact errors missing" in contact_tables.contact_claims(runs)[1][
        "simulation"]
    del runs["ch8_oc_no_damping"]
    assert contact_tables.contact_claims(runs)[0]["simulation"] == \
        "ch8_oc_no_damping: scenario missing (not run)"


def test_gain_vibration_verdict_checks_that_ocs_vibration_is_small():
    ok = {"OC_3.62": "ok", "BD_3.63": "ok", "BD_3.62": "ok"}
    vibration = {"OC_3.62": [7, 5, 5, 0.7, 1.3, 0.9],
                 "BD_3.63": [3, 2.5, 2.5, 0.5, 0.8, 0.7],
                 "BD_3.62": [42, 40, 43, 19, 18, 19]}
    v = gain_vibration.vibration_verdict(vibration, ok)
    assert (v["bd_vibrates"], v["oc_small"], v["confirmed"]) == (True, True, True)
    loud = dict(vibration, **{"OC_3.62": [30, 20, 20, 5, 5, 5]})
    v = gain_vibration.vibration_verdict(loud, ok)  # BD/OC < 3: BD not worse
    assert (v["bd_vibrates"], v["oc_small"], v["confirmed"]) == (False, False,
                                                                 False)
    loud = dict(vibration, **{"OC_3.62": [10, 9, 9, 3, 3, 3],
                              "BD_3.62": [40, 40, 40, 19, 19, 19]})
    v = gain_vibration.vibration_verdict(loud, ok)  # OC 3x BD(3.63)'s: not small
    assert (v["bd_vibrates"], v["oc_small"], v["confirmed"]) == (True, False, False)
    diverged = dict(vibration, **{"BD_3.62": [np.inf] * 6})
    v = gain_vibration.vibration_verdict(diverged, dict(ok, **{"BD_3.62": "unstable"}))
    assert v["confirmed"] is True and v["reason"] == ""
    v = gain_vibration.vibration_verdict(dict(vibration, **{"OC_3.62": [np.inf] * 6}),
                                         dict(ok, **{"OC_3.62": "unstable"}))
    assert v["confirmed"] is False and v["reason"] == "OC_3.62 unstable"
    v = gain_vibration.vibration_verdict({"OC_3.62": vibration["OC_3.62"],
                                          "BD_3.62": vibration["BD_3.62"]},
                                         {"OC_3.62": "ok", "BD_3.62": "ok"})
    assert v["confirmed"] is False and v["reason"] == "BD_3.63 missing"


def test_velocity_quality_verdicts():
    def figures(ripple_o, ripple_f, lag_o, lag_f):
        return {"observed": {"ripple_rad_s": ripple_o, "lag_ms": lag_o},
                "filtered": {"ripple_rad_s": ripple_f, "lag_ms": lag_f}}
    assert velocity_quality.velocity_verdicts(figures(
        [1, 1], [2, 2], [0.1, -3.0], [2.2, 2.2])) == (True, True)
    assert velocity_quality.velocity_verdicts(figures(
        [1, 3], [2, 2], [0.6, np.nan], [2.2, 2.2])) == (False, False)  # late
    assert velocity_quality.velocity_verdicts(figures(
        [1, None], [2, 2], [np.nan] * 2, [np.nan] * 2)) == (False, False)
    assert velocity_quality.velocity_verdicts(figures(
        [1, 1], [2, 2], [0.1, 0.1], [0.5, 0.5])) == (True, False)  # BD not late


# ---------------------------------------------------------------------------
# The report and the seeds.
# ---------------------------------------------------------------------------

def test_every_seed_claim_matches_a_claim_the_experiments_emit():
    for quick in (True, False):
        claims = seeds.claim_runs(quick)
        assert len(claims) == 11
        for experiment, comparison, specs in claims:
            assert comparison.better in specs and comparison.worse in specs
    _, summary = tracking_tables.report(_tracking_metrics(), quick=True)
    emitted = {("tracking_tables", c["id"]) for c in summary["claims"]}
    emitted |= {(f"friction_{ch}", f"{ch}_tracking") for ch in ("ch5", "ch6", "ch7")}
    emitted |= {("friction_ch7", c.id) for c in friction_ch7.beats_comparisons()}
    assert {(e, c.id) for e, c, _ in seeds.claim_runs(True)} == emitted
    assert [e for e, _, _ in seeds.claim_runs(True, ["friction_ch6"])] == [
        "friction_ch6"]


def test_claims_table_has_the_three_level_verdict_and_the_seed_statistics(tmp_path):
    out = str(tmp_path)
    lines, summary = tracking_tables.report(_tracking_metrics(), quick=True)
    os.makedirs(tmp_path / "tracking_tables")
    report.write_results(os.path.join(out, "tracking_tables"), lines, summary)
    stats = V.seed_verdict([V.ratio_claim([1] * 6, [2] * 6, 1.4, 3.5)] * 5, 1.4, 3.5)
    os.makedirs(tmp_path / "seeds")
    (tmp_path / "seeds" / "results.json").write_text(json.dumps({"claims": [
        {"experiment": "tracking_tables", "id": "table_3.1", "claim": "T 3.1",
         "stats": stats, "text": V.seed_text(stats)},
        {"experiment": "friction_ch5", "id": "ch5_tracking", "claim": "ch5 tracking",
         "stats": stats, "text": "5 seeds: ch5 text"}]}))
    header = reproduce.run_header(quick=True, command="x")
    header["seeds"] = 5
    reproduce.write_report(out, [{"name": "tracking_tables", "status": "ok"}],
                           header=header)
    text = (tmp_path / "results.md").read_text()
    assert "| confirmed? | verdict | over seeds |" in text
    row = next(line for line in text.splitlines()
               if line.startswith("| tracking_tables | Table 3.1"))
    assert "| yes | confirmed, within the thesis' range | 5 seeds: holds on 5/5" in row
    row = next(line for line in text.splitlines()
               if line.startswith("| tracking_tables | Table 3.2"))
    assert row.endswith("| **no** | direction confirmed, magnitude outside it | — |")
    assert "| friction_ch5 | ch5 tracking | — | — | — | — | 5 seeds: ch5 text |" in text
    assert "Seeds: the comparison claims also over 5 robots" in text
    # The three-level verdicts of the experiment's report are quoted too.
    assert "- tracking_tables: BD / OC ratio: thesis 2.64–9.50×" in text
    # Without --seeds the statistics of an earlier run are not shown.
    header["seeds"] = 1
    reproduce.write_report(out, [{"name": "tracking_tables", "status": "ok"}],
                           header=header)
    assert "5 seeds" not in (tmp_path / "results.md").read_text()


def test_seed_statistics_end_to_end_on_short_runs(tmp_path):
    """Tables 3.1-4.2 and ROC vs OC over 2 robots: 8 scenarios x 2 seeds of
    0.4 s on a LocalCluster; then again, nothing simulated."""
    short = ["duration_s=0.4", "metrics.error_window_s=[0.2, -1]"]
    summary = seeds.seed_statistics(str(tmp_path), seeds=2, quick=True,
                                    experiments=["tracking_tables"],
                                    extra_overrides=short, progress=False)
    assert summary["seeds"] == [2007, 2009] and summary["sweep"]["simulated"] == 16
    assert [c["id"] for c in summary["claims"]][:2] == ["table_3.1", "table_3.2"]
    for claim in summary["claims"]:
        assert claim["stats"]["n"] == 2
        assert [s["seed"] for s in claim["per_seed"]] == [2007, 2008]
        assert claim["verdict"] in V.LEVELS
        assert all(n == 2 for n in claim["stats"]["ratio"]["n"])
    saved = json.loads((tmp_path / "results.json").read_text())
    assert saved["claims"][0]["text"] == summary["claims"][0]["text"]
    assert "| tracking_tables |" in (tmp_path / "results.md").read_text()
    again = seeds.seed_statistics(str(tmp_path), seeds=2, quick=True,
                                  experiments=["tracking_tables"],
                                  extra_overrides=short, progress=False)
    assert again["sweep"]["simulated"] == 0 and again["sweep"]["reused"] == 16
    assert [c["text"] for c in again["claims"]] == [c["text"] for c in
                                                      summary["claims"]]


def _fake_friction_run(errors, status="ok", theta_log=None):
    """A RunResult-like object: metrics, logs, loop.systems (what the
    friction reports read)."""
    blocks = {"viscous_Nms_per_rad": [1.0] * 6, "coulomb_Nm": [1.0] * 6,
              "static_Nm": [1.0] * 6}
    m = metrics(errors, status)
    m.update(friction_theta_true=dict(blocks, decay_s2_per_rad2=1.0),
             friction_theta_hat=dict(blocks, time_s=20.0),
             error_window_s=[10.0, 20.0], wall_time_s=1.0)
    t = np.linspace(0.0, 20.0, 201)
    logs = {"cheat.state": (t, np.zeros((12, t.size)))}
    systems = {}
    if theta_log is not None:
        logs["theta"] = (t, theta_log(t))
        systems["friction_parameter_estimate"] = "theta"
    return SimpleNamespace(metrics=m, logs=logs, loop=SimpleNamespace(systems=systems))


def test_friction_ch7_report_lists_every_claim_including_smoothness(tmp_path,
                                                                   monkeypatch):
    def wiggly(amplitude):
        return lambda t: np.tile(1.0 + amplitude * np.sin(5 * t), (18, 1))

    fakes = {"adaptive": _fake_friction_run([1.0] * 6, theta_log=wiggly(0.1)),
             "no_compensation": _fake_friction_run([3.0] * 6),
             "ch5_adaptive": _fake_friction_run([1.0] * 6, theta_log=wiggly(0.5)),
             "ch6_adaptive": _fake_friction_run([1.5] * 6),
             "ch7_adaptive_K_ad_500": _fake_friction_run([1.0] * 6,
                                                         theta_log=wiggly(1.0))}
    monkeypatch.setattr(friction_ch7, "run_specs", lambda specs, *a, **k: {
        s.label: fakes[s.label] for s in specs})
    summary = friction_ch7.run(str(tmp_path), quick=True)
    claims = {c["id"]: c for c in summary["claims"]}
    assert list(claims) == ["ch7_tracking", "ch5_beats_ch6", "ch7_beats_ch6",
                            "ch7_adaptive_smoother_than_ch5",
                            "ch7_adaptive_K_ad_500_smoother_than_ch5"]
    assert claims["ch7_tracking"]["verdict"] == V.CONFIRMED  # 3 in 1.3-4.7
    assert claims["ch5_beats_ch6"]["verdict"] == V.CONFIRMED  # 1.5 in 1.0-1.76
    # Smoother with the thesis' gains, not at equal K_ad: the gain ratio
    # explains it, so the law's claim is not confirmed.
    assert claims["ch7_adaptive_smoother_than_ch5"]["confirmed"] is False
    assert "gain ratio" in claims["ch7_adaptive_smoother_than_ch5"]["simulation"]
    assert claims["ch7_adaptive_K_ad_500_smoother_than_ch5"]["confirmed"] is False
    # With a control run smoother too, it is.
    fakes["ch7_adaptive_K_ad_500"] = _fake_friction_run(
        [1.0] * 6, theta_log=wiggly(0.2))
    claims = {c["id"]: c for c in friction_ch7.run(
        str(tmp_path / "again"), quick=True)["claims"]}
    assert claims["ch7_adaptive_smoother_than_ch5"]["confirmed"] is True
    table = reproduce.extract_claims(json.loads(
        (tmp_path / "results.json").read_text()))
    assert [c["claim"] for c in table][3].startswith(
        "ch. 7 adapts more smoothly than ch. 5")  # reaches the claims table
    assert table[0]["verdict"] == V.CONFIRMED


def test_the_collinearity_sentence_is_computed_from_the_run():
    """The Stribeck column's factor at the run's own fastest joint speed
    decides the sentence; made-up speeds flip it."""
    from types import SimpleNamespace

    def result(speed):
        t = np.linspace(0.0, 20.0, 201)
        x = np.zeros((12, t.size))
        x[6] = speed * np.sin(t)
        scenario = SimpleNamespace(controller=SimpleNamespace(
            friction=SimpleNamespace(decay=1.0)))
        return SimpleNamespace(logs={"cheat.state": (t, x)},
                               loop=SimpleNamespace(parts=SimpleNamespace(
                                   scenario=scenario)))

    slow = friction_chapters._collinearity_sentence(result(0.2))
    assert "nearly collinear" in slow and "0.20 rad/s" in slow
    fast = friction_chapters._collinearity_sentence(result(1.0))
    assert "distinguishable" in fast and "1.00 rad/s" in fast
