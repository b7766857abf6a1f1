"""Correlation of rotation velocity with second-harmonic intensity (eq. 6; Fig. 3a–c;
Suppl. Fig. 4).

Eq. 6 as printed has ⟨(C2² sin²(φ+φ0))²⟩ under the root, which is not dimensionally
consistent with the numerator and does not bound R by 1: a misprint. We implement the
normalised (cosine-similarity) form the text describes, centred on zero as the Methods
say ("centred around C2 sin(φ+φ0) = 0 and Ω/ω0 = 0")::

    R(φ0) = ⟨a b⟩ / sqrt(⟨a²⟩ ⟨b²⟩),  a = Ω/ω0,  b = C2 sin(φ + φ0)

and φ0 maximises R.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

__all__ = ["Correlation", "cosine_similarity", "second_harmonic_correlation"]


def cosine_similarity(a: np.ndarray, b: np.ndarray) -> float:
    """⟨a b⟩ / sqrt(⟨a²⟩⟨b²⟩) (NaN pairs dropped; NaN when a or b vanishes)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    den = np.sqrt(np.mean(a**2) * np.mean(b**2)) if len(a) else 0.0
    return float(np.mean(a * b) / den) if den > 0 else float("nan")


@dataclass(frozen=True)
class Correlation:
    """Result of :func:`second_harmonic_correlation`.

    Attributes
    ----------
    R : float
        Maximal correlation.
    phi0_rad : float
        Phase offset that maximises R, in [0, 2π).
    curve_phi0_rad, curve_R : ndarray
        R as a function of φ0.
    """

    R: float
    phi0_rad: float
    curve_phi0_rad: np.ndarray
    curve_R: np.ndarray


def second_harmonic_correlation(
    rotation_over_beat: np.ndarray, c2: np.ndarray, phi_rad: np.ndarray, *, n_grid: int = 720
) -> Correlation:
    """Maximise R(Ω/ω0, C2 sin(φ + φ0)) over the constant offset φ0.

    Parameters
    ----------
    rotation_over_beat : ndarray, shape (K,)
        Ω/ω0 per spectrogram window (dimensionless; both in Hz).
    c2 : ndarray, shape (K,), 1/µm
    phi_rad : ndarray, shape (K,)
    n_grid : int
        Grid of φ0 before a bounded refinement.
    """
    a = np.asarray(rotation_over_beat, dtype=float)
    s = np.asarray(c2) * np.sin(phi_rad)
    k = np.asarray(c2) * np.cos(phi_rad)
    grid = np.linspace(0, 2 * np.pi, n_grid, endpoint=False)

    def r_of(p0: float) -> float:
        return cosine_similarity(a, s * np.cos(p0) + k * np.sin(p0))

    curve = np.array([r_of(p) for p in grid])
    if not np.isfinite(curve).any():
        return Correlation(float("nan"), float("nan"), grid, curve)
    i = int(np.nanargmax(curve))
    step = grid[1] - grid[0]
    res = minimize_scalar(lambda p: -r_of(p), bounds=(grid[i] - step, grid[i] + step),
                          method="bounded", options={"xatol": 1e-6})
    p0 = float(np.mod(res.x, 2 * np.pi))
    return Correlation(R=r_of(p0), phi0_rad=p0, curve_phi0_rad=grid, curve_R=curve)
