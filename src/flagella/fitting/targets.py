"""What the fit aims at, measured the same way on a recording and on a simulation.

This module is the fit's only door to the waveform estimators: the principal modes, the
harmonic profiles C1(s), C2(s), φ(s) along the flagellum and their scatter over time all
come from :func:`waveform_targets`, which is applied identically to the recording's
kymograph and to every simulated one (so a bias the estimator shares between the two
cancels in the comparison).

The harmonics are the analysis' unbiased estimator (:func:`flagella.analysis.harmonics.
harmonics_along_s`, docs/analysis.md, issue 8): the raw curvature smoothed along s, the
complex amplitudes A1, A2 of every window at its own fundamental and at twice it, and the
noise power that tracking noise adds there (measured on the rough part along s). A
profile's amplitude is the noise-corrected RMS over windows, C = √max(⟨|A|²⟩ − ⟨N⟩, 0)
(unbiased in power; the per-window median |A| used before is biased up by noise and cannot
reach 0), and its phase the |A2|-weighted circular mean of 2θ1 − θ2, the local phase of the
second harmonic relative to the first, which needs no wavenumber: φ(s) of the analysis is
this plus k1 s. The same functions, with the same smoothing, run on the recording and on
every simulated kymograph (``test_targets_equal_the_analysis_profile`` checks that the
recording's profile is the analysis' own).

Units: s µm (from the first tracked point), curvature 1/µm, φ rad, frequencies Hz.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flagella.analysis.harmonics import (
    noise_gain,
    smoothing_matrix,
    window_harmonics,
)
from flagella.analysis.spectral import (
    fundamental_frequency,
    window_fundamentals,
    window_starts,
    windows_of,
)
from flagella.errors import AnalysisError

__all__ = ["WaveformTargets", "waveform_targets", "window_amplitudes", "profile_of",
           "align_modes", "mode_distance_n", "bootstrap_deviations", "windows_at"]



@dataclass(frozen=True)
class WaveformTargets:
    """Waveform quantities of one kymograph.

    Attributes
    ----------
    s_um : ndarray, shape (M,), µm
        Kymograph arclengths (from the first tracked point).
    modes : ndarray, shape (M, n_modes)
        Principal modes (unit norm, sign: largest entry positive).
    variance_fraction : ndarray, shape (n_modes,)
    s_profile_um : ndarray, shape (P,), µm
        Arclengths of the harmonic profiles.
    c1_per_um, c2_per_um : ndarray, shape (P,), 1/µm
        Noise-corrected RMS amplitudes over the windows, √max(⟨|A|²⟩ − ⟨N⟩, 0).
    local_phase_rad : ndarray, shape (P,)
        |A2|-weighted circular mean of 2θ1 − θ2 (the second harmonic's phase relative to
        the first, independent of any wavenumber), rad.
    beat_hz : float
        Fundamental (the spectral peak unless given), Hz.
    wavenumber_per_um : float
        The first harmonic's k (phase slope of its cross-spectrum along s), rad/µm.
    wavenumber2_per_um : float
        The second harmonic's own k2, rad/µm.
    c0_per_um : float
        Mean curvature of the kymograph, 1/µm.
    windows : dict
        Per-window values: ``time_s`` (K,), ``fundamental_hz`` (K,), ``p1``, ``p2``
        (K, P) noise-corrected powers |A|² − N, ``z`` (K, P) complex |A2| e^{i(2θ1 − θ2)},
        ``z2`` (K, P) complex A2 (A1*/|A1|)² (the second harmonic in the frame of the
        first: unbiased per window, noise adds zero mean), ``c1`` (K, P) |A1|, ``c0``
        (K, P) Hann-weighted window means (the slow part), 1/µm, and
        ``frame_time_s`` (T,), ``curvature`` (T, M).
    """

    s_um: np.ndarray
    modes: np.ndarray
    variance_fraction: np.ndarray
    s_profile_um: np.ndarray
    c1_per_um: np.ndarray
    c2_per_um: np.ndarray
    local_phase_rad: np.ndarray
    beat_hz: float
    wavenumber_per_um: float
    wavenumber2_per_um: float
    c0_per_um: float
    windows: dict = field(repr=False, default_factory=dict)

    @property
    def c0_profile_per_um(self) -> np.ndarray:
        """Mean curvature (the slow part) at the profile points, 1/µm, shape (P,)."""
        return np.mean(self.windows["c0"], axis=0)

    @property
    def phi_rad(self) -> np.ndarray:
        """φ(s) of the analysis' convention, local phase + k1 s wrapped, rad, shape (P,)."""
        return np.angle(np.exp(1j * (self.local_phase_rad
                                     + self.wavenumber_per_um * self.s_profile_um)))

    def phase_line(self) -> tuple[float, float]:
        """(φ0, k2) of C2 cos(k2 s − 2ω t + φ0) with C1 cos(k s − ω t), s from the first
        tracked point: a C2²-weighted line through the unwrapped local phase, whose slope
        is k2 − 2k (rad, rad/µm)."""
        s = self.s_profile_um
        ph = np.unwrap(self.local_phase_rad)
        w = np.maximum(self.c2_per_um, 1e-12) ** 2
        if len(s) < 2:
            return float(ph[0]), 2 * self.wavenumber_per_um
        slope, icpt = np.polyfit(s, ph, 1, w=np.sqrt(w))
        return float(np.angle(np.exp(1j * icpt))), float(2 * self.wavenumber_per_um + slope)

    @property
    def c2_over_c1(self) -> np.ndarray:
        """C2/C1 along the profile, shape (P,)."""
        return self.c2_per_um / self.c1_per_um

    @property
    def wavelength_um(self) -> float:
        """2π/k, µm."""
        return float(2 * np.pi / abs(self.wavenumber_per_um))

    @property
    def phi_slope_per_um(self) -> float:
        """dφ/ds of the profile (C2-weighted least squares), rad/µm.

        With a second harmonic of its own wavenumber, C2 cos(k2 s − 2ω0 t + φ), the φ
        measured under the assumption k2 = k is φ + (k2 − k) s: a slope says the waveform
        has k2 = k + dφ/ds.
        """
        s = self.s_profile_um
        ph = np.unwrap(self.phi_rad)
        w = self.c2_per_um
        if len(s) < 2:
            return 0.0
        sm = np.sum(w * s) / np.sum(w)
        pm = np.sum(w * ph) / np.sum(w)
        return float(np.sum(w * (s - sm) * (ph - pm)) / np.sum(w * (s - sm) ** 2))

    def summary(self) -> dict:
        """JSON-ready profile (lists)."""
        return {"s_um": self.s_profile_um.tolist(), "c1_per_um": self.c1_per_um.tolist(),
                "c2_per_um": self.c2_per_um.tolist(), "c2_over_c1": self.c2_over_c1.tolist(),
                "phi_rad": self.phi_rad.tolist(),
                "local_phase_rad": self.local_phase_rad.tolist(),
                "phi_slope_per_um": self.phi_slope_per_um,
                "wavenumber2_per_um": self.wavenumber2_per_um,
                "estimator": "noise-corrected RMS amplitudes (analysis.harmonics)"}


def _modes(c: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    cov = c.T @ c / len(c)
    ev, vec = np.linalg.eigh(cov)
    ev, vec = np.clip(ev[::-1], 0, None), vec[:, ::-1]
    flip = np.sign(vec[np.argmax(np.abs(vec), axis=0), np.arange(vec.shape[1])])
    vec = vec * np.where(flip == 0, 1.0, flip)
    return vec, ev, cov


def _phase_slope(x: np.ndarray, s: np.ndarray) -> float:
    """Slope of the unwrapped phase of Σ_windows cross-spectra along s, |x|-weighted, rad/µm."""
    ph = np.unwrap(np.angle(x))
    w = np.abs(x)
    if len(s) < 2 or not np.any(w > 0):
        return 0.0
    return float(-np.polyfit(s, ph, 1, w=np.sqrt(w))[0])


def window_amplitudes(c: np.ndarray, s: np.ndarray, *, fps: float, window_frames: int,
                      hop_frames: int, f0_hz: float | None, source: str,
                      starts: np.ndarray | None = None):
    """The analysis' per-window harmonics (:func:`~flagella.analysis.harmonics.
    harmonics_along_s`, steps 1–2): smoothing along s, window fundamentals, A1, A2 and the
    noise powers, on windows every ``hop_frames`` (or starting at ``starts``). Returns
    (WindowHarmonics, f0_hz)."""
    ds = float(np.median(np.diff(s)))
    sm = smoothing_matrix(c.shape[1], ds_um=ds)
    cs = c if sm is None else c @ sm.T
    if starts is None:
        starts = window_starts(c.shape[0], window_frames=window_frames,
                               hop_frames=hop_frames, source=source)
    f0 = f0_hz or fundamental_frequency(cs, fps=fps, source=source)
    cols = np.unique(np.linspace(0, c.shape[1] - 1, min(8, c.shape[1])).round().astype(int))
    f_win = window_fundamentals(windows_of(cs[:, cols], starts, window_frames), fps=fps,
                                f_guess_hz=f0)
    if sm is None:
        wh = window_harmonics(cs, fps=fps, f_win_hz=f_win, starts=starts,
                              window_frames=window_frames)
    else:
        eye = np.eye(c.shape[1])
        wh = window_harmonics(cs, fps=fps, f_win_hz=f_win, starts=starts,
                              window_frames=window_frames, noise_probe=c - cs,
                              noise_gain=noise_gain(sm, eye - sm))
    return wh, float(f0)


def _window_dict(wh, cols) -> dict:
    """Per window at the profile's columns: noise-corrected powers p1, p2, the phase
    combination z, the second harmonic in the frame of the first z2, |A1| and C0."""
    a1, a2 = wh.a1[:, cols], wh.a2[:, cols]
    u1 = np.conj(a1) / np.maximum(np.abs(a1), 1e-300)
    return {"time_s": wh.time_s, "fundamental_hz": wh.fundamental_hz,
            "p1": np.abs(a1) ** 2 - wh.noise_power1[:, cols],
            "p2": np.abs(a2) ** 2 - wh.noise_power[:, cols],
            "z": np.abs(a2) * np.exp(1j * np.angle(a1**2 * np.conj(a2))),
            "z2": a2 * u1**2, "c1": np.abs(a1), "c0": wh.a0[:, cols]}


def windows_at(curvature_per_um: np.ndarray, s_um: np.ndarray, s_profile_um: np.ndarray, *,
               fps: float, starts: np.ndarray, window_frames: int, f0_hz: float) -> dict:
    """The per-window targets of :func:`waveform_targets` (``windows``) on windows of
    ``window_frames`` frames starting at ``starts`` (e.g. the analysis' steering windows),
    at the profile's arclengths ``s_profile_um``."""
    c = np.asarray(curvature_per_um, dtype=float)
    s = np.asarray(s_um, dtype=float)
    wh, _ = window_amplitudes(c, s, fps=fps, window_frames=int(window_frames), hop_frames=1,
                              f0_hz=f0_hz, source="<windows>",
                              starts=np.asarray(starts, dtype=int))
    cols = [int(np.argmin(np.abs(s - x))) for x in np.asarray(s_profile_um, dtype=float)]
    return _window_dict(wh, cols)


def profile_of(windows: dict, idx=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """C1, C2 (noise-corrected RMS, 1/µm) and local phase (rad) of the windows ``idx``."""
    sel = slice(None) if idx is None else idx
    c1 = np.sqrt(np.maximum(np.mean(windows["p1"][sel], axis=0), 0.0))
    c2 = np.sqrt(np.maximum(np.mean(windows["p2"][sel], axis=0), 0.0))
    return c1, c2, np.angle(np.mean(windows["z"][sel], axis=0))


def waveform_targets(
    curvature_per_um: np.ndarray,
    s_um: np.ndarray,
    *,
    fps: float,
    s_profile_um: np.ndarray | None = None,
    n_modes: int = 3,
    window_frames: int = 250,
    hop_frames: int = 30,
    f0_hz: float | None = None,
    source: str = "<kymograph>",
) -> WaveformTargets:
    """Modes and harmonic profiles of a curvature kymograph.

    Parameters
    ----------
    curvature_per_um : ndarray, shape (T, M), 1/µm, no NaN
    s_um : ndarray, shape (M,), µm
    fps : float, Hz
    s_profile_um : ndarray, shape (P,), µm, optional
        Where to measure C1, C2, φ (default: 6 points from 30 % to 90 % of the range).
    n_modes : int
        Principal modes kept (2 or 3).
    window_frames, hop_frames : int
        Spectrogram windows (shortened to fit a short kymograph).
    f0_hz : float, optional
        Fundamental (default: measured).
    """
    c = np.asarray(curvature_per_um, dtype=float)
    s = np.asarray(s_um, dtype=float)
    if c.ndim != 2 or c.shape[1] != len(s) or c.shape[1] < 4:
        raise AnalysisError(f"{source}: a kymograph (T, M >= 4) is needed, got {c.shape}")
    n_t = c.shape[0]
    if n_t < window_frames:
        window_frames = max(16, n_t // 2)
        hop_frames = max(1, min(hop_frames, n_t // 20))
    vec, ev, _ = _modes(c, n_modes)
    wh, f0 = window_amplitudes(c, s, fps=fps, window_frames=window_frames,
                               hop_frames=hop_frames, f0_hz=f0_hz, source=source)
    if s_profile_um is None:
        s_profile_um = np.linspace(s[0] + 0.3 * (s[-1] - s[0]), s[0] + 0.9 * (s[-1] - s[0]), 6)
    cols = [int(np.argmin(np.abs(s - x))) for x in np.asarray(s_profile_um, dtype=float)]
    jref = c.shape[1] // 2
    k = _phase_slope((wh.a1 * np.conj(wh.a1[:, jref:jref + 1])).sum(axis=0), s)
    k2 = _phase_slope((wh.a2 * np.conj(wh.a2[:, jref:jref + 1])).sum(axis=0), s)
    windows = {**_window_dict(wh, cols), "frame_time_s": np.arange(n_t) / fps,
               "curvature": c}
    c1, c2, ph = profile_of(windows)
    tot = ev.sum() if ev.sum() > 0 else 1.0
    return WaveformTargets(
        s_um=s, modes=vec[:, :n_modes], variance_fraction=ev[:n_modes] / tot,
        s_profile_um=s[cols], c1_per_um=c1, c2_per_um=c2, local_phase_rad=ph,
        beat_hz=f0, wavenumber_per_um=k, wavenumber2_per_um=k2, c0_per_um=float(c.mean()),
        windows=windows,
    )


def align_modes(ref: np.ndarray, s_ref: np.ndarray, other: np.ndarray,
                s_other: np.ndarray) -> np.ndarray:
    """``other`` modes interpolated onto ``s_ref`` and aligned to ``ref``.

    Modes 1 and 2 by the best rotation/mirror within their plane (the paper aligns the
    modes of different cells so), higher modes by sign. Each column renormalised.

    Returns
    -------
    ndarray, shape ref.shape
    """
    n = ref.shape[1]
    b = np.stack([np.interp(s_ref, s_other, other[:, j]) for j in range(n)], axis=1)
    b /= np.linalg.norm(b, axis=0, keepdims=True)
    a2 = ref[:, :2]
    u, _, vt = np.linalg.svd(b[:, :2].T @ a2)
    b[:, :2] = b[:, :2] @ (u @ vt)
    for j in range(2, n):
        if b[:, j] @ ref[:, j] < 0:
            b[:, j] = -b[:, j]
    return b


def mode_distance_n(ref: np.ndarray, aligned: np.ndarray, n: int = 2) -> float:
    """Relative r.m.s. distance of the first ``n`` aligned modes (0 = identical)."""
    a = ref[:, :n]
    return float(np.linalg.norm(aligned[:, :n] - a) / np.linalg.norm(a))


def bootstrap_deviations(
    t: WaveformTargets,
    *,
    rotation_hz_t: np.ndarray | None = None,
    junction_rad_t: np.ndarray | None = None,
    block_s: float = 1.0,
    n_boot: int = 200,
    seed: int = 0,
) -> dict:
    """Scatter of the targets over time: a block bootstrap over the recording.

    The recording is cut into blocks of ``block_s`` seconds (longer than the 1-s rotation
    smoothing; spectrogram windows are assigned to the block of their centre); blocks are
    drawn with replacement, and for each draw the modes (from the summed block
    covariances), the profiles (C1, C2/C1, local phase, as :func:`profile_of`) and the mean
    rotation are recomputed.

    Returns
    -------
    dict of ndarray, shape (n_boot, dim)
        Deviations of each draw from the full-record value, in the representation of the
        fit's residuals: ``modes`` (aligned modes − modes, flattened), ``c1`` (C1/C1 − 1),
        ``r21`` (C2/C1 difference), ``phi`` (wrapped local-phase difference, rad), ``c0``
        (window-mean curvature difference, 1/µm), ``rotation`` (Hz,
        only with ``rotation_hz_t``), ``junction`` (rad, only with ``junction_rad_t``, one
        value per frame); and ``info`` (blocks, draws).
    """
    w = t.windows
    c = w["curvature"]
    ft = w["frame_time_s"]
    dur = ft[-1] + (ft[1] - ft[0] if len(ft) > 1 else 0)
    n_b = max(2, int(dur // block_s))
    edges = np.linspace(0, dur, n_b + 1)
    fb = np.clip(np.searchsorted(edges, ft, side="right") - 1, 0, n_b - 1)
    wb = np.clip(np.searchsorted(edges, w["time_s"], side="right") - 1, 0, n_b - 1)
    covs = np.stack([c[fb == b].T @ c[fb == b] for b in range(n_b)])
    nfr = np.array([(fb == b).sum() for b in range(n_b)])
    rot = _block_means(rotation_hz_t, fb, n_b)
    jun = _block_means(junction_rad_t, fb, n_b)
    rng = np.random.default_rng(seed)
    out: dict = {"modes": [], "c1": [], "r21": [], "phi": [], "c0": [], "rotation": [],
                 "junction": []}
    c0_full = t.c0_profile_per_um
    n_m = t.modes.shape[1]
    for _ in range(n_boot):
        draw = rng.integers(0, n_b, n_b)
        wi = np.concatenate([np.flatnonzero(wb == b) for b in draw])
        if len(wi) == 0:
            continue
        c1, c2, ph = profile_of(w, wi)
        out["c1"].append(c1 / t.c1_per_um - 1)
        out["r21"].append(c2 / c1 - t.c2_over_c1)
        out["phi"].append(np.angle(np.exp(1j * (ph - t.local_phase_rad))))
        out["c0"].append(np.mean(w["c0"][wi], axis=0) - c0_full)
        cov = covs[draw].sum(axis=0) / max(nfr[draw].sum(), 1)
        _, vec = np.linalg.eigh(cov)
        al = align_modes(t.modes, t.s_um, vec[:, ::-1][:, :n_m], t.s_um)
        out["modes"].append((al - t.modes).ravel())
        if rot is not None:
            out["rotation"].append([np.nanmean(rot[draw]) - np.nanmean(rot)])
        if jun is not None:
            out["junction"].append([np.nanmean(jun[draw]) - np.nanmean(jun)])
    res = {k: np.array(v) for k, v in out.items() if len(v)}
    res["info"] = {"method": "block bootstrap over time", "block_s": float(block_s),
                   "n_blocks": int(n_b), "n_boot": int(len(out["c1"]))}
    return res


def _block_means(series: np.ndarray | None, block_of_frame: np.ndarray,
                 n_blocks: int) -> np.ndarray | None:
    """Mean of a per-frame series over each block (NaN for an empty block)."""
    if series is None:
        return None
    x = np.asarray(series, dtype=float)[: len(block_of_frame)]
    fb = block_of_frame[: len(x)]
    return np.array([np.mean(x[fb == b]) if (fb == b).any() else np.nan
                     for b in range(n_blocks)])
