"""Background estimation, flat-field correction and the noise level of the foreground.

The background of a tethered-cell recording has three parts: static scatter and
illumination (smooth, uneven), static debris (small, bright in dark-field), and the cell.
A temporal median of frames sampled across the recording removes the beating flagellum
but keeps debris *and* a head that rotates little; a spatial grey opening removes the
head but also debris. :func:`estimate_background` outlines the cell in every sampled
frame and takes, per pixel, the median over the frames in which the cell is not there;
only where it is nearly always there (fewer than max(8, 15 %) clean frames) does it take
the spatial estimate.

The flat field is the spatial background normalised to mean 1: in dark-field the scattered
background light is proportional to the illumination, so ``(frame − B) / flat`` has a
uniform response to the cell (exact for :mod:`flagella.synthetic.microscope`).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numba
import numpy as np

from flagella.errors import TrackingError
from flagella.tracking import morphology
from flagella.tracking.threshold import label_regions

__all__ = ["Background", "estimate_background", "robust_sigma", "sample_indices"]


@numba.njit(cache=True, nogil=True)
def _select_nb(a, n, k):  # pragma: no cover - compiled
    """Reorder ``a[:n]`` so that ``a[k]`` is its k-th smallest value, with nothing larger
    before it and nothing smaller after it (Hoare's quickselect, median-of-three pivot)."""
    lo = 0
    hi = n - 1
    while hi > lo:
        mid = (lo + hi) // 2
        # median of three into a[mid]; a[lo] <= a[mid] <= a[hi]
        if a[mid] < a[lo]:
            a[mid], a[lo] = a[lo], a[mid]
        if a[hi] < a[lo]:
            a[hi], a[lo] = a[lo], a[hi]
        if a[hi] < a[mid]:
            a[hi], a[mid] = a[mid], a[hi]
        pivot = a[mid]
        i = lo
        j = hi
        while i <= j:
            while a[i] < pivot:
                i += 1
            while pivot < a[j]:
                j -= 1
            if i <= j:
                a[i], a[j] = a[j], a[i]
                i += 1
                j -= 1
        if k <= j:
            hi = j
        elif k >= i:
            lo = i
        else:
            return


@numba.njit(cache=True, nogil=True)
def _median_nb(a, n):  # pragma: no cover - compiled
    """Median of ``a[:n]`` (reordered in place) as ``np.median`` computes it: the middle
    value, or the mean of the two middle ones in ``a``'s own precision."""
    k = n // 2
    _select_nb(a, n, k)
    if n % 2:
        return a[k]
    low = a[0]
    for i in range(1, k):
        if a[i] > low:
            low = a[i]
    return (low + a[k]) / 2


@numba.njit(cache=True, nogil=True)
def _robust_sigma_nb(x):  # pragma: no cover - compiled
    buf = np.empty(x.size)
    n = 0
    for v in x.ravel():
        if np.isfinite(v):
            buf[n] = v
            n += 1
    if n == 0:
        return np.nan
    med = _median_nb(buf, n)
    for i in range(n):
        buf[i] = abs(buf[i] - med)
    return 1.4826 * _median_nb(buf, n)


def robust_sigma(x: np.ndarray) -> float:
    """Standard deviation from the median absolute deviation (1.4826 · MAD) of the finite
    values of ``x`` (compiled; equal to ``1.4826 * np.median(np.abs(x - np.median(x)))``
    in float64)."""
    x = np.asarray(x)
    if not (np.issubdtype(x.dtype, np.floating) or np.issubdtype(x.dtype, np.integer)):
        x = x.astype(np.float64)
    return float(_robust_sigma_nb(x))


def sample_indices(n_frames: int, k: int) -> np.ndarray:
    """``k`` frame indices spread evenly over ``0..n_frames-1`` (all when fewer)."""
    k = min(int(k), int(n_frames))
    return np.unique(np.linspace(0, n_frames - 1, k).round().astype(np.int64))


@lru_cache(maxsize=16)
def _gaussian_weights(sigma_px: float, truncate: float) -> np.ndarray:
    """``scipy.ndimage.gaussian_filter``'s kernel: radius round(truncate·σ), sum 1."""
    w = morphology.gaussian_weights(sigma_px, truncate)
    w.setflags(write=False)
    return w


@numba.njit(cache=True, nogil=True)
def _reflect_index(n, radius):  # pragma: no cover - compiled
    """Source index of positions -radius..n-1+radius under 'reflect' (d c b a | a b c d)."""
    out = np.empty(n + 2 * radius, np.int64)
    for k in range(n + 2 * radius):
        m = (k - radius) % (2 * n)
        out[k] = 2 * n - 1 - m if m >= n else m
    return out


@numba.njit(cache=True, nogil=True)
def _smoothed_fg_nb(raw, image, inv_flat, use_flat, negate, r0, c0, w):  # pragma: no cover
    """Compiled twin of :meth:`Background.smoothed_foreground_reference`.

    The foreground in float32 as NumPy computes it, then the separable Gaussian along
    axis 0 and along axis 1, each pass summed in float64 and rounded to float32 as
    ``scipy.ndimage.correlate1d`` does (symmetric kernel, 'reflect' edges): the result is
    the reference's to the bit. Both passes run row by row (the axis-1 pass of row i
    needs only row i of the axis-0 pass), with the tap loop outside the pixel loop.
    """
    h, wd = raw.shape
    rad = w.shape[0] // 2
    fg = np.empty((h, wd))  # float32 values, held as float64 (correlate1d's line buffer)
    for i in range(h):
        src = raw[i]
        im = image[r0 + i, c0:c0 + wd]
        fl = inv_flat[r0 + i, c0:c0 + wd] if use_flat else im
        row = fg[i]
        for j in range(wd):
            v = np.float32(src[j]) - im[j]
            if use_flat:
                v = v * fl[j]
            if negate:
                v = -v
            row[j] = v
    ri = _reflect_index(h, rad)
    ci = _reflect_index(wd, rad)
    out = np.empty((h, wd), np.float32)
    line = np.empty(wd + 2 * rad)
    acc = np.empty(wd)
    w0 = w[rad]
    for i in range(h):
        f0 = fg[i]
        for j in range(wd):
            acc[j] = f0[j] * w0
        for k in range(rad, 0, -1):
            fa = fg[ri[i + rad - k]]
            fb = fg[ri[i + rad + k]]
            wk = w[rad - k]
            for j in range(wd):
                acc[j] += (fa[j] + fb[j]) * wk
        for k in range(wd + 2 * rad):  # axis-0 result rounded to float32, reflected
            line[k] = np.float32(acc[ci[k]])
        for j in range(wd):
            acc[j] = line[j + rad] * w0
        for k in range(rad, 0, -1):
            wk = w[rad - k]
            la = line[rad - k:rad - k + wd]
            lb = line[rad + k:rad + k + wd]
            for j in range(wd):
                acc[j] += (la[j] + lb[j]) * wk
        o = out[i]
        for j in range(wd):
            o[j] = acc[j]
    return out


@dataclass(frozen=True)
class Background:
    """A recording's background model.

    Attributes
    ----------
    image : ndarray, shape (H, W), float32
        Background in the camera's units.
    inv_flat : ndarray, shape (H, W), float32, or None
        Reciprocal of the flat field (mean 1); None when flat-fielding is off.
    noise_sigma : float
        Robust σ of the smoothed foreground in background regions (threshold unit).
    smooth_sigma_px : float
        Gaussian pre-smoothing used for ``noise_sigma``, px.
    invert : bool
        True for dark cells on a bright background (the foreground is negated).
    saturation_level : float
        The largest value the pixel type holds (saturation).
    """

    image: np.ndarray
    inv_flat: np.ndarray | None
    noise_sigma: float
    smooth_sigma_px: float
    invert: bool
    saturation_level: float

    def foreground(self, roi: np.ndarray, r0: int = 0, c0: int = 0) -> np.ndarray:
        """Background-subtracted, flat-fielded frame region, cell positive.

        Parameters
        ----------
        roi : ndarray, shape (h, w)
            Raw pixels of the frame region whose top-left pixel is (r0, c0).

        Returns
        -------
        ndarray, shape (h, w), float32
        """
        h, w = roi.shape
        fg = roi.astype(np.float32)
        fg -= self.image[r0:r0 + h, c0:c0 + w]
        if self.inv_flat is not None:
            fg *= self.inv_flat[r0:r0 + h, c0:c0 + w]
        if self.invert:
            np.negative(fg, out=fg)
        return fg

    def smoothed_foreground(self, roi: np.ndarray, r0: int = 0, c0: int = 0) -> np.ndarray:
        """:meth:`foreground` smoothed with the matched Gaussian (float32), compiled: one
        pass over the region, no float copy of anything larger (equal to
        :meth:`smoothed_foreground_reference` to float32 rounding)."""
        if (roi.ndim != 2 or roi.size == 0 or not self.smooth_sigma_px > 0
                or self.image.dtype != np.float32
                or (self.inv_flat is not None and self.inv_flat.dtype != np.float32)):
            return self.smoothed_foreground_reference(roi, r0, c0)
        w = _gaussian_weights(float(self.smooth_sigma_px), 3.0)
        flat = self.inv_flat if self.inv_flat is not None else self.image
        return _smoothed_fg_nb(np.ascontiguousarray(roi), self.image, flat,
                               self.inv_flat is not None, bool(self.invert), int(r0), int(c0),
                               w)

    def smoothed_foreground_reference(self, roi: np.ndarray, r0: int = 0,
                                      c0: int = 0) -> np.ndarray:
        """Readable reference of :meth:`smoothed_foreground` (``scipy.ndimage``)."""
        from scipy import ndimage as ndi

        return ndi.gaussian_filter(self.foreground(roi, r0, c0), self.smooth_sigma_px,
                                   truncate=3.0)


def _sorted_pixels(f: np.ndarray) -> np.ndarray:
    """Each pixel's values over the frames, sorted: (H·W, K) float32 (NumPy's vectorised
    sort of contiguous rows is many times faster than a sort along the frames' axis; the
    copy and the sort release the GIL, so that numba's set-up runs meanwhile in the
    thread :func:`warm_kernels` starts)."""
    k = f.shape[0]
    a = np.ascontiguousarray(np.asarray(f).reshape(k, -1).T, dtype=np.float32)
    a.sort(axis=1)
    return a


def warm_kernels() -> None:
    """Load the first of the background model's compiled kernels, with the signature
    :func:`estimate_background` calls it with. A process's first call of any compiled
    kernel takes ~0.4 s, nearly all of it numba's own set-up (its typing and target
    registries); done in a thread it overlaps the reading of the sampled frames and
    their sort."""
    _median_rows_nb(np.zeros((1, 1), np.float32), 1, 1)


@numba.njit(cache=True, nogil=True)
def _middle_nb(s, n):  # pragma: no cover - compiled
    """Median of the sorted ``s[:n]`` as ``np.median`` computes it in float32."""
    if n % 2:
        return s[n // 2]
    return (s[n // 2 - 1] + s[n // 2]) / np.float32(2.0)


@numba.njit(cache=True, nogil=True)
def _median_rows_nb(srt, h, w):  # pragma: no cover - compiled
    out = np.empty((h, w), np.float32)
    n = srt.shape[1]
    for p in range(h * w):
        out[p // w, p % w] = _middle_nb(srt[p], n)
    return out


@numba.njit(cache=True, nogil=True)
def _median_outside_nb(f, masks, srt, spatial, min_clean):  # pragma: no cover - compiled
    """Each pixel's median over its unmasked frames, from its sorted values ``srt`` with
    one copy of each masked value skipped (the masked values sorted and merged)."""
    k_fr, h, w = f.shape
    out = np.empty((h, w), np.float32)
    m = np.empty((w, k_fr), np.float32)  # each pixel's masked values, sorted
    cnt = np.empty(w, np.int64)
    for r in range(h):  # one image row of every frame at a time (stays in cache)
        cnt[:] = 0
        for k in range(k_fr):
            mrow = masks[k, r]
            frow = f[k, r]
            for c in range(w):
                if mrow[c]:
                    v = np.float32(frow[c])
                    mc = m[c]
                    i = cnt[c]  # insertion into the sorted mc[:cnt[c]]
                    while i > 0 and mc[i - 1] > v:
                        mc[i] = mc[i - 1]
                        i -= 1
                    mc[i] = v
                    cnt[c] += 1
        for c in range(w):
            s = srt[r * w + c]
            j = cnt[c]
            mc = m[c]
            n = k_fr - j
            if n < min_clean:
                out[r, c] = spatial[r, c]
                continue
            if j == 0:
                out[r, c] = _middle_nb(s, n)
                continue
            lo = (n - 1) // 2
            hi = n // 2
            a = np.float32(0.0)
            b = np.float32(0.0)
            p = 0
            rank = 0
            for i in range(k_fr):
                if p < j and s[i] == mc[p]:
                    p += 1
                    continue
                if rank == lo:
                    a = s[i]
                if rank == hi:
                    b = s[i]
                    break
                rank += 1
            out[r, c] = np.float32(0.5) * (a + b)
    return out


def _median_axis0(f: np.ndarray, sorted_pixels: np.ndarray | None = None) -> np.ndarray:
    """``np.median(f.astype(np.float32), axis=0)`` (the same values), from
    :func:`_sorted_pixels` of ``f`` when given."""
    if np.issubdtype(f.dtype, np.floating) and not np.isfinite(f).all():
        return np.median(f.astype(np.float32), axis=0)  # NaN propagation
    srt = _sorted_pixels(f) if sorted_pixels is None else sorted_pixels
    return _median_rows_nb(srt, f.shape[1], f.shape[2])


def _spatial_background(med: np.ndarray, size_px: int, invert: bool) -> np.ndarray:
    """Smooth background under small objects: grey opening (closing when inverted),
    smoothed, zoomed back to full size (:mod:`flagella.tracking.morphology`, equal to
    ``scipy.ndimage``'s, which computes it for images that are not finite float32)."""
    small = med[::2, ::2]
    size = max(3, size_px // 2 | 1)
    zoom = (med.shape[0] / small.shape[0], med.shape[1] / small.shape[1])
    if small.dtype != np.float32 or not np.isfinite(small).all():
        return _spatial_background_scipy(small, size, zoom, invert, med.shape)
    op = (morphology.grey_closing(small, size) if invert
          else morphology.grey_opening(small, size))
    op = morphology.gaussian_filter(op, size / 2.0)
    up = morphology.zoom_linear(op, zoom)
    return up[: med.shape[0], : med.shape[1]].astype(np.float32)


def _spatial_background_scipy(small, size, zoom, invert, shape) -> np.ndarray:
    """:func:`_spatial_background` through ``scipy.ndimage`` (NaN, other dtypes)."""
    from scipy import ndimage as ndi

    op = ndi.grey_closing(small, size=size) if invert else ndi.grey_opening(small, size=size)
    op = ndi.gaussian_filter(op, size / 2.0)
    up = ndi.zoom(op, zoom, order=1, grid_mode=True, mode="nearest")
    return up[: shape[0], : shape[1]].astype(np.float32)


def _cell_masks(f: np.ndarray, raw_bg: Background, *, grow_px: int, n_threads: int = 1):
    """The cell's mask in each frame (K, H, W) bool, grown by ``grow_px`` px, and each
    frame's noise σ of the foreground against ``raw_bg``; the frames shared by
    ``n_threads`` threads (the compiled kernels release the GIL)."""
    masks = np.zeros(f.shape, bool)
    h, w = f.shape[1:]

    def one(k: int) -> float:
        # ±(frame − spatial) in float32, smoothed (compiled; equal to the scipy reference)
        g = raw_bg.smoothed_foreground(f[k])
        s = robust_sigma(g[::2, ::2])
        if s > 0:
            # a low threshold (2σ) and a wide margin (1.5 µm): the dim tip must not leak
            # into the median where it often passes (4-connected regions)
            lab, n, sizes, _, boxes = label_regions(g > 2.0 * s, connectivity=4)
            if n:
                sizes[0] = 0
                big = int(np.argmax(sizes))
                # the dilation reaches grow_px px beyond the region's box: grow in there
                r0 = max(int(boxes[big, 0]) - grow_px, 0)
                r1 = min(int(boxes[big, 1]) + grow_px, h)
                c0 = max(int(boxes[big, 2]) - grow_px, 0)
                c1 = min(int(boxes[big, 3]) + grow_px, w)
                # 4-connected steps (ndi.binary_dilation with a cross, to the bit)
                masks[k, r0:r1, c0:c1] = morphology.dilate_cross(lab[r0:r1, c0:c1] == big,
                                                                 grow_px)
        return s

    if n_threads > 1 and len(f) > 1:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(max_workers=int(n_threads)) as ex:
            sigmas = list(ex.map(one, range(len(f))))
    else:
        sigmas = [one(k) for k in range(len(f))]
    return masks, sigmas


def _median_outside(f: np.ndarray, masks: np.ndarray, spatial: np.ndarray,
                    sorted_pixels: np.ndarray | None = None) -> np.ndarray:
    """Each pixel's median over the frames where it is outside the cell's mask; the spatial
    estimate where fewer than max(8, 15 %) frames are clean. (H, W) float32 (compiled,
    from :func:`_sorted_pixels` of ``f`` when given; equal to
    :func:`_median_outside_reference`)."""
    if np.issubdtype(f.dtype, np.floating) and not np.isfinite(f).all():
        return _median_outside_reference(f, masks, spatial)
    srt = _sorted_pixels(f) if sorted_pixels is None else sorted_pixels
    return _median_outside_nb(np.ascontiguousarray(f), np.ascontiguousarray(masks, np.bool_),
                              srt, np.ascontiguousarray(spatial, dtype=np.float32),
                              max(8, int(0.15 * len(f))))


def _median_outside_reference(f: np.ndarray, masks: np.ndarray,
                              spatial: np.ndarray) -> np.ndarray:
    """Readable reference of :func:`_median_outside` (one sort, NaN where masked)."""
    stack = f.astype(np.float32)
    n_clean = (~masks).sum(axis=0)
    stack[masks] = np.nan
    stack.sort(axis=0)  # NaN last
    lo = np.clip((n_clean - 1) // 2, 0, None)[None]
    hi = np.clip(n_clean // 2, 0, None)[None]
    clean_median = 0.5 * (np.take_along_axis(stack, lo, 0)[0]
                          + np.take_along_axis(stack, hi, 0)[0])
    few = n_clean < max(8, int(0.15 * len(f)))
    return np.where(few, spatial, clean_median).astype(np.float32)


def estimate_background(
    frames: np.ndarray,
    *,
    pixel_size_um: float,
    invert: bool = False,
    flat_field: bool = True,
    smooth_sigma_um: float = 0.3,
    object_size_um: float = 4.0,
    threshold_sigma: float = 3.0,
    saturation_level: float | None = None,
    name: str = "<frames>",
    n_threads: int = 1,
) -> Background:
    """Estimate the background model from frames sampled across a recording.

    Parameters
    ----------
    frames : ndarray, shape (K, H, W)
        Sampled raw frames (e.g. 64 spread evenly; see :func:`sample_indices`).
    pixel_size_um : float
        µm per pixel.
    invert : bool
        Dark cell on a bright background.
    flat_field : bool
        Compute the flat field (disabled automatically when the background is too dark
        to carry the illumination pattern: below 3 noise σ).
    smooth_sigma_um : float
        Matched pre-smoothing for the noise estimate, µm.
    object_size_um : float
        Size of the structuring element of the spatial estimate (larger than the head's
        width), µm.
    threshold_sigma : float
        Threshold (in noise σ) that outlines the cell in the sampled frames.
    saturation_level : float, optional
        Largest pixel value (default: the dtype's maximum).
    n_threads : int
        Threads that outline the cell in the sampled frames (the result does not depend
        on it).

    Returns
    -------
    Background

    Raises
    ------
    TrackingError
        When every sampled frame is constant (empty recording).
    """
    f = np.asarray(frames)
    if f.ndim != 3 or f.shape[0] == 0:
        raise TrackingError(f"{name}: background needs frames of shape (K, H, W), got {f.shape}")
    if saturation_level is None:
        saturation_level = (float(np.iinfo(f.dtype).max) if np.issubdtype(f.dtype, np.integer)
                            else float(np.nanmax(f)))
    if all(float(fr.max()) == float(fr.min()) for fr in f):
        raise TrackingError(
            f"{name}: every sampled frame is constant (value {float(f.flat[0]):g}); the "
            "recording is empty or the camera was not exposed"
        )
    finite = not np.issubdtype(f.dtype, np.floating) or bool(np.isfinite(f).all())
    srt = _sorted_pixels(f) if finite else None  # both medians below read it
    med = _median_axis0(f, srt)
    size_px = int(round(object_size_um / pixel_size_um))
    spatial = _spatial_background(med, size_px, invert)
    sig_px = smooth_sigma_um / pixel_size_um

    # where the cell is: its thresholded mask (grown) in every sampled frame. The
    # background is the median of each pixel over the frames in which the cell is not
    # there (static debris stays background); where the cell is nearly always present
    # (a head that hardly rotates) the spatial estimate is used instead.
    raw_bg = Background(image=spatial, inv_flat=None, noise_sigma=1.0, smooth_sigma_px=sig_px,
                        invert=invert, saturation_level=0.0)
    masks, sigmas = _cell_masks(f, raw_bg, grow_px=max(1, int(round(1.5 / pixel_size_um))),
                                n_threads=n_threads)
    image = _median_outside(f, masks, spatial, srt)
    del srt
    zone = masks.any(axis=0)  # excluded from the noise estimate
    del masks

    inv_flat = None
    if flat_field:
        level = float(np.median(spatial))
        noise_raw = float(np.median(sigmas)) if sigmas else 0.0
        if abs(level) > 3.0 * max(noise_raw, 1e-12) and level > 0:
            flat = np.clip(spatial / level, 0.05, None)
            inv_flat = (1.0 / flat).astype(np.float32)
    bg = Background(image=image, inv_flat=inv_flat, noise_sigma=1.0, smooth_sigma_px=sig_px,
                    invert=invert, saturation_level=float(saturation_level))
    noise = []
    for fr in f[:: max(1, len(f) // 8)]:
        g = bg.smoothed_foreground(fr)
        noise.append(robust_sigma(g[~zone][::3]) if (~zone).any() else robust_sigma(g))
    sigma = float(np.median(noise))
    if not np.isfinite(sigma) or sigma <= 0:
        # noiseless (synthetic) input: a tiny positive unit keeps thresholds meaningful
        fg = bg.smoothed_foreground(f[0])
        sigma = max(float(np.abs(fg).max()) * 1e-3, 1e-6)
    return Background(image=image, inv_flat=inv_flat, noise_sigma=sigma,
                      smooth_sigma_px=sig_px, invert=invert,
                      saturation_level=float(saturation_level))
