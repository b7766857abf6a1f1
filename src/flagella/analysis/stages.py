"""The named stages of :func:`flagella.analysis.pipeline.analyze`, each returning a small
typed result (:class:`CurvatureStage`, :class:`HarmonicsStage`, :class:`RotationStage`, …)
from the results of the stages before it; the summary is written from them by
:mod:`flagella.analysis.summary`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flagella.analysis.attribution import (
    RotationByHarmonic,
    balance_of_curvature_bands,
    junction_series_rad,
    rotation_by_harmonic,
)
from flagella.analysis.beat import BeatPhase, beat_phase
from flagella.analysis.beat_range import beat_range_check
from flagella.analysis.beat_windows import linear_phase
from flagella.analysis.caveats import rank_two_caveat
from flagella.analysis.correlation import (
    Correlation,
    correlation_assessment,
    cosine_similarity,
    second_harmonic_correlation,
)
from flagella.analysis.harmonics import (
    HarmonicProfile,
    amplitude_from_power,
    block_bootstrap_indices,
    noise_gain,
    profile_from_windows,
    smoothing_matrix,
    window_harmonics,
)
from flagella.analysis.kymograph import Kymograph, kymograph_from_midlines
from flagella.analysis.limit_cycle import LimitCycle, limit_cycle
from flagella.analysis.modes import ShapeModes, shape_modes
from flagella.analysis.params import AnalysisParams
from flagella.analysis.predictions import Predictions, compute_predictions
from flagella.analysis.rotation import (
    constant_head_tether,
    first_tracked_points,
    fit_tether,
    line_fit_rotation,
    rotation_angle,
    rotation_summary,
    rotation_uncertainty,
    smoothed_rotation_angle,
    tether_fit_problem,
    whole_beat_rotation,
)
from flagella.analysis.shape_balance import ShapeBalance, shape_balance
from flagella.analysis.spectral import (
    Spectrogram,
    fundamental_frequency,
    power_spectrum,
    spectrogram,
    wavenumber,
    window_fundamentals,
    window_starts,
    windows_of,
)
from flagella.analysis.steering import Steering, steering_over_time
from flagella.errors import AnalysisError, ParameterError
from flagella.io.recording import Recording
from flagella.theory.drag import Drag

__all__ = ["CorrelationStage", "CurvatureStage", "HarmonicsStage", "Operators",
           "RotationStage", "StageLog", "attribution_stage", "beat_range_stage", "beat_stage",
           "circular_mean", "correlation_stage", "curvature_stage", "finite_or_none",
           "flagellum_length", "harmonics_stage", "modes_stage", "operators_stage", "pearson",
           "predictions_stage", "rotation_stage", "shape_balance_stage", "spectral_peak_stage",
           "steering_stage", "tether_stage", "window_beat_rates", "window_flagellum_mean"]


def circular_mean(a: np.ndarray, w: np.ndarray | None = None) -> tuple[float, float]:
    z = np.exp(1j * np.asarray(a))
    m = np.average(z, weights=w)
    return float(np.angle(m)), float(np.sqrt(max(-2 * np.log(max(abs(m), 1e-12)), 0.0)))


def pearson(a: np.ndarray, b: np.ndarray) -> float | None:
    """Pearson correlation; None when either series is constant to 1e-4 of its size."""
    out = []
    for x in (np.asarray(a, dtype=float), np.asarray(b, dtype=float)):
        d = x - np.mean(x)
        if np.sqrt(np.mean(d**2)) <= 1e-4 * (np.sqrt(np.mean(x**2)) + 1e-300):
            return None
        out.append(d)
    return float(np.mean(out[0] * out[1]) / np.sqrt(np.mean(out[0] ** 2) * np.mean(out[1] ** 2)))


def finite_or_none(x) -> float | None:
    x = float(x)
    return x if np.isfinite(x) else None


# Each stage takes what it needs and returns a small typed result; :func:`build_summary`
# turns them into the summary dict. ``log`` collects warnings and unavailable outputs.


@dataclass
class StageLog:
    warnings: list = field(default_factory=list)
    unavailable: list = field(default_factory=list)


@dataclass(frozen=True)
class CurvatureStage:
    """The kymograph and the arclengths analysed.

    Attributes
    ----------
    kymograph : Kymograph
    starts : ndarray of int, shape (K,)
        First frame of each spectrogram window.
    s0_list : list of float
        Requested s0 inside the tracked range, µm.
    reference_s0_um : float
    cols : list of int
        Column of each s0.
    """

    kymograph: Kymograph
    starts: np.ndarray
    s0_list: list
    reference_s0_um: float
    cols: list


@dataclass(frozen=True)
class Operators:
    """Linear operators along s: the smoother, the analysed curvature and the noise probe."""

    smoother: np.ndarray | None
    analysed: np.ndarray
    c_smooth: np.ndarray
    c_spec: np.ndarray
    probe: dict | None


@dataclass(frozen=True)
class HarmonicsStage:
    """Spectra, spectrograms and the harmonics along s.

    Attributes
    ----------
    fundamental_hz : float
        Spectral peak of the analysed curvature, Hz.
    freq_hz, psd : ndarray
        Power spectra at the s0 columns.
    f_win_hz : ndarray, shape (K,)
        Beat rate of each window (from the beat phase; the window's spectral peak without
        one), Hz.
    wavenumber_per_um : float
    spectrograms : dict of float -> Spectrogram
    window_harmonics : WindowHarmonics
    profile : HarmonicProfile
    stability : dict
    """

    fundamental_hz: float
    freq_hz: np.ndarray
    psd: np.ndarray
    f_win_hz: np.ndarray
    wavenumber_per_um: float
    spectrograms: dict
    window_harmonics: object
    profile: HarmonicProfile
    stability: dict


@dataclass(frozen=True)
class RotationStage:
    """The tether and the measured rotation."""

    tether_um: np.ndarray | None
    tether_estimated: bool
    angle_rad: np.ndarray | None = None
    omega_hz: np.ndarray | None = None
    omega_at_windows_hz: np.ndarray | None = None
    se_hz: float | None = None
    mean_half_width_hz: float | None = None
    summary: dict | None = None
    window: object | None = None
    phase_rad: np.ndarray | None = None


@dataclass(frozen=True)
class CorrelationStage:
    """R at the reference s0 and its companions."""

    correlation: Correlation
    other: dict
    c0: float
    ci95: list | None
    assessment: dict | None = None


def curvature_stage(recording: Recording, p: AnalysisParams, log: StageLog) -> CurvatureStage:
    """Curvature kymograph, spectrogram windows and the s0 columns."""
    src = recording.source
    if recording.has_positions:
        kymo = kymograph_from_midlines(
            recording.midlines_um, ds_um=p.ds_um, min_coverage=p.min_coverage,
            max_gap_frames=p.max_gap_frames, max_empty_fraction=p.max_empty_fraction,
            source=src,
        )
    else:
        c = recording.curvature_per_um
        ds = recording.curvature_ds_um
        kymo = Kymograph(curvature_per_um=c, s_um=np.arange(c.shape[1]) * ds,
                         tracked_length_um=float((c.shape[1] - 1) * ds))
        log.unavailable += ["rotation_hz", "correlation", "power", "tether_um",
                            "rotation_by_harmonic", "steering"]
    log.warnings += kymo.warnings
    s = kymo.s_um
    starts = window_starts(kymo.curvature_per_um.shape[0], window_frames=p.window_frames,
                           hop_frames=p.hop_frames, source=src)
    s0_list = [s0 for s0 in p.s0_um if s0 <= s[-1] + 1e-9]
    for s0 in p.s0_um:
        if s0 not in s0_list:
            log.warnings.append(
                f"s0 = {s0:g} µm lies beyond the analysed range (0–{s[-1]:.1f} µm); skipped")
    if not s0_list:
        s0_list = [float(s[int(round(0.66 * (len(s) - 1)))])]
        log.warnings.append(
            f"no requested s0 inside the tracked range; using s0 = {s0_list[0]:.1f} µm")
    ref = p.reference_s0_um if p.reference_s0_um in s0_list else max(s0_list)
    if ref != p.reference_s0_um:
        log.warnings.append(
            f"reference s0 {p.reference_s0_um:g} µm unavailable; using {ref:g} µm")
    cols = [int(np.argmin(np.abs(s - s0))) for s0 in s0_list]
    return CurvatureStage(kymograph=kymo, starts=starts, s0_list=s0_list,
                          reference_s0_um=ref, cols=cols)


def modes_stage(c: np.ndarray, fps: float, p: AnalysisParams, log: StageLog
                 ) -> tuple[ShapeModes, LimitCycle | None]:
    """Shape modes and the limit cycle of the first two."""
    modes = shape_modes(c, n_realisations=p.n_noise_realisations,
                        significance_sigmas=p.significance_sigmas, seed=p.seed)
    lc = None
    if c.shape[1] >= 2:
        lc = limit_cycle(modes.amplitudes[:, 0], modes.amplitudes[:, 1], fps=fps,
                         phase_bins=p.phase_bins, normalise=p.limit_cycle_normalise)
    rank2 = rank_two_caveat(modes.variance_fraction)
    if rank2:
        log.warnings.append(rank2)
    if modes.n_significant < 2:
        log.warnings.append(
            f"only {modes.n_significant} shape mode(s) significant against noise; the limit "
            "cycle uses modes 1 and 2 regardless")
    return modes, lc


def operators_stage(c: np.ndarray, s: np.ndarray, modes: ShapeModes, p: AnalysisParams,
                    log: StageLog) -> Operators:
    """The smoother along s, the operator the harmonics are measured with, the probe."""
    n_rec = min(c.shape[1], max(p.min_reconstruction_modes, modes.n_significant))
    ds = float(s[1] - s[0]) if len(s) > 1 else p.ds_um
    eye = np.eye(c.shape[1])
    sm = smoothing_matrix(c.shape[1], ds_um=ds, width_um=p.smoothing_um or 12.6,
                          order=p.smoothing_order)
    if sm is None:
        log.warnings.append(
            f"the analysed range has {c.shape[1]} points, too few to smooth along s or to "
            "probe the tracking noise there; the harmonics come from the raw curvature and "
            "the noise power from the spectrum between the harmonics")
    op = {"smoothed": sm if (sm is not None and p.smoothing_um > 0) else eye,
          "raw": eye}.get(p.harmonics_from)
    if op is None:
        op = modes.modes[:, :n_rec] @ modes.modes[:, :n_rec].T
    c_smooth = c @ sm.T if sm is not None else c
    c_spec = c_smooth if op is sm else c @ op.T
    probe = None if sm is None else {"residual": c - c_smooth, "operator": eye - sm}
    return Operators(smoother=sm, analysed=op, c_smooth=c_smooth, c_spec=c_spec, probe=probe)


def beat_range_stage(cs: CurvatureStage, f0: float, fps: float, p: AnalysisParams, src: str,
                     log: StageLog) -> bool | None:
    """Whether the spectral peak ``f0`` (Hz) lies in the species' range (a warning if not)."""
    jref = cs.cols[cs.s0_list.index(cs.reference_s0_um)]
    in_range, msg = beat_range_check(
        f0, cs.kymograph.curvature_per_um[:, jref], fps=fps, beat_range_hz=p.beat_range_hz,
        search_hz=(p.min_beat_hz, p.max_beat_hz), source=src)
    if msg:
        log.warnings.append(msg)
    return in_range


def beat_stage(c: np.ndarray, f0: float, fps: float, p: AnalysisParams, src: str,
               log: StageLog) -> BeatPhase | None:
    """The beat phase (band centred on the spectral peak ``f0``, Hz), or None (with a
    warning) when the curvature shows no regular beat."""
    try:
        return beat_phase(c, fps, min_hz=p.min_beat_hz, max_hz=p.max_beat_hz, peak_hz=f0,
                          source=src)
    except AnalysisError as e:
        log.warnings.append(
            f"no beat phase ({e}); the per-window harmonics use each window's spectral "
            "peak and beat_frequency_hz is null")
        log.unavailable += ["beat_frequency_hz", "rotation_by_harmonic"]
        return None


def window_beat_rates(phase_rad: np.ndarray, starts: np.ndarray, *, fps: float,
                      window_frames: int) -> np.ndarray:
    """Mean beat rate over each window, (θ(end) − θ(start)) / (2π duration), Hz."""
    a, b = starts, starts + window_frames - 1
    return (phase_rad[b] - phase_rad[a]) * fps / (2 * np.pi * (window_frames - 1))


def spectral_peak_stage(cs: CurvatureStage, ops: Operators, fps: float, p: AnalysisParams,
                        src: str) -> float:
    """The highest peak of the summed spectrum of the analysed curvature at the s0, Hz."""
    return fundamental_frequency(ops.c_spec[:, cs.cols], fps=fps, min_hz=p.min_beat_hz,
                                 max_hz=p.max_beat_hz, source=src)


def harmonics_stage(cs: CurvatureStage, ops: Operators, modes: ShapeModes, f0: float,
                    beat: BeatPhase | None, fps: float, p: AnalysisParams,
                    log: StageLog) -> HarmonicsStage:
    """Per-window beat rates, wavenumber, spectrograms, C0–C2 along s (``f0``: the spectral
    peak, Hz)."""
    c, s = cs.kymograph.curvature_per_um, cs.kymograph.s_um
    c_spec, starts, cols = ops.c_spec, cs.starts, cs.cols
    freq, psd = power_spectrum(c[:, cols], fps=fps)
    jref = cols[cs.s0_list.index(cs.reference_s0_um)]
    if beat is not None:  # demodulate at the local beat rate
        f_win = window_beat_rates(beat.phase_rad, starts, fps=fps,
                                  window_frames=p.window_frames)
    else:
        idx = starts[:, None] + np.arange(p.window_frames)[None, :]
        f_win = window_fundamentals(c_spec[idx, jref], fps=fps, f_guess_hz=f0)
    k, _ = wavenumber(c_spec, s, fps=fps, f_hz=f_win, starts=starts,
                      window_frames=p.window_frames)
    if k <= 0:
        log.warnings.append(
            f"the fundamental travels tip → head (k = {k:.3f} rad/µm); check the point order "
            "(point 0 must be at the head)")
    specs = {s0: spectrogram(c_spec, s, s0, fps=fps, f0_hz=f0, k_per_um=k,
                             window_frames=p.window_frames, hop_frames=p.hop_frames,
                             mean_kymograph=ops.c_smooth, c0_band_um=p.c0_band_um,
                             f_win_hz=f_win)
             for s0 in cs.s0_list}
    wh = _window_harmonics(c_spec, ops.analysed, ops.probe, fps=fps, f_win=f_win,
                           starts=starts, window_frames=p.window_frames)
    if c_spec is ops.c_smooth:
        c0_win = wh.a0
    else:
        hw = np.hanning(p.window_frames + 2)[1:-1]
        c0_win = np.einsum("w,kwm->km", hw / hw.sum(),
                           windows_of(ops.c_smooth, starts, p.window_frames))
    prof = profile_from_windows(wh, s, k1_per_um=k, c0_windows=c0_win, n_boot=p.n_bootstrap,
                                seed=p.seed, level=p.confidence_level)
    specs = {s0: _with_noise(sp, wh, int(np.argmin(np.abs(s - s0)))) for s0, sp in specs.items()}
    stability = _stability(c, ops.smoother, ops.probe, modes, jref, f_win, starts, fps, p)
    return HarmonicsStage(fundamental_hz=f0, freq_hz=freq, psd=psd, f_win_hz=f_win,
                          wavenumber_per_um=k, spectrograms=specs, window_harmonics=wh,
                          profile=prof, stability=stability)


def tether_stage(recording: Recording, tether_um, log: StageLog) -> tuple[np.ndarray | None, bool]:
    """The tether point: given, the recording's, a constant head, or a circle fit."""
    head_tether = constant_head_tether(recording.head_um)
    if tether_um is not None:
        return np.asarray(tether_um, dtype=float), False
    if recording.tether_um is not None:
        return recording.tether_um, False
    if head_tether is not None:
        log.warnings.append(
            f"the head position is the same in every frame, ({head_tether[0]:.2f}, "
            f"{head_tether[1]:.2f}) µm: taken as the tether point")
        return head_tether, False
    tether, radius, arc = fit_tether(first_tracked_points(recording.midlines_um))
    problem = tether_fit_problem(radius, arc)
    if problem is None:
        msg = (f"tether point estimated by a circle fit to the head-end positions: "
               f"({tether[0]:.2f}, {tether[1]:.2f}) µm, radius {radius:.2f} µm, arc "
               f"{np.degrees(arc):.0f}°")
        if arc < 1.5:
            msg += "; the arc is short, so the estimate is uncertain: pass --tether X,Y"
        log.warnings.append(msg)
        return tether, True
    log.warnings.append(
        f"the tether point cannot be estimated: {problem}. The rotation is not measured "
        "(rotation_hz and the correlation R are null); pass --tether X,Y if the tether "
        "point is known")
    log.unavailable += ["rotation_hz", "correlation", "tether_um", "rotation_by_harmonic",
                        "steering"]
    return None, False


def rotation_stage(recording: Recording, window_time_s: np.ndarray, tether_um, fps: float,
                   beat: BeatPhase | None, f0: float, p: AnalysisParams, log: StageLog
                    ) -> RotationStage:
    """Tether, rotation angle α(t), the 1-s-smoothed Ω(t) of the paper and its uncertainty,
    and the mean rotation over the whole beats of the beat phase (of a steady beat at
    ``f0`` Hz without one), on the frames the torque balance reaches."""
    tether, est = tether_stage(recording, tether_um, log)
    if tether is None:
        return RotationStage(tether_um=None, tether_estimated=False)
    n_t = recording.midlines_um.shape[0]
    beat_hz = beat.beat_frequency_hz if beat is not None else f0
    phase = beat.phase_rad if beat is not None else linear_phase(n_t, fps=fps, beat_hz=f0)
    angle = rotation_angle(recording.midlines_um, tether)
    smooth = smoothed_rotation_angle(angle, fps=fps, sigma_s=p.rotation_sigma_s,
                                     end_frames=int(round(fps / beat_hz)))
    omega = np.gradient(smooth) * fps / (2 * np.pi)  # = rotation_velocity
    se, hw = rotation_uncertainty(angle, fps=fps, sigma_s=p.rotation_sigma_s,
                                  level=p.confidence_level, smoothed_rad=smooth)
    wb = whole_beat_rotation(angle, fps=fps, phase_rad=phase, level=p.confidence_level,
                             first_frame=1, last_frame=n_t - 2)
    window = wb.pop("window") if wb is not None else None
    summary = rotation_summary(omega, se_per_time_hz=se, smoothed_mean_hw_hz=hw,
                               whole_beats=wb, line_fit_hz=line_fit_rotation(angle, fps=fps))
    omega_win = np.interp(window_time_s, np.arange(n_t) / fps, omega)
    return RotationStage(tether_um=tether, tether_estimated=est, angle_rad=angle,
                         omega_hz=omega, omega_at_windows_hz=omega_win, se_hz=se,
                         mean_half_width_hz=hw, summary=summary, window=window,
                         phase_rad=phase)


def window_flagellum_mean(c: np.ndarray, time_s: np.ndarray, fps: float,
                          window_frames: int) -> np.ndarray:
    """The flagellum-mean curvature (1/µm) over each spectrogram window (centres
    ``time_s``, s; ``window_frames`` long)."""
    half = 0.5 * window_frames / fps
    t = np.arange(c.shape[0]) / fps
    cmean = c.mean(axis=1)
    return np.array([cmean[(t >= tc - half) & (t < tc + half)].mean() for tc in time_s])


def correlation_stage(rot: RotationStage, hs: HarmonicsStage, ref: float, c: np.ndarray,
                      fps: float, p: AnalysisParams, log: StageLog) -> CorrelationStage:
    """R (eq. 6) at the reference s0, R at the other s0 with the same φ0, and the centred
    correlation of Ω/ω0 with the flagellum-mean curvature C0 (``R_mean_curvature``)."""
    n_t = c.shape[0]
    sref = hs.spectrograms[ref]
    a = rot.omega_at_windows_hz / sref.fundamental_hz
    corr = second_harmonic_correlation(a, sref.c2, sref.phase_rad)
    t_frames = np.arange(n_t) / fps
    other = {s0: cosine_similarity(np.interp(sp.time_s, t_frames, rot.omega_hz)
                                   / sp.fundamental_hz,
                                   sp.c2 * np.sin(sp.phase_rad + corr.phi0_rad))
             for s0, sp in hs.spectrograms.items() if s0 != ref}
    assessment, notes = correlation_assessment(
        a, sref.c2, sref.phase_rad, r=corr.R, phi0_rad=corr.phi0_rad,
        hop_s=p.hop_frames / fps, window_s=p.window_frames / fps, sigma_s=p.rotation_sigma_s,
        n_boot=p.n_bootstrap, seed=p.seed, level=p.confidence_level)
    log.warnings += notes
    ci = _correlation_ci(a, sref.c2 * np.sin(sref.phase_rad + corr.phi0_rad), fps=fps, p=p)
    if ci is None:
        need = ((4 * _r_block(fps, p) - 1) * p.hop_frames + p.window_frames) / fps
        log.warnings.append(
            f"no interval for R: the recording ({n_t / fps:.1f} s) holds fewer than 4 "
            f"independent stretches of the {p.rotation_sigma_s:g}-s smoothed rotation "
            f"(needs >= {need:.0f} s)")
    c0w = window_flagellum_mean(c, sref.time_s, fps, p.window_frames)
    r_c0 = pearson(a, c0w)
    return CorrelationStage(correlation=corr, other=other,
                            c0=float("nan") if r_c0 is None else r_c0, ci95=ci,
                            assessment=assessment)


def attribution_stage(kymo: Kymograph, beat: BeatPhase | None, rot: RotationStage,
                      fps: float, drag: Drag, p: AnalysisParams, log: StageLog
                       ) -> RotationByHarmonic | None:
    """Rotation by phase-locked band (needs positions, a tether and a beat phase), over the
    whole beats of the measured rotation."""
    if beat is None or rot.tether_um is None or kymo.points_um is None or rot.window is None:
        return None
    try:
        return rotation_by_harmonic(kymo.points_um, kymo.curvature_per_um, beat.phase_rad,
                                    fps=fps, tether_um=rot.tether_um, window=rot.window,
                                    drag=drag, level=p.confidence_level)
    except AnalysisError as e:
        log.warnings.append(f"no rotation by harmonic: {e}")
        log.unavailable.append("rotation_by_harmonic")
        return None


def shape_balance_stage(recording: Recording, kymo: Kymograph, rot: RotationStage, fps: float,
                        drag: Drag, p: AnalysisParams) -> ShapeBalance | None:
    """The torque balance on the tracked shapes (:mod:`flagella.analysis.shape_balance`),
    or None without a tether."""
    if rot.tether_um is None or kymo.points_um is None:
        return None
    return shape_balance(kymo.points_um, tether_um=rot.tether_um, fps=fps, drag=drag,
                         window=rot.window, resampled_um=kymo.resampled_um,
                         ds_um=p.ds_um, analysed_length_um=kymo.tracked_length_um)


def steering_stage(cs: CurvatureStage, hs: HarmonicsStage, ops: Operators,
                   rot: RotationStage, shape: ShapeBalance | None,
                   attr: RotationByHarmonic | None, fps: float, beat_hz: float,
                   p: AnalysisParams) -> Steering | None:
    """Steering over time (:mod:`flagella.analysis.steering`): needs a measured rotation."""
    if rot.angle_rad is None or rot.phase_rad is None:
        return None
    kymo = cs.kymograph
    balances = {}
    if shape is not None:
        balances["balance_shapes"] = shape.omega_t_hz
    if attr is not None:
        balances["balance_slow"] = attr.omega_t_hz["0,1"]
        balances["balance_second"] = attr.omega_t_hz["1,2"]
    return steering_over_time(
        curvature_per_um=kymo.curvature_per_um, s_um=kymo.s_um, phase_rad=rot.phase_rad,
        fps=fps, beat_hz=beat_hz, reference_column=cs.cols[cs.s0_list.index(cs.reference_s0_um)],
        k_per_um=hs.wavenumber_per_um, angle_rad=rot.angle_rad,
        harmonic_curvature_per_um=ops.c_spec,
        junction_rad=junction_series_rad(kymo.points_um, rot.tether_um),
        balance_omega_hz=balances, seed=p.seed)


def predictions_stage(cs: CurvatureStage, hs: HarmonicsStage, beat: BeatPhase | None,
                      attr: RotationByHarmonic | None, tether,
                      shape: ShapeBalance | None, fps: float, drag: Drag,
                      p: AnalysisParams, log: StageLog) -> Predictions | None:
    """Rotation predicted by resistive-force theory (:mod:`flagella.analysis.predictions`)."""
    kymo = cs.kymograph
    prof = hs.profile
    jr = cs.cols[cs.s0_list.index(cs.reference_s0_um)]
    k = hs.wavenumber_per_um
    c = kymo.curvature_per_um
    beat_hz = beat.beat_frequency_hz if beat is not None else hs.fundamental_hz
    sref = hs.spectrograms[cs.reference_s0_um]
    c0w = window_flagellum_mean(c, sref.time_s, fps, p.window_frames)
    points = kymo.points_um if tether is not None else None
    if attr is not None:
        bal_h = attr.rotation_hz["0,1,2"]
    elif beat is not None:
        try:
            bal_h = balance_of_curvature_bands(c, kymo.s_um, beat.phase_rad, fps=fps,
                                               drag=drag)
        except AnalysisError:
            bal_h = None
    else:
        bal_h = None
    try:
        pred = compute_predictions(
            c1_per_um=float(prof.c1_per_um[jr]), c2_per_um=float(prof.c2_per_um[jr]),
            phi_rad=float(prof.phi_rad[jr]),
            wavelength_um=float(2 * np.pi / abs(k)) if k != 0 else None,
            length_um=flagellum_length(kymo), beat_hz=beat_hz, c0_per_um=float(np.mean(c)),
            drag=drag, profile=prof, k1_per_um=k, spectrogram=sref, c0_windows_per_um=c0w,
            points_um=points, tether_um=tether, fps=fps, balance_harmonics_hz=bal_h,
            balance_midlines_hz=shape.mean_hz if shape is not None else None,
            s0_um=float(kymo.s_um[jr]))
    except ParameterError as e:
        log.warnings.append(f"no rotation predictions: {e}")
        return None
    if pred is not None:
        log.warnings += pred.warnings
    return pred


def flagellum_length(kymo: Kymograph) -> float:
    return (float(np.nanmedian(kymo.lengths_um)) if kymo.lengths_um is not None
            else kymo.tracked_length_um)



def _window_harmonics(c_spec, op, probe, *, fps, f_win, starts, window_frames):
    """Window harmonics of ``c_spec = c @ op.T``, noise from the probe when there is one."""
    if probe is None:
        return window_harmonics(c_spec, fps=fps, f_win_hz=f_win, starts=starts,
                                window_frames=window_frames)
    return window_harmonics(c_spec, fps=fps, f_win_hz=f_win, starts=starts,
                            window_frames=window_frames, noise_probe=probe["residual"],
                            noise_gain=noise_gain(op, probe["operator"]))


def _with_noise(sp: Spectrogram, wh, j: int) -> Spectrogram:
    """The spectrogram with per-window standard errors from the pipeline's noise estimate."""
    from dataclasses import replace

    n2 = float(np.mean(wh.noise_power[:, j]))
    n1 = float(np.mean(wh.noise_power1[:, j]))
    with np.errstate(divide="ignore"):
        ph = np.sqrt(4 * (n1 / 2) / sp.c1**2 + (n2 / 2) / sp.c2**2)
    k = len(sp.c2)
    return replace(sp, noise_power=wh.noise_power[:, j], c1_se=np.full(k, np.sqrt(n1 / 2)),
                   c2_se=np.full(k, np.sqrt(n2 / 2)), phase_se_rad=ph)


def _stability(c, sm, probe, modes, j, f_win, starts, fps, p) -> dict:
    """Noise-corrected C2 at column j from the raw, smoothed and n-mode curvature."""
    eye = np.eye(c.shape[1])
    g = modes.modes
    ns = list(range(1, c.shape[1] + 1))
    ops = [eye, sm if sm is not None else eye] + [g[:, :n] @ g[:, :n].T for n in ns]
    x = c @ np.stack([op[j] for op in ops], axis=1)  # (T, n_ops): column j of each
    if probe is None:
        wh = window_harmonics(x, fps=fps, f_win_hz=f_win, starts=starts,
                              window_frames=p.window_frames)
    else:
        rows = np.stack([op[j] for op in ops])  # row j of each operator: column j's gain
        gain = noise_gain(rows, np.repeat(probe["operator"][j : j + 1], len(ops), axis=0))
        res = np.repeat(probe["residual"][:, j : j + 1], len(ops), axis=1)
        wh = window_harmonics(x, fps=fps, f_win_hz=f_win, starts=starts,
                              window_frames=p.window_frames, noise_probe=res, noise_gain=gain)
    r = amplitude_from_power(np.abs(wh.a2) ** 2, wh.noise_power, lag=wh.lag_windows,
                             dof=wh.dof, factor=wh.overlap_factor)
    amp, nf = r["amplitude"].tolist(), r["noise_floor"].tolist()
    return {"n_modes": ns, "c2_modes_per_um": amp[2:], "c2_raw_per_um": amp[0],
            "c2_smoothed_per_um": amp[1], "noise_floor_raw_per_um": nf[0],
            "noise_floor_smoothed_per_um": nf[1]}


def _r_block(fps: float, p: AnalysisParams) -> int:
    """Windows per bootstrap block for R."""
    span = p.window_frames + 2 * np.sqrt(np.pi) * p.rotation_sigma_s * fps
    return int(np.ceil(span / p.hop_frames))


def _correlation_ci(a: np.ndarray, b: np.ndarray, *, fps: float, p: AnalysisParams):
    """Moving-block bootstrap interval of the cosine similarity R (φ0 held), or None.

    Blocks span the window plus the correlation length of the Gaussian-smoothed rotation
    (2√π σ); fewer than 4 blocks in the recording give no interval.
    """
    return _block_ci(a, b, fps=fps, p=p, stat=None)


def _block_ci(a: np.ndarray, b: np.ndarray, *, fps: float, p: AnalysisParams, stat=None):
    """Moving-block bootstrap interval of R (``stat`` None) or of ``stat(a, b)``."""
    k = len(a)
    block = _r_block(fps, p)
    if k < 4 * block:
        return None
    idx = block_bootstrap_indices(k, block=block, n_boot=p.n_bootstrap, seed=p.seed)
    aa, bb = a[idx], b[idx]
    if stat is None:
        den = np.sqrt(np.mean(aa**2, axis=1) * np.mean(bb**2, axis=1))
        with np.errstate(invalid="ignore", divide="ignore"):
            r = np.mean(aa * bb, axis=1) / den
    else:
        r = np.array([np.nan if (v := stat(x, y)) is None else v
                      for x, y in zip(aa, bb, strict=True)])
    r = r[np.isfinite(r)]
    if len(r) < 20:
        return None
    lo, hi = np.percentile(r, [50 * (1 - p.confidence_level), 50 * (1 + p.confidence_level)])
    return [float(lo), float(hi)]

