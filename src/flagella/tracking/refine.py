"""Sub-pixel midline: ridge fits across the flagellum and a smoothing spline along it.

Starting from the skeleton's pixel path, the midline is refined in two passes:

1. a uniform cubic P-spline (B-spline with a second-difference penalty, Eilers & Marx
   1996) through the current points gives a smooth curve, its tangents and normals;
2. at every 0.5 px of arclength the smoothed foreground is sampled along the normal and
   the ridge (the symmetric centre of the cross-profile) is found by an iterated
   least-squares parabola over ±1 px (:func:`ridge_offsets`); the spline is refitted to
   the ridge points with robust (Tukey) weights.

A flagellum image is a line of width ≪ PSF, so its cross-profile is symmetric about the
midline and the iterated parabola converges to it without bias.

The tip is found beyond the thresholded mask by walking along the ridge while it is
brighter than ``tip_snr`` noise σ, then placing the end where the ridge brightness falls
to half of its value just before: the image of a line ending at s_e blurred by a
Gaussian is I0·½·erfc((s − s_e)/(√2σ)) along its axis, so I(s_e) = I0/2 exactly.

The midline starts at ``neck_radius`` from the head centre, a fixed distance along the
body for all frames, so that point i is the same material point in every frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

__all__ = [
    "UniformCubicSpline",
    "fit_pspline",
    "ridge_offsets",
    "ridge_offsets_numpy",
    "refine_midline_reference",
    "RefinedMidline",
]


# --------------------------------------------------------------------------- B-splines
def bspline_basis(t, deriv: int = 0):
    """The four uniform cubic B-splines on one knot interval, t in [0, 1] (knot units), or
    their derivative of order ``deriv`` (0, 1, 2) with respect to t.

    The one definition of the basis: plain arithmetic, so it serves a float in the
    compiled kernels (:func:`_bspline_basis_nb`) and an array in NumPy alike.

    Returns
    -------
    (b0, b1, b2, b3)
        The weights of coefficients i … i+3 of the interval i.
    """
    if deriv == 0:
        t2 = t * t
        t3 = t2 * t
        return ((1 - t) ** 3 / 6.0, (3 * t3 - 6 * t2 + 4) / 6.0,
                (-3 * t3 + 3 * t2 + 3 * t + 1) / 6.0, t3 / 6.0)
    if deriv == 1:
        t2 = t * t
        return (-((1 - t) ** 2) / 2.0, (3 * t2 - 4 * t) / 2.0, (-3 * t2 + 2 * t + 1) / 2.0,
                t2 / 2.0)
    return (1 - t, 3 * t - 2, -3 * t + 1, t)


_bspline_basis_nb = numba.njit(cache=True, nogil=True)(bspline_basis)


def _basis(t: np.ndarray, deriv: int = 0) -> np.ndarray:
    """:func:`bspline_basis` at an array of t, stacked: shape (n, 4)."""
    if deriv not in (0, 1, 2):
        raise ValueError("deriv must be 0, 1 or 2")
    return np.stack(bspline_basis(np.asarray(t, dtype=np.float64), deriv), axis=-1)


def _locate(u, length: float, n_int: int):
    """Interval index i (clamped to the last one), position t in it (knot units) and the
    knot spacing h of parameters ``u`` on [0, length] with ``n_int`` intervals."""
    h = length / n_int
    x = np.asarray(u, dtype=np.float64) / h
    i = np.clip(np.floor(x).astype(np.int64), 0, n_int - 1)
    return i, x - i, h


@numba.njit(cache=True, nogil=True)
def _locate_nb(x, n_int):  # pragma: no cover - compiled
    """Compiled :func:`_locate` of one x (knot units): (i, t)."""
    i = int(np.floor(x))
    if i < 0:
        i = 0
    elif i > n_int - 1:
        i = n_int - 1
    return i, x - i


@numba.njit(cache=True, nogil=True)
def _eval_nb(coefs, length, n_int, u, deriv):  # pragma: no cover - compiled
    """Compiled twin of :meth:`UniformCubicSpline.__call__` for (n, 2) curves."""
    h = length / n_int
    scale = 1.0 if deriv == 0 else (h if deriv == 1 else h * h)
    n = u.shape[0]
    out = np.empty((n, coefs.shape[1]))
    for j in range(n):
        i, t = _locate_nb(u[j] / h, n_int)
        b0, b1, b2, b3 = _bspline_basis_nb(t, deriv)
        if deriv > 0:
            b0, b1, b2, b3 = b0 / scale, b1 / scale, b2 / scale, b3 / scale
        for d in range(coefs.shape[1]):
            out[j, d] = (b0 * coefs[i, d] + b1 * coefs[i + 1, d] + b2 * coefs[i + 2, d]
                         + b3 * coefs[i + 3, d])
    return out


@numba.njit(cache=True, nogil=True)
def _basis_nb(x, n_int, b):  # pragma: no cover - compiled
    """B-spline values at x (in knot units) into b[0..3]; returns the first coefficient
    index (clamped to the last interval)."""
    i, t = _locate_nb(x, n_int)
    b[0], b[1], b[2], b[3] = _bspline_basis_nb(t, 0)
    return i


@numba.njit(cache=True, nogil=True)
def _design_nb(u, length, n_int):  # pragma: no cover - compiled
    h = length / n_int
    n = u.shape[0]
    A = np.zeros((n, n_int + 3))
    b = np.empty(4)
    for j in range(n):
        i = _basis_nb(u[j] / h, n_int, b)
        for p in range(4):
            A[j, i + p] = b[p]
    return A


@dataclass(frozen=True)
class UniformCubicSpline:
    """A curve c(u) = Σ_j C_j B_j(u / h), u in [0, length], uniform knots.

    Attributes
    ----------
    length : float
        Parameter range.
    n_intervals : int
        Number of knot intervals (h = length / n_intervals).
    coefs : ndarray, shape (n_intervals + 3, d)
    """

    length: float
    n_intervals: int
    coefs: np.ndarray

    def __call__(self, u: np.ndarray, deriv: int = 0) -> np.ndarray:
        """Value (or derivative of order ``deriv`` ≤ 2 with respect to u); shape (n, d)."""
        if self.coefs.ndim == 2 and self.coefs.shape[1] == 2:
            return _eval_nb(self.coefs, float(self.length), int(self.n_intervals),
                            np.ascontiguousarray(u, dtype=np.float64).reshape(-1), int(deriv))
        i, t, h = _locate(u, self.length, self.n_intervals)
        b = _basis(t, deriv) / h**deriv
        idx = i[:, None] + np.arange(4)[None, :]
        return np.einsum("nk,nkd->nd", b, self.coefs[idx])


def design_matrix(u: np.ndarray, length: float, n_intervals: int) -> np.ndarray:
    """Dense B-spline design matrix, shape (n, n_intervals + 3)."""
    i, t, _ = _locate(u, length, n_intervals)
    b = _basis(t)
    A = np.zeros((len(t), n_intervals + 3))
    rows = np.arange(len(t))[:, None]
    A[rows, i[:, None] + np.arange(4)[None, :]] = b
    return A


@numba.njit(cache=True, nogil=True)
def _normal_nb(u, y, w, length, n_int, penalty):  # pragma: no cover - compiled
    """Banded normal equations (AᵀWA + λDᵀD) c = AᵀWy of the P-spline, solved."""
    h = length / n_int
    m = n_int + 3
    d = y.shape[1]
    M = np.zeros((m, m))
    rhs = np.zeros((m, d))
    b = np.empty(4)
    for j in range(u.shape[0]):
        i = _basis_nb(u[j] / h, n_int, b)
        wj = w[j]
        for p in range(4):
            wb = wj * b[p]
            for q in range(4):
                M[i + p, i + q] += wb * b[q]
            for k in range(d):
                rhs[i + p, k] += wb * y[j, k]
    tr = 0.0
    for i in range(m):
        tr += M[i, i]
    lam = penalty * max(tr / m, 1e-12)
    # second-difference penalty DᵀD, rows (1, -2, 1)
    for r in range(m - 2):
        coef = (1.0, -2.0, 1.0)
        for p in range(3):
            for q in range(3):
                M[r + p, r + q] += lam * coef[p] * coef[q]
    for i in range(m):
        M[i, i] += 1e-12
    return np.linalg.solve(M, rhs)


def fit_pspline(
    u: np.ndarray,
    y: np.ndarray,
    *,
    knot_spacing: float,
    weights: np.ndarray | None = None,
    penalty: float = 1e-2,
    length: float | None = None,
) -> UniformCubicSpline:
    """Weighted least-squares cubic P-spline through points y(u).

    Parameters
    ----------
    u : ndarray, shape (n,)
        Parameter of each point (e.g. chord length), ≥ 0.
    y : ndarray, shape (n, d)
        Points.
    knot_spacing : float
        Target knot spacing in units of u (the number of intervals is rounded).
    weights : ndarray, shape (n,), optional
    penalty : float
        Weight of the second-difference penalty of the coefficients relative to the mean
        diagonal of AᵀWA (small: it only regularises intervals with few points).
    length : float, optional
        Parameter range (default ``u.max()``).

    Returns
    -------
    UniformCubicSpline
    """
    u = np.asarray(u, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if y.ndim == 1:
        y = y[:, None]
    length = float(u.max()) if length is None else float(length)
    length = max(length, 1e-9)
    n_int = max(1, int(round(length / knot_spacing)))
    w = np.ones(len(u)) if weights is None else np.asarray(weights, dtype=np.float64)
    coefs = _normal_nb(np.ascontiguousarray(u), np.ascontiguousarray(y), np.ascontiguousarray(w),
                       length, n_int, float(penalty))
    return UniformCubicSpline(length=length, n_intervals=n_int, coefs=coefs)


# --------------------------------------------------------------------------- ridge
@numba.njit(cache=True, nogil=True, inline="always")
def _bilinear(img, x, y):  # pragma: no cover - compiled
    h, w = img.shape
    if not (x >= 0.0 and y >= 0.0 and x <= w - 1.0 and y <= h - 1.0):
        return np.nan
    c0 = int(x)
    r0 = int(y)
    if c0 >= w - 1:
        c0 = w - 2
    if r0 >= h - 1:
        r0 = h - 2
    fx = x - c0
    fy = y - r0
    return ((img[r0, c0] * (1 - fx) + img[r0, c0 + 1] * fx) * (1 - fy)
            + (img[r0 + 1, c0] * (1 - fx) + img[r0 + 1, c0 + 1] * fx) * fy)


@numba.njit(cache=True, nogil=True)
def _ridge_point(img, px, py, nx, ny, halfwidth, n_iter):  # pragma: no cover - compiled
    """(offset, amplitude) of the ridge along the normal through (px, py); NaN if none."""
    delta = 0.5
    best = -np.inf
    bo = 0.0
    k = -halfwidth
    while k <= halfwidth + 1e-9:
        v = _bilinear(img, px + k * nx, py + k * ny)
        if v > best:
            best = v
            bo = k
        k += delta
    if not np.isfinite(best):
        return np.nan, np.nan
    o = bo
    for _ in range(n_iter):
        s1 = 0.0
        s0 = 0.0
        s2 = 0.0
        for kk in range(-2, 3):
            v = _bilinear(img, px + (o + kk * delta) * nx, py + (o + kk * delta) * ny)
            if not np.isfinite(v):
                return np.nan, np.nan
            s0 += v
            s1 += kk * v
            s2 += kk * kk * v
        b = s1 / 10.0
        c = (s2 - 2.0 * s0) / 14.0
        if c >= 0.0:
            break
        step = -b / (2.0 * c)
        if step > 1.0:
            step = 1.0
        elif step < -1.0:
            step = -1.0
        o += step * delta
        if abs(step) < 1e-3:
            break
    if abs(o) > halfwidth + 0.5:
        return np.nan, np.nan
    return o, _bilinear(img, px + o * nx, py + o * ny)


@numba.njit(cache=True, nogil=True)
def _ridge_nb(img, px, py, nx, ny, halfwidth, n_iter, off, amp):  # pragma: no cover
    for j in range(px.shape[0]):
        o, a = _ridge_point(img, px[j], py[j], nx[j], ny[j], halfwidth, n_iter)
        off[j] = o
        amp[j] = a


@numba.njit(cache=True, nogil=True)
def _ridge_pass_nb(img, coefs, length, n_int, step, halfwidth, n_iter):  # pragma: no cover
    """Ridge points every ``step`` of the parameter along a spline curve."""
    n = int(length / step) + 1
    u = np.empty(n)
    for j in range(n):
        u[j] = j * step
    p = _eval_nb(coefs, length, n_int, u, 0)
    d = _eval_nb(coefs, length, n_int, u, 1)
    q = np.empty((n, 2))
    amp = np.empty(n)
    for j in range(n):
        nd = np.hypot(d[j, 0], d[j, 1])
        if nd < 1e-12:
            nd = 1e-12
        nx = -d[j, 1] / nd
        ny = d[j, 0] / nd
        o, a = _ridge_point(img, p[j, 0], p[j, 1], nx, ny, halfwidth, n_iter)
        q[j, 0] = p[j, 0] + o * nx
        q[j, 1] = p[j, 1] + o * ny
        amp[j] = a
    return q, amp


@numba.njit(cache=True, nogil=True)
def _walk_nb(img, ex, ey, tx, ty, halfwidth, threshold, step, max_misses,
             max_steps):  # pragma: no cover - compiled
    """Follow a ridge from (ex, ey) in direction (tx, ty) while brighter than threshold."""
    pts = np.empty((max_steps, 2))
    amps = np.empty(max_steps)
    k = 0
    misses = 0
    cx = ex
    cy = ey
    lx = ex
    ly = ey
    for _ in range(max_steps):
        ax = cx + step * tx
        ay = cy + step * ty
        nx = -ty
        ny = tx
        o, a = _ridge_point(img, ax, ay, nx, ny, halfwidth, 4)
        if np.isfinite(o) and a >= threshold and abs(o) <= 1.0:
            wx = ax + o * nx
            wy = ay + o * ny
            dx = wx - lx
            dy = wy - ly
            dn = np.hypot(dx, dy)
            if dn > 1e-9:
                tx = 0.6 * tx + 0.4 * dx / dn
                ty = 0.6 * ty + 0.4 * dy / dn
                tn = np.hypot(tx, ty)
                tx /= tn
                ty /= tn
            pts[k, 0] = wx
            pts[k, 1] = wy
            amps[k] = a
            k += 1
            cx = wx
            cy = wy
            lx = wx
            ly = wy
            misses = 0
        else:
            if not np.isfinite(a) and not np.isfinite(o) and not (
                    ax >= 0 and ay >= 0 and ax <= img.shape[1] - 1 and ay <= img.shape[0] - 1):
                break  # left the image
            misses += 1
            cx = ax
            cy = ay
            if misses >= max_misses:
                break
    return pts[:k].copy(), amps[:k].copy()


def ridge_offsets(
    img: np.ndarray,
    points_xy: np.ndarray,
    normals_xy: np.ndarray,
    *,
    halfwidth_px: float,
    n_iter: int = 4,
) -> tuple[np.ndarray, np.ndarray]:
    """Sub-pixel ridge position along the normal at each point (compiled).

    Parameters
    ----------
    img : ndarray, shape (h, w), float
        Smoothed foreground (ridge = bright line).
    points_xy : ndarray, shape (n, 2), px
        Points (x = column, y = row) near the ridge.
    normals_xy : ndarray, shape (n, 2)
        Unit normals.
    halfwidth_px : float
        Search window ±halfwidth along the normal.
    n_iter : int
        Parabola iterations.

    Returns
    -------
    offset_px : ndarray, shape (n,)
        Ridge = point + offset · normal; NaN where no ridge was found in the window.
    amplitude : ndarray, shape (n,)
        Image value at the ridge.
    """
    img = np.ascontiguousarray(img, dtype=np.float32)
    p = np.asarray(points_xy, dtype=np.float64)
    nrm = np.asarray(normals_xy, dtype=np.float64)
    off = np.empty(len(p))
    amp = np.empty(len(p))
    _ridge_nb(img, p[:, 0], p[:, 1], nrm[:, 0], nrm[:, 1], float(halfwidth_px), int(n_iter),
              off, amp)
    return off, amp


def ridge_offsets_numpy(img, points_xy, normals_xy, *, halfwidth_px, n_iter=4):
    """Readable reference of :func:`ridge_offsets` (scipy bilinear interpolation)."""
    from scipy.ndimage import map_coordinates

    img = np.asarray(img, dtype=np.float64)
    h, w = img.shape
    p = np.asarray(points_xy, float)
    nrm = np.asarray(normals_xy, float)

    def sample(o):
        x = p[:, 0] + o * nrm[:, 0]
        y = p[:, 1] + o * nrm[:, 1]
        inside = (x >= 0) & (y >= 0) & (x <= w - 1) & (y <= h - 1)
        v = map_coordinates(img, [y, x], order=1, mode="nearest")
        return np.where(inside, v, np.nan)

    grid = np.arange(-halfwidth_px, halfwidth_px + 1e-9, 0.5)
    prof = np.stack([sample(np.full(len(p), g)) for g in grid], axis=1)
    allnan = np.isnan(prof).all(axis=1)
    o = grid[np.argmax(np.where(np.isnan(prof), -np.inf, prof), axis=1)]
    bad = allnan.copy()
    active = ~bad
    ks = np.arange(-2, 3)
    for _ in range(n_iter):
        v = np.stack([sample(o + k * 0.5) for k in ks], axis=1)
        bad |= active & np.isnan(v).any(axis=1)
        b = (v * ks).sum(1) / 10.0
        c = ((v * ks**2).sum(1) - 2 * v.sum(1)) / 14.0
        good = active & ~bad & (c < 0)
        step = np.zeros(len(p))
        step[good] = np.clip(-b[good] / (2 * c[good]), -1, 1)
        o = o + step * 0.5
        active = good & (np.abs(step) >= 1e-3)
    bad |= np.abs(o) > halfwidth_px + 0.5
    amp = sample(o)
    return np.where(bad, np.nan, o), np.where(bad, np.nan, amp)


# --------------------------------------------------------------------------- midline
@dataclass(frozen=True)
class RefinedMidline:
    """A sub-pixel midline in frame pixel coordinates.

    Attributes
    ----------
    points_xy : ndarray, shape (M, 2), px
        Points every ``spacing_px`` of arclength from the neck, and the tip itself (the
        last step is between a quarter and one spacing long) (x, y).
    length_px : float
        Arclength from neck to tip, px.
    amplitude : ndarray, shape (M,)
        Ridge brightness at each point (foreground units).
    tip_extended_px : float
        How far the tip walk went beyond the skeleton, px.
    """

    points_xy: np.ndarray
    length_px: float
    amplitude: np.ndarray
    tip_extended_px: float


def _dense(spl: UniformCubicSpline, hc: np.ndarray, neck_radius_px: float):
    """Curve every 0.5 px of parameter: (u, points, arclength, arclength at the neck)."""
    u_d = np.linspace(0.0, spl.length, max(int(spl.length / 0.5), 8))
    p_d = spl(u_d)
    s_d = _chord(p_d)
    r_d = np.hypot(p_d[:, 0] - hc[0], p_d[:, 1] - hc[1])
    first_out = np.flatnonzero(r_d >= neck_radius_px)
    if len(first_out) == 0:
        return None, None, None, None
    j = int(first_out[0])
    s0 = 0.0
    if j > 0:
        f = (neck_radius_px - r_d[j - 1]) / max(r_d[j] - r_d[j - 1], 1e-12)
        s0 = s_d[j - 1] + f * (s_d[j] - s_d[j - 1])
    return u_d, p_d, s_d, float(s0)


def _frame(spl: UniformCubicSpline, s: np.ndarray):
    p = spl(s)
    d = spl(s, 1)
    n = np.hypot(d[:, 0], d[:, 1])
    t = d / np.maximum(n, 1e-12)[:, None]
    return p, t, np.stack([-t[:, 1], t[:, 0]], axis=1)


@numba.njit(cache=True, nogil=True)
def _chord_nb(p):  # pragma: no cover - compiled
    n = p.shape[0]
    out = np.empty(n)
    if n == 0:
        return out
    out[0] = 0.0
    for i in range(1, n):
        out[i] = out[i - 1] + np.hypot(p[i, 0] - p[i - 1, 0], p[i, 1] - p[i - 1, 1])
    return out


def _chord(p: np.ndarray) -> np.ndarray:
    """Cumulative chord length of a polyline (n, 2)."""
    return _chord_nb(np.ascontiguousarray(p, dtype=np.float64))


def _tukey(r: np.ndarray, c: float) -> np.ndarray:
    x = np.clip(np.abs(r) / c, 0, 1)
    return (1 - x**2) ** 2


def _past_neck(path: np.ndarray, hc: np.ndarray, neck_radius_px: float):
    """The path's points from where it leaves the circle of ``neck_radius_px − 4`` px around
    the head centre ``hc``; None when fewer than 4 are left."""
    r_in = max(neck_radius_px - 4.0, 0.0)
    d = np.hypot(path[:, 0] - hc[0], path[:, 1] - hc[1])
    # the path may enter the head from its back end: start at its closest approach to
    # the head centre (in the first half), then leave the inner circle
    i_c = int(np.argmin(d[: max(len(d) // 2, 1)]))
    out = i_c + np.flatnonzero(d[i_c:] >= r_in)
    if len(out) < 4:
        return None
    pts = path[out[0]:]
    return pts if len(pts) >= 4 else None


def _ridge_passes(g32, pts, *, knot_spacing_px, halfwidth_px, noise_sigma, n_passes,
                  end_cap_px):
    """Fit a P-spline to ``pts``, then ``n_passes`` times move it onto the ridge of ``g32``
    and refit (the last pass with robust weights); (spline, ridge points) or None."""
    spl = fit_pspline(_chord(pts), pts, knot_spacing=knot_spacing_px)
    q = pts
    prev = None
    for it in range(n_passes):
        # after the first pass the curve lies on the ridge: a narrower search suffices
        hw = float(halfwidth_px) if it == 0 else min(float(halfwidth_px), 1.5)
        q_all, amp = _ridge_pass_nb(g32, spl.coefs, float(spl.length), int(spl.n_intervals),
                                    0.5, hw, 4)
        # the mask's end cap, where the cross-profile is no ridge, is left to the tip walk
        ok = np.isfinite(amp) & (amp > 0.5 * noise_sigma)
        ok[np.arange(len(ok)) * 0.5 > spl.length - end_cap_px] = False
        if ok.sum() < 4:
            return None
        q = q_all[ok]
        uq = _chord(q)
        w = None
        if it == n_passes - 1 and prev is not None:
            # robust weights from the distance to the previous pass's curve
            uu = uq * (prev.length / max(uq[-1], 1e-12))
            res = q - prev(uu)
            dist = np.hypot(res[:, 0], res[:, 1])
            scale = max(1.4826 * _median(dist), 0.05)
            w = _tukey(dist, 4.685 * scale) + 1e-6
        prev = spl
        spl = fit_pspline(uq, q, knot_spacing=knot_spacing_px, weights=w)
    return spl, q


def _walk_tip(g32, spl, q, *, knot_spacing_px, halfwidth_px, threshold):
    """Walk the ridge of ``g32`` beyond the spline's end (points above ``threshold``) and
    refit with them; (spline, points, length walked in px)."""
    e = spl(np.array([spl.length]))[0]
    dv = spl(np.array([spl.length]), 1)[0]
    dv = dv / max(np.hypot(*dv), 1e-12)
    walk_pts, _ = _walk_nb(g32, float(e[0]), float(e[1]), float(dv[0]), float(dv[1]),
                           float(min(halfwidth_px, 2.0)), float(threshold), 1.0, 2, 200)
    if not len(walk_pts):
        return spl, q, 0.0
    extended = float(_chord(np.concatenate([spl(np.array([spl.length])), walk_pts]))[-1])
    q = np.concatenate([q, walk_pts])
    return fit_pspline(_chord(q), q, knot_spacing=knot_spacing_px), q, extended


def refine_midline_reference(
    g: np.ndarray,
    path_xy: np.ndarray,
    *,
    head_xy: np.ndarray,
    neck_radius_px: float,
    knot_spacing_px: float,
    halfwidth_px: float,
    noise_sigma: float,
    spacing_px: float,
    extend_tip: bool = True,
    tip_snr: float = 2.5,
    n_passes: int = 2,
    end_cap_px: float = 2.0,
) -> RefinedMidline | None:
    """Refine an ordered pixel path (head → tip) into a sub-pixel midline (the readable
    reference of :func:`flagella.tracking.refine_compiled.refine_midline`: NumPy between
    the compiled kernels).

    Parameters
    ----------
    g : ndarray, shape (h, w), float
        Smoothed foreground (cell positive) in which ``path_xy`` lies.
    path_xy : ndarray, shape (K, 2), px
        Skeleton path (x = column, y = row), head end first.
    head_xy : ndarray, shape (2,), px
        Head centre.
    neck_radius_px : float
        The midline starts where it leaves this circle around the head centre.
    knot_spacing_px : float
        Knot spacing of the smoothing spline, px.
    halfwidth_px : float
        Ridge search window across the flagellum, px.
    noise_sigma : float
        Noise σ of ``g`` (tip walk threshold unit).
    spacing_px : float
        Arclength spacing of the output points, px.
    extend_tip : bool
        Walk the ridge beyond the path's tip end.
    tip_snr : float
        Ridge points of the walk must exceed ``tip_snr * noise_sigma``.
    n_passes : int
        Ridge/fit passes.
    end_cap_px : float
        The last ``end_cap_px`` of the path (the mask's rounded end, where the
        cross-profile is no ridge) are left to the tip walk.

    Returns
    -------
    RefinedMidline or None
        None when the path is too short to refine (fewer than 4 points past the neck).
    """
    hc = np.asarray(head_xy, dtype=np.float64)
    g32 = np.ascontiguousarray(g, dtype=np.float32)
    pts = _past_neck(np.asarray(path_xy, dtype=np.float64), hc, neck_radius_px)
    if pts is None:
        return None
    fitted = _ridge_passes(g32, pts, knot_spacing_px=knot_spacing_px,
                           halfwidth_px=halfwidth_px, noise_sigma=noise_sigma,
                           n_passes=n_passes, end_cap_px=end_cap_px)
    if fitted is None:
        return None
    spl, q = fitted
    extended = 0.0
    s_skel = float(_chord(spl(np.linspace(0, spl.length, 64)))[-1])
    if extend_tip:
        spl, q, extended = _walk_tip(g32, spl, q, knot_spacing_px=knot_spacing_px,
                                     halfwidth_px=halfwidth_px,
                                     threshold=tip_snr * noise_sigma)

    # dense evaluation, arclength, neck crossing and the half-brightness tip
    u_d, p_d, s_d, s0 = _dense(spl, hc, neck_radius_px)
    if u_d is None:
        return None
    _, _, nrm_d = _frame(spl, u_d)
    _, amp_d = ridge_offsets(g32, p_d, nrm_d, halfwidth_px=1.5, n_iter=2)
    amp_d = np.where(np.isfinite(amp_d), amp_d, 0.0)
    s_end = s_d[-1]
    if extend_tip:
        s_end = _half_brightness_end(s_d, amp_d, s0, s_skel)
        # refit without the walk's points past the end (noise there bends the spline),
        # keeping the end at the same curve parameter
        u_end = float(np.interp(s_end, s_d, u_d))
        keep = _chord(q) <= u_end + 1.0
        if 4 <= keep.sum() < len(q):
            s_amp, a_amp = s_d, amp_d
            q = q[keep]
            spl = fit_pspline(_chord(q), q, knot_spacing=knot_spacing_px)
            u_d, p_d, s_d, s0 = _dense(spl, hc, neck_radius_px)
            if u_d is None:
                return None
            s_end = float(np.interp(min(u_end, u_d[-1]), u_d, s_d))
            amp_d = np.interp(s_d, s_amp, a_amp)
    if s_end - s0 < 3 * spacing_px:
        return None
    s_out = np.arange(s0, s_end + 1e-9, spacing_px)
    if s_end - s_out[-1] >= 0.25 * spacing_px:
        s_out = np.append(s_out, s_end)  # the tip itself (a shorter last step)
    u_out = np.interp(s_out, s_d, u_d)
    pts_out = spl(u_out)
    amp_out = np.interp(s_out, s_d, amp_d)
    return RefinedMidline(points_xy=pts_out, length_px=float(s_out[-1] - s_out[0]),
                          amplitude=amp_out, tip_extended_px=extended)


@numba.njit(cache=True, nogil=True)
def _half_end_nb(s, amp, s0, s_ref):  # pragma: no cover - compiled
    n = s.shape[0]
    a = np.empty(n)
    for i in range(n):  # running mean over 5 samples (~1 px), edges clamped
        acc = 0.0
        for k in range(-2, 3):
            j = min(max(i + k, 0), n - 1)
            acc += amp[j]
        a[i] = acc / 5.0
    start = max(s_ref - 3.0, s0)
    vals = np.empty(n)
    m = 0
    for i in range(n):
        if s[i] >= start - 12.0 and s[i] <= start and s[i] >= s0:
            vals[m] = a[i]
            m += 1
    if m < 3:
        return s[n - 1]
    half = 0.5 * np.median(vals[:m])
    if half <= 0:
        return s[n - 1]
    # the last sample at or above half brightness (a dip before it is noise or a bend
    # off the ridge, not the end), then the crossing just after it
    last = -1
    for j in range(n - 1, -1, -1):
        if s[j] < start:
            break
        if a[j] >= half:
            last = j
            break
    if last < 0:
        return max(start, s0)
    if last == n - 1:
        return s[n - 1]
    f = (a[last] - half) / max(a[last] - a[last + 1], 1e-12)
    f = min(max(f, 0.0), 1.0)
    return s[last] + f * (s[last + 1] - s[last])


def _half_brightness_end(s: np.ndarray, amp: np.ndarray, s0: float, s_ref: float) -> float:
    """Arclength where the ridge brightness (averaged over ~1 px) falls for the last time
    to half of its median over the 12 px before ``s_ref − 3 px`` (the skeleton's end): the
    image of a blurred line's end is at half its brightness."""
    return float(_half_end_nb(np.ascontiguousarray(s, dtype=np.float64),
                              np.ascontiguousarray(amp, dtype=np.float64), float(s0),
                              float(s_ref)))


def _median(x: np.ndarray) -> float:
    """Median of a 1-D array (np.partition: no np.median overhead)."""
    x = np.asarray(x, dtype=np.float64)
    n = len(x)
    if n == 0:
        return float("nan")
    k = n // 2
    part = np.partition(x, [k - 1, k] if n % 2 == 0 and n > 1 else k)
    return float(part[k] if n % 2 else 0.5 * (part[k - 1] + part[k]))
