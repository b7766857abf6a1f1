"""Spectra and sliding spectrograms of the curvature (Fig. 1e; Methods, "Curvature
spectrogram"; Suppl. Fig. 3).

Conventions
-----------
At a fixed arclength s0 the beat ``C = C0 + C1 cos(ks − ω0 t) + C2 cos(ks − 2ω0 t + φ)``
reads ``C(t) = C0 + C1 cos(ω0 t + θ1) + C2 cos(2ω0 t + θ2)`` with θ1 = −k s0 and
θ2 = −k s0 − φ. The combination ``φ_local = 2θ1 − θ2 = φ − k s0`` does not depend on
the time origin; the second-harmonic phase of the paper's convention is therefore
``φ = φ_local + k s0`` (k from the phase of the fundamental along s, see
:func:`wavenumber`). Amplitudes are those of the cosine components: the complex
amplitude at frequency f is ``A(f) = 2 Σ w(t) C(t) e^{−2πi f t} / Σ w(t)`` with a Hann
window w, so that a pure ``C1 cos(2π f t + θ)`` gives ``A = C1 e^{iθ}`` (window-
corrected); the mean is ``A(0) = Σ w C / Σ w``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flagella.errors import AnalysisError, InputError

__all__ = [
    "Spectrogram",
    "band_prominence",
    "power_spectrum",
    "welch_psd",
    "fundamental_frequency",
    "harmonic_amplitudes",
    "spectrogram",
    "wavenumber",
    "window_starts",
    "windows_of",
]


def power_spectrum(
    c: np.ndarray, *, fps: float, detrend: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """One-sided power spectral density of curvature time series (Hann window).

    Parameters
    ----------
    c : ndarray, shape (T,) or (T, K), 1/µm
        Curvature at one or K arclengths.
    fps : float
        Frame rate, Hz.
    detrend : bool
        Remove the mean before the transform.

    Returns
    -------
    freq_hz : ndarray, shape (F,)
    psd : ndarray, shape (F,) or (F, K), (1/µm)²/Hz
    """
    x = np.asarray(c, dtype=float)
    if detrend:
        x = x - x.mean(axis=0)
    n = x.shape[0]
    w = np.hanning(n)
    w = w.reshape((n,) + (1,) * (x.ndim - 1))
    spec = np.fft.rfft(x * w, axis=0)
    psd = (np.abs(spec) ** 2) / (fps * np.sum(w**2))
    psd[1:] *= 2.0
    return np.fft.rfftfreq(n, 1.0 / fps), psd


def welch_psd(x: np.ndarray, *, fps: float, nperseg: int, axis: int = 0,
              ) -> tuple[np.ndarray, np.ndarray]:
    """Welch's averaged periodogram: ``scipy.signal.welch(x, fs=fps, nperseg=nperseg,
    axis=axis)`` with its defaults (periodic Hann window, half-overlapping segments, each
    segment's mean removed, one-sided density, the segments' mean).

    Computed here because importing ``scipy.signal`` imports ``scipy.stats``, ``optimize``
    and ``interpolate`` (0.5–1 CPU-s in every command); ``tests/analysis/test_spectral_welch.py``
    checks it against ``scipy.signal.welch``.

    Parameters
    ----------
    x : ndarray
        Series along ``axis`` (any units u).
    fps : float
        Sampling rate, Hz.
    nperseg : int
        Segment length, samples (2 to the series' length).
    axis : int
        The time axis.

    Returns
    -------
    freq_hz : ndarray, shape (nperseg // 2 + 1,)
    psd : ndarray
        u²/Hz, ``x``'s shape with ``axis`` replaced by the frequencies.
    """
    a = np.moveaxis(np.asarray(x, dtype=float), axis, -1)
    n = a.shape[-1]
    nperseg = int(nperseg)
    if not 2 <= nperseg <= n:
        raise InputError(f"welch_psd: segments of {nperseg} samples for a series of {n}")
    step = nperseg - nperseg // 2
    starts = step * np.arange((n - nperseg) // step + 1)
    seg = a[..., starts[:, None] + np.arange(nperseg)]  # (..., segments, nperseg)
    seg = seg - seg.mean(axis=-1, keepdims=True)
    w = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(nperseg) / nperseg)
    p = np.abs(np.fft.rfft(seg * w, axis=-1)) ** 2 / (fps * np.sum(w * w))
    p[..., 1 : None if nperseg % 2 else -1] *= 2.0
    return np.fft.rfftfreq(nperseg, 1.0 / fps), np.moveaxis(p.mean(axis=-2), -1, axis)


def band_prominence(x: np.ndarray, *, fps: float, f_pk_hz: float) -> float:
    """How far a band stands above the spectrum around it: the largest Welch density
    (segments of four periods) in ``f_pk_hz`` ± 15 % over the median density in the flanks
    [0.4, 0.7] and [1.35, 1.7] × ``f_pk_hz``, the densities summed over the columns.

    A beat gives hundreds; noise or a random walk about 1; a signal with no power 0; too
    short a series to have flanks inf (not refused for want of a spectrum).

    Parameters
    ----------
    x : ndarray, shape (T,) or (T, M)
        Series (e.g. curvature at M arclengths), mean removed or not.
    fps : float
        Frame rate, Hz.
    f_pk_hz : float
        Centre of the band, Hz.
    """
    x = np.asarray(x, dtype=float)
    x = x[:, None] if x.ndim == 1 else x
    nper = int(min(x.shape[0], max(16, round(4 * fps / f_pk_hz))))
    f, p = welch_psd(x, fps=fps, nperseg=nper, axis=0)
    p = p.sum(axis=1)
    peak = (f >= 0.85 * f_pk_hz) & (f <= 1.15 * f_pk_hz)
    flank = (((f >= 0.4 * f_pk_hz) & (f <= 0.7 * f_pk_hz))
             | ((f >= 1.35 * f_pk_hz) & (f <= 1.7 * f_pk_hz)))
    if not peak.any() or not flank.any():
        return np.inf
    bg = float(np.median(p[flank]))
    top = float(p[peak].max())
    if bg <= 0:
        return np.inf if top > 0 else 0.0
    return top / bg


def _refine_peak(freqs: np.ndarray, mag: np.ndarray, i: np.ndarray) -> np.ndarray:
    """Parabolic interpolation of log-magnitude peaks at indices ``i`` (vectorised)."""
    i = np.clip(i, 1, mag.shape[-1] - 2)
    rows = np.arange(mag.shape[0])
    a = np.log(mag[rows, i - 1] + 1e-300)
    b = np.log(mag[rows, i] + 1e-300)
    c = np.log(mag[rows, i + 1] + 1e-300)
    den = a - 2 * b + c
    with np.errstate(invalid="ignore", divide="ignore"):
        delta = np.where(den < 0, 0.5 * (a - c) / den, 0.0)
    delta = np.clip(delta, -0.5, 0.5)
    df = freqs[1] - freqs[0]
    return freqs[i] + delta * df


def fundamental_frequency(
    c: np.ndarray, *, fps: float, min_hz: float = 2.0, max_hz: float = 120.0, source: str = ""
) -> float:
    """The fundamental beat frequency (Hz) from the summed spectrum of curvature series.

    The peak of the mean power spectrum within [min_hz, max_hz] (and below a quarter of
    the frame rate, so that the second harmonic is resolved), refined by parabolic
    interpolation on a 16× zero-padded transform.

    Raises
    ------
    AnalysisError
        When the frame rate cannot resolve the beat (no peak inside the search band, or
        the second harmonic of the peak is beyond the Nyquist frequency).
    """
    x = np.asarray(c, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    x = x - x.mean(axis=0)
    n = x.shape[0]
    nfft = int(2 ** np.ceil(np.log2(16 * n)))
    w = np.hanning(n)[:, None]
    mag = np.abs(np.fft.rfft(x * w, n=nfft, axis=0)).sum(axis=1)
    freqs = np.fft.rfftfreq(nfft, 1.0 / fps)
    hi = min(max_hz, fps / 2)
    band = (freqs >= min_hz) & (freqs <= hi)
    if band.sum() < 3:
        raise AnalysisError(
            f"{source}: frame rate {fps:g} Hz cannot resolve beats between {min_hz:g} and "
            f"{max_hz:g} Hz; record faster or pass the right --fps"
        )
    idx = np.flatnonzero(band)
    i = idx[np.argmax(mag[idx])]
    f0 = float(_refine_peak(freqs, mag[None, :], np.array([i]))[0])
    if 2 * f0 > fps / 2:
        raise AnalysisError(
            f"{source}: the beat at {f0:.1f} Hz has its second harmonic at {2 * f0:.1f} Hz, "
            f"above the Nyquist frequency {fps / 2:.1f} Hz of {fps:g} frames/s; the frame rate "
            "cannot resolve the beat (record at >= 4x the beat frequency or check --fps)"
        )
    if i in (idx[0], idx[-1]):
        raise AnalysisError(
            f"{source}: the spectral peak lies at the edge of the search band "
            f"({freqs[i]:.2f} Hz of [{min_hz:g}, {hi:g}] Hz): no beat found; check --fps "
            "or the search band"
        )
    return f0


def harmonic_amplitudes(x: np.ndarray, f_hz: np.ndarray, *, fps: float) -> np.ndarray:
    """Window-corrected complex amplitudes at given frequencies, per window.

    Parameters
    ----------
    x : ndarray, shape (K, W[, M])
        K windows of W samples (optionally at M arclengths).
    f_hz : ndarray, shape (K,) or (K, H)
        Frequency per window (or H frequencies per window), Hz. Zero gives the mean.
    fps : float
        Frame rate, Hz.

    Returns
    -------
    ndarray, shape (K,) / (K, H) [+ (M,)], complex
        ``A`` such that a window holding ``a cos(2π f t + θ)`` gives ``a e^{iθ}``, with t
        measured from the window centre. At f = 0 it is the weighted mean.
    """
    x = np.asarray(x, dtype=float)
    f = np.asarray(f_hz, dtype=float)
    squeeze = f.ndim == 1
    if squeeze:
        f = f[:, None]
    n_w = x.shape[1]
    w = np.hanning(n_w + 2)[1:-1]  # strictly positive Hann of length W
    t = (np.arange(n_w) - (n_w - 1) / 2) / fps
    arg = -2 * np.pi * f[:, :, None] * t[None, None, :]  # (K, H, W)
    xm = x[:, :, None] if x.ndim == 2 else x
    a = np.matmul(np.cos(arg) * w, xm) + 1j * np.matmul(np.sin(arg) * w, xm)
    if x.ndim == 2:
        a = a[:, :, 0]
    scale = np.where(f == 0, 1.0, 2.0) / w.sum()
    a = a * (scale if x.ndim == 2 else scale[..., None])
    return a[:, 0] if squeeze else a


def windows_of(x: np.ndarray, starts: np.ndarray, window_frames: int) -> np.ndarray:
    """The windows ``x[s : s + W]`` for each start, shape (K, W, ...).

    A strided view (no copy) when the starts are evenly spaced, else a copy.
    """
    x = np.asarray(x)
    st = np.asarray(starts, dtype=int)
    if len(st) > 1 and np.all(np.diff(st) == st[1] - st[0]) and st[1] > st[0]:
        v = np.lib.stride_tricks.sliding_window_view(x, window_frames, axis=0)
        v = v[st[0] : st[-1] + 1 : st[1] - st[0]]  # (K, ..., W)
        return np.moveaxis(v, -1, 1)
    return x[st[:, None] + np.arange(window_frames)[None, :]]


def window_starts(
    n_frames: int, *, window_frames: int, hop_frames: int, source: str = "the recording"
) -> np.ndarray:
    """Start indices of the sliding windows (every ``hop_frames``, fully inside)."""
    if n_frames < window_frames:
        raise InputError(
            f"{source}: the recording has {n_frames} frames, fewer than one spectrogram window of "
            f"{window_frames} frames; record longer or pass a smaller --window-frames"
        )
    return np.arange(0, n_frames - window_frames + 1, hop_frames)


@dataclass(frozen=True)
class Spectrogram:
    """Sliding-window harmonic analysis at one arclength s0.

    Attributes
    ----------
    s0_um : float
        Arclength analysed, µm.
    time_s : ndarray, shape (K,)
        Window centres, s.
    fundamental_hz : ndarray, shape (K,)
        Fundamental frequency per window, Hz.
    c0, c1, c2 : ndarray, shape (K,), 1/µm
        Mean curvature, first- and second-harmonic cosine amplitudes.
    phase_local_rad : ndarray, shape (K,)
        2θ1 − θ2 at s0, rad in (−π, π].
    phase_rad : ndarray, shape (K,)
        φ = φ_local + k s0, wrapped to (−π, π].
    freq_hz : ndarray, shape (F,)
        Frequencies of ``power``.
    power : ndarray, shape (K, F)
        Hann-window power spectrum per window (normalised to its maximum for plots).
    noise_power : ndarray, shape (K,), (1/µm)²
        |A|² at 1.5 f and 2.5 f (mean), between the harmonics: the power white noise adds
        at f and 2f.
    c1_se, c2_se : ndarray, shape (K,), 1/µm
        Standard error of each window's C1, C2 from the noise, √(N̄/2) with N̄ the mean of
        ``noise_power`` over windows (tracking noise is stationary).
    phase_se_rad : ndarray, shape (K,)
        Standard error of each window's φ, √(4 N̄/(2 C1²) + N̄/(2 C2²)) (φ = 2θ1 − θ2 + k s0).
    """

    s0_um: float
    time_s: np.ndarray
    fundamental_hz: np.ndarray
    c0: np.ndarray
    c1: np.ndarray
    c2: np.ndarray
    phase_local_rad: np.ndarray
    phase_rad: np.ndarray
    freq_hz: np.ndarray
    power: np.ndarray
    noise_power: np.ndarray | None = None
    c1_se: np.ndarray | None = None
    c2_se: np.ndarray | None = None
    phase_se_rad: np.ndarray | None = None


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * np.asarray(a)))


def window_fundamentals(
    windows: np.ndarray, *, fps: float, f_guess_hz: float, rel_band: float = 0.35
) -> np.ndarray:
    """Fundamental frequency per window (Hz), searched within ±rel_band of a guess.

    Parameters
    ----------
    windows : ndarray, shape (K, W) or (K, W, M)
        Curvature windows (several arclengths are summed in magnitude).
    """
    x = np.asarray(windows, dtype=float)
    if x.ndim == 2:
        x = x[:, :, None]
    x = x - x.mean(axis=1, keepdims=True)
    n_w = x.shape[1]
    nfft = int(2 ** np.ceil(np.log2(16 * n_w)))
    w = np.hanning(n_w)[None, :, None]
    mag = np.abs(np.fft.rfft(x * w, n=nfft, axis=1)).sum(axis=2)
    freqs = np.fft.rfftfreq(nfft, 1.0 / fps)
    band = np.flatnonzero(
        (freqs >= f_guess_hz * (1 - rel_band)) & (freqs <= f_guess_hz * (1 + rel_band))
    )
    i = band[np.argmax(mag[:, band], axis=1)]
    f = _refine_peak(freqs, mag, i)
    # one Newton-free polish: maximise |A(f)| by a 3-point parabola at ±df/4
    df = (freqs[1] - freqs[0]) / 4
    trial = np.stack([f - df, f, f + df], axis=1)
    amp = np.abs(harmonic_amplitudes(x, trial, fps=fps)).sum(axis=2)  # (K, 3)
    a, b, c = (np.log(amp[:, j] + 1e-300) for j in range(3))
    den = a - 2 * b + c
    with np.errstate(invalid="ignore", divide="ignore"):
        delta = np.where(den < 0, 0.5 * (a - c) / den, 0.0)
    return f + np.clip(delta, -1, 1) * df


def wavenumber(
    kymograph: np.ndarray, s_um: np.ndarray, *, fps: float, f_hz: np.ndarray,
    starts: np.ndarray, window_frames: int,
) -> tuple[float, np.ndarray]:
    """Wavenumber k (rad/µm) from the phase of the fundamental along the flagellum.

    Per window, θ1(s) = arg A(f0; s) is unwrapped along s and fitted by a straight line
    weighted by |A|; θ1 = −k s + const for a wave travelling head → tip (k > 0).

    Returns
    -------
    k : float
        Median over windows, rad/µm.
    k_per_window : ndarray, shape (K,)
    """
    c = np.asarray(kymograph, dtype=float)
    win = windows_of(c, starts, window_frames)  # (K, W, M)
    a1 = harmonic_amplitudes(win, f_hz, fps=fps)  # (K, M)
    theta = np.unwrap(np.angle(a1), axis=1)
    wgt = np.abs(a1)
    s = np.asarray(s_um, dtype=float)[None, :]
    sw = wgt.sum(axis=1, keepdims=True)
    sm = (wgt * s).sum(axis=1, keepdims=True) / sw
    tm = (wgt * theta).sum(axis=1, keepdims=True) / sw
    slope = ((wgt * (s - sm) * (theta - tm)).sum(axis=1)
             / (wgt * (s - sm) ** 2).sum(axis=1))
    k_win = -slope
    return float(np.median(k_win)), k_win


def spectrogram(
    kymograph: np.ndarray,
    s_um: np.ndarray,
    s0_um: float,
    *,
    fps: float,
    f0_hz: float,
    k_per_um: float,
    window_frames: int = 250,
    hop_frames: int = 30,
    mean_kymograph: np.ndarray | None = None,
    c0_band_um: float = 0.0,
    f_win_hz: np.ndarray | None = None,
) -> Spectrogram:
    """Sliding-window harmonic analysis of C(t, s0) (Methods, "Curvature spectrogram").

    Parameters
    ----------
    kymograph : ndarray, shape (T, M), 1/µm
    s_um : ndarray, shape (M,), µm
    s0_um : float
        Arclength analysed (nearest column), µm.
    fps : float
        Frame rate, Hz.
    f0_hz : float
        Global fundamental, Hz (each window searches ±35 % around it).
    k_per_um : float
        Wavenumber, rad/µm, for φ = φ_local + k s0.
    window_frames, hop_frames : int
        W = 250 and a step of 30 frames (paper).
    mean_kymograph : ndarray, shape (T, M), optional
        Kymograph from which the window means C0 are taken (default ``kymograph``). The
        pipeline passes the raw curvature here and a mode-filtered one as ``kymograph``.
    c0_band_um : float
        C0 is the window mean of ``mean_kymograph`` averaged over arclengths within
        ±c0_band_um/2 of s0 (0: the column at s0 only), which lowers its noise.
    f_win_hz : ndarray, shape (K,), optional
        Fundamental of each window, Hz (default: searched at s0 around ``f0_hz``).
    """
    c = np.asarray(kymograph, dtype=float)
    j = int(np.argmin(np.abs(np.asarray(s_um) - s0_um)))
    s0 = float(s_um[j])
    starts = window_starts(c.shape[0], window_frames=window_frames, hop_frames=hop_frames)
    idx = starts[:, None] + np.arange(window_frames)[None, :]
    x = c[idx, j]  # (K, W)
    if f_win_hz is None:
        f = window_fundamentals(x, fps=fps, f_guess_hz=f0_hz)
    else:
        f = np.asarray(f_win_hz, dtype=float)
    amps = harmonic_amplitudes(
        x, np.stack([np.zeros_like(f), f, 2 * f, 1.5 * f, 2.5 * f], axis=1), fps=fps)
    a0, a1, a2 = amps[:, 0], amps[:, 1], amps[:, 2]
    noise = 0.5 * (np.abs(amps[:, 3]) ** 2 + np.abs(amps[:, 4]) ** 2)
    nbar = float(np.mean(noise))
    se = np.full(len(f), np.sqrt(nbar / 2))
    with np.errstate(divide="ignore"):
        phase_se = np.sqrt(4 * (nbar / 2) / np.abs(a1) ** 2 + (nbar / 2) / np.abs(a2) ** 2)
    if mean_kymograph is not None:
        band = np.abs(np.asarray(s_um) - s0) <= c0_band_um / 2 + 1e-9
        xm = np.asarray(mean_kymograph, dtype=float)[:, band].mean(axis=1)[idx]
        a0 = harmonic_amplitudes(xm, np.zeros(len(f)), fps=fps)
    local = _wrap(2 * np.angle(a1) - np.angle(a2))
    wpow = np.hanning(window_frames)
    spec = np.abs(np.fft.rfft((x - x.mean(axis=1, keepdims=True)) * wpow, axis=1)) ** 2
    return Spectrogram(
        s0_um=s0,
        time_s=(starts + (window_frames - 1) / 2) / fps,
        fundamental_hz=f,
        c0=a0.real,
        c1=np.abs(a1),
        c2=np.abs(a2),
        phase_local_rad=local,
        phase_rad=_wrap(local + k_per_um * s0),
        freq_hz=np.fft.rfftfreq(window_frames, 1.0 / fps),
        power=spec / spec.max(),
        noise_power=noise,
        c1_se=se,
        c2_se=se.copy(),
        phase_se_rad=phase_se,
    )
