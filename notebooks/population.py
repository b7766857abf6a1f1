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
# # A population of cells from curvature kymographs
#
# The three shared kymographs (`human_tethered/Skeleton*/curvature.npy`, Gong et al. 2019):
# signed curvature (1/µm), rows are frames at 500 frames/s, 30 arclength points ~0.9 µm
# apart from head to tip. **Sign convention:** the source's own analysis negates these
# arrays before use, so its sign is opposite to ours (counter-clockwise positive):
# `flip_sign=True` (``--flip-sign``). Each array is exactly rank 2 (the source saved a
# two-mode reconstruction), and a kymograph has no positions, so there is no rotation.
# The first 2500 frames (5 s) of each keep the notebook short. Only the public API is used.

# %%
import os
from pathlib import Path

import pandas as pd

import flagella


def find_data(relative: str) -> Path | None:
    """``$FLAGELLA_DATA/relative``, or ``shared/data`` beside the clone."""
    roots = [os.environ.get("FLAGELLA_DATA"), "../shared/data", "../../shared/data"]
    for root in filter(None, roots):
        if (Path(root) / relative).exists():
            return Path(root) / relative
    return None


FOLDER = find_data("human_tethered")
CELLS = sorted(FOLDER.glob("Skeleton*/curvature.npy")) if FOLDER else []
print(f"{len(CELLS)} kymographs" if CELLS else
      "the shared kymographs are not here (set FLAGELLA_DATA): nothing to analyse")

# %%
rows = []
for path in CELLS:
    a = flagella.analyze(path, fps=500, flip_sign=True, frames=(0, 2500))
    s = a.summary
    rows.append({"cell": path.parent.name, "beat_hz": a.beat_frequency_hz,
                 "c1_per_um": a.first_harmonic_amplitude_per_um,
                 "c2_per_um": a.second_harmonic_amplitude_per_um,
                 "phi_rad": a.second_harmonic_phase_rad,
                 "c0_per_um": a.mean_curvature_per_um,
                 "wavelength_um": a.wavelength_um,
                 "modes_1_2_variance": sum(s["modes"]["variance_fraction"][:2]),
                 "warnings": len(a.warnings)})
table = pd.DataFrame(rows)
print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))

# %% [markdown]
# The first two modes hold all the variance (the inputs are rank 2): these kymographs
# cannot tell how an estimator treats a second harmonic of another spatial shape.

# %%
if len(table):
    print(table[["beat_hz", "c1_per_um", "c2_per_um", "c0_per_um"]].agg(["mean", "std"]))
