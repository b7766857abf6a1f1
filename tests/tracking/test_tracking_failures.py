"""Recordings that cannot (or only partly) be tracked: flags, clear errors, CLI exit code 2."""

from __future__ import annotations

import numpy as np
import pytest
import tifffile
from tracking_truth import FPS, PIXEL_UM, make_movie

from flagella.cli.main import main
from flagella.errors import InputError, TrackingError
from flagella.synthetic.microscope import write_tiff
from flagella.tracking import track_frames, track_video


@pytest.fixture(scope="module")
def short_movie():
    return make_movie(0.2, seed=21)


def test_some_saturated_frames_are_flagged_not_fatal(short_movie):
    frames = short_movie.frames.copy()
    frames[10:14] = np.iinfo(frames.dtype).max
    res = track_frames(frames, pixel_size_um=PIXEL_UM, fps=FPS)
    q = res.quality
    assert not q.tracked[10:14].any()
    assert (q.reason[10:14] == "saturated frame").all()
    assert q.tracked.sum() >= len(q) - 6
    assert np.isnan(res.recording.midlines_um[10:14]).all()
    assert np.isnan(res.recording.head_um[10:14]).all()


def test_too_many_bad_frames_is_a_tracking_error(short_movie):
    frames = short_movie.frames.copy()
    frames[20:40] = np.iinfo(frames.dtype).max  # 20 % of the frames
    with pytest.raises(TrackingError, match=r"saturated frame: 20 frames \(first: frame 20\)"):
        track_frames(frames, pixel_size_um=PIXEL_UM, fps=FPS)


def test_empty_recording(short_movie):
    frames = np.full_like(short_movie.frames[:20], 1000)
    with pytest.raises(TrackingError, match="constant"):
        track_frames(frames, pixel_size_um=PIXEL_UM, fps=FPS)


def test_no_cell_found():
    rng = np.random.default_rng(0)
    frames = (1000 + 30 * rng.standard_normal((20, 120, 150))).astype(np.uint16)
    with pytest.raises(TrackingError, match="no cell found: 20 frames"):
        track_frames(frames, pixel_size_um=PIXEL_UM, fps=FPS)


def test_two_cells():
    from flagella.synthetic import synthetic_recording
    from flagella.synthetic.microscope import default_origin_um, render_frames

    syn = synthetic_recording(duration_s=0.04, point_spacing_um=0.3)
    shape = (300, 640)
    o = default_origin_um(syn.midlines_true_um, syn.head_um, (300, 320))
    kw = dict(shape=shape, snr=np.inf, background_unevenness=0.0)
    left = render_frames(syn.midlines_true_um, syn.head_um, origin_um=o, **kw).astype(float)
    right = render_frames(syn.midlines_true_um, syn.head_um, origin_um=o - (320 * PIXEL_UM, 0),
                          **kw).astype(float)
    base = float(np.median(left[0]))
    rng = np.random.default_rng(3)
    two = left + right - base + rng.normal(0, 0.02 * 65535, left.shape)
    frames = np.clip(two, 0, 65535).astype(np.uint16)
    with pytest.raises(TrackingError, match=r"two cells.*\(first: frame 0\)"):
        track_frames(frames, pixel_size_um=PIXEL_UM, fps=FPS)


def test_flagellum_leaving_the_frame():
    movie = make_movie(0.04, seed=4, shape=(110, 300))  # 37 µm tall: the tip leaves
    with pytest.raises(TrackingError, match="flagellum leaves the frame"):
        track_frames(movie.frames, pixel_size_um=PIXEL_UM, fps=FPS)


def test_missing_pixel_size_or_fps(tmp_path, short_movie):
    p = tmp_path / "bare.tif"
    tifffile.imwrite(p, short_movie.frames[:30])  # no metadata at all
    with pytest.raises(InputError, match=r"bare\.tif.*pixel size.*--pixel-size-um"):
        track_video(p, fps=FPS, progress=False)
    with pytest.raises(InputError, match=r"bare\.tif.*frame rate.*--fps"):
        track_video(p, pixel_size_um=PIXEL_UM, progress=False)
    res = track_video(p, pixel_size_um=PIXEL_UM, fps=FPS, progress=False)
    assert res.n_tracked >= 29


def test_cli_track_writes_outputs(tmp_path, short_movie, capsys):
    p = tmp_path / "cell.ome.tif"
    write_tiff(p, short_movie.frames[:60], pixel_size_um=PIXEL_UM, fps=FPS, ome=True)
    out = tmp_path / "out"
    assert main(["track", str(p), "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "tracked 60/60 frames" in text and "mean tracked length" in text
    for name in ("midlines.csv", "tracking.nc", "quality.csv", "tracking_contact_sheet.png",
                 "tracking_overlay.gif"):
        assert (out / name).exists()


def test_cli_bad_inputs_exit_2(tmp_path, capsys, short_movie):
    bad = tmp_path / "broken.tif"
    bad.write_bytes(b"\x00" * 100)
    assert main(["track", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "broken.tif" in err and "error" in err
    p = tmp_path / "nometa.tif"
    tifffile.imwrite(p, short_movie.frames[:10])
    assert main(["track", str(p), "--out", str(tmp_path / "o2"), "--fps", "500"]) == 2
    assert "--pixel-size-um" in capsys.readouterr().err
    noise = (1000 + 30 * np.random.default_rng(1).standard_normal((12, 80, 90)))
    p2 = tmp_path / "noise.tif"
    write_tiff(p2, noise.astype(np.uint16), pixel_size_um=PIXEL_UM, fps=FPS)
    assert main(["track", str(p2), "--out", str(tmp_path / "o3"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "noise.tif" in err and "no cell found" in err and "frame 0" in err
