"""Rotation of a tethered cell about its tether point (Methods, "Rotation velocity"; Fig. 1b)."""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter1d

from flagella.errors import InputError

__all__ = ["first_tracked_points", "fit_tether", "rotation_angle", "rotation_velocity"]


def first_tracked_points(midlines_um: np.ndarray) -> np.ndarray:
    """Position of the first tracked (head-end) point of each frame.

    Parameters
    ----------
    midlines_um : ndarray, shape (T, N, 2), µm

    Returns
    -------
    ndarray, shape (T, 2), µm
        NaN for frames without a tracked point.
    """
    m = np.asarray(midlines_um, dtype=float)
    ok = np.isfinite(m).all(axis=2)
    first = np.argmax(ok, axis=1)
    pts = m[np.arange(m.shape[0]), first]
    pts[~ok.any(axis=1)] = np.nan
    return pts


def fit_tether(points_um: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Least-squares circle through head-end positions: the point the cell turns about.

    Algebraic (Kåsa) fit followed by Gauss–Newton refinement of the geometric distance.

    Parameters
    ----------
    points_um : ndarray, shape (T, 2), µm
        Head-end positions over time (NaN rows ignored).

    Returns
    -------
    centre_um : ndarray, shape (2,)
    radius_um : float
    arc_rad : float
        Angular range covered by the points about the centre; below ~0.5 rad the centre
        is poorly determined.
    """
    p = np.asarray(points_um, dtype=float)
    p = p[np.isfinite(p).all(axis=1)]
    if len(p) < 3:
        raise InputError("cannot estimate the tether point from fewer than 3 head positions")
    mean = p.mean(axis=0)
    q = p - mean
    a = np.column_stack([2 * q, np.ones(len(q))])
    b = (q**2).sum(axis=1)
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    c = sol[:2]
    for _ in range(20):
        d = q - c
        r_i = np.hypot(d[:, 0], d[:, 1])
        r = r_i.mean()
        jac = -(d / r_i[:, None]) + (d / r_i[:, None]).mean(axis=0)
        res = r_i - r
        step, *_ = np.linalg.lstsq(jac, -res, rcond=None)
        c = c + step
        if np.hypot(*step) < 1e-9:
            break
    d = q - c
    r = float(np.hypot(d[:, 0], d[:, 1]).mean())
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    return c + mean, r, float(ang.max() - ang.min())


def rotation_angle(midlines_um: np.ndarray, tether_um: np.ndarray) -> np.ndarray:
    """Unwrapped angle α(t) (rad) between the x axis and the tether → first-point vector.

    Frames without a tracked point are filled by linear interpolation of α.
    """
    p = first_tracked_points(midlines_um) - np.asarray(tether_um, dtype=float)[None, :]
    ok = np.isfinite(p).all(axis=1)
    if ok.sum() < 2:
        raise InputError("fewer than two frames with a tracked head-end point")
    ang = np.full(len(p), np.nan)
    ang[ok] = np.unwrap(np.arctan2(p[ok, 1], p[ok, 0]))
    t = np.arange(len(p))
    return np.interp(t, t[ok], ang[ok])


def rotation_velocity(angle_rad: np.ndarray, *, fps: float, sigma_s: float = 1.0) -> np.ndarray:
    """Rotation velocity Ω(t) in Hz (revolutions per second, counter-clockwise positive).

    α(t) is smoothed with a Gaussian of standard deviation ``sigma_s`` (Methods: width
    1 s, which removes the wobble at the beat frequency) and differentiated. The ends are
    padded by point reflection (2 α_0 − α_k), which continues a steady rotation
    unchanged, so Ω has no artificial drop to zero near the ends.

    Parameters
    ----------
    angle_rad : ndarray, shape (T,)
        Unwrapped rotation angle.
    fps : float
        Frame rate, Hz.
    sigma_s : float
        Smoothing width, s.

    Returns
    -------
    ndarray, shape (T,), Hz
    """
    a = np.asarray(angle_rad, dtype=float)
    sigma = sigma_s * fps
    pad = min(len(a) - 1, int(4 * sigma + 0.5) + 2)  # kernel radius + the gradient stencil
    left = 2 * a[0] - a[1 : pad + 1][::-1]
    right = 2 * a[-1] - a[-pad - 1 : -1][::-1]
    ext = np.concatenate([left, a, right])
    # smooth, then differentiate: the normalised kernel keeps a steady rotation exact
    # (a truncated derivative-of-Gaussian kernel would scale it by ~0.9995)
    smooth = gaussian_filter1d(ext, sigma, order=0, mode="nearest")
    d = np.gradient(smooth)[pad : pad + len(a)]
    return d * fps / (2 * np.pi)
