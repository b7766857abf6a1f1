"""The simulator's free swimmer driven by parameters fitted to a free cell (issue 22).

A minimal route: the beat parameters (κ, T1, λ/L, the tip, the inactive length; then T2, ψ
and k2 against C2/C1(s) and φ(s)) are fitted to the free cell's waveform in its beat plane
by :func:`flagella.fitting.fit.fit_model` (which simulates the cell tethered: the beat's
shape is set by the filament, not by how its head is held, to the accuracy the fit
reports), with no rotation target (a free cell has no tether). The fitted filament is then
simulated **free** (:func:`flagella.simulation.simulate`, its head an isotropic drag) and
its path's curvature, speed and turning rate are the model's predictions, set beside the
measured ones of the ``free_swimming`` block.

Units: µm, s, Hz; path curvature 1/µm (counter-clockwise positive in the beat plane's
frame, as the recording's x-y frame for a cell whose plane normal faces the viewer).
"""

from __future__ import annotations

import math
from collections.abc import Callable

__all__ = ["fit_free_swimmer"]


def fit_free_swimmer(analysis, *, max_evaluations: int = 40, duration_s: float = 1.0,
                     free_duration_s: float = 2.0, progress: Callable[[str], None] | None = None
                     ) -> dict:
    """Fit the model to a free cell's beat-plane waveform and simulate it swimming free.

    Parameters
    ----------
    analysis : flagella.workflow.analysis.Analysis or AnalysisResult
        ``flagella.analyze`` of the free swimmer (with its ``free_swimming`` block).
    max_evaluations : int
        Simulations allowed per fitting stage.
    duration_s : float, s
        Simulated time per fitting evaluation.
    free_duration_s : float, s
        Simulated time of the free swimmer.
    progress : callable, optional

    Returns
    -------
    dict
        ``params`` (the fitted FilamentParams as a dict), ``fit_targets``/``fit_achieved``
        (C1, C2/C1, φ at the reference s0, mode distance), ``predicted`` (the free
        simulation's ``path_curvature_per_um``, ``speed_um_per_s``, ``turning_rate_hz``)
        and ``measured`` (the same from the recording's ``free_swimming`` block).
    """
    from flagella.errors import AnalysisError
    from flagella.fitting.fit import fit_model
    from flagella.simulation import simulate

    res = getattr(analysis, "result", analysis)
    fs = res.summary.get("free_swimming")
    if fs is None:
        raise AnalysisError(f"{res.recording.source}: not analysed as a free swimmer (no "
                            "free_swimming block); analyse it with free_swimmer=True")
    say = progress or (lambda msg: None)
    say("fitting the beat in the beat plane")
    try:
        fit = fit_model(res, start_um=0.0, duration_s=duration_s, fit_rotation=True,
                        max_evaluations=max_evaluations, extensions=(), time_resolved=False,
                        progress=say)
    except TypeError as exc:  # fit_model's Jacobian when the optimum's residual is not finite
        raise AnalysisError(f"{res.recording.source}: the beat fit failed (the fitted model's "
                            f"waveform could not be compared with the targets: {exc})"
                            ) from None
    say("simulating the fitted cell free")
    sim = simulate(fit.params, duration_s=free_duration_s, fps=float(res.recording.fps),
                   free=True)
    ss = sim.summary()
    meas = {"path_curvature_per_um": fs.get("path_curvature_per_um"),
            "path_curvature_ci95_per_um": fs.get("path_curvature_ci95_per_um"),
            "speed_um_per_s": fs.get("vap_um_per_s"),
            "turning_rate_hz": (fs.get("theory") or {}).get("measured_turning_rate_hz")}
    pred = {"path_curvature_per_um": ss.get("path_curvature_per_um"),
            "speed_um_per_s": ss.get("speed_um_per_s"),
            "turning_rate_hz": ss.get("rotation_hz")}
    ci = meas["path_curvature_ci95_per_um"]
    c = pred["path_curvature_per_um"]
    inside = (None if ci is None or c is None or not math.isfinite(c)
              else bool(ci[0] <= c <= ci[1]))
    return {"params": fit.params.to_dict(), "fit_targets": fit.targets,
            "fit_achieved": fit.achieved, "fit_warnings": list(fit.warnings),
            "predicted": pred, "measured": meas, "predicted_in_measured_ci95": inside,
            "note": ("beat parameters fitted to the beat-plane waveform (tethered model, no "
                     "rotation target), then simulated free; the in-plane sign of the "
                     "simulation is the beat plane's, which for a cell whose plane normal "
                     "faces the viewer (tilt < 90°, no rolling) is the x-y sign")}
