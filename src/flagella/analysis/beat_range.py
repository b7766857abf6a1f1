"""Is the measured beat frequency one the species can have? (a check of the frame rate).

A wrong ``--fps`` scales every frequency: the curvature spectrum is then searched for the
fundamental in the wrong place, and a 10× too high frame rate turns a 19 Hz beat into a
190 Hz one — or, beyond the search range, into whatever low-frequency peak lies inside it.
Nothing in the data alone can tell, so the fundamental is compared with the range the
species beats at.

Human sperm (the default): the paper's cells beat at ω0 ≈ 20 Hz (Fig. 1e, Suppl. Fig. 3),
with a phase velocity between 20 and 40 Hz within a beat (Fig. 2e), and progesterone slows
the beat (Fig. 3e); the beat of human sperm slows markedly in media of high viscosity
(Smith, Gaffney, Gadelha, Kapur & Kirkman-Brown 2009, *Cell Motil. Cytoskeleton* 66:220).
The default range, 10–40 Hz, covers a low-viscosity medium at 37 °C with margin; set
``AnalysisParams(beat_range_hz=(lo, hi))`` (``--beat-range-hz LO,HI``) for a viscous
medium, another temperature or another species.

A fundamental outside the range is WARNED about, not refused: a slow beat in a viscous
medium is real data, and a refusal would make the tool unusable there; the warning names
``--fps`` (the likely cause) and ``--beat-range-hz`` (the override), and
``summary["checks"]["beat_in_species_range"]`` is false. The strongest oscillation of
the curvature over the whole spectrum (up to the Nyquist frequency) is named too when it
lies outside the searched band: then the reported fundamental is not even the beat.
"""

from __future__ import annotations

import numpy as np

__all__ = ["HUMAN_SPERM_BEAT_HZ", "beat_range_check"]

#: Default range of the fundamental beat frequency of human sperm, Hz (see module doc).
HUMAN_SPERM_BEAT_HZ = (10.0, 40.0)


def _strongest_hz(x: np.ndarray, fps: float) -> float | None:
    """Frequency of the largest peak of the Welch spectrum of x above 0.5 Hz, Hz."""
    from flagella.analysis.spectral import welch_psd

    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if len(x) < 16:
        return None
    f, p = welch_psd(x - x.mean(), fps=fps, nperseg=min(len(x), 512))
    keep = f > 0.5
    if not keep.any() or not np.any(p[keep] > 0):
        return None
    return float(f[keep][np.argmax(p[keep])])


def beat_range_check(fundamental_hz: float, curvature_at_s0: np.ndarray, *, fps: float,
                     beat_range_hz: tuple[float, float] = HUMAN_SPERM_BEAT_HZ,
                     search_hz: tuple[float, float] | None = None,
                     source: str = "") -> tuple[bool, str | None]:
    """Whether the fundamental lies in the species' range; a warning when it does not.

    Parameters
    ----------
    fundamental_hz : float
        The measured fundamental, Hz.
    curvature_at_s0 : ndarray, shape (T,)
        Curvature at the reference arclength over time, 1/µm.
    fps : float
        The frame rate the analysis used, Hz.
    beat_range_hz : (float, float)
        Range of the species' fundamental, Hz.
    search_hz : (float, float), optional
        The band the fundamental was searched in, Hz.

    Returns
    -------
    in_range : bool
    warning : str or None
    """
    lo, hi = (float(v) for v in beat_range_hz)
    f0 = float(fundamental_hz)
    if lo <= f0 <= hi:
        return True, None
    msg = (f"{source + ': ' if source else ''}the fundamental beat frequency {f0:.3g} Hz lies "
           f"outside the range of the species ({lo:g}–{hi:g} Hz, human sperm in a "
           f"low-viscosity medium by default): check the frame rate (--fps {fps:g} was used; "
           f"a frame rate k times too high multiplies every frequency and rotation by k)")
    strong = _strongest_hz(curvature_at_s0, fps)
    if (strong is not None and search_hz is not None
            and not (search_hz[0] <= strong <= search_hz[1])):
        msg += (f"; the strongest oscillation of the curvature is at {strong:.3g} Hz, outside "
                f"the searched {search_hz[0]:g}–{search_hz[1]:g} Hz, so {f0:.3g} Hz may not "
                "be the beat at all")
    msg += ". If the beat is right (a viscous medium, another species), set --beat-range-hz LO,HI"
    return False, msg
