"""Tracking free swimmers (issue 22, item 5): accuracy on rendered videos, and speed.

Videos rendered from the simulator's free swimmer (the Fig. 4a cell without its tether,
``flagella simulate --free``; :func:`flagella.synthetic.free_swimmer.simulate_free_swimmer`)
through the project's microscope (0.34 µm/px, SNR 10, 16 bit, 500 frames/s, a 256 × 320
field), tracked with ``TrackingParams(free_swimmer=True)``:

* ``swims_out``: one cell, 1 s, that leaves the field after ~0.6 s;
* ``crossing``: the same and a second cell (the swimmer turned by 110°) swimming over its
  flagellum; ``start_um`` picks the first;
* ``crossing_late``: the second cell enters the field later (no ``start_um``: the only
  cell in the first frame is followed).

For each: frames the whole cell is in the field (truth), frames tracked, frames flagged
"crossing", the r.m.s. midline error over all tracked frames and the worst frame's, the
head error, the frame where the track ended against the truth's window (from the frame
the cell's blurred image, 2 µm beyond it, reaches the edge to the frame the cell itself
does), and whether any tracked frame is the other cell (swapped). Run:
``python benchmarks/bench_free_swimmer.py``.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")

PIXEL_UM = 0.34
FPS = 500.0
SHAPE = (256, 320)


def _rms_per_frame(mid_um, truth_um):
    """r.m.s. distance (µm) of each frame's tracked points to its true midline; NaN where
    the frame is not tracked."""
    from flagella.synthetic.tracking_errors import distances_to_truth

    return np.array([np.sqrt(np.mean(d**2)) if len(d) else np.nan
                     for d in distances_to_truth(mid_um, truth_um)])


def _scenes():
    from flagella.synthetic.free_swimmer import simulate_free_swimmer

    cell = simulate_free_swimmer(duration_s=1.0, fps=FPS)
    a = cell.placed(shift_um=np.array([45.0, 43.0]) - cell.head_um[0])
    k = 150
    b = cell.placed(rotate_rad=np.pi / 2 + 0.35)
    b = b.placed(shift_um=a.midlines_um[k, 60] - b.head_um[k])
    late = cell.placed(rotate_rad=np.pi / 2 + 0.35, delay_frames=60)
    late = late.placed(shift_um=a.midlines_um[k + 60, 60] - late.head_um[k + 60])
    return {"swims_out": (a, [], None), "crossing": (a, [b], tuple(a.head_um[0] + 1.0)),
            "crossing_late": (a, [late], None)}


def _one(name, cell, others, start, tmp: Path) -> dict:
    from flagella.synthetic.microscope import render_frames, write_tiff
    from flagella.tracking import TrackingParams, track_video

    frames = render_frames(cell.midlines_um, cell.head_um, shape=SHAPE, pixel_size_um=PIXEL_UM,
                           origin_um=(0.0, 0.0), seed=5,
                           other_cells=[(o.midlines_um, o.head_um) for o in others])
    path = tmp / f"{name}.tif"
    write_tiff(path, frames, pixel_size_um=PIXEL_UM, fps=FPS)
    t0, c0 = time.perf_counter(), time.process_time()
    res = track_video(path, progress=False,
                      params=TrackingParams(free_swimmer=True, start_um=start,
                                            min_tracked_fraction=0.0))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    rec, q = res.recording, res.quality
    tracked = q["tracked"].to_numpy()
    inside = cell.in_field(shape=SHAPE, pixel_size_um=PIXEL_UM)
    clear = cell.in_field(shape=SHAPE, pixel_size_um=PIXEL_UM, margin_um=2.0)
    rms = _rms_per_frame(rec.midlines_um, cell.midlines_um)
    swapped = 0
    for o in others:
        rms_o = _rms_per_frame(rec.midlines_um, o.midlines_um)
        swapped += int(np.sum(np.nan_to_num(rms_o, nan=np.inf) < np.nan_to_num(rms, nan=0)))
    head_err = np.hypot(*(rec.head_um[tracked] - cell.head_um[tracked]).T)
    end = rec.meta["track_end_frame"]
    return {
        "frames": int(rec.n_frames),
        "in_field": int(inside.sum()),
        "tracked": int(tracked.sum()),
        "crossing_frames": int(q["reason"].str.startswith("crossing").sum()),
        # before the cell first reaches the edge (its head's wobble may take it back in)
        "untracked_in_field_not_crossing": int(np.sum(
            (clear & ~tracked & ~q["reason"].str.startswith("crossing").to_numpy())[
                :np.flatnonzero(~clear)[0]])),
        "rms_um": float(np.sqrt(np.nanmean(rms[tracked] ** 2))),
        "worst_frame_rms_um": float(np.nanmax(rms[tracked])),
        "head_rms_um": float(np.sqrt(np.mean(head_err ** 2))),
        "track_end_frame": -1 if end is None else int(end),
        "truth_end_window": [int(np.flatnonzero(~clear)[0]), int(np.flatnonzero(~inside)[0])],
        "end_reason": rec.meta["track_end_reason"],
        "swapped_frames": swapped,
        "track_s": wall, "track_cpu_s": cpu,
    }


def main() -> dict:
    out = {}
    with tempfile.TemporaryDirectory(prefix="flagella-free-") as d:
        for name, (cell, others, start) in _scenes().items():
            r = _one(name, cell, others, start, Path(d))
            out[name] = r
            print(f"{name:14s} in field {r['in_field']:4d}/{r['frames']} frames, tracked "
                  f"{r['tracked']:4d}, crossing {r['crossing_frames']:3d}, otherwise "
                  f"untracked before the exit {r['untracked_in_field_not_crossing']}; "
                  "midline r.m.s. "
                  f"{r['rms_um']:.4f} um (worst frame {r['worst_frame_rms_um']:.4f}; target "
                  f"<= 0.1), head {r['head_rms_um']:.3f} um; track ends at frame "
                  f"{r['track_end_frame']} (truth {r['truth_end_window'][0]}-"
                  f"{r['truth_end_window'][1]}: {r['end_reason']}); swapped frames "
                  f"{r['swapped_frames']}; {r['frames'] / r['track_cpu_s']:.0f} frames per "
                  "CPU-s", flush=True)
    return out


if __name__ == "__main__":
    main()
