"""Tracking accuracy against the synthetic microscope's ground truth (paper's set-up:
0.34 µm/px, 500 frames/s, SNR 10)."""

from __future__ import annotations

import numpy as np
import pytest
from tracking_truth import FPS, PIXEL_UM, make_movie, tracking_metrics

from flagella.tracking import TrackingParams, track_frames


def test_reads_pixel_size_and_fps_from_tiff(default_tracked):
    result, _ = default_tracked
    assert result.recording.fps == pytest.approx(FPS, rel=1e-9)
    assert result.recording.meta["pixel_size_um"] == pytest.approx(PIXEL_UM, rel=1e-6)


def test_at_least_99_percent_of_frames_tracked(default_tracked):
    _, m = default_tracked
    assert m.tracked_fraction >= 0.99


def test_midline_rms_error_below_0p1_um(default_tracked):
    _, m = default_tracked
    assert m.rms_um <= 0.1
    assert m.max_um <= 0.6  # no frame goes astray anywhere along the flagellum


def test_tracked_length_at_least_95_percent(default_tracked):
    _, m = default_tracked
    assert np.min(m.tracked_length) >= 0.95 * m.true_length
    # the midline starts at the neck (s = 0) in every frame, within half a micrometre
    np.testing.assert_allclose(m.start_s, 0.0, atol=0.5)


def test_curvature_rms_error_below_0p02_per_um(default_tracked):
    _, m = default_tracked
    assert m.curvature_rms <= 0.02


def test_head_and_tether_position(default_tracked):
    _, m = default_tracked
    assert np.sqrt(np.mean(m.head_err**2)) <= 0.1
    assert np.percentile(m.head_err, 99) <= 0.2
    assert m.tether_err <= 0.2


def test_output_point_spacing(default_tracked):
    result, _ = default_tracked
    mid = result.recording.midlines_um
    gaps = np.hypot(*np.diff(mid, axis=1).T).T
    n_pts = np.isfinite(mid).all(axis=2).sum(axis=1)
    last = gaps[np.arange(len(gaps)), np.maximum(n_pts - 2, 0)]  # the step onto the tip
    inner = np.where(np.arange(gaps.shape[1])[None] < (n_pts - 2)[:, None], gaps, np.nan)
    inner = inner[np.isfinite(inner)]
    assert 0.34 <= np.median(inner) <= 0.9
    h = TrackingParams().output_spacing_um
    np.testing.assert_allclose(inner, h, rtol=0.05)
    assert np.all((last >= 0.2 * h) & (last <= 1.05 * h))


def test_quality_table_columns(default_tracked):
    result, _ = default_tracked
    q = result.quality
    for col in ("frame", "tracked", "reason", "tracked_length_um", "threshold"):
        assert col in q.columns
    assert len(q) == result.recording.n_frames
    assert (q.loc[q.tracked, "reason"] == "").all()
    assert result.recording.meta["n_tracked"] == int(q.tracked.sum())


@pytest.mark.slow
@pytest.mark.parametrize("invert, bit_depth", [(True, 16), (False, 8), (False, 12)])
def test_phase_contrast_and_bit_depths(invert, bit_depth):
    movie = make_movie(0.1, seed=11, invert=invert, bit_depth=bit_depth)
    res = track_frames(movie.frames, pixel_size_um=PIXEL_UM, fps=FPS, invert=invert)
    m = tracking_metrics(res, movie)
    assert m.tracked_fraction >= 0.98
    assert m.rms_um <= 0.1
    assert np.min(m.tracked_length) >= 0.95 * m.true_length
    assert np.percentile(m.head_err, 99) <= 0.25


def test_paper_threshold_search_also_tracks():
    movie = make_movie(0.1, seed=5)
    res = track_frames(movie.frames, pixel_size_um=PIXEL_UM, fps=FPS,
                       params=TrackingParams(threshold_method="search"))
    m = tracking_metrics(res, movie)
    assert m.tracked_fraction >= 0.98
    assert m.rms_um <= 0.1
    assert np.min(m.tracked_length) >= 0.9 * m.true_length


@pytest.mark.slow
def test_video_formats_and_workers_give_the_same_midlines(default_movie, default_tracked,
                                                          tmp_path):
    import av
    from PIL import Image

    from flagella.tracking import track_video

    frames = default_movie.frames[:140]
    ref = track_frames(frames, pixel_size_um=PIXEL_UM, fps=FPS).recording
    # lossless FFV1 video (16 bit) read through PyAV
    path = tmp_path / "cell.mkv"
    with av.open(str(path), "w") as c:
        s = c.add_stream("ffv1", rate=500)
        s.height, s.width = frames.shape[1:]
        s.pix_fmt = "gray16le"
        for fr in frames:
            for pkt in s.encode(av.VideoFrame.from_ndarray(fr, format="gray16le")):
                c.mux(pkt)
        for pkt in s.encode():
            c.mux(pkt)
    vid = track_video(path, pixel_size_um=PIXEL_UM, progress=False).recording
    np.testing.assert_allclose(vid.midlines_um, ref.midlines_um, atol=1e-9, equal_nan=True)
    assert vid.fps == FPS
    # a folder of 16-bit PNG images
    d = tmp_path / "pngs"
    d.mkdir()
    for i, fr in enumerate(frames[:20]):
        Image.fromarray(fr).save(d / f"frame_{i}.png")
    folder = track_video(d, pixel_size_um=PIXEL_UM, fps=FPS, progress=False).recording
    ref20 = track_frames(frames[:20], pixel_size_um=PIXEL_UM, fps=FPS).recording
    np.testing.assert_allclose(folder.midlines_um, ref20.midlines_um, atol=1e-9,
                               equal_nan=True)
    # one process, and two (and three) worker processes over segments of the file: each
    # segment starts in the state the frames before it leave, so the answer is the same
    one = track_video(default_movie.path, progress=False,
                      params=TrackingParams(n_workers=1, chunk_frames=32)).recording
    for workers in (2, 3):
        res = track_video(default_movie.path, progress=False,
                          params=TrackingParams(n_workers=workers, chunk_frames=32))
        np.testing.assert_array_equal(res.recording.midlines_um, one.midlines_um)
        np.testing.assert_array_equal(res.recording.tether_um, one.tether_um)
        np.testing.assert_array_equal(res.quality["tracked"], default_tracked[0].quality[
            "tracked"])


@pytest.mark.slow
@pytest.mark.parametrize("case", ["debris", "flicker", "still", "fast"])
def test_robust_to_debris_flicker_and_rotation(case):
    from flagella.synthetic import SyntheticBeat

    kw = {"debris": dict(n_debris=30), "flicker": dict(flicker=0.02),
          "still": dict(beat=SyntheticBeat(rotation_hz=0.0)),
          "fast": dict(beat=SyntheticBeat(rotation_hz=2.0))}[case]
    movie = make_movie(0.3, seed=4, **kw)
    res = track_frames(movie.frames, pixel_size_um=PIXEL_UM, fps=FPS)
    m = tracking_metrics(res, movie)
    assert m.tracked_fraction >= 0.98
    assert m.rms_um <= 0.1
    assert m.curvature_rms <= 0.025
    assert np.percentile(m.head_err, 99) <= 0.2
