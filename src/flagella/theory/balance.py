"""Rotation from the instantaneous torque balance on the actual shape (beyond eq. S7).

Eq. S7 balances the period-mean torque of the beat against a *straight rod* turning about
its end, Ω = 3⟨T⟩/(ξ⊥L³). But a tethered cell that pivots freely feels no torque at any
instant: in the frame of its body axis, where the beat is prescribed, the lab velocity is
v_body + Ω(t) ẑ × r, and resistive-force torque is linear in the velocity, so

    Ω(t) = T[v_body](t) / D(t),    D(t) = −T[ẑ × r](t) > 0,

with T[u] = ∫ r × f(u) ds the RFT torque of a velocity field u on the shape r(s, t) and D the
rotational drag of that shape. The mean rotation is ⟨T/D⟩, not ⟨T⟩/D_rod: the O(ε) torque
oscillation of the beat correlates with the O(ε²) oscillation of D(t), which is of the same
order ε³ as ⟨T⟩ itself, so eq. S7 is off even as the amplitude goes to zero. The active
filament simulation (:mod:`flagella.simulation`), which solves the full force balance,
agrees with this balance and not with eq. S7 (``tests/theory/test_theory_balance.py``).

Units: µm, s, nN; Ω returned in Hz, counter-clockwise positive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flagella.errors import InputError, ParameterError
from flagella.theory._spectral import cheb_grid, periodic_derivative, periodic_grid
from flagella.theory.drag import DEFAULT_DRAG, Drag
from flagella.theory.rft import small_curvature_tangent_angle

__all__ = ["BalanceResult", "torque_balance_small_curvature", "torque_balance_midlines",
           "torque_balance_body_frame"]


@dataclass(frozen=True)
class BalanceResult:
    """Rotation from the instantaneous torque balance.

    Attributes
    ----------
    rotation_hz : float
        ⟨Ω⟩ = ⟨T/D⟩ / 2π, Hz, counter-clockwise positive.
    rotation_rod_hz : float
        The eq. S7 estimate from the same kinematics, ⟨T⟩ / (ξ⊥ L³/3) / 2π, Hz.
    omega_t_hz : ndarray, shape (T,)
        Instantaneous Ω(t) / 2π, Hz (the wobble at the beat frequency).
    torque_nN_um : ndarray, shape (T,)
        T[v_body](t), nN·µm.
    rot_drag_nN_um_s : ndarray, shape (T,)
        D(t), nN·µm·s.
    """

    rotation_hz: float
    rotation_rod_hz: float
    omega_t_hz: np.ndarray
    torque_nN_um: np.ndarray
    rot_drag_nN_um_s: np.ndarray


def _torque(r: np.ndarray, tan: np.ndarray, vel: np.ndarray, w: np.ndarray,
            drag: Drag) -> np.ndarray:
    """∫ r × f(vel) ds for f = −ξ∥ (v·t)t − ξ⊥ (v − (v·t)t); shapes (T, M, 2) → (T,)."""
    vt = (vel * tan).sum(axis=-1, keepdims=True)
    f = -drag.xi_par_nNs_per_um2 * vt * tan - drag.xi_perp_nNs_per_um2 * (vel - vt * tan)
    return ((r[..., 0] * f[..., 1] - r[..., 1] * f[..., 0]) * w).sum(axis=-1)


def torque_balance_body_frame(
    r: np.ndarray, v: np.ndarray, tan: np.ndarray, weights: np.ndarray, *,
    length_um: float, drag: Drag = DEFAULT_DRAG,
) -> BalanceResult:
    """The balance for a body-frame kinematics sampled over whole beats.

    Parameters
    ----------
    r, v, tan : ndarray, shape (T, M, 2)
        Positions about the tether (µm), body-frame velocities (µm/s), unit tangents.
    weights : ndarray, shape (M,) or (T, M), µm
        Quadrature weights along the flagellum.
    length_um : float
        L for the eq. S7 comparison value.
    """
    torque = _torque(r, tan, v, weights, drag)
    u = np.stack([-r[..., 1], r[..., 0]], axis=-1)  # ẑ × r: rigid rotation at 1 rad/s
    dvec = -_torque(r, tan, u, weights, drag)
    om = torque / dvec
    rod = drag.xi_perp_nNs_per_um2 * length_um**3 / 3.0
    return BalanceResult(
        rotation_hz=float(np.mean(om) / (2 * np.pi)),
        rotation_rod_hz=float(np.mean(torque) / rod / (2 * np.pi)),
        omega_t_hz=om / (2 * np.pi), torque_nN_um=torque, rot_drag_nN_um_s=dvec,
    )


def torque_balance_small_curvature(
    *,
    c1_per_um: float,
    c2_per_um: float,
    phi_rad: float,
    wavelength_um: float,
    length_um: float,
    beat_hz: float,
    c0_per_um: float = 0.0,
    drag: Drag = DEFAULT_DRAG,
    n_space: int = 48,
    n_time: int = 96,
) -> BalanceResult:
    """Instantaneous torque balance of the head-clamped two-harmonic beat.

    C(s,t) = C0 + C1 cos(ks − ω0 t) + C2 cos(ks − 2ω0 t + φ) in the frame of the body axis
    (the clamp at the tether, along +x); spectral quadrature in s (Chebyshev) and t
    (one period, FFT derivative).
    """
    for name, v in (("wavelength_um", wavelength_um), ("length_um", length_um),
                    ("beat_hz", beat_hz)):
        if not (np.isfinite(v) and v > 0):
            raise ParameterError(f"{name} must be a positive number, got {v}")
    s, w, cumint, _ = cheb_grid(length_um, n_space)
    period = 1.0 / beat_hz
    t = periodic_grid(period, n_time)
    psi = small_curvature_tangent_angle(s[None, :], t[:, None], c1_per_um=c1_per_um,
                                        c2_per_um=c2_per_um, phi_rad=phi_rad,
                                        wavelength_um=wavelength_um, beat_hz=beat_hz,
                                        c0_per_um=c0_per_um)
    tan = np.stack([np.cos(psi), np.sin(psi)], axis=-1)
    r = np.einsum("jm,tmi->tji", cumint, tan)
    v = periodic_derivative(r, period, axis=0)
    return torque_balance_body_frame(r, v, tan, w, length_um=length_um, drag=drag)


def torque_balance_midlines(
    midlines_um: np.ndarray,
    *,
    fps: float,
    tether_um: tuple[float, float] | np.ndarray = (0.0, 0.0),
    drag: Drag = DEFAULT_DRAG,
    min_arm_um: float = 1.0,
    quadrature: str = "trapezoid",
) -> BalanceResult:
    """Instantaneous torque balance on sampled midlines (lab frame, tether given).

    The body axis is the direction from the tether to the first point (the paper's
    rotation angle α); when the first point is within ``min_arm_um`` of the tether (a
    simulated filament starts at it) the first segment's direction is used. Positions
    are rotated into that frame, velocities are central differences in time, tangents
    central differences along the points, weights the trapezoid rule on the segment
    lengths. Average over whole beats for a clean mean (any record works; the mean of
    Ω(t) is taken over all frames but the two ends).

    Parameters
    ----------
    midlines_um : ndarray, shape (T, N, 2), µm, no NaN
    fps : float, Hz
    tether_um : (float, float), µm
    quadrature : {"trapezoid", "lumped"}
        Weights along the flagellum: the trapezoid rule on the segment lengths (a
        continuous flagellum), or the mean segment length at every point (beads that each
        carry the drag of one bond, as in :mod:`flagella.simulation`).
    """
    if quadrature not in ("trapezoid", "lumped"):
        raise ParameterError(f"quadrature must be 'trapezoid' or 'lumped', got {quadrature!r}")
    m = np.asarray(midlines_um, dtype=float)
    if m.ndim != 3 or m.shape[2] != 2 or m.shape[0] < 5 or m.shape[1] < 3:
        raise InputError(f"midlines must have shape (T >= 5, N >= 3, 2), got {m.shape}")
    if not np.isfinite(m).all():
        raise InputError("midlines for the torque balance must have no NaN (fill gaps first)")
    r = m - np.asarray(tether_um, dtype=float)
    arm = r[:, 0]
    if np.median(np.linalg.norm(arm, axis=1)) < min_arm_um:
        arm = r[:, 1] - r[:, 0]
    ang = np.unwrap(np.arctan2(arm[:, 1], arm[:, 0]))
    c, s = np.cos(-ang)[:, None], np.sin(-ang)[:, None]
    rb = np.stack([c * r[..., 0] - s * r[..., 1], s * r[..., 0] + c * r[..., 1]], axis=-1)
    v = np.gradient(rb, axis=0) * fps
    tan = np.gradient(rb, axis=1)
    tan /= np.linalg.norm(tan, axis=2, keepdims=True)
    seg = np.linalg.norm(np.diff(rb, axis=1), axis=2)
    w = np.zeros(rb.shape[:2])
    if quadrature == "lumped":
        w[:] = seg.mean(axis=1, keepdims=True)
    else:
        w[:, :-1] += seg / 2
        w[:, 1:] += seg / 2
    length = float(np.median(seg.sum(axis=1)))
    return torque_balance_body_frame(rb[1:-1], v[1:-1], tan[1:-1], w[1:-1], length_um=length,
                                    drag=drag)
