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

:func:`fit_model` runs, in turn, :func:`~flagella.fitting.problem.set_up` (targets,
scatter, parameters), :func:`~flagella.fitting.stages.run_stage1` and
:func:`~flagella.fitting.stages.run_stage2`,
:func:`~flagella.fitting.extension_choice.choose_extensions`, and
:func:`~flagella.fitting.summary.intervals_and_pairs` and
:func:`~flagella.fitting.summary.assemble_result` (:mod:`~flagella.fitting.summary`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from flagella.analysis.pipeline import AnalysisResult
from flagella.errors import ParameterError
from flagella.fitting.extension_choice import choose_extensions
from flagella.fitting.problem import beat_rate, check_options, initial_values, set_up
from flagella.fitting.result import FitResult, mode_distance, modes_on_range
from flagella.fitting.stages import bar_factory, run_stage1, run_stage2
from flagella.fitting.summary import assemble_result, intervals_and_pairs

__all__ = ["FitResult", "fit_model", "mode_distance", "modes_on_range", "beat_rate"]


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

    check_options(max_evaluations, duration_s, max_tip_um, n_modes)
    say = progress or (lambda msg: None)
    t_start = time.perf_counter()
    su = set_up(exp, base=base, start_um=start_um, duration_s=duration_s,
                fit_rotation=fit_rotation, max_tip_um=max_tip_um, also=also,
                n_modes=n_modes, n_boot=n_boot, options=options)
    ext = tuple(EXTENSIONS) if extensions is None else tuple(extensions)
    for name in ext:
        if name not in EXTENSIONS:
            raise ParameterError(f"extension {name!r}: choose from {', '.join(EXTENSIONS)}")
    ext = tuple(e for e in ext if not any(p in also for p in EXTENSIONS[e]))
    kw = {"client": client, "bar_for": bar_factory(progress_bars), "say": say,
          "max_evaluations": max_evaluations}
    values, p_all, obj, stage1 = run_stage1(su, initial_values(su), **kw)
    stage2: dict = {}
    if fit_rotation:
        values, p_all, obj, stage2 = run_stage2(su, values, p_all, **kw)
    values["psi"] = values.get("psi", su.p0.psi) % (2 * math.pi)
    values, p_all, final, r_fin, jac, sel = choose_extensions(
        su, values, p_all, obj, extensions=ext if fit_rotation else (), **kw)
    iv, prs, dof, chi2 = intervals_and_pairs(su, p_all, values, r_fin, jac)
    fit = assemble_result(exp, su, values, p_all, obj, final, r_fin, jac, iv, prs, dof, chi2,
                          stage1, stage2, sel)
    if time_resolved and fit_rotation and su.rot_t is not None:
        from flagella.fitting.timeresolved import fit_time_resolved

        say("time-resolved fit: T2(t), ψ(t) per window")
        fit.time_resolved = fit_time_resolved(exp, fit, su, client=client)
    fit.stage1["total_wall_time_s"] = time.perf_counter() - t_start
    return fit
