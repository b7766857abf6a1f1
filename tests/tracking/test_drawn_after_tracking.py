"""``draw_after_tracking`` (what ``flagella analyze VIDEO`` asks for): the contact sheet
and the overlay GIF are drawn into memory by a process forked when the tracking ends,
while the caller analyses; ``write_tracking_outputs`` writes them. The files must be the
ones drawn the usual way, byte for byte, and no drawing process may outlive its work."""

from __future__ import annotations

import multiprocessing as mp

import pytest
from tests._fresh import rerun_where_fork_is_unsafe

from flagella.tracking import draw_after_tracking, track_video, write_tracking_outputs
from flagella.tracking import tracker as tracker_module


def _bytes(paths):
    return {k: paths[k].read_bytes() for k in ("contact_sheet", "overlay", "midlines",
                                                "quality")}


def test_drawn_meanwhile_are_the_usual_files(default_movie, default_tracked, tmp_path,
                                             request):
    if "fork" not in mp.get_all_start_methods():
        pytest.skip("the drawing process needs the fork start method")
    if rerun_where_fork_is_unsafe(request):
        return
    usual, _ = default_tracked
    draw_after_tracking()
    result = track_video(default_movie.path, progress=False)
    assert result.drawing is not None and result.drawing.proc.is_alive()
    proc = result.drawing
    drawn = write_tracking_outputs(result, tmp_path / "drawn")
    assert result.drawing is None and proc.proc is None  # written, then ended
    plain = write_tracking_outputs(usual, tmp_path / "plain")
    assert _bytes(drawn) == _bytes(plain)
    assert not tracker_module._DRAW_AFTER


def test_a_failed_tracking_ends_the_drawing_process(tmp_path):
    from flagella.errors import InputError
    from flagella.tracking.figure_process import FigureProcess

    proc = FigureProcess(warm_up=False)
    draw_after_tracking(proc)
    bad = tmp_path / "not_a_video.tif"
    bad.write_bytes(b"not a tiff")
    with pytest.raises(InputError):
        track_video(bad, progress=False)
    assert proc.proc is None  # closed
    assert not tracker_module._DRAW_AFTER
