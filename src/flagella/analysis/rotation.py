"""Rotation of a tethered cell about its tether point (Methods, "Rotation velocity"; Fig. 1b)."""

from __future__ import annotations

import numpy as np

from flagella.errors import InputError

__all__ = [
    "first_tracked_points",
    "fit_tether",
    "tether_fit_problem",
    "constant_head_tether",
    "rotation_angle",
    "rotation_velocity",
    "smoothed_rotation_angle",
    "rotation_uncertainty",
    "whole_beat_rotation",
    "line_fit_rotation",
    "WHOLE_BEAT_DEFINITION",
    "rotation_summary",
]

#: Smallest arc (rad) and radius (µm) of head-end positions from which a circle fit can
#: locate the tether point; below either the "circle" is tracking jitter.
MIN_TETHER_ARC_RAD = 0.5
MIN_TETHER_RADIUS_UM = 1.0


def first_tracked_points(midlines_um: np.ndarray) -> np.ndarray:
    """Position of the first tracked (head-end) point of each frame.

    Parameters
    ----------
    midlines_um : ndarray, shape (T, N, 2), µm

    Returns
    -------
    ndarray, shape (T, 2), µm
        NaN for frames without a tracked point.
    """
    m = np.asarray(midlines_um, dtype=float)
    ok = np.isfinite(m).all(axis=2)
    first = np.argmax(ok, axis=1)
    pts = m[np.arange(m.shape[0]), first]
    pts[~ok.any(axis=1)] = np.nan
    return pts


def fit_tether(points_um: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Least-squares circle through head-end positions: the point the cell turns about.

    Algebraic (Kåsa) fit followed by Gauss–Newton refinement of the geometric distance.

    Parameters
    ----------
    points_um : ndarray, shape (T, 2), µm
        Head-end positions over time (NaN rows ignored).

    Returns
    -------
    centre_um : ndarray, shape (2,)
    radius_um : float
    arc_rad : float
        Angular range covered by the points about the centre; below ~0.5 rad the centre
        is poorly determined.
    """
    p = np.asarray(points_um, dtype=float)
    p = p[np.isfinite(p).all(axis=1)]
    if len(p) < 3:
        raise InputError("cannot estimate the tether point from fewer than 3 head positions")
    mean = p.mean(axis=0)
    q = p - mean
    if not np.any(np.abs(q) > 1e-12 * max(1.0, float(np.abs(mean).max()))):
        return mean, 0.0, 0.0  # every position the same: no circle (tether_fit_problem says so)
    a = np.column_stack([2 * q, np.ones(len(q))])
    b = (q**2).sum(axis=1)
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    c = sol[:2]
    for _ in range(20):
        d = q - c
        r_i = np.hypot(d[:, 0], d[:, 1])
        r = r_i.mean()
        jac = -(d / r_i[:, None]) + (d / r_i[:, None]).mean(axis=0)
        res = r_i - r
        step, *_ = np.linalg.lstsq(jac, -res, rcond=None)
        c = c + step
        if np.hypot(*step) < 1e-9:
            break
    d = q - c
    r = float(np.hypot(d[:, 0], d[:, 1]).mean())
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    return c + mean, r, float(ang.max() - ang.min())


def tether_fit_problem(radius_um: float, arc_rad: float) -> str | None:
    """Why a circle fit of head-end positions cannot locate the tether (None: it can).

    The head end of a tethered cell lies a few µm from the tether (head + neck), so a fit
    radius below ``MIN_TETHER_RADIUS_UM`` is a circle through tracking jitter, and an arc
    below ``MIN_TETHER_ARC_RAD`` does not fix the centre.
    """
    if not np.isfinite(radius_um) or radius_um < MIN_TETHER_RADIUS_UM:
        return (f"the circle through the head-end positions has a radius of {radius_um:.2f} µm "
                f"(< {MIN_TETHER_RADIUS_UM:g} µm): the head end does not turn about a tether, "
                "it only jitters")
    if not np.isfinite(arc_rad) or arc_rad < MIN_TETHER_ARC_RAD:
        return (f"the head end covers an arc of {np.degrees(arc_rad):.0f}° "
                f"(< {np.degrees(MIN_TETHER_ARC_RAD):.0f}°), too small for a circle fit")
    return None


def constant_head_tether(head_um: np.ndarray | None, *, tol_um: float = 1e-3) -> np.ndarray | None:
    """The head position when it is the same in every frame (then it is the tether), else None.

    Parameters
    ----------
    head_um : ndarray, shape (T, 2), µm, or None
        Per-frame head positions (e.g. a midline CSV's ``head_x_um,head_y_um``).
    tol_um : float
        Largest deviation from the mean still called constant, µm.
    """
    if head_um is None:
        return None
    h = np.asarray(head_um, dtype=float)
    h = h[np.isfinite(h).all(axis=1)]
    if len(h) < 2:
        return None
    m = h.mean(axis=0)
    return m if float(np.max(np.abs(h - m))) <= tol_um else None


def rotation_angle(midlines_um: np.ndarray, tether_um: np.ndarray) -> np.ndarray:
    """Unwrapped angle α(t) (rad) between the x axis and the tether → first-point vector.

    The first point is the first tracked point at least ``MIN_TETHER_RADIUS_UM`` from the
    tether: midlines that start at the tether itself (a simulation, an XYZ file with the
    tether at its first point) would otherwise give a constant angle, Ω = 0. Frames without
    such a point are filled by linear interpolation of α.
    """
    m = np.asarray(midlines_um, dtype=float) - np.asarray(tether_um, dtype=float)[None, None]
    far = np.isfinite(m).all(axis=2)
    with np.errstate(invalid="ignore"):
        far &= np.hypot(m[..., 0], m[..., 1]) >= MIN_TETHER_RADIUS_UM
    first = np.argmax(far, axis=1)
    p = m[np.arange(m.shape[0]), first]
    p[~far.any(axis=1)] = np.nan
    ok = np.isfinite(p).all(axis=1)
    if ok.sum() < 2:
        raise InputError("fewer than two frames with a tracked head-end point")
    ang = np.full(len(p), np.nan)
    ang[ok] = np.unwrap(np.arctan2(p[ok, 1], p[ok, 0]))
    t = np.arange(len(p))
    return np.interp(t, t[ok], ang[ok])


def rotation_velocity(angle_rad: np.ndarray, *, fps: float, sigma_s: float = 1.0) -> np.ndarray:
    """Rotation velocity Ω(t) in Hz (revolutions per second, counter-clockwise positive).

    α(t) is smoothed with a Gaussian of standard deviation ``sigma_s`` (Methods: width
    1 s, which removes the wobble at the beat frequency) and differentiated. The ends are
    padded by point reflection (2 α_0 − α_k), which continues a steady rotation
    unchanged, so Ω has no artificial drop to zero near the ends.

    Parameters
    ----------
    angle_rad : ndarray, shape (T,)
        Unwrapped rotation angle.
    fps : float
        Frame rate, Hz.
    sigma_s : float
        Smoothing width, s.

    Returns
    -------
    ndarray, shape (T,), Hz
    """
    smooth = smoothed_rotation_angle(angle_rad, fps=fps, sigma_s=sigma_s)
    return np.gradient(smooth) * fps / (2 * np.pi)


def _end_values(a: np.ndarray, n: int) -> tuple[float, float]:
    """α at the first and last frame with the beat's wobble averaged out: the mean over the
    first (last) n frames (one beat), carried to the end frame along the mean rotation
    between the two beats. n < 2 (or too few frames): the end frames' own values."""
    if n < 2 or len(a) < 2 * n:
        return float(a[0]), float(a[-1])
    m0, m1 = float(np.mean(a[:n])), float(np.mean(a[-n:]))
    slope = (m1 - m0) / (len(a) - n)  # rad per frame, beat centre to beat centre
    half = 0.5 * (n - 1)
    return m0 - slope * half, m1 + slope * half


def smoothed_rotation_angle(angle_rad: np.ndarray, *, fps: float, sigma_s: float = 1.0,
                            end_frames: int | None = None) -> np.ndarray:
    """α(t) smoothed by a Gaussian of s.d. ``sigma_s`` with point-reflection padding, rad.

    The same kernel as ``scipy.ndimage.gaussian_filter1d`` (truncated at 4σ), applied by
    FFT convolution. The padding reflects α about its value at each end; with
    ``end_frames`` (one beat, in frames) that value is the mean over the first (last) beat
    carried to the end frame, so that the beat's wobble at the end frame does not tilt
    Ω(t) near the ends (a steady rotation stays exact either way).
    """
    a = np.asarray(angle_rad, dtype=float)
    sigma = sigma_s * fps
    pad = min(len(a) - 1, int(4 * sigma + 0.5) + 2)  # kernel radius + the gradient stencil
    first, last = _end_values(a, int(end_frames or 0))
    left = 2 * first - a[1 : pad + 1][::-1]
    right = 2 * last - a[-pad - 1 : -1][::-1]
    ext = np.concatenate([left, a, right])
    # smooth, then differentiate: the normalised kernel keeps a steady rotation exact
    # (a truncated derivative-of-Gaussian kernel would scale it by ~0.9995)
    radius = int(4.0 * sigma + 0.5)
    x = np.arange(-radius, radius + 1)
    kernel = np.exp(-0.5 * (x / sigma) ** 2)
    kernel /= kernel.sum()
    smooth = _convolve_valid(np.pad(ext, radius, mode="edge"), kernel)
    return smooth[pad : pad + len(a)]



def _convolve_valid(a: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """``scipy.signal.fftconvolve(a, kernel, mode="valid")`` (``len(a) >= len(kernel)``)
    by numpy's FFT (``scipy.signal`` costs 0.5–1 CPU-s to import)."""
    n = len(a) + len(kernel) - 1
    full = np.fft.irfft(np.fft.rfft(a, n) * np.fft.rfft(kernel, n), n)
    return full[len(kernel) - 1 : len(a)]

def rotation_uncertainty(
    angle_rad: np.ndarray, *, fps: float, sigma_s: float = 1.0, level: float = 0.95,
    smoothed_rad: np.ndarray | None = None,
) -> tuple[float, float]:
    """Standard error of Ω(t) and half-width of the interval of its mean, Hz.

    The residual r = α − (Gaussian-smoothed α) (beat wobble and tracking jitter) is
    treated as white noise of variance var(r), an upper bound for the jitter alone since
    the wobble at the beat frequency is deterministic. Ω(t) is a derivative-of-Gaussian
    filter of α, so its standard error is √var(r)·‖g′‖·fps/2π. The point-reflection
    padding makes the smoothed angle equal the measured one at the first and last frame,
    so the mean rotation is (α(end) − α(0))/(2π·duration) and its standard error
    √(2 var(r))/(2π·duration).

    Returns
    -------
    se_hz : float
        Standard error of Ω at one time.
    mean_half_width_hz : float
        Half-width (``level``, normal quantile) of the interval of the mean rotation.
    """
    from scipy.special import ndtri  # the normal quantile

    a = np.asarray(angle_rad, dtype=float)
    sigma = sigma_s * fps
    if smoothed_rad is None:
        smoothed_rad = smoothed_rotation_angle(a, fps=fps, sigma_s=sigma_s)
    smooth = np.asarray(smoothed_rad, dtype=float)
    var = float(np.var(a - smooth))
    gp2 = 1.0 / (4 * np.sqrt(np.pi) * sigma**3)
    se = np.sqrt(var * gp2) * fps / (2 * np.pi)
    duration = (len(a) - 1) / fps if len(a) > 1 else np.inf
    se_mean = np.sqrt(2 * var) / (2 * np.pi * duration)
    return float(se), float(ndtri(0.5 + level / 2) * se_mean)


#: How the recommended mean rotation is defined (written into summary.json).
WHOLE_BEAT_DEFINITION = (
    "net angle turned over the recording's whole beats (turns of the beat phase) divided by "
    "their duration: (mean angle over the last whole beat - mean angle over the first) / "
    "(2 pi x the time between the two beats' centres). This is the time average of Omega(t) "
    "over those beats, the quantity a simulation or a torque balance averages; the beat's "
    "wobble of the head-end angle cancels in the one-beat means whatever the beat's "
    "frequency modulation. The torque balance on the tracked shapes and the balances of "
    "the beat-locked bands are averaged with the same weights over the same frames. A "
    "straight-line fit of the angle weights the middle of the recording and differs from it "
    "when the rotation is not uniform")

#: Start offsets (fractions of a beat) over which the whole-beat mean is recomputed for
#: the part of its interval a wobble that is not locked to the beat leaves.
_OFFSETS = np.arange(8) / 8


def whole_beat_rotation(angle_rad: np.ndarray, *, fps: float, beat_hz: float | None = None,
                        phase_rad: np.ndarray | None = None, level: float = 0.95,
                        first_frame: int = 0, last_frame: int | None = None) -> dict | None:
    """Mean rotation over the whole beats of a recording, Hz, with its interval.

    See :data:`WHOLE_BEAT_DEFINITION` and :mod:`~flagella.analysis.beat_windows`: the beats
    are turns of the beat phase ``phase_rad`` (θ = 2π f t for a steady ``beat_hz`` when no
    phase is given) within the frames ``first_frame`` … ``last_frame``.

    The interval adds two parts in quadrature: the jitter j of the angle (from the angle
    one beat apart, where a periodic wobble cancels: var(α(t+P) − α(t)) = 2 var(j), taken
    white, through the window's weights) and what the one-beat means leave of a wobble
    that is not locked to the beat (the spread of Ω over beats started 1/8, 2/8, … of a
    beat later).

    Returns
    -------
    dict or None
        ``mean_hz``, ``ci95``, ``window_s`` [start, end] of the beats used, ``n_beats``,
        ``definition``, and ``window`` (the BeatWindows, not written to JSON); None when
        fewer than 2 whole beats fit.
    """
    from scipy.special import ndtri  # the normal quantile

    from flagella.analysis.beat_windows import (
        linear_phase,
        whole_recording,
        window_noise_gain,
        window_rates_hz,
    )
    from flagella.analysis.steering import angle_jitter_rad

    a = np.asarray(angle_rad, dtype=float)
    if phase_rad is None:
        if beat_hz is None or not (np.isfinite(beat_hz) and fps / beat_hz >= 2):
            return None
        phase_rad = linear_phase(len(a), fps=fps, beat_hz=beat_hz)
    th = np.asarray(phase_rad, dtype=float)
    kw = dict(fps=fps, first_frame=first_frame, last_frame=last_frame)
    win = whole_recording(th, **kw)
    if win is None:
        return None
    om = float(window_rates_hz(win, a)[0])
    n_beats = len(win.edges_frames) - 1
    alt = []
    for off in _OFFSETS[1:]:
        w = whole_recording(th, offset_beats=float(off), **kw)
        if w is not None:
            alt.append(float(window_rates_hz(w, a)[0]))
    se_jitter = float(window_noise_gain(win)[0]) * angle_jitter_rad(a, th)
    se = float(np.hypot(se_jitter, np.std(alt + [om])))
    hw = float(ndtri(0.5 + level / 2) * se)
    return {"mean_hz": om, "ci95": [om - hw, om + hw],
            "window_s": [float(x) for x in win.span_s[0]], "n_beats": n_beats,
            "definition": WHOLE_BEAT_DEFINITION, "window": win}


def line_fit_rotation(angle_rad: np.ndarray, *, fps: float) -> float:
    """Slope of a least-squares straight line through α(t), Hz (for comparison only:
    it weights the middle of the recording, see :data:`WHOLE_BEAT_DEFINITION`)."""
    a = np.asarray(angle_rad, dtype=float)
    t = np.arange(len(a)) / fps
    return float(np.polyfit(t, a, 1)[0] / (2 * np.pi))


def rotation_summary(omega_hz: np.ndarray, *, se_per_time_hz: float, smoothed_mean_hw_hz: float,
                     whole_beats: dict | None, line_fit_hz: float) -> dict:
    """``summary["rotation_hz"]``: the recommended mean (whole beats, see
    :data:`WHOLE_BEAT_DEFINITION`) with its interval, beside the other estimates.

    ``mean`` and ``ci95`` are the whole-beat Ω (the mean of the smoothed Ω(t) over every
    frame when fewer than two whole beats fit); ``smoothed_sd_hz`` is the s.d. of the
    1-s-smoothed Ω(t) of the paper's Methods (Fig. 1b), not of the time-resolved Ω(t) of
    steering (``steering.rotation_sd_hz``, over windows of whole beats).
    """
    om = np.asarray(omega_hz, dtype=float)
    m_all = float(np.mean(om))
    out = {"mean": m_all, "smoothed_sd_hz": float(np.std(om)),
           "ci95": [m_all - smoothed_mean_hw_hz, m_all + smoothed_mean_hw_hz],
           "se_per_time_hz": se_per_time_hz,
           "estimate": "mean of the smoothed Omega(t) over every frame",
           "mean_of_smoothed_omega_hz": m_all, "line_fit_hz": float(line_fit_hz)}
    if whole_beats is not None:
        out.update(mean=whole_beats["mean_hz"], ci95=whole_beats["ci95"],
                   window_s=whole_beats["window_s"], n_beats=whole_beats["n_beats"],
                   estimate="whole beats (recommended)",
                   definition=whole_beats["definition"],
                   uniform=bool(whole_beats["ci95"][0] <= line_fit_hz <= whole_beats["ci95"][1]))
    return out
