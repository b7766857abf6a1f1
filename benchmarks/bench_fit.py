"""Benchmark of the model fit (flagella.fitting, issue 10, "Speed and scale").

Prints ``name: value unit (target ...)`` lines and returns them as a dict:

* one recording of 2,000 frames (4 s at 500 frames/s; the torque-free cell with a second
  harmonic of its own wavelength, ``synthetic/balanced.py``) fitted in both stages on a
  local Dask cluster of 2 workers: wall and CPU time of this process (target < 60 s wall on
  2 cores), and the time-resolved fit of the same recording (T2(t), ψ(t) per window, issue
  14; target < 3 min);
* the three real kymographs of ``../shared/data/human_tethered/`` fitted as a population by
  the command line (``flagella fit A B C --out DIR``), wall time (target < 3 min);
* issue 23's case: the real cell's 1,831 tracked frames
  (``human_tethered/Skeletonexpnt002Cell1_first_half/trajectory.xyz``) fitted by the
  command line end to end (``flagella fit FILE --fps 500 --workers 2``: analysis, both
  stages, model selection, the time-resolved fit, the reports), wall time (target < 60 s),
  and its fitted parameters (``fit.json``'s ``params``) for a comparison between commits;
* the CPU time of one model evaluation (``fitting.evaluate.evaluate_model``) with the first
  stage's settings, in this process, and its parts (simulation, kymograph, targets).

CPU time of the driver process (time.process_time) does not include the Dask workers;
on a shared machine wall times are inflated by the other load.

Run: ``PYTHONPATH=src .venv/bin/python benchmarks/bench_fit.py [--quick]`` (``--quick``
skips the population).
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
DATA = (HERE.parent / ".." / "shared" / "data" / "human_tethered").resolve()
REAL_CELL = DATA / "Skeletonexpnt002Cell1_first_half" / "trajectory.xyz"


def _one_recording() -> dict:
    from flagella.analysis.pipeline import analyze
    from flagella.distributed import dask_client
    from flagella.fitting import fit_model
    from flagella.synthetic.balanced import balanced_recording, own_k2_beat

    syn = balanced_recording(own_k2_beat(), duration_s=4.0, noise_um=0.02, tip_missing_max_points=2,
                             seed=3)
    t0, c0 = time.perf_counter(), time.process_time()
    exp = analyze(syn.recording)
    with dask_client(n_workers=2) as client:
        t1 = time.perf_counter()
        fit = fit_model(exp, client=client)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    a = fit.achieved
    tr = fit.time_resolved.get("wall_time_s", 0.0)
    out = {"fit_2000_frames_wall_s": wall - tr, "fit_2000_frames_cpu_driver_s": cpu,
           "fit_only_wall_s": time.perf_counter() - t1 - tr,
           "time_resolved_wall_s": tr,
           "time_resolved_evaluations": fit.time_resolved.get("evaluations"),
           "evaluations": (fit.stage1["evaluations"] + fit.stage2.get("evaluations", 0)
                           + fit.model_selection.get("evaluations", 0)),
           "rotation_fit_over_truth": a["rotation_hz"] / syn.mean_rotation_hz,
           "mode_distance": a["mode_distance"]}
    print(f"time-resolved fit of 2000 frames (2 Dask workers): {tr:.1f} s wall, "
          f"{out['time_resolved_evaluations']} model runs (target < 180 s)")
    wall = wall - tr
    print(f"fit of 2000 frames (analysis + both stages + model selection, 2 Dask workers): "
          f"{wall:.1f} s wall, "
          f"{cpu:.1f} s CPU in the driver (target < 60 s wall); fit alone "
          f"{out['fit_only_wall_s']:.1f} s, {out['evaluations']} model runs; Ω fit/truth "
          f"{out['rotation_fit_over_truth']:.3f}, mode distance {a['mode_distance']:.3f}")
    return out


def _population() -> dict:
    cells = sorted(DATA.glob("*/curvature.npy"))
    if len(cells) < 3:
        print(f"population: skipped (no data at {DATA})")
        return {}
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "flagella", "fit", *map(str, cells), "--out",
                        tmp, "--flip-sign", "--fps", "500", "--workers", "2", "--quiet"],
                       check=True, capture_output=True)
        wall = time.perf_counter() - t0
    print(f"population of {len(cells)} real kymographs (flagella fit A B C, 2 workers): "
          f"{wall:.1f} s wall (target < 180 s)")
    return {"population_3_cells_wall_s": wall}


def _real_cell() -> dict:
    """``flagella fit`` of the real cell's 1,831 frames, end to end (issue 23)."""
    import json

    if not REAL_CELL.is_file():
        print(f"real cell: skipped (no {REAL_CELL})")
        return {}
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "flagella", "fit", str(REAL_CELL), "--out", tmp,
                        "--fps", "500", "--workers", "2", "--quiet"], check=True,
                       capture_output=True)
        wall = time.perf_counter() - t0
        fit = json.loads((Path(tmp) / "fit.json").read_text())
    params = {k: v for k, v in fit["params"].items() if isinstance(v, int | float)}
    print(f"flagella fit of the real cell's 1,831 frames (2 workers, end to end): {wall:.1f} s "
          f"wall (target < 60 s); fitted " + ", ".join(f"{k} {params[k]:.6g}" for k in
                                                       ("kappa", "T1", "T2", "psi", "beat_hz")
                                                       if k in params))
    return {"fit_real_1831_frames_wall_s": wall, "fit_real_params": params}


def _one_evaluation() -> dict:
    """CPU seconds of one model evaluation with the first stage's settings, and its parts."""
    from flagella.analysis.kymograph import kymograph_from_midlines
    from flagella.analysis.pipeline import analyze
    from flagella.fitting.evaluate import EvalSpec, evaluate_model, simulated_midlines
    from flagella.simulation.params import FilamentParams
    from flagella.synthetic.balanced import balanced_recording, own_k2_beat

    syn = balanced_recording(own_k2_beat(), duration_s=1.2, noise_um=0.02, seed=3)
    exp = analyze(syn.recording)
    s = exp.kymograph.s_um
    spec = EvalSpec(start_um=5.0, duration_s=1.0, fps=500.0, ds_um=0.9,
                    s_range_um=(float(s[0]), float(s[-1])),
                    s_profile_um=tuple(float(x) for x in s[len(s) // 4::len(s) // 6][:6]),
                    n_modes=2)
    params = FilamentParams()
    evaluate_model(params, spec)  # compiled kernels loaded
    best = {}
    for _ in range(5):
        c0 = time.process_time()
        mid, _res = simulated_midlines(params, spec)
        c1 = time.process_time()
        kymograph_from_midlines(mid, ds_um=spec.ds_um, source="<simulation>")
        c2 = time.process_time()
        evaluate_model(params, spec)
        c3 = time.process_time()
        for k, v in (("evaluation_cpu_s", c3 - c2), ("simulation_cpu_s", c1 - c0),
                     ("kymograph_cpu_s", c2 - c1)):
            best[k] = min(best.get(k, v), v)
    print(f"one model evaluation (first stage: 1 s simulated at 500 frames/s): "
          f"{1e3 * best['evaluation_cpu_s']:.0f} ms CPU (simulation incl. cropping "
          f"{1e3 * best['simulation_cpu_s']:.0f} ms, kymograph "
          f"{1e3 * best['kymograph_cpu_s']:.0f} ms; best of 5)")
    return best


def main(argv: list[str] | None = None) -> dict:
    argv = sys.argv[1:] if argv is None else argv
    out = _one_evaluation()
    out.update(_one_recording())
    out.update(_real_cell())
    if "--quick" not in argv:
        out.update(_population())
    return out


if __name__ == "__main__":
    main()
