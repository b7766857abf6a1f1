"""The fit's objective: whitened residuals of a model evaluation against the targets.

Residuals (docs/fitting.md, "Targets and weights"): the aligned principal modes, C1(s)
relative, C2/C1(s), the local phase of the second harmonic (rad, wrapped), the mean
curvature C0(s) (1/µm; the slow part), the mean junction angle (rad; the first tracked
segment against the head axis, when positions are tracked) and the mean rotation Ω (Hz,
always last), whitened by the
targets' covariance: the block bootstrap of
:func:`~flagella.fitting.targets.bootstrap_deviations` plus a model tolerance
(:data:`FLOORS`), so that χ² counts standard deviations and, for Gaussian targets,
χ² = −2 log L + const (what the information criterion of
:mod:`~flagella.fitting.selection` uses).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import cholesky, solve_triangular

from flagella.fitting.targets import WaveformTargets, align_modes

__all__ = ["FLOORS", "PROFILE_FLOOR_CORRELATION", "Objective", "rotation_tolerance_hz", "wrap"]

#: Model tolerance added to the bootstrap variance (mode entries, C1 relative, C2/C1,
#: phase rad, C0 1/µm, Ω Hz and relative, junction angle rad).
FLOORS = {"mode": 0.01, "mode3": 0.02, "c1": 0.02, "r21": 0.02, "phi": 0.1, "c0": 0.002,
          "rotation_hz": 0.02, "rotation_rel": 0.05, "junction": 0.03}
#: Correlation of the tolerance between the arclengths of one profile.
PROFILE_FLOOR_CORRELATION = 0.5


def rotation_tolerance_hz(rotation_hz: float) -> float:
    """Model tolerance of the mean rotation Ω, Hz: the larger of the absolute and the
    relative floor of :data:`FLOORS`.

    (Not widened by the gap between the measured Ω and the torque balance on the tracked
    shapes: on a simulated filament, whose drag law is the model's, that balance gives
    178 % of the true Ω, because the untracked base and the head are not in the shapes, so
    the gap is not an error of the drag law that the fit could allow for.)
    """
    return float(max(FLOORS["rotation_hz"], FLOORS["rotation_rel"] * abs(rotation_hz)))


def wrap(a):
    """Angles wrapped to (−π, π], rad."""
    return np.angle(np.exp(1j * np.asarray(a)))


class Objective:
    """Whitened residuals of a model evaluation against the measured targets."""

    def __init__(self, m: WaveformTargets, boot: dict, rotation_hz: float | None,
                 comps: tuple[str, ...], *, junction_rad: float | None = None):
        self.m, self.rot, self.comps = m, rotation_hz, comps
        self.junction = junction_rad
        n_m = m.modes.shape[1]
        n_s = m.modes.shape[0]
        samples, self.sizes = [], {}
        p = len(m.s_profile_um)
        rho = PROFILE_FLOOR_CORRELATION
        prof = rho * np.ones((p, p)) + (1 - rho) * np.eye(p)
        blocks = []
        for c in comps:
            if c == "modes":
                f = np.concatenate([np.full(n_s, FLOORS["mode"] if j < 2 else FLOORS["mode3"])
                                    for j in range(n_m)])
                blocks.append(np.diag(f**2))
            elif c == "junction":
                blocks.append(np.array([[FLOORS["junction"] ** 2]]))
            elif c == "rotation":
                f = rotation_tolerance_hz(rotation_hz)
                blocks.append(np.array([[f**2]]))
            else:
                f = FLOORS[c]
                blocks.append(f**2 * prof)
            samples.append(boot[c])
            self.sizes[c] = blocks[-1].shape[0]
        dim = sum(self.sizes.values())
        floor_cov = np.zeros((dim, dim))
        i = 0
        for b in blocks:
            floor_cov[i:i + len(b), i:i + len(b)] = b
            i += len(b)
        x = np.concatenate(samples, axis=1)
        boot_cov = np.cov(x, rowvar=False) if len(x) > 2 else np.zeros((dim, dim))
        self.cov = boot_cov + floor_cov
        self.chol = cholesky(self.cov, lower=True)

    def raw(self, e: dict) -> dict | None:
        """Unwhitened residual parts of an evaluation (None if it failed)."""
        if "error" in e:
            return None
        m = self.m
        out = {}
        if "modes" in self.comps:
            out["modes"] = (align_modes(m.modes, m.s_um, e["modes"], e["s_um"])
                            - m.modes).ravel()
        if "c1" in self.comps:
            out["c1"] = e["c1"] / m.c1_per_um - 1
        if "r21" in self.comps:
            out["r21"] = e["c2"] / e["c1"] - m.c2_over_c1
        if "phi" in self.comps:
            out["phi"] = wrap(e["phase"] - m.local_phase_rad)
        if "c0" in self.comps:
            out["c0"] = e["c0"] - m.c0_profile_per_um
        if "junction" in self.comps:
            out["junction"] = np.array([e["junction_rad"] - self.junction])
        if "rotation" in self.comps:
            out["rotation"] = np.array([e["rotation_hz"] - self.rot])
        return out

    def __call__(self, e: dict) -> np.ndarray | None:
        parts = self.raw(e)
        if parts is None:
            return None
        r = np.concatenate([parts[c] for c in self.comps])
        if not np.all(np.isfinite(r)):
            return None
        return solve_triangular(self.chol, r, lower=True)

    def chi2_by_target(self, e: dict) -> dict:
        """χ² per target with the other targets' correlations ignored, and its size."""
        parts = self.raw(e)
        out = {}
        i = 0
        for c in self.comps:
            n = self.sizes[c]
            sub = self.cov[i:i + n, i:i + n]
            v = parts[c]
            out[c] = (float(v @ np.linalg.solve(sub, v)), n)
            i += n
        return out
