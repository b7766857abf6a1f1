"""Simulate the filament and analyse it like a recording."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from flagella.analysis.params import AnalysisParams
from flagella.analysis.pipeline import AnalysisResult, analyze
from flagella.analysis.resample import resample_midlines
from flagella.io.recording import Recording

__all__ = ["crop_from_arclength", "analyse_simulation"]


def crop_from_arclength(
    midlines_um: np.ndarray, start_um: float, *, ds_um: float = 0.3
) -> np.ndarray:
    """The part of each midline beyond arclength ``start_um`` (resampled every ``ds_um``).

    A tracked flagellum starts behind the head, some µm from the tether; the simulated
    filament starts at the tether. Cropping makes the two comparable.

    Parameters
    ----------
    midlines_um : ndarray, shape (T, N, 2), µm
    start_um : float, µm
    ds_um : float, µm

    Returns
    -------
    ndarray, shape (T, M, 2), µm
    """
    pts, s, _ = resample_midlines(midlines_um, ds_um=ds_um)
    return pts[:, s >= start_um - 1e-9]


def analyse_simulation(
    params,
    *,
    start_um: float,
    duration_s: float,
    fps: float,
    analysis: AnalysisParams | None = None,
    transient_s: float = 0.1,
) -> tuple[AnalysisResult, object]:
    """Simulate the tethered filament and run the waveform analysis on it.

    Parameters
    ----------
    params : flagella.simulation.params.FilamentParams
    start_um : float
        Arclength from the tether at which the "tracked" part begins, µm.
    duration_s : float
        Simulated time analysed (after ``transient_s``), s.
    fps : float
        Frame rate, Hz.
    analysis : AnalysisParams, optional
        Analysis parameters; the spectrogram window is shortened to fit when needed.
    transient_s : float
        Start-up time discarded, s.

    Returns
    -------
    analysis : AnalysisResult
        Of the cropped midlines (tether at the origin).
    simulation : flagella.simulation.run.SimulationResult
        The run itself (its ``observables.rotation_hz`` is averaged over whole beats).
    """
    from flagella.simulation.run import simulate

    res = simulate(params, duration_s=duration_s + transient_s, fps=fps)
    beads = res.beads_um[int(round(transient_s * fps)):]
    mid = crop_from_arclength(beads, start_um)
    p = analysis or AnalysisParams()
    n = mid.shape[0]
    if n < p.window_frames:
        p = replace(p, window_frames=max(16, n // 2), hop_frames=max(1, n // 20))
    tracked = (mid.shape[1] - 1) * 0.3
    s0 = tuple(s for s in p.s0_um if s <= tracked) or (0.66 * tracked,)
    p = replace(p, s0_um=s0, reference_s0_um=max(s0), rotation_sigma_s=min(
        p.rotation_sigma_s, duration_s / 8))
    rec = Recording(fps=fps, midlines_um=mid, tether_um=np.zeros(2), source="<simulation>")
    return analyze(rec, p), res
