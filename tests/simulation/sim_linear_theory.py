"""Independent truths for the converged model (no code shared with the simulation).

* :func:`linear_response`: the time-periodic solution of the linearised filament
  ξ⊥ ∂t y = −κ ∂s⁴ y + ∂s² m driven by m = T1 χ(s > s_a) sin(ks − ωt), pinned at s = 0
  (y = 0, no moment) and free at s = L (no moment κ y'' − m, no shear), by exact exponentials
  on the passive and the active piece, joined at s_a (y, y', moment and shear continuous).
* :data:`PINNED_FREE_BETA_L`: the slowest bending mode of a pinned–free filament,
  tan βL = tanh βL, whose curvature relaxes at the rate κ β⁴ / ξ⊥.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

PINNED_FREE_BETA_L = brentq(lambda x: np.tan(x) - np.tanh(x), 3.5, 4.5)


def linear_response(s, *, kappa, xi_perp, omega, T1, k, s_a, L):
    """Complex amplitude Y(s) (µm) with y(s, t) = Im(Y(s) e^{−iωt}).

    Parameters in nN, µm, s (κ nN·µm², ξ⊥ nN·s/µm², ω rad/s, T1 nN·µm, k 1/µm).
    """
    lam = (omega * xi_perp / kappa) ** 0.25 * np.exp(1j * (np.pi / 8 + np.pi / 2 * np.arange(4)))
    c = -k**2 * T1 / (kappa * k**4 - 1j * omega * xi_perp)

    def basis(x, a, b, der):
        # e^{λ(x − a)} for Re λ < 0, e^{λ(x − b)} otherwise (bounded on [a, b])
        ref = np.where(lam.real < 0, a, b)
        return lam**der * np.exp(lam * (np.asarray(x)[..., None] - ref))

    def part(x, der):
        return c * (1j * k) ** der * np.exp(1j * k * np.asarray(x))

    def mom(x, der):  # derivatives of M = T1 e^{iks} on the active piece
        return T1 * (1j * k) ** der * np.exp(1j * k * np.asarray(x))

    A = np.zeros((8, 8), complex)
    r = np.zeros(8, complex)
    # passive piece [0, s_a]: coefficients 0..3; active piece [s_a, L]: 4..7
    A[0, :4] = basis(0.0, 0.0, s_a, 0)
    A[1, :4] = basis(0.0, 0.0, s_a, 2)
    for row, der in ((2, 2), (3, 3)):  # free end: κY'' = M, κY''' = M'
        A[row, 4:] = basis(L, s_a, L, der)
        r[row] = mom(L, der - 2) / kappa - part(L, der)
    for row, der in ((4, 0), (5, 1), (6, 2), (7, 3)):  # joins at s_a
        A[row, :4] = basis(s_a, 0.0, s_a, der)
        A[row, 4:] = -basis(s_a, s_a, L, der)
        r[row] = part(s_a, der) - (mom(s_a, der - 2) / kappa if der >= 2 else 0.0)
    coef = np.linalg.solve(A, r)
    s = np.asarray(s, float)
    out = np.where(s <= s_a, basis(s, 0.0, s_a, 0) @ coef[:4],
                   basis(s, s_a, L, 0) @ coef[4:] + part(s, 0))
    return out
