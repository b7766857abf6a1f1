"""The built-in demonstration recording of ``flagella demo``.

A tethered cell whose second harmonic waxes and wanes (C2(t)), whose phase drifts (φ(t))
and whose mean curvature oscillates slowly (C0(t)). It turns about its tether with the
rotation velocity that resistive-force theory predicts for its waveform, linearised in C2
and C0 (the regime of eq. 4 and S15):

    Ω(t) = C2(t) [a sin φ(t) + b cos φ(t)] + h C0(t),

with a, b, h from the instantaneous torque balance of the head-clamped beat
(:func:`flagella.theory.torque_balance_small_curvature`, the estimate the filament
simulation confirms) at the demo's C1, λ, L and beat frequency, with the flagellum clamped
the head's 5 µm from the tether, as in its midlines. So the analysis of the
demo should find measured and predicted (``balance``) rotation in agreement, and a high
correlation R of Ω with C2 sin(φ + φ0).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from flagella.synthetic.waveforms import SyntheticBeat, SyntheticRecording, synthetic_recording

__all__ = ["demo_beat", "demo_recording"]

_C1, _LAMBDA, _L, _F0 = 0.10, 45.0, 40.0, 19.7
#: The flagellum starts this far from the tether (SyntheticBeat's head + neck), µm: the
#: balance that sets the demo's rotation has the same lever arm as its midlines.
_HEAD_OFFSET_UM = SyntheticBeat.head_offset_um


@lru_cache(maxsize=1)
def rotation_coefficients() -> tuple[float, float, float]:
    """(a, b, h) of Ω = C2 (a sin φ + b cos φ) + h C0, in Hz·µm, from the torque balance."""
    from flagella.theory import torque_balance_small_curvature

    ref = 0.01

    def om(c2: float, phi: float, c0: float = 0.0) -> float:
        return torque_balance_small_curvature(
            c1_per_um=_C1, c2_per_um=c2, phi_rad=phi, c0_per_um=c0, wavelength_um=_LAMBDA,
            length_um=_L, beat_hz=_F0, head_offset_um=_HEAD_OFFSET_UM).rotation_hz

    return om(ref, np.pi / 2) / ref, om(ref, 0.0) / ref, om(0.0, 0.0, ref) / ref


def _c2(t):
    return 0.03 * (1 + 0.5 * np.sin(2 * np.pi * t / 9.0))


def _phi(t):
    return 0.3 + 0.8 * np.sin(2 * np.pi * t / 13.0)


def _c0(t):
    return 0.0015 * np.cos(2 * np.pi * t / 17.0)


def _rotation(t):
    a, b, h = rotation_coefficients()
    return _c2(t) * (a * np.sin(_phi(t)) + b * np.cos(_phi(t))) + h * _c0(t)


def demo_beat() -> SyntheticBeat:
    """The demo's prescribed beat (19.7 Hz, C1 = 0.1 1/µm, λ = 45 µm, L = 40 µm)."""
    return SyntheticBeat(beat_hz=_F0, c1_per_um=_C1, wavelength_um=_LAMBDA, length_um=_L,
                         c2_per_um=_c2, phi_rad=_phi, rotation_hz=_rotation, c0_per_um=_c0)


def demo_recording(*, duration_s: float = 20.0, seed: int = 1) -> SyntheticRecording:
    """The demo's midlines: 500 frames/s, 0.9 µm points, 0.02 µm noise, ragged tips."""
    return synthetic_recording(demo_beat(), duration_s=duration_s, fps=500.0,
                               point_spacing_um=0.9, noise_um=0.02,
                               tip_missing_max_points=3, seed=seed)
