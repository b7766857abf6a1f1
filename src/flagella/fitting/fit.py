"""Fit the active-filament model to a recording: beat *and* rotation, with intervals.

Supplementary Notes, "Sperm model and simulations": "the flagellar length, frequency, and
wavelength are derived directly from the flagellar waveform. Subsequently, the bending
stiffness κ and the torque T1 are adjusted to minimize the r.m.s. between the experimental
and simulated principal modes. A second fit adjusts T2 and ψ to the rotation velocity."

Decisions (docs/fitting.md)
---------------------------
* **Targets** (:mod:`~flagella.fitting.targets`, the same estimator on recording and
  model): the first ``n_modes`` principal modes on the tracked range, the noise-corrected
  C1(s), C2(s)/C1(s) and the local phase of the second harmonic at six arclengths, and the
  mean rotation Ω. The model runs at the beat rate (the beat phase's mean rate), not at the
  spectral peak.
* **Weights**: residuals are whitened by the targets' covariance, measured by a block
  bootstrap over 1-s blocks of the recording, plus a model tolerance (floors: mode entries
  0.01, C1 2 %, C2/C1 0.02, φ 0.1 rad, Ω max(0.02 Hz, 5 %)), so χ² counts standard
  deviations.
* **Stage 1**: κ, T1, λ/L, the untracked tip, the inactive length (and optional list
  entries of stage 1)
  against the modes and C1(s). **Stage 2**, warm-started from stage 1 and from a
  four-run scan of ψ (Ω is sinusoidal in ψ, Fig. 4d): all parameters against every target
  including C2/C1(s), φ(s) and Ω. Both by Levenberg–Marquardt whose Jacobian and trial
  steps are batches of independent runs (:mod:`~flagella.fitting.optimize`), in parallel
  on Dask when a client is given. The second harmonic's own wavelength is fitted whenever
  φ(s) is measured; the extensions (static moment, junction angle, amplitude ramps, mean
  shape) are chosen by AIC (:mod:`~flagella.fitting.selection`).
* **Time-resolved fit** (:mod:`~flagella.fitting.timeresolved`): T2(t), ψ(t) per window
  with everything else from the global fit; its Ω(t) against the measured Ω(t).
* **Intervals, identifiability** (:mod:`~flagella.fitting.uncertainty`), **conflicts and
  rotation budget** (:mod:`~flagella.fitting.budget`).

:func:`fit_model` runs :func:`_set_up`, :func:`_stage1`, :func:`_stage2`,
:func:`_choose_extensions`, :func:`_uncertainty` and :func:`_report` in turn.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from flagella.analysis.attribution import junction_series_rad
from flagella.analysis.pipeline import AnalysisResult
from flagella.errors import AnalysisError, ParameterError
from flagella.fitting import selection
from flagella.fitting.budget import conflicts as find_conflicts
from flagella.fitting.budget import rotation_budget
from flagella.fitting.evaluate import EvalSpec, ModelRunner, evaluate_model
from flagella.fitting.objective import FLOORS, Objective, rotation_tolerance_hz, wrap
from flagella.fitting.optimize import jacobian, levenberg_marquardt
from flagella.fitting.parameters import (
    ALL_PARAMETERS,
    K2_NAME,
    FitParameter,
    apply_values,
    select_parameters,
)
from flagella.fitting.targets import (
    WaveformTargets,
    align_modes,
    bootstrap_deviations,
    mode_distance_n,
    waveform_targets,
)
from flagella.fitting.uncertainty import covariance, intervals, pairs, reported

__all__ = ["FitResult", "fit_model", "mode_distance", "modes_on_range", "beat_rate"]

#: C2 must be above its noise at this many profile arclengths for φ(s) to count as
#: measured (then k2 is fitted).
MIN_PHASE_POINTS = 3


def modes_on_range(kymograph: np.ndarray, s_um: np.ndarray, lo: float, hi: float):
    """First two principal modes of the kymograph columns with lo ≤ s ≤ hi (µm)."""
    keep = (s_um >= lo - 1e-9) & (s_um <= hi + 1e-9)
    c = kymograph[:, keep]
    _, vec = np.linalg.eigh(c.T @ c / len(c))
    return vec[:, ::-1][:, :2], s_um[keep]


def mode_distance(
    modes_a: np.ndarray, s_a: np.ndarray, modes_b: np.ndarray, s_b: np.ndarray
) -> float:
    """Relative r.m.s. distance of two mode pairs after the best rotation/mirror.

    Parameters
    ----------
    modes_a, modes_b : ndarray, shape (M_a, 2), (M_b, 2)
        Γ1, Γ2 sampled at ``s_a``, ``s_b`` (µm, same origin); ``modes_b`` is interpolated
        onto ``s_a`` where the two overlap.
    """
    lo, hi = max(s_a[0], s_b[0]), min(s_a[-1], s_b[-1])
    keep = (s_a >= lo - 1e-9) & (s_a <= hi + 1e-9)
    if keep.sum() < 4:
        raise AnalysisError("the experimental and simulated flagella share < 4 points")
    a = modes_a[keep, :2] / np.linalg.norm(modes_a[keep, :2], axis=0)
    b = align_modes(a, s_a[keep], modes_b[:, :2], s_b)
    return mode_distance_n(a, b, 2)


@dataclass
class FitResult:
    """Fitted filament parameters, how well they reproduce the recording, and how sure.

    Attributes
    ----------
    params : FilamentParams
        The fitted model.
    start_um : float
        Arclength of the first tracked point from the tether, µm.
    targets, achieved : dict
        Measured and fitted-model values: ``rotation_hz``, ``mode_distance`` (achieved),
        ``c1_per_um``, ``c2_over_c1``, ``phi_rad`` at the reference s0, the profiles.
    values : dict
        Fitted parameters in natural units (``tip_um``, ``T2_over_T1`` included).
    intervals : dict
        name → {"value", "low", "high", "unit", "sd_z", "log"}; and ``method``.
    identifiability : list of dict
        Pairs determined only together.
    conflicts : list of dict
        Targets the model cannot meet together, with by how much.
    rotation_budget : dict
        Torque balance on measured vs simulated shapes; which part carries the residual.
    stage1, stage2 : dict
    model_selection : dict
        The information criterion over the candidate extensions and the chosen model.
    time_resolved : dict
        T2(t), ψ(t) per window and the model Ω(t) against the measured Ω(t) (empty when
        not run).
    final : dict
        The evaluation of the fitted model (modes, profiles, midlines).
    warnings : list of str
    """

    params: object
    start_um: float
    targets: dict
    achieved: dict
    values: dict
    intervals: dict
    identifiability: list
    conflicts: list
    rotation_budget: dict
    stage1: dict
    stage2: dict
    final: dict = field(repr=False)
    measured: WaveformTargets = field(repr=False)
    warnings: list = field(default_factory=list)
    model_selection: dict = field(default_factory=dict)
    time_resolved: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """JSON-ready summary (fit.json)."""
        return {"params": self.params.to_dict(), "start_um": self.start_um,
                "values": self.values, "targets": self.targets, "achieved": self.achieved,
                "intervals": self.intervals, "identifiability": self.identifiability,
                "conflicts": self.conflicts, "rotation_budget": self.rotation_budget,
                "stage1": self.stage1, "stage2": self.stage2,
                "model_selection": self.model_selection,
                "time_resolved": self.time_resolved, "warnings": self.warnings}


def _start_um(exp: AnalysisResult, start_um: float | None) -> float:
    if start_um is not None:
        if not (math.isfinite(start_um) and start_um >= 0):
            raise ParameterError(f"--start-um must be a finite arclength >= 0 µm, got "
                                 f"{start_um}")
        return float(start_um)
    if exp.tether_um is not None and exp.kymograph.points_um is not None:
        d = np.linalg.norm(exp.kymograph.points_um[:, 0] - exp.tether_um, axis=1)
        return float(np.median(d))
    return 7.2  # head + midpiece of the paper's model


def _psi_scan(run, base, t2_ratio: float, tgt_rot: float | None, m: WaveformTargets,
              iref: int) -> tuple[float, float, dict]:
    """ψ and T2/T1 from four runs at ψ = 0, π/2, π, 3π/2 (Ω = T2(a sin ψ + b cos ψ) + c,
    C2/C1 ∝ T2/T1, the local phase ≈ ψ + const)."""
    psis = np.array([0.0, 0.5, 1.0, 1.5]) * np.pi
    evs = run([base.replace(T2=t2_ratio * base.T1, psi=float(p)) for p in psis])
    ok = [i for i, e in enumerate(evs) if "error" not in e]
    if len(ok) < 3:
        return float(base.psi), t2_ratio, {"scan": "failed"}
    om = np.array([evs[i]["rotation_hz"] for i in ok])
    ps = psis[ok]
    design = np.column_stack([np.sin(ps), np.cos(ps), np.ones(len(ps))])
    (ca, cb, cc), *_ = np.linalg.lstsq(design, om, rcond=None)
    r21 = np.mean([evs[i]["c2"][iref] / evs[i]["c1"][iref] for i in ok])
    ratio = float(np.clip(t2_ratio * m.c2_over_c1[iref] / max(r21, 1e-6), 0.0, 1.5))
    off = float(np.angle(np.mean(np.exp(1j * (np.array([evs[i]["phase"][iref] for i in ok])
                                              - ps)))))
    grid = np.linspace(0, 2 * np.pi, 73)[:-1]
    scale = ratio / t2_ratio if t2_ratio else 1.0
    om_g = scale * (ca * np.sin(grid) + cb * np.cos(grid)) + cc
    cost = wrap(grid + off - m.local_phase_rad[iref]) ** 2 / FLOORS["phi"] ** 2
    if tgt_rot is not None:
        f = rotation_tolerance_hz(tgt_rot)
        cost = cost + (om_g - tgt_rot) ** 2 / f**2
    psi = float(grid[int(np.argmin(cost))])
    return psi, ratio, {"a_hz": float(ca), "b_hz": float(cb), "c_hz": float(cc),
                        "r21_at_scan": float(r21), "phi_offset_rad": off,
                        "t2_over_t1_scan": t2_ratio}


def _rescaled_start(run, m: WaveformTargets, values: dict, to_params, n_iter: int = 3):
    """A few fixed-point steps before the optimiser: C1 grows with T1/κ and the measured
    wavelength with λ/L, so T1/κ ← T1/κ·C1/C1_model and λ/L ← λ/L·λ/λ_model (medians along
    s). Without them the optimiser can stall in a small-amplitude minimum."""
    vals = dict(values)
    hist = []
    for _ in range(n_iter):
        e = run([to_params(vals)])[0]
        if "error" in e:
            break
        f_amp = float(np.median(m.c1_per_um) / np.median(e["c1"]))
        f_lam = float(m.wavelength_um / e["wavelength_um"])
        hist.append({"T1_over_kappa": vals["T1_over_kappa"], "wavelength_over_length":
                     vals.get("wavelength_over_length"), "c1_ratio": f_amp,
                     "wavelength_ratio": f_lam})
        vals["T1_over_kappa"] = float(np.clip(vals["T1_over_kappa"] * f_amp, 0.005, 5.0))
        if "wavelength_over_length" in vals:
            vals["wavelength_over_length"] = float(np.clip(
                vals["wavelength_over_length"] * f_lam, 0.3, 2.0))
        if abs(f_amp - 1) < 0.03 and abs(f_lam - 1) < 0.03:
            break
    return vals, hist


def _initial(p: FitParameter, p0, max_tip_um: float, t2_ratio: float) -> float:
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


def _optimise(run, obj, plist, values, to_params, max_evaluations):
    def batch(zs):
        ps = [to_params({**values, **{p.name: p.from_z(v) for p, v in
                                      zip(plist, zz, strict=True)}}) for zz in zs]
        return [obj(e) for e in run(ps)]

    z0 = np.array([p.to_z(values[p.name]) for p in plist])
    return levenberg_marquardt(
        batch, z0, steps=np.array([p.step for p in plist]),
        lower=np.array([p.z_bounds()[0] for p in plist]),
        upper=np.array([p.z_bounds()[1] for p in plist]), max_evaluations=max_evaluations)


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
class _Setup:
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


def _check_options(max_evaluations, duration_s, max_tip_um, n_modes) -> None:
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


def _set_up(exp: AnalysisResult, *, base, start_um, duration_s, fit_rotation, max_tip_um,
            also, n_modes, n_boot, options) -> _Setup:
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
    start = _start_um(exp, start_um)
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
    return _Setup(m=m, boot=boot, rot=rot, rot_t=rot_t, iref=iref, start=start,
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


def _initial_values(su: _Setup) -> dict:
    t2_ratio = su.p0.T2 / su.p0.T1 if su.p0.T1 else 0.15
    vals = {p.name: _initial(p, su.p0, su.max_tip_um, t2_ratio) for p in su.params}
    if "tip_um" in vals:
        vals["tip_um"] = (su.median_tip_um if su.median_tip_um > 0
                          else 0.5 * su.max_tip_um)
    if K2_NAME in vals and su.m.wavenumber2_per_um > 0:
        p = ALL_PARAMETERS[K2_NAME]
        vals[K2_NAME] = float(np.clip(2 * np.pi / su.m.wavenumber2_per_um, p.lower, p.upper))
    return vals


def _bar_factory(progress_bars: bool):
    def bar_for(desc: str, total: int):
        if not progress_bars:
            return None
        from tqdm import tqdm

        return tqdm(total=total, desc=desc, unit="run", leave=True, dynamic_ncols=True)
    return bar_for


def _stage1(su: _Setup, values: dict, *, client, bar_for, say, max_evaluations):
    """Start (rescaled T1/κ, λ/L), then the waveform's shape against the modes and C1(s)."""
    say("start: amplitude and wavelength matched by rescaling T1 and λ/L")
    values, start_info = _rescaled_start(ModelRunner(su.spec, client), su.m, values,
                                         su.to_params)
    p1 = [p for p in su.params if p.stage == 1]
    say(f"stage 1: {', '.join(p.name for p in p1)} against the modes and C1(s)")
    run = ModelRunner(su.spec, client, bar_for("stage 1", max_evaluations))
    obj1 = Objective(su.m, su.boot, su.rot, ("modes", "c1"))
    t0 = time.perf_counter()
    res1 = _optimise(run, obj1, p1, values, su.to_params, max_evaluations)
    values = {**values, **{p.name: p.from_z(zj) for p, zj in zip(p1, res1.z, strict=True)}}
    if run.bar is not None:
        run.bar.close()
    info = {"parameters": [p.name for p in p1], "start": start_info, "chi2": res1.cost,
            "evaluations": res1.evaluations, "start_evaluations": len(start_info),
            "stopped": res1.stopped, "max_evaluations": max_evaluations,
            "iterations": res1.iterations, "chi2_history": res1.history,
            "wall_time_s": time.perf_counter() - t0}
    return values, p1, obj1, info


def _stage2(su: _Setup, values: dict, p1: list, *, client, bar_for, say, max_evaluations):
    """The second harmonic and the rotation: a four-run ψ scan, then every parameter
    against every target."""
    rot = su.rot
    p2 = [p for p in su.params if p.stage == 2]
    comps = (("modes", "c1", "r21", "phi", "c0")
             + (("junction",) if su.junction_rad is not None else ())
             + (("rotation",) if rot is not None else ()))
    say("stage 2: all parameters against the modes, C1(s), C2/C1(s), φ(s), C0(s)"
        + (", the junction angle" if su.junction_rad is not None else "")
        + (" and Ω" if rot is not None else " (no rotation measured)"))
    run = ModelRunner(su.spec, client, bar_for("stage 2", max_evaluations + 4))
    t0 = time.perf_counter()
    t2_ratio = values.get("T2_over_T1", 0.15)
    psi, ratio, scan = _psi_scan(run, su.to_params(values), t2_ratio, rot, su.m, su.iref)
    values = {**values, "psi": psi, "T2_over_T1": ratio}
    p_all = p1 + p2
    obj2 = Objective(su.m, su.boot, rot, comps, junction_rad=su.junction_rad)
    res2 = _optimise(run, obj2, p_all, values, su.to_params, max_evaluations)
    values = {**values, **{p.name: p.from_z(zj) for p, zj in zip(p_all, res2.z, strict=True)}}
    if run.bar is not None:
        run.bar.close()
    info = {"parameters": [p.name for p in p_all], "psi_scan": scan, "chi2": res2.cost,
            "evaluations": res2.evaluations + 4, "iterations": res2.iterations,
            "stopped": res2.stopped, "max_evaluations": max_evaluations,
            "chi2_history": res2.history, "wall_time_s": time.perf_counter() - t0}
    return values, p_all, obj2, info


def _jacobian_at(su: _Setup, run, obj, plist, values, r0):
    z = np.array([p.to_z(values[p.name]) for p in plist])
    lo = np.array([p.z_bounds()[0] for p in plist])
    hi = np.array([p.z_bounds()[1] for p in plist])
    steps = np.array([p.step for p in plist])

    def batch(zs):
        ps = [su.to_params({**values, **{p.name: p.from_z(v) for p, v in
                                         zip(plist, zz, strict=True)}}) for zz in zs]
        return [obj(e) for e in run(ps)]

    return jacobian(batch, z, r0, steps, lo, hi)[0], z


def _choose_extensions(su: _Setup, values, p_all, obj, *, client, bar_for, say,
                       max_evaluations, extensions):
    """AIC over the base model and every combination of ``extensions`` (see
    :mod:`~flagella.fitting.selection`). Returns the kept values, parameters, the final
    evaluation, its whitened residual and Jacobian, and the fit.json entry."""
    t0 = time.perf_counter()
    ext_params = [p for c in extensions for p in selection.extension_parameters((c,))]
    say("model selection: Jacobian at the optimum and of " + ", ".join(extensions or ["—"]))
    run = ModelRunner(su.spec, client, bar_for("selection", len(p_all) + len(ext_params)))
    final = evaluate_model(su.to_params(values), su.spec, with_shapes=True)
    if "error" in final:
        raise AnalysisError(f"the fitted model cannot be simulated: {final['error']}")
    r0 = obj(final)
    jac, _ = _jacobian_at(su, run, obj, p_all, values, r0)
    entry = {"criterion": selection.CRITERION, "candidates": [], "chosen": [],
             "evaluations": run.count}
    if not extensions or "rotation" not in obj.comps:
        entry["note"] = "no extension offered" if not extensions else \
            "extensions are chosen only against a measured rotation"
        return values, p_all, final, r0, jac, entry
    vals_ext = {**values, **{p.name: 0.0 for p in ext_params}}
    jac_e, _ = _jacobian_at(su, run, obj, ext_params, vals_ext, r0)
    cols = {p.name: jac_e[:, j] for j, p in enumerate(ext_params)}
    chi2_base = float(r0 @ r0)
    rows = []
    for combo in selection.candidates({c: None for c in extensions}):
        k = len(p_all) + len(selection.extension_parameters(combo))
        x2 = chi2_base if not combo else selection.predicted_chi2(r0, jac, cols, combo)
        rows.append({"extensions": list(combo), "k": k, "chi2_predicted": x2,
                     "aic_predicted": selection.aic(x2, k)})
    best = min(rows, key=lambda r: r["aic_predicted"])
    rows[0].update({"chi2": chi2_base, "aic": selection.aic(chi2_base, rows[0]["k"])})
    out = (values, p_all, final, r0, jac)
    if best["extensions"]:
        combo = tuple(best["extensions"])
        say(f"model selection: fitting the model with {', '.join(combo)}")
        plist = p_all + selection.extension_parameters(combo)
        run2 = ModelRunner(su.spec, client, bar_for("extended", max_evaluations))
        res = _optimise(run2, obj, plist, vals_ext, su.to_params, max_evaluations)
        vals2 = {**values, **{p.name: p.from_z(zj) for p, zj in zip(plist, res.z, strict=True)}}
        fin2 = evaluate_model(su.to_params(vals2), su.spec, with_shapes=True)
        r2 = obj(fin2) if "error" not in fin2 else None
        if r2 is not None:
            x2 = float(r2 @ r2)
            best.update({"chi2": x2, "aic": selection.aic(x2, best["k"]),
                         "evaluations": res.evaluations})
            if best["aic"] < rows[0]["aic"]:
                jac2, _ = _jacobian_at(su, run2, obj, plist, vals2, r2)
                out = (vals2, plist, fin2, r2, jac2)
                entry["chosen"] = list(combo)
        entry["evaluations"] += run2.count
    entry["candidates"] = rows
    entry["wall_time_s"] = time.perf_counter() - t0
    entry["statement"] = (
        "chosen: " + (", ".join(entry["chosen"]) if entry["chosen"] else "the base model")
        + f" (AIC {rows[0]['aic']:.1f} for the base"
        + (f", {best['aic']:.1f} achieved with {', '.join(best['extensions'])}"
           if "aic" in best and best["extensions"] else "") + ")")
    return (*out, entry)


def _uncertainty(su: _Setup, p_all, values, r_fin, jac) -> tuple[dict, list, int, float]:
    """Intervals (and parameters ending at a bound) and identifiable pairs."""
    chi2 = float(r_fin @ r_fin)
    dof = len(r_fin) - len(p_all)
    z = np.array([p.to_z(values[p.name]) for p in p_all])
    p_rep, z_rep, cov = reported(p_all, z, covariance(jac, chi2, dof))
    iv = intervals(p_rep, z_rep, cov)
    iv["method"] = (
        "95 %: ±1.96 s.d. of the linearised covariance (JᵀJ)⁻¹ of the whitened residuals "
        "at the optimum (targets' covariance from a block bootstrap over "
        f"{su.boot['info']['block_s']:g}-s blocks, {su.boot['info']['n_boot']} draws, plus "
        "the model tolerance), scaled by χ²/dof = "
        f"{chi2 / max(dof, 1):.2f} when above 1; log-parameters multiplicative")
    iv["at_bound"] = [k for k, v in iv.items() if isinstance(v, dict) and v.get("at_bound")]
    return iv, pairs(p_rep, z_rep, cov), dof, chi2


def _targets_and_achieved(su: _Setup, final, chi2, dof) -> tuple[dict, dict]:
    m, iref, boot = su.m, su.iref, su.boot
    al = align_modes(m.modes, m.s_um, final["modes"], final["s_um"])
    phi0, k2 = m.phase_line()
    targets = {
        "beat_hz": su.beat["beat_hz"], "beat": {k: v for k, v in su.beat.items()
                                                 if k != "frequency_hz"},
        "fundamental_hz": m.beat_hz, "wavelength_um": m.wavelength_um,
        "second_harmonic_wavelength_um": float(2 * np.pi / k2) if k2 > 1e-3 else None,
        "phi_at_first_point_rad": phi0, "phase_measured": su.phase_measured,
        "flagellum_length_um": su.length_tracked, "s0_um": float(m.s_profile_um[iref]),
        "c1_per_um": float(m.c1_per_um[iref]), "c2_over_c1": float(m.c2_over_c1[iref]),
        "phi_rad": float(m.phi_rad[iref]), "rotation_hz": su.rot,
        "junction_rad": su.junction_rad,
        "rotation_tolerance_hz": None if su.rot is None else rotation_tolerance_hz(su.rot),
        "profile": m.summary(),
        "profile_sd": {"c1_per_um": (np.std(boot["c1"], axis=0) * m.c1_per_um).tolist(),
                       "c2_over_c1": np.std(boot["r21"], axis=0).tolist(),
                       "phi_rad": np.sqrt(np.mean(boot["phi"] ** 2, axis=0)).tolist()},
        "scatter": {"sd_rotation_hz": (float(np.std(boot["rotation"]))
                                       if "rotation" in boot else None), **boot["info"]},
    }
    achieved = {
        "beat_hz": final["beat_hz"], "wavelength_um": final["wavelength_um"],
        "c1_per_um": float(final["c1"][iref]),
        "c2_over_c1": float(final["c2"][iref] / final["c1"][iref]),
        "phi_rad": float(final["phi"][iref]), "rotation_hz": final["rotation_hz"],
        "junction_rad": final.get("junction_rad"),
        "mode_distance": mode_distance_n(m.modes, al, 2),
        "mode_distance_3": mode_distance_n(m.modes, al, su.n_modes),
        "chi2": chi2, "dof": dof,
        "profile": {"s_um": m.s_profile_um.tolist(), "c1_per_um": final["c1"].tolist(),
                    "c2_per_um": final["c2"].tolist(),
                    "c2_over_c1": (final["c2"] / final["c1"]).tolist(),
                    "phi_rad": final["phi"].tolist(),
                    "local_phase_rad": final["phase"].tolist(),
                    "phi_slope_per_um": final["phi_slope_per_um"]},
    }
    return targets, achieved


def fit_model(
    exp: AnalysisResult,
    *,
    base=None,
    start_um: float | None = None,
    duration_s: float = 1.0,
    fit_rotation: bool = True,
    max_evaluations: int = 150,
    max_tip_um: float = 3.0,
    also: tuple[str, ...] = (),
    extensions: tuple[str, ...] | None = None,
    time_resolved: bool = True,
    n_modes: int = 2,
    n_boot: int = 200,
    client=None,
    options=None,
    progress: Callable[[str], None] | None = None,
    progress_bars: bool = False,
) -> FitResult:
    """Fit the filament model to the modes, harmonic profiles and rotation of a recording.

    Parameters
    ----------
    exp : AnalysisResult
        Analysis of the recording.
    base : FilamentParams, optional
        Starting point and fixed parameters (drag, bonds); default the paper's Fig. 4a.
    start_um : float, optional
        Arclength from the tether to the first tracked point, µm (default: measured from
        the tether and the midlines; 7.2 µm for kymographs).
    duration_s : float
        Simulated time per evaluation, s (after a 0.1-s start-up).
    fit_rotation : bool
        Run stage 2 (T2, ψ, k2 against C2/C1(s), φ(s) and, when measured, Ω).
    max_evaluations : int
        Simulations allowed per stage (>= 1).
    max_tip_um : float
        The filament may extend up to this much beyond the median tracked length, µm
        (``tip_um`` is its length beyond the part tracked in every frame).
    also : tuple of str
        Optional parameters to fit as well (:data:`~flagella.fitting.parameters.
        OPTIONAL_PARAMETERS`).
    extensions : tuple of str, optional
        Model extensions offered to the information criterion (names of
        :data:`~flagella.fitting.parameters.EXTENSIONS`; default all of them; ``()``
        none). Chosen only when a rotation is measured.
    time_resolved : bool
        Also fit T2(t), ψ(t) per window and compare the model's Ω(t) with the measured one
        (:mod:`~flagella.fitting.timeresolved`; needs a measured rotation).
    n_modes : int
        Principal modes compared (2 or 3; the third is often shaped by tracking noise,
        which the simulation does not have).
    n_boot : int
        Bootstrap draws for the target covariance.
    client : dask.distributed.Client, optional
        Run the model evaluations on it (default: in this process).
    options : SimOptions, optional
        Simulation options (default: the simulation's default model).
    progress : callable, optional
        Called with a short message per stage.
    progress_bars : bool
        A tqdm bar per stage on stderr.
    """
    from flagella.fitting.parameters import EXTENSIONS

    _check_options(max_evaluations, duration_s, max_tip_um, n_modes)
    say = progress or (lambda msg: None)
    t_start = time.perf_counter()
    su = _set_up(exp, base=base, start_um=start_um, duration_s=duration_s,
                 fit_rotation=fit_rotation, max_tip_um=max_tip_um, also=also,
                 n_modes=n_modes, n_boot=n_boot, options=options)
    ext = tuple(EXTENSIONS) if extensions is None else tuple(extensions)
    for name in ext:
        if name not in EXTENSIONS:
            raise ParameterError(f"extension {name!r}: choose from {', '.join(EXTENSIONS)}")
    ext = tuple(e for e in ext if not any(p in also for p in EXTENSIONS[e]))
    kw = {"client": client, "bar_for": _bar_factory(progress_bars), "say": say,
          "max_evaluations": max_evaluations}
    values, p_all, obj, stage1 = _stage1(su, _initial_values(su), **kw)
    stage2: dict = {}
    if fit_rotation:
        values, p_all, obj, stage2 = _stage2(su, values, p_all, **kw)
    values["psi"] = values.get("psi", su.p0.psi) % (2 * math.pi)
    values, p_all, final, r_fin, jac, sel = _choose_extensions(
        su, values, p_all, obj, extensions=ext if fit_rotation else (), **kw)
    iv, prs, dof, chi2 = _uncertainty(su, p_all, values, r_fin, jac)
    fit = _report(exp, su, values, p_all, obj, final, r_fin, jac, iv, prs, dof, chi2,
                  stage1, stage2, sel)
    if time_resolved and fit_rotation and su.rot_t is not None:
        from flagella.fitting.timeresolved import fit_time_resolved

        say("time-resolved fit: T2(t), ψ(t) per window")
        fit.time_resolved = fit_time_resolved(exp, fit, su, client=client)
    fit.stage1["total_wall_time_s"] = time.perf_counter() - t_start
    return fit


def _stop_warnings(su: _Setup, iv: dict, achieved: dict, stage1: dict, stage2: dict
                   ) -> list[str]:
    """Where the fit stops short: a parameter or its interval at its search bound, an
    evaluation budget used up, the rotation outside its tolerance."""
    out = []
    for name in iv["at_bound"]:
        v = iv[name]
        out.append(f"{name} ended at its bound ({v['value']:.3g} {v['unit']}); "
                   "the data push it beyond the model's range")
    for name, v in iv.items():
        if isinstance(v, dict) and v.get("interval_cut_at_bound") and not v.get("at_bound"):
            sides = " and ".join(v["interval_cut_at_bound"])
            out.append(f"the 95 % interval of {name} reaches the search bound at its {sides} "
                       f"end ([{v['low']:.3g}, {v['high']:.3g}] {v['unit']}): the data do not "
                       "bound it there")
    for label, st in (("stage 1", stage1), ("stage 2", stage2)):
        if st.get("stopped") == "evaluation_budget":
            out.append(f"{label} stopped at its evaluation budget ({st['evaluations']} model "
                       f"runs of max_evaluations={st['max_evaluations']}) before converging: "
                       "the optimum may lie further; raise --max-evaluations")
    rot, got = su.rot, achieved.get("rotation_hz")
    if rot is not None and got is not None:
        tol = rotation_tolerance_hz(rot)
        sd = (su.boot.get("rotation") if isinstance(su.boot, dict) else None)
        scatter = float(np.std(sd)) if sd is not None and len(sd) else 0.0
        allowed = 2 * float(np.hypot(tol, scatter))
        if abs(got - rot) > allowed:
            out.append(f"the fitted rotation ({got:+.3f} Hz) is outside the tolerance of the "
                       f"measured one ({rot:+.3f} Hz ± {allowed:.3f} Hz, twice the model "
                       "tolerance and the scatter over time): the model does not reach the "
                       "cell's rotation with these parameters")
    return out


def _report(exp, su: _Setup, values, p_all, obj, final, r_fin, jac, iv, prs, dof, chi2,
            stage1, stage2, sel) -> FitResult:
    """Targets and what was reached, conflicts, the rotation budget, warnings."""
    targets, achieved = _targets_and_achieved(su, final, chi2, dof)
    z = np.array([p.to_z(values[p.name]) for p in p_all])
    confl = find_conflicts(obj, final, su.m, su.iref, su.rot, jac, r_fin, p_all, values,
                           su.to_params, su.spec, z)
    budget = rotation_budget(exp, su.m, final, su.rot, su.start, su.beat["beat_hz"])
    warnings = [c["message"] for c in confl]
    warnings += _stop_warnings(su, iv, achieved, stage1, stage2)
    return FitResult(params=su.to_params(values), start_um=su.start, targets=targets,
                     achieved=achieved, values={k: float(v) for k, v in values.items()},
                     intervals=iv, identifiability=prs, conflicts=confl,
                     rotation_budget=budget, stage1=stage1, stage2=stage2, final=final,
                     measured=su.m, warnings=warnings, model_selection=sel)
