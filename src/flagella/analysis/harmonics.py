"""Local harmonics of the beat without noise bias, with intervals, along the flagellum
(issue 8; Methods, "Curvature spectrogram", measured locally instead of through eq. S9).

The estimator (chosen by measurement, see ``docs/analysis.md``):

1. The raw curvature is smoothed along s by a local polynomial (Savitzky–Golay, degree 6
   over ≈ 12.6 µm). The three-point curvature of tracking noise has almost all its power
   at short wavelengths (its spectrum along s goes as sin⁴(q Δs/2)); the filter keeps
   wavelengths ≥ 15 µm to better than 0.1 % and removes ≈ 97 % of the noise power. The
   paper's significant-mode reconstruction is available as an option
   (``AnalysisParams.harmonics_from = "modes"``), and so is the raw curvature (``"raw"``).
2. Per window (W frames, every hop) the complex amplitudes A1, A2 at the window's
   fundamental f and at 2f are evaluated (Hann-corrected direct DFT). The noise power at
   f and 2f is measured on the rough part of the curvature along s (raw − smoothed),
   which holds tracking noise but no beat, and scaled by the noise gain of the analysed
   curvature relative to that probe (:func:`noise_gain`, from the three-point stencil's
   noise covariance). The power between the harmonics (1.5 f, 2.5 f) is not used by
   default: on real cells it holds the spectral skirts of the beat, which are not noise.
3. A recording's amplitude is the RMS amplitude over windows with the noise power
   removed, ``C = √max(⟨|A|²⟩ − ⟨N⟩, 0)``, which is unbiased in power whatever the noise
   (a median of |A| is biased up by noise and cannot reach 0).
4. Intervals: the standard error of a window mean is √(v·g), v one window's variance
   estimated from windows that share no frame (⌈W/hop⌉ apart) and g the exact variance
   factor of a mean of overlapping Hann windows for white noise (:func:`window_mean_se`,
   :func:`overlap_factor`), with a Student-t quantile on 1/g − 1 degrees of freedom;
   amplitude intervals are those of the power mapped through √max(·, 0), so an interval
   reaches 0 when the second harmonic is not distinguishable from the noise floor.
5. Each harmonic's wavenumber comes from the phase of its cross-spectrum with a reference
   column, Σ_windows A(s) A*(s_ref), unwrapped along s and fitted by a weighted line;
   its interval from a moving-block bootstrap over windows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import stdtrit  # Student's t quantile, as scipy.stats.t.ppf

from flagella.analysis.spectral import (
    fundamental_frequency,
    window_fundamentals,
    window_starts,
    windows_of,
)
from flagella.errors import AnalysisError, ParameterError

__all__ = [
    "HarmonicProfile",
    "WindowHarmonics",
    "smooth_along_s",
    "smoothing_matrix",
    "window_harmonics",
    "noise_gain",
    "window_mean_se",
    "overlap_factor",
    "amplitude_from_power",
    "circular_mean_ci",
    "block_bootstrap_indices",
    "block_bootstrap_sums",
    "bootstrap_interval",
    "harmonics_along_s",
    "profile_from_windows",
]


def smooth_along_s(
    curvature: np.ndarray, *, ds_um: float, width_um: float = 12.6, order: int = 6
) -> np.ndarray:
    """Local-polynomial (Savitzky–Golay) smoothing of a kymograph along s.

    Parameters
    ----------
    curvature : ndarray, shape (T, M), 1/µm
    ds_um : float
        Column spacing, µm.
    width_um : float
        Width of the fitting window, µm (rounded to an odd number of columns). With the
        default degree 6 and 12.6 µm at Δs = 0.9 µm the gain is > 0.999 at wavelengths
        ≥ 15 µm and 0.994 at 10 µm. 0 turns smoothing off.
    order : int
        Degree of the local polynomial.

    Returns
    -------
    ndarray, shape (T, M), 1/µm
        The ends use the polynomial fitted to the first/last window (``mode="interp"``).
        When the flagellum has too few columns for the window, the window shrinks to the
        largest odd count available, and smoothing is skipped below ``order + 2`` columns.
    """
    c = np.asarray(curvature, dtype=float)
    if width_um <= 0:
        return c
    op = smoothing_matrix(c.shape[1], ds_um=ds_um, width_um=width_um, order=order)
    return c if op is None else c @ op.T


def smoothing_matrix(
    n_points: int, *, ds_um: float, width_um: float = 12.6, order: int = 6
) -> np.ndarray | None:
    """The (M, M) linear operator of :func:`smooth_along_s` (None: no smoothing).

    Row j holds the weights of the degree-``order`` least-squares polynomial through the
    window around column j, evaluated at j; the first and last half-windows use the
    first and last full window (as ``scipy.signal.savgol_filter(mode="interp")``).
    """
    n = int(round(width_um / ds_um))
    n += 1 - n % 2
    m = int(n_points)
    if n > m:
        n = m - (1 - m % 2)
    if n < order + 2:
        return None
    x = np.arange(n) - (n - 1) / 2
    vander = np.vander(x, order + 1, increasing=True)  # (n, p+1)
    pinv = np.linalg.pinv(vander)  # (p+1, n): coefficients from values
    rows = vander @ pinv  # (n, n): fitted value at each window position
    h = (n - 1) // 2
    op = np.zeros((m, m))
    for j in range(m):
        a = min(max(j - h, 0), m - n)
        op[j, a : a + n] = rows[j - a]
    return op


@dataclass(frozen=True)
class WindowHarmonics:
    """Complex harmonic amplitudes per window and column.

    Attributes
    ----------
    time_s : ndarray, shape (K,)
        Window centres, s.
    fundamental_hz : ndarray, shape (K,)
    a0 : ndarray, shape (K, M), 1/µm
        Window means (Hann-weighted).
    a1, a2 : ndarray, shape (K, M), complex, 1/µm
        Cosine amplitudes at f and 2f (``a e^{iθ}`` for ``a cos(2π f t + θ)``, t from the
        window centre).
    noise_power, noise_power1 : ndarray, shape (K, M), (1/µm)²
        Estimated power that tracking noise adds to |A2|² and |A1|² (see
        :func:`window_harmonics`).
    lag_windows : int
        ⌈W/hop⌉: windows closer than this share frames.
    dof : float
        Degrees of freedom of a window mean's standard error (1/g − 1).
    overlap_factor : float
        g of :func:`overlap_factor`: variance of the mean over windows / one window's.
    """

    time_s: np.ndarray
    fundamental_hz: np.ndarray
    a0: np.ndarray
    a1: np.ndarray
    a2: np.ndarray
    noise_power: np.ndarray
    noise_power1: np.ndarray
    lag_windows: int
    dof: float
    overlap_factor: float


def noise_gain(analysed: np.ndarray, probe: np.ndarray) -> np.ndarray:
    """Noise power in the analysed curvature per unit noise power in the probe, per column.

    Tracking noise on the midline points (independent, equal variance) enters the
    three-point curvature as a second difference, covariance Σ ∝ D Dᵀ along s. The
    curvature analysed is ``analysed @ c`` (smoothed, raw or mode-projected columns) and
    the noise probe is ``probe @ c``, the rough part that the smoother removes
    (I − S), which holds no beat. The ratio diag(A Σ Aᵀ)/diag(R Σ Rᵀ) turns the probe's
    power at a frequency into the noise power the analysed curvature holds there.

    Parameters
    ----------
    analysed, probe : ndarray, shape (K, M)
        Linear operators along s acting on a kymograph's M columns (K = M), or K rows of
        such operators (the gains of those output columns only).

    Returns
    -------
    ndarray, shape (K,)
    """
    m = analysed.shape[1]
    d = np.zeros((m, m + 2))
    j = np.arange(m)
    d[j, j], d[j, j + 1], d[j, j + 2] = 1.0, -2.0, 1.0
    sig = d @ d.T
    num = np.einsum("ij,jk,ik->i", analysed, sig, analysed)
    den = np.einsum("ij,jk,ik->i", probe, sig, probe)
    return num / np.maximum(den, 1e-300)


def window_harmonics(
    curvature: np.ndarray, *, fps: float, f_win_hz: np.ndarray, starts: np.ndarray,
    window_frames: int, noise_probe: np.ndarray | None = None,
    noise_gain: np.ndarray | None = None,
) -> WindowHarmonics:
    """Amplitudes at 0, f, 2f of every window and column, and the noise power (matmul).

    Parameters
    ----------
    curvature : ndarray, shape (T, M), 1/µm
    fps : float
        Frame rate, Hz.
    f_win_hz : ndarray, shape (K,)
        Fundamental of each window, Hz.
    starts : ndarray of int, shape (K,)
        First frame of each window.
    window_frames : int
        W.
    noise_probe : ndarray, shape (T, M), optional
        The rough part of the raw curvature along s (raw − smoothed), which holds tracking
        noise and no beat; its power at 2f times ``noise_gain`` is the noise power
        (:func:`noise_gain`). Without it the noise power is that of the curvature itself at
        1.5 f and 2.5 f (white noise; this also counts the spectral skirts of a real beat,
        so it over-corrects real cells).
    noise_gain : ndarray, shape (M,), optional
        Needed with ``noise_probe``.
    """
    c = np.asarray(curvature, dtype=float)
    f = np.asarray(f_win_hz, dtype=float)
    m = c.shape[1]
    probe = noise_probe is not None
    if probe:
        c = np.concatenate([c, np.asarray(noise_probe, dtype=float)], axis=1)
        mult = np.array([1.0, 2.0])
    else:
        mult = np.array([1.0, 2.0, 1.5, 2.5])
    x = windows_of(c, starts, window_frames)  # (K, W, M or 2M), a view
    w = np.hanning(window_frames + 2)[1:-1]
    t = (np.arange(window_frames) - (window_frames - 1) / 2) / fps
    arg = -2 * np.pi * (f[:, None, None] * mult[None, :, None]) * t[None, None, :]
    scale = 2.0 / w.sum()
    re = np.matmul(np.cos(arg) * w, x) * scale
    im = np.matmul(np.sin(arg) * w, x) * scale
    a = re + 1j * im  # (K, H, M or 2M)
    a0 = np.einsum("w,kwm->km", w / w.sum(), x[:, :, :m])
    if probe:
        gain = np.asarray(noise_gain, dtype=float)[None, :]
        noise1 = np.abs(a[:, 0, m:]) ** 2 * gain
        noise = np.abs(a[:, 1, m:]) ** 2 * gain
    else:
        noise = 0.5 * (np.abs(a[:, 2]) ** 2 + np.abs(a[:, 3]) ** 2)
        noise1 = noise
    hop = int(starts[1] - starts[0]) if len(starts) > 1 else window_frames
    lag = max(1, math.ceil(window_frames / hop))
    g = overlap_factor(len(starts), window_frames=window_frames, hop_frames=hop)
    dof = max(1.0 / g - 1.0, 1.0)
    return WindowHarmonics(
        time_s=(starts + (window_frames - 1) / 2) / fps, fundamental_hz=f, a0=a0,
        a1=a[:, 0, :m], a2=a[:, 1, :m], noise_power=noise, noise_power1=noise1,
        lag_windows=lag, dof=dof, overlap_factor=g,
    )


def overlap_factor(n_windows: int, *, window_frames: int, hop_frames: int) -> float:
    """Variance of a mean over K overlapping Hann windows relative to one window's, g.

    For a quantity linear in white noise (a window's complex amplitude, its mean, and,
    to first order, a harmonic's power and phase), windows d frames apart correlate by
    ρ(d) = Σ w_t w_{t+d} / Σ w_t²; the mean of K windows a hop apart then has variance
    g·var with g = (1/K) Σ_{|l|<K} (1 − |l|/K) ρ(l·hop). 1/g is the number of
    independent windows the mean is worth.
    """
    w = np.hanning(window_frames + 2)[1:-1]
    k = int(n_windows)
    lags = np.arange(-(k - 1), k)
    d = np.abs(lags) * hop_frames
    rho = np.array([np.dot(w[: window_frames - di], w[di:]) if di < window_frames else 0.0
                    for di in d]) / np.dot(w, w)
    return float(np.sum((1 - np.abs(lags) / k) * rho) / k)


def window_mean_se(x: np.ndarray, *, lag: int, factor: float | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
    """Mean over axis 0 and a standard error that respects the windows' overlap.

    Windows ``lag`` or more apart share no frame, so for stationary noise the subseries
    ``x[o::lag]`` (o = 0 … lag−1) hold independent samples: one window's variance is
    estimated from them (averaged over the offsets o), and multiplied by the overlap
    factor g of :func:`overlap_factor` (the variance of the mean over all windows, relative
    to one window's, exact for white noise). A kernel (HAC) estimate of the overlap
    correlations from the data was too small by 30–40 % on recordings of a few seconds,
    where the sample mean absorbs the long-lag covariances.

    Parameters
    ----------
    x : ndarray, shape (K, ...)
    lag : int
        ⌈W/hop⌉.
    factor : float, optional
        g; default 1/(number of disjoint windows), which is conservative.

    Returns
    -------
    mean, se : ndarray, shape x.shape[1:]
    """
    x = np.asarray(x, dtype=float)
    k = x.shape[0]
    m = x.mean(axis=0)
    lag = max(1, min(int(lag), k // 2 if k >= 4 else 1))
    var = np.zeros(x.shape[1:])
    n_off = 0
    for o in range(lag):
        sub = x[o::lag]
        if len(sub) >= 2:
            var = var + np.var(sub, axis=0, ddof=1)
            n_off += 1
    if n_off == 0:
        return m, np.full(x.shape[1:], np.inf)
    var = var / n_off
    g = 1.0 / max(k / lag, 1.0) if factor is None else float(factor)
    return m, np.sqrt(var * g)


def _tq(dof: float, level: float) -> float:
    return float(stdtrit(dof, 0.5 + level / 2))


def amplitude_from_power(
    power: np.ndarray, noise: np.ndarray, *, lag: int, dof: float, level: float = 0.95,
    factor: float | None = None,
) -> dict:
    """Noise-corrected RMS amplitude over windows and its interval.

    Parameters
    ----------
    power, noise : ndarray, shape (K, ...), (1/µm)²
        |A|² and the noise power of each window.

    Returns
    -------
    dict with ``amplitude``, ``low``, ``high`` (1/µm), ``noise_floor`` (√⟨N⟩, 1/µm) and
    ``excess_power`` (⟨|A|² − N⟩), each of shape ``power.shape[1:]``; ``resolved`` is
    True where the lower end of the power interval is above 0.
    """
    m, se = window_mean_se(np.asarray(power) - np.asarray(noise), lag=lag, factor=factor)
    q = _tq(dof, level)
    lo, hi = m - q * se, m + q * se
    return {
        "amplitude": np.sqrt(np.maximum(m, 0.0)),
        "low": np.sqrt(np.maximum(lo, 0.0)),
        "high": np.sqrt(np.maximum(hi, 0.0)),
        "noise_floor": np.sqrt(np.mean(noise, axis=0)),
        "excess_power": m,
        "resolved": lo > 0,
    }


def circular_mean_ci(
    angle: np.ndarray, weight: np.ndarray, *, lag: int, dof: float, level: float = 0.95,
    factor: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Weighted circular mean over axis 0 and the half-width of its interval, rad.

    The interval is that of the component of ``w e^{iθ}`` perpendicular to the mean
    direction (standard error of :func:`window_mean_se`), divided by the mean resultant length.

    Returns
    -------
    mean, half_width : ndarray, shape angle.shape[1:]
        The half-width is π where the mean direction is undetermined.
    """
    z = np.asarray(weight) * np.exp(1j * np.asarray(angle))
    zm = z.mean(axis=0)
    mean = np.angle(zm)
    perp = (z * np.exp(-1j * mean)).imag
    _, se = window_mean_se(perp, lag=lag, factor=factor)
    with np.errstate(divide="ignore", invalid="ignore"):
        hw = _tq(dof, level) * se / np.abs(zm)
    hw = np.where(np.isfinite(hw) & (hw < np.pi / 2), hw, np.pi)
    return mean, hw


def block_bootstrap_indices(
    n: int, *, block: int, n_boot: int, seed: int = 0
) -> np.ndarray:
    """Moving-block bootstrap resamples of 0..n-1: an (n_boot, n) index array."""
    rng = np.random.default_rng(seed)
    block = max(1, min(block, n))
    n_blocks = -(-n // block)
    first = rng.integers(0, n - block + 1, size=(n_boot, n_blocks))
    idx = (first[:, :, None] + np.arange(block)[None, None, :]).reshape(n_boot, -1)
    return idx[:, :n]


def block_bootstrap_sums(
    x: np.ndarray, *, block: int, n_boot: int, seed: int = 0, circular: bool = False
) -> np.ndarray:
    """Moving-block bootstrap replicates of ``x.sum(axis=0)`` (from cumulative sums).

    Each replicate adds round(K/block) blocks of ``block`` consecutive rows, drawn with
    replacement, and is rescaled to K rows. ``circular``: blocks may wrap from the last
    row to the first (circular block bootstrap), so that every row is drawn equally often
    and the replicates are centred on the sum itself; plain moving blocks under-draw the
    first and last rows, which biases the replicates of a drifting series.

    Returns
    -------
    ndarray, shape (n_boot,) + x.shape[1:]
    """
    x = np.asarray(x)
    k = x.shape[0]
    block = max(1, min(int(block), k))
    n_blocks = max(1, int(round(k / block)))
    xe = np.concatenate([x, x[: block - 1]]) if circular else x
    cs = np.concatenate([np.zeros((1,) + x.shape[1:], dtype=x.dtype), np.cumsum(xe, axis=0)])
    rng = np.random.default_rng(seed)
    first = rng.integers(0, k if circular else k - block + 1, size=(n_boot, n_blocks))
    sums = (cs[first + block] - cs[first]).sum(axis=1)
    return sums * (k / (n_blocks * block))


@dataclass(frozen=True)
class HarmonicProfile:
    """The local harmonics at every arclength, with 95 % intervals.

    Attributes
    ----------
    s_um : ndarray, shape (M,), µm
    c0_per_um, c1_per_um, c2_per_um : ndarray, shape (M,), 1/µm
        Mean curvature and noise-corrected RMS harmonic amplitudes over windows.
    c0_ci95_per_um, c1_ci95_per_um, c2_ci95_per_um : ndarray, shape (M, 2), 1/µm
    noise_floor_per_um : ndarray, shape (M,), 1/µm
        RMS amplitude that the noise alone puts at 2f (√⟨N⟩).
    c2_resolved : ndarray of bool, shape (M,)
        The lower end of C2's interval is above zero.
    phi_rad : ndarray, shape (M,)
        The paper's φ(s) = circular mean of (2θ1 − θ2) + k1 s (k1 of the fundamental),
        wrapped to (−π, π].
    phi_ci95_rad : ndarray, shape (M, 2)
        [low, high] (not wrapped, may pass ±π).
    wavenumber1_per_um, wavenumber2_per_um : float
        Each harmonic's k from its phase slope along s, rad/µm (positive head → tip).
    wavelength1_um, wavelength2_um : float or None
        2π/k; None when k is not positive or not determined.
    wavelength1_ci95_um, wavelength2_ci95_um : tuple of float or None
        Bias-corrected percentile interval (:func:`bootstrap_interval`) of a circular
        moving-block bootstrap over windows; None when the recording is too short for it.
    fundamental_hz : float
        Mean per-window fundamental, Hz.
    fundamental_ci95_hz : tuple of float
    method : str
        How the intervals were computed.
    """

    s_um: np.ndarray
    c0_per_um: np.ndarray
    c1_per_um: np.ndarray
    c2_per_um: np.ndarray
    c0_ci95_per_um: np.ndarray
    c1_ci95_per_um: np.ndarray
    c2_ci95_per_um: np.ndarray
    noise_floor_per_um: np.ndarray
    c2_resolved: np.ndarray
    phi_rad: np.ndarray
    phi_ci95_rad: np.ndarray
    wavenumber1_per_um: float
    wavenumber2_per_um: float
    wavelength1_um: float | None
    wavelength2_um: float | None
    wavelength1_ci95_um: tuple | None
    wavelength2_ci95_um: tuple | None
    fundamental_hz: float
    fundamental_ci95_hz: tuple
    method: str = ("amplitudes: sqrt(<|A|^2> - <noise power>) over windows, noise from the "
                   "rough part of the curvature along s; intervals: Student-t on the "
                   "standard error of the window mean (variance from windows that share no "
                   "frame, times the Hann overlap factor); wavelengths: bias-corrected "
                   "percentile interval of a circular moving-block bootstrap over windows")


def _phase_slope(x: np.ndarray, s: np.ndarray, jref: int) -> np.ndarray:
    """−slope of the unwrapped phase of cross-spectra x (..., M) along s, weighted."""
    ph = np.unwrap(np.angle(x), axis=-1)
    ph = ph - ph[..., jref : jref + 1]
    wgt = np.abs(x)
    sw = wgt.sum(axis=-1, keepdims=True)
    sm = (wgt * s).sum(axis=-1, keepdims=True) / sw
    pm = (wgt * ph).sum(axis=-1, keepdims=True) / sw
    slope = (wgt * (s - sm) * (ph - pm)).sum(axis=-1) / (wgt * (s - sm) ** 2).sum(axis=-1)
    return -slope


def _wavelength(k: float) -> float | None:
    return float(2 * np.pi / k) if np.isfinite(k) and k > 0 else None


def bootstrap_interval(estimate: float, replicates: np.ndarray, *, level: float = 0.95
                       ) -> tuple[float, float] | None:
    """Bias-corrected (BC) percentile interval of a bootstrap (Efron 1987).

    z0 = Φ⁻¹(fraction of replicates below the estimate) measures how far the replicates'
    median lies from the estimate; the interval is the replicates' quantiles at
    Φ(2 z0 ± z_level). For replicates centred on the estimate (z0 = 0) it is the plain
    percentile interval; unlike that one it follows a shifted bootstrap distribution and
    so contains the estimate whenever |z0| ≤ z_level. When it does not (the estimate
    lies outside the central ``level`` of its own replicates: the bootstrap does not
    describe this estimator), None. Invariant under monotone maps (e.g. k → 2π/k).
    """
    from scipy.special import ndtr, ndtri  # the normal cdf and quantile

    r = np.asarray(replicates, dtype=float)
    r = r[np.isfinite(r)]
    est = float(estimate)
    if len(r) < 10 or not np.isfinite(est):
        return None
    frac = (np.sum(r < est) + 0.5 * np.sum(r == est)) / len(r)
    frac = min(max(frac, 0.5 / len(r)), 1 - 0.5 / len(r))
    z0 = float(ndtri(frac))
    zl = float(ndtri(0.5 + level / 2))
    if abs(z0) > zl:
        return None
    q = ndtr(np.array([2 * z0 - zl, 2 * z0 + zl]))
    lo, hi = np.quantile(r, q)
    return (float(min(lo, est)), float(max(hi, est)))  # quantiles are discrete: ≤ 1 step


def _ci_wavelength(kb: np.ndarray, k: float, level: float = 0.95) -> tuple | None:
    kb = kb[np.isfinite(kb)]
    if len(kb) < 10 or np.any(kb <= 0) or not k > 0:
        return None
    return bootstrap_interval(2 * np.pi / k, 2 * np.pi / kb, level=level)


def profile_from_windows(
    wh: WindowHarmonics, s_um: np.ndarray, *, k1_per_um: float | None = None,
    c0_windows: np.ndarray | None = None, n_boot: int = 200, seed: int = 0,
    level: float = 0.95,
) -> HarmonicProfile:
    """:class:`HarmonicProfile` from per-window amplitudes.

    Parameters
    ----------
    wh : WindowHarmonics
    s_um : ndarray, shape (M,), µm
    k1_per_um : float, optional
        Wavenumber used for φ = φ_local + k1 s (default: the fundamental's own, from its
        cross-spectrum phase slope).
    c0_windows : ndarray, shape (K, M), optional
        Window means to use for C0 (default ``wh.a0``).
    n_boot : int
        Bootstrap resamples for the wavelength intervals.
    """
    s = np.asarray(s_um, dtype=float)
    lag, dof, g = wh.lag_windows, wh.dof, wh.overlap_factor
    r1 = amplitude_from_power(np.abs(wh.a1) ** 2, wh.noise_power1, lag=lag, dof=dof,
                              level=level, factor=g)
    r2 = amplitude_from_power(np.abs(wh.a2) ** 2, wh.noise_power, lag=lag, dof=dof,
                              level=level, factor=g)
    c0w = wh.a0 if c0_windows is None else np.asarray(c0_windows, dtype=float)
    m0, se0 = window_mean_se(c0w, lag=lag, factor=g)
    q = _tq(dof, level)
    # wavenumbers from cross-spectra with a reference column near the middle
    m = len(s)
    jref = m // 2
    x1 = wh.a1 * np.conj(wh.a1[:, jref : jref + 1])
    x2 = wh.a2 * np.conj(wh.a2[:, jref : jref + 1])
    k1 = float(_phase_slope(x1.sum(axis=0), s, jref))
    k2 = float(_phase_slope(x2.sum(axis=0), s, jref))
    k1b = _phase_slope(block_bootstrap_sums(x1, block=2 * lag, n_boot=n_boot, seed=seed,
                                            circular=True), s, jref)
    k2b = _phase_slope(block_bootstrap_sums(x2, block=2 * lag, n_boot=n_boot, seed=seed + 1,
                                            circular=True), s, jref)
    kphi = k1 if k1_per_um is None else float(k1_per_um)
    local = np.angle(wh.a1**2 * np.conj(wh.a2))
    phi, hw = circular_mean_ci(local, np.abs(wh.a2), lag=lag, dof=dof, level=level,
                               factor=g)
    phi = np.angle(np.exp(1j * (phi + kphi * s)))
    fm, fse = window_mean_se(wh.fundamental_hz, lag=lag, factor=g)
    return HarmonicProfile(
        s_um=s,
        c0_per_um=m0, c1_per_um=r1["amplitude"], c2_per_um=r2["amplitude"],
        c0_ci95_per_um=np.stack([m0 - q * se0, m0 + q * se0], axis=1),
        c1_ci95_per_um=np.stack([r1["low"], r1["high"]], axis=1),
        c2_ci95_per_um=np.stack([r2["low"], r2["high"]], axis=1),
        noise_floor_per_um=r2["noise_floor"], c2_resolved=r2["resolved"],
        phi_rad=phi, phi_ci95_rad=np.stack([phi - hw, phi + hw], axis=1),
        wavenumber1_per_um=k1, wavenumber2_per_um=k2,
        wavelength1_um=_wavelength(k1), wavelength2_um=_wavelength(k2),
        wavelength1_ci95_um=_ci_wavelength(k1b, k1, level),
        wavelength2_ci95_um=_ci_wavelength(k2b, k2, level),
        fundamental_hz=float(fm),
        fundamental_ci95_hz=(float(fm - q * fse), float(fm + q * fse)),
    )


def harmonics_along_s(
    curvature: np.ndarray,
    *,
    fps: float,
    ds_um: float,
    s_um: np.ndarray | None = None,
    f0_hz: float | None = None,
    k1_per_um: float | None = None,
    window_frames: int = 250,
    hop_frames: int = 30,
    smoothing_um: float = 12.6,
    smoothing_order: int = 6,
    n_boot: int = 200,
    seed: int = 0,
) -> HarmonicProfile:
    """C0(s), C1(s), C2(s), φ(s) and each harmonic's wavelength, with 95 % intervals.

    Parameters
    ----------
    curvature : ndarray, shape (T, M), 1/µm
        Raw curvature kymograph (no NaN), head first.
    fps : float
        Frame rate, Hz.
    ds_um : float
        Column spacing, µm.
    s_um : ndarray, shape (M,), optional
        Arclength of each column, µm (default ``(j + 1) ds``, as a kymograph from
        midlines).
    f0_hz : float, optional
        Fundamental, Hz (default: the peak of the summed spectrum).
    k1_per_um : float, optional
        Wavenumber for φ = φ_local + k s (default: the fundamental's, measured here).
    window_frames, hop_frames : int
        Spectrogram window and step, frames.
    smoothing_um, smoothing_order : float, int
        Local-polynomial smoothing along s (:func:`smooth_along_s`; 0 µm: analyse the raw
        curvature). The noise probe is always the rough part that a 12.6-µm (or
        ``smoothing_um``) smoother removes.
    n_boot : int
        Bootstrap resamples for the wavelength intervals.
    seed : int

    Returns
    -------
    HarmonicProfile

    Raises
    ------
    ParameterError, AnalysisError
    """
    c = np.asarray(curvature, dtype=float)
    if c.ndim != 2 or c.shape[1] < 3:
        raise ParameterError(f"curvature must have shape (frames, >= 3 points), got {c.shape}")
    if not np.isfinite(c).all():
        raise AnalysisError("curvature holds NaN or inf; fill gaps before harmonics_along_s")
    s = (np.arange(1, c.shape[1] + 1) * ds_um) if s_um is None else np.asarray(s_um, float)
    sm = smoothing_matrix(c.shape[1], ds_um=ds_um, width_um=smoothing_um or 12.6,
                          order=smoothing_order)
    cs = c @ sm.T if (sm is not None and smoothing_um > 0) else c
    starts = window_starts(c.shape[0], window_frames=window_frames, hop_frames=hop_frames)
    if f0_hz is None:
        f0_hz = fundamental_frequency(cs, fps=fps)
    cols = np.unique(np.linspace(0, c.shape[1] - 1, min(8, c.shape[1])).round().astype(int))
    f_win = window_fundamentals(windows_of(cs[:, cols], starts, window_frames), fps=fps,
                                f_guess_hz=f0_hz)
    if sm is None:
        wh = window_harmonics(cs, fps=fps, f_win_hz=f_win, starts=starts,
                              window_frames=window_frames)
    else:
        eye = np.eye(c.shape[1])
        gain = noise_gain(sm if smoothing_um > 0 else eye, eye - sm)
        wh = window_harmonics(cs, fps=fps, f_win_hz=f_win, starts=starts,
                              window_frames=window_frames, noise_probe=c - c @ sm.T,
                              noise_gain=gain)
    return profile_from_windows(wh, s, k1_per_um=k1_per_um, n_boot=n_boot, seed=seed)
