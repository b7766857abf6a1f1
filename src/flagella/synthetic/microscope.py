"""A synthetic dark-field microscope: midlines and heads drawn into noisy camera frames.

The renderer is the ground truth the tracker is measured against. It draws what the paper's
set-up records (Methods, "Sperm motility": dark-field, 32× magnification, 500 frames/s):

* a flagellum whose width tapers linearly from ``flagellum_width_um[0]`` at the neck (first
  midline point) to ``flagellum_width_um[1]`` at the tip, as a uniform ribbon across its
  width (scattered light ∝ width);
* an elliptical head centred on ``head_um`` with its long axis pointing at the first
  midline point;
* both blurred by a Gaussian point-spread function of standard deviation ``psf_sigma_um``
  and integrated over the camera pixels;
* an uneven, static background (gradient + vignetting) that also scales the illumination
  of the cell (so that a flat-field correction is exact), an optional slow flicker and
  optional static debris;
* shot noise (variance ∝ intensity) and read noise (constant variance), Gaussian
  approximations, then quantisation to ``bit_depth`` bits.

Geometry
--------
The scene's (x, y) plane is drawn as it would be seen on the screen, y up (``y_axis="up"``,
the default): pixel ``(row, col)`` of an ``H``-row frame has its *centre* at
``x = origin_um[0] + col * pixel_size_um``, ``y = origin_um[1] + (H - 1 - row) *
pixel_size_um``, so ``origin_um`` is the centre of the bottom-left pixel and a
counter-clockwise turn or bend of the truth is counter-clockwise on the displayed image
(row 0 at the top). ``y_axis="down"`` draws the image array's frame instead,
``y = origin_um[1] + row * pixel_size_um`` (origin at the top-left pixel; mirrored on the
screen). The tracker reports coordinates in the same frames
(:mod:`flagella.tracking.coordinates`) with ``origin_um = (0, 0)``: tracked + origin = truth.

Intensities (before quantisation) are fractions of the full scale. ``snr`` is the peak
flagellum contrast at the neck divided by the noise standard deviation at the mean
background level.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator
from pathlib import Path

import numpy as np
from scipy import ndimage as ndi
from scipy.special import erf

from flagella.errors import InputError, ParameterError
from flagella.io.atomic import atomic_path

__all__ = [
    "default_origin_um",
    "iter_render_frames",
    "render_frames",
    "write_tiff",
]

_SUBSAMPLE_PX = 0.25  # spacing of the flagellum sample points, px
_ACROSS = 5  # sub-lines across the flagellar width
_HEAD_SS = 4  # head supersampling per pixel side (the code below assumes 4)


def default_origin_um(
    midlines_um: np.ndarray,
    head_um: np.ndarray,
    shape: tuple[int, int],
    *,
    pixel_size_um: float = 0.34,
) -> np.ndarray:
    """Origin that puts the centre of the scene's bounding box in the middle of the frame.

    Parameters
    ----------
    midlines_um : ndarray, shape (T, N, 2), µm
    head_um : ndarray, shape (T, 2), µm
    shape : (int, int)
        Frame shape (H, W) in pixels.
    pixel_size_um : float
        µm per pixel.

    Returns
    -------
    ndarray, shape (2,), µm
        ``origin_um`` of :func:`render_frames`: the centre of the bottom-left pixel for
        ``y_axis="up"``, of the top-left one for ``"down"`` (the same value: the scene is
        centred either way).
    """
    pts = np.concatenate([np.asarray(midlines_um, float).reshape(-1, 2),
                          np.asarray(head_um, float).reshape(-1, 2)])
    lo = np.nanmin(pts, axis=0)
    hi = np.nanmax(pts, axis=0)
    centre = 0.5 * (lo + hi)
    h, w = shape
    return centre - pixel_size_um * np.array([(w - 1) / 2.0, (h - 1) / 2.0])


def _background_field(shape, rng, unevenness):
    """Static smooth field with mean 1: linear gradient plus an off-centre vignette."""
    h, w = shape
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    yy /= max(h - 1, 1)
    xx /= max(w - 1, 1)
    ang = rng.uniform(0, 2 * np.pi)
    grad = np.cos(ang) * (xx - 0.5) + np.sin(ang) * (yy - 0.5)
    cx, cy = rng.uniform(0.3, 0.7, 2)
    vign = np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2 * 0.35**2))
    field = grad + (vign - vign.mean())
    field /= max(float(np.abs(field).max()), 1e-12)
    return (1.0 + unevenness * field).astype(np.float32)


def _densify(curve: np.ndarray, step: float):
    """Cubic-spline interpolation of a polyline by chord length, resampled every ``step``."""
    from scipy.interpolate import CubicSpline

    seg = np.hypot(*np.diff(curve, axis=0).T)
    keep = np.concatenate([[True], seg > 1e-9])
    curve = curve[keep]
    if len(curve) < 2:
        return curve, np.zeros(len(curve))
    u = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(curve, axis=0).T))])
    n = max(int(np.ceil(u[-1] / step)) + 1, 2)
    uu = np.linspace(0.0, u[-1], n)
    if len(curve) >= 4:
        cs = CubicSpline(u, curve, axis=0, bc_type="natural")
        return cs(uu), uu
    return np.stack([np.interp(uu, u, curve[:, 0]), np.interp(uu, u, curve[:, 1])], 1), uu


def _splat(acc, rows, cols, weights):
    """Bilinear splat of point weights into ``acc`` (in place); points outside are dropped."""
    h, w = acc.shape
    r0 = np.floor(rows).astype(np.int64)
    c0 = np.floor(cols).astype(np.int64)
    fr = rows - r0
    fc = cols - c0
    flat = acc.reshape(-1)
    for dr, dc, ww in ((0, 0, (1 - fr) * (1 - fc)), (0, 1, (1 - fr) * fc),
                       (1, 0, fr * (1 - fc)), (1, 1, fr * fc)):
        rr = r0 + dr
        cc = c0 + dc
        ok = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
        flat += np.bincount(rr[ok] * w + cc[ok], weights=(weights * ww)[ok], minlength=h * w)


def _validate(pixel_size_um, shape, psf_sigma_um, flagellum_width_um, head_axes_um, snr,
              bit_depth, contrast, background_level, read_noise_fraction):
    if not (np.isfinite(pixel_size_um) and pixel_size_um > 0):
        raise ParameterError(f"render_frames: pixel_size_um must be > 0, got {pixel_size_um}")
    if len(shape) != 2 or min(shape) < 8:
        raise ParameterError(f"render_frames: shape must be (H, W) with H, W >= 8, got {shape}")
    if not psf_sigma_um > 0:
        raise ParameterError(f"render_frames: psf_sigma_um must be > 0, got {psf_sigma_um}")
    if len(flagellum_width_um) != 2 or min(flagellum_width_um) <= 0:
        raise ParameterError(
            "render_frames: flagellum_width_um must be (neck, tip) widths > 0 µm, got "
            f"{flagellum_width_um}"
        )
    if len(head_axes_um) != 2 or min(head_axes_um) <= 0:
        raise ParameterError(
            f"render_frames: head_axes_um must be two semi-axes > 0 µm, got {head_axes_um}"
        )
    if not snr > 0:
        raise ParameterError(f"render_frames: snr must be > 0 (use np.inf for none), got {snr}")
    if bit_depth not in (8, 12, 16):
        raise ParameterError(f"render_frames: bit_depth must be 8, 12 or 16, got {bit_depth}")
    if not (0 < contrast < 1 and 0 <= background_level < 1):
        raise ParameterError(
            "render_frames: contrast must be in (0, 1) and background_level in [0, 1) "
            f"(fractions of full scale), got {contrast}, {background_level}"
        )
    if not 0 <= read_noise_fraction <= 1:
        raise ParameterError(
            f"render_frames: read_noise_fraction must be in [0, 1], got {read_noise_fraction}"
        )


def iter_render_frames(
    midlines_um: np.ndarray,
    head_um: np.ndarray,
    *,
    pixel_size_um: float = 0.34,
    shape: tuple[int, int] = (256, 320),
    origin_um: tuple[float, float] | np.ndarray | None = None,
    psf_sigma_um: float = 0.3,
    flagellum_width_um: tuple[float, float] = (0.8, 0.25),
    head_axes_um: tuple[float, float] = (2.25, 1.4),
    head_brightness: float = 2.5,
    contrast: float = 0.2,
    background_level: float = 0.1,
    background_unevenness: float = 0.3,
    flicker: float = 0.0,
    n_debris: int = 0,
    snr: float = 10.0,
    read_noise_fraction: float = 0.5,
    bit_depth: int = 16,
    invert: bool = False,
    chunk_frames: int = 64,
    seed: int | None = 0,
    y_axis: str = "up",
) -> Iterator[np.ndarray]:
    """Render frames chunk by chunk (bounded memory); see :func:`render_frames`.

    Yields
    ------
    ndarray, shape (k, H, W), uint8 or uint16
        Consecutive chunks of at most ``chunk_frames`` frames.
    """
    mid = np.asarray(midlines_um, dtype=float)
    head = np.asarray(head_um, dtype=float)
    if mid.ndim != 3 or mid.shape[2] != 2:
        raise InputError(f"render_frames: midlines must have shape (T, N, 2), got {mid.shape}")
    if head.shape != (mid.shape[0], 2):
        raise InputError(
            f"render_frames: head_um must have shape ({mid.shape[0]}, 2), got {head.shape}"
        )
    shape = (int(shape[0]), int(shape[1]))
    _validate(pixel_size_um, shape, psf_sigma_um, flagellum_width_um, head_axes_um, snr,
              bit_depth, contrast, background_level, read_noise_fraction)
    if chunk_frames < 1:
        raise ParameterError(f"render_frames: chunk_frames must be >= 1, got {chunk_frames}")
    if y_axis not in ("up", "down"):
        raise ParameterError(f"render_frames: y_axis must be 'up' or 'down', got {y_axis!r}")
    flip_y = y_axis == "up"
    p = float(pixel_size_um)
    origin = (default_origin_um(mid, head, shape, pixel_size_um=p) if origin_um is None
              else np.asarray(origin_um, dtype=float))
    rng = np.random.default_rng(seed)
    h, w = shape
    field = _background_field(shape, rng, background_unevenness)  # mean ~1
    illum = field  # illumination ∝ background scatter: a flat-field division undoes both
    if invert:
        base = (1.0 - background_level) * field
    else:
        base = background_level * field
    if n_debris:
        deb = np.zeros(shape, np.float32)
        rr = rng.uniform(0, h - 1, n_debris)
        cc = rng.uniform(0, w - 1, n_debris)
        _splat(deb, rr, cc, rng.uniform(0.5, 1.5, n_debris).astype(np.float64))
        deb = ndi.gaussian_filter(deb, rng.uniform(1.0, 2.0)) * (contrast / 0.08)
        base = base + (-deb if invert else deb)
    mean_level = float(base.mean())
    sigma_bg = contrast / snr if np.isfinite(snr) else 0.0
    read_var = read_noise_fraction * sigma_bg**2
    gain = (1.0 - read_noise_fraction) * sigma_bg**2 / max(mean_level, 1e-6)
    full = float(2**bit_depth - 1)
    dtype = np.uint8 if bit_depth == 8 else np.uint16

    # The camera integrates over its pixels (variance p²/12 on top of the PSF's); the
    # bilinear splat below already blurs by a triangle of variance p²/6, so the Gaussian
    # filter supplies the rest.
    sig_eff_um = float(np.hypot(psf_sigma_um, p / np.sqrt(12.0)))
    sig_px = float(np.sqrt(max((psf_sigma_um / p) ** 2 - 1.0 / 12.0, 1e-4)))
    w0, w1 = (float(v) for v in flagellum_width_um)
    # ribbon density such that the blurred peak across a ribbon of width w0 equals `contrast`
    rho_flag = contrast / float(erf(w0 / (2 * np.sqrt(2) * sig_eff_um)))
    rho_head = head_brightness * contrast
    a_ax, b_ax = (float(v) / p for v in head_axes_um)
    pad = int(np.ceil(4 * sig_px)) + 2
    ss = (np.arange(_HEAD_SS) + 0.5) / _HEAD_SS - 0.5
    across = (np.arange(_ACROSS) + 0.5) / _ACROSS - 0.5

    n_t = mid.shape[0]
    for a in range(0, n_t, chunk_frames):
        b = min(n_t, a + chunk_frames)
        out = np.empty((b - a, h, w), dtype=dtype)
        for k, t in enumerate(range(a, b)):
            curve = mid[t][np.isfinite(mid[t]).all(axis=1)]
            pts_px = (curve - origin) / p  # (x, y) in px: (column, row) below
            hc = (head[t] - origin) / p
            if flip_y:  # y up the screen: row = H - 1 - y
                pts_px[:, 1] = (h - 1) - pts_px[:, 1]
                hc[1] = (h - 1) - hc[1]
            rows_all, cols_all, wts_all = [], [], []
            if len(pts_px) >= 2:
                fine, u = _densify(pts_px, _SUBSAMPLE_PX)
                tang = np.gradient(fine, axis=0)
                tang /= np.maximum(np.hypot(tang[:, 0], tang[:, 1]), 1e-12)[:, None]
                nrm = np.stack([-tang[:, 1], tang[:, 0]], axis=1)
                frac = u / max(u[-1], 1e-12)
                width_px = (w0 + (w1 - w0) * frac) / p
                seg = np.full(len(u), _SUBSAMPLE_PX if len(u) < 2 else u[1] - u[0])
                seg[0] *= 0.5
                seg[-1] *= 0.5
                off = width_px[:, None] * across[None, :]  # (M, A) px
                xs = fine[:, 0:1] + off * nrm[:, 0:1]
                ys = fine[:, 1:2] + off * nrm[:, 1:2]
                wt = rho_flag * (width_px * seg)[:, None] / _ACROSS * np.ones_like(off)
                rows_all.append(ys.ravel())
                cols_all.append(xs.ravel())
                wts_all.append(wt.ravel())
                axis = pts_px[0] - hc
            else:
                axis = np.array([1.0, 0.0])
            nax = np.hypot(*axis)
            ux, uy = (axis / nax) if nax > 1e-9 else (1.0, 0.0)
            # head: supersampled filled ellipse
            ext = int(np.ceil(max(a_ax, b_ax))) + 1
            cr, cc_ = int(round(hc[1])), int(round(hc[0]))
            gr, gc = np.mgrid[cr - ext:cr + ext + 1, cc_ - ext:cc_ + ext + 1]
            sr = np.broadcast_to(gr[..., None, None] + ss[:, None], gr.shape + (4, 4))
            sc = np.broadcast_to(gc[..., None, None] + ss[None, :], gc.shape + (4, 4))
            sr = sr.reshape(-1)
            sc = sc.reshape(-1)
            dx, dy = sc - hc[0], sr - hc[1]
            along = dx * ux + dy * uy
            perp = -dx * uy + dy * ux
            inside = (along / a_ax) ** 2 + (perp / b_ax) ** 2 <= 1.0
            rows_all.append(sr[inside])
            cols_all.append(sc[inside])
            wts_all.append(np.full(int(inside.sum()), rho_head / _HEAD_SS**2))
            rows = np.concatenate(rows_all)
            cols = np.concatenate(cols_all)
            wts = np.concatenate(wts_all)
            sig = np.zeros(shape, np.float32)
            if len(rows):
                r_lo = max(int(np.floor(rows.min())) - pad, 0)
                r_hi = min(int(np.ceil(rows.max())) + pad + 1, h)
                c_lo = max(int(np.floor(cols.min())) - pad, 0)
                c_hi = min(int(np.ceil(cols.max())) + pad + 1, w)
                if r_hi > r_lo and c_hi > c_lo:
                    acc = np.zeros((r_hi - r_lo, c_hi - c_lo), np.float64)
                    _splat(acc, rows - r_lo, cols - c_lo, wts)
                    sig[r_lo:r_hi, c_lo:c_hi] = ndi.gaussian_filter(acc, sig_px, truncate=4.0)
            gain_t = 1.0 + (flicker * rng.standard_normal() if flicker else 0.0)
            if invert:
                clean = gain_t * (base - illum * sig)
            else:
                clean = gain_t * (base + illum * sig)
            if sigma_bg > 0:
                var = read_var + gain * np.clip(clean, 0.0, None)
                noisy = clean + np.sqrt(var) * rng.standard_normal(shape, dtype=np.float32)
            else:
                noisy = clean
            out[k] = np.clip(np.rint(noisy * full), 0, full).astype(dtype)
        yield out


def render_frames(
    midlines_um: np.ndarray,
    head_um: np.ndarray,
    *,
    pixel_size_um: float = 0.34,
    shape: tuple[int, int] = (256, 320),
    origin_um: tuple[float, float] | np.ndarray | None = None,
    psf_sigma_um: float = 0.3,
    flagellum_width_um: tuple[float, float] = (0.8, 0.25),
    head_axes_um: tuple[float, float] = (2.25, 1.4),
    head_brightness: float = 2.5,
    contrast: float = 0.2,
    background_level: float = 0.1,
    background_unevenness: float = 0.3,
    flicker: float = 0.0,
    n_debris: int = 0,
    snr: float = 10.0,
    read_noise_fraction: float = 0.5,
    bit_depth: int = 16,
    invert: bool = False,
    chunk_frames: int = 64,
    seed: int | None = 0,
    y_axis: str = "up",
) -> np.ndarray:
    """Render a tethered cell into dark-field camera frames with known ground truth.

    Parameters
    ----------
    midlines_um : ndarray, shape (T, N, 2), µm
        Flagellar midlines, head (neck) first; NaN points are skipped. Spacing ≤ 1 µm; the
        curve is densified with a cubic spline.
    head_um : ndarray, shape (T, 2), µm
        Head centres. The head's long axis points from here to ``midlines_um[t, 0]``.
    pixel_size_um : float, default 0.34
        µm per pixel (11 µm camera pixels at 32×, the paper's set-up).
    shape : (int, int), default (256, 320)
        Frame shape (H, W) in pixels.
    origin_um : (float, float), optional
        Position (x, y) in µm of the centre of pixel (0, 0); default
        :func:`default_origin_um` (scene centred).
    psf_sigma_um : float, default 0.3
        Gaussian PSF standard deviation (NA 0.5 at 660 nm: FWHM ≈ 0.7 µm).
    flagellum_width_um : (float, float), default (0.8, 0.25)
        Flagellar width at the neck and at the tip (linear taper).
    head_axes_um : (float, float), default (2.25, 1.4)
        Semi-axes of the head ellipse (long, short).
    head_brightness : float, default 2.5
        Head intensity relative to the flagellar peak contrast.
    contrast : float, default 0.2
        Blurred flagellar peak at the neck above background, fraction of full scale.
    background_level : float, default 0.1
        Mean background, fraction of full scale (``1 - background_level`` when inverted).
    background_unevenness : float, default 0.3
        Relative peak deviation of the static background/illumination field.
    flicker : float, default 0
        Relative standard deviation of a per-frame global illumination factor.
    n_debris : int, default 0
        Number of static bright (dark when inverted) specks.
    snr : float, default 10
        Flagellar peak contrast at the neck / noise standard deviation at background level
        (``np.inf``: no noise).
    read_noise_fraction : float, default 0.5
        Share of the background noise variance that is read noise (the rest is shot noise,
        whose variance grows with intensity).
    bit_depth : {8, 12, 16}, default 16
        Camera bit depth (12-bit stored in uint16).
    invert : bool, default False
        Dark cell on a bright background (phase-contrast-like) instead of dark-field.
    chunk_frames : int, default 64
        Frames rendered per chunk.
    seed : int or None, default 0
        Seed of the noise and of the background field.
    y_axis : {"up", "down"}, default "up"
        "up": the scene's y points up the displayed image (row 0 at the top), so the truth's
        counter-clockwise is counter-clockwise on the screen; "down": y = row (the image
        array's frame). See the module docstring.

    Returns
    -------
    ndarray, shape (T, H, W), uint8 (8 bit) or uint16

    Examples
    --------
    >>> from flagella.synthetic import synthetic_recording
    >>> syn = synthetic_recording(duration_s=0.01, point_spacing_um=0.3)
    >>> render_frames(syn.midlines_true_um, syn.head_um, shape=(300, 320)).shape
    (5, 300, 320)
    """
    kwargs = dict(pixel_size_um=pixel_size_um, shape=shape, origin_um=origin_um,
                  psf_sigma_um=psf_sigma_um, flagellum_width_um=flagellum_width_um,
                  head_axes_um=head_axes_um, head_brightness=head_brightness,
                  contrast=contrast, background_level=background_level,
                  background_unevenness=background_unevenness, flicker=flicker,
                  n_debris=n_debris, snr=snr, read_noise_fraction=read_noise_fraction,
                  bit_depth=bit_depth, invert=invert, chunk_frames=chunk_frames, seed=seed,
                  y_axis=y_axis)
    chunks = list(iter_render_frames(np.asarray(midlines_um), head_um, **kwargs))
    if not chunks:
        return np.empty((0, *shape), np.uint8 if bit_depth == 8 else np.uint16)
    return np.concatenate(chunks, axis=0)


def write_tiff(
    path: str | os.PathLike,
    frames: np.ndarray | Iterable[np.ndarray],
    *,
    pixel_size_um: float,
    fps: float,
    ome: bool = False,
    shape: tuple[int, int, int] | None = None,
    dtype: np.dtype | type | None = None,
) -> Path:
    """Write frames as an ImageJ (default) or OME TIFF carrying pixel size and frame rate.

    Parameters
    ----------
    path : path-like
        Output file (written atomically).
    frames : ndarray, shape (T, H, W), or iterable of ndarray, shape (k, H, W) or (H, W)
        The frames; an iterable (e.g. :func:`iter_render_frames`) is streamed, then ``shape``
        (T, H, W) and ``dtype`` must be given.
    pixel_size_um : float
        µm per pixel: ImageJ resolution + unit 'um', or OME ``PhysicalSizeX/Y``.
    fps : float
        Frames per second: ImageJ ``finterval`` = 1/fps and ``fps``, or OME ``TimeIncrement``.
    ome : bool, default False
        Write OME-TIFF (BigTIFF when larger than 4 GB) instead of ImageJ hyperstack TIFF.
    """
    import tifffile

    if not (pixel_size_um > 0 and fps > 0):
        raise ParameterError(
            f"write_tiff: pixel_size_um and fps must be > 0, got {pixel_size_um}, {fps}"
        )
    if isinstance(frames, np.ndarray):
        if frames.ndim != 3:
            raise InputError(f"write_tiff: frames must have shape (T, H, W), got {frames.shape}")
        shape = frames.shape
        dtype = frames.dtype
        data = frames
    else:
        if shape is None or dtype is None:
            raise ParameterError("write_tiff: streaming frames needs shape=(T, H, W) and dtype")

        def _pages():
            for chunk in frames:
                chunk = np.asarray(chunk, dtype=dtype)
                if chunk.ndim == 2:
                    yield chunk
                else:
                    yield from chunk

        data = _pages()
    dtype = np.dtype(dtype)
    nbytes = int(np.prod(shape)) * dtype.itemsize
    path = Path(path)
    res = 1.0 / float(pixel_size_um)
    with atomic_path(path) as tmp:
        if ome:
            meta = {
                "axes": "TYX",
                "PhysicalSizeX": float(pixel_size_um), "PhysicalSizeXUnit": "µm",
                "PhysicalSizeY": float(pixel_size_um), "PhysicalSizeYUnit": "µm",
                "TimeIncrement": 1.0 / float(fps), "TimeIncrementUnit": "s",
            }
            with tifffile.TiffWriter(tmp, bigtiff=nbytes > 2**32 - 2**25, ome=True) as tif:
                tif.write(data, shape=shape, dtype=dtype, metadata=meta, contiguous=True)
        else:
            meta = {"axes": "TYX", "unit": "um", "finterval": 1.0 / float(fps),
                    "fps": float(fps)}
            # beyond 4 GB an ImageJ hyperstack keeps only its first IFD (ImageJ's own
            # convention; the frames follow contiguously)
            with tifffile.TiffWriter(tmp, imagej=True) as tif:
                tif.write(data, shape=shape, dtype=dtype, resolution=(res, res),
                          metadata=meta, contiguous=True,
                          truncate=nbytes > 2**32 - 2**25)
    return path
