"""The package data: the model files (models/) and the scenarios (diagrams/).

Both directories live at the repository's top level and ship in the wheel as
the data packages `drake_osc.models` and `drake_osc.diagrams` (pyproject's
`package-dir` mapping), so they are found by importing those packages when
drake_osc is installed from a wheel, and beside the package when it is
installed in editable mode or imported from a source checkout.
"""

import functools
import importlib
import os


@functools.cache
def _data_dir(name):
    # The data packages have no __init__.py (namespace packages), so their
    # directory is the one entry of __path__ that exists (importlib.resources
    # would hand back a MultiplexedPath, which is no file-system path).
    try:
        package = importlib.import_module(f"drake_osc.{name}")
        path = next((p for p in package.__path__ if os.path.isdir(p)), None)
    except ModuleNotFoundError:  # a source checkout or an editable install
        path = None
    if path is None:
        here = os.path.dirname(os.path.abspath(__file__))
        path = os.path.join(os.path.dirname(os.path.dirname(here)), name)
    if not os.path.isdir(path):
        raise FileNotFoundError(
            f"drake_osc's package data {name}/ is missing (looked for "
            f"drake_osc.{name} and {path}); reinstall drake_osc")
    return path


def models_dir():
    """The directory of the model files (SDF, package.xml)."""
    return _data_dir("models")


def diagrams_dir():
    """The directory of the named scenarios (NAME.yaml)."""
    return _data_dir("diagrams")
