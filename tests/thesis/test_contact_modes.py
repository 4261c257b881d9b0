"""Issue 20, item 3: the contact_modes experiment: its judging rules, each
finding sentence flipped on made-up figures, the figures on made-up
signals, and one quick run (the probe's loop against the scenario's, the
probe against Drake's contact law)."""

import json
import math
import os

import numpy as np
import pytest

from drake_osc.thesis import contact_modes as C
from drake_osc.thesis.registry import EXPERIMENTS
from drake_osc.run import metrics as M
from drake_osc.run import runner
from drake_osc.run.scenario import load_scenario
from tests.conftest import assert_runs_on_the_fast_path

NAN = float("nan")


# -- the rules, fixed before the runs ------------------------------------------

def test_the_judging_rules_are_the_ones_written_down():
    assert C.GLIDE_RATIO_RANGE == (0.5, 2.0)
    assert C.LAGGED_LIFT_SHARE == 0.10
    assert C.HOP_RATIO_RANGE == C.GLIDE_RATIO_RANGE
    assert C.MIN_CONTACT_STEPS == 200
    assert C.CONTACT_FRACTION_MARGIN == 0.05
    assert C.LOSS_SECTOR_FRACTION == 0.05
    assert C.MODEL_RANK_CORRELATION == 0.5
    assert C.FREQUENCY_MATCH == 0.25
    assert C.VARIANT_STD_CHANGE == 0.20
    assert C.rules()["glide_ratio_range"] == [0.5, 2.0]


def test_the_study_stays_within_its_budget():
    full, quick = C.plan(False), C.plan(True)
    runs = len(full["glide"]) + len(full["coupling"]) + len(full["variants"])
    assert runs <= 25
    assert C.GLIDE_DURATION_S <= 7.0 and C.COUPLING_DURATION_S <= 7.0
    for study in (quick["glide"], quick["coupling"]):
        assert 2 <= len(study) <= 3
        assert len(study) * C.QUICK_DURATION_S <= 2.0
    # the variants only change what the scenario's config has (no sigma_M)
    for _, overrides in C.VARIANTS.values():
        assert not any("sigma_M" in o for o in overrides)
        load_scenario(C.SCENARIO, overrides)


def test_registered_after_impact_map():
    names = list(EXPERIMENTS)
    assert names[names.index("impact_map") + 1] == "contact_modes"
    assert EXPERIMENTS["contact_modes"] is C.run


# -- study A's figures on made-up signals --------------------------------------

H, K, D = 0.25e-3, 1e7, 5.0


def _probe(n, *, mu, law, v_t=0.06, f=10.0, v_n=0.0, out=(), height=2e-6):
    """Plant steps in steady sliding that obey Drake's `law` ("lagged" or
    "similar") at force f; the steps in `out` are out of contact at
    `height`."""
    probe = np.zeros((len(C.PROBE_FIELDS), n))
    z = v_n - mu * v_t if law == "similar" else v_n
    x0 = f / (K * (1 - D * z)) + H * z  # f = k (x0 − h z)(1 − d z)
    probe[C.PHI] = -x0
    probe[C.IN_PAIR] = 1.0
    probe[C.DEPTH] = x0
    probe[C.V_N] = v_n
    probe[C.V_T] = v_t
    probe[C.F_N] = f
    f_normal = np.full(n, -f)
    for k in out:
        probe[:, k] = 0.0
        probe[C.PHI, k] = height
        f_normal[k] = 0.0
    return np.arange(n) * H, probe, f_normal


def test_similar_lifts_by_mu_h_vt_and_lagged_not():
    for mu in (0.1, 0.4):
        t, probe, f = _probe(400, mu=mu, law="similar")
        g = C.glide_figures(t, probe, f, mu=mu, h=H, k=K, d=D, t_from=0.0)
        assert g["predicted_lift_um"] == pytest.approx(mu * H * 0.06 * 1e6)
        # (x0 − h v_n + h μ v_t)(1 + d μ v_t) − x1: the glide, plus d μ v_t
        # of the force's penetration
        assert g["lift_ratio"] == pytest.approx(1.0, abs=0.1)
        assert g["fraction_in_contact"] == 1.0
        t, probe, f = _probe(400, mu=mu, law="lagged")
        g = C.glide_figures(t, probe, f, mu=mu, h=H, k=K, d=D, t_from=0.0)
        assert g["lift_um"] == pytest.approx(0.0, abs=1e-9)
        assert g["share_pushing_from_above"] == 0.0


def test_a_tip_lifted_above_its_penetration_pushes_from_above():
    # 1 N at μ 0.4: penetration 0.1 µm, glide 6 µm
    t, probe, f = _probe(400, mu=0.4, law="similar", f=1.0)
    g = C.glide_figures(t, probe, f, mu=0.4, h=H, k=K, d=D, t_from=0.0)
    assert g["share_pushing_from_above"] == 1.0


def test_glide_figures_window_heights_and_too_few_steps():
    t, probe, f = _probe(600, mu=0.2, law="similar", out=range(0, 300),
                         height=3e-6)
    g = C.glide_figures(t, probe, f, mu=0.2, h=H, k=K, d=D, t_from=0.0)
    assert g["fraction_in_contact"] == pytest.approx(0.5)
    assert g["height_out_of_contact_um"] == pytest.approx(3.0)
    assert g["height_ratio"] == pytest.approx(3.0 / g["predicted_lift_um"])
    # a window holding only 100 in-contact steps: no lift, no ratio
    g = C.glide_figures(t, probe, f, mu=0.2, h=H, k=K, d=D,
                        t_from=t[500])
    assert g["contact_steps"] == 100
    assert math.isnan(g["lift_um"]) and math.isnan(g["lift_ratio"])
    assert math.isnan(g["height_ratio"])


# -- study A's sentences, flipped ------------------------------------------------

def _glide(approximation, mu, step, **figures):
    return {"approximation": approximation, "mu": mu, "step_ms": step,
            "status": "ok", **figures}


def _glide_rows(similar_ratio=1.05, lagged_lift=0.0, similar_in=0.4,
                lagged_in=0.99, similar_height_ratio=200.0,
                lagged_height_ratio=80.0):
    rows = []
    for mu in (0.1, 0.2):
        for step in (0.25, 0.125):
            predicted = mu * step * 1e-3 * 0.06 * 1e6
            rows.append(_glide("similar", mu, step,
                               lift_um=similar_ratio * predicted,
                               predicted_lift_um=predicted,
                               lift_ratio=similar_ratio,
                               fraction_in_contact=similar_in,
                               height_out_of_contact_um=(
                                   similar_height_ratio * predicted),
                               height_ratio=similar_height_ratio))
            rows.append(_glide("lagged", mu, step, lift_um=lagged_lift,
                               predicted_lift_um=predicted,
                               lift_ratio=lagged_lift / predicted,
                               fraction_in_contact=lagged_in,
                               height_out_of_contact_um=(
                                   lagged_height_ratio * predicted),
                               height_ratio=lagged_height_ratio))
    return rows


def test_glide_verdict_flips_at_the_ratio_range():
    confirmed, text = C.glide_verdict(_glide_rows(similar_ratio=1.05))
    assert confirmed and text.startswith("`similar` glides as documented")
    confirmed, text = C.glide_verdict(_glide_rows(similar_ratio=2.5))
    assert not confirmed and "is not μ h v_t everywhere" in text
    assert "μ 0.1, 0.25 ms: 2.50" in text
    confirmed, _ = C.glide_verdict(_glide_rows(similar_ratio=0.45))
    assert not confirmed
    rows = _glide_rows()
    rows[0]["lift_ratio"] = NAN  # one (μ, h) without a figure fails it
    assert not C.glide_verdict(rows)[0]
    assert not C.glide_verdict([r for r in rows
                                if r["approximation"] == "lagged"])[0]


def test_lagged_verdict_flips_at_ten_percent_of_similar():
    confirmed, text = C.lagged_verdict(_glide_rows(lagged_lift=0.0))
    assert confirmed and text.startswith("`lagged` does not glide")
    assert "its normal law is the contact law itself" in text
    # 0.2 µm: 25 % of similar's at μ 0.1, 0.125 ms (0.75 µm × 1.05)
    confirmed, text = C.lagged_verdict(_glide_rows(lagged_lift=0.2))
    assert not confirmed and text.startswith("`lagged` lifts too")
    assert "μ 0.1, 0.125 ms: 25.4 %" in text
    # 0.07 µm: 8.9 % there, 4.4 % at 0.25 ms, under 10 % everywhere
    assert C.lagged_verdict(_glide_rows(lagged_lift=0.07))[0]
    confirmed, text = C.lagged_verdict(_glide_rows(lagged_lift=-0.2))
    assert not confirmed  # a lift either way counts
    small = _glide_rows(lagged_lift=1e-5)
    confirmed, text = C.lagged_verdict(small)
    assert confirmed and "contact law itself" not in text


def test_hop_sentence_tells_the_glide_from_a_bounce():
    text = C.hop_sentence(_glide_rows(similar_height_ratio=1.2,
                                      lagged_height_ratio=80.0))
    assert "`similar`'s tip" in text and "its hop is the glide" in text
    assert "`lagged`'s tip" in text and "hops far higher than the glide" in text
    text = C.hop_sentence(_glide_rows(similar_height_ratio=300.0))
    assert "its hop is the glide" not in text
    rows = _glide_rows(similar_height_ratio=1.2)
    rows[0]["height_ratio"] = 50.0
    assert "near the glide at some (μ, h), not at others" in C.hop_sentence(
        rows)
    rows = _glide_rows(lagged_height_ratio=NAN)
    assert "`lagged` is never out of contact long enough" in C.hop_sentence(
        rows)


def test_contact_fraction_sentence_flips():
    assert C.contact_fraction_sentence(_glide_rows()).startswith(
        "`lagged` keeps the contact at every (μ, h)")
    assert C.contact_fraction_sentence(_glide_rows(
        similar_in=0.99, lagged_in=0.4)).startswith(
        "`similar` keeps the contact")
    assert C.contact_fraction_sentence(_glide_rows(
        similar_in=0.97, lagged_in=0.99)).startswith("neither approximation")


# -- study B's figures and sentences on made-up data ---------------------------

def test_rank_correlation_and_longest_stretch():
    assert C.rank_correlation([1, 2, 3, 4], [10, 20, 30, 40]) == \
        pytest.approx(1.0)
    assert C.rank_correlation([1, 2, 3, 4], [4, 3, 2, 1]) == \
        pytest.approx(-1.0)
    assert C.rank_correlation([1, 2, 3, 4], [0, 0, 1, 1]) == \
        pytest.approx(0.894, abs=1e-3)
    assert math.isnan(C.rank_correlation([1, 1, 1], [1, 2, 3]))
    assert C.longest_stretch([0, 1, 1, 0, 1, 1, 1, 0]) == (4, 7)
    assert C.longest_stretch([1, 1]) == (0, 2)
    assert C.longest_stretch([0, 0]) == (0, 0)


def test_sector_and_command_frequencies():
    dt = 1e-3
    t = np.arange(0, 2.0, dt)
    direction = np.where(t < 1.0, 10.0, 100.0)
    f_z = -10 + np.where(t < 1.0, np.sin(2 * np.pi * 40 * t),
                         np.sin(2 * np.pi * 20 * t))
    sector = {"from_deg": 0.0, "to_deg": 30.0}
    assert C.sector_frequency_hz(direction, f_z, dt, sector) == \
        pytest.approx(40.0, abs=1.0)
    short = np.where(t < 0.05, 10.0, 100.0)
    assert math.isnan(C.sector_frequency_hz(short, f_z, dt, sector))
    F = np.zeros((6, t.size))
    F[3] = 0.1 * np.sin(2 * np.pi * 30 * t)
    F[4] = 2.0 * np.sin(2 * np.pi * 25 * t)
    frequency, axis = C.rotational_command_frequency_hz(t, F, 0.0)
    assert axis == 4 and frequency == pytest.approx(25.0, abs=1.0)


def _bins(out, std):
    edges = np.linspace(-180, 180, len(out) + 1)
    return [{"from_deg": float(lo), "to_deg": float(hi), "samples": 100,
             "fraction_out_of_contact": o, "force_std_N": s,
             "force_min_N": -20.0}
            for lo, hi, o, s in zip(edges[:-1], edges[1:], out, std)]


def _model(radius, frequency=39.0):
    edges = np.linspace(-180, 180, len(radius) + 1)
    return {"sectors": [{"from_deg": float(lo), "to_deg": float(hi),
                         "direction_deg": 0.5 * (lo + hi),
                         "spectral_radius": r, "frequency_hz": frequency,
                         "damping_ratio": -0.01}
                        for lo, hi, r in zip(edges[:-1], edges[1:], radius)],
            "no_friction": {"spectral_radius": 1.005, "frequency_hz": 26.0,
                            "damping_ratio": -0.03}}


RADIUS = [1.016, 1.015, 1.012, 1.005, 1.02, 1.05, 1.07, 1.05, 1.02, 1.005,
          1.013, 1.016]


def test_worst_and_best_sector_with_ties_broken_by_std():
    worst, best = C.worst_and_best(_bins([0.0] * 12, list(range(12))))
    assert worst["force_std_N"] == 11 and best["force_std_N"] == 0
    worst, best = C.worst_and_best(_bins([0.1] + [0.0] * 11, [1.0] * 12))
    assert worst["from_deg"] == -180.0


def test_model_direction_verdict_flips():
    losing = _bins([5 * (r - 1.0) for r in RADIUS], [2.0] * 12)
    confirmed, name, r, text = C.model_direction_verdict(
        {"direction_bins": losing}, _model(RADIUS))
    assert confirmed and name == "fraction_out_of_contact"
    assert r == pytest.approx(1.0)
    assert text.startswith("the model predicts which directions lose contact")
    reversed_bins = _bins([5 * (1.1 - r) for r in RADIUS], [2.0] * 12)
    confirmed, _, _, text = C.model_direction_verdict(
        {"direction_bins": reversed_bins}, _model(RADIUS))
    assert not confirmed
    assert text.startswith("the model does not predict which directions "
                           "lose contact")
    # no sector loses contact: the force's std is ranked instead
    holding = _bins([0.01] * 12, [10 * r for r in RADIUS])
    confirmed, name, _, text = C.model_direction_verdict(
        {"direction_bins": holding}, _model(RADIUS))
    assert confirmed and name == "force_std_N"
    assert "which directions vibrate most" in text
    confirmed, _, _, text = C.model_direction_verdict(
        {"direction_bins": holding}, _model([1.005] * 12))
    assert confirmed is None and "cannot rank" in text


def test_model_frequency_verdict_flips_at_a_quarter():
    bins = _bins([0.0] * 6 + [0.3] + [0.0] * 5, [1.0] * 12)
    worst, _ = C.worst_and_best(bins)
    row = {"direction_bins": bins, "worst_sector": worst,
           "worst_sector_force_frequency_Hz": 45.0}
    confirmed, text = C.model_frequency_verdict(row, _model(RADIUS, 39.0))
    assert confirmed and "is the simulated vibration" in text
    row["worst_sector_force_frequency_Hz"] = 52.0  # 33 % above 39 Hz
    confirmed, text = C.model_frequency_verdict(row, _model(RADIUS, 39.0))
    assert not confirmed and "is not the simulated vibration" in text
    row["worst_sector_force_frequency_Hz"] = NAN
    assert C.model_frequency_verdict(row, _model(RADIUS))[0] is None


def _coupling(mu, fraction, std, variant=None, **more):
    return {"mu": mu, "variant": variant, "status": "ok",
            "fraction_in_contact": fraction, "force_std_N": std,
            "force_min_N": -25.0, **more}


def test_friction_trend_sentence_flips():
    costs = [_coupling(0.0, 1.0, 2.0), _coupling(0.2, 0.97, 3.0),
             _coupling(0.6, 0.80, 9.0)]
    assert C.friction_trend_sentence(costs).startswith(
        "With `lagged`, friction costs contact")
    holds = [_coupling(0.0, 1.0, 2.0), _coupling(0.6, 0.99, 9.0)]
    assert "the contact holds at every μ" in C.friction_trend_sentence(holds)
    barely = [_coupling(0.0, 0.90, 2.0), _coupling(0.6, 0.88, 9.0)]
    assert "friction barely changes the contact" in \
        C.friction_trend_sentence(barely)


def test_direction_sentence_names_the_worst_and_best_sector():
    bins = _bins([0.0] * 6 + [0.3] + [0.0] * 5, [1.0] * 6 + [7.0] + [1.0] * 5)
    worst, best = C.worst_and_best(bins)
    text = C.direction_sentence({"mu": 0.4, "worst_sector": worst,
                                 "best_sector": best})
    assert "toward 0…30° (0° = +x) the tool is out of contact 30 %" in text


def test_friction_free_sentence_flips():
    model = _model(RADIUS)
    text = C.friction_free_sentence(_coupling(0.0, 1.0, 2.0), model)
    assert "the simulation holds where the model diverges" in text
    text = C.friction_free_sentence(_coupling(0.0, 0.5, 2.0), model)
    assert "as the model's unstable mode would have it" in text
    model["no_friction"]["spectral_radius"] = 0.999
    text = C.friction_free_sentence(_coupling(0.0, 1.0, 2.0), model)
    assert "loop is stable" in text and "diverges" not in text


def test_variant_sentence_flips():
    base = _coupling(0.4, 0.80, 6.0)
    better = _coupling(0.4, 0.90, 6.0, variant="v")
    worse = _coupling(0.4, 0.70, 6.0, variant="v")
    same = _coupling(0.4, 0.82, 6.5, variant="v")
    assert "improves the contact" in C.variant_sentence(
        "v", "d", base, better, None, None)
    assert "worsens the contact" in C.variant_sentence(
        "v", "d", base, worse, None, None)
    assert "makes no material change" in C.variant_sentence(
        "v", "d", base, same, None, None)
    # both keep contact: the force's std decides
    base, quieter = _coupling(0.4, 1.0, 6.0), _coupling(0.4, 1.0, 4.0)
    assert "improves the contact" in C.variant_sentence(
        "v", "d", base, quieter, None, None)
    louder = _coupling(0.4, 1.0, 7.5)
    assert "worsens the contact" in C.variant_sentence(
        "v", "d", base, louder, None, None)
    failed = dict(louder, status="unstable", message="diverged")
    assert "fails (unstable: diverged)" in C.variant_sentence(
        "v", "d", base, failed, None, None)
    bins = _bins([0.0] * 6 + [0.3] + [0.0] * 5, [1.0] * 12)
    base["worst_sector"], _ = C.worst_and_best(bins)
    text = C.variant_sentence("v", "d", base, quieter, _model(RADIUS),
                              _model([r - 0.01 for r in RADIUS]))
    assert "the model's ρ toward 0…30° 1.0700 → 1.0600" in text


# -- one quick run -----------------------------------------------------------------

@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("contact_modes"))
    return out, C.run(out, quick=True)


def test_quick_run_writes_its_report(quick_run):
    out, summary = quick_run
    assert summary["quick"]
    assert_runs_on_the_fast_path(out)
    with open(os.path.join(out, "results.md")) as f:
        text = f.read()
    assert "quick runs" in text and "## A." in text and "## B." in text
    with open(os.path.join(out, "results.json")) as f:
        saved = json.load(f)
    assert saved["rules"]["glide_ratio_range"] == [0.5, 2.0]
    assert [r["approximation"] for r in saved["glide"]["runs"]] == [
        "similar", "lagged"]
    # the switch's mode log found on the fast path (controller.mode)
    assert all("modes" in r for r in saved["glide"]["runs"])
    assert [r["mu"] for r in saved["coupling"]["runs"]] == [0.0, 0.4]
    for r in saved["coupling"]["runs"]:
        assert r["status"] == "ok" and len(r["model"]["sectors"]) == 12
    for label in ("glide_similar_mu0.4_250us", "coupling_mu0.4"):
        assert os.path.isfile(os.path.join(out, "runs", label, "log.npz"))


def test_the_probe_sees_drakes_contact_law(quick_run):
    """On the quick runs' in-contact plant steps: `lagged`'s force is
    k (x₀ − h v_n)(1 − d v_n) to rounding; `similar`'s is that law at
    z = v_n − μ ‖v_t‖ (to the soft norm of v_t), not at v_n."""
    out, _ = quick_run
    for approximation in C.GLIDE_APPROXIMATIONS:
        label = C.glide_label(approximation, 0.4, 0.25)
        _, logs = runner.read_outputs(os.path.join(out, "runs", label))
        t, probe = logs[C.PROBE_LOG]
        t_f, f_W = M.contact_force_log(logs)
        assert np.array_equal(t, t_f)
        touching = M.in_contact(f_W[2])
        assert touching.sum() > 10
        np.testing.assert_array_equal(probe[C.IN_PAIR, touching], 1.0)
        np.testing.assert_allclose(probe[C.F_N, touching],
                                   np.abs(f_W[2, touching]), rtol=1e-12)
        x0, v_n, v_t, f = (probe[i, touching]
                           for i in (C.DEPTH, C.V_N, C.V_T, C.F_N))
        h = 0.25e-3

        def law(z):
            return K * (x0 - h * z) * (1 - D * z)
        if approximation == "lagged":
            np.testing.assert_allclose(law(v_n), f, atol=1e-6)
        else:
            # Drake's soft norm of v_t (stiction tolerance ε = 1e-4 m/s)
            # shifts the force by about k h μ ε = 0.1 N
            np.testing.assert_allclose(law(v_n - 0.4 * v_t), f, rtol=0.02,
                                       atol=0.2)
            assert np.max(np.abs(law(v_n) - f)) > 1.0


def test_the_probed_loop_simulates_the_scenarios_numbers(quick_run):
    out, _ = quick_run
    spec = C.glide_spec("lagged", 0.4, 0.25, C.QUICK_DURATION_S)
    _, probed = runner.read_outputs(os.path.join(out, "runs", spec.label))
    plain = runner.run(load_scenario(spec.scenario, spec.overrides),
                       name=spec.scenario)
    assert set(plain.logs) | {C.PROBE_LOG} == set(probed)
    for name, (t, data) in plain.logs.items():
        np.testing.assert_array_equal(probed[name][0], t, err_msg=name)
        np.testing.assert_array_equal(probed[name][1], data, err_msg=name)


# -- post hoc: the switch's modes ------------------------------------------------

def test_mode_at_holds_the_1ms_log_over_the_plant_steps():
    mode_times = np.array([0.0, 1e-3, 2e-3])
    modes = np.array([0, 1, 2])
    times = np.arange(12) * 0.25e-3
    np.testing.assert_array_equal(C.mode_at(times, mode_times, modes),
                                  [0] * 4 + [1] * 4 + [2] * 4)


def test_mode_figures_split_the_window_by_mode():
    dt = 1e-3
    times = np.arange(2000) * dt
    mode = np.where(times < 1.0, 1, 2)  # damping, then force/motion
    f = np.full(times.size, -10.0)
    f[100:2000:200] = 0.0  # one-step hops: 5 in damping, 5 in force/motion
    f[1100] = -10.0  # one fewer in force/motion
    figures = C.mode_figures(times, f, mode, t_from=0.0)
    assert figures["first_force_motion_s"] == pytest.approx(1.0)
    damping, force_motion = (figures["modes"][name]
                             for name in ("damping", "force_motion"))
    assert damping["share"] == pytest.approx(0.5)
    assert damping["contact_losses_per_s"] == pytest.approx(5.0)
    assert force_motion["contact_losses_per_s"] == pytest.approx(4.0)
    assert figures["contact_losses_per_s"] == pytest.approx(4.5)
    assert "approach" not in figures["modes"]
    never = C.mode_figures(times, f, np.ones(times.size, int), t_from=0.0)
    assert never["first_force_motion_s"] is None


def test_force_motion_figures_use_only_force_motion_samples():
    dt = 1e-3
    n = 2000
    direction = np.where(np.arange(n) < 1000, 10.0, 100.0)
    f_W = np.zeros((3, n))
    f_W[2] = -10.0 + np.sin(2 * np.pi * 30 * np.arange(n) * dt)
    f_W[2, :1000:10] = 0.0  # out of contact, but in the approach
    mode = np.where(np.arange(n) < 1000, 0, 2)
    figures = C.force_motion_figures(direction, f_W, mode, 0.2, dt)
    assert figures["samples"] == 1000
    assert figures["fraction_in_contact"] == 1.0
    assert figures["contact_losses"] == 0
    assert figures["worst_sector"]["from_deg"] == 90.0
    assert figures["force_frequency_Hz"] == pytest.approx(30.0, abs=1.0)
    assert figures["worst_sector_force_frequency_Hz"] == pytest.approx(
        30.0, abs=1.0)
    assert C.force_motion_figures(direction, f_W, np.zeros(n, int), 0.2,
                                  dt) == {"samples": 0}


def test_impact_phase_sentence_flips():
    rows = _glide_rows()
    for r in rows:
        similar = r["approximation"] == "similar"
        r["contact_losses_per_s"] = 400.0 if similar else 3.0
        r["first_force_motion_s"] = None if similar else 0.62
    text = C.impact_phase_sentence(rows)
    assert "`similar` reaches force/motion control in 0 of 4 runs" in text
    assert "`lagged` reaches force/motion control in 4 of 4 runs" in text
    assert text.endswith("`similar` loses it more often at every (μ, h).")
    rows[1]["contact_losses_per_s"] = 500.0  # lagged, μ 0.1, 0.25 ms
    assert text != C.impact_phase_sentence(rows)
    assert "no consistent order" in C.impact_phase_sentence(rows)
    for r in rows:
        r["contact_losses_per_s"] = 1.0 if r["approximation"] == "similar" \
            else 2.0
    assert "`lagged` loses it more often" in C.impact_phase_sentence(rows)


def test_friction_free_sentence_compares_the_frequency():
    model = _model(RADIUS)  # no friction: 26 Hz
    text = C.friction_free_sentence(
        _coupling(0.0, 0.99, 2.0, force_frequency_Hz=23.0), model)
    assert "vibrates at 23 Hz: the model's mode" in text
    text = C.friction_free_sentence(
        _coupling(0.0, 0.99, 2.0, force_frequency_Hz=40.0), model)
    assert "not the model's mode" in text


def test_friction_trend_sentence_names_its_samples():
    rows = [_coupling(0.0, 1.0, 2.0), _coupling(0.6, 0.80, 9.0)]
    assert C.friction_trend_sentence(rows, "In force/motion control") \
        .startswith("In force/motion control, friction costs contact")


def test_single_run_caveat_reports_the_spread():
    rows = _glide_rows(lagged_in=0.99)
    rows[1]["fraction_in_contact"] = 0.40
    assert "spans 40 %–99 %" in C.single_run_caveat(rows)
    assert C.single_run_caveat(rows[:2]) == ""
