"""The impact switch (8.46)–(8.51): its mode sequence on scripted F/T signals."""

import math

import numpy as np
import pytest

from drake_osc.systems.impact import (
    APPROACH,
    DAMPING,
    FORCE_MOTION,
    ImpactDampingSwitch,
    ImpactSwitchConfig,
    SwitchMemory,
    impact_switch_step,
    sigmoid_weight,
)

T = 1e-3


def _wrench(force_N):
    """An F/T reading whose force has magnitude force_N (direction arbitrary)."""
    return np.array([0.6, 0.0, -0.8, 0.01, 0.02, 0.0]) * np.r_[[force_N] * 3,
                                                               [1.0] * 3]


# The desired wrench on f_d_W: the thesis' 10 N press.
PRESS_10_N = [0.0, 0.0, -10.0, 0.0, 0.0, 0.0]


def _run(switch, forces):
    """(mode, blend) after each tick, driving the switch's F_S with `forces`
    [N], one per tick, through its own discrete update; f_d_W = PRESS_10_N."""
    context = switch.CreateDefaultContext()
    switch.get_input_port_f_d_W().FixValue(context, PRESS_10_N)
    modes, blends = [], []
    for force in forces:
        switch.get_input_port_F_S().FixValue(context, _wrench(force))
        context.SetTime(context.get_time() + T)
        update = switch.EvalUniquePeriodicDiscreteUpdate(context)
        context.SetDiscreteState(update)
        modes.append(switch.get_output_port_mode().Eval(context)[0])
        blends.append(switch.get_output_port_blend().Eval(context)[0])
    return np.array(modes), np.array(blends)


def test_ports_and_no_direct_feedthrough():
    switch = ImpactDampingSwitch(time_step=T)
    assert [switch.get_input_port(i).get_name()
            for i in range(switch.num_input_ports())] == ["F_S", "f_d_W"]
    assert [switch.get_output_port(i).get_name()
            for i in range(switch.num_output_ports())] == ["mode", "blend"]
    assert switch.get_input_port_F_S().size() == 6
    assert not switch.HasAnyDirectFeedthrough()
    context = switch.CreateDefaultContext()
    assert switch.get_output_port_mode().Eval(context)[0] == APPROACH
    assert switch.get_output_port_blend().Eval(context)[0] == 0.0


def test_sigmoid_is_8_51():
    K, a = 1.3, 20.0
    for t in (0.01, 0.055, 0.147, 0.5):
        expected = K * (1 - math.exp(-a * t)) / (1 + math.exp(-a * t))
        assert sigmoid_weight(t, K, a) == pytest.approx(expected, rel=1e-14)
    assert sigmoid_weight(0.0, K, a) == 0.0
    assert sigmoid_weight(-1.0, K, a) == 0.0
    assert sigmoid_weight(10.0, K, a) == pytest.approx(K)


def test_mode_sequence_on_a_scripted_impact():
    """approach → impact → bounces → rest → force/motion (sigmoid); ripple
    and short hops stay in force/motion; a lost contact → approach → a new
    impact → damping again."""
    # 5 N; rest in (2, 15] N for 30 ms; lost after 0.1 s (raw |f|: no filter)
    config = ImpactSwitchConfig(contact_filter_time_s=0.0)
    forces = ([0.0] * 50               # ticks 0-49: approach, no contact
              + [2.0, 4.9]             # 50-51: touching, below the threshold
              + [60.0, 35.0]           # 52-53: the impact
              + [0.0, 25.0] * 10       # 54-73: bounces (off, above 15 N)
              + [8.0] * 29             # 74-102: at rest for 29 ms
              + [16.0]                 # 103: one more bounce resets the count
              + [10.0] * 100           # 104-203: at rest: force control
              + [0.0, 45.0] * 20       # 204-243: hops and ripple: no re-entry
              + [0.0] * 99             # 244-342: off the surface 99 ms
              + [10.0]                 # 343: back in contact: still force
              + [0.0] * 100            # 344-443: off for 100 ms: lost
              + [0.0] * 10             # 444-453: approaching
              + [30.0]                 # 454: the new impact
              + [12.0] * 40)           # 455-494: at rest
    modes, blends = _run(ImpactDampingSwitch(time_step=T, config=config), forces)
    expected = np.full(len(forces), APPROACH)
    expected[52:] = DAMPING               # 60 N > 5 N at tick 52
    expected[133:] = FORCE_MOTION         # ticks 104..133: 30 rest samples
    expected[443:] = APPROACH             # ticks 344..443: 100 ms out of contact
    expected[454:] = DAMPING              # 30 N > 5 N
    expected[484:] = FORCE_MOTION         # ticks 455..484
    np.testing.assert_array_equal(modes, expected)
    # The pure function gives the same sequence.
    mode, memory = APPROACH, SwitchMemory()
    for k, force in enumerate(forces):
        mode, memory, blend = impact_switch_step(
            mode, memory, force, 10.0, config, damping_enabled=True,
            time_step=T)
        assert mode == modes[k] and blend == pytest.approx(blends[k], abs=1e-15)
    # The blend is 0 outside force/motion control and the sigmoid of the time
    # since the return inside it: 0 on the tick it is entered.
    assert np.all(blends[expected != FORCE_MOTION] == 0.0)
    for k in range(133, 443):
        assert blends[k] == pytest.approx(sigmoid_weight((k - 133) * T, 1.0, 20.0),
                                          rel=1e-9, abs=1e-15)
    assert blends[133] == 0.0 and blends[203] > 0.6  # tanh(0.7) after 70 ms


def test_damping_does_not_end_in_the_air_and_a_lost_contact_approaches():
    """The tool bounced off and hovering (|f| ≈ 0): damping never hands over
    to force control; after lost_contact_time_s it is the approach again."""
    modes, _ = _run(ImpactDampingSwitch(time_step=T),
                    [0.0] * 5 + [50.0] + [0.3] * 150)
    assert np.all(modes[5:105] == DAMPING)
    assert modes[-1] == APPROACH
    # The level of the 50 N tick decays below 2 N in 4 ticks, then 100 ms.
    assert np.flatnonzero(modes[5:] == APPROACH)[0] == 4 + 100


def test_a_lost_contact_is_seen_through_the_tool_vibrating_in_the_air():
    """Off the surface the arm vibrates and the tool's inertia makes the
    sensor read ~1.1 N on average with 2.9 N peaks (as measured after a
    bounce-off): the raw reading keeps crossing 2 N, its low-pass (τ = 20 ms)
    does not, so the contact is still seen as lost."""
    vibration = list(2.9 * np.sin(np.pi * 25.0 * T * np.arange(300)) ** 4)
    modes, _ = _run(ImpactDampingSwitch(time_step=T),
                    [0.0] * 5 + [50.0] + vibration)
    assert modes[-1] == APPROACH
    raw = ImpactSwitchConfig(contact_filter_time_s=0.0)
    modes, _ = _run(ImpactDampingSwitch(time_step=T, config=raw),
                    [0.0] * 5 + [50.0] + vibration)
    assert np.all(modes[5:] == DAMPING)


def test_rest_is_judged_on_the_low_passed_reading():
    """Damping control's own contact oscillation (the sampled damping loop is
    unstable in contact: 148 Hz, growing) keeps the raw reading from ever
    resting in (2, 15] N; its low-passed level does rest there, and damping
    ends at a tick where the tool touches. A bounce-off whose level decays
    through the band with the raw reading at 0 never ends damping."""
    k = np.arange(200)
    oscillation = list(10.0 + 9.0 * np.exp(k / 300.0)
                       * np.sin(2 * np.pi * 148.0 * T * k))
    forces = [0.0] * 5 + [60.0] * 3 + oscillation    # impact at tick 5
    modes, _ = _run(ImpactDampingSwitch(time_step=T), forces)
    raw = np.array(oscillation)
    assert np.any(raw < 2.0) and np.any(raw > 15.0)  # never a raw rest
    entered = np.flatnonzero(modes == FORCE_MOTION)
    assert entered.size and modes[-1] == FORCE_MOTION
    first = entered[0]
    assert first >= 5 + 30                           # rested 30 ms at least
    assert forces[first] > 2.0                       # touching as it ends
    # The bounce-off: 200 N for 20 ms (the level climbs above 15 N), then
    # off the surface: the level decays through (2, 15] N for ~40 ms.
    modes, _ = _run(ImpactDampingSwitch(time_step=T),
                    [0.0] * 5 + [200.0] * 20 + [0.0] * 250)
    assert not np.any(modes == FORCE_MOTION)
    assert modes[-1] == APPROACH


def test_rest_is_judged_against_the_desired_force():
    """|f_d| = 20 N (the f_d_W port): resting at 22 N ends damping (within
    |f_d| + 5 N), which would be a bounce at 10 N."""
    switch = ImpactDampingSwitch(time_step=T)
    context = switch.CreateDefaultContext()
    switch.get_input_port_f_d_W().FixValue(context, [0, 0, -20.0, 0, 0, 0])
    for force in [50.0] + [22.0] * 31:
        switch.get_input_port_F_S().FixValue(context, _wrench(force))
        context.SetDiscreteState(switch.EvalUniquePeriodicDiscreteUpdate(context))
    assert switch.get_output_port_mode().Eval(context)[0] == FORCE_MOTION
    modes, _ = _run(ImpactDampingSwitch(time_step=T), [50.0] + [22.0] * 31)
    assert modes[-1] == DAMPING


def test_without_damping_contact_goes_straight_to_force_motion():
    forces = [0.0] * 10 + [60.0] + [100.0, 0.0] * 20 + [10.0] * 50
    modes, blends = _run(
        ImpactDampingSwitch(time_step=T, damping_enabled=False), forces)
    expected = np.full(len(forces), FORCE_MOTION)
    expected[:10] = APPROACH
    np.testing.assert_array_equal(modes, expected)
    assert blends[10] == 0.0 and blends[-1] == pytest.approx(
        sigmoid_weight((len(forces) - 11) * T, 1.0, 20.0))


def test_modes_are_state_not_attributes():
    """Two contexts of one switch keep separate modes."""
    switch = ImpactDampingSwitch(time_step=T)
    c1, c2 = switch.CreateDefaultContext(), switch.CreateDefaultContext()
    switch.get_input_port_F_S().FixValue(c1, _wrench(50.0))
    switch.get_input_port_f_d_W().FixValue(c1, PRESS_10_N)
    c1.SetDiscreteState(switch.EvalUniquePeriodicDiscreteUpdate(c1))
    assert switch.get_output_port_mode().Eval(c1)[0] == DAMPING
    assert switch.get_output_port_mode().Eval(c2)[0] == APPROACH


@pytest.mark.parametrize("field, value, match", [
    ("contact_threshold_N", -1.0, "contact_threshold_N"),
    ("settle_time_s", -0.01, "settle_time_s"),
    ("lost_contact_time_s", float("nan"), "lost_contact_time_s"),
    ("sigmoid_rate_per_s", 0.0, "sigmoid_rate_per_s"),
    ("in_contact_force_N", 6.0, "in_contact_force_N.*contact_threshold_N"),
    ("contact_filter_time_s", -1.0, "contact_filter_time_s"),
])
def test_bad_config_is_named(field, value, match):
    config = ImpactSwitchConfig()
    setattr(config, field, value)
    with pytest.raises(ValueError, match=match):
        config.validate()
    with pytest.raises(ValueError, match=match):
        ImpactDampingSwitch(time_step=T, config=config)


def test_force_ripple_never_re_enters_damping_and_bad_initial_mode_is_named():
    modes, _ = _run(ImpactDampingSwitch(time_step=T, initial_mode=FORCE_MOTION),
                    [500.0] * 5)
    assert np.all(modes == FORCE_MOTION)
    with pytest.raises(ValueError, match="initial_mode"):
        ImpactDampingSwitch(time_step=T, damping_enabled=False,
                            initial_mode=DAMPING)
    with pytest.raises(ValueError, match="time_step"):
        ImpactDampingSwitch(time_step=0.0)
