"""Pictures: thesis-style plots of a run, the Meshcat replay, the diagram graph."""
