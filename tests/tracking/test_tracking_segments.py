"""The recording split into segments for the worker processes: the segments cover every
frame once, in order, the last ones short; and the QC frames read back afterwards are the
frames the workers saw."""

import numpy as np
import pytest

from flagella.tracking import TrackingParams, track_video
from flagella.tracking.tracker import segment_bounds


@pytest.mark.parametrize(("n", "workers", "min_frames"),
                         [(2000, 2, 64), (20000, 2, 64), (130, 2, 64), (64, 2, 64),
                          (1000, 3, 32), (250, 4, 16), (1, 2, 64)])
def test_segments_cover_every_frame_once_and_end_short(n, workers, min_frames):
    b = segment_bounds(n, workers, min_frames=min_frames)
    assert b[0][0] == 0 and b[-1][1] == n
    assert all(b0 < b1 for b0, b1 in b)
    assert all(x[1] == y[0] for x, y in zip(b, b[1:], strict=False))  # contiguous
    sizes = [y - x for x, y in b]
    assert all(s >= min(min_frames, n) for s in sizes)
    assert all(s1 >= s2 - min_frames for s1, s2 in zip(sizes, sizes[1:], strict=False))
    assert sizes[-1] < 2 * min_frames or len(sizes) == 1
    if n >= 16 * min_frames:  # guided: the first the longest, the last a small share of it
        assert sizes[0] == max(sizes) and sizes[-1] <= sizes[0] / 2


def test_two_workers_give_one_process_midlines_and_qc_frames(default_movie):
    one = track_video(default_movie.path, progress=False,
                      params=TrackingParams(n_workers=1, chunk_frames=16))
    two = track_video(default_movie.path, progress=False,
                      params=TrackingParams(n_workers=2, chunk_frames=16))
    np.testing.assert_array_equal(two.recording.midlines_um, one.recording.midlines_um)
    assert list(two.quality["reason"]) == list(one.quality["reason"])
    assert sorted(two.snapshots) == sorted(one.snapshots)
    for t, fr in one.snapshots.items():
        np.testing.assert_array_equal(two.snapshots[t], fr)
        np.testing.assert_array_equal(fr, default_movie.frames[t])


def test_modules_asked_for_are_imported_while_the_workers_track(default_movie):
    """``preload_while_tracking``: imported in this process during the workers' tracking
    (``flagella analyze VIDEO`` loads its analysis so), once; not with one process."""
    import subprocess
    import sys

    code = ("import sys\n"
            "from flagella.tracking import TrackingParams, preload_while_tracking, "
            "track_video\n"
            "for workers in (1, 2, 2):\n"
            "    preload_while_tracking('wave')\n"
            "    if workers == 2 and 'wave' in sys.modules: del sys.modules['wave']\n"
            f"    track_video({str(default_movie.path)!r}, progress=False,\n"
            "                params=TrackingParams(n_workers=workers, chunk_frames=16))\n"
            "    print(workers, 'wave' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split("\n")
    assert out[:3] == ["1 False", "2 True", "2 True"], out
