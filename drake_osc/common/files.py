"""Output that is never lost or half-written.

    write_atomically(path, write)   write(f) into a temporary file beside
                                    `path`, then os.replace: a reader sees the
                                    old file or the whole new one
    check_output_dir(path)          checks that `path` can be a run directory
                                    (creates nothing)
    claim_output_dir(path)          checks that `path` can be a run directory
                                    and claims it for this process (a lock
                                    file holding the pid); a live holder is a
                                    clear error, a dead one's claim is taken
                                    over; release() when done
    replace_marked_block(path, begin,   rewrites the lines between two marker
                         end, lines)    lines of a text file (docs/RESULTS.md's
                                        generated sections), atomically

Both raise OutputError (a ValueError) with one line naming the path and why.
"""

import contextlib
import json
import os
import tempfile

LOCK_NAME = ".drake-osc.lock"


def _file_mode():
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


FILE_MODE = _file_mode()  # what open(path, "w") would give


class OutputError(ValueError):
    """An output path that cannot be used; the message names it."""


def write_atomically(path, write, *, mode="w"):
    """Calls write(f) on a temporary file in path's directory, then renames it
    to `path` (atomic on POSIX)."""
    directory = os.path.dirname(os.path.abspath(path))
    fd, temporary = tempfile.mkstemp(prefix=f".{os.path.basename(path)}.",
                                     suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, mode) as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(temporary, FILE_MODE)
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(temporary)
        raise


def marked_block(text, begin, end, *, what="generated-section"):
    """(head, block, tail) of `text` around the lines `begin` ... `end`;
    ValueError naming the markers when either is missing."""
    if begin not in text or end not in text.split(begin, 1)[1]:
        raise ValueError(f"no {what} markers ({begin} ... {end})")
    head, rest = text.split(begin, 1)
    block, tail = rest.split(end, 1)
    return head, block, tail


def replace_marked_block(path, begin, end, lines):
    """Writes `lines` between the marker lines `begin` and `end` of the text
    file `path` (atomically); ValueError if the markers are missing."""
    with open(path, encoding="utf-8") as f:
        head, _, tail = marked_block(f.read(), begin, end)
    text = "\n".join([f"{head}{begin}", *lines, f"{end}{tail}"])
    write_atomically(path, lambda f: f.write(text))
    return path


def write_json_atomically(path, data):
    def write(f):
        json.dump(data, f, indent=2)
        f.write("\n")
    write_atomically(path, write)


def _pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class OutputClaim:
    """This process's claim on a run directory (see claim_output_dir)."""

    def __init__(self, directory, lock_path):
        self.directory = directory
        self._lock_path = lock_path

    def release(self):
        with contextlib.suppress(OSError):
            with open(self._lock_path) as f:
                if f.read().strip() == str(os.getpid()):
                    os.unlink(self._lock_path)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


def check_output_dir(path, *, option="--out"):
    """OutputError unless `path` is, or can be made, a writable directory;
    creates nothing."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise OutputError(f"{option} {path}: is a file; allowed a directory "
                          "(new or a previous run's)")
    parent = path
    while not os.path.exists(parent):
        parent = os.path.dirname(parent) or "."
    if not os.path.isdir(parent):
        raise OutputError(f"{option} {path}: {parent} is a file; allowed a path "
                          "below a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{option} {path}: {parent} is not writable; allowed "
                          "a writable directory")


def _usable_directory(path, option):
    check_output_dir(path, option=option)
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as e:
        raise OutputError(f"{option} {path}: {e.strerror}; allowed a writable "
                          "directory") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise OutputError(f"{option} {path}: not writable; allowed a writable "
                          "directory")


def claim_output_dir(path, *, option="--out"):
    """Makes `path` (a directory) if needed and claims it: OutputClaim, or
    OutputError if it is unusable or another live drake-osc process holds it."""
    _usable_directory(path, option)
    lock_path = os.path.join(path, LOCK_NAME)
    for _ in range(3):
        try:
            fd = os.open(lock_path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                with open(lock_path) as f:
                    holder = int(f.read().strip() or "0")
            except (OSError, ValueError):
                holder = 0
            if holder and holder != os.getpid() and _pid_alive(holder):
                raise OutputError(
                    f"{option} {path}: in use by drake-osc process {holder}; "
                    "allowed a directory no running process writes to") from None
            with contextlib.suppress(FileNotFoundError):
                os.unlink(lock_path)  # a dead process's (or our own) claim
            continue
        except OSError as e:
            raise OutputError(f"{option} {path}: {e.strerror}; allowed a "
                              "writable directory") from None
        with os.fdopen(fd, "w") as f:
            f.write(str(os.getpid()))
        return OutputClaim(path, lock_path)
    raise OutputError(f"{option} {path}: could not claim it (another process "
                      "keeps claiming it)")
