"""Benchmark of the waveform analysis (issue "Foundation").

Targets: analysis of a 10,000-frame, 40-point recording (everything but the report, the
intervals of issue 8 included) at >= 20,000 frames/s on one core (< 0.5 s); the report
in under 20 s. Both wall and CPU time (``time.process_time``) are printed: on a shared
machine the CPU time is the meaningful one. Numba kernels are compiled (and cached)
before timing. Run: ``python benchmarks/bench_analysis.py``.
"""

from __future__ import annotations

import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")


def main() -> dict:
    import tempfile

    from threadpoolctl import threadpool_limits

    from flagella.analysis.pipeline import analyze
    from flagella.report.html import write_report
    from flagella.synthetic import SyntheticBeat, synthetic_recording

    beat = SyntheticBeat(length_um=39.0)
    syn = synthetic_recording(beat, duration_s=20.0, fps=500.0, point_spacing_um=1.0,
                              noise_um=0.02, tip_missing_max_points=2, seed=0)
    rec = syn.recording
    assert rec.midlines_um.shape[:2] == (10_000, 40)
    with threadpool_limits(1):
        analyze(synthetic_recording(duration_s=1.0).recording)  # warm-up: compile kernels
        times, cpu = [], []
        for _ in range(3):
            t0, c0 = time.perf_counter(), time.process_time()
            res = analyze(rec)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        t_an = min(times)
        t_cpu = min(cpu)
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            write_report(res, d)
            t_rep = time.perf_counter() - t0
    out = {"analysis_s": t_an, "analysis_cpu_s": t_cpu, "report_s": t_rep,
           "analysis_frames_per_s": 10_000 / t_an,
           "analysis_frames_per_cpu_s": 10_000 / t_cpu}
    print(f"analysis 10000x40 (1 core): wall {t_an:.3f} s = {10_000 / t_an:,.0f} frames/s; "
          f"CPU {t_cpu:.3f} s = {10_000 / t_cpu:,.0f} frames/s (target >= 20,000 frames/s)")
    print(f"report (13 figures): {t_rep:.2f} s (target < 20 s; ratio {20.0 / t_rep:.1f}x under)")
    return out


if __name__ == "__main__":
    main()
