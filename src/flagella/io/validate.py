"""Checks made before any work starts: an output folder that can be written
(:func:`check_output_dir`), a size that fits memory (:func:`check_allocation`), numbers
that are finite and in range (:func:`positive_number`). The checks of what an analysis
found are :mod:`flagella.analysis.checks`.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

from flagella.errors import InputError, ParameterError
from flagella.io.atomic import sweep_stale

__all__ = [
    "COORDINATE_LIMIT_UM",
    "CURVATURE_LIMIT_PER_UM",
    "check_allocation",
    "check_output_dir",
    "memory_limit_bytes",
    "positive_number",
]

#: Largest coordinate accepted from a file, µm (1 m: anything larger is a unit or file error).
COORDINATE_LIMIT_UM = 1e6
#: Largest curvature accepted, 1/µm (a bend radius of 10 nm, far below optical resolution).
CURVATURE_LIMIT_PER_UM = 100.0


def memory_limit_bytes() -> int:
    """Largest single array a reader or command may allocate, bytes.

    Half the physical memory, at most 8 GiB; ``FLAGELLA_MAX_MEMORY_GB`` overrides it.
    """
    env = os.environ.get("FLAGELLA_MAX_MEMORY_GB")
    if env:
        try:
            return int(float(env) * 2**30)
        except ValueError:
            raise ParameterError(
                f"FLAGELLA_MAX_MEMORY_GB must be a number of GiB, got {env!r}") from None
    try:
        phys = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover
        phys = 16 * 2**30
    return int(min(8 * 2**30, phys // 2))


def _human(nbytes: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(nbytes) < 1024 or unit == "PiB":
            return f"{nbytes:.3g} {unit}"
        nbytes /= 1024
    return f"{nbytes:.3g} PiB"  # pragma: no cover


def check_allocation(nbytes: float, *, what: str, error: type = InputError) -> None:
    """Refuse (``error``, exit 2) an allocation of ``nbytes`` above :func:`memory_limit_bytes`.

    ``what`` names the file/option and the shape, e.g. ``"cell.csv: frames 0–1e9 × 40 points"``.
    """
    limit = memory_limit_bytes()
    if not math.isfinite(nbytes) or nbytes > limit:
        raise error(f"{what} would need {_human(float(nbytes))} of memory, more than the "
                    f"{_human(limit)} allowed (set FLAGELLA_MAX_MEMORY_GB to change the limit)")


def positive_number(value, *, flag: str, allow_zero: bool = False, maximum: float | None = None):
    """``value`` as a float if finite and > 0 (>= 0 with ``allow_zero``), else ParameterError."""
    if value is None:
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{flag} must be a number, got {value!r}") from None
    ok = math.isfinite(v) and (v >= 0 if allow_zero else v > 0)
    if not ok:
        need = "a finite number >= 0" if allow_zero else "a finite number > 0"
        raise ParameterError(f"{flag} must be {need}, got {value!r}")
    if maximum is not None and v > maximum:
        raise ParameterError(f"{flag} must be at most {maximum:g}, got {value!r}")
    return v


def check_output_dir(out, *, flag: str = "--out") -> Path:
    """Check, before any work, that ``out`` can become an output folder.

    Refused: an empty name, an existing file, a path under a file, a folder that cannot be
    written. Also removes leftovers of killed runs beside and inside it
    (:func:`flagella.io.atomic.sweep_stale`).

    Returns
    -------
    Path
    """
    if out is None or not str(out).strip():
        raise ParameterError(f"{flag} is empty; give an output folder")
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise ParameterError(f"{flag} {p}: is an existing file, not a folder; give a folder")
    anc = p.absolute()
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir():
        raise ParameterError(f"{flag} {p}: lies under {anc}, which is a file, not a folder")
    try:
        probe = tempfile.mkdtemp(prefix=".flagella-write-test-", dir=anc)
    except OSError as exc:
        raise ParameterError(
            f"{flag} {p}: cannot write in {anc} ({exc.strerror or exc})") from None
    os.rmdir(probe)
    if p.is_dir():
        sweep_stale(p, recursive=True)
    if p.absolute().parent.is_dir():
        sweep_stale(p.absolute().parent)
    return p


