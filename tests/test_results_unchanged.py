"""The thesis results do not move: 2 s runs of ten scenarios give the metrics
recorded in tests/data/thesis_metrics_2s.json (recorded at commit 6efe605; the
three contact scenarios re-recorded by tests/data/record_thesis_metrics.py,
which notes the commit and why), to a tolerance that a perturbation study
justifies. Wall-clock figures are not compared.

Where the tolerances come from: tests/data/perturbation_study.py runs each
scenario's 2 s run in fresh subprocesses with the start pose moved by +/-1e-12
rad, numpy's CPU dispatch changed (NPY_DISABLE_CPU_FEATURES), 1 or 2 BLAS/OpenMP
threads and other OpenBLAS kernels (OPENBLAS_CORETYPE), and writes every
scenario's largest relative spread to tests/data/perturbation_study.json. Its
rule, fixed before the data was seen:

- "stable" (max_rel_spread < 1e-7): every number equals the recorded one to
  the json's `tolerance` (100 x the spread, at least 1e-9, rounded up to a
  power of ten); integers and non-numbers exactly;
- "chaotic": last-bit differences grow into other results, so no golden
  equality is asked. The test checks what cannot flip on another CPU: status
  (and contact) as recorded, and the figures of CHAOTIC_FIGURES inside bands
  around the recorded value of half-width 10 x the figure's largest absolute
  spread in the study, at least the figure's FLOOR. The 5 ms of impact_time_s
  is the rule's; the other floors (chosen with the data in view, so that a
  figure the study saw unmoved is not asked to be exact) are physical
  resolutions: 0.5 N for forces (half the thesis' 1 N force band), 0.01 for
  fractions, 0.01 mm for tracking errors.

.ci/run runs this file a second time under another numpy dispatch and one
thread, so a result that depends on the machine fails there.
"""

import importlib.util
import json
import math
import os

import pytest

from drake_osc.run.runner import json_ready, run
from drake_osc.run.scenario import load_scenario

DATA_DIR = os.path.join(os.path.dirname(__file__), "data")
RECORDED = json.load(open(os.path.join(DATA_DIR, "thesis_metrics_2s.json"))
                     )["metrics"]
STUDY = json.load(open(os.path.join(DATA_DIR, "perturbation_study.json")))
NOT_COMPARED = {"wall_time_s", "realtime_factor"}
# Figures metrics.json gained after the record (5d8f17c: cond(J) of the true
# pose along the run): a new figure of the same run, not a result the record
# holds; a run may have them where the record has not.
ADDED_SINCE_RECORDED = {"max_condition_number", "max_condition_number_time_s"}

# A chaotic run's checked figures and the floors of their bands.
CHAOTIC_FIGURES = {"max_abs_position_error_mm": 0.01,   # mm
                   "impact_time_s": 5e-3,               # s
                   "force_impact_peak_N": 0.5,          # N
                   "force_mean_N": 0.5,                 # N
                   "fraction_in_contact": 0.01}
BAND_FACTOR = 10.0


def _study_rule():
    """tests/data/perturbation_study.py as a module (its rule's functions)."""
    path = os.path.join(DATA_DIR, "perturbation_study.py")
    spec = importlib.util.spec_from_file_location("perturbation_study", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _differences(expected, actual, rel_tol, path=""):
    """The paths where `actual` differs from `expected` beyond rel_tol
    (floats; integers and non-numbers exactly)."""
    if isinstance(expected, dict):
        if not isinstance(actual, dict):
            return [f"{path}: {actual!r} is not a mapping"]
        found = []
        for key in sorted(set(expected) | set(actual)):
            if key in NOT_COMPARED:
                continue
            if path == "" and key in ADDED_SINCE_RECORDED and \
                    key not in expected:
                continue
            if key not in actual or key not in expected:
                found.append(f"{path}.{key}: only in "
                             f"{'recorded' if key in expected else 'new'}")
                continue
            found += _differences(expected[key], actual[key], rel_tol,
                                  f"{path}.{key}")
        return found
    if isinstance(expected, list):
        if not isinstance(actual, list) or len(actual) != len(expected):
            return [f"{path}: {actual!r} != {expected!r}"]
        return [d for i, (e, a) in enumerate(zip(expected, actual))
                for d in _differences(e, a, rel_tol, f"{path}[{i}]")]
    if (isinstance(expected, float) and isinstance(actual, (int, float))
            and not isinstance(actual, bool)):
        if math.isclose(actual, expected, rel_tol=rel_tol, abs_tol=1e-300):
            return []
    elif expected == actual and type(expected) is type(actual):
        return []
    return [f"{path}: {actual!r} != recorded {expected!r}"]


def _outside_bands(name, recorded, actual):
    """The chaotic run's checks that fail: status and contact as recorded,
    CHAOTIC_FIGURES inside max(10 x spread, floor) of the recorded value."""
    found = []
    for key in ("status", "contact"):
        if key in recorded and actual.get(key) != recorded[key]:
            found.append(f"{key}: {actual.get(key)!r} != recorded "
                         f"{recorded[key]!r}")
    figures = STUDY["scenarios"][name]["figures"]
    for key, floor in CHAOTIC_FIGURES.items():
        if key not in recorded:
            continue
        spreads = figures[key]["max_abs_spread"]
        want, got = recorded[key], actual.get(key)
        items = ([(want, got, spreads)] if not isinstance(want, list)
                 else list(zip(want, got or [None] * len(want), spreads)))
        for i, (w, g, s) in enumerate(items):
            band = max(BAND_FACTOR * s, floor)
            label = key if not isinstance(want, list) else f"{key}[{i}]"
            if g is None or abs(g - w) > band:
                found.append(f"{label}: {g!r} outside recorded {w!r} "
                             f"+/- {band:.3g}")
    return found


def test_the_study_covers_every_golden_scenario_by_its_rule():
    """Every golden scenario was studied, and its class and tolerance are
    those the study's rule gives its spread."""
    rule = _study_rule()
    assert sorted(STUDY["scenarios"]) == sorted(RECORDED)
    for name, entry in STUDY["scenarios"].items():
        assert entry["tolerance"] == rule.tolerance_for(entry["max_rel_spread"])
        assert entry["chaotic"] == (entry["max_rel_spread"]
                                    >= rule.STABLE_BELOW), name
        if entry["chaotic"]:
            for key in CHAOTIC_FIGURES:
                if key in RECORDED[name]:
                    assert entry["figures"][key]["max_abs_spread"] is not None
    assert _study_rule().impact_band_s(0.0) == CHAOTIC_FIGURES["impact_time_s"]


@pytest.mark.parametrize("name", sorted(RECORDED))
def test_metrics_equal_the_recorded_ones(name):
    """Stable: every number to the study's tolerance. Chaotic: status,
    contact and the banded figures only (see the module's doc)."""
    entry = STUDY["scenarios"][name]
    result = run(load_scenario(name, ["duration_s=2.0"]), name=name)
    actual = json.loads(json.dumps(json_ready(result.metrics)))
    if entry["chaotic"]:
        assert _outside_bands(name, RECORDED[name], actual) == []
    else:
        assert _differences(RECORDED[name], actual, entry["tolerance"]) == []
