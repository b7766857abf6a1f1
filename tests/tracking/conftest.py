"""Shared fixtures of the tracking tests (helpers in ``tracking_truth``)."""

from __future__ import annotations

import pytest
from tracking_truth import FPS, PIXEL_UM, make_movie, tracking_metrics

from flagella.synthetic.microscope import write_tiff


@pytest.fixture(scope="session")
def default_movie(tmp_path_factory):
    """0.5 s (250 frames) at the paper's set-up, written as an ImageJ TIFF."""
    movie = make_movie(0.5, seed=3)
    path = tmp_path_factory.mktemp("movie") / "cell.tif"
    write_tiff(path, movie.frames, pixel_size_um=PIXEL_UM, fps=FPS)
    movie.path = path
    return movie


@pytest.fixture(scope="session")
def default_tracked(default_movie):
    """The default movie tracked from its TIFF file (pixel size and fps from metadata)."""
    from flagella.tracking import track_video

    result = track_video(default_movie.path, progress=False)
    return result, tracking_metrics(result, default_movie)
