"""Small helpers shared by the sub-commands."""

from __future__ import annotations

import sys

from flagella.errors import ParameterError

__all__ = ["parse_xy", "progress_printer"]


def parse_xy(text: str | None, *, flag: str) -> tuple[float, float] | None:
    """Parse ``"X,Y"`` (µm) or return None."""
    if text is None:
        return None
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise ParameterError(f"{flag} expects two numbers 'X,Y' in µm, got {text!r}") from None
    return x, y


def progress_printer(prefix: str, *, quiet: bool = False):
    """A callable printing ``prefix: step`` lines to stderr (nothing when quiet)."""

    def say(msg: str) -> None:
        if not quiet:
            print(f"{prefix}: {msg}", file=sys.stderr, flush=True)

    return say
