"""Power dissipated by the flagellum in the fluid, from tracked midlines (eq. S18, S20;
Fig. 4f; Suppl. Figs. 8, 9).

With the resistive force f = −ξ∥ (v·t) t − ξ⊥ (v·n) n (eq. S2) the power per length the
fluid takes from the flagellum is ``P_d(s) = −⟨f·v⟩_t = ⟨ξ∥ (v·t)² + ξ⊥ (v·n)²⟩_t`` ≥ 0.
(Eq. S18 writes ⟨f·v⟩, the power the fluid does on the flagellum, which is the negative.)
Units: ξ in nN·s/µm², v in µm/s, so P_d in nN/s = fW/µm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["DissipatedPower", "dissipated_power"]


@dataclass(frozen=True)
class DissipatedPower:
    """Time-averaged dissipated power per length.

    Attributes
    ----------
    s_um : ndarray, shape (M,)
    total_fw_per_um : ndarray, shape (M,)
        P_d(s), fW/µm.
    tangential_fw_per_um, normal_fw_per_um : ndarray, shape (M,)
        Contributions of the tangential and normal velocity (Suppl. Fig. 9).
    fit_p0_fw_per_um, fit_p1_fw_per_um2 : float
        Linear fit P_d(s) = P0 + P1 s (eq. S20).
    total_fw : float
        ∫ P_d ds over the analysed range, fW.
    """

    s_um: np.ndarray
    total_fw_per_um: np.ndarray
    tangential_fw_per_um: np.ndarray
    normal_fw_per_um: np.ndarray
    fit_p0_fw_per_um: float
    fit_p1_fw_per_um2: float
    total_fw: float


def dissipated_power(
    points_um: np.ndarray, s_um: np.ndarray, *, fps: float, xi_par: float, xi_perp: float
) -> DissipatedPower:
    """P_d(s) from resampled midlines (points at fixed arclength, lab frame).

    Velocities are central differences in time at fixed arclength; tangents are central
    differences along s (one-sided at the ends).

    Parameters
    ----------
    points_um : ndarray, shape (T, M, 2), µm
        Midlines resampled at ``s_um`` (no NaN).
    s_um : ndarray, shape (M,), µm
    fps : float
        Frame rate, Hz.
    xi_par, xi_perp : float
        Drag coefficients, nN·s/µm².
    """
    p = np.asarray(points_um, dtype=float)
    v = np.gradient(p, axis=0) * fps  # µm/s
    tan = np.gradient(p, axis=1)
    tan /= np.linalg.norm(tan, axis=2, keepdims=True)
    vt = (v * tan).sum(axis=2)
    vn = v[..., 1] * tan[..., 0] - v[..., 0] * tan[..., 1]
    pt = xi_par * np.mean(vt**2, axis=0)
    pn = xi_perp * np.mean(vn**2, axis=0)
    tot = pt + pn
    s = np.asarray(s_um, dtype=float)
    p1, p0 = np.polyfit(s, tot, 1) if len(s) >= 2 else (0.0, float(tot.mean()))
    return DissipatedPower(
        s_um=s, total_fw_per_um=tot, tangential_fw_per_um=pt, normal_fw_per_um=pn,
        fit_p0_fw_per_um=float(p0), fit_p1_fw_per_um2=float(p1),
        total_fw=float(np.trapezoid(tot, s)) if len(s) >= 2 else 0.0,
    )
