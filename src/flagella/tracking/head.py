"""The head: an ellipse fitted to the wide part of the cell, and the tether point.

The paper locates the head "by fitting an ellipse around the tethering point" (Methods).
Here the head is the part of the cell mask wider than the flagellum (distance transform);
its ellipse comes from intensity-weighted second moments of the smoothed foreground in
boxes aligned with the head's axis (a uniform ellipse with semi-axes a, b has moments
a²/4, b²/4; the blur's variance is subtracted), see :func:`fit_head`.

The tether point is the fixed point the head turns about. With the head centre h_t and
the unit body axis u_t (head → neck) of every tracked frame, a tethered head obeys
h_t = P + d u_t for a fixed tether P and a fixed distance d; :func:`estimate_tether`
solves this linear least-squares problem for (P, d).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from flagella.tracking.threshold import label_regions

__all__ = ["HeadEllipse", "fit_head", "estimate_tether", "distance_transform"]


@dataclass(frozen=True)
class HeadEllipse:
    """A fitted head, in pixel coordinates of the frame.

    Attributes
    ----------
    x_px, y_px : float
        Centre (x = column, y = row), px.
    semi_major_px, semi_minor_px : float
        Semi-axes of the ellipse (blur removed), px.
    angle_rad : float
        Angle of the long axis to the x axis (an axis: defined modulo π).
    area_px : int
        Pixels of the opened head region.
    """

    x_px: float
    y_px: float
    semi_major_px: float
    semi_minor_px: float
    angle_rad: float
    area_px: int

    @property
    def centre(self) -> np.ndarray:
        """(x, y) in px."""
        return np.array([self.x_px, self.y_px])


@numba.njit(cache=True, nogil=True)
def _edt_1d(f, n, d, v, z):  # pragma: no cover - compiled
    k = 0
    v[0] = 0
    z[0] = -1e30
    z[1] = 1e30
    for q in range(1, n):
        s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k])
        while s <= z[k]:
            k -= 1
            s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * q - 2.0 * v[k])
        k += 1
        v[k] = q
        z[k] = s
        z[k + 1] = 1e30
    k = 0
    for q in range(n):
        while z[k + 1] < q:
            k += 1
        d[q] = (q - v[k]) * (q - v[k]) + f[v[k]]


@numba.njit(cache=True, nogil=True)
def _edt_nb(mask):  # pragma: no cover - compiled
    h, w = mask.shape
    n = max(h, w) + 2
    f = np.empty(n)
    d = np.empty(n)
    v = np.empty(n, np.int64)
    z = np.empty(n + 1)
    out = np.empty((h, w))
    # columns: the squared distance to the nearest background pixel of the column (a
    # virtual one above and below), by a downward and an upward scan, row by row — for a
    # binary mask the same integers as the lower envelope of the general transform
    for c in range(w):
        out[0, c] = 1.0 if mask[0, c] else 0.0
    for r in range(1, h):
        for c in range(w):
            out[r, c] = out[r - 1, c] + 1.0 if mask[r, c] else 0.0
    for c in range(w):
        out[h - 1, c] = min(out[h - 1, c], 1.0 if mask[h - 1, c] else 0.0)
    for r in range(h - 2, -1, -1):
        for c in range(w):
            up = out[r + 1, c] + 1.0
            if up < out[r, c]:
                out[r, c] = up
    for r in range(h):
        for c in range(w):
            out[r, c] = out[r, c] * out[r, c]
    for r in range(h):
        f[0] = 0.0
        for c in range(w):
            f[c + 1] = out[r, c]
        f[w + 1] = 0.0
        _edt_1d(f, w + 2, d, v, z)
        for c in range(w):
            out[r, c] = np.sqrt(d[c + 1])
    return out


def distance_transform(mask: np.ndarray) -> np.ndarray:
    """Euclidean distance of every mask pixel to the nearest non-mask pixel (pixels outside
    the array count as background); 0 outside the mask. Compiled (Felzenszwalb &
    Huttenlocher 2012), equal to ``scipy.ndimage.distance_transform_edt`` of the padded
    mask."""
    return _edt_nb(np.ascontiguousarray(mask, dtype=np.bool_))


def _moments(xs, ys, w):
    sw = w.sum()
    x = (xs * w).sum() / sw
    y = (ys * w).sum() / sw
    dx, dy = xs - x, ys - y
    cxx = (w * dx * dx).sum() / sw
    cyy = (w * dy * dy).sum() / sw
    cxy = (w * dx * dy).sum() / sw
    tr = cxx + cyy
    disc = np.sqrt(max(tr * tr / 4 - (cxx * cyy - cxy**2), 0.0))
    ang = 0.5 * np.arctan2(2 * cxy, cxx - cyy)
    return x, y, tr / 2 + disc, tr / 2 - disc, ang


@numba.njit(cache=True, nogil=True)
def _window_moments_nb(g, x, y, a, b, ang, blur, n_iter, fx, fy, has_front,
                       fixed_axes):  # pragma: no cover - compiled
    """Iterated head moments of g in boxes aligned with the current axis (see fit_head)."""
    h, w = g.shape
    b2 = blur * blur
    spill = 2.0 * blur
    for _ in range(n_iter):
        ux = np.cos(ang)
        uy = np.sin(ang)
        sgn = 0.0
        if has_front:
            sgn = 1.0 if (fx - x) * ux + (fy - y) * uy >= 0 else -1.0
        ext = int(np.ceil(max(a, b) + spill)) + 1
        ra = max(int(y) - ext, 0)
        rb = min(int(y) + ext + 1, h)
        ca = max(int(x) - ext, 0)
        cb = min(int(x) + ext + 1, w)
        an = max(a - 0.75 * blur, 0.5 * a)  # centre box: short of the flagellum's light
        # pass 1: centroid (centre box) and the axis (full box)
        s0 = 0.0
        sx = 0.0
        sy = 0.0
        f0 = 0.0
        fxx = 0.0
        fyy = 0.0
        fxy = 0.0
        for r in range(ra, rb):
            for c in range(ca, cb):
                v = g[r, c]
                if v <= 0:
                    continue
                dx = c - x
                dy = r - y
                pa = dx * ux + dy * uy
                pb = -dx * uy + dy * ux
                if abs(pb) > b + spill:
                    continue
                if abs(pa) <= an:
                    s0 += v
                    sx += v * dx
                    sy += v * dy
                if abs(pa) <= a:
                    f0 += v
                    fxx += v * dx * dx
                    fyy += v * dy * dy
                    fxy += v * dx * dy
        if s0 <= 0 or f0 <= 0:
            break
        cxx = fxx / f0
        cyy = fyy / f0
        cxy = fxy / f0
        tr = cxx + cyy
        disc = np.sqrt(max(tr * tr / 4 - (cxx * cyy - cxy * cxy), 0.0))
        l1 = tr / 2 + disc
        l2 = tr / 2 - disc
        nx = x + sx / s0
        ny = y + sy / s0
        ang_new = 0.5 * np.arctan2(2 * cxy, cxx - cyy)
        if has_front and not fixed_axes:
            # pass 2: the semi-axes from the back half (free of the flagellum)
            ux = np.cos(ang_new)
            uy = np.sin(ang_new)
            sgn = 1.0 if (fx - nx) * ux + (fy - ny) * uy >= 0 else -1.0
            m0 = 0.0
            maa = 0.0
            mbb = 0.0
            for r in range(ra, rb):
                for c in range(ca, cb):
                    v = g[r, c]
                    if v <= 0:
                        continue
                    dx = c - nx
                    dy = r - ny
                    pa = (dx * ux + dy * uy) * sgn
                    pb = -dx * uy + dy * ux
                    if pa <= 0 and pa >= -(a + spill) and abs(pb) <= b + spill:
                        m0 += v
                        maa += v * pa * pa
                        mbb += v * pb * pb
            if m0 > 0:
                l1 = maa / m0
                l2 = mbb / m0
        x = nx
        y = ny
        ang = ang_new
        if not fixed_axes:
            # a uniform ellipse has variance a²/4 along its axis (b²/4 across), plus blur
            a = 2.0 * np.sqrt(max(l1 - b2, 1e-6))
            b = 2.0 * np.sqrt(max(l2 - b2, 1e-6))
    return x, y, a, b, ang


def fit_head(
    g: np.ndarray,
    mask: np.ndarray,
    *,
    flagellum_halfwidth_px: float,
    margin_px: float,
    blur_sigma_px: float = 0.0,
    near_xy_px: np.ndarray | None = None,
    r0: int = 0,
    c0: int = 0,
    n_iter: int = 4,
    dt: np.ndarray | None = None,
    front_xy_px: np.ndarray | None = None,
    semi_axes_px: tuple[float, float] | None = None,
) -> HeadEllipse | None:
    """Fit the head ellipse inside a cell mask.

    The head is the part of the mask wider than the flagellum: its core is where the
    distance to the mask's edge exceeds ``flagellum_halfwidth_px + margin_px``. The
    ellipse comes from the intensity-weighted second moments of ``g`` in a window around
    the core, truncated symmetrically about the current centre along and across the
    current axis (so the flagellum leaving one end does not pull the centre), iterated.

    Parameters
    ----------
    g : ndarray, shape (h, w), float
        Smoothed foreground (cell positive) of the region.
    mask : ndarray of bool, shape (h, w)
        The cell's mask in the same region.
    flagellum_halfwidth_px : float
        Half-width of the flagellum in the mask (e.g. median distance transform on the
        skeleton), px.
    margin_px : float
        How much wider than the flagellum the head must be, px.
    blur_sigma_px : float
        Total blur σ (PSF ⊕ smoothing) subtracted from the moments, px.
    near_xy_px : ndarray, shape (2,), optional
        Prefer the core nearest this (x, y) (previous head), in frame px.
    r0, c0 : int
        Frame position of the region's top-left pixel.
    n_iter : int
        Window iterations.
    dt : ndarray, shape (h, w), optional
        :func:`distance_transform` of ``mask`` when already computed.
    front_xy_px : ndarray, shape (2,), optional
        A point on the flagellum's side of the head (frame px): the semi-axes are then
        measured on the back half only, which the flagellum does not touch.
    semi_axes_px : (float, float), optional
        Known semi-axes (e.g. the median of earlier frames): only the centre and the
        angle are fitted, with steadier windows.

    Returns
    -------
    HeadEllipse or None
        None when no part of the mask is wide enough.
    """
    if dt is None:
        dt = distance_transform(mask)
    core = dt >= flagellum_halfwidth_px + margin_px
    lab, n, sizes, _, boxes = label_regions(core)  # 8-connected, as ndi.label(ones((3, 3)))
    if n == 0:
        return None
    sizes[0] = 0
    if n > 1 and near_xy_px is not None:
        from scipy import ndimage as ndi  # not on the common path: imported when used

        cents = ndi.center_of_mass(core, lab, np.arange(1, n + 1))
        d = np.array([np.hypot(cx + c0 - near_xy_px[0], cy + r0 - near_xy_px[1])
                      for cy, cx in cents])
        d[sizes[1:] < sizes.max() / 3] = np.inf
        k = int(np.argmin(d) + 1)
    else:
        k = int(np.argmax(sizes))
    b0, b1, b2, b3 = (int(v) for v in boxes[k])
    rr, cc = np.nonzero(lab[b0:b1, b2:b3] == k)
    rr += b0
    cc += b2
    gw = np.clip(g[rr, cc], 0.0, None).astype(np.float64)
    if gw.sum() <= 0:
        return None
    x, y, l1, l2, ang = _moments(cc.astype(float), rr.astype(float), gw)
    rad = flagellum_halfwidth_px + margin_px  # the core is the head shrunk by about this
    a = np.sqrt(max(l1, 0.0)) * 2.0 + rad
    b = np.sqrt(max(l2, 0.0)) * 2.0 + rad
    has_front = front_xy_px is not None
    fx, fy = ((float(front_xy_px[0]) - c0, float(front_xy_px[1]) - r0) if has_front
              else (0.0, 0.0))
    fixed = semi_axes_px is not None
    if fixed:
        a, b = float(semi_axes_px[0]), float(semi_axes_px[1])
    x, y, a, b, ang = _window_moments_nb(np.ascontiguousarray(g, dtype=np.float32), x, y,
                                         a, b, ang, float(blur_sigma_px), int(n_iter), fx, fy,
                                         has_front, fixed)
    return HeadEllipse(x_px=float(x + c0), y_px=float(y + r0), semi_major_px=float(a),
                       semi_minor_px=float(b), angle_rad=float(ang),
                       area_px=int(sizes[k]))


def estimate_tether(
    head_um: np.ndarray,
    axis: np.ndarray,
    *,
    default_offset_um: float,
    min_turn_rad: float = 0.35,
) -> tuple[np.ndarray, float]:
    """Least-squares tether point from head centres and body axes.

    Solves h_t = P + d u_t over the frames (unknowns P (2,) and d), i.e. the head turns
    rigidly about P at distance d. When the axis turns less than ``min_turn_rad`` over the
    recording, d is not identifiable; then d = ``default_offset_um`` (the tether is at the
    head's front end) and P = mean(h_t − d u_t).

    Parameters
    ----------
    head_um : ndarray, shape (T, 2), µm
        Head centres (NaN rows are skipped).
    axis : ndarray, shape (T, 2)
        Unit vectors from the head centre toward the neck.
    default_offset_um : float
        d used when the rotation is too small.
    min_turn_rad : float
        Range of body-axis angles below which d is fixed.

    Returns
    -------
    tether_um : ndarray, shape (2,), µm
    offset_um : float
        The distance d (signed: positive when the tether is behind the head centre,
        opposite the flagellum).
    """
    h = np.asarray(head_um, float)
    u = np.asarray(axis, float)
    ok = np.isfinite(h).all(1) & np.isfinite(u).all(1)
    h, u = h[ok], u[ok]
    if len(h) == 0:
        return np.full(2, np.nan), float("nan")
    ang = np.unwrap(np.arctan2(u[:, 1], u[:, 0]))
    if len(h) >= 3 and np.ptp(ang) >= min_turn_rad:
        # rows: Px + d ux = hx and Py + d uy = hy
        n = len(h)
        A = np.zeros((2 * n, 3))
        A[0::2, 0] = 1.0
        A[1::2, 1] = 1.0
        A[0::2, 2] = u[:, 0]
        A[1::2, 2] = u[:, 1]
        rhs = h.reshape(-1)
        sol, *_ = np.linalg.lstsq(A, rhs, rcond=None)
        return sol[:2], float(sol[2])
    d = float(default_offset_um)
    p = (h - d * u).mean(axis=0)
    return p, d
