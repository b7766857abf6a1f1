"""Benchmark of the nonlocal hydrodynamics (issue 15), on one core.

Run: ``.venv/bin/python benchmarks/bench_hydro.py`` (or ``benchmarks/run.py hydro``).
Targets: the prescribed-shape nonlocal balance of a 2,000-frame recording in < 10 s; the
nonlocal tethered filament at >= 5 beats/s at the default resolution. CPU time
(``time.process_time``) and wall time are printed with the load average: the machine is
shared, so wall times are inflated.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core: BLAS single-threaded
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import time  # noqa: E402

import numpy as np  # noqa: E402

from flagella.simulation import FilamentParams, SimOptions, simulate  # noqa: E402
from flagella.synthetic.waveforms import SyntheticBeat, synthetic_recording  # noqa: E402
from flagella.theory.nonlocal_balance import torque_balance_midlines_nonlocal  # noqa: E402
from flagella.theory.stokeslets import HydroParams  # noqa: E402


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.process_time() - c, time.perf_counter() - w


def bench_balance(n_frames: int = 2000) -> dict:
    beat = SyntheticBeat(length_um=40.0, head_offset_um=5.0)
    rec = synthetic_recording(beat, duration_s=n_frames / 500.0, fps=500.0,
                              point_spacing_um=0.9)
    m = rec.recording.midlines_um
    m = m[:, np.isfinite(m).all(axis=(0, 2))]
    out = {}
    torque_balance_midlines_nonlocal(m[:20], fps=500.0, mode="wall")  # compile
    for mode in ("stokeslet", "wall"):
        res, cpu, wall = _timed(lambda mode=mode: torque_balance_midlines_nonlocal(
            m, fps=500.0, tether_um=rec.tether_um, mode=mode, beat_hz=beat.beat_hz,
            hydro=HydroParams(height_um=2.0)))
        out[mode] = dict(frames=len(m), points=m.shape[1], cpu_s=cpu, wall_s=wall,
                         rotation_hz=res.rotation_hz)
        print(f"balance {mode}: {len(m)} frames × {m.shape[1]} points: CPU {cpu:.2f} s, "
              f"wall {wall:.2f} s (target < 10 s)")
    return out


def bench_filament(beats: int = 12) -> dict:
    p = FilamentParams()
    simulate(p, duration_s=4 / p.beat_hz,
             options=SimOptions(hydrodynamics="wall", n_segments=8, error_estimate=False))
    out = {}
    for mode in ("rft", "stokeslet", "wall"):
        for est in (False, True):
            o = SimOptions(hydrodynamics=mode, error_estimate=est)
            r, cpu, wall = _timed(lambda o=o: simulate(p, duration_s=beats / p.beat_hz,
                                                       options=o))
            key = f"{mode}{'+companion' if est else ''}"
            out[key] = dict(beats_per_s_cpu=beats / cpu, beats_per_s_wall=beats / wall,
                            n_segments=r.discretisation_info()["n_segments"])
            print(f"filament {key}: {beats / cpu:.2f} beats/s CPU, {beats / wall:.2f} wall "
                  f"({out[key]['n_segments']} segments, 120 steps/beat; target >= 5)")
    return out


def bench_drag_step(n_segments: int = 98, repeats: int = 200) -> dict:
    """Per-step CPU ms of the nonlocal drag at ``n_segments``: the in-plane mobility
    assembly, the whole drag (assembly, LU, one solve, M = sym(JᵀC)) and the rest of the
    step (the Cholesky of the SBDF4 matrix); best of three."""
    from flagella.simulation import nonlocal_run as NL
    from flagella.simulation.converged import build_angle_model
    from flagella.theory.stokeslets import line_mobility_matrix

    p = FilamentParams()
    model = build_angle_model(p, free=False, nseg=n_segments)
    q = 0.6 * np.sin(np.linspace(0.0, 2 * np.pi, model.nq))
    x = NL._nodes(model, q)
    out = {}
    for mode in ("stokeslet", "wall"):
        hy = NL.hydro_for(p, SimOptions(hydrodynamics=mode))
        x3 = np.column_stack([x, np.full(len(x), hy.height_um)])
        drag = NL._Drag(model, q, mode=mode, hydro=hy)
        S = 25 / 12 * drag.M + 1e-3 * NL._stiffness(model)
        parts = {"mobility": lambda hy=hy, x3=x3, mode=mode: line_mobility_matrix(
                     x3, epsilon_um=hy.epsilon, mu=hy.mu, wall=mode == "wall",
                     c_res=hy.c_res, in_plane=True),
                 "drag": lambda hy=hy, mode=mode: NL._Drag(model, q, mode=mode, hydro=hy),
                 "cholesky": lambda S=S: NL._spd_solve(S.copy(), q)}
        res = {}
        for name, fn in parts.items():
            best = np.inf
            for _ in range(3):
                c = time.process_time()
                for _ in range(repeats):
                    fn()
                best = min(best, (time.process_time() - c) / repeats * 1e3)
            res[name] = best
        out[mode] = res
        print(f"drag step {mode}, {n_segments} segments: mobility {res['mobility']:.3f} ms, "
              f"whole drag {res['drag']:.3f} ms (LU + solve + products "
              f"{res['drag'] - res['mobility']:.3f}), Cholesky {res['cholesky']:.3f} ms")
    return out


def main() -> dict:
    print("load average:", os.getloadavg())
    res = {"balance": bench_balance(), "filament": bench_filament(),
           "drag_step": bench_drag_step()}
    print("load average:", os.getloadavg())
    return res


if __name__ == "__main__":
    main()
