"""Where ``flagella track`` spends its time, stage by stage, in one process.

``python benchmarks/profile_tracking.py VIDEO.tif`` prints one JSON line: wall and CPU
seconds of each stage of tracking VIDEO with one worker and writing every output:

``import``
    ``import flagella.tracking`` (numpy, scipy, numba, scikit-image, ...).
``decode``
    Reading every frame once (a separate pass through :func:`flagella.io.video.open_video`,
    touching every page of every frame, as a mapped read must to be comparable).
``background``
    :func:`flagella.tracking.background.estimate_background` (sampled frames included).
``search``
    Per frame everything but the sub-pixel refinement: ROI, smoothing, threshold,
    labelling, skeleton, head (the first frames also load the compiled kernels).
``refine``
    Per frame :func:`flagella.tracking.refine.refine_midline`.
``assemble``
    The rest of ``track_video`` (reading the frames, the tether, the quality table).
``writing``
    ``midlines.csv``, ``tracking.nc``, ``quality.csv``, ``tracking_summary.json``.
``qc_figure`` / ``overlay_gif``
    ``tracking_contact_sheet.png`` / ``tracking_overlay.gif``.

The timers wrap the functions by name, so the script profiles any commit that has them
(``benchmarks/run.py --against`` runs it on both). Process start-up (interpreter and the
command-line parser) is measured by ``bench_tracking.py`` itself.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

T = defaultdict(lambda: [0.0, 0.0])  # stage -> [wall s, cpu s]


class _Clock:
    def __init__(self, key: str) -> None:
        self.key = key

    def __enter__(self):
        self.t = (time.perf_counter(), time.process_time())

    def __exit__(self, *exc):
        T[self.key][0] += time.perf_counter() - self.t[0]
        T[self.key][1] += time.process_time() - self.t[1]


def _wrap(owner, name: str, key: str, *, method: bool = False) -> bool:
    f = getattr(owner, name, None)
    if f is None:
        return False

    def timed(*a, **k):
        with _Clock(key):
            return f(*a, **k)

    setattr(owner, name, timed)
    return True


def main(argv: list[str]) -> dict:
    video = argv[0]
    with _Clock("import"):
        import flagella.tracking.frame as frame_mod
        import flagella.tracking.outputs as out_mod
        import flagella.tracking.tracker as tracker_mod
        from flagella.io.video import open_video
        from flagella.tracking import TrackingParams, track_video
    src = open_video(video)
    with _Clock("decode"):
        for chunk in src.iter_chunks(64):
            np.add.reduce(chunk[:, ::2, ::256], axis=None)  # every page of every frame
    src.close()
    _wrap(tracker_mod, "estimate_background", "background")
    _wrap(frame_mod, "refine_midline", "refine")
    _wrap(frame_mod.FrameTracker, "track", "frames")
    with _Clock("track_video"):
        res = track_video(video, params=TrackingParams(n_workers=1), progress=False)
    try:  # the drawing's own module where a commit has one
        import flagella.tracking.figures as fig_mod
    except ImportError:
        fig_mod = out_mod
    _wrap(fig_mod, "_contact_sheet", "qc_figure")
    _wrap(fig_mod, "_overlay_gif", "overlay_gif")
    # the figures in this process (where a commit draws them in a forked one) to time them
    import multiprocessing as mp

    mp.get_all_start_methods = lambda: ["spawn"]
    with tempfile.TemporaryDirectory() as d, _Clock("outputs"):
        out_mod.write_tracking_outputs(res, Path(d))
    stages = {}
    for k in ("import", "decode", "background"):
        stages[k] = T[k]
    stages["search"] = [T["frames"][i] - T["refine"][i] for i in (0, 1)]
    stages["refine"] = T["refine"]
    stages["assemble"] = [T["track_video"][i] - T["frames"][i] - T["background"][i]
                          for i in (0, 1)]
    stages["writing"] = [T["outputs"][i] - T["qc_figure"][i] - T["overlay_gif"][i]
                         for i in (0, 1)]
    stages["qc_figure"] = T["qc_figure"]
    stages["overlay_gif"] = T["overlay_gif"]
    out = {"n_frames": int(res.recording.n_frames),
           "stages": {k: {"wall_s": v[0], "cpu_s": v[1]} for k, v in stages.items()}}
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main(sys.argv[1:])
