"""Benchmark of the active-filament simulation (flagella.simulation).

Prints ``name: value unit (target ...)`` lines and returns them as a dict:

* the converged model (default) for Fig. 4a at its default resolution, beats per second of
  wall and of CPU time (``time.process_time``), with and without the coarser companion run
  that estimates its error, its resolution and estimated error;
* the paper discretisation (``discretisation="paper"``):
* fast integrator (overdamped BDF2, numba) and its NumPy transcription, beats per second;
* reference integrator (velocity-Verlet, numba) and its NumPy transcription;
* their agreement at the benchmark settings (tip over two beats, Ω, ⟨C⟩);
* a 1024-point sweep of 30 beats each on a LocalCluster with one worker per core.

Numba compilation is excluded (kernels are warmed up first; ``cache=True``). Each timing is
the best of a few repeats; the machine is shared with other work, so numbers are noisy.

Run: ``.venv/bin/python benchmarks/bench_simulation.py [--quick]`` (``--quick`` skips the
sweep).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

import numpy as np

from flagella.simulation.params import FilamentParams, SimOptions
from flagella.simulation.run import run_simulation, simulate

P = FilamentParams()  # Fig. 4a
PAPER = SimOptions(discretisation="paper")  # 24 beads


def _beats_per_s(options: SimOptions, beats: float, repeats: int = 3) -> float:
    best = float("inf")
    for _ in range(repeats):
        res = run_simulation(P, duration_s=beats / P.beat_hz, options=options,
                             record_frames=False)
        best = min(best, res.wall_time_s)
    return res.simulated_beats / best


def _converged_rates(options: SimOptions, beats: float, repeats: int = 3):
    """(wall beats/s, CPU beats/s) of whole converged runs (companion included if on)."""
    wall = cpu = float("inf")
    for _ in range(repeats):
        c0, w0 = time.process_time(), time.perf_counter()
        run_simulation(P, duration_s=beats / P.beat_hz, options=options, record_frames=False)
        cpu = min(cpu, time.process_time() - c0)
        wall = min(wall, time.perf_counter() - w0)
    return beats / wall, beats / cpu


def _reference_slice_rate(backend: str, beats: float) -> float:
    """Beats/s of the reference stepper over a short slice (no averaging window needed)."""
    from flagella.simulation.model import build_model, straight_state
    from flagella.simulation.reference import run_reference, stable_step

    model = build_model(P, ramp_s=1 / P.beat_hz)
    x = straight_state(model)
    v = np.zeros_like(x)
    acc = np.zeros((4, model.n))
    out = np.empty((0, model.n, 2))
    h = stable_step(model)
    t_end = beats / P.beat_hz
    if backend == "numba":  # warm up
        run_reference(model, x.copy(), v.copy(), 0.0, 10 * h, np.empty(0), out, acc, h_max=h,
                      displacement_tol_um=0.005, accumulate=True, max_strain=0.5)
    t0 = time.perf_counter()
    run_reference(model, x, v, 0.0, t_end, np.empty(0), out, acc, h_max=h,
                  displacement_tol_um=0.005, accumulate=True, max_strain=0.5, backend=backend)
    return beats / (time.perf_counter() - t0)


def _fast_slice_rate(backend: str, steps: int) -> float:
    from flagella.simulation.fast import BDF2History, run_fast
    from flagella.simulation.model import build_model, straight_state

    model = build_model(P, ramp_s=1 / P.beat_hz)
    x = straight_state(model)
    h = 1 / P.beat_hz / 200
    acc = np.zeros((4, model.n))
    out = np.empty((0, model.n, 2))
    hist = BDF2History(model.n)
    t0 = time.perf_counter()
    run_fast(model, x, 0, steps, h, np.empty(0), out, acc, accumulate=True, max_strain=0.5,
             backend=backend, history=hist, newton_tol_um=1e-5)
    return steps / 200 / (time.perf_counter() - t0)


def main(argv: list[str] | None = None) -> dict:
    argv = sys.argv[1:] if argv is None else argv
    quick = "--quick" in argv
    res: dict[str, float] = {}

    def show(name, value, unit, target=""):
        res[name] = float(value)
        print(f"{name}: {value:.4g} {unit}" + (f" (target {target})" if target else ""))

    simulate(P, duration_s=0.14)  # compile / load the kernels
    simulate(P, duration_s=0.14, options=PAPER)
    simulate(P, duration_s=0.14, options=PAPER.replace(integrator="reference"))

    conv = SimOptions(error_estimate=False)
    w, c = _converged_rates(conv, beats=300)
    show("converged_beats_per_s_wall", w, "beats/s")
    show("converged_beats_per_s_cpu", c, "beats/s", ">= 500 on one core")
    w, c = _converged_rates(SimOptions(), beats=300)
    show("converged_with_error_estimate_beats_per_s_wall", w, "beats/s")
    show("converged_with_error_estimate_beats_per_s_cpu", c, "beats/s")
    r = simulate(P, duration_s=3.0)
    d = r.summary()["discretisation"]
    show("converged_n_segments", d["n_segments"], "")
    show("converged_rotation_hz", r.observables.rotation_hz, "Hz")
    show("converged_rotation_rel_error_estimate", d["rotation_rel_error_estimate"], "",
         "< 0.01")
    show("converged_mean_curvature_rel_error_estimate",
         d["mean_curvature_rel_error_estimate"], "", "< 0.01")

    fast = _beats_per_s(PAPER, beats=300)
    show("paper_fast_beats_per_s_cpu", _converged_rates(PAPER, beats=300)[1], "beats/s",
         ">= 1000 on one core")
    show("fast_numba_beats_per_s", fast, "beats/s", ">= 1000 on one core")
    fast_np = _fast_slice_rate("numpy", steps=100)
    show("fast_numpy_beats_per_s", fast_np, "beats/s")
    show("fast_speedup_vs_numpy", fast / fast_np, "x")
    ref = _beats_per_s(PAPER.replace(integrator="reference"), beats=12, repeats=2)
    show("reference_numba_beats_per_s", ref, "beats/s", ">= 30")
    ref_np = _reference_slice_rate("numpy", beats=0.02)
    show("reference_numpy_beats_per_s", ref_np, "beats/s")
    show("reference_speedup_vs_numpy", ref / ref_np, "x")

    # agreement at the benchmark settings (12 beats, 3 transient)
    a = simulate(P, duration_s=0.4, options=PAPER)
    b = simulate(P, duration_s=0.4, options=PAPER.replace(integrator="reference"))
    two = int(round(2 / P.beat_hz * a.fps)) + 1
    show("tip_difference_two_beats_um",
         np.abs(a.beads_um[:two, -1] - b.beads_um[:two, -1]).max(), "µm", "< 0.05")
    show("rotation_rel_difference",
         abs(a.observables.rotation_hz / b.observables.rotation_hz - 1), "", "< 0.01")
    show("mean_curvature_rel_difference",
         abs(a.observables.mean_curvature_per_um / b.observables.mean_curvature_per_um - 1),
         "", "< 0.01")
    show("fast_energy_balance_rel", abs(a.observables.energy_balance_rel), "", "< 0.02")
    show("paper_rotation_hz_fig4a", a.observables.rotation_hz, "Hz")

    if not quick:
        from flagella.simulation.sweep import run_sweep

        for label, opts in (("converged", SimOptions()), ("paper", PAPER)):
            with tempfile.TemporaryDirectory() as tmp:
                t0 = time.perf_counter()
                table = run_sweep("suppfig7", tmp, points=32, beats=30, options=opts,
                                  overrides={"T1": 0.69}, n_workers=2, progress=False,
                                  figure=False)
                wall = time.perf_counter() - t0
            show(f"{label}_sweep_1024_points_30_beats_s", wall, "s",
                 f"< 300 on two cores; {os.cpu_count()} cores here")
            show(f"{label}_sweep_points_failed",
                 float((~table["complete"].astype(bool)).sum()), "")
    return res


if __name__ == "__main__":
    main()
