"""End to end: rendered video → tracking → waveform analysis recovers the prescribed beat."""

from __future__ import annotations

import pytest
from tracking_truth import FPS, PIXEL_UM, make_movie

from flagella.synthetic import SyntheticBeat
from flagella.tracking import track_frames

analysis = pytest.importorskip("flagella.analysis.pipeline")


@pytest.mark.slow
def test_analysis_of_tracked_video_recovers_beat_c2_and_rotation():
    beat = SyntheticBeat()  # f0 = 20 Hz, C2 = 0.03 1/µm, Ω = 0.3 Hz
    movie = make_movie(4.0, seed=8, beat=beat)  # 2000 frames, 1.2 revolutions
    res = track_frames(movie.frames, pixel_size_um=PIXEL_UM, fps=FPS)
    assert res.n_tracked >= 0.99 * res.recording.n_frames
    s = analysis.analyze(res.recording).summary
    assert s["fundamental_hz"] == pytest.approx(beat.beat_hz, rel=0.05)
    assert s["second_harmonic"]["amplitude_per_um"] == pytest.approx(beat.c2_per_um, rel=0.05)
    assert s["rotation_hz"]["mean"] == pytest.approx(beat.rotation_hz, rel=0.05)
