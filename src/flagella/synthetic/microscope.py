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

import dataclasses
import os
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np
from scipy import ndimage as ndi
from scipy.special import erf

from flagella.errors import InputError, ParameterError
from flagella.io.atomic import atomic_path

__all__ = [
    "RenderParams",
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


@dataclass(frozen=True)
class RenderParams:
    """The microscope, the camera and the cell's optics of :func:`render_frames`.

    Attributes
    ----------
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

    """

    pixel_size_um: float = 0.34
    shape: tuple[int, int] = (256, 320)
    origin_um: tuple[float, float] | np.ndarray | None = None
    psf_sigma_um: float = 0.3
    flagellum_width_um: tuple[float, float] = (0.8, 0.25)
    head_axes_um: tuple[float, float] = (2.25, 1.4)
    head_brightness: float = 2.5
    contrast: float = 0.2
    background_level: float = 0.1
    background_unevenness: float = 0.3
    flicker: float = 0.0
    n_debris: int = 0
    snr: float = 10.0
    read_noise_fraction: float = 0.5
    bit_depth: int = 16
    invert: bool = False
    chunk_frames: int = 64
    seed: int | None = 0
    y_axis: str = "up"

    def __post_init__(self) -> None:
        object.__setattr__(self, "shape", (int(self.shape[0]), int(self.shape[1])))
        _validate(self)

    def replace(self, **changes) -> RenderParams:
        """A copy with ``changes`` (field names as keywords)."""
        return dataclasses.replace(self, **changes)

    @property
    def dtype(self) -> type:
        """The frames' dtype: uint8 for 8 bits, else uint16."""
        return np.uint8 if self.bit_depth == 8 else np.uint16


def _validate(prm: RenderParams) -> None:
    if not (np.isfinite(prm.pixel_size_um) and prm.pixel_size_um > 0):
        raise ParameterError(
            f"render_frames: pixel_size_um must be > 0, got {prm.pixel_size_um}")
    if len(prm.shape) != 2 or min(prm.shape) < 8:
        raise ParameterError(
            f"render_frames: shape must be (H, W) with H, W >= 8, got {prm.shape}")
    if not prm.psf_sigma_um > 0:
        raise ParameterError(f"render_frames: psf_sigma_um must be > 0, got {prm.psf_sigma_um}")
    if len(prm.flagellum_width_um) != 2 or min(prm.flagellum_width_um) <= 0:
        raise ParameterError(
            "render_frames: flagellum_width_um must be (neck, tip) widths > 0 µm, got "
            f"{prm.flagellum_width_um}"
        )
    if len(prm.head_axes_um) != 2 or min(prm.head_axes_um) <= 0:
        raise ParameterError(
            f"render_frames: head_axes_um must be two semi-axes > 0 µm, got {prm.head_axes_um}"
        )
    if not prm.snr > 0:
        raise ParameterError(
            f"render_frames: snr must be > 0 (use np.inf for none), got {prm.snr}")
    if prm.bit_depth not in (8, 12, 16):
        raise ParameterError(
            f"render_frames: bit_depth must be 8, 12 or 16, got {prm.bit_depth}")
    if not (0 < prm.contrast < 1 and 0 <= prm.background_level < 1):
        raise ParameterError(
            "render_frames: contrast must be in (0, 1) and background_level in [0, 1) "
            f"(fractions of full scale), got {prm.contrast}, {prm.background_level}"
        )
    if not 0 <= prm.read_noise_fraction <= 1:
        raise ParameterError(
            "render_frames: read_noise_fraction must be in [0, 1], got "
            f"{prm.read_noise_fraction}"
        )
    if prm.chunk_frames < 1:
        raise ParameterError(
            f"render_frames: chunk_frames must be >= 1, got {prm.chunk_frames}")
    if prm.y_axis not in ("up", "down"):
        raise ParameterError(
            f"render_frames: y_axis must be 'up' or 'down', got {prm.y_axis!r}")


def _render_params(params: RenderParams | None, options: dict) -> RenderParams:
    """``params`` (default :class:`RenderParams`) with the keyword ``options`` applied."""
    return RenderParams(**options) if params is None else params.replace(**options)


@dataclass(frozen=True)
class _Camera:
    """The static scene and the noise model: background ``base`` and illumination ``illum``
    (H, W; fractions of full scale), noise σ at the background (``sigma_bg``), read-noise
    variance, shot-noise gain, the full scale in counts."""

    base: np.ndarray
    illum: np.ndarray
    sigma_bg: float
    read_var: float
    gain: float
    full: float


def _camera(prm: RenderParams, rng: np.random.Generator) -> _Camera:
    """Background field, debris and noise levels (draws from ``rng`` in a fixed order)."""
    h, w = prm.shape
    field = _background_field(prm.shape, rng, prm.background_unevenness)  # mean ~1
    illum = field  # illumination ∝ background scatter: a flat-field division undoes both
    if prm.invert:
        base = (1.0 - prm.background_level) * field
    else:
        base = prm.background_level * field
    if prm.n_debris:
        n = prm.n_debris
        deb = np.zeros(prm.shape, np.float32)
        rr = rng.uniform(0, h - 1, n)
        cc = rng.uniform(0, w - 1, n)
        _splat(deb, rr, cc, rng.uniform(0.5, 1.5, n).astype(np.float64))
        deb = ndi.gaussian_filter(deb, rng.uniform(1.0, 2.0)) * (prm.contrast / 0.08)
        base = base + (-deb if prm.invert else deb)
    mean_level = float(base.mean())
    sigma_bg = prm.contrast / prm.snr if np.isfinite(prm.snr) else 0.0
    read_var = prm.read_noise_fraction * sigma_bg**2
    gain = (1.0 - prm.read_noise_fraction) * sigma_bg**2 / max(mean_level, 1e-6)
    return _Camera(base=base, illum=illum, sigma_bg=sigma_bg, read_var=read_var, gain=gain,
                   full=float(2**prm.bit_depth - 1))


@dataclass(frozen=True)
class _Optics:
    """Derived optics in pixels: blur σ (px), ribbon and head densities, head semi-axes
    (px), the filter's padding (px) and the sub-pixel offsets of the samples."""

    sig_px: float
    w0: float
    w1: float
    rho_flag: float
    rho_head: float
    a_ax: float
    b_ax: float
    pad: int
    ss: np.ndarray
    across: np.ndarray


def _optics(prm: RenderParams) -> _Optics:
    # The camera integrates over its pixels (variance p²/12 on top of the PSF's); the
    # bilinear splat below already blurs by a triangle of variance p²/6, so the Gaussian
    # filter supplies the rest.
    p = float(prm.pixel_size_um)
    sig_eff_um = float(np.hypot(prm.psf_sigma_um, p / np.sqrt(12.0)))
    sig_px = float(np.sqrt(max((prm.psf_sigma_um / p) ** 2 - 1.0 / 12.0, 1e-4)))
    w0, w1 = (float(v) for v in prm.flagellum_width_um)
    # ribbon density such that the blurred peak across a ribbon of width w0 equals `contrast`
    rho_flag = prm.contrast / float(erf(w0 / (2 * np.sqrt(2) * sig_eff_um)))
    a_ax, b_ax = (float(v) / p for v in prm.head_axes_um)
    return _Optics(sig_px=sig_px, w0=w0, w1=w1, rho_flag=rho_flag,
                   rho_head=prm.head_brightness * prm.contrast, a_ax=a_ax, b_ax=b_ax,
                   pad=int(np.ceil(4 * sig_px)) + 2,
                   ss=(np.arange(_HEAD_SS) + 0.5) / _HEAD_SS - 0.5,
                   across=(np.arange(_ACROSS) + 0.5) / _ACROSS - 0.5)


def _flagellum_samples(pts_px: np.ndarray, opt: _Optics, p: float):
    """Sample points (rows, cols) and weights of the tapered ribbon along ``pts_px``
    ((M, 2) as (column, row) px, at least 2 points)."""
    fine, u = _densify(pts_px, _SUBSAMPLE_PX)
    tang = np.gradient(fine, axis=0)
    tang /= np.maximum(np.hypot(tang[:, 0], tang[:, 1]), 1e-12)[:, None]
    nrm = np.stack([-tang[:, 1], tang[:, 0]], axis=1)
    frac = u / max(u[-1], 1e-12)
    width_px = (opt.w0 + (opt.w1 - opt.w0) * frac) / p
    seg = np.full(len(u), _SUBSAMPLE_PX if len(u) < 2 else u[1] - u[0])
    seg[0] *= 0.5
    seg[-1] *= 0.5
    off = width_px[:, None] * opt.across[None, :]  # (M, A) px
    xs = fine[:, 0:1] + off * nrm[:, 0:1]
    ys = fine[:, 1:2] + off * nrm[:, 1:2]
    wt = opt.rho_flag * (width_px * seg)[:, None] / _ACROSS * np.ones_like(off)
    return ys.ravel(), xs.ravel(), wt.ravel()


def _head_samples(hc: np.ndarray, axis: np.ndarray, opt: _Optics):
    """Supersampled filled ellipse centred on ``hc`` (column, row px), long axis along
    ``axis``: sample rows, cols and weights."""
    nax = np.hypot(*axis)
    ux, uy = (axis / nax) if nax > 1e-9 else (1.0, 0.0)
    ext = int(np.ceil(max(opt.a_ax, opt.b_ax))) + 1
    cr, cc_ = int(round(hc[1])), int(round(hc[0]))
    gr, gc = np.mgrid[cr - ext:cr + ext + 1, cc_ - ext:cc_ + ext + 1]
    ss = opt.ss
    sr = np.broadcast_to(gr[..., None, None] + ss[:, None], gr.shape + (4, 4))
    sc = np.broadcast_to(gc[..., None, None] + ss[None, :], gc.shape + (4, 4))
    sr = sr.reshape(-1)
    sc = sc.reshape(-1)
    dx, dy = sc - hc[0], sr - hc[1]
    along = dx * ux + dy * uy
    perp = -dx * uy + dy * ux
    inside = (along / opt.a_ax) ** 2 + (perp / opt.b_ax) ** 2 <= 1.0
    return sr[inside], sc[inside], np.full(int(inside.sum()), opt.rho_head / _HEAD_SS**2)


def _blurred_signal(rows, cols, wts, shape, opt: _Optics) -> np.ndarray:
    """The samples splatted and blurred by the PSF into an (H, W) float32 image."""
    h, w = shape
    sig = np.zeros(shape, np.float32)
    if len(rows):
        r_lo = max(int(np.floor(rows.min())) - opt.pad, 0)
        r_hi = min(int(np.ceil(rows.max())) + opt.pad + 1, h)
        c_lo = max(int(np.floor(cols.min())) - opt.pad, 0)
        c_hi = min(int(np.ceil(cols.max())) + opt.pad + 1, w)
        if r_hi > r_lo and c_hi > c_lo:
            acc = np.zeros((r_hi - r_lo, c_hi - c_lo), np.float64)
            _splat(acc, rows - r_lo, cols - c_lo, wts)
            sig[r_lo:r_hi, c_lo:c_hi] = ndi.gaussian_filter(acc, opt.sig_px, truncate=4.0)
    return sig


@numba.njit(cache=True, nogil=True)
def _expose_nb(sig, base, illum, z, gain_t, sign, read_var, gain, full, noise,
               out):  # pragma: no cover - compiled
    """:func:`_expose_reference` in one pass, in float32 as NumPy computes it."""
    h, w = sig.shape
    g = np.float32(gain_t)
    rv = np.float32(read_var)
    gn = np.float32(gain)
    fs = np.float32(full)
    zero = np.float32(0.0)
    for r in range(h):
        for c in range(w):
            clean = g * (base[r, c] + np.float32(sign) * (illum[r, c] * sig[r, c]))
            v = clean
            if noise:
                var = rv + gn * max(clean, zero)
                v = clean + np.sqrt(var) * z[r, c]
            q = np.rint(v * fs)
            out[r, c] = min(max(q, zero), fs)


def _expose(sig: np.ndarray, cam: _Camera, prm: RenderParams, rng) -> np.ndarray:
    """One camera frame: flicker, shot and read noise, quantisation (compiled; the same
    random numbers and values as :func:`_expose_reference`)."""
    gain_t = 1.0 + (prm.flicker * rng.standard_normal() if prm.flicker else 0.0)
    noise = cam.sigma_bg > 0
    z = (rng.standard_normal(prm.shape, dtype=np.float32) if noise
         else np.zeros((1, 1), np.float32))
    out = np.empty(prm.shape, prm.dtype)
    _expose_nb(np.ascontiguousarray(sig, np.float32), cam.base, cam.illum, z, gain_t,
               -1.0 if prm.invert else 1.0, cam.read_var, cam.gain, cam.full, noise, out)
    return out


def _expose_reference(sig: np.ndarray, cam: _Camera, prm: RenderParams, rng) -> np.ndarray:
    """One camera frame: flicker, shot and read noise, quantisation."""
    gain_t = 1.0 + (prm.flicker * rng.standard_normal() if prm.flicker else 0.0)
    if prm.invert:
        clean = gain_t * (cam.base - cam.illum * sig)
    else:
        clean = gain_t * (cam.base + cam.illum * sig)
    if cam.sigma_bg > 0:
        var = cam.read_var + cam.gain * np.clip(clean, 0.0, None)
        noisy = clean + np.sqrt(var) * rng.standard_normal(prm.shape, dtype=np.float32)
    else:
        noisy = clean
    return np.clip(np.rint(noisy * cam.full), 0, cam.full).astype(prm.dtype)


def _check_cell(mid: np.ndarray, head: np.ndarray, what: str) -> None:
    if mid.ndim != 3 or mid.shape[2] != 2:
        raise InputError(f"render_frames: {what}midlines must have shape (T, N, 2), got "
                         f"{mid.shape}")
    if head.shape != (mid.shape[0], 2):
        raise InputError(
            f"render_frames: {what}head_um must have shape ({mid.shape[0]}, 2), got "
            f"{head.shape}"
        )


def _cell_samples(mid_t, head_t, origin, prm: RenderParams, opt: _Optics):
    """Sample points of one cell in one frame (None where its head is NaN: absent)."""
    if not np.isfinite(head_t).all():
        return None
    h = prm.shape[0]
    p = float(prm.pixel_size_um)
    curve = mid_t[np.isfinite(mid_t).all(axis=1)]
    pts_px = (curve - origin) / p  # (x, y) in px: (column, row) below
    hc = (head_t - origin) / p
    if prm.y_axis == "up":  # y up the screen: row = H - 1 - y
        pts_px[:, 1] = (h - 1) - pts_px[:, 1]
        hc[1] = (h - 1) - hc[1]
    parts = []
    if len(pts_px) >= 2:
        parts.append(_flagellum_samples(pts_px, opt, p))
        axis = pts_px[0] - hc
    else:
        axis = np.array([1.0, 0.0])
    parts.append(_head_samples(hc, axis, opt))
    return parts


def iter_render_frames(
    midlines_um: np.ndarray,
    head_um: np.ndarray,
    *,
    params: RenderParams | None = None,
    other_cells: Sequence[tuple[np.ndarray, np.ndarray]] = (),
    **options,
) -> Iterator[np.ndarray]:
    """Render frames chunk by chunk (bounded memory); see :func:`render_frames`.

    Yields
    ------
    ndarray, shape (k, H, W), uint8 or uint16
        Consecutive chunks of at most ``chunk_frames`` frames.
    """
    mid = np.asarray(midlines_um, dtype=float)
    head = np.asarray(head_um, dtype=float)
    _check_cell(mid, head, "")
    others = [(np.asarray(m, dtype=float), np.asarray(hh, dtype=float))
              for m, hh in other_cells]
    for j, (m, hh) in enumerate(others):
        _check_cell(m, hh, f"other cell {j}: ")
        if m.shape[0] != mid.shape[0]:
            raise InputError(f"render_frames: other cell {j} has {m.shape[0]} frames, the "
                             f"cell {mid.shape[0]}")
    prm = _render_params(params, options)
    h, w = prm.shape
    p = float(prm.pixel_size_um)
    origin = (default_origin_um(mid, head, prm.shape, pixel_size_um=p) if prm.origin_um is None
              else np.asarray(prm.origin_um, dtype=float))
    rng = np.random.default_rng(prm.seed)
    cam = _camera(prm, rng)
    opt = _optics(prm)
    n_t = mid.shape[0]
    for a in range(0, n_t, prm.chunk_frames):
        b = min(n_t, a + prm.chunk_frames)
        out = np.empty((b - a, h, w), dtype=prm.dtype)
        for k, t in enumerate(range(a, b)):
            parts = []
            for m, hh in [(mid, head), *others]:
                parts += _cell_samples(m[t], hh[t], origin, prm, opt) or []
            if parts:
                rows, cols, wts = (np.concatenate(x) for x in zip(*parts, strict=True))
            else:
                rows = cols = wts = np.empty(0)
            out[k] = _expose(_blurred_signal(rows, cols, wts, prm.shape, opt), cam, prm, rng)
        yield out


def render_frames(
    midlines_um: np.ndarray,
    head_um: np.ndarray,
    *,
    params: RenderParams | None = None,
    other_cells: Sequence[tuple[np.ndarray, np.ndarray]] = (),
    **options,
) -> np.ndarray:
    """Render a tethered cell into dark-field camera frames with known ground truth.

    Parameters
    ----------
    midlines_um : ndarray, shape (T, N, 2), µm
        Flagellar midlines, head (neck) first; NaN points are skipped. Spacing ≤ 1 µm; the
        curve is densified with a cubic spline.
    head_um : ndarray, shape (T, 2), µm
        Head centres. The head's long axis points from here to ``midlines_um[t, 0]``. A
        NaN head: the cell is not drawn in that frame.
    params : RenderParams, optional
        The microscope and camera (default ``RenderParams()``).
    other_cells : sequence of (midlines_um, head_um), optional
        More cells drawn into the same frames (each (T, N', 2) and (T, 2) µm, NaN head:
        absent), e.g. a cell that crosses the first one.
    **options
        Fields of :class:`RenderParams` (``pixel_size_um``, ``shape``, ``snr``, ``seed``,
        ...) that replace those of ``params``.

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
    prm = _render_params(params, options)
    chunks = list(iter_render_frames(np.asarray(midlines_um), head_um, params=prm,
                                     other_cells=other_cells))
    if not chunks:
        return np.empty((0, *prm.shape), prm.dtype)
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
