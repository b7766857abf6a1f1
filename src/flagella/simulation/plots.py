"""Figures of a simulation run (matplotlib, Agg backend), in the style of the paper's Fig. 4."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from flagella.io.atomic import atomic_path
from flagella.simulation.model import curvature
from flagella.simulation.result import SimulationResult

__all__ = ["write_figures", "plot_beat", "plot_power", "plot_trajectory", "plot_kymograph",
           "SIM_FIGURES"]


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, bbox_inches="tight")
    _plt().close(fig)
    return path


def _last_beat(result: SimulationResult, dt_s: float) -> np.ndarray:
    """Indices of frames of the last full beat, every ``dt_s`` seconds."""
    done = np.flatnonzero(np.isfinite(result.beads_um).all(axis=(1, 2)))
    t = result.time_s[done]
    period = 1.0 / result.params.beat_hz
    t_end = t[-1]
    sel = done[t >= t_end - period + 1e-12]
    stride = max(1, int(round(dt_s * result.fps)))
    return sel[::stride]


def plot_beat(result: SimulationResult):
    """Fig. 4a (stroboscope, Δt = 2 ms, lab frame) and Fig. 4b (midpiece aligned, Δt = 4 ms,
    tip trajectory in red) over the last simulated beat."""
    plt = _plt()
    # constrained layout keeps the two-line suptitle clear of the panel titles (issue 11)
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2), layout="constrained")
    model = result.model
    k_mid = int(np.searchsorted(model.s_um, result.params.inactive_um))
    k_mid = min(max(k_mid, 1), model.n - 1)
    for ax, dt, aligned in ((axes[0], 2e-3, False), (axes[1], 4e-3, True)):
        idx = _last_beat(result, dt)
        for j, f in enumerate(idx):
            x = result.beads_um[f]
            if aligned:
                d = x[k_mid] - x[0]
                a = -np.arctan2(d[1], d[0])
                rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
                x = (x - x[0]) @ rot.T
            alpha = 0.25 + 0.75 * (j + 1) / len(idx)
            ax.plot(x[:, 0], x[:, 1], "-", color="tab:blue", alpha=alpha, lw=1.2)
        if aligned:
            # full-resolution tip path in the aligned frame
            idx_all = _last_beat(result, 1.0 / result.fps)
            tp = []
            for f in idx_all:
                x = result.beads_um[f]
                d = x[k_mid] - x[0]
                a = -np.arctan2(d[1], d[0])
                rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
                tp.append(((x - x[0]) @ rot.T)[-1])
            tp = np.array(tp)
            ax.plot(tp[:, 0], tp[:, 1], "-", color="tab:red", lw=2.5, label="tip")
            ax.legend(loc="upper left", fontsize=8)
            ax.set_title(f"midpiece aligned, Δt = 4 ms (T2/T1 = {result.params.torque_ratio:.2f})")
        else:
            if not result.free:
                ax.plot(*model.anchor, "ko", ms=5)
            ax.set_title("stroboscope, Δt = 2 ms (last beat)")
        ax.set_aspect("equal")
        ax.set_xlabel("x (µm)")
        ax.set_ylabel("y (µm)")
    fig.suptitle(_title(result), fontsize=9)
    return fig


def _title(result: SimulationResult) -> str:
    """The parameters with their units (dimensionless ones: λ/L and the ratio T2/T1)."""
    p = result.params
    s = (f"κ = {p.kappa:g} nN·µm², T1 = {p.T1:g} nN·µm, T2 = {p.T2:g} nN·µm, "
         f"ψ = {p.psi:.3g} rad, f0 = {p.beat_hz:g} Hz, L = {p.length_um:g} µm, "
         f"λ/L = {p.wavelength_over_length:g}")
    o = result.observables
    d = result.discretisation_info()
    s += f"\n{d['mode']} discretisation, {d['n_segments']} segments"
    if o is not None:
        s += f"; Ω = {o.rotation_hz:.4g} Hz, ⟨C⟩ = {o.mean_curvature_per_um:.3g} 1/µm"
    return s


def plot_power(result: SimulationResult):
    """Fig. 4f: dissipated P_d(s) and generated P_g(s) (fW/µm); Suppl. Fig. 9: P_d split."""
    plt = _plt()
    o = result.observables
    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    s = o.s_bead_um
    sl = slice(0 if result.free else 1, None)  # the tethered bead's drag is not the flagellum's
    ax.plot(s[sl], o.p_dissipated[sl], "-o", ms=3, color="tab:blue", label="$P_d$ dissipated")
    ax.plot(s[1:-1], o.p_generated[1:-1], "-o", ms=3, color="tab:red", label="$P_g$ generated")
    ax.plot(s[sl], o.p_dissipated_normal[sl], "--", color="tab:blue", lw=1,
            label="$P_d$ normal part")
    ax.plot(s[sl], o.p_dissipated_tangential[sl], ":", color="tab:blue", lw=1,
            label="$P_d$ tangential part")
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_xlabel("arclength s (µm)")
    ax.set_ylabel("power per length (fW/µm)")
    ax.set_title(f"generated {o.power_generated_fw:.4g} fW, dissipated "
                 f"{o.power_dissipated_fw:.4g} fW (balance {o.energy_balance_rel:+.1e})",
                 fontsize=9)
    ax.legend(fontsize=8)
    return fig


def plot_kymograph(result: SimulationResult, beats: float = 5.0):
    """Curvature kymograph C(s, t) of the last ``beats`` beats (1/µm)."""
    plt = _plt()
    done = np.flatnonzero(np.isfinite(result.beads_um).all(axis=(1, 2)))
    t = result.time_s[done]
    sel = done[t >= t[-1] - beats / result.params.beat_hz]
    c = curvature(result.beads_um[sel], result.model.b0)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    vmax = float(np.nanmax(np.abs(c))) or 1.0
    im = ax.imshow(c.T, aspect="auto", origin="lower", cmap="RdBu_r", vmin=-vmax, vmax=vmax,
                   extent=[result.time_s[sel[0]], result.time_s[sel[-1]],
                           result.model.joint_s_um[0], result.model.joint_s_um[-1]])
    fig.colorbar(im, ax=ax, label="curvature C (1/µm)")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("arclength s (µm)")
    ax.set_title(f"Curvature kymograph, last {beats:g} beats", fontsize=9)
    return fig


def _rotation_angle_deg(result: SimulationResult, frames: np.ndarray) -> np.ndarray:
    """Orientation of the midpiece (tether to the end of the inactive part) per frame, deg,
    unwrapped: the cell's rotation angle about its tether (counter-clockwise +)."""
    model = result.model
    k_mid = int(np.searchsorted(model.s_um, result.params.inactive_um))
    k_mid = min(max(k_mid, 1), model.n - 1)
    d = result.beads_um[frames, k_mid] - result.beads_um[frames, 0]
    return np.degrees(np.unwrap(np.arctan2(d[:, 1], d[:, 0])))


def _plot_tethered_trajectory(result: SimulationResult):
    """A tethered cell's trajectory: its tip's path about the tether over the whole run
    (coloured by time, within the circle of radius L the tip can reach) and the rotation
    angle θ(t) of its midpiece, beat by beat and averaged over each beat, with the mean
    rotation velocity Ω of the averaged beats."""
    plt = _plt()
    fig, (ax, ang) = plt.subplots(1, 2, figsize=(11, 5.2), layout="constrained")
    done = np.flatnonzero(np.isfinite(result.beads_um).all(axis=(1, 2)))
    t = result.time_s[done]
    tip = result.beads_um[done, -1, :]
    sc = ax.scatter(tip[:, 0], tip[:, 1], c=t, cmap="viridis", s=2, label="tip, every frame")
    anchor = np.asarray(result.model.anchor, dtype=float)
    ax.plot(*anchor, "k+", ms=12, mew=2, label="tether")
    reach = 1.08 * float(result.params.length_um)
    ax.set_xlim(anchor[0] - reach, anchor[0] + reach)
    ax.set_ylim(anchor[1] - reach, anchor[1] + reach)
    fig.colorbar(sc, ax=ax, label="time (s)", shrink=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (µm)")
    ax.set_ylabel("y (µm)")
    ax.set_title("path of the tip about the tether", fontsize=9)
    theta = _rotation_angle_deg(result, done)
    theta = theta - theta[0]
    ang.plot(t, theta, color="tab:blue", lw=0.6, alpha=0.6,
             label="midpiece orientation θ(t)")
    per = max(1, int(round(result.fps / result.params.beat_hz)))
    if len(theta) > per:
        avg = np.convolve(theta, np.ones(per) / per, mode="valid")
        t_avg = np.convolve(t, np.ones(per) / per, mode="valid")
        ang.plot(t_avg, avg, color="tab:blue", lw=2, label="θ averaged over each beat")
        o = result.observables
        if o is not None:
            w0, w1 = o.window_s
            tw = np.array([max(w0, t_avg[0]), min(w1, t_avg[-1])])
            if tw[1] > tw[0]:
                th0 = float(np.interp(tw[0], t_avg, avg))
                ang.plot(tw, th0 + 360.0 * o.rotation_hz * (tw - tw[0]), "k--", lw=1,
                         label=f"mean rotation Ω = {o.rotation_hz:.4g} Hz")
    ang.set_xlabel("time (s)")
    ang.set_ylabel("rotation angle θ − θ(0) (deg, counter-clockwise +)")
    ang.set_title("rotation about the tether", fontsize=9)
    handles = [h for a in (ax, ang) for h in a.get_legend_handles_labels()[0]]
    fig.legend(handles=handles, loc="outside lower center", ncol=5, fontsize=8,
               frameon=False)
    fig.suptitle(_title(result), fontsize=9)
    return fig


def plot_trajectory(result: SimulationResult):
    """Fig. 4e: head path of the free swimmer, beat-averaged path coloured by ψ(t); for a
    tethered cell its tip's path about the tether and its rotation angle θ(t)."""
    if not result.free:
        return _plot_tethered_trajectory(result)
    plt = _plt()
    done = np.isfinite(result.beads_um).all(axis=(1, 2))
    head = result.beads_um[done, 0, :]
    span = np.ptp(head, axis=0) if len(head) else np.ones(2)
    aspect = float(span[1] / max(span[0], 1e-9))  # the path's own shape sets the height
    fig, ax = plt.subplots(figsize=(7, float(np.clip(5.5 * aspect, 2.2, 6.0)) + 1.4),
                           layout="constrained")
    ax.plot(head[:, 0], head[:, 1], "-", color="0.75", lw=0.5, label="head, every frame")
    o = result.observables
    if o is not None and len(o.path_um) > 1:
        psi = (result.params.psi + result.params.psi_rate * o.path_time_s) % (2 * np.pi)
        sc = ax.scatter(o.path_um[:, 0], o.path_um[:, 1], c=psi, cmap="hsv", vmin=0,
                        vmax=2 * np.pi, s=6, label="beat-averaged path")
        fig.colorbar(sc, ax=ax, label="ψ (rad)", shrink=0.9)
        ax.set_title(f"speed {o.speed_um_per_s:.3g} µm/s, path curvature "
                     f"{o.path_curvature_per_um:.3g} 1/µm", fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlabel("x (µm)")
    ax.set_ylabel("y (µm)")
    fig.legend(handles=ax.get_legend_handles_labels()[0], loc="outside lower center", ncol=2,
               fontsize=8, frameon=False)
    return fig


#: The figures of a run: (file stem, function, whether it applies to a result). Every one
#: is written by :func:`write_figures` (and checked by tests/report/test_figures_journal.py).
SIM_FIGURES = (
    ("beat", plot_beat, lambda r: True),
    ("kymograph", plot_kymograph, lambda r: True),
    ("power", plot_power, lambda r: r.observables is not None),
    ("trajectory", plot_trajectory, lambda r: True),
)


def write_figures(result: SimulationResult, out: Path) -> dict[str, Path]:
    """Write the figures that apply to ``result`` (:data:`SIM_FIGURES`); returns their paths
    (``fig_<stem>``)."""
    return {f"fig_{stem}": _save(fn(result), out / f"{stem}.png")
            for stem, fn, applies in SIM_FIGURES if applies(result)}
