"""Synthetic tethered cells that do NOT share eq. S9's assumptions (test helper).

The second harmonic has its own wavenumber (and a curvature of its phase along s), both
amplitudes grow along s, the mean curvature varies along s. The shape is integrated from
the curvature on a fine grid (trapezoid), sampled every ``spacing_um``; Gaussian tracking
noise is added to the midline points (not to the curvature) and a random number of tip
points is dropped per frame. Independent of ``flagella.synthetic``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Truth:
    f0_hz: float = 21.3
    wavelength1_um: float = 30.0
    k2_over_k1: float = 1.0 / 0.6  # λ2 = 18 µm
    phase2_curv_per_um2: float = 0.0  # β in Φ2(s) = k2 s + β s² + φc
    phi_c_rad: float = 0.8
    c1_head_per_um: float = 0.07  # A1(s) = c1_head + c1_slope s
    c1_slope_per_um2: float = 0.002
    c2_head_per_um: float = 0.02
    c2_slope_per_um2: float = 0.0009
    c0_head_per_um: float = 0.006
    c0_slope_per_um2: float = -0.0001
    length_um: float = 38.0
    head_offset_um: float = 5.0
    rotation_hz: float = 0.25

    @property
    def k1(self) -> float:
        return 2 * np.pi / self.wavelength1_um

    @property
    def k2(self) -> float:
        return self.k1 * self.k2_over_k1

    def c1(self, s):
        return self.c1_head_per_um + self.c1_slope_per_um2 * np.asarray(s)

    def c2(self, s):
        return self.c2_head_per_um + self.c2_slope_per_um2 * np.asarray(s)

    def c0(self, s):
        return self.c0_head_per_um + self.c0_slope_per_um2 * np.asarray(s)

    def phase2(self, s):
        """Φ2(s), rad."""
        s = np.asarray(s)
        return self.k2 * s + self.phase2_curv_per_um2 * s**2 + self.phi_c_rad

    def phi(self, s):
        """The paper's φ at s (φ_local + k1 s = Φ2(s) − k1 s), wrapped, rad."""
        return float(np.angle(np.exp(1j * (self.phase2(s) - self.k1 * np.asarray(s)))))

    def wavelength2_um(self, s=None) -> float:
        """Wavelength of the second harmonic from its mean phase slope over [0, L]."""
        k = self.k2 + self.phase2_curv_per_um2 * self.length_um
        return 2 * np.pi / k

    def curvature(self, s, t):
        s = np.asarray(s)[None, :]
        tt = np.asarray(t)[:, None]
        w = 2 * np.pi * self.f0_hz
        return (self.c0(s) + self.c1(s) * np.cos(self.k1 * s - w * tt)
                + self.c2(s) * np.cos(self.phase2(s) - 2 * w * tt))


def midlines(truth: Truth, *, duration_s: float = 6.0, fps: float = 500.0,
             spacing_um: float = 0.9, noise_um: float = 0.0, tip_missing: int = 0,
             seed: int = 0, fine_um: float = 0.05) -> np.ndarray:
    """Tracked midlines (T, N, 2) µm of the truth, head first, tether at the origin."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s * fps))) / fps
    n_fine = int(round(truth.length_um / fine_um)) + 1
    s_f = np.linspace(0, truth.length_um, n_fine)
    step = int(round(spacing_um / fine_um))
    out = np.empty((len(t), len(s_f[::step]), 2))
    for a in range(0, len(t), 1000):
        tt = t[a:a + 1000]
        c = truth.curvature(s_f, tt)
        psi = np.concatenate([np.zeros((len(tt), 1)),
                              np.cumsum(0.5 * (c[:, 1:] + c[:, :-1]) * fine_um, axis=1)], axis=1)
        body = 0.3 + 2 * np.pi * truth.rotation_hz * tt
        psi = psi + body[:, None]
        x = np.concatenate([np.zeros((len(tt), 1)),
                            np.cumsum(0.5 * (np.cos(psi[:, 1:]) + np.cos(psi[:, :-1])) * fine_um,
                                      axis=1)], axis=1)
        y = np.concatenate([np.zeros((len(tt), 1)),
                            np.cumsum(0.5 * (np.sin(psi[:, 1:]) + np.sin(psi[:, :-1])) * fine_um,
                                      axis=1)], axis=1)
        x += truth.head_offset_um * np.cos(body)[:, None]
        y += truth.head_offset_um * np.sin(body)[:, None]
        out[a:a + 1000] = np.stack([x[:, ::step], y[:, ::step]], axis=2)
    out += rng.normal(0.0, noise_um, out.shape) if noise_um > 0 else 0.0
    if tip_missing:
        cut = rng.integers(0, tip_missing + 1, len(t))
        n = out.shape[1]
        for i in np.flatnonzero(cut):
            out[i, n - cut[i]:] = np.nan
    return out
