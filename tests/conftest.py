"""Shared fixtures: where the real data lives, and a small synthetic recording.

Session-scoped fixtures are built once per run and shared: tests must not change them (the
recordings are frozen dataclasses; files are read only).
"""

from __future__ import annotations

import os
from pathlib import Path

# Reading a Photron file (pyMRAW's parallel numba kernels) under numba's default threading
# layer starts GNU OpenMP, after which the process may not fork: flagella then spawns its
# tracking workers and draws its figures in place (tests/io/test_photron_openmp.py checks
# that path in a fresh interpreter). Elsewhere the workqueue layer keeps the suite's
# processes forkable whatever ran before in them; set before numba is imported.
os.environ.setdefault("NUMBA_THREADING_LAYER", "workqueue")

import pytest

from _data import data_dir


@pytest.fixture(scope="session")
def shared_data() -> Path:
    d = data_dir()
    if not d.is_dir():
        pytest.skip(f"real data not found at {d} (set FLAGELLA_DATA or place shared/ beside "
                    "the clone)")
    return d


@pytest.fixture(scope="session")
def small_synthetic():
    """The default prescribed beat (``SyntheticBeat()``: known C0, C1, C2, φ, ω0, Ω), 1.2 s
    at 500 fps with 0.01 µm tracking noise: the smallest recording the analysis accepts."""
    from flagella.synthetic import SyntheticBeat, synthetic_recording

    return synthetic_recording(SyntheticBeat(), duration_s=1.2, noise_um=0.01)


@pytest.fixture(scope="session")
def small_cell_csv(small_synthetic, tmp_path_factory) -> Path:
    """:func:`small_synthetic` written as a midline CSV (with the head positions), read only."""
    from flagella.io.midlines import write_midline_csv

    d = tmp_path_factory.mktemp("small_cell")
    return write_midline_csv(d / "cell.csv", small_synthetic.recording.midlines_um, fps=500,
                             head_um=small_synthetic.head_um)
