"""The sub-pixel refinement of :mod:`flagella.tracking.refine` as one compiled call.

:func:`refine_midline` (the tracker's) does, step for step and in the same floating-point
order, what :func:`flagella.tracking.refine.refine_midline_reference` does with NumPy
between its compiled kernels: the points past the neck, the ridge passes with their robust
last fit, the tip walk, the dense curve and its neck crossing, the half-brightness tip, the
refit without the walk's points past it, and the output points every ``spacing_px``. In
one call the ~40 small array operations per frame cost no interpreter overhead (the
frame's largest cost before). ``np.linspace``, ``np.arange`` and ``np.interp`` are spelled
out as NumPy computes them, so that the result equals the reference's (``tests/tracking``).
"""

from __future__ import annotations

import numba
import numpy as np

from flagella.tracking.background import _median_nb
from flagella.tracking.refine import (
    RefinedMidline,
    _chord_nb,
    _eval_nb,
    _half_end_nb,
    _normal_nb,
    _ridge_pass_nb,
    _ridge_point,
    _walk_nb,
)

__all__ = ["refine_midline"]


@numba.njit(cache=True, nogil=True)
def _linspace_nb(stop, num):  # pragma: no cover - compiled
    """``np.linspace(0.0, stop, num)``: i · (stop / (num − 1)), the last exactly stop."""
    out = np.empty(num)
    step = stop / (num - 1)
    for i in range(num):
        out[i] = i * step
    out[num - 1] = stop
    return out


@numba.njit(cache=True, nogil=True)
def _arange_nb(start, stop, step):  # pragma: no cover - compiled
    """``np.arange(start, stop, step)`` for floats: start + i · ((start + step) − start)."""
    n = int(np.ceil((stop - start) / step))
    n = max(n, 0)
    out = np.empty(n)
    if n == 0:
        return out
    out[0] = start
    delta = (start + step) - start
    for i in range(1, n):
        out[i] = start + i * delta
    return out


@numba.njit(cache=True, nogil=True)
def _fit_nb(u, y, knot, w):  # pragma: no cover - compiled
    """:func:`flagella.tracking.refine.fit_pspline` (penalty 1e-2, length u.max()):
    (coefficients, length, intervals)."""
    length = max(np.max(u), 1e-9)
    n_int = max(1, int(np.round(length / knot)))
    return _normal_nb(u, y, w, length, n_int, 1e-2), length, n_int


@numba.njit(cache=True, nogil=True)
def _past_neck_nb(path, hx, hy, neck):  # pragma: no cover - compiled
    """Index where :func:`~flagella.tracking.refine._past_neck`'s points start, or −1."""
    n = path.shape[0]
    r_in = max(neck - 4.0, 0.0)
    d = np.empty(n)
    for i in range(n):
        d[i] = np.hypot(path[i, 0] - hx, path[i, 1] - hy)
    half = max(n // 2, 1)
    i_c = 0
    for i in range(1, half):
        if d[i] < d[i_c]:
            i_c = i
    first = -1
    count = 0
    for i in range(i_c, n):
        if d[i] >= r_in:
            count += 1
            if first < 0:
                first = i
    if count < 4 or n - first < 4:
        return -1
    return first


@numba.njit(cache=True, nogil=True)
def _ridge_passes_nb(g, pts, knot, halfwidth, noise, n_passes, end_cap):  # pragma: no cover
    """:func:`~flagella.tracking.refine._ridge_passes`: (ok, coefficients, length,
    intervals, ridge points)."""
    ones = np.ones(pts.shape[0])
    coefs, length, n_int = _fit_nb(_chord_nb(pts), pts, knot, ones)
    q = pts
    have_prev = False
    p_coefs, p_length, p_int = coefs, length, n_int
    for it in range(n_passes):
        hw = halfwidth if it == 0 else min(halfwidth, 1.5)
        q_all, amp = _ridge_pass_nb(g, coefs, length, n_int, 0.5, hw, 4)
        m = amp.shape[0]
        ok = np.empty(m, np.bool_)
        n_ok = 0
        for j in range(m):
            ok[j] = (np.isfinite(amp[j]) and amp[j] > 0.5 * noise
                     and not j * 0.5 > length - end_cap)
            if ok[j]:
                n_ok += 1
        if n_ok < 4:
            return False, coefs, length, n_int, q
        q = np.empty((n_ok, 2))
        k = 0
        for j in range(m):
            if ok[j]:
                q[k, 0] = q_all[j, 0]
                q[k, 1] = q_all[j, 1]
                k += 1
        uq = _chord_nb(q)
        w = np.ones(n_ok)
        if it == n_passes - 1 and have_prev:
            # robust (Tukey) weights from the distance to the previous pass's curve
            uu = uq * (p_length / max(uq[n_ok - 1], 1e-12))
            on_prev = _eval_nb(p_coefs, p_length, p_int, uu, 0)
            dist = np.empty(n_ok)
            for j in range(n_ok):
                dist[j] = np.hypot(q[j, 0] - on_prev[j, 0], q[j, 1] - on_prev[j, 1])
            scratch = dist.copy()
            scale = max(1.4826 * _median_nb(scratch, n_ok), 0.05)
            c = 4.685 * scale
            for j in range(n_ok):
                x = min(max(abs(dist[j]) / c, 0.0), 1.0)
                w[j] = (1 - x * x) ** 2 + 1e-6
        have_prev = True
        p_coefs, p_length, p_int = coefs, length, n_int
        coefs, length, n_int = _fit_nb(uq, q, knot, w)
    return True, coefs, length, n_int, q


@numba.njit(cache=True, nogil=True)
def _dense_nb(coefs, length, n_int, hx, hy, neck):  # pragma: no cover - compiled
    """:func:`~flagella.tracking.refine._dense`: (ok, u, points, arclength, s at neck)."""
    u = _linspace_nb(length, max(int(length / 0.5), 8))
    p = _eval_nb(coefs, length, n_int, u, 0)
    s = _chord_nb(p)
    n = u.shape[0]
    j = -1
    r_prev = 0.0
    r_j = 0.0
    for i in range(n):
        r = np.hypot(p[i, 0] - hx, p[i, 1] - hy)
        if r >= neck:
            j = i
            r_j = r
            break
        r_prev = r
    if j < 0:
        return False, u, p, s, 0.0
    s0 = 0.0
    if j > 0:
        f = (neck - r_prev) / max(r_j - r_prev, 1e-12)
        s0 = s[j - 1] + f * (s[j] - s[j - 1])
    return True, u, p, s, s0


@numba.njit(cache=True, nogil=True)
def _amplitudes_nb(g, coefs, length, n_int, u, p):  # pragma: no cover - compiled
    """Ridge brightness along the curve (normal search ±1.5 px, 2 iterations; 0 where
    there is no ridge), as ``ridge_offsets`` on the curve's points and normals."""
    d = _eval_nb(coefs, length, n_int, u, 1)
    n = u.shape[0]
    amp = np.empty(n)
    for i in range(n):
        nd = max(np.hypot(d[i, 0], d[i, 1]), 1e-12)
        tx = d[i, 0] / nd
        ty = d[i, 1] / nd
        _, a = _ridge_point(g, p[i, 0], p[i, 1], -ty, tx, 1.5, 2)
        amp[i] = a if np.isfinite(a) else 0.0
    return amp


@numba.njit(cache=True, nogil=True)
def _walk_tip_nb(g, coefs, length, n_int, q, knot, halfwidth, threshold):  # pragma: no cover
    """:func:`~flagella.tracking.refine._walk_tip`: (coefficients, length, intervals,
    points, length walked)."""
    end = np.array([length])
    e = _eval_nb(coefs, length, n_int, end, 0)
    dv = _eval_nb(coefs, length, n_int, end, 1)
    nd = max(np.hypot(dv[0, 0], dv[0, 1]), 1e-12)
    walk, _ = _walk_nb(g, e[0, 0], e[0, 1], dv[0, 0] / nd, dv[0, 1] / nd,
                       min(halfwidth, 2.0), threshold, 1.0, 2, 200)
    k = walk.shape[0]
    if k == 0:
        return coefs, length, n_int, q, 0.0
    line = np.empty((k + 1, 2))
    line[0] = e[0]
    line[1:] = walk
    extended = _chord_nb(line)[k]
    q2 = np.empty((q.shape[0] + k, 2))
    q2[: q.shape[0]] = q
    q2[q.shape[0]:] = walk
    coefs, length, n_int = _fit_nb(_chord_nb(q2), q2, knot, np.ones(q2.shape[0]))
    return coefs, length, n_int, q2, extended


@numba.njit(cache=True, nogil=True)
def _refine_nb(g, path, hx, hy, neck, knot, halfwidth, noise, spacing, extend_tip, tip_snr,
               n_passes, end_cap):  # pragma: no cover - compiled
    empty = np.empty((0, 2))
    start = _past_neck_nb(path, hx, hy, neck)
    if start < 0:
        return False, empty, 0.0, np.empty(0), 0.0
    pts = np.ascontiguousarray(path[start:])
    ok, coefs, length, n_int, q = _ridge_passes_nb(g, pts, knot, halfwidth, noise, n_passes,
                                                   end_cap)
    if not ok:
        return False, empty, 0.0, np.empty(0), 0.0
    extended = 0.0
    s_skel = _chord_nb(_eval_nb(coefs, length, n_int, _linspace_nb(length, 64), 0))[63]
    if extend_tip:
        coefs, length, n_int, q, extended = _walk_tip_nb(g, coefs, length, n_int, q, knot,
                                                         halfwidth, tip_snr * noise)
    ok, u_d, p_d, s_d, s0 = _dense_nb(coefs, length, n_int, hx, hy, neck)
    if not ok:
        return False, empty, 0.0, np.empty(0), 0.0
    amp_d = _amplitudes_nb(g, coefs, length, n_int, u_d, p_d)
    s_end = s_d[s_d.shape[0] - 1]
    if extend_tip:
        s_end = _half_end_nb(s_d, amp_d, s0, s_skel)
        # refit without the walk's points past the end (noise there bends the spline),
        # keeping the end at the same curve parameter
        u_end = np.interp(s_end, s_d, u_d)
        cq = _chord_nb(q)
        n_keep = 0
        for i in range(cq.shape[0]):
            if cq[i] <= u_end + 1.0:
                n_keep += 1
        if 4 <= n_keep < q.shape[0]:
            s_amp = s_d
            a_amp = amp_d
            qk = np.empty((n_keep, 2))
            k = 0
            for i in range(cq.shape[0]):
                if cq[i] <= u_end + 1.0:
                    qk[k] = q[i]
                    k += 1
            q = qk
            coefs, length, n_int = _fit_nb(_chord_nb(q), q, knot, np.ones(n_keep))
            ok, u_d, p_d, s_d, s0 = _dense_nb(coefs, length, n_int, hx, hy, neck)
            if not ok:
                return False, empty, 0.0, np.empty(0), 0.0
            s_end = np.interp(min(u_end, u_d[u_d.shape[0] - 1]), u_d, s_d)
            amp_d = np.interp(s_d, s_amp, a_amp)
    if s_end - s0 < 3 * spacing:
        return False, empty, 0.0, np.empty(0), 0.0
    s_out = _arange_nb(s0, s_end + 1e-9, spacing)
    if s_end - s_out[s_out.shape[0] - 1] >= 0.25 * spacing:
        s2 = np.empty(s_out.shape[0] + 1)
        s2[:-1] = s_out
        s2[-1] = s_end  # the tip itself (a shorter last step)
        s_out = s2
    u_out = np.interp(s_out, s_d, u_d)
    pts_out = _eval_nb(coefs, length, n_int, u_out, 0)
    amp_out = np.interp(s_out, s_d, amp_d)
    return True, pts_out, s_out[s_out.shape[0] - 1] - s_out[0], amp_out, extended


def refine_midline(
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
    """Refine an ordered pixel path (head → tip) into a sub-pixel midline, in one compiled
    call: what :func:`flagella.tracking.refine.refine_midline_reference` computes step by
    step (tested equal to the bit); its parameters and result.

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
    knot_spacing_px, halfwidth_px, noise_sigma, spacing_px, extend_tip, tip_snr,
    n_passes, end_cap_px
        See :func:`~flagella.tracking.refine.refine_midline_reference`.

    Returns
    -------
    RefinedMidline or None
        None when the path is too short to refine.
    """
    ok, pts, length, amp, ext = _refine_nb(
        np.ascontiguousarray(g, dtype=np.float32),
        np.ascontiguousarray(path_xy, dtype=np.float64), float(head_xy[0]),
        float(head_xy[1]), float(neck_radius_px), float(knot_spacing_px),
        float(halfwidth_px), float(noise_sigma), float(spacing_px), bool(extend_tip),
        float(tip_snr), int(n_passes), float(end_cap_px))
    if not ok:
        return None
    return RefinedMidline(points_xy=pts, length_px=float(length), amplitude=amp,
                          tip_extended_px=float(ext))
