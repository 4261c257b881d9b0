"""Where many runs execute: a Dask cluster, embedded or existing.

    with Engine(workers=2) as engine:            # a LocalCluster on this machine
        for index, value, error in engine.map(function, argument_tuples):
            ...
    with Engine(scheduler="tcp://10.0.0.5:8786") as engine:   # an existing one

The embedded default is a `dask.distributed.LocalCluster` of `workers`
processes (default: as many as cores) with one thread each: a simulation is
single-threaded and holds the GIL in between Drake calls, so processes, not
threads, run in parallel. The embedded cluster listens on the loopback
interface only: scheduler, nannies, workers and their dashboards are bound to
127.0.0.1 (a dashboard Dask would otherwise open on every interface gets a
free loopback port). `scheduler=ADDRESS` connects to an existing cluster
instead, whatever its size; only `tcp://` and `tls://` addresses are
accepted (check_scheduler_address), its workers need drake_osc installed.

A task is a module-level function and plain arguments (text, numbers): never
a Drake object (they do not pickle, and a worker builds its own). `map`
yields (index, value, error) as tasks finish, in completion order; a task
that raises, or whose worker dies, gives its exception as `error` and the
others go on. This module imports neither Drake nor Dask until an Engine is
made.
"""

import logging
import os
import sys
from urllib.parse import urlsplit

SCHEDULER_SCHEMES = ("tcp", "tls")
LOOPBACK = "127.0.0.1"
CONNECT_TIMEOUT_S = 10


def _bad_input(message):
    """The command line's bad-input error (exit 2), imported when needed:
    drake_osc.loops.scenario imports Drake."""
    from drake_osc.loops.scenario import ScenarioError

    return ScenarioError(message)


def default_workers():
    """The cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def check_scheduler_address(address):
    """`address` if it is tcp://HOST:PORT or tls://HOST:PORT, else
    ScenarioError (one line, for the command line's exit 2)."""
    parts = urlsplit(address)
    try:
        port = parts.port
    except ValueError:
        port = None
    if parts.scheme not in SCHEDULER_SCHEMES or not parts.hostname or port is None \
            or parts.path not in ("", "/"):
        raise _bad_input(
            f"--scheduler {address!r}: expected tcp://HOST:PORT or "
            "tls://HOST:PORT (a Dask scheduler)")
    return address


def progress_bar(total, *, initial=0, description="runs"):
    """A progress bar on stderr (tqdm), `initial` of `total` already done."""
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=description, unit="run",
                file=sys.stderr, dynamic_ncols=True, smoothing=0.1)


class Engine:
    """A Dask client on an embedded LocalCluster or an existing scheduler."""

    def __init__(self, *, workers=None, scheduler=None):
        if scheduler is not None and workers is not None:
            raise _bad_input("--workers applies to the embedded cluster only "
                                "(the scheduler's cluster has its own workers)")
        if workers is not None and workers < 1:
            raise _bad_input(f"--workers {workers}: must be >= 1")
        self.scheduler = None if scheduler is None else check_scheduler_address(
            scheduler)
        self.workers = workers
        self.cluster = None
        self.client = None

    @property
    def started(self):
        return self.client is not None

    def start(self):
        """Starts the LocalCluster or connects to the scheduler (once)."""
        from dask.distributed import Client, LocalCluster

        if self.started:
            return self

        if self.scheduler is None:
            n = self.workers or default_workers()
            self.cluster = LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True,
                host=LOOPBACK, dashboard_address=f"{LOOPBACK}:0",
                worker_dashboard_address=f"{LOOPBACK}:0",
                silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(self.scheduler, timeout=CONNECT_TIMEOUT_S)
            except (OSError, TimeoutError) as e:
                raise _bad_input(f"--scheduler {self.scheduler}: cannot "
                                    f"connect ({type(e).__name__}: {e})") from e
        return self

    def close(self):
        if self.client is not None:
            self.client.close()
            self.client = None
        if self.cluster is not None:
            self.cluster.close()
            self.cluster = None

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.close()

    @property
    def description(self):
        """"LocalCluster, N worker(s)" or "scheduler ADDRESS, N worker(s)"
        ("..., not started" before start)."""
        where = "LocalCluster" if self.scheduler is None else \
            f"scheduler {self.scheduler}"
        if not self.started:
            return f"{where}, not started"
        n = len(self.client.scheduler_info().get("workers", {}))
        return f"{where}, {n} worker(s)"

    def map(self, function, arguments, *, key_prefix="task"):
        """Submits function(*args) for each tuple of `arguments`; yields
        (index, value, error) as they finish (error: the exception, or None).
        Starts the engine if needed (not for an empty `arguments`). Closing
        the generator early cancels the tasks not yet finished."""
        from dask.distributed import as_completed

        arguments = list(arguments)
        if not arguments:
            return
        self.start()

        futures = {self.client.submit(function, *args, pure=False,
                                      key=f"{key_prefix}-{i}-{os.urandom(4).hex()}"):
                   i for i, args in enumerate(arguments)}
        try:
            for future in as_completed(futures):
                index = futures[future]
                try:
                    value, error = future.result(), None
                except Exception as e:  # noqa: BLE001 (a task's failure is a row)
                    value, error = None, e
                future.release()
                yield index, value, error
        finally:
            pending = [f for f in futures if not f.done()]
            if pending:
                self.client.cancel(pending)
