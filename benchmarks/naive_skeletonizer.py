"""The naive per-frame tracker the tracking benchmark compares ``flagella track`` with.

What a quick script does with scikit-image: for every frame of a TIFF recording, one
global threshold (the frame's median + 5 robust σ, from an 8×-subsampled copy), the
largest 8-connected object, ``skimage.morphology.skeletonize`` in its box, and the
skeleton's longest geodesic path (two Dijkstra sweeps with ``scipy.sparse.csgraph``).
One process, no background model, no sub-pixel refinement, no head, no tip walk. The
midlines (pixel centres, in µm with y up the image as ``flagella track`` writes them) go
to ``OUT/midlines.npz``.

Run: ``python benchmarks/naive_skeletonizer.py VIDEO.tif --out OUT [--pixel-size-um 0.34]``.
It prints one JSON line: frames, seconds (wall, from the start of the process), frames/s.
"""

from __future__ import annotations

import time

T_START = time.perf_counter()

import argparse  # noqa: E402
import json  # noqa: E402
import os  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import tifffile  # noqa: E402
from scipy import ndimage as ndi  # noqa: E402
from scipy.sparse import csr_matrix  # noqa: E402
from scipy.sparse.csgraph import dijkstra  # noqa: E402
from skimage.morphology import skeletonize  # noqa: E402

_EIGHT = np.ones((3, 3), bool)


def longest_path(skel: np.ndarray) -> np.ndarray:
    """Longest geodesic path of a skeleton, (K, 2) as (column, row) px."""
    rr, cc = np.nonzero(skel)
    n = len(rr)
    if n < 2:
        return np.empty((0, 2))
    idx = np.full(skel.shape, -1)
    idx[rr, cc] = np.arange(n)
    src, dst, w = [], [], []
    h, wd = skel.shape
    for dr, dc in ((0, 1), (1, -1), (1, 0), (1, 1)):
        r2, c2 = rr + dr, cc + dc
        ok = (r2 >= 0) & (r2 < h) & (c2 >= 0) & (c2 < wd)
        j = np.full(n, -1)
        j[ok] = idx[r2[ok], c2[ok]]
        ok = j >= 0
        src.append(np.flatnonzero(ok))
        dst.append(j[ok])
        w.append(np.full(int(ok.sum()), np.hypot(dr, dc)))
    g = csr_matrix((np.concatenate(w), (np.concatenate(src), np.concatenate(dst))),
                   shape=(n, n))
    d = dijkstra(g, directed=False, indices=0)
    a = int(np.argmax(np.where(np.isfinite(d), d, -1)))
    d, pred = dijkstra(g, directed=False, indices=a, return_predecessors=True)
    b = int(np.argmax(np.where(np.isfinite(d), d, -1)))
    path = [b]
    while path[-1] != a:
        path.append(int(pred[path[-1]]))
    path = np.array(path[::-1])
    return np.stack([cc[path], rr[path]], 1).astype(float)


def track_frame(f: np.ndarray) -> np.ndarray:
    """Threshold, largest object, skeleton, longest path of one frame: (K, 2) px."""
    s = f[::8, ::8].astype(np.float32)
    med = np.median(s)
    sig = 1.4826 * np.median(np.abs(s - med))
    lab, n = ndi.label(f > np.float32(med + 5 * sig), structure=_EIGHT)
    if n == 0:
        return np.empty((0, 2))
    sizes = np.bincount(lab.ravel())
    sizes[0] = 0
    big = int(np.argmax(sizes))
    sl = ndi.find_objects(lab)[big - 1]
    p = longest_path(skeletonize(lab[sl] == big))
    p[:, 0] += sl[1].start
    p[:, 1] += sl[0].start
    return p


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("video")
    ap.add_argument("--out", required=True)
    ap.add_argument("--pixel-size-um", type=float, default=0.34)
    args = ap.parse_args()
    data = tifffile.TiffFile(args.video).series[0].asarray(out="memmap")
    n, h = data.shape[0], data.shape[1]
    paths = [track_frame(np.asarray(data[i])) for i in range(n)]
    k = max(len(p) for p in paths)
    mid = np.full((n, k, 2), np.nan)
    p_um = args.pixel_size_um
    for i, p in enumerate(paths):
        mid[i, : len(p), 0] = p[:, 0] * p_um
        mid[i, : len(p), 1] = (h - 1 - p[:, 1]) * p_um
    os.makedirs(args.out, exist_ok=True)
    np.savez(Path(args.out) / "midlines.npz", midlines_um=mid)
    wall = time.perf_counter() - T_START
    print(json.dumps({"n_frames": n, "wall_s": wall, "fps": n / wall}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
