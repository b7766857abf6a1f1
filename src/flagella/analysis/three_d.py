"""The 3D waveform: registration, the beat plane, rolling, and the beat in its own plane.

From a 3D :class:`~flagella.io.recording.Recording` (x, y per point and the depth ``z_um``)
:func:`three_d_geometry` computes, frame by frame:

1. **Registered points** on an even arclength grid from the head end (a SpermQ table's
   own columns, ``meta["point_s_um"]``, else each frame resampled along its chord length);
   interior gaps up to ``max_interp_um`` bridged along s; the range tracked in
   ``min_coverage`` of the frames kept; what is still missing filled by linear interpolation
   in time, in the frame translated to the head (the cell swims ~1 µm per frame).
2. **The beat plane** of each frame: principal components of the points whose depth is
   trusted; the normal n (the smallest component) smoothed over ``plane_frames`` frames as
   a director (the weighted mean of n nᵀ, so its sign ambiguity does not matter and a plane
   turning at a steady rate is not lagged; its sign is then kept continuous in time, z ≥ 0
   at the first frame), the **planarity** √(λ3/λ2), the **tilt** against the optical axis
   arccos|n_z| (0°: the focal plane), and the **out-of-plane** distance of every trusted
   point.
3. **Rolling**: the angle ρ(t) of n about the swimming direction (−the long axis, tip →
   head), from the "up" direction ẑ made perpendicular to it, as a director (unwrapped in
   2ρ), right-handed: positive rolling is counter-clockwise seen from ahead of the cell.
4. **The beat in its own plane**: every point in the coordinates of its frame's plane, by
   least squares with the depth weighted 1/``z_noise_ratio``² against x, y (points without
   a trusted depth are put in the plane through their x, y alone where the plane is not
   edge-on, |n_z| ≥ ``MIN_NZ``), translated to the head and turned so that the first
   ``HEAD_AXIS_UM`` of the flagellum lie along +x: the head frame, which rolls with the
   cell, so a beat at f seen from above as lines at f ± f_roll is at f here.
5. **Curvature and torsion** along s of the trusted points
   (:mod:`flagella.analysis.space_curve`).

:func:`three_d_summary` then adds, given the beat phase of the in-plane analysis, the beat
plane per beat and the mean rolling rate with its interval (or why it is not resolvable).
The whole 2D analysis (curvature, C0/C1/C2 along s, φ, wavelengths, modes) is that of
:func:`beat_plane_recording` by :func:`flagella.analysis.pipeline.analyze`.

Units: µm, s, Hz, rad (degrees where the name says so).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flagella.analysis.kymograph import fill_gaps_in_time
from flagella.analysis.path import whole_beats
from flagella.analysis.space_curve import MAX_PLANARITY, SpaceCurve, space_curve
from flagella.errors import InputError
from flagella.io.recording import Recording

__all__ = ["ThreeDGeometry", "three_d_geometry", "three_d_summary", "beat_plane_recording",
           "beat_plane", "rolling_rate", "MIN_NZ", "HEAD_AXIS_UM", "MAX_ROLL_STEP_RAD"]

#: Points without a trusted depth are placed in the plane through their (x, y) only where
#: |n_z| (the cosine of the tilt) is at least this (tilt ≤ 66°; the x, y error grows as
#: 1/|n_z|).
MIN_NZ = 0.4
#: The head axis: the chord of the first this many µm of the flagellum.
HEAD_AXIS_UM = 4.0
#: A rolling angle that changes by more than this between frames (rad) is not followed.
MAX_ROLL_STEP_RAD = np.radians(30.0)


@dataclass(frozen=True)
class ThreeDGeometry:
    """The registered 3D midlines and their beat plane, frame by frame.

    Attributes
    ----------
    s_um : ndarray, shape (M,), µm
        Arclength of the analysed columns from the head end.
    points_um : ndarray, shape (T, M, 3), µm
        Lab positions, gaps filled; z outside the trusted range reconstructed from the
        plane (NaN where the plane is edge-on).
    measured : ndarray, shape (T, M), bool
        x, y tracked (not filled) at that frame and column.
    z_columns : ndarray of int
        Columns whose depth is trusted (used for the plane, torsion, out-of-plane).
    normal, axis, lateral : ndarray, shape (T, 3)
        Beat-plane normal n, long axis a1 (head → tip) and a2 = n × a1.
    planarity : ndarray, shape (T,)
        √(λ3/λ2) of the plane fit (0: planar).
    tilt_deg : ndarray, shape (T,)
        Angle between the beat plane and the focal (x-y) plane, degrees.
    roll_angle_rad : ndarray, shape (T,)
        Rolling angle ρ(t), unwrapped (a director: defined modulo π, followed continuously).
    roll_defined : ndarray, shape (T,), bool
        The plane is defined (planarity ≤ MAX_PLANARITY).
    out_of_plane_um : ndarray, shape (T, len(z_columns)), µm
        Signed distance of the trusted points from their frame's plane.
    plane_um : ndarray, shape (T, M, 2), µm
        The midlines in the head frame of their beat plane.
    head_um : ndarray, shape (T, 3), µm
        Lab position of the first point (the head end).
    space : SpaceCurve
        Curvature and torsion along s of the trusted points.
    filled_fraction : float
        Fraction of (frame, column) positions filled in time.
    reconstructed_fraction : float
        Fraction of positions without a trusted depth, put in the plane through x, y.
    notes : list of str
    """

    s_um: np.ndarray
    points_um: np.ndarray
    measured: np.ndarray
    z_columns: np.ndarray
    normal: np.ndarray
    axis: np.ndarray
    lateral: np.ndarray
    planarity: np.ndarray
    tilt_deg: np.ndarray
    roll_angle_rad: np.ndarray
    roll_defined: np.ndarray
    out_of_plane_um: np.ndarray
    plane_um: np.ndarray
    head_um: np.ndarray
    space: SpaceCurve
    filled_fraction: float
    reconstructed_fraction: float
    notes: list = field(default_factory=list)


def _fill_along_s(a: np.ndarray, h: float, max_gap_um: float) -> None:
    """Bridge interior NaN runs of at most ``max_gap_um`` along axis 1, linearly, in place."""
    ok = np.isfinite(a)
    idx = np.arange(a.shape[1])
    first = np.where(ok.any(axis=1), np.argmax(ok, axis=1), a.shape[1])
    last = np.where(ok.any(axis=1), a.shape[1] - 1 - np.argmax(ok[:, ::-1], axis=1), -1)
    inside = ~ok & (idx > first[:, None]) & (idx < last[:, None])
    for t in np.flatnonzero(inside.any(axis=1)):  # frames with an interior gap only
        good = np.flatnonzero(ok[t])
        d = np.diff(good)
        for g in np.flatnonzero((d > 1) & ((d - 1) * h <= max_gap_um + 1e-9)):
            i, j = good[g], good[g + 1]
            w = (np.arange(i + 1, j) - i) / (j - i)
            a[t, i + 1:j] = (1 - w) * a[t, i] + w * a[t, j]


def _even_grid(rec: Recording) -> tuple[np.ndarray, np.ndarray]:
    """Positions (T, N, 3) on an even arclength grid from the head end, and that grid."""
    p = rec.positions_3d_um
    s = rec.meta.get("point_s_um")
    if s is not None and len(s) == p.shape[1]:
        s = np.asarray(s, dtype=float)
        h = np.diff(s)
        if len(s) >= 3 and np.ptp(h) <= max(2e-3, 0.01 * float(h.mean())):
            return p.copy(), s - s[0]
    xy_ok = np.isfinite(p[..., :2]).all(axis=-1)
    seg = np.linalg.norm(np.diff(np.where(np.isfinite(p), p, 0.0), axis=1), axis=-1)
    h = float(np.nanmedian(np.where(xy_ok[:, 1:] & xy_ok[:, :-1], seg, np.nan)))
    if not np.isfinite(h) or h <= 0:
        raise InputError(f"{rec.source}: cannot find the point spacing of the 3D midlines")
    out = np.full_like(p, np.nan)
    for t in np.flatnonzero(xy_ok.sum(axis=1) >= 2):
        q = p[t][xy_ok[t]]
        zq = np.where(np.isfinite(q[:, 2]), q[:, 2], np.nan)
        dz = np.nan_to_num(np.diff(zq))
        cum = np.r_[0.0, np.cumsum(np.sqrt((np.diff(q[:, :2], axis=0) ** 2).sum(1) + dz**2))]
        n = min(int(cum[-1] / h) + 1, p.shape[1])
        grid = np.arange(n) * h
        for i in range(3):
            v = q[:, i]
            f = np.isfinite(v)
            if f.sum() >= 2:
                out[t, :n, i] = np.interp(grid, cum[f], v[f], left=np.nan, right=np.nan)
    return out, np.arange(p.shape[1]) * h


def _registered(rec: Recording, *, min_coverage: float, max_gap_frames: int,
                max_interp_um: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                               list]:
    """Registered, gap-filled positions (T, M, 3), s (M,), measured mask, the fraction of
    frames with a depth per column (before filling), notes."""
    p, s = _even_grid(rec)
    h = float(s[1] - s[0])
    for i in range(3):
        _fill_along_s(p[..., i], h, max_interp_um)
    xy = np.isfinite(p[..., :2]).all(axis=-1)
    empty = ~xy.any(axis=1)
    if empty.all():
        raise InputError(f"{rec.source}: no frame has any tracked point")
    runs = np.diff(np.r_[0, empty.astype(int), 0])
    longest = int(np.max(np.flatnonzero(runs == -1) - np.flatnonzero(runs == 1), initial=0))
    if longest > max_gap_frames:
        raise InputError(f"{rec.source}: {longest} frames in a row have no tracked point "
                         f"(at most {max_gap_frames} are filled in); trim the recording")
    last = np.where(xy.any(axis=1), xy.shape[1] - 1 - np.argmax(xy[:, ::-1], axis=1), -1)
    m = int(np.quantile(last[~empty], 1 - min_coverage)) + 1
    if m < 10:
        raise InputError(f"{rec.source}: the flagellum tracked in {min_coverage:.0%} of the "
                         f"frames is {max(m - 1, 0) * h:.1f} µm long, too short to analyse")
    p, s, measured = p[:, :m], s[:m], xy[:, :m]
    z_frac = np.isfinite(p[..., 2]).mean(axis=0)
    t = np.arange(len(p))
    ref = np.full((len(p), 3), np.nan)
    ref[:, :2] = p[:, 0, :2]
    zok = np.isfinite(p[..., 2])
    ref[:, 2] = np.where(zok.any(axis=1), np.where(zok, p[..., 2], 0.0).sum(axis=1)
                         / np.maximum(zok.sum(axis=1), 1), np.nan)
    for i in range(3):
        ok = np.isfinite(ref[:, i])
        ref[:, i] = np.interp(t, t[ok], ref[ok, i]) if ok.any() else 0.0
    q, _ = fill_gaps_in_time(p - ref[:, None, :])
    notes = []
    if (~measured).any():
        notes.append(f"{(~measured).mean():.1%} of the positions on the analysed 0–"
                     f"{s[-1]:.1f} µm were not tracked and are filled by interpolation in "
                     "time (in the frame translated with the head)")
    return q + ref[:, None, :], s, measured, z_frac, notes


def _planes(x: np.ndarray, frames: int) -> tuple[np.ndarray, ...]:
    """Normal, long axis (+s), planarity of the points (T, K, 3) of each frame; the normal
    smoothed over ``frames`` frames as a director (the mean of n nᵀ weighted by the frame's
    in-plane spread λ2 − λ3: symmetric, so a plane turning at a steady rate is not lagged)."""
    c = x - x.mean(axis=1, keepdims=True)
    cov = np.einsum("tki,tkj->tij", c, c) / x.shape[1]
    ev, vec = np.linalg.eigh(cov)
    n, a = vec[..., 0], vec[..., 2]
    planarity = np.sqrt(np.maximum(ev[:, 0], 0) / np.maximum(ev[:, 1], 1e-300))
    if frames > 1:
        q = n[:, :, None] * n[:, None, :] * np.maximum(ev[:, 1] - ev[:, 0], 0)[:, None, None]
        k = np.ones(frames)
        pad = np.pad(q, ((frames // 2, frames - 1 - frames // 2), (0, 0), (0, 0)), "edge")
        cs = np.cumsum(np.concatenate([np.zeros((1, 3, 3)), pad]), axis=0)
        q = cs[len(k):] - cs[:-len(k)]
        n = np.linalg.eigh(q)[1][..., 2]
        a = a - (a * n).sum(axis=1, keepdims=True) * n
        a /= np.linalg.norm(a, axis=1, keepdims=True)
    chord = x[:, -1] - x[:, 0]
    a = a * np.sign((a * chord).sum(axis=1))[:, None]
    flip = np.sign((n[1:] * n[:-1]).sum(axis=1))
    flip[flip == 0] = 1
    n = n * np.r_[1.0, np.cumprod(flip)][:, None]
    if n[0, 2] < 0:
        n = -n
    return n, a, planarity


def _roll_angle(n: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """ρ(t) of the director n about f = −axis (right-handed), unwrapped as a director."""
    f = -axis
    up = np.array([0.0, 0.0, 1.0])
    ref = up - (f @ up)[:, None] * f
    weak = np.linalg.norm(ref, axis=1) < 0.3  # swimming along the optical axis
    alt = np.array([1.0, 0.0, 0.0]) - (f @ np.array([1.0, 0.0, 0.0]))[:, None] * f
    ref[weak] = alt[weak]
    ref /= np.linalg.norm(ref, axis=1, keepdims=True)
    rho = np.arctan2((np.cross(ref, n) * f).sum(axis=1), (ref * n).sum(axis=1))
    return np.unwrap(2 * rho) / 2


def _in_plane(p: np.ndarray, zc: np.ndarray, n, a1, a2, z_noise_ratio: float
              ) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) of every point in its frame's plane (through the trusted centroid) by weighted
    least squares (z weighted 1/``z_noise_ratio``² against x, y), the depth of points
    without one from their x, y alone; NaN where that needs an edge-on plane. Also the
    depth of the in-plane points (µm)."""
    g = p[:, zc].mean(axis=1)
    d = p - g[:, None, :]
    noz = ~np.isfinite(d[..., 2])
    a = np.stack([a1, a2], axis=-1)  # (T, 3, 2)
    w = np.array([1.0, 1.0, 1.0 / z_noise_ratio**2])
    m = np.matmul(np.swapaxes(a, 1, 2) * w, a)  # Aᵀ W A, (T, 2, 2)
    rhs = np.matmul(np.nan_to_num(d) * w, a)  # (T, M, 2)
    det_m = m[:, 0, 0] * m[:, 1, 1] - m[:, 0, 1] ** 2
    inv = np.stack([np.stack([m[:, 1, 1], -m[:, 0, 1]], -1),
                    np.stack([-m[:, 0, 1], m[:, 0, 0]], -1)], -2) / det_m[:, None, None]
    uv = np.matmul(rhs, inv)  # inv is symmetric
    det = a1[:, 0] * a2[:, 1] - a1[:, 1] * a2[:, 0]  # = n_z
    with np.errstate(all="ignore"):
        uu = (a2[:, 1:2] * d[..., 0] - a2[:, 0:1] * d[..., 1]) / det[:, None]
        vv = (-a1[:, 1:2] * d[..., 0] + a1[:, 0:1] * d[..., 1]) / det[:, None]
    edge = np.abs(det) < MIN_NZ
    uu[edge], vv[edge] = np.nan, np.nan
    uv[noz] = np.stack([uu, vv], axis=-1)[noz]
    z = g[:, None, 2] + uv[..., 0] * a1[:, None, 2] + uv[..., 1] * a2[:, None, 2]
    return uv, z


def _fill_edge_on(uv: np.ndarray, zc: np.ndarray, h: float) -> np.ndarray:
    """Fill the in-plane points an edge-on plane left undetermined (those without a trusted
    depth) by interpolation in time in the frame of the first trusted point and its tangent
    (over 2 µm), so the filled part joins the measured one without a kink."""
    bad = ~np.isfinite(uv).all(axis=-1)
    if not bad.any():
        return uv
    j0 = int(zc[0])
    j1 = min(int(zc[-1]), j0 + max(1, int(round(2.0 / h))))
    d = uv[:, j1] - uv[:, j0]
    beta = np.arctan2(d[:, 1], d[:, 0])
    c, sn = np.cos(beta)[:, None], np.sin(beta)[:, None]
    q = uv - uv[:, j0:j0 + 1]
    local = np.stack([c * q[..., 0] + sn * q[..., 1], -sn * q[..., 0] + c * q[..., 1]], -1)
    local, _ = fill_gaps_in_time(local)
    back = np.stack([c * local[..., 0] - sn * local[..., 1],
                     sn * local[..., 0] + c * local[..., 1]], -1) + uv[:, j0:j0 + 1]
    out = uv.copy()
    out[bad] = back[bad]
    return out


def _head_frame(uv: np.ndarray, s: np.ndarray) -> np.ndarray:
    """In-plane midlines translated to the first point, head axis along +x."""
    q = uv - uv[:, :1]
    k = max(1, int(np.argmin(np.abs(s - HEAD_AXIS_UM))))
    beta = np.arctan2(q[:, k, 1], q[:, k, 0])
    c, sn = np.cos(-beta)[:, None], np.sin(-beta)[:, None]
    return np.stack([c * q[..., 0] - sn * q[..., 1], sn * q[..., 0] + c * q[..., 1]], -1)


def three_d_geometry(rec: Recording, *, min_coverage: float = 0.95, max_gap_frames: int = 10,
                     max_interp_um: float = 1.5, plane_frames: int = 5,
                     window_um: float = 6.0, z_noise_ratio: float = 5.0) -> ThreeDGeometry:
    """Registered 3D midlines, their beat plane, rolling angle and in-plane beat.

    Parameters
    ----------
    rec : Recording
        With ``z_um`` (a 3D recording).
    min_coverage : float
        The analysed arclength is the one tracked in this fraction of the frames.
    max_gap_frames : int
        Longest run of frames without any point that is filled in.
    max_interp_um : float, µm
        Longest interior gap bridged along s (longer ones are filled in time).
    plane_frames : int
        Frames whose covariances are averaged for each frame's plane.
    window_um : float, µm
        Window of the curvature and torsion (:func:`~flagella.analysis.space_curve.space_curve`).
    z_noise_ratio : float
        Tracking noise of the depth over that of x, y: the in-plane coordinates weigh z by
        its inverse square (multifocal depth is several times noisier than the lateral
        position; 5 minimises the high-frequency noise of the in-plane curvature of both
        shared real cells, docs/free_swimming.md).

    Raises
    ------
    InputError
        Not 3D, too little tracked, or too short a range with a trusted depth.
    """
    if not rec.has_z:
        raise InputError(f"{rec.source}: not a 3D recording (no depth z)")
    p, s, measured, z_frac, notes = _registered(rec, min_coverage=min_coverage,
                                                max_gap_frames=max_gap_frames,
                                                max_interp_um=max_interp_um)
    zc = np.flatnonzero(z_frac >= 0.5)
    if len(zc) and np.any(np.diff(zc) > 1):  # one contiguous trusted range
        runs = np.split(zc, np.flatnonzero(np.diff(zc) > 1) + 1)
        zc = max(runs, key=len)
    p[:, z_frac < 0.5, 2] = np.nan  # a depth seen in few frames (shifted frames) is dropped
    h = float(s[1] - s[0])
    if len(zc) * h < 2.5 * window_um:
        raise InputError(f"{rec.source}: the depth z is trusted over {len(zc) * h:.1f} µm of "
                         f"the analysed flagellum only; at least {2.5 * window_um:g} µm are "
                         "needed for the beat plane and the torsion")
    x = p[:, zc]
    n, a, planarity = _planes(x, max(1, int(plane_frames)))
    a1 = a - (a * n).sum(axis=1, keepdims=True) * n
    a1 /= np.linalg.norm(a1, axis=1, keepdims=True)
    a2 = np.cross(n, a1)
    uv, z = _in_plane(p, zc, n, a1, a2, float(z_noise_ratio))
    recon = ~np.isfinite(p[..., 2])
    uv = _fill_edge_on(uv, zc, h)
    if not np.isfinite(uv).all():
        raise InputError(f"{rec.source}: the beat plane is edge-on (|n_z| < {MIN_NZ:g}) in "
                         "every frame, so the points without a trusted depth cannot be put "
                         "in it")
    z = np.where(np.isfinite(p[..., 2]), p[..., 2], z)
    pts = np.concatenate([p[..., :2], z[..., None]], axis=-1)
    w = ((x - x.mean(axis=1, keepdims=True)) * n[:, None, :]).sum(-1)
    if recon.any():
        notes.append(f"{recon[:, :].mean():.1%} of the positions (the columns outside the "
                     f"trusted depth, {s[zc[0]]:.1f}–{s[zc[-1]]:.1f} µm) are put in their "
                     "frame's beat plane through their x, y")
    return ThreeDGeometry(
        s_um=s, points_um=pts, measured=measured, z_columns=zc, normal=n, axis=a1,
        lateral=a2, planarity=planarity, tilt_deg=np.degrees(np.arccos(np.abs(n[:, 2]))),
        roll_angle_rad=_roll_angle(n, a1), roll_defined=planarity <= MAX_PLANARITY,
        out_of_plane_um=w, plane_um=_head_frame(uv, s), head_um=pts[:, 0].copy(),
        space=space_curve(x, s[zc], window_um=window_um),
        filled_fraction=float((~measured).mean()), reconstructed_fraction=float(recon.mean()),
        notes=notes)


def beat_plane_recording(geom: ThreeDGeometry, rec: Recording) -> Recording:
    """The midlines in the head frame of their beat plane as a 2D Recording (for the whole
    2D analysis)."""
    return Recording(fps=rec.fps, midlines_um=geom.plane_um,
                     source=f"{rec.source} (beat plane)",
                     meta={"beat_plane_of": rec.source, "point_s_um": geom.s_um.tolist()})


def rolling_rate(geom: ThreeDGeometry, phase_rad: np.ndarray, fps: float, *,
                 level: float = 0.95) -> dict:
    """Mean rolling rate over whole beats with its interval, or why it is not resolvable.

    Returns
    -------
    dict
        ``rolling_hz`` (None when not resolvable), ``rolling_ci95_hz``, ``rolling_note``,
        ``per_beat_hz``.
    """
    from scipy.special import stdtrit  # Student's t quantile

    beats = whole_beats(phase_rad)
    rho = geom.roll_angle_rad
    step = np.abs(np.diff(rho))
    planar = float(np.median(geom.planarity))
    out = {"rolling_hz": None, "rolling_ci95_hz": None, "rolling_note": None,
           "per_beat_hz": []}
    if planar > MAX_PLANARITY:
        out["rolling_note"] = (
            f"not resolvable: the beat has no plane (median planarity √(λ3/λ2) = {planar:.2f}"
            f" > {MAX_PLANARITY:g}: the shape is about as wide out of any plane as in it, a "
            "helical or 3D beat), so the rolling of a beat plane is not defined")
        return out
    if len(beats) < 2:
        out["rolling_note"] = (f"not resolvable: {len(beats)} whole beat(s) in the recording, "
                               "at least 2 are needed")
        return out
    jumpy = float(np.mean(step > MAX_ROLL_STEP_RAD))
    if jumpy > 0.1:
        out["rolling_note"] = (
            f"not resolvable: the plane turns by more than {np.degrees(MAX_ROLL_STEP_RAD):.0f}°"
            f" between frames in {jumpy:.0%} of the frames (rolling too fast for the frame "
            "rate, or the plane is ill-defined)")
        return out
    from flagella.theory.balance import whole_beat_mean

    rates = np.array([(rho[b] - rho[a]) * fps / ((b - a) * 2 * np.pi) for a, b in beats])
    mean = float(whole_beat_mean(np.gradient(rho) * fps, np.maximum.accumulate(phase_rad))
                 / (2 * np.pi))
    se = float(np.std(rates, ddof=1) / np.sqrt(len(rates)))
    q = float(stdtrit(len(rates) - 1, 0.5 + level / 2))
    out.update(rolling_hz=mean, rolling_ci95_hz=[mean - q * se, mean + q * se],
               per_beat_hz=rates.tolist(),
               rolling_note=("right-handed about the swimming direction (counter-clockwise "
                             "seen from ahead of the cell); mean over whole beats, interval: "
                             f"Student-t over the {len(rates)} beats' rates"))
    return out


def beat_plane(geom: ThreeDGeometry, a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
    """The plane of one beat (frames a … b): every frame's trusted points about its head,
    turned back about the swimming direction (the head's displacement over the beat) by
    the beat's steady roll (a straight-line fit of ρ(t), so a roll is undone but the beat's
    own out-of-plane wobble is not), fitted by principal components. Returns (normal (3,),
    distances (frames, points) µm)."""
    zc = geom.z_columns
    x = geom.points_um[a:b + 1, zc] - geom.points_um[a:b + 1, :1]
    if not np.isfinite(x).all():  # the head's depth unknown in some frame: its centroid
        x = geom.points_um[a:b + 1, zc] - geom.points_um[a:b + 1, zc].mean(axis=1,
                                                                            keepdims=True)
    t = np.arange(b - a + 1, dtype=float)
    rho = geom.roll_angle_rad[a:b + 1]
    if len(t) > 1:  # the straight-line fit of ρ(t), in closed form
        tc = t - t.mean()
        trend = rho.mean() + tc * (tc @ (rho - rho.mean())) / (tc @ tc)
    else:
        trend = rho
    f = geom.points_um[b, 0] - geom.points_um[a, 0]  # the head's way over the beat
    if not (np.linalg.norm(f) > 1.0):  # barely moving (or no depth): the long axis
        f = -geom.axis[a:b + 1].mean(axis=0)
    f = f / np.linalg.norm(f)
    # each frame turned by −(ρ − ρ_mid) about f (Rodrigues, applied to the points)
    th = -(trend - trend[len(t) // 2])[:, None, None]
    cos, sin = np.cos(th), np.sin(th)
    y = (x * cos + np.cross(f, x) * sin + f * (x @ f)[..., None] * (1 - cos))
    c = y.reshape(-1, 3)
    mean = c.mean(axis=0)
    c = c - mean
    normal = np.linalg.eigh(c.T @ c)[1][:, 0]
    if normal[2] < 0:
        normal = -normal
    dist = (y - mean) @ normal
    return normal, dist


def three_d_summary(geom: ThreeDGeometry, phase_rad: np.ndarray, fps: float) -> dict:
    """The ``three_d`` block of ``summary.json`` (see docs/free_swimming.md)."""
    from flagella.analysis.space_curve import torsion_summary

    roll = rolling_rate(geom, phase_rad, fps)
    w = geom.out_of_plane_um
    per_beat = []
    for a, b in whole_beats(phase_rad):
        mid = (a + b) // 2
        normal, dist = beat_plane(geom, a, b)
        per_beat.append({
            "start_s": a / fps, "stop_s": b / fps,
            "normal": normal.round(4).tolist(),
            "tilt_deg": float(np.degrees(np.arccos(min(1.0, abs(normal[2]))))),
            "out_of_plane_rms_um": float(np.sqrt(np.mean(dist**2))),
            "out_of_plane_max_um": float(np.max(np.abs(dist))),
            "instantaneous_out_of_plane_rms_um": float(np.sqrt(np.mean(w[a:b + 1] ** 2))),
            "roll_change_deg": float(np.degrees(geom.roll_angle_rad[b]
                                                - geom.roll_angle_rad[a])),
            "normal_mid_frame": geom.normal[mid].round(4).tolist(),
        })
    ts = torsion_summary(geom.space)
    zc = geom.z_columns
    return {
        "rolling_hz": roll["rolling_hz"], "rolling_ci95_hz": roll["rolling_ci95_hz"],
        "rolling_note": roll["rolling_note"],
        "beat_plane_tilt_deg": float(np.median(geom.tilt_deg)),
        "beat_plane_tilt_range_deg": np.percentile(geom.tilt_deg, [5, 95]).tolist(),
        "out_of_plane_rms_um": (float(np.median([b["out_of_plane_rms_um"] for b in per_beat]))
                                if per_beat else None),
        "instantaneous_out_of_plane_rms_um": float(np.sqrt(np.mean(w**2))),
        "planarity_median": float(np.median(geom.planarity)),
        "torsion_median_per_um": ts["torsion_median_per_um"],
        "torsion_iqr_per_um": ts["torsion_iqr_per_um"],
        "torsion_defined_fraction": ts["torsion_defined_fraction"],
        "curvature_3d_median_per_um": ts["curvature_3d_median_per_um"],
        "curvature_window_um": ts["window_um"],
        "tracking_noise_um": dict(zip("xyz", geom.space.noise_um.round(4).tolist(),
                                      strict=True)),
        "z_trusted_um": [float(geom.s_um[zc[0]]), float(geom.s_um[zc[-1]])],
        "analysed_length_um": float(geom.s_um[-1]),
        "filled_fraction": geom.filled_fraction,
        "plane_reconstructed_fraction": geom.reconstructed_fraction,
        "per_beat": per_beat,
        "notes": list(geom.notes),
        "definitions": {
            "beat_plane": "principal components of the trusted-depth points of each frame; "
                          "normal = least component, smoothed over 5 frames as a director",
            "tilt": "angle between the beat plane and the focal (x-y) plane, arccos|n_z|",
            "out_of_plane": "rms distance of the trusted points (about the head) from the plane "
                            "of their beat (the beat's steady roll undone), median over beats; "
                            "instantaneous: from each frame's own plane",
            "rolling": "rate of the plane normal's angle about the swimming direction, "
                       "right-handed (CCW seen from ahead), over whole beats",
            "torsion": "rotation rate along s of the binormal of local plane fits (windows "
                       "of curvature_window_um), median weighted by curvature squared",
            "beat_frequency": "beat_frequency_hz of the summary is measured in the beat "
                              "plane's head frame, which rolls with the cell",
        },
    }
