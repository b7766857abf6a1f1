"""The fit's two stages (Supplementary Notes: κ and T1 against the principal modes, then
T2 and ψ against the rotation) and the optimiser's calls they share: a rescaled start, a
four-run scan of ψ, Levenberg–Marquardt over a batch of model runs, the Jacobian at a
point."""

from __future__ import annotations

import time

import numpy as np

from flagella.fitting.evaluate import ModelRunner
from flagella.fitting.objective import FLOORS, Objective, rotation_tolerance_hz, wrap
from flagella.fitting.optimize import jacobian, levenberg_marquardt
from flagella.fitting.problem import FitProblem
from flagella.fitting.targets import WaveformTargets

__all__ = ["bar_factory", "jacobian_at", "optimise", "psi_scan", "rescaled_start",
           "run_stage1", "run_stage2"]


def bar_factory(progress_bars: bool):
    """``bar_for(desc, total)``: a tqdm bar of model runs on stderr per stage, or None when
    ``progress_bars`` is False."""
    def bar_for(desc: str, total: int):
        if not progress_bars:
            return None
        from tqdm import tqdm

        return tqdm(total=total, desc=desc, unit="run", leave=True, dynamic_ncols=True)
    return bar_for


def psi_scan(run, base, t2_ratio: float, tgt_rot: float | None, m: WaveformTargets,
             iref: int) -> tuple[float, float, dict]:
    """ψ and T2/T1 from four runs at ψ = 0, π/2, π, 3π/2 (Ω = T2(a sin ψ + b cos ψ) + c,
    C2/C1 ∝ T2/T1, the local phase ≈ ψ + const)."""
    psis = np.array([0.0, 0.5, 1.0, 1.5]) * np.pi
    evs = run([base.replace(T2=t2_ratio * base.T1, psi=float(p)) for p in psis])
    ok = [i for i, e in enumerate(evs) if "error" not in e]
    if len(ok) < 3:
        return float(base.psi), t2_ratio, {"scan": "failed"}
    om = np.array([evs[i]["rotation_hz"] for i in ok])
    ps = psis[ok]
    design = np.column_stack([np.sin(ps), np.cos(ps), np.ones(len(ps))])
    (ca, cb, cc), *_ = np.linalg.lstsq(design, om, rcond=None)
    r21 = np.mean([evs[i]["c2"][iref] / evs[i]["c1"][iref] for i in ok])
    ratio = float(np.clip(t2_ratio * m.c2_over_c1[iref] / max(r21, 1e-6), 0.0, 1.5))
    off = float(np.angle(np.mean(np.exp(1j * (np.array([evs[i]["phase"][iref] for i in ok])
                                              - ps)))))
    grid = np.linspace(0, 2 * np.pi, 73)[:-1]
    scale = ratio / t2_ratio if t2_ratio else 1.0
    om_g = scale * (ca * np.sin(grid) + cb * np.cos(grid)) + cc
    cost = wrap(grid + off - m.local_phase_rad[iref]) ** 2 / FLOORS["phi"] ** 2
    if tgt_rot is not None:
        f = rotation_tolerance_hz(tgt_rot)
        cost = cost + (om_g - tgt_rot) ** 2 / f**2
    psi = float(grid[int(np.argmin(cost))])
    return psi, ratio, {"a_hz": float(ca), "b_hz": float(cb), "c_hz": float(cc),
                        "r21_at_scan": float(r21), "phi_offset_rad": off,
                        "t2_over_t1_scan": t2_ratio}


def rescaled_start(run, m: WaveformTargets, values: dict, to_params, n_iter: int = 3):
    """A few fixed-point steps before the optimiser: C1 grows with T1/κ and the measured
    wavelength with λ/L, so T1/κ ← T1/κ·C1/C1_model and λ/L ← λ/L·λ/λ_model (medians along
    s). Without them the optimiser can stall in a small-amplitude minimum."""
    vals = dict(values)
    hist = []
    for _ in range(n_iter):
        e = run([to_params(vals)])[0]
        if "error" in e:
            break
        f_amp = float(np.median(m.c1_per_um) / np.median(e["c1"]))
        f_lam = float(m.wavelength_um / e["wavelength_um"])
        hist.append({"T1_over_kappa": vals["T1_over_kappa"], "wavelength_over_length":
                     vals.get("wavelength_over_length"), "c1_ratio": f_amp,
                     "wavelength_ratio": f_lam})
        vals["T1_over_kappa"] = float(np.clip(vals["T1_over_kappa"] * f_amp, 0.005, 5.0))
        if "wavelength_over_length" in vals:
            vals["wavelength_over_length"] = float(np.clip(
                vals["wavelength_over_length"] * f_lam, 0.3, 2.0))
        if abs(f_amp - 1) < 0.03 and abs(f_lam - 1) < 0.03:
            break
    return vals, hist


def optimise(run, obj, plist, values, to_params, max_evaluations):
    """Levenberg–Marquardt over the parameters ``plist`` (in their optimiser coordinates z,
    within their bounds) from ``values``; each trial batch is one call of ``run``."""
    def batch(zs):
        ps = [to_params({**values, **{p.name: p.from_z(v) for p, v in
                                      zip(plist, zz, strict=True)}}) for zz in zs]
        return [obj(e) for e in run(ps)]

    z0 = np.array([p.to_z(values[p.name]) for p in plist])
    return levenberg_marquardt(
        batch, z0, steps=np.array([p.step for p in plist]),
        lower=np.array([p.z_bounds()[0] for p in plist]),
        upper=np.array([p.z_bounds()[1] for p in plist]), max_evaluations=max_evaluations)


def jacobian_at(su: FitProblem, run, obj, plist, values, r0):
    """The Jacobian of the whitened residuals ``obj`` in the parameters ``plist`` at
    ``values`` (residual ``r0`` there), one batch of runs; and the point in z."""
    z = np.array([p.to_z(values[p.name]) for p in plist])
    lo = np.array([p.z_bounds()[0] for p in plist])
    hi = np.array([p.z_bounds()[1] for p in plist])
    steps = np.array([p.step for p in plist])

    def batch(zs):
        ps = [su.to_params({**values, **{p.name: p.from_z(v) for p, v in
                                         zip(plist, zz, strict=True)}}) for zz in zs]
        return [obj(e) for e in run(ps)]

    return jacobian(batch, z, r0, steps, lo, hi)[0], z


def run_stage1(su: FitProblem, values: dict, *, client, bar_for, say, max_evaluations):
    """Start (rescaled T1/κ, λ/L), then the waveform's shape against the modes and C1(s)."""
    say("start: amplitude and wavelength matched by rescaling T1 and λ/L")
    values, start_info = rescaled_start(ModelRunner(su.spec, client), su.m, values,
                                        su.to_params)
    p1 = [p for p in su.params if p.stage == 1]
    say(f"stage 1: {', '.join(p.name for p in p1)} against the modes and C1(s)")
    run = ModelRunner(su.spec, client, bar_for("stage 1", max_evaluations))
    obj1 = Objective(su.m, su.boot, su.rot, ("modes", "c1"))
    t0 = time.perf_counter()
    res1 = optimise(run, obj1, p1, values, su.to_params, max_evaluations)
    values = {**values, **{p.name: p.from_z(zj) for p, zj in zip(p1, res1.z, strict=True)}}
    if run.bar is not None:
        run.bar.close()
    info = {"parameters": [p.name for p in p1], "start": start_info, "chi2": res1.cost,
            "evaluations": res1.evaluations, "start_evaluations": len(start_info),
            "stopped": res1.stopped, "max_evaluations": max_evaluations,
            "iterations": res1.iterations, "chi2_history": res1.history,
            "wall_time_s": time.perf_counter() - t0}
    return values, p1, obj1, info


def run_stage2(su: FitProblem, values: dict, p1: list, *, client, bar_for, say, max_evaluations):
    """The second harmonic and the rotation: a four-run ψ scan, then every parameter
    against every target."""
    rot = su.rot
    p2 = [p for p in su.params if p.stage == 2]
    comps = (("modes", "c1", "r21", "phi", "c0")
             + (("junction",) if su.junction_rad is not None else ())
             + (("rotation",) if rot is not None else ()))
    say("stage 2: all parameters against the modes, C1(s), C2/C1(s), φ(s), C0(s)"
        + (", the junction angle" if su.junction_rad is not None else "")
        + (" and Ω" if rot is not None else " (no rotation measured)"))
    run = ModelRunner(su.spec, client, bar_for("stage 2", max_evaluations + 4))
    t0 = time.perf_counter()
    t2_ratio = values.get("T2_over_T1", 0.15)
    psi, ratio, scan = psi_scan(run, su.to_params(values), t2_ratio, rot, su.m, su.iref)
    values = {**values, "psi": psi, "T2_over_T1": ratio}
    p_all = p1 + p2
    obj2 = Objective(su.m, su.boot, rot, comps, junction_rad=su.junction_rad)
    res2 = optimise(run, obj2, p_all, values, su.to_params, max_evaluations)
    values = {**values, **{p.name: p.from_z(zj) for p, zj in zip(p_all, res2.z, strict=True)}}
    if run.bar is not None:
        run.bar.close()
    info = {"parameters": [p.name for p in p_all], "psi_scan": scan, "chi2": res2.cost,
            "evaluations": res2.evaluations + 4, "iterations": res2.iterations,
            "stopped": res2.stopped, "max_evaluations": max_evaluations,
            "chi2_history": res2.history, "wall_time_s": time.perf_counter() - t0}
    return values, p_all, obj2, info
