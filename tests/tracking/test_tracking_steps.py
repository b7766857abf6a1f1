"""Each tracking step against an independent truth (analytic shapes, reference code)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage as ndi
from skimage.draw import line

from flagella.errors import ParameterError
from flagella.synthetic.microscope import render_frames
from flagella.tracking import TrackingParams, estimate_background, estimate_tether, fit_head
from flagella.tracking.head import distance_transform
from flagella.tracking.refine import (
    UniformCubicSpline,
    design_matrix,
    fit_pspline,
    ridge_offsets,
    ridge_offsets_numpy,
)
from flagella.tracking.skeleton import (
    count_holes,
    longest_path,
    longest_path_numpy,
    path_length,
    skeleton,
)
from flagella.tracking.threshold import hysteresis_mask, threshold_search


# ---------------------------------------------------------------- skeleton and paths
def _tree(seed):
    """A random pixel tree: a long polyline with a few short side branches."""
    rng = np.random.default_rng(seed)
    img = np.zeros((80, 90), bool)
    pts = np.cumsum(rng.integers(-3, 4, (12, 2)), axis=0) + [40, 45]
    pts = np.clip(pts, 1, [78, 88])
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        rr, cc = line(*a, *b)
        img[rr, cc] = True
    return skeleton(ndi.binary_dilation(img))


@pytest.mark.parametrize("seed", range(6))
def test_longest_path_compiled_equals_reference(seed):
    sk = _tree(seed)
    fast = longest_path(sk)
    ref = longest_path_numpy(sk)
    assert path_length(fast) == pytest.approx(path_length(ref), rel=1e-12)
    # a path: consecutive pixels are 8-neighbours, no pixel twice
    assert np.abs(np.diff(fast, axis=0)).max() <= 1
    assert len({tuple(p) for p in fast}) == len(fast)


def test_longest_path_of_a_straight_line_with_a_spur():
    img = np.zeros((20, 40), bool)
    img[10, 5:35] = True  # 29 px long
    img[4:10, 20] = True  # spur
    path = longest_path(img)
    assert {tuple(path[0]), tuple(path[-1])} == {(10, 5), (10, 34)}
    assert path_length(path) == pytest.approx(29.0)


def test_count_holes():
    m = np.zeros((30, 30), bool)
    m[5:25, 5:25] = True
    assert count_holes(m) == 0
    m[10:13, 10:13] = False
    m[18:20, 18:21] = False
    assert count_holes(m) == 2
    m[15, 15] = False  # a one-pixel pinhole is below min_area_px
    assert count_holes(m) == 2
    m[12, 5:11] = False  # opening a hole to the outside makes it no hole
    assert count_holes(m) == 1


def test_distance_transform_equals_scipy():
    rng = np.random.default_rng(0)
    m = ndi.binary_opening(rng.random((40, 50)) > 0.3)
    ref = ndi.distance_transform_edt(np.pad(m, 1))[1:-1, 1:-1]
    np.testing.assert_allclose(distance_transform(m), ref, atol=1e-9)


# ---------------------------------------------------------------- splines and ridges
def test_pspline_reproduces_cubics_and_matches_lstsq():
    u = np.linspace(0, 10, 200)
    y = np.stack([1 + 0.5 * u - 0.2 * u**2 + 0.03 * u**3, np.sin(u)], axis=1)
    spl = fit_pspline(u, y[:, :1], knot_spacing=2.0, penalty=0.0)
    np.testing.assert_allclose(spl(u)[:, 0], y[:, 0], atol=1e-8)  # cubics are in the space
    # the compiled normal equations equal a dense least-squares solve
    spl2 = fit_pspline(u, y, knot_spacing=1.0, penalty=0.0)
    A = design_matrix(u, 10.0, spl2.n_intervals)
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    np.testing.assert_allclose(spl2.coefs, coef, atol=1e-6)


def test_spline_derivatives_compiled_and_numpy_agree():
    rng = np.random.default_rng(1)
    spl = UniformCubicSpline(length=7.0, n_intervals=5, coefs=rng.normal(size=(8, 2)))
    u = np.linspace(0, 7, 50)
    for d in (0, 1, 2):
        fast = spl(u, d)  # 2-D curves take the compiled path
        # the NumPy path: each coordinate as a 1-column curve
        slow = np.concatenate([UniformCubicSpline(7.0, 5, spl.coefs[:, k:k + 1])(u, d)
                               for k in range(2)], axis=1)
        np.testing.assert_allclose(fast, slow, atol=1e-10)
    # derivative = finite difference of the value
    h = 1e-5
    fd = (spl(u[1:-1] + h) - spl(u[1:-1] - h)) / (2 * h)
    np.testing.assert_allclose(spl(u[1:-1], 1), fd, atol=1e-6)


def _gauss_line(shape, y0, sigma=1.3):
    yy = np.arange(shape[0])[:, None] * np.ones(shape)
    return np.exp(-((yy - y0) ** 2) / (2 * sigma**2)).astype(np.float32)


@pytest.mark.parametrize("y0", [20.0, 20.23, 20.5, 20.81])
def test_ridge_finds_a_gaussian_line_sub_pixel(y0):
    img = _gauss_line((41, 30), y0)
    pts = np.stack([np.linspace(5, 25, 11), np.full(11, 20.0)], axis=1)
    nrm = np.tile([0.0, 1.0], (11, 1))
    off, amp = ridge_offsets(img, pts, nrm, halfwidth_px=3.0)
    # bilinear interpolation of pixel samples: a pixel-locking bias below 0.02 px
    np.testing.assert_allclose(pts[:, 1] + off, y0, atol=0.02)
    np.testing.assert_allclose(amp, 1.0, atol=0.1)
    off_ref, amp_ref = ridge_offsets_numpy(img, pts, nrm, halfwidth_px=3.0)
    np.testing.assert_allclose(off, off_ref, atol=1e-6)
    np.testing.assert_allclose(amp, amp_ref, atol=1e-5)


# ---------------------------------------------------------------- head and tether
@pytest.mark.parametrize("angle", [0.0, 0.6, 2.0])
def test_head_ellipse_fit_on_a_rendered_head(angle):
    p = 0.34
    hc = np.array([20.13, 17.71])
    ax = np.array([np.cos(angle), np.sin(angle)])
    s = np.arange(0, 30, 0.3)
    mid = (hc + 2.5 * ax) + s[:, None] * ax  # a straight flagellum leaving the head
    fr = render_frames(mid[None], hc[None], pixel_size_um=p, shape=(130, 150),
                       origin_um=(0.0, 0.0), snr=np.inf, background_unevenness=0.0,
                       y_axis="down")[0]  # pixel (column, row) = (x, y) / p: the steps' frame
    g = ndi.gaussian_filter(fr.astype(np.float32) - np.median(fr), 0.3 / p)
    mask = g > 0.1 * np.percentile(g, 99.9)
    lab, _ = ndi.label(mask)
    mask = lab == lab[int(round(hc[1] / p)), int(round(hc[0] / p))]
    dt = distance_transform(mask)
    hw = float(np.median(dt[skeleton(mask)]))  # mostly the flagellum's half-width
    head = fit_head(g, mask, flagellum_halfwidth_px=hw, margin_px=1.5,
                    blur_sigma_px=np.hypot(0.3, 0.3) / p, front_xy_px=(hc + 6 * ax) / p,
                    near_xy_px=hc / p)
    assert np.hypot(*(head.centre * p - hc)) < 0.05
    assert head.semi_major_px * p == pytest.approx(2.25, rel=0.12)
    assert head.semi_minor_px * p == pytest.approx(1.4, rel=0.12)
    assert abs(np.sin(head.angle_rad - angle)) < 0.05


def test_tether_least_squares_and_fixed_offset():
    rng = np.random.default_rng(0)
    ang = np.linspace(0.2, 1.4, 200)
    u = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    tether = np.array([3.0, -2.0])
    head = tether + 2.5 * u + rng.normal(0, 0.02, u.shape)
    p, d = estimate_tether(head, u, default_offset_um=1.0)
    np.testing.assert_allclose(p, tether, atol=0.02)
    assert d == pytest.approx(2.5, abs=0.02)
    # no rotation: the offset cannot be identified, the default is used
    still = tether + 2.5 * u[:1] + np.zeros((50, 2))
    p, d = estimate_tether(still, np.repeat(u[:1], 50, axis=0), default_offset_um=2.5)
    np.testing.assert_allclose(p, tether, atol=1e-9)
    assert d == 2.5


# ---------------------------------------------------------------- background, thresholds
def test_background_and_flat_field_are_removed():
    from tracking_truth import make_movie

    movie = make_movie(0.1, seed=7, background_unevenness=0.5, n_debris=6)
    bg = estimate_background(movie.frames[::2], pixel_size_um=0.34)
    assert bg.inv_flat is not None
    fg = np.stack([bg.foreground(f) for f in movie.frames[:10]])
    # where the cell is (from the truth, grown by 5 µm): excluded
    cell = np.zeros(fg.shape[1:], bool)
    for t in range(10):
        pts = np.concatenate([movie.syn.midlines_true_um[t], movie.syn.head_um[t:t + 1]])
        xy = np.round((pts - movie.origin) / 0.34).astype(int)
        cell[cell.shape[0] - 1 - xy[:, 1], xy[:, 0]] = True  # y up: row = H - 1 - y / p
    cell = ndi.binary_dilation(cell, iterations=15)
    # away from the cell the foreground is flat: its median in every 20x20 tile is ~0
    sig = bg.noise_sigma * (2 * np.sqrt(np.pi) * bg.smooth_sigma_px)  # raw-pixel noise
    tiles = fg[:, :280, :320].reshape(10, 14, 20, 16, 20).transpose(1, 3, 0, 2, 4)
    free = ~cell[:280, :320].reshape(14, 20, 16, 20).any(axis=(1, 3))
    med = np.median(tiles.reshape(14, 16, -1), axis=2)[free]
    assert free.sum() > 100
    assert np.median(np.abs(med)) < 0.1 * sig
    # static debris is part of the background, not of the foreground
    assert np.max(np.abs(med)) < 0.3 * sig


def test_threshold_search_lowers_until_the_targets():
    g = np.zeros((60, 80), np.float32)
    g[30, 10:70] = np.linspace(10, 1, 60)  # a line that fades: lower thresholds see more
    g = ndi.gaussian_filter(g, 1.0) * 5
    thr, lab, comp, _ = threshold_search(g, expected_area_px=None, expected_length_px=50,
                                         floor=0.01, step=0.9)
    assert comp > 0
    m = lab == comp
    assert np.count_nonzero(skeleton(m)) >= 50
    # a higher threshold (one step back) would not have reached the length
    lab2, _ = ndi.label(g > thr / 0.9, structure=np.ones((3, 3)))
    sizes = [np.count_nonzero(skeleton(lab2 == k)) for k in range(1, lab2.max() + 1)]
    assert max(sizes) < 50


def test_hysteresis_mask_keeps_dim_parts_connected_to_bright_ones():
    g = np.zeros((20, 40))
    g[10, 2:20] = 10.0
    g[10, 20:30] = 2.0  # dim continuation
    g[3, 30:35] = 2.0  # dim and isolated
    m = hysteresis_mask(g, 1.0, 5.0)
    assert m[10, 2:30].all() and not m[3, 30:35].any()


def test_params_validation_and_toml(tmp_path):
    with pytest.raises(ParameterError, match="threshold_method"):
        TrackingParams(threshold_method="otsu")
    with pytest.raises(ParameterError, match="knot_spacing_um"):
        TrackingParams(knot_spacing_um=-1)
    with pytest.raises(ParameterError, match="output_spacing_um"):
        TrackingParams(output_spacing_um=2.0)
    with pytest.raises(ParameterError, match="unknown parameter"):
        TrackingParams.from_dict({"knot_spacing": 2})
    p = TrackingParams(knot_spacing_um=3.0, tether_um=(1.0, 2.0), extend_tip=False)
    path = p.to_toml(tmp_path / "t.toml")
    assert TrackingParams.from_toml(path) == p
