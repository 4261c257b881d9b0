"""Re-records tests/data/thesis_metrics_2s.json, the golden metrics of
tests/test_results_unchanged.py, for the named scenarios only:

    .venv/bin/python tests/data/record_thesis_metrics.py --why "..." NAME ...

Each is a 2 s run (load_scenario(NAME, ["duration_s=2.0"]); run(...)), its
metrics without the wall-clock ones; the file records, per re-recorded
scenario, the commit it was recorded at and why. Only a deliberate change of
the simulated robot (a new default of the station) is a reason; a refactor
or a speed-up must leave the file as it is.
"""

import argparse
import json
import os
import subprocess

from drake_osc.run.runner import json_ready, run
from drake_osc.run.scenario import load_scenario

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)),
                    "thesis_metrics_2s.json")
NOT_RECORDED = {"wall_time_s", "realtime_factor"}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="+")
    parser.add_argument("--why", required=True)
    args = parser.parse_args()
    with open(DATA, encoding="utf-8") as f:
        data = json.load(f)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    for name in args.names:
        result = run(load_scenario(name, ["duration_s=2.0"]), name=name)
        metrics = json.loads(json.dumps(json_ready(result.metrics)))
        data["metrics"][name] = {k: v for k, v in metrics.items()
                                 if k not in NOT_RECORDED}
        data.setdefault("re_recorded", {})[name] = {"commit": commit,
                                                    "why": args.why}
    with open(DATA, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
