"""A freely swimming cell (2D or 3D): head path, CASA, the path's curvature over time, the
waveform in the head frame, steering series, and resistive-force theory's prediction.

:func:`free_swimming_analysis` takes the recording, the in-plane waveform analysis of it
(:func:`flagella.analysis.pipeline.analyze` on the lab midlines for a 2D cell, on
:func:`~flagella.analysis.three_d.beat_plane_recording` for a 3D one) and its beat phase:

* **Head**: the first point of each frame (a recording's ``head_um`` when given), untracked
  frames interpolated in time; the **head axis** is the chord of the first
  ``HEAD_AXIS_UM`` µm, its x-y angle the **body angle**, whose rate over whole beats is the
  body's turning rate (Hz, counter-clockwise positive).
* **Path and CASA**: :mod:`flagella.analysis.path`, :mod:`flagella.analysis.casa` (x-y; in
  3D also the 3D path's curvature and torsion over time).
* **Waveform in the head frame**: the midlines translated to the head and turned so the
  head axis lies along +x (3D: in the beat plane, which rolls with the cell).
* **Steering series**: on the in-plane analysis's spectrogram windows at its reference s0,
  the path curvature (mean over each window) beside C0(t), C2(t) and the second
  harmonic's phase φ(t) (the issue's ψ(t)), for the steering statistics
  (:mod:`flagella.analysis` steering block) to use.
* **Theory**: the force- and torque-free swimming velocity and rotation of resistive-force
  theory (:mod:`flagella.theory.free_swimming`, with an ellipsoidal head) from the
  head-frame shapes, integrated to a path, against the measured speed, rotation and path
  curvature; and the paper's S16, C = 2πΩ_t / v with Ω_t the rotation a tethered cell with
  this beat would have (the in-plane analysis's own prediction) and v the measured speed.

Units: µm, s, Hz; curvature 1/µm (x-y: counter-clockwise positive).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flagella.analysis.casa import casa
from flagella.analysis.kymograph import fill_gaps_in_time
from flagella.analysis.path import (
    beat_averaged_path,
    central_derivative,
    mean_path_curvature,
    path_curvature_series,
    whole_beats,
)
from flagella.errors import InputError
from flagella.theory.drag import Drag
from flagella.theory.free_swimming import (
    body_kinematics,
    integrate_motion,
    swimming_velocity,
)
from flagella.theory.head import HeadParams

__all__ = ["FreeSwimming", "free_swimming_analysis", "HEAD_AXIS_UM", "whole_beat_rate"]

#: The head axis: the chord of the first this many µm of the flagellum.
HEAD_AXIS_UM = 4.0


@dataclass(frozen=True)
class FreeSwimming:
    """Everything :func:`free_swimming_analysis` computed.

    Attributes
    ----------
    time_s : ndarray, shape (T,), s
    head_um : ndarray, shape (T, D), µm (D = 2, or 3 for a 3D recording)
    average_path_um : ndarray, shape (T, D), µm (NaN within half a beat of the ends)
    path_curvature_per_um : ndarray, shape (T,), 1/µm
        Signed x-y curvature of the average path over time.
    path_curvature_3d_per_um, path_torsion_per_um : ndarray, shape (T,) or None
    body_angle_rad : ndarray, shape (T,)
        x-y angle of the head axis, unwrapped.
    head_frame_um : ndarray, shape (T, M, 2), µm
        The waveform in the head frame.
    head_frame_s_um : ndarray, shape (M,), µm
    lateral_um : ndarray, shape (T,), µm
        The head's lateral displacement about the average path.
    steering : dict
        Series on the spectrogram windows (see module docstring).
    theory : dict or None
        Predicted against measured (see :func:`_theory`), with the predicted path.
    summary : dict
        The ``free_swimming`` block of ``summary.json``.
    """

    time_s: np.ndarray
    head_um: np.ndarray
    average_path_um: np.ndarray
    path_curvature_per_um: np.ndarray
    path_curvature_3d_per_um: np.ndarray | None
    path_torsion_per_um: np.ndarray | None
    body_angle_rad: np.ndarray
    head_frame_um: np.ndarray
    head_frame_s_um: np.ndarray
    lateral_um: np.ndarray
    steering: dict
    theory: dict | None
    summary: dict = field(default_factory=dict)


def whole_beat_rate(angle_rad: np.ndarray, phase_rad: np.ndarray, fps: float) -> float | None:
    """Mean rate (Hz) of an unwrapped angle over the whole beats of ``phase_rad``: the time
    mean of its rate between the fractional frames where whole beats begin and end
    (:func:`flagella.theory.balance.whole_beat_mean`), so its wobble at the beat does not
    leak in."""
    from flagella.theory.balance import whole_beat_mean

    if not whole_beats(phase_rad):
        return None
    rate = np.gradient(np.asarray(angle_rad, float)) * fps
    return float(whole_beat_mean(rate, np.maximum.accumulate(phase_rad)) / (2 * np.pi))


def _head_and_axis(rec, res, geometry) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Head positions (T, D), x-y head-axis angle (T,), head-frame waveform, its s."""
    if geometry is not None:
        pts = geometry.points_um
        s = geometry.s_um
        head = pts[:, 0].copy()
        head, _ = fill_gaps_in_time(head)
        wave = geometry.plane_um
    else:
        kym = res.kymograph
        if kym.points_um is None:
            raise InputError(f"{rec.source}: a free swimmer needs midlines (positions), not "
                             "only a curvature kymograph")
        pts, s = kym.points_um, kym.points_s_um
        if rec.head_um is not None and np.isfinite(rec.head_um).any():
            head, _ = fill_gaps_in_time(rec.head_um)
        else:
            head = pts[:, 0].copy()
        wave = None
    k = max(1, int(np.argmin(np.abs(s - HEAD_AXIS_UM))))
    chord = pts[:, k, :2] - pts[:, 0, :2]
    ang = np.unwrap(np.arctan2(chord[:, 1], chord[:, 0]))
    if wave is None:
        q = pts - pts[:, :1]
        c, sn = np.cos(-ang)[:, None], np.sin(-ang)[:, None]
        wave = np.stack([c * q[..., 0] - sn * q[..., 1], sn * q[..., 0] + c * q[..., 1]], -1)
    return head, ang, wave, s


def _steering(res, kappa_t: np.ndarray, turning_hz_t: np.ndarray, fps: float) -> dict:
    """Path curvature and turning rate per spectrogram window beside C0, C2, φ."""
    sref = res.spectrograms[res.reference_s0_um]
    w = res.params.window_frames
    t = np.arange(len(kappa_t)) / fps
    kap, turn = [], []
    for tc in sref.time_s:
        m = np.abs(t - tc) <= 0.5 * w / fps
        kap.append(float(np.nanmean(kappa_t[m])) if np.isfinite(kappa_t[m]).any()
                   else float("nan"))
        turn.append(float(np.nanmean(turning_hz_t[m])) if np.isfinite(turning_hz_t[m]).any()
                    else float("nan"))
    return {"time_s": np.asarray(sref.time_s, float), "s0_um": float(sref.s0_um),
            "window_frames": int(w),
            "path_curvature_per_um": np.asarray(kap), "turning_rate_hz": np.asarray(turn),
            "c0_per_um": np.asarray(sref.c0, float), "c2_per_um": np.asarray(sref.c2, float),
            "second_harmonic_phase_rad": np.asarray(sref.phase_rad, float),
            "c2_sin_phase_per_um": np.asarray(sref.c2 * np.sin(sref.phase_rad), float),
            "definition": "per spectrogram window of the in-plane analysis at its reference "
                          "s0: the mean path curvature (x-y, beat-averaged path) and body "
                          "turning rate over the window's frames, beside C0, C2 and the "
                          "second harmonic's phase phi of that window"}


def _theory(wave: np.ndarray, ang: np.ndarray, phase: np.ndarray, fps: float, drag: Drag,
            head: HeadParams | None, measured: dict) -> dict:
    """RFT free swimming of the head-frame shapes against the measured motion."""
    v, tan, w = body_kinematics(wave, fps)
    sv = swimming_velocity(wave, v, tan, w, drag=drag, head=head)
    pos, rot = integrate_motion(sv, fps)
    om_z = sv.angular_velocity_rad_per_s[:, 2]
    beats = whole_beats(phase)
    a, b = (beats[0][0], beats[-1][1]) if beats else (0, len(om_z) - 1)
    pred_turn = float(np.trapezoid(om_z[a:b + 1]) / (b - a) / (2 * np.pi)) if b > a else None
    path = beat_averaged_path(pos[:, :2], fps=fps, phase_rad=phase)
    ok = np.isfinite(path).all(axis=1)
    speed = (float(np.sum(np.linalg.norm(np.diff(path[ok], axis=0), axis=1))
                   / ((ok.sum() - 1) / fps)) if ok.sum() > 2 else None)
    curv = (2 * np.pi * pred_turn / speed) if (speed and pred_turn is not None) else None
    m_turn, m_speed = measured["turning"], measured["speed"]
    return {
        "predicted_speed_um_per_s": speed,
        "predicted_turning_rate_hz": pred_turn,
        "predicted_path_curvature_per_um": curv,
        "measured_speed_um_per_s": m_speed,
        "measured_turning_rate_hz": m_turn,
        "measured_path_curvature_per_um": measured["curvature"],
        "measured_turning_over_speed_per_um": (2 * np.pi * m_turn / m_speed
                                               if (m_speed and m_turn is not None) else None),
        "head": None if head is None else {"semi_axes_um": list(head.semi_axes_um),
                                           "offset_um": head.offset_um},
        "drag": {"xi_par_nNs_per_um2": drag.xi_par, "ratio": drag.ratio},
        "definition": (
            "resistive-force theory, force- and torque-free at every frame, of the "
            "head-frame shapes (in-plane) with an ellipsoidal head (Jeffery), integrated to "
            "a path; speed along its beat-averaged path, turning rate (about the beat "
            "plane's normal) over whole beats, path curvature = 2 pi x turning rate / speed "
            "(a steady swimmer's path); measured: VAP, the head axis's turning rate in the "
            "beat plane (3D; in x-y for 2D), the beat-averaged path's curvature"),
        "_predicted_path_um": path, "_predicted_turning_rad_per_s": om_z,
    }


def free_swimming_analysis(rec, res, *, phase_rad: np.ndarray, geometry=None,
                           theory: bool = True, head: HeadParams | None = None,
                           drag: Drag | None = None) -> FreeSwimming:
    """Path, CASA, head-frame waveform, steering series and theory of a free swimmer.

    Parameters
    ----------
    rec : Recording
        The recording (2D lab midlines, or 3D).
    res : AnalysisResult
        The in-plane waveform analysis (of ``rec`` in 2D, of its beat plane in 3D).
    phase_rad : ndarray, shape (T,)
        The beat phase θ(t) of the in-plane analysis.
    geometry : ThreeDGeometry, optional
        The 3D geometry (:func:`flagella.analysis.three_d.three_d_geometry`), for 3D.
    theory : bool
        Add resistive-force theory's prediction.
    head : HeadParams, optional
        The head for the theory (default: a human head, 4.5 × 3 × 1 µm, centred 2.25 µm
        before the first point).
    drag : Drag, optional
        ξ∥, ξ⊥ (default: the analysis parameters').
    """
    fps = float(rec.fps)
    head_xyz, ang, wave, s = _head_and_axis(rec, res, geometry)
    phase = np.asarray(phase_rad, float)
    avg = beat_averaged_path(head_xyz, fps=fps, phase_rad=phase)
    ok = np.isfinite(avg).all(axis=1)
    smooth = np.full_like(avg, np.nan)  # a second beat average for the derivatives
    if ok.sum() > 4:
        smooth[ok] = beat_averaged_path(avg[ok], fps=fps, phase_rad=phase[ok])
    f_beat = (phase[-1] - phase[0]) / (2 * np.pi) * fps / (len(phase) - 1)
    series = path_curvature_series(smooth, fps, beat_hz=f_beat)
    kappa_t = series["curvature_xy_per_um"]
    turning_t = central_derivative(ang, fps) / (2 * np.pi)
    cs = casa(head_xyz, avg, fps=fps, phase_rad=phase)
    pc = mean_path_curvature(avg, phase)
    turning = whole_beat_rate(ang, phase, fps)
    in_plane = _in_plane_turning(geometry, s, phase, fps) if geometry is not None else turning
    drag = drag or Drag(xi_par_nNs_per_um2=res.params.xi_par, ratio=res.params.drag_ratio)
    head = head if head is not None else HeadParams(offset_um=2.25)
    th = None
    if theory:
        th = _theory(wave, ang, phase, fps, drag, head,
                     {"speed": cs["vap_um_per_s"], "turning": in_plane,
                      "curvature": pc["path_curvature_per_um"]})
        s16 = _s16(res, cs["vap_um_per_s"])
        th.update(s16)
    summary = _summary(cs, pc, turning, series, th, geometry is not None)
    t = np.arange(len(ang)) / fps
    return FreeSwimming(
        time_s=t, head_um=head_xyz, average_path_um=avg, path_curvature_per_um=kappa_t,
        path_curvature_3d_per_um=series.get("curvature_3d_per_um"),
        path_torsion_per_um=series.get("torsion_per_um"), body_angle_rad=ang,
        head_frame_um=wave, head_frame_s_um=s,
        lateral_um=_lateral(head_xyz, avg), steering=_steering(res, kappa_t, turning_t, fps),
        theory=th, summary=summary)


def _in_plane_turning(geometry, s: np.ndarray, phase: np.ndarray, fps: float
                      ) -> float | None:
    """Whole-beat mean rate (Hz) of the head frame's turning about the beat plane's normal:
    Ω_n of Bᵀ dB/dt, B = [h1, n × h1, n] with h1 the head axis in the plane."""
    n = geometry.normal
    k = max(1, int(np.argmin(np.abs(s - HEAD_AXIS_UM))))
    ch = geometry.points_um[:, k] - geometry.points_um[:, 0]
    ch = np.where(np.isfinite(ch), ch, 0.0)
    h1 = ch - (ch * n).sum(axis=1, keepdims=True) * n
    h1 /= np.linalg.norm(h1, axis=1, keepdims=True)
    h2 = np.cross(n, h1)
    # the rate of h1 about n: (dh1/dt) · h2
    rate = (np.gradient(h1, axis=0) * fps * h2).sum(axis=1)
    if not whole_beats(phase):
        return None
    from flagella.theory.balance import whole_beat_mean

    return float(whole_beat_mean(np.nan_to_num(rate), np.maximum.accumulate(phase))
                 / (2 * np.pi))


def _lateral(head, avg):
    from flagella.analysis.casa import lateral_displacement

    return lateral_displacement(head, avg)


def _s16(res, speed_um_per_s: float) -> dict:
    """S16: C = 2π Ω_t / v, Ω_t the tethered rotation predicted for this beat."""
    pred = getattr(res, "predictions", None)
    out = {"s16_tethered_rotation_hz": None, "s16_path_curvature_per_um": None,
           "s16_note": "the in-plane analysis made no rotation prediction (theory off?)"}
    if pred is None or not speed_um_per_s:
        return out
    rec = dict(pred.recommended) if pred.recommended else {}
    key, val = rec.get("estimate"), rec.get("rotation_hz")
    if val is None or not np.isfinite(val):
        return out
    return {"s16_tethered_rotation_hz": float(val),
            "s16_path_curvature_per_um": float(2 * np.pi * val / speed_um_per_s),
            "s16_note": f"S16 with the tethered rotation predicted for this beat ({key}) and "
                        "the measured VAP: the paper's assumption that a free cell turns as "
                        "it would when tethered"}


def _median(x) -> float | None:
    if x is None:
        return None
    x = np.asarray(x, float)
    return float(np.nanmedian(x)) if np.isfinite(x).any() else None


def _summary(cs: dict, pc: dict, turning, series: dict, th: dict | None, three_d: bool
             ) -> dict:
    c = pc["path_curvature_per_um"]
    out = {k: cs[k] for k in ("vcl_um_per_s", "vap_um_per_s", "vsl_um_per_s", "lin", "str",
                              "wob", "alh_um", "bcf_hz")}
    out.update({
        "path_curvature_per_um": c,
        "path_curvature_ci95_per_um": pc["path_curvature_ci95_per_um"],
        "path_radius_um": (1.0 / c if c else None),
        "path_length_um": pc["path_length_um"],
        "path_curvature_definition": (
            "total turning of the beat-averaged head path's direction over its length, in "
            "the recording's x-y frame (counter-clockwise positive); interval: Student-t "
            f"over blocks of {pc['block_beats']} whole beats ({pc['n_blocks']} blocks)"),
        "body_turning_rate_hz": turning,
        "body_turning_rate_definition": "rate of the head axis's angle in x-y over whole beats "
                                        "(counter-clockwise positive)",
        "alh_max_um": cs["alh_max_um"], "mad_deg": cs["mad_deg"],
        "vcl_60hz_um_per_s": cs["vcl_60hz_um_per_s"],
        "casa_definition": cs["casa_definition"],
        "casa_duration_s": cs["casa_duration_s"],
    })
    if three_d:
        out["path_curvature_3d_median_per_um"] = _median(series.get("curvature_3d_per_um"))
        out["path_torsion_median_per_um"] = _median(series.get("torsion_per_um"))
    if th is not None:
        out["theory"] = {k: v for k, v in th.items() if not k.startswith("_")}
    return out
