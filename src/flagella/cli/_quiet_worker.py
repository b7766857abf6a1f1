"""Dask worker preload of the local clusters the commands start: Ctrl-C silences the worker.

Ctrl-C in a terminal sends SIGINT to every process of the foreground group, the local
cluster's worker processes included; each then printed a traceback of its own (about 100
lines for two workers) while the command was already stopping. The command's own process
handles Ctrl-C (it closes the cluster and says ``interrupted``, exit code 130); its workers
are stopped by that close, and SIGINT only silences them (the "task cancelled" lines of
that close, a client of their own garbage-collected as they are torn down). Loaded by
name through ``distributed.worker.preload`` (:func:`flagella.cli._interrupt.
quiet_interrupts`); a cluster started outside the tool is not touched.
"""

from __future__ import annotations

import logging
import signal
import threading

#: Loggers of the worker silenced after Ctrl-C.
_LOGGERS = ("distributed", "tornado", "asyncio")


def _silence(signum, frame) -> None:
    """After Ctrl-C the worker's output is noise (the command reports the interruption, and
    closes the cluster): its logs, and anything it would still write to stderr as it is torn
    down in the middle of a task (a client of its own garbage-collected, say)."""
    import os
    import sys

    for name in _LOGGERS:
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)
    try:
        sys.stderr.flush()
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 2)
        os.close(devnull)
    except (OSError, ValueError):  # pragma: no cover - no stderr to silence
        pass


def _ignore_sigint() -> None:
    """Install the silencing handler, then unblock SIGINT (the local cluster's workers are
    spawned with it blocked, :func:`flagella.distributed.dask_client`, so that a Ctrl-C
    during their start waits for this handler)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, _silence)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


_ignore_sigint()


def dask_setup(worker) -> None:  # noqa: ARG001 - the preload protocol of distributed
    """Called by the worker once it starts (the SIGINT handler is set on import)."""
    _ignore_sigint()
