"""Regularised Stokeslets (Cortez' blob) for a flagellum: parameters, kernels, resistance.

The flagellum is a line of regularised Stokeslets (Cortez 2001; Cortez, Fauci & Medovikov
2005) with the blob φ_ε(r) = 15ε⁴/(8π(r² + ε²)^{7/2}); the force density is linear between
the nodes and integrated along each straight segment by adaptive Gauss–Legendre
quadrature (``_hydro_kernels.line_mobility``), so the regularisation ε is a physical
parameter, independent of the node spacing.

**ε tied to the radius.** For a straight line of these Stokeslets the velocity at a point far
from the ends is, to O(ε²), u = f [(2 ln(2ℓ/ε) + 2) I + (2 ln(2ℓ/ε) − 2) t̂t̂] / (8πμ), and the
local slender-body theory of a cylinder of radius a (Keller & Rubinow 1976) gives
f [(2 ln(2ℓ/a) + 1) I + (2 ln(2ℓ/a) − 3) t̂t̂] / (8πμ). The two agree in *both* directions
when ε = a·e^{1/2} ≈ 1.65 a (Cortez & Nicholas 2012 reach the same matching); that is the
default (:attr:`HydroParams.epsilon`).

**Viscosity tied to the project's drag.** Resistive-force theory here uses the measured
ξ∥ = 0.69 fN·s/µm². Gray & Hancock's coefficient ξ∥ = 2πμ/(ln(2λ/a) − 1/2) with the
default radius and the Fig. 4a wavelength (26.65 µm) gives μ = 0.56 mPa·s
(:func:`flagella.theory.slender_body.viscosity_from_xi_par`), a buffer at 37 °C; that is
the default. Ω of a prescribed beat does not depend on μ (torque and rotational drag are
both linear in it); a simulated beat does (the sperm number).

Units: µm, s, nN; viscosity in nN·s/µm² internally (1 mPa·s = 1e-6 nN·s/µm²).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from flagella.errors import ParameterError
from flagella.theory import _hydro_kernels as K

__all__ = ["HydroParams", "DEFAULT_HYDRO", "regularized_stokeslet", "line_mobility_matrix",
           "filament_resistance", "hat_mass_matrix", "filament_dissipation",
           "Hydrodynamics", "HYDRODYNAMICS"]

Hydrodynamics = Literal["rft", "stokeslet", "wall"]
#: the three drag models: local RFT, free-space regularised Stokeslets, and with the wall
HYDRODYNAMICS = ("rft", "stokeslet", "wall")

#: mPa·s → nN·s/µm²
MPA_S = 1e-6

_GX, _GW = K.gauss_tables()


def _default_viscosity_mPa_s() -> float:
    # Gray–Hancock ξ∥ = 2πμ/(ln(2λ/a) − 1/2) = 0.69 fN·s/µm² at a = 0.2 µm, λ = 26.65 µm
    lam, a, xi = 0.65 * 41.0, 0.2, 0.69e-6
    return xi * (math.log(2 * lam / a) - 0.5) / (2 * math.pi) / MPA_S


@dataclass(frozen=True)
class HydroParams:
    """Physical parameters of the nonlocal drag.

    Parameters
    ----------
    radius_um : float, µm
        Flagellar radius a (0.2: a principal piece of ≈ 0.4 µm diameter).
    epsilon_um : float or None, µm
        Regularisation ε of the blob. None: ε = a·e^{1/2} (matches slender-body theory of a
        cylinder of radius a, see module docstring).
    viscosity_mPa_s : float, mPa·s
        μ (0.56: Gray–Hancock's ξ∥ equals the project's 0.69 fN·s/µm² at a = 0.2 µm and
        the Fig. 4a wavelength).
    height_um : float, µm
        Height h of the beat plane above the no-slip wall z = 0 (used by "wall"; 2.0).
    plane : {"free", "held"}
        The beat is planar; "free" (default): no force normal to the plane (f_z = 0, the
        in-plane block of the mobility); "held": no velocity normal to it (u_z = 0). They
        differ at second order in the wall's in-plane/normal coupling; in free space
        they are identical.
    c_res : float
        Resolution of the adaptive quadrature (Gauss points per √(d² + ε²) of segment).
    """

    radius_um: float = 0.2
    epsilon_um: float | None = None
    viscosity_mPa_s: float = round(_default_viscosity_mPa_s(), 4)
    height_um: float = 2.0
    plane: Literal["free", "held"] = "free"
    c_res: float = 4.0

    def __post_init__(self) -> None:
        for name in ("radius_um", "viscosity_mPa_s", "height_um", "c_res"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (
                    math.isfinite(v) and v > 0):
                raise ParameterError(f"HydroParams.{name} must be a finite number > 0, got {v!r}")
        e = self.epsilon_um
        if e is not None and (isinstance(e, bool) or not isinstance(e, int | float)
                              or not (math.isfinite(e) and e > 0)):
            raise ParameterError(f"HydroParams.epsilon_um must be > 0 (µm) or None, got {e!r}")
        if self.plane not in ("free", "held"):
            raise ParameterError(f"HydroParams.plane must be 'free' or 'held', got {self.plane!r}")

    @property
    def epsilon(self) -> float:
        """ε in µm (a·e^{1/2} unless given)."""
        return float(self.epsilon_um) if self.epsilon_um is not None else \
            self.radius_um * math.exp(0.5)

    @property
    def mu(self) -> float:
        """μ in nN·s/µm²."""
        return self.viscosity_mPa_s * MPA_S

    def replace(self, **changes) -> HydroParams:
        """A validated copy with some fields changed."""
        from dataclasses import replace

        return replace(self, **changes)


#: defaults: a = 0.2 µm, ε = a√e, μ = 0.56 mPa·s, h = 2 µm
DEFAULT_HYDRO = HydroParams()


def regularized_stokeslet(x_um, y_um, *, epsilon_um: float, mu: float) -> np.ndarray:
    """Regularised Stokeslet G(x, y), shape (3, 3), µm/(nN·s): velocity at x per unit force at y.

    Parameters
    ----------
    x_um, y_um : array_like, shape (3,), µm
    epsilon_um : float, µm
    mu : float, nN·s/µm²
    """
    g = np.zeros((3, 3))
    d = np.asarray(x_um, dtype=float) - np.asarray(y_um, dtype=float)
    K.stokeslet_3x3(d[0], d[1], d[2], float(epsilon_um), g)
    return g / (8 * math.pi * mu)


def line_mobility_matrix(nodes_um: np.ndarray, *, epsilon_um: float, mu: float, wall: bool,
                         c_res: float = 4.0, in_plane: bool = False) -> np.ndarray:
    """Mobility (3P, 3P) of a linear force density on a polygon: u_i = Σ_j A_ij f_j.

    Parameters
    ----------
    nodes_um : ndarray, shape (P, 3), µm
        Nodes (z > 0 is required with ``wall``: the wall is z = 0).
    epsilon_um, mu : float
        ε (µm), μ (nN·s/µm²).
    wall : bool
        Include the regularised Blake image system of the wall z = 0.
    in_plane : bool
        Return only the (x, y) block, shape (2P, 2P), index 2i + a (a = x, y). With every
        node at one height (a planar beat parallel to the wall) it is assembled by the
        in-plane kernel ``_hydro_kernels.line_mobility_plane`` (the same numbers: free
        space bit for bit, the wall to round-off; ≈ 4× / 6× faster at 99 nodes).

    Returns
    -------
    ndarray, shape (3P, 3P), µm²/(nN·s)
        Velocity (µm/s) at node i, component a, per nodal force density (nN/µm) at node j,
        component b: index 3i + a, 3j + b. The force density is that exerted on the fluid.
    """
    x = np.ascontiguousarray(nodes_um, dtype=float)
    if x.ndim != 2 or x.shape[1] != 3 or x.shape[0] < 2:
        raise ParameterError(f"nodes_um must have shape (P >= 2, 3), got {x.shape}")
    if wall and not (x[:, 2] > 0).all():
        raise ParameterError("with the wall (z = 0) every node needs z > 0 (height_um > 0)")
    nc = 2 if in_plane else 3
    A = np.empty((nc * len(x), nc * len(x)))
    if in_plane and (x[:, 2] == x[0, 2]).all():  # a planar line parallel to the wall
        K.line_mobility_plane(np.ascontiguousarray(x[:, :2]), float(x[0, 2]),
                              float(epsilon_um), bool(wall), _GX, _GW, 1, K.N_GAUSS_MAX,
                              float(c_res), A)
    else:
        K.line_mobility(x, float(epsilon_um), bool(wall), _GX, _GW, 1, K.N_GAUSS_MAX,
                        float(c_res), nc, A)
    A /= 8 * math.pi * mu
    return A


def hat_mass_matrix(nodes_um: np.ndarray) -> np.ndarray:
    """∫ φ_i φ_j ds of the hat functions on the polygon, shape (P, P), µm (tridiagonal).

    The force (nN) that node i stands for is Σ_j W_ij f_j, and ∫ f·u ds = Σ u_i W_ij f_j
    for velocities and force densities both linear along each segment.
    """
    x = np.asarray(nodes_um, dtype=float)
    ell = np.linalg.norm(np.diff(x, axis=0), axis=1)
    W = np.zeros((len(x), len(x)))
    i = np.arange(len(ell))
    W[i, i] += ell / 3
    W[i + 1, i + 1] += ell / 3
    W[i, i + 1] += ell / 6
    W[i + 1, i] += ell / 6
    return W


def _check_mode(mode: str) -> None:
    if mode not in ("stokeslet", "wall"):
        raise ParameterError(f"nonlocal hydrodynamics must be 'stokeslet' or 'wall', got {mode!r}")


def filament_resistance(nodes_um: np.ndarray, *, mode: str, hydro: HydroParams = DEFAULT_HYDRO,
                        ) -> np.ndarray:
    """In-plane resistance R (2P, 2P): nodal force densities on the fluid f = R U.

    Parameters
    ----------
    nodes_um : ndarray, shape (P, 2), µm
        The filament in its beat plane, which lies at z = ``hydro.height_um`` above the wall.
    mode : {"stokeslet", "wall"}
        Free space, or with the wall's image system.

    Returns
    -------
    ndarray, shape (2P, 2P), nN·s/µm²
        Index 2i + a (a = x, y). The fluid's force density on the filament is −f.
    """
    _check_mode(mode)
    x = np.asarray(nodes_um, dtype=float)
    P = len(x)
    x3 = np.column_stack([x, np.full(P, hydro.height_um)])
    if hydro.plane == "free" or mode == "stokeslet":
        return np.linalg.inv(line_mobility_matrix(
            x3, epsilon_um=hydro.epsilon, mu=hydro.mu, wall=mode == "wall", c_res=hydro.c_res,
            in_plane=True))
    A = line_mobility_matrix(x3, epsilon_um=hydro.epsilon, mu=hydro.mu, wall=True,
                             c_res=hydro.c_res)
    keep = np.ones(3 * P, bool)
    keep[2::3] = False
    return np.linalg.inv(A)[np.ix_(keep, keep)]


def filament_dissipation(nodes_um: np.ndarray, *, mode: str,
                         hydro: HydroParams = DEFAULT_HYDRO) -> np.ndarray:
    """Symmetric dissipation matrix Z (2P, 2P), nN·s/µm: power Uᵀ Z U, nodal forces Z U.

    Z = sym((W ⊗ I₂) R), W the hat mass matrix: the Galerkin form of the collocation
    resistance (symmetrised: a collocated R is not exactly symmetric; its symmetric part
    carries all of the dissipation). For a local drag R = Ξ it is the exact dissipation
    matrix of velocities linear along each segment (the converged model's RFT matrix).
    """
    R = filament_resistance(nodes_um, mode=mode, hydro=hydro)
    W2 = np.kron(hat_mass_matrix(nodes_um), np.eye(2))
    Z = W2 @ R
    return 0.5 * (Z + Z.T)
