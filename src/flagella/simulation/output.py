"""Write a simulation's results to a folder (atomically, one file at a time).

Files
-----
``summary.json``
    Scalars (``rotation_hz``, ``mean_curvature_per_um``, ``beat_frequency_hz``,
    ``power_generated_fw``, ``power_dissipated_fw``, ``integrator``, ``wall_time_s``,
    ``simulated_beats``, ...), ``complete`` and ``error``, the parameters and options.
``midlines.csv``
    The project's midline format (:func:`flagella.io.midlines.write_midline_csv`) at the run's
    frame rate: the bead chain resampled by a cubic spline (in the beads' rest arclength) to
    points ``spacing_um`` apart, starting ``spacing_um`` from the head (so that the
    tether → first-point vector the rotation analysis uses is never degenerate) and ending
    at the tip (a shorter last segment: the distal end carries most of the rotation's
    torque, and leaving out its last 0.5 µm cost 6 % of the balance's rotation), with
    ``head_x_um, head_y_um`` the tether point (tethered) or bead 0 (free). ``flagella analyze``
    reads it like a tracked recording.
``beads.npz``
    Raw bead positions ``beads_um`` (T, N, 2), ``time_s``, ``s_um``, ``fps``, ``tether_um``.
``power.csv``
    Profiles along s (µm): ``P_d``, its normal and tangential parts, ``P_g`` (fW/µm),
    ``mean_curvature_per_um``, ``c1_per_um``, ``c2_per_um``.
``path.csv`` (free swimming)
    Beat-averaged head path: ``time_s, x_um, y_um``.
``params.toml``
    The parameters and options used (``flagella simulate --config params.toml`` repeats the run).
Figures: ``beat.png`` (Fig. 4a/4b), ``power.png`` (Fig. 4f, Suppl. Fig. 9), ``kymograph.png``,
``trajectory.png`` (the tip's path and rotation angle of a tethered cell; Fig. 4e, free
swimming).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from flagella.io.atomic import atomic_path, write_json, write_text
from flagella.io.midlines import write_midline_csv
from flagella.simulation.params import params_to_toml
from flagella.simulation.result import SimulationResult

__all__ = ["analysis_midlines", "write_outputs", "write_running_marker"]


def analysis_midlines(
    beads_um: np.ndarray, b0: float, *, spacing_um: float = 0.9, start_um: float | None = None
) -> np.ndarray:
    """Resample bead chains to evenly spaced midline points (cubic spline in arclength).

    Parameters
    ----------
    beads_um : ndarray, shape (T, N, 2), µm
        Bead positions (NaN frames stay NaN).
    b0 : float, µm
        Rest bond length (the spline parameter is the rest arclength i·b0).
    spacing_um : float, µm
        Output spacing (0.9 µm, the paper's Δs).
    start_um : float, µm, optional
        Arclength of the first output point (default ``spacing_um``). The last point is
        the tip, however far it is beyond the last multiple of the spacing.

    Returns
    -------
    ndarray, shape (T, M, 2), µm
    """
    from scipy.interpolate import CubicSpline

    n = beads_um.shape[1]
    s = np.arange(n) * b0
    start = spacing_um if start_um is None else start_um
    s_out = np.arange(start, s[-1] + 1e-9, spacing_um)
    if s[-1] - s_out[-1] > 0.05 * spacing_um:
        s_out = np.append(s_out, s[-1])
    out = np.full((beads_um.shape[0], len(s_out), 2), np.nan)
    ok = np.isfinite(beads_um).all(axis=(1, 2))
    if ok.any():
        spl = CubicSpline(s, beads_um[ok], axis=1, bc_type="natural")
        out[ok] = spl(s_out)
    return out


def write_running_marker(out_dir: str | os.PathLike, info: dict) -> Path:
    """Write ``summary.json`` with ``complete: false`` before a run starts."""
    return write_json(Path(out_dir) / "summary.json",
                      {"complete": False, "status": "running", **info})


def write_outputs(
    result: SimulationResult, out_dir: str | os.PathLike, *, figures: bool = True,
    midline_spacing_um: float = 0.9,
) -> dict[str, Path]:
    """Write every output of ``result`` into ``out_dir`` (see module docstring).

    A failed run (``result.complete`` False) still gets its frames so far, its summary with
    ``complete: false`` and the error message; observables that need the averaging window
    are left out.

    Returns
    -------
    dict of str to Path
        The files written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, Path] = {}
    model = result.model
    done = np.isfinite(result.beads_um).all(axis=(1, 2))
    beads = result.beads_um[done]
    times = result.time_s[done]

    mids = analysis_midlines(beads, model.b0, spacing_um=midline_spacing_um)
    head = (np.broadcast_to(model.anchor, (len(beads), 2)) if not result.free
            else beads[:, 0, :])
    files["midlines"] = write_midline_csv(out / "midlines.csv", mids, fps=result.fps,
                                          head_um=np.array(head))
    with atomic_path(out / "beads.npz") as tmp, open(tmp, "wb") as fh:
        np.savez_compressed(fh, beads_um=beads, time_s=times, s_um=model.s_um,
                            fps=result.fps, tether_um=model.anchor, free=result.free)
    files["beads"] = out / "beads.npz"
    files["params"] = write_text(out / "params.toml",
                                 params_to_toml(result.params, result.options))
    obs = result.observables
    if obs is not None:
        files["power"] = _write_power_csv(out / "power.csv", result)
        if result.free and len(obs.path_um):
            lines = ["time_s,x_um,y_um"] + [
                f"{t:.6f},{p[0]:.6f},{p[1]:.6f}" for t, p in zip(obs.path_time_s, obs.path_um,
                                                               strict=True)]
            files["path"] = write_text(out / "path.csv", "\n".join(lines) + "\n")
    if figures and len(beads) > 1:
        from flagella.simulation import plots

        files.update(plots.write_figures(result, out))
    summary = result.summary()
    summary["status"] = "complete" if result.complete else "failed"
    summary["files"] = {k: v.name for k, v in files.items()}
    summary["midline_spacing_um"] = midline_spacing_um
    files["summary"] = write_json(out / "summary.json", summary)
    return files


def _write_power_csv(path: Path, result: SimulationResult) -> Path:
    obs = result.observables
    n = result.model.n
    cm = np.full(n, np.nan)
    c1 = np.full(n, np.nan)
    c2 = np.full(n, np.nan)
    cm[1:-1], c1[1:-1], c2[1:-1] = obs.mean_curvature_profile, obs.c1_profile, obs.c2_profile
    cols = {
        "s_um": obs.s_bead_um,
        "P_d_fW_per_um": obs.p_dissipated,
        "P_d_normal_fW_per_um": obs.p_dissipated_normal,
        "P_d_tangential_fW_per_um": obs.p_dissipated_tangential,
        "P_g_fW_per_um": obs.p_generated,
        "mean_curvature_per_um": cm,
        "c1_per_um": c1,
        "c2_per_um": c2,
    }
    header = ",".join(cols)
    table = np.column_stack(list(cols.values()))
    rows = [",".join("" if not np.isfinite(v) else f"{v:.8g}" for v in row) for row in table]
    text = f"# P_d: bead 0 includes the head drag; P_g is 0 at the two end beads\n{header}\n"
    return write_text(path, text + "\n".join(rows) + "\n")
