"""The thesis' experiments, by name, in report order: the one registry.

    drake-osc experiment NAME [--quick] [--out DIR]
    drake-osc reproduce [--only NAME ...]

Each experiment is a module of drake_osc.experiments with one entry function
`run(out_dir, *, quick=False, progress=None) -> summary dict`; it runs its
scenarios and writes out_dir/results.md (the thesis' numbers and ours side
by side, each claim marked confirmed or not with the measured figures),
out_dir/results.json (the summary) and, per run,
out_dir/runs/<run>/{metrics.json, log.npz, scenario.yaml}. Every number in a
report comes from the runs of that command; nothing is typed in but the
thesis' own published values (drake_osc.common.thesis), labelled as such.
`--quick` shortens every run (for CI and smoke tests); its numbers are marked
"quick" in the report and are not the ones to compare with the thesis.

A new experiment is a new module and a new line here.
"""

from drake_osc.experiments import (
    contact_compliance,
    contact_convergence,
    contact_modes,
    contact_tables,
    friction_ch5,
    friction_ch6,
    friction_ch7,
    gain_vibration,
    impact_map,
    tracking_tables,
    velocity_estimators,
    velocity_quality,
)

EXPERIMENTS = {
    "tracking_tables": tracking_tables.run,
    "velocity_quality": velocity_quality.run,
    "gain_vibration": gain_vibration.run,
    "contact_tables": contact_tables.run,
    "contact_convergence": contact_convergence.run,
    "contact_compliance": contact_compliance.run,
    "impact_map": impact_map.run,
    "contact_modes": contact_modes.run,
    "friction_ch5": friction_ch5.run,
    "friction_ch6": friction_ch6.run,
    "friction_ch7": friction_ch7.run,
    "velocity_estimators": velocity_estimators.run,
}
