"""``summary.json`` of an analysis, written from the stages' results by :func:`build_summary`
(the only place it is built).
"""

from __future__ import annotations

import numpy as np

from flagella.analysis.attribution import (
    RotationByHarmonic,
)
from flagella.analysis.beat import BeatPhase
from flagella.analysis.harmonics import (
    HarmonicProfile,
)
from flagella.analysis.limit_cycle import LimitCycle
from flagella.analysis.modes import ShapeModes
from flagella.analysis.params import AnalysisParams
from flagella.analysis.power import DissipatedPower
from flagella.analysis.predictions import Predictions
from flagella.analysis.shape_balance import ShapeBalance
from flagella.analysis.spectral import (
    Spectrogram,
)
from flagella.analysis.stages import (
    CorrelationStage,
    CurvatureStage,
    HarmonicsStage,
    RotationStage,
    StageLog,
    circular_mean,
    finite_or_none,
    flagellum_length,
    pearson,
)
from flagella.analysis.steering import Steering
from flagella.analysis.stimulus import StimulusComparison
from flagella.io.recording import Recording

__all__ = ["C2_RESOLVED_FLOOR_RATIO", "build_summary"]

#: C2 counts as resolved when it exceeds its noise floor (√⟨N⟩, the RMS amplitude that the
#: noise alone puts at 2f) this many times; pure noise gives C2 below about one floor.
C2_RESOLVED_FLOOR_RATIO = 2.0


def _second_harmonic(prof: HarmonicProfile, sref: Spectrogram, ref: float, s: np.ndarray,
                     jr: int, stability: dict, p: AnalysisParams, log: StageLog) -> dict:
    """The ``second_harmonic`` entry, with the resolved test against the noise floor."""
    _, phase_sd = circular_mean(sref.phase_rad, sref.c2)
    c2, floor = float(prof.c2_per_um[jr]), float(prof.noise_floor_per_um[jr])
    ratio = c2 / floor if floor > 0 else (float("inf") if c2 > 0 else 0.0)
    resolved = bool(ratio >= C2_RESOLVED_FLOOR_RATIO)
    lo, hi = prof.c2_ci95_per_um[jr]
    if not resolved:
        log.warnings.append(
            f"the second harmonic at s0 = {ref:g} µm (C2 = {c2:.4f} 1/µm) is not "
            f"distinguishable from the noise floor ({floor:.4f} 1/µm, the amplitude tracking "
            f"noise alone puts at 2f): it is {ratio:.1f}x the floor, resolved needs "
            f"{C2_RESOLVED_FLOOR_RATIO:g}x; it may be tracking noise")
    return {
        "amplitude_per_um": c2,
        "ci95_per_um": prof.c2_ci95_per_um[jr].tolist(),
        "ci95_meaning": (
            f"{p.confidence_level:.0%} interval of the recording's mean C2 over windows: "
            "wide when C2 waxes and wanes between independent windows (a real modulation "
            "of the beat); whether C2 is above tracking noise is 'resolved'"),
        "ci95_excludes_zero": bool(lo > 0),
        "noise_floor_per_um": floor,
        "over_noise_floor": ratio,
        "resolved": resolved,
        "resolved_rule": f"C2 >= {C2_RESOLVED_FLOOR_RATIO:g} x noise floor",
        "phase_rad": float(prof.phi_rad[jr]),
        "phase_ci95_rad": prof.phi_ci95_rad[jr].tolist(),
        "phase_spread_rad": phase_sd,
        "intensity_per_um": float(np.mean(sref.c2 * np.sin(sref.phase_rad))),
        "wavelength_um": prof.wavelength2_um,
        "wavelength_ci95_um": _lst(prof.wavelength2_ci95_um),
        "s0_um": ref,
        "s0_column_um": float(s[jr]),
        "estimator": p.harmonics_from,
        "by_estimator": {
            "smoothed_per_um": stability["c2_smoothed_per_um"],
            "raw_per_um": stability["c2_raw_per_um"],
            "modes_per_um": dict(zip([str(n) for n in stability["n_modes"]],
                                     stability["c2_modes_per_um"], strict=True)),
        },
    }


def _beat_entries(beat: BeatPhase | None, hs: HarmonicsStage, p: AnalysisParams) -> dict:
    prof = hs.profile
    f0 = hs.fundamental_hz
    fm = prof.fundamental_hz
    f_ci = [f0 + prof.fundamental_ci95_hz[0] - fm, f0 + prof.fundamental_ci95_hz[1] - fm]
    return {
        "beat_frequency_hz": beat.beat_frequency_hz if beat else None,
        "beat_frequency_ci95_hz": list(beat.ci95_hz) if beat else None,
        "beat_frequency_range_hz": list(beat.range_hz) if beat else None,
        "beat_frequency_definition": (
            "mean rate of the beat phase (beats per second): Hilbert phase of the curvature "
            "band-passed around the spectral peak, combined coherently along s; interval "
            "from the variation of the phase rate over blocks of >= 4 beats, so it includes "
            "the beat's frequency modulation"),
        "fundamental_hz": f0,
        "fundamental_ci95_hz": f_ci,
        "fundamental_definition": (
            "the highest peak of the summed spectrum of the curvature: the beat rate only "
            "when the beat is not frequency-modulated (a side band otherwise); interval from "
            "the per-window rates"),
    }


def _rotation_entries(rot: RotationStage, corr: CorrelationStage | None,
                      sref: Spectrogram, ref: float) -> dict:
    out = {
        "rotation_hz": rot.summary,
        "tether_um": rot.tether_um.tolist() if rot.tether_um is not None else None,
        "tether_estimated": rot.tether_estimated,
        "correlation": None,
    }
    if corr is not None:
        cc = corr.correlation
        a = rot.omega_at_windows_hz / sref.fundamental_hz
        out["correlation"] = {
            "R": finite_or_none(cc.R), "R_ci95": corr.ci95,
            "phi0_rad": finite_or_none(cc.phi0_rad), "s0_um": ref,
            "R_other_s0": {f"{s0:g}": finite_or_none(r) for s0, r in corr.other.items()},
            "R_mean_curvature": finite_or_none(corr.c0),
            "R_centred": pearson(a, sref.c2 * np.sin(sref.phase_rad + cc.phi0_rad)),
            "definition": "cosine similarity <a b>/sqrt(<a^2><b^2>), a = Omega/omega0, "
                          "b = C2 sin(phi + phi0) (eq. 6 with its denominator corrected)",
            **(corr.assessment or {}),
        }
    return out


def build_summary(recording: Recording, p: AnalysisParams, cs: CurvatureStage,
                  modes: ShapeModes, lc: LimitCycle | None, beat: BeatPhase | None,
                  hs: HarmonicsStage, rot: RotationStage, corr: CorrelationStage | None,
                  power: DissipatedPower | None, stim: StimulusComparison | None,
                  attr: RotationByHarmonic | None, steer: Steering | None,
                  pred: Predictions | None, log: StageLog, *, beat_in_range: bool | None = None,
                  shape: ShapeBalance | None = None) -> dict:
    """The ``summary.json`` dict from the stages' results (the only place it is built);
    ``beat_in_range``: whether the spectral peak lies in ``p.beat_range_hz``."""
    kymo, ref, prof = cs.kymograph, cs.reference_s0_um, hs.profile
    c, s = kymo.curvature_per_um, kymo.s_um
    sref = hs.spectrograms[ref]
    j_of = {s0: int(np.argmin(np.abs(s - s0))) for s0 in cs.s0_list}
    jr = j_of[ref]
    k = hs.wavenumber_per_um
    pv = lc.phase_velocity_hz[np.isfinite(lc.phase_velocity_hz)] if lc else np.array([])
    second = _second_harmonic(prof, sref, ref, s, jr, hs.stability, p, log)
    ci_note = (f"{p.confidence_level:.0%} intervals. Amplitudes: sqrt(<|A|^2> - <noise "
               "power>) over windows (noise power from the rough part of the curvature "
               "along s); C0, C1, C2, phase, fundamental: Student-t on the standard error of "
               "a window mean, from the variance of windows that share no frame times the "
               "exact overlap factor of Hann windows: intervals of the recording's mean, "
               "which include the real modulation of the beat; wavelengths and R: "
               "bias-corrected percentile interval of a circular moving-block bootstrap over "
               "windows; beat rate and rotation by harmonic: Student-t over blocks of beats; "
               "mean rotation over whole beats: jitter of the angle one beat apart and the "
               "spread over start offsets")
    summary = {
        "source": recording.source, "fps": float(recording.fps), "n_frames": c.shape[0],
        "duration_s": c.shape[0] / float(recording.fps),
        "tracked_length_um": kymo.tracked_length_um,
        "flagellum_length_um": flagellum_length(kymo),
        **_beat_entries(beat, hs, p),
        "beat_range_hz": {"range": list(p.beat_range_hz), "in_range": beat_in_range},
        "first_harmonic_amplitude_per_um": float(prof.c1_per_um[jr]),
        "first_harmonic_ci95_per_um": prof.c1_ci95_per_um[jr].tolist(),
        "first_harmonic_wavelength_um": prof.wavelength1_um,
        "first_harmonic_wavelength_ci95_um": _lst(prof.wavelength1_ci95_um),
        "second_harmonic": second,
        "c0_per_um": float(prof.c0_per_um[jr]),
        "c0_ci95_per_um": prof.c0_ci95_per_um[jr].tolist(),
        "intervals": ci_note,
        "harmonics_by_s0": {
            f"{s0:g}": {
                "s0_um": sp.s0_um,
                "fundamental_hz": float(np.median(sp.fundamental_hz)),
                "c0_per_um": float(prof.c0_per_um[j_of[s0]]),
                "c0_ci95_per_um": prof.c0_ci95_per_um[j_of[s0]].tolist(),
                "c1_per_um": float(prof.c1_per_um[j_of[s0]]),
                "c1_ci95_per_um": prof.c1_ci95_per_um[j_of[s0]].tolist(),
                "c2_per_um": float(prof.c2_per_um[j_of[s0]]),
                "c2_ci95_per_um": prof.c2_ci95_per_um[j_of[s0]].tolist(),
                "c2_noise_floor_per_um": float(prof.noise_floor_per_um[j_of[s0]]),
                "phase_rad": float(prof.phi_rad[j_of[s0]]),
                "phase_ci95_rad": prof.phi_ci95_rad[j_of[s0]].tolist(),
            }
            for s0, sp in hs.spectrograms.items()
        },
        "harmonics_along_s": {
            "s_um": prof.s_um, "c1_per_um": prof.c1_per_um,
            "c1_ci95_per_um": prof.c1_ci95_per_um, "c2_per_um": prof.c2_per_um,
            "c2_ci95_per_um": prof.c2_ci95_per_um, "phi_rad": prof.phi_rad,
            "phi_ci95_rad": prof.phi_ci95_rad, "noise_floor_per_um": prof.noise_floor_per_um,
        },
        "mean_curvature_per_um": float(prof.c0_per_um[jr]),
        "mean_curvature_ci95_per_um": prof.c0_ci95_per_um[jr].tolist(),
        "mean_curvature_profile_per_um": c.mean(axis=0),
        "mean_curvature_flagellum_per_um": float(np.mean(c)),
        "c0_over_c2": float(np.median(np.abs(sref.c0) / sref.c2)),
        "curvature_rms_per_um": float(np.sqrt(np.mean(c**2))),
        "wavelength_um": float(2 * np.pi / abs(k)) if k != 0 else None,
        "wavenumber_per_um": k,
        **_rotation_entries(rot, corr, sref, ref),
        "rotation_by_harmonic": attr.to_dict() if attr is not None else None,
        "balance_on_tracked_shapes": (shape.to_dict((rot.summary or {}).get("mean"))
                                      if shape is not None else None),
        "steering": steer.to_dict() if steer is not None else None,
        "modes": {
            "variance_fraction": modes.variance_fraction,
            "n_significant": modes.n_significant,
            "eigenvalues_per_um2": modes.eigenvalues,
        },
        "phase_velocity_hz": (
            {"min": float(pv.min()), "max": float(pv.max()), "mean": lc.mean_frequency_hz}
            if len(pv) else None),
        "power": (
            {"dissipated_fw": power.total_fw, "fit_p0_fw_per_um": power.fit_p0_fw_per_um,
             "fit_p1_fw_per_um2": power.fit_p1_fw_per_um2}
            if power is not None else None),
        "stimulus": stim.to_dict() if stim is not None else None,
        "missing": {
            "empty_frames": int(len(kymo.empty_frames)),
            "filled_fraction": kymo.filled_fraction,
        },
        "unavailable": sorted(set(log.unavailable)),
        "warnings": log.warnings,
        "params": p.to_dict(),
    }
    if pred is not None:
        summary.update(pred.summary_entries())
    if attr is not None:
        summary["summary_sentence"] = attr.sentence
    return summary


def _lst(x) -> list | None:
    return None if x is None else [float(v) for v in x]


