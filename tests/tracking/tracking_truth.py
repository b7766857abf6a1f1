"""Helpers of the tracking tests: rendered recordings with known truth.

The truth is the renderer's input (:mod:`flagella.synthetic.microscope`), which draws the
prescribed midlines of :func:`flagella.synthetic.synthetic_recording`; nothing here comes
from the tracker.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.spatial import cKDTree

from flagella.synthetic import SyntheticBeat, synthetic_recording
from flagella.synthetic.microscope import default_origin_um, render_frames
from flagella.synthetic.waveforms import curvature_wave

PIXEL_UM = 0.34
FPS = 500.0
SHAPE = (300, 340)  # non-square on purpose (swapped axes would show)


def make_movie(duration_s=0.5, *, seed=0, shape=SHAPE, pixel_size_um=PIXEL_UM, beat=None,
               **render_kw):
    """Synthetic tethered cell and its rendered frames."""
    syn = synthetic_recording(beat or SyntheticBeat(), duration_s=duration_s, fps=FPS,
                              point_spacing_um=0.3, seed=seed)
    origin = default_origin_um(syn.midlines_true_um, syn.head_um, shape,
                               pixel_size_um=pixel_size_um)
    frames = render_frames(syn.midlines_true_um, syn.head_um, shape=shape,
                           pixel_size_um=pixel_size_um, origin_um=origin, seed=seed + 1,
                           **render_kw)
    return SimpleNamespace(syn=syn, origin=origin, frames=frames, pixel_size_um=pixel_size_um)


def dense_true_curve(true):
    """Arclengths (from −3 µm, every 0.005 µm) and points of a true midline (M, 2): the
    spline through it, extended straight back from the neck along its first tangent."""
    u = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(true, axis=0).T))])
    cs = CubicSpline(u, true)
    uu = np.arange(-3.0, u[-1] + 1e-9, 0.005)
    dense = cs(np.clip(uu, 0, None))
    t0 = cs(0.0, 1)
    t0 = t0 / np.linalg.norm(t0)
    back = uu < 0
    dense[back] = true[0] + uu[back, None] * t0
    return uu, dense


class Truth:
    """Dense true curves (extended straight back from the neck along the body axis)."""

    def __init__(self, syn):
        self.syn = syn
        self.curves = []
        for true in syn.midlines_true_um:
            uu, dense = dense_true_curve(true)
            self.curves.append((uu, dense, cKDTree(dense)))
        self.length_um = float(syn.beat.length_um)

    def project(self, t, pts):
        """Distance to the true curve of frame t and the true arclength of each point."""
        uu, _dense, tree = self.curves[t]
        d, j = tree.query(pts)
        return d, uu[j]

    def curvature(self, t, s_um):
        """The prescribed curvature (eq. S9) at arclengths s_um of frame t, 1/µm."""
        return curvature_wave(np.clip(s_um, 0, None), np.array([self.syn.time_s[t]]),
                              self.syn.beat)[0]


def tracking_metrics(result, movie):
    """Errors of a TrackingResult against the movie's truth (µm, 1/µm)."""
    truth = Truth(movie.syn)
    rec = result.recording
    mid = rec.midlines_um + movie.origin
    dists, starts, ends, head_err = [], [], [], []
    for t in range(rec.n_frames):
        m = mid[t][np.isfinite(mid[t]).all(axis=1)]
        if len(m) == 0:
            continue
        d, s = truth.project(t, m)
        dists.append(d)
        starts.append(s[0])
        ends.append(s[-1])
        head_err.append(np.hypot(*(rec.head_um[t] + movie.origin - movie.syn.head_um[t])))
    d_all = np.concatenate(dists)
    # curvature after the standard 0.9 µm resampling, three-point circles
    try:
        from flagella.analysis.curvature import curvature_three_point
        from flagella.analysis.resample import resample_midlines

        pts, _, _ = resample_midlines(mid, ds_um=0.9)
        kap = curvature_three_point(pts)
    except ImportError:  # pragma: no cover - analysis package not there yet
        pts, kap = _own_resample_curvature(mid)
    kerr = []
    for t in range(rec.n_frames):
        p = pts[t, 1:-1]
        ok = np.isfinite(p).all(axis=1) & np.isfinite(kap[t])
        if not ok.any():
            continue
        _, s = truth.project(t, p[ok])
        kerr.append(kap[t][ok] - truth.curvature(t, s))
    k_all = np.concatenate(kerr)
    tether_err = float(np.hypot(*(rec.tether_um + movie.origin - movie.syn.tether_um)))
    return SimpleNamespace(
        rms_um=float(np.sqrt(np.mean(d_all**2))), max_um=float(d_all.max()),
        start_s=np.array(starts), end_s=np.array(ends),
        tracked_length=np.array(ends) - np.array(starts), true_length=truth.length_um,
        head_err=np.array(head_err), curvature_rms=float(np.sqrt(np.mean(k_all**2))),
        tether_err=tether_err, tracked_fraction=result.n_tracked / rec.n_frames,
    )


def _own_resample_curvature(mid, ds=0.9):  # pragma: no cover - fallback
    t_n = mid.shape[0]
    out = []
    for t in range(t_n):
        m = mid[t][np.isfinite(mid[t]).all(axis=1)]
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(m, axis=0).T))])
        ss = np.arange(0, s[-1] + 1e-9, ds)
        out.append(np.stack([np.interp(ss, s, m[:, 0]), np.interp(ss, s, m[:, 1])], 1))
    n = max(len(o) for o in out)
    pts = np.full((t_n, n, 2), np.nan)
    for t, o in enumerate(out):
        pts[t, : len(o)] = o
    a = pts[:, 1:-1] - pts[:, :-2]
    b = pts[:, 2:] - pts[:, 1:-1]
    c = pts[:, 2:] - pts[:, :-2]
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    kap = 2 * cross / (np.hypot(*a.T).T * np.hypot(*b.T).T * np.hypot(*c.T).T)
    return pts, kap
