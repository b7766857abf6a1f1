"""The free-swimming and 3D parts of ``flagella.analyze`` (issue 22).

:func:`in_plane_recording` gives the recording the waveform analysis runs on: a 3D
recording's beat plane in its rolling head frame (:mod:`flagella.analysis.three_d`), a 2D
recording as it is. :func:`add_free_swimming` then adds, to the analysis result, the
``three_d`` block (3D) and the ``free_swimming`` block (a free swimmer:
``free_swimmer=True``, or a 3D recording whose head travels), with the objects behind them
on ``AnalysisResult.three_d`` and ``AnalysisResult.free_swimming`` for the report.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

__all__ = ["in_plane_recording", "add_free_swimming", "head_travels", "MIN_TRAVEL_UM"]

#: A 3D cell whose head's beat-averaged path is longer than this (µm) swims freely.
MIN_TRAVEL_UM = 10.0


def in_plane_recording(rec, params):
    """``(recording to analyse in the plane, ThreeDGeometry or None)``."""
    if not rec.has_z:
        return rec, None
    from flagella.analysis.three_d import beat_plane_recording, three_d_geometry

    geom = three_d_geometry(rec, min_coverage=params.min_coverage,
                            max_gap_frames=params.max_gap_frames)
    return beat_plane_recording(geom, rec), geom


def head_travels(rec) -> bool:
    """True when the first point's chord from its first to last tracked position is longer
    than MIN_TRAVEL_UM (a tethered cell's head stays put)."""
    m = rec.midlines_um
    ok = np.isfinite(m[:, 0]).all(axis=1)
    if ok.sum() < 2:
        return False
    p = m[ok, 0]
    return bool(np.linalg.norm(p[-1] - p[0]) > MIN_TRAVEL_UM)


def _phase(res, fps: float, warn: Callable[[str], None]) -> tuple[np.ndarray, dict]:
    """The beat phase of the in-plane analysis, or one with 2-beat blocks for a short
    recording (its interval needs 2 blocks; f(t) smoothed over 0.05 s), or a constant rate
    at the spectral peak."""
    from flagella.analysis.beat import beat_phase
    from flagella.errors import AnalysisError

    if res.beat is not None:
        return res.beat.phase_rad, {}
    c = res.kymograph.curvature_per_um
    try:
        b = beat_phase(c, fps, min_block_beats=2.0, smoothing_s=0.05,
                       peak_hz=res.fundamental_hz,
                       min_hz=res.params.min_beat_hz, max_hz=res.params.max_beat_hz)
    except AnalysisError as e:
        msg = (f"free swimming: no beat phase ({e}); the beat-averaged path uses a constant "
               f"rate at the spectral peak, {res.fundamental_hz:.2f} Hz")
        warn(msg)
        return 2 * np.pi * res.fundamental_hz * np.arange(c.shape[0]) / fps, {"warning": msg}
    msg = (f"the beat phase needed blocks of 2 beats (the recording is too short for the "
           f"default 4): beat_frequency_hz = {b.beat_frequency_hz:.2f} Hz")
    warn(msg)
    return b.phase_rad, {"beat_frequency_hz": b.beat_frequency_hz,
                         "beat_frequency_ci95_hz": list(b.ci95_hz), "warning": msg,
                         "beat": b}


def add_free_swimming(res, rec, geom, *, free_swimmer: bool, theory: bool,
                      warn: Callable[[str], None]):
    """The result with the ``three_d`` and ``free_swimming`` blocks (when they apply)."""
    from flagella.analysis.free_swimming import free_swimming_analysis
    from flagella.analysis.three_d import three_d_summary

    free = free_swimmer or (geom is not None and head_travels(rec))
    if geom is None and not free:
        return res
    fps = float(rec.fps)
    phase, fallback = _phase(res, fps, warn)
    summary = dict(res.summary)
    beat = res.beat
    if fallback.get("beat") is not None and summary.get("beat_frequency_hz") is None:
        beat = fallback["beat"]  # the fit runs its model at this rate (fitting.fit.beat_rate)
        summary["beat_frequency_hz"] = fallback["beat_frequency_hz"]
        summary["beat_frequency_ci95_hz"] = fallback["beat_frequency_ci95_hz"]
        summary["unavailable"] = [u for u in summary.get("unavailable", [])
                                  if u != "beat_frequency_hz"]
    if fallback.get("warning"):
        summary["warnings"] = [*summary.get("warnings", []), fallback["warning"]]
    fs = td = None
    if geom is not None:
        td = three_d_summary(geom, phase, fps)
        summary["three_d"] = td
    steer = None
    if free:
        fs = free_swimming_analysis(rec, res, phase_rad=phase, geometry=geom, theory=theory)
        summary["free_swimming"] = fs.summary
        steer = _steering(res, fs, phase, fps)
        summary["steering"] = steer.to_dict() if steer is not None else None
        if geom is not None:
            summary["warnings"] = [w for w in summary.get("warnings", [])
                                   if not w.startswith("the tether point cannot be estimated")]
    return replace(res, summary=summary, free_swimming=fs, three_d=geom, beat=beat,
                   steering=steer if free else res.steering)


def _steering(res, fs, phase: np.ndarray, fps: float):
    """Steering over time of a free swimmer: the curvature of its beat-averaged path per
    window of whole beats against the drivers, with the statistics and the verdict of the
    tethered cell's (:mod:`flagella.analysis.steering`)."""
    from flagella.analysis.harmonics import smoothing_matrix
    from flagella.analysis.steering import steering_over_time

    k = res.kymograph
    c = k.curvature_per_um
    p = res.params
    ds = float(k.s_um[1] - k.s_um[0]) if len(k.s_um) > 1 else p.ds_um
    sm = smoothing_matrix(c.shape[1], ds_um=ds, width_um=p.smoothing_um or 12.6,
                          order=p.smoothing_order)
    beat_hz = (phase[-1] - phase[0]) / (2 * np.pi) * fps / (len(phase) - 1)
    return steering_over_time(
        curvature_per_um=c, s_um=k.s_um, phase_rad=phase, fps=fps, beat_hz=beat_hz,
        reference_column=int(np.argmin(np.abs(k.s_um - res.reference_s0_um))),
        k_per_um=res.wavenumber_per_um, angle_rad=fs.body_angle_rad,
        harmonic_curvature_per_um=None if sm is None else c @ sm.T,
        path_um=fs.average_path_um, seed=p.seed)
