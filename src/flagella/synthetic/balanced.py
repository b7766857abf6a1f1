"""A tethered cell whose rotation *is* the instantaneous torque balance of its own shape.

A truth for the rotation predicted from a recording and for the fit, generated without the
filament model and without the small-curvature algebra of :mod:`flagella.theory`: the
curvature is a prescribed two-harmonic wave whose second harmonic has a wavenumber of its
own and whose amplitudes and phase may drift,

    C(s,t) = C0(t) + C1 cos(k s − ω0 t) + C2(t) cos(k2 s − 2ω0 t + φ(t)),

the flagellum is clamped to a rigid, drag-free (or draggy) head of length ``head_offset_um``
that pivots about the tether, and at every frame the rotation velocity is the one at which
the resistive-force torque about the tether vanishes (the cell is torque-free),

    Ω(t) = T[v_body](t) / (D(t) + D_head),

computed on the full nonlinear shape at that instant (fine trapezoid quadrature along s,
body-frame velocity by a centred difference of the closed-form shape in time). The body
angle is ∫Ω dt. Nothing here is linearised, so the mean rotation is exactly what the torque
balance of the beat gives, and an estimator that is unbiased must find it.

Units: µm, s, nN; Ω in Hz, counter-clockwise positive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flagella.errors import ParameterError
from flagella.io.recording import Recording
from flagella.synthetic.waveforms import TimeFunction, _eval, shapes_from_curvature
from flagella.theory.drag import DEFAULT_DRAG, Drag

__all__ = ["BalancedBeat", "BalancedRecording", "balanced_recording", "own_k2_beat"]


@dataclass(frozen=True)
class BalancedBeat:
    """Parameters of the prescribed beat (rotation not prescribed: it follows).

    Parameters
    ----------
    beat_hz : float, Hz
        Fundamental f0 (ω0 = 2π f0).
    c1_per_um : float, 1/µm
    c2_per_um, c0_per_um : float or callable of t (s), 1/µm
    phi_rad : float or callable of t (s), rad
    wavelength_um : float, µm
        λ = 2π/k of the fundamental.
    wavelength2_um : float, optional, µm
        2π/k2 of the second harmonic (default λ).
    length_um : float, µm
        Flagellum from the clamp (end of the head) to the tip.
    head_offset_um : float, µm
        Tether (pivot) to the clamp.
    head_rot_drag_nN_um_s : float, nN·µm·s
        Rotational drag of the head about the tether (0: drag-free head).
    body_angle0_rad : float, rad
    """

    beat_hz: float = 19.7
    c1_per_um: float = 0.10
    c2_per_um: TimeFunction = 0.03
    phi_rad: TimeFunction = 1.0
    c0_per_um: TimeFunction = 0.0
    wavelength_um: float = 45.0
    wavelength2_um: float | None = None
    length_um: float = 40.0
    head_offset_um: float = 5.0
    head_rot_drag_nN_um_s: float = 0.0
    body_angle0_rad: float = 0.3

    def __post_init__(self) -> None:
        for name in ("beat_hz", "wavelength_um", "length_um"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ParameterError(f"BalancedBeat.{name} must be > 0, got {v}")
        if self.wavelength2_um is not None and not self.wavelength2_um > 0:
            raise ParameterError(f"BalancedBeat.wavelength2_um must be > 0, got "
                                 f"{self.wavelength2_um}")
        if not self.head_offset_um >= 0 or not self.head_rot_drag_nN_um_s >= 0:
            raise ParameterError("BalancedBeat.head_offset_um and head_rot_drag_nN_um_s must "
                                 "be >= 0")


@dataclass(frozen=True)
class BalancedRecording:
    """The recording and its truth.

    Attributes
    ----------
    recording : Recording
        Midlines (T, N, 2) µm as a tracker would deliver them (noise, ragged tips).
    midlines_true_um : ndarray, shape (T, N, 2), µm
    s_um : ndarray, shape (N,), µm, from the clamp
    time_s : ndarray, shape (T,), s
    rotation_hz : ndarray, shape (T,), Hz
        The balance Ω(t) that turned the cell.
    beat : BalancedBeat
    """

    recording: Recording
    midlines_true_um: np.ndarray
    s_um: np.ndarray
    time_s: np.ndarray
    rotation_hz: np.ndarray
    beat: BalancedBeat

    @property
    def mean_rotation_hz(self) -> float:
        """⟨Ω⟩ over the recording, Hz."""
        return float(np.mean(self.rotation_hz))


def own_k2_beat() -> BalancedBeat:
    """The fit's reference truth: 20 Hz, C1 = 0.15 and C2 = 0.05 1/µm, λ = 45 µm and a second
    harmonic of its own wavelength λ2 = 30 µm, φ wandering by ±0.3 rad over 3 s, L = 40 µm,
    a 5 µm head (used by the fit's tests and benchmark)."""
    return BalancedBeat(beat_hz=20.0, c1_per_um=0.15, c2_per_um=0.05,
                        phi_rad=lambda t: 4.71 + 0.3 * np.sin(2 * np.pi * t / 3),
                        wavelength_um=45.0, wavelength2_um=30.0, length_um=40.0,
                        head_offset_um=5.0)


def _body_shape(beat: BalancedBeat, t: np.ndarray, s: np.ndarray):
    """Body-frame positions (T, M, 2) µm about the tether and tangent angles (T, M)."""
    w = 2 * np.pi * beat.beat_hz
    k = 2 * np.pi / beat.wavelength_um
    k2 = k if beat.wavelength2_um is None else 2 * np.pi / beat.wavelength2_um
    c0, c2, phi = (_eval(f, t)[:, None] for f in (beat.c0_per_um, beat.c2_per_um,
                                                  beat.phi_rad))
    tt, ss = t[:, None], s[None, :]
    ang = (c0 * ss + beat.c1_per_um * (np.sin(k * ss - w * tt) + np.sin(w * tt)) / k
           + c2 * (np.sin(k2 * ss - 2 * w * tt + phi) - np.sin(phi - 2 * w * tt)) / k2)
    origin = np.tile([beat.head_offset_um, 0.0], (len(t), 1))
    return shapes_from_curvature(ang, s, origin, np.zeros(len(t))), ang


def balanced_recording(
    beat: BalancedBeat | None = None,
    *,
    duration_s: float = 10.0,
    fps: float = 500.0,
    point_spacing_um: float = 0.9,
    noise_um: float = 0.0,
    tip_missing_max_points: int = 0,
    drag: Drag = DEFAULT_DRAG,
    fine_step_um: float = 0.05,
    seed: int | None = 0,
) -> BalancedRecording:
    """Render the torque-free tethered cell as midlines (tether at the origin).

    Parameters
    ----------
    beat : BalancedBeat, optional
    duration_s, fps : float
        Recording length (s) and frame rate (Hz).
    point_spacing_um : float
        Arclength between output points, µm (point 0 at the clamp, the head end).
    noise_um : float
        Gaussian tracking noise per coordinate, µm.
    tip_missing_max_points : int
        Per frame a random number in [0, this] of points is cut from the tip.
    drag : Drag
        Resistive-force coefficients of the balance.
    fine_step_um : float
        Quadrature and integration step along s, µm.
    seed : int or None
    """
    beat = beat or BalancedBeat()
    if duration_s <= 0 or fps <= 0:
        raise ParameterError(f"duration_s and fps must be > 0, got {duration_s}, {fps}")
    n_t = int(round(duration_s * fps))
    t = np.arange(n_t) / fps
    s = np.linspace(0.0, beat.length_um, int(np.ceil(beat.length_um / fine_step_um)) + 1)
    wq = np.zeros_like(s)
    wq[:-1] += 0.5 * np.diff(s)
    wq[1:] += 0.5 * np.diff(s)
    s_out = np.arange(0.0, beat.length_um + 1e-9, point_spacing_um)
    h = 1e-5
    om = np.empty(n_t)
    body_pts = np.empty((n_t, len(s_out), 2))
    xp, xn = drag.xi_par_nNs_per_um2, drag.xi_perp_nNs_per_um2
    chunk = max(1, 400_000 // len(s))
    for a in range(0, n_t, chunk):
        tb = t[a:a + chunk]
        r, ang = _body_shape(beat, tb, s)
        v = (_body_shape(beat, tb + h, s)[0] - _body_shape(beat, tb - h, s)[0]) / (2 * h)
        tan = np.stack([np.cos(ang), np.sin(ang)], axis=-1)

        def torque(u, r=r, tan=tan):
            ut = (u * tan).sum(-1, keepdims=True)
            f = -xp * ut * tan - xn * (u - ut * tan)
            return ((r[..., 0] * f[..., 1] - r[..., 1] * f[..., 0]) * wq).sum(-1)

        rot = np.stack([-r[..., 1], r[..., 0]], axis=-1)
        om[a:a + chunk] = torque(v) / (-torque(rot) + beat.head_rot_drag_nN_um_s)
        for i in range(2):
            body_pts[a:a + chunk, :, i] = np.stack([np.interp(s_out, s, p) for p in r[..., i]])
    om_hz = om / (2 * np.pi)
    body = beat.body_angle0_rad + np.concatenate(
        [[0.0], np.cumsum(0.5 * (om[1:] + om[:-1]) / fps)])
    c, sn = np.cos(body)[:, None], np.sin(body)[:, None]
    true = np.stack([c * body_pts[..., 0] - sn * body_pts[..., 1],
                     sn * body_pts[..., 0] + c * body_pts[..., 1]], axis=-1)
    rng = np.random.default_rng(seed)
    obs = true + (rng.normal(0.0, noise_um, true.shape) if noise_um > 0 else 0.0)
    if tip_missing_max_points > 0:
        cut = rng.integers(0, tip_missing_max_points + 1, n_t)
        idx = np.arange(len(s_out))[None, :]
        obs[idx >= (len(s_out) - cut)[:, None]] = np.nan
    head = 0.5 * beat.head_offset_um * np.stack([np.cos(body), np.sin(body)], axis=1)
    rec = Recording(fps=fps, midlines_um=obs, head_um=head, tether_um=np.zeros(2),
                    source="<balanced synthetic>", meta={"synthetic": True})
    return BalancedRecording(recording=rec, midlines_true_um=true, s_um=s_out, time_s=t,
                             rotation_hz=om_hz, beat=beat)
