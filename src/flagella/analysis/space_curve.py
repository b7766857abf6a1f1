"""Curvature and torsion of 3D midlines along s, robust to tracking noise.

Method (local osculating planes): the points of each frame within a window of
``window_um`` of arclength (W points h apart, every W//2 points along s) are fitted with
a plane by principal components, eigenvalues λ1 ≥ λ2 ≥ λ3 and unit eigenvectors (tangent,
principal normal, binormal). No derivative of the positions is taken, so tracking noise
enters at its own size, not amplified by 1/h³ as in the Frenet–Serret formula
τ = (r′ × r″)·r‴/|r′ × r″|².

* **Curvature** κ ≥ 0 (1/µm): λ2, the variance across the chord, is that of a circular
  arc of curvature κ sampled at the window's arclength offsets (≈ κ² var(q²/2) for small
  κ; the exact relation of the arc is inverted), after the tracking noise's share is
  removed: noise of variance σx², σy², σz² per axis (estimated from the fourth differences
  along s, :func:`noise_per_axis`) adds Σ Nᵢ² σᵢ² to λ2, N the principal normal.
* **Torsion** τ (1/µm, positive for a right-handed helix): the rotation angle of the
  binormal (a director: sign-free) between neighbouring windows, about the tangent,
  divided by their distance. Undefined where a window is nearly straight (the plane is not
  fixed: √(λ3/λ2) > ``MAX_PLANARITY``), as at a planar beat's inflection points: NaN
  there. Its summary is the κ²-weighted median over the defined values
  (:func:`torsion_summary`).

Bias, measured on truths (``tests/analysis/test_space_curve.py``; window 6 µm, points
0.5 µm apart, isotropic noise σ): on a helix (κ = 0.206, τ = 0.246 1/µm) τ is +2.3 %
without noise and +2.7, +3.6, +2.9 % at σ = 0.05, 0.1, 0.2 µm; κ is −4.7 % (the torsion's
out-of-plane share of λ2) and −4.9, −5.7, −7.0 %. On a planar beat (|C| r.m.s. 0.088
1/µm, tilted 35°) the torsion median is 0.0000, +0.002, +0.010, +0.009 1/µm and κ
against |C(s, t)| has a mean error of −0.0005, −0.0014, −0.0021, +0.0007 1/µm and an
r.m.s. error of 0.002, 0.011, 0.023, 0.050 1/µm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flagella.errors import ParameterError

__all__ = ["SpaceCurve", "space_curve", "torsion_summary", "weighted_median",
           "window_planes", "noise_per_axis", "MAX_PLANARITY"]

#: A window whose √(λ3/λ2) exceeds this has no defined osculating plane (nearly straight).
MAX_PLANARITY = 0.5


@dataclass(frozen=True)
class SpaceCurve:
    """Curvature and torsion along s of every frame.

    Attributes
    ----------
    s_curvature_um : ndarray, shape (K,), µm
        Centres of the windows.
    curvature_per_um : ndarray, shape (T, K), 1/µm (≥ 0)
    s_torsion_um : ndarray, shape (K − 1,), µm
        Midpoints between neighbouring windows.
    torsion_per_um : ndarray, shape (T, K − 1), 1/µm
        NaN where either window has no defined plane.
    window_um : float
        Arclength of a window, µm.
    noise_um : ndarray, shape (3,), µm
        Tracking noise per axis (x, y, z) removed from the curvature.
    """

    s_curvature_um: np.ndarray
    curvature_per_um: np.ndarray
    s_torsion_um: np.ndarray
    torsion_per_um: np.ndarray
    window_um: float
    noise_um: np.ndarray


def noise_per_axis(points_um: np.ndarray) -> np.ndarray:
    """Standard deviation (µm) of white tracking noise on each axis, from the fourth
    differences along s (70 σ² for white noise; a smooth midline's are O(h⁴) smaller):
    σ = median |Δ⁴x| / (0.6745 √70), shape (3,)."""
    d4 = np.diff(np.asarray(points_um, float), n=4, axis=1)
    return np.nanmedian(np.abs(d4), axis=(0, 1)) / (0.6745 * np.sqrt(70.0))


def _arc_variance_inverse(q: np.ndarray, lam2: np.ndarray) -> np.ndarray:
    """κ (1/µm) of the circular arc, sampled at arclength offsets q, whose variance across
    its chord is ``lam2`` (µm²): the exact relation tabulated and inverted."""
    width = float(q[-1] - q[0])
    k = np.linspace(0.0, 1.5 * np.pi / width, 400)  # monotonic up to κ w ≈ 1.5π
    x = np.sin(k[:, None] * q[None, :]) / np.where(k > 0, k, 1.0)[:, None]
    y = (1 - np.cos(k[:, None] * q[None, :])) / np.where(k > 0, k, 1.0)[:, None]
    x[0], y[0] = q, 0.0
    pts = np.stack([x, y], axis=-1)
    pts = pts - pts.mean(axis=1, keepdims=True)
    cov = np.einsum("kqi,kqj->kij", pts, pts) / len(q)
    v = np.linalg.eigvalsh(cov)[:, 0]
    return np.interp(lam2, v, k)


def window_planes(points_um: np.ndarray, width: int, step: int
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Principal components of the points in windows of ``width`` columns every ``step``.

    Returns
    -------
    eigenvalues : ndarray, shape (T, K, 3), µm², ascending
    eigenvectors : ndarray, shape (T, K, 3, 3), columns in the order of the eigenvalues
    starts : ndarray, shape (K,)
        First column of each window.
    """
    p = np.asarray(points_um, dtype=float)
    n_t, m, _ = p.shape
    starts = np.arange(0, m - width + 1, step)
    cs = np.concatenate([np.zeros((n_t, 1, 3)), np.cumsum(p, axis=1)], axis=1)
    outer = p[..., :, None] * p[..., None, :]
    co = np.concatenate([np.zeros((n_t, 1, 3, 3)), np.cumsum(outer, axis=1)], axis=1)
    mean = (cs[:, starts + width] - cs[:, starts]) / width
    cov = ((co[:, starts + width] - co[:, starts]) / width
           - mean[..., :, None] * mean[..., None, :])
    ev, vec = np.linalg.eigh(cov)
    return ev, vec, starts


def space_curve(points_um: np.ndarray, s_um: np.ndarray, *,
                window_um: float = 6.0) -> SpaceCurve:
    """Curvature and torsion of 3D curves sampled evenly in arclength (see module).

    Parameters
    ----------
    points_um : ndarray, shape (T, M, 3), µm
        No NaN (fill gaps first).
    s_um : ndarray, shape (M,), µm
        Evenly spaced arclengths.
    window_um : float, µm
        Arclength of a window (at least 5 points are used).
    """
    p = np.asarray(points_um, dtype=float)
    s = np.asarray(s_um, dtype=float)
    if p.ndim != 3 or p.shape[2] != 3 or p.shape[1] != len(s):
        raise ParameterError(f"points must have shape (T, M = {len(s)}, 3), got {p.shape}")
    if not np.isfinite(p).all():
        raise ParameterError("points for curvature and torsion must have no NaN")
    h = float(s[1] - s[0])
    width = max(5, 2 * int(round(window_um / h / 2)) + 1)
    step = width // 2
    if width + step > len(s):
        raise ParameterError(f"the window ({width} points, {window_um:g} µm) needs a curve "
                             f"of at least {width + step} points, got {len(s)}")
    ev, vec, starts = window_planes(p, width, step)
    q = (np.arange(width) - (width - 1) / 2) * h
    sigma = noise_per_axis(p)
    lam2 = np.maximum(ev[..., 1] - (vec[..., 1] ** 2 * sigma**2).sum(axis=-1), 0.0)
    kappa = _arc_variance_inverse(q, lam2)
    planar = np.sqrt(np.maximum(ev[..., 0], 0.0) / np.maximum(ev[..., 1], 1e-300))
    b = vec[..., 0]  # binormal (a director)
    tan = vec[..., 2]
    chord = p[:, starts + width - 1] - p[:, starts]
    tan = tan * np.sign((tan * chord).sum(axis=-1))[..., None]  # along +s
    a, c = b[:, :-1], b[:, 1:]
    t = tan[:, :-1] + tan[:, 1:]
    t /= np.linalg.norm(t, axis=-1, keepdims=True)
    ang = np.arctan2((np.cross(a, c) * t).sum(axis=-1), (a * c).sum(axis=-1))
    ang = (ang + np.pi / 2) % np.pi - np.pi / 2  # a director turns by less than π/2
    tau = ang / (step * h)
    tau[~((planar[:, :-1] <= MAX_PLANARITY) & (planar[:, 1:] <= MAX_PLANARITY))] = np.nan
    centres = s[starts + width // 2]
    return SpaceCurve(s_curvature_um=centres, curvature_per_um=kappa,
                      s_torsion_um=0.5 * (centres[:-1] + centres[1:]), torsion_per_um=tau,
                      window_um=(width - 1) * h, noise_um=sigma)


def weighted_median(values: np.ndarray, weights: np.ndarray) -> float:
    """Median of ``values`` with non-negative ``weights`` (NaN values ignored)."""
    v = np.asarray(values, float).ravel()
    w = np.asarray(weights, float).ravel()
    ok = np.isfinite(v) & np.isfinite(w) & (w > 0)
    if not ok.any():
        return float("nan")
    v, w = v[ok], w[ok]
    o = np.argsort(v)
    c = np.cumsum(w[o])
    return float(v[o][np.searchsorted(c, 0.5 * c[-1])])


def torsion_summary(sc: SpaceCurve) -> dict:
    """κ²-weighted median torsion, its interquartile range, the fraction of (s, t) where it
    is defined, and the median 3D curvature."""
    tau = sc.torsion_per_um
    kap = 0.5 * (sc.curvature_per_um[:, :-1] + sc.curvature_per_um[:, 1:])
    ok = np.isfinite(tau)
    lo, hi = (np.percentile(tau[ok], [25, 75]) if ok.any() else (np.nan, np.nan))
    return {"torsion_median_per_um": weighted_median(tau, np.where(ok, kap**2, 0.0)),
            "torsion_iqr_per_um": [float(lo), float(hi)],
            "torsion_defined_fraction": float(ok.mean()),
            "curvature_3d_median_per_um": float(np.median(sc.curvature_per_um)),
            "window_um": sc.window_um}
