"""The embedded cluster's worker processes ignore SIGINT.

A terminal's Ctrl-C sends SIGINT to the foreground process group: the
command and the LocalCluster's worker processes (drake_osc.run.engine)
alike. A worker that took it would die in the middle of a run (its asyncio
loop raises KeyboardInterrupt), its run lost and marked "error", and the
command would wait on it. Ignoring it there leaves the stop to the command,
which passes it on to every run by the engine's stop event. Two parts:

    sigint_ignored()   the block where the LocalCluster spawns its workers:
                       a process started with SIGINT ignored keeps it so
                       (Python installs no KeyboardInterrupt handler then,
                       asyncio none of its own)
    IgnoreSigint       a worker plugin, for a worker the nanny restarts
                       later, which the block no longer covers

This module imports Dask: the engine imports it when it starts a cluster.
"""

import contextlib
import signal
import threading

from dask.distributed import WorkerPlugin


class IgnoreSigint(WorkerPlugin):
    """The worker process ignores SIGINT. setup runs on the worker's event
    loop, in the process' main thread, where signal handlers are set
    (elsewhere it leaves the handler)."""

    name = "drake-osc-ignore-sigint"

    def setup(self, worker):
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def sigint_ignored():
    """SIGINT ignored in this process inside the block; the handler before
    it is back after (a SIGINT inside the block is lost). Outside the main
    thread: nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
