"""Dask worker preload of the local clusters the commands start: Ctrl-C silences the worker.

Ctrl-C in a terminal sends SIGINT to every process of the foreground group, the local
cluster's worker processes included; each then printed a traceback of its own (about 100
lines for two workers) while the command was already stopping. The command's own process
handles Ctrl-C (it closes the cluster and says ``interrupted``, exit code 130); its workers
are stopped by that close, and SIGINT only silences their logs (the "task cancelled" lines
of that close). Loaded by name through ``distributed.worker.preload``
(:func:`flagella.cli._interrupt.quiet_interrupts`); a cluster started outside the tool is
not touched.
"""

from __future__ import annotations

import logging
import signal
import threading

#: Loggers of the worker silenced after Ctrl-C.
_LOGGERS = ("distributed", "tornado", "asyncio")


def _silence(signum, frame) -> None:
    for name in _LOGGERS:
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)


def _ignore_sigint() -> None:
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, _silence)


_ignore_sigint()


def dask_setup(worker) -> None:  # noqa: ARG001 - the preload protocol of distributed
    """Called by the worker once it starts (the SIGINT handler is set on import)."""
    _ignore_sigint()
