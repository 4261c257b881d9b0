"""The package data: the model files (models/) and the scenarios (diagrams/).

Both directories live at the repository's top level and ship in the wheel as
the data packages `drake_osc.models` and `drake_osc.diagrams` (pyproject's
`package-dir` mapping), so they are found with `importlib.resources` whether
drake_osc is installed from a wheel, installed in editable mode, or imported
from a source checkout (the fallback: the directory beside the package).
"""

import functools
import importlib.resources
import os


@functools.cache
def _data_dir(name):
    try:
        files = importlib.resources.files(f"drake_osc.{name}")
        path = os.fspath(files)  # a real directory for file-system installs
    except (ModuleNotFoundError, TypeError):
        path = None
    if path is None or not os.path.isdir(path):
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
