"""Write outputs so that nothing half-written is ever left behind.

Every file is written to a temporary name in the same folder and renamed into place
(``os.replace`` is atomic on POSIX) only when it is complete. The finished file gets the
permissions an ordinary ``open()`` would give it (``0666`` less the umask: ``0644`` under
umask 022), not the ``0600`` of a temporary file, so that outputs can be shared.

Temporary names are ``.NAME.tmp-PID-HOST-XXXX.SUFFIX`` (PID the writing process, HOST a tag of
its machine): a later run can tell the leftovers of a killed process (see
:func:`sweep_stale`).
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

__all__ = ["atomic_path", "current_umask", "share_mode", "sweep_stale", "write_bytes",
           "write_json", "write_text"]

#: Marker in temporary file names (followed by the writer's process id and host tag).
TMP_TAG = ".tmp-"
#: Marker in staging folder names (followed by the writer's process id).
STAGE_TAG = ".staging-"
#: Leftovers without a process id (older versions) older than this are stale, s.
LEGACY_STALE_S = 600.0
#: Leftovers of another machine's process (a shared folder) older than this are stale, s.
FOREIGN_STALE_S = 7 * 24 * 3600.0


def owner_tag() -> str:
    """``PID-HOST`` of this process (HOST: 8 hex digits of the host name), for leftovers."""
    import hashlib
    import socket

    host = hashlib.sha1(socket.gethostname().encode()).hexdigest()[:8]
    return f"{os.getpid()}-{host}"



def current_umask() -> int:
    """The process umask (read without changing it where /proc allows)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    old = os.umask(0o022)  # pragma: no cover - non-Linux fallback
    os.umask(old)  # pragma: no cover
    return old  # pragma: no cover


def share_mode(path: str | os.PathLike) -> None:
    """Give ``path`` the mode a plain ``open()`` would: 0666 (0777 for folders) less the umask."""
    base = 0o777 if os.path.isdir(path) else 0o666
    os.chmod(path, base & ~current_umask())


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    On an exception the temporary file is removed and ``path`` is untouched.
    The temporary name keeps the final suffix so that writers that look at it
    (matplotlib, xarray) choose the right format.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd, tmp = tempfile.mkstemp(
            prefix=f".{path.name}{TMP_TAG}{owner_tag()}-",
            suffix=suffix if suffix is not None else path.suffix, dir=path.parent,
        )
    except OSError as exc:  # name the file the user asked for, not the temporary one
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        if tmp_path.exists():
            share_mode(tmp_path)
        os.replace(tmp_path, path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically and return the path."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically and return the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def _default(o: Any) -> Any:
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _clean(o: Any) -> Any:
    """Replace NaN/inf floats by None so that the JSON is standard."""
    import math

    import numpy as np

    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_clean(v) for v in o]
    if isinstance(o, np.ndarray):
        return _clean(o.tolist())
    if isinstance(o, np.generic):
        o = o.item()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write ``obj`` as indented, standard JSON (NaN becomes null) atomically."""
    text = json.dumps(_clean(obj), indent=2, default=_default, allow_nan=False)
    return write_text(path, text + "\n")


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - another user's process
        return True
    return True


def _stale(entry: Path, tag: str) -> bool:
    """True when ``entry`` (a staging folder or temporary file) belongs to no live process."""
    rest = entry.name.split(tag, 1)[1].split("-")
    here = owner_tag().split("-")[1]
    if len(rest) >= 3 and rest[0].isdigit() and rest[1] == here:
        return not _pid_alive(int(rest[0]))
    max_age = FOREIGN_STALE_S if len(rest) >= 3 and rest[0].isdigit() else LEGACY_STALE_S
    try:
        return time.time() - entry.lstat().st_mtime > max_age
    except OSError:  # pragma: no cover - vanished meanwhile
        return False


def sweep_stale(folder: str | os.PathLike, *, recursive: bool = False) -> list[Path]:
    """Remove the leftovers of killed runs in ``folder``.

    Leftovers are hidden staging folders ``.NAME.staging-PID-HOST-*`` and temporary files
    ``.NAME.tmp-PID-HOST-*`` of this machine whose process PID no longer runs; those of
    another machine (a shared folder) older than ``FOREIGN_STALE_S``, and pre-PID ones older
    than ``LEGACY_STALE_S``. Nothing else is touched.

    Returns
    -------
    list of Path
        What was removed.
    """
    folder = Path(folder)
    if not folder.is_dir():
        return []
    removed = []
    entries = folder.rglob(".*") if recursive else folder.glob(".*")
    for e in list(entries):
        try:
            if STAGE_TAG in e.name and e.is_dir() and _stale(e, STAGE_TAG):
                shutil.rmtree(e, ignore_errors=True)
                removed.append(e)
            elif TMP_TAG in e.name and e.is_file() and _stale(e, TMP_TAG):
                e.unlink(missing_ok=True)
                removed.append(e)
        except OSError:  # pragma: no cover - raced with another cleaner
            continue
    return removed
