"""One model evaluation: simulate the filament, "track" it like the recording, measure it.

:func:`evaluate_model` is a plain module-level function of picklable arguments that returns
a small dict, so that the fit can send many of them to Dask workers at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flagella.errors import AnalysisError, InputError, ParameterError, SimulationError

__all__ = ["EvalSpec", "ModelRunner", "evaluate_model", "simulated_midlines"]


@dataclass(frozen=True)
class EvalSpec:
    """How a simulation is turned into targets comparable with the recording's.

    Attributes
    ----------
    start_um : float
        Arclength from the tether to the first tracked point, µm.
    duration_s : float
        Simulated time analysed (after ``transient_s``), s.
    transient_s : float
        Start-up discarded, s.
    fps : float
        Frame rate of the recording, Hz.
    ds_um : float
        Kymograph point spacing, µm.
    s_range_um : (float, float)
        Arclength range of the recording's kymograph (modes compared there), µm.
    s_profile_um : tuple of float
        Where the harmonic profiles are measured, µm.
    n_modes : int
    window_frames, hop_frames : int
    options : SimOptions or None
        Simulation options (None: the simulation's default, converged model, without the
        error-estimate companion run).
    """

    start_um: float
    duration_s: float
    fps: float
    ds_um: float
    s_range_um: tuple
    s_profile_um: tuple
    n_modes: int = 3
    window_frames: int = 250
    hop_frames: int = 30
    transient_s: float = 0.1
    options: object = None


def simulated_midlines(params, spec: EvalSpec):
    """Simulated midlines beyond ``spec.start_um`` (T, N, 2) µm, tether at the origin, and
    the simulation result."""
    from flagella.fitting.simulated import crop_from_arclength
    from flagella.simulation.params import SimOptions
    from flagella.simulation.run import simulate

    # The default model without its coarser error-estimate companion run: a fit evaluates
    # hundreds of models at one resolution, whose error docs/simulation.md gives (< 1 %).
    options = SimOptions(error_estimate=False) if spec.options is None else spec.options
    res = simulate(params, duration_s=spec.duration_s + spec.transient_s, fps=spec.fps,
                   options=options)
    beads = res.beads_um[int(round(spec.transient_s * spec.fps)):]
    return crop_from_arclength(beads, spec.start_um), res


def evaluate_model(params, spec: EvalSpec, *, with_shapes: bool = False) -> dict:
    """Simulate ``params`` and measure it as the recording was measured.

    Returns
    -------
    dict
        ``modes`` (M, n_modes) on the simulated kymograph's ``s_um`` within the recording's
        range, ``c1``, ``c2``, ``phi`` (P,; the analysis' φ(s)), ``phase`` (P,; the local
        phase 2θ1 − θ2 the fit compares), ``k2_per_um``, ``rotation_hz``, ``beat_hz``,
        ``wavelength_um``, ``c0_per_um``, ``c0`` (P,; window-mean curvature at the profile
        points), ``phi_slope_per_um``, ``balance_hz`` (torque balance on the simulated tracked
        shapes, about the tether), ``junction_rad`` (mean angle of the first tracked segment
        to the tether → first point axis); with ``with_shapes`` also
        ``midlines_um``. On failure ``{"error": message}``.
    """
    from flagella.analysis.attribution import junction_series_rad
    from flagella.analysis.beat_windows import linear_phase, whole_recording
    from flagella.analysis.kymograph import kymograph_from_midlines
    from flagella.analysis.shape_balance import shape_balance
    from flagella.fitting.targets import waveform_targets
    from flagella.theory.drag import Drag

    try:
        mid, res = simulated_midlines(params, spec)
        kymo = kymograph_from_midlines(mid, ds_um=spec.ds_um, source="<simulation>")
        lo, hi = spec.s_range_um
        keep = (kymo.s_um >= lo - 1e-6) & (kymo.s_um <= hi + 1e-6)
        if keep.sum() < 4:
            raise AnalysisError("the simulated flagellum does not cover the tracked range")
        t = waveform_targets(kymo.curvature_per_um[:, keep], kymo.s_um[keep], fps=spec.fps,
                             s_profile_um=np.asarray(spec.s_profile_um), n_modes=spec.n_modes,
                             window_frames=spec.window_frames, hop_frames=spec.hop_frames,
                             source="<simulation>")
        pts = kymo.points_um
        # the analysis' one balance on the shapes, over the model's whole (steady) beats
        win = whole_recording(linear_phase(len(pts), fps=spec.fps, beat_hz=t.beat_hz),
                              fps=spec.fps, first_frame=1, last_frame=len(pts) - 2)
        bal = shape_balance(pts, tether_um=np.zeros(2), fps=spec.fps,
                            drag=Drag(xi_par_nNs_per_um2=params.xi_par_nN,
                                      ratio=params.drag_ratio), window=win).mean_hz
        jun = junction_series_rad(pts, np.zeros(2))
        out = {"modes": t.modes, "s_um": t.s_um, "c1": t.c1_per_um, "c2": t.c2_per_um,
               "phi": t.phi_rad, "phase": t.local_phase_rad,
               "k2_per_um": t.wavenumber2_per_um,
               "rotation_hz": float(res.observables.rotation_hz),
               "beat_hz": t.beat_hz, "wavelength_um": t.wavelength_um,
               "c0_per_um": t.c0_per_um, "c0": t.windows["c0"].mean(axis=0),
               "phi_slope_per_um": t.phi_slope_per_um,
               "balance_hz": float("nan") if bal is None else float(bal),
               "junction_rad": float(np.mean(jun)) if jun is not None else float("nan")}
        if with_shapes:
            out["midlines_um"] = pts
        return out
    except (SimulationError, AnalysisError, ParameterError, InputError) as exc:
        return {"error": f"{type(exc).__name__}: {exc}"}


class ModelRunner:
    """Maps lists of FilamentParams to evaluations (:func:`evaluate_model`), on Dask when
    a client is given; ``bar`` (tqdm) is advanced once per evaluation, ``count`` counts them."""

    def __init__(self, spec: EvalSpec, client=None, bar=None):
        self.spec, self.client, self.bar, self.count = spec, client, bar, 0

    def __call__(self, params_list: list) -> list[dict]:
        self.count += len(params_list)
        if self.client is None:
            out = []
            for p in params_list:
                out.append(evaluate_model(p, self.spec))
                if self.bar is not None:
                    self.bar.update(1)
            return out
        from dask.distributed import as_completed

        futs = self.client.map(evaluate_model, params_list, spec=self.spec, pure=False)
        for _ in as_completed(futs):
            if self.bar is not None:
                self.bar.update(1)
        return self.client.gather(futs)
