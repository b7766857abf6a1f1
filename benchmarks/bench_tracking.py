"""Benchmark of the tracker (issue "tracking").

Targets: ≥ 500 frames/s for 512×512 frames on one core (aim: 1,000 on two), and a
10,000-frame 512×512 16-bit recording (5.2 GB) tracked with < 2 GB of memory.

The recording is rendered on the fly (streaming, :func:`iter_render_frames`) into an
ImageJ TIFF in a temporary folder, tracked in a fresh subprocess (so that its peak
resident memory is the tracker's alone: ``ru_maxrss``) with 1 and 2 workers, and deleted.
The midline
error against the renderer's truth is reported on every 10th frame.

Run: ``python benchmarks/bench_tracking.py`` (``FLAGELLA_BENCH_FRAMES=2000`` for a quick
run). The CPU may be shared with other work: wall-clock numbers are then noisy, CPU
times less so.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

PIXEL_UM = 0.34
FPS = 500.0
SHAPE = (512, 512)

_CHILD = r"""
import json, resource, sys, time
import numpy as np
from flagella.tracking import TrackingParams, track_video
path, workers, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
# compile the numba kernels (cached on disk) on a few frames before timing
from flagella.io.video import open_video
src = open_video(path)
from flagella.tracking import track_frames
track_frames(src.read_range(0, 40), pixel_size_um=src.pixel_size_um, fps=src.fps,
             progress=False)
src.close()
# (no tracemalloc while timing: it slows every allocation down severalfold)
t0, c0 = time.perf_counter(), time.process_time()
res = track_video(path, params=TrackingParams(n_workers=workers), progress=False)
wall, cpu = time.perf_counter() - t0, time.process_time() - c0
self_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
ch = resource.getrusage(resource.RUSAGE_CHILDREN)
child_kb = ch.ru_maxrss
child_cpu = ch.ru_utime + ch.ru_stime
np.savez(out + ".npz", midlines_um=res.recording.midlines_um, head_um=res.recording.head_um)
json.dump({"wall_s": wall, "cpu_s": cpu + child_cpu, "n_frames": res.recording.n_frames,
           "n_tracked": res.n_tracked, "peak_rss_mb": self_kb / 1024,
           "peak_rss_worker_mb": child_kb / 1024},
          open(out, "w"))
"""


def _make_recording(path: Path, n_frames: int):
    import numpy as np

    from flagella.synthetic import synthetic_recording
    from flagella.synthetic.microscope import default_origin_um, iter_render_frames, write_tiff

    syn = synthetic_recording(duration_s=n_frames / FPS, fps=FPS, point_spacing_um=0.3, seed=0)
    origin = default_origin_um(syn.midlines_true_um, syn.head_um, SHAPE,
                               pixel_size_um=PIXEL_UM)
    frames = iter_render_frames(syn.midlines_true_um, syn.head_um, shape=SHAPE,
                                pixel_size_um=PIXEL_UM, origin_um=origin, seed=1,
                                chunk_frames=64)
    write_tiff(path, frames, pixel_size_um=PIXEL_UM, fps=FPS, shape=(n_frames, *SHAPE),
               dtype=np.uint16)
    return syn, origin


def _rms_error(mid_um, syn, origin, step=10):
    import numpy as np
    from scipy.interpolate import CubicSpline
    from scipy.spatial import cKDTree

    d_all = []
    for t in range(0, mid_um.shape[0], step):
        m = mid_um[t][np.isfinite(mid_um[t]).all(axis=1)] + origin
        if len(m) == 0:
            continue
        true = syn.midlines_true_um[t]
        u = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(true, axis=0).T))])
        cs = CubicSpline(u, true)
        uu = np.arange(-3.0, u[-1], 0.005)
        dense = cs(np.clip(uu, 0, None))
        t0 = cs(0.0, 1) / np.linalg.norm(cs(0.0, 1))
        dense[uu < 0] = true[0] + uu[uu < 0, None] * t0
        d_all.append(cKDTree(dense).query(m)[0])
    d = np.concatenate(d_all)
    return float(np.sqrt(np.mean(d**2)))


def main() -> dict:
    n_frames = int(os.environ.get("FLAGELLA_BENCH_FRAMES", "10000"))
    out: dict = {"n_frames": n_frames, "shape": SHAPE}
    with tempfile.TemporaryDirectory(prefix="flagella-bench-") as tmp:
        path = Path(tmp) / "recording.tif"
        t0 = time.perf_counter()
        syn, origin = _make_recording(path, n_frames)
        t_make = time.perf_counter() - t0
        size_gb = path.stat().st_size / 1e9
        print(f"render+write {n_frames} frames {SHAPE[0]}x{SHAPE[1]} 16-bit: {t_make:.1f} s "
              f"({size_gb:.2f} GB)")
        out["file_gb"] = size_gb
        for workers in (1, 2):
            res_path = Path(tmp) / f"res{workers}.json"
            subprocess.run([sys.executable, "-c", _CHILD, str(path), str(workers),
                            str(res_path)], check=True)
            r = json.loads(res_path.read_text())
            import numpy as np

            mid = np.load(str(res_path) + ".npz")["midlines_um"]
            fps = r["n_frames"] / r["wall_s"]
            target = 500 if workers == 1 else 1000
            total_rss = r["peak_rss_mb"] + (workers * r["peak_rss_worker_mb"]
                                            if workers > 1 else 0.0)
            print(f"tracking {workers} worker(s): {fps:.0f} frames/s wall (target {target}), "
                  f"{r['n_frames'] / r['cpu_s']:.0f} frames/s per CPU-second (all processes)")
            print(f"peak memory {workers} worker(s): {total_rss:.0f} MB resident "
                  f"(main {r['peak_rss_mb']:.0f} MB + workers {r['peak_rss_worker_mb']:.0f} MB"
                  " each; target < 2048 MB)")
            rms = _rms_error(mid, syn, origin)
            print(f"tracked {workers} worker(s): {r['n_tracked']}/{r['n_frames']} frames, "
                  f"midline RMS error {rms:.3f} um (target <= 0.1)")
            out[f"workers{workers}"] = {**r, "fps": fps, "rms_um": rms,
                                        "total_rss_mb": total_rss}
    return out


if __name__ == "__main__":
    main()
