"""The discretised active filament and its forces (plain NumPy; the readable reference).

Geometry
--------
N beads ``x[i]`` (shape (N, 2), µm), bead 0 at the head (tether) end, arclength
``s_i = i·b`` with rest bond length ``b = L / n_bonds``. Bond vectors ``R_j = x[j+1] − x[j]``
(j = 0 … N−2). Joint j (1 … N−2) sits at bead j between bonds j−1 and j; its turning angle
``θ_j = angle(R_j) − angle(R_{j−1})`` (counter-clockwise positive) defines the discrete
curvature ``C_j = θ_j / b`` (1/µm).

Forces (all in nN)
------------------
* Bonds: ``U = k/2 Σ (|R_j| − b)²``.
* Bending (Supplementary Notes): ``U_b = κ/(2 b³) Σ_j (R_j − R_{j−1})²``, i.e. κ/(2b) Σ θ² for
  small angles, the discrete κ/2 ∫ C² ds. Quadratic in the positions (constant Hessian).
* Active bending torques (eq. 5): ``T_j(t) = T1 sin(k s_j − ω0 t) + T2 sin(k2 s_j − 2ω0 t + ψ)``
  (k2 = k unless ``second_harmonic_wavelength_um`` is set)
  at every joint beyond ``inactive_um`` (zero on the head/midpiece; the joint that straddles
  the boundary gets the active fraction of its bond-length interval). Joint j applies the
  moment ``T_j`` to bond j and ``−T_j`` to bond j−1: on each bond a couple of forces ±T_j/|R|
  perpendicular to it (``F = T_j ∇θ_j``). No net force, no net torque on the filament (the
  moment is internal); the power of these forces is exactly ``Σ_j T_j dθ_j/dt`` =
  ``∫ T ∂t C ds`` (eq. S19), which is what the observables report as generated power.
* Tether: ``U_t = k_t/2 |x[0] − anchor|²``; the filament is free to turn about it.

Drag (resistive force, eq. S2)
------------------------------
Bead i feels ``f = −Γ_i v`` with ``Γ_i = ζ⊥ (I − t tᵀ) + ζ∥ t tᵀ``, ``ζ = ξ·b`` per bead, the
tangent ``t_i`` along ``x[i+1] − x[i−1]`` (the bond direction at the two ends). Bead 0 also
carries an isotropic head drag ``head_drag_ratio·ξ⊥·b``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flagella.errors import ParameterError
from flagella.simulation.params import FilamentParams

__all__ = [
    "Model",
    "build_model",
    "straight_state",
    "arc_state",
    "torques",
    "forces",
    "tangents",
    "mobility",
    "drag_apply",
    "elastic_energy",
    "turning_angles",
    "curvature",
    "stiffness_banded",
    "max_frequency",
    "P_KBOND", "P_B0", "P_CBEND", "P_KT", "P_AX", "P_AY", "P_OMEGA", "P_PSI", "P_PSIRATE",
    "P_MASS", "P_RAMP", "N_P",
]

# layout of the packed parameter vector handed to the compiled kernels
P_KBOND, P_B0, P_CBEND, P_KT, P_AX, P_AY, P_OMEGA, P_PSI, P_PSIRATE, P_MASS, P_RAMP = range(11)
N_P = 11
#: half bandwidth of the (2N × 2N) stiffness matrix with interleaved (x0, y0, x1, y1, ...)
BANDWIDTH = 5


@dataclass(frozen=True)
class Model:
    """Arrays of a discretised filament, ready for the integrators.

    Attributes
    ----------
    params : FilamentParams
    free : bool
        True for a free swimmer (no tether).
    n : int
        Number of beads N.
    b0 : float, µm
        Rest bond length.
    s_um : ndarray, shape (N,), µm
        Arclength of the beads (0 at the head).
    zeta_par, zeta_perp : ndarray, shape (N,), nN·s/µm
        Tangential / normal drag coefficient of each bead (head drag included in bead 0).
    t1, t2 : ndarray, shape (N,), nN·µm
        First/second-harmonic torque amplitude at each joint (0 at the ends and on the
        inactive part).
    sin_ks, cos_ks : ndarray, shape (N,)
        sin(k s_i), cos(k s_i).
    sin_k2s, cos_k2s : ndarray, shape (N,)
        sin(k2 s_i), cos(k2 s_i) of the second harmonic (the same as sin_ks, cos_ks unless
        ``second_harmonic_wavelength_um`` is set).
    p : ndarray, shape (N_P,)
        Packed scalars (see the ``P_*`` indices): bond stiffness, b0, κ/b0³, tether stiffness
        (0 when free), anchor x, y, ω0 (rad/s), ψ, ψ rate (rad/s), bead mass (nN·s²/µm),
        torque ramp duration (s).
    h_const : ndarray, shape (BANDWIDTH + 1, 2N)
        Constant part of the stiffness matrix (bending + tether) in banded lower storage
        ``h[d, i] = H[i + d, i]``.
    anchor : ndarray, shape (2,), µm
    """

    params: FilamentParams
    free: bool
    n: int
    b0: float
    s_um: np.ndarray
    zeta_par: np.ndarray
    zeta_perp: np.ndarray
    t1: np.ndarray
    t2: np.ndarray
    sin_ks: np.ndarray
    cos_ks: np.ndarray
    p: np.ndarray
    h_const: np.ndarray
    anchor: np.ndarray
    sin_k2s: np.ndarray | None = None
    cos_k2s: np.ndarray | None = None

    @property
    def sin_table(self) -> np.ndarray:
        """(2, N): sin(k s) and sin(k2 s), as the compiled kernels take them."""
        return np.stack([self.sin_ks, self.sin_ks if self.sin_k2s is None else self.sin_k2s])

    @property
    def cos_table(self) -> np.ndarray:
        """(2, N): cos(k s) and cos(k2 s)."""
        return np.stack([self.cos_ks, self.cos_ks if self.cos_k2s is None else self.cos_k2s])

    @property
    def omega(self) -> float:
        """ω0 = 2π f0 in rad/s."""
        return float(self.p[P_OMEGA])

    @property
    def mass(self) -> float:
        """Bead mass in nN·s²/µm."""
        return float(self.p[P_MASS])

    @property
    def joint_s_um(self) -> np.ndarray:
        """Arclength of the joints 1 … N−2, µm."""
        return self.s_um[1:-1]


def build_model(
    params: FilamentParams, *, free: bool = False, anchor_um: tuple[float, float] = (0.0, 0.0),
    ramp_s: float = 0.0,
) -> Model:
    """Discretise ``params`` into a :class:`Model`.

    Parameters
    ----------
    params : FilamentParams
    free : bool
        Free swimmer (no tether) instead of a tethered cell.
    anchor_um : (float, float), µm
        Tether point (where bead 0 starts).
    ramp_s : float, s
        The active torques are switched on smoothly, ×(1 − cos(π t / ramp_s))/2 for
        t < ramp_s (0: no ramp). A sudden switch-on makes the tip snap to its preferred
        angle T·b/κ within microseconds, which no step of a beat-resolving size can follow.
    """
    n = params.n_beads
    b0 = params.rest_bond_um
    s = np.arange(n) * b0
    zpar = np.full(n, params.xi_par_nN * b0)
    zperp = np.full(n, params.xi_perp_nN * b0)
    head = (params.head_drag_ratio * params.xi_perp_nN * b0
            if params.head_drag_nNs_per_um is None else params.head_drag_nNs_per_um)
    zpar[0] += head
    zperp[0] += head
    # joint j stands for the arclength [s_j − b/2, s_j + b/2]; its torque is weighted by the
    # fraction of that interval beyond inactive_um, so the active part starts at
    # inactive_um whatever the bond length (a hard cut would switch a whole joint on or off
    # when L or b changes by a hair, changing Ω by tens of per cent)
    weight = np.clip((s + 0.5 * b0 - params.inactive_um) / b0, 0.0, 1.0)
    weight[0] = weight[-1] = 0.0  # torques live on joints 1..N-2
    active = weight > 0
    if not active.any():
        raise ParameterError(
            f"FilamentParams: no active joint: inactive_um={params.inactive_um} µm leaves no "
            f"bead between it and the tip (L={params.length_um} µm, b={b0:.3f} µm); reduce "
            "inactive_um or bond_um"
        )
    t1 = weight * params.T1
    t2 = weight * params.T2
    k = 2 * np.pi / params.wavelength_um
    p = np.zeros(N_P)
    p[P_KBOND] = params.bond_stiffness
    p[P_B0] = b0
    p[P_CBEND] = params.kappa / b0**3
    p[P_KT] = 0.0 if free else params.tether_stiffness
    p[P_AX], p[P_AY] = anchor_um
    p[P_OMEGA] = 2 * np.pi * params.beat_hz
    p[P_PSI] = params.psi
    p[P_PSIRATE] = params.psi_rate
    p[P_MASS] = params.bead_mass
    p[P_RAMP] = ramp_s
    h_const = _constant_hessian(n, p[P_CBEND], p[P_KT])
    lam2 = params.second_harmonic_wavelength_um
    k2 = k if lam2 is None else 2 * np.pi / lam2
    return Model(
        params=params, free=free, n=n, b0=b0, s_um=s, zeta_par=zpar, zeta_perp=zperp,
        t1=t1, t2=t2, sin_ks=np.sin(k * s), cos_ks=np.cos(k * s), p=p, h_const=h_const,
        anchor=np.asarray(anchor_um, dtype=float),
        sin_k2s=np.sin(k2 * s), cos_k2s=np.cos(k2 * s),
    )


def straight_state(model: Model, *, angle_rad: float = 0.0) -> np.ndarray:
    """Straight filament from the anchor at angle ``angle_rad``; shape (N, 2), µm."""
    d = np.array([np.cos(angle_rad), np.sin(angle_rad)])
    return model.anchor[None, :] + model.s_um[:, None] * d[None, :]


def arc_state(model: Model, curvature_per_um: float, *, angle_rad: float = 0.0) -> np.ndarray:
    """Filament bent into a circular arc of curvature ``curvature_per_um`` (1/µm).

    Consecutive bonds turn by ``θ = C·b`` (so the discrete curvature is exactly C at every
    joint); bead 0 at the anchor, first bond at ``angle_rad``. Shape (N, 2), µm.
    """
    theta = curvature_per_um * model.b0
    ang = angle_rad + theta * np.arange(model.n - 1)
    steps = model.b0 * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    return model.anchor[None, :] + np.concatenate([np.zeros((1, 2)), np.cumsum(steps, 0)])


# ------------------------------------------------------------------------------- forces
def torques(model: Model, t: float) -> np.ndarray:
    """Active torque at every bead (joint) at time ``t`` (s), eq. 5; shape (N,), nN·µm."""
    w = model.p[P_OMEGA]
    psi = model.p[P_PSI] + model.p[P_PSIRATE] * t
    ks_sin, ks_cos = model.sin_table, model.cos_table
    # sin(ks − a) = sin ks cos a − cos ks sin a
    a1, a2 = w * t, 2 * w * t - psi
    ramp = model.p[P_RAMP]
    fac = 0.5 * (1.0 - np.cos(np.pi * t / ramp)) if t < ramp else 1.0
    return fac * (model.t1 * (ks_sin[0] * np.cos(a1) - ks_cos[0] * np.sin(a1))
                  + model.t2 * (ks_sin[1] * np.cos(a2) - ks_cos[1] * np.sin(a2)))


def _perp(r: np.ndarray) -> np.ndarray:
    return np.stack([-r[..., 1], r[..., 0]], axis=-1)


def forces(model: Model, x: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, float]:
    """All non-drag forces on the beads.

    Parameters
    ----------
    model : Model
    x : ndarray, shape (N, 2), µm
    t : float, s

    Returns
    -------
    force : ndarray, shape (N, 2), nN
        Bond + bending + active + tether force on each bead.
    torque : ndarray, shape (N,), nN·µm
        Active torque at each joint (0 at the ends).
    max_strain : float
        max_j ||R_j| − b| / b.
    """
    p = model.p
    k, b0, c, kt = p[P_KBOND], p[P_B0], p[P_CBEND], p[P_KT]
    R = np.diff(x, axis=0)
    l2 = np.einsum("ij,ij->i", R, R)
    ln = np.sqrt(l2)
    f = np.zeros_like(x)
    fb = (k * (ln - b0) / ln)[:, None] * R  # pulls j toward j+1 when stretched
    f[:-1] += fb
    f[1:] -= fb
    d = R[1:] - R[:-1]  # x[j+1] − 2x[j] + x[j−1], j = 1..N−2
    f[2:] -= c * d
    f[1:-1] += 2 * c * d
    f[:-2] -= c * d
    T = torques(model, t)
    g = _perp(R) / l2[:, None]  # ∂ angle(R_j) / ∂ x[j+1]
    Tj = T[1:-1, None]
    f[2:] += Tj * g[1:]
    f[1:-1] -= Tj * (g[1:] + g[:-1])
    f[:-2] += Tj * g[:-1]
    if kt > 0:
        f[0] -= kt * (x[0] - model.anchor)
    return f, T, float(np.max(np.abs(ln - b0)) / b0)


def tangents(x: np.ndarray) -> np.ndarray:
    """Unit tangent at each bead (central chord inside, bond at the ends); shape (N, 2)."""
    d = np.empty_like(x)
    d[0] = x[1] - x[0]
    d[-1] = x[-1] - x[-2]
    d[1:-1] = x[2:] - x[:-2]
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def mobility(model: Model, tg: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Velocity Γ⁻¹ f of beads with tangents ``tg`` under forces ``f`` (µm/s)."""
    ft = np.einsum("ij,ij->i", tg, f)
    return (f / model.zeta_perp[:, None]
            + ((1 / model.zeta_par - 1 / model.zeta_perp) * ft)[:, None] * tg)


def drag_apply(model: Model, tg: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Γ v: the (positive) drag coefficient times velocity, nN; the drag force is −Γ v."""
    vt = np.einsum("ij,ij->i", tg, v)
    return model.zeta_perp[:, None] * v + ((model.zeta_par - model.zeta_perp) * vt)[:, None] * tg


def elastic_energy(model: Model, x: np.ndarray) -> float:
    """Bond + bending + tether energy in nN·µm (the active moments are not included)."""
    p = model.p
    R = np.diff(x, axis=0)
    ln = np.linalg.norm(R, axis=1)
    u = 0.5 * p[P_KBOND] * np.sum((ln - p[P_B0]) ** 2)
    u += 0.5 * p[P_CBEND] * np.sum((R[1:] - R[:-1]) ** 2)
    if p[P_KT] > 0:
        u += 0.5 * p[P_KT] * np.sum((x[0] - model.anchor) ** 2)
    return float(u)


def turning_angles(x: np.ndarray) -> np.ndarray:
    """Turning angle θ_j at joints 1 … N−2 (rad, CCW positive); shape (..., N−2)."""
    R = np.diff(x, axis=-2)
    a, b = R[..., :-1, :], R[..., 1:, :]
    cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    dot = np.einsum("...i,...i->...", a, b)
    return np.arctan2(cross, dot)


def curvature(x: np.ndarray, b0: float) -> np.ndarray:
    """Discrete curvature θ_j / b at joints 1 … N−2 (1/µm); shape (..., N−2)."""
    return turning_angles(x) / b0


# ------------------------------------------------------------------ stiffness (Jacobian)
def _constant_hessian(n: int, cbend: float, kt: float) -> np.ndarray:
    """Bending + tether Hessian in banded lower storage ``h[d, i] = H[i + d, i]``."""
    m = 2 * n
    h = np.zeros((BANDWIDTH + 1, m))
    w = (1.0, -2.0, 1.0)
    for j in range(1, n - 1):
        beads = (j - 1, j, j + 1)
        for ia in range(3):
            for ib in range(ia + 1):
                a, b = beads[ia], beads[ib]  # a >= b
                val = cbend * w[ia] * w[ib]
                for r in range(2):
                    h[2 * (a - b), 2 * b + r] += val
    if kt > 0:
        h[0, 0] += kt
        h[0, 1] += kt
    return h


def stiffness_banded(model: Model, x: np.ndarray, T: np.ndarray | None = None) -> np.ndarray:
    """Hessian H of the potential ``U_elastic − Σ_j T_j θ_j`` (torques frozen) at ``x``.

    This is −∂F/∂x exactly (F from :func:`forces` at the time the torques ``T`` belong to).
    Per bond j the block is ``k uuᵀ + k(1 − b/|R|)(I − uuᵀ) − (T_j − T_{j+1}) ∇²φ(R_j)``
    with φ the angle of R_j (the active term and the tension term make H indefinite in
    general); bending and tether add the constant ``model.h_const``.

    Parameters
    ----------
    x : ndarray, shape (N, 2), µm
    T : ndarray, shape (N,), nN·µm, optional
        Joint torques (default: none, the passive filament).

    Returns
    -------
    ndarray, shape (BANDWIDTH + 1, 2N)
        Banded lower storage ``h[d, i] = H[i + d, i]``, nN/µm.
    """
    h = model.h_const.copy()
    k, b0 = model.p[P_KBOND], model.p[P_B0]
    R = np.diff(x, axis=0)
    l2 = np.einsum("ij,ij->i", R, R)
    ln = np.sqrt(l2)
    geo = k * (1.0 - b0 / ln)
    uu = R[:, :, None] * R[:, None, :] / l2[:, None, None]
    K = (k - geo)[:, None, None] * uu + geo[:, None, None] * np.eye(2)[None]
    if T is not None:
        rx, ry = R[:, 0], R[:, 1]
        phi = np.stack([np.stack([2 * rx * ry, ry**2 - rx**2], -1),
                        np.stack([ry**2 - rx**2, -2 * rx * ry], -1)], -2) / (l2**2)[:, None, None]
        K = K - (T[:-1] - T[1:])[:, None, None] * phi
    for j in range(model.n - 1):
        for a in (j, j + 1):  # diagonal blocks
            h[0, 2 * a] += K[j, 0, 0]
            h[0, 2 * a + 1] += K[j, 1, 1]
            h[1, 2 * a] += K[j, 1, 0]
        # off-diagonal block (j+1, j): H[2(j+1)+r, 2j+c] = −K[r, c]
        for r in range(2):
            for cc in range(2):
                row, col = 2 * (j + 1) + r, 2 * j + cc
                h[row - col, col] -= K[j, r, cc]
    return h


def _banded_to_dense(h: np.ndarray) -> np.ndarray:
    m = h.shape[1]
    full = np.zeros((m, m))
    for d in range(h.shape[0]):
        idx = np.arange(m - d)
        full[idx + d, idx] = h[d, : m - d]
        full[idx, idx + d] = h[d, : m - d]
    return full


def max_frequency(model: Model) -> float:
    """Highest angular frequency sqrt(λ_max(H)/m) of the chain at rest (rad/s).

    Sets the stability limit ``2/ω_max`` of velocity-Verlet.
    """
    x = straight_state(model)
    lam = np.linalg.eigvalsh(_banded_to_dense(stiffness_banded(model, x)))
    return float(np.sqrt(max(lam[-1], 0.0) / model.mass))
