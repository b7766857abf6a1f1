"""Spectral analysis against prescribed travelling waves (eq. S9 with 2ω0)."""

import numpy as np
import pytest

from flagella.analysis.pipeline import analyze
from flagella.analysis.spectral import (
    fundamental_frequency,
    harmonic_amplitudes,
    spectrogram,
    wavenumber,
    window_starts,
)
from flagella.errors import AnalysisError, InputError
from flagella.io.recording import Recording
from flagella.synthetic import SyntheticBeat, curvature_wave, synthetic_recording


def test_pure_cosine_gives_its_amplitude_and_phase_window_corrected():
    fps, f = 500.0, 23.1
    t = (np.arange(250) - 124.5) / fps
    x = 0.7 * np.cos(2 * np.pi * f * t + 0.4) + 0.1
    a = harmonic_amplitudes(x[None], np.array([[0.0, f]]), fps=fps)[0]
    assert a[0].real == pytest.approx(0.1, abs=2e-3)
    assert abs(a[1]) == pytest.approx(0.7, rel=2e-3)
    assert np.angle(a[1]) == pytest.approx(0.4, abs=5e-3)


@pytest.mark.parametrize("phi", [-2.5, -0.7, 0.3, 1.9, 3.0])
def test_spectrogram_recovers_frequency_wavelength_c2_and_phase(phi):
    beat = SyntheticBeat(beat_hz=18.3, c1_per_um=0.12, c2_per_um=0.025, phi_rad=phi,
                         c0_per_um=0.005, wavelength_um=38.0)
    s = np.arange(1, 40) * 0.9
    t = np.arange(3000) / 500
    c = curvature_wave(s, t, beat)
    f0 = fundamental_frequency(c, fps=500)
    assert f0 == pytest.approx(18.3, rel=1e-3)
    st = window_starts(len(t), window_frames=250, hop_frames=30)
    k, _ = wavenumber(c, s, fps=500, f_hz=np.full(len(st), f0), starts=st, window_frames=250)
    assert 2 * np.pi / k == pytest.approx(38.0, rel=5e-3)
    for s0 in (15.0, 25.0):
        sp = spectrogram(c, s, s0, fps=500, f0_hz=f0, k_per_um=k)
        np.testing.assert_allclose(sp.fundamental_hz, 18.3, rtol=2e-3)
        np.testing.assert_allclose(sp.c1, 0.12, rtol=0.01)
        np.testing.assert_allclose(sp.c2, 0.025, rtol=0.05)
        np.testing.assert_allclose(sp.c0, 0.005, atol=5e-4)
        err = np.angle(np.exp(1j * (sp.phase_rad - phi)))
        assert np.max(np.abs(err)) < 0.05


def test_pipeline_recovers_harmonics_from_noisy_midlines():
    beat = SyntheticBeat(beat_hz=21.4, c2_per_um=0.03, phi_rad=-1.3, rotation_hz=0.2)
    syn = synthetic_recording(beat, duration_s=8, noise_um=0.01, tip_missing_max_points=2,
                              dropout_fraction=0.01, seed=3)
    s = analyze(syn.recording).summary
    assert s["fundamental_hz"] == pytest.approx(21.4, rel=5e-3)
    assert s["second_harmonic"]["amplitude_per_um"] == pytest.approx(0.03, rel=0.05)
    assert abs(np.angle(np.exp(1j * (s["second_harmonic"]["phase_rad"] + 1.3)))) < 0.05
    assert s["wavelength_um"] == pytest.approx(45.0, rel=0.01)
    assert s["first_harmonic_amplitude_per_um"] == pytest.approx(0.1, rel=0.03)
    assert s["mean_curvature_per_um"] == pytest.approx(0.004, abs=1e-3)


def test_fps_that_cannot_resolve_the_beat_is_an_error():
    # 19.7 Hz beat sampled at 60 frames/s: second harmonic above Nyquist
    syn = synthetic_recording(duration_s=10, fps=60.0)
    with pytest.raises(AnalysisError, match="Nyquist|cannot resolve"):
        analyze(syn.recording)


def test_fewer_frames_than_one_window_is_an_error():
    syn = synthetic_recording(duration_s=0.3)
    with pytest.raises(InputError, match="fewer than one spectrogram window"):
        analyze(syn.recording)


def test_kymograph_only_input_runs_without_positions():
    beat = SyntheticBeat()
    s = np.arange(40) * 0.9
    c = curvature_wave(s, np.arange(2000) / 500, beat)
    res = analyze(Recording(fps=500, curvature_per_um=c))
    assert res.summary["rotation_hz"] is None
    assert "rotation_hz" in res.summary["unavailable"]
    assert res.summary["fundamental_hz"] == pytest.approx(19.7, rel=2e-3)
