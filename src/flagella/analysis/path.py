"""The swimming path: the beat-averaged path and its curvature (and torsion) over time.

* **Beat-averaged path** (:func:`beat_averaged_path`): the mean of the head's positions over
  one whole beat centred on each frame, ∫ r dt / Δt between the times where the beat phase
  is θ(t) ∓ π (linear between frames). For a periodic beat this removes the beat's wiggle
  (every harmonic of f) exactly, whatever the frame rate; within half a beat of either end
  of the recording it is NaN. Without a beat phase, a boxcar of one period at ``beat_hz``.
* **Curvature over time** (:func:`path_curvature_series`): of the beat-averaged path averaged
  once more over a beat (a two-beat triangular kernel against the noise the derivatives
  amplify), from
  its velocity and acceleration (fourth-order central differences): in the x-y plane the
  signed κ = (x′y″ − y′x″)/|v|³ (counter-clockwise positive, the recording's own frame),
  in 3D the curvature and torsion of local osculating planes
  (:func:`flagella.analysis.space_curve.space_curve`, one implementation for flagellum and
  path) of the path resampled along its arclength, windows as long as the path of
  ``window_beats`` beats (third derivatives of a tracked path are noise).
* **Mean path curvature** (:func:`mean_path_curvature`): the total turning of the
  beat-averaged path's direction over its length, the direction at each end that of the
  chord over one beat (the simulator's definition,
  :func:`flagella.simulation.observables.path_curvature`, which samples one point per
  beat), with a 95 % interval from blocks of whole beats (Student-t over the blocks'
  turning/length; none with fewer than three blocks).

Units: µm, s; curvature and torsion 1/µm.
"""

from __future__ import annotations

import numpy as np

from flagella.errors import InputError

__all__ = ["beat_averaged_path", "path_curvature_series", "mean_path_curvature",
           "whole_beats", "central_derivative"]


def whole_beats(phase_rad: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) frame of each whole beat of an increasing beat phase (rad)."""
    th = np.maximum.accumulate(np.asarray(phase_rad, float) - phase_rad[0])
    k = np.floor(th / (2 * np.pi)).astype(int)
    edges = np.flatnonzero(np.diff(k) > 0) + 1
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:], strict=True)]


def _monotone(phase_rad: np.ndarray) -> np.ndarray:
    """The phase held where it steps back (noise in a weak beat), strictly increasing."""
    th = np.maximum.accumulate(np.asarray(phase_rad, float))
    if not np.isfinite(th).all() or th[-1] <= th[0]:
        raise InputError("the beat phase must be finite and advance")
    return th + 1e-9 * np.arange(len(th))


def beat_averaged_path(position_um: np.ndarray, *, fps: float,
                       phase_rad: np.ndarray | None = None,
                       beat_hz: float | None = None) -> np.ndarray:
    """Mean position over one beat centred on each frame (see module docstring).

    Parameters
    ----------
    position_um : ndarray, shape (T, D), µm
        No NaN.
    fps : float, Hz
    phase_rad : ndarray, shape (T,), optional
        The beat phase θ(t) (2π per beat; held where it steps back).
    beat_hz : float, optional
        Used when no phase is given.

    Returns
    -------
    ndarray, shape (T, D), µm; NaN within half a beat of the ends.
    """
    x = np.asarray(position_um, float)
    n = len(x)
    if not np.isfinite(x).all():
        raise InputError("the head path for the beat average must have no NaN")
    if phase_rad is None:
        if not (beat_hz and beat_hz > 0):
            raise InputError("a beat phase or a beat frequency is needed for the average path")
        phase_rad = 2 * np.pi * float(beat_hz) * np.arange(n) / fps
    th = _monotone(phase_rad)
    idx = np.arange(n, dtype=float)
    cum = np.concatenate([np.zeros((1, x.shape[1])),
                          np.cumsum(0.5 * (x[1:] + x[:-1]), axis=0)])
    lo = np.interp(th - np.pi, th, idx, left=np.nan, right=np.nan)
    hi = np.interp(th + np.pi, th, idx, left=np.nan, right=np.nan)
    ok = np.isfinite(lo) & np.isfinite(hi) & (th - np.pi >= th[0]) & (th + np.pi <= th[-1])
    out = np.full_like(x, np.nan)
    for i in range(x.shape[1]):
        c_lo = np.interp(lo[ok], idx, cum[:, i])
        c_hi = np.interp(hi[ok], idx, cum[:, i])
        out[ok, i] = (c_hi - c_lo) / (hi[ok] - lo[ok])
    return out


def central_derivative(x: np.ndarray, fps: float) -> np.ndarray:
    """d/dt along axis 0: fourth-order central differences inside, second order at the
    two frames at each end; NaN propagates."""
    x = np.asarray(x, float)
    d = np.full_like(x, np.nan)
    if len(x) >= 3:
        d[1:-1] = (x[2:] - x[:-2]) * (fps / 2)
    if len(x) >= 5:
        d[2:-2] = (8.0 * (x[3:-1] - x[1:-3]) - (x[4:] - x[:-4])) * (fps / 12.0)
    return d


def path_curvature_series(path_um: np.ndarray, fps: float, *,
                          beat_hz: float | None = None, window_beats: float = 2.0) -> dict:
    """Curvature (and torsion, 3D) of a smooth path over time.

    Parameters
    ----------
    path_um : ndarray, shape (T, 2) or (T, 3), µm (NaN allowed)
    fps : float, Hz
    beat_hz : float, optional
        Beat frequency: the 3D windows span the path of ``window_beats`` beats.

    Returns
    -------
    dict
        ``curvature_xy_per_um`` (T,) signed in the x-y plane, ``speed_um_per_s`` (T,); with
        3D input and ``beat_hz`` also ``curvature_3d_per_um`` and ``torsion_per_um`` (T,).
    """
    p = np.asarray(path_um, float)
    v = central_derivative(p, fps)
    a = central_derivative(v, fps)
    sp2 = (v[:, :2] ** 2).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = {"curvature_xy_per_um": (v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]) / sp2**1.5,
               "speed_um_per_s": np.linalg.norm(v, axis=1)}
    if p.shape[1] == 3 and beat_hz:
        out.update(_space_series(p, fps, float(beat_hz), window_beats))
    return out


def _space_series(p: np.ndarray, fps: float, beat_hz: float, window_beats: float) -> dict:
    """3D curvature and torsion of a path by local planes along its arclength, over time."""
    from flagella.analysis.space_curve import space_curve

    nan = np.full(len(p), np.nan)
    ok = np.flatnonzero(np.isfinite(p).all(axis=1))
    if len(ok) < 10:
        return {"curvature_3d_per_um": nan, "torsion_per_um": nan.copy()}
    q = p[ok]
    arc = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))]
    win = float(np.interp(window_beats * fps / beat_hz, np.arange(len(arc)), arc))
    h = win / 10
    if not (h > 0) or arc[-1] < 2 * win:
        return {"curvature_3d_per_um": nan, "torsion_per_um": nan.copy()}
    grid = np.arange(0.0, arc[-1], h)
    pts = np.stack([np.interp(grid, arc, q[:, i]) for i in range(3)], axis=1)
    sc = space_curve(pts[None], grid, window_um=win)
    t_of = np.interp(grid, arc, ok.astype(float))
    kap = nan.copy()
    tau = nan.copy()
    tc = np.interp(sc.s_curvature_um, grid, t_of)
    tt = np.interp(sc.s_torsion_um, grid, t_of)
    frames = np.arange(len(p), dtype=float)
    inside = (frames >= tc[0]) & (frames <= tc[-1])
    kap[inside] = np.interp(frames[inside], tc, sc.curvature_per_um[0])
    tv = sc.torsion_per_um[0]
    if np.isfinite(tv).sum() >= 2:
        f = np.isfinite(tv)
        ins = (frames >= tt[f][0]) & (frames <= tt[f][-1])
        tau[ins] = np.interp(frames[ins], tt[f], tv[f])
    return {"curvature_3d_per_um": kap, "torsion_per_um": tau}


def _turning(p: np.ndarray, span: int) -> tuple[float, float]:
    """(signed turning (rad) between the path's directions at its two ends, path length
    (µm) between the midpoints of those directions' chords) of a polyline in x-y; each end
    direction is the chord over ``span`` samples (one beat: a single step's direction is
    noise)."""
    span = 2 * int(max(1, min(span, (len(p) - 1) // 3)) // 2)  # even: chord midpoints
    if span < 2 or len(p) < 3 * span + 1:
        return float("nan"), float("nan")
    d0, d1 = p[span] - p[0], p[-1] - p[-1 - span]
    step = np.linalg.norm(np.diff(p, axis=0), axis=1)
    d = np.diff(p, axis=0)
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))  # follows the turning between the ends
    a0, a1 = np.arctan2(d0[1], d0[0]), np.arctan2(d1[1], d1[0])
    a0 += 2 * np.pi * np.round((ang[span // 2] - a0) / (2 * np.pi))
    a1 += 2 * np.pi * np.round((ang[-1 - span // 2] - a1) / (2 * np.pi))
    length = float(np.sum(step[span // 2: len(step) - span // 2]))
    return float(a1 - a0), length


def mean_path_curvature(path_um: np.ndarray, phase_rad: np.ndarray, *,
                        block_beats: int = 2, level: float = 0.95) -> dict:
    """Mean signed curvature (x-y) of the beat-averaged path and its interval.

    Returns
    -------
    dict
        ``path_curvature_per_um``, ``path_curvature_ci95_per_um`` (None with fewer than 3
        blocks), ``path_length_um``, ``n_blocks``, ``block_beats``.
    """
    from scipy.special import stdtrit  # Student's t quantile

    p = np.asarray(path_um, float)[:, :2]
    ok = np.isfinite(p).all(axis=1)
    beats = [(a, b) for a, b in whole_beats(phase_rad) if ok[a] and ok[b]]
    span = int(np.median([b - a for a, b in beats])) if beats else 1
    turn, length = (_turning(p[ok], span) if ok.sum() >= 4 else (float("nan"), float("nan")))
    if not (np.isfinite(turn) and length > 0):
        return {"path_curvature_per_um": None, "path_curvature_ci95_per_um": None,
                "path_length_um": None, "n_blocks": 0, "block_beats": block_beats}
    blocks = [(beats[i][0], beats[i + block_beats - 1][1])
              for i in range(0, len(beats) - block_beats + 1, block_beats)]
    vals = []
    for a, b in blocks:
        tb, lb = _turning(p[a:b + 1], span // 2)
        if np.isfinite(tb) and lb > 0:
            vals.append(tb / lb)
    ci = None
    if len(vals) >= 3:  # centred on the whole path's value, spread of the blocks
        se = float(np.std(vals, ddof=1) / np.sqrt(len(vals)))
        q = float(stdtrit(len(vals) - 1, 0.5 + level / 2))
        ci = [turn / length - q * se, turn / length + q * se]
    return {"path_curvature_per_um": turn / length if length > 0 else None,
            "path_curvature_ci95_per_um": ci, "path_length_um": length,
            "n_blocks": len(vals), "block_beats": block_beats}
