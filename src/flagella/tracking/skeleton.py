"""Skeleton of the cell mask and its longest path (the flagellum, head to tip).

The skeleton (``skimage.morphology.skeletonize``'s thinning) of a thresholded cell is a tree with
short spurs (noise on the outline, the head's outline); the flagellum is its longest
geodesic path (8-connected, diagonal steps √2), found by two Dijkstra sweeps (the
farthest pixel from any pixel is an end of a longest path in a tree).

:func:`longest_path_numpy` is the readable reference; :func:`longest_path` the compiled
version used by the tracker (tested equal).
"""

from __future__ import annotations

import heapq
import importlib.util
from pathlib import Path

import numba
import numpy as np

__all__ = ["skeleton", "longest_path", "longest_path_numpy", "count_holes", "fill_small_holes",
           "path_length"]

_OFFS = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)],
                 dtype=np.int64)
_SQRT2 = float(np.sqrt(2.0))
_THIN = None  # the thinning kernel, found on first use (:func:`_thinning`)


def _thinning():
    """scikit-image's compiled Zhang–Suen kernel, which ``skimage.morphology.skeletonize``
    calls for a 2-D mask, loaded from its extension module's file: importing
    ``skimage.morphology`` (all of its submodules and their scipy imports) took 0.4 s of
    every ``flagella track`` run. Where that module is not found (another scikit-image
    layout), the public function. Both give the same skeleton (``tests/tracking``)."""
    global _THIN
    if _THIN is None:
        try:
            import skimage  # a lazy package: cheap

            base = Path(skimage.__file__).parent / "morphology"
            for stem in ("_skeletonize_various_cy", "_skeletonize_cy"):
                files = sorted(base.glob(f"{stem}.*"))
                files = [f for f in files if f.suffix in (".so", ".pyd")]
                if not files:
                    continue
                # the extension's own name (its init function is named for it); not
                # entered in sys.modules, so skimage.morphology itself stays unimported
                spec = importlib.util.spec_from_file_location(
                    f"skimage.morphology.{stem}", files[0])
                mod = importlib.util.module_from_spec(spec)
                spec.loader.exec_module(mod)
                fn = mod._fast_skeletonize
                probe = np.zeros((5, 7), bool)
                probe[1:4, 1:6] = True
                out = np.asarray(fn(probe))
                if out.shape == probe.shape and out.any() and not (out.astype(bool)
                                                                   & ~probe).any():
                    _THIN = fn
                    break
        except Exception:  # noqa: BLE001 - any other layout: the public function
            _THIN = None
        if _THIN is None:
            from skimage.morphology import skeletonize

            _THIN = skeletonize
    return _THIN


def skeleton(mask: np.ndarray) -> np.ndarray:
    """One-pixel-wide skeleton of a boolean mask, shape unchanged
    (``skimage.morphology.skeletonize``'s Zhang–Suen thinning)."""
    m = np.ascontiguousarray(mask, dtype=bool)
    return np.asarray(_thinning()(m), dtype=bool)


@numba.njit(cache=True, nogil=True)
def _holes_nb(mask, min_area, fill):  # pragma: no cover - compiled
    """Enclosed 4-connected background regions: count those ≥ min_area, fill the smaller
    ones into ``mask`` when ``fill`` (flood fills)."""
    h, w = mask.shape
    seen = np.zeros((h, w), np.bool_)
    stack = np.empty((h * w, 2), np.int64)
    region = np.empty((h * w, 2), np.int64)
    holes = 0
    for r0 in range(h):
        for c0 in range(w):
            if mask[r0, c0] or seen[r0, c0]:
                continue
            stack[0, 0] = r0
            stack[0, 1] = c0
            top = 1
            seen[r0, c0] = True
            size = 0
            border = False
            while top > 0:
                top -= 1
                r = stack[top, 0]
                c = stack[top, 1]
                region[size, 0] = r
                region[size, 1] = c
                size += 1
                if r == 0 or c == 0 or r == h - 1 or c == w - 1:
                    border = True
                for k in range(4):
                    rr = r + (1 if k == 0 else (-1 if k == 1 else 0))
                    cc = c + (1 if k == 2 else (-1 if k == 3 else 0))
                    if 0 <= rr < h and 0 <= cc < w and not mask[rr, cc] and not seen[rr, cc]:
                        seen[rr, cc] = True
                        stack[top, 0] = rr
                        stack[top, 1] = cc
                        top += 1
            if border:
                continue
            if size >= min_area:
                holes += 1
            elif fill:
                for i in range(size):
                    mask[region[i, 0], region[i, 1]] = True
    return holes


def count_holes(mask: np.ndarray, *, min_area_px: int = 3) -> int:
    """Number of enclosed background regions (≥ ``min_area_px``) in a mask: loops/crossings.

    Background is 4-connected (the dual of the 8-connected foreground); regions touching
    the array's edge are outside, not holes.
    """
    m = np.array(mask, dtype=np.bool_)
    return int(_holes_nb(m, int(min_area_px), False))


def fill_small_holes(mask: np.ndarray, *, max_area_px: int) -> tuple[np.ndarray, int]:
    """Fill enclosed holes smaller than ``max_area_px`` (noise pinholes); count the others.

    Returns
    -------
    filled : ndarray of bool
        A copy of the mask with the small holes filled.
    n_holes : int
        Holes of at least ``max_area_px`` pixels (loops of the flagellum).
    """
    m = np.array(mask, dtype=np.bool_)
    n = _holes_nb(m, int(max_area_px), True)
    return m, int(n)


def path_length(path: np.ndarray) -> float:
    """Polyline length of a path (K, 2)."""
    p = np.asarray(path, dtype=float)
    if len(p) < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


def _dijkstra_numpy(index, coords, src):
    n = len(coords)
    dist = np.full(n, np.inf)
    prev = np.full(n, -1, dtype=np.int64)
    dist[src] = 0.0
    heap = [(0.0, src)]
    h, w = index.shape
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        r, c = coords[u]
        for dr, dc in _OFFS:
            rr, cc = r + dr, c + dc
            if 0 <= rr < h and 0 <= cc < w and index[rr, cc] >= 0:
                v = index[rr, cc]
                nd = d + (_SQRT2 if dr and dc else 1.0)
                if nd < dist[v]:
                    dist[v] = nd
                    prev[v] = u
                    heapq.heappush(heap, (nd, v))
    return dist, prev


def longest_path_numpy(skel: np.ndarray) -> np.ndarray:
    """Reference: longest geodesic path of the largest skeleton component.

    Parameters
    ----------
    skel : ndarray of bool, shape (H, W)

    Returns
    -------
    ndarray, shape (K, 2), int64
        (row, col) of the path pixels, from one end to the other (K = 0 when empty).
    """
    from scipy import ndimage as ndi  # not on the common path: imported when used

    coords = np.argwhere(skel)
    if len(coords) == 0:
        return np.empty((0, 2), np.int64)
    index = np.full(skel.shape, -1, dtype=np.int64)
    index[coords[:, 0], coords[:, 1]] = np.arange(len(coords))
    d0, _ = _dijkstra_numpy(index, coords, 0)
    # restrict to the component of pixel 0 if it is the largest, else restart from the largest
    lab, n = ndi.label(skel, structure=np.ones((3, 3)))
    if n > 1:
        sizes = np.bincount(lab[coords[:, 0], coords[:, 1]])
        big = int(np.argmax(sizes[1:]) + 1)
        src = int(np.flatnonzero(lab[coords[:, 0], coords[:, 1]] == big)[0])
        d0, _ = _dijkstra_numpy(index, coords, src)
    a = int(np.argmax(np.where(np.isfinite(d0), d0, -1)))
    d1, prev = _dijkstra_numpy(index, coords, a)
    b = int(np.argmax(np.where(np.isfinite(d1), d1, -1)))
    out = [b]
    while out[-1] != a:
        out.append(int(prev[out[-1]]))
    return coords[np.array(out[::-1])]


@numba.njit(cache=True, nogil=True)
def _dijkstra_nb(index, rows, cols, src, dist, prev):  # pragma: no cover - compiled
    n = rows.shape[0]
    for i in range(n):
        dist[i] = np.inf
        prev[i] = -1
    dist[src] = 0.0
    h, w = index.shape
    # binary heap of (dist, node)
    cap = 8 * n + 8
    hd = np.empty(cap)
    hn = np.empty(cap, np.int64)
    size = 0
    hd[0] = 0.0
    hn[0] = src
    size = 1
    done = np.zeros(n, np.bool_)
    while size > 0:
        d = hd[0]
        u = hn[0]
        size -= 1
        if size > 0:
            # move last to root and sift down
            ld = hd[size]
            ln = hn[size]
            i = 0
            while True:
                l = 2 * i + 1
                if l >= size:
                    break
                r = l + 1
                m = l
                if r < size and hd[r] < hd[l]:
                    m = r
                if hd[m] < ld:
                    hd[i] = hd[m]
                    hn[i] = hn[m]
                    i = m
                else:
                    break
            hd[i] = ld
            hn[i] = ln
        if done[u]:
            continue
        done[u] = True
        r0 = rows[u]
        c0 = cols[u]
        for dr in range(-1, 2):
            for dc in range(-1, 2):
                if dr == 0 and dc == 0:
                    continue
                rr = r0 + dr
                cc = c0 + dc
                if rr < 0 or rr >= h or cc < 0 or cc >= w:
                    continue
                v = index[rr, cc]
                if v < 0 or done[v]:
                    continue
                nd = d + (1.4142135623730951 if dr != 0 and dc != 0 else 1.0)
                if nd < dist[v]:
                    dist[v] = nd
                    prev[v] = u
                    if size >= cap:
                        continue
                    # push and sift up
                    i = size
                    size += 1
                    while i > 0:
                        p = (i - 1) // 2
                        if hd[p] > nd:
                            hd[i] = hd[p]
                            hn[i] = hn[p]
                            i = p
                        else:
                            break
                    hd[i] = nd
                    hn[i] = v


@numba.njit(cache=True, nogil=True)
def _longest_nb(skel):  # pragma: no cover - compiled
    h, w = skel.shape
    n = 0
    for r in range(h):
        for c in range(w):
            if skel[r, c]:
                n += 1
    rows = np.empty(n, np.int64)
    cols = np.empty(n, np.int64)
    index = np.full((h, w), -1, np.int64)
    k = 0
    for r in range(h):
        for c in range(w):
            if skel[r, c]:
                rows[k] = r
                cols[k] = c
                index[r, c] = k
                k += 1
    if n == 0:
        return np.empty((0, 2), np.int64)
    dist = np.empty(n)
    prev = np.empty(n, np.int64)
    # component sizes via repeated sweeps: start from every unvisited pixel, keep the largest
    comp = np.full(n, -1, np.int64)
    best_src = 0
    best_size = 0
    ncomp = 0
    for s in range(n):
        if comp[s] >= 0:
            continue
        _dijkstra_nb(index, rows, cols, s, dist, prev)
        size = 0
        for i in range(n):
            if np.isfinite(dist[i]):
                comp[i] = ncomp
                size += 1
        if size > best_size:
            best_size = size
            best_src = s
        ncomp += 1
    _dijkstra_nb(index, rows, cols, best_src, dist, prev)
    a = best_src
    dmax = -1.0
    for i in range(n):
        if np.isfinite(dist[i]) and dist[i] > dmax:
            dmax = dist[i]
            a = i
    _dijkstra_nb(index, rows, cols, a, dist, prev)
    b = a
    dmax = -1.0
    for i in range(n):
        if np.isfinite(dist[i]) and dist[i] > dmax:
            dmax = dist[i]
            b = i
    m = 1
    v = b
    while v != a:
        v = prev[v]
        m += 1
    out = np.empty((m, 2), np.int64)
    v = b
    for j in range(m - 1, -1, -1):
        out[j, 0] = rows[v]
        out[j, 1] = cols[v]
        v = prev[v]
    return out


def longest_path(skel: np.ndarray) -> np.ndarray:
    """Longest geodesic path of the largest component of a skeleton (compiled).

    Parameters
    ----------
    skel : ndarray of bool, shape (H, W)

    Returns
    -------
    ndarray, shape (K, 2), int64
        (row, col) of the path pixels from one end to the other.
    """
    return _longest_nb(np.ascontiguousarray(skel, dtype=np.bool_))
