"""Closed loops: scenarios (strict YAML into dataclasses), the one registry of
controller kinds, the builders that wire station, reference, estimators and
controllers in one DiagramBuilder, the runner (divergence is a result) and the
metrics."""
