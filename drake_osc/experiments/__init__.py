"""The thesis' experiments (one module each), their explicit registry, the
shared report writer and `reproduce`."""
