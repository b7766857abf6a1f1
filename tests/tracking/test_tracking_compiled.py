"""Compiled tracking kernels against their readable references (exact or to rounding)."""

import numpy as np
import pytest

from flagella.tracking.background import Background


@pytest.mark.parametrize("shape", [(64, 48), (37, 5), (1, 6), (3, 2), (7, 1)])
@pytest.mark.parametrize("dtype", [np.uint16, np.uint8, np.float64])
@pytest.mark.parametrize("flat", [True, False])
@pytest.mark.parametrize("invert", [False, True])
def test_smoothed_foreground_equals_scipy_reference(shape, dtype, flat, invert):
    rng = np.random.default_rng(3)
    full = (shape[0] + 9, shape[1] + 4)
    image = rng.normal(100.0, 5.0, full).astype(np.float32)
    inv_flat = rng.uniform(0.8, 1.2, full).astype(np.float32) if flat else None
    bg = Background(image=image, inv_flat=inv_flat, noise_sigma=1.0,
                    smooth_sigma_px=0.3 / 0.34, invert=invert, saturation_level=65535.0)
    frame = rng.integers(0, 250, full).astype(dtype)
    roi = frame[5:5 + shape[0], 3:3 + shape[1]]  # a non-contiguous view, offset
    got = bg.smoothed_foreground(roi, 5, 3)
    ref = bg.smoothed_foreground_reference(roi, 5, 3)
    assert got.dtype == ref.dtype == np.float32
    np.testing.assert_allclose(got, ref, rtol=1e-6, atol=1e-5)


@pytest.mark.parametrize("connectivity", [8, 4])
def test_label_regions_equal_scipy_reference(connectivity):
    from flagella.tracking.threshold import label_regions, label_regions_reference

    rng = np.random.default_rng(5)
    for _ in range(200):
        h, w = rng.integers(1, 40, 2)
        v = rng.normal(size=(h, w))
        m = v > rng.uniform(-1.0, 1.5)
        got = label_regions(m, v, connectivity=connectivity)
        ref = label_regions_reference(m, v, connectivity=connectivity)
        np.testing.assert_array_equal(got[0], ref[0])  # same numbering as ndi.label
        assert got[1] == ref[1]
        np.testing.assert_array_equal(got[2], ref[2])
        np.testing.assert_array_equal(got[3][1:], ref[3][1:])
        np.testing.assert_array_equal(got[4][1:], ref[4][1:])


def test_median_axis0_equals_numpy():
    from flagella.tracking.background import _median_axis0

    rng = np.random.default_rng(7)
    for k in (1, 4, 7, 64):
        f = rng.integers(0, 4000, (k, 9, 11)).astype(np.uint16)
        np.testing.assert_array_equal(_median_axis0(f),
                                      np.median(f.astype(np.float32), axis=0))
    g = rng.normal(size=(6, 5, 4))
    g[2, 1, 1] = np.nan
    np.testing.assert_array_equal(_median_axis0(g), np.median(g.astype(np.float32), axis=0))


@pytest.mark.parametrize("dtype", [np.uint16, np.float64])
def test_median_outside_the_cell_equals_the_sorting_reference(dtype):
    from flagella.tracking.background import _median_outside, _median_outside_reference

    rng = np.random.default_rng(11)
    for k in (1, 2, 3, 8, 9, 64):
        f = rng.integers(0, 30, (k, 7, 13)).astype(dtype)  # many ties
        spatial = rng.normal(size=(7, 13)).astype(np.float32)
        for frac in (0.0, 0.1, 0.5, 0.95):
            masks = rng.random(f.shape) < frac
            np.testing.assert_array_equal(_median_outside(f, masks, spatial),
                                          _median_outside_reference(f, masks, spatial))


def test_robust_sigma_equals_numpy():
    from flagella.tracking.background import robust_sigma

    rng = np.random.default_rng(13)
    for n in (1, 2, 3, 10, 1001, 4096):
        x = rng.normal(size=n).astype(np.float32)
        x[::5] = np.round(x[::5])  # ties
        x64 = x.astype(np.float64)
        assert robust_sigma(x) == 1.4826 * np.median(np.abs(x64 - np.median(x64)))
    y = rng.normal(size=(30, 20))
    y[1, 2], y[3, 4] = np.nan, np.inf
    z = y[np.isfinite(y)]
    assert robust_sigma(y) == 1.4826 * np.median(np.abs(z - np.median(z)))
    assert np.isnan(robust_sigma(np.array([np.nan])))


def test_compiled_refinement_equals_the_reference_on_rendered_frames():
    """The one-call compiled refinement gives the step-by-step reference's midline to the
    bit, on the paths the tracker hands it for rendered frames (and the same None)."""
    import flagella.tracking.frame as frame_mod
    from flagella.synthetic import synthetic_recording
    from flagella.synthetic.microscope import render_frames
    from flagella.tracking import TrackingParams, track_frames
    from flagella.tracking.refine import refine_midline_reference
    from flagella.tracking.refine_compiled import refine_midline

    syn = synthetic_recording(duration_s=0.06, point_spacing_um=0.3, seed=2)
    frames = render_frames(syn.midlines_true_um, syn.head_um, shape=(260, 300), seed=4)
    calls = []

    def capture(g, path, **kw):
        calls.append((np.array(g), np.array(path), kw))
        return refine_midline(g, path, **kw)

    mp = pytest.MonkeyPatch()
    mp.setattr(frame_mod, "refine_midline", capture)
    try:
        track_frames(frames, pixel_size_um=0.34, fps=500.0,
                     params=TrackingParams(n_workers=1))
    finally:
        mp.undo()
    assert len(calls) >= 30
    short = []
    for g, path, kw in calls:
        for k in (4, 6):  # short paths: None from both
            short.append((g, path[:k], kw))
    n_none = 0
    for g, path, kw in calls + short:
        got = refine_midline(g, path, **kw)
        ref = refine_midline_reference(g, path, **kw)
        assert (got is None) == (ref is None)
        if got is None:
            n_none += 1
            continue
        np.testing.assert_array_equal(got.points_xy, ref.points_xy)
        np.testing.assert_array_equal(got.amplitude, ref.amplitude)
        assert got.length_px == ref.length_px
        assert got.tip_extended_px == ref.tip_extended_px
    assert n_none >= len(short) // 2


def test_skeleton_is_scikit_images_skeletonize():
    """The thinning kernel loaded without importing skimage.morphology gives
    skimage.morphology.skeletonize's skeleton (random blobs, lines, empty, one pixel)."""
    from scipy import ndimage as ndi
    from skimage.morphology import skeletonize

    from flagella.tracking.skeleton import skeleton

    rng = np.random.default_rng(17)
    masks = [np.zeros((4, 5), bool), np.ones((1, 1), bool), np.ones((3, 9), bool)]
    for _ in range(200):
        h, w = rng.integers(1, 50, 2)
        field = ndi.gaussian_filter(rng.random((h, w)), rng.uniform(0.5, 3.0))
        masks.append(field > np.quantile(field, rng.uniform(0.3, 0.8)))
    for m in masks:
        got = skeleton(m)
        assert got.dtype == bool and got.shape == m.shape
        np.testing.assert_array_equal(got, skeletonize(m))
