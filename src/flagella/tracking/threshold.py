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

import numpy as np
from scipy import ndimage as ndi

from flagella.tracking.skeleton import skeleton

__all__ = ["hysteresis_mask", "threshold_search", "coarse_length_px"]

_EIGHT = np.ones((3, 3), bool)


def hysteresis_mask(g: np.ndarray, low: float, high: float) -> np.ndarray:
    """Pixels above ``low`` that are 8-connected to a pixel above ``high``."""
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
