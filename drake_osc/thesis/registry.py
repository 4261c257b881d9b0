"""The thesis' experiments, by name, in report order: the one registry.

    drake-osc experiment NAME [--quick] [--out DIR]
    drake-osc reproduce [--only NAME ...]

Each experiment is a module of drake_osc.thesis with one entry function
`run(out_dir, *, quick=False, progress=None) -> summary dict`; it runs its
scenarios and writes out_dir/results.md (the thesis' numbers and ours side
by side, each claim marked confirmed or not with the measured figures),
out_dir/results.json (the summary) and, per run,
out_dir/runs/<run>/{metrics.json, log.npz, scenario.yaml}. Every number in a
report comes from the runs of that command; nothing is typed in but the
thesis' own published values (drake_osc.thesis.presets), labelled as such.
`--quick` shortens every run (for CI and smoke tests); its numbers are marked
"quick" in the report and are not the ones to compare with the thesis.

A new experiment is a new module and its name in
drake_osc.thesis.NAMES.
"""

import importlib

from drake_osc.thesis import NAMES

EXPERIMENTS = {name: importlib.import_module(f"drake_osc.thesis.{name}").run
               for name in NAMES}
