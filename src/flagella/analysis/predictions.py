"""Rotation predicted by resistive-force theory from an analysed recording (issue
"Theory"): eq. 4, the corrected closed form and the exact calculation on the
reconstructed waveform, added to the summary as ``predicted_rotation_hz``."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

__all__ = ["add_predictions"]


def add_predictions(result):
    """Return a copy of ``result`` whose summary has ``predicted_rotation_hz``.

    Keys: ``eq4`` (as printed), ``corrected`` (corrected closed form), ``exact`` (exact RFT
    of the small-curvature waveform rebuilt from the measured harmonics, balanced against a
    straight rod as eq. S7), ``balance`` (the same waveform, instantaneous torque balance on
    its shape) and, with positions, ``exact_midlines`` and ``balance_midlines`` (the same
    two on the tracked midlines, about the tether).

    Uses the measured C1, C2, φ (reference s0), wavelength, the median tracked flagellar
    length, ω0 and C0 (averaged over the whole analysed flagellum: the rotation is about
    twice as sensitive to C0 as to C2, so its noise matters), with the drag of the analysis
    parameters. Sign: Ω counter-clockwise positive. The theory puts the tether at the first
    tracked point and treats the flagellum as clamped there; a head between tether and
    flagellum adds drag it ignores.
    """
    from flagella.theory import Drag, predict_rotation

    s = result.summary
    if not s.get("wavelength_um"):
        return result
    p = result.params
    drag = Drag(xi_par_nNs_per_um2=p.xi_par, ratio=p.drag_ratio)
    pred = predict_rotation(
        c1_per_um=s["first_harmonic_amplitude_per_um"],
        c2_per_um=s["second_harmonic"]["amplitude_per_um"],
        phi_rad=s["second_harmonic"]["phase_rad"],
        wavelength_um=s["wavelength_um"],
        length_um=s["flagellum_length_um"],
        beat_hz=s["fundamental_hz"],
        c0_per_um=s["mean_curvature_flagellum_per_um"],
        drag=drag,
    )
    pred = dict(pred)
    if result.kymograph.points_um is not None and result.tether_um is not None:
        from flagella.theory import exact_rotation_from_midlines

        # the same exact RFT on the tracked midlines themselves (no harmonic model),
        # torque about the tether, the cell's rigid rotation removed
        pred["exact_midlines"] = exact_rotation_from_midlines(
            result.kymograph.points_um, fps=result.recording.fps, beat_hz=s["fundamental_hz"],
            tether_um=result.tether_um, drag=drag)
        from flagella.theory import torque_balance_midlines

        # the instantaneous torque balance on the tracked shapes (no rod approximation)
        pred["balance_midlines"] = torque_balance_midlines(
            result.kymograph.points_um, fps=result.recording.fps, tether_um=result.tether_um,
            drag=drag).rotation_hz
    summary = dict(s)
    summary["predicted_rotation_hz"] = {k: float(v) if np.isfinite(v) else None
                                        for k, v in pred.items()}
    return replace(result, summary=summary)
