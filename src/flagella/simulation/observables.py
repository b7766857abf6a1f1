"""Observables of a simulated filament, computed from uniformly sampled states.

Every average runs over a whole number of beats after the transient (the *window*), so the
periodic trapezoid rule on the uniform samples is spectrally accurate.

* Rotation velocity Ω (Hz, counter-clockwise positive): slope of the unwrapped angle of the
  tether→centroid chord across the window (for a free swimmer the centroid→head chord, i.e.
  the body's turning rate). At steady state every body-fixed direction turns at the same mean
  rate, so the choice of chord does not matter over whole beats.
* Mean curvature ⟨C⟩(s) (1/µm) at the joints, and its arclength average over the filament.
* Harmonic amplitudes C1(s), C2(s) of the curvature at f0 and 2 f0 (1/µm).
* Power per length (fW/µm) from the time integrals accumulated inside the integrators:
  dissipated P_d(s) = ⟨v·Γv⟩/b (eq. S18, positive), its normal and tangential parts (Suppl.
  Fig. 9), generated P_g(s) = ⟨T ∂t C⟩ (eq. S19) = ⟨T_j dθ_j/dt⟩/b, exactly the power of the
  applied active forces.
* Free swimming: beat-averaged head path, swimming speed (µm/s) and path curvature (1/µm,
  positive when the path turns counter-clockwise).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flagella.simulation.model import Model, curvature

__all__ = [
    "Observables",
    "rotation_angle",
    "unwrap_angle",
    "beat_frequency",
    "harmonic_amplitudes",
    "beat_averaged_path",
    "path_curvature",
]


@dataclass
class Observables:
    """Measured quantities of one run (see module docstring for definitions).

    Attributes
    ----------
    window_s : (float, float), s
        Start and end of the averaging window.
    n_beats : int
        Beats in the window.
    rotation_hz : float, Hz
        Ω about the tether (tethered) or the body turning rate (free), CCW positive.
    mean_curvature_per_um : float, 1/µm
        Arclength average of ⟨C⟩(s) over the joints.
    beat_frequency_hz : float, Hz
        Peak of the curvature spectrum at s ≈ 0.6 L.
    s_joint_um : ndarray, shape (N−2,), µm
    mean_curvature_profile : ndarray, shape (N−2,), 1/µm
    c1_profile, c2_profile : ndarray, shape (N−2,), 1/µm
        Curvature amplitudes at f0 and 2 f0.
    s_bead_um : ndarray, shape (N,), µm
    p_dissipated : ndarray, shape (N,), fW/µm
    p_dissipated_normal, p_dissipated_tangential : ndarray, shape (N,), fW/µm
    p_generated : ndarray, shape (N,), fW/µm
        Zero at the two end beads (no joint there).
    power_generated_fw, power_dissipated_fw : float, fW
        Filament totals (head drag included in the dissipation).
    elastic_power_fw : float, fW
        (ΔU + ΔK)/Δt over the window (kinetic part only for the inertial integrator).
    energy_balance_rel : float
        (P_g − P_d − dE/dt) / P_g: the residual of the energy balance.
    speed_um_per_s, path_curvature_per_um : float
        Free swimming only (NaN when tethered).
    path_um : ndarray, shape (B, 2), µm
        Beat-averaged head positions (free swimming; empty when tethered).
    path_time_s : ndarray, shape (B,), s
    """

    window_s: tuple[float, float]
    n_beats: int
    rotation_hz: float
    mean_curvature_per_um: float
    beat_frequency_hz: float
    s_joint_um: np.ndarray
    mean_curvature_profile: np.ndarray
    c1_profile: np.ndarray
    c2_profile: np.ndarray
    s_bead_um: np.ndarray
    p_dissipated: np.ndarray
    p_dissipated_normal: np.ndarray
    p_dissipated_tangential: np.ndarray
    p_generated: np.ndarray
    power_generated_fw: float
    power_dissipated_fw: float
    elastic_power_fw: float
    energy_balance_rel: float
    speed_um_per_s: float = float("nan")
    path_curvature_per_um: float = float("nan")
    path_um: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))
    path_time_s: np.ndarray = field(default_factory=lambda: np.empty(0))

    def scalars(self) -> dict[str, float]:
        """The scalar observables as a flat dict (for summaries and sweep tables)."""
        return {
            "rotation_hz": self.rotation_hz,
            "mean_curvature_per_um": self.mean_curvature_per_um,
            "beat_frequency_hz": self.beat_frequency_hz,
            "power_generated_fw": self.power_generated_fw,
            "power_dissipated_fw": self.power_dissipated_fw,
            "elastic_power_fw": self.elastic_power_fw,
            "energy_balance_rel": self.energy_balance_rel,
            "speed_um_per_s": self.speed_um_per_s,
            "path_curvature_per_um": self.path_curvature_per_um,
            "n_beats_averaged": self.n_beats,
        }


def rotation_angle(beads: np.ndarray, anchor: np.ndarray, *, free: bool) -> np.ndarray:
    """Body angle (rad, wrapped) of each state; beads shape (..., N, 2).

    Tethered: angle of the anchor → centroid chord. Free: angle of the centroid → head chord.
    """
    c = beads.mean(axis=-2)
    d = beads[..., 0, :] - c if free else c - anchor
    return np.arctan2(d[..., 1], d[..., 0])


def unwrap_angle(a: np.ndarray) -> np.ndarray:
    """Unwrap a sampled angle (samples must be closer than π apart)."""
    return np.unwrap(a)


def beat_frequency(c: np.ndarray, dt: float) -> float:
    """Dominant frequency (Hz) of a sampled signal by a zero-padded FFT peak.

    Parameters
    ----------
    c : ndarray, shape (K,)
        Signal at uniform spacing ``dt`` (s).
    """
    c = np.asarray(c, float) - np.mean(c)
    n = len(c)
    if n < 4 or not np.any(c):
        return float("nan")
    pad = 16 * n
    spec = np.abs(np.fft.rfft(c * np.hanning(n), pad))
    i = int(np.argmax(spec[1:])) + 1
    if 1 <= i < len(spec) - 1:
        a, b, g = spec[i - 1], spec[i], spec[i + 1]
        den = a - 2 * b + g
        i = i + (0.5 * (a - g) / den if den != 0 else 0.0)
    return float(i / (pad * dt))


def harmonic_amplitudes(c: np.ndarray, t: np.ndarray, f0: float) -> tuple[np.ndarray, ...]:
    """Amplitudes of the curvature at f0 and 2 f0 from samples over whole beats.

    Parameters
    ----------
    c : ndarray, shape (K, M), 1/µm
        Curvature samples (periodic window, the endpoint excluded).
    t : ndarray, shape (K,), s
    f0 : float, Hz

    Returns
    -------
    c1, c2 : ndarray, shape (M,), 1/µm
    """
    w = 2 * np.pi * f0
    e1 = np.exp(1j * w * t)[:, None]
    a1 = 2 * np.mean(c * e1, axis=0)
    a2 = 2 * np.mean(c * e1**2, axis=0)
    return np.abs(a1), np.abs(a2)


def beat_averaged_path(head: np.ndarray, samples_per_beat: int) -> np.ndarray:
    """Mean head position over each beat; head shape (K, 2) with K = B·samples_per_beat."""
    b = head.shape[0] // samples_per_beat
    return head[: b * samples_per_beat].reshape(b, samples_per_beat, 2).mean(axis=1)


def path_curvature(path: np.ndarray) -> tuple[float, float]:
    """Mean signed curvature (1/µm) and length (µm) of a polyline path (B, 2).

    Curvature = total turning of the step directions / total length between the first and
    last step midpoints; CCW positive.
    """
    d = np.diff(path, axis=0)
    if len(d) < 2:
        return float("nan"), float(np.sum(np.linalg.norm(d, axis=1)))
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    step = np.linalg.norm(d, axis=1)
    length_mid = np.sum(step[1:-1]) + 0.5 * (step[0] + step[-1])
    return float((ang[-1] - ang[0]) / length_mid), float(np.sum(step))


def compute_observables(
    model: Model, *, samples_t: np.ndarray, samples_x: np.ndarray, samples_per_beat: int,
    acc: np.ndarray, window: tuple[float, float], n_beats: int, energy_change: float,
) -> Observables:
    """Assemble :class:`Observables` from window samples and power integrals.

    Parameters
    ----------
    samples_t : ndarray, shape (K + 1,), s
        Uniform times from window start to end (both included).
    samples_x : ndarray, shape (K + 1, N, 2), µm
    acc : ndarray, shape (4, N)
        Time integrals over the window of the power densities (fW·s per bead/joint).
    energy_change : float, nN·µm
        Elastic (+ kinetic) energy at window end minus start.
    """
    t0, t1 = window
    dur = t1 - t0
    b0 = model.b0
    prm = model.params
    alpha = unwrap_angle(rotation_angle(samples_x, model.anchor, free=model.free))
    rot = float((alpha[-1] - alpha[0]) / (2 * np.pi * dur))
    per = samples_x[:-1]  # periodic samples: drop the endpoint
    tt = samples_t[:-1]
    c = curvature(per, b0)
    cmean = c.mean(axis=0)
    c1, c2 = harmonic_amplitudes(c, tt, prm.beat_hz)
    j = int(np.argmin(np.abs(model.joint_s_um - 0.6 * prm.length_um)))
    fbeat = beat_frequency(c[:, j], tt[1] - tt[0])
    pd = acc[0] / dur / b0
    pg = acc[1] / dur / b0
    pg_tot = float(acc[1].sum() / dur)
    pd_tot = float(acc[0].sum() / dur)
    de = energy_change / dur
    bal = (pg_tot - pd_tot - de) / pg_tot if pg_tot != 0 else float("nan")
    obs = Observables(
        window_s=(float(t0), float(t1)), n_beats=int(n_beats), rotation_hz=rot,
        mean_curvature_per_um=float(cmean.mean()), beat_frequency_hz=fbeat,
        s_joint_um=model.joint_s_um.copy(), mean_curvature_profile=cmean, c1_profile=c1,
        c2_profile=c2, s_bead_um=model.s_um.copy(), p_dissipated=pd,
        p_dissipated_normal=acc[2] / dur / b0, p_dissipated_tangential=acc[3] / dur / b0,
        p_generated=pg, power_generated_fw=pg_tot, power_dissipated_fw=pd_tot,
        elastic_power_fw=float(de), energy_balance_rel=float(bal),
    )
    if model.free:
        path = beat_averaged_path(per[:, 0, :], samples_per_beat)
        pt = beat_averaged_path(np.stack([tt, tt], axis=1), samples_per_beat)[:, 0]
        curv, length = path_curvature(path)
        obs.path_um = path
        obs.path_time_s = pt
        obs.speed_um_per_s = (float(length / (pt[-1] - pt[0])) if len(pt) > 1
                              else float("nan"))
        obs.path_curvature_per_um = curv
    return obs
