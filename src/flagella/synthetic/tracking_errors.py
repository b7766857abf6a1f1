"""Tracking errors against a synthetic recording's ground truth.

It lives in ``synthetic`` (above ``tracking`` and ``analysis``, see docs/architecture.md,
"Layers") because it needs the synthetic truth and the analysis' resampling and curvature.

Used by the error table (``scripts/tracking_error_table.py``) and the benchmark; the tests
carry their own, independent copy of these measurements.

Distances are from each tracked point to the true midline (densely interpolated, and
extended 3 µm straight back from the neck along the body axis, where the head sits). The
curvature error compares the three-point curvature of the tracked midline resampled every
0.9 µm (the paper's protocol) with the prescribed curvature (eq. S9) at the true arclength
of each resampled point.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial import cKDTree

from flagella.analysis.curvature import curvature_three_point
from flagella.analysis.resample import resample_midlines
from flagella.synthetic.waveforms import curvature_wave

__all__ = ["compare_to_truth", "distances_to_truth", "true_curve"]


def true_curve(true_um: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A true midline, dense: arclengths (from −3 µm, every 0.005 µm) and points (the
    spline through ``true_um``, (M, 2) µm, extended 3 µm straight back from its first
    point along its tangent, where the neck and head are)."""
    u = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(true_um, axis=0).T))])
    cs = CubicSpline(u, true_um)
    uu = np.arange(-3.0, u[-1] + 1e-9, 0.005)
    dense = cs(np.clip(uu, 0, None))
    t0 = cs(0.0, 1)
    t0 = t0 / np.linalg.norm(t0)
    dense[uu < 0] = true_um[0] + uu[uu < 0, None] * t0
    return uu, dense


def distances_to_truth(mid_um: np.ndarray, truth_um: np.ndarray, *,
                       frames=None) -> list[np.ndarray]:
    """Distances (µm) of each frame's tracked points to its :func:`true_curve`.

    Parameters
    ----------
    mid_um, truth_um : ndarray, shape (T, N, 2) and (T, M, 2), µm, in the same frame
    frames : iterable of int, optional
        Default every frame.

    Returns
    -------
    list of ndarray
        One per frame asked (empty where the frame is not tracked or its truth is not
        finite).
    """
    out = []
    for t in range(len(mid_um)) if frames is None else frames:
        m = mid_um[t][np.isfinite(mid_um[t]).all(axis=1)]
        true = truth_um[t]
        if not len(m) or not np.isfinite(true).all():
            out.append(np.empty(0))
            continue
        out.append(cKDTree(true_curve(true)[1]).query(m)[0])
    return out


def _curvature_09(mid_um: np.ndarray):
    """The midlines resampled every 0.9 µm and their three-point curvature (1/µm)."""
    pts, _, _ = resample_midlines(mid_um, ds_um=0.9)
    return pts, curvature_three_point(pts)


def compare_to_truth(result, synthetic, *, origin_um, frames=None) -> dict:
    """Errors of a tracking result against the synthetic recording it was rendered from.

    Parameters
    ----------
    result : TrackingResult
    synthetic : flagella.synthetic.SyntheticRecording
        The truth (``midlines_true_um``, ``head_um``, ``tether_um``, ``beat``).
    origin_um : ndarray, shape (2,), µm
        The renderer's ``origin_um`` (tracked coordinates + origin = scene coordinates).
    frames : array of int, optional
        Frames to evaluate (default all).

    Returns
    -------
    dict
        ``tracked_fraction``, ``midline_rms_um``, ``midline_p99_um``,
        ``length_fraction_min``, ``length_fraction_median``, ``curvature_rms_per_um``,
        ``head_rms_um``, ``head_p99_um``, ``tether_error_um``.
    """
    rec = result.recording
    origin = np.asarray(origin_um, float)
    mid = rec.midlines_um + origin
    idx = np.arange(rec.n_frames) if frames is None else np.asarray(frames)
    pts09, kap = _curvature_09(mid[idx])
    dists, lengths, head_err, kerr = [], [], [], []
    length_true = float(synthetic.beat.length_um)
    for k, t in enumerate(idx):
        uu, dense = true_curve(synthetic.midlines_true_um[t])
        tree = cKDTree(dense)
        m = mid[t][np.isfinite(mid[t]).all(axis=1)]
        if len(m) == 0:
            continue
        d, j = tree.query(m)
        dists.append(d)
        lengths.append((uu[j[-1]] - uu[j[0]]) / length_true)
        head_err.append(float(np.hypot(*(rec.head_um[t] + origin - synthetic.head_um[t]))))
        p = pts09[k, 1:-1]
        ok = np.isfinite(p).all(axis=1) & np.isfinite(kap[k])
        if ok.any():
            _, jj = tree.query(p[ok])
            s_true = np.clip(uu[jj], 0, None)
            c_true = curvature_wave(s_true, np.array([synthetic.time_s[t]]), synthetic.beat)[0]
            kerr.append(kap[k][ok] - c_true)
    if not dists:
        return {"tracked_fraction": 0.0}
    d_all = np.concatenate(dists)
    k_all = np.concatenate(kerr) if kerr else np.array([np.nan])
    h = np.array(head_err)
    tether = (np.hypot(*(rec.tether_um + origin - synthetic.tether_um))
              if rec.tether_um is not None else np.nan)
    return {
        "tracked_fraction": float(np.isfinite(rec.midlines_um[idx]).all(axis=2).any(axis=1)
                                  .mean()),
        "midline_rms_um": float(np.sqrt(np.mean(d_all**2))),
        "midline_p99_um": float(np.percentile(d_all, 99)),
        "length_fraction_min": float(np.min(lengths)),
        "length_fraction_median": float(np.median(lengths)),
        "curvature_rms_per_um": float(np.sqrt(np.nanmean(k_all**2))),
        "head_rms_um": float(np.sqrt(np.mean(h**2))),
        "head_p99_um": float(np.percentile(h, 99)),
        "tether_error_um": float(tether),
    }
