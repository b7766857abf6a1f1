"""Loud checks of what an analysis found, made by ``flagella analyze`` before it writes
anything: is there a beat at all (:func:`beat_prominence`), is the cell tethered
(:func:`head_excursion_um`), were the requested arclengths used (:func:`check_result`).
These checks use the curvature kymograph and the midlines only, not the harmonic
estimator, so they stay valid whatever estimator the analysis uses. (The checks made
before any work starts are :mod:`flagella.io.validate`.)
"""

from __future__ import annotations

import math

import numpy as np

from flagella.analysis.spectral import band_prominence
from flagella.errors import AnalysisError, ParameterError

__all__ = ["MAX_TETHER_DISTANCE_UM", "MIN_BEAT_PROMINENCE", "beat_prominence",
           "check_result", "head_excursion_um"]

#: A beat's fundamental must stand this many times above the spectrum around it.
MIN_BEAT_PROMINENCE = 5.0
#: A first tracked point farther than this from the tether (µm, and farther than half the
#: tracked length) is not the neck of a tethered cell.
MAX_TETHER_DISTANCE_UM = 20.0


def beat_prominence(result) -> float:
    """How far the fundamental stands above the spectrum around it (ratio of spectral
    densities, 1: no peak), from the curvature at the reference arclength:
    :func:`~flagella.analysis.spectral.band_prominence` of C(s_ref, t) at the fundamental
    (0 for a fundamental that is not a positive frequency, fewer than 8 frames or a
    constant curvature).
    """
    k = result.kymograph
    fps = float(result.recording.fps)
    f0 = float(result.fundamental_hz)
    c = np.asarray(k.curvature_per_um, dtype=float)
    if not (math.isfinite(f0) and f0 > 0) or c.shape[0] < 8:
        return 0.0
    j = int(np.argmin(np.abs(np.asarray(k.s_um) - float(result.reference_s0_um))))
    x = c[:, j] - c[:, j].mean()
    if not np.any(x):
        return 0.0
    return band_prominence(x, fps=fps, f_pk_hz=f0)


def head_excursion_um(result) -> float | None:
    """Median distance (µm) of the first tracked point from the tether (None: no midlines).

    About the head + neck length (5–10 µm) for a tethered cell; the radius of the path for a
    free swimmer analysed as tethered.
    """
    rec = result.recording
    tether = result.tether_um
    if not rec.has_positions or tether is None:
        return None
    m = rec.midlines_um
    first = np.full((m.shape[0], 2), np.nan)
    ok = np.isfinite(m).all(axis=2)
    idx = np.argmax(ok, axis=1)
    has = ok.any(axis=1)
    first[has] = m[np.flatnonzero(has), idx[has]]
    d = np.linalg.norm(first[has] - np.asarray(tether, dtype=float), axis=1)
    return float(np.median(d)) if len(d) else None


def check_result(result, *, s0_um=None, reference_s0_um=None, tethered: bool = True) -> list:
    """Refuse or flag an analysis result before it is written.

    Parameters
    ----------
    result : AnalysisResult
    s0_um, reference_s0_um : float or sequence of float, optional
        What the user asked for (``--s0-um``, ``--reference-s0-um``); refused when the
        analysis could not use it (beyond the tracked flagellum).
    tethered : bool
        False when the user said the cell swims freely (``--free-swimmer``): a large head
        excursion is then expected and only noted.

    Raises
    ------
    ParameterError
        An arclength asked for lies beyond the tracked flagellum.
    AnalysisError
        No beat (the fundamental does not stand out of the spectrum), or the cell is not
        tethered (and ``tethered`` is True).

    Returns
    -------
    list of str
        Loud warnings to print and to add to the summary.
    """
    src = result.recording.source
    length = float(np.max(result.kymograph.s_um)) if len(result.kymograph.s_um) else 0.0
    used = [float(s) for s in result.spectrograms]
    for s0 in (s0_um or ()):
        if not any(abs(float(s0) - u) < 1e-9 for u in used):
            raise ParameterError(
                f"--s0-um {s0:g}: beyond the tracked flagellum of {src} (arclengths 0–"
                f"{length:.1f} µm are analysed); choose values within it")
    if reference_s0_um is not None and abs(float(result.reference_s0_um)
                                           - float(reference_s0_um)) > 1e-9:
        raise ParameterError(
            f"--reference-s0-um {reference_s0_um:g}: not available for {src} (beyond the "
            f"tracked flagellum, 0–{length:.1f} µm, or not among --s0-um)")
    prom = beat_prominence(result)
    if prom < MIN_BEAT_PROMINENCE:
        raise AnalysisError(
            f"{src}: NOT A BEAT: the curvature at s0 = {result.reference_s0_um:g} µm has no "
            f"periodic component (the 'fundamental' at {result.fundamental_hz:.3g} Hz stands "
            f"only {prom:.2g}× above the spectrum around it; a beat gives > "
            f"{MIN_BEAT_PROMINENCE:g}×); nothing written")
    notes = []
    r = head_excursion_um(result)
    if r is not None and r > max(MAX_TETHER_DISTANCE_UM, 0.5 * length):
        msg = (f"{src}: NOT A TETHERED CELL: the first tracked point lies {r:.0f} µm from the "
               f"tether point (a tethered cell's neck is < {MAX_TETHER_DISTANCE_UM:g} µm from "
               "it); the head moves, so the rotation about a fixed tether is meaningless")
        if tethered:
            raise AnalysisError(msg + "; pass --free-swimmer to analyse the beat anyway "
                                "(the summary then says tethered: false)")
        notes.append(msg)
    return notes
