"""Pictures: thesis-style plots of a run, the Meshcat replay, the diagram graph,
and headless Chromium (browser) for the pages' screenshots and tests."""
