"""The CASA kinematic quantities of a swimming cell's head (computer-aided sperm analysis).

Definitions as in the WHO laboratory manual for the examination and processing of human
semen, 6th edition (World Health Organization, Geneva, 2021; the same standard terminology
as its 5th edition, 2010), for the head's path as the microscope sees it (the x-y
projection), over the part of the recording where the average path is defined (half a
beat in from either end):

* **VCL**, curvilinear velocity (µm/s): time-averaged velocity of the head along its
  actual (curvilinear) path: the summed distance between the head's positions in
  successive frames over the duration.
* **VSL**, straight-line velocity (µm/s): the distance between the head's first and last
  positions over the duration.
* **VAP**, average-path velocity (µm/s): time-averaged velocity along the average path.
  The manual leaves the smoothing to the instrument; here it is the beat-averaged path
  (:func:`flagella.analysis.path.beat_averaged_path`: the mean over one whole beat
  centred on each frame).
* **LIN** = VSL/VCL (linearity), **WOB** = VAP/VCL (wobble), **STR** = VSL/VAP
  (straightness).
* **ALH**, amplitude of lateral head displacement (µm): the magnitude of the head's
  lateral displacement about its average path; the manual allows its maximum or its
  average. Here: the full width (2 × the largest distance) of each beat's lateral
  excursion, averaged over the beats (``alh_um``), and the largest over the recording
  (``alh_max_um``).
* **BCF**, beat-cross frequency (Hz): the average rate at which the curvilinear path
  crosses the average path. A crossing counts once the lateral displacement has changed
  sign and passed 10 % of the mean half-width (so tracking jitter about the path is not
  counted); a head that wobbles once per beat crosses twice per beat, BCF ≈ 2 f.
* **MAD**, mean angular displacement (degrees): the time-averaged absolute turning angle
  of the head between successive steps of its curvilinear path (per frame).

VCL and MAD depend on the frame rate (tracking jitter adds to them as the frame interval
shrinks; CASA instruments sample at 50–60 Hz): ``vcl_60hz_um_per_s`` gives VCL with the
path sampled every round(fps/60) frames for comparison.

Units: µm, s, Hz; LIN, WOB, STR dimensionless.
"""

from __future__ import annotations

import numpy as np

from flagella.analysis.path import whole_beats
from flagella.errors import InputError

__all__ = ["casa", "lateral_displacement", "CROSSING_HYSTERESIS"]

#: A crossing counts after the lateral displacement passes this fraction of the mean
#: half-width (ALH/2) on the other side.
CROSSING_HYSTERESIS = 0.1


def lateral_displacement(head_um: np.ndarray, path_um: np.ndarray) -> np.ndarray:
    """Signed distance (µm) of the head from its average path, positive to the left of
    the path's direction (x-y), NaN where the path is not defined."""
    h, p = np.asarray(head_um, float)[:, :2], np.asarray(path_um, float)[:, :2]
    t = np.gradient(p, axis=0)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    d = h - p
    return t[:, 0] * d[:, 1] - t[:, 1] * d[:, 0]


def _crossings(d: np.ndarray, threshold: float) -> int:
    """Sign changes of d, each counted once d has gone past ±threshold."""
    state, n = 0, 0
    for v in d[np.isfinite(d)]:
        s = 1 if v > threshold else (-1 if v < -threshold else 0)
        if s and state and s != state:
            n += 1
        if s:
            state = s
    return n


def _path_length(p: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def casa(head_um: np.ndarray, path_um: np.ndarray, *, fps: float,
         phase_rad: np.ndarray | None = None) -> dict:
    """VCL, VAP, VSL, LIN, STR, WOB, ALH, BCF (and MAD) of a head track (see module).

    Parameters
    ----------
    head_um : ndarray, shape (T, 2) or (T, 3), µm
        The head's positions (x, y used), no NaN.
    path_um : ndarray, shape (T, 2) or (T, 3), µm
        The average (beat-averaged) path; NaN where not defined.
    fps : float, Hz
    phase_rad : ndarray, shape (T,), optional
        The beat phase, for ALH per beat (else ALH over the whole recording).
    """
    h = np.asarray(head_um, float)[:, :2]
    p = np.asarray(path_um, float)[:, :2]
    if h.shape != p.shape or not np.isfinite(h).all():
        raise InputError("CASA needs a finite head track and an average path of one shape")
    ok = np.flatnonzero(np.isfinite(p).all(axis=1))
    if len(ok) < 3:
        raise InputError("the average path is defined in fewer than 3 frames: the recording "
                         "is too short (at least two beats are needed for CASA)")
    a, b = int(ok[0]), int(ok[-1])
    dur = (b - a) / fps
    hh, pp = h[a:b + 1], p[a:b + 1]
    vcl = _path_length(hh) / dur
    vap = _path_length(pp) / dur
    vsl = float(np.linalg.norm(hh[-1] - hh[0])) / dur
    step60 = max(1, int(round(fps / 60.0)))
    sub = hh[::step60]
    vcl60 = _path_length(sub) / ((len(sub) - 1) * step60 / fps) if len(sub) > 1 else None
    d = lateral_displacement(h, p)[a:b + 1]
    beats = ([(i - a, j - a) for i, j in whole_beats(phase_rad) if i >= a and j <= b]
             if phase_rad is not None else [])
    if beats:
        widths = np.array([2 * np.nanmax(np.abs(d[i:j + 1])) for i, j in beats])
    else:
        widths = np.array([2 * np.nanmax(np.abs(d))])
    alh = float(np.mean(widths))
    bcf = _crossings(d, CROSSING_HYSTERESIS * alh / 2) / dur
    steps = np.diff(hh, axis=0)
    ang = np.arctan2(steps[:, 1], steps[:, 0])
    turn = np.abs(np.angle(np.exp(1j * np.diff(ang))))
    return {
        "vcl_um_per_s": vcl, "vap_um_per_s": vap, "vsl_um_per_s": vsl,
        "lin": vsl / vcl if vcl > 0 else None, "wob": vap / vcl if vcl > 0 else None,
        "str": vsl / vap if vap > 0 else None,
        "alh_um": alh, "alh_max_um": float(2 * np.nanmax(np.abs(d))), "bcf_hz": bcf,
        "mad_deg": float(np.degrees(np.mean(turn))) if len(turn) else None,
        "vcl_60hz_um_per_s": vcl60,
        "casa_duration_s": dur, "casa_frames": [a, b],
        "casa_definition": (
            "WHO laboratory manual, 6th ed. (2021): VCL/VAP/VSL time-averaged velocities "
            "along the curvilinear path, the average path (here the beat-averaged path) and "
            "the straight line first-to-last; LIN = VSL/VCL, WOB = VAP/VCL, STR = VSL/VAP; "
            "ALH = 2 x the largest lateral head displacement about the average path, per "
            "beat, averaged; BCF = crossings of the average path per second (2 per beat for "
            "one wobble per beat); x-y projection at the recording's frame rate"),
    }
