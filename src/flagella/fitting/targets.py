"""What the fit aims at, measured the same way on a recording and on a simulation.

This module is the fit's only door to the waveform estimators: the principal modes, the
harmonic profiles C1(s), C2(s), φ(s) along the flagellum and their scatter over time all
come from :func:`waveform_targets`, which is applied identically to the recording's
kymograph and to every simulated one (so a bias the estimator shares between the two
cancels in the comparison).

The harmonics come from :mod:`flagella.analysis.spectral` (the sliding-window DFT at each
arclength of the profile) applied to the kymograph smoothed along s with
:func:`flagella.analysis.harmonics.smooth_along_s`, the analysis' default estimator
(``harmonics_from="smoothed"``, docs/analysis.md): unlike a truncated mode reconstruction
it keeps a second harmonic whose wavelength differs from the fundamental's.

Units: s µm (from the first tracked point), curvature 1/µm, φ rad, frequencies Hz.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flagella.analysis.harmonics import smooth_along_s
from flagella.analysis.spectral import (
    fundamental_frequency,
    spectrogram,
    wavenumber,
    window_fundamentals,
    window_starts,
)
from flagella.errors import AnalysisError

__all__ = ["WaveformTargets", "waveform_targets", "align_modes", "mode_distance_n",
           "bootstrap_deviations"]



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
    c1_per_um, c2_per_um, phi_rad : ndarray, shape (P,)
        Median C1, median C2 and the C2-weighted circular mean φ over the windows.
    beat_hz : float
    wavenumber_per_um : float
    c0_per_um : float
        Mean curvature of the kymograph, 1/µm.
    windows : dict
        Per-window values for the bootstrap: ``time_s`` (K,), ``c1``, ``c2``, ``phi``
        (K, P), and ``frames`` (T,) frame times, s.
    """

    s_um: np.ndarray
    modes: np.ndarray
    variance_fraction: np.ndarray
    s_profile_um: np.ndarray
    c1_per_um: np.ndarray
    c2_per_um: np.ndarray
    phi_rad: np.ndarray
    beat_hz: float
    wavenumber_per_um: float
    c0_per_um: float
    windows: dict = field(repr=False, default_factory=dict)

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
                "phi_rad": self.phi_rad.tolist(), "phi_slope_per_um": self.phi_slope_per_um}


def _circmean(a: np.ndarray, w: np.ndarray, axis: int = 0) -> np.ndarray:
    return np.angle(np.sum(w * np.exp(1j * a), axis=axis))


def _modes(c: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    cov = c.T @ c / len(c)
    ev, vec = np.linalg.eigh(cov)
    ev, vec = np.clip(ev[::-1], 0, None), vec[:, ::-1]
    flip = np.sign(vec[np.argmax(np.abs(vec), axis=0), np.arange(vec.shape[1])])
    vec = vec * np.where(flip == 0, 1.0, flip)
    return vec, ev, cov


def _harmonic_windows(c_spec, s_um, s_profile, *, fps, f0, k, window_frames, hop_frames,
                      c_raw):
    """Per-window C1, C2, φ at each profile arclength: arrays (K, P) and window times."""
    c1, c2, ph = [], [], []
    sp = None
    for s0 in s_profile:
        sp = spectrogram(c_spec, s_um, float(s0), fps=fps, f0_hz=f0, k_per_um=k,
                         window_frames=window_frames, hop_frames=hop_frames,
                         mean_kymograph=c_raw, c0_band_um=0.0)
        c1.append(sp.c1)
        c2.append(sp.c2)
        ph.append(sp.phase_rad)
    return (np.stack(c1, axis=1), np.stack(c2, axis=1), np.stack(ph, axis=1), sp.time_s)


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
    # The analysis' default estimator (docs/analysis.md): the raw curvature smoothed along s,
    # which keeps a second harmonic of any wavelength >= 15 µm (a mode reconstruction drops
    # the part of it that does not lie in the leading modes) and removes most tracking noise.
    c_spec = smooth_along_s(c, ds_um=float(np.median(np.diff(s))))
    if s_profile_um is None:
        s_profile_um = np.linspace(s[0] + 0.3 * (s[-1] - s[0]), s[0] + 0.9 * (s[-1] - s[0]), 6)
    sp_s = np.asarray(s_profile_um, dtype=float)
    cols = [int(np.argmin(np.abs(s - x))) for x in sp_s]
    f0 = f0_hz or fundamental_frequency(c_spec[:, cols], fps=fps, source=source)
    starts = window_starts(n_t, window_frames=window_frames, hop_frames=hop_frames,
                           source=source)
    idx = starts[:, None] + np.arange(window_frames)[None, :]
    f_win = window_fundamentals(c_spec[idx, cols[-1]], fps=fps, f_guess_hz=f0)
    k, _ = wavenumber(c_spec, s, fps=fps, f_hz=f_win, starts=starts,
                      window_frames=window_frames)
    c1w, c2w, phw, tw = _harmonic_windows(c_spec, s, sp_s, fps=fps, f0=f0, k=k,
                                          window_frames=window_frames,
                                          hop_frames=hop_frames, c_raw=c)
    tot = ev.sum() if ev.sum() > 0 else 1.0
    return WaveformTargets(
        s_um=s, modes=vec[:, :n_modes], variance_fraction=ev[:n_modes] / tot,
        s_profile_um=s[cols], c1_per_um=np.median(c1w, axis=0),
        c2_per_um=np.median(c2w, axis=0), phi_rad=_circmean(phw, c2w),
        beat_hz=float(f0), wavenumber_per_um=float(k), c0_per_um=float(c.mean()),
        windows={"time_s": tw, "c1": c1w, "c2": c2w, "phi": phw,
                 "frame_time_s": np.arange(n_t) / fps, "curvature": c},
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
    block_s: float = 1.0,
    n_boot: int = 200,
    seed: int = 0,
) -> dict:
    """Scatter of the targets over time: a block bootstrap over the recording.

    The recording is cut into blocks of ``block_s`` seconds (longer than the 1-s rotation
    smoothing; spectrogram windows are assigned to the block of their centre); blocks are
    drawn with replacement, and for each draw the modes (from the summed block
    covariances), the profile medians (C1, C2/C1, φ) and the mean rotation are recomputed.

    Returns
    -------
    dict of ndarray, shape (n_boot, dim)
        Deviations of each draw from the full-record value, in the representation of the
        fit's residuals: ``modes`` (aligned modes − modes, flattened), ``c1`` (C1/C1 − 1),
        ``r21`` (C2/C1 difference), ``phi`` (wrapped φ difference, rad), ``rotation`` (Hz,
        only with ``rotation_hz_t``); and ``info`` (blocks, draws).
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
    rot = (None if rotation_hz_t is None else
           np.array([np.mean(rotation_hz_t[fb == b]) if (fb == b).any() else np.nan
                     for b in range(n_b)]))
    rng = np.random.default_rng(seed)
    out: dict = {"modes": [], "c1": [], "r21": [], "phi": [], "rotation": []}
    n_m = t.modes.shape[1]
    for _ in range(n_boot):
        draw = rng.integers(0, n_b, n_b)
        wi = np.concatenate([np.flatnonzero(wb == b) for b in draw])
        if len(wi) == 0:
            continue
        c1 = np.median(w["c1"][wi], axis=0)
        c2 = np.median(w["c2"][wi], axis=0)
        out["c1"].append(c1 / t.c1_per_um - 1)
        out["r21"].append(c2 / c1 - t.c2_over_c1)
        ph = _circmean(w["phi"][wi], w["c2"][wi])
        out["phi"].append(np.angle(np.exp(1j * (ph - t.phi_rad))))
        cov = covs[draw].sum(axis=0) / max(nfr[draw].sum(), 1)
        _, vec = np.linalg.eigh(cov)
        al = align_modes(t.modes, t.s_um, vec[:, ::-1][:, :n_m], t.s_um)
        out["modes"].append((al - t.modes).ravel())
        if rot is not None:
            out["rotation"].append([np.nanmean(rot[draw]) - np.nanmean(rot)])
    res = {k: np.array(v) for k, v in out.items() if len(v)}
    res["info"] = {"method": "block bootstrap over time", "block_s": float(block_s),
                   "n_blocks": int(n_b), "n_boot": int(len(out["c1"]))}
    return res
