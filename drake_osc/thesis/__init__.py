"""The reproduction of Xia (2007) on top of the library: the thesis' numbers
and presets (presets: gains, adaptation settings, the published tables), its
experiments and the studies of them, one module each (NAMES below, in report
order; friction_ch5, friction_ch6 and friction_ch7 share friction_chapters),
their explicit registry (registry.EXPERIMENTS), what
they share (runs: running their scenarios; report: one experiment's
results.md / results.json and its tables; verdicts: the comparison claims'
verdicts) and `reproduce` (every experiment, one report; seeds: the claims
over many simulated robots, --seeds N)."""

# The experiments by name, in report order: registry.EXPERIMENTS imports one
# module of this name each; kept here, without imports, so that the command
# line can list them without loading the experiments.
NAMES = (
    "tracking_tables",
    "velocity_quality",
    "gain_vibration",
    "contact_tables",
    "contact_convergence",
    "contact_compliance",
    "impact_map",
    "contact_modes",
    "friction_ch5",
    "friction_ch6",
    "friction_ch7",
    "velocity_estimators",
)
