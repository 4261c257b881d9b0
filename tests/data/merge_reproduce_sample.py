"""Adds an experiment's newer results to the results' sample of reproduce.json.

    drake-osc reproduce --quick --only velocity_estimators --no-plots \
        --out /tmp/ve_reproduce
    .venv/bin/python tests/data/merge_reproduce_sample.py \
        /tmp/ve_reproduce/reproduce.json --why "..."

With --seeds-only, `other` is a `reproduce --seeds N` run's reproduce.json
and only its seed statistics are put on the sample's claims of the same
experiment and id (reproduce.merge_seed_statistics).

With --full-run, `other` is a full `drake-osc reproduce` run's
reproduce.json and becomes the sample, every experiment its own, with the
seed statistics of the sample's claims (and their merged_seeds record)
carried over to its claims of the same experiment and id: a full run has
none of its own (full_run_with_seeds).

tests/data/reproduce_sample.json is a copy of the last full run's
out/reproduce/reproduce.json (docs/RESULTS.md). An experiment added since
(velocity_estimators) is merged into it from another reproduce
run's reproduce.json (reproduce.merge_into_summary: it replaces or appends
that run's experiments and records its command, mode, date and commit under
"merged", which the generated block states); then docs/RESULTS.md's results
block is rewritten from the merged sample (reproduce.write_readme_results,
links to out/reproduce as the full run's), so that
tests/thesis/test_readme_results.py holds. A full `drake-osc reproduce --out
out/reproduce --readme docs/RESULTS.md` replaces all of it.
"""

import argparse
import json
import os

from drake_osc.thesis import reproduce

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SAMPLE = os.path.join(ROOT, "tests", "data", "reproduce_sample.json")
RESULTS = os.path.join(ROOT, "docs", "RESULTS.md")
# The full run's --out, as a link from docs/ ("../out/reproduce").
LINKS_TO = os.path.relpath(os.path.join(ROOT, "out", "reproduce"),
                           os.path.dirname(RESULTS)).replace(os.sep, "/")


def full_run_with_seeds(sample, full):
    """`full` (a full run's reproduce.json) as the sample: its header and
    experiments, in its order, with the sample's seed statistics on its
    claims (reproduce.merge_into_summary keeps them where `full` has none)
    and the sample's merged_seeds; no experiment merged from elsewhere."""
    if full["header"].get("mode") != "full":
        raise SystemExit(f"--full-run: the run is {full['header'].get('mode')!r} "
                         "mode; allowed: a full run")
    carried = {e["name"]: e for e in reproduce.merge_into_summary(
        sample, full, why="")["experiments"]}
    return dict(full, experiments=[carried[e["name"]]
                                   for e in full["experiments"]],
                merged=[], merged_seeds=sample.get("merged_seeds"))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("other", help="the reproduce.json to merge in")
    parser.add_argument("--why",
                        help="why these results are merged, for docs/RESULTS.md "
                             "(required but with --full-run)")
    parser.add_argument("--only", action="append", metavar="NAME",
                        help="merge only this experiment of `other` "
                             "(repeatable; default: every one, e.g. not an "
                             "interrupted one beside a finished one)")
    parser.add_argument("--seeds-only", action="store_true",
                        help="merge only the seed statistics of a --seeds N "
                             "run onto the sample's claims")
    parser.add_argument("--full-run", action="store_true",
                        help="`other` is a full run: it becomes the sample, "
                             "the sample's seed statistics carried over")
    args = parser.parse_args()
    if args.why is None and not args.full_run:
        parser.error("--why is required (but with --full-run)")
    with open(SAMPLE, encoding="utf-8") as f:
        sample = json.load(f)
    with open(args.other, encoding="utf-8") as f:
        other = json.load(f)
    if args.only:
        unknown = set(args.only) - {e["name"] for e in other["experiments"]}
        if unknown:
            parser.error(f"--only {sorted(unknown)}: not in {args.other}")
        other = dict(other, experiments=[e for e in other["experiments"]
                                         if e["name"] in args.only])
    if args.full_run:
        merged = full_run_with_seeds(sample, other)
    else:
        merge = (reproduce.merge_seed_statistics if args.seeds_only
                 else reproduce.merge_into_summary)
        merged = merge(sample, other, why=args.why)
    with open(SAMPLE, "w", encoding="utf-8") as f:
        json.dump(merged, f, indent=2, default=str)
        f.write("\n")
    reproduce.write_readme_results(RESULTS, merged, "out/reproduce",
                                   links_to=LINKS_TO)
    print(SAMPLE)
    print(RESULTS)


if __name__ == "__main__":
    main()
