"""The time-resolved fit: does the cell steer by modulating its second harmonic?

The paper (Fig. 3, Suppl. Fig. 3) finds the rotation Ω(t) to follow the second-harmonic
intensity C2 sin φ over time. Here the fitted filament model is asked the same question:
κ, T1, λ, the lengths, k2 and the extensions stay at the global fit, and per window of
steering over time (the analysis' own windows of whole beats,
:mod:`flagella.analysis.steering`; the harmonics over each window's frames)

* the window's beat rate f(t) (the beat phase's rate, Hann-averaged over the window) and
  first-harmonic scale ρ(t) = median_s C1(s, t)/C1(s) set the model's beat_hz and T1;
* T2(t) and ψ(t) are fitted to the window's second harmonic in the frame of the first,
  Q(s, t) = A2 (A1*/|A1|)²/|A1| (complex; its noise has zero mean, so no per-window bias),
  by Gauss–Newton with the model's response Q = G v + K v̄ + H, v = (T2/T1) e^{−iψ},
  measured at the global optimum by four runs (ψ + 0, π/2, π, 3π/2): a linear solve, one
  model run per window, one correction, a second run whose Ω is the model's Ω(t);
* the slow part (the mean curvature C0(s, t), which on real cells follows Ω(t)) is fitted per
  window as a change ΔT0/κ of the static moment, linear in the window-mean curvature; its
  mean over the windows (the global model's misfit of the mean C0, reported as
  ``slow_part_offset_per_um``) is removed, so the windows carry only its modulation;
* the same model with T2 and ψ frozen at their global values gives the Ω(t) the cell would
  have without modulating its second harmonic, and with ΔT0 = 0 the Ω(t) without modulating
  its slow part: which of the two the model needs says which modulation steers the cell.

Each is compared with the measured Ω(t) of the same windows, the one measured Ω(t) of the
package (``steering.rotation_hz`` of the analysis: the mean of dα/dt over each window's
whole beats, in which the beat's wobble of the angle cancels). Correlations are Pearson's
r with a Fisher-z 95 % interval on the windows (which share no beat but their boundary
ones); below 4 windows the interval is [−1, 1] and the correlation is reported as
undetermined.
"""

from __future__ import annotations

import math
import time

import numpy as np

from flagella.fitting.evaluate import ModelRunner
from flagella.fitting.targets import windows_at

__all__ = ["fit_time_resolved", "correlation_with_interval", "fig_time_resolved"]

#: Largest T2/T1 a window may take (the global fit's bound).
MAX_T2_OVER_T1 = 1.5
#: Step of T0/κ for the slow part's response, 1/µm (C0 is linear in it).
DX_PER_UM = 0.005


def correlation_with_interval(a: np.ndarray, b: np.ndarray, n_eff: float) -> dict:
    """Pearson r of two series and its Fisher-z 95 % interval on ``n_eff`` samples."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 3 or np.std(a[ok]) == 0 or np.std(b[ok]) == 0:
        return {"r": None, "ci95": [-1.0, 1.0], "n_eff": float(n_eff), "determined": False}
    r = float(np.corrcoef(a[ok], b[ok])[0, 1])
    if n_eff < 4:
        return {"r": r, "ci95": [-1.0, 1.0], "n_eff": float(n_eff), "determined": False}
    z, h = math.atanh(max(min(r, 0.999999), -0.999999)), 1.96 / math.sqrt(n_eff - 3)
    return {"r": r, "ci95": [math.tanh(z - h), math.tanh(z + h)], "n_eff": float(n_eff),
            "determined": True}


def _q(e: dict) -> np.ndarray:
    """Second harmonic in the frame of the first, C2/C1 e^{−i(2θ1 − θ2)}, of an evaluation."""
    return (e["c2"] / e["c1"]) * np.exp(-1j * e["phase"])


def _response(run, base, r_ratio: float, dx_per_um: float):
    """Responses of ``base`` (its T2 = r·T1) from five runs: G, K, H (P,) of Q = G v + K v̄ + H
    (four runs at v = r e^{−i(ψ + jπ/2)}), and the slow part C0(s) = C0_base(s) + g0(s) x,
    x = ΔT0/κ (1/µm; a fifth run at x = ``dx_per_um``)."""
    psis = base.psi + np.arange(4) * np.pi / 2
    v = r_ratio * np.exp(-1j * psis)
    runs = [base.replace(T2=r_ratio * base.T1, psi=float(p % (2 * np.pi))) for p in psis]
    runs.append(base.replace(T0=base.T0 + dx_per_um * base.kappa))
    evs = run(runs)
    if any("error" in e for e in evs):
        return None
    q = np.stack([_q(e) for e in evs[:4]])  # (4, P)
    design = np.column_stack([v, np.conj(v), np.ones(4)])
    coef = np.linalg.lstsq(design, q, rcond=None)[0]  # (3, P)
    c0_base = np.mean([e["c0"] for e in evs[:4]], axis=0)
    g0 = (evs[4]["c0"] - evs[0]["c0"]) / dx_per_um  # evs[0]: the same model at x = 0
    return coef, c0_base, g0


def _solve_x(g0: np.ndarray, dc0: np.ndarray) -> float:
    """Least-squares x of g0 x = ΔC0 along s (1/µm)."""
    den = float(g0 @ g0)
    return float(g0 @ dc0 / den) if den > 0 else 0.0


def _solve_v(coef: np.ndarray, q_target: np.ndarray, q_now: np.ndarray | None = None,
             v_now: complex = 0j) -> complex:
    """v minimising Σ_s |G v + K v̄ + H − Q|² (or the Gauss–Newton step from ``v_now``
    where the model gives ``q_now``)."""
    g, k, h = coef
    rhs = (q_target - h - g * v_now - k * np.conj(v_now)) if q_now is None else \
        (q_target - q_now)
    # real-linear in (x, y), v = x + iy: (G + K) x + i (G − K) y
    a = np.concatenate([np.column_stack([(g + k).real, (1j * (g - k)).real]),
                        np.column_stack([(g + k).imag, (1j * (g - k)).imag])])
    b = np.concatenate([rhs.real, rhs.imag])
    x, y = np.linalg.lstsq(a, b, rcond=None)[0]
    return complex(v_now + x + 1j * y)


def _clip(v: complex) -> complex:
    r = abs(v)
    return v if r <= MAX_T2_OVER_T1 else v * (MAX_T2_OVER_T1 / r)


def _with(base, v: complex, rho: float, f_hz: float, x: float = 0.0):
    t1 = rho * base.T1
    return base.replace(T1=t1, T2=abs(v) * t1, psi=float((-np.angle(v)) % (2 * np.pi)),
                        beat_hz=float(f_hz), T0=base.T0 + x * base.kappa)


def fit_time_resolved(exp, fit, su, *, client=None) -> dict:
    """T2(t), ψ(t) per window; the model's Ω(t) against the measured Ω(t) (module docstring).

    Parameters
    ----------
    exp : AnalysisResult
    fit : FitResult
        The global fit (its ``params``).
    su : fitting.problem.FitProblem
        The global fit's targets and evaluation spec.
    client : dask.distributed.Client, optional

    Returns
    -------
    dict (fit.json ``time_resolved``): ``time_s``, ``beat_hz``, ``t1_scale``,
    ``T2_over_T1``, ``psi_rad``, ``rotation_measured_hz``, ``rotation_model_hz``,
    ``rotation_model_unmodulated_hz`` (K,), the correlations, ``statement``.
    """
    t0 = time.perf_counter()
    m, fps = su.m, float(exp.recording.fps)
    steer = getattr(exp, "steering", None)
    if steer is None:
        return {"error": "no windows of steering over time (no measured rotation, or too "
                         "few beats): no time-resolved fit"}
    sw = steer.windows
    n_t = exp.kymograph.curvature_per_um.shape[0]
    span = np.round(sw.span_s * fps).astype(int)
    wf = int(np.median(span[:, 1] - span[:, 0]))
    starts = np.clip(span[:, 0], 0, n_t - wf)
    w = windows_at(exp.kymograph.curvature_per_um, exp.kymograph.s_um, m.s_profile_um,
                   fps=fps, starts=starts, window_frames=wf, f0_hz=m.beat_hz)
    n_k = len(starts)
    f_t = np.asarray(sw.beat_hz, dtype=float)
    om_meas = np.asarray(steer.rotation_hz, dtype=float)
    c1w = np.sqrt(np.maximum(w["p1"], 0.0))
    rho = np.median(c1w / m.c1_per_um[None, :], axis=1)
    q_data = w["z2"] / np.maximum(w["c1"], 1e-300)
    c0_data = w["c0"]
    base = fit.params
    run = ModelRunner(su.spec, client)
    r0 = max(base.T2 / base.T1, 0.05)
    resp = _response(run, base.replace(T2=r0 * base.T1), r0, DX_PER_UM)
    if resp is None:
        return {"error": "the response of the model to T2, ψ, T0 could not be run"}
    coef, c0_base, g0 = resp
    v = np.array([_clip(_solve_v(coef, q_data[k])) for k in range(n_k)])
    x = np.array([_solve_x(g0, c0_data[k] - c0_base) for k in range(n_k)])
    ev1 = run([_with(base, v[k], rho[k], f_t[k], x[k]) for k in range(n_k)])
    for k, e in enumerate(ev1):
        if "error" not in e:
            v[k] = _clip(_solve_v(coef, q_data[k], _q(e), v[k]))
            x[k] += _solve_x(g0, c0_data[k] - e["c0"])
            rho[k] *= float(np.median(c1w[k] / e["c1"]))
    v_glob = base.T2 / base.T1 * np.exp(-1j * base.psi)
    # the slow part's level is the global fit's (its misfit of the mean C0 is reported, not
    # put into time): the windows take only its modulation
    x_offset = float(np.mean(x))
    x, x_glob = x - x_offset, 0.0
    ev2 = run([_with(base, v[k], rho[k], f_t[k], x[k]) for k in range(n_k)]
              + [_with(base, v_glob, rho[k], f_t[k], x[k]) for k in range(n_k)]
              + [_with(base, v[k], rho[k], f_t[k], x_glob) for k in range(n_k)])
    om_mod = np.array([e.get("rotation_hz", np.nan) for e in ev2[:n_k]])
    om_unmod = np.array([e.get("rotation_hz", np.nan) for e in ev2[n_k:2 * n_k]])
    om_noslow = np.array([e.get("rotation_hz", np.nan) for e in ev2[2 * n_k:]])
    n_eff = float(n_k)
    corr = correlation_with_interval(om_mod, om_meas, n_eff)
    corr_un = correlation_with_interval(om_unmod, om_meas, n_eff)
    corr_ns = correlation_with_interval(om_noslow, om_meas, n_eff)
    intensity = np.abs(v) * np.sin(-np.angle(v))
    out = {
        "time_s": sw.time_s.tolist(), "window_frames": int(wf),
        "beat_hz": f_t.tolist(), "t1_scale": rho.tolist(),
        "T2_over_T1": np.abs(v).tolist(), "psi_rad": ((-np.angle(v)) % (2 * np.pi)).tolist(),
        "T2_sin_psi_over_T1": intensity.tolist(),
        "rotation_measured_hz": om_meas.tolist(), "rotation_model_hz": om_mod.tolist(),
        "rotation_model_unmodulated_hz": om_unmod.tolist(),
        "rotation_model_static_slow_part_hz": om_noslow.tolist(),
        "T0_over_kappa_change_per_um": x.tolist(),
        "slow_part_offset_per_um": x_offset,
        "correlation_model_vs_measured": corr,
        "correlation_unmodulated_vs_measured": corr_un,
        "correlation_static_slow_part_vs_measured": corr_ns,
        "rms_static_slow_part_minus_measured_hz": float(np.sqrt(np.nanmean(
            (om_noslow - om_meas) ** 2))),
        "rms_model_minus_measured_hz": float(np.sqrt(np.nanmean((om_mod - om_meas) ** 2))),
        "rms_unmodulated_minus_measured_hz": float(np.sqrt(np.nanmean(
            (om_unmod - om_meas) ** 2))),
        "measured_sd_hz": float(np.std(om_meas)),
        "evaluations": run.count, "wall_time_s": time.perf_counter() - t0,
        "method": ("per window: beat rate and T1 scale from the data, T2/T1 and ψ by "
                   "Gauss–Newton on Q(s) = A2 (A1*/|A1|)²/|A1|, and the slow part ΔT0/κ on "
                   "the window-mean curvature C0(s), with the responses measured at the "
                   "global optimum (5 runs), one correction; measured Ω(t) = Hann-"
                   "weighted mean of dα/dt over each window; r with a Fisher-z interval on "
                   "1/g independent windows"),
    }
    out["statement"] = _statement(out) + (
        f". The analysis' own answer from the data (steering over time): {steer.driver}"
        f" — {steer.reason}")
    out["steering_driver"] = steer.driver
    return out


def _fmt_corr(c: dict) -> str:
    if c["r"] is None:
        return "undetermined"
    lo, hi = c["ci95"]
    return f"r = {c['r']:+.2f} [{lo:+.2f}, {hi:+.2f}]"


def _statement(d: dict) -> str:
    c = d["correlation_model_vs_measured"]
    rms = d["rms_model_minus_measured_hz"]
    r_un, r_ns = (d["rms_unmodulated_minus_measured_hz"],
                  d["rms_static_slow_part_minus_measured_hz"])
    s = (f"time-resolved model Ω(t) vs measured Ω(t) over {len(d['time_s'])} windows "
         f"({c['n_eff']:.1f} independent): {_fmt_corr(c)}, r.m.s. difference {rms:.3f} Hz "
         f"(measured s.d. {d['measured_sd_hz']:.3f} Hz); with T2, ψ frozen "
         f"{_fmt_corr(d['correlation_unmodulated_vs_measured'])}, r.m.s. {r_un:.3f} Hz; "
         f"with the slow part frozen {_fmt_corr(d['correlation_static_slow_part_vs_measured'])}"
         f", r.m.s. {r_ns:.3f} Hz")
    if not c["determined"]:
        return s + "; too few independent windows to say which modulation steers the cell"
    if c["r"] <= 0:
        return s + "; the model's Ω(t) does not follow the measured Ω(t) on this recording"
    which = ("the second harmonic (T2, ψ)" if r_un > r_ns else "the slow part (ΔT0)")
    sig = ("" if c["ci95"][0] > 0 else f" (not significant on {c['n_eff']:.1f} independent "
           "windows: the interval of r reaches 0)")
    return (s + f"; the model follows Ω(t){sig}; freezing {which} raises the misfit most, so "
            "its modulation carries Ω(t) in the model of this recording")


def fig_time_resolved(exp, fit):
    """Measured Ω(t), the time-resolved model's Ω(t) and the unmodulated model's; T2(t)/T1
    and ψ(t) below, on two axes sharing one legend (None when the time-resolved fit did not
    run). Legends above the panels, never over the data."""
    import matplotlib.pyplot as plt

    d = getattr(fit, "time_resolved", None) or {}
    if "time_s" not in d:
        return None
    t = np.asarray(d["time_s"])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True, constrained_layout=True)
    a1.plot(t, d["rotation_measured_hz"], "k-", label="measured (whole beats per window)")
    a1.plot(t, d["rotation_model_hz"], "C3--", label="model, T2(t), ψ(t) fitted")
    a1.plot(t, d["rotation_model_unmodulated_hz"], "C0:", label="model, T2, ψ frozen")
    a1.plot(t, d["rotation_model_static_slow_part_hz"], "C1-.", label="model, slow part frozen")
    a1.set_ylabel("Ω (Hz)")
    fig.suptitle("Time-resolved fit: " + _fmt_corr(d["correlation_model_vs_measured"])
                 + " (model vs measured)", fontsize=10)
    a1.legend(loc="lower left", bbox_to_anchor=(0, 1.0), ncol=2, fontsize=7, frameon=False,
              borderaxespad=0.2)
    (h1,) = a2.plot(t, d["T2_over_T1"], "C3-", label="T2/T1 (left axis)")
    a2.set_ylabel("T2/T1", color="C3")
    a3 = a2.twinx()
    (h2,) = a3.plot(t, d["psi_rad"], "C2.", label="ψ (right axis, rad)")
    a3.set_ylabel("ψ (rad)", color="C2")
    a3.tick_params(axis="x", which="both", bottom=False, labelbottom=False)
    a2.legend(handles=[h1, h2], loc="lower left", bbox_to_anchor=(0, 1.0), ncol=2,
              fontsize=7, frameon=False, borderaxespad=0.2)
    a2.set_xlabel("time (s)")
    return fig
