"""The limit cycle of the beat in mode space and its phase velocity (Fig. 2d,e)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LimitCycle", "limit_cycle"]


@dataclass(frozen=True)
class LimitCycle:
    """Limit cycle of (χ1, χ2).

    Attributes
    ----------
    hist : ndarray, shape (B, B)
        Joint probability density P(χ1, χ2) (``hist[i, j]`` for χ1 bin i, χ2 bin j).
    chi1_edges, chi2_edges : ndarray, shape (B + 1,), 1/µm
    phase_rad : ndarray, shape (T,)
        α(t) = atan2(χ2/rms(χ2), χ1/rms(χ1)), unwrapped, oriented so that it increases on
        average. (The paper writes arctan(χ2/χ1); normalising by the RMS makes the phase of
        a pure single-frequency beat advance uniformly, so that any modulation of ω(α) is
        the second harmonic's, not the unequal mode variances'.)
    direction : int
        +1 if atan2(χ2, χ1) increased on average as measured, −1 if it was reversed.
    bin_centres_rad : ndarray, shape (P,)
    phase_velocity_hz : ndarray, shape (P,)
        ω(α) = ⟨∂t α | α⟩ / 2π, Hz (Fig. 2e).
    phase_velocity_std_hz : ndarray, shape (P,)
        Standard deviation of ∂t α / 2π within each bin, Hz.
    mean_frequency_hz : float
        Total phase advance / (2π · duration), Hz.
    """

    hist: np.ndarray
    chi1_edges: np.ndarray
    chi2_edges: np.ndarray
    phase_rad: np.ndarray
    direction: int
    bin_centres_rad: np.ndarray
    phase_velocity_hz: np.ndarray
    phase_velocity_std_hz: np.ndarray
    mean_frequency_hz: float


def limit_cycle(
    chi1: np.ndarray,
    chi2: np.ndarray,
    *,
    fps: float,
    phase_bins: int = 36,
    hist_bins: int = 40,
    normalise: bool = True,
) -> LimitCycle:
    """Histogram P(χ1, χ2), phase α and phase velocity ω(α).

    Parameters
    ----------
    chi1, chi2 : ndarray, shape (T,), 1/µm
        Amplitudes of the first two shape modes.
    fps : float
        Frame rate, Hz.
    phase_bins : int
        Number of α bins over [0, 2π) for ω(α).
    hist_bins : int
        Bins per axis of the histogram.
    normalise : bool
        Divide χ1, χ2 by their RMS before taking the phase (default). ``False`` gives the
        paper's α = arctan(χ2/χ1), whose phase velocity then also oscillates twice per
        cycle through the unequal mode variances alone (an ellipse traversed uniformly).
    """
    x = np.asarray(chi1, dtype=float)
    y = np.asarray(chi2, dtype=float)
    lim = np.nanmax(np.abs(np.concatenate([x, y]))) * 1.05 or 1.0
    edges = np.linspace(-lim, lim, hist_bins + 1)
    hist, _, _ = np.histogram2d(x, y, bins=[edges, edges], density=True)
    # normalise each amplitude by its RMS so that a single-frequency beat, whose two
    # principal amplitudes are in quadrature but not equally strong, maps onto a circle
    # (the "isotropic ring" of the text) and α advances uniformly
    rx, ry = (np.sqrt(np.mean(x**2)), np.sqrt(np.mean(y**2))) if normalise else (1.0, 1.0)
    alpha = np.unwrap(np.arctan2(y / (ry or 1.0), x / (rx or 1.0)))
    direction = 1 if alpha[-1] >= alpha[0] else -1
    alpha = alpha * direction
    dadt = np.gradient(alpha) * fps / (2 * np.pi)
    wrapped = np.mod(alpha, 2 * np.pi)
    b = np.minimum((wrapped / (2 * np.pi) * phase_bins).astype(int), phase_bins - 1)
    cnt = np.bincount(b, minlength=phase_bins).astype(float)
    s1 = np.bincount(b, weights=dadt, minlength=phase_bins)
    s2 = np.bincount(b, weights=dadt**2, minlength=phase_bins)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = s1 / cnt
        std = np.sqrt(np.maximum(s2 / cnt - mean**2, 0.0))
    duration = (len(alpha) - 1) / fps
    return LimitCycle(
        hist=hist, chi1_edges=edges, chi2_edges=edges, phase_rad=alpha, direction=direction,
        bin_centres_rad=(np.arange(phase_bins) + 0.5) * 2 * np.pi / phase_bins,
        phase_velocity_hz=mean, phase_velocity_std_hz=std,
        mean_frequency_hz=float((alpha[-1] - alpha[0]) / (2 * np.pi * duration)),
    )
