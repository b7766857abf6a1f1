"""Signed curvature of a sampled curve (Methods, "Flagellar curvature")."""

from __future__ import annotations

import numpy as np

__all__ = ["curvature_three_point", "tangent_angle"]


def curvature_three_point(points: np.ndarray) -> np.ndarray:
    """Signed curvature from the circle through three contiguous points.

    For points p0, p1, p2 with a = p1 − p0, b = p2 − p1 and c = p2 − p0 the circle through
    them has curvature ``2 (a × b) / (|a| |b| |c|)``; the sign of the cross product makes
    it positive for counter-clockwise (left) bends, negative for clockwise ones.

    Parameters
    ----------
    points : ndarray, shape (..., M, 2), µm
        Points along the curve (e.g. resampled every 0.9 µm). NaN propagates.

    Returns
    -------
    ndarray, shape (..., M − 2), 1/µm
        Curvature at the interior points ``1 … M − 2``.

    Examples
    --------
    A counter-clockwise circle of radius 2 µm has curvature +0.5 1/µm:

    >>> import numpy as np
    >>> th = np.linspace(0, 1, 5)
    >>> pts = 2 * np.stack([np.cos(th), np.sin(th)], axis=-1)
    >>> np.round(curvature_three_point(pts), 12).tolist()
    [0.5, 0.5, 0.5]
    """
    p = np.asarray(points, dtype=float)
    a = p[..., 1:-1, :] - p[..., :-2, :]
    b = p[..., 2:, :] - p[..., 1:-1, :]
    c = p[..., 2:, :] - p[..., :-2, :]
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    norm = np.hypot(a[..., 0], a[..., 1]) * np.hypot(b[..., 0], b[..., 1])
    norm *= np.hypot(c[..., 0], c[..., 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        return 2.0 * cross / norm


def tangent_angle(points: np.ndarray) -> np.ndarray:
    """Unwrapped angle (rad) of the chord between consecutive points, shape (..., M − 1)."""
    p = np.asarray(points, dtype=float)
    d = np.diff(p, axis=-2)
    return np.unwrap(np.arctan2(d[..., 1], d[..., 0]), axis=-1)
