"""The built-in demonstration recording of ``flagella demo``.

A tethered cell whose second harmonic waxes and wanes (C2(t)) and whose phase drifts
(φ(t)); it turns about its tether with Ω(t) ∝ C2(t) sin φ(t), the relation the paper
finds (eq. 4, Fig. 3a). The gain makes Ω ≈ 0.3 Hz on average, as in Fig. 1b.
"""

from __future__ import annotations

import numpy as np

from flagella.synthetic.waveforms import SyntheticBeat, SyntheticRecording, synthetic_recording

__all__ = ["demo_beat", "demo_recording"]

#: Ω = DEMO_GAIN · C2 sin φ, in Hz per (1/µm).
DEMO_GAIN_HZ_UM = 12.0


def _c2(t):
    return 0.03 * (1 + 0.5 * np.sin(2 * np.pi * t / 9.0))


def _phi(t):
    return 1.2 + 0.5 * np.sin(2 * np.pi * t / 13.0)


def _rotation(t):
    return DEMO_GAIN_HZ_UM * _c2(t) * np.sin(_phi(t))


def demo_beat() -> SyntheticBeat:
    """The demo's prescribed beat (19.7 Hz, C1 = 0.1 1/µm, λ = 45 µm, L = 40 µm)."""
    return SyntheticBeat(c2_per_um=_c2, phi_rad=_phi, rotation_hz=_rotation,
                         c0_per_um=lambda t: 0.004 * np.cos(2 * np.pi * t / 17.0))


def demo_recording(*, duration_s: float = 20.0, seed: int = 1) -> SyntheticRecording:
    """The demo's midlines: 500 frames/s, 0.9 µm points, 0.02 µm noise, ragged tips."""
    return synthetic_recording(demo_beat(), duration_s=duration_s, fps=500.0,
                               point_spacing_um=0.9, noise_um=0.02,
                               tip_missing_max_points=3, seed=seed)
