"""Gains carried to another robot (drake_osc.analysis.gain_transfer): the
iso-rate motion rule, the iso-margin force-loop rule, `drake-osc gains`, and
the shipped UR5e contact scenario that uses them."""

import dataclasses as dc
import subprocess
import sys

import numpy as np
import pytest

from drake_osc.analysis import force_loop as FL
from drake_osc.analysis import gain_transfer as G
from drake_osc.run.scenario import load_scenario


@pytest.fixture(scope="module")
def ch8_to_ur5e():
    return G.transfer_gains(load_scenario("ch8_oc_damping"), "ur5e")


def test_iso_rate_keeps_the_rate_and_k_s():
    """(k_s + k_nd) scaled by the block's ratio with k_s kept; both scaled
    where k_nd would turn negative."""
    k_s = [180.0] * 3 + [54.0] * 3
    k_nd = [220.0] * 3 + [66.0] * 3
    new_s, new_nd, scaled = G.iso_rate_gains(k_s, k_nd, (1.5, 0.5))
    np.testing.assert_allclose(new_s, k_s)
    np.testing.assert_allclose(new_s + new_nd, [600.0] * 3 + [60.0] * 3)
    assert scaled == []
    new_s, new_nd, scaled = G.iso_rate_gains(k_s, k_nd, (1.0, 0.25))
    np.testing.assert_allclose(new_s[3:], 13.5)
    np.testing.assert_allclose(new_nd[3:], 16.5)
    np.testing.assert_allclose(new_nd[:3], 220.0)
    assert scaled == ["rotation"]


def test_the_same_robot_keeps_every_gain():
    """A transfer from the PUMA to the PUMA: every factor 1, every value the
    scenario's (what a wrong ratio or limit would not give)."""
    scenario = load_scenario("ch8_oc_damping")
    transfer = G.transfer_gains(scenario, "puma560")
    np.testing.assert_allclose(transfer.motion_ratios, 1.0, rtol=1e-12)
    for field, factor in transfer.factors.items():
        assert factor == pytest.approx(1.0, rel=1e-9), field
    for field, value in transfer.values.items():
        np.testing.assert_allclose(value, getattr(scenario.controller, field),
                                   rtol=1e-9, err_msg=field)


def test_the_ur5e_block_inertias_and_ratios(ch8_to_ur5e):
    """The UR5e's wrist is lighter: its rotational block's smallest Λ
    eigenvalue is about half the PUMA's (0.061 against 0.121 kg m²), its
    translational one 8 % more (6.67 against 6.18 kg)."""
    lam_puma, lam_ur = ch8_to_ur5e.inertia["puma560"], ch8_to_ur5e.inertia["ur5e"]
    assert lam_puma == pytest.approx((6.177, 0.1211), rel=1e-3)
    assert lam_ur == pytest.approx((6.672, 0.06147), rel=1e-3)
    np.testing.assert_allclose(ch8_to_ur5e.motion_ratios,
                               np.array(lam_ur) / np.array(lam_puma))


def test_iso_margin_keeps_each_gains_fraction_of_its_limit(ch8_to_ur5e):
    """On the UR5e with its transferred motion gains, K_pf moved alone by
    its factor has the PUMA's up margin (the limit found again by the
    analysis, not by the rule's arithmetic)."""
    ref = FL.force_loop_parameters(load_scenario("ch8_oc_damping"))
    scenario = load_scenario("ch8_oc_damping", [
        "station.robot=ur5e", "station.surface.height_m=null",
        "station.surface.center_xy_m=null"])
    controller = dc.replace(scenario.controller,
                            k_s=ch8_to_ur5e.values["k_s"],
                            k_nd=ch8_to_ur5e.values["k_nd"])
    ur = FL.force_loop_parameters(dc.replace(scenario, controller=controller))
    moved = ur.scaled("force_k_p", ch8_to_ur5e.factors["force_k_p"])
    up_ref, _ = FL.gain_margin(ref, "force_k_p")
    up_ur, _ = FL.gain_margin(moved, "force_k_p")
    assert up_ur == pytest.approx(up_ref, rel=1e-3)
    # the wrist observer's limit is the one the rule scaled k_φ by
    limit = FL.orientation_observer_gain_limit(ur)
    assert ch8_to_ur5e.limits["k"][1] == pytest.approx(limit[0], rel=1e-9)


def test_the_ur5e_contact_scenario_is_ch8_carried_to_the_ur5e():
    """diagrams/ur5e_ch8_oc_damping.yaml is ch8_oc_damping carried to the
    UR5e (scenario_on_robot, `drake-osc run ch8_oc_damping --robot ur5e`):
    the rule's gains at its 4 significant digits, every other field the
    same, the surface placed from the robot."""
    carried, transfer = G.scenario_on_robot(load_scenario("ch8_oc_damping"),
                                            "ur5e")
    shipped = load_scenario("ur5e_ch8_oc_damping")
    for field, value in transfer.values.items():
        np.testing.assert_allclose(getattr(shipped.controller, field), value,
                                   rtol=5e-4, err_msg=field)
    assert shipped.station.surface.height_m is None
    assert shipped.station.surface.center_xy_m is None
    exact = dc.replace(shipped.controller, **transfer.values)
    assert dc.replace(shipped, controller=exact,
                      description=carried.description) == carried


def test_the_gains_command(tmp_path):
    """`drake-osc gains NAME --robot ROBOT` prints the rule and the
    overrides; a robot that does not exist is an error naming it."""
    command = [sys.executable, "-m", "drake_osc.cli", "gains", "ch4_roc",
               "--robot", "ur5e"]
    result = subprocess.run(command, capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr
    assert "rotation: λ 0.1211 on puma560, 0.06147 on ur5e" in result.stdout
    assert ("--set controller.k_s=[180,180,180,54,54,54] --set "
            "controller.k_nd=[252.1,252.1,252.1,6.9,6.9,6.9]") in result.stdout
    bad = subprocess.run(command[:-1] + ["ur10"], capture_output=True,
                         text=True, timeout=300)
    assert bad.returncode == 2
    assert "station.robot = 'ur10'" in bad.stderr


def test_gains_on_the_unstable_side_zero_or_unused_are_kept(ch8_to_ur5e):
    """The thesis' K_d (above the damping loop's 3.3 /s) and k_φ (below the
    wrist mode's 42.4 /s) lie on the unstable side of their limits on the
    PUMA: kept, with notes; a zero K_if and K_d without damping control
    too."""
    assert ch8_to_ur5e.values["damping_gain_per_s"] == 100.0
    assert ch8_to_ur5e.values["k"][3:] == [32.0] * 3
    assert ch8_to_ur5e.factors["force_k_p"] != 1.0
    notes = " ".join(ch8_to_ur5e.notes)
    assert "K_d: kept, the puma560's value is on the unstable side" in notes
    assert "k_φ: kept, the puma560's value is on the unstable side" in notes
    off = G.transfer_gains(load_scenario("ch8_oc_damping", [
        "controller.damping_enabled=false",
        "controller.force_k_i=[0,0,0,0,0,0]"]), "ur5e")
    assert "K_d: kept, damping control off" in off.notes
    assert "K_if: kept, zero" in off.notes
    # a k_φ on the stable side is carried (ch9_adaptive_desired_sign's 64 /s)
    remedy = G.transfer_gains(load_scenario("ch9_adaptive_desired_sign"),
                              "ur5e")
    assert remedy.values["k"][3] > 64.0


def test_run_robot_applies_set_to_the_carried_scenario(tmp_path):
    """`drake-osc run NAME --robot ur5e --set station.initial_q_rad=…`:
    the pose is the UR5e's as given, the gains the carried ones (the saved
    scenario.yaml says so)."""
    q = [0.0, -1.5708, 1.5708, -1.5708, -1.0472, 0.0]
    out = tmp_path / "run"
    result = subprocess.run(
        [sys.executable, "-m", "drake_osc.cli", "run", "ch4_roc", "--robot",
         "ur5e", "--set", f"station.initial_q_rad={q}", "--duration", "0.1",
         "--set", "controller.fused=true", "--out", str(out)],
        capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    saved = load_scenario(str(out / "scenario.yaml"))
    assert saved.station.robot == "ur5e"
    assert saved.station.initial_q_rad == q
    carried, _ = G.scenario_on_robot(load_scenario("ch4_roc"), "ur5e")
    assert saved.controller.k_nd == carried.controller.k_nd
    assert "Carried from puma560 to ur5e" in saved.description
