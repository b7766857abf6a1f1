"""Real beat shapes: curvature kymographs of tethered human sperm (Gong et al. 2019, same
laboratory as the paper), integrated into midlines (eq. S10), rendered and tracked. The
truth is the kymograph itself; its end-piece bends reach 0.39 1/µm."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline
from scipy.spatial import cKDTree

from flagella.synthetic.microscope import default_origin_um, render_frames
from flagella.synthetic.waveforms import shapes_from_curvature
from flagella.tracking import track_frames

DATA = Path(os.environ.get("FLAGELLA_DATA",
                           Path(__file__).resolve().parents[2] / ".." / "shared" / "data"))
KYMO = DATA / "human_tethered" / "Skeletonexpnt004Cell1" / "curvature.npy"


@pytest.mark.data
def test_tracking_real_beat_shapes():
    if not KYMO.exists():
        pytest.skip(f"real data not found at {KYMO} (set FLAGELLA_DATA)")
    c = np.load(KYMO)[:250]  # 0.5 s at 500 frames/s, 30 points 0.9 µm apart
    n_t = len(c)
    s_src = np.arange(c.shape[1]) * 0.9
    s_f = np.arange(0, s_src[-1] + 1e-9, 0.05)
    c_f = CubicSpline(s_src, c, axis=1)(s_f)
    ang = np.concatenate([np.zeros((n_t, 1)),
                          np.cumsum(0.5 * (c_f[:, 1:] + c_f[:, :-1]) * 0.05, axis=1)], axis=1)
    body = np.full(n_t, 0.4)
    axis = np.stack([np.cos(body), np.sin(body)], axis=1)
    mid = shapes_from_curvature(ang, s_f, 5.0 * axis, body)  # neck 5 µm from the tether
    head = 2.5 * axis
    shape = (220, 260)
    origin = default_origin_um(mid[:, ::6], head, shape)
    frames = render_frames(mid[:, ::6], head, shape=shape, origin_um=origin, seed=2)
    res = track_frames(frames, pixel_size_um=0.34, fps=500.0)
    assert res.n_tracked >= 0.99 * n_t
    from flagella.analysis.curvature import curvature_three_point
    from flagella.analysis.resample import resample_midlines

    tracked = res.recording.midlines_um + origin
    pts, _, _ = resample_midlines(tracked, ds_um=0.9)
    kap = curvature_three_point(pts)
    d_all, k_err = [], []
    for t in range(n_t):
        tree = cKDTree(mid[t])
        m = tracked[t][np.isfinite(tracked[t]).all(axis=1)]
        d_all.append(tree.query(m)[0])
        p = pts[t, 1:-1]
        ok = np.isfinite(p).all(axis=1) & np.isfinite(kap[t])
        k_err.append(kap[t][ok] - c_f[t, tree.query(p[ok])[1]])
    d = np.concatenate(d_all)
    k = np.concatenate(k_err)
    assert np.sqrt(np.mean(d**2)) <= 0.1
    assert np.sqrt(np.mean(k**2)) <= 0.025  # the signal's own RMS is 0.11 1/µm
