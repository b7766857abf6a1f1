"""Resistive-force torque and rotation velocity from sampled midlines.

Method (documented in ``docs/theory.md``):

1. Points are used head first. Interior gaps (NaN) of a frame are filled by linear
   interpolation along the point index; then only the leading points tracked in every
   frame are kept (as in the paper's Methods).
2. Positions are taken relative to the tether (default: estimated from the track of the
   first point, its mean position if it stays put — a head clamped at the tether — or
   the centre of the least-squares circle through it — a rotating cell).
3. Velocities: by FFT over the record if it is one period (``periodic=True``), else by
   fourth-order (or second-order) central differences in time. Unit tangents by
   central differences along the points; arclength quadrature by the trapezoid rule on
   the chord lengths of each frame.
4. If the cell turns as a whole (lab-frame data of a rotating cell), its rigid rotation
   Ω_m (least-squares slope of the body angle — the direction tether → first point, or
   of the first segment when the first point is at the tether — fitted together with
   six harmonics of the beat) is subtracted from the velocities,
   v ← v − Ω_m ẑ × r, so that the torque is that of the beat alone, as for a clamped
   head. This is exact for a constant Ω_m.
5. The RFT force (eq. S2) is averaged over the largest whole number of beat periods
   (trapezoid rule, the window's end interpolated between frames; beat_hz is estimated
   from the spectrum of the direction of a mid-flagellum chord when not given), and the torque
   balanced against a straight rod from the tether (eq. S7 with its sign fixed,
   generalised to a rod starting at the distance a of the first point from the tether:
   drag ξ⊥((a + L)³ − a³)/3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flagella.errors import InputError, ParameterError
from flagella.theory._spectral import periodic_derivative
from flagella.theory.balance import EDGE_FRAMES, time_derivative
from flagella.theory.drag import DEFAULT_DRAG, Drag
from flagella.theory.rft import RFTResult, _aggregate, _drag, _finite, _positive

__all__ = ["MidlineRFTResult", "rft_midlines", "exact_rotation_from_midlines"]


@dataclass(frozen=True)
class MidlineRFTResult(RFTResult):
    """:class:`~flagella.theory.rft.RFTResult` of a midline sequence, plus bookkeeping.

    Attributes
    ----------
    measured_rotation_hz : float
        Rigid rotation of the cell found in the sequence and removed (0 if none), Hz.
    beat_hz_used : float or None
        Beat frequency that set the averaging window (given, estimated, or None), Hz.
    frames_used : int
        Frames over which the torque was averaged.
    points_used : int
        Leading points tracked in every frame.
    tether_um : ndarray, shape (2,), µm
    """

    measured_rotation_hz: float = 0.0
    frames_used: int = 0
    points_used: int = 0
    tether_um: np.ndarray | None = None
    beat_hz_used: float | None = None

    def as_dict(self) -> dict:
        """Scalars as a plain dict (JSON-ready)."""
        out = super().as_dict()
        out.update(measured_rotation_hz=self.measured_rotation_hz,
                   frames_used=self.frames_used, points_used=self.points_used,
                   beat_hz_used=self.beat_hz_used)
        if self.tether_um is not None:
            out["tether_um"] = [float(v) for v in self.tether_um]
        return out


def _fill_interior_gaps(m: np.ndarray) -> np.ndarray:
    """Linear interpolation of NaN points between tracked points of the same frame."""
    out = m.copy()
    idx = np.arange(m.shape[1])
    bad = ~np.all(np.isfinite(m), axis=2)
    for t in np.flatnonzero(bad.any(axis=1)):
        good = ~bad[t]
        if good.sum() < 2:
            continue
        last = np.flatnonzero(good)[-1]
        fill = bad[t] & (idx < last)
        for c in range(2):
            out[t, fill, c] = np.interp(idx[fill], idx[good], m[t, good, c])
    return out


def _estimate_beat_hz(r: np.ndarray, fps: float) -> float | None:
    """Beat frequency from the spectrum of the direction of a mid-flagellum chord, Hz.

    The chord spans the middle quarter of the points (long enough that tracking noise
    does not make its angle jump). The peak of the Hann-windowed periodogram of its
    detrended, unwrapped angle above 3 cycles per record is refined by a parabola through
    the log power of the three bins around it. None when the record is too short.
    """
    n, n_pts = r.shape[:2]
    if n < 8:
        return None
    half = max(1, n_pts // 8)
    a, b = max(0, n_pts // 2 - half), min(n_pts - 1, n_pts // 2 + half)
    d = r[:, b, :] - r[:, a, :]
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    tt = np.arange(n)
    ang = ang - np.polyval(np.polyfit(tt, ang, 1), tt)
    pad = 8 * int(2 ** np.ceil(np.log2(n)))
    power = np.abs(np.fft.rfft(ang * np.hanning(n), n=pad)) ** 2
    power[: int(np.ceil(3.0 * pad / n)) + 1] = 0.0  # below 3 cycles per record
    i = int(np.argmax(power))
    if power[i] <= 0:
        return None
    x = float(i)
    if 0 < i < len(power) - 1 and power[i - 1] > 0 and power[i + 1] > 0:
        lo, mid, hi = np.log(power[i - 1:i + 2])
        den = lo - 2 * mid + hi
        if den != 0:
            x = i + 0.5 * (lo - hi) / den
    return x * fps / pad


def _whole_period_weights(frames: np.ndarray, fps: float, beat_hz: float | None,
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Frames and normalised trapezoid weights integrating over whole beat periods.

    The window starts at the first frame and lasts the largest whole number of periods
    that fits; its end falls between two frames and is handled by linear interpolation.
    Without a beat frequency, or when not even one period fits, the whole record is used.
    """
    n = len(frames)
    span = n - 1.0
    per = fps / beat_hz if beat_hz else np.inf
    width = np.floor(span / per) * per if span >= per else span
    m = int(np.floor(width + 1e-9))
    theta = width - m
    w = np.zeros(n)
    if m >= 1:
        w[0] += 0.5
        w[1:m] += 1.0
        w[m] += 0.5
    if theta > 1e-9:
        w[m] += theta * (1.0 - 0.5 * theta)
        w[m + 1] += 0.5 * theta * theta
    keep = np.flatnonzero(w > 0)
    sel = slice(0, int(keep[-1]) + 1)
    return frames[sel], w[sel] / w.sum()


def _rotation_rate(alpha: np.ndarray, t: np.ndarray, beat_hz: float | None) -> float:
    """Rigid rotation rate (rad/s): least-squares slope of the body angle.

    With a beat frequency the fit includes its first six harmonics, so that the slope of
    a periodic oscillation plus a steady rotation is exact.
    """
    cols = [np.ones_like(t), t - t.mean()]
    if beat_hz:
        w = 2 * np.pi * beat_hz
        for h in range(1, 7):
            if h * beat_hz * 2 < 1.0 / np.median(np.diff(t)):  # below Nyquist only
                cols += [np.cos(h * w * t), np.sin(h * w * t)]
    design = np.column_stack(cols)
    sol, *_ = np.linalg.lstsq(design, alpha, rcond=None)
    return float(sol[1])


def _estimate_tether(first: np.ndarray) -> np.ndarray:
    """Tether from the track of the first point, shape (T, 2) -> (2,).

    The mean position if the first point stays within 0.5 µm (RMS) of it (head clamped
    at the tether, or a cell that does not turn), else the centre of the least-squares
    circle through the track (a rotating cell whose first point is off the tether).
    """
    centre = np.mean(first, axis=0)
    d = first - centre
    if float(np.sqrt(np.mean(np.sum(d * d, axis=1)))) < 0.5:
        return centre
    # algebraic (Kasa) circle fit: x² + y² = 2 a x + 2 b y + c
    a = np.column_stack([2 * d[:, 0], 2 * d[:, 1], np.ones(len(d))])
    sol, *_ = np.linalg.lstsq(a, np.sum(d * d, axis=1), rcond=None)
    return centre + sol[:2]


def _body_angle(r: np.ndarray, length: float) -> np.ndarray:
    """Unwrapped body-axis angle per frame, rad."""
    first = r[:, 0, :]
    if float(np.mean(np.hypot(first[:, 0], first[:, 1]))) > 1e-3 * length:
        vec = first
    else:
        vec = r[:, 1, :] - r[:, 0, :]
    return np.unwrap(np.arctan2(vec[:, 1], vec[:, 0]))


def _tethered_points(midlines_um, tether_um) -> tuple[np.ndarray, np.ndarray, int]:
    """The leading points tracked in every frame (interior gaps filled), relative to the
    tether (given, or estimated from the first point's track): ``(r (T, n, 2) µm, tether
    (2,) µm, n)``. Raises InputError / ParameterError for what cannot be used."""
    m = np.asarray(midlines_um, dtype=float)
    if m.ndim != 3 or m.shape[2] != 2:
        raise InputError(f"midlines_um must have shape (frames, points, 2), got {m.shape}")
    n_t = m.shape[0]
    if n_t < 3:
        raise InputError(f"midlines_um has {n_t} frames; need at least 3")
    m = _fill_interior_gaps(m)
    ok = np.all(np.isfinite(m), axis=(0, 2))
    n_use = int(np.argmin(ok)) if not ok.all() else m.shape[1]
    if n_use < 3:
        raise InputError(
            f"only {n_use} leading points are tracked in all {n_t} frames; need at least 3 "
            "(drop the frames that lose the flagellum, or fill the gaps first)"
        )
    m = m[:, :n_use]
    if tether_um is None:
        tether = _estimate_tether(m[:, 0, :])
    else:
        tether = np.array([_finite("tether_um", c) for c in np.asarray(tether_um).ravel()])
        if tether.shape != (2,):
            raise ParameterError(f"tether_um must be two numbers (x, y) in µm, got {tether_um!r}")
    return m - tether, tether, n_use


def rft_midlines(
    midlines_um: np.ndarray,
    *,
    fps: float,
    beat_hz: float | None = None,
    tether_um: tuple[float, float] | np.ndarray | None = None,
    drag: Drag = DEFAULT_DRAG,
    periodic: bool = False,
    subtract_rotation: bool = True,
    time_order: int = 2 * EDGE_FRAMES,
) -> MidlineRFTResult:
    """RFT torque about the tether and rotation velocity of a sampled midline sequence.

    Parameters
    ----------
    midlines_um : ndarray, shape (T, N, 2), µm
        Midlines, head first, NaN for untracked points.
    fps : float
        Frame rate, Hz.
    beat_hz : float, optional
        Beat frequency, Hz: the average is taken over whole periods. Estimated from the
        data when not given (less accurate). With ``periodic`` it must equal fps/T.
    tether_um : (float, float), optional
        Tether point, µm; default estimated from the track of the first point (its mean
        if it moves less than 0.5 µm RMS, else the centre of the circle it runs on).
    drag : Drag
    periodic : bool
        The T frames sample exactly one period (frame T would repeat frame 0): time
        derivatives by FFT, spectrally accurate; no rigid rotation is looked for.
    subtract_rotation : bool
        Remove the cell's rigid rotation from the velocities (see module notes).
    time_order : int
        Order of the central differences in time when not ``periodic`` (even; the first
        and last ``time_order // 2`` frames are not averaged). Default that of the torque
        balance (:data:`~flagella.theory.balance.EDGE_FRAMES`).

    Returns
    -------
    MidlineRFTResult
        ``coord_um`` is the mean arclength of the points used.

    Raises
    ------
    InputError
        Wrong shape, too few frames or fewer than 3 points tracked in every frame.
    ParameterError
        Bad fps, beat_hz or tether.
    """
    fps = _positive("fps", fps)
    drag = _drag(drag)
    if beat_hz is not None:
        beat_hz = _positive("beat_hz", beat_hz)
    r, tether, n_use = _tethered_points(midlines_um, tether_um)
    n_t = r.shape[0]
    seg = np.hypot(*np.moveaxis(np.diff(r, axis=1), 2, 0))  # (T, N-1)
    if np.any(seg <= 0):
        t_bad = int(np.flatnonzero(np.any(seg <= 0, axis=1))[0])
        raise InputError(f"frame {t_bad}: two consecutive midline points coincide")
    length = float(np.mean(np.sum(seg, axis=1)))
    s_mean = np.concatenate([[0.0], np.cumsum(np.mean(seg, axis=0))])
    wq = np.zeros(r.shape[:2])  # trapezoid weights per frame
    wq[:, :-1] += 0.5 * seg
    wq[:, 1:] += 0.5 * seg
    g = np.gradient(r, axis=1)
    tan = g / np.linalg.norm(g, axis=2, keepdims=True)

    rot = 0.0
    if periodic:
        period = n_t / fps
        if beat_hz is not None and abs(beat_hz * period - 1.0) > 1e-6:
            raise ParameterError(
                f"periodic=True means the {n_t} frames at fps={fps:g} span one period "
                f"({1.0 / period:g} Hz), but beat_hz={beat_hz:g}"
            )
        v = periodic_derivative(r, period, axis=0)
        frames = np.arange(n_t)
        tw = np.full(n_t, 1.0 / n_t)  # trapezoid rule over one period
        beat_hz = 1.0 / period
    else:
        if not (isinstance(time_order, int | np.integer) and time_order >= 2
                and time_order % 2 == 0):
            raise ParameterError(f"time_order must be an even integer >= 2, got {time_order!r}")
        edge = time_order // 2
        if n_t < 2 * edge + 3:
            raise InputError(f"midlines_um has {n_t} frames; need at least {2 * edge + 3}")
        v = time_derivative(r, fps=fps, half_width=edge, fill=np.nan)
        interior = np.arange(edge, n_t - edge)
        if beat_hz is None:
            beat_hz = _estimate_beat_hz(r[interior], fps)
        frames, tw = _whole_period_weights(interior, fps, beat_hz)
        if subtract_rotation:
            alpha = _body_angle(r, length)
            rot = _rotation_rate(alpha[interior], interior / fps, beat_hz)
            v = v - rot * np.stack([-r[..., 1], r[..., 0]], axis=-1)
    r, v, tan, wq = r[frames], v[frames], tan[frames], wq[frames]
    wbar = np.average(wq, axis=0, weights=tw)
    offset = float(np.average(np.hypot(r[:, 0, 0], r[:, 0, 1]), weights=tw))
    res = _aggregate(coord=s_mean, weights=wbar, jac=wq / wbar, r=r, v=v, tan=tan, drag=drag,
                     length_um=length, offset_um=offset, time_weights=tw)
    fields = {f: getattr(res, f) for f in res.__dataclass_fields__}
    return MidlineRFTResult(**fields, measured_rotation_hz=rot / (2.0 * np.pi),
                            frames_used=int(len(frames)), points_used=n_use,
                            tether_um=tether, beat_hz_used=beat_hz)


def exact_rotation_from_midlines(
    midlines_um: np.ndarray,
    *,
    fps: float,
    beat_hz: float | None = None,
    tether_um: tuple[float, float] | np.ndarray | None = None,
    drag: Drag = DEFAULT_DRAG,
) -> float:
    """Rotation velocity (Hz, counter-clockwise positive) predicted by RFT from midlines.

    The torque of the beat about the tether (rigid rotation of the cell removed) balanced
    against a straight rod, see :func:`rft_midlines` for the method and options.

    Parameters
    ----------
    midlines_um : ndarray, shape (T, N, 2), µm
    fps : float, Hz
    beat_hz : float, optional, Hz
    tether_um : (float, float), optional, µm
    drag : Drag

    Returns
    -------
    float, Hz
    """
    return rft_midlines(midlines_um, fps=fps, beat_hz=beat_hz, tether_um=tether_um,
                        drag=drag).rotation_hz
