"""Parameter sweeps of the paper's Fig. 4c, Fig. 4d and Suppl. Fig. 7 on dask.distributed.

Each sweep is a list of points (parameter changes to a base preset). Points run on a
``dask.distributed`` cluster: a ``LocalCluster`` of processes (one single-threaded worker per
core) by default, or an existing scheduler (``scheduler="tcp://host:8786"``). The client
writes one small JSON file per finished point (``points/<id>.json``, the id a hash of the
full parameters and run settings), so an interrupted sweep resumes: finished points are
skipped. At the end all points are gathered into one table (CSV) and one figure (PNG).

Sweeps (``points`` = N)
-----------------------
``fig4c``
    Ω/T* against λ/L ∈ [0.3, 1.5] (N values) at T* = 0.15 and 0.3 (Fig. 4a cell), and the
    inset Ω against T* ∈ [0, 0.3] (7 values) at λ/L = 0.65.
``fig4d``
    ⟨C⟩/T* against ψ ∈ [0, 2π) (N values) at T* = 0.15 and 0.3.
``suppfig7``
    Ω on the N × N grid T* ∈ [0, 0.3] × ψ ∈ [0, 2π), caption parameters f0 = 28 Hz,
    κ = 2.3 nN µm², λ/L = 0.6, T1 = 1.38 nN µm (see docs/simulation.md: with the moment
    coupling used here this T1 folds the chain; ``overrides={"T1": 0.69}`` runs the same grid
    at half the amplitude).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flagella.errors import ParameterError
from flagella.io.atomic import atomic_path, write_json
from flagella.simulation.params import FilamentParams, SimOptions, preset

__all__ = ["SWEEPS", "SweepSpec", "sweep_spec", "run_point", "run_sweep", "plot_sweep"]


@dataclass(frozen=True)
class SweepSpec:
    """A named sweep: base parameters and the list of per-point changes."""

    name: str
    base: FilamentParams
    points: tuple[dict[str, float], ...]
    description: str


def _tstar(base: FilamentParams, t: float) -> float:
    return float(t * base.T1)


def sweep_spec(name: str, *, points: int | None = None,
               overrides: dict[str, Any] | None = None) -> SweepSpec:
    """The :class:`SweepSpec` of a named sweep (``fig4c``, ``fig4d``, ``suppfig7``).

    Parameters
    ----------
    points : int, optional
        N, the resolution along the swept axis (defaults 13, 16 and 8).
    overrides : dict, optional
        :class:`FilamentParams` changes applied to the base before the sweep (e.g. T1).
    """
    if name not in SWEEPS:
        raise ParameterError(f"unknown sweep {name!r}; choose one of {', '.join(SWEEPS)}")
    n_default, base_name, desc = SWEEPS[name]
    n = int(points) if points is not None else n_default
    if n < 2:
        raise ParameterError(f"--points must be >= 2, got {points}")
    base = preset(base_name)
    if overrides:
        bad = set(overrides) - set(base.to_dict())
        if bad:
            raise ParameterError(f"unknown parameter(s) {', '.join(sorted(bad))} for a sweep")
        base = base.replace(**overrides)
    pts: list[dict[str, float]] = []
    if name == "fig4c":
        for ts in (0.15, 0.3):
            for lam in np.linspace(0.3, 1.5, n):
                pts.append({"wavelength_over_length": round(float(lam), 10),
                            "T2": _tstar(base, ts)})
        for ts in np.linspace(0.0, 0.3, 7):
            pts.append({"wavelength_over_length": 0.65, "T2": _tstar(base, float(ts))})
    elif name == "fig4d":
        for ts in (0.15, 0.3):
            for psi in np.linspace(0, 2 * np.pi, n, endpoint=False):
                pts.append({"psi": float(psi), "T2": _tstar(base, ts)})
    else:  # suppfig7
        for ts in np.linspace(0.0, 0.3, n):
            for psi in np.linspace(0, 2 * np.pi, n, endpoint=False):
                pts.append({"psi": float(psi), "T2": _tstar(base, float(ts))})
    # drop exact duplicates, keep order
    seen: set[str] = set()
    uniq = []
    for p in pts:
        key = json.dumps(p, sort_keys=True)
        if key not in seen:
            seen.add(key)
            uniq.append(p)
    return SweepSpec(name=name, base=base, points=tuple(uniq), description=desc)


#: name -> (default N, base preset, description)
SWEEPS: dict[str, tuple[int, str, str]] = {
    "fig4c": (13, "fig4a", "rotation velocity / T* against wavelength; inset Ω against T*"),
    "fig4d": (16, "fig4a", "mean curvature / T* against the torque phase ψ"),
    "suppfig7": (8, "suppfig7", "rotation velocity against T* and ψ"),
}


def _point_id(params: dict[str, float], beats: int, options: dict[str, Any]) -> str:
    blob = json.dumps({"p": params, "beats": beats, "o": options}, sort_keys=True)
    return hashlib.sha1(blob.encode()).hexdigest()[:16]


def run_point(params: dict[str, float], beats: int, options: dict[str, Any]) -> dict[str, Any]:
    """Simulate one sweep point (tethered, no frames kept) and return its table row.

    A failed point (blow-up) is a row with ``complete`` False and the ``error`` message.
    """
    from flagella.simulation.run import run_simulation

    prm = FilamentParams(**params)
    opts = SimOptions(**options)
    t0 = time.perf_counter()
    res = run_simulation(prm, duration_s=beats / prm.beat_hz, fps=prm.beat_hz,
                         options=opts, record_frames=False)
    row: dict[str, Any] = {"complete": res.complete, "error": res.error or ""}
    row.update({k: (float(v) if v is not None else math.nan)
                for k, v in prm.to_dict().items() if not isinstance(v, tuple)})
    row["T_star"] = prm.torque_ratio
    obs = res.observables.scalars() if res.observables is not None else {}
    for k in ("rotation_hz", "mean_curvature_per_um", "beat_frequency_hz",
              "power_generated_fw", "power_dissipated_fw", "energy_balance_rel"):
        row[k] = float(obs.get(k, math.nan))
    row["max_turning_angle_rad"] = res.extras.get("max_turning_angle_rad", math.nan)
    disc = res.discretisation_info()
    row["discretisation"] = disc["mode"]
    row["n_segments"] = disc["n_segments"]
    for k in ("rotation_rel_error_estimate", "mean_curvature_rel_error_estimate"):
        row[k] = math.nan if disc.get(k) is None else float(disc[k])
    row["beats"] = beats
    row["wall_time_s"] = time.perf_counter() - t0
    return row


_ROW_KEYS = ("complete", "error", "rotation_hz", "mean_curvature_per_um")


def _is_row(row: Any) -> bool:
    """A stored point file holds a finished row (a dict with the row's keys), not ``{}`` or
    ``[1, 2]`` left by a damaged write."""
    return isinstance(row, dict) and all(k in row for k in _ROW_KEYS)


def _run_batch(batch: list[tuple[str, dict, int, dict]]) -> list[tuple[str, dict]]:
    return [(pid, run_point(p, beats, o)) for pid, p, beats, o in batch]


def run_sweep(
    name: str,
    out_dir: str | os.PathLike,
    *,
    scheduler: str | None = None,
    points: int | None = None,
    beats: int = 30,
    n_workers: int | None = None,
    options: SimOptions | None = None,
    overrides: dict[str, Any] | None = None,
    progress: bool = True,
    figure: bool = True,
):
    """Run (or resume) a sweep and gather it into ``<name>.csv`` and ``<name>.png``.

    Parameters
    ----------
    name : {"fig4c", "fig4d", "suppfig7"}
    out_dir : path-like
        Output folder; ``points/`` inside it holds one JSON per finished point.
    scheduler : str, optional
        Address of a running dask scheduler; default: a LocalCluster of processes.
    points : int, optional
        Resolution N of the swept axis (see module docstring).
    beats : int
        Beats simulated per point (30; the first ``options.transient_beats`` not averaged).
    n_workers : int, optional
        LocalCluster workers (default: the number of cores).
    options : SimOptions, optional
        Integrator settings for every point.
    overrides : dict, optional
        Parameter changes to the sweep's base (e.g. ``{"T1": 0.69}``).

    Returns
    -------
    pandas.DataFrame
        One row per point, in sweep order.
    """
    import pandas as pd

    spec = sweep_spec(name, points=points, overrides=overrides)
    opts = options or SimOptions()
    if beats < opts.transient_beats + 1:
        raise ParameterError(
            f"--beats {beats} leaves no beat to average after transient_beats="
            f"{opts.transient_beats}; use --beats >= {opts.transient_beats + 1}"
        )
    opt_dict = {k: getattr(opts, k) for k in opts.__dataclass_fields__}
    out = Path(out_dir)
    pdir = out / "points"
    pdir.mkdir(parents=True, exist_ok=True)
    jobs = []
    for ch in spec.points:
        prm = spec.base.replace(**ch).to_dict()
        pid = _point_id(prm, beats, opt_dict)
        jobs.append((pid, prm))
    rows: dict[str, dict] = {}
    todo = []
    for pid, prm in jobs:
        f = pdir / f"{pid}.json"
        if f.exists():
            try:
                row = json.loads(f.read_text(encoding="utf-8"))
            except (json.JSONDecodeError, UnicodeDecodeError, OSError):
                row = None  # a damaged file: recompute the point
            if _is_row(row):
                rows[pid] = row
                continue
        todo.append((pid, prm, beats, opt_dict))
    t0 = time.perf_counter()
    write_json(out / "sweep.json", {"name": name, "status": "running", "n_points": len(jobs),
                                    "n_done": len(rows), "beats": beats,
                                    "base": spec.base.to_dict(), "options": opt_dict})
    if todo:
        _compute(todo, rows, pdir, scheduler=scheduler, n_workers=n_workers,
                 progress=progress, label=name)
    wall = time.perf_counter() - t0
    table = pd.DataFrame([{"point_id": pid, **rows[pid]} for pid, _ in jobs])
    csv = out / f"{name}.csv"
    with atomic_path(csv) as tmp:
        table.to_csv(tmp, index=False)
    if figure:
        plot_sweep(name, table, out / f"{name}.png")
    n_ok = int(table["complete"].sum())
    write_json(out / "sweep.json", {
        "name": name, "status": "complete", "description": spec.description,
        "n_points": len(jobs), "n_computed_now": len(todo), "n_resumed": len(jobs) - len(todo),
        "n_failed": len(jobs) - n_ok, "beats": beats, "wall_time_s": wall,
        "scheduler": scheduler or "LocalCluster", "base": spec.base.to_dict(),
        "options": opt_dict, "table": csv.name,
        "figure": f"{name}.png" if figure else None,
    })
    return table


def _compute(todo, rows, pdir: Path, *, scheduler, n_workers, progress, label) -> None:
    from dask.distributed import as_completed

    from flagella.distributed import dask_client

    with dask_client(scheduler=scheduler, n_workers=n_workers) as client:
        nw = max(1, len(client.scheduler_info().get("workers", {})) or (n_workers or 1))
        size = max(1, min(50, math.ceil(len(todo) / (4 * nw))))
        batches = [todo[i:i + size] for i in range(0, len(todo), size)]
        futures = client.map(_run_batch, batches, pure=False)
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(todo), unit="point", file=sys.stderr, desc=f"sweep {label}")
        for fut in as_completed(futures):
            for pid, row in fut.result():
                write_json(pdir / f"{pid}.json", row)
                rows[pid] = row
            if bar is not None:
                bar.update(len(fut.result()))
        if bar is not None:
            bar.close()


# ------------------------------------------------------------------------------- figures
def _legend(ax, size: int) -> None:
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=size)


def _subset(values: np.ndarray, k: int) -> set[float]:
    """At most ``k`` evenly spread members of ``values`` (for readable legends)."""
    if len(values) <= k:
        return set(values.tolist())
    idx = np.unique(np.round(np.linspace(0, len(values) - 1, k)).astype(int))
    return set(values[idx].tolist())


def plot_sweep(name: str, table, path: str | os.PathLike) -> Path:
    """Draw the sweep's figure (Fig. 4c, 4d or Suppl. Fig. 7 style) to ``path``."""
    fig = sweep_figure(name, table)
    import matplotlib.pyplot as plt

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


def sweep_figure(name: str, table):  # -> matplotlib.figure.Figure
    """The figure of :func:`plot_sweep`: the complete points of ``table`` drawn (Ω, ⟨C⟩ per
    T* against ψ, λ/L or T*), the number of failed points in a red title."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    ok = table[table["complete"].astype(bool)]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    if name == "fig4c":
        ax = axes[0]
        for ts, grp in ok[ok["wavelength_over_length"] != 0.65].groupby(ok["T_star"].round(4)):
            if ts == 0:
                continue
            g = grp.sort_values("wavelength_over_length")
            ax.plot(g["wavelength_over_length"], g["rotation_hz"] / ts, "o-",
                    label=f"T* = {ts:g}")
        ax.set_xlabel("λ / L")
        ax.set_ylabel("Ω / T* (Hz)")
        ax.set_title("Fig. 4c: rotation velocity / T* against wavelength")
        _legend(ax, 8)
        ax = axes[1]
        g = ok[np.isclose(ok["wavelength_over_length"], 0.65)].sort_values("T_star")
        ax.plot(g["T_star"], g["rotation_hz"], "o", label="simulation")
        if len(g) > 1:
            slope = np.sum(g["rotation_hz"] * g["T_star"]) / np.sum(g["T_star"] ** 2)
            ax.plot(g["T_star"], slope * g["T_star"], "-", label=f"Ω = {slope:.3g} Hz · T*")
        ax.set_xlabel("T* = T2/T1")
        ax.set_ylabel("Ω (Hz)")
        ax.set_title("inset: Ω against T* (λ/L = 0.65)")
        _legend(ax, 8)
    elif name == "fig4d":
        for ax, col, lab in ((axes[0], "mean_curvature_per_um", "⟨C⟩ / T* (1/µm)"),
                             (axes[1], "rotation_hz", "Ω / T* (Hz)")):
            for ts, g in ok.groupby(ok["T_star"].round(4)):
                g = g.sort_values("psi")
                ax.plot(g["psi"], g[col] / ts, "o-", label=f"T* = {ts:g}")
            ax.set_xlabel("ψ (rad)")
            ax.set_ylabel(lab)
            _legend(ax, 8)
        axes[0].set_title("Fig. 4d: mean curvature / T* against ψ")
        axes[1].set_title("rotation velocity / T* against ψ")
    else:
        ax = axes[0]
        psis = _subset(np.unique(ok["psi"].round(4)), 8)
        tss = _subset(np.unique(ok["T_star"].round(4)), 8)
        for psi, g in ok.groupby(ok["psi"].round(4)):
            if psi not in psis:
                continue
            g = g.sort_values("T_star")
            ax.plot(g["T_star"], g["rotation_hz"], "o-", ms=3, label=f"ψ = {psi:.2f}")
        ax.set_xlabel("T* = T2/T1")
        ax.set_ylabel("Ω (Hz)")
        ax.set_title("Suppl. Fig. 7: Ω against T*")
        _legend(ax, 7)
        ax = axes[1]
        for ts, g in ok.groupby(ok["T_star"].round(4)):
            if ts == 0 or ts not in tss:
                continue
            g = g.sort_values("psi")
            ax.plot(g["psi"], g["rotation_hz"], "o", ms=3, label=f"T* = {ts:.3g}")
            if len(g) >= 3:
                a = np.column_stack([np.ones(len(g)), np.sin(g["psi"]), np.cos(g["psi"])])
                c, *_ = np.linalg.lstsq(a, g["rotation_hz"].to_numpy(), rcond=None)
                pp = np.linspace(0, 2 * np.pi, 100)
                ax.plot(pp, c[0] + c[1] * np.sin(pp) + c[2] * np.cos(pp), "-", lw=0.8)
        ax.set_xlabel("ψ (rad)")
        ax.set_ylabel("Ω (Hz)")
        ax.set_title("Ω against ψ (lines: a + b sin ψ + c cos ψ)")
        _legend(ax, 7)
    n_fail = len(table) - len(ok)
    if n_fail:
        fig.suptitle(f"{n_fail} of {len(table)} points failed (see the 'error' column)",
                     color="tab:red", fontsize=9)
    return fig
