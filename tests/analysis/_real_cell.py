"""The shared real cell (tracked midlines, 500 frames/s), read and analysed once per session."""

from functools import lru_cache

import pytest

from _data import data_dir

REAL_CELL = "human_tethered/Skeletonexpnt002Cell1_first_half/trajectory.xyz"


def real_cell_path():
    p = data_dir() / REAL_CELL
    if not p.is_file():
        pytest.skip(f"the shared real cell is not at {p}")
    return p


@lru_cache(maxsize=4)
def real_cell(fps: float = 500.0):
    """AnalysisResult of the shared real cell at ``fps`` (predictions added)."""
    from flagella.analysis.pipeline import analyze
    from flagella.io.midlines import read_recording

    return analyze(read_recording(real_cell_path(), fps=fps))
