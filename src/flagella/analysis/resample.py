"""Arclength resampling of tracked midlines (Methods, "Flagellar curvature"; Suppl. Fig. 1)."""

from __future__ import annotations

from typing import Literal

import numba
import numpy as np

from flagella.errors import ParameterError

__all__ = ["resample_at_arclengths", "resample_midlines", "tracked_lengths"]


@numba.njit(cache=True)
def _lengths_kernel(mid, lengths):  # pragma: no cover - compiled
    for t in range(mid.shape[0]):
        total = 0.0
        px = np.nan
        py = np.nan
        found = False
        for i in range(mid.shape[1]):
            x = mid[t, i, 0]
            y = mid[t, i, 1]
            if np.isfinite(x) and np.isfinite(y):
                if found:
                    total += np.hypot(x - px, y - py)
                px = x
                py = y
                found = True
        lengths[t] = total if found else np.nan


@numba.njit(cache=True)
def _natural_spline_m(u, v, m, work):  # pragma: no cover - compiled
    """Second derivatives of the natural cubic spline through (u[:m], v[:m]) (Thomas)."""
    # work: (3, n) scratch; returns M in work[2]
    c = work[0]
    d = work[1]
    M = work[2]
    M[0] = 0.0
    M[m - 1] = 0.0
    if m < 3:
        for i in range(m):
            M[i] = 0.0
        return
    # system for i = 1 .. m-2
    for i in range(1, m - 1):
        h0 = u[i] - u[i - 1]
        h1 = u[i + 1] - u[i]
        a_ = h0 / 6.0
        b_ = (h0 + h1) / 3.0
        c_ = h1 / 6.0
        r = (v[i + 1] - v[i]) / h1 - (v[i] - v[i - 1]) / h0
        if i == 1:
            c[i] = c_ / b_
            d[i] = r / b_
        else:
            den = b_ - a_ * c[i - 1]
            c[i] = c_ / den
            d[i] = (r - a_ * d[i - 1]) / den
    M[m - 2] = d[m - 2]
    for i in range(m - 3, 0, -1):
        M[i] = d[i] - c[i] * M[i + 1]


#: Sub-points per interval for the arclength of the spline: its length is the length of
#: the polygon through them, whose deficit (h²C²/24 per unit length for points h apart) is
#: _SUB² times smaller than that of the chords through the tracked points.
_SUB = 4


@numba.njit(cache=True)
def _spline_point(j, w, h, xs, ys, wx, wy):  # pragma: no cover - compiled
    """Point of the natural spline on interval j at fraction w (chord parameter)."""
    x = xs[j] + w * (xs[j + 1] - xs[j])
    y = ys[j] + w * (ys[j + 1] - ys[j])
    # cubic correction of the natural spline: -(h^2/6) w (1-w) [(2-w) M_j + (1+w) M_j+1]
    f = -h * h / 6.0 * w * (1.0 - w)
    x += f * ((2.0 - w) * wx[2, j] + (1.0 + w) * wx[2, j + 1])
    y += f * ((2.0 - w) * wy[2, j] + (1.0 + w) * wy[2, j + 1])
    return x, y


@numba.njit(cache=True)
def _resample_kernel(mid, s_out, out, cubic, lengths_out):  # pragma: no cover - compiled
    """Points at arclengths ``s_out`` of each frame; ``lengths_out`` the frame's length.

    Cubic: a natural spline in the chord parameter, the arclength that of the spline
    (the polygon through _SUB sub-points per interval); linear: the chords themselves."""
    n_t, n_p = mid.shape[0], mid.shape[1]
    n_out = out.shape[1]
    xs = np.empty(n_p)
    ys = np.empty(n_p)
    cum = np.empty(n_p)
    wx = np.zeros((3, n_p))
    wy = np.zeros((3, n_p))
    arc = np.empty(max(n_p - 1, 1) * _SUB + 1)
    for t in range(n_t):
        m = 0
        for i in range(n_p):
            x = mid[t, i, 0]
            y = mid[t, i, 1]
            if np.isfinite(x) and np.isfinite(y):
                if m > 0 and x == xs[m - 1] and y == ys[m - 1]:
                    continue  # duplicate point: zero-length chord
                xs[m] = x
                ys[m] = y
                m += 1
        lengths_out[t] = np.nan
        if m == 0:
            continue
        if m == 1:
            out[t, 0, 0] = xs[0]
            out[t, 0, 1] = ys[0]
            lengths_out[t] = 0.0
            continue
        cum[0] = 0.0
        for i in range(1, m):
            cum[i] = cum[i - 1] + np.hypot(xs[i] - xs[i - 1], ys[i] - ys[i - 1])
        if not (cubic and m >= 3):
            lengths_out[t] = cum[m - 1]
            j = 0
            for q in range(n_out):
                s = s_out[q]
                if s > cum[m - 1] + 1e-9:
                    break
                while j < m - 2 and cum[j + 1] < s:
                    j += 1
                h = cum[j + 1] - cum[j]
                w = min((s - cum[j]) / h, 1.0) if h > 0 else 0.0
                out[t, q, 0] = xs[j] + w * (xs[j + 1] - xs[j])
                out[t, q, 1] = ys[j] + w * (ys[j + 1] - ys[j])
            continue
        _natural_spline_m(cum, xs, m, wx)
        _natural_spline_m(cum, ys, m, wy)
        arc[0] = 0.0
        px = xs[0]
        py = ys[0]
        k = 1
        for j in range(m - 1):
            h = cum[j + 1] - cum[j]
            for q in range(1, _SUB + 1):
                x, y = _spline_point(j, q / _SUB, h, xs, ys, wx, wy)
                arc[k] = arc[k - 1] + np.hypot(x - px, y - py)
                px = x
                py = y
                k += 1
        n_sub = k
        lengths_out[t] = arc[n_sub - 1]
        i = 0
        for q in range(n_out):
            s = s_out[q]
            if s > arc[n_sub - 1] + 1e-9:
                break
            while i < n_sub - 2 and arc[i + 1] < s:
                i += 1
            da = arc[i + 1] - arc[i]
            frac = min((s - arc[i]) / da, 1.0) if da > 0 else 0.0
            g = (i + frac) / _SUB
            j = min(int(g), m - 2)
            x, y = _spline_point(j, g - j, cum[j + 1] - cum[j], xs, ys, wx, wy)
            out[t, q, 0] = x
            out[t, q, 1] = y


def tracked_lengths(midlines_um: np.ndarray) -> np.ndarray:
    """Polygonal length of the tracked points of each frame.

    Parameters
    ----------
    midlines_um : ndarray, shape (T, N, 2), µm

    Returns
    -------
    ndarray, shape (T,), µm
        NaN for frames without any tracked point.
    """
    mid = np.ascontiguousarray(midlines_um, dtype=np.float64)
    if mid.ndim != 3 or mid.shape[2] != 2:
        raise ParameterError(f"midlines must have shape (T, N, 2), got {mid.shape}")
    lengths = np.empty(mid.shape[0])
    _lengths_kernel(mid, lengths)
    return lengths


def resample_midlines(
    midlines_um: np.ndarray, *, ds_um: float = 0.9, method: Literal["cubic", "linear"] = "cubic",
    extra_s_um: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Resample each midline every ``ds_um`` along its arclength.

    Arclength is measured from the first tracked point of each frame along the curve
    through the tracked points (untracked points in between are skipped), as in Suppl.
    Fig. 1: the natural cubic spline's own arclength (the polygon through 4 sub-points per
    interval) for ``"cubic"``, the chords for ``"linear"``. Beyond a frame's tracked length
    the output is NaN. The chords through the tracked points would underestimate the
    arclength by about L·h²C²/24 (h the point spacing): 0.07 µm at the tip of the
    simulator's default beat tracked every 0.9 µm, growing along s, and varying with the
    beat, so that resampled points slid along the flagellum and put a tangential velocity
    into the torque balance (−7 % in its rotation).

    Parameters
    ----------
    midlines_um : ndarray, shape (T, N, 2), µm
        Head first; NaN for untracked points.
    ds_um : float
        Arclength step in µm.
    method : {"cubic", "linear"}
        Interpolation between tracked points: a natural cubic spline parametrised by
        chord length (default; exact to O(h⁴) on smooth midlines, so that curvature is
        not biased by the polygon's corners) or straight segments.

    Returns
    -------
    points : ndarray, shape (T, M, 2), µm
    s_um : ndarray, shape (M,), µm
        Arclength of each output point, ``s_um[j] = j * ds_um``.
    lengths_um : ndarray, shape (T,), µm
        Tracked length of each frame along the interpolating curve (NaN when no point is
        tracked).

    With ``extra_s_um`` (increasing arclengths, µm), the points there are computed in the
    same pass and returned as a fourth array, shape (T, len(extra_s_um), 2).

    Examples
    --------
    >>> import numpy as np
    >>> line = np.stack([np.linspace(0, 9, 4), np.zeros(4)], axis=1)[None]
    >>> pts, s, L = resample_midlines(line, ds_um=1.5)
    >>> s.tolist(), float(L[0])
    ([0.0, 1.5, 3.0, 4.5, 6.0, 7.5, 9.0], 9.0)
    """
    if not (np.isfinite(ds_um) and ds_um > 0):
        raise ParameterError(f"ds_um must be > 0, got {ds_um}")
    if method not in ("cubic", "linear"):
        raise ParameterError(f"method must be 'cubic' or 'linear', got {method!r}")
    poly = tracked_lengths(midlines_um)
    longest = np.nanmax(poly, initial=0.0) if np.isfinite(poly).any() else 0.0
    # the spline is longer than the polygon by its chord deficit (< 1 %): room for it
    m = int(np.floor(1.01 * longest / ds_um + 1e-9)) + 2
    s_out = np.arange(m) * float(ds_um)
    if extra_s_um is None:
        pts, lengths = _resample(midlines_um, s_out, method)
    else:  # one pass: the kernel wants its arclengths in increasing order
        extra = np.asarray(extra_s_um, dtype=float)
        both = np.concatenate([s_out, extra])
        order = np.argsort(both, kind="stable")
        got, lengths = _resample(midlines_um, both[order], method)
        pts_all = np.empty_like(got)
        pts_all[:, order] = got
        pts, extra_pts = pts_all[:, :m], pts_all[:, m:]
    longest = np.nanmax(lengths, initial=0.0) if np.isfinite(lengths).any() else 0.0
    m = int(np.floor(longest / ds_um + 1e-9)) + 1
    if extra_s_um is None:
        return pts[:, :m], s_out[:m], lengths
    return pts[:, :m], s_out[:m], lengths, extra_pts


def _resample(midlines_um, s_out, method):
    mid = np.ascontiguousarray(midlines_um, dtype=np.float64)
    s_out = np.ascontiguousarray(s_out, dtype=np.float64)
    out = np.full((mid.shape[0], len(s_out), 2), np.nan)
    lengths = np.empty(mid.shape[0])
    _resample_kernel(mid, s_out, out, method == "cubic", lengths)
    return out, lengths


def resample_at_arclengths(midlines_um: np.ndarray, s_um: np.ndarray, *,
                           method: Literal["cubic", "linear"] = "cubic") -> np.ndarray:
    """Points of each midline at the arclengths ``s_um`` (increasing, µm, from the first
    tracked point), as :func:`resample_midlines`; NaN beyond a frame's tracked length.

    Returns
    -------
    ndarray, shape (T, len(s_um), 2), µm
    """
    return _resample(midlines_um, s_um, method)[0]
