"""Whether this process may fork: the workers of the tracker and the process that draws
its figures start by ``fork`` where it is safe, by ``spawn`` (workers) or not at all (the
figures, drawn in place) where it is not."""

from __future__ import annotations

import multiprocessing as mp

__all__ = ["fork_is_safe"]


def fork_is_safe() -> bool:
    """Whether this process may fork: there is a ``fork`` start method and GNU OpenMP does
    not run in it (a camera reader's compiled code may start it, Photron's pyMRAW does;
    libgomp then kills the forked child)."""
    if "fork" not in mp.get_all_start_methods():
        return False
    try:
        with open("/proc/self/maps") as f:
            return "libgomp" not in f.read()
    except OSError:  # pragma: no cover - not Linux
        return True
