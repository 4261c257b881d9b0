"""`drake-osc bench`: the per-system accounting, the stack selection, and a
quick run through the command (no timing is asserted: speed is measured by
the benchmark itself, docs/RESULTS.md's table)."""

import importlib.metadata
import json
import os
import subprocess
import sys

import pytest

from drake_osc.cli import main
from drake_osc.common import provenance
from drake_osc.common.files import marked_block
from drake_osc.run import benchmark as B
from drake_osc.run.scenario import ScenarioError
from drake_osc.systems.velocity_estimators import VelocityObserver


class _FakeClock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


class _System:
    def __init__(self, name):
        self._name = name

    def get_name(self):
        return self._name


def test_callback_timer_charges_exclusive_time_to_each_system():
    clock = _FakeClock()
    timer = B.CallbackTimer(clock=clock)

    def inner(system):
        clock.now += 3.0

    timed_inner = timer.wrap(inner)

    def outer(system, other):
        clock.now += 2.0
        timed_inner(other)  # a nested callback of another system
        clock.now += 1.0

    timer.wrap(outer)(_System("controller"), _System("opspace"))
    timed_inner(_System("opspace"))
    assert timer.totals_s == {"controller": 3.0, "opspace": 6.0}
    assert timer.calls == {"controller": 1, "opspace": 2}


def test_callback_timer_keeps_accounting_when_a_callback_raises():
    clock = _FakeClock()
    timer = B.CallbackTimer(clock=clock)

    def failing(system):
        clock.now += 1.0
        raise ValueError("singular")

    with pytest.raises(ValueError):
        timer.wrap(failing)(_System("observer"))
    assert timer.totals_s == {"observer": 1.0}
    assert timer._stack == []


def test_timed_callbacks_restores_the_classes():
    before = VelocityObserver.__dict__["_Update"]
    with B.timed_callbacks(B.CallbackTimer()):
        assert VelocityObserver.__dict__["_Update"] is not before
        assert VelocityObserver.__dict__["_Update"].__wrapped__ is before
    assert VelocityObserver.__dict__["_Update"] is before


def test_select_stacks_adds_the_reference_and_rejects_unknown_labels():
    labels = [stack.label for stack in B.select_stacks(["ch9_adaptive"])]
    assert labels == ["reference_ideal@0.0625ms", "ch9_adaptive"]
    assert B.select_stacks([]) == B.STACKS
    with pytest.raises(ScenarioError, match="ch10"):
        B.select_stacks(["ch10"])


def test_every_stack_but_the_station_names_a_reference_in_stacks():
    labels = {stack.label for stack in B.STACKS}
    for stack in B.STACKS:
        assert stack.reference_label() in labels


class _SteppingClock:
    """Each reading 1 ms after the last: every timed AdvanceTo lasts 1 ms."""

    def __init__(self):
        self.now = 0.0

    def __call__(self):
        self.now += 1e-3
        return self.now


def test_interleaved_stacks_advance_in_chunks_and_are_timed_per_block():
    """Two stacks, 0.12 s in 6 blocks of 0.02 s chunks: every chunk timed as
    1 ms by the clock, so each block is 1 ms / 20 ticks = 50 µs per tick,
    both stacks reach the end, none fails."""
    stacks = B.select_stacks(["ch3_oc"])
    timed = B.interleaved_us_per_tick(stacks, 0.12, 6, chunk_s=0.02,
                                      clock=_SteppingClock())
    assert set(timed) == {"reference_ideal@1ms", "ch3_oc"}
    for samples, status in timed.values():
        assert status == "ok"
        assert samples == pytest.approx([50.0] * 6)
    # 0.12 s in 4 blocks of 0.03 s: a block holds 1.5 chunks' worth of
    # simulated time, and its wall time is the chunks that end in it.
    timed = B.interleaved_us_per_tick(stacks, 0.12, 4, chunk_s=0.02,
                                      clock=_SteppingClock())
    assert timed["ch3_oc"][0] == pytest.approx([1e3 / 30 * n
                                                for n in (1, 2, 1, 2)])


def test_quick_bench_writes_ratios_and_a_measured_breakdown(tmp_path, capsys):
    out = tmp_path / "bench"
    assert main(["bench", "--quick", "--only", "ch4_roc", "--only",
                 "station@1ms", "--out", str(out)]) == 0
    result = json.loads((out / "bench.json").read_text())
    rows = {row["label"]: row for row in result["stacks"]}
    assert set(rows) == {"station@1ms", "reference_ideal@1ms", "ch4_roc"}
    assert result["machine"]["cores"] == os.cpu_count()
    # The code it timed: the installed drake, and this checkout's commit.
    assert result["machine"]["drake"] == importlib.metadata.version("drake")
    commit, dirty = provenance.git_commit()
    assert result["machine"]["commit"] == (
        None if commit is None else commit[:7] + ("+dirty" if dirty else ""))
    assert result["command"].startswith("drake-osc bench --quick")
    roc = rows["ch4_roc"]
    assert roc["status"] == "ok"
    ratio = roc["ratio_to_reference"]["median"]
    assert ratio == pytest.approx(roc["us_per_tick"]["median"]
                                  / rows["reference_ideal@1ms"]["us_per_tick"]
                                  ["median"])
    # The loop's own systems appear in the breakdown, each with a time.
    for name in ("observer", "controller", "opspace", "task_reference",
                 "joint_friction", "encoders"):
        assert roc["breakdown_us_per_tick"][name] > 0.0
    assert "breakdown_us_per_tick" not in rows["station@1ms"]
    table = capsys.readouterr().out
    assert "| ch4_roc | 1 ms |" in table and "rest (plant" in table
    if commit is not None:
        assert f"of commit {result['machine']['commit']} on" in table


@pytest.mark.parametrize("argv, field", [
    (["--repeats", "2"], "--repeats"),
    (["--duration", "-1"], "--duration"),
    (["--only", "nope"], "--only"),
])
def test_bad_bench_arguments_are_one_line_errors(tmp_path, capsys, argv, field):
    assert main(["bench", "--out", str(tmp_path / "b")] + argv) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1 and field in error
    assert not (tmp_path / "b").exists()


SAMPLE = os.path.join(os.path.dirname(__file__), "data", "bench_sample.json")
RESULTS = os.path.join(os.path.dirname(__file__), os.pardir, "docs", "RESULTS.md")


def test_the_bench_section_is_what_the_command_writes_from_the_sample():
    with open(SAMPLE) as f:
        sample = json.load(f)
    assert not sample["quick"] and sample["repeats"] >= 3
    with open(RESULTS, encoding="utf-8") as f:
        _, block, _ = marked_block(f.read(), B.README_BEGIN, B.README_END)
    assert block.strip("\n").splitlines() == B.readme_lines(sample)


def test_bench_readme_from_an_existing_result(tmp_path, capsys):
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n{B.README_BEGIN}\nold\n{B.README_END}\nafter\n")
    assert main(["bench", "--from", SAMPLE, "--readme", str(readme)]) == 0
    text = readme.read_text()
    assert "old" not in text and text.endswith(f"{B.README_END}\nafter\n")
    assert "| ch9_adaptive | 0.0625 ms |" in text and "Targets:" in text
    plain = tmp_path / "plain.md"
    plain.write_text("no markers\n")
    assert main(["bench", "--from", SAMPLE, "--readme", str(plain)]) == 2
    assert "no bench markers" in capsys.readouterr().err


def test_targets_are_judged_from_the_numbers():
    def row(label, ratio, breakdown=None):
        row = {"label": label, "ratio_to_reference": {"median": ratio}}
        if breakdown is not None:
            row["breakdown_us_per_tick"] = breakdown
        return row

    result = {"stacks": [
        row("ch3_oc", 2.5), row("ch4_roc", 2.51), row("ch4_roc_fused", 1.49),
        row("ch3_oc_fused", 1.51),
        row("ch9_adaptive", 1.2, {"observer": 20.0, "controller": 30.0,
                                  "opspace": 10.0, "joint_friction": 99.0})]}
    lines = B.target_lines(result)
    assert lines[0].startswith("- composed free-motion stacks (ch. 3-7) ≤ 2.5×")
    assert "1/2 met" in lines[0] and "ch4_roc 2.51" in lines[0]
    assert lines[1].startswith("- composed contact stacks") and "1/1 met" in lines[1]
    assert lines[2].startswith("- fused free-motion stacks ≤ 1.5×")
    assert "1/2 met" in lines[2] and "ch3_oc_fused 1.51" in lines[2]
    assert lines[3] == "- fused contact stacks ≤ 1.2×: not in this bench"
    # 20 + 30 + 10 = 60 µs: at the bound is met; the station's systems do not
    # count.
    assert lines[4].startswith("- ch9_adaptive controller side (observer, "
                               "controller, opspace)")
    assert lines[4].endswith(": met (60 µs, instrumented)")
    # With the fast path benched, its one system is the controller side.
    result["stacks"] += [row("ch9_adaptive_fused", 1.21, {"controller": 61.0}),
                         row("ch8_oc_damping_fused", 1.19)]
    lines = B.target_lines(result)
    assert lines[3].startswith("- fused contact stacks ≤ 1.2×") and (
        "1/2 met" in lines[3])
    assert lines[4] == ("- ch9_adaptive_fused controller side (controller) ≤ "
                        "60 µs per tick: not met (61 µs, instrumented)")


def test_the_tick_anatomy_script_times_each_part_of_the_compiled_tick():
    """benchmarks/tick_anatomy.py on 50 ms of fused ch4_roc: every part is
    timed, and the parts fit inside the tick they belong to."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    done = subprocess.run(
        [sys.executable, os.path.join(root, "benchmarks", "tick_anatomy.py"),
         "--duration", "0.05"], capture_output=True, text=True, timeout=600,
        check=True)
    result = json.loads(done.stdout)
    parts = result["in_the_loop_us"]
    # velocity_terms is a part of its own on Drake's calls only: the
    # compiled begin computes the Psi terms' velocity products itself.
    velocity_terms = ({"velocity_terms (all of a tick)"}
                      if result["dynamics"] == "drake" else set())
    assert set(parts) == {
        "reference", "plant_terms", "observer_tick_end",
        "the compiled tick, all of it", "begin, first call",
        "begin, again at once", "numpy 6x6 @ 6-vector",
        "3-argument kernel call"} | velocity_terms
    inside = sum(parts[label] for label in (
        "reference", "plant_terms", "observer_tick_end",
        "begin, first call", *velocity_terms))
    assert 0.0 < inside <= parts["the compiled tick, all of it"] \
        < result["us_per_tick"]
    assert all(value > 0.0 for value in result["alone_us"].values())
