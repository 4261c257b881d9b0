"""The tracking and friction claims over many simulated robots:
`drake-osc reproduce --seeds N`.

The thesis had one robot; the experiments simulate one draw of its
uncertainty (seed 2007). With --seeds N (N > 1) every comparison claim of
Tables 3.1-4.2 (and ROC vs OC) and of Tables 5.1-7.3 (and ch. 5 / ch. 7 vs
ch. 6) is evaluated again on N robots, the uncertainty seeds 2007 ...
2007 + N - 1 (station.uncertainty.seed; the first is the experiments' own):
the same runs as the experiment (its RunSpecs, quick or full), on the sweep
engine (drake_osc.run.sweep, a LocalCluster of --jobs workers), resumable
(DIR/seeds/runs/). Per claim, verdicts.seed_verdict: the fraction of seeds
where it holds, with its 95 % Wilson interval, the per-axis ratio median,
5th and 95th percentiles, and the three-level verdict.

Writes DIR/seeds/results.json ({"seeds", "quick", "claims": [...]}, read by
reproduce's claims table), DIR/seeds/results.md, and the sweep's
results.csv/json (one row per run).
"""

import os

from drake_osc.common.files import write_atomically
from drake_osc.thesis import friction_chapters, friction_ch7, tracking_tables
from drake_osc.thesis.report import AXES
from drake_osc.thesis.verdicts import (
    comparison_outcome,
    seed_text,
    seed_verdict,
)

FIRST_SEED = 2007
SEED_KEY = "station.uncertainty.seed"
RESULTS = "results.json"


def claim_runs(quick, experiments=None):
    """[(experiment, Comparison, {label: RunSpec})] of every comparison claim
    evaluated over seeds (of `experiments` only, if given)."""
    claims = []
    specs = {s.label: s for s in tracking_tables.specs(quick)}
    claims += [("tracking_tables", c, specs) for c in tracking_tables.comparisons()]
    for chapter in ("ch5", "ch6", "ch7"):
        specs = {s.label: s for s in friction_chapters.chapter_specs(chapter, quick)}
        claims.append((f"friction_{chapter}",
                       friction_chapters.tracking_comparison(chapter), specs))
    specs = {s.label: s for s in friction_ch7.run_list(quick)}
    claims += [("friction_ch7", c, specs) for c in friction_ch7.beats_comparisons()]
    if experiments is not None:
        claims = [c for c in claims if c[0] in experiments]
    return claims


def _spec_key(spec):
    return spec.scenario, tuple(spec.overrides)


def seed_statistics(out_dir, *, seeds, quick=False, experiments=None,
                    workers=None, scheduler=None, extra_overrides=(),
                    progress=True, say=None):
    """Runs every claim's runs for `seeds` robots (an int N: seeds 2007 ...
    2007 + N - 1, or a range) into out_dir and writes out_dir/results.json
    and results.md; returns the summary dict. `extra_overrides` are added to
    every run (tests shorten the runs with them)."""
    from drake_osc.run.engine import Engine
    from drake_osc.run.sweep import resolve_runs, run_sweep

    seed_range = range(FIRST_SEED, FIRST_SEED + seeds) if isinstance(seeds, int) \
        else seeds
    claims = claim_runs(quick, experiments)
    # One sweep run per distinct (scenario, overrides) and seed.
    by_spec, runs = {}, []
    for _, comparison, specs in claims:
        for label in (comparison.better, comparison.worse):
            spec = specs[label]
            if _spec_key(spec) in by_spec:
                continue
            resolved = resolve_runs(spec.scenario, seeds=seed_range, seed_key=SEED_KEY,
                                    overrides=list(spec.overrides) + list(extra_overrides))
            for run in resolved:
                run.index = len(runs)
                run.name = spec.scenario
                run.params = {"scenario": spec.scenario,
                              "overrides": " ".join(spec.overrides), **run.params}
                runs.append(run)
            by_spec[_spec_key(spec)] = {run.params[SEED_KEY]: run for run in resolved}
    records = {}
    engine = Engine(workers=workers, scheduler=scheduler)
    try:
        header = run_sweep(runs, out_dir, engine=engine, name="seeds",
                           header={"seeds": [seed_range.start, seed_range.stop],
                                   "seed_key": SEED_KEY, "quick": quick},
                           progress=progress, say=say, records=records)
    finally:
        engine.close()

    def metrics(spec, seed):
        record = records.get(by_spec[_spec_key(spec)][seed].run_id)
        return None if record is None else record["metrics"]

    summary = {"seeds": [seed_range.start, seed_range.stop], "n": len(seed_range),
               "seed_key": SEED_KEY, "quick": quick, "sweep": header, "claims": []}
    for experiment, comparison, specs in claims:
        outcomes, per_seed = [], []
        for seed in seed_range:
            outcome = comparison_outcome(comparison, {
                label: metrics(specs[label], seed)
                for label in (comparison.better, comparison.worse)})
            outcomes.append(outcome)
            per_seed.append(dict(outcome.as_dict(), seed=seed))
        lo, hi = comparison.range
        stats = seed_verdict(outcomes, lo, hi, min_axes=comparison.min_axes)
        summary["claims"].append({
            "experiment": experiment, "id": comparison.id,
            "claim": comparison.claim, "source": comparison.source,
            "stats": stats, "text": seed_text(stats, AXES),
            "verdict": stats["verdict"], "per_seed": per_seed})
    write_atomically(os.path.join(out_dir, RESULTS),
                     lambda f: f.write(_json(summary)))
    lines = _report(summary)
    write_atomically(os.path.join(out_dir, "results.md"),
                     lambda f: f.write("\n".join(lines) + "\n"))
    return summary


def _json(value):
    import json

    return json.dumps(value, indent=2, default=str) + "\n"


def _report(summary):
    n = summary["n"]
    first, stop = summary["seeds"]
    lines = [f"# The comparison claims over {n} simulated robots"
             + (" (quick runs)" if summary["quick"] else ""), "",
             f"Uncertainty seeds {first} … {stop - 1} ({summary['seed_key']}; "
             f"seed {first} is the experiments' own robot). Per claim: the "
             "fraction of seeds where the better controller is smaller on the "
             "axes the claim needs (holds), and where its ratios also lie inside "
             "the thesis' range (inside), each with its 95 % Wilson interval; "
             "the per-axis ratio worse / better, median (5th–95th percentile). "
             "Verdict (thesis.verdicts): confirmed when the claim holds on "
             "most robots (Wilson lower bound > 0.5) and the median ratios lie "
             "inside the range; direction confirmed when it holds on most robots "
             "only.", "",
             "| experiment | claim | range | holds | inside | verdict |",
             "|---|---|---|---|---|---|"]
    for c in summary["claims"]:
        s = c["stats"]
        d, m = s["direction"], s["magnitude"]
        lines.append(
            f"| {c['experiment']} | {c['claim']} | {s['range'][0]:.3g}–"
            f"{s['range'][1]:.3g}× ({c['source']}) | {d['k']}/{s['n']} "
            f"[{d['wilson_95'][0]:.2f}, {d['wilson_95'][1]:.2f}] | "
            f"{m['k']}/{s['n']} [{m['wilson_95'][0]:.2f}, "
            f"{m['wilson_95'][1]:.2f}] | **{s['verdict']}** |")
    lines += ["", "Per-axis ratio, median (5th–95th percentile):", "",
              "| claim | " + " | ".join(AXES) + " |", "|---|" + "---|" * len(AXES)]
    for c in summary["claims"]:
        ratio = c["stats"]["ratio"]
        cells = [("–" if med is None else f"{med:.2f} ({p5:.2f}–{p95:.2f})")
                 for med, p5, p95 in zip(ratio["median"], ratio["p5"],
                                         ratio["p95"], strict=True)]
        lines.append(f"| {c['claim']} | " + " | ".join(cells) + " |")
    return lines
