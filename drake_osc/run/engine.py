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

Stopping. While `map` waits it watches this process' stop request
(runner.stop_requested: a SIGINT/SIGTERM of the command line). Once it sees
one it sets the engine's stop event (a dask.distributed.Event, so it reaches
the workers of an existing cluster too), and every task watches that event:
a task that has not started yet does not start (its error is TaskNotStarted)
and a running simulation stops at its next chunk as if it had received the
signal itself (status "interrupted", its log and metrics up to there). `map`
goes on yielding until every task has answered, so the caller writes what
finished and what was interrupted, and nothing is lost.

A terminal's Ctrl-C sends SIGINT to the command's whole process group, the
embedded cluster's worker processes included: they ignore it
(drake_osc.run.worker_sigint), so that the stop reaches their runs through
the stop event as above instead of a KeyboardInterrupt that would kill a
worker in the middle of a run.
"""

import logging
import os
import sys
import time
import uuid
from urllib.parse import urlsplit

SCHEDULER_SCHEMES = ("tcp", "tls")
LOOPBACK = "127.0.0.1"
CONNECT_TIMEOUT_S = 10
# How often map looks at the stop request while it waits, and a task at the
# stop event while it runs [s of wall time].
STOP_POLL_S = 0.25
STOPPED_BY_ENGINE = "stopped by the engine's stop request"


class TaskNotStarted(Exception):
    """A task that the engine's stop reached before it started: nothing of
    it ran."""


class _EventPoll:
    """A runner.stop_source: STOPPED_BY_ENGINE once the event is set, asked
    of the scheduler at most every STOP_POLL_S."""

    def __init__(self, event):
        self._event, self._next = event, 0.0

    def __call__(self):
        now = time.monotonic()
        if now < self._next:
            return None
        self._next = now + STOP_POLL_S
        return STOPPED_BY_ENGINE if self._event.is_set() else None


# What stoppable_task returns for a task it did not start.
NOT_STARTED = "drake-osc: task not started (stop requested)"


def stoppable_task(function, stop_event, *args):
    """function(*args) on a worker, under the engine's stop event (module
    doc): NOT_STARTED if it is already set, else run with the event as a
    runner.stop_source."""
    from dask.distributed import Event

    from drake_osc.run import runner

    event = Event(stop_event)
    if event.is_set():  # a value, not an exception: workers log those
        return NOT_STARTED
    with runner.stop_source(_EventPoll(event)):
        return function(*args)


def _bad_input(message):
    """The command line's bad-input error (exit 2), imported when needed:
    drake_osc.run.scenario imports Drake."""
    from drake_osc.run.scenario import ScenarioError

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
        self.stop_event = f"drake-osc-stop-{uuid.uuid4().hex}"
        self.stopping = False

    @property
    def started(self):
        return self.client is not None

    def start(self):
        """Starts the LocalCluster or connects to the scheduler (once)."""
        from dask.distributed import Client, LocalCluster

        from drake_osc.run.worker_sigint import IgnoreSigint, sigint_ignored

        if self.started:
            return self

        if self.scheduler is None:
            n = self.workers or default_workers()
            with sigint_ignored():
                self.cluster = LocalCluster(
                    n_workers=n, threads_per_worker=1, processes=True,
                    host=LOOPBACK, dashboard_address=f"{LOOPBACK}:0",
                    worker_dashboard_address=f"{LOOPBACK}:0",
                    silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
            self.client.register_plugin(IgnoreSigint())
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

    def request_stop(self):
        """Sets the stop event (module doc): tasks not started do not start,
        running simulations stop at their next chunk."""
        from dask.distributed import Event

        if self.started and not self.stopping:
            Event(self.stop_event, client=self.client).set()
        self.stopping = True

    def map(self, function, arguments, *, key_prefix="task"):
        """Submits function(*args) for each tuple of `arguments`; yields
        (index, value, error) as they finish (error: the exception, or None;
        TaskNotStarted for a task the stop reached first). Starts the engine
        if needed (not for an empty `arguments`). A stop request of this
        process (runner.stop_requested) sets the stop event (module doc);
        closing the generator early cancels the tasks not yet finished."""
        from dask.distributed import wait

        from drake_osc.run import runner

        arguments = list(arguments)
        if not arguments:
            return
        self.start()

        futures = {self.client.submit(stoppable_task, function,
                                      self.stop_event, *args, pure=False,
                                      key=f"{key_prefix}-{i}-{os.urandom(4).hex()}"):
                   i for i, args in enumerate(arguments)}
        pending = set(futures)
        try:
            while pending:
                if not self.stopping and runner.stop_requested() is not None:
                    self.request_stop()
                try:
                    done, pending = wait(pending, timeout=STOP_POLL_S,
                                         return_when="FIRST_COMPLETED")
                except TimeoutError:
                    continue
                for future in sorted(done, key=futures.get):
                    try:
                        value, error = future.result(), None
                    except Exception as e:  # noqa: BLE001 (a task's failure is a row)
                        value, error = None, e
                    future.release()
                    if isinstance(value, str) and value == NOT_STARTED:
                        value, error = None, TaskNotStarted(STOPPED_BY_ENGINE)
                    yield futures[future], value, error
        finally:
            unfinished = [f for f in futures if not f.done()]
            if unfinished:
                self.client.cancel(unfinished)
