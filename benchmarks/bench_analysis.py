"""Benchmark of the waveform analysis (issue "Foundation").

Targets: analysis of a 10,000-frame, 40-point recording (everything but the report, the
intervals of issue 8 included) at >= 20,000 frames/s on one core (< 0.5 s); the report
in under 20 s. Both wall and CPU time (``time.process_time``) are printed: on a shared
machine the CPU time is the meaningful one. Numba kernels are compiled (and cached)
before timing. Run: ``python benchmarks/bench_analysis.py``.

``python benchmarks/bench_analysis.py --attribution`` measures the analysis of a 2,000-frame
recording per named stage (beat phase, rotation by harmonic, steering over time, the
rotation predictions, …), targets >= 10,000 (issue 25) and >= 20,000 (issue 23) frames per
CPU-second for every stage on one core.

``python benchmarks/bench_analysis.py --bias-table`` instead measures the bias of C2 and
φ at s0 = 25 µm for each estimator (``harmonics_from``) on the synthetic truths of
``tests/analysis/_truths.py`` (second harmonic with its own wavenumber, amplitudes growing
along s, tracking noise on the midline points, missing tip points), the table in
``docs/analysis.md``.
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
    from flagella.report.figures import FIGURES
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
    print(f"report ({len(FIGURES)} figures): {t_rep:.2f} s (target < 20 s; "
          f"ratio {20.0 / t_rep:.1f}x under)")
    return out


def _stage_times(analyze, rec) -> dict:
    """CPU seconds of each named stage of one ``analyze`` (the time from one progress
    message to the next; the last stage runs to the end, the summary included)."""
    marks = []

    def say(msg):
        marks.append((msg, time.process_time()))

    analyze(rec, progress=say)
    marks.append(("end", time.process_time()))
    return {a: b2 - b1 for (a, b1), (_, b2) in zip(marks[:-1], marks[1:], strict=True)}


def attribution_benchmark() -> dict:
    """CPU time of ``analyze`` on 2,000 frames (one core), per stage: every stage of the
    analysis (beat phase, rotation by harmonic, steering over time with its surrogates,
    the balance and its sensitivities, the rotation predictions) at >= 10,000 frames per
    CPU-second (issue 25) and >= 20,000 (issue 23)."""
    from threadpoolctl import threadpool_limits

    from flagella.analysis.pipeline import analyze
    from flagella.synthetic.waveforms import phase_locked_cell

    cell = phase_locked_cell(duration_s=4.0, c1_per_um=0.12, c0_per_um=-0.01,
                             junction_rad=0.15, c2_per_um=0.05, psi2_rad=2.5,
                             length_um=36.5, noise_um=0.02, seed=0)
    rec = cell.recording
    n = rec.midlines_um.shape[0]
    with threadpool_limits(1):
        analyze(rec)  # warm-up: compile kernels
        runs = [_stage_times(analyze, rec) for _ in range(5)]
    stages = {k: min(r[k] for r in runs) for k in runs[0]}
    total = min(sum(r.values()) for r in runs)
    print(f"analysis of {n} frames (1 core): CPU {total:.3f} s = {n / total:,.0f} frames/s "
          "(issue 25 target >= 10,000; issue 23 >= 20,000 for every stage)")
    for k, v in stages.items():
        print(f"  {k:24s} {v:.4f} s = {n / max(v, 1e-9):>10,.0f} frames/s")
    slowest = max(stages, key=stages.get)
    print(f"  slowest stage: {slowest} at {n / stages[slowest]:,.0f} frames/s")
    return {"frames": n, "analysis_cpu_s": total, "analysis_frames_per_cpu_s": n / total,
            "stages_cpu_s": stages}


def bias_table(seeds: int = 3) -> list[dict]:
    """C2/true and φ − true at 25 µm per estimator, k2/k1 and noise (mean, s.d. over seeds)."""
    import sys
    from pathlib import Path

    import numpy as np

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "analysis"))
    from _truths import Truth, midlines

    from flagella.analysis.params import AnalysisParams
    from flagella.analysis.pipeline import analyze
    from flagella.io.recording import Recording

    rows = []
    print("| k2/k1 | noise (µm) | estimator | C2 / true (mean ± s.d.) | φ − true (rad) |")
    print("|---|---|---|---|---|")
    for k2r in (0.5, 1.0, 1 / 0.6, 2.0):
        for noise in (0.0, 0.02, 0.05):
            tr = Truth(k2_over_k1=k2r)
            res: dict = {"smoothed": [], "raw": [], "modes": []}
            for seed in range(seeds):
                m = midlines(tr, duration_s=6, noise_um=noise, tip_missing=2, seed=seed)
                rec = Recording(fps=500.0, midlines_um=m, tether_um=np.zeros(2))
                for est in res:
                    summ = analyze(rec, AnalysisParams(harmonics_from=est)).summary
                    sh = summ["second_harmonic"]
                    s0 = summ["harmonics_by_s0"][f"{sh['s0_um']:g}"]["s0_um"]  # column
                    res[est].append((sh["amplitude_per_um"] / tr.c2(s0),
                                     float(np.angle(np.exp(1j * (sh["phase_rad"]
                                                                 - tr.phi(s0)))))))
            for est, v in res.items():
                a = np.array(v)
                row = {"k2_over_k1": k2r, "noise_um": noise, "estimator": est,
                       "c2_ratio_mean": a[:, 0].mean(), "c2_ratio_sd": a[:, 0].std(),
                       "phi_err_mean": a[:, 1].mean(), "phi_err_max": np.abs(a[:, 1]).max()}
                rows.append(row)
                print(f"| {k2r:.2f} | {noise:.2f} | {est} | {row['c2_ratio_mean']:.3f} ± "
                      f"{row['c2_ratio_sd']:.3f} | {row['phi_err_mean']:+.3f} (max "
                      f"{row['phi_err_max']:.3f}) |", flush=True)
    return rows


if __name__ == "__main__":
    import sys

    if "--bias-table" in sys.argv:
        bias_table()
    elif "--attribution" in sys.argv:
        attribution_benchmark()
    else:
        main()
