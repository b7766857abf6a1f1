"""Property tests of issue 18's statistics (hypothesis): the closed-form R maximum is the
grid search's, BC bootstrap intervals contain their estimate or are refused, the
whole-beat rotation is exact for a steady rotation with any periodic wobble, circular
statistics do not see whole turns, and hostile series give no number rather than a wrong
one."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flagella.analysis.correlation import (
    correlation_assessment,
    max_correlation,
    second_harmonic_correlation,
)
from flagella.analysis.harmonics import bootstrap_interval
from flagella.analysis.population import circular_statistics
from flagella.analysis.rotation import whole_beat_rotation

SET = settings(max_examples=40, deadline=None, derandomize=True)


@SET
@given(seed=st.integers(0, 10_000), offset=st.floats(-0.05, 0.05),
       phi0=st.floats(0, 2 * np.pi))
def test_closed_form_R_is_the_grid_maximum(seed, offset, phi0):
    rng = np.random.default_rng(seed)
    c2 = rng.uniform(0.005, 0.05, 60)
    phi = rng.uniform(-np.pi, np.pi, 60)
    a = c2 * np.sin(phi + phi0) + rng.normal(0, 0.01, 60) + offset
    r, _ = max_correlation(a, c2, phi)
    grid = second_harmonic_correlation(a, c2, phi)
    assert abs(r - grid.R) < 1e-7 and -1 - 1e-12 <= r <= 1 + 1e-12


@SET
@given(seed=st.integers(0, 10_000), shift=st.floats(-3, 3), n=st.integers(10, 400))
def test_bc_interval_contains_its_estimate_or_is_refused(seed, shift, n):
    r = np.random.default_rng(seed).normal(0, 1, n)
    ci = bootstrap_interval(shift, r)
    if ci is not None:
        assert ci[0] <= shift <= ci[1]
    else:
        frac = np.mean(r < shift)
        assert frac < 0.05 or frac > 0.95  # outside the central 95 %: not described


@SET
@given(om=st.floats(-1, 1), f0=st.floats(8, 40), amp=st.floats(0, 0.5),
       ph=st.floats(0, 2 * np.pi), n=st.integers(300, 3000))
def test_whole_beat_rotation_is_exact_for_a_steady_rotation(om, f0, amp, ph, n):
    fps = 500.0
    t = np.arange(n) / fps
    a = 2 * np.pi * om * t + amp * np.sin(2 * np.pi * f0 * t + ph) + 0.5 * amp * np.cos(
        4 * np.pi * f0 * t)
    wb = whole_beat_rotation(a, fps=fps, beat_hz=f0)
    assert abs(wb["mean_hz"] - om) < 2e-3 * (1 + amp)
    assert wb["ci95"][0] <= wb["mean_hz"] <= wb["ci95"][1]


@SET
@given(seed=st.integers(0, 10_000), turns=st.integers(-3, 3))
def test_circular_statistics_ignore_whole_turns(seed, turns):
    v = np.random.default_rng(seed).uniform(-np.pi, np.pi, 7)
    a, b = circular_statistics(v), circular_statistics(v + 2 * np.pi * turns)
    assert abs(np.angle(np.exp(1j * (a["mean"] - b["mean"])))) < 1e-9
    assert abs(a["resultant_length"] - b["resultant_length"]) < 1e-12
    assert 0 <= a["resultant_length"] <= 1 + 1e-12


def test_constant_or_zero_series_give_no_centred_correlation():
    k = 60
    c2, phi = np.full(k, 0.02), np.full(k, 0.3)
    out, warnings = correlation_assessment(np.full(k, 0.01), c2, phi, r=1.0, phi0_rad=0.0,
                                           hop_s=0.06, window_s=0.5, sigma_s=1.0)
    assert out["R_centred"] is None  # constant: no centred correlation, not 0 or NaN
    assert out["R_constant_rotation"] is not None
    zero, _ = correlation_assessment(np.zeros(k), c2, phi, r=float("nan"), phi0_rad=0.0,
                                     hop_s=0.06, window_s=0.5, sigma_s=1.0)
    assert zero["R_centred"] is None and zero["p_value"] is None


def test_a_rotation_that_vanishes_gives_no_significance():
    from flagella.analysis.correlation import surrogate_significance

    out = surrogate_significance(np.zeros(200), np.full(200, 0.02), np.zeros(200),
                                 r_observed=float("nan"))
    assert out["p_value"] is None and out["R_surrogate_95"] is None and out["reason"]


@pytest.mark.parametrize("bad", [(40.0, 10.0), (0.0, 40.0), (float("nan"), 40.0), (10.0,),
                                 "10,40", None, (10.0, float("inf"))])
def test_a_bad_beat_range_is_refused_by_the_parameters(bad):
    from flagella.analysis.params import AnalysisParams
    from flagella.errors import ParameterError

    with pytest.raises(ParameterError, match="beat_range_hz"):
        AnalysisParams(beat_range_hz=bad)


def test_save_figure_refuses_an_unknown_format(tmp_path):
    import matplotlib.pyplot as plt

    from flagella.errors import ParameterError
    from flagella.report.figures import save_figure

    fig = plt.figure()
    with pytest.raises(ParameterError, match="png, svg, pdf"):
        save_figure(fig, tmp_path / "f", figure_format="tiff")
    assert not list(tmp_path.iterdir())  # nothing half-written
    plt.close(fig)
