"""Population statistics of many recordings (Fig. 3b, e–g; Suppl. Fig. 5; "n = 35 cells"
style summaries) and their figures; the batch itself runs in :mod:`flagella.workflow.batch`."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from flagella.io.atomic import atomic_path

__all__ = ["LABELS", "population_table", "population_summary", "population_caveats",
           "circular_statistics", "label_of"]


def _r_is_correlation(s: dict) -> bool | None:
    """Whether a recording's R measures a co-variation (its own report does not say
    otherwise): the centred correlation agrees with it and it exceeds the R a constant
    rotation reaches."""
    c = s.get("correlation") or {}
    r, rc, r0 = c.get("R"), c.get("R_centred"), c.get("R_constant_rotation")
    if r is None:
        return None
    if rc is None or rc < 0 or r - rc > 0.5:
        return False
    return not (r0 is not None and r <= r0 + 0.01)


_SCALARS = {
    "beat_frequency_hz": lambda s: s["beat_frequency_hz"],
    "fundamental_hz": lambda s: s["fundamental_hz"],
    "wavelength_um": lambda s: s["wavelength_um"],
    "tracked_length_um": lambda s: s["tracked_length_um"],
    "c1_per_um": lambda s: s["first_harmonic_amplitude_per_um"],
    "c2_per_um": lambda s: s["second_harmonic"]["amplitude_per_um"],
    "phi_rad": lambda s: s["second_harmonic"]["phase_rad"],
    "c0_per_um": lambda s: s["mean_curvature_per_um"],
    "c0_over_c2": lambda s: s["c0_over_c2"],
    "rotation_hz": lambda s: (s["rotation_hz"] or {}).get("mean"),
    "R": lambda s: (s["correlation"] or {}).get("R"),
    "R_is_correlation": _r_is_correlation,
    "R_mean_curvature": lambda s: (s["correlation"] or {}).get("R_mean_curvature"),
    "c2_ci95_low_per_um": lambda s: s["second_harmonic"]["ci95_per_um"][0],
    "c2_ci95_high_per_um": lambda s: s["second_harmonic"]["ci95_per_um"][1],
    "c2_noise_floor_per_um": lambda s: s["second_harmonic"]["noise_floor_per_um"],
    "c2_resolved": lambda s: s["second_harmonic"]["resolved"],
    "c1_ci95_low_per_um": lambda s: s["first_harmonic_ci95_per_um"][0],
    "c1_ci95_high_per_um": lambda s: s["first_harmonic_ci95_per_um"][1],
    "phi_ci95_low_rad": lambda s: s["second_harmonic"]["phase_ci95_rad"][0],
    "phi_ci95_high_rad": lambda s: s["second_harmonic"]["phase_ci95_rad"][1],
    "c1_wavelength_um": lambda s: s["first_harmonic_wavelength_um"],
    "c2_wavelength_um": lambda s: s["second_harmonic"]["wavelength_um"],
    "rotation_ci95_low_hz": lambda s: (s["rotation_hz"] or {}).get("ci95", [None])[0],
    "rotation_ci95_high_hz": lambda s: (s["rotation_hz"] or {}).get("ci95", [None, None])[1],
    "R_ci95_low": lambda s: ((s["correlation"] or {}).get("R_ci95") or [None])[0],
    "R_ci95_high": lambda s: ((s["correlation"] or {}).get("R_ci95") or [None, None])[1],
    "n_significant_modes": lambda s: s["modes"]["n_significant"],
    "variance_modes_1_2": lambda s: float(np.sum(s["modes"]["variance_fraction"][:2])),
    "steering_driver": lambda s: (s.get("steering") or {}).get("driver"),
}

#: Words for the columns (report rows, figure labels).
LABELS = {
    "beat_frequency_hz": "beat rate (Hz)",
    "fundamental_hz": "spectral peak of the curvature (Hz)",
    "wavelength_um": "wavelength (µm)",
    "tracked_length_um": "tracked length (µm)",
    "c1_per_um": "first-harmonic amplitude C1 (1/µm)",
    "c2_per_um": "second-harmonic amplitude C2 (1/µm)",
    "phi_rad": "second-harmonic phase φ (rad)",
    "c0_per_um": "mean curvature C0 (1/µm)",
    "c0_over_c2": "|C0|/|C2|",
    "rotation_hz": "rotation Ω over whole beats (Hz)",
    "R": "R of eq. 6 (cells where it is a correlation)",
    "R_mean_curvature": "correlation of Ω/ω0 with the mean curvature",
    "c2_noise_floor_per_um": "noise floor of C2 (1/µm)",
    "c2_resolved": "second harmonic resolved (fraction)",
    "c1_wavelength_um": "first-harmonic wavelength (µm)",
    "c2_wavelength_um": "second-harmonic wavelength (µm)",
    "n_significant_modes": "significant shape modes",
    "variance_modes_1_2": "variance in modes 1 and 2",
    "R_is_correlation": "R is a correlation (fraction)",
    "steering_driver": "what steers it over time",
}


def label_of(col: str) -> str:
    """The words for a column of the population table (its name when it has none)."""
    if col in LABELS:
        return LABELS[col]
    for side in ("before", "after"):
        if col.endswith(f"_{side}") and col[: -len(side) - 1] in LABELS:
            return f"{LABELS[col[: -len(side) - 1]]}, {side} the stimulus"
    return col.replace("_", " ")


def population_table(summaries: Sequence[dict], names: Sequence[str]):  # -> DataFrame
    """One row per recording with the key scalars of its summary and its warnings
    (``warnings``: the summary's warnings joined by " | ")."""
    import pandas as pd

    rows = []
    for name, s in zip(names, summaries, strict=True):
        row = {"recording": name, "status": "ok" if "error" not in s else "failed",
               "error": s.get("error", "")}
        if "error" not in s:
            for k, f in _SCALARS.items():
                try:
                    row[k] = f(s)
                except (KeyError, TypeError, IndexError):
                    row[k] = None
            row["warnings"] = " | ".join(s.get("warnings", []))
            stim = s.get("stimulus")
            if stim:
                for side in ("before", "after"):
                    for q, v in stim[side].items():
                        row[f"{q}_{side}"] = v["mean"]
        rows.append(row)
    return pd.DataFrame(rows)


#: Columns that are angles (rad): circular statistics.
_ANGLES = ("phi_rad",)
#: Text columns of the table, not statistics.
_TEXT = ("recording", "status", "error", "warnings", "steering_driver")


def _is_bound(col: str) -> bool:
    """An interval bound (``*_ci95_low_*``, ``*_ci95_high_*``): a property of one
    recording's measurement, not a quantity of the population."""
    return "_ci95_" in col or col.endswith(("_ci95_low", "_ci95_high"))


def circular_statistics(angles_rad: np.ndarray) -> dict:
    """Circular mean, mean resultant length R̄ = |⟨e^{iθ}⟩| (1: all equal, 0: uniform) and
    circular s.d. √(−2 ln R̄) of angles in rad."""
    v = np.asarray(angles_rad, dtype=float)
    m = np.mean(np.exp(1j * v))
    r = float(abs(m))
    sd = float(np.sqrt(max(-2 * np.log(max(r, 1e-12)), 0.0)))
    return {"mean": float(np.angle(m)), "circular_mean_rad": float(np.angle(m)),
            "resultant_length": r, "std": sd, "circular_std_rad": sd, "n": int(len(v)),
            "circular": True}


def population_summary(table) -> dict:
    """Statistics of every quantity over the recordings that succeeded: mean, s.d. and n
    (circular mean, mean resultant length and circular s.d. for angles; the fraction for
    yes/no columns); one recording has no s.d. (None). R is pooled only over the recordings
    where it is a correlation (``R_is_correlation``; ``R`` says how many were left out).
    Interval bounds are left out: the mean of lower bounds is not an interval of anything
    (the table keeps them per recording). ``steering`` counts the verdicts of steering over
    time; ``caveats`` lists what the inputs cannot show (e.g. exactly rank-2 kymographs)."""
    ok = table[table["status"] == "ok"]
    out = {"n_recordings": int(len(table)), "n_ok": int(len(ok))}
    for col in ok.columns:
        if col in _TEXT or _is_bound(col):
            continue
        raw = ok[col]
        if col == "R" and "R_is_correlation" in ok:
            keep = ok["R_is_correlation"].astype(object) == True  # noqa: E712 - None is not
            raw = ok.loc[keep, col]
        v = np.asarray(raw.to_numpy(dtype=float, na_value=np.nan))
        v = v[np.isfinite(v)]
        if not len(v):
            continue
        if col in _ANGLES:
            out[col] = circular_statistics(v)
        elif raw.dtype == bool or set(np.unique(v)) <= {0.0, 1.0} and (
                col.endswith("resolved") or col == "R_is_correlation"):
            out[col] = {"fraction": float(v.mean()), "n": int(len(v))}
        else:
            out[col] = {"mean": float(v.mean()), "std": float(v.std(ddof=1)) if len(v) > 1
                        else None, "n": int(len(v))}
        if col == "R" and "R_is_correlation" in ok:
            out[col]["n_left_out"] = int(ok[col].notna().sum() - len(v))
    if "steering_driver" in ok:
        drv = [d for d in ok["steering_driver"] if isinstance(d, str)]
        out["steering"] = {d: drv.count(d) for d in sorted(set(drv))}
    out["caveats"] = population_caveats(table)
    return out


def population_caveats(table) -> list[str]:
    """What the population's inputs cannot show, in words (rank-2 kymographs, ...)."""
    ok = table[table["status"] == "ok"]
    notes = []
    if "variance_modes_1_2" in ok:
        v = ok["variance_modes_1_2"].to_numpy(dtype=float, na_value=np.nan)
        rank2 = [str(n) for n, x in zip(ok["recording"], v, strict=True)
                 if np.isfinite(x) and 1 - x <= 1e-9]
        if rank2:
            notes.append(
                f"{len(rank2)} of {len(ok)} inputs ({', '.join(rank2)}) are exactly rank 2: "
                "reconstructions from two principal modes, not raw curvature; their "
                "harmonics, noise floors and mode counts see only those two modes")
    return notes


def _interval_panel(ax, ok) -> None:
    """C2 of each recording with its 95 % interval and noise floor."""
    need = ("c2_per_um", "c2_ci95_low_per_um", "c2_ci95_high_per_um")
    if not all(c in ok for c in need) or not len(ok):
        ax.set_axis_off()
        return
    c2 = ok["c2_per_um"].to_numpy(dtype=float, na_value=np.nan)
    lo = ok["c2_ci95_low_per_um"].to_numpy(dtype=float, na_value=np.nan)
    hi = ok["c2_ci95_high_per_um"].to_numpy(dtype=float, na_value=np.nan)
    y = np.arange(len(c2))
    ax.errorbar(c2, y, xerr=[c2 - lo, hi - c2], fmt="o", color="#d62728", ms=4, capsize=2)
    if "c2_noise_floor_per_um" in ok:
        ax.plot(ok["c2_noise_floor_per_um"].to_numpy(dtype=float, na_value=np.nan), y, "|",
                color="#7f7f7f", ms=10, label="noise floor")
        ax.legend(fontsize=7)
    ax.set_yticks(y, [str(r) for r in ok["recording"]], fontsize=7)
    ax.set_xlabel("C2 (1/µm), 95 % interval")
    ax.set_title("second harmonic per recording", fontsize=9)


def _population_figure(table, path: Path) -> None:
    fig = population_figure(table)
    import matplotlib.pyplot as plt

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)


def population_figure(table):  # -> matplotlib.figure.Figure
    """The population figure of the recordings whose ``status`` is "ok": histograms of R,
    |C0|/|C2|, ω0 and Ω, the intervals, and before/after a stimulus when there is one."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    ok = table[table["status"] == "ok"]
    panels = [("R", "R of eq. 6 where it is a correlation (Fig. 3b)"),
              ("c0_over_c2", "|C0|/|C2| (Suppl. Fig. 5)"),
              ("beat_frequency_hz", "beat rate"), ("rotation_hz", "rotation Ω")]
    xlabels = {"R": "R", "c0_over_c2": "|C0|/|C2|", "beat_frequency_hz": "beat rate (Hz)",
               "rotation_hz": "Ω (Hz)"}
    stim = "beat_frequency_hz_before" in ok.columns
    n_extra = 1 + (3 if stim else 0)
    fig, axes = plt.subplots(1, len(panels) + n_extra,
                             figsize=(3.2 * (len(panels) + n_extra), 3),
                             constrained_layout=True)
    _interval_panel(axes[len(panels)], ok)
    for ax, (col, title) in zip(axes, panels, strict=False):
        rows = ok
        if col == "R" and "R_is_correlation" in ok:
            rows = ok[ok["R_is_correlation"].astype(object) == True]  # noqa: E712
        v = rows[col].to_numpy(dtype=float, na_value=np.nan) if col in rows else np.array([])
        v = v[np.isfinite(v)]
        if len(v):
            lo, hi = float(v.min()), float(v.max())
            span = None  # equal values: an explicit range (numpy cannot bin a zero range)
            if hi - lo <= 1e-9 * max(1.0, abs(hi)):
                half = max(1e-3 * abs(hi), 1e-6)
                span = (lo - half, hi + half)
            ax.hist(v, bins=max(5, len(v) // 2), range=span, color="#888")
            ax.xaxis.set_major_locator(MaxNLocator(nbins=4))  # tick labels clear of each other
            ax.set_xlabel(xlabels[col], fontsize=8)
            ax.set_ylabel("recordings")
        else:
            ax.text(0.5, 0.5, "unavailable\n(no positions)", ha="center", va="center",
                    transform=ax.transAxes, color="#888")
            ax.set_xticks([])
            ax.set_yticks([])
        ax.set_title(title, fontsize=9)
    if stim:
        for ax, q in zip(axes[len(panels) + 1:], ("beat_frequency_hz", "rotation_hz",
                                              "second_harmonic_intensity_per_um"),
                         strict=False):
            if f"{q}_before" in ok:
                b, a = ok[f"{q}_before"].astype(float), ok[f"{q}_after"].astype(float)
                ax.plot(b, a, "o", label="recordings")
                lim = [min(b.min(), a.min()), max(b.max(), a.max())]
                ax.plot(lim, lim, "k:", label="no change")
                for axis in (ax.xaxis, ax.yaxis):
                    axis.set_major_locator(MaxNLocator(nbins=3))
                ax.ticklabel_format(useOffset=False)
                ax.set_xlabel("before")
                ax.set_ylabel("after")
                ax.set_title(f"{_STIMULUS_WORDS.get(q, q)} (Fig. 3e–g)", fontsize=9)
                ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0, -0.25),
                          frameon=False, ncol=2)
    return fig


#: The quantities before and after a stimulus, in words (figure titles).
_STIMULUS_WORDS = {"beat_frequency_hz": "beat rate (Hz)", "rotation_hz": "rotation Ω (Hz)",
                   "second_harmonic_intensity_per_um": "C2 sin(φ + φ0) (1/µm)"}


def _mode_collapse_figure(paths: list[Path], summaries: list[dict], path: Path) -> None:
    """Fig. 2a: every cell's Γ1, Γ2 against s/λ after rotation and mirroring."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from flagella.analysis.modes import align_mode_pairs
    from flagella.io.results import read_results

    pairs, xs = [], []
    for p, sm in zip(paths, summaries, strict=True):
        if not p.exists() or not sm.get("wavelength_um"):
            continue
        ds = read_results(p)
        pairs.append(ds["mode_shapes"].values[:, :2])
        xs.append(ds["s_um"].values / sm["wavelength_um"])
    if len(pairs) < 2:
        return
    try:
        grid, al = align_mode_pairs(pairs, xs)
    except ValueError:
        return
    fig, ax = plt.subplots(figsize=(6, 3.5), constrained_layout=True)
    for a in al:
        ax.plot(grid, a[:, 0], color="#1f77b4", alpha=0.3, lw=0.8)
        ax.plot(grid, a[:, 1], color="#d62728", alpha=0.3, lw=0.8)
    ax.plot(grid, al[:, :, 0].mean(axis=0), color="#1f77b4", lw=2, label="Γ1 (mean)")
    ax.plot(grid, al[:, :, 1].mean(axis=0), color="#d62728", lw=2, label="Γ2 (mean)")
    ax.set_xlabel("s / λ")
    ax.set_ylabel("mode (aligned)")
    ax.set_title(f"Shape modes of {len(al)} cells, rotated and mirrored (Fig. 2a)", fontsize=10)
    ax.legend(fontsize=8)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)
