"""One run at a time in an output folder: a lock on the folder itself.

Two runs writing into one folder at once would each believe its results are there, while
files of one replace files of the other (``summary.json`` of one run beside the figures of
the other, or one run's files removed as "an earlier run's"). The second run is refused
instead, before any work, with a message naming the run that holds the folder.

The lock is the operating system's advisory lock (``flock``) on the open folder: it is
released when the holding process ends, however it ends (a crash, ``kill -9``, a machine
that loses power), and it puts no file into the folder, so that nothing is ever left behind
and no stale lock can block a later run. Who holds it is read from ``/proc/locks`` where the
system has one (Linux). A folder created only to be locked is removed when the run wrote
nothing into it (a refusal leaves nothing behind). Where folders cannot be locked (Windows,
some network file systems) the run goes on unlocked, as before.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from flagella.errors import ParameterError

__all__ = ["output_lock"]


def _open_dir(folder: Path) -> int | None:
    """A read-only descriptor of ``folder`` (None where folders cannot be opened)."""
    try:
        return os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:  # pragma: no cover - Windows, or not a folder
        return None


def _try_lock(fd: int) -> bool | None:
    """Take the exclusive lock without waiting: True, False when another process holds it,
    None when this file system has no locks."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except BlockingIOError:
        return False
    except OSError:  # pragma: no cover - e.g. ENOLCK on a network mount
        return None


def _holder(folder: Path) -> str:
    """The process holding the folder's lock, as ``/proc/locks`` and ``/proc/PID`` tell."""
    try:
        ino = os.stat(folder).st_ino
        lines = Path("/proc/locks").read_text().splitlines()
    except OSError:
        return "another flagella run"
    for line in lines:
        parts = line.split()
        if "FLOCK" not in parts or len(parts) < 6:
            continue
        i = parts.index("FLOCK")
        try:
            pid, where = int(parts[i + 3]), parts[i + 4]
        except (IndexError, ValueError):
            continue
        if where.rsplit(":", 1)[-1] == str(ino) and pid != os.getpid():
            return f"`{_command_of(pid)}` (process {pid})"
    return "another flagella run"


def _command_of(pid: int) -> str:
    """``flagella ARGS`` of a running process (its command line, from the ``flagella``
    argument on)."""
    try:
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    except OSError:
        return "flagella"
    args = [a.decode(errors="replace") for a in argv if a]
    for k, a in enumerate(args):
        if Path(a).name == "flagella" or (a == "-m" and k + 1 < len(args)
                                         and args[k + 1] == "flagella"):
            rest = args[k + (2 if a == "-m" else 1):]
            return " ".join(["flagella", *rest])
    return " ".join(args) or "flagella"


def _created_dirs(folder: Path) -> list[Path]:
    """The folders ``folder.mkdir(parents=True)`` would create, deepest first."""
    out = []
    p = folder.absolute()
    while not p.exists():
        out.append(p)
        p = p.parent
    return out


def _remove_empty(created: list[Path]) -> None:
    """Remove the folders this run created that it left empty (deepest first)."""
    for d in created:
        with contextlib.suppress(OSError):
            d.rmdir()


@contextlib.contextmanager
def output_lock(folder: str | os.PathLike | None) -> Iterator[None]:
    """Hold the output folder's lock while the block runs.

    Parameters
    ----------
    folder : path-like or None
        The output folder (created when missing). None, or a path that is not a folder (a
        file: the command refuses it itself), holds no lock.

    Raises
    ------
    ParameterError
        Another process holds the folder's lock.
    """
    if folder is None or not str(folder).strip():
        yield
        return
    folder = Path(folder)
    created = _created_dirs(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:  # not a folder, or not writable: the command's own check says so
        yield
        return
    fd = _open_dir(folder)
    got = None if fd is None else _try_lock(fd)
    if got is False:
        os.close(fd)
        _remove_empty(created)
        raise ParameterError(
            f"--out {folder}: {_holder(folder)} is writing into this folder; two runs into "
            "one folder would mix or lose each other's results. Wait for it to finish, or "
            "give another --out")
    try:
        yield
    finally:
        if fd is not None:
            os.close(fd)  # releases the lock
        _remove_empty(created)

