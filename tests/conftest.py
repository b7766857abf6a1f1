"""Shared fixtures: where the real data lives, and a small synthetic recording."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def data_dir() -> Path:
    """../shared/data beside the repository (or $FLAGELLA_DATA)."""
    env = os.environ.get("FLAGELLA_DATA")
    return Path(env) if env else (REPO / ".." / "shared" / "data").resolve()


@pytest.fixture(scope="session")
def shared_data() -> Path:
    d = data_dir()
    if not d.is_dir():
        pytest.skip(f"real data not found at {d} (set FLAGELLA_DATA or place shared/ beside "
                    "the clone)")
    return d
