"""One run at a time in an output folder: ``OUT/.flagella.lock``.

Two runs writing into one folder at once would each believe its results are there, while
files of one replace files of the other (``summary.json`` of one run beside the figures of
the other, or one run's folder removed as "an earlier run's"). The second run is refused
instead, before any work, with a message naming the run that holds the folder.

The lock is an advisory lock of the operating system on an open file (``fcntl.flock``;
``msvcrt.locking`` on Windows): it is released when the holding process ends, however it
ends (a crash, ``kill -9``, a machine that loses power), so that a lock is never left
behind stale. The lock file itself is removed when the run ends; a folder created only to
hold it is removed too when the run wrote nothing into it (a refusal leaves nothing behind).
On a file system without locks (some network mounts) the run goes on unlocked.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import sys
import time
from collections.abc import Iterator
from pathlib import Path

from flagella.errors import ParameterError

__all__ = ["LOCK_NAME", "output_lock"]

#: Name of the lock file inside the output folder (hidden: not an output).
LOCK_NAME = ".flagella.lock"


def _try_lock(fd: int) -> bool:
    """Take the exclusive lock on ``fd`` without waiting; False when another holds it."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        import msvcrt

        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
            return True
        except OSError:
            return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except BlockingIOError:
        return False


def _holder(path: Path) -> str:
    """Who holds the lock, from what it wrote into the file."""
    try:
        info = json.loads(path.read_text(encoding="utf-8"))
        when = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(float(info["started"])))
        return (f"`{info['command']}` (process {info['pid']} on {info['host']}, started "
                f"{when})")
    except (OSError, ValueError, KeyError, TypeError):
        return "another flagella run"


def _created_dirs(folder: Path) -> list[Path]:
    """The folders ``folder.mkdir(parents=True)`` would create, deepest first."""
    out = []
    p = folder.absolute()
    while not p.exists():
        out.append(p)
        p = p.parent
    return out


def _open_locked(path: Path, folder: Path) -> int:
    """An open descriptor of ``path`` holding its lock (the file that is at ``path`` now)."""
    for _ in range(20):
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        if not _try_lock(fd):
            os.close(fd)
            raise ParameterError(
                f"--out {folder}: {_holder(path)} is writing into this folder; two runs into "
                "one folder would mix or lose each other's results. Wait for it to finish, "
                "or give another --out")
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:  # the holder removed it as we locked: lock the new one
            same = False
        if same:
            return fd
        os.close(fd)
    raise ParameterError(f"--out {folder}: could not lock the folder (its lock file keeps "
                         "changing); is another run starting there?")  # pragma: no cover


@contextlib.contextmanager
def output_lock(folder: str | os.PathLike | None, *, command: str = "flagella"
                ) -> Iterator[None]:
    """Hold the output folder's lock while the block runs.

    Parameters
    ----------
    folder : path-like or None
        The output folder (created when missing). None, or a path that is not a folder (a
        file: the command refuses it itself), holds no lock.
    command : str
        What the holder is doing, as a second run's refusal shows it.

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
    path = folder / LOCK_NAME
    try:
        fd = _open_locked(path, folder)
    except ParameterError:
        _remove_empty(created)
        raise
    except OSError:  # a file system without locks: unlocked, as before
        _remove_empty(created)
        yield
        return
    try:
        info = {"command": command, "pid": os.getpid(), "host": socket.gethostname(),
                "started": time.time()}
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps(info).encode())
        yield
    finally:
        with contextlib.suppress(OSError):
            path.unlink()
        os.close(fd)
        _remove_empty(created)


def _remove_empty(created: list[Path]) -> None:
    """Remove the folders this run created that it left empty (deepest first)."""
    for d in created:
        with contextlib.suppress(OSError):
            d.rmdir()


def command_line(argv: list[str] | None = None) -> str:
    """``flagella ARGS`` as typed (for the lock's holder)."""
    args = sys.argv[1:] if argv is None else argv
    return " ".join(["flagella", *map(str, args)])
