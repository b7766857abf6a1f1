"""Fit the active-filament model to a recording (Supplementary Notes, "Sperm model and
simulations"; Suppl. Fig. 6).

* :mod:`~flagella.fitting.simulated` — simulate and analyse a filament exactly like a
  recording.
* :mod:`~flagella.fitting.fit` — κ, T1 (and λ/L) from the principal modes and the curvature
  amplitude; T2, ψ from the rotation velocity and the second-harmonic amplitude.
"""

from flagella.fitting.fit import FitResult, fit_model, mode_distance
from flagella.fitting.simulated import analyse_simulation, crop_from_arclength

__all__ = ["FitResult", "analyse_simulation", "crop_from_arclength", "fit_model",
           "mode_distance"]
