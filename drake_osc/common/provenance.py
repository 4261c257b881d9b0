"""Which code produced a result: the package's source hash and git commit.

    source_hash()           sha256 of drake_osc's .py files and models/
    git_commit()            (commit, dirty) of the checkout, or (None, None)
    provenance()            {"source_hash", "git_commit", "git_dirty"}
    write_provenance(dir)   dir/provenance.json
    same_code(dir)          whether dir's run was made by this source

A stored run is reused only when its resolved scenario AND its source hash
are this process' (thesis.runs.previous_result, the sweep's cache): a
run made by other code is simulated again, and a report can name the commit
each run it shows was made at (read_provenance). The hash covers what
decides a run besides its scenario: the package's Python source and the
robot models; not the tests, docs or examples.
"""

import functools
import hashlib
import json
import os
import subprocess

from drake_osc.common.files import write_json_atomically

PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# The source checkout this package was imported from (no git repository when
# drake_osc is installed from a wheel: git_commit then returns None).
REPO_ROOT = os.path.dirname(PACKAGE_DIR)
PROVENANCE = "provenance.json"


def _source_files():
    """(relative path, absolute path) of the hashed files, sorted."""
    from drake_osc.common.resources import models_dir

    roots = [(PACKAGE_DIR, "drake_osc", (".py",)),
             (models_dir(), "models", None)]
    files = []
    for root, label, suffixes in roots:
        if not os.path.isdir(root):
            continue
        for directory, subdirs, names in os.walk(root):
            subdirs[:] = sorted(d for d in subdirs if d != "__pycache__")
            for name in names:
                if suffixes is None or name.endswith(suffixes):
                    path = os.path.join(directory, name)
                    files.append((os.path.join(
                        label, os.path.relpath(path, root)), path))
    return sorted(files)


@functools.lru_cache(maxsize=1)
def source_hash():
    """sha256 (hex) of the package's Python files and the robot models,
    each by its relative path and content, computed once per process: when
    this module is imported (below), i.e. when the process loads the
    package, so that editing the checkout while it runs changes neither
    what it records nor which of its own runs it reuses."""
    digest = hashlib.sha256()
    for relative, path in _source_files():
        digest.update(relative.encode() + b"\0")
        with open(path, "rb") as f:
            digest.update(f.read())
        digest.update(b"\0")
    return digest.hexdigest()


def git_commit(repo=REPO_ROOT):
    """(commit, dirty) of the repository, or (None, None) without git. Read
    only: GIT_OPTIONAL_LOCKS=0 keeps `git status` from refreshing the index."""
    env = dict(os.environ, GIT_OPTIONAL_LOCKS="0")
    try:
        commit = subprocess.run(["git", "-C", repo, "rev-parse", "HEAD"],
                                check=False, capture_output=True, text=True,
                                timeout=10, env=env)
        if commit.returncode != 0:
            return None, None
        status = subprocess.run(["git", "-C", repo, "status", "--porcelain",
                                 "--untracked-files=no"], check=False,
                                capture_output=True, text=True, timeout=30,
                                env=env)
        dirty = bool(status.stdout.strip()) if status.returncode == 0 else None
        return commit.stdout.strip(), dirty
    except (OSError, subprocess.SubprocessError):
        return None, None


@functools.lru_cache(maxsize=1)
def provenance():
    """{"source_hash", "git_commit", "git_dirty"} of this process' code."""
    commit, dirty = git_commit()
    return {"source_hash": source_hash(), "git_commit": commit,
            "git_dirty": dirty}


def write_provenance(run_dir, record=None):
    """run_dir/provenance.json: `record` (another process' provenance, e.g.
    an engine worker's), or this process'."""
    write_json_atomically(os.path.join(run_dir, PROVENANCE),
                          record or provenance())


def read_provenance(run_dir):
    """The provenance dict of run_dir, or None (none written, unreadable)."""
    try:
        with open(os.path.join(run_dir, PROVENANCE), encoding="utf-8") as f:
            record = json.load(f)
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) else None


def same_code(run_dir):
    """Whether run_dir's run was made by this source (its provenance's
    source_hash is source_hash()); False without a provenance."""
    record = read_provenance(run_dir)
    return bool(record) and record.get("source_hash") == source_hash()


# The code of this process is the code it loaded: record it at import, not at
# the first run it writes (which may come after the checkout was edited).
provenance()
