"""The Dask cluster a sweep runs on: a local one started and closed here (its settings, its workers deaf to
the terminal's Ctrl-C, its shutdown quiet), or a client of an existing scheduler."""

from __future__ import annotations

import contextlib
import logging
import signal
import threading

#: The local cluster's settings: a point whose worker dies is retried once (the scheduler counts the deaths
#: of the workers running it); no statistical profiler in the workers (its stack sampling, every 10 ms, took
#: the GIL from the solve: a point's optimization ran 1.6 x slower in a worker than in a plain process); and
#: glibc's malloc left to tune itself: Dask's nannies set ``MALLOC_TRIM_THRESHOLD_=65536`` in the workers, which
#: fixes the mmap threshold at 128 KiB, so that every array of a solve's derivatives above it (most of them) is
#: mapped and unmapped on every evaluation: push-250's solve took 3.2-3.35 s in a worker against 2.4-2.6 s
#: without it (2.24 s in a plain process).
LOCAL_CLUSTER_CONFIG = {"distributed.scheduler.allowed-failures": 1, "distributed.worker.profile.enabled": False,
                        "distributed.worker.memory.monitor-interval": "1s",
                        "distributed.admin.system-monitor.interval": "2s", "distributed.admin.tick.interval": "200ms",
                        "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}


@contextlib.contextmanager
def dask_client(scheduler, scheduler_file, workers):
    """A Dask client on an existing scheduler, or on a LocalCluster started here; both closed on exit.

    The local cluster has ``workers`` single-threaded worker processes [Dask's
    count of the cores this process may use, ``dask.system.CPU_COUNT``].
    """
    import dask
    from distributed import Client, LocalCluster

    cluster = None
    if not (scheduler or scheduler_file):
        # the worker processes start with SIGINT ignored (and keep it so: Python and asyncio install no handler of
        # their own then), so that a Ctrl-C at the terminal reaches this process alone, which closes them
        previous = _ignore_sigint()
        try:
            with dask.config.set(LOCAL_CLUSTER_CONFIG):
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=logging.ERROR)
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
    client = Client(cluster) if cluster is not None else Client(address=scheduler, scheduler_file=scheduler_file,
                                                                 timeout="30s")
    try:
        yield client
    finally:
        level = mute_shutdown(client) if cluster is not None else None
        for closable in (client, cluster):
            if closable is not None:
                with contextlib.suppress(Exception):
                    closable.close()
        if level is not None:
            logging.getLogger("distributed").setLevel(level)    # this process's Dask logs as they were


#: How long closing the local cluster waits for its processes to mute Dask's logs [s].
MUTE_TIMEOUT_S = 5.0


def _mute_distributed_logs() -> None:
    """Dask's loggers to CRITICAL in this process (run in each worker and nanny before the cluster closes)."""
    logging.getLogger("distributed").setLevel(logging.CRITICAL)


def mute_shutdown(client) -> int:
    """Mute Dask's own logs in the local cluster's workers and nannies (these live in this process) before it
    closes: its shutdown (at the end, or after a Ctrl-C with a point mid-solve) once raced a worker's heartbeat,
    which printed "Failed to communicate with scheduler" with a traceback on the command's stderr, after the
    sweep's outcome was recorded.  Waits at most ``MUTE_TIMEOUT_S``; returns this process's previous level."""
    def mute() -> None:
        for nanny in (False, True):
            with contextlib.suppress(Exception):
                client.run(_mute_distributed_logs, nanny=nanny, on_error="ignore")

    level = logging.getLogger("distributed").level     # first: a local cluster's nannies live in this process
    worker = threading.Thread(target=mute, daemon=True)
    worker.start()
    worker.join(MUTE_TIMEOUT_S)
    _mute_distributed_logs()
    return level


def _ignore_sigint():
    """Ignore SIGINT (in the main thread only); the previous handler, or None."""
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGINT, signal.SIG_IGN)
