"""One way to get a Dask client: a local cluster by default, or a running scheduler.

Every parallel command (``analyze`` with several inputs, ``sweep``, ``fit``) opens its
cluster here, so the rules hold everywhere: the local cluster binds no fixed port (no
dashboard, a random scheduler port), the worker count is validated before anything starts,
and an unreachable ``--scheduler`` is a clear error after a bounded wait, not a traceback.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager

from flagella.errors import ParameterError

__all__ = ["check_scheduler", "check_workers", "dask_client"]

#: Seconds to wait for a ``--scheduler`` to answer before giving up.
CONNECT_TIMEOUT_S = 10.0


def check_workers(n_workers: int | None, *, flag: str = "--workers") -> int | None:
    """Validate a worker count (None: choose automatically).

    Raises
    ------
    ParameterError
        When ``n_workers`` is not a positive integer.
    """
    if n_workers is None:
        return None
    if isinstance(n_workers, bool) or int(n_workers) != n_workers or n_workers < 1:
        raise ParameterError(f"{flag} must be a positive integer, got {n_workers!r}")
    return int(n_workers)


def check_scheduler(address: str, *, flag: str = "--scheduler") -> str:
    """Check that ``address`` (``tcp://host:port`` or ``host:port``) is a reachable scheduler
    port: a refused connection or an unresolvable host fails at once, a silent host after
    ``CONNECT_TIMEOUT_S`` seconds.

    Raises
    ------
    ParameterError
        Malformed address, or nothing listening there.
    """
    import socket
    from urllib.parse import urlsplit

    text = str(address).strip()
    parts = urlsplit(text if "://" in text else f"tcp://{text}")
    if parts.scheme == "inproc":  # a scheduler in this process (tests, notebooks)
        return text
    if parts.scheme not in ("tcp", "tls"):
        raise ParameterError(f"{flag} {address}: only tcp:// or tls:// scheduler addresses are "
                             "supported")
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        host, port = None, None
    if not host or port is None:
        raise ParameterError(f"{flag} {address}: expected tcp://HOST:PORT")
    try:
        with socket.create_connection((host, port), timeout=CONNECT_TIMEOUT_S):
            pass
    except OSError as exc:
        raise ParameterError(
            f"{flag} {address}: no dask scheduler answered ({exc.__class__.__name__}: "
            f"{exc.strerror or exc})") from None
    return text


@contextmanager
def _sigint_blocked() -> Iterator[None]:
    """SIGINT blocked in this (main) thread while a local cluster starts: the threads it
    starts, and the worker processes they spawn, inherit the mask, so that a Ctrl-C reaches
    this process only, which closes the cluster (a worker unblocks it for a handler that
    silences it: ``flagella.cli._quiet_worker``). A Ctrl-C during the start is delivered
    right after it."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextmanager
def dask_client(
    *, scheduler: str | None = None, n_workers: int | None = None, max_workers: int | None = None
) -> Iterator[object]:
    """A ``dask.distributed.Client``, closed (with its local cluster) on exit.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:port``). Default: a ``LocalCluster`` of
        single-threaded worker processes on this machine; scheduler and its HTTP server
        (dashboard, metrics) on random ports. (``dashboard_address=None`` is not enough: the
        scheduler's HTTP server then still tries port 8787 and warns when it is taken.)
    n_workers : int, optional
        Local workers (default: the number of cores, capped at ``max_workers``).
    max_workers : int, optional
        Upper bound for the automatic worker count (e.g. the number of tasks).

    Raises
    ------
    ParameterError
        A worker count that is not a positive integer, or a scheduler that does not answer
        within ``CONNECT_TIMEOUT_S`` seconds.
    """
    from dask.distributed import Client, LocalCluster

    n = check_workers(n_workers)
    cluster = None
    if scheduler:
        check_scheduler(scheduler)
        try:
            client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise ParameterError(
                f"--scheduler {scheduler}: no dask scheduler answered within "
                f"{CONNECT_TIMEOUT_S:g} s ({exc.__class__.__name__}: {exc})") from None
    else:
        if n is None:
            n = os.cpu_count() or 1
            if max_workers is not None:
                n = max(1, min(n, int(max_workers)))
        client = None
        try:
            with _sigint_blocked():  # its threads and worker processes inherit the mask
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                       dashboard_address=":0", scheduler_port=0)
                client = Client(cluster)
        except BaseException:  # a Ctrl-C held during the start arrives as it ends
            for c in (client, cluster):
                if c is not None:
                    c.close()
            raise
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
