"""The beat phase against truths it does not assume (issue 14, item 1)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import butter, sosfiltfilt

from flagella.analysis.beat import beat_phase
from flagella.errors import AnalysisError, InputError
from flagella.synthetic.waveforms import chirped_kymograph

FPS = 500.0
S_UM = np.arange(0.0, 40.0, 0.9)


def _interior(n: int, fps: float, f: float) -> slice:
    trim = int(round(2 * fps / f))
    return slice(trim, n - trim)


def test_drifting_beat_phase_and_rate():
    """A beat slowing 19.5 → 15.5 Hz (its spectral peak is not its mean rate): the phase,
    f(t) and the mean rate (17.5 Hz) come back."""
    c, theta = chirped_kymograph(duration_s=2.0, fps=FPS, f_start_hz=19.5, f_end_hz=15.5,
                                 s_um=S_UM, noise_per_um=0.02, seed=3)
    b = beat_phase(c, FPS)
    n = len(theta)
    mid = _interior(n, FPS, 15.5)
    err = b.phase_rad - theta
    err = err - np.mean(err[mid])
    assert np.sqrt(np.mean(err[mid] ** 2)) < 0.1
    t = np.arange(n) / FPS
    f_true = 19.5 - 4.0 * t / (n / FPS)
    assert np.max(np.abs(b.frequency_hz[mid] - f_true[mid])) < 0.3
    assert b.beat_frequency_hz == pytest.approx(17.5, abs=0.05)
    lo, hi = b.ci95_hz
    assert lo < 17.5 < hi
    # the interval is that of a modulated rate: wider than ±0.1 Hz, narrower than the drift
    assert 0.2 < hi - lo < 4.0


def test_constant_beat():
    c, theta = chirped_kymograph(duration_s=1.0, fps=FPS, f_start_hz=18.3, f_end_hz=18.3,
                                 s_um=S_UM, noise_per_um=0.01, seed=4)
    b = beat_phase(c, FPS)
    assert b.beat_frequency_hz == pytest.approx(18.3, abs=0.02)
    assert b.ci95_hz[0] <= b.beat_frequency_hz <= b.ci95_hz[1]
    assert b.ci95_hz[1] - b.ci95_hz[0] < 0.3
    assert np.all(np.diff(b.phase_rad) > 0)


@pytest.mark.parametrize("kind", ["white", "random_walk"])
def test_noise_has_no_beat(kind):
    rng = np.random.default_rng(7)
    x = rng.normal(0.0, 0.05, (1000, len(S_UM)))
    if kind == "random_walk":
        x = np.cumsum(x, axis=0) * 0.05
    with pytest.raises(AnalysisError, match="no beat"):
        beat_phase(x, FPS)


def test_bad_input():
    with pytest.raises(InputError, match="finite"):
        beat_phase(np.full((100, 5), np.nan), FPS)


def _upcrossing_rate(x: np.ndarray, fps: float, band_hz: tuple[float, float]) -> float:
    """Independent estimate: zero up-crossings of the Butterworth band-passed series."""
    sos = butter(2, band_hz, btype="band", fs=fps, output="sos")
    y = sosfiltfilt(sos, x - x.mean())
    up = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    tc = (up - y[up] / (y[up + 1] - y[up])) / fps  # interpolated crossing times
    return (len(tc) - 1) / (tc[-1] - tc[0])


def test_real_cell_against_upcrossings(real_cell_kymograph):
    c = real_cell_kymograph.curvature_per_um
    b = beat_phase(c, FPS)
    j = c.shape[1] // 2
    rate = _upcrossing_rate(c[:, j], FPS, (9.0, 27.0))
    assert b.beat_frequency_hz == pytest.approx(rate, abs=0.3)
    assert b.ci95_hz[0] <= b.beat_frequency_hz <= b.ci95_hz[1]


def test_the_range_of_a_steady_beat_leaves_out_the_ends():
    """Issue 25: the demo's beat is a steady 19.7 Hz; the range of f(t) reached 21.05 Hz in
    the last frames (the phase's blending and one-sided smoothing there)."""
    from flagella.analysis.pipeline import analyze
    from flagella.synthetic.demo import demo_recording

    lo, hi = analyze(demo_recording(duration_s=4.0).recording).summary[
        "beat_frequency_range_hz"]
    assert 19.5 < lo <= hi < 19.9
