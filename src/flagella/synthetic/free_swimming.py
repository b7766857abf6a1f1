"""Free swimmers with known ground truth, in 2D and 3D.

The shape is prescribed in the cell's own (body) frame and then carried through the lab by
a prescribed rigid motion, so every quantity an analysis estimates has an exact value:

* **Beat** (body frame, origin at the head–flagellum junction, x along the body axis
  pointing from the head to the tip): either the planar two-harmonic curvature wave of
  :class:`~flagella.synthetic.waveforms.SyntheticBeat` (eqs. S9–S10), the head yawing with
  the beat so that the flagellum's mean tangent angle stays along the body axis (as a
  free cell's does, instead of the tethered cell's clamp), optionally with an out-of-plane
  wave ``out_of_plane_um · sin(k s − ω0 t + out_of_plane_phase_rad)`` growing linearly
  along s (a non-planar beat), or a rigid
  **helix** of radius ``helix_radius_um`` and pitch ``helix_pitch_um`` turning about the
  body axis at the beat frequency (a helical wave; curvature R/(R² + c²) and torsion
  c/(R² + c²), c = pitch/2π, exactly).
* **Rolling**: the beat plane turns about the body axis at ``rolling_hz`` (positive:
  counter-clockwise seen from ahead of the cell, i.e. right-handed about the swimming
  direction tip → head), starting ``tilt_deg`` out of the x-y (focal) plane.
* **Path**: the junction moves on a circle of radius ``path_radius_um`` (positive:
  counter-clockwise in the x-y plane; ``inf``: a straight line) at ``speed_um_per_s``,
  rising at ``climb_um_per_s`` (a helical path), plus a lateral wobble of amplitude
  ``wobble_um`` at the beat frequency (the head's wiggle about its average path); the body
  axis points backwards along the path (the cell swims head first).

Tracking noise (``noise_um`` in x, y; ``noise_z_um`` in z) and missing distal points are
added as in :func:`~flagella.synthetic.waveforms.synthetic_recording`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from flagella.errors import ParameterError
from flagella.io.recording import Recording
from flagella.synthetic.waveforms import SyntheticBeat, _tangent_angle, shapes_from_curvature

__all__ = ["FreeSwimmer", "SyntheticFreeSwimmer", "body_frame_shapes", "free_swimmer",
           "rotation_about"]


@dataclass(frozen=True)
class FreeSwimmer:
    """Parameters of a synthetic free swimmer (see the module docstring).

    Parameters
    ----------
    beat : SyntheticBeat
        The planar curvature wave in the body frame (its ``rotation_hz`` and offsets are
        not used).
    rolling_hz : float, Hz
    tilt_deg : float, degrees
        Angle of the beat plane to the x-y plane at t = 0 (a rotation about the body axis).
    path_radius_um : float, µm
        Radius of the junction's circular path in x-y, signed (CCW positive); inf: straight.
    speed_um_per_s : float, µm/s
        Speed of the junction along its average path (in x-y).
    climb_um_per_s : float, µm/s
        Vertical speed (a helical path when the radius is finite).
    wobble_um : float, µm
        Amplitude of the lateral wobble at the beat frequency (half of ALH).
    out_of_plane_um : float, µm
        Out-of-plane amplitude at the tip of the non-planar component (0: planar beat).
    out_of_plane_phase_rad : float, rad
    helix_radius_um, helix_pitch_um : float, µm
        A rigid helix turning about the body axis instead of the planar wave (radius 0: no
        helix).
    """

    beat: SyntheticBeat = field(default_factory=lambda: SyntheticBeat(
        beat_hz=19.3, c1_per_um=0.12, c2_per_um=0.03, phi_rad=1.0, c0_per_um=0.0,
        wavelength_um=40.0, length_um=45.0))
    rolling_hz: float = 0.0
    tilt_deg: float = 0.0
    path_radius_um: float = math.inf
    speed_um_per_s: float = 50.0
    climb_um_per_s: float = 0.0
    wobble_um: float = 0.0
    out_of_plane_um: float = 0.0
    out_of_plane_phase_rad: float = math.pi / 2
    helix_radius_um: float = 0.0
    helix_pitch_um: float = 20.0

    def __post_init__(self) -> None:
        for name in ("rolling_hz", "tilt_deg", "speed_um_per_s", "climb_um_per_s",
                     "wobble_um", "out_of_plane_um", "out_of_plane_phase_rad",
                     "helix_radius_um", "helix_pitch_um"):
            if not math.isfinite(getattr(self, name)):
                raise ParameterError(f"FreeSwimmer.{name} must be finite")
        if self.path_radius_um == 0 or math.isnan(self.path_radius_um):
            raise ParameterError("FreeSwimmer.path_radius_um must be non-zero (inf: straight)")
        if self.helix_radius_um < 0 or self.helix_pitch_um <= 0:
            raise ParameterError("FreeSwimmer: helix radius >= 0 and pitch > 0 µm")

    @property
    def helical(self) -> bool:
        """True when the beat is the rotating helix."""
        return self.helix_radius_um > 0


def rotation_about(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) by ``angle`` (rad) about unit ``axis`` (..., 3)."""
    a = np.asarray(axis, float)
    th = np.asarray(angle, float)[..., None, None]
    k = np.zeros(a.shape[:-1] + (3, 3))
    k[..., 0, 1], k[..., 0, 2], k[..., 1, 2] = -a[..., 2], a[..., 1], -a[..., 0]
    k[..., 1, 0], k[..., 2, 0], k[..., 2, 1] = a[..., 2], -a[..., 1], a[..., 0]
    eye = np.broadcast_to(np.eye(3), k.shape)
    return eye + np.sin(th) * k + (1 - np.cos(th)) * (k @ k)


def body_frame_shapes(cell: FreeSwimmer, s_um: np.ndarray, t_s: np.ndarray) -> np.ndarray:
    """The body-frame shape (T, M, 3), µm: x along the body axis, y in the beat plane, z
    out of it (before rolling)."""
    s = np.asarray(s_um, float)
    t = np.asarray(t_s, float)
    w = 2 * np.pi * cell.beat.beat_hz
    if cell.helical:
        r, c = cell.helix_radius_um, cell.helix_pitch_um / (2 * np.pi)
        q = s / math.hypot(r, c)  # helix parameter: arclength / sqrt(R² + c²)
        ang = q[None, :] - w * t[:, None]
        out = np.stack([np.broadcast_to(c * q, ang.shape), r * np.cos(ang) - r * np.cos(
            w * t)[:, None], r * np.sin(ang) + r * np.sin(w * t)[:, None]], axis=-1)
        return out
    fine = np.linspace(0.0, s[-1], max(4 * len(s), 801))
    psi = _tangent_angle(fine, t, cell.beat)
    psi = psi - psi.mean(axis=1, keepdims=True)  # the head yaws: the mean direction is +x
    pts = shapes_from_curvature(psi, fine, np.zeros((len(t), 2)), np.zeros(len(t)))
    xs = np.stack([np.interp(s, fine, row) for row in pts[..., 0]])
    ys = np.stack([np.interp(s, fine, row) for row in pts[..., 1]])
    k = 2 * np.pi / cell.beat.wavelength_um
    zs = (cell.out_of_plane_um * (s / s[-1])[None, :]
          * np.sin(k * s[None, :] - w * t[:, None] + cell.out_of_plane_phase_rad))
    return np.stack([xs, ys, zs], axis=-1)


def _path(cell: FreeSwimmer, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Junction position (T, 3) on the average path and the unit swimming direction (T, 3)."""
    v, r = cell.speed_um_per_s, cell.path_radius_um
    if math.isinf(r):
        pos = np.stack([v * t, np.zeros_like(t), cell.climb_um_per_s * t], axis=1)
        tan = np.tile([v, 0.0, cell.climb_um_per_s], (len(t), 1))
    else:
        th = v * t / r  # heading angle (signed: CCW for r > 0)
        pos = np.stack([r * np.sin(th), r * (1 - np.cos(th)), cell.climb_um_per_s * t],
                       axis=1)
        tan = np.stack([v * np.cos(th), v * np.sin(th), np.full_like(t, cell.climb_um_per_s)],
                       axis=1)
    return pos, tan / np.linalg.norm(tan, axis=1, keepdims=True)


@dataclass(frozen=True)
class SyntheticFreeSwimmer:
    """A synthetic free swimmer and its truth.

    Attributes
    ----------
    recording : Recording
        Noisy midlines (x, y) with ``z_um`` (3D) or without (``three_d=False``), columns at
        ``meta["point_s_um"]``.
    cell : FreeSwimmer
    time_s : ndarray, shape (T,)
    s_um : ndarray, shape (N,)
    positions_true_um : ndarray, shape (T, N, 3)
    body_um : ndarray, shape (T, N, 3)
        The body-frame shapes.
    junction_um : ndarray, shape (T, 3)
        True position of the first point (the junction), wobble included.
    normal : ndarray, shape (T, 3)
        True beat-plane normal.
    truth : dict
        ``beat_hz``, ``rolling_hz``, ``path_curvature_xy_per_um`` (signed, 1/R),
        ``path_curvature_3d_per_um``, ``path_torsion_per_um``, ``speed_um_per_s``,
        ``alh_um`` (2 × wobble), ``helix_curvature_per_um``, ``helix_torsion_per_um``.
    """

    recording: Recording
    cell: FreeSwimmer
    time_s: np.ndarray
    s_um: np.ndarray
    positions_true_um: np.ndarray
    body_um: np.ndarray
    junction_um: np.ndarray
    normal: np.ndarray
    truth: dict


def _truth(cell: FreeSwimmer) -> dict:
    r, v, vz = cell.path_radius_um, cell.speed_um_per_s, cell.climb_um_per_s
    out = {"beat_hz": cell.beat.beat_hz, "rolling_hz": cell.rolling_hz,
           "path_curvature_xy_per_um": 0.0 if math.isinf(r) else 1.0 / r,
           "speed_um_per_s": math.hypot(v, vz), "speed_xy_um_per_s": v,
           "alh_um": 2 * abs(cell.wobble_um), "tilt_deg": cell.tilt_deg}
    if math.isinf(r):
        out["path_curvature_3d_per_um"], out["path_torsion_per_um"] = 0.0, 0.0
    else:
        c = vz * abs(r) / v  # helix: rise per radian of heading
        out["path_curvature_3d_per_um"] = abs(r) / (r * r + c * c)
        out["path_torsion_per_um"] = (math.copysign(1.0, r) * c / (r * r + c * c))
    if cell.helical:
        hr, hc = cell.helix_radius_um, cell.helix_pitch_um / (2 * np.pi)
        out["helix_curvature_per_um"] = hr / (hr * hr + hc * hc)
        out["helix_torsion_per_um"] = hc / (hr * hr + hc * hc)
    return out


def free_swimmer(cell: FreeSwimmer | None = None, *, duration_s: float = 1.0,
                 fps: float = 500.0, point_spacing_um: float = 0.5, noise_um: float = 0.0,
                 noise_z_um: float = 0.0, tip_missing_max_points: int = 0,
                 three_d: bool = True, seed: int = 0) -> SyntheticFreeSwimmer:
    """Render a free swimmer (see the module docstring) as a tracked recording.

    Parameters
    ----------
    cell : FreeSwimmer, optional
    duration_s, fps : float
        Recording length (s) and frame rate (Hz).
    point_spacing_um : float, µm
        Arclength between the output columns (a SpermQ table's spacing).
    noise_um, noise_z_um : float, µm
        Gaussian tracking noise on x, y and on z.
    tip_missing_max_points : int
        Up to this many distal points missing per frame (uniformly random).
    three_d : bool
        Give z (``Recording.z_um``); False: the x-y projection only.
    seed : int
    """
    cell = cell or FreeSwimmer()
    if not (duration_s > 0 and fps > 0 and point_spacing_um > 0):
        raise ParameterError("duration_s, fps and point_spacing_um must be > 0")
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s * fps))) / fps
    s = np.arange(0.0, cell.beat.length_um + 1e-9, point_spacing_um)
    body = body_frame_shapes(cell, s, t)
    pos, fwd = _path(cell, t)
    e1 = -fwd  # the body axis, head → tip, points backwards along the path
    up = np.array([0.0, 0.0, 1.0])
    e2 = np.cross(up, e1)
    e2 /= np.linalg.norm(e2, axis=1, keepdims=True)
    n = np.cross(e1, e2)
    # rolling: the beat plane turns about the swimming direction fwd = −e1, CCW seen from
    # ahead, i.e. by +angle about fwd
    roll = np.radians(cell.tilt_deg) + 2 * np.pi * cell.rolling_hz * t
    rot = rotation_about(fwd, roll)
    e2r = np.einsum("tij,tj->ti", rot, e2)
    nr = np.einsum("tij,tj->ti", rot, n)
    w = 2 * np.pi * cell.beat.beat_hz
    wob = cell.wobble_um * np.sin(w * t)
    lateral = np.cross(up, fwd)
    lateral /= np.linalg.norm(lateral, axis=1, keepdims=True)
    junction = pos + wob[:, None] * lateral
    basis = np.stack([e1, e2r, nr], axis=-1)  # (T, 3, 3): columns e1, e2, n
    true = junction[:, None, :] + np.einsum("tij,tmj->tmi", basis, body)
    obs = true.copy()
    obs[..., :2] += rng.normal(0.0, noise_um, obs[..., :2].shape) if noise_um else 0.0
    obs[..., 2] += rng.normal(0.0, noise_z_um, obs[..., 2].shape) if noise_z_um else 0.0
    if tip_missing_max_points:
        cut = rng.integers(0, tip_missing_max_points + 1, size=len(t))
        for i, c in enumerate(cut):
            if c:
                obs[i, -c:] = np.nan
    rec = Recording(fps=fps, midlines_um=np.ascontiguousarray(obs[..., :2]),
                    z_um=obs[..., 2].copy() if three_d else None, source="<free swimmer>",
                    meta={"point_s_um": s.tolist()})
    return SyntheticFreeSwimmer(recording=rec, cell=cell, time_s=t, s_um=s,
                                positions_true_um=true, body_um=body, junction_um=junction,
                                normal=nr, truth=_truth(cell))


def with_beat(cell: FreeSwimmer, **beat_changes) -> FreeSwimmer:
    """``cell`` with fields of its beat replaced."""
    return replace(cell, beat=replace(cell.beat, **beat_changes))
