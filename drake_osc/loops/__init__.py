"""Closed loops: scenarios (strict YAML into dataclasses), the one registry of
controller kinds, the builders that wire station, reference, estimators and
controllers in one DiagramBuilder, the runner (divergence is a result) and the
metrics; sweeps over a grid and seeds on a Dask engine, the benchmark, the live
view in Meshcat and the progress bar."""
