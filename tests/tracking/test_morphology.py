"""The background model's NumPy image operations against scipy.ndimage: equal to the bit
(the tracker's midlines must not depend on which one ran)."""

import numpy as np
import pytest
from scipy import ndimage as ndi

from flagella.tracking import morphology as mo

SHAPES = [(256, 256), (37, 51), (8, 300), (1, 9), (5, 1)]


def _image(shape, seed):
    rng = np.random.default_rng(seed)
    y, x = np.mgrid[: shape[0], : shape[1]]
    smooth = 300 + 40 * np.sin(x / 17.0) * np.cos(y / 23.0)
    return (smooth + rng.normal(0, 5, shape) + 200 * (rng.random(shape) < 0.01)).astype(
        np.float32)


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("size", [3, 7, 11])
def test_grey_opening_and_closing(shape, size):
    a = _image(shape, 1)
    np.testing.assert_array_equal(mo.grey_opening(a, size), ndi.grey_opening(a, size=size))
    np.testing.assert_array_equal(mo.grey_closing(a, size), ndi.grey_closing(a, size=size))


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("sigma", [0.7, 1.5, 3.5, 5.5])
def test_gaussian_filter(shape, sigma):
    a = _image(shape, 2)
    got = mo.gaussian_filter(a, sigma)
    assert got.dtype == np.float32
    np.testing.assert_array_equal(got, ndi.gaussian_filter(a, sigma))


@pytest.mark.parametrize(("shape", "zoom"), [
    ((256, 256), (2.0, 2.0)), ((256, 256), (511 / 256, 2.0)), ((37, 51), (75 / 37, 101 / 51)),
    ((64, 80), (3.0, 1.5)), ((64, 80), (0.5, 0.75)), ((2, 3), (4.0, 2.0)), ((1, 5), (3.0, 2.0))])
def test_zoom_linear(shape, zoom):
    a = _image(shape, 3)
    want = ndi.zoom(a, zoom, order=1, grid_mode=True, mode="nearest")
    got = mo.zoom_linear(a, zoom)
    assert got.shape == want.shape and got.dtype == want.dtype
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("iterations", [1, 4, 9])
def test_dilate_cross(iterations):
    rng = np.random.default_rng(4)
    cross = ndi.generate_binary_structure(2, 1)
    for shape in [(40, 60), (3, 17), (1, 1)]:
        m = rng.random(shape) < 0.02
        m[0, -1] = True  # at the edge: nothing may enter from beyond it
        np.testing.assert_array_equal(
            mo.dilate_cross(m, iterations),
            ndi.binary_dilation(m, structure=cross, iterations=iterations))


def test_tracking_does_not_import_scipy_ndimage(default_movie):
    """Tracking a recording (the background model, every frame) in a fresh process leaves
    scipy.ndimage unloaded: its import took ~0.5 s on the start-up's critical path."""
    import subprocess
    import sys

    code = ("import sys\n"
            "from flagella.tracking import TrackingParams, track_video\n"
            f"r = track_video({str(default_movie.path)!r}, progress=False,\n"
            "                params=TrackingParams(n_workers=1))\n"
            "assert r.n_tracked > 0.9 * r.recording.n_frames\n"
            "print('scipy.ndimage' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
