"""The package's version (the lowest layer: any module may read it).

The one place it is written: ``pyproject.toml`` reads it from here (setuptools' dynamic
``attr``, parsed without importing), so the installed metadata and ``__version__`` cannot
differ. A constant, not ``importlib.metadata.version``: that scans the installed
distributions, 0.08 s at every start of the command line.
"""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__"]
