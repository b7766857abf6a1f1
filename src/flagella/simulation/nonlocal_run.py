"""The converged filament with nonlocal drag: regularised Stokeslets, free or near a wall.

``SimOptions(hydrodynamics="stokeslet" | "wall")`` replaces the converged model's local RFT
dissipation matrix by the nonlocal one and keeps everything else: the same segments and
tangent angles, the same bending stiffness, the same active moments
(:func:`flagella.simulation._angle_kernels.moments`, called, not copied), the same output,
observables and per-run error companion (:mod:`flagella.simulation.converged_run` calls
:func:`integrate_nonlocal` in place of its RFT integrator).

**Drag.** Node velocities are linear in the rates, V = J(q) q̇ (V_0 = 0 tethered, (Ẋ0, Ẏ0)
free; V_{i+1} = V_i + Δ n_i θ̇_i). The flagellum is a line of regularised Stokeslets at height
``height_um`` above the wall z = 0 ("wall") or in free space, force density linear between
nodes (:func:`flagella.theory.stokeslets.filament_dissipation`, ε = a·e^{1/2}), so the
dissipation matrix is M(q) = Jᵀ Z(q) J, Z the symmetric Galerkin form of the collocated
resistance; for a free swimmer the head's isotropic drag is added on (X0, Y0) as in the
RFT model (the head's flow on the flagellum is left out). μ is chosen so that
Gray–Hancock's ξ∥ at this radius and the beat's wavelength equals the run's ξ∥
(:func:`hydro_for`): the comparison with RFT is at the same drag scale, and what changes
is the anisotropy and the interaction along the flagellum and with the wall.

**Step.** The same SBDF4 as the RFT model with M at the extrapolated state
q* = 4q_n − 6q_{n−1} + 4q_{n−2} − q_{n−3}: one linear solve (25/12 M* + hK) q_{n+1} = M* q̄ +
h g(t_{n+1}) per step (BDF1–3 while the history fills), here by a dense Cholesky (M* is
dense). The bending modes are stiff with real eigenvalues, inside BDF4's stability sector;
M* is symmetric positive definite (a failed Cholesky stops the run as a non-finite state).
Cost per step: one mobility assembly O(N²) (the in-plane kernel), one LU of the mobility
(2P × 2P) and one solve with nq right-hand sides, O(N³); the products with J use its
structure (cumulative sums, O(N²)) (N ≈ 100).

Units: µm, s, nN (as the rest of the simulation).
"""

from __future__ import annotations

import math
import sys

import numpy as np
from numba import njit
from scipy.linalg.lapack import dgetrf, dgetrs, dpotrf, dpotrs

from flagella.simulation import _angle_kernels as A
from flagella.simulation.converged import AngleModel, elastic_energy_angles
from flagella.simulation.params import FilamentParams, SimOptions
from flagella.theory.slender_body import viscosity_from_xi_par
from flagella.theory.stokeslets import MPA_S, HydroParams, hat_mass_matrix, line_mobility_matrix

__all__ = ["hydro_for", "dissipation_nonlocal", "integrate_nonlocal"]


def hydro_for(params: FilamentParams, options: SimOptions) -> HydroParams:
    """The :class:`~flagella.theory.stokeslets.HydroParams` of a run (μ matched, see module)."""
    mu = viscosity_from_xi_par(xi_par_nNs_per_um2=params.xi_par_nN,
                               radius_um=options.filament_radius_um,
                               wavelength_um=params.wavelength_um)
    return HydroParams(radius_um=options.filament_radius_um, viscosity_mPa_s=mu / MPA_S,
                       height_um=options.height_um)


def _jacobian(model: AngleModel, q: np.ndarray) -> np.ndarray:
    """J (2(N+1), nq): node velocities (x, y interleaved) per generalised rate (dense; the
    integrator uses its structure: :func:`_wj`, :func:`_jt`, :func:`_jv`)."""
    n = model.nseg
    off = model.nq - n
    th = q[off:]
    lower = (np.arange(n + 1)[:, None] > np.arange(n)[None, :]).astype(float)
    J = np.zeros((n + 1, 2, model.nq))
    J[:, 0, off:] = -model.delta * np.sin(th)[None, :] * lower
    J[:, 1, off:] = model.delta * np.cos(th)[None, :] * lower
    if off == 2:
        J[:, 0, 0] = 1.0
        J[:, 1, 1] = 1.0
    return J.reshape(2 * (n + 1), model.nq)


def _nodes(model: AngleModel, q: np.ndarray) -> np.ndarray:
    x = np.empty((model.nseg + 1, 2))
    A.nodes(q, model.a, model.nseg, model.nq - model.nseg, x)
    return x


@njit(cache=True)
def _wj(th, delta, off, wd, wo, out):
    """(W ⊗ I₂) J into ``out`` (2P, nq) from J's structure, O(P nq).

    Column off + j of J is Δ n_j on every node i > j (n_j = (−sin θ_j, cos θ_j)), so
    column off + j of (W ⊗ I₂) J is Δ n_j c_i, c_i = Σ_{l>j} W_il (W tridiagonal: diagonal
    ``wd`` (P,), off-diagonal ``wo`` (P−1,), µm); columns 0, 1 (free: X0, Y0) are the row
    sums of W on x, y. th (N,) rad, delta µm.
    """
    P = wd.shape[0]
    out[:, :] = 0.0
    for j in range(P - 1):
        nx = -delta * math.sin(th[j])
        ny = delta * math.cos(th[j])
        for i in range(j, P):
            c = wd[i] if i > j else 0.0
            if i + 1 < P:
                c += wo[i]  # i + 1 > j always
            if i - 1 > j:
                c += wo[i - 1]
            out[2 * i, off + j] = nx * c
            out[2 * i + 1, off + j] = ny * c
    if off == 2:
        for i in range(P):
            c = wd[i] + (wo[i - 1] if i > 0 else 0.0) + (wo[i] if i + 1 < P else 0.0)
            out[2 * i, 0] = c
            out[2 * i + 1, 1] = c


@njit(cache=True)
def _jt(th, delta, off, Y, out):
    """Jᵀ Y into ``out`` (nq, m) for Y (2P, m) from J's structure, O(P m).

    Row off + j is Δ n_jᵀ Σ_{i>j} Y_i (Y_i the rows 2i, 2i + 1): a running sum from the
    distal end; rows 0, 1 (free) are Σ_i Y_i.
    """
    P = Y.shape[0] // 2
    nx = -delta * np.sin(th)
    ny = delta * np.cos(th)
    for k in range(Y.shape[1]):
        sx = 0.0
        sy = 0.0
        for i in range(P - 1, 0, -1):
            sx += Y[2 * i, k]
            sy += Y[2 * i + 1, k]
            out[off + i - 1, k] = nx[i - 1] * sx + ny[i - 1] * sy
        if off == 2:
            out[0, k] = sx + Y[0, k]
            out[1, k] = sy + Y[1, k]


def _jv(model: AngleModel, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Node velocities V = J q̇, shape (2P,), µm/s, by a cumulative sum (O(P))."""
    n = model.nseg
    off = model.nq - n
    th = q[off:]
    V = np.zeros((n + 1, 2))
    V[1:, 0] = np.cumsum(-model.delta * np.sin(th) * qd[off:])
    V[1:, 1] = np.cumsum(model.delta * np.cos(th) * qd[off:])
    if off == 2:
        V += qd[:2]
    return V.reshape(-1)


@njit(cache=True)
def _hat_bands(x):
    """Diagonal (P,) and off-diagonal (P−1,) of the hat mass matrix W, µm, of the nodes
    x (P, 2) (:func:`flagella.theory.stokeslets.hat_mass_matrix` without the dense P × P)."""
    P = x.shape[0]
    d = np.zeros(P)
    o = np.empty(P - 1)
    for i in range(P - 1):
        dx = x[i + 1, 0] - x[i, 0]
        dy = x[i + 1, 1] - x[i, 1]
        ell = math.sqrt(dx * dx + dy * dy)
        d[i] += ell / 3
        d[i + 1] += ell / 3
        o[i] = ell / 6
    return d, o


class _Drag:
    """The nonlocal drag at one state: M = JᵀZJ (nq, nq), and what the power needs.

    One LU of the in-plane mobility A (2P, 2P), factorised in place as Aᵀ (its C-ordered
    memory read as Fortran, no copy), C = A⁻ᵀ(W ⊗ I₂)J (one solve, nq right-hand sides),
    then M = sym(Jᵀ C) = sym(Jᵀ(W ⊗ I₂)A⁻¹J); the products with J use its structure
    (:func:`_wj`, :func:`_jt`). :func:`_dissipation_reference` is the dense transcription
    the tests hold it to.
    """

    def __init__(self, model: AngleModel, q: np.ndarray, *, mode: str, hydro: HydroParams):
        x = _nodes(model, q)
        P = len(x)
        x3 = np.column_stack([x, np.full(P, hydro.height_um)])
        Ap = line_mobility_matrix(x3, epsilon_um=hydro.epsilon, mu=hydro.mu,
                                  wall=mode == "wall", c_res=hydro.c_res, in_plane=True)
        self.lu, self.piv, info = dgetrf(Ap.T, overwrite_a=True)  # LU of Aᵀ
        if info != 0:
            raise np.linalg.LinAlgError(f"singular mobility (dgetrf info {info})")
        self.model, self.q, self.x = model, q, x
        self.wd, self.wo = _hat_bands(x)
        off = model.nq - model.nseg
        th = q[off:]
        WJ = np.empty((2 * P, model.nq), order="F")
        _wj(th, model.delta, off, self.wd, self.wo, WJ)
        self.C, info = dgetrs(self.lu, self.piv, WJ, overwrite_b=True)  # Aᵀ C = (W ⊗ I₂)J
        G = np.empty((model.nq, model.nq))
        _jt(th, model.delta, off, self.C, G)
        self.M = 0.5 * (G + G.T)
        if model.free:
            self.M[0, 0] += model.a[A.A_HEAD]
            self.M[1, 1] += model.a[A.A_HEAD]

    def velocities(self, qd: np.ndarray) -> np.ndarray:
        """Node velocities V = J q̇, shape (2P,), µm/s."""
        return _jv(self.model, self.q, qd)

    def _w2(self, y: np.ndarray) -> np.ndarray:
        """(W ⊗ I₂) y for y (2P, …): W is tridiagonal (O(P) instead of a dense product)."""
        P = len(self.wd)
        z = y.reshape(P, 2, -1)
        out = self.wd[:, None, None] * z
        off = self.wo[:, None, None]
        out[:-1] += off * z[1:]
        out[1:] += off * z[:-1]
        return out.reshape(y.shape)

    def nodal_forces(self, qd: np.ndarray, V: np.ndarray | None = None) -> np.ndarray:
        """Forces (P, 2), nN, the nodes exert on the fluid at rates q̇: Z V, V = J q̇
        (pass V (2P,) if known), Z = sym((W ⊗ I₂) A⁻¹)."""
        if V is None:
            V = self.velocities(qd)
        AiV, _ = dgetrs(self.lu, self.piv, V, trans=1)  # A⁻¹V
        f = 0.5 * (self._w2(AiV) + self.C @ qd)  # C q̇ = A⁻ᵀ(W ⊗ I₂)V
        return f.reshape(-1, 2)


def _dissipation_reference(model: AngleModel, q: np.ndarray, *, mode: str,
                           hydro: HydroParams) -> np.ndarray:
    """The dense, readable M(q) = sym(Jᵀ (W ⊗ I₂) A⁻¹ J) (+ head drag), shape (nq, nq).

    General 3-D quadrature (``_hydro_kernels.line_mobility``, not the in-plane kernel), the
    dense Kronecker mass matrix and a dense solve: the slow reference of :class:`_Drag`.
    """
    from flagella.theory import _hydro_kernels as HK

    x = _nodes(model, q)
    P = len(x)
    x3 = np.column_stack([x, np.full(P, hydro.height_um)])
    Amob = np.empty((2 * P, 2 * P))
    gx, gw = HK.gauss_tables()
    HK.line_mobility(x3, hydro.epsilon, mode == "wall", gx, gw, 1, HK.N_GAUSS_MAX,
                     hydro.c_res, 2, Amob)
    Amob /= 8 * np.pi * hydro.mu
    J = _jacobian(model, q)
    W2 = np.kron(hat_mass_matrix(x), np.eye(2))
    G = J.T @ W2 @ np.linalg.solve(Amob, J)
    M = 0.5 * (G + G.T)
    if model.free:
        M[0, 0] += model.a[A.A_HEAD]
        M[1, 1] += model.a[A.A_HEAD]
    return M


def dissipation_nonlocal(model: AngleModel, q: np.ndarray, *, mode: str,
                         hydro: HydroParams) -> np.ndarray:
    """Dissipation matrix M(q) = JᵀZJ (nq, nq) of the nonlocal drag (+ head drag if free).

    Z = sym((W ⊗ I₂) A⁻¹), A the in-plane collocation mobility (2P × 2P), W the hat mass
    matrix (:func:`flagella.theory.stokeslets.filament_dissipation`); power q̇ᵀMq̇.
    """
    return _Drag(model, q, mode=mode, hydro=hydro).M


@njit(cache=True)
def _add_dissipation(x, V, F, w, acc):
    """Add w × the nodal dissipation V·F (row 0), its normal (row 2) and tangential (row 3)
    parts to ``acc`` (4, P); t̂ the nodal tangent (mean of the adjacent segments).
    x, V, F (P, 2): nodes µm, velocities µm/s, forces on the fluid nN."""
    P = x.shape[0]
    for i in range(P):
        tx = 0.0
        ty = 0.0
        if i < P - 1:
            tx += x[i + 1, 0] - x[i, 0]
            ty += x[i + 1, 1] - x[i, 1]
        if i > 0:
            tx += x[i, 0] - x[i - 1, 0]
            ty += x[i, 1] - x[i - 1, 1]
        norm = math.sqrt(tx * tx + ty * ty)
        tx /= norm
        ty /= norm
        p = V[i, 0] * F[i, 0] + V[i, 1] * F[i, 1]
        pt = (V[i, 0] * tx + V[i, 1] * ty) * (F[i, 0] * tx + F[i, 1] * ty)
        acc[0, i] += w * p
        acc[2, i] += w * (p - pt)
        acc[3, i] += w * pt


def _power(model: AngleModel, drag: _Drag, qd, m, w, acc, acc_head) -> None:
    """Add w × the power densities at rates q̇ to the accumulators (rows as the RFT model:
    dissipated, generated, normal, tangential; node-lumped)."""
    n = model.nseg
    off = model.nq - n
    V = drag.velocities(qd)
    _add_dissipation(drag.x, V.reshape(n + 1, 2), drag.nodal_forces(qd, V), w, acc)
    th = qd[off:]
    acc[1, 1:n] += w * m[1:n] * (th[1:] - th[:-1])
    if model.free:
        acc_head[0] += w * model.a[A.A_HEAD] * (qd[0] ** 2 + qd[1] ** 2)


#: BDF_k coefficients: alpha, extrapolation of q*, the combination q̄ (newest first)
_BDF = {1: (1.0, (1.0,), (1.0,)),
        2: (1.5, (2.0, -1.0), (2.0, -0.5)),
        3: (11 / 6, (3.0, -3.0, 1.0), (3.0, -1.5, 1 / 3)),
        4: (25 / 12, (4.0, -6.0, 4.0, -1.0), (4.0, -3.0, 4 / 3, -0.25))}


def _stiffness(model: AngleModel) -> np.ndarray:
    """K (nq, nq) of U = κ/(2Δ) Σ (θ_{i+1} − θ_i)², nN·µm."""
    n = model.nseg
    off = model.nq - n
    kb = model.params.kappa / model.delta
    K = np.zeros((model.nq, model.nq))
    i = np.arange(n - 1) + off
    K[i, i] += kb
    K[i + 1, i + 1] += kb
    K[i, i + 1] -= kb
    K[i + 1, i] -= kb
    return K


def _spd_solve(S: np.ndarray, b: np.ndarray) -> np.ndarray:
    """S⁻¹b for a symmetric positive definite S (overwritten) by Cholesky (LAPACK potrf)."""
    c, info = dpotrf(S.T, lower=False, clean=False, overwrite_a=True)  # Sᵀ = S, no copy
    if info != 0:
        raise np.linalg.LinAlgError(f"not positive definite (dpotrf info {info})")
    x, info = dpotrs(c, b)
    return x


def _hermite(t0, h, q0, qd0, q1, qd1, t):
    """The state at ``t`` s inside the step (t0, t0 + h], cubic Hermite (the basis the
    compiled integrators use, :func:`~flagella.simulation._kernels.hermite_basis`)."""
    from flagella.simulation._kernels import hermite_basis

    h00, h10, h01, h11 = hermite_basis((t - t0) / h, h)
    return h00 * q0 + h10 * qd0 + h01 * q1 + h11 * qd1


def integrate_nonlocal(model: AngleModel, options: SimOptions, *, frames, samples, window,
                       t_end, q0, progress: bool) -> dict:
    """Integrate one resolution with nonlocal drag (the contract of the RFT integrator in
    :mod:`flagella.simulation.converged_run`: the same dict of outputs and status)."""
    from flagella.simulation.chunks import output_plan, step_plan

    prm = model.params
    hydro = hydro_for(prm, options)
    mode = options.hydrodynamics
    f0 = prm.beat_hz
    spb = options.steps_for("converged")
    h, n_total = step_plan(prm, options, t_end)
    t_all, kind, idx = output_plan(frames, samples)
    nn = model.nseg + 1
    beads = np.full((len(frames), nn, 2), np.nan)
    samp = np.full((len(samples), nn, 2), np.nan)
    beads[0] = _nodes(model, q0)
    if samples[0] == 0.0:
        samp[0] = beads[0]
    nw0 = options.transient_beats * spb
    nw1 = nw0 + int(round((window[1] - window[0]) * f0)) * spb
    K = _stiffness(model)
    m = np.zeros(nn)
    acc = np.zeros((4, nn))
    acc_head = np.zeros(1)
    hist = [q0.copy()]  # newest first
    q = q0.copy()
    qd = np.zeros_like(q)
    e0 = e1 = None
    status, t_fail, jo = A.STATUS_OK, 0.0, 0
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=round(t_end * f0, 3), unit="beat", file=sys.stderr,
                   desc=f"simulate (converged, {mode})", leave=False)
    for step in range(n_total):
        t = step * h
        tn = t + h
        if step == nw0:
            e0 = elastic_energy_angles(model, q)
        k = min(len(hist), 4)
        alpha, cx, cb = _BDF[k]
        qs = sum(c * hq for c, hq in zip(cx, hist, strict=False))
        qb = sum(c * hq for c, hq in zip(cb, hist, strict=False))
        A.moments(tn, model.a, model.s1, model.c1, model.s2, model.c2, m)
        try:
            drag = _Drag(model, qs, mode=mode, hydro=hydro)
            rhs = drag.M @ qb
            rhs[model.nq - model.nseg:] += h * (m[:-1] - m[1:])
            qn = _spd_solve(alpha * drag.M + h * K, rhs)
        except (np.linalg.LinAlgError, ValueError):
            qn = np.full_like(q, np.nan)
        if not np.isfinite(qn).all():
            status, t_fail = A.STATUS_NAN, t
            break
        qdn = (alpha * qn - qb) / h
        if nw0 <= step < nw1:
            if step == nw0:
                m0 = np.zeros(nn)
                A.moments(t, model.a, model.s1, model.c1, model.s2, model.c2, m0)
                _power(model, drag, qd, m0, 0.5 * h, acc, acc_head)
            _power(model, drag, qdn, m, 0.5 * h if step == nw1 - 1 else h, acc, acc_head)
        while jo < len(t_all) and t_all[jo] <= tn + 1e-9 * h:
            x = _nodes(model, _hermite(t, h, q, qd, qn, qdn, t_all[jo]))
            (samp if kind[jo] else beads)[idx[jo]] = x
            jo += 1
        hist = [qn, *hist[:3]]
        q, qd = qn, qdn
        if step + 1 == nw1:
            e1 = elastic_energy_angles(model, q)
        if bar is not None and (step + 1) % spb == 0:
            bar.update(1)
    if bar is not None:
        bar.close()
    return dict(beads=beads, samp=samp, acc=acc, acc_head=float(acc_head[0]), e0=e0, e1=e1,
                status=status, t_fail=t_fail, steps=n_total if status == A.STATUS_OK else 0,
                q=q)
