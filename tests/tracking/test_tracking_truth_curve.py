"""The distance to a true midline, used by the benchmarks (``synthetic.tracking_errors``)
and, written separately, by the tests (``tracking_truth.dense_true_curve``), against an
analytic truth: points at known offsets from a circular arc given by a few samples."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree
from tracking_truth import dense_true_curve

from flagella.synthetic.tracking_errors import distances_to_truth, true_curve

R_UM = 12.0


def _arc(theta):
    return np.stack([R_UM * np.cos(theta), R_UM * np.sin(theta)], axis=-1)


@pytest.fixture(scope="module")
def arc_and_points():
    samples = _arc(np.linspace(0.0, 2.5, 40))  # the "true midline": 40 points, 30 µm
    rng = np.random.default_rng(4)
    theta = rng.uniform(0.4, 2.3, 200)  # away from the ends and the straight extension
    offset = rng.uniform(-0.3, 0.3, 200)
    pts = np.stack([(R_UM + offset) * np.cos(theta), (R_UM + offset) * np.sin(theta)], -1)
    return samples, pts, np.abs(offset)


def test_library_distance_is_the_analytic_one(arc_and_points):
    samples, pts, expected = arc_and_points
    (d,) = distances_to_truth(pts[None], samples[None])
    assert np.allclose(d, expected, atol=0.006)  # the dense curve's 0.005-µm spacing


def test_tests_own_curve_is_the_library_curve_and_the_analytic_one(arc_and_points):
    samples, pts, expected = arc_and_points
    u_lib, dense_lib = true_curve(samples)
    u_test, dense_test = dense_true_curve(samples)
    assert np.array_equal(u_lib, u_test)
    assert np.allclose(dense_lib, dense_test, atol=1e-12)
    on_arc = dense_lib[u_lib >= 0]
    assert np.allclose(np.hypot(*on_arc.T), R_UM, atol=1e-4)  # the spline is the circle
    assert np.allclose(cKDTree(dense_test).query(pts)[0], expected, atol=0.006)
