"""The wheel, as a user gets it: built from the repository, installed into a
fresh virtual environment, run from an empty directory.

The editable install of the development environment (and a source checkout)
can hide packaging mistakes: a subpackage missing from pyproject's package
list, model files or scenarios left out of the package data, code that finds
them beside the source tree instead of in the installed package. These tests
build the wheel from a clean copy of the repository (pip builds in the source
tree, and a stale build/lib there would leak deleted files into the wheel),
check its contents against the repository, then install it with its
dependencies, resolved by pip as for any user, into a new venv that sees
neither the repository nor the development environment, and run `drake-osc`
from an empty directory.

Cost: pip downloads drake (a ~40 MB wheel) and the other dependencies unless
its cache has them; about 20 s in all on the development machine.
"""

import configparser
import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SCENARIO = "ch4_roc"

# Not part of the build's input: version control, virtual environments, build
# products and run outputs of the development tree (the first ones only at the
# top level).
_TOP_LEVEL_ONLY = {".venv", "venv", ".tox", ".nox", "build", "dist", "out"}
_ANYWHERE = shutil.ignore_patterns(".git", "*.egg-info", "__pycache__", "*.pyc",
                                   ".pytest_cache", ".ruff_cache", ".mypy_cache")


def _not_sources(directory, names):
    ignored = set(_ANYWHERE(directory, names))
    if Path(directory).resolve() == REPO:
        ignored |= _TOP_LEVEL_ONLY & set(names)
    return ignored

# Variables that would let the subprocesses see anything but the fresh venv.
_LEAKY_VARIABLES = ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "PYTHONUSERBASE",
                    "VIRTUAL_ENV", "PYTHONEXECUTABLE", "__PYVENV_LAUNCHER__")


def _tail(text, lines=60):
    return "\n".join((text or "").splitlines()[-lines:])


def _run(cmd, timeout, **kwargs):
    """Run cmd; on a non-zero exit or a timeout fail with its output."""
    shown = " ".join(str(c) for c in cmd)
    try:
        result = subprocess.run([str(c) for c in cmd], capture_output=True, text=True,
                                timeout=timeout, stdin=subprocess.DEVNULL, **kwargs)
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode() if isinstance(e.stdout, bytes) else e.stdout
        err = e.stderr.decode() if isinstance(e.stderr, bytes) else e.stderr
        pytest.fail(f"timed out after {timeout} s: {shown}\n--- stdout\n{_tail(out)}"
                    f"\n--- stderr\n{_tail(err)}", pytrace=False)
    if result.returncode != 0:
        pytest.fail(f"exit code {result.returncode}: {shown}\n--- stdout\n"
                    f"{_tail(result.stdout)}\n--- stderr\n{_tail(result.stderr)}",
                    pytrace=False)
    return result


def _inside(path, directory):
    path, directory = Path(path).resolve(), Path(directory).resolve()
    return path == directory or directory in path.parents


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    """The wheel built from a clean copy of the repository's work tree."""
    tmp = tmp_path_factory.mktemp("wheel")
    source = tmp / "source"
    shutil.copytree(REPO, source, ignore=_not_sources, symlinks=True)
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--progress-bar", "off",
          "--disable-pip-version-check", "-w", tmp / "dist", source], timeout=600)
    wheels = list((tmp / "dist").glob("drake_osc-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


def test_wheel_contents(wheel):
    """Every module of drake_osc, every model file and scenario, the console
    script; nothing outside the package."""
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
        dist_info = {n.split("/")[0] for n in names if ".dist-info/" in n}
        assert len(dist_info) == 1, dist_info
        entry_points = archive.read(f"{dist_info.pop()}/entry_points.txt").decode()

    modules = {p.relative_to(REPO).as_posix()
               for p in (REPO / "drake_osc").rglob("*.py")
               if "__pycache__" not in p.parts}
    assert "drake_osc/cli.py" in modules
    assert not modules - names, (
        "modules missing from the wheel (a subpackage not in pyproject's "
        f"[tool.setuptools] packages?): {sorted(modules - names)}")

    models = {f"drake_osc/models/{p.name}"
              for p in [*(REPO / "models").glob("*.sdf"), REPO / "models" / "package.xml"]}
    scenarios = {f"drake_osc/diagrams/{p.name}" for p in (REPO / "diagrams").glob("*.yaml")}
    assert len(models) >= 3 and len(scenarios) >= 19
    assert not models - names, f"model files missing: {sorted(models - names)}"
    assert not scenarios - names, f"scenarios missing: {sorted(scenarios - names)}"

    stray = sorted(n for n in names
                   if not n.startswith("drake_osc/") and ".dist-info/" not in n)
    assert not stray, f"files outside the package: {stray}"

    parser = configparser.ConfigParser()
    parser.read_string(entry_points)
    assert parser.get("console_scripts", "drake-osc").strip() == "drake_osc.cli:main"


@pytest.mark.slow
def test_wheel_installs_and_runs_from_an_empty_directory(wheel, tmp_path):
    """pip install the wheel into a new venv; `drake-osc list` and `drake-osc
    run` work from an empty directory, with drake_osc, its package data and
    drake all taken from that venv."""
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", venv], timeout=300)
    bindir = venv / ("Scripts" if os.name == "nt" else "bin")
    python = bindir / ("python.exe" if os.name == "nt" else "python")
    drake_osc = bindir / ("drake-osc.exe" if os.name == "nt" else "drake-osc")

    env = {k: v for k, v in os.environ.items() if k not in _LEAKY_VARIABLES}
    env.update(PYTHONNOUSERSITE="1", VIRTUAL_ENV=str(venv), MPLBACKEND="Agg",
               PATH=os.pathsep.join([str(bindir), os.environ.get("PATH", "")]))
    cwd = tmp_path / "empty"
    cwd.mkdir()

    _run([python, "-m", "pip", "install", "--progress-bar", "off",
          "--disable-pip-version-check", wheel], timeout=1200, env=env, cwd=cwd)
    assert drake_osc.is_file(), f"no console script {drake_osc}"

    probe = _run([python, "-c", (
        "import json, sys, drake_osc, pydrake\n"
        "from drake_osc.common.resources import diagrams_dir, models_dir\n"
        "print(json.dumps(dict(drake_osc=drake_osc.__file__, pydrake=pydrake.__file__,"
        " models=models_dir(), diagrams=diagrams_dir(), path=sys.path,"
        " prefix=sys.prefix)))")], timeout=300, env=env, cwd=cwd)
    where = json.loads(probe.stdout.strip().splitlines()[-1])
    for key in ("drake_osc", "pydrake", "models", "diagrams"):
        assert _inside(where[key], venv), (
            f"{key} was not taken from the fresh venv {venv}: {where[key]}")
    assert _inside(where["prefix"], venv), where["prefix"]
    on_path = [p for p in where["path"] if p and _inside(p, REPO)]
    assert not on_path, f"the repository is on the fresh venv's sys.path: {on_path}"

    listed = _run([drake_osc, "list"], timeout=300, env=env, cwd=cwd).stdout.split()
    expected = sorted(p.stem for p in (REPO / "diagrams").glob("*.yaml"))
    assert len(expected) >= 19 and SCENARIO in expected
    missing = sorted(set(expected) - set(listed))
    assert not missing, f"`drake-osc list` lacks {missing}; printed {listed}"

    out = tmp_path / "run"
    _run([drake_osc, "run", SCENARIO, "--duration", "0.5", "--out", out],
         timeout=900, env=env, cwd=cwd)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics.get("status") == "ok", metrics
