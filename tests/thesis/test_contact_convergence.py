"""Issue 12 for the corrected ch. 8 force controller: the contact experiments
(contact_convergence, impact_map, contact_compliance, contact_tables): their
rules and the choice of each report sentence on made-up figures, quick runs
(status ok, contact made, figures = the runs' own metrics), and the
hydroelastic surface."""

import json
import math
import os

import numpy as np
import pytest

from drake_osc.thesis import contact_convergence as C
from drake_osc.run import metrics as M
from drake_osc.run.scenario import load_scenario
from drake_osc.station.builder import SurfaceConfig, make_station
from tests.conftest import assert_runs_on_the_fast_path


# -- the rule: |coarse − fine| < max(10 % |fine|, floor) -----------------------

def test_relative_part_of_the_rule():
    assert C.value_converged(-10.9, -10.0, 0.5)      # 0.9 < 1.0
    assert not C.value_converged(-11.0, -10.0, 0.5)  # 1.0 is not < 1.0
    assert not C.value_converged(-12.0, -10.0, 0.5)
    assert C.value_converged(100.0, 109.0, 0.5)     # 9 < 10.9 (finer's 10 %)


def test_absolute_floor_when_it_is_larger():
    assert C.value_converged(0.4, 0.0, 0.5)          # fine = 0: only the floor
    assert not C.value_converged(0.5, 0.0, 0.5)
    assert C.value_converged(1.0, 1.45, 0.5)         # 0.45 < max(0.145, 0.5)
    assert C.value_converged(0.3005, 0.3, 1e-3)      # 1 ms floor, seconds
    assert not C.value_converged(0.40, 0.30, 1e-3)


def test_missing_and_non_finite_values():
    assert C.value_converged(None, None, 0.5)        # never settled, both
    assert not C.value_converged(None, 0.7, 1e-3)    # settles at h/2 only
    assert not C.value_converged(0.7, None, 1e-3)
    assert not C.value_converged(math.nan, math.nan, 0.5)
    assert not C.value_converged(math.inf, math.inf, 0.5)
    assert not C.value_converged(1.0, math.nan, 0.5)


def _figures(**changes):
    base = {"status": "ok", "force_mean_N": -10.0, "force_std_N": 2.0,
            "force_min_N": -20.0, "force_max_N": -1.0,
            "time_in_contact_s": 5.0, "contact_losses": 3,
            "settle_time_s": None, "impact_error_x_mm": 0.9,
            "impact_error_y_mm": 0.5}
    base.update(changes)
    return base


def test_figures_converged_names_every_figure_outside_the_rule():
    assert C.figures_converged(_figures(), _figures()) == (True, [])
    ok, failed = C.figures_converged(
        _figures(force_std_N=3.0, contact_losses=5),
        _figures(force_min_N=-25.0))
    assert not ok
    assert failed == ["force_std_N", "force_min_N", "contact_losses"]
    # one contact loss more is not within "< 1 loss" below 10 losses
    assert not C.figures_converged(_figures(contact_losses=4), _figures())[0]
    assert C.figures_converged(_figures(contact_losses=104),
                               _figures(contact_losses=100))[0]


# -- the replicated rule: the means, within the rule or 2 standard errors ------

def test_replicated_rule_forgives_a_difference_inside_the_chaos():
    """Single runs 5 and 12 losses fail the rule; over replicates whose own
    spread is that large (means 8 and 10, variances 9 and 7: 2 standard
    errors of the difference 2 sqrt(9/3 + 7/3) = 4.6) the step's effect is
    not told apart."""
    coarse = [_figures(contact_losses=n) for n in (5, 8, 11)]
    fine = [_figures(contact_losses=n) for n in (12, 7, 11)]
    assert not C.figures_converged(coarse[0], fine[0])[0]
    assert C.figures_converged_over_replicates(coarse, fine) == (True, [])


def test_replicated_rule_finds_a_trend_larger_than_the_chaos():
    """Means 9 and 36 losses, each step's replicates within ±1: a trend in
    the step, not chaos, so not converged; the same for the force std."""
    coarse = [_figures(contact_losses=n, force_std_N=s)
              for n, s in ((8, 3.4), (9, 3.5), (10, 3.6))]
    fine = [_figures(contact_losses=n, force_std_N=s)
            for n, s in ((35, 4.4), (36, 4.5), (37, 4.6))]
    assert C.figures_converged_over_replicates(coarse, fine) == (
        False, ["force_std_N", "contact_losses"])


def test_replicated_rule_needs_two_ok_replicates_a_step():
    two = [_figures(), _figures()]
    assert C.figures_converged_over_replicates([_figures()], two) == (
        False, ["replicates"])
    assert C.figures_converged_over_replicates(
        two, [_figures(), _figures(status="unstable")]) == (False, ["status"])
    # settled in one replicate only: not converged; never settled: matches
    settled = [_figures(settle_time_s=0.2), _figures()]
    assert C.figures_converged_over_replicates(two, settled) == (
        False, ["settle_time_s"])
    assert C.figures_converged_over_replicates(two, two) == (True, [])


def test_surface_replicates_step_the_height_both_ways():
    height = load_scenario("ch8_oc_damping").station.surface.height_m
    assert C.surface_replicate_overrides("ch8_oc_damping", 0) == ()
    shifts = []
    for k in (1, 2, 3, 4):
        (override,) = C.surface_replicate_overrides("ch8_oc_damping", k)
        key, value = override.split("=")
        assert key == "station.surface.height_m"
        shifts.append(round((float(value) - height) / C.REPLICATE_STEP_M))
    assert shifts == [1, -1, 2, -2]


def test_a_failed_or_incomplete_run_never_converges():
    assert C.figures_converged(_figures(status="unstable"), _figures()) == (
        False, ["status"])
    incomplete = _figures()
    del incomplete["impact_error_y_mm"]
    assert C.figures_converged(incomplete, _figures()) == (
        False, ["impact_error_y_mm"])


def test_convergence_rows_compare_each_halving():
    keys = [("s", "point", "similar", h, 0.2, "thesis") for h in (1.0, 0.5, 0.25)]
    figures = {keys[0]: _figures(force_std_N=9.0, wall_s_per_sim_s=1.0),
               keys[1]: _figures(wall_s_per_sim_s=1.5),
               keys[2]: _figures(wall_s_per_sim_s=2.0)}
    rows = C.convergence_rows(figures, keys)
    assert [(r["step_ms"], r["half_ms"], r["converged"]) for r in rows] == [
        (1.0, 0.5, False), (0.5, 0.25, True)]
    assert rows[0]["changes"] == {"force_std_N": [9.0, 2.0]}
    verdicts = C.configuration_verdicts(rows)
    assert verdicts == {"s / point / similar": {
        "converged_at_ms": [0.5], "tested_ms": [1.0, 0.5],
        "cost": {"0.5": 1.5}}}


def test_contact_friction_coefficient():
    from drake_osc.station.builder import SurfaceConfig
    assert SurfaceConfig().contact_mu() == pytest.approx(0.2)  # tip matched
    assert SurfaceConfig(friction_coefficient=0.0).contact_mu() == 0.0
    legacy = SurfaceConfig(tip_friction_coefficient=1.0)
    assert legacy.contact_mu() == pytest.approx(1 / 3)
    assert SurfaceConfig(friction_coefficient=0.0,
                         tip_friction_coefficient=0.0).contact_mu() == 0.0


# -- contact figures on hand-made signals -----------------------------------

def test_contact_episode_figures_count_losses():
    t = np.arange(8) * 1e-3
    f_z = np.array([0.0, -5.0, -5.0, 0.0, -5.0, -0.2, -5.0, -5.0])
    figures = M.contact_episode_figures(t, f_z, t_from=0.0)
    assert figures == {"time_in_contact_s": pytest.approx(5e-3),
                       "fraction_in_contact": pytest.approx(5 / 8),
                       "contact_losses": 2}
    late = M.contact_episode_figures(t, f_z, t_from=4e-3)
    assert late["contact_losses"] == 1
    assert M.contact_episode_figures(t, f_z, t_from=1.0)["contact_losses"] == 0


def test_contact_flights_are_the_losses_with_their_reimpacts():
    t = np.arange(12) * 1e-3
    f_z = np.array([0.0, -5.0, -5.0, 0.0, 0.0, -40.0, -9.0, -5.0, -0.2,
                    -8.0, -5.0, 0.0])
    flights = M.contact_flights(t, f_z, t_from=0.0, peak_window_s=2e-3)
    assert [f["start_s"] for f in flights] == pytest.approx([3e-3, 8e-3, 11e-3])
    assert [f["duration_s"] for f in flights] == pytest.approx([2e-3, 1e-3,
                                                                1e-3])
    assert [f["reimpact_peak_N"] for f in flights] == [-40.0, -8.0, None]
    assert len(flights) == M.contact_episode_figures(
        t, f_z, t_from=0.0)["contact_losses"]
    assert len(M.contact_flights(t, f_z, t_from=4e-3)) == 2


def test_direction_bins_split_sliding_and_sticking():
    direction = np.array([-170.0, -160.0, 10.0, 20.0])
    f_W = np.array([[1.0, 3.0, 0.0, 0.0],   # ratio 0.1, 0.3; out; 0
                    [0.0, 0.0, 0.0, 0.0],
                    [-10.0, -10.0, 0.0, -10.0]])
    bins = C.direction_bins(direction, f_W, mu_eff=0.3, bins=4)
    assert [b["samples"] for b in bins] == [2, 0, 2, 0]
    assert bins[0]["fraction_out_of_contact"] == 0.0
    assert bins[0]["median_tangential_normal_ratio"] == pytest.approx(0.2)
    assert bins[0]["fraction_sliding"] == 0.5
    assert bins[2]["fraction_out_of_contact"] == 0.5
    assert bins[2]["force_min_N"] == -10.0


# -- the hydroelastic surface -----------------------------------------------

def test_contact_model_is_validated():
    scenario = load_scenario("ch8_oc_damping")
    scenario.station.surface.contact_model = "hydro"
    with pytest.raises(ValueError, match=r"station\.surface\.contact_model = "
                       r"'hydro': allowed 'point', 'hydroelastic'"):
        scenario.station.validate()
    scenario.station.surface.contact_model = "hydroelastic"
    scenario.station.surface.hydroelastic_modulus_Pa = -1.0
    with pytest.raises(ValueError, match="hydroelastic_modulus_Pa = -1.0"):
        scenario.station.validate()


def test_default_contact_model_is_point():
    assert SurfaceConfig().contact_model == "point"
    station = make_station(load_scenario("ch8_oc_damping").station)
    assert station.plant.get_contact_model().name == "kPoint"


def test_hydroelastic_station_uses_the_hydroelastic_model():
    config = load_scenario("ch8_oc_damping", [
        "station.surface.contact_model=hydroelastic"]).station
    station = make_station(config)
    assert station.plant.get_contact_model().name == "kHydroelasticWithFallback"


# -- the study's configuration ------------------------------------------------

def test_the_default_approximation_is_the_stations():
    from drake_osc.station.builder import CONTACT_APPROXIMATIONS, StationConfig
    assert C.DEFAULT_APPROXIMATION == \
        StationConfig().discrete_contact_approximation
    assert set(C.OTHER_APPROXIMATIONS) | {C.DEFAULT_APPROXIMATION} == set(
        CONTACT_APPROXIMATIONS)
    assert C.DEFAULT_APPROXIMATION not in C.OTHER_APPROXIMATIONS
    assert C.DEFAULT_MU == SurfaceConfig().friction_coefficient
    full = C.plan(quick=False)
    assert {k[2] for k in full["ladder"] + full["friction"]} == {
        C.DEFAULT_APPROXIMATION}
    assert {k[2] for k in full["other"]} == set(C.OTHER_APPROXIMATIONS)
    # every run passes its approximation explicitly
    spec = C._spec(full["other"][0], 1.0)
    assert (f"station.discrete_contact_approximation={full['other'][0][2]}"
            in spec.overrides)


def test_holds_contact_rule():
    assert C.holds_contact({"status": "ok", "fraction_in_contact": 0.95})
    assert C.holds_contact({"status": "ok", "fraction_in_contact": 0.949}) \
        is False
    assert C.holds_contact({"status": "ok", "contact": False}) is False
    assert C.holds_contact({"status": "unstable"}) is None
    assert C.holds_contact({"status": "ok", "contact": True}) is None
    assert C.holds_contact(None) is None


# -- the Cause paragraph on made-up figures: each sentence flips -------------

def _bins(out_worst, out_best=0.0):
    return [{"from_deg": -180.0, "to_deg": -150.0, "samples": 10,
             "fraction_out_of_contact": out_worst, "force_std_N": 9.0,
             "force_min_N": -40.0},
            {"from_deg": 0.0, "to_deg": 30.0, "samples": 10,
             "fraction_out_of_contact": out_best, "force_std_N": 1.0,
             "force_min_N": -11.0},
            {"from_deg": 30.0, "to_deg": 60.0, "samples": 0}]


def _figs(inside, std=2.0, *, losses=0, sliding=1.0, mu=0.2, bins=None,
          status="ok"):
    return {"status": status, "contact": True, "mu_contact": mu,
            "impact_time_s": 0.58, "fraction_in_contact": inside,
            "contact_losses": losses, "force_mean_N": -10.0,
            "force_std_N": std, "force_min_N": -5.0 * std,
            "force_peak_frequency_Hz": 5.9,
            "force_peak_frequency_above_20Hz_Hz": 57.0,
            "sliding": {"fraction_out_of_contact": 1 - inside,
                        "median_tangential_normal_ratio": mu,
                        "fraction_sliding": sliding},
            "direction_bins": bins or _bins(1 - inside)}


def _summary(default=0.99, *, others=None, ladder=None, hydro=None,
             sweep=None, control=None, convergence=(), **default_changes):
    """A summary as C.run writes it, from in-contact fractions."""
    d = {"scenario": C.CHATTER_SCENARIO, "contact_model": "point",
         "approximation": C.DEFAULT_APPROXIMATION, "step_ms": 0.25,
         "mu": C.DEFAULT_MU, "desired_force_N": -10.0}
    summary = {"default": d, "duration_s": 6.6, "runs": {},
               "friction_sweep": [], "convergence": list(convergence)}

    def put(figures, **changes):
        summary["runs"][C._label(C._key(summary, **changes))] = figures
    put(default if isinstance(default, dict) else
        _figs(default, **default_changes))
    for a, inside in (others or {}).items():
        put(_figs(inside), approximation=a)
    for h, inside in (ladder or {}).items():
        put(_figs(inside), step=h)
    if hydro is not None:
        put(_figs(hydro), model="hydroelastic")
    for mu, (inside, std) in (sweep or {}).items():
        summary["friction_sweep"].append(
            {"mu": mu, "mu_effective": mu, "step_ms": 0.25,
             "joint_friction": "thesis", "control": False,
             **_figs(inside, std, mu=mu)})
    if control is not None:
        summary["friction_sweep"].append(
            {"mu": C.DEFAULT_MU, "mu_effective": C.DEFAULT_MU,
             "step_ms": 0.25, "joint_friction": "none", "control": True,
             **_figs(control)})
    return summary


def test_verdict_sentence_flips():
    held = C.verdict_sentence(_summary(0.99))
    assert held.startswith("**It holds the contact: no chatter.**")
    assert "in contact 99.0 %" in held and C.DEFAULT_APPROXIMATION in held
    assert C.verdict_sentence(_summary(0.6)).startswith("**It chatters")
    assert C.verdict_sentence(_summary(_figs(0.99, status="unstable"))) \
        .startswith("**No verdict:**")


def test_approximation_sentence_flips():
    assert C.approximation_sentence(_summary(0.99)) is None  # not run
    text = C.approximation_sentence(_summary(0.99, others={
        "similar": 0.36, "sap": 0.99}))
    assert text.startswith("The contact approximation decides it")
    assert "similar 36.0 %" in text and "artefact" in text
    assert C.approximation_sentence(_summary(0.99, others={
        "similar": 0.97})).startswith("Every approximation holds it too")
    assert C.approximation_sentence(_summary(0.5, others={
        "similar": 0.99})).startswith("The approximation decides it")
    assert C.approximation_sentence(_summary(0.5, others={
        "similar": 0.4})).startswith("No approximation holds it")


def test_friction_sentence_flips():
    def text(sweep):
        return C.friction_sentence(_summary(sweep=sweep))
    assert text({0.0: (0.99, 1.0), 0.2: (0.99, 2.0)}).startswith(
        "Tip friction does not break the contact")
    breaks = text({0.0: (0.99, 1.0), 0.1: (0.98, 1.0), 0.2: (0.5, 9.0)})
    assert breaks.startswith("Tip friction breaks the contact: from μ = 0.2")
    assert text({0.0: (0.5, 9.0), 0.2: (0.99, 2.0)}).startswith(
        "Tip friction holds the contact")
    assert text({0.0: (0.9, 2.0), 0.2: (0.5, 9.0)}).startswith(
        "Tip friction is the main driver")
    assert text({0.0: (0.6, 8.0), 0.2: (0.5, 9.0)}).startswith(
        "The chatter does not need tip friction")
    assert "in contact 60.0 %, 50.0 %, force std 8.0, 9.0 N" in text(
        {0.0: (0.6, 8.0), 0.2: (0.5, 9.0)})
    assert text({0.2: (0.5, 9.0)}).startswith("(The μ sweep is incomplete")


def test_sliding_direction_and_frequency_sentences_flip():
    assert "slides at the friction cone" in C.sliding_sentence(
        _summary(0.99, sliding=1.0))
    assert "inside the friction cone" in C.sliding_sentence(
        _summary(0.99, sliding=0.5))
    assert C.sliding_sentence(_summary(0.99, mu=0.0)) is None
    assert C.direction_sentence(_summary(0.6)).startswith(
        "It depends on the sliding direction")  # 40 % against 0 %
    assert C.direction_sentence(_summary(0.99)).startswith(
        "It does not depend on the sliding direction: out of contact between")
    assert C.direction_sentence(_summary(0.99, bins=_bins(0.0))) == (
        "It does not depend on the sliding direction: out of contact 0.0 % "
        "in each of the 2 30° sectors the run slid in.")
    assert "remaining force ripple" in C.frequency_sentence(_summary(0.99))
    assert "of the chatter" in C.frequency_sentence(_summary(0.6))
    assert "5.9 Hz (above 20 Hz: 57 Hz)" in C.frequency_sentence(
        _summary(0.6))
    fast = _figs(0.99)
    fast.update(force_peak_frequency_Hz=92.0,
                force_peak_frequency_above_20Hz_Hz=92.0)
    assert C.frequency_sentence(_summary(fast)).endswith("is 92.0 Hz.")


def test_step_hydroelastic_convergence_and_joint_friction_sentences_flip():
    assert C.step_sentence(_summary(0.99)) is None  # one step only
    assert C.step_sentence(_summary(0.99, ladder={0.5: 0.98})).startswith(
        "Every plant step holds it")
    assert C.step_sentence(_summary(0.6, ladder={0.5: 0.5})).startswith(
        "No plant step removes it")
    mixed = C.step_sentence(_summary(0.99, ladder={0.125: 0.1}))
    assert mixed.startswith("The plant step changes the verdict: the "
                            "contact is held at 0.25 ms, not at 0.125 ms")
    assert C.hydroelastic_sentence(_summary(0.99, hydro=0.97)).startswith(
        "Hydroelastic contact gives the same verdict")
    assert C.hydroelastic_sentence(_summary(0.99, hydro=0.3)).startswith(
        "Hydroelastic contact gives the other verdict: it loses")

    def row(converged, failed=()):
        return {"scenario": C.CHATTER_SCENARIO, "contact_model": "point",
                "approximation": C.DEFAULT_APPROXIMATION, "mu": C.DEFAULT_MU,
                "step_ms": 0.25, "half_ms": 0.125, "converged": converged,
                "failed": list(failed)}
    assert C.convergence_sentence(_summary(0.99)) is None
    assert C.convergence_sentence(_summary(0.99, convergence=[
        row(True)])).startswith("Halving the plant step (0.25 → 0.125 ms) "
                                "changes no figure")
    assert C.convergence_sentence(_summary(0.99, convergence=[
        row(False, ["contact_losses"])])) == (
        "Figures that halving the step still changes by more than the rule "
        "allows (point contact): 0.25 → 0.125 ms: contact_losses.")
    assert C.joint_friction_sentence(_summary(0.99)) is None
    assert C.joint_friction_sentence(_summary(
        0.99, sweep={0.2: (0.99, 2.0)}, control=0.5)).startswith(
        "Without joint friction (μ 0.2, 0.25 ms): in contact 50.0 %")


def test_chatter_cause_joins_the_sentences_and_marks_quick_runs():
    summary = _summary(0.99, others={"similar": 0.36},
                       sweep={0.0: (0.99, 1.0), 0.2: (0.99, 2.0)})
    text = C.chatter_cause(summary, quick=False)
    assert text.startswith("**It holds the contact")
    for sentence in ("The contact approximation decides it",
                     "Tip friction does not break the contact",
                     "It does not depend on the sliding direction"):
        assert sentence in text
    assert "Hydroelastic" not in text  # not run: left out
    assert C.chatter_cause(summary, quick=True).startswith("(Quick runs")


def test_study_claims_follow_the_rules():
    summary = _summary(0.99, sweep={0.0: (0.99, 1.0), 0.2: (0.99, 2.0)})
    summary["convergence"] = [{
        "scenario": C.CHATTER_SCENARIO, "contact_model": "point",
        "approximation": C.DEFAULT_APPROXIMATION, "mu": C.DEFAULT_MU,
        "step_ms": 0.25, "half_ms": 0.125, "converged": True, "failed": []}]
    means = {name: [1.0, 1.0] for name in ("fraction_in_contact",
                                            "contact_losses", "force_std_N",
                                            "force_min_N")}
    summary["replicated_convergence"] = [{
        "scenario": C.CHATTER_SCENARIO, "step_ms": 0.25, "half_ms": 0.125,
        "replicates": 5, "converged": True, "failed": [], "means": means}]
    claims = C.study_claims(summary)
    assert [c["confirmed"] for c in claims] == [True, True, True, True]
    assert f"({C.DEFAULT_APPROXIMATION}" not in claims[0]["claim"]
    assert C.DEFAULT_APPROXIMATION in claims[0]["claim"]
    assert "over 5 replicates: converged" in claims[3]["simulation"]
    summary["convergence"][0].update(converged=False, failed=["force_std_N"])
    summary["replicated_convergence"][0].update(converged=False,
                                                failed=["contact_losses"])
    summary["runs"][C._label(C._key(summary))]["fraction_in_contact"] = 0.5
    summary["friction_sweep"][0]["fraction_in_contact"] = 0.2
    claims = C.study_claims(summary)
    assert [c["confirmed"] for c in claims] == [False, False, False, False]
    assert "not converged (contact_losses)" in claims[3]["simulation"]
    # replicates at another step than the default's do not confirm it
    summary["replicated_convergence"][0].update(converged=True, failed=[],
                                                step_ms=0.125)
    assert not C.study_claims(summary)[3]["confirmed"]
    del summary["replicated_convergence"]
    assert C.study_claims(summary)[3]["simulation"] == "not run"


def test_replicated_rows_judge_the_ladder_run_with_its_replicates():
    """Replicate 0 is the ladder's run: the rows group it with the
    replicate keys of its step, and judge h → h/2 over them."""
    def key(step, k=None):
        base = ("ch8_oc_damping", "point", C.DEFAULT_APPROXIMATION, step,
                C.DEFAULT_MU, "thesis")
        return base if k is None else base + (k,)
    figures = {}
    for step, losses in ((0.0625, (30, 31, 29)), (0.03125, (32, 31, 33))):
        for k, n in enumerate(losses):
            figures[key(step, k or None)] = _figures(contact_losses=n)
    rows = C.replicated_rows(figures, [key(s, k) for s in (0.0625, 0.03125)
                                       for k in (1, 2)])
    (row,) = rows
    assert (row["step_ms"], row["half_ms"], row["replicates"]) == (
        0.0625, 0.03125, 3)
    assert row["means"]["contact_losses"] == [30.0, 32.0]
    assert (row["converged"], row["failed"]) == C.figures_converged_over_replicates(
        [figures[key(0.0625, k or None)] for k in range(3)],
        [figures[key(0.03125, k or None)] for k in range(3)])
    assert C._label(key(0.0625, 2)).endswith("_r2")
    assert C._label(key(0.0625)) == C._label(key(0.0625)[:6])
    spec = C._spec(key(0.0625, 2), 6.6)
    assert any(o.startswith("station.surface.height_m=")
               for o in spec.overrides)


# -- a quick run --------------------------------------------------------------

def test_quick_run(tmp_path):
    summary = C.run(str(tmp_path), quick=True)
    assert os.path.isfile(tmp_path / "results.md")
    assert_runs_on_the_fast_path(tmp_path)
    saved = json.loads((tmp_path / "results.json").read_text())
    assert saved["quick"] is True
    a = C.DEFAULT_APPROXIMATION
    assert set(saved["runs"]) == {
        f"ch8_oc_damping__point_{a}_250us",
        f"ch8_oc_damping__point_{a}_125us",
        f"ch8_oc_damping__hydroelastic_{a}_250us",
        f"ch8_oc_damping__hydroelastic_{a}_125us",
        f"ch8_oc_damping__point_{a}_250us_mu0",
        f"ch8_oc_damping__point_{a}_250us_r1",
        f"ch8_oc_damping__point_{a}_125us_r1"}
    for label, run in summary["runs"].items():
        assert run["status"] == "ok", label
        # the truth port sees the hydroelastic contact too
        assert run["contact"] is True, label
        assert run["force_impact_peak_N"] < -5.0, label
        # one definition: the run's own metrics, from the plant-rate log
        metrics = json.loads(
            (tmp_path / "runs" / label / "metrics.json").read_text())
        for name in ("fraction_in_contact", "contact_losses",
                     "force_std_N", "impact_time_s"):
            assert run[name] == pytest.approx(metrics[name]), (label, name)
    assert len(summary["convergence"]) == 2
    (replicated,) = summary["replicated_convergence"]
    assert (replicated["step_ms"], replicated["half_ms"],
            replicated["replicates"]) == (0.25, 0.125, 2)
    assert any("over replicates" in c["claim"] for c in summary["claims"])
    sweep = {row["mu"]: row for row in summary["friction_sweep"]}
    assert sweep[0.0]["mu_effective"] == 0.0
    if "median_tangential_normal_ratio" in sweep[0.0]["sliding"]:
        assert sweep[0.0]["sliding"]["median_tangential_normal_ratio"] < 1e-6
    if "median_tangential_normal_ratio" in sweep[0.2]["sliding"]:
        # the tip's μ is the surface's: at most 0.2 at the contact
        assert sweep[0.2]["sliding"]["median_tangential_normal_ratio"] <= \
            0.2 + 0.01
    for name in summary["figures"].values():
        assert os.path.isfile(tmp_path / name)
    assert summary["cause"].startswith("(Quick runs")
    assert C.verdict_sentence(summary) in summary["cause"]
    assert len(summary["claims"]) == 4
    # docs/RESULTS.md's section: a row per convergence pair, the sweep, the figures
    section = saved["readme"]
    rows = [line for line in section["lines"]
            if line.startswith("| ch8_oc_damping |")]
    assert len(rows) == 2 and "quick runs" in section["lines"][0]
    assert any(line.startswith("| 0 | 0.00 | 0.25 |")
               for line in section["lines"])
    assert {f["path"] for f in section["figures"]} == set(
        summary["figures"].values())


# -- Fig. 8.3's map (thesis.impact_map) ----------------------------------

def test_impact_map_classes():
    from drake_osc.thesis.impact_map import classify
    assert classify("unstable", True, 0.9, 3) == "divergence"
    assert classify("error", False, None, 0) == "error"
    assert classify("ok", False, None, 0) == "no contact"
    assert classify("ok", True, None, 0) == "too short"
    assert classify("ok", True, 0.99, 0) == "held"
    assert classify("ok", True, 0.99, 1) == "held after 1 bounce"
    assert classify("ok", True, 0.95, 4) == "held after 4 bounces"
    assert classify("ok", True, 0.84, 4) == "not held (84 % in contact)"


def test_impact_map_false_impacts_are_switch_exits_before_the_contact():
    from drake_osc.thesis.impact_map import false_impacts
    from drake_osc.systems.impact import APPROACH, DAMPING, FORCE_MOTION
    t = np.arange(8) * 0.1
    modes = [APPROACH, DAMPING, APPROACH, DAMPING, APPROACH, APPROACH,
             FORCE_MOTION, FORCE_MOTION]
    assert false_impacts(t, modes, t_contact=0.55) == 2
    assert false_impacts(t, modes, t_contact=0.05) == 0
    assert false_impacts(t, modes, t_contact=None) == 3  # never touched


def _cell(velocity, speed, stiffness, damping, cls, bounces=0, **extra):
    return {"velocity": velocity, "speed_mm_s": speed, "status": "ok",
            "stiffness_N_per_m": stiffness, "damping": damping,
            "class": cls, "contact": cls != "no contact",
            "bounces": bounces, **extra}


def _cells(*pairs):
    """{label: cell} of (speed, class without, class with, bounces
    without, bounces with) pairs."""
    from drake_osc.thesis.impact_map import _label
    cells = {}
    for speed, off, on, b_off, b_on in pairs:
        for damping, cls, b in ((False, off, b_off), (True, on, b_on)):
            cells[_label("observed", speed, 1e6, damping)] = _cell(
                "observed", speed, 1e6, damping, cls, b)
    return cells


def test_impact_map_claim_and_sentences_flip_on_the_cells():
    from drake_osc.thesis.impact_map import map_claims, map_sentences
    needed = _cells((30.0, "not held (84 % in contact)",
                     "held after 2 bounces", 5, 2),
                    (10.0, "held", "held", 1, 1))
    claim = map_claims(needed)[0]
    assert claim["confirmed"] is True
    assert claim["simulation"].startswith(
        "needed in 1 of 2 cells (observed 30 mm/s 1e+06 N/m: not held (84 % "
        "in contact) → held after 2 bounces); harmful in 0")
    first, bounces = map_sentences(needed)
    assert first.startswith("Damping control is needed in 1 of 2 cells")
    assert bounces.startswith("With damping control the impact bounces less "
                              "in 1, more in 0 and as often in 1 of 2 cells")
    harmful = _cells((10.0, "held", "not held (4 % in contact)", 3, 22))
    assert map_claims(harmful)[0]["confirmed"] is False
    assert map_sentences(harmful)[0].startswith(
        "Damping control is needed nowhere on the map, and it loses the "
        "contact in 1 of 1 cells")
    assert "more in 1" in map_sentences(harmful)[1]
    both = _cells((10.0, "divergence", "held", 0, 0),
                  (5.0, "held", "not held (4 % in contact)", 0, 0))
    assert map_sentences(both)[0].startswith("It depends on the cell")
    same = _cells((10.0, "held", "held after 1 bounce", 0, 1),
                  (5.0, "no contact", "no contact", 0, 0))
    assert map_claims(same)[0]["confirmed"] is False
    assert map_sentences(same)[0] == (
        "Damping control changes nowhere whether the contact is held: held "
        "with and without it in 1 of 2 cells, in neither in 1.")
    assert len(map_sentences(same)) == 2  # no switch log: no false impacts
    for cell in same.values():
        cell["false_impacts"] = 0
    assert map_sentences(same)[2] == ("The switch never left the approach "
                                      "before the contact.")
    next(iter(same.values()))["false_impacts"] = 4
    assert map_sentences(same)[2].startswith(
        "The switch left the approach before any contact")
    assert "(4×, held)" in map_sentences(same)[2]


def test_impact_map_quick_run(tmp_path):
    from drake_osc.thesis import impact_map
    summary = impact_map.run(str(tmp_path), quick=True)
    assert len(summary["cells"]) == 2
    assert_runs_on_the_fast_path(tmp_path)  # false_impacts: controller.mode
    for label, cell in summary["cells"].items():
        assert cell["status"] == "ok"
        assert cell["contact"] is True
        assert cell["class"] == impact_map.classify(
            cell["status"], cell["contact"], cell["fraction_in_contact"],
            cell["bounces"])
        # damping control on/off passed explicitly (the default is off)
        scenario = (tmp_path / "runs" / label / "scenario.yaml").read_text()
        assert f"damping_enabled: {str(cell['damping']).lower()}" in scenario
        assert cell["false_impacts"] == 0
    assert summary["sentences"] == impact_map.map_sentences(summary["cells"])
    text = (tmp_path / "results.md").read_text()
    assert "Fig. 8.3's map" in text and summary["sentences"][0] in text


# -- contact_compliance: every variant judged alike ---------------------------

def _compliance_rows(fractions, step=0.25, judged=True, scenario=None):
    from drake_osc.thesis import contact_compliance as CC
    return [{"scenario": scenario or CC.SCENARIO, "variant": v,
             "step_ms": step, "judged": judged, "status": "ok",
             "contact": True, "fraction_in_contact": f, "contact_losses": 0}
            for v, f in fractions.items()]


def test_compliance_judges_every_variant_at_the_same_step():
    from drake_osc.thesis import contact_compliance as CC
    calm = {"defaults": 0.99, "soft_tip": 0.98, "mu0": 0.97,
            "drives_30000": 0.99}
    # the finer, unjudged step does not decide: only its halving is read
    rows = (_compliance_rows(dict(calm, drives_30000=0.5))
            + _compliance_rows(calm, step=0.125, judged=False))
    j = CC.compliance_judgements(rows)
    assert j["changed"] == [(CC.SCENARIO, "drives_30000")]
    assert j["halving"][(CC.SCENARIO, "drives_30000")] == (False, True)
    claims = CC.compliance_claims(rows)
    assert [c["confirmed"] for c in claims] == [True, False, False]
    assert "defaults + compliant drives 1–3, 30000 N m/rad: at 0.25 ms: in " \
        "contact 50.0 %, 0 contact losses" in claims[1]["simulation"]
    sentences = CC.compliance_sentences(rows)
    assert sentences[0].startswith("With the station's contact defaults the "
                                   "tool holds the contact")
    assert sentences[1].startswith("This compliance changes the verdict: "
                                   "defaults + compliant drives")
    assert sentences[2].startswith("Halving the plant step changes the "
                                   "verdict of defaults + compliant drives")
    two = CC.compliance_sentences(_compliance_rows(dict(
        calm, soft_tip=0.3, mu0=0.2)))
    assert two[1].startswith("These compliances change the verdict: soft "
                             "tip, rigid sensor")
    assert "; the others do not: defaults + compliant drives" in two[1]
    rows = (_compliance_rows(calm)
            + _compliance_rows(calm, step=0.125, judged=False))
    assert [c["confirmed"] for c in CC.compliance_claims(rows)] == [True] * 3
    sentences = CC.compliance_sentences(rows)
    assert sentences[1].startswith("No compliance changes the verdict")
    assert sentences[2] == "Halving the plant step changes no verdict (4 " \
        "variants)."
    lost = _compliance_rows({v: 0.5 for v in calm})
    assert CC.compliance_sentences(lost)[0].startswith(
        "With the station's contact defaults the tool does not hold")
    assert [c["confirmed"] for c in CC.compliance_claims(lost)] == [
        False, True, False]  # nothing halved: not confirmed
    other = _compliance_rows({"defaults": 0.6, "drives_30000": 0.6},
                             scenario="ch9_adaptive")
    sentences = CC.compliance_sentences(_compliance_rows(calm) + other)
    assert sentences[0].startswith("With the station's contact defaults the "
                                   "tool holds the contact on ch8_oc_damping")
    assert "but not on ch9_adaptive (at 0.25 ms: in contact 60.0 %" in \
        sentences[0]


def test_compliance_steps_are_fixed_before_the_runs():
    from drake_osc.thesis import contact_compliance as CC
    assert not hasattr(CC, "DRIVE_STEPS_MS")
    assert CC.judged_steps(["ch8_oc_damping"], CC.STEPS_MS) == {
        "ch8_oc_damping": 0.0625}
    # the judged step and its half are both run
    assert {0.0625, 0.03125} <= set(CC.STEPS_MS)
    with pytest.raises(ValueError, match="plant step 0.0625 ms is not among"):
        CC.judged_steps(["ch8_oc_damping"], (0.125,))
    assert set(CC.QUICK_VARIANTS) <= set(CC.VARIANTS)
    assert CC.VARIANTS["soft_tip"][1] == CC.SOFT_TIP_CONTACT


def test_contact_compliance_quick_run_judges_the_plant_step(tmp_path):
    from drake_osc.thesis import contact_compliance as CC
    summary = CC.run(str(tmp_path), quick=True)
    assert_runs_on_the_fast_path(tmp_path)
    saved = json.loads((tmp_path / "results.json").read_text())
    assert [r["variant"] for r in saved["rows"]] == list(CC.QUICK_VARIANTS)
    for r in summary["rows"]:
        assert r["status"] == "ok" and r["contact"] is True
        assert r["judged"] is (r["step_ms"] == C.plant_step_ms(r["scenario"]))
    assert summary["sentences"] == CC.compliance_sentences(summary["rows"])
    assert saved["readme"]["lines"][0].startswith("Point contact, "
                                                  f"{C.DEFAULT_APPROXIMATION}")


# -- contact_tables: the thesis' tables beside the runs -----------------------

def _table_runs(**changes):
    def run(inside=0.99, mean=-10.0, swing=(-5.0, -20.0), impact=(1.0, 0.5),
            status="ok"):
        return {"status": status, "contact": True, "fraction_in_contact":
                inside, "contact_losses": 0, "force_mean_N": mean,
                "force_std_N": 2.0, "force_max_N": swing[0],
                "force_min_N": swing[1], "desired_force_N": -10.0,
                "impact_errors_mm_deg": list(impact) + [0.1] * 4}
    runs = {name: run() for name in ("ch8_oc_damping", "ch8_oc_no_damping",
                                     "ch8_bd_damping", "ch9_adaptive")}
    for name, values in changes.items():
        runs[name] = run(**values)
    return runs


def test_contact_tables_sentences_flip_on_the_runs():
    from drake_osc.thesis import contact_tables as T
    runs = _table_runs()
    assert T.contact_sentence(runs).startswith(
        "The contact is held (in contact ≥ 95.0 %) in every run compared")
    split = T.contact_sentence(_table_runs(ch8_bd_damping={"inside": 0.62}))
    assert "; it is not held in ch8_bd_damping (in contact 62.0 %" in split
    # thesis means: −8.6, −8.2, −9.5 N (the no-damping run has none)
    assert T.mean_sentence(runs).startswith(
        "The mean force is closer to f_d (-10 N) than the thesis' in every "
        "run compared")
    assert "; it is not closer to f_d than the thesis' in ch9_adaptive (-8.0 N " \
        "against -9.5 N)" in T.mean_sentence(
            _table_runs(ch9_adaptive={"mean": -8.0}))
    assert T.range_sentence(runs).startswith(
        "The force range (max − min) is narrower than the thesis' in every")
    assert "; it is not narrower than the thesis' in ch8_oc_damping (70.0 N " \
        "against 61 N)" in T.range_sentence(
            _table_runs(ch8_oc_damping={"swing": (10.0, -60.0)}))
    assert T.impact_error_sentence(runs).startswith(
        "The errors e_x, e_y at impact are below the thesis' in every")
    assert "; they are not both below the thesis' in ch9_adaptive" in \
        T.impact_error_sentence(_table_runs(ch9_adaptive={
            "impact": (3.0, 0.5)}))
    assert T.damping_sentence(runs).startswith(
        "Without damping control the contact is held as with it")
    assert "as Fig. 8.3" in T.damping_sentence(
        _table_runs(ch8_oc_no_damping={"inside": 0.5}))
    assert T.damping_sentence(_table_runs(ch8_oc_no_damping={
        "status": "unstable"})).startswith(
        "Without damping control (ch8_oc_no_damping) the run diverges")
    assert T.damping_sentence(_table_runs(ch8_oc_damping={
        "inside": 0.5})).startswith("Without damping control the contact is "
                                    "held, with it not")
    # a missing run: its sentences are left out or say so
    del runs["ch8_oc_no_damping"]
    assert T.damping_sentence(runs) is None
    assert len(T.table_sentences(runs)) == 4
    claims = T.contact_claims(_table_runs())
    assert claims[0]["simulation"] == ("ch8_oc_no_damping: ok, in contact "
                                       "99.0 %, 0 contact losses")
    assert claims[0]["confirmed"] is False


@pytest.mark.slow
def test_contact_tables_quick_run(tmp_path):
    from drake_osc.thesis import contact_tables as T
    summary = T.run(str(tmp_path), quick=True)
    assert set(summary["runs"]) == set(T.CONTACT_RUNS)
    assert_runs_on_the_fast_path(tmp_path)
    for name, figures in summary["runs"].items():
        assert figures["status"] == "ok", name
        assert figures["contact"] is True, name
        assert 0.0 <= figures["fraction_in_contact"] <= 1.0, name
        # from the run's own (plant-rate) metrics
        metrics = json.loads(
            (tmp_path / "runs" / name / "metrics.json").read_text())
        assert figures["force_std_N"] == pytest.approx(metrics["force_std_N"])
    assert summary["sentences"] == T.table_sentences(summary["runs"])
    assert len(summary["claims"]) == 4
    text = (tmp_path / "results.md").read_text()
    assert "thesis Fig. 8.1 / Table 8.1" in text
    assert summary["sentences"][0] in text


def _hydroelastic_force(hint, E, delta, R=0.005):
    """Σ p dA of a compliant sphere (hint, E) pressed δ into a rigid half
    space: the normal force of SurfaceConfig's hydroelastic tip."""
    from pydrake.geometry import (AddCompliantHydroelasticProperties,
                                  AddRigidHydroelasticProperties, HalfSpace,
                                  HydroelasticContactRepresentation,
                                  ProximityProperties, Sphere)
    from pydrake.math import RigidTransform
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.multibody.tree import SpatialInertia, UnitInertia
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(
        time_step=1e-3, contact_model="hydroelastic_with_fallback"), builder)
    ball = plant.AddRigidBody("ball", SpatialInertia(
        mass=0.5, p_PScm_E=np.zeros(3), G_SP_E=UnitInertia.SolidSphere(R)))
    tip = ProximityProperties()
    AddCompliantHydroelasticProperties(hint, E, tip)
    plant.RegisterCollisionGeometry(ball, RigidTransform(), Sphere(R), "tip",
                                    tip)
    surface = ProximityProperties()
    AddRigidHydroelasticProperties(surface)
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform(),
                                    HalfSpace(), "surface", surface)
    plant.Finalize()
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant.SetFreeBodyPose(plant.GetMyContextFromRoot(context), ball,
                          RigidTransform([0.0, 0.0, R - delta]))
    query = scene_graph.get_query_output_port().Eval(
        scene_graph.GetMyContextFromRoot(context))
    force = 0.0
    for s in query.ComputeContactSurfaces(
            HydroelasticContactRepresentation.kPolygon):
        mesh, pressure = s.poly_mesh_W(), s.poly_e_MN()
        for f in range(mesh.num_elements()):
            force += mesh.area(f) * pressure.EvaluateCartesian(
                f, mesh.element_centroid(f))
    return force


def test_hydroelastic_tip_resolution_as_documented():
    """SurfaceConfig's numbers: at 8 µm the 0.2 mm mesh is within ~12 % of
    π E δ², the 1 mm one gives ~30× less force."""
    config = SurfaceConfig()
    E, delta = config.hydroelastic_modulus_Pa, 8e-6
    ideal = np.pi * E * delta ** 2
    fine = _hydroelastic_force(config.hydroelastic_resolution_hint_m, E, delta)
    coarse = _hydroelastic_force(1e-3, E, delta)
    assert 0.85 * ideal < fine < ideal
    assert 20 < ideal / coarse < 40
