"""drake_osc: the observer-based operational-space controllers of Xia (2007) as
Drake systems, on a simulated PUMA 560 with friction, encoders and an F/T sensor.

The subpackages and the command line:

drake_osc.common       input checks, strict YAML, atomic files, provenance, package data
drake_osc.math         pure math, no systems: opspace quantities, friction, signals
drake_osc.kernels      the per-tick arithmetic as numpy functions compiled by numba
drake_osc.station      the simulated robot (PUMA 560), its sensors, the control plant
drake_osc.systems      the controller side's LeafSystems: estimators and controllers
drake_osc.run          closed loops: the front end, registries, scenarios, runner, sweeps
drake_osc.thesis       the reproduction of the thesis on top of the library: its
                       numbers and presets, its experiments, `reproduce`
drake_osc.analysis     linear models of the loops: the ch. 8 force loop's stability
drake_osc.viz          pictures: run plots, the Meshcat replay, the diagram graph
drake_osc.cli          the `drake-osc` command

The model files and scenarios ship as the data packages drake_osc.models and
drake_osc.diagrams (models/ and diagrams/ in the repository), found by
drake_osc.common.resources. A system's docstring opens with its equations,
numbered as in the thesis."""

__version__ = "0.1.0"
