"""Write outputs so that nothing half-written is ever left behind.

Every file is written to a temporary name in the same folder and renamed into place
(``os.replace`` is atomic on POSIX) only when it is complete. The finished file gets the
permissions an ordinary ``open()`` would give it (``0666`` less the umask: ``0644`` under
umask 022), not the ``0600`` of a temporary file, so that outputs can be shared.

Temporary names are ``.NAME.tmp-PID-HOST-XXXX.SUFFIX`` (PID the writing process, HOST a tag of
its machine): a later run can tell the leftovers of a killed process (see
:func:`flagella.io.outputs.sweep_stale`).
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

__all__ = ["atomic_path", "current_umask", "share_mode", "write_json", "write_text"]

#: Marker in temporary file names (followed by the writer's process id and host tag).
TMP_TAG = ".tmp-"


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
