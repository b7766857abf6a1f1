"""Fit the active-filament model to a recording (Supplementary Notes, "Sperm model and
simulations"; Suppl. Fig. 6; docs/fitting.md).

* :mod:`~flagella.fitting.targets` — the waveform targets (modes, C1/C2/φ profiles) and
  their bootstrap scatter: the fit's one door to the estimators.
* :mod:`~flagella.fitting.parameters` — the fitted parameters, one list entry each.
* :mod:`~flagella.fitting.evaluate` — one model run, measured like the recording.
* :mod:`~flagella.fitting.optimize` — batched Levenberg–Marquardt.
* :mod:`~flagella.fitting.objective` — whitened residuals against the targets.
* :mod:`~flagella.fitting.fit` — :func:`fit_model`: the steps below in turn.
* :mod:`~flagella.fitting.problem` — what every stage needs: targets, scatter, beat rate,
  start, the fixed and fitted parameters.
* :mod:`~flagella.fitting.stages` — stage 1 (modes, C1) and stage 2 (every target), the ψ
  scan, the optimiser's calls.
* :mod:`~flagella.fitting.extension_choice` — the extensions chosen by AIC at the optimum.
* :mod:`~flagella.fitting.summary`, :mod:`~flagella.fitting.result` — intervals, targets
  beside what was reached, warnings; :class:`FitResult`.
* :mod:`~flagella.fitting.selection` — AIC over the model extensions.
* :mod:`~flagella.fitting.uncertainty` — intervals, bounds, identifiable pairs.
* :mod:`~flagella.fitting.budget` — conflicts between targets, the rotation budget.
* :mod:`~flagella.fitting.timeresolved` — T2(t), ψ(t) and the slow part per window; Ω(t).
* :mod:`~flagella.fitting.outputs`, :mod:`~flagella.fitting.figures` — fit.json, figures,
  fit_report.html, the population table.
* :mod:`~flagella.fitting.simulated` — simulate and analyse a filament like a recording.
"""

from __future__ import annotations

import importlib

__all__ = ["FitResult", "analyse_simulation", "crop_from_arclength", "fit_model",
           "mode_distance"]

# imported when first used (PEP 562), so that ``flagella.fitting.parameters`` (which the
# command-line parser reads) does not load the whole fit and analysis at start-up
_WHERE = {"FitResult": "result", "fit_model": "fit", "mode_distance": "result",
          "analyse_simulation": "simulated", "crop_from_arclength": "simulated"}


def __getattr__(name: str):
    if name in _WHERE:
        return getattr(importlib.import_module(f"flagella.fitting.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'flagella.fitting' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
