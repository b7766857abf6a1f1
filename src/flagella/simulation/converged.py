"""The converged model: an inextensible filament in tangent-angle coordinates.

The bead chain of the Supplementary Notes (:mod:`flagella.simulation.model`, ``discretisation
= "paper"``) has an answer that depends on its bond length and stiffness. This model is the
continuum filament, discretised so that it converges: N straight rigid segments of length
Δ = L/N (inextensible by construction), exact resistive-force dissipation of each segment,
bending energy κ/(2Δ) Σ (θ_{i+1} − θ_i)², the active moment of eq. 5 averaged over each joint's
interval beyond ``inactive_um``, node 0 pinned at the tether (free to turn) or, for a free
swimmer, carrying the head's isotropic drag. See :mod:`flagella.simulation._angle_kernels`
for the equations and the step, docs/simulation.md for the measured convergence.

The observables are the same as for the bead model, with the nodes r_0 … r_N as "beads".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flagella.errors import ParameterError
from flagella.simulation import _angle_kernels as A
from flagella.simulation.converged_reference import angle_run_numpy
from flagella.simulation.params import FilamentParams, SimOptions

__all__ = [
    "AUTO_SEGMENTS_PER_UM",
    "AngleModel",
    "build_angle_model",
    "n_segments_for",
    "head_drag",
    "angles_from_nodes",
    "run_angle",
    "elastic_energy_angles",
]

#: automatic resolution: segments per µm of filament (see docs/simulation.md, "Resolution")
AUTO_SEGMENTS_PER_UM = 2.4
#: fewest segments the automatic resolution uses
AUTO_MIN_SEGMENTS = 16
#: the paper's nominal bead spacing (µm); the default head drag is head_drag_ratio·ξ⊥·this
PAPER_BOND_UM = 1.8


def head_drag(params: FilamentParams) -> float:
    """Isotropic drag of the head in nN·s/µm (a physical parameter, resolution independent).

    ``params.head_drag_nNs_per_um`` when given, else ``head_drag_ratio · ξ⊥ · 1.8 µm`` (the
    paper's head: ratio × the drag of one nominal 1.8 µm bead; 2.25e-5 nN·s/µm for Fig. 4a).
    """
    if params.head_drag_nNs_per_um is not None:
        return float(params.head_drag_nNs_per_um)
    return params.head_drag_ratio * params.xi_perp_nN * PAPER_BOND_UM


def n_segments_for(params: FilamentParams, options: SimOptions) -> int:
    """Number of segments of the converged model.

    ``options.n_segments`` when given; otherwise ``round(L / bond_um)`` when ``bond_um`` was
    changed from the paper's 1.8 µm (so ``--set bond_um=…`` sets the resolution); otherwise
    the automatic resolution ``max(16, round(AUTO_SEGMENTS_PER_UM · L))``.
    """
    if options.n_segments is not None:
        return int(options.n_segments)
    if params.bond_um != PAPER_BOND_UM:
        return max(2, int(round(params.length_um / params.bond_um)))
    return max(AUTO_MIN_SEGMENTS, int(round(AUTO_SEGMENTS_PER_UM * params.length_um)))


@dataclass(frozen=True)
class AngleModel:
    """Arrays of the tangent-angle discretisation.

    Attributes
    ----------
    params : FilamentParams
    free : bool
    nseg : int
        Segments N.
    delta : float, µm
        Segment length Δ = L/N.
    a : ndarray, shape (N_A,) or (N_A + N + 1,)
        Packed scalars (see ``_angle_kernels.A_*``), followed by the static joint moments
        (nN·µm) when ``T0`` or ``junction_angle_rad`` is set.
    s1, c1, s2, c2 : ndarray, shape (N+1,)
        Joint averages of sin(k s), cos(k s) (first harmonic) and sin(k2 s), cos(k2 s)
        (second) over the active part of each joint's interval; 0 at the two ends.
    anchor : ndarray, shape (2,), µm
    """

    params: FilamentParams
    free: bool
    nseg: int
    delta: float
    a: np.ndarray
    s1: np.ndarray
    c1: np.ndarray
    s2: np.ndarray
    c2: np.ndarray
    anchor: np.ndarray

    @property
    def nq(self) -> int:
        """Number of generalised coordinates (N, or N + 2 when free)."""
        return self.nseg + (2 if self.free else 0)


def _joint_averages(k: float, s_lo: np.ndarray, s_hi: np.ndarray, delta: float):
    """(1/Δ)∫ sin(ks) ds and (1/Δ)∫ cos(ks) ds over [s_lo, s_hi] (0 where empty)."""
    w = np.maximum(s_hi - s_lo, 0.0)
    if k == 0.0:
        return np.zeros_like(w), w / delta
    sa = np.where(w > 0, (np.cos(k * s_lo) - np.cos(k * s_hi)) / (k * delta), 0.0)
    ca = np.where(w > 0, (np.sin(k * s_hi) - np.sin(k * s_lo)) / (k * delta), 0.0)
    return sa, ca


def _joint_averages_ramped(k: float, s_lo: np.ndarray, s_hi: np.ndarray, delta: float,
                           alpha: float, beta: float):
    """(1/Δ)∫ (α + βs) sin(ks) ds and (1/Δ)∫ (α + βs) cos(ks) ds over [s_lo, s_hi]."""
    sa, ca = _joint_averages(k, s_lo, s_hi, delta)
    w = s_hi > s_lo
    if k == 0.0:
        s_int = np.where(w, 0.5 * (s_hi**2 - s_lo**2) / delta, 0.0)
        return alpha * sa, alpha * ca + beta * s_int

    def ssin(x):  # ∫ s sin(ks) ds
        return np.sin(k * x) / k**2 - x * np.cos(k * x) / k

    def scos(x):  # ∫ s cos(ks) ds
        return np.cos(k * x) / k**2 + x * np.sin(k * x) / k

    s_s = np.where(w, (ssin(s_hi) - ssin(s_lo)) / delta, 0.0)
    s_c = np.where(w, (scos(s_hi) - scos(s_lo)) / delta, 0.0)
    return alpha * sa + beta * s_s, alpha * ca + beta * s_c


def _ramp_line(params: FilamentParams, ramp: float) -> tuple[float, float]:
    """(α, β) of 1 + ramp·(2(s − s_a)/(L − s_a) − 1) = α + β s (s_a = inactive_um)."""
    sa, L = params.inactive_um, params.length_um
    beta = 2.0 * ramp / (L - sa)
    return 1.0 - ramp - beta * sa, beta


def _static_moments(params: FilamentParams, lo: np.ndarray, hi: np.ndarray, s: np.ndarray,
                    delta: float) -> np.ndarray | None:
    """Time-independent joint moments (N+1,), nN·µm: T0 and the static curvature profile
    κ·scale·c(s) over the active part, and the junction kink κ·angle/Δ at the inner joint
    nearest ``inactive_um`` (None: all 0)."""
    if params.T0 == 0.0 and params.junction_angle_rad == 0.0 \
            and not params.has_static_curvature:
        return None
    active = np.maximum(hi - lo, 0.0) / delta
    m0 = params.T0 * active
    if params.has_static_curvature:
        pts = np.asarray(params.static_curvature_per_um)
        c = np.interp(s, pts[:, 0], pts[:, 1], left=0.0, right=0.0)
        m0 = m0 + params.kappa * params.static_curvature_scale * c * active
    if params.junction_angle_rad != 0.0:
        j = int(np.clip(np.argmin(np.abs(s - params.inactive_um)), 1, len(s) - 2))
        m0[j] += params.kappa * params.junction_angle_rad / delta
    return m0


def build_angle_model(
    params: FilamentParams, *, free: bool, nseg: int, ramp_s: float = 0.0,
    anchor_um: tuple[float, float] = (0.0, 0.0),
) -> AngleModel:
    """Discretise ``params`` into ``nseg`` rigid segments (see module docstring).

    The active-moment profile beyond eq. 5 (``T0``, ``junction_angle_rad``, ``T1_ramp``,
    ``T2_ramp``): ramps enter the joint averages (s1, c1, s2, c2) as the linear weight
    α + βs; the static moments are appended to the packed scalars ``a`` (``a[N_A:]``,
    N+1 entries), which :func:`~flagella.simulation._angle_kernels.moments` adds. With all
    four at 0 the arrays are exactly those of eq. 5.
    """
    if nseg < 2:
        raise ParameterError(f"n_segments must be >= 2 (a bending joint), got {nseg}")
    L = params.length_um
    d = L / nseg
    s = np.arange(nseg + 1) * d
    lo = np.maximum(s - 0.5 * d, params.inactive_um)
    hi = np.minimum(s + 0.5 * d, L)
    hi[0] = lo[0]
    lo[-1] = hi[-1]  # no joint at the two ends
    k1 = 2 * np.pi / params.wavelength_um
    lam2 = params.second_harmonic_wavelength_um
    k2 = k1 if lam2 is None else 2 * np.pi / lam2
    s1, c1 = _joint_averages(k1, lo, hi, d)
    s2, c2 = (s1, c1) if lam2 is None else _joint_averages(k2, lo, hi, d)
    if params.T1_ramp != 0.0:
        s1, c1 = _joint_averages_ramped(k1, lo, hi, d, *_ramp_line(params, params.T1_ramp))
    if params.T2_ramp != 0.0:
        s2, c2 = _joint_averages_ramped(k2, lo, hi, d, *_ramp_line(params, params.T2_ramp))
    if not np.any(hi > lo):
        raise ParameterError(
            f"FilamentParams: no active joint: inactive_um={params.inactive_um} µm leaves "
            f"no joint between it and the tip (L={L} µm, {nseg} segments)")
    a = np.zeros(A.N_A)
    a[A.A_DELTA] = d
    a[A.A_KAPPA] = params.kappa
    a[A.A_XIPAR] = params.xi_par_nN
    a[A.A_XIPERP] = params.xi_perp_nN
    a[A.A_HEAD] = head_drag(params) if free else 0.0
    a[A.A_FREE] = 1.0 if free else 0.0
    a[A.A_AX], a[A.A_AY] = anchor_um
    a[A.A_T1] = params.T1
    a[A.A_T2] = params.T2
    a[A.A_OMEGA] = 2 * np.pi * params.beat_hz
    a[A.A_PSI] = params.psi
    a[A.A_PSIRATE] = params.psi_rate
    a[A.A_RAMP] = ramp_s
    m0 = _static_moments(params, lo, hi, s, d)
    if m0 is not None:
        a = np.concatenate([a, m0])
    return AngleModel(params=params, free=free, nseg=nseg, delta=d, a=a, s1=s1, c1=c1,
                      s2=s2, c2=c2, anchor=np.asarray(anchor_um, dtype=float))


def angles_from_nodes(model: AngleModel, x_um: np.ndarray) -> np.ndarray:
    """State q of node positions (N+1, 2), µm (segment lengths are not checked)."""
    r = np.diff(x_um, axis=0)
    th = np.unwrap(np.arctan2(r[:, 1], r[:, 0]))
    return np.concatenate([x_um[0], th]) if model.free else th


def elastic_energy_angles(model: AngleModel, q: np.ndarray) -> float:
    """Bending energy κ/(2Δ) Σ (θ_{i+1} − θ_i)², nN·µm."""
    th = q[2:] if model.free else q
    return float(0.5 * model.params.kappa / model.delta * np.sum(np.diff(th) ** 2))


def run_angle(model: AngleModel, q, qm1, qm2, qm3, qd, nprev: int, i0: int, nsteps: int,
              h: float, t_out, x_out, acc, acc_head, *, accumulate: bool, order: int = 4,
              backend: str = "numba", dense: bool = False):
    """Advance the state by ``nsteps`` steps of ``h`` s (see ``_angle_kernels.angle_run``).

    ``backend="numpy"`` runs the readable NumPy reference
    (:func:`flagella.simulation.converged_reference.angle_run_numpy`: M, K and the SBDF step
    as matrices, a dense solve); ``dense`` makes the compiled kernel assemble M and solve by
    Cholesky (O(N³)) instead of the O(N) elimination along the chain (they agree to
    rounding; tests check both). Returns (status, t, nprev).
    """
    fn = A.angle_run if backend == "numba" else angle_run_numpy
    st, t, npv = fn(q, qm1, qm2, qm3, qd, nprev, order, i0, nsteps, h, model.a, model.nseg,
                    model.s1, model.c1, model.s2, model.c2, t_out, x_out, acc, acc_head,
                    accumulate, dense)
    return int(st), float(t), int(npv)


def check_resolution(nseg: int) -> None:
    """Refuse a resolution that the dense solver cannot afford."""
    if nseg > 2000:
        raise ParameterError(f"n_segments={nseg} is too many (at most 2000)")


def relaxation_rate_estimate(params: FilamentParams) -> float:
    """Rate κ/(ξ⊥ L⁴) (1/s): the time scale of the filament's slowest bending modes."""
    return params.kappa / (params.xi_perp_nN * params.length_um**4)

