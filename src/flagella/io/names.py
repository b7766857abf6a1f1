"""How a recording is named in progress lines and titles."""

from __future__ import annotations

import os

__all__ = ["display_name"]


def display_name(name: str | os.PathLike) -> str:
    """The recording's name for progress lines: the path relative to the working folder
    when it is inside it (so ``a/cell.tif`` and ``b/cell.tif`` differ), else as given."""
    text = str(name)
    if text.startswith("<"):
        return text
    try:
        rel = os.path.relpath(text)
    except ValueError:  # another drive (Windows)
        return text
    return rel if not rel.startswith("..") else text
