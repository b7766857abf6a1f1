"""The beat phase and the beat rate of a frequency-modulated beat (issue 14, item 1).

The spectral peak of the curvature (``fundamental_hz``) is the rate of a frequency-
modulated beat only when the modulation is small: a cell that slows from 19.5 to 15.5 Hz
within a recording has its highest spectral peak on a side band. The beat *phase* θ(t)
advances by 2π per beat whatever the modulation, so its mean rate
(θ(T) − θ(0)) / (2π T) is the number of beats per second, and its derivative the
instantaneous rate f(t).

Method (:func:`beat_phase`)
---------------------------
1. Each curvature column C(s_j, t) minus its mean is band-passed around the spectral peak
   f_pk (:func:`~flagella.analysis.spectral.fundamental_frequency`) by a zero-phase
   raised-cosine filter, flat on [0.55, 1.45]·f_pk and zero outside [0.4, 1.6]·f_pk
   (the second harmonic of any beat rate inside the flat band lies above it), keeping
   positive frequencies only: the analytic signal z_j(t) of the fundamental band
   (Hilbert transform; the series are mirror-padded by three periods against wrap-round).
2. The columns are combined coherently: each is rotated by its mean phase lag to the
   strongest column, Δ_j = arg Σ_t z_ref z_j*, and summed, Z(t) = Σ_j z_j e^{iΔ_j}
   (a travelling wave has a fixed lag between two arclengths, so the sum adds the beat in
   phase and averages the tracking noise, weighted by each column's amplitude).
3. θ(t) = unwrap arg Z(t). The band-pass rings within about two periods of the ends of the
   recording; there (with two columns or more) θ is taken from each frame's projection on
   the fundamental's complex profile a(s) found in step 2 (least squares for u + iv =
   A e^{iθ} in C(s) = Re(a(s)) u − Im(a(s)) v; no filter in time, no edge transient),
   shifted to match and blended in over three periods. Inside, the band-passed phase is
   kept: the projection is not orthogonal to a second harmonic of another wavenumber, and
   its phase error at the beat frequency would move part of the first harmonic into the
   slow part and the second harmonic of :mod:`flagella.analysis.attribution`.
4. f(t) = dθ/dt / 2π, smoothed by a Gaussian of standard deviation
   ``smoothing_s`` (a Gaussian-weighted local linear fit, so that a drifting rate is not
   bent towards the interior at the ends).

No beat is declared (:class:`~flagella.errors.AnalysisError`) when the fundamental band does
not stand out of its spectral flanks (prominence below ``min_prominence``) or the columns do
not share one phase (spatial coherence |Σ_j z_j e^{iΔ_j}| / Σ_j |z_j|, time-averaged,
below ``min_coherence``; noise independent along s gives ≈ 1/√M).

The interval ``ci95_hz``
------------------------
The interior of the recording (one beat period trimmed at each end, where the band-pass
is least reliable) is cut into B ≥ 2 blocks of equal length, each at least four beats and
twice the smoothing time long; the block rates r_b = Δθ_b / (2π τ) average to the mean
rate, and the interval is mean ± t_{B−1} · sd(r_b)/√B. It is the interval of the cell's
mean beat rate with its *modulation* treated as the variation of a stationary process
over the blocks: for a beat that drifts it is much wider than the measurement error of
this recording's own phase advance (a few hundredths of a radian over tens of beats), and
that is what it is meant to be — the rate another stretch of the same cell could show.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import correlate1d
from scipy.special import stdtrit  # Student's t quantile, as scipy.stats.t.ppf

from flagella.analysis.spectral import band_prominence, fundamental_frequency
from flagella.errors import AnalysisError, InputError

__all__ = ["BeatPhase", "beat_phase", "beat_rate_blocks"]

_FLAT = (0.55, 1.45)  # flat pass band, × spectral peak
_EDGE = (0.40, 1.60)  # zero outside, × spectral peak


@dataclass(frozen=True)
class BeatPhase:
    """The beat phase of a recording.

    Attributes
    ----------
    phase_rad : ndarray, shape (frames,)
        Unwrapped beat phase θ(t), rad, increasing (2π per beat); its origin is arbitrary
        (the phase of the fundamental at the strongest column).
    frequency_hz : ndarray, shape (frames,)
        Instantaneous beat rate f(t) = θ'(t)/2π, Hz, Gaussian-smoothed.
    beat_frequency_hz : float
        Mean rate of the phase over the interior of the recording (one period trimmed at
        each end), Hz: beats per second.
    ci95_hz : tuple of float
        95 % interval of ``beat_frequency_hz`` from the variation of the phase rate over
        blocks (see the module docstring: it includes the beat's modulation).
    range_hz : tuple of float
        Lowest and highest f(t) away from the ends: the three periods at each end where the
        phase is blended from its projection, and two smoothing times, are left out (there
        f(t) carries the blending and the one-sided smoothing, not the beat: 21.1 Hz at the
        end of a steady 19.7-Hz beat).
    """

    phase_rad: np.ndarray
    frequency_hz: np.ndarray
    beat_frequency_hz: float
    ci95_hz: tuple[float, float]
    range_hz: tuple[float, float] = (float("nan"), float("nan"))


def _band_filter(n: int, fps: float, f_pk: float) -> np.ndarray:
    """Gain (full FFT of length n) of the analytic raised-cosine band-pass."""
    f = np.fft.fftfreq(n, 1.0 / fps)
    lo0, lo1 = _EDGE[0] * f_pk, _FLAT[0] * f_pk
    hi1, hi0 = _FLAT[1] * f_pk, _EDGE[1] * f_pk
    h = np.zeros(n)
    up = (f > lo0) & (f < lo1)
    h[up] = 0.5 * (1 - np.cos(np.pi * (f[up] - lo0) / (lo1 - lo0)))
    h[(f >= lo1) & (f <= hi1)] = 1.0
    dn = (f > hi1) & (f < hi0)
    h[dn] = 0.5 * (1 + np.cos(np.pi * (f[dn] - hi1) / (hi0 - hi1)))
    return 2.0 * h  # positive frequencies doubled, negative zero: the analytic signal


def analytic_fundamental(x: np.ndarray, *, fps: float, f_pk_hz: float) -> np.ndarray:
    """Analytic signal of the fundamental band of each column.

    Parameters
    ----------
    x : ndarray, shape (T, M), 1/µm
        Curvature minus its time mean.
    fps : float
        Frame rate, Hz.
    f_pk_hz : float
        Centre of the band (the spectral peak), Hz.

    Returns
    -------
    z : ndarray, shape (T, M), complex, 1/µm
    """
    n = x.shape[0]
    pad = int(min(n - 1, round(3 * fps / f_pk_hz)))
    xp = np.pad(x, ((pad, pad), (0, 0)), mode="reflect")
    h = _band_filter(xp.shape[0], fps, f_pk_hz)
    z = np.fft.ifft(np.fft.fft(xp, axis=0) * h[:, None], axis=0)
    return z[pad : pad + n]


def _project(x: np.ndarray, z: np.ndarray, zsum: np.ndarray, *, fps: float, f_pk: float
             ) -> np.ndarray:
    """Complex beat signal of each frame by projection on the fundamental's spatial profile.

    a_j = Σ_t z_j(t) e^{−iθ(t)} / Σ_t 1 over the interior (θ = arg zsum, two periods trimmed
    at each end) is the fundamental's complex profile along s, z_j ≈ a_j e^{iθ}; each frame's
    x_j(t) = Re(a_j) u − Im(a_j) v is then solved for (u, v) by least squares and
    u + iv = A e^{iθ}. No filter in time, so no edge transient.
    """
    n = x.shape[0]
    trim = int(min(round(2 * fps / f_pk), (n - 1) // 4))
    sl = slice(trim, n - trim)
    e = np.exp(-1j * np.angle(zsum[sl]))
    a = (z[sl] * e[:, None]).mean(axis=0)
    basis = np.stack([a.real, -a.imag], axis=1)  # (M, 2)
    uv, *_ = np.linalg.lstsq(basis, x.T, rcond=None)  # (2, T)
    return uv[0] + 1j * uv[1]


def _blend_edges(theta_band: np.ndarray, theta_proj: np.ndarray, *, edge_frames: int
                 ) -> np.ndarray:
    """The band-passed phase inside, the projected phase (offset to match) at the ends.

    Raised-cosine weights go from 0 at each end to 1 at ``edge_frames``; the projected
    phase is shifted by the median difference over the interior.
    """
    n = len(theta_band)
    e = int(min(max(edge_frames, 1), n // 3))
    d = theta_band - theta_proj
    off = float(np.median(d[e : n - e])) if n - 2 * e > 0 else float(np.median(d))
    w = np.ones(n)
    ramp = 0.5 * (1 - np.cos(np.pi * np.arange(e) / e))
    w[:e] = ramp
    w[n - e :] = np.minimum(w[n - e :], ramp[::-1])
    return w * theta_band + (1 - w) * (theta_proj + off)


def _smooth(x: np.ndarray, *, sigma_frames: float) -> np.ndarray:
    """Gaussian-weighted local linear regression (a drifting rate passes unbiased, also at
    the ends, where a plain Gaussian bends a trend towards the interior)."""
    if sigma_frames <= 0:
        return x.copy()
    h = int(np.ceil(4 * sigma_frames))
    tau = np.arange(-h, h + 1, dtype=float)
    g = np.exp(-0.5 * (tau / sigma_frames) ** 2)
    one = np.ones_like(x)

    def corr(y, k):
        return correlate1d(y, k, mode="constant", cval=0.0)

    m0, m1, m2 = corr(one, g), corr(one, g * tau), corr(one, g * tau**2)
    y0, y1 = corr(x, g), corr(x, g * tau)
    return (m2 * y0 - m1 * y1) / (m0 * m2 - m1**2)


def beat_rate_blocks(phase_rad: np.ndarray, *, fps: float, block_frames: int,
                     trim_frames: int = 0, level: float = 0.95
                     ) -> tuple[float, tuple[float, float], np.ndarray]:
    """Mean phase rate and its interval from the rates of equal blocks.

    Parameters
    ----------
    phase_rad : ndarray, shape (T,)
        Unwrapped phase, rad.
    fps : float
        Frame rate, Hz.
    block_frames : int
        Shortest block, frames; the interior is cut into B = ⌊interior / block_frames⌋
        equal blocks (B ≥ 2 required).
    trim_frames : int
        Frames left out at each end.
    level : float
        Confidence level.

    Returns
    -------
    mean_hz : float
        (θ[end] − θ[start]) / (2π duration) over the interior.
    ci_hz : (float, float)
        mean ± t_{B−1} sd(block rates)/√B.
    rates_hz : ndarray, shape (B,)
    """
    th = np.asarray(phase_rad, dtype=float)
    a, b = trim_frames, len(th) - 1 - trim_frames
    n_blocks = (b - a) // max(int(block_frames), 1)
    if n_blocks < 2:
        raise AnalysisError(
            f"the recording ({len(th)} frames) is too short for an interval of the beat rate: "
            f"it needs at least two blocks of {block_frames} frames after trimming "
            f"{trim_frames} frames at each end"
        )
    edges = np.round(np.linspace(a, b, n_blocks + 1)).astype(int)
    rates = np.diff(th[edges]) / np.diff(edges) * fps / (2 * np.pi)
    mean = float((th[b] - th[a]) / (b - a) * fps / (2 * np.pi))
    se = float(np.std(rates, ddof=1) / np.sqrt(n_blocks))
    q = float(stdtrit(n_blocks - 1, 0.5 + level / 2))
    return mean, (mean - q * se, mean + q * se), rates


def beat_phase(
    curvature_per_um: np.ndarray,
    fps: float,
    *,
    smoothing_s: float = 0.1,
    min_hz: float = 2.0,
    max_hz: float = 120.0,
    min_prominence: float = 5.0,
    min_coherence: float = 0.5,
    min_block_beats: float = 4.0,
    peak_hz: float | None = None,
    source: str = "",
) -> BeatPhase:
    """Beat phase θ(t), instantaneous rate f(t) and mean beat rate of a kymograph.

    Parameters
    ----------
    curvature_per_um : ndarray, shape (frames, points), 1/µm
        Curvature kymograph (a 1-D array is one point).
    fps : float
        Frame rate, Hz.
    smoothing_s : float
        Standard deviation of the Gaussian weights of the local linear fit that smooths
        f(t), s.
    min_hz, max_hz : float
        Search band of the spectral peak that centres the filter, Hz.
    min_prominence : float
        Smallest ratio of the band's peak power density to its flanks' for a beat.
    min_coherence : float
        Smallest spatial coherence of the band over the columns for a beat (with ≥ 3
        columns; one column or two cannot show it).
    min_block_beats : float
        Shortest block of the interval, in beats (also ≥ 2 smoothing times).
    peak_hz : float, optional
        The spectral peak that centres the band, Hz, when already known (default: found
        here, :func:`~flagella.analysis.spectral.fundamental_frequency` of every column).
    source : str
        Named in error messages.

    Returns
    -------
    BeatPhase

    Raises
    ------
    InputError
        Not a finite (frames, points) array, or fewer than 8 frames.
    AnalysisError
        No beat: no spectral peak inside the band, the peak does not stand out of its
        flanks, the columns do not share one phase, or the recording holds fewer than two
        blocks for the interval.
    """
    c = np.asarray(curvature_per_um, dtype=float)
    if c.ndim == 1:
        c = c[:, None]
    if c.ndim != 2 or c.shape[0] < 8 or not np.all(np.isfinite(c)):
        raise InputError(
            f"{source}: beat_phase needs a finite curvature kymograph of shape (frames >= 8, "
            f"points), got shape {c.shape}"
            + ("" if np.all(np.isfinite(c)) else " with non-finite values")
        )
    x = c - c.mean(axis=0)
    f_pk = (fundamental_frequency(x, fps=fps, min_hz=min_hz, max_hz=max_hz, source=source)
            if peak_hz is None else float(peak_hz))
    prom = band_prominence(x, fps=fps, f_pk_hz=f_pk)
    if prom < min_prominence:
        raise AnalysisError(
            f"{source}: no beat: the curvature's fundamental band at {f_pk:.2f} Hz stands only "
            f"{prom:.1f}x above its spectral flanks (a beat needs >= {min_prominence:g}); "
            "this looks like noise"
        )
    z = analytic_fundamental(x, fps=fps, f_pk_hz=f_pk)
    ref = int(np.argmax(np.sum(np.abs(z) ** 2, axis=0)))
    lag = np.angle(np.sum(z[:, ref : ref + 1] * np.conj(z), axis=0))
    zsum = z @ np.exp(1j * lag)
    if c.shape[1] >= 3:
        coherence = float(np.sum(np.abs(zsum)) / np.sum(np.abs(z)))
        if coherence < min_coherence:
            raise AnalysisError(
                f"{source}: no beat: the fundamental band ({f_pk:.2f} Hz) is not one wave "
                f"along the flagellum (spatial coherence {coherence:.2f} < {min_coherence:g}); "
                "this looks like tracking noise"
            )
    theta = np.unwrap(np.angle(zsum))
    if c.shape[1] >= 2:
        theta = _blend_edges(theta, np.unwrap(np.angle(_project(x, z, zsum, fps=fps,
                                                                  f_pk=f_pk))),
                             edge_frames=int(round(3 * fps / f_pk)))
    f_inst = np.gradient(theta) * fps / (2 * np.pi)
    f_smooth = _smooth(f_inst, sigma_frames=smoothing_s * fps)
    period = fps / f_pk
    trim = int(round(period))
    block = int(np.ceil(max(min_block_beats * period, 2 * smoothing_s * fps)))
    mean, ci, _ = beat_rate_blocks(theta, fps=fps, block_frames=block, trim_frames=trim)
    edge = int(round(max(3 * period, 2 * smoothing_s * fps)))
    inner = f_smooth[edge:len(f_smooth) - edge]
    if len(inner) < 3:  # a short recording: its middle third
        n = len(f_smooth)
        inner = f_smooth[n // 3: max(n // 3 + 1, 2 * n // 3)]
    return BeatPhase(phase_rad=theta, frequency_hz=f_smooth, beat_frequency_hz=mean,
                     ci95_hz=(float(ci[0]), float(ci[1])),
                     range_hz=(float(np.min(inner)), float(np.max(inner))))
