# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Analysing a real tethered human sperm cell
#
# The shared real cell (`human_tethered/Skeletonexpnt002Cell1_first_half/trajectory.xyz`,
# Gong et al. 2019): raw tracked midlines, 916 frames at 500 frames/s (1.83 s), tether at the
# origin. Only the public API is used: `flagella.read`, `flagella.analyze`,
# `flagella.predict_rotation` and the results' methods. The data are not part of the
# repository; the notebook says so and stops when they are absent.

# %%
import os
from pathlib import Path

import flagella


def find_data(relative: str) -> Path | None:
    """``$FLAGELLA_DATA/relative``, or ``shared/data`` beside the clone (from the repository
    root or from notebooks/)."""
    roots = [os.environ.get("FLAGELLA_DATA"), "../shared/data", "../../shared/data"]
    for root in filter(None, roots):
        if (Path(root) / relative).exists():
            return Path(root) / relative
    return None


CELL = find_data("human_tethered/Skeletonexpnt002Cell1_first_half/trajectory.xyz")
HAVE_DATA = CELL is not None
print(f"real cell: {CELL}" if HAVE_DATA else
      "the shared real cell is not here (set FLAGELLA_DATA): nothing to analyse")

# %% [markdown]
# ## Read and analyse
# An XYZ file does not carry its frame rate: 500 frames/s is given. `analyze` returns an
# `Analysis` whose headline numbers are attributes and whose `summary` is `summary.json`.

# %%
if HAVE_DATA:
    rec = flagella.read(CELL, fps=500)
    print(f"{rec.n_frames} frames, {rec.n_frames / rec.fps:.2f} s")
    a = flagella.analyze(rec)
    print(f"beat {a.beat_frequency_hz:.2f} Hz, C1 {a.first_harmonic_amplitude_per_um:.3f} 1/µm, "
          f"C2 {a.second_harmonic_amplitude_per_um:.4f} 1/µm, "
          f"φ {a.second_harmonic_phase_rad:.2f} rad")
    print(f"rotation Ω {a.rotation_hz:.3f} Hz (clockwise: negative), "
          f"95 % interval {a.summary['rotation_hz']['ci95']}")
    for w in a.warnings:
        print("warning:", w)

# %% [markdown]
# ## The rotation, and what the theory predicts from the waveform
# `predict_rotation(a)` takes the harmonics of the analysis; the recommended estimate is the
# instantaneous torque balance. The analysis' own `predicted_rotation_hz` also holds the
# balance on the tracked shapes (no model of the waveform), which the summary recommends
# when the input has positions.

# %%
if HAVE_DATA:
    p = flagella.predict_rotation(a)
    print(f"two-harmonic model, torque balance: Ω = {p.rotation_hz:.3f} Hz")
    print("summary's recommendation:", a.summary.get("predicted_rotation_recommended"))
    print(p.to_dataframe().query("recommended"))

# %% [markdown]
# ## Arrays with their units
# `to_dataset()` is the content of `results.nc` (xarray, labelled dimensions, units in the
# attributes); `to_dataframe()` the per-window table of `timeseries.csv`.

# %%
if HAVE_DATA:
    ds = a.to_dataset()
    print(ds["curvature"].dims, ds["curvature"].attrs.get("units"))
    windows = a.to_dataframe()
    print(windows[["time_s", "beat_frequency_hz", "rotation_hz"]].describe().loc[["mean", "std"]])
    a.save("real-cell-analysis", report=False)  # the files `flagella analyze` writes
    print(sorted(p.name for p in Path("real-cell-analysis").iterdir()))
