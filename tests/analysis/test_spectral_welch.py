"""The spectra computed with numpy against scipy's own: ``welch_psd`` is
``scipy.signal.welch`` with its defaults, the distribution quantiles are scipy.stats', and
the rotation's FFT smoothing is ``scipy.signal.fftconvolve``'s (flagella computes them
without importing ``scipy.signal`` or ``scipy.stats``, which cost 0.5-1 CPU-s a command)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal, stats

from flagella.analysis.spectral import band_prominence, welch_psd


@settings(max_examples=60, deadline=None)
@given(n=st.integers(16, 400), frac=st.floats(0.05, 1.0), cols=st.integers(1, 3),
       seed=st.integers(0, 2**16))
def test_welch_psd_is_scipys(n, frac, cols, seed):
    x = np.random.default_rng(seed).normal(size=(n, cols)) + 3.0  # a mean to remove
    nper = max(2, int(frac * n))
    f, p = welch_psd(x, fps=250.0, nperseg=nper, axis=0)
    fs, ps = signal.welch(x, fs=250.0, nperseg=nper, axis=0)
    assert np.allclose(f, fs)
    assert p.shape == ps.shape
    assert np.allclose(p, ps, rtol=1e-10, atol=1e-14 * np.abs(ps).max())


def test_welch_psd_along_the_last_axis_of_a_1d_series():
    x = np.sin(2 * np.pi * 20 * np.arange(1000) / 500) + 0.1
    f, p = welch_psd(x, fps=500.0, nperseg=100)
    fs, ps = signal.welch(x, fs=500.0, nperseg=100)
    assert np.allclose(p, ps)
    assert f[np.argmax(p)] == pytest.approx(20.0)


def test_segments_longer_than_the_series_refused():
    from flagella.errors import InputError

    with pytest.raises(InputError, match="segments of 20 samples for a series of 10"):
        welch_psd(np.zeros(10), fps=1.0, nperseg=20)


def test_prominence_of_a_beat_of_noise_and_of_nothing():
    rng = np.random.default_rng(1)
    t = np.arange(2000) / 500.0
    beat = np.sin(2 * np.pi * 20 * t) + 0.05 * rng.normal(size=t.size)
    assert band_prominence(beat, fps=500.0, f_pk_hz=20.0) > 100
    assert band_prominence(rng.normal(size=t.size), fps=500.0, f_pk_hz=20.0) < 5
    assert band_prominence(np.zeros(t.size), fps=500.0, f_pk_hz=20.0) == 0.0


@pytest.mark.parametrize("q", [0.025, 0.5, 0.8, 0.975])
@pytest.mark.parametrize("dof", [1, 3, 10, 57])
def test_quantiles_are_scipy_stats(q, dof):
    from scipy.special import chdtrc, ndtr, ndtri, stdtrit

    assert stdtrit(dof, q) == pytest.approx(stats.t.ppf(q, dof), rel=1e-13)
    assert ndtri(q) == pytest.approx(stats.norm.ppf(q), rel=1e-13, abs=1e-15)
    assert ndtr(ndtri(q)) == pytest.approx(stats.norm.cdf(stats.norm.ppf(q)), rel=1e-13)
    assert chdtrc(dof, 2.0 * q * dof) == pytest.approx(stats.chi2.sf(2.0 * q * dof, dof),
                                                      rel=1e-12)


def test_rotation_smoothing_is_fftconvolve():
    from flagella.analysis.rotation import _convolve_valid

    rng = np.random.default_rng(2)
    a, k = rng.normal(size=3001), np.hanning(801)
    assert np.allclose(_convolve_valid(a, k), signal.fftconvolve(a, k, mode="valid"),
                       rtol=1e-10, atol=1e-12)
