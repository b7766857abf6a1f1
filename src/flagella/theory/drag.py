"""Resistive-force drag coefficients (eq. S2).

The paper uses the values measured for bull sperm: ξ∥ = 0.69 fN·s/µm² and
ξ⊥/ξ∥ = 1.81. Below the I/O boundary forces are in nN, so ξ∥ = 6.9e-7 nN·s/µm².
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flagella.errors import ParameterError

__all__ = ["Drag", "DEFAULT_DRAG", "FN_PER_NN"]

#: femtonewtons per nanonewton: a value in fN·s/µm² times 1e-6 is in nN·s/µm².
FN_PER_NN = 1e6


@dataclass(frozen=True)
class Drag:
    """Anisotropic resistive-force drag of a slender filament (eq. S2).

    Parameters
    ----------
    xi_par_nNs_per_um2 : float
        Tangential drag coefficient ξ∥ per unit length, nN·s/µm² (default 6.9e-7, i.e. the
        paper's 0.69 fN·s/µm²).
    ratio : float
        Anisotropy ξ⊥/ξ∥ (default 1.81, the paper's value).

    Notes
    -----
    The fluid force per unit length on a filament element with unit tangent t̂ moving with
    velocity v is (eq. S2, and S12 with its sign fixed)::

        f = −ξ∥ (v·t̂) t̂ − ξ⊥ (v − (v·t̂) t̂) = −ξ⊥ (1 − ζ t̂t̂ᵀ) v,   ζ = (ξ⊥ − ξ∥)/ξ⊥.

    Examples
    --------
    >>> d = Drag()
    >>> round(d.xi_perp_nNs_per_um2 * 1e6, 6)  # fN·s/µm²
    1.2489
    >>> Drag.from_fN(0.69).xi_par_nNs_per_um2 == d.xi_par_nNs_per_um2
    True
    """

    xi_par_nNs_per_um2: float = 6.9e-7
    ratio: float = 1.81

    def __post_init__(self) -> None:
        v = self.xi_par_nNs_per_um2
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ParameterError(
                f"Drag.xi_par_nNs_per_um2 must be a finite number > 0 (nN·s/µm²), got {v!r}; "
                "the paper's value is 6.9e-7 (= 0.69 fN·s/µm²)"
            )
        r = self.ratio
        if not (isinstance(r, int | float) and math.isfinite(r) and r > 0):
            raise ParameterError(
                f"Drag.ratio (ξ⊥/ξ∥) must be a finite number > 0, got {r!r}; "
                "the paper's value is 1.81"
            )

    @classmethod
    def from_fN(cls, xi_par_fNs_per_um2: float = 0.69, ratio: float = 1.81) -> Drag:
        """Build from ξ∥ in fN·s/µm² (the unit the paper prints)."""
        try:
            v = float(xi_par_fNs_per_um2) / FN_PER_NN
        except (TypeError, ValueError):
            raise ParameterError(
                f"xi_par_fNs_per_um2 must be a number (fN·s/µm²), got {xi_par_fNs_per_um2!r}"
            ) from None
        return cls(xi_par_nNs_per_um2=v, ratio=ratio)

    @property
    def xi_par(self) -> float:
        """ξ∥, nN·s/µm²."""
        return float(self.xi_par_nNs_per_um2)

    @property
    def xi_perp_nNs_per_um2(self) -> float:
        """ξ⊥ = ratio·ξ∥, nN·s/µm²."""
        return float(self.ratio * self.xi_par_nNs_per_um2)

    @property
    def xi_perp(self) -> float:
        """ξ⊥, nN·s/µm² (short alias)."""
        return self.xi_perp_nNs_per_um2

    @property
    def delta_xi(self) -> float:
        """ξ⊥ − ξ∥, nN·s/µm²."""
        return self.xi_perp - self.xi_par

    @property
    def zeta(self) -> float:
        """Anisotropy ζ = (ξ⊥ − ξ∥)/ξ⊥ (dimensionless, eq. S12)."""
        return 1.0 - 1.0 / self.ratio


#: The paper's drag (ξ∥ = 0.69 fN·s/µm², ξ⊥/ξ∥ = 1.81); the default of every function.
DEFAULT_DRAG = Drag()
