"""The few image operations of the background model, in NumPy, equal to the bit to the
``scipy.ndimage`` calls they replace.

Importing ``scipy.ndimage`` takes about half a second (SciPy 1.17 rewrites the docstring
of every function it exports at import), longer than the background model itself: the
tracker's common path uses these instead, and ``scipy.ndimage`` only on rare paths.

* :func:`grey_opening` — ``ndi.grey_opening(a, size=k)`` (``'reflect'`` edges): a minimum
  filter then a maximum filter over k × k windows. Under ``'reflect'`` the values a window
  reaches beyond the edge are values inside its own clipped window, so the windows are
  clipped (no rounding: min and max are exact).
* :func:`gaussian_filter` — ``ndi.gaussian_filter(a, sigma)`` of a float32 image
  (truncate 4, ``'reflect'``): along axis 0, then along axis 1, each pass summed in
  float64 as ``correlate1d`` sums a symmetric kernel (the centre tap, then the outermost
  pair of taps inward) and rounded to float32.
* :func:`zoom_linear` — ``ndi.zoom(a, z, order=1, grid_mode=True, mode="nearest")`` of a
  float32 image: output pixel k samples the input at ``(k + 0.5) · n_in / n_out − 0.5``,
  with the weights ``1 − t`` and ``1 − (1 − t)`` of linear interpolation (t the fraction
  of the position) and the neighbours' indices clamped to the image, each product
  ``value · w_row · w_column`` summed over the 2 × 2 neighbours (last axis fastest) in
  float64, then rounded to float32.
* :func:`dilate_cross` — ``ndi.binary_dilation(m, structure=cross, iterations=k)``: k
  steps of the 4-neighbour dilation, nothing entering from beyond the edge.

Each has a test against ``scipy.ndimage`` (``tests/tracking/test_morphology.py``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["grey_opening", "grey_closing", "gaussian_filter", "zoom_linear", "dilate_cross",
           "gaussian_weights"]


def _window_extreme(a: np.ndarray, size: int, axis: int, fn) -> np.ndarray:
    """``fn`` (np.minimum or np.maximum) over windows of ``size`` centred on each element
    along ``axis``, clipped at the edges."""
    r = size // 2
    out = a.copy()
    n = a.shape[axis]
    for k in range(1, r + 1):
        if k >= n:
            break
        lo = [slice(None)] * a.ndim
        hi = [slice(None)] * a.ndim
        lo[axis], hi[axis] = slice(0, n - k), slice(k, n)
        fn(out[tuple(lo)], a[tuple(hi)], out=out[tuple(lo)])  # the neighbour k after
        fn(out[tuple(hi)], a[tuple(lo)], out=out[tuple(hi)])  # the neighbour k before
    return out


def _min_filter(a: np.ndarray, size: int) -> np.ndarray:
    return _window_extreme(_window_extreme(a, size, 0, np.minimum), size, 1, np.minimum)


def _max_filter(a: np.ndarray, size: int) -> np.ndarray:
    return _window_extreme(_window_extreme(a, size, 0, np.maximum), size, 1, np.maximum)


def grey_opening(a: np.ndarray, size: int) -> np.ndarray:
    """Grey opening of a finite 2D image over ``size`` × ``size`` windows (odd ``size``),
    equal to ``scipy.ndimage.grey_opening(a, size=size)``."""
    return _max_filter(_min_filter(np.asarray(a), int(size)), int(size))


def grey_closing(a: np.ndarray, size: int) -> np.ndarray:
    """Grey closing (maximum, then minimum filter), equal to
    ``scipy.ndimage.grey_closing(a, size=size)`` (odd ``size``, finite values)."""
    return _min_filter(_max_filter(np.asarray(a), int(size)), int(size))


def gaussian_weights(sigma_px: float, truncate: float) -> np.ndarray:
    """``scipy.ndimage.gaussian_filter``'s kernel: radius round(truncate·σ), sum 1."""
    radius = int(truncate * float(sigma_px) + 0.5)
    x = np.arange(-radius, radius + 1)
    phi = np.exp(-0.5 / (sigma_px * sigma_px) * x**2)
    return phi / phi.sum()


def _reflect_pad(a: np.ndarray, r: int, axis: int) -> np.ndarray:
    """``a`` extended by ``r`` along ``axis`` under 'reflect' (d c b a | a b c d)."""
    n = a.shape[axis]
    k = np.arange(-r, n + r)
    m = k % (2 * n)
    idx = np.where(m >= n, 2 * n - 1 - m, m)
    return np.take(a, idx, axis=axis)


def _correlate_symmetric(a: np.ndarray, w: np.ndarray, axis: int) -> np.ndarray:
    """One pass of a symmetric kernel along ``axis``, float64 sums rounded to float32."""
    r = len(w) // 2
    n = a.shape[axis]
    p = _reflect_pad(a.astype(np.float64), r, axis)

    def part(k):
        s = [slice(None)] * a.ndim
        s[axis] = slice(r + k, r + k + n)
        return p[tuple(s)]

    acc = part(0) * w[r]
    for k in range(r, 0, -1):  # the outermost pair of taps first, as correlate1d sums
        acc += (part(-k) + part(k)) * w[r - k]
    return acc.astype(np.float32)


def gaussian_filter(a: np.ndarray, sigma_px: float, *, truncate: float = 4.0) -> np.ndarray:
    """Gaussian smoothing of a float32 2D image, equal to
    ``scipy.ndimage.gaussian_filter(a, sigma_px, truncate=truncate)``."""
    w = gaussian_weights(float(sigma_px), float(truncate))
    out = np.asarray(a, dtype=np.float32)
    for axis in range(out.ndim):
        out = _correlate_symmetric(out, w, axis)
    return out


def _linear_taps(n_in: int, n_out: int):
    """Per output index along one axis: the two input indices (clamped to the image:
    'nearest') and the two weights of linear interpolation. The sample position is not
    clamped: within half a pixel of the edge both indices are the edge pixel, with the
    weights the position gives (as ``ndi.zoom`` computes them)."""
    zoom = n_in / n_out if n_out else 1.0
    cc = (np.arange(n_out, dtype=np.float64) + 0.5) * zoom - 0.5  # in [-0.5, n_in - 0.5)
    start = np.floor(cc).astype(np.int64)
    w0 = 1.0 - (cc - start)
    w1 = 1.0 - w0
    first = np.clip(start, 0, n_in - 1)
    second = np.clip(start + 1, 0, n_in - 1)
    return first, second, w0, w1


def zoom_linear(a: np.ndarray, zoom: tuple[float, float]) -> np.ndarray:
    """Linear (order 1) zoom of a finite float32 2D image, equal to
    ``scipy.ndimage.zoom(a, zoom, order=1, grid_mode=True, mode="nearest")``."""
    a = np.asarray(a, dtype=np.float32)
    shape = tuple(int(round(n * z)) for n, z in zip(a.shape, zoom, strict=True))
    r0, r1, wr0, wr1 = _linear_taps(a.shape[0], shape[0])
    c0, c1, wc0, wc1 = _linear_taps(a.shape[1], shape[1])
    v = a.astype(np.float64)
    wr0, wr1 = wr0[:, None], wr1[:, None]
    t = 0.0 + v[r0][:, c0] * wr0 * wc0
    t += v[r0][:, c1] * wr0 * wc1
    t += v[r1][:, c0] * wr1 * wc0
    t += v[r1][:, c1] * wr1 * wc1
    return t.astype(np.float32)


def dilate_cross(mask: np.ndarray, iterations: int) -> np.ndarray:
    """``iterations`` steps of the 4-neighbour (cross) dilation of a 2D bool mask, nothing
    entering from beyond its edge: ``scipy.ndimage.binary_dilation(mask,
    structure=generate_binary_structure(2, 1), iterations=iterations)``."""
    m = np.asarray(mask, dtype=bool)
    for _ in range(int(iterations)):
        d = m.copy()
        d[1:] |= m[:-1]
        d[:-1] |= m[1:]
        d[:, 1:] |= m[:, :-1]
        d[:, :-1] |= m[:, 1:]
        m = d
    return m
