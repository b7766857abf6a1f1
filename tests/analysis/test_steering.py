"""Steering over time (issue 25): windows of whole beats, the surrogate statistics, and the
verdict on cells whose driver is known.

The truths are tethered cells of :func:`flagella.synthetic.waveforms.phase_locked_cell`:
their body turns at the instantaneous torque balance of their own, noise-free shapes (the
physics), while one quantity of the beat changes slowly over time — the mean curvature,
the amplitude of the second harmonic, its phase, the junction angle — or none does. The
beat slows from 19 to 17 Hz over the recording and the tracked points carry 0.05 µm of
noise. The statistics of the verdict assume nothing of that physics.
"""

from __future__ import annotations

import numpy as np
import pytest

import flagella
from flagella.analysis.beat_windows import (
    beat_edges,
    beat_windows,
    steering_beats,
    window_rates_hz,
)
from flagella.analysis.steering_stats import driver_stats, phase_surrogates
from flagella.synthetic.waveforms import phase_locked_cell

P = 2.3  # s, period of the drivers' slow modulation
TRUTHS = {
    "mean_curvature": dict(c0_per_um=lambda t: 0.008 * np.sin(2 * np.pi * t / P),
                           c2_per_um=0.0, junction_rad=0.0),
    "second_harmonic": dict(c0_per_um=0.0, junction_rad=0.0, psi2_rad=2.6,
                            c2_per_um=lambda t: 0.02 + 0.015 * np.sin(2 * np.pi * t / P)),
    "second_harmonic_phase": dict(c0_per_um=0.0, junction_rad=0.0, c2_per_um=0.025,
                                  psi2_rad=lambda t: 2.6 + 1.5 * np.sin(2 * np.pi * t / P)),
    "junction_angle": dict(c0_per_um=0.0, c2_per_um=0.0,
                           junction_rad=lambda t: 0.12 * np.sin(2 * np.pi * t / P)),
    "none": dict(c0_per_um=0.004, c2_per_um=0.02, junction_rad=0.1),
}
EXPECTED = {"mean_curvature": "mean_curvature", "second_harmonic": "second_harmonic",
            "second_harmonic_phase": "second_harmonic", "junction_angle": "junction_angle",
            "none": "none"}


def _steering(name: str, duration_s: float, seed: int = 3):
    cell = phase_locked_cell(duration_s=duration_s, noise_um=0.05, seed=seed, **TRUTHS[name])
    return flagella.analyze(cell.recording).result.steering


@pytest.mark.parametrize("name", list(TRUTHS))
def test_the_verdict_names_the_driver_of_a_known_cell(name):
    st = _steering(name, 4.0)
    assert st.driver == EXPECTED[name], st.reason
    assert st.windows.n_windows >= 12
    if name != "none":
        assert st.response_varies
        # the balance on the tracked shapes follows the measured Ω(t)
        assert st.stats["balance_shapes"].r > 0.9


@pytest.mark.parametrize("name", list(TRUTHS))
def test_a_short_recording_is_right_or_undetermined(name):
    """1.2 s: six windows of three beats; too few to call a rotation that does not change
    'not steered'."""
    st = _steering(name, 1.2)
    assert st.driver in (EXPECTED[name], "undetermined"), st.reason
    if name == "none":
        assert st.driver == "undetermined"


def test_whole_beat_windows_cancel_the_wobble_of_a_frequency_modulated_beat():
    """α = Ωt + a wobble locked to a beat whose rate swings 19 ± 1.5 Hz: every window of
    whole beats gives Ω (independent truth: the prescribed Ω)."""
    fps, n = 500.0, 1500
    t = np.arange(n) / fps
    th = 2 * np.pi * (19 * t + 1.5 * np.sin(2 * np.pi * 0.7 * t) / (2 * np.pi * 0.7))
    alpha = 2 * np.pi * -0.25 * t + 0.3 * np.sin(th + 0.4) + 0.1 * np.sin(2 * th)
    b = len(beat_edges(th, first_frame=1, last_frame=n - 2)) - 1
    first, k = steering_beats(b, beat_hz=19.0)
    w = beat_windows(th, fps=fps, first_beats=first, n_beats=k, first_frame=1,
                     last_frame=n - 2)
    assert w.n_windows >= 12
    np.testing.assert_allclose(window_rates_hz(w, alpha), -0.25, atol=2e-3)
    np.testing.assert_allclose(w.beat_hz, 19.0, atol=1.6)


def test_surrogate_p_values_of_unrelated_autocorrelated_series_are_calibrated():
    """Two independent AR(1) series (ρ = 0.7, 14 windows): p < 0.05 in about 5 % of pairs,
    where a correlation test that ignores autocorrelation says so far more often."""
    rng = np.random.default_rng(1)

    def ar1(k):
        x = np.zeros(k)
        for i in range(1, k):
            x[i] = 0.7 * x[i - 1] + rng.normal()
        return x

    p = np.array([driver_stats(ar1(14), ar1(14), n_surrogates=199, seed=i).p_value
                  for i in range(300)])
    assert np.mean(p < 0.05) < 0.1


def test_a_free_phase_that_moves_between_halves_predicts_nothing():
    """y follows C2 sin(φ + φ0) with φ0 = 0 in the first half and π in the second: within
    each half the fitted φ0 makes r large, across halves (and across blocks) it predicts
    nothing, and the two halves' φ0 differ."""
    rng = np.random.default_rng(2)
    phi = rng.uniform(0, 2 * np.pi, 20)
    z = 0.03 * np.exp(1j * phi)
    phi0 = np.where(np.arange(20) < 10, 0.0, np.pi)
    y = 0.03 * np.sin(phi + phi0) + 0.002 * rng.normal(size=20)
    for half in (slice(0, 10), slice(10, 20)):  # within a half: a near-perfect fit
        assert driver_stats(y[half], z[half], seed=0).r > 0.9
    s = driver_stats(y, z, seed=0)
    assert s.r2_out_of_sample < 0 and s.q2_blocked < 0
    assert not s.explains
    assert abs(np.angle(np.exp(1j * (s.phi0_halves_rad[0] - s.phi0_halves_rad[1])))) > 2.5


def test_a_drifting_phase_predicts_across_blocks_where_halves_must_extrapolate():
    """y = sin(φ + 1) with φ drifting 1.5 rad over the windows: each half spans a range
    of φ the other never reaches, so the half-fit extrapolates; blocks do not."""
    rng = np.random.default_rng(3)
    phi = np.linspace(0.1, 1.6, 14)
    z = 0.045 * np.exp(1j * phi)
    y = 0.03 * np.sin(phi + 1.0) + 0.0005 * rng.normal(size=14)
    s = driver_stats(y, z, seed=0)
    assert s.q2_blocked > 0.5 and s.explains


def test_surrogates_keep_the_spectrum_and_the_mean():
    rng = np.random.default_rng(0)
    x = np.cumsum(rng.normal(size=(16, 2)), axis=0)
    sur = phase_surrogates(x, 50, rng)
    np.testing.assert_allclose(sur.mean(axis=1), np.broadcast_to(x.mean(axis=0), (50, 2)),
                               atol=1e-12)
    amp = np.abs(np.fft.rfft(x - x.mean(axis=0), axis=0))
    np.testing.assert_allclose(np.abs(np.fft.rfft(sur - sur.mean(axis=1, keepdims=True),
                                                  axis=1)), np.broadcast_to(amp, (50,) +
                                                                            amp.shape),
                               atol=1e-9)


@pytest.mark.slow
def test_a_free_swimmer_steers_by_its_drifting_second_harmonic(tmp_path):
    """The simulator's free swimmer whose second-harmonic phase ψ drifts at 1 rad/s (Fig. 4e,
    Movie 2): the curvature of its beat-averaged path per window follows its second-harmonic
    intensity, with the tethered cell's statistics. (Its mean curvature moves with ψ too, so
    the verdict may name the second harmonic or leave the two undecided.)"""
    sim = flagella.simulate(duration_s=4.0, free=True, psi_rate=1.0, T2=0.15)
    sim.save(tmp_path, figures=False)
    a = flagella.analyze(tmp_path / "midlines.csv", free_swimmer=True, frames=(100, 2001))
    st = a.result.steering
    assert st.response_name == "path_curvature_per_um"
    assert st.stats["second_harmonic_intensity"].explains
    assert st.driver in ("second_harmonic", "undetermined"), st.reason
    assert a.summary["steering"]["response"]["name"] == "path_curvature_per_um"
