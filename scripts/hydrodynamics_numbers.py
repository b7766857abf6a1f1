"""The numbers of docs/hydrodynamics.md (issue 15, item 4): what nonlocal drag changes.

    python scripts/hydrodynamics_numbers.py --out /tmp/hydro.json [--skip-sim] [--beats 60]

1. The real tethered cell with positions (Skeletonexpnt002Cell1_first_half, 500 fps): the
   torque balance on its tracked shapes with RFT (the paper's drag; slender-body drag for
   a = 0.2 µm), free-space regularised Stokeslets, and the wall at h = 1, 2, 5 µm, without
   and with a human head (4.5 × 3 × 1 µm ellipsoid ending at the first tracked point),
   against the measured rotation.
2. The kymograph-only cells: midlines rebuilt from the curvature (head clamped on the body
   axis, points 0.9 µm apart, the flagellum starting 8 µm from the pivot as in cell 002;
   the source's sign negated): the same balances (no measured rotation to compare with).
3. The paper's Fig. 4a cell (simulation defaults) simulated with each drag: Ω, ⟨C⟩, their
   error estimates, P_d(s) towards the tip, and the curvature's second-harmonic phase φ
   measured by the analysis against the active moment's ψ.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from pathlib import Path

import numpy as np

DATA = Path(os.environ.get("FLAGELLA_DATA")
     or Path(__file__).resolve().parents[1] / ".." / "shared" / "data") / "human_tethered"
MODES = [("rft", None), ("stokeslet", None), ("wall", 1.0), ("wall", 2.0), ("wall", 5.0)]


def _balances(fn, *, mu_drag):
    """Ω (Hz) of each drag model, without and with the head; fn(mode, hydro, head, drag)."""
    from flagella.theory import Drag
    from flagella.theory.slender_body import sbt_drag
    from flagella.theory.stokeslets import DEFAULT_HYDRO

    out = {}
    for head in (False, True):
        tag = "head" if head else "no_head"
        row = {"rft_paper_drag": fn("rft", DEFAULT_HYDRO, head, Drag())}
        row["rft_sbt_drag"] = fn("rft", DEFAULT_HYDRO, head, sbt_drag(
            radius_um=0.2, wavelength_um=mu_drag, mu=DEFAULT_HYDRO.mu))
        for mode, h in MODES[1:]:
            hyd = DEFAULT_HYDRO if h is None else DEFAULT_HYDRO.replace(height_um=h)
            row[mode if h is None else f"wall_h{h:g}"] = fn(mode, hyd, head, Drag())
        out[tag] = row
    return out


def real_cell() -> dict:
    from flagella.analysis.pipeline import analyze
    from flagella.io.midlines import read_xyz
    from flagella.theory.head import HeadParams
    from flagella.theory.nonlocal_balance import torque_balance_midlines_nonlocal

    rec = read_xyz(DATA / "Skeletonexpnt002Cell1_first_half" / "trajectory.xyz")
    rec = dataclasses.replace(rec, fps=500.0)
    res = analyze(rec)
    s = res.summary
    pts, tether, f0 = res.kymograph.points_um, res.tether_um, s["beat_frequency_hz"]
    phase = res.beat.phase_rad  # whole beats of the beat phase, as balance_midlines
    arm = float(np.median(np.linalg.norm(pts[:, 0] - np.asarray(tether), axis=1)))
    head = HeadParams(offset_um=max(arm - 2.25, 0.0))

    def fn(mode, hyd, with_head, drag):
        t0 = time.process_time()
        om = torque_balance_midlines_nonlocal(
            pts, fps=rec.fps, tether_um=tether, mode=mode, hydro=hyd, drag=drag, phase_rad=phase,
            head=head if with_head else None).rotation_hz
        fn.cpu[f"{mode}_{hyd.height_um}_{with_head}"] = time.process_time() - t0
        return om

    fn.cpu = {}
    out = _balances(fn, mu_drag=s["wavelength_um"])
    return dict(measured_rotation_hz=s["rotation_hz"], frames=int(pts.shape[0]),
                points=int(pts.shape[1]), beat_hz=f0, wavelength_um=s["wavelength_um"],
                arm_um=arm, head_offset_um=head.offset_um,
                balance_midlines_summary=s["predicted_rotation_hz"].get("balance_midlines"),
                balances=out, cpu_s=fn.cpu)


def _rebuilt(curv: np.ndarray, *, fps: float, ds: float = 0.9, offset: float = 8.0):
    """Body-frame positions and velocities from a curvature kymograph (see module doc)."""
    c = -curv  # the source's sign convention is opposite
    psi = np.concatenate([np.zeros((len(c), 1)),
                          np.cumsum(0.5 * (c[:, 1:] + c[:, :-1]) * ds, axis=1)], axis=1)
    mid = 0.5 * (psi[:, 1:] + psi[:, :-1])
    x = np.concatenate([np.zeros((len(c), 1)), np.cumsum(np.cos(mid) * ds, axis=1)], axis=1)
    y = np.concatenate([np.zeros((len(c), 1)), np.cumsum(np.sin(mid) * ds, axis=1)], axis=1)
    r = np.stack([x + offset, y], axis=-1)
    v = np.zeros_like(r)
    v[2:-2] = (8.0 * (r[3:-1] - r[1:-3]) - (r[4:] - r[:-4])) * (fps / 12.0)
    return r[2:-2], v[2:-2]


def kymograph_cells(n_frames: int = 2000) -> dict:
    from flagella.analysis.spectral import fundamental_frequency
    from flagella.theory.head import HeadParams
    from flagella.theory.nonlocal_balance import torque_balance_nonlocal

    out = {}
    for name in ("Skeletonexpnt004Cell1", "Skeletonexpnt006Cell1", "Skeletonexpnt006Cell2Small"):
        curv = np.load(DATA / name / "curvature.npy")[: n_frames + 4]
        f0 = float(fundamental_frequency(-curv, fps=500.0))
        r, v = _rebuilt(curv, fps=500.0)
        nb = int(len(r) * f0 / 500.0)
        keep = int(round(nb * 500.0 / f0))
        r, v = r[:keep], v[:keep]
        seg = np.linalg.norm(np.diff(r, axis=1), axis=2)
        w = np.zeros(r.shape[:2])
        w[:, :-1] += seg / 2
        w[:, 1:] += seg / 2
        tan = np.gradient(r, axis=1)
        tan /= np.linalg.norm(tan, axis=2, keepdims=True)
        head = HeadParams(offset_um=8.0 - 2.25)

        def fn(mode, hyd, with_head, drag, r=r, v=v, tan=tan, w=w, head=head):
            return torque_balance_nonlocal(r, v, mode=mode, hydro=hyd, drag=drag, tan=tan,
                                           weights_um=w, head=head if with_head else None
                                           ).rotation_hz

        out[name] = dict(beat_hz=f0, frames=int(len(r)), balances=_balances(fn, mu_drag=35.0))
    return out


def fig4a(beats: int) -> dict:
    from flagella.analysis.pipeline import analyze
    from flagella.io.recording import Recording
    from flagella.simulation import FilamentParams, SimOptions, simulate
    from flagella.simulation.output import analysis_midlines

    p = FilamentParams()
    out = {}
    for mode, h in MODES:
        o = SimOptions(hydrodynamics=mode, height_um=h or 2.0)
        t0 = time.process_time()
        r = simulate(p, duration_s=beats / p.beat_hz, options=o)
        cpu = time.process_time() - t0
        ob = r.observables
        disc = r.discretisation_info()
        s = ob.s_bead_um
        pd = {f"{x:g}": float(np.interp(x, s, ob.p_dissipated)) for x in (10, 25, 35, 40)}
        mids = analysis_midlines(r.beads_um, r.model.b0)
        ok = np.isfinite(mids).all(axis=(1, 2))
        rec = Recording(fps=r.fps, midlines_um=mids[ok], tether_um=np.zeros(2),
                        source=f"fig4a-{mode}-{h}")
        an = analyze(rec).summary
        out[mode if h is None else f"wall_h{h:g}"] = dict(
            rotation_hz=ob.rotation_hz, mean_curvature_per_um=ob.mean_curvature_per_um,
            rotation_rel_error_estimate=disc.get("rotation_rel_error_estimate"),
            mean_curvature_rel_error_estimate=disc.get("mean_curvature_rel_error_estimate"),
            energy_balance_rel=ob.energy_balance_rel, p_dissipated_fW_per_um=pd,
            p_total_fW=float(np.trapezoid(ob.p_dissipated, s)),
            phi_rad=an["second_harmonic"]["phase_rad"], psi_rad=p.psi,
            c1_per_um=an["first_harmonic_amplitude_per_um"],
            c2_per_um=an["second_harmonic"]["amplitude_per_um"], cpu_s=cpu,
            beats=r.simulated_beats, warnings=r.warnings)
        print(mode, h, out[mode if h is None else f"wall_h{h:g}"], flush=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--skip-sim", action="store_true")
    ap.add_argument("--beats", type=int, default=60)
    a = ap.parse_args()
    res = {"real_cell": real_cell()}
    print(json.dumps(res["real_cell"], indent=1, default=float), flush=True)
    res["kymograph_cells"] = kymograph_cells()
    print(json.dumps(res["kymograph_cells"], indent=1, default=float), flush=True)
    if not a.skip_sim:
        res["fig4a"] = fig4a(a.beats)
    Path(a.out).write_text(json.dumps(res, indent=1, default=float))
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
