"""Benchmark of the analysis of a 3D free swimmer (issue 22).

Target: ``flagella.analyze`` of a 3D recording (beat plane, rolling, torsion, the whole 2D
analysis in the beat plane, the free-swimming block with CASA, paths and the RFT theory;
everything but the report) at >= 5,000 frames/s on one core. The recording: a synthetic
rolling free swimmer (a 45-µm flagellum, points 0.5 µm apart, 10,000 frames at 500
frames/s, tracking noise, missing distal points). Wall and CPU time (``time.process_time``)
are printed, with the stages' shares; on a shared machine the CPU time is the meaningful
one. Numba kernels are compiled before timing. Run: ``python benchmarks/bench_free_swimming.py``.
"""

from __future__ import annotations

import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")


def main() -> dict:
    from threadpoolctl import threadpool_limits

    import flagella
    from flagella.analysis.three_d import three_d_geometry
    from flagella.synthetic.free_swimming import FreeSwimmer, free_swimmer

    cell = FreeSwimmer(rolling_hz=9.5, tilt_deg=20.0, path_radius_um=150.0, wobble_um=1.0)
    rec = free_swimmer(cell, duration_s=20.0, noise_um=0.02, noise_z_um=0.06,
                       tip_missing_max_points=4, seed=0).recording
    n = rec.midlines_um.shape[0]
    with threadpool_limits(1):
        flagella.analyze(free_swimmer(cell, duration_s=1.0).recording)  # warm-up
        wall, cpu, geo = [], [], []
        for _ in range(3):
            t0, c0 = time.perf_counter(), time.process_time()
            flagella.analyze(rec)
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            c0 = time.process_time()
            three_d_geometry(rec)
            geo.append(time.process_time() - c0)
    out = {"frames": n, "points": rec.midlines_um.shape[1], "analysis_s": min(wall),
           "analysis_cpu_s": min(cpu), "geometry_cpu_s": min(geo),
           "frames_per_s": n / min(wall), "frames_per_cpu_s": n / min(cpu)}
    print(f"3D free swimmer {n} frames x {out['points']} points (1 core): wall "
          f"{min(wall):.2f} s = {n / min(wall):,.0f} frames/s; CPU {min(cpu):.2f} s = "
          f"{n / min(cpu):,.0f} frames/s (target >= 5,000 frames/s; ratio "
          f"{n / min(cpu) / 5000:.1f}x); of it the 3D geometry {min(geo):.2f} s CPU")
    return out


if __name__ == "__main__":
    main()
