"""Compiled kernels of the nonlocal hydrodynamics (regularised Stokeslets, free and near a wall).

One implementation of each point kernel, used by every caller (filament lines, sphere
surfaces, tests), so that a formula is written once:

* :func:`stokeslet_3x3`: Cortez' regularised Stokeslet (Cortez, Fauci & Medovikov 2005, eq.
  10a) for the blob φ_ε(r) = 15ε⁴ / (8π (r² + ε²)^{7/2}),
  G_ij = [δ_ij (r² + 2ε²) + r_i r_j] / (8πμ (r² + ε²)^{3/2}).
* :func:`blakelet_3x3`: that Stokeslet plus the regularised image system of a no-slip plane
  z = 0 (Ainley, Durkin, Embid, Boindala & Cortez 2008, J. Comput. Phys. 227, 4600), with the
  sign correction of Smith (2009, Proc. R. Soc. A 465, 3605); the terms in the order of
  their paper: image Stokeslet, blob term, potential dipole, Stokes doublet, rotlet
  difference. Source at height h = y_3 > 0.
* :func:`blake_singular_3x3`: Blake's (1971) singular image system, written independently in
  his compact form u_i = (S_ij(r) − S_ij(R) + 2h M_jk ∂_{R_k}[h R_i/R³ − (δ_i3/R + R_i R_3/R³)])
  f_j / (8πμ) with M = diag(1, 1, −1); the ε → 0 limit the regularised one must reach.
* :func:`stokeslet_plane_2x2`, :func:`blakelet_plane_2x2` (:func:`image_plane_2x2` its
  image terms): the in-plane (x, y) block of the two for a source and a target at the same
  height (a planar beat parallel to the wall), the same expressions in the same order with
  z-separation 0 (the fast path :func:`line_mobility_plane`; a test holds them to the 3 × 3
  kernels).

Units: µm, s, nN; μ in nN·s/µm²; the tensor maps a force (nN) to a velocity (µm/s).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["stokeslet_3x3", "blakelet_3x3", "blake_singular_3x3", "pair_matrix",
           "line_mobility", "stokeslet_plane_2x2", "image_plane_2x2",
           "blakelet_plane_2x2",
           "line_mobility_plane", "gauss_tables", "N_GAUSS_MAX"]

#: most Gauss–Legendre points the adaptive line quadrature uses on one segment
N_GAUSS_MAX = 32


def gauss_tables(nmax: int = N_GAUSS_MAX) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights on [0, 1] for 1 … nmax points, shape (nmax+1, nmax)."""
    x = np.zeros((nmax + 1, nmax))
    w = np.zeros((nmax + 1, nmax))
    for n in range(1, nmax + 1):
        xn, wn = np.polynomial.legendre.leggauss(n)
        x[n, :n] = 0.5 * (xn + 1.0)
        w[n, :n] = 0.5 * wn
    return x, w


@njit(cache=True)
def stokeslet_3x3(dx, dy, dz, eps, out):
    """Regularised Stokeslet times 8πμ at separation (dx, dy, dz) µm into ``out`` (3, 3)."""
    r2 = dx * dx + dy * dy + dz * dz
    e2 = eps * eps
    ir3 = 1.0 / (math.sqrt(r2 + e2) * (r2 + e2))
    iso = (r2 + 2.0 * e2) * ir3
    d = (dx, dy, dz)
    for i in range(3):
        for j in range(3):
            out[i, j] = d[i] * d[j] * ir3
        out[i, i] += iso


@njit(cache=True)
def blakelet_3x3(x1, x2, x3, y1, y2, y3, eps, out):
    """Regularised Blakelet times 8πμ: velocity at x of a unit force at y (y3 = h > 0)."""
    h = y3
    stokeslet_3x3(x1 - y1, x2 - y2, x3 - y3, eps, out)
    r1 = x1 - y1
    r2 = x2 - y2
    r3 = x3 + h  # x − Y, Y the image point (y1, y2, −h)
    rr = (r1, r2, r3)
    e2 = eps * eps
    R2 = r1 * r1 + r2 * r2 + r3 * r3
    iR = 1.0 / math.sqrt(R2 + e2)
    iR3 = iR * iR * iR
    iR5 = iR3 * iR * iR
    for a in range(3):
        da = 1.0 if a < 2 else -1.0  # Δ = diag(1, 1, −1)
        for b in range(3):
            db = 1.0 if b < 2 else -1.0
            dab = 1.0 if a == b else 0.0
            g = -(dab * (R2 + 2.0 * e2) + rr[a] * rr[b]) * iR3  # image Stokeslet
            g += -2.0 * h * h * dab * da * 3.0 * e2 * iR5  # blob term
            g += 2.0 * h * h * (dab * da * iR3 - 3.0 * rr[a] * rr[b] * db * iR5)  # dipole
            sd = -dab * da * r3 * iR3 + 3.0 * r3 * rr[a] * rr[b] * db * iR5  # Stokes doublet
            if a == 2:
                sd += rr[b] * db * (R2 + 4.0 * e2) * iR5
            if b == 2:
                sd += rr[a] * iR3
            g += 2.0 * h * sd
            rd = -dab * r3
            if a == 2:
                rd += rr[b]
            g += -6.0 * h * e2 * iR5 * rd  # rotlet difference
            out[a, b] += g


@njit(cache=True)
def blake_singular_3x3(x1, x2, x3, y1, y2, y3, out):
    """Blake's singular image system times 8πμ (independent form, see module docstring)."""
    h = y3
    d = (x1 - y1, x2 - y2, x3 - y3)
    rr = (x1 - y1, x2 - y2, x3 + y3)
    r = math.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2)
    R = math.sqrt(rr[0] ** 2 + rr[1] ** 2 + rr[2] ** 2)
    for i in range(3):
        for j in range(3):
            dij = 1.0 if i == j else 0.0
            v = dij / r + d[i] * d[j] / r**3 - dij / R - rr[i] * rr[j] / R**3
            mj = 1.0 if j < 2 else -1.0
            k = j  # M_jk is diagonal
            dik = 1.0 if i == k else 0.0
            di3 = 1.0 if i == 2 else 0.0
            d3k = 1.0 if k == 2 else 0.0
            der = (h * (dik / R**3 - 3.0 * rr[i] * rr[k] / R**5)
                   + di3 * rr[k] / R**3
                   - (dik * rr[2] + rr[i] * d3k) / R**3
                   + 3.0 * rr[i] * rr[2] * rr[k] / R**5)
            v += 2.0 * h * mj * der
            out[i, j] = v


@njit(cache=True)
def pair_matrix(xt, ys, wq, owner, nown, eps, wall, A):
    """Accumulate into ``A`` (3·nt, 3·nown) the velocity at targets of point forces.

    ``A[3i+a, 3o+b] += 8πμ·G_ab(x_i, y_q) w_q`` for every source q owned by ``o = owner[q]``
    (a force density held constant over the sources of one owner: the nearest-neighbour
    discretisation of the NEAREST method). xt (nt, 3), ys (nq, 3) µm, wq (nq,) µm² or µm.
    """
    g = np.zeros((3, 3))
    for i in range(xt.shape[0]):
        for q in range(ys.shape[0]):
            if wall:
                blakelet_3x3(xt[i, 0], xt[i, 1], xt[i, 2], ys[q, 0], ys[q, 1], ys[q, 2],
                             eps, g)
            else:
                stokeslet_3x3(xt[i, 0] - ys[q, 0], xt[i, 1] - ys[q, 1], xt[i, 2] - ys[q, 2],
                              eps, g)
            o = owner[q]
            for a in range(3):
                for b in range(3):
                    A[3 * i + a, 3 * o + b] += g[a, b] * wq[q]


@njit(cache=True)
def line_mobility(x, eps, wall, gx, gw, n_min, n_max, c_res, nc, A):
    """Collocation mobility of a piecewise-linear force density on a polygonal line.

    ``x`` (P, 3) nodes, µm; the force density (nN/µm) is linear along each straight
    segment between nodes (hat functions). ``A`` (nc·P, nc·P) receives 8πμ × the velocity
    at node i of a unit nodal force density at node j, ∫ G(x_i, r(s)) φ_j(s) ds, for the
    first ``nc`` components (3: all; 2: the in-plane block only). Each segment is
    integrated by Gauss–Legendre with n = clip(ceil(c_res·ℓ/√(d² + ε²)), n_min, n_max)
    points, d the distance from x_i to the segment (the integrand varies on the scale
    √(d² + ε²)); n_min = 1 is the midpoint rule far away.
    """
    P = x.shape[0]
    g = np.zeros((3, 3))
    for i in range(nc * P):
        for j in range(nc * P):
            A[i, j] = 0.0
    for k in range(P - 1):
        ax = x[k, 0]
        ay = x[k, 1]
        az = x[k, 2]
        ex = x[k + 1, 0] - ax
        ey = x[k + 1, 1] - ay
        ez = x[k + 1, 2] - az
        ell = math.sqrt(ex * ex + ey * ey + ez * ez)
        if ell == 0.0:
            continue
        for i in range(P):
            px = x[i, 0] - ax
            py = x[i, 1] - ay
            pz = x[i, 2] - az
            tt = (px * ex + py * ey + pz * ez) / (ell * ell)
            tt = min(1.0, max(0.0, tt))
            qx = px - tt * ex
            qy = py - tt * ey
            qz = pz - tt * ez
            dist = math.sqrt(qx * qx + qy * qy + qz * qz + eps * eps)
            n = int(math.ceil(c_res * ell / dist))
            n = min(n_max, max(n_min, n))
            for gq in range(n):
                s = gx[n, gq]
                w = gw[n, gq] * ell
                yx = ax + s * ex
                yy = ay + s * ey
                yz = az + s * ez
                if wall:
                    blakelet_3x3(x[i, 0], x[i, 1], x[i, 2], yx, yy, yz, eps, g)
                else:
                    stokeslet_3x3(x[i, 0] - yx, x[i, 1] - yy, x[i, 2] - yz, eps, g)
                w0 = w * (1.0 - s)
                w1 = w * s
                for a in range(nc):
                    for b in range(nc):
                        A[nc * i + a, nc * k + b] += g[a, b] * w0
                        A[nc * i + a, nc * (k + 1) + b] += g[a, b] * w1


@njit(cache=True, error_model="numpy")
def stokeslet_plane_2x2(dx, dy, eps):
    """In-plane block of :func:`stokeslet_3x3` at z-separation 0: (G_xx, G_xy, G_yy) × 8πμ."""
    r2 = dx * dx + dy * dy + 0.0
    e2 = eps * eps
    ir3 = 1.0 / (math.sqrt(r2 + e2) * (r2 + e2))
    iso = (r2 + 2.0 * e2) * ir3
    return dx * dx * ir3 + iso, dx * dy * ir3, dy * dy * ir3 + iso


@njit(cache=True, error_model="numpy")
def _image_entry(dab, ra, rb, R2, r3, h, e2, iR3, iR5):
    """One in-plane entry (a, b in x, y) of the image terms of :func:`blakelet_3x3`."""
    g = -(dab * (R2 + 2.0 * e2) + ra * rb) * iR3  # image Stokeslet
    g += -2.0 * h * h * dab * 3.0 * e2 * iR5  # blob term
    g += 2.0 * h * h * (dab * iR3 - 3.0 * ra * rb * iR5)  # dipole
    sd = -dab * r3 * iR3 + 3.0 * r3 * ra * rb * iR5  # Stokes doublet
    g += 2.0 * h * sd
    g += -6.0 * h * e2 * iR5 * (-dab * r3)  # rotlet difference
    return g


@njit(cache=True, error_model="numpy")
def image_plane_2x2(dx, dy, h, eps):
    """In-plane block of the image terms of :func:`blakelet_3x3` (all but the Stokeslet) for
    source and target at height h (µm), separation (dx, dy) µm: (xx, xy, yy) × 8πμ."""
    r3 = h + h  # the target's height above the image point
    e2 = eps * eps
    R2 = dx * dx + dy * dy + r3 * r3
    iR = 1.0 / math.sqrt(R2 + e2)
    iR3 = iR * iR * iR
    iR5 = iR3 * iR * iR
    return (_image_entry(1.0, dx, dx, R2, r3, h, e2, iR3, iR5),
            _image_entry(0.0, dx, dy, R2, r3, h, e2, iR3, iR5),
            _image_entry(1.0, dy, dy, R2, r3, h, e2, iR3, iR5))


@njit(cache=True, error_model="numpy")
def blakelet_plane_2x2(dx, dy, h, eps):
    """In-plane block of :func:`blakelet_3x3` for source and target at height h (µm) above
    the wall z = 0, separation (dx, dy) µm: (G_xx, G_xy, G_yy) × 8πμ."""
    gxx, gxy, gyy = stokeslet_plane_2x2(dx, dy, eps)
    ixx, ixy, iyy = image_plane_2x2(dx, dy, h, eps)
    return gxx + ixx, gxy + ixy, gyy + iyy


@njit(cache=True, error_model="numpy")
def _n_gauss(px, py, ex, ey, ell, eps, c_res, n_min, n_max):
    """Gauss points on a segment (origin-relative target p, direction e, length ℓ; see
    :func:`line_mobility`)."""
    tt = (px * ex + py * ey) / (ell * ell)
    tt = min(1.0, max(0.0, tt))
    qx = px - tt * ex
    qy = py - tt * ey
    dist = math.sqrt(qx * qx + qy * qy + eps * eps)
    return min(n_max, max(n_min, int(math.ceil(c_res * ell / dist))))


@njit(cache=True, error_model="numpy")
def _gauss_counts(px, py, ax, ay, ex, ey, ell, eps, c_res, n_min, n_max, out):
    """:func:`_n_gauss` for every node (px, py) (P,) at once (a loop LLVM vectorises)."""
    for i in range(px.shape[0]):
        out[i] = _n_gauss(px[i] - ax, py[i] - ay, ex, ey, ell, eps, c_res, n_min, n_max)


@njit(cache=True, error_model="numpy")
def _kernel_at(dx, dy, h, eps, wall, out):
    """In-plane kernel (G_xx, G_xy, G_yy) × 8πμ at the separations (dx, dy) (m,), µm, into
    ``out`` (3, ≥ m): Stokeslet, then the wall's images, in two branch-free loops that LLVM
    vectorises (one fused loop it does not)."""
    for c in range(dx.shape[0]):
        out[0, c], out[1, c], out[2, c] = stokeslet_plane_2x2(dx[c], dy[c], eps)
    if wall:
        for c in range(dx.shape[0]):
            ixx, ixy, iyy = image_plane_2x2(dx[c], dy[c], h, eps)
            out[0, c] += ixx
            out[1, c] += ixy
            out[2, c] += iyy


@njit(cache=True, error_model="numpy")
def line_mobility_plane(x, h, eps, wall, gx, gw, n_min, n_max, c_res, A):
    """:func:`line_mobility`'s in-plane block (``nc = 2``) for a polygon in the plane z = h.

    ``x`` (P, 2) nodes, µm, all at height ``h`` (µm) above the wall z = 0 (used with
    ``wall``); ``A`` (2P, 2P) receives 8πμ × the velocity at node i of a unit nodal force
    density at node j, index 2i + a. The same quadrature as :func:`line_mobility` (and the
    same order of the sums), with the in-plane 2 × 2 kernels evaluated in vectorised
    passes: per segment, the one-point (midpoint) rule of every far node at once, then the
    Gauss points of all near nodes at once.
    """
    P = x.shape[0]
    A[:, :] = 0.0
    px = np.ascontiguousarray(x[:, 0])
    py = np.ascontiguousarray(x[:, 1])
    nk = np.empty(P, np.int64)
    far = np.empty((3, P))
    m = P * n_max  # the most near Gauss points of one segment
    near = np.empty((3, m))
    dx = np.empty(m)
    dy = np.empty(m)
    w0 = np.empty(m)
    w1 = np.empty(m)
    node = np.empty(m, np.int64)
    for k in range(P - 1):
        ax = px[k]
        ay = py[k]
        ex = px[k + 1] - ax
        ey = py[k + 1] - ay
        ell = math.sqrt(ex * ex + ey * ey + 0.0)
        if ell == 0.0:
            continue
        _gauss_counts(px, py, ax, ay, ex, ey, ell, eps, c_res, n_min, n_max, nk)
        s1 = gx[1, 0]
        wm = gw[1, 0] * ell
        yx = ax + s1 * ex
        yy = ay + s1 * ey
        for i in range(P):
            dx[i] = px[i] - yx
            dy[i] = py[i] - yy
        _kernel_at(dx[:P], dy[:P], h, eps, wall, far)
        c = 0
        for i in range(P):
            n = nk[i]
            if n == 1:
                _add_hat(A, i, k, far[0, i], far[1, i], far[2, i], wm * (1.0 - s1), wm * s1)
                continue
            for gq in range(n):
                s = gx[n, gq]
                w = gw[n, gq] * ell
                dx[c] = px[i] - (ax + s * ex)
                dy[c] = py[i] - (ay + s * ey)
                w0[c] = w * (1.0 - s)
                w1[c] = w * s
                node[c] = i
                c += 1
        _kernel_at(dx[:c], dy[:c], h, eps, wall, near)
        for j in range(c):
            _add_hat(A, node[j], k, near[0, j], near[1, j], near[2, j], w0[j], w1[j])


@njit(cache=True, error_model="numpy")
def _add_hat(A, i, k, gxx, gxy, gyy, w0, w1):
    """Add a symmetric 2 × 2 kernel, weighted by the hats of nodes k and k + 1, into row i."""
    A[2 * i, 2 * k] += gxx * w0
    A[2 * i, 2 * k + 1] += gxy * w0
    A[2 * i + 1, 2 * k] += gxy * w0
    A[2 * i + 1, 2 * k + 1] += gyy * w0
    A[2 * i, 2 * k + 2] += gxx * w1
    A[2 * i, 2 * k + 3] += gxy * w1
    A[2 * i + 1, 2 * k + 2] += gxy * w1
    A[2 * i + 1, 2 * k + 3] += gyy * w1
