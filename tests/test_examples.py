"""Every example runs, in a short mode, and says what it claims to say."""

import importlib.util
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from drake_osc.run.runner import run
from drake_osc.run.scenario import ScenarioError, load_scenario, scenario_names

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXAMPLES = os.path.join(ROOT, "examples")
EXAMPLE_FILES = sorted(f for f in os.listdir(EXAMPLES) if f.endswith(".py"))


def _load(filename):
    spec = importlib.util.spec_from_file_location(
        f"example_{filename[:-3]}", os.path.join(EXAMPLES, filename))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("filename", EXAMPLE_FILES)
def test_every_example_is_a_program_with_run_main_and_duration(filename):
    module = _load(filename)
    assert callable(module.run) and callable(module.main)
    assert module.__doc__, "an example opens with what it shows"
    result = subprocess.run(
        [sys.executable, os.path.join(EXAMPLES, filename), "--help"],
        check=False, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "--duration" in result.stdout


def test_observer_controller_in_code_equals_the_scenario():
    """The loop built by hand is the one `drake-osc run ch4_roc` builds."""
    example = _load("observer_controller_in_code.py")
    by_hand = example.run(duration=1.0)
    scenario = load_scenario("ch4_roc", ["duration_s=1.0",
                                         "metrics.error_window_s=[0.5, -1]"])
    metrics = run(scenario, name="ch4_roc").metrics
    assert by_hand["position_mm"] == pytest.approx(
        metrics["max_abs_position_error_mm"], rel=1e-9)
    assert by_hand["orientation_deg"] == pytest.approx(
        metrics["max_abs_orientation_error_deg"], rel=1e-9)
    assert by_hand["velocity_rms_error_rad_s"] == pytest.approx(
        metrics["velocity_rms_error"], rel=1e-9)
    assert max(by_hand["position_mm"]) < 2.0


def test_unit_test_example_passes():
    example = _load("unit_test_a_system.py")
    result = example.run()
    assert result["torque_error_Nm"] <= 1e-9 * result["torque_scale_Nm"]
    assert result["tracking_error_error"] <= 1e-12
    assert not result["has_direct_feedthrough_to_actuation"]
    cli = subprocess.run(
        [sys.executable, os.path.join(EXAMPLES, "unit_test_a_system.py")],
        check=False, capture_output=True, text=True, timeout=120)
    assert cli.returncode == 0 and "PASS" in cli.stdout


def _contact_scenario_missing():
    """Why the shipped ch. 8 scenario cannot be used, or None."""
    if "ch8_oc_damping" not in scenario_names():
        return "ch8_oc_damping is not listed by `drake-osc list`"
    try:
        load_scenario("ch8_oc_damping")
    except ScenarioError as e:
        return f"ch8_oc_damping does not load: {e}"
    return None


def test_contact_task_example(tmp_path):
    # A shipped scenario that does not load is a bug: fail, do not skip.
    missing = _contact_scenario_missing()
    assert missing is None, missing
    example = _load("contact_task.py")
    metrics = example.run(gap_mm=5.0, force_N=12.0, duration=3.0,
                          out_dir=str(tmp_path))
    assert metrics["status"] == "ok", metrics.get("message")
    assert metrics.get("contact") is True
    assert (tmp_path / "contact_force.png").is_file()


def test_swap_velocity_source_example():
    example = _load("swap_velocity_source.py")
    variants = example.variants("ch3_oc", 0.6)
    assert variants["observer"].controller.velocity_source == "observer"
    assert variants["backward_difference"].controller.velocity_source == \
        "backward_difference"
    assert variants["backward_difference"].controller.k_nd == list(
        example.BD_K_ND)
    # The dataclass route is the --set route.
    assert variants["backward_difference"] == load_scenario("ch3_oc", [
        "duration_s=0.6", "metrics.error_window_s=[0.3, -1]",
        "controller.velocity_source=backward_difference",
        f"controller.k_nd={list(example.BD_K_ND)}",
        f"controller.k_s={list(example.BD_K_S)}"])
    results = example.run(duration=0.6)
    for label in ("observer", "backward_difference"):
        assert results[label]["status"] == "ok"
        assert len(results[label]["velocity_rms_error"]) == 6


def test_tilted_wipe_example_presses_and_wipes_along_the_surface():
    """A user's own task through the reference ports: contact is made, the
    controller ends in force/motion control pressing at the profile over
    the last second, the wipe and the turn to the normal are tracked."""
    example = _load("tilted_wipe.py")
    figures = example.run(duration=5.0)
    assert figures["contact"]
    assert 0.3 < figures["impact_time_s"] < 1.5  # 5 mm at 10 mm/s, after the turn
    assert figures["final_mode"] == 2
    # the contact target: it presses at the profile over its last second
    assert figures["last_second_fraction_in_contact"] >= 0.95
    assert abs(figures["last_second_normal_force_mean_error_N"]) <= 1.5
    assert figures["wipe_max_abs_error_along_x_mm"] < 10.0
    assert figures["orientation_max_abs_error_deg"] < 1.0
    normal = example.surface_normal(10.0)
    assert normal @ [0.0, 0.0, 1.0] == pytest.approx(np.cos(np.deg2rad(10.0)))


def test_tilted_wipe_options_reach_the_truth_arm_and_the_observer():
    """--friction-preset, --orientation-observer-gain and --force-range-n
    (the wipe's diagnostics) change the station's joint friction, the
    observer's k on the orientation axes only and the force profile; bad
    values are refused by name."""
    example = _load("tilted_wipe.py")
    diagram, _, _ = example.build(friction_preset="none",
                                  orientation_observer_gain=64.0)
    friction = diagram.GetSubsystemByName("station").GetSubsystemByName(
        "joint_friction")._params
    assert not np.any(np.concatenate([friction.viscous, friction.coulomb,
                                      friction.static]))
    k = diagram.GetSubsystemByName("observer").k()
    np.testing.assert_array_equal(k[3:], [64.0] * 3)
    np.testing.assert_array_equal(k[:3], example.thesis.CH8_OC_K[:3])
    default, _, _ = example.build()
    assert np.any(default.GetSubsystemByName("station").GetSubsystemByName(
        "joint_friction")._params.coulomb)
    with pytest.raises(ValueError, match="station.friction.preset = 'dry'"):
        example.build(friction_preset="dry")
    _, _, task = example.build(force_range_N=(10.0, 20.0))
    n = task["normal"]
    np.testing.assert_allclose(task["force"].values_N, [-10.0 * n, -20.0 * n])
    with pytest.raises(ValueError, match=r"force_range_N\[1\] = -1.0"):
        example.build(force_range_N=(10.0, -1.0))


def test_contact_flights_example_names_the_joints_that_reversed(tmp_path,
                                                                 capsys):
    """A made-up run: two flights from 1 s after the impact, the longer one
    0.1 s after joint 2 reverses, the other after no reversal; the example
    sorts them by duration and names joint 2 for the first only. A run
    without an impact is refused."""
    from drake_osc.run.runner import write_outputs

    example = _load("contact_flights.py")
    dt = 1e-4
    t = np.arange(0.0, 3.0, dt)
    f_W = np.zeros((6, t.size))
    f_W[2] = -10.0 * (t >= 0.5)
    f_W[2, (t >= 2.0) & (t < 2.05)] = 0.0   # 50 ms flight, after joint 2
    f_W[2, (t >= 2.05) & (t < 2.052)] = -80.0  # its re-impact
    f_W[2, (t >= 1.7) & (t < 1.71)] = 0.0   # 10 ms flight, no reversal
    state = np.zeros((12, t.size))
    state[6:] = 0.1
    state[7] = np.where(t < 1.9, 0.1, -0.1)  # joint 2 reverses at 1.9 s
    metrics = {"impact_time_s": 0.5, "contact_losses": 2, "force_min_N": -80.0}
    write_outputs(str(tmp_path), metrics, {
        "cheat.f_contact_W.plant_rate": (t, f_W), "cheat.state": (t, state)})
    example.main([str(tmp_path), "--top", "2"])
    lines = capsys.readouterr().out.splitlines()
    assert "at 2.000 s for 50.0 ms, re-impact -80.0 N" in lines[1]
    assert lines[1].endswith("before: 2")
    assert "at 1.700 s for 10.0 ms" in lines[2]
    assert lines[2].endswith("before: none")
    with pytest.raises(ValueError, match="no impact"):
        example.flights_with_reversals({"impact_time_s": None}, {})
    # A scenario is simulated first (here: to just past the settled window).
    metrics, flights = example.run("ch8_oc_damping", duration=1.7)
    assert metrics["impact_time_s"] < 0.7
    assert len(flights) <= metrics["contact_losses"]
    assert all(f["start_s"] >= metrics["impact_time_s"] + 1.0 for f in flights)


def test_ch9_adaptation_study_rows_and_its_rule():
    """The ch. 9 study runs a variant with its own wiring (f̂ to the observer
    only) and one by configuration, and its judging rule is the
    four contact targets: a made-up row passes, and fails on each one alone."""
    example = _load("ch9_adaptation_in_contact.py")
    rows = example.run(duration=0.8, only=["thesis",
                                           "fixed_truth_observer_only",
                                           "fixed_truth_dry"])
    assert [r["variant"] for r in rows] == ["thesis",
                                            "fixed_truth_observer_only",
                                            "fixed_truth_dry"]
    assert all(r["status"] == "ok" for r in rows)
    assert json.loads(json.dumps(rows)) == rows  # --rows / --join
    assert rows[1]["vis"] == pytest.approx(rows[1]["vis_true"])  # θ̂ = θ
    # Some blocks of the truth: θ̂'s viscous 0, its Coulomb + static true.
    assert rows[2]["vis"] == 0.0
    assert rows[2]["cs"] == pytest.approx(rows[2]["cs_true"])
    # The study's overrides reach every variant's scenario.
    scenario = example.scenario_of(example.VARIANTS[1], 0.8,
                                   ("controller.friction.sign_velocity=desired",))
    assert scenario.controller.friction.sign_velocity == "desired"
    # One joint's dry truth only: its Coulomb + static block true, the
    # others 0, every viscous true.
    joint = example.VARIANTS[[v.name for v in example.VARIANTS].index(
        "fixed_truth_dry_joint2")]
    theta = np.array(example.scenario_of(joint, 0.8).controller.friction
                     .theta_hat_initial).reshape(3, 6)
    truth = example.true_theta(example.scenario_of(joint, 0.8)).reshape(3, 6)
    assert np.array_equal(theta[0], truth[0])
    assert np.array_equal(theta[1:, 1], truth[1:, 1])
    assert not np.any(np.delete(theta[1:], 1, axis=1))
    good = {"in_contact": 0.97, "mean": -10.2, "std": 3.0, "min": -30.0}
    assert example.meets_targets(good)
    for key, bad in (("in_contact", 0.9), ("mean", -12.0), ("std", 6.0),
                     ("min", -50.0)):
        assert not example.meets_targets({**good, key: bad})


def test_ch9_joint_finding_follows_the_rows():
    """The per-joint rule on made-up rows: a joint that breaks the contact
    and is stuck more often than the median is measured as 'a nearly still
    joint'; the same joint moving most of the time is not; no joint
    breaking it says so."""
    example = _load("ch9_adaptation_in_contact.py")
    stuck = [0.1, 0.2, 0.3, 0.7, 0.8, 0.9]

    def rows(contact):
        return ([{"variant": "fixed_truth_viscous", "stuck": stuck,
                  "in_contact": 0.99}]
                + [{"variant": f"fixed_truth_dry_joint{j}", "stuck": stuck,
                    "in_contact": contact.get(j, 0.99)} for j in range(1, 7)])

    finding = example.joint_finding(rows({5: 0.6}))
    assert finding["breaks"] == [5] and finding["still_joint_measured"]
    assert "(measured)" in example.joint_finding_text(finding)
    finding = example.joint_finding(rows({1: 0.6}))
    assert finding["breaks"] == [1] and not finding["still_joint_measured"]
    assert "not what the rows show" in example.joint_finding_text(finding)
    finding = example.joint_finding(rows({}))
    assert finding["breaks"] == [] and not finding["still_joint_measured"]
    assert "it takes several" in example.joint_finding_text(finding)
    assert example.joint_finding(rows({})[:-1]) is None
    broken = rows({5: 0.6})
    broken[0]["in_contact"] = 0.9  # the viscous baseline loses the contact
    finding = example.joint_finding(broken)
    assert not finding["baseline_holds"]
    assert not finding["still_joint_measured"]
    assert "no verdict" in example.joint_finding_text(finding)


def test_ch9_ramp_finding_follows_the_rows():
    """The ramp rule on made-up rows: more contact and less std with no
    target lost helps; a target lost, or more std, does not; different
    replicates give no verdict."""
    example = _load("ch9_adaptation_in_contact.py")

    def rows(step, ramp):
        return [{"variant": name, "replicate": k, **figures}
                for name, figures in (("desired_standstill", step),
                                      ("desired_standstill_ramp", ramp))
                for k in range(2)]

    step = {"in_contact": 0.94, "mean": -10.0, "std": 7.7, "min": -238.0}
    better = {"in_contact": 0.968, "mean": -10.0, "std": 4.8, "min": -145.0}
    finding = example.ramp_finding(rows(step, better))
    assert finding["helps"] and finding["targets_met"] == {
        "desired_standstill": 1, "desired_standstill_ramp": 3}
    assert "the ramp helps" in example.ramp_finding_text(finding)
    lost_mean = {**step, "in_contact": 0.945, "std": 7.0, "mean": -12.0}
    finding = example.ramp_finding(rows(step, lost_mean))
    assert not finding["helps"] and finding["targets_met"][
        "desired_standstill_ramp"] == 0
    more_std = {**better, "std": 8.0}
    finding = example.ramp_finding(rows(step, more_std))
    assert not finding["helps"]
    assert "does not help" in example.ramp_finding_text(finding)
    assert example.ramp_finding(rows(step, better)[:3]) is None


def test_ch9_blamed_joint_rows_and_their_rule():
    """The blamed joint's band and ramp rows: only that joint's dry blocks
    at the truth, the sign at q̇_d with the band, the ramp in one of them;
    the rule's three verdicts on made-up rows."""
    example = _load("ch9_adaptation_in_contact.py")
    by_name = {v.name: v for v in example.VARIANTS}
    j = example.BLAMED_JOINT
    band = example.scenario_of(by_name[f"fixed_truth_dry_joint{j}_band"], 0.8)
    ramp = example.scenario_of(by_name[f"fixed_truth_dry_joint{j}_ramp"], 0.8)
    for scenario in (band, ramp):
        friction = scenario.controller.friction
        theta = np.array(friction.theta_hat_initial).reshape(3, 6)
        assert not np.any(np.delete(theta[1:], j - 1, axis=1))
        assert np.all(theta[1:, j - 1] > 0.0)
        assert friction.sign_velocity == "desired" and not friction.enabled
        assert friction.sign_standstill_rad_s == example.STANDSTILL_RAD_S
    assert band.controller.friction.sign_ramp_rad_s == 0.0
    assert ramp.controller.friction.sign_ramp_rad_s == example.RAMP_RAD_S

    def rows(band_share, ramp_share):
        return [{"variant": f"fixed_truth_dry_joint{j}_{shape}",
                 "in_contact": share}
                for shape, share in (("band", band_share),
                                     ("ramp", ramp_share))]

    for shares, verdict, words in (
            ((0.97, 0.98), "band restores", "does not break it"),
            ((0.80, 0.97), "ramp restores", "the ramp restores it"),
            ((0.80, 0.90), "neither restores", "neither the band")):
        finding = example.blamed_joint_finding(rows(*shares))
        assert finding["verdict"] == verdict
        assert words in example.blamed_joint_finding_text(finding)
    assert example.blamed_joint_finding(rows(0.9, 0.9)[:1]) is None


def test_ch9_flip_wrench_is_the_torque_step_through_the_jacobian():
    """J(q0)ᵀ W = diag(2 (τ_cou + τ_sti)): each column of the flip wrench is
    exactly joint j's dry-compensation step, seen at the tip."""
    from drake_osc.analysis.force_loop import start_state

    example = _load("ch9_adaptation_in_contact.py")
    scenario = load_scenario(example.SCENARIO)
    wrench = example.flip_wrench(scenario)
    _, _, state = start_state(scenario.station)
    theta = example.true_theta(scenario).reshape(3, -1)
    np.testing.assert_allclose(np.asarray(state.J).T @ wrench,
                               np.diag(2.0 * (theta[1] + theta[2])),
                               atol=1e-9)


def test_plant_step_halving_applies_the_convergence_rule():
    """Two plant steps of a short contact run, two replicates each: a row of
    figures per replicate, one verdict by contact_convergence.figures_converged
    on replicate 0 and one by figures_converged_over_replicates on all."""
    from drake_osc.thesis import contact_convergence as C

    example = _load("plant_step_halving.py")
    runs, verdicts = example.run("ch8_oc_damping", (0.25, 0.125), 2.0,
                                 replicates=2)
    assert list(runs) == [0.25, 0.125]
    assert all(len(figures) == 2 for figures in runs.values())
    assert all(f["status"] == "ok" and f["contact"]
               for figures in runs.values() for f in figures)
    (coarse, fine, single, replicated), = verdicts
    assert (coarse, fine) == (0.25, 0.125)
    assert single == C.figures_converged(runs[0.25][0], runs[0.125][0])
    assert replicated == C.figures_converged_over_replicates(runs[0.25],
                                                             runs[0.125])


def test_your_task_space_controller_tracks_the_circle():
    """A user's TaskSpaceController subclass on the front end: the PD with
    the observer's velocity follows the 50 mm circle within a few mm, and
    without its stiffness it does not."""
    example = _load("your_task_space_controller.py")
    errors = example.run(duration=4.0)
    assert max(errors["position_mm"]) < 8.0
    assert max(errors["orientation_deg"]) < 4.0
    limp = example.run(duration=4.0, k_p=0.0)
    assert max(limp["position_mm"]) > 20.0


def test_your_joint_space_controller_reaches_the_step():
    """A user's joint-space LeafSystem on the front end's q_measured, qdot_hat
    and opspace: PD + gravity settles on a 5° step of every joint, within
    the joints' stiction (the wrist's gains are low)."""
    example = _load("your_joint_space_controller.py")
    result = example.run(duration=3.0)
    assert max(result["final_error_deg"][:3]) < 0.5
    assert max(result["final_error_deg"]) < 2.0


def test_tilted_wipe_friction_finding_follows_the_rows():
    """The wipe's friction-compensation rule, on made-up rows: each part of
    holds_the_ramp flips the verdict, and the comparison follows the data."""
    example = _load("tilted_wipe.py")
    held = {"out_of_contact_fraction_during_ramp": 0.01,
            "normal_force_rms_error_during_ramp_N": 1.0,
            "last_second_normal_force_mean_error_N": -0.2,
            "last_second_fraction_in_contact": 1.0}
    bouncing = dict(held, out_of_contact_fraction_during_ramp=0.6)
    rows = {"compensated_wrist_gain_64": held, "thesis_gains": bouncing}
    assert "holds the 5 -> 15 N ramp: off the surface 1.0 %" in \
        example.friction_finding(rows)
    assert "(less)" in example.friction_finding(rows)
    for change in ({"out_of_contact_fraction_during_ramp": 0.06},
                   {"last_second_fraction_in_contact": 0.94},
                   {"last_second_normal_force_mean_error_N": 1.6}):
        rows["compensated_wrist_gain_64"] = dict(held, **change)
        assert "does not hold" in example.friction_finding(rows)
    rows["compensated_wrist_gain_64"] = dict(held, **{
        "out_of_contact_fraction_during_ramp": 0.7})
    assert "(not less)" in example.friction_finding(rows)


def test_tilted_wipe_friction_compensation_wires_the_adapter():
    """--friction-compensation: the adapter's f̂ feeds the observer and the
    controller (as ch. 9's loop); without it there is no adapter."""
    example = _load("tilted_wipe.py")
    diagram, _, _ = example.build(friction_compensation=True)
    adapter = diagram.GetSubsystemByName("friction_adapter")
    fed_by_f_hat = {
        (system.get_name(), system.get_input_port(index).get_name())
        for (system, index), (source, output) in diagram.connection_map().items()
        if source is adapter
        and source.get_output_port(output).get_name() == "f_hat"}
    assert fed_by_f_hat == {("observer", "f_hat"), ("controller", "f_hat")}
    plain, _, _ = example.build()
    assert not plain.HasSubsystemNamed("friction_adapter")


def test_bring_your_own_arm_reads_the_files_and_tracks_on_the_arm():
    """examples/my_arm: what drake_osc reads of the URDF (its effort limits,
    its rotor inertia) and of the YAML (the start pose: tool down), and
    ch4_roc on it within a few mm."""
    example = _load("bring_your_own_arm.py")
    arm = example.describe(example.DESCRIPTION)
    assert arm["joint_names"][0] == "shoulder_pan_joint"
    assert arm["torque_limits_Nm"] == [150.0, 150.0, 150.0, 28.0, 28.0, 28.0]
    np.testing.assert_allclose(arm["tool_z_axis"], [0, 0, -1], atol=1e-6)
    metrics = example.run(duration=1.5)
    assert metrics["status"] == "ok"
    assert max(metrics["max_abs_position_error_mm"]) < 3.0


def test_gains_on_another_arm_rescues_the_ur5e_wrist():
    """examples/gains_on_another_arm.py at the UR5e's wrist pose q5 = −60°:
    the thesis' gains diverge (the rotational (k_s + k_nd)/λ twice the
    PUMA's, against one tick of delay), the carried ones hold the pose; the
    table's sentence counts it."""
    example = _load("gains_on_another_arm.py")
    rows = example.run(robot="ur5e", duration=0.3,
                       initial_q_deg=[0, -90, 90, -90, -60, 0],
                       stacks=("ch4_roc",))
    (name, thesis, carried, changed), = rows
    assert changed
    assert thesis[0] in ("error", "unstable")
    assert carried[0] == "ok" and carried[1] < 3.0
    assert "ok where the thesis' gains were not in 1." in "\n".join(
        example.table_lines(rows, "ur5e"))
