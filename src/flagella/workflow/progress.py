"""Progress messages: one line per stage, and bars only where someone watches a terminal."""

from __future__ import annotations

import sys
from collections.abc import Callable

__all__ = ["printer", "bars_wanted", "silent", "write_line"]


def silent(msg: str) -> None:
    """A progress callable that says nothing."""


def printer(prefix: str, *, quiet: bool = False) -> Callable[[str], None]:
    """A callable printing ``prefix: step`` lines to stderr (nothing when ``quiet``)."""

    def say(msg: str) -> None:
        if not quiet:
            write_line(f"{prefix}: {msg}")

    return say


def write_line(text: str) -> None:
    """``text`` and its newline written to stderr in one write (``print`` writes them in two:
    a batch's worker process stopped between them, as by Ctrl-C, left half a line that the
    next process's line then continued)."""
    sys.stderr.write(f"{text}\n")
    sys.stderr.flush()


def bars_wanted(*, quiet: bool = False, stream=None) -> bool:
    """True when progress bars (tqdm) should be drawn: not quiet and ``stream`` (stderr by
    default) is a terminal. In a log file a bar is thousands of carriage returns; callers print
    one line per stage instead."""
    if quiet:
        return False
    stream = sys.stderr if stream is None else stream
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # closed or not a file
        return False
