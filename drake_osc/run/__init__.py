"""Closed loops: the task-space front end a controller plugs into
(front_end), scenarios (strict YAML into dataclasses), the open registries of
controller kinds, velocity sources and trajectories (registry), the builders
that wire station, reference, estimators and controllers in one
DiagramBuilder, the runner (divergence is a result) and the metrics; sweeps
over a grid and seeds on a Dask engine, the benchmark, the live view in
Meshcat and the progress bar."""
