"""Curvature and resampling against analytic curves."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flagella.analysis.curvature import curvature_three_point
from flagella.analysis.resample import resample_midlines


def _arc(radius, n, spacing, ccw=True):
    th = np.arange(n) * spacing / radius
    sign = 1 if ccw else -1
    return np.stack([radius * np.sin(th), sign * radius * (1 - np.cos(th))], axis=1)


@given(radius=st.floats(4.0, 200.0), spacing=st.floats(0.2, 1.5), ccw=st.booleans())
@settings(max_examples=40, deadline=None, derandomize=True)
def test_circle_has_curvature_one_over_radius_with_sign(radius, spacing, ccw):
    pts = _arc(radius, 30, spacing, ccw)[None]
    res, s, _ = resample_midlines(pts, ds_um=0.9)
    c = curvature_three_point(res)[0]
    c = c[np.isfinite(c)]
    expected = (1 if ccw else -1) / radius
    # cubic spline through chord-parametrised points: tiny error except at the ends
    # the natural (zero-curvature) end condition of the spline disturbs ~3 point spacings
    k = int(np.ceil(3 * spacing / 0.9)) + 1
    np.testing.assert_allclose(c[k:-k], expected, rtol=4e-3, atol=2e-4)


def test_resample_skips_untracked_points_and_measures_length():
    x = np.linspace(0, 20, 21)
    line = np.stack([x, np.zeros_like(x)], axis=1)[None].copy()
    line[0, 5] = np.nan
    line[0, 15:] = np.nan
    pts, s, lengths = resample_midlines(line, ds_um=0.9)
    assert lengths[0] == pytest.approx(14.0)
    ok = np.isfinite(pts[0, :, 0])
    np.testing.assert_allclose(pts[0, ok, 0], s[ok], atol=1e-12)
    assert s[ok][-1] <= 14.0 < s[ok][-1] + 0.9


def test_resample_rejects_bad_shape():
    from flagella.errors import ParameterError

    with pytest.raises(ParameterError, match="shape"):
        resample_midlines(np.zeros((3, 4)))
