"""Numba kernels of the converged model: an inextensible chain in tangent-angle coordinates.

State ``q`` (µm, rad): tethered ``q = θ_0 … θ_{N−1}`` (segment angles; node 0 pinned at the
anchor, free to turn), free ``q = (X0, Y0, θ_0 … θ_{N−1})``. Node positions
``r_0 = X0``, ``r_{i+1} = r_i + Δ t_i`` with ``t_i = (cos θ_i, sin θ_i)``.

Equation of motion (Lagrange with Rayleigh dissipation): ``M(q) q̇ = −K q + g(t)``, with

* ``M`` the exact resistive-force dissipation matrix of rigid straight segments (velocity
  linear along each segment, ∫ vᵀΞv ds integrated exactly, Ξ = ξ∥ttᵀ + ξ⊥nnᵀ per length),
  plus the isotropic head drag on (X0, Y0) for a free swimmer;
* ``K`` the constant bending stiffness of ``U = κ/(2Δ) Σ (θ_{i+1} − θ_i)²``;
* ``g_i = m_{i−1} − m_i`` the generalised active force of ``−Σ_j m_j (θ_{j+1} − θ_j)``, where
  ``m_j`` (nN·µm) is the active moment eq. 5 averaged over the joint's interval
  [s_j − Δ/2, s_j + Δ/2] restricted to s > inactive_um.

The energy is quadratic in θ, so the only nonlinearity is M(q). The step is a linearly
implicit BDF (SBDF) with M at the extrapolated state: SBDF2 ``(3/2 M* + hK) q_{n+1} =
M*(2q_n − q_{n−1}/2) + h g(t_{n+1})`` with ``q* = 2q_n − q_{n−1}``, or SBDF3 (order 3,
``q* = 3q_n − 3q_{n−1} + q_{n−2}``); the first steps use the lower orders. One dense Cholesky
per step; the stiff bending modes (real eigenvalues) are damped stably.

Accumulators ``acc`` (4, N+1) as in :mod:`flagella.simulation._kernels` (node-lumped: half of
each segment's dissipation to each of its nodes); ``acc_head[0]`` the head's dissipation.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

STATUS_OK = 0
STATUS_NAN = 2

# packed scalars
A_DELTA, A_KAPPA, A_XIPAR, A_XIPERP, A_HEAD, A_FREE, A_AX, A_AY = range(8)
A_T1, A_T2, A_OMEGA, A_PSI, A_PSIRATE, A_RAMP = range(8, 14)
N_A = 14


@njit(cache=True)
def moments(t, a, s1, c1, s2, c2, m):
    """Joint moments ``m`` (N+1,), nN·µm, at time ``t`` (m[0] = m[N] = 0)."""
    w = a[A_OMEGA]
    psi = a[A_PSI] + a[A_PSIRATE] * t
    a1 = w * t
    a2 = 2.0 * w * t - psi
    fac = 1.0
    ramp = a[A_RAMP]
    if t < ramp:
        fac = 0.5 * (1.0 - math.cos(math.pi * t / ramp))
    ca1 = math.cos(a1) * a[A_T1] * fac
    sa1 = math.sin(a1) * a[A_T1] * fac
    ca2 = math.cos(a2) * a[A_T2] * fac
    sa2 = math.sin(a2) * a[A_T2] * fac
    for j in range(m.shape[0]):
        m[j] = s1[j] * ca1 - c1[j] * sa1 + s2[j] * ca2 - c2[j] * sa2


@njit(cache=True)
def dissipation_matrix(q, a, nseg, off, M, nx, ny, u):
    """Fill the dense dissipation matrix ``M`` (nq, nq) at state ``q``.

    ``off`` is 2 for a free swimmer (X0, Y0 first) and 0 when tethered; ``nx, ny`` receive the
    segment normals and ``u`` (nseg, 2) the vectors (S_k + Ξ_k/2) n_k.
    """
    d = a[A_DELTA]
    xp = a[A_XIPAR]
    xn = a[A_XIPERP]
    dz = xp - xn
    d3 = d * d * d
    # suffix sums S_k = Σ_{i>k} Ξ_i
    sxx = 0.0
    sxy = 0.0
    syy = 0.0
    for k in range(nseg - 1, -1, -1):
        th = q[off + k]
        c = math.cos(th)
        s = math.sin(th)
        nx[k] = -s
        ny[k] = c
        # u_k = S_k n_k + ξ⊥/2 n_k
        ux = sxx * nx[k] + sxy * ny[k] + 0.5 * xn * nx[k]
        uy = sxy * nx[k] + syy * ny[k] + 0.5 * xn * ny[k]
        u[k, 0] = ux
        u[k, 1] = uy
        M[off + k, off + k] = d3 * (nx[k] * (sxx * nx[k] + sxy * ny[k])
                                    + ny[k] * (sxy * nx[k] + syy * ny[k]) + xn / 3.0)
        # add Ξ_k
        sxx += xn + dz * c * c
        sxy += dz * c * s
        syy += xn + dz * s * s
    for k in range(nseg):
        ux = u[k, 0]
        uy = u[k, 1]
        for j in range(k):
            v = d3 * (nx[j] * ux + ny[j] * uy)
            M[off + j, off + k] = v
            M[off + k, off + j] = v
    if off == 2:
        h = a[A_HEAD]
        M[0, 0] = d * sxx + h
        M[0, 1] = d * sxy
        M[1, 0] = d * sxy
        M[1, 1] = d * syy + h
        d2 = d * d
        for k in range(nseg):
            M[0, off + k] = d2 * u[k, 0]
            M[off + k, 0] = d2 * u[k, 0]
            M[1, off + k] = d2 * u[k, 1]
            M[off + k, 1] = d2 * u[k, 1]


@njit(cache=True)
def cholesky_solve(W, b):
    """Solve W x = b in place (b ← x) for symmetric positive-definite W (overwritten)."""
    n = W.shape[0]
    for j in range(n):
        s = W[j, j]
        for k in range(j):
            s -= W[j, k] * W[j, k]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        W[j, j] = d
        inv = 1.0 / d
        for i in range(j + 1, n):
            s = W[i, j]
            for k in range(j):
                s -= W[i, k] * W[j, k]
            W[i, j] = s * inv
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= W[i, k] * b[k]
        b[i] = s / W[i, i]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, n):
            s -= W[k, i] * b[k]
        b[i] = s / W[i, i]
    return True


@njit(cache=True)
def nodes(q, a, nseg, off, out):
    """Node positions (nseg+1, 2), µm, of state ``q``."""
    d = a[A_DELTA]
    if off == 2:
        x = q[0]
        y = q[1]
    else:
        x = a[A_AX]
        y = a[A_AY]
    out[0, 0] = x
    out[0, 1] = y
    for i in range(nseg):
        x += d * math.cos(q[off + i])
        y += d * math.sin(q[off + i])
        out[i + 1, 0] = x
        out[i + 1, 1] = y


@njit(cache=True)
def accumulate_power(q, qd, m, a, nseg, off, w, acc, acc_head):
    """Add ``w`` × the power densities at (q, q̇) to the accumulators (see module doc)."""
    d = a[A_DELTA]
    xp = a[A_XIPAR]
    xn = a[A_XIPERP]
    if off == 2:
        vx = qd[0]
        vy = qd[1]
        acc_head[0] += w * a[A_HEAD] * (vx * vx + vy * vy)
    else:
        vx = 0.0
        vy = 0.0
    for i in range(nseg):
        th = q[off + i]
        c = math.cos(th)
        s = math.sin(th)
        om = qd[off + i]
        vt = c * vx + s * vy
        vnn = -s * vx + c * vy
        pt = xp * d * vt * vt
        pn = xn * (d * vnn * vnn + d * d * vnn * om + d * d * d * om * om / 3.0)
        half = 0.5 * w
        acc[0, i] += half * (pt + pn)
        acc[0, i + 1] += half * (pt + pn)
        acc[2, i] += half * pn
        acc[2, i + 1] += half * pn
        acc[3, i] += half * pt
        acc[3, i + 1] += half * pt
        vx += d * om * (-s)
        vy += d * om * c
    for j in range(1, nseg):
        acc[1, j] += w * m[j] * (qd[off + j] - qd[off + j - 1])


@njit(cache=True)
def angle_run(q, qm1, qm2, qd, nprev, order, i0, nsteps, h, a, nseg, s1, c1, s2, c2,
              t_out, x_out, acc, acc_head, accumulate):
    """Advance ``q`` (history ``qm1``, ``qm2``, velocity ``qd``) by ``nsteps`` SBDF steps.

    ``order`` 2 or 3 (SBDF2 / SBDF3; the first steps of a run use the lower orders while the
    history fills, ``nprev`` = states in it). Output states at ``t_out`` (sorted, inside the
    steps) go to ``x_out`` (K, nseg+1, 2) as node positions of the cubic Hermite interpolant
    of q. Returns (status, t, nprev).
    """
    nq = q.shape[0]
    off = nq - nseg
    kb = a[A_KAPPA] / a[A_DELTA]
    M = np.zeros((nq, nq))
    W = np.zeros((nq, nq))
    rhs = np.zeros(nq)
    qs = np.zeros(nq)
    qb = np.zeros(nq)
    q0 = np.zeros(nq)
    qd0 = np.zeros(nq)
    nx = np.zeros(nseg)
    ny = np.zeros(nseg)
    u = np.zeros((nseg, 2))
    m = np.zeros(nseg + 1)
    qi = np.zeros(nq)
    t = i0 * h
    if accumulate:
        moments(t, a, s1, c1, s2, c2, m)
        accumulate_power(q, qd, m, a, nseg, off, 0.5 * h, acc, acc_head)
    jo = 0
    for step in range(nsteps):
        t = (i0 + step) * h
        tn = t + h
        k = min(nprev + 1, order)
        # BDF_k: alpha q_{n+1} − qb = h q̇_{n+1}; qs the extrapolated state for M
        if k == 1:
            alpha = 1.0
            for i in range(nq):
                qs[i] = q[i]
                qb[i] = q[i]
        elif k == 2:
            alpha = 1.5
            for i in range(nq):
                qs[i] = 2.0 * q[i] - qm1[i]
                qb[i] = 2.0 * q[i] - 0.5 * qm1[i]
        else:
            alpha = 11.0 / 6.0
            for i in range(nq):
                qs[i] = 3.0 * q[i] - 3.0 * qm1[i] + qm2[i]
                qb[i] = 3.0 * q[i] - 1.5 * qm1[i] + qm2[i] / 3.0
        dissipation_matrix(qs, a, nseg, off, M, nx, ny, u)
        moments(tn, a, s1, c1, s2, c2, m)
        for i in range(nq):
            sacc = 0.0
            for j in range(nq):
                sacc += M[i, j] * qb[j]
                W[i, j] = alpha * M[i, j]
            rhs[i] = sacc
        for i in range(nseg):
            rhs[off + i] += h * (m[i] - m[i + 1])
            if i > 0:
                W[off + i, off + i] += h * kb
                W[off + i, off + i - 1] -= h * kb
            if i < nseg - 1:
                W[off + i, off + i] += h * kb
                W[off + i, off + i + 1] -= h * kb
        if not cholesky_solve(W, rhs):
            return STATUS_NAN, t, nprev
        for i in range(nq):
            if not math.isfinite(rhs[i]):
                return STATUS_NAN, t, nprev
        for i in range(nq):
            q0[i] = q[i]
            qd0[i] = qd[i]
            qd[i] = (alpha * rhs[i] - qb[i]) / h
            qm2[i] = qm1[i]
            qm1[i] = q[i]
            q[i] = rhs[i]
        nprev = min(nprev + 1, 2)
        if accumulate:
            wgt = 0.5 * h if step == nsteps - 1 else h
            accumulate_power(q, qd, m, a, nseg, off, wgt, acc, acc_head)
        while jo < t_out.shape[0] and t_out[jo] <= tn + 1e-9 * h:
            th = (t_out[jo] - t) / h
            th2 = th * th
            th3 = th2 * th
            h00 = 2 * th3 - 3 * th2 + 1
            h10 = (th3 - 2 * th2 + th) * h
            h01 = -2 * th3 + 3 * th2
            h11 = (th3 - th2) * h
            for i in range(nq):
                qi[i] = h00 * q0[i] + h10 * qd0[i] + h01 * q[i] + h11 * qd[i]
            nodes(qi, a, nseg, off, x_out[jo])
            jo += 1
    return STATUS_OK, (i0 + nsteps) * h, nprev
