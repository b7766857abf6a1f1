"""Figures of a fit: Suppl. Fig. 6 (rotation angle and eigenmodes, experiment vs model)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from flagella.fitting.fit import modes_on_range  # noqa: E402

__all__ = ["fig_fit_modes", "fig_fit_rotation"]


def fig_fit_modes(exp, fit):
    """Suppl. Fig. 6b: the first two modes of the recording and of the fitted model."""
    s = exp.kymograph.s_um
    ge = exp.modes.modes[:, :2]
    a = fit.final_analysis
    gs, ss = modes_on_range(a.kymograph.curvature_per_um, a.kymograph.s_um, s[0], s[-1])
    gs_i = np.stack([np.interp(s, ss, gs[:, k]) for k in range(2)], axis=1)
    u, _, vt = np.linalg.svd(gs_i.T @ ge)
    gs_i = gs_i @ (u @ vt)
    fig, ax = plt.subplots(figsize=(7, 3.2), constrained_layout=True)
    for k, col in ((0, "#1f77b4"), (1, "#d62728")):
        ax.plot(s, ge[:, k], color=col, label=f"Γ{k + 1} recording")
        ax.plot(s, gs_i[:, k], color=col, ls="--", label=f"Γ{k + 1} model")
    ax.set_xlabel("arclength s (µm)")
    ax.set_ylabel("Γn(s)")
    ax.set_title(f"Eigenmodes, recording vs fitted model (Suppl. Fig. 6b); distance "
                 f"{fit.achieved['mode_distance']:.3f}", fontsize=10)
    ax.legend(fontsize=7, ncol=2)
    return fig


def fig_fit_rotation(exp, fit):
    """Suppl. Fig. 6a: rotation angle of the recording and Ω of the model."""
    if exp.rotation_angle_rad is None:
        return None
    t = exp.time_s
    fig, ax = plt.subplots(figsize=(7, 3.2), constrained_layout=True)
    a0 = exp.rotation_angle_rad - exp.rotation_angle_rad[0]
    ax.plot(t, np.degrees(a0), color="#1f77b4", label="recording")
    ax.plot(t, np.degrees(2 * np.pi * fit.achieved["rotation_hz"] * t), color="#2ca02c",
            ls="--", label=f"model, Ω = {fit.achieved['rotation_hz']:.3f} Hz")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("rotation angle (deg)")
    ax.set_title("Rotation angle (Suppl. Fig. 6a)", fontsize=10)
    ax.legend(fontsize=8)
    return fig
