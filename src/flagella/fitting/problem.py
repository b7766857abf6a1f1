"""What every stage of the fit needs (:class:`FitProblem`): the recording's targets and
their bootstrap scatter, the beat rate the model runs at, the start of the tracked
flagellum, the model's fixed parameters and the fitted ones with their first values."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flagella.analysis.attribution import junction_series_rad
from flagella.analysis.pipeline import AnalysisResult
from flagella.errors import ParameterError
from flagella.fitting.evaluate import EvalSpec
from flagella.fitting.parameters import (
    ALL_PARAMETERS,
    K2_NAME,
    FitParameter,
    apply_values,
    select_parameters,
)
from flagella.fitting.targets import WaveformTargets, bootstrap_deviations, waveform_targets

__all__ = ["FitProblem", "MIN_PHASE_POINTS", "beat_rate", "check_options", "initial_values",
           "mean_shape_profile", "set_up", "start_arclength_um"]


#: C2 must be above its noise at this many profile arclengths for φ(s) to count as
#: measured (then k2 is fitted).
MIN_PHASE_POINTS = 3


def start_arclength_um(exp: AnalysisResult, start_um: float | None) -> float:
    """Arclength from the tether to the first tracked point, µm: ``start_um`` when given,
    else the median distance of the first point from the tether, else 7.2 µm (the head and
    midpiece of the paper's model, for a kymograph)."""
    if start_um is not None:
        if not (math.isfinite(start_um) and start_um >= 0):
            raise ParameterError(f"--start-um must be a finite arclength >= 0 µm, got "
                                 f"{start_um}")
        return float(start_um)
    if exp.tether_um is not None and exp.kymograph.points_um is not None:
        d = np.linalg.norm(exp.kymograph.points_um[:, 0] - exp.tether_um, axis=1)
        return float(np.median(d))
    return 7.2  # head + midpiece of the paper's model


def beat_rate(exp: AnalysisResult) -> dict:
    """The beat rate the model runs at: the mean rate of the beat phase, Hz.

    A frequency-modulated beat puts its highest spectral peak (``fundamental_hz``) on a
    side band (issue 14), and Ω scales with the beat rate. Returns ``beat_hz``,
    ``ci95_hz``, ``fundamental_hz`` (the spectral peak, for comparison), ``method`` and
    ``frequency_hz`` (frames,) the instantaneous beat frequency (None without it).
    """
    from flagella.analysis.beat import beat_phase

    bp = exp.beat  # the analysis' own beat phase; without one, beat_phase says why
    if bp is None:
        bp = beat_phase(exp.kymograph.curvature_per_um, float(exp.recording.fps),
                        source=exp.recording.source)
    return {"beat_hz": float(bp.beat_frequency_hz),
            "ci95_hz": [float(x) for x in bp.ci95_hz],
            "fundamental_hz": float(exp.fundamental_hz),
            "method": "mean rate of the beat phase (analysis.beat.beat_phase)",
            "frequency_hz": np.asarray(bp.frequency_hz, dtype=float)}


@dataclass
class FitProblem:
    """What every stage needs: targets, their scatter, the model's frame and start."""

    m: WaveformTargets
    boot: dict
    rot: float | None
    rot_t: np.ndarray | None
    iref: int
    start: float
    length_tracked: float
    length0: float
    p0: object
    params: list
    spec: EvalSpec
    beat: dict
    n_modes: int
    max_tip_um: float
    phase_measured: bool
    median_tip_um: float = 0.0
    #: measured mean junction angle, rad (None: no positions or no head axis)
    junction_rad: float | None = None

    def to_params(self, vals: dict):
        return apply_values(self.p0, vals, length0_um=self.length0)


def check_options(max_evaluations, duration_s, max_tip_um, n_modes) -> None:
    """Refuse options the fit cannot run with (ParameterError), before any work."""
    if isinstance(max_evaluations, bool) or int(max_evaluations) != max_evaluations \
            or max_evaluations < 1:
        raise ParameterError(f"--max-evaluations must be a positive integer, got "
                             f"{max_evaluations!r}")
    for name, v in (("--duration-s", duration_s), ("--max-tip-um", max_tip_um)):
        if not math.isfinite(v) or v < 0 or (name == "--duration-s" and v <= 0):
            raise ParameterError(f"{name} must be a finite number "
                                 f"{'> 0' if name == '--duration-s' else '>= 0'}, got {v}")
    if n_modes not in (2, 3):
        raise ParameterError(f"n_modes must be 2 or 3, got {n_modes}")


def set_up(exp: AnalysisResult, *, base, start_um, duration_s, fit_rotation, max_tip_um,
           also, n_modes, n_boot, options) -> FitProblem:
    """Targets, bootstrap, start of the tracked flagellum, the model's fixed parameters and
    the fitted ones (k2 added whenever φ(s) is measured)."""
    from flagella.simulation.params import FilamentParams

    fps = float(exp.recording.fps)
    kymo, p_an = exp.kymograph, exp.params
    m = waveform_targets(kymo.curvature_per_um, kymo.s_um, fps=fps, n_modes=n_modes,
                         window_frames=p_an.window_frames, hop_frames=p_an.hop_frames,
                         source=exp.recording.source)
    beat = beat_rate(exp)
    iref = int(np.argmin(np.abs(m.s_profile_um - exp.reference_s0_um)))
    rot_t = exp.rotation_hz
    # the recording's recommended mean rotation (over whole beats: what the simulator's own
    # Ω averages), else the mean of the smoothed Ω(t)
    rot_summary = exp.summary.get("rotation_hz") or {}
    rot = (None if rot_t is None else float(rot_summary["mean"]) if "mean" in rot_summary
           else float(np.mean(rot_t)))
    jun_t = junction_series_rad(kymo.points_um, exp.tether_um)
    boot = bootstrap_deviations(m, rotation_hz_t=rot_t, junction_rad_t=jun_t, n_boot=n_boot)
    start = start_arclength_um(exp, start_um)
    length_tracked = float(exp.summary["flagellum_length_um"])
    # the filament is at least as long as the part tracked in every frame; the fitted tip
    # runs from there to max_tip_um beyond the median tracked length (a tip bounded below
    # by the median ended at that bound on real cells, whose tracked length varies)
    always = float(getattr(kymo, "tracked_length_um", math.nan))
    always = length_tracked if not math.isfinite(always) else min(always, length_tracked)
    length0 = start + always
    median_tip = length_tracked - always
    max_tip_um = median_tip + max_tip_um
    base = base or FilamentParams()
    inactive = min(base.inactive_um, 0.5 * length0)
    p0 = base.replace(beat_hz=beat["beat_hz"], length_um=length0, inactive_um=inactive,
                      wavelength_over_length=min(max(m.wavelength_um / length0, 0.3), 2.0),
                      static_curvature_per_um=mean_shape_profile(kymo, start),
                      static_curvature_scale=0.0)
    # φ(s) is measured where C2's excess power is positive at enough arclengths
    phase_measured = bool(np.sum(m.c2_per_um > 0) >= MIN_PHASE_POINTS)
    extra = tuple(also)
    if fit_rotation and phase_measured and K2_NAME not in extra:
        extra = (*extra, K2_NAME)
    params = select_parameters(extra, max_tip_um=max_tip_um, fit_rotation=fit_rotation)
    if not fit_rotation:
        params = [p for p in params if p.stage == 1]
    n_frames = min(int(round(duration_s * fps)), kymo.curvature_per_um.shape[0])
    spec = EvalSpec(start_um=start, duration_s=duration_s, fps=fps, ds_um=p_an.ds_um,
                    s_range_um=(float(m.s_um[0]), float(m.s_um[-1])),
                    s_profile_um=tuple(float(x) for x in m.s_profile_um), n_modes=n_modes,
                    window_frames=min(p_an.window_frames, max(16, n_frames // 2)),
                    hop_frames=p_an.hop_frames, options=options)
    return FitProblem(m=m, boot=boot, rot=rot, rot_t=rot_t, iref=iref, start=start,
                      length_tracked=length_tracked, length0=length0, p0=p0, params=params,
                      spec=spec, beat=beat, n_modes=n_modes, max_tip_um=max_tip_um,
                      phase_measured=phase_measured, median_tip_um=median_tip,
                      junction_rad=None if jun_t is None else float(np.mean(jun_t)))


def mean_shape_profile(kymo, start_um: float) -> tuple[tuple[float, float], ...] | None:
    """The recording's mean curvature C0(s) as an intrinsic-curvature profile of the model
    (the "mean shape" extension): (s µm from the tethered end, 1/µm) at every kymograph
    column tracked in at least half of the frames; None when fewer than two are."""
    c = np.asarray(kymo.curvature_per_um, dtype=float)
    keep = np.mean(np.isfinite(c), axis=0) >= 0.5
    if keep.sum() < 2:
        return None
    with np.errstate(invalid="ignore"):
        c0 = np.nanmean(c[:, keep], axis=0)
    s = start_um + np.asarray(kymo.s_um, dtype=float)[keep]
    return tuple((float(a), float(b)) for a, b in zip(s, c0, strict=True))


def initial_value(p: FitParameter, p0, max_tip_um: float, t2_ratio: float) -> float:
    """The first value of parameter ``p``, from the base parameters ``p0``."""
    if p.name == "tip_um":
        return 0.5 * max_tip_um
    if p.name == "T2_over_T1":
        return t2_ratio
    if p.name == "T1_over_kappa":
        return float(p0.T1 / p0.kappa)
    if p.name == "second_harmonic_wavelength_um":
        v = getattr(p0, p.name, None)
        return float(v) if v else float(p0.wavelength_over_length * p0.length_um)
    return float(getattr(p0, p.name))


def initial_values(su: FitProblem) -> dict:
    """The first values of every fitted parameter (the tip at the median untracked length,
    k2 from the measured second-harmonic wavenumber)."""
    t2_ratio = su.p0.T2 / su.p0.T1 if su.p0.T1 else 0.15
    vals = {p.name: initial_value(p, su.p0, su.max_tip_um, t2_ratio) for p in su.params}
    if "tip_um" in vals:
        vals["tip_um"] = (su.median_tip_um if su.median_tip_um > 0
                          else 0.5 * su.max_tip_um)
    if K2_NAME in vals and su.m.wavenumber2_per_um > 0:
        p = ALL_PARAMETERS[K2_NAME]
        vals[K2_NAME] = float(np.clip(2 * np.pi / su.m.wavenumber2_per_um, p.lower, p.upper))
    return vals
