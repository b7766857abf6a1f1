"""Issue 18 item 1 and issue 25: R beside the centred correlation, and its significance
against the surrogates of steering over time (the second-harmonic series with random Fourier
phases, its autocorrelation and mean kept, φ0 re-maximised)."""

from functools import lru_cache

import numpy as np
import pytest

from flagella.analysis.correlation import (
    constant_rotation_R,
    max_correlation,
    second_harmonic_correlation,
    surrogate_significance,
)
from flagella.analysis.pipeline import analyze
from flagella.synthetic import SyntheticBeat, synthetic_recording

DURATION_S = 24.0


def _slow(rng, lo, hi, n=9):
    tk = np.linspace(0, DURATION_S, n)
    v = rng.uniform(lo, hi, n)
    return lambda t: np.interp(t, tk, v)


@lru_cache(maxsize=2)
def _analysed(coupled: bool):
    """Ω(t) built from C2 sin(φ + φ0) (coupled) or from an unrelated slow series."""
    rng = np.random.default_rng(11 if coupled else 12)
    c2 = _slow(rng, 0.012, 0.048)
    phi = _slow(rng, -1.2, 1.9)
    if coupled:
        def rot(t):
            return 10.0 * c2(t) * np.sin(phi(t) + 0.6)
    else:
        other = _slow(np.random.default_rng(99), -0.3, 0.3)

        def rot(t):
            return other(t)
    beat = SyntheticBeat(c2_per_um=c2, phi_rad=phi, rotation_hz=rot)
    syn = synthetic_recording(beat, duration_s=DURATION_S, noise_um=0.01, seed=1)
    return analyze(syn.recording)


def test_closed_form_maximum_equals_the_grid_search():
    rng = np.random.default_rng(3)
    c2 = rng.uniform(0.01, 0.05, 200)
    phi = rng.uniform(-np.pi, np.pi, 200)
    a = 0.3 * c2 * np.sin(phi + 2.0) + rng.normal(0, 0.004, 200) + 0.002
    grid = second_harmonic_correlation(a, c2, phi)
    r, p0 = max_correlation(a, c2, phi)
    assert r == pytest.approx(grid.R, abs=1e-9)
    assert abs(np.angle(np.exp(1j * (p0 - grid.phi0_rad)))) < 1e-4


def test_constant_rotation_R_is_the_mean_over_the_rms_of_the_intensity():
    rng = np.random.default_rng(4)
    c2 = rng.uniform(0.02, 0.03, 300)
    phi = np.full(300, 0.7) + rng.normal(0, 0.05, 300)
    # a constant rotation against b = C2 sin(φ + φ0): R = <b>/sqrt(<b²>), max over φ0
    grid = second_harmonic_correlation(np.ones(300), c2, phi, n_grid=7200)
    assert constant_rotation_R(c2, phi) == pytest.approx(grid.R, abs=1e-6)
    assert constant_rotation_R(c2, phi) > 0.95  # a steady φ: means alone give R ≈ 1


def test_rotation_following_the_second_harmonic_is_significant():
    cor = _analysed(True).summary["correlation"]
    assert cor["R"] > 0.95 and cor["R_centred"] > 0.9
    assert cor["n_surrogates"] >= 19
    assert cor["p_value"] < 0.05 and cor["significant"] is True
    assert cor["R_surrogate_95"] < cor["R"]
    lo, hi = cor["R_centred_ci95"]
    assert lo <= cor["R_centred"] <= hi


def test_rotation_unrelated_to_the_second_harmonic_is_not_significant():
    res = _analysed(False)
    cor = res.summary["correlation"]
    assert cor["p_value"] is not None and cor["significant"] is False
    assert any("is not significant" in w for w in res.summary["warnings"])


def test_a_constant_rotation_is_not_significant_however_large_R():
    """Ω constant, C2 sin(φ) of one sign: R ≈ 1 from the means alone; the surrogates keep
    the means, reach the same R, and p is large."""
    rng = np.random.default_rng(5)
    c2 = 0.03 + 0.005 * np.cumsum(rng.normal(size=60)) / 8
    phi = 1.2 + 0.1 * rng.normal(size=60)
    a = np.full(60, 0.012)
    r, _ = max_correlation(a, c2, phi)
    out = surrogate_significance(a, c2, phi, r_observed=r)
    assert r > 0.95 and out["p_value"] > 0.2


def test_real_cell_R_is_not_presented_as_a_correlation(real_cell_result):
    s = real_cell_result.summary
    cor = s["correlation"]
    assert cor["R"] == pytest.approx(0.95, abs=0.02)
    # a constant rotation reaches the same R: it measures the means, not a co-variation
    assert cor["R_constant_rotation"] == pytest.approx(cor["R"], abs=0.02)
    # the centred correlation is far below R (−0.45 with the former end handling of Ω(t),
    # +0.16 now: on 1.8 s with a 1-s smoothing the variation of Ω(t) is not resolved)
    assert cor["R"] - cor["R_centred"] > 0.5
    # tested now on any length: not significant, the surrogates keep the means
    assert cor["p_value"] > 0.05 and cor["significant"] is False
    assert any("do not read R as a correlation" in w for w in s["warnings"])
    assert any("is not significant" in w for w in s["warnings"])


@pytest.fixture(scope="module")
def real_cell_result():
    from _real_cell import real_cell

    return real_cell()
