"""Figures of a fit: Suppl. Fig. 6 (rotation angle and eigenmodes, recording vs model),
the harmonic profiles C1(s), C2/C1(s), φ(s), the stroboscopic overlay of the beats
(Fig. 4a), the intervals with the pairs determined only together, the rotation budget, and
the population of fitted cells. Conflicts are written onto the panels they concern."""

from __future__ import annotations

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from flagella.fitting.targets import align_modes  # noqa: E402

__all__ = ["fig_fit_modes", "fig_fit_rotation", "fig_fit_profiles", "fig_fit_overlay",
           "fig_fit_intervals", "fig_rotation_budget", "fig_population", "FIT_FIGURES"]

_C = ("#1f77b4", "#d62728", "#2ca02c")

#: Parameter names as a biophysicist writes them.
_PRETTY = {"kappa": "κ", "T1": "T1", "T1_over_kappa": "T1/κ",
           "wavelength_over_length": "λ/L", "tip_um": "untracked tip", "inactive_um":
           "inactive length", "T2_over_T1": "T2/T1", "psi": "ψ", "head_drag_ratio":
           "head drag ratio", "second_harmonic_wavelength_um": "λ2", "T0_over_kappa": "T0/κ",
           "junction_angle_rad": "junction angle", "T1_ramp": "ramp of T1",
           "T2_ramp": "ramp of T2", "static_curvature_scale": "mean-shape factor",
           "T2": "T2", "T0": "T0", "length_um": "L"}
#: Unit suffixes of parameter names (a name without a label of its own loses them).
_SUFFIXES = ("_per_um", "_rad", "_um", "_hz", "_nN")


def _unit(u: str) -> str:
    """A unit to print after a value ("" for a dimensionless "1")."""
    return "" if u in ("", "1", None) else f" {u}"


def _pretty(name: str) -> str:
    """A parameter's name in words (a name added later: its words without the unit
    suffix, underscores as spaces)."""
    if name in _PRETTY:
        return _PRETTY[name]
    for suf in _SUFFIXES:
        if name.endswith(suf):
            name = name[: -len(suf)]
            break
    return name.replace("_over_", "/").replace("_", " ")


def _bound_note(name: str, v: dict) -> str:
    """What a parameter's interval is, when it is not a measurement: the search bounds
    (the data do not determine it), one search bound, or the value at a bound."""
    from flagella.fitting.parameters import ALL_PARAMETERS

    p = ALL_PARAMETERS.get(name)
    lo_b, hi_b = (p.lower, p.upper) if p is not None and not p.periodic else (None, None)
    at_lo = lo_b is not None and abs(v["low"] - lo_b) <= 1e-9 * max(1.0, abs(lo_b))
    at_hi = hi_b is not None and abs(v["high"] - hi_b) <= 1e-9 * max(1.0, abs(hi_b))
    if v.get("unconstrained") or (at_lo and at_hi):
        return " (interval = search bounds: not determined)"
    if at_lo or at_hi:
        return f" (interval cut at the search bound {lo_b if at_lo else hi_b:g})"
    return " (at its bound)" if v.get("at_bound") else ""


def _note_axes(fig, gs_cell, text: str) -> None:
    """A text-only panel (below the data, never over it), wrapped to its width."""
    import textwrap

    ax = fig.add_subplot(gs_cell)
    ax.axis("off")
    ax.text(0, 1, "\n".join(textwrap.fill(t, 115) for t in text.split("\n")), va="top",
            fontsize=7, color="#b00", transform=ax.transAxes)


def _unwrap_near(model: np.ndarray, measured: np.ndarray) -> np.ndarray:
    """The model's angles shifted by whole turns to lie within π of the measured ones."""
    return measured + np.angle(np.exp(1j * (np.asarray(model) - measured)))


def _conflict_text(fit, which: str) -> str:
    return "\n".join(c["message"] for c in fit.conflicts if which in c["targets"])


def fig_fit_modes(exp, fit):
    """Suppl. Fig. 6b: the principal modes of the recording and of the fitted model."""
    m = fit.measured
    al = align_modes(m.modes, m.s_um, fit.final["modes"], fit.final["s_um"])
    txt = _conflict_text(fit, "modes")
    fig = plt.figure(figsize=(7, 3.4 + (0.9 if txt else 0)), constrained_layout=True)
    gs = fig.add_gridspec(2 if txt else 1, 1, height_ratios=[3.4, 0.9] if txt else [1])
    ax = fig.add_subplot(gs[0])
    for k in range(m.modes.shape[1]):
        ax.plot(m.s_um, m.modes[:, k], color=_C[k], label=f"Γ{k + 1} recording")
        ax.plot(m.s_um, al[:, k], color=_C[k], ls="--", label=f"Γ{k + 1} model")
    ax.set_xlabel("arclength s from the first tracked point (µm)")
    ax.set_ylabel("Γn(s)")
    ax.set_title(f"Eigenmodes, recording vs fitted model (Suppl. Fig. 6b); distance "
                 f"{fit.achieved['mode_distance']:.3f} (modes 1–2)", fontsize=10)
    ax.legend(fontsize=7, ncol=3)
    if txt:
        _note_axes(fig, gs[1], txt)
    return fig


def fig_fit_rotation(exp, fit):
    """Suppl. Fig. 6a: rotation angle of the recording and of the model (None without)."""
    if exp.rotation_angle_rad is None:
        return None
    t = exp.time_s
    txt = _conflict_text(fit, "rotation")
    fig = plt.figure(figsize=(7, 3.4 + (0.9 if txt else 0)), constrained_layout=True)
    gs = fig.add_gridspec(2 if txt else 1, 1, height_ratios=[3.4, 0.9] if txt else [1])
    ax = fig.add_subplot(gs[0])
    a0 = exp.rotation_angle_rad - exp.rotation_angle_rad[0]
    ax.plot(t, np.degrees(a0), color=_C[0], label="recording")
    ax.plot(t, np.degrees(2 * np.pi * fit.achieved["rotation_hz"] * t), color=_C[2],
            ls="--", label=f"model, Ω = {fit.achieved['rotation_hz']:.3f} Hz")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("rotation angle (deg)")
    ax.set_title("Rotation angle (Suppl. Fig. 6a)", fontsize=10)
    ax.legend(fontsize=8)
    if txt:
        _note_axes(fig, gs[1], txt)
    return fig


def fig_fit_profiles(exp, fit):
    """Measured vs fitted C1(s), C2/C1(s) and φ(s), bands: bootstrap ±2 s.d."""
    tp, ap = fit.targets["profile"], fit.achieved["profile"]
    s = np.asarray(tp["s_um"])
    sd = fit.targets.get("profile_sd", {})
    fig, axs = plt.subplots(1, 3, figsize=(10, 3.2), constrained_layout=True)
    for ax, key, lab, comp in ((axs[0], "c1_per_um", "C1 (1/µm)", "c1"),
                               (axs[1], "c2_over_c1", "C2/C1", "r21"),
                               (axs[2], "phi_rad", "φ (rad, unwrapped)", "phi")):
        y = np.asarray(tp[key], dtype=float)
        model = np.asarray(ap[key], dtype=float)
        if key == "phi_rad":  # angles: unwrapped along s, the model within π of the data
            y = np.unwrap(y)
            model = _unwrap_near(model, y)
        ax.plot(s, y, "o-", color=_C[0], label="recording")
        if key in sd:
            e = 2 * np.asarray(sd[key])
            ax.fill_between(s, y - e, y + e, color=_C[0], alpha=0.2, lw=0,
                            label="recording ± 2 s.d. (bootstrap)")
        ax.plot(s, model, "s--", color=_C[2], label="fitted model")
        ax.set_xlabel("s (µm)")
        ax.set_ylabel(lab)
        txt = _conflict_text(fit, comp)
        if txt:
            ax.set_title("conflict (see the intervals figure)", color="#b00", fontsize=9)
    handles, labels = axs[0].get_legend_handles_labels()
    for ax in axs[1:]:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=7,
               frameon=False)
    fig.suptitle("Harmonic profiles along the flagellum, recording vs fitted model",
                 fontsize=10)
    return fig


def _shapes_from_curvature(c: np.ndarray, ds: float) -> np.ndarray:
    ang = np.cumsum(c, axis=1) * ds
    ang -= ang[:, :1]
    x = np.cumsum(np.cos(ang), axis=1) * ds
    y = np.cumsum(np.sin(ang), axis=1) * ds
    return np.stack([x, y], axis=-1)


def fig_fit_overlay(exp, fit, *, n_phases: int = 8):
    """Fig. 4a: stroboscopic overlay of one beat, recording (left) and fitted model (right),
    each rebuilt from its curvature with the first tracked point clamped along +x; both
    panels share the limits of the shapes, so the beats fill them."""
    from flagella.analysis.curvature import curvature_three_point

    fps = float(exp.recording.fps)
    per = int(round(fps / fit.targets["beat_hz"]))
    c_m = exp.kymograph.curvature_per_um
    ds = float(np.diff(exp.kymograph.s_um[:2])[0])
    pts = fit.final.get("midlines_um")
    frames = np.linspace(0, per, n_phases, endpoint=False).astype(int)
    rows = [("recording", c_m)]
    if pts is not None:
        rows.append(("fitted model", curvature_three_point(pts)))
    shapes = [(lab, _shapes_from_curvature(c[frames], ds)) for lab, c in rows]
    allxy = np.concatenate([sh.reshape(-1, 2) for _, sh in shapes])
    allxy = allxy[np.isfinite(allxy).all(axis=1)]
    lo, hi = allxy.min(axis=0), allxy.max(axis=0)
    pad = 0.05 * float(np.max(hi - lo))
    width = float(hi[0] - lo[0]) + 2 * pad
    height = float(hi[1] - lo[1]) + 2 * pad
    n = len(shapes)
    panel_h = float(np.clip(4.2 * height / max(width, 1e-9), 2.2, 5.5))
    fig, axs = plt.subplots(1, n, figsize=(min(11, 1.2 + 4.2 * n), panel_h + 0.8),
                            constrained_layout=True, squeeze=False)
    cmap = plt.get_cmap("viridis")
    for ax, (lab, sh) in zip(axs[0], shapes, strict=True):
        for i, xy in enumerate(sh):
            ax.plot(xy[:, 0], xy[:, 1], color=cmap(i / n_phases), lw=1.2)
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_aspect("equal")
        ax.set_xlabel("x (µm)")
        ax.set_ylabel("y (µm)")
        ax.set_title(f"{lab}: {n_phases} phases of one beat", fontsize=9)
    return fig


def _combination(p: dict) -> str:
    """A pair's determined combination in words: 'λ/L + 0.02 untracked tip = 1.00 [..]',
    the first coefficient made +1 (the sign of the whole combination is arbitrary)."""
    import re

    name = str(p["determined_combination"])
    val, lo, hi = p["value"], p["low"], p["high"]
    m = re.fullmatch(r"(-?[\d.]+) (.+?) ([+−-]) ([\d.]+) (.+)", name)
    if m:
        a, x, sign, b, y = m.groups()
        a, b = float(a), float(b) * (-1 if sign in "−-" else 1)
        if a < 0:
            a, b, val, lo, hi = -a, -b, -val, -hi, -lo
        coef = f"{a:.2f} " if abs(a - 1) > 5e-3 else ""
        xs = " ".join(_pretty(w) for w in x.split())
        ys = " ".join(_pretty(w) for w in y.split())
        name = f"{coef}{xs} {'+' if b >= 0 else '−'} {abs(b):.2f} {ys}"
    else:
        for k, v in _PRETTY.items():
            name = re.sub(rf"\b{k}\b", v, name)
    return f"{name} = {val:.3g} [{lo:.3g}, {hi:.3g}]"


def fig_fit_intervals(exp, fit):
    """Fitted values with 95 % intervals (relative to the value; angles in degrees about
    the value), the pairs determined only together (Suppl. Notes: κ–L, κ–T1) and the
    conflicts. An interval that reaches the search bounds because the data do not
    determine the parameter is drawn grey and labelled so."""
    import textwrap

    iv = {k: v for k, v in fit.intervals.items() if isinstance(v, dict)}
    angles = [n for n in iv if iv[n].get("unit") == "rad"]
    ratios = [n for n in iv if n not in angles]
    lines = ["Determined only together:"] + [
        f"  {_pretty(p['pair'][0])} and {_pretty(p['pair'][1])} (r = {p['correlation']:+.2f}):"
        f" {_combination(p)}" for p in fit.identifiability] if fit.identifiability else [
        "No pair of parameters with |r| ≥ 0.9."]
    lines += ["", "Conflicts:"] + ([f"  {c['message']}" for c in fit.conflicts]
                                   if fit.conflicts else ["  none"])
    text = "\n".join(textwrap.fill(t, 150, subsequent_indent="    ") for t in lines)
    n_text = text.count("\n") + 1
    text_h = 0.13 * n_text + 0.2
    fig = plt.figure(figsize=(11, 0.3 * max(len(ratios), len(angles), 3) + 1.2 + text_h),
                     constrained_layout=True)
    gs = fig.add_gridspec(2, 2, width_ratios=[1.5, 0.8],
                          height_ratios=[0.3 * max(len(ratios), len(angles), 3) + 1.2, text_h])
    ax = fig.add_subplot(gs[0, 0])
    for i, n in enumerate(ratios):
        v = iv[n]
        if v["log"]:
            lo, hi = v["low"] / v["value"], v["high"] / v["value"]
        else:
            d = max(abs(v["value"]), 1e-9)
            lo, hi = 1 + (v["low"] - v["value"]) / d, 1 + (v["high"] - v["value"]) / d
        free = "not determined" in _bound_note(n, v)
        ax.plot([lo, hi], [i, i], color="#aaa" if free else _C[0], lw=3)
        ax.plot([1], [i], "ko", ms=4)
    ax.set_yticks(range(len(ratios)), [
        f"{_pretty(n)} = {iv[n]['value']:.3g}{_unit(iv[n]['unit'])}{_bound_note(n, iv[n])}"
        for n in ratios], fontsize=7)
    ax.set_xlabel("95 % interval / value")
    ax.set_title("Fitted parameters, 95 % intervals", fontsize=9)
    ax = fig.add_subplot(gs[0, 1])
    for i, n in enumerate(angles):
        v = iv[n]
        d_lo, d_hi = np.degrees(v["low"] - v["value"]), np.degrees(v["high"] - v["value"])
        ax.plot([d_lo, d_hi], [i, i], color="#aaa" if v.get("unconstrained") else _C[0],
                lw=3)
        ax.plot([0], [i], "ko", ms=4)
    ax.set_yticks(range(len(angles)), [f"{_pretty(n)} = {iv[n]['value']:.3g} rad "
                                       f"({np.degrees(iv[n]['value']):.0f}°)"
                                       for n in angles], fontsize=7)
    ax.set_xlabel("95 % interval − value (degrees)")
    ax.set_title("Angles", fontsize=9)
    if not angles:
        ax.axis("off")
    ax = fig.add_subplot(gs[1, :])
    ax.axis("off")
    ax.text(0, 1, text, va="top", fontsize=7, transform=ax.transAxes)
    return fig


def fig_rotation_budget(exp, fit):
    """The residual rotation budget from the torque balance (measured vs model)."""
    b = fit.rotation_budget
    items = [("measured Ω", b["measured_rotation_hz"]), ("fitted model Ω",
                                                         b["fitted_rotation_hz"]),
             ("balance, measured shapes", b["balance_on_measured_shapes_hz"]),
             ("balance, simulated shapes", b["balance_on_simulated_shapes_hz"]),
             ("balance, measured harmonics", b["balance_of_measured_harmonics_hz"]),
             ("balance, fitted harmonics", b["balance_of_fitted_harmonics_hz"])]
    lost = b["lost_by_taking_the_model_component_hz"]
    items += [(f"lost with the model's {_COMPONENTS.get(k, k)}", v) for k, v in lost.items()]
    labels = [a for a, _ in items]
    vals = np.array([np.nan if v is None else v for _, v in items], dtype=float)
    import textwrap

    statement = textwrap.fill(b.get("statement", ""), 110)
    n_st = statement.count("\n") + 1 if statement else 0
    fig, ax = plt.subplots(figsize=(7, 0.35 * len(items) + 1.5 + 0.12 * n_st),
                           constrained_layout=True)
    y = np.arange(len(items))[::-1]
    ax.barh(y, np.nan_to_num(vals), color=["#1f77b4", "#2ca02c"] + ["#888"] * 4
            + ["#d62728"] * len(lost))
    for yi, v in zip(y, vals, strict=True):
        if not np.isfinite(v):
            ax.text(0, yi, " not available", va="center", fontsize=7, color="#555")
    ax.set_yticks(y, labels, fontsize=7)
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlabel("Ω (Hz, counter-clockwise +)")
    ax.set_title("Residual rotation budget (torque balance)", fontsize=9)
    if statement:  # below the axes, inside the page (constrained layout keeps room for it)
        fig.supxlabel(statement, fontsize=6.5, ha="left", x=0.01)
    return fig


#: The waveform components of the rotation budget, in words.
_COMPONENTS = {"c0": "mean curvature C0", "c1": "first harmonic C1", "c2": "second harmonic C2",
               "phi": "phase φ", "lambda1": "wavelength λ1", "lambda2": "second-harmonic "
               "wavelength λ2", "k2": "second-harmonic wavenumber k2"}


#: (file stem, caption, function) of one recording's fit.
FIT_FIGURES = (
    ("fit_rotation", "Suppl. Fig. 6a: rotation angle, recording vs model", fig_fit_rotation),
    ("fit_modes", "Suppl. Fig. 6b: principal modes, recording vs model", fig_fit_modes),
    ("fit_profiles", "C1(s), C2/C1(s), φ(s), recording vs model", fig_fit_profiles),
    ("fit_overlay", "Fig. 4a: stroboscopic overlay of one beat", fig_fit_overlay),
    ("fit_intervals", "95 % intervals, pairs determined together, conflicts",
     fig_fit_intervals),
    ("fit_rotation_budget", "Residual rotation budget (torque balance)",
     fig_rotation_budget),
)


def fig_population(rows: list[dict]):
    """Distribution across cells of κ, T1, T2/T1 and ψ − φ, each with its 95 % interval."""
    keys = (("kappa", "κ (nN·µm²)"), ("T1", "T1 (nN·µm)"), ("T2_over_T1", "T2/T1"),
            ("psi_minus_phi", "ψ − φ (rad)"))
    n = max(len(rows), 1)
    fig, axs = plt.subplots(1, 4, figsize=(11, 1.4 + 0.22 * n), sharey=True,
                            constrained_layout=True)
    y = np.arange(len(rows))[::-1]
    for ax, (k, lab) in zip(axs, keys, strict=True):
        for yi, r in zip(y, rows, strict=True):
            v, lo, hi = r.get(k), r.get(f"{k}_low"), r.get(f"{k}_high")
            if v is None or (isinstance(v, float) and not np.isfinite(v)):
                continue
            ax.errorbar([v], [yi], xerr=[[v - lo if lo is not None else 0],
                                         [hi - v if hi is not None else 0]],
                        fmt="o", color=_C[0] if not r.get("conflicts") else "#b00",
                        capsize=3, ms=4)
        ax.set_xlabel(lab)
        ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(nbins=4))
    axs[0].set_yticks(y, [r["name"] + (" (failed)" if r.get("status") == "failed" else "")
                          for r in rows], fontsize=7)
    axs[0].set_ylim(-0.7, len(rows) - 0.3)
    fig.suptitle("Fitted cells (95 % intervals; red: the fit reports a conflict)",
                 fontsize=10)
    return fig
