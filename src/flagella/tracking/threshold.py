"""Binarisation thresholds: the paper's search and a noise-based (adaptive) one.

Paper (Methods, "Sperm motility"): "The program identified the best threshold for
binarization of the image by iteratively reducing the threshold until the expected cell
area and coarse flagellar length in the image was achieved." :func:`threshold_search`
does that: starting at the brightest pixel, the threshold is lowered by a constant factor
until the selected object reaches both targets (or the noise floor).

The adaptive alternative (:func:`hysteresis_mask`) needs no targets: after background
subtraction and matched smoothing the noise σ is measured once per recording; pixels
above ``low·σ`` connected to a pixel above ``high·σ`` are the cell (hysteresis). The
false-alarm rate is fixed by ``low`` (3σ: 0.13 % of background pixels, which form only
tiny, isolated specks) and the dim tip is kept as long as it is connected.
"""

from __future__ import annotations

import numba
import numpy as np

from flagella.tracking.skeleton import skeleton

__all__ = ["hysteresis_mask", "threshold_search", "coarse_length_px", "label_regions",
           "label_regions_reference"]

_EIGHT = np.ones((3, 3), bool)


@numba.njit(cache=True, nogil=True, inline="always")
def _find(parent, a):  # pragma: no cover - compiled
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = parent[a]
    return a


@numba.njit(cache=True, nogil=True)
def _label_nb(mask, val, eight):  # pragma: no cover - compiled
    """Two-pass 8- (or 4-) connected labelling (union-find, the smaller label is the
    root), with per-label pixel count, maximum of ``val`` and box, in one go."""
    h, w = mask.shape
    prov = np.zeros((h, w), np.int32)
    # at most one new label per pixel whose earlier neighbours are all background
    n_max = ((h + 1) // 2) * ((w + 1) // 2) if eight else (h * w + 1) // 2
    parent = np.empty(n_max + 1, np.int32)
    parent[0] = 0
    nxt = 1
    for r in range(h):
        for c in range(w):
            if not mask[r, c]:
                continue
            best = 0
            for dr, dc in ((-1, 0), (0, -1), (-1, -1), (-1, 1)):
                if not eight and dc != 0 and dr != 0:
                    continue
                rr = r + dr
                cc = c + dc
                if rr < 0 or cc < 0 or cc >= w:
                    continue
                q = prov[rr, cc]
                if q == 0:
                    continue
                q = _find(parent, q)
                if best == 0:
                    best = q
                elif q != best:
                    if q < best:
                        parent[best] = q
                        best = q
                    else:
                        parent[q] = best
            if best == 0:
                parent[nxt] = nxt
                best = nxt
                nxt += 1
            prov[r, c] = best
    # final labels 1..n in the order of the roots (= raster order of each region's first
    # pixel, as scipy.ndimage.label numbers them)
    final = np.zeros(nxt, np.int32)
    n = 0
    for q in range(1, nxt):
        root = _find(parent, q)
        if root == q:
            n += 1
            final[q] = n
        else:
            final[q] = final[root]
    sizes = np.zeros(n + 1, np.int64)
    maxv = np.full(n + 1, -np.inf)
    box = np.empty((n + 1, 4), np.int64)  # row0, row1, col0, col1 (stop exclusive)
    for k in range(n + 1):
        box[k, 0] = h
        box[k, 1] = 0
        box[k, 2] = w
        box[k, 3] = 0
    for r in range(h):
        for c in range(w):
            k = final[prov[r, c]]
            prov[r, c] = k
            if k == 0:
                continue
            sizes[k] += 1
            v = val[r, c]
            if v > maxv[k]:
                maxv[k] = v
            if r < box[k, 0]:
                box[k, 0] = r
            if r + 1 > box[k, 1]:
                box[k, 1] = r + 1
            if c < box[k, 2]:
                box[k, 2] = c
            if c + 1 > box[k, 3]:
                box[k, 3] = c + 1
    sizes[0] = h * w - sizes[1:].sum()
    return prov, n, sizes, maxv, box


def label_regions(mask: np.ndarray, values: np.ndarray | None = None, *,
                  connectivity: int = 8):
    """8- (or 4-) connected regions of a mask with their sizes, maxima and boxes
    (compiled).

    Parameters
    ----------
    mask : ndarray of bool, shape (h, w)
    values : ndarray, shape (h, w), optional
        Image whose maximum over each region is returned (default: the mask).
    connectivity : {8, 4}
        8: diagonal neighbours connect (``structure=np.ones((3, 3))``); 4: only edge
        neighbours (``scipy.ndimage.label``'s default).

    Returns
    -------
    labels : ndarray, shape (h, w), int32
        0 background, 1..n regions numbered as ``scipy.ndimage.label`` numbers them.
    n : int
    sizes : ndarray, shape (n + 1,), int
        Pixels per label (index 0: background).
    maxima : ndarray, shape (n + 1,)
        Maximum of ``values`` per label (index 0: -inf, not computed).
    boxes : ndarray, shape (n + 1, 4), int
        (row0, row1, col0, col1) per label, stops exclusive (index 0 meaningless).
    """
    if connectivity not in (4, 8):
        raise ValueError(f"connectivity must be 4 or 8, got {connectivity!r}")
    m = np.ascontiguousarray(mask, dtype=np.bool_)
    v = m if values is None else values
    lab, n, sizes, maxv, box = _label_nb(m, v, connectivity == 8)
    return lab, int(n), sizes, maxv, box


def label_regions_reference(mask: np.ndarray, values: np.ndarray | None = None, *,
                            connectivity: int = 8):
    """Readable reference of :func:`label_regions` (``scipy.ndimage``)."""
    from scipy import ndimage as ndi  # not on the common path: imported when used

    m = np.asarray(mask, dtype=bool)
    v = (m if values is None else np.asarray(values)).astype(np.float64)
    lab, n = ndi.label(m, structure=_EIGHT if connectivity == 8 else None)
    idx = np.arange(0, n + 1)
    sizes = np.bincount(lab.ravel(), minlength=n + 1).astype(np.int64)
    maxv = np.full(n + 1, -np.inf)
    if n:
        maxv[1:] = ndi.maximum(v, lab, idx[1:])
    box = np.zeros((n + 1, 4), np.int64)
    box[0] = (lab.shape[0], 0, lab.shape[1], 0)
    for k, sl in enumerate(ndi.find_objects(lab), start=1):
        box[k] = (sl[0].start, sl[0].stop, sl[1].start, sl[1].stop)
    return lab, int(n), sizes, maxv, box


def hysteresis_mask(g: np.ndarray, low: float, high: float) -> np.ndarray:
    """Pixels above ``low`` that are 8-connected to a pixel above ``high``."""
    from scipy import ndimage as ndi  # not on the common path: imported when used

    lab, n = ndi.label(g > low, structure=_EIGHT)
    if n == 0:
        return np.zeros(g.shape, bool)
    keep = np.zeros(n + 1, bool)
    keep[np.unique(lab[g > high])] = True
    keep[0] = False
    return keep[lab]


def coarse_length_px(mask: np.ndarray) -> float:
    """Coarse flagellar length of a mask: skeleton pixel count (px)."""
    return float(np.count_nonzero(skeleton(mask)))


def threshold_search(
    g: np.ndarray,
    *,
    expected_area_px: float | None,
    expected_length_px: float | None,
    floor: float,
    step: float = 0.85,
    seed_rc: tuple[int, int] | None = None,
    min_area_px: int = 10,
    max_steps: int = 60,
) -> tuple[float, np.ndarray, int, int]:
    """The paper's threshold search on a smoothed foreground.

    Parameters
    ----------
    g : ndarray, shape (h, w)
        Smoothed foreground (cell positive).
    expected_area_px : float or None
        Target cell area (px²); None: area is not a criterion.
    expected_length_px : float or None
        Target coarse length (skeleton pixels); None: not a criterion.
    floor : float
        Lowest threshold tried (the noise floor).
    step : float
        Factor by which the threshold is lowered each step.
    seed_rc : (int, int), optional
        (row, col) of a pixel the object should contain (the previous head); otherwise
        the largest object is taken.
    min_area_px : int
        Smaller objects are ignored.

    Returns
    -------
    threshold : float
    labels : ndarray, shape (h, w), int
    component : int
        Label of the selected object (0: none).
    n : int
        Number of labels.
    """
    from scipy import ndimage as ndi  # not on the common path: imported when used

    top = float(np.max(g))
    if not np.isfinite(top) or top <= floor:
        return float(floor), np.zeros(g.shape, np.int32), 0, 0
    thr = top * step
    lab = np.zeros(g.shape, np.int32)
    comp = n = 0
    for _ in range(max_steps):
        thr = max(thr, floor)
        lab, n = ndi.label(g > thr, structure=_EIGHT)
        comp = 0
        if n:
            sizes = np.bincount(lab.ravel())
            sizes[0] = 0
            if seed_rc is not None and 0 <= seed_rc[0] < g.shape[0] and \
                    0 <= seed_rc[1] < g.shape[1] and lab[seed_rc] > 0:
                comp = int(lab[seed_rc])
            else:
                comp = int(np.argmax(sizes))
            if sizes[comp] < min_area_px:
                comp = 0
        if comp:
            m = lab == comp
            area_ok = expected_area_px is None or m.sum() >= expected_area_px
            if area_ok:
                sl = ndi.find_objects(m.astype(np.int8))[0]
                length_ok = (expected_length_px is None
                             or coarse_length_px(m[sl]) >= expected_length_px)
                if length_ok:
                    return float(thr), lab, comp, n
        if thr <= floor:
            break
        thr *= step
    return float(thr), lab, comp, n
