"""Prescribed flagellar beats with known ground truth.

The curvature wave is eq. S9 of the paper with the second harmonic at twice the
fundamental frequency (S9 as printed puts it at ω0, a misprint; eq. 2 and Fig. 1e
put it at 2ω0)::

    C(s, t) = C0(t) + C1(t) cos(k s − ω0 t) + C2(t) cos(k s − 2 ω0 t + φ(t))

with ``ω0 = 2π f0`` (``f0 = beat_hz``) and ``k = 2π / λ``. The shape is integrated from
the head end (eq. S10) with the head clamped to the body axis, whose angle ψ0(t) turns
rigidly about the tether point with a prescribed rotation velocity Ω(t) (Hz,
counter-clockwise positive): ψ0(t) = ψ0(0) + 2π ∫ Ω dt.

Amplitudes, phase and mean curvature may drift in time: pass a callable of time (s)
instead of a number.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from flagella.errors import ParameterError
from flagella.io.recording import Recording

__all__ = [
    "SyntheticBeat",
    "SyntheticRecording",
    "PhaseLockedCell",
    "chirped_kymograph",
    "phase_locked_cell",
    "curvature_wave",
    "shapes_from_curvature",
    "synthetic_recording",
]

TimeFunction = float | Callable[[np.ndarray], np.ndarray]


def _eval(f: TimeFunction, t: np.ndarray) -> np.ndarray:
    if callable(f):
        return np.broadcast_to(np.asarray(f(t), dtype=float), t.shape).copy()
    return np.full(t.shape, float(f))


@dataclass(frozen=True)
class SyntheticBeat:
    """Parameters of a prescribed beat (defaults: a typical tethered human sperm).

    Parameters
    ----------
    beat_hz : float
        Fundamental beat frequency f0 in Hz (ω0 = 2π f0). The default, 19.7 Hz, is near
        the paper's 20 Hz but not commensurate with 500 frames/s, so that successive beats
        sample different phases (as in real recordings).
    c1_per_um, c2_per_um, c0_per_um : float or callable
        First-, second-harmonic and mean curvature amplitudes in 1/µm (callables of t in s).
    phi_rad : float or callable
        Second-harmonic phase φ in rad (callable of t in s).
    wavelength_um : float
        Wavelength λ in µm (k = 2π/λ).
    length_um : float
        Flagellar length L (tracked part) in µm.
    head_offset_um : float
        Distance from the tether point to the first flagellar point (head + neck), µm.
    rotation_hz : float or callable
        Rigid rotation velocity Ω(t) about the tether in Hz, counter-clockwise positive.
    body_angle0_rad : float
        Initial angle of the body axis to the x axis.
    """

    beat_hz: float = 19.7
    c1_per_um: TimeFunction = 0.10
    c2_per_um: TimeFunction = 0.03
    phi_rad: TimeFunction = 1.0
    c0_per_um: TimeFunction = 0.004
    wavelength_um: float = 45.0
    length_um: float = 40.0
    head_offset_um: float = 5.0
    rotation_hz: TimeFunction = 0.3
    body_angle0_rad: float = 0.3

    def __post_init__(self) -> None:
        for name in ("beat_hz", "wavelength_um", "length_um"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ParameterError(f"SyntheticBeat.{name} must be > 0, got {v}")
        if self.head_offset_um < 0:
            raise ParameterError(
                f"SyntheticBeat.head_offset_um must be >= 0, got {self.head_offset_um}"
            )


def curvature_wave(
    s_um: np.ndarray, t_s: np.ndarray, beat: SyntheticBeat
) -> np.ndarray:
    """Curvature C(s, t) of the prescribed beat.

    Parameters
    ----------
    s_um : ndarray, shape (M,), µm
        Arclength from the head end.
    t_s : ndarray, shape (T,), s
        Times.
    beat : SyntheticBeat

    Returns
    -------
    ndarray, shape (T, M), 1/µm
    """
    s = np.asarray(s_um, dtype=float)[None, :]
    t = np.asarray(t_s, dtype=float)
    w = 2 * np.pi * beat.beat_hz
    k = 2 * np.pi / beat.wavelength_um
    c0, c1, c2, phi = (_eval(f, t)[:, None] for f in
                       (beat.c0_per_um, beat.c1_per_um, beat.c2_per_um, beat.phi_rad))
    tt = t[:, None]
    return c0 + c1 * np.cos(k * s - w * tt) + c2 * np.cos(k * s - 2 * w * tt + phi)


def _tangent_angle(s: np.ndarray, t: np.ndarray, beat: SyntheticBeat) -> np.ndarray:
    """ψ(s,t) − ψ0(t) = ∫0^s C ds', in closed form. Shape (T, M)."""
    w = 2 * np.pi * beat.beat_hz
    k = 2 * np.pi / beat.wavelength_um
    c0, c1, c2, phi = (_eval(f, t)[:, None] for f in
                       (beat.c0_per_um, beat.c1_per_um, beat.c2_per_um, beat.phi_rad))
    tt = t[:, None]
    ss = s[None, :]
    a1 = (np.sin(k * ss - w * tt) - np.sin(-w * tt)) / k
    a2 = (np.sin(k * ss - 2 * w * tt + phi) - np.sin(-2 * w * tt + phi)) / k
    return c0 * ss + c1 * a1 + c2 * a2


def shapes_from_curvature(
    angle_rel: np.ndarray, s_fine: np.ndarray, origin: np.ndarray, body_angle: np.ndarray
) -> np.ndarray:
    """Integrate tangent angles into positions (eq. S10), trapezoidal rule.

    Parameters
    ----------
    angle_rel : ndarray, shape (T, M)
        Tangent angle relative to the body axis, rad.
    s_fine : ndarray, shape (M,), µm
        Arclength grid (fine, starting at 0).
    origin : ndarray, shape (T, 2), µm
        Position of the first point.
    body_angle : ndarray, shape (T,), rad
        Body-axis angle ψ0(t).

    Returns
    -------
    ndarray, shape (T, M, 2), µm
    """
    psi = angle_rel + body_angle[:, None]
    ds = np.diff(s_fine)[None, :]
    cx, cy = np.cos(psi), np.sin(psi)
    x = np.concatenate([np.zeros((psi.shape[0], 1)),
                        np.cumsum(0.5 * (cx[:, 1:] + cx[:, :-1]) * ds, axis=1)], axis=1)
    y = np.concatenate([np.zeros((psi.shape[0], 1)),
                        np.cumsum(0.5 * (cy[:, 1:] + cy[:, :-1]) * ds, axis=1)], axis=1)
    return np.stack([x + origin[:, :1], y + origin[:, 1:2]], axis=2)


@dataclass(frozen=True)
class SyntheticRecording:
    """A synthetic recording and its ground truth.

    Attributes
    ----------
    recording : Recording
        What a tracker would deliver (noisy, with missing points).
    time_s : ndarray, shape (T,)
    s_um : ndarray, shape (N,)
        True arclength of each output point.
    midlines_true_um : ndarray, shape (T, N, 2)
        Noise-free midlines at ``s_um``.
    truth : dict of ndarray, shape (T,)
        ``c0_per_um, c1_per_um, c2_per_um, phi_rad, rotation_hz, body_angle_rad``.
    beat : SyntheticBeat
    tether_um : ndarray, shape (2,)
    head_um : ndarray, shape (T, 2)
        Head centre (midway between tether and first flagellar point).
    """

    recording: Recording
    time_s: np.ndarray
    s_um: np.ndarray
    midlines_true_um: np.ndarray
    truth: dict = field(repr=False)
    beat: SyntheticBeat = field(default_factory=SyntheticBeat)
    tether_um: np.ndarray = field(default_factory=lambda: np.zeros(2))
    head_um: np.ndarray | None = None


def synthetic_recording(
    beat: SyntheticBeat | None = None,
    *,
    duration_s: float = 10.0,
    fps: float = 500.0,
    point_spacing_um: float = 0.9,
    noise_um: float = 0.0,
    tip_missing_max_points: int = 0,
    dropout_fraction: float = 0.0,
    tether_um: tuple[float, float] = (0.0, 0.0),
    fine_step_um: float = 0.05,
    seed: int | None = 0,
) -> SyntheticRecording:
    """Make a tethered-sperm recording with known harmonics and rotation.

    Parameters
    ----------
    beat : SyntheticBeat, optional
        The prescribed beat; defaults to :class:`SyntheticBeat()`.
    duration_s : float
        Length of the recording in s.
    fps : float
        Frame rate in Hz.
    point_spacing_um : float
        Arclength spacing of the output midline points, µm.
    noise_um : float
        Standard deviation of Gaussian tracking noise on each coordinate, µm.
    tip_missing_max_points : int
        Per frame, a random number in [0, this] of points is cut from the tip.
    dropout_fraction : float
        Fraction of interior points (not the first) randomly set to NaN.
    tether_um : (float, float)
        Tether point, µm.
    fine_step_um : float
        Integration step of the shape, µm.
    seed : int or None
        Seed of the random generator (noise, missing points).

    Returns
    -------
    SyntheticRecording
    """
    beat = beat or SyntheticBeat()
    if duration_s <= 0 or fps <= 0:
        raise ParameterError(f"duration_s and fps must be > 0, got {duration_s}, {fps}")
    rng = np.random.default_rng(seed)
    n_t = int(round(duration_s * fps))
    t = np.arange(n_t) / fps
    n_fine = int(np.ceil(beat.length_um / fine_step_um)) + 1
    s_fine = np.linspace(0.0, beat.length_um, n_fine)
    s_out = np.arange(0.0, beat.length_um + 1e-9, point_spacing_um)

    omega = _eval(beat.rotation_hz, t)
    # body angle: exact integral of Ω where Ω is constant, trapezoid otherwise (fine at fps)
    body = beat.body_angle0_rad + 2 * np.pi * np.concatenate(
        [[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) / fps)]
    )
    tether = np.asarray(tether_um, dtype=float)
    axis = np.stack([np.cos(body), np.sin(body)], axis=1)
    origin = tether[None, :] + beat.head_offset_um * axis
    head = tether[None, :] + 0.5 * beat.head_offset_um * axis

    # integrate in chunks to bound memory for long recordings
    true = np.empty((n_t, len(s_out), 2))
    chunk = max(1, 2_000_000 // n_fine)
    for a in range(0, n_t, chunk):
        b = min(n_t, a + chunk)
        ang = _tangent_angle(s_fine, t[a:b], beat)
        pos = shapes_from_curvature(ang, s_fine, origin[a:b], body[a:b])
        true[a:b, :, 0] = np.stack([np.interp(s_out, s_fine, p) for p in pos[:, :, 0]])
        true[a:b, :, 1] = np.stack([np.interp(s_out, s_fine, p) for p in pos[:, :, 1]])

    obs = true + (rng.normal(0.0, noise_um, true.shape) if noise_um > 0 else 0.0)
    if tip_missing_max_points > 0:
        cut = rng.integers(0, tip_missing_max_points + 1, n_t)
        idx = np.arange(len(s_out))[None, :]
        obs[idx >= (len(s_out) - cut)[:, None]] = np.nan
    if dropout_fraction > 0:
        drop = rng.random((n_t, len(s_out))) < dropout_fraction
        drop[:, 0] = False
        obs[drop] = np.nan

    truth = {
        "c0_per_um": _eval(beat.c0_per_um, t),
        "c1_per_um": _eval(beat.c1_per_um, t),
        "c2_per_um": _eval(beat.c2_per_um, t),
        "phi_rad": _eval(beat.phi_rad, t),
        "rotation_hz": omega,
        "body_angle_rad": body,
    }
    rec = Recording(
        fps=fps, midlines_um=obs, head_um=head, tether_um=tether, source="<synthetic>",
        meta={"synthetic": True},
    )
    return SyntheticRecording(
        recording=rec, time_s=t, s_um=s_out, midlines_true_um=true, truth=truth, beat=beat,
        tether_um=tether, head_um=head,
    )


def chirped_kymograph(
    *,
    duration_s: float,
    fps: float,
    f_start_hz: float,
    f_end_hz: float,
    s_um: np.ndarray,
    c1_per_um: float = 0.10,
    c2_per_um: float = 0.03,
    wavelength1_um: float = 44.0,
    wavelength2_um: float = 22.0,
    phi_rad: float = 1.0,
    c0_per_um: float = 0.004,
    noise_per_um: float = 0.0,
    seed: int | None = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """A curvature kymograph whose beat rate drifts linearly, with its true beat phase.

    C(s, t) = C0 + C1 cos(k1 s − θ(t)) + C2 cos(k2 s − 2θ(t) + φ) + noise, with
    θ(t) = 2π (f_a t + (f_b − f_a) t² / 2T): the rate θ'/2π runs from ``f_start_hz`` at
    t = 0 to ``f_end_hz`` at t = T (the beat of issue 14's real cell slows 19.5 → 15.5 Hz).

    Parameters
    ----------
    duration_s, fps : float
        Length (s) and frame rate (Hz).
    f_start_hz, f_end_hz : float
        Beat rate at the start and the end, Hz.
    s_um : ndarray, shape (M,), µm
        Arclengths.
    c1_per_um, c2_per_um, c0_per_um : float
        Amplitudes, 1/µm.
    wavelength1_um, wavelength2_um : float
        Wavelength of each harmonic, µm (k_n = 2π/λ_n).
    phi_rad : float
        Phase of the second harmonic at s = 0, rad.
    noise_per_um : float
        Standard deviation of white noise added to every value, 1/µm.
    seed : int or None
        Seed of the noise.

    Returns
    -------
    curvature_per_um : ndarray, shape (T, M)
    phase_rad : ndarray, shape (T,)
        θ(t), rad.
    """
    n_t = int(round(duration_s * fps))
    t = np.arange(n_t) / fps
    total = n_t / fps
    theta = 2 * np.pi * (f_start_hz * t + (f_end_hz - f_start_hz) * t**2 / (2 * total))
    s = np.asarray(s_um, dtype=float)[None, :]
    k1, k2 = 2 * np.pi / wavelength1_um, 2 * np.pi / wavelength2_um
    th = theta[:, None]
    c = c0_per_um + c1_per_um * np.cos(k1 * s - th) + c2_per_um * np.cos(k2 * s - 2 * th + phi_rad)
    if noise_per_um > 0:
        c = c + np.random.default_rng(seed).normal(0.0, noise_per_um, c.shape)
    return c, theta


@dataclass(frozen=True)
class PhaseLockedCell:
    """A tethered cell whose beat is a slow part, a first and a second harmonic, each with
    its own wavenumber, turning at the rotation that the torque balance gives its shapes.

    Attributes
    ----------
    recording : Recording
        Lab-frame midlines (tether at the origin), µm.
    phase_rad : ndarray, shape (T,)
        The true beat phase θ(t), rad.
    beat_frequency_hz : float
        (θ(T) − θ(0)) / (2π T), Hz.
    rotation_by_bands_hz : dict of str -> float
        Torque-balance rotation of the shapes generated from the slow part "0", the first
        "1" and the second harmonic "2" alone and in every combination (keys as
        ``summary.json`` ``rotation_by_harmonic``; "all" = "0,1,2"), each computed on the
        generated components directly (no band decomposition), ∫Ω dt over the whole beats
        of ``truth_frames`` (cut at the fractional frames where they end), Hz.
    omega_t_hz : ndarray, shape (T,)
        The cell's instantaneous rotation (the balance on its shapes), Hz.
    truth_frames : slice
        Frames over which ``rotation_by_bands_hz`` is averaged (whole beats, 2 trimmed).
    omega_by_bands_t_hz : dict of str -> ndarray, shape (T,)
        Instantaneous Ω(t) of each band set (two frames at each end repeated), Hz: average
        it over any stretch of whole beats.
    """

    recording: Recording
    phase_rad: np.ndarray
    beat_frequency_hz: float
    rotation_by_bands_hz: dict
    omega_t_hz: np.ndarray
    truth_frames: slice
    omega_by_bands_t_hz: dict = field(default_factory=dict)


def _band_angles(s: np.ndarray, theta: np.ndarray, t: np.ndarray, *, c0, c1, c2, psi2, k1,
                 k2, junction) -> dict[str, np.ndarray]:
    """ψ(s, t) of each band, ∫0^s C ds' in closed form (+ the junction angle in band 0)."""
    ss = s[None, :]
    th = theta[:, None]
    a2 = _eval(c2, t)[:, None]
    p2 = _eval(psi2, t)[:, None]
    return {
        "0": _eval(junction, t)[:, None] + _eval(c0, t)[:, None] * ss + 0.0 * th,
        "1": c1 * (np.sin(k1 * ss - th) + np.sin(th)) / k1,
        "2": a2 * (np.sin(k2 * ss - 2 * th + p2) - np.sin(p2 - 2 * th)) / k2,
    }


def _body_shapes(psi: np.ndarray, s_fine: np.ndarray, arm_um: float, every: int) -> np.ndarray:
    """Body-frame points (first at (arm, 0)) from ψ on a fine grid, sampled every ``every``."""
    n = psi.shape[0]
    pts = shapes_from_curvature(psi, s_fine, np.tile([arm_um, 0.0], (n, 1)), np.zeros(n))
    return pts[:, ::every]


def phase_locked_cell(
    *,
    duration_s: float = 4.0,
    fps: float = 500.0,
    f_start_hz: float = 19.0,
    f_end_hz: float = 17.0,
    c0_per_um: TimeFunction = 0.0,
    c1_per_um: float = 0.08,
    c2_per_um: TimeFunction = 0.025,
    psi2_rad: TimeFunction = 1.0,
    wavelength1_um: float = 44.0,
    wavelength2_um: float = 22.0,
    junction_rad: TimeFunction = 0.15,
    head_offset_um: float = 8.0,
    length_um: float = 36.0,
    point_spacing_um: float = 0.9,
    noise_um: float = 0.0,
    seed: int | None = 0,
) -> PhaseLockedCell:
    """Make a tethered cell of known beat phase, rotation and rotation by harmonic.

    Tangent angle from the body axis: ψ(s, t) = ψ_j + C0 s + ∫0^s [C1 cos(k1 s' − θ)
    + C2(t) cos(k2 s' − 2θ + ψ2(t))] ds', θ(t) a linear chirp from ``f_start_hz`` to
    ``f_end_hz``; the flagellum starts ``head_offset_um`` from the tether on the body axis.
    The body turns at Ω(t) = T/D of the instantaneous RFT torque balance on its shapes
    (:func:`flagella.theory.balance.torque_balance_midlines`, default drag), so that the
    measured rotation, the balance on the shapes and Ω(t) agree by construction; the
    rotation of each band set is that balance on the shapes built from those terms alone.

    Parameters
    ----------
    duration_s, fps : float
        Length (s) and frame rate (Hz).
    f_start_hz, f_end_hz : float
        Beat rate at the start and the end, Hz.
    c0_per_um : float or callable of t (s)
        Mean curvature, 1/µm, may drift.
    c1_per_um : float
        First-harmonic amplitude, 1/µm.
    c2_per_um, psi2_rad : float or callable of t (s)
        Second-harmonic amplitude (1/µm) and phase at s = 0 (rad), may drift.
    wavelength1_um, wavelength2_um : float
        Each harmonic's wavelength, µm.
    junction_rad : float or callable of t (s)
        Angle between the body axis and the first tangent, rad (part of the slow band),
        may drift.
    head_offset_um : float
        Tether → first point, µm.
    length_um : float
        Flagellum, µm.
    point_spacing_um : float
        Output point spacing, µm.
    noise_um : float
        Gaussian noise on each output coordinate, µm.
    seed : int or None
    """
    from flagella.theory.balance import EDGE_FRAMES as E
    from flagella.theory.balance import torque_balance_midlines

    n_t = int(round(duration_s * fps))
    t = np.arange(n_t) / fps
    total = n_t / fps
    theta = 2 * np.pi * (f_start_hz * t + (f_end_hz - f_start_hz) * t**2 / (2 * total))
    every = max(1, int(round(point_spacing_um / 0.05)))
    step = point_spacing_um / every
    n_fine = int(np.floor(length_um / step + 1e-9)) + 1
    s_fine = np.arange(n_fine) * step
    comp = _band_angles(s_fine, theta, t, c0=c0_per_um, c1=c1_per_um, c2=c2_per_um,
                        psi2=psi2_rad, k1=2 * np.pi / wavelength1_um,
                        k2=2 * np.pi / wavelength2_um, junction=junction_rad)
    # the truth: ∫Ω dt over whole beats (θ − θ(E) a multiple of 2π), trapezoid cut at the
    # fractional frames of the crossings; Ω(t) on frames E … T − 1 − E
    th_in = theta[E:-E]
    n_beats = int(np.floor((th_in[-1] - th_in[0]) / (2 * np.pi)))
    idx = np.arange(len(th_in), dtype=float)
    t_end = float(np.interp(th_in[0] + 2 * np.pi * n_beats, th_in, idx))
    frames = slice(E, E + int(np.floor(t_end)) + 1)
    rot, om_t = {}, {}
    for key in ("0", "1", "2", "0,1", "0,2", "1,2", "0,1,2"):
        psi = sum(comp[b] for b in key.split(","))
        om = torque_balance_midlines(_body_shapes(psi, s_fine, head_offset_um, every),
                                     fps=fps).omega_t_hz
        cum = np.concatenate([[0.0], np.cumsum(0.5 * (om[1:] + om[:-1]))])
        rot[key] = float(np.interp(t_end, idx, cum) / t_end)
        om_t[key] = np.concatenate([np.full(E, om[0]), om, np.full(E, om[-1])])
    rot["0,1,2,3"] = rot["all"] = rot["0,1,2"]
    om_t["0,1,2,3"] = om_t["all"] = om_t["0,1,2"]
    body_pts = _body_shapes(comp["0"] + comp["1"] + comp["2"], s_fine, head_offset_um, every)
    om = torque_balance_midlines(body_pts, fps=fps).omega_t_hz
    omega = np.concatenate([np.full(E, om[0]), om, np.full(E, om[-1])])
    beta = 2 * np.pi * np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) / fps)])
    cb, sb = np.cos(beta)[:, None], np.sin(beta)[:, None]
    lab = np.stack([cb * body_pts[..., 0] - sb * body_pts[..., 1],
                    sb * body_pts[..., 0] + cb * body_pts[..., 1]], axis=2)
    if noise_um > 0:
        lab = lab + np.random.default_rng(seed).normal(0.0, noise_um, lab.shape)
    rec = Recording(fps=fps, midlines_um=lab, tether_um=np.zeros(2), source="<phase-locked>",
                    meta={"synthetic": True})
    return PhaseLockedCell(
        recording=rec, phase_rad=theta,
        beat_frequency_hz=float((theta[-1] - theta[0]) * fps / (2 * np.pi * (n_t - 1))),
        rotation_by_bands_hz=rot, omega_t_hz=omega, truth_frames=frames,
        omega_by_bands_t_hz=om_t)
