"""Generate the numbers docs/simulation.md quotes: ``docs/simulation_numbers.md`` (+ JSON).

Run from the repository root (about 5–10 minutes on two cores)::

    PYTHONPATH=src python scripts/simulation_numbers.py [--out docs/simulation_numbers.md]
        [--quick]

Everything is simulated here, in both discretisations (``converged``, the default, and
``paper``, the Supplementary Notes' bead chain), so the quoted numbers cannot go stale:

1. resolution study of the converged model (Fig. 4a): Ω and ⟨C⟩ against N, observed order,
   Richardson limit, the error of the default resolution and its per-run estimate;
2. the issue's closing table: Ω and ⟨C⟩ for bond_um = 1.8 … 0.3 in both discretisations;
3. energetics (Fig. 4f, Suppl. Fig. 9, S20): P_d(s), P_g(s), balance;
4. free swimming (Fig. 4e): speed, path curvature, body rotation, the head's resolution
   independence, and which S16 reading holds;
5. the sweeps Fig. 4c, Fig. 4d, Suppl. Fig. 7 on Dask in both discretisations, and what
   survives of the paper's conclusions (linear in T2, sinusoidal in ψ, flat in λ for λ < L).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from flagella.simulation import SimOptions, preset, simulate
from flagella.simulation.converged import head_drag

P = preset("fig4a")
PAPER = SimOptions(discretisation="paper")
CONV = SimOptions(error_estimate=False)
DUR = 3.0  # s, as the issue's table (90 beats, 87 averaged)


def _obs(params, options, *, free=False, duration=DUR):
    return simulate(params, duration_s=duration, free=free, options=options)


def resolution_study(lines, data):
    ns = [24, 49, 98, 196]
    rows = []
    for n in ns:
        r = _obs(P, CONV.replace(n_segments=n, steps_per_beat=400))
        rows.append((n, r.observables.rotation_hz, r.observables.mean_curvature_per_um))
    om = np.array([r[1] for r in rows])
    cm = np.array([r[2] for r in rows])
    order = np.log2((om[1:-1] - om[:-2]) / (om[2:] - om[1:-1]))
    order_c = np.log2((cm[1:-1] - cm[:-2]) / (cm[2:] - cm[1:-1]))
    lim_o = om[-1] + (om[-1] - om[-2]) / 3
    lim_c = cm[-1] + (cm[-1] - cm[-2]) / 3
    default = simulate(P, duration_s=DUR)
    d = default.summary()["discretisation"]
    err_o = default.observables.rotation_hz / lim_o - 1
    err_c = default.observables.mean_curvature_per_um / lim_c - 1
    steps = []
    for spb in (60, 120, 240):
        r = _obs(P, CONV.replace(n_segments=98, steps_per_beat=spb))
        steps.append((spb, r.observables.rotation_hz))
    lines += [
        "## 1. Resolution of the converged model (Fig. 4a, 3 s, 400 steps/beat)", "",
        "| N segments | Δ (µm) | Ω (Hz) | ⟨C⟩ (1/µm) |", "|---|---|---|---|",
        *[f"| {n} | {P.length_um / n:.3f} | {o:.5f} | {c:.5e} |" for n, o, c in rows],
        f"| Richardson limit (98, 196) | 0 | {lim_o:.5f} | {lim_c:.5e} |", "",
        "Observed order in 1/N from successive differences: Ω "
        + ", ".join(f"{x:.2f}" for x in order) + "; ⟨C⟩ "
        + ", ".join(f"{x:.2f}" for x in order_c) + ".", "",
        f"Default run ({d['n_segments']} segments, {d['steps_per_beat']} steps/beat, "
        f"{d['stepper']}): Ω = {default.observables.rotation_hz:.5f} Hz "
        f"({100 * err_o:+.2f} % from the limit; per-run estimate "
        f"{100 * d['rotation_rel_error_estimate']:.2f} %), ⟨C⟩ = "
        f"{default.observables.mean_curvature_per_um:.5e} 1/µm ({100 * err_c:+.2f} %; estimate "
        f"{100 * d['mean_curvature_rel_error_estimate']:.2f} %).", "",
        "Time step at 98 segments: " + ", ".join(
            f"{spb} steps/beat Ω = {o:.5f} Hz" for spb, o in steps) + ".", "",
    ]
    data["resolution"] = dict(rows=rows, limit=[lim_o, lim_c], order=order.tolist(),
                              default=[default.observables.rotation_hz,
                                       default.observables.mean_curvature_per_um],
                              default_error=[err_o, err_c], estimate=d, steps=steps)
    return lim_o, lim_c


def closing_table(lines, data, limit):
    bonds = [1.8, 1.2, 0.9, 0.6, 0.45, 0.3]
    rows = []
    for b in bonds:
        pp = _obs(P.replace(bond_um=b), PAPER).observables
        cc = _obs(P.replace(bond_um=b), CONV).observables
        rows.append((b, pp.rotation_hz, pp.mean_curvature_per_um, cc.rotation_hz,
                     cc.mean_curvature_per_um))
    lo, lc = limit
    lines += [
        "## 2. The issue's table redone (Fig. 4a, 3 s)", "",
        "Paper: the bead chain, 10 nN/µm per bond. Converged: round(L/bond_um) segments.",
        f"Continuum limit (section 1): Ω = {lo:.5f} Hz, ⟨C⟩ = {lc:.5e} 1/µm.", "",
        "| bond_um | paper Ω (Hz) | paper ⟨C⟩ (1/µm) | converged Ω (Hz) | converged ⟨C⟩ (1/µm) "
        "| paper Ω / limit | converged Ω / limit |", "|---|---|---|---|---|---|---|",
        *[f"| {b} | {po:.4f} | {pc:.4e} | {co:.4f} | {cc:.4e} | {po / lo:.2f} | {co / lo:.3f} |"
          for b, po, pc, co, cc in rows], "",
    ]
    data["closing_table"] = rows


def energetics(lines, data):
    res = {}
    for label, opts in (("converged", SimOptions()), ("paper", PAPER)):
        r = simulate(P, duration_s=DUR, options=opts)
        o = r.observables
        s = o.s_bead_um
        pg_peak = float(s[int(np.argmax(o.p_generated))])
        grid = np.arange(0.0, 41.1, 5.0)
        pd = np.interp(grid, s, o.p_dissipated)
        pg = np.interp(grid, s, o.p_generated)
        # S20: linear fit of P_d over the tracked range 7–35 µm
        sel = (s >= 7) & (s <= 35)
        slope, icpt = np.polyfit(s[sel], o.p_dissipated[sel], 1)
        mid = (s >= 10) & (s <= 35)
        tip = s >= 38
        res[label] = dict(pg=o.power_generated_fw, pd=o.power_dissipated_fw,
                          bal=o.energy_balance_rel, pg_peak_um=pg_peak, grid=grid.tolist(),
                          pd_grid=pd.tolist(), pg_grid=pg.tolist(), s20=[icpt, slope],
                          pd_mid=float(o.p_dissipated[mid].mean()),
                          pd_tip=float(o.p_dissipated[tip].mean()))
    lines += ["## 3. Energetics (Fig. 4f, Suppl. Fig. 9, S20; Fig. 4a, 3 s)", "",
              "| | converged | paper |", "|---|---|---|"]
    c, p = res["converged"], res["paper"]
    lines += [
        f"| P_g total (fW) | {c['pg']:.2f} | {p['pg']:.2f} |",
        f"| P_d total (fW) | {c['pd']:.2f} | {p['pd']:.2f} |",
        f"| balance (P_g − P_d − dU/dt)/P_g | {c['bal']:.1e} | {p['bal']:.1e} |",
        f"| P_g peak at s (µm) | {c['pg_peak_um']:.1f} | {p['pg_peak_um']:.1f} |",
        f"| mean P_d, 10–35 µm (fW/µm) | {c['pd_mid']:.3f} | {p['pd_mid']:.3f} |",
        f"| mean P_d, s ≥ 38 µm (fW/µm) | {c['pd_tip']:.3f} | {p['pd_tip']:.3f} |",
        f"| S20 fit over 7–35 µm: P_d⁰ (fW/µm), P_d¹ (fW/µm²) | {c['s20'][0]:.3f}, "
        f"{c['s20'][1]:.4f} | {p['s20'][0]:.3f}, {p['s20'][1]:.4f} |",
        "| experiment (S20) | 0.259 ± 0.088, 0.026 ± 0.007 | |", "",
        "| s (µm) | " + " | ".join(f"{g:.0f}" for g in c["grid"]) + " |",
        "|---|" + "---|" * len(c["grid"]),
        "| P_d converged (fW/µm) | " + " | ".join(f"{v:.2f}" for v in c["pd_grid"]) + " |",
        "| P_d paper | " + " | ".join(f"{v:.2f}" for v in p["pd_grid"]) + " |",
        "| P_g converged (fW/µm) | " + " | ".join(f"{v:.2f}" for v in c["pg_grid"]) + " |",
        "| P_g paper | " + " | ".join(f"{v:.2f}" for v in p["pg_grid"]) + " |", "",
    ]
    data["energetics"] = res


def free_swimming(lines, data):
    rows = []
    cases = [
        ("converged (default, 98 segments)", P, SimOptions()),
        ("converged, 49 segments", P, CONV.replace(n_segments=49)),
        ("converged, bond_um 0.45 (91 segments)", P.replace(bond_um=0.45), CONV),
        ("paper, b = 1.8", P, PAPER),
        ("paper, bond_um 0.45 (head shrinks)", P.replace(bond_um=0.45), PAPER),
        ("paper, bond_um 0.45, head held at the 1.8 µm value",
         P.replace(bond_um=0.45, head_drag_nNs_per_um=10 * P.xi_perp_nN * P.rest_bond_um),
         PAPER),
    ]
    teth = {}
    for label, opts in (("converged", SimOptions()), ("paper", PAPER)):
        teth[label] = simulate(P, duration_s=DUR, options=opts).observables.rotation_hz
    for label, prm, opts in cases:
        o = simulate(prm, duration_s=DUR, free=True, options=opts).observables
        mode = "paper" if opts.discretisation == "paper" else "converged"
        kin = 2 * np.pi * o.rotation_hz / o.speed_um_per_s
        s16 = 2 * np.pi * teth[mode] / o.speed_um_per_s
        rows.append((label, o.speed_um_per_s, o.path_curvature_per_um, o.rotation_hz, kin, s16))
    # Fig. 4e: path curvature against ψ (converged)
    psis = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    curv = [simulate(P.replace(psi=float(ps)), duration_s=1.0, free=True).observables
            .path_curvature_per_um for ps in psis]
    a = np.column_stack([np.ones_like(psis), np.sin(psis), np.cos(psis)])
    coef, *_ = np.linalg.lstsq(a, curv, rcond=None)
    lines += [
        "## 4. Free swimming (Fig. 4e; Fig. 4a beat, 3 s)", "",
        f"Head drag (converged default, resolution independent): {head_drag(P):.3g} nN·s/µm.",
        "", "| run | speed (µm/s) | path curvature (1/µm) | body Ω (Hz) | 2πΩ_body/v "
        "| S16: 2πΩ_tethered/v |", "|---|---|---|---|---|---|",
        *[f"| {lb} | {v:.2f} | {c:.5f} | {om:.4f} | {k:.5f} | {s:.5f} |"
          for lb, v, c, om, k, s in rows], "",
        f"Tethered Ω: converged {teth['converged']:.5f} Hz, paper {teth['paper']:.5f} Hz.", "",
        "Path curvature against ψ (converged, 1 s runs, ψ = 0, π/4, …): "
        + ", ".join(f"{c:.4f}" for c in curv)
        + f" 1/µm; fit a + b sin ψ + c cos ψ: a = {coef[0]:.2e}, amplitude "
        f"{math.hypot(coef[1], coef[2]):.4f} 1/µm.", "",
    ]
    data["free"] = dict(rows=rows, tethered=teth, psi_curvature=curv, fit=coef.tolist())


def _sin_fit(psi, y):
    a = np.column_stack([np.ones_like(psi), np.sin(psi), np.cos(psi)])
    coef, *_ = np.linalg.lstsq(a, y, rcond=None)
    res = y - a @ coef
    amp = math.hypot(coef[1], coef[2])
    return coef[0], amp, float(np.sqrt(np.mean(res**2)) / amp), math.atan2(coef[2], coef[1])


def sweeps(lines, data, quick):
    from flagella.simulation.sweep import run_sweep

    beats = 15 if quick else 30
    out = {}
    t_all = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, opts in (("converged", SimOptions()), ("paper", PAPER)):
            for name, over in (("fig4c", None), ("fig4d", None), ("suppfig7", None),
                               ("suppfig7_half", {"T1": 0.69})):
                t0 = time.perf_counter()
                tab = run_sweep(name.split("_")[0], Path(tmp) / f"{label}_{name}", beats=beats,
                                options=opts, overrides=over, n_workers=2, progress=False,
                                figure=False)
                t_all[(label, name)] = time.perf_counter() - t0
                out[(label, name)] = tab
    lines += [f"## 5. Sweeps on Dask (LocalCluster, 2 workers, {beats} beats per point)", ""]
    # Fig. 4c inset: Ω/T* against T* at λ/L = 0.65
    lines += ["### Ω linear in T2 (Fig. 4c inset, λ/L = 0.65)", "",
              "| T* | converged Ω (Hz) | Ω/T* | paper Ω (Hz) | Ω/T* | paper/converged |",
              "|---|---|---|---|---|---|"]
    ins = {}
    for label in ("converged", "paper"):
        t = out[(label, "fig4c")]
        t = t[np.isclose(t["wavelength_over_length"], 0.65)].sort_values("T_star")
        ins[label] = t.drop_duplicates("T_star")
    for (_, rc), (_, rp) in zip(ins["converged"].iterrows(), ins["paper"].iterrows(),
                                strict=True):
        ts = rc["T_star"]
        q = (f"{rc['rotation_hz'] / ts:.3f}" if ts > 0 else "—",
             f"{rp['rotation_hz'] / ts:.3f}" if ts > 0 else "—",
             f"{rp['rotation_hz'] / rc['rotation_hz']:.2f}" if ts > 0 else "—")
        lines.append(f"| {ts:.2f} | {rc['rotation_hz']:.5f} | {q[0]} | {rp['rotation_hz']:.5f} "
                     f"| {q[1]} | {q[2]} |")
    lines.append("")
    # Fig. 4c: Ω/T* against λ/L at T* = 0.15
    lines += ["### Ω/T* against λ/L (Fig. 4c, T* = 0.15)", "",
              "| λ/L | converged Ω/T* (Hz) | paper Ω/T* (Hz) |", "|---|---|---|"]
    lam = {}
    for label in ("converged", "paper"):
        t = out[(label, "fig4c")]
        t = t[np.isclose(t["T_star"], 0.15)].sort_values("wavelength_over_length")
        lam[label] = t.drop_duplicates("wavelength_over_length")
    for (_, rc), (_, rp) in zip(lam["converged"].iterrows(), lam["paper"].iterrows(),
                                strict=True):
        lines.append(f"| {rc['wavelength_over_length']:.2f} | {rc['rotation_hz'] / 0.15:.3f} "
                     f"| {rp['rotation_hz'] / 0.15:.3f} |")
    lines.append("")
    # Fig. 4d: ⟨C⟩/T* against ψ
    lines += ["### ⟨C⟩ and its ψ dependence (Fig. 4d)", "",
              "| T* | run | offset (1/µm) | amplitude (1/µm) | rms residual / amplitude "
              "| phase (rad) |", "|---|---|---|---|---|---|"]
    for ts in (0.15, 0.3):
        for label in ("converged", "paper"):
            t = out[(label, "fig4d")]
            t = t[np.isclose(t["T_star"], ts)].sort_values("psi")
            o, a, r, ph = _sin_fit(t["psi"].to_numpy(), t["mean_curvature_per_um"].to_numpy())
            lines.append(f"| {ts} | {label} | {o:.2e} | {a:.2e} | {r:.3f} | {ph:.2f} |")
    lines += ["", "Ω against ψ in the same sweep:", "",
              "| T* | run | offset (Hz) | amplitude (Hz) | rms residual / amplitude "
              "| phase (rad) |", "|---|---|---|---|---|---|"]
    for ts in (0.15, 0.3):
        for label in ("converged", "paper"):
            t = out[(label, "fig4d")]
            t = t[np.isclose(t["T_star"], ts)].sort_values("psi")
            o, a, r, ph = _sin_fit(t["psi"].to_numpy(), t["rotation_hz"].to_numpy())
            lines.append(f"| {ts} | {label} | {o:.1e} | {a:.4f} | {r:.3f} | {ph:.2f} |")
    lines.append("")
    # Suppl. Fig. 7: Ω(T*, ψ)
    lines += ["### Ω sinusoidal in ψ (Suppl. Fig. 7)", "",
              "| T1 | run | failed points | T* | amplitude A (Hz) | A/T* (Hz) | offset (Hz) "
              "| rms residual / A |", "|---|---|---|---|---|---|---|---|"]
    s7 = {}
    for name, t1 in (("suppfig7", 1.38), ("suppfig7_half", 0.69)):
        for label in ("converged", "paper"):
            t = out[(label, name)]
            nfail = int((~t["complete"].astype(bool)).sum())
            ok = t[t["complete"].astype(bool)]
            if not ok.empty:
                spacing = P.length_um / ok["n_segments"].to_numpy()
                s7[(name, label, "max_curvature")] = float(
                    np.nanmax(ok["max_turning_angle_rad"].to_numpy() / spacing))
            for ts in sorted(set(np.round(ok["T_star"], 6)))[1::2]:
                g = ok[np.isclose(ok["T_star"], ts)].sort_values("psi")
                if len(g) < 4 or ts == 0:
                    continue
                o, a, r, _ = _sin_fit(g["psi"].to_numpy(), g["rotation_hz"].to_numpy())
                s7[(name, label, ts)] = (a, o, r)
                lines.append(f"| {t1} | {label} | {nfail} | {ts:.3f} | {a:.4f} | {a / ts:.3f} "
                             f"| {o:.1e} | {r:.3f} |")
            if ok.empty:
                lines.append(f"| {t1} | {label} | {nfail} | — | — | — | — | — |")
    lines.append("")
    lines += ["Largest curvature (joint angle / joint spacing, 1/µm) in the Suppl. Fig. 7 "
              "sweeps: " + ", ".join(f"{k[0]} {k[1]} {v:.2f}" for k, v in s7.items()
                                     if k[2] == "max_curvature"), ""]
    # paper vs converged per point
    lines += ["### Error of the paper discretisation, point by point", "",
              "| sweep | median abs(Ω_paper/Ω_conv − 1) | median abs(⟨C⟩_paper/⟨C⟩_conv − 1) "
              "| wall time converged / paper (s) |", "|---|---|---|---|"]
    for name in ("fig4c", "fig4d", "suppfig7_half"):
        c, p = out[("converged", name)], out[("paper", name)]
        okb = c["complete"].astype(bool).to_numpy() & p["complete"].astype(bool).to_numpy()
        big = okb & (np.abs(c["rotation_hz"].to_numpy()) > 1e-4)
        ro = np.median(np.abs(p["rotation_hz"].to_numpy()[big] / c["rotation_hz"].to_numpy()[big]
                              - 1))
        bigc = okb & (np.abs(c["mean_curvature_per_um"].to_numpy()) > 1e-5)
        rc = np.median(np.abs(p["mean_curvature_per_um"].to_numpy()[bigc]
                              / c["mean_curvature_per_um"].to_numpy()[bigc] - 1))
        lines.append(f"| {name} | {ro:.2f} | {rc:.2f} | {t_all[('converged', name)]:.0f} / "
                     f"{t_all[('paper', name)]:.0f} |")
    lines.append("")
    data["sweeps"] = {f"{k[0]}/{k[1]}": v.to_dict(orient="list") for k, v in out.items()}
    data["sweep_wall_s"] = {f"{k[0]}/{k[1]}": v for k, v in t_all.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/simulation_numbers.md"))
    ap.add_argument("--quick", action="store_true", help="15 beats per sweep point")
    ap.add_argument("--skip-sweeps", action="store_true")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    lines = ["# Simulation numbers (generated)", "",
             "Written by `scripts/simulation_numbers.py`; do not edit by hand. Fig. 4a "
             "parameters unless stated; Ω counter-clockwise positive.", ""]
    data: dict = {}
    limit = resolution_study(lines, data)
    closing_table(lines, data, limit)
    energetics(lines, data)
    free_swimming(lines, data)
    if not args.skip_sweeps:
        sweeps(lines, data, args.quick)
    lines.append(f"Generated in {time.perf_counter() - t0:.0f} s of wall time.")
    args.out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    args.out.with_suffix(".json").write_text(json.dumps(data, indent=1, default=str),
                                             encoding="utf-8")
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
