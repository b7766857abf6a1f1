"""Ctrl-C in the commands that run a Dask cluster: one line and exit code 130.

:func:`quiet_interrupts` makes the worker processes of the local clusters ignore SIGINT (a
preload, :mod:`flagella.cli._quiet_worker`) and, on the first Ctrl-C, silences the logs of
``distributed`` while the cluster is closed (its "worker still alive, killing" lines), so
that the command ends with its own ``interrupted`` line only.
"""

from __future__ import annotations

import contextlib
import logging
import signal
import threading
from collections.abc import Iterator

__all__ = ["quiet_interrupts", "PRELOAD"]

#: The worker preload (a module name) that makes a local cluster's workers ignore SIGINT.
PRELOAD = "flagella.cli._quiet_worker"
#: Loggers of the cluster silenced after Ctrl-C.
_LOGGERS = ("distributed", "tornado", "asyncio", "bokeh")


def _on_sigint(signum, frame):
    for name in _LOGGERS:
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)
    raise KeyboardInterrupt


@contextlib.contextmanager
def quiet_interrupts() -> Iterator[None]:
    """Run the block with the worker preload configured and the quiet Ctrl-C handler."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    import dask

    key = "distributed.worker.preload"
    preload = list(dask.config.get(key, default=None) or [])
    old = signal.getsignal(signal.SIGINT)
    # set and set back by value: ``with dask.config.set(...)`` would, on exit, delete the
    # whole "distributed" section it created if distributed was first imported inside it
    dask.config.set({key: [*preload, PRELOAD]})
    if old is signal.default_int_handler:  # never replace a handler someone installed
        signal.signal(signal.SIGINT, _on_sigint)
    try:
        yield
    finally:
        if signal.getsignal(signal.SIGINT) is _on_sigint:
            signal.signal(signal.SIGINT, old)
        dask.config.set({key: preload})
