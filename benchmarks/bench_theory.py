"""Benchmark of flagella.theory: accuracy and time of the exact RFT.

Run: ``.venv/bin/python benchmarks/bench_theory.py``. Times are the best of repeated
runs on a CPU shared with other work, so they are noisy (upper bounds).
"""

from __future__ import annotations

import time

import numpy as np

from flagella.synthetic.waveforms import SyntheticBeat, synthetic_recording
from flagella.theory import (
    Drag,
    predict_rotation,
    rft_midlines,
    rft_small_amplitude,
    rft_small_curvature,
)
from flagella.theory import closed_forms as cf
from flagella.theory import corrected as cr

WAVEFORMS = {
    "paper (C1=0.1, C2=0.03, λ=45, L=40)": dict(c1_per_um=0.1, c2_per_um=0.03, phi_rad=1.0,
                                                wavelength_um=45.0, length_um=40.0,
                                                beat_hz=20.0, c0_per_um=0.004),
    "large (C1=0.2, C2=0.06, λ=30, L=50)": dict(c1_per_um=0.2, c2_per_um=0.06, phi_rad=2.0,
                                                wavelength_um=30.0, length_um=50.0,
                                                beat_hz=20.0, c0_per_um=0.01),
}
GRIDS = (8, 12, 16, 20, 24, 32, 48, 64)


def best_time(fn, repeat: int = 7, number: int = 20) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


EPS = np.array([0.08, 0.04, 0.02, 0.01])


def _order(ratios, target):
    dev = np.abs(np.asarray(ratios) - target)
    return float(np.polyfit(np.log(EPS), np.log(dev), 1)[0])


def convergence_table() -> dict:
    """Ratio closed form / exact at the smallest amplitude and the observed order.

    Small amplitude: y1 = 5ε µm, y2 = 1.5ε µm; small curvature: C1 = 0.1ε, C2 = 0.03ε,
    C0 = 0.004ε 1/µm; L = 40 µm, f0 = 20 Hz; λ = 45 µm (general) or 40 µm (λ = L forms).
    """
    d, L, f0 = Drag(), 40.0, 20.0

    def g(e, lam, phi, measure="arclength"):
        return rft_small_amplitude(y1_um=5 * e, y2_um=1.5 * e, phi_rad=phi, wavelength_um=lam,
                                   length_um=L, beat_hz=f0, measure=measure)

    def a(e, lam, phi):
        return dict(y1_um=5 * e, y2_um=1.5 * e, phi_rad=phi, wavelength_um=lam, beat_hz=f0)

    def c(e, lam, phi, c0=0.0, c2=0.03):
        return dict(c1_per_um=0.1 * e, c2_per_um=c2 * e, phi_rad=phi, wavelength_um=lam,
                    length_um=L, beat_hz=f0, c0_per_um=c0 * e)

    def no_lam(kw):
        return {k: v for k, v in kw.items() if k not in ("wavelength_um", "c0_per_um")}

    def prof(r, closed):
        return float(np.sum(r.weights_um * r.mean_force_density_nN_per_um[:, 1] * closed)
                     / np.sum(r.weights_um * closed**2))

    rows = {
        "eq3 printed / exact (dx bookkeeping)": ([prof(g(e, 45, 2.0, "projected"),
            cf.eq3_mean_force_density(g(e, 45, 2.0).coord_um, **a(e, 45, 2.0))) for e in EPS], -1),
        "eq3 corrected / exact (ds)": ([prof(g(e, 45, 2.0),
            cr.mean_force_density_small_amplitude(g(e, 45, 2.0).coord_um, **a(e, 45, 2.0)))
            for e in EPS], 1),
        "S5 printed / exact ∫x f_y dx": ([g(e, 45, 2.0, "projected").torque_x_fy_nN_um
            / cf.s5_torque(**a(e, 45, 2.0), length_um=L) for e in EPS], 1),
        "S5 printed / exact RFT torque (ds, r×f)": ([g(e, 45, 2.0).torque_nN_um
            / cf.s5_torque(**a(e, 45, 2.0), length_um=L) for e in EPS], None),
        "S5 corrected / exact RFT torque": ([g(e, 45, 2.0).torque_nN_um
            / cr.torque_small_amplitude(**a(e, 45, 2.0), length_um=L) for e in EPS], 1),
        "S6 printed / exact ∫x f_y dx (λ=L)": ([g(e, L, 2.0, "projected").torque_x_fy_nN_um
            / cf.s6_torque(y1_um=5 * e, y2_um=1.5 * e, phi_rad=2.0, beat_hz=f0)
            for e in EPS], 1),
        "S6 printed / exact RFT torque (λ=L)": ([g(e, L, 2.0).torque_nN_um
            / cf.s6_torque(y1_um=5 * e, y2_um=1.5 * e, phi_rad=2.0, beat_hz=f0)
            for e in EPS], None),
        "S6 corrected / exact RFT torque (λ=L)": ([g(e, L, 2.0).torque_nN_um
            / cr.torque_small_amplitude_lambda_eq_L(y1_um=5 * e, y2_um=1.5 * e, phi_rad=2.0,
                                                    beat_hz=f0) for e in EPS], 1),
        "S8 corrected / exact Ω (λ=L)": ([g(e, L, 2.0).rotation_hz
            / cr.rotation_small_amplitude_lambda_eq_L_hz(y1_um=5 * e, y2_um=1.5 * e,
                                                         phi_rad=2.0, length_um=L, beat_hz=f0)
            for e in EPS], 1),
        "S16 f_x printed / exact": ([g(e, 45, 2.0).force_nN[0] / L
            / cf.s16_propulsive_force_density(y1_um=5 * e, y2_um=1.5 * e, wavelength_um=45,
                                              beat_hz=f0) for e in EPS], -1),
        "S16 C_traj corrected / exact": ([d.xi_perp * 2 * np.pi * g(e, 45, 2.0).rotation_hz
            / abs(g(e, 45, 2.0).force_nN[0] / L)
            / cr.trajectory_curvature_small_amplitude(**a(e, 45, 2.0), length_um=L)
            for e in EPS], 1),
        "S13 printed / exact (λ=45, φ=1)": ([rft_small_curvature(**c(e, 45, 1.0)).torque_nN_um
            / cf.s13_torque(**no_lam(c(e, 45, 1.0)), wavelength_um=45) for e in EPS], None),
        "S13 corrected / exact (λ=45, φ=1, C0)": ([rft_small_curvature(
            **c(e, 45, 1.0, 0.004)).torque_nN_um
            / cr.torque_small_curvature(**c(e, 45, 1.0, 0.004)) for e in EPS], 1),
        "S14 printed / exact (λ=L, φ=1)": ([rft_small_curvature(**c(e, L, 1.0)).torque_nN_um
            / cf.s14_torque(**no_lam(c(e, L, 1.0))) for e in EPS], None),
        "S14 corrected / exact (λ=L, φ=1)": ([rft_small_curvature(**c(e, L, 1.0)).torque_nN_um
            / cr.torque_small_curvature_lambda_eq_L(**no_lam(c(e, L, 1.0))) for e in EPS], 1),
        "eq4 printed / exact Ω (λ=L, φ=1)": ([rft_small_curvature(**c(e, L, 1.0)).rotation_hz
            / cf.eq4_rotation_hz(**no_lam(c(e, L, 1.0))) for e in EPS], None),
        "eq4 corrected / exact Ω (λ=L, φ=1)": ([rft_small_curvature(**c(e, L, 1.0)).rotation_hz
            / cr.rotation_small_curvature_lambda_eq_L_hz(**no_lam(c(e, L, 1.0)))
            for e in EPS], 1),
    }
    odd = []
    for e in EPS:
        kw = c(e, L, 0.0, 0.004, 0.0)
        tp = rft_small_curvature(**kw).torque_nN_um
        tm = rft_small_curvature(**{**kw, "c0_per_um": -kw["c0_per_um"]}).torque_nN_um
        odd.append(0.5 * (tp - tm))
    rows["S15 printed / exact C0 part (λ=L)"] = ([o / cf.s15_torque(
        c0_per_um=0.004 * e, c1_per_um=0.1 * e, length_um=L, beat_hz=f0)
        for o, e in zip(odd, EPS, strict=True)], None)
    rows["S15 corrected / exact C0 part (λ=L)"] = ([o / cr.torque_mean_curvature(
        c0_per_um=0.004 * e, c1_per_um=0.1 * e, wavelength_um=L, length_um=L, beat_hz=f0)
        for o, e in zip(odd, EPS, strict=True)], 1)
    out = {}
    for name, (ratios, target) in rows.items():
        last = ratios[-1]
        if target is None:
            print(f"ratio[{name}]: {last:.4f} at ε={EPS[-1]} (limit ≠ 1: formula wrong)")
            out[name] = {"ratio": last}
        else:
            o = _order(ratios, target)
            print(f"ratio[{name}]: {last:.6f} at ε={EPS[-1]}, ratio−({target}) ∝ ε^{o:.2f} "
                  "(target order 2)")
            out[name] = {"ratio": last, "order": o}
    return out


def main() -> dict:
    out: dict = {"convergence": convergence_table()}
    for name, kw in WAVEFORMS.items():
        ref = rft_small_curvature(**kw, n_space=192, n_time=192).torque_nN_um
        chosen = None
        for n in GRIDS:
            err = abs(rft_small_curvature(**kw, n_space=n, n_time=n).torque_nN_um / ref - 1)
            if err < 1e-6:
                chosen = (n, err)
                break
        n, err = chosen
        t = best_time(lambda kw=kw, n=n: rft_small_curvature(**kw, n_space=n, n_time=n))
        t64 = best_time(lambda kw=kw: rft_small_curvature(**kw))
        err64 = abs(rft_small_curvature(**kw).torque_nN_um / ref - 1)
        print(f"{name}: grid for 1e-6: {n}x{n} (rel. error {err:.1e})")
        print(f"exact_rft_time_1e-6[{name}]: {t * 1e3:.2f} ms (target < 50 ms)")
        print(f"exact_rft_time_default_64x64[{name}]: {t64 * 1e3:.2f} ms "
              f"(rel. error {err64:.1e}; target < 50 ms)")
        out[name] = {"grid_1e-6": n, "error_1e-6": err, "time_1e-6_s": t,
                     "time_default_s": t64, "error_default": err64}
    kw = WAVEFORMS["paper (C1=0.1, C2=0.03, λ=45, L=40)"]
    tp = best_time(lambda: predict_rotation(**kw), repeat=5, number=10)
    print(f"predict_rotation: {tp * 1e3:.2f} ms per call (target < 50 ms)")
    out["predict_rotation_s"] = tp
    beat = SyntheticBeat(c1_per_um=0.1, c2_per_um=0.03, phi_rad=1.0, c0_per_um=0.0,
                         wavelength_um=45.0, length_um=40.0, beat_hz=20.0,
                         head_offset_um=5.0, rotation_hz=0.3)
    rec = synthetic_recording(beat, duration_s=10.0, fps=500.0, point_spacing_um=0.8)
    m = rec.midlines_true_um
    tm = best_time(lambda: rft_midlines(m, fps=500.0, beat_hz=20.0), repeat=3, number=1)
    print(f"rft_midlines_10s_500fps_{m.shape[1]}pts: {tm * 1e3:.1f} ms (no target)")
    out["rft_midlines_10s_s"] = tm
    return out


if __name__ == "__main__":
    main()
