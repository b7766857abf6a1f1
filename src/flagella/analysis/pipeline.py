"""The complete waveform analysis of one recording (issue "Foundation"; the paper's
Results and Methods sections, Suppl. Figs. 1–5; issues 14 and 17).

:func:`analyze` runs the named stages of :mod:`flagella.analysis.stages` on a
:class:`~flagella.io.recording.Recording`, each returning a small typed result
(``CurvatureStage``, ``HarmonicsStage``, ``RotationStage``, …), and
:func:`~flagella.analysis.summary.build_summary` writes the ``summary`` dict that
``flagella analyze`` saves as ``summary.json`` from them; nothing else edits the summary.
It returns an :class:`AnalysisResult` holding every array. The steering stage's statistics
are :mod:`flagella.analysis.steering`, the one balance on the tracked shapes
:mod:`flagella.analysis.shape_balance`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from flagella.analysis.attribution import (
    RotationByHarmonic,
)
from flagella.analysis.beat import BeatPhase
from flagella.analysis.correlation import (
    Correlation,
)
from flagella.analysis.harmonics import (
    HarmonicProfile,
)
from flagella.analysis.kymograph import Kymograph
from flagella.analysis.limit_cycle import LimitCycle
from flagella.analysis.modes import ShapeModes
from flagella.analysis.params import AnalysisParams
from flagella.analysis.power import DissipatedPower, dissipated_power
from flagella.analysis.predictions import Predictions
from flagella.analysis.stages import (
    RotationStage,
    StageLog,
    attribution_stage,
    beat_range_stage,
    beat_stage,
    correlation_stage,
    curvature_stage,
    harmonics_stage,
    modes_stage,
    operators_stage,
    predictions_stage,
    rotation_stage,
    shape_balance_stage,
    spectral_peak_stage,
    steering_stage,
    window_beat_rates,
)
from flagella.analysis.stimulus import StimulusComparison, compare_stimulus
from flagella.analysis.summary import build_summary
from flagella.errors import InputError
from flagella.io.recording import Recording
from flagella.theory.drag import Drag

__all__ = ["AnalysisResult", "analyze", "build_summary", "window_beat_rates"]


@dataclass(frozen=True)
class AnalysisResult:
    """Everything :func:`analyze` computed. Arrays follow the package conventions.

    Attributes
    ----------
    recording : Recording
    params : AnalysisParams
    kymograph : Kymograph
    fundamental_hz : float
    spectra : dict
        ``freq_hz`` (F,) and ``psd`` (F, len(s0)) at the spectrogram arclengths.
    spectrograms : dict of float -> Spectrogram
        Keyed by the requested s0 (µm).
    reference_s0_um : float
    wavenumber_per_um : float
    modes : ShapeModes
    limit_cycle : LimitCycle or None
    tether_um : ndarray (2,) or None
    tether_estimated : bool
    rotation_angle_rad, rotation_hz : ndarray (T,) or None
    rotation_at_windows_hz : ndarray (K,) or None
    correlation : Correlation or None
    correlation_other : dict of float -> float
        R at the other s0 with φ0 of the reference.
    correlation_c0 : float
    power : DissipatedPower or None
    stimulus : StimulusComparison or None
    summary : dict
    warnings : list of str
    profile : HarmonicProfile or None
        C0, C1, C2, φ along s with intervals and each harmonic's wavelength.
    rotation_se_hz : float or None
        Standard error of Ω(t) (an upper bound, see
        :func:`~flagella.analysis.rotation.rotation_uncertainty`).
    stability : dict
        C2 at the reference s0 by estimator: ``n_modes`` (list), ``c2_modes_per_um``
        (noise-corrected C2 from the first n modes), ``c2_raw_per_um``,
        ``c2_smoothed_per_um``, ``noise_floor_raw_per_um``, ``noise_floor_smoothed_per_um``
        (n from 1 to every column).
    beat : BeatPhase or None
        Beat phase θ(t), rate f(t) and mean beat rate (None: no regular beat).
    rotation_by_harmonic : RotationByHarmonic or None
        Torque balance on shapes rebuilt from phase-locked bands (positions and tether).
    steering : Steering or None
        Ω(t) of the balance on the tracked shapes beside the measured Ω(t).
    predictions : Predictions or None
        Rotation predicted by resistive-force theory.
    free_swimming : FreeSwimming or None
        A free swimmer's path, CASA and theory (issue 22; set by ``flagella.analyze``).
    three_d : ThreeDGeometry or None
        A 3D recording's beat plane, rolling and torsion (issue 22; set by
        ``flagella.analyze``).
    """

    recording: Recording
    params: AnalysisParams
    kymograph: Kymograph
    fundamental_hz: float
    spectra: dict
    spectrograms: dict
    reference_s0_um: float
    wavenumber_per_um: float
    modes: ShapeModes
    limit_cycle: LimitCycle | None
    tether_um: np.ndarray | None
    tether_estimated: bool
    rotation_angle_rad: np.ndarray | None
    rotation_hz: np.ndarray | None
    rotation_at_windows_hz: np.ndarray | None
    correlation: Correlation | None
    correlation_other: dict
    correlation_c0: float
    power: DissipatedPower | None
    stimulus: StimulusComparison | None
    summary: dict
    warnings: list = field(default_factory=list)
    profile: HarmonicProfile | None = None
    rotation_se_hz: float | None = None
    stability: dict = field(default_factory=dict)
    beat: BeatPhase | None = None
    rotation_by_harmonic: RotationByHarmonic | None = None
    steering: object | None = None
    predictions: Predictions | None = None
    # issue 22 (free swimmers, 3D): filled in by flagella.workflow.free_swimmer
    free_swimming: object | None = None
    three_d: object | None = None

    @property
    def time_s(self) -> np.ndarray:
        """Frame times, s, shape (T,)."""
        return np.arange(self.kymograph.curvature_per_um.shape[0]) / self.recording.fps


def analyze(
            recording: Recording,
            params: AnalysisParams | None = None,
            *,
            tether_um: tuple[float, float] | np.ndarray | None = None,
            stimulus_time_s: float | None = None,
            progress: Callable[[str], None] | None = None,
            predictions: bool = True,
) -> AnalysisResult:
    """Run the whole waveform analysis on one recording.

    The stages, in order: curvature (kymograph, s0 columns), shape modes and limit cycle,
    operators along s, beat phase, harmonics (spectra, spectrograms, C0–C2 along s),
    rotation and R, dissipated power, rotation by harmonic, steering over time, rotation
    predictions; :func:`build_summary` then writes the summary from their results.

    Parameters
    ----------
    recording : Recording
        Midlines (T, N, 2) µm, or a curvature kymograph (T, M) 1/µm; ``fps`` must be set.
    params : AnalysisParams, optional
        Paper defaults when omitted.
    tether_um : (float, float), optional
        Tether point in µm; overrides the recording's. Estimated by a circle fit to the
        head-end positions when neither is given.
    stimulus_time_s : float, optional
        Time of a stimulus (e.g. progesterone release), s; adds a before/after comparison.
    progress : callable, optional
        Called with a short message before each step.
    predictions : bool
        Run the last stage, the theory's rotation predictions (``predicted_rotation_hz``;
        ``flagella analyze --no-theory`` skips it).

    Raises
    ------
    InputError, AnalysisError
        For unusable input, with the source and the fix in the message.
    """
    p = params or AnalysisParams()
    say = progress or (lambda msg: None)
    src = recording.source
    if recording.fps is None:
        raise InputError(f"{src}: the frame rate is unknown; pass --fps (frames per second)")
    fps = float(recording.fps)
    log = StageLog()
    drag = Drag(xi_par_nNs_per_um2=p.xi_par, ratio=p.drag_ratio)

    say("curvature")
    cs = curvature_stage(recording, p, log)
    c = cs.kymograph.curvature_per_um
    say("modes")
    modes, lc = modes_stage(c, fps, p, log)
    ops = operators_stage(c, cs.kymograph.s_um, modes, p, log)
    say("spectra")
    f0 = spectral_peak_stage(cs, ops, fps, p, src)
    in_range = beat_range_stage(cs, f0, fps, p, src, log)
    say("beat phase")
    beat = beat_stage(c, f0, fps, p, src, log)
    hs = harmonics_stage(cs, ops, modes, f0, beat, fps, p, log)
    sref = hs.spectrograms[cs.reference_s0_um]
    rot = RotationStage(tether_um=None, tether_estimated=False)
    corr = None
    power = None
    if recording.has_positions:
        say("rotation")
        rot = rotation_stage(recording, sref.time_s, tether_um, fps, beat, f0, p, log)
        if rot.omega_hz is not None:
            say("correlation")
            corr = correlation_stage(rot, hs, cs.reference_s0_um, c, fps, p, log)
        say("power")
        kymo = cs.kymograph
        power = dissipated_power(kymo.points_um, kymo.points_s_um, fps=fps,
                                 xi_par=p.xi_par, xi_perp=p.xi_perp)
    stim = None
    if stimulus_time_s is not None:
        stim = compare_stimulus(sref, rot.omega_at_windows_hz, stimulus_time_s,
                                phi0_rad=corr.correlation.phi0_rad if corr else 0.0)
    say("rotation by harmonic")
    shape = shape_balance_stage(recording, cs.kymograph, rot, fps, drag, p)
    attr = attribution_stage(cs.kymograph, beat, rot, fps, drag, p, log)
    say("steering over time")
    steer = steering_stage(cs, hs, ops, rot, shape, attr, fps,
                           beat.beat_frequency_hz if beat is not None else f0, p)
    pred = None
    if predictions:
        say("theory predictions")
        pred = predictions_stage(cs, hs, beat, attr, rot.tether_um, shape, fps, drag,
                                 p, log)
    summary = build_summary(recording, p, cs, modes, lc, beat, hs, rot, corr, power, stim,
                            attr, steer, pred, log, beat_in_range=in_range, shape=shape)
    return AnalysisResult(
        recording=recording, params=p, kymograph=cs.kymograph, fundamental_hz=hs.fundamental_hz,
        spectra={"freq_hz": hs.freq_hz, "psd": hs.psd,
                 "s0_um": [float(cs.kymograph.s_um[j]) for j in cs.cols]},
        spectrograms=hs.spectrograms, reference_s0_um=cs.reference_s0_um,
        wavenumber_per_um=hs.wavenumber_per_um, modes=modes, limit_cycle=lc,
        tether_um=rot.tether_um, tether_estimated=rot.tether_estimated,
        rotation_angle_rad=rot.angle_rad, rotation_hz=rot.omega_hz,
        rotation_at_windows_hz=rot.omega_at_windows_hz,
        correlation=corr.correlation if corr else None,
        correlation_other=corr.other if corr else {},
        correlation_c0=corr.c0 if corr else float("nan"),
        power=power, stimulus=stim, summary=summary, warnings=log.warnings,
        profile=hs.profile, rotation_se_hz=rot.se_hz, stability=hs.stability,
        beat=beat, rotation_by_harmonic=attr, steering=steer, predictions=pred,
    )


