"""Which model extensions the data ask for: Akaike's information criterion on the fit.

The residuals are whitened by the targets' covariance (:mod:`~flagella.fitting.objective`),
so for Gaussian targets χ² = −2 log L + const and AIC = χ² + 2k (k: fitted parameters)
compares models fitted to the same targets. The candidates are the base model (eq. 5 with
k2 free) and every combination of the extensions of
:data:`~flagella.fitting.parameters.EXTENSIONS` (a static moment T0, an intrinsic junction
angle, linear ramps of T1(s) and T2(s), the recording's mean shape as an intrinsic-curvature
profile with a fitted factor).

Cost: each candidate's χ² is first *predicted* by the Gauss–Newton step from the base
optimum, min |r + J Δz|² over the base and the candidate's parameters (the base Jacobian is
the one the intervals need anyway, plus one run per extension parameter). The candidate
with the lowest predicted AIC is then fitted for real (Levenberg–Marquardt from the base
optimum) and kept only if its *achieved* AIC is below the base's; fit.json reports every
candidate (its parameters, k, predicted χ² and AIC) and, for the base and the chosen one,
the achieved values.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

from flagella.fitting.parameters import ALL_PARAMETERS, EXTENSIONS

__all__ = ["CRITERION", "aic", "predicted_chi2", "candidates", "extension_parameters"]

CRITERION = ("AIC = χ² + 2k on the whitened residuals (χ² = −2 log L + const for Gaussian "
             "targets), k the number of fitted parameters")


def aic(chi2: float, k: int) -> float:
    """Akaike's criterion χ² + 2k."""
    return float(chi2 + 2 * k)


def candidates(extensions: dict | None = None) -> list[tuple[str, ...]]:
    """Every combination of extension names (the empty one first)."""
    names = list(EXTENSIONS if extensions is None else extensions)
    return [c for n in range(len(names) + 1) for c in combinations(names, n)]


def predicted_chi2(r: np.ndarray, jac_base: np.ndarray, jac_ext: dict, combo) -> float:
    """min over Δz of |r + [J_base, J_ext] Δz|², the Gauss–Newton χ² of a candidate."""
    cols = [jac_base] + [jac_ext[p] for name in combo for p in EXTENSIONS[name]]
    j = np.column_stack(cols) if cols else np.zeros((len(r), 0))
    dz = np.linalg.lstsq(j, -r, rcond=None)[0]
    res = r + j @ dz
    return float(res @ res)


def extension_parameters(combo) -> list:
    """FitParameter entries a combination of extensions adds."""
    return [ALL_PARAMETERS[p] for name in combo for p in EXTENSIONS[name]]
