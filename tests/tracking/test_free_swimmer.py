"""The tracker follows a free swimmer (issue 22, item 5): videos rendered from the
simulator's free swimmer (``flagella simulate --free``) through the project's microscope.

Truth: the simulated filament's nodes and head (:mod:`flagella.synthetic.free_swimmer`),
never the tracker. A cell swims out of the field (its track must end there, with the
reason); another cell crosses it (it must never be swapped in).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree
from tracking_truth import dense_true_curve

from flagella.synthetic.free_swimmer import simulate_free_swimmer
from flagella.synthetic.microscope import render_frames, write_tiff
from flagella.tracking import TrackingParams, track_video

PIXEL_UM = 0.34
FPS = 500.0
SHAPE = (256, 320)  # 87 × 109 µm


@pytest.fixture(scope="module")
def swimmer():
    """0.7 s of the Fig. 4a cell swimming free (toward −x at ~70 µm/s), its head
    starting 45 µm from the field's left edge: it leaves the field after ~0.6 s."""
    cell = simulate_free_swimmer(duration_s=0.7, fps=FPS)
    return cell.placed(shift_um=np.array([45.0, 43.0]) - cell.head_um[0])


def _per_frame_rms(mid_um, truth_um):
    """r.m.s. distance (µm) of each frame's tracked points to its true midline (extended
    3 µm straight back from the neck); NaN for untracked frames."""
    out = np.full(len(mid_um), np.nan)
    for t, m in enumerate(mid_um):
        m = m[np.isfinite(m).all(axis=1)]
        if len(m):
            out[t] = np.sqrt(np.mean(cKDTree(dense_true_curve(truth_um[t])[1]).query(m)[0]
                                     ** 2))
    return out


def _video(tmp_path, name, cell, others=()):
    frames = render_frames(cell.midlines_um, cell.head_um, shape=SHAPE,
                           pixel_size_um=PIXEL_UM, origin_um=(0.0, 0.0), seed=5,
                           other_cells=[(o.midlines_um, o.head_um) for o in others])
    path = tmp_path / f"{name}.tif"
    write_tiff(path, frames, pixel_size_um=PIXEL_UM, fps=FPS)
    return path


def test_a_free_swimmer_is_tracked_until_it_leaves_the_field(swimmer, tmp_path):
    path = _video(tmp_path, "swims_out", swimmer)
    res = track_video(path, params=TrackingParams(free_swimmer=True), progress=False)
    rec, q = res.recording, res.quality
    # the truth: the whole cell (head extent included) inside the field; its blurred
    # image reaches the edge up to ~2 µm before the cell itself does
    inside = swimmer.in_field(shape=SHAPE, pixel_size_um=PIXEL_UM)
    clear = swimmer.in_field(shape=SHAPE, pixel_size_um=PIXEL_UM, margin_um=2.0)
    end = rec.meta["track_end_frame"]
    assert rec.meta["track_end_reason"] == "the cell left the field of view"
    assert np.flatnonzero(~clear)[0] <= end <= np.flatnonzero(~inside)[0]
    # every frame before: tracked, on the true midline
    assert q["tracked"][:end].all(), q["reason"][:end][~q["tracked"][:end]].unique()
    rms = _per_frame_rms(rec.midlines_um, swimmer.midlines_um)
    assert np.nanmax(rms[:end]) <= 0.1
    head_err = np.hypot(*(rec.head_um[:end] - swimmer.head_um[:end]).T)
    assert np.max(head_err) <= 0.3
    # after it: NaN, with the reason (no failure: the recording is accepted)
    assert np.isnan(rec.midlines_um[end:]).all()
    assert not q["tracked"][end:].any()
    assert q["reason"][end].startswith("track ends: the cell left the field of view")
    assert all(r.startswith(f"after the end of the track at frame {end}")
               for r in q["reason"][end + 1:])
    assert rec.tether_um is None and rec.meta["free_swimmer"]


@pytest.mark.parametrize("late", [False, True])
def test_a_crossing_cell_is_never_swapped_in(swimmer, tmp_path, late):
    """A second cell (the same swimmer turned by 110°) swims over the first one's
    flagellum. Both in the first frame: ``start_um`` picks the first. Entering later (then
    its head passes 5 µm from the first one's last tracked head): the only cell at first
    is followed."""
    k = 150  # its head passes the middle of the first cell's flagellum at this frame
    delay = 60 if late else 0
    other = swimmer.placed(rotate_rad=np.pi / 2 + 0.35, delay_frames=delay)
    other = other.placed(shift_um=swimmer.midlines_um[k + delay, 60]
                         - other.head_um[k + delay])
    path = _video(tmp_path, "crossing", swimmer, others=[other])
    start = None if late else tuple(swimmer.head_um[0] + 1.0)
    res = track_video(path, progress=False,
                      params=TrackingParams(free_swimmer=True, start_um=start))
    rec, q = res.recording, res.quality
    tracked = q["tracked"].to_numpy()
    crossing = q["reason"].str.startswith("crossing").to_numpy()
    assert crossing.sum() >= 10  # the two masks touched for a while ...
    first_x, last_x = np.flatnonzero(crossing)[[0, -1]]
    assert tracked[:first_x].all()
    assert tracked[last_x + 1:rec.meta["track_end_frame"]].mean() >= 0.95  # ... then parted
    # every tracked frame is the first cell, before, between and after the crossing
    rms = _per_frame_rms(rec.midlines_um, swimmer.midlines_um)
    assert np.nanmax(rms[tracked]) <= 0.1
    assert np.isnan(rms[~tracked]).all()
    head_err = np.hypot(*(rec.head_um[tracked] - swimmer.head_um[tracked]).T)
    assert np.max(head_err) <= 0.3
    assert rec.meta["track_end_reason"] == "the cell left the field of view"
    if not late:
        # without start_um the first frames hold two cells: refused, not guessed
        res2 = track_video(path, progress=False,
                           params=TrackingParams(free_swimmer=True, min_tracked_fraction=0.0))
        assert res2.quality["reason"][0].startswith("two cells")


@pytest.mark.slow
def test_free_swimmer_cli_outputs_feed_the_free_swimmer_analysis(swimmer, tmp_path):
    """``flagella track --free-swimmer`` records where and why the track ended, and
    ``flagella analyze --free-swimmer`` reads its midlines."""
    from flagella.cli.main import main

    path = _video(tmp_path, "swims_out", swimmer)
    out = tmp_path / "track"
    assert main(["track", str(path), "--out", str(out), "--free-swimmer", "--quiet"]) == 0
    summary = json.loads((out / "tracking_summary.json").read_text())
    assert summary["free_swimmer"] is True and summary["tether_um"] is None
    assert summary["track_end"]["reason"] == "the cell left the field of view"
    quality = (out / "quality.csv").read_text()
    assert "track ends: the cell left the field of view" in quality
    assert main(["analyze", str(out / "midlines.csv"), "--out", str(tmp_path / "an"),
                 "--free-swimmer", "--no-report", "--no-theory", "--quiet"]) == 0
    an = json.loads((tmp_path / "an" / "summary.json").read_text())
    assert an["beat_frequency_hz"] == pytest.approx(30.0, abs=1.5)
    # the video itself: tracked as a free swimmer, its frames up to the track's end
    assert main(["analyze", str(path), "--out", str(tmp_path / "an2"), "--free-swimmer",
                 "--no-report", "--no-theory", "--quiet"]) == 0
    an2 = json.loads((tmp_path / "an2" / "summary.json").read_text())
    assert an2["beat_frequency_hz"] == pytest.approx(an["beat_frequency_hz"], rel=1e-6)
