"""drake_osc: the observer-based operational-space controllers of Xia (2007) as
Drake systems, on a simulated PUMA 560 with friction, encoders and an F/T sensor."""

__version__ = "0.1.0"
