"""The perturbation study behind the tolerances of tests/test_results_unchanged.py.

    .venv/bin/python tests/data/perturbation_study.py [NAME ...]

For each scenario of tests/data/thesis_metrics_2s.json (or the NAMEs given),
the golden 2 s run (load_scenario(NAME, ["duration_s=2.0"]), then
drake_osc.run.runner.run, as tests/data/record_thesis_metrics.py does) is
made once unperturbed and once under each perturbation below, every run in a
fresh subprocess (numpy reads its CPU dispatch and BLAS threads at import),
one at a time. The result is written to tests/data/perturbation_study.json.

The perturbations (PERTURBATIONS):
  baseline        the environment without the variables below
  repeat          baseline again (is a run even repeatable?)
  q0+1e-12,       station.initial_q_rad + / - 1e-12 rad on every joint, through
  q0-1e-12        load_scenario's override list (the --set path); the
                  encoders' reading of it, hence the task's start, is unchanged
  npy_no_avx2     NPY_DISABLE_CPU_FEATURES="AVX2 FMA3 AVX512F AVX512_SKX", the
                  features a faster CPU has and a slower one lacks. numpy >= 2.4 names its dispatch targets
                  X86_V3, X86_V4, ...: there these names are ignored (an
                  ImportWarning) and nothing changes, so also
  npy_no_x86v3    NPY_DISABLE_CPU_FEATURES = npy_no_avx2's names + "X86_V3 X86_V4
                  AVX512_ICL AVX512_SPR", which changes the dispatch on numpy
                  before and after 2.4 (unknown names are only warned about)
  threads1,       OMP_NUM_THREADS = OPENBLAS_NUM_THREADS = 1, resp. 2
  threads2
  blas_sandybridge OPENBLAS_CORETYPE=Sandybridge (other BLAS kernels;
                  some machines set it, a golden test must not care)
Each worker records what numpy and OpenBLAS report at run time (the disabled
dispatch targets, the BLAS core and threads), to show the perturbation took.

The spread of one number a against its unperturbed value b is the smallest
rel_tol under which math.isclose(a, b, rel_tol) holds: |a - b| / max(|a|, |b|)
(0 when equal). A changed non-number (status, a flag, None against a number,
a list's length, a key only in one run) counts 2, the largest relative
difference two numbers can have. Wall-clock figures (wall_time_s,
realtime_factor) are not compared. A scenario's max_rel_spread is the largest
spread of any of its numbers under any perturbation; worst_metric names it.

THE RULE, fixed before any of the study's data was seen:
  - A scenario is "stable" if its max_rel_spread is below 1e-7. Its golden
    test then compares every number at rel_tol = tolerance, where tolerance is
    100 x max_rel_spread, floored at 1e-9 and rounded up to a power of ten.
  - Otherwise it is "chaotic": last-bit differences grow into different
    results, and no golden equality is asked. Its test checks instead what
    cannot flip on another CPU: status as recorded, and for a contact scenario
    contact as recorded and its contact figures inside bands around the
    recorded value whose half-width is 10 x the figure's largest absolute
    spread here (the `figures` of the json), at least 5 ms for impact_time_s.
"""

import argparse
import ctypes
import glob
import json
import math
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
GOLDEN = os.path.join(HERE, "thesis_metrics_2s.json")
OUT = os.path.join(HERE, "perturbation_study.json")
NOT_COMPARED = {"wall_time_s", "realtime_factor"}

STABLE_BELOW = 1e-7        # max_rel_spread below this: stable
TOLERANCE_FACTOR = 100.0   # stable: tolerance = 100 x spread ...
TOLERANCE_FLOOR = 1e-9     # ... at least this, rounded up to a power of ten
BAND_FACTOR = 10.0         # chaotic: bands of 10 x the absolute spread
IMPACT_TIME_BAND_FLOOR_S = 5e-3
CHANGED = 2.0              # the spread of a changed non-number

# The variables the perturbations set; the baseline runs without them.
KNOBS = ("NPY_DISABLE_CPU_FEATURES", "NPY_ENABLE_CPU_FEATURES",
         "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
         "OPENBLAS_CORETYPE")
NO_AVX2_FEATURES = "AVX2 FMA3 AVX512F AVX512_SKX"
# The dispatch names of numpy < 2.4 and numpy >= 2.4's dispatch targets; .ci/run uses it too.
NO_X86V3_FEATURES = NO_AVX2_FEATURES + " X86_V3 X86_V4 AVX512_ICL AVX512_SPR"
Q0_OFFSET_RAD = 1e-12

# name -> (environment set, offset of initial_q_rad [rad])
PERTURBATIONS = {
    "baseline": ({}, 0.0),
    "repeat": ({}, 0.0),
    "q0+1e-12": ({}, +Q0_OFFSET_RAD),
    "q0-1e-12": ({}, -Q0_OFFSET_RAD),
    "npy_no_avx2": ({"NPY_DISABLE_CPU_FEATURES": NO_AVX2_FEATURES}, 0.0),
    "npy_no_x86v3": ({"NPY_DISABLE_CPU_FEATURES": NO_X86V3_FEATURES}, 0.0),
    "threads1": ({"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}, 0.0),
    "threads2": ({"OMP_NUM_THREADS": "2", "OPENBLAS_NUM_THREADS": "2"}, 0.0),
    "blas_sandybridge": ({"OPENBLAS_CORETYPE": "Sandybridge"}, 0.0),
}


def tolerance_for(max_rel_spread):
    """The rule's tolerance of a stable scenario (None for a chaotic one)."""
    if max_rel_spread >= STABLE_BELOW:
        return None
    wanted = max(TOLERANCE_FACTOR * max_rel_spread, TOLERANCE_FLOOR)
    # Rounded up to a power of ten (1e-12 slack: 100 x 1e-12 is 1e-10).
    return 10.0 ** math.ceil(math.log10(wanted) - 1e-12)


def impact_band_s(abs_spread):
    """The rule's half-width of a chaotic run's impact_time_s band [s]."""
    return max(BAND_FACTOR * abs_spread, IMPACT_TIME_BAND_FLOOR_S)


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def flatten(value, path=""):
    """{path: leaf} of a metrics mapping, lists by index; a list's length is
    a leaf of its own (path + '.len')."""
    if isinstance(value, dict):
        found = {}
        for key, item in value.items():
            if key not in NOT_COMPARED:
                found.update(flatten(item, f"{path}.{key}" if path else key))
        return found
    if isinstance(value, list):
        found = {f"{path}.len": ("len", len(value))}
        for i, item in enumerate(value):
            found.update(flatten(item, f"{path}[{i}]"))
        return found
    return {path: value}


def spread(a, b):
    """The smallest rel_tol with math.isclose(a, b, rel_tol); CHANGED for a
    changed non-number."""
    if _is_number(a) and _is_number(b):
        if a == b:
            return 0.0
        return abs(a - b) / max(abs(a), abs(b))
    return 0.0 if a == b and type(a) is type(b) else CHANGED


def compare(perturbed, unperturbed):
    """(max spread, its path, {path: spread > 0}) of two metrics mappings."""
    a, b = flatten(perturbed), flatten(unperturbed)
    spreads = {}
    for path in sorted(set(a) | set(b)):
        s = (spread(a[path], b[path]) if path in a and path in b
             else CHANGED)
        if s > 0:
            spreads[path] = s
    if not spreads:
        return 0.0, None, {}
    worst = max(spreads, key=spreads.get)
    return spreads[worst], worst, spreads


def _figures(runs):
    """For each top-level number or list of numbers of the unperturbed run:
    its value and its largest absolute change under the perturbations (per
    item for a list; None where it became a non-number, went missing or
    changed length in some run)."""
    base = runs["baseline"]["metrics"]
    figures = {}
    for key, value in base.items():
        if key in NOT_COMPARED:
            continue
        if _is_number(value):
            values = [value]
        elif (isinstance(value, list) and value
              and all(_is_number(v) for v in value)):
            values = value
        else:
            continue
        deviation = [0.0] * len(values)
        for result in runs.values():
            other = result["metrics"].get(key)
            others = [other] if _is_number(value) else other
            if (not isinstance(others, list) or len(others) != len(values)
                    or not all(_is_number(o) for o in others)):
                deviation = None
                break
            deviation = [max(d, abs(o - v))
                         for d, o, v in zip(deviation, others, values)]
        if _is_number(value) and deviation is not None:
            deviation = deviation[0]
        figures[key] = {"unperturbed": value, "max_abs_spread": deviation}
    return figures


def _runtime_report():
    """What numpy and OpenBLAS say about the dispatch and BLAS, at run time."""
    import numpy as np
    from numpy._core import _multiarray_umath as umath

    features = umath.__cpu_features__
    report = {
        "numpy": np.__version__,
        "dispatch_targets": list(getattr(umath, "__cpu_dispatch__", [])),
        "dispatch_targets_off": sorted(
            t for t in getattr(umath, "__cpu_dispatch__", [])
            if not features.get(t, False)),
        "openblas_core": None, "openblas_threads": None}
    libs = glob.glob(os.path.join(os.path.dirname(np.__file__) + ".libs",
                                  "libscipy_openblas*.so"))
    for path in libs:
        try:
            lib = ctypes.CDLL(path)
            core = lib.scipy_openblas_get_corename64_
            core.restype = ctypes.c_char_p
            report["openblas_core"] = core().decode()
            report["openblas_threads"] = lib.scipy_openblas_get_num_threads64_()
        except (OSError, AttributeError):
            pass
    return report


def worker(name, q0_offset, out_path):
    """One run in this (fresh) process; its metrics to out_path."""
    import numpy as np

    from drake_osc.run.runner import json_ready, run
    from drake_osc.run.scenario import load_scenario

    overrides = ["duration_s=2.0"]
    if q0_offset:
        q0 = np.asarray(load_scenario(name, overrides).station.initial_q_rad,
                        dtype=float)
        wanted = q0 + q0_offset
        overrides.append("station.initial_q_rad=["
                         + ", ".join(repr(float(x)) for x in wanted) + "]")
    scenario = load_scenario(name, overrides)
    if q0_offset:
        got = np.asarray(scenario.station.initial_q_rad, dtype=float)
        assert np.array_equal(got, wanted), (got, wanted)
    result = run(scenario, name=name)
    metrics = json.loads(json.dumps(json_ready(result.metrics)))
    with open(out_path, "w", encoding="utf-8") as f:
        json.dump({"metrics": metrics, "runtime": _runtime_report()}, f)


def _run_in_subprocess(name, perturbation):
    env_set, q0_offset = PERTURBATIONS[perturbation]
    env = {k: v for k, v in os.environ.items() if k not in KNOBS}
    env.update(env_set)
    with tempfile.TemporaryDirectory() as tmp:
        out_path = os.path.join(tmp, "result.json")
        subprocess.run([sys.executable, os.path.abspath(__file__), "--worker",
                        name, f"--q0-offset={q0_offset!r}", "--out", out_path],
                       env=env, check=True)
        with open(out_path, encoding="utf-8") as f:
            return json.load(f)


def study(names):
    with open(GOLDEN, encoding="utf-8") as f:
        golden = json.load(f)["metrics"]
    scenarios, runtimes = {}, {}
    for name in names:
        runs = {}
        for perturbation in PERTURBATIONS:
            print(f"{name}: {perturbation}", file=sys.stderr, flush=True)
            runs[perturbation] = _run_in_subprocess(name, perturbation)
            runtimes.setdefault(perturbation, runs[perturbation]["runtime"])
        base = runs["baseline"]["metrics"]
        by_perturbation = {}
        for perturbation, result in runs.items():
            if perturbation == "baseline":
                continue
            s, worst, _ = compare(result["metrics"], base)
            by_perturbation[perturbation] = {"max_rel_spread": s,
                                             "worst_metric": worst}
        worst_p = max(by_perturbation,
                      key=lambda p: by_perturbation[p]["max_rel_spread"])
        max_rel = by_perturbation[worst_p]["max_rel_spread"]
        golden_s, golden_worst, _ = compare(base, golden.get(name, {}))
        tolerance = tolerance_for(max_rel)
        scenarios[name] = {
            "max_rel_spread": max_rel,
            "worst_metric": by_perturbation[worst_p]["worst_metric"],
            "worst_perturbation": worst_p if max_rel > 0 else None,
            "chaotic": tolerance is None,
            "tolerance": tolerance,
            "by_perturbation": by_perturbation,
            "unperturbed_against_golden": {"max_rel_spread": golden_s,
                                           "worst_metric": golden_worst},
            "figures": _figures(runs),
        }
        print(f"{name}: max_rel_spread {max_rel:.3g} "
              f"({scenarios[name]['worst_metric']}, {worst_p}); "
              f"{'chaotic' if tolerance is None else f'tolerance {tolerance:g}'}",
              file=sys.stderr, flush=True)
    return scenarios, runtimes


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*",
                        help="scenarios (default: all of the golden file)")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    parser.add_argument("--q0-offset", type=float, default=0.0,
                        help=argparse.SUPPRESS)
    parser.add_argument("--out", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker(args.worker, args.q0_offset, args.out)
        return
    with open(GOLDEN, encoding="utf-8") as f:
        all_names = sorted(json.load(f)["metrics"])
    names = args.names or all_names
    scenarios, runtimes = study(names)
    data = {}
    if args.names and os.path.exists(OUT):
        with open(OUT, encoding="utf-8") as f:
            data = json.load(f)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE,
                            capture_output=True, text=True).stdout.strip()
    data["command"] = ("tests/data/perturbation_study.py: 2 s runs "
                       "(load_scenario(NAME, ['duration_s=2.0']); run(...)), "
                       "each in a fresh subprocess; the rule in its docstring")
    data["rule"] = {"stable_below": STABLE_BELOW,
                    "tolerance": f"{TOLERANCE_FACTOR:g} x max_rel_spread, at "
                                 f"least {TOLERANCE_FLOOR:g}, rounded up to a "
                                 "power of ten",
                    "chaotic_bands": f"{BAND_FACTOR:g} x a figure's "
                                     "max_abs_spread, impact_time_s at least "
                                     f"{IMPACT_TIME_BAND_FLOOR_S:g} s"}
    data["perturbations"] = {p: {"environment": env, "q0_offset_rad": off}
                             for p, (env, off) in PERTURBATIONS.items()}
    data.setdefault("runtime", {}).update(runtimes)
    data.setdefault("studied_at_commit", {}).update(
        {name: commit for name in scenarios})
    data.setdefault("scenarios", {}).update(scenarios)
    data["scenarios"] = dict(sorted(data["scenarios"].items()))
    with open(OUT, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=1, allow_nan=False)
        f.write("\n")


if __name__ == "__main__":
    main()
