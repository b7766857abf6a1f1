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

import functools
from dataclasses import dataclass

import numpy as np

from flagella.errors import InputError, ParameterError
from flagella.theory._spectral import cheb_grid, periodic_derivative, periodic_grid
from flagella.theory.drag import DEFAULT_DRAG, Drag
from flagella.theory.rft import small_curvature_tangent_angle

__all__ = ["BalanceResult", "EDGE_FRAMES", "central_difference_weights", "stencil_table",
           "time_derivative", "torque_parts",
           "torque_balance_small_curvature", "torque_balance_midlines",
           "torque_balance_body_frame", "torque_balance_harmonic_series",
           "body_frame_kinematics", "whole_beat_mean"]

#: Half-width (frames) of the centred difference of the velocities in time; its order is
#: twice this. The mean rotation of the balance is a residual ~100 times smaller than the
#: wobble of Ω(t) at the beat frequency, so the velocity error of the beat's higher
#: harmonics shows in it: on the simulator's default cell (a 30-Hz beat sampled at
#: 500 frames/s, 16.7 frames per beat) the balance on its midlines was +8.5 % off the
#: filament's own rotation with the 4th-order stencil, +4.2 % with the 6th, +1.8 % with the
#: 8th and −0.2 % with the 12th (which the same run at 2,000 frames/s reproduces at every
#: order): ``tests/theory/test_theory_balance.py``.
EDGE_FRAMES = 6


@functools.lru_cache(maxsize=32)
def _weights(half_width: int) -> tuple[float, ...]:
    k = np.arange(1, half_width + 1, dtype=float)
    m = 2.0 * k[None, :] ** (2 * np.arange(1, half_width + 1)[:, None] - 1)
    rhs = np.zeros(half_width)
    rhs[0] = 1.0
    return tuple(np.linalg.solve(m, rhs))


def central_difference_weights(half_width: int) -> np.ndarray:
    """Weights c_k (k = 1 … p) of the centred first derivative of order 2p,
    f'(t) ≈ Σ_k c_k (f(t + k) − f(t − k)) per frame (exact for polynomials of degree 2p)."""
    return np.array(_weights(int(half_width)))


def _half_width(f: int, n_frames: int, p: int) -> int:
    return min(f, n_frames - 1 - f, p)


def stencil_table(n_frames: int, half_width: int = EDGE_FRAMES) -> np.ndarray:
    """Per frame, the weights of the centred first derivative used there: half-width
    min(f, n − 1 − f, ``half_width``) (the order falls near the ends), zero-padded to
    ``half_width`` columns; rows 0 and n − 1 are zero (no centred difference). Shape
    (n_frames, half_width)."""
    p = int(half_width)
    table = np.zeros((n_frames, p))
    if n_frames > 2 * p:
        table[p:n_frames - p] = central_difference_weights(p)
    edges = [f for f in range(1, min(p, n_frames)) ] + [
        f for f in range(max(n_frames - p, p), n_frames - 1)]
    for f in edges:
        h = _half_width(f, n_frames, p)
        if h > 0:
            table[f] = 0.0
            table[f, :h] = central_difference_weights(h)
    return table


def time_derivative(x: np.ndarray, *, fps: float, half_width: int = EDGE_FRAMES,
                    fill: float = 0.0) -> np.ndarray:
    """Centred derivative along axis 0 (per second), of order 2·``half_width`` wherever the
    stencil fits and of the highest order that fits in the frames nearer the ends
    (:func:`stencil_table`); the first and last frame are ``fill``."""
    x = np.asarray(x, dtype=float)
    n = x.shape[0]
    p = int(half_width)
    v = np.full_like(x, fill)
    if n < 3:
        return v
    if n > 2 * p:
        acc = np.zeros_like(x[p:n - p])
        for k, c in enumerate(central_difference_weights(p), start=1):
            acc += c * (x[p + k:n - p + k] - x[p - k:n - p - k])
        v[p:n - p] = acc * fps
    for f in sorted(set(range(1, min(p, n - 1))) | set(range(max(n - p, 1), n - 1))):
        h = _half_width(f, n, p)
        if h <= 0 or (n > 2 * p and p <= f < n - p):
            continue
        w = central_difference_weights(h)
        v[f] = fps * sum(c * (x[f + k] - x[f - k]) for k, c in enumerate(w, start=1))
    return v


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
        Instantaneous Ω(t) / 2π, Hz (the wobble at the beat frequency), on ``frames``.
    torque_nN_um : ndarray, shape (T,)
        T[v_body](t), nN·µm.
    rot_drag_nN_um_s : ndarray, shape (T,)
        D(t), nN·µm·s.
    frames : ndarray of int or None
        The frames of the midlines that ``omega_t_hz`` is on.
    """

    rotation_hz: float
    rotation_rod_hz: float
    omega_t_hz: np.ndarray
    torque_nN_um: np.ndarray
    rot_drag_nN_um_s: np.ndarray
    frames: np.ndarray | None = None


def _torque(r: np.ndarray, tan: np.ndarray, vel: np.ndarray, w: np.ndarray,
            drag: Drag) -> np.ndarray:
    """∫ r × f(vel) ds for f = −ξ∥ (v·t)t − ξ⊥ (v − (v·t)t); shapes (T, M, 2) → (T,)."""
    vt = (vel * tan).sum(axis=-1, keepdims=True)
    f = -drag.xi_par_nNs_per_um2 * vt * tan - drag.xi_perp_nNs_per_um2 * (vel - vt * tan)
    return ((r[..., 0] * f[..., 1] - r[..., 1] * f[..., 0]) * w).sum(axis=-1)


def torque_parts(r: np.ndarray, tan: np.ndarray, vel: np.ndarray, w: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """The RFT torque ∫ r × f(vel) ds split by drag coefficient: (T⊥, T∥) per frame with
    T = ξ⊥ T⊥ + ξ∥ T∥ (so that any drag ratio costs two sums). Shapes (T, M, 2) → (T,)."""
    vt = (vel * tan).sum(axis=-1)
    rxt = r[..., 0] * tan[..., 1] - r[..., 1] * tan[..., 0]
    rxv = r[..., 0] * vel[..., 1] - r[..., 1] * vel[..., 0]
    return -((rxv - vt * rxt) * w).sum(axis=-1), -((vt * rxt) * w).sum(axis=-1)


def torque_balance_body_frame(
    r: np.ndarray, v: np.ndarray, tan: np.ndarray, weights: np.ndarray, *,
    length_um: float, drag: Drag = DEFAULT_DRAG, head_rot_drag_nN_um_s: float = 0.0,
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
    head_rot_drag_nN_um_s : float
        Rotational drag of a rigid head about the tether, nN·µm·s (added to D(t); the head
        does not move in the body frame, so it adds no active torque). 0: a drag-free head.
    """
    torque = _torque(r, tan, v, weights, drag)
    u = np.stack([-r[..., 1], r[..., 0]], axis=-1)  # ẑ × r: rigid rotation at 1 rad/s
    dvec = -_torque(r, tan, u, weights, drag) + float(head_rot_drag_nN_um_s)
    om = torque / dvec
    rod = drag.xi_perp_nNs_per_um2 * length_um**3 / 3.0
    return BalanceResult(
        rotation_hz=float(np.mean(om) / (2 * np.pi)),
        rotation_rod_hz=float(np.mean(torque) / rod / (2 * np.pi)),
        omega_t_hz=om / (2 * np.pi), torque_nN_um=torque, rot_drag_nN_um_s=dvec,
    )


def _tangent_angle(s, t, *, c1, c2, phi, k, k2, w, c0):
    """ψ(s,t) = ∫0^s C ds' with the second harmonic at its own wavenumber k2 (rad)."""
    a1 = (np.sin(k * s - w * t) + np.sin(w * t)) / k
    a2 = (np.sin(k2 * s - 2.0 * w * t + phi) - np.sin(phi - 2.0 * w * t)) / k2
    return c0 * s + c1 * a1 + c2 * a2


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
    head_offset_um: float = 0.0,
    head_rot_drag_nN_um_s: float = 0.0,
    wavelength2_um: float | None = None,
) -> BalanceResult:
    """Instantaneous torque balance of the head-clamped two-harmonic beat.

    C(s,t) = C0 + C1 cos(ks − ω0 t) + C2 cos(k2 s − 2ω0 t + φ) in the frame of the body axis
    (the clamp along +x, ``head_offset_um`` from the tether; k2 = k unless
    ``wavelength2_um`` is given); spectral quadrature in s (Chebyshev) and t (one period,
    FFT derivative).

    Parameters
    ----------
    c1_per_um, c2_per_um, c0_per_um : float, 1/µm
    phi_rad : float, rad
    wavelength_um, length_um : float, µm
        λ = 2π/k and the flagellum's length L (from the clamp to the tip).
    beat_hz : float, Hz
    head_offset_um : float, µm
        Distance from the tether (the pivot) to the clamped first point of the flagellum
        along the body axis (a rigid head + midpiece). 0: the flagellum starts at the pivot.
    head_rot_drag_nN_um_s : float, nN·µm·s
        Rotational drag of that head about the tether (0: drag-free).
    wavelength2_um : float, optional, µm
        Wavelength 2π/k2 of the second harmonic (default: λ).
    """
    for name, v in (("wavelength_um", wavelength_um), ("length_um", length_um),
                    ("beat_hz", beat_hz)):
        if not (np.isfinite(v) and v > 0):
            raise ParameterError(f"{name} must be a positive number, got {v}")
    if wavelength2_um is not None and not (np.isfinite(wavelength2_um) and wavelength2_um > 0):
        raise ParameterError(f"wavelength2_um must be a positive number, got {wavelength2_um}")
    if not (np.isfinite(head_offset_um) and head_offset_um >= 0):
        raise ParameterError(f"head_offset_um must be >= 0, got {head_offset_um}")
    s, w, cumint, _ = cheb_grid(length_um, n_space)
    period = 1.0 / beat_hz
    t = periodic_grid(period, n_time)
    k = 2.0 * np.pi / wavelength_um
    k2 = k if wavelength2_um is None else 2.0 * np.pi / wavelength2_um
    if wavelength2_um is None:
        psi = small_curvature_tangent_angle(s[None, :], t[:, None], c1_per_um=c1_per_um,
                                            c2_per_um=c2_per_um, phi_rad=phi_rad,
                                            wavelength_um=wavelength_um, beat_hz=beat_hz,
                                            c0_per_um=c0_per_um)
    else:
        psi = _tangent_angle(s[None, :], t[:, None], c1=c1_per_um, c2=c2_per_um,
                             phi=phi_rad, k=k, k2=k2, w=2.0 * np.pi * beat_hz, c0=c0_per_um)
    tan = np.stack([np.cos(psi), np.sin(psi)], axis=-1)
    r = np.einsum("jm,tmi->tji", cumint, tan)
    r[..., 0] += float(head_offset_um)
    v = periodic_derivative(r, period, axis=0)
    return torque_balance_body_frame(r, v, tan, w, length_um=length_um, drag=drag,
                                     head_rot_drag_nN_um_s=head_rot_drag_nN_um_s)


def torque_balance_harmonic_series(
    *,
    c1_per_um: np.ndarray,
    c2_per_um: np.ndarray,
    phi_rad: np.ndarray,
    c0_per_um: np.ndarray | float = 0.0,
    wavelength_um: float,
    length_um: float,
    beat_hz: np.ndarray | float,
    drag: Drag = DEFAULT_DRAG,
    head_offset_um: float = 0.0,
    head_rot_drag_nN_um_s: float = 0.0,
    wavelength2_um: float | None = None,
) -> float:
    """Mean rotation (Hz) of a beat whose harmonics drift: the balance per window, averaged.

    The rotation is linear in the complex second harmonic C2 e^{iφ} (and in C0), not in
    |C2| and φ separately, so the balance of the *median* C2 at the *mean* φ is biased
    whenever φ or C2 wander: ⟨C2 sin φ⟩ ≠ ⟨C2⟩ sin⟨φ⟩ (a φ spread of σ shrinks the true
    mean by about e^{−σ²/2}). Averaging the per-window balance removes that bias.

    Parameters
    ----------
    c1_per_um, c2_per_um, phi_rad, c0_per_um, beat_hz : ndarray, shape (K,), or float
        The harmonics of each spectrogram window (1/µm, rad, Hz).
    wavelength_um, length_um, head_offset_um, head_rot_drag_nN_um_s, wavelength2_um
        As in :func:`torque_balance_small_curvature`.

    Returns
    -------
    float
        ⟨Ω⟩ over the windows, Hz, counter-clockwise positive (the balance of
        :func:`torque_balance_small_curvature` with 32 × 64 points per window, all windows
        computed together).
    """
    c1, c2, phi, c0, f0 = np.broadcast_arrays(*(np.atleast_1d(np.asarray(x, dtype=float))
                                                for x in (c1_per_um, c2_per_um, phi_rad,
                                                          c0_per_um, beat_hz)))
    ok = np.isfinite(c1) & np.isfinite(c2) & np.isfinite(phi) & np.isfinite(c0) & (f0 > 0)
    if not ok.any():
        raise ParameterError("no window with finite harmonics for the torque balance")
    for name, v in (("wavelength_um", wavelength_um), ("length_um", length_um)):
        if not (np.isfinite(v) and v > 0):
            raise ParameterError(f"{name} must be a positive number, got {v}")
    # all windows at once: on the phase grid u = t f0 of one period the shape does not
    # depend on f0, and the velocity, hence the torque and Ω, scale with it
    c1, c2, phi, c0, f0 = (x[ok][:, None, None] for x in (c1, c2, phi, c0, f0))
    s, w, cumint, _ = cheb_grid(length_um, 32)
    u = periodic_grid(1.0, 64)[None, :, None]
    k = 2.0 * np.pi / wavelength_um
    k2 = k if wavelength2_um is None else 2.0 * np.pi / wavelength2_um
    psi = _tangent_angle(s[None, None, :], u, c1=c1, c2=c2, phi=phi, k=k, k2=k2,
                         w=2.0 * np.pi, c0=c0)
    tan = np.stack([np.cos(psi), np.sin(psi)], axis=-1)
    r = np.matmul(cumint, tan)  # (K, T, S, 2)
    r[..., 0] += float(head_offset_um)
    v = periodic_derivative(r, 1.0, axis=1) * f0[..., None]
    torque = _torque(r, tan, v, w, drag)
    rot = np.stack([-r[..., 1], r[..., 0]], axis=-1)
    dvec = -_torque(r, tan, rot, w, drag) + float(head_rot_drag_nN_um_s)
    return float(np.mean(np.mean(torque / dvec, axis=1)) / (2 * np.pi))


def torque_balance_midlines(
    midlines_um: np.ndarray,
    *,
    fps: float,
    tether_um: tuple[float, float] | np.ndarray = (0.0, 0.0),
    drag: Drag = DEFAULT_DRAG,
    min_arm_um: float = 1.0,
    quadrature: str = "trapezoid",
    beat_hz: float | None = None,
    phase_rad: np.ndarray | None = None,
    all_frames: bool = False,
) -> BalanceResult:
    """Instantaneous torque balance on sampled midlines (lab frame, tether given).

    The body axis is the direction from the tether to the first point (the paper's
    rotation angle α); when the first point is within ``min_arm_um`` of the tether (a
    simulated filament starts at it) the first segment's direction is used. Positions
    are rotated into that frame, velocities are central differences in time, tangents
    central differences along the points, weights the trapezoid rule on the segment
    lengths. Velocities are centred differences in time of order 2·EDGE_FRAMES (see
    there). The mean of Ω(t), whose wobble at the beat frequency is ~100 times its mean, is
    taken over all frames but EDGE_FRAMES at each end, or over the most whole beats when
    ``beat_hz`` is given.

    Parameters
    ----------
    midlines_um : ndarray, shape (T, N, 2), µm, no NaN
    fps : float, Hz
    tether_um : (float, float), µm
    beat_hz : float, optional
        Beat frequency, Hz: average over whole beats.
    phase_rad : ndarray, shape (T,), optional
        The beat phase θ(t), rad (:func:`flagella.analysis.beat.beat_phase`): the mean is
        then ∫Ω dt over the whole beats of θ, the trapezoid rule cut at the fractional frames
        where they begin and end (exact whole beats of a frequency-modulated beat, where a
        constant ``beat_hz`` leaves part of the ~100× larger wobble in the mean).
        ``rotation_hz`` only; ``omega_t_hz`` stays on the frames of the full stencil
        (``frames``: EDGE_FRAMES … T − 1 − EDGE_FRAMES).
    all_frames : bool
        Ω(t) on frames 1 … T − 2 (``frames``), the stencil's order falling in the
        EDGE_FRAMES frames nearest each end (:func:`stencil_table`), so that a mean over
        whole beats that start near the first frame can use it; ``rotation_hz`` is then
        the mean over those frames (or their whole beats of ``beat_hz``).
    quadrature : {"trapezoid", "lumped"}
        Weights along the flagellum: the trapezoid rule on the segment lengths (a
        continuous flagellum), or the mean segment length at every point (beads that each
        carry the drag of one bond, as in :mod:`flagella.simulation`).
    """
    rb, v, tan, w, length, sl = body_frame_kinematics(
        midlines_um, fps=fps, tether_um=tether_um, min_arm_um=min_arm_um,
        quadrature=quadrature, beat_hz=beat_hz)
    from dataclasses import replace

    if all_frames:
        sl = slice(1, rb.shape[0] - 1) if beat_hz is None else slice(1, sl.stop)
    if phase_rad is None:
        res = torque_balance_body_frame(rb[sl], v[sl], tan[sl], w[sl], length_um=length,
                                        drag=drag)
        return replace(res, frames=np.arange(rb.shape[0])[sl])
    sl = slice(EDGE_FRAMES, rb.shape[0] - EDGE_FRAMES)
    res = torque_balance_body_frame(rb[sl], v[sl], tan[sl], w[sl], length_um=length,
                                    drag=drag)
    return replace(res, rotation_hz=whole_beat_mean(res.omega_t_hz,
                                                    np.asarray(phase_rad, float)[sl]),
                   frames=np.arange(rb.shape[0])[sl])


def body_frame_kinematics(midlines_um, *, fps, tether_um=(0.0, 0.0), min_arm_um=1.0,
                          quadrature="trapezoid", beat_hz=None):
    """The body-frame kinematics of :func:`torque_balance_midlines` (see there).

    Returns
    -------
    rb, v, tan : ndarray, shape (T, N, 2)
        Positions about the tether in the frame of the body axis (µm), their velocities
        (µm/s, zero in the first and last frame, of a lower order in the EDGE_FRAMES frames
        nearest each end) and unit tangents.
    w : ndarray, shape (T, N), µm
        Quadrature weights.
    length : float, µm
        Median length of the midlines.
    sl : slice
        The frames to average over (whole beats when ``beat_hz`` is given).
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
    # velocities: the centred difference of order 2·EDGE_FRAMES (why: EDGE_FRAMES)
    if m.shape[0] < 2 * EDGE_FRAMES + 5:
        raise InputError(f"midlines for the torque balance need >= {2 * EDGE_FRAMES + 5} "
                         f"frames, got {m.shape[0]}")
    v = time_derivative(rb, fps=fps)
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
    e = EDGE_FRAMES
    sl = slice(e, m.shape[0] - e)
    if beat_hz is not None:
        if not (np.isfinite(beat_hz) and beat_hz > 0):
            raise ParameterError(f"beat_hz must be a positive number, got {beat_hz}")
        n_beats = int(np.floor((m.shape[0] - 2 * e) * beat_hz / fps))
        if n_beats >= 1:
            sl = slice(e, e + int(round(n_beats * fps / beat_hz)))
    return rb, v, tan, w, length, sl


def whole_beat_mean(values: np.ndarray, phase_rad: np.ndarray) -> float:
    """Time mean of ``values`` over the whole beats of ``phase_rad`` (same frames).

    ∫ values dt between the first and the last frame-fractional time where θ − θ(0) is a
    multiple of 2π (trapezoid rule, linear between frames), over that duration.
    """
    th = np.asarray(phase_rad, dtype=float)
    x = np.asarray(values, dtype=float)
    n_beats = int(np.floor((th[-1] - th[0]) / (2 * np.pi)))
    if n_beats < 1 or np.any(np.diff(th) <= 0):
        return float(np.mean(x))
    idx = np.arange(len(th), dtype=float)
    end = float(np.interp(th[0] + 2 * np.pi * n_beats, th, idx))
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (x[1:] + x[:-1]))])
    return float(np.interp(end, idx, cum) / end)
