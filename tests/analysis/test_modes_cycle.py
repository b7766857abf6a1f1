"""Principal modes and limit cycle against signals of known structure."""

import numpy as np
import pytest

from flagella.analysis.limit_cycle import limit_cycle
from flagella.analysis.modes import shape_modes
from flagella.synthetic import SyntheticBeat, curvature_wave


def _two_mode_signal(noise, seed=0):
    rng = np.random.default_rng(seed)
    s = np.linspace(0, 1, 30)
    g1 = np.sin(np.pi * s)
    g1 /= np.linalg.norm(g1)
    g2 = np.sin(2 * np.pi * s)
    g2 -= g2 @ g1 * g1
    g2 /= np.linalg.norm(g2)
    t = np.arange(5000) / 500
    a1 = 0.3 * np.cos(2 * np.pi * 20 * t)
    a2 = 0.2 * np.sin(2 * np.pi * 20 * t)
    c = np.outer(a1, g1) + np.outer(a2, g2) + noise * rng.standard_normal((len(t), len(s)))
    return c, g1, g2


def test_pca_returns_the_two_known_modes_and_counts_them_significant():
    c, g1, g2 = _two_mode_signal(noise=0.01)
    m = shape_modes(c)
    assert abs(m.modes[:, 0] @ g1) > 0.999
    assert abs(m.modes[:, 1] @ g2) > 0.999
    # variances 0.3²/2 and 0.2²/2 (+ noise)
    np.testing.assert_allclose(m.eigenvalues[:2], [0.045, 0.02], rtol=0.03)
    assert m.n_significant == 2
    rec = m.reconstruct()
    assert np.sqrt(np.mean((rec - (c - 0.0)) ** 2)) < 0.0105  # only noise remains


def test_white_noise_has_no_significant_mode():
    rng = np.random.default_rng(5)
    m = shape_modes(rng.standard_normal((4000, 30)) * 0.05, seed=11)
    assert m.n_significant == 0


def test_limit_cycle_of_a_single_harmonic_has_constant_phase_velocity():
    beat = SyntheticBeat(beat_hz=17.3, c2_per_um=0.0, c0_per_um=0.0)
    c = curvature_wave(np.arange(40) * 0.9, np.arange(5000) / 500, beat)
    m = shape_modes(c)
    lc = limit_cycle(m.amplitudes[:, 0], m.amplitudes[:, 1], fps=500)
    assert lc.mean_frequency_hz == pytest.approx(17.3, rel=1e-3)
    np.testing.assert_allclose(lc.phase_velocity_hz, 17.3, rtol=0.03)


def test_second_harmonic_makes_the_phase_velocity_oscillate():
    beat = SyntheticBeat(beat_hz=17.3, c2_per_um=0.04, c0_per_um=0.0)
    c = curvature_wave(np.arange(40) * 0.9, np.arange(5000) / 500, beat)
    m = shape_modes(c)
    lc = limit_cycle(m.amplitudes[:, 0], m.amplitudes[:, 1], fps=500)
    assert lc.mean_frequency_hz == pytest.approx(17.3, rel=1e-3)
    pv = lc.phase_velocity_hz
    # χ1 + iχ2 ∝ e^{iθ} + (C2/C1) e^{i(2θ+φ)}, so to first order in C2/C1
    # ω(α) = ω0 [1 + (C2/C1) cos(α + const)]: one oscillation per cycle of ±C2/C1
    spec = np.abs(np.fft.rfft(pv - pv.mean()))
    assert np.argmax(spec) == 1
    amp = 2 * spec[1] / len(pv) / 17.3
    assert amp == pytest.approx(0.04 / 0.1, rel=0.3)


def test_paper_phase_definition_shows_the_ellipse_artefact_twice_per_cycle():
    # a pure single-frequency wave whose mode amplitudes differ in size: arctan(χ2/χ1)
    # advances non-uniformly, twice per cycle; the normalised phase does not
    fps = 5000  # fine sampling: α advances up to 2π·43 Hz, finite differences must resolve it
    t = np.arange(20000) / fps
    x, y = 0.5 * np.cos(2 * np.pi * 17.3 * t), 0.2 * np.sin(2 * np.pi * 17.3 * t)
    raw = limit_cycle(x, y, fps=fps, normalise=False)
    spec = np.abs(np.fft.rfft(raw.phase_velocity_hz - raw.phase_velocity_hz.mean()))
    assert np.argmax(spec) == 2
    # ellipse x = a cos θ, y = b sin θ: dα/dt = ω (b/a cos²α + a/b sin²α)
    a_, b_ = 0.5, 0.2
    al = raw.bin_centres_rad
    expected = 17.3 * (b_ / a_ * np.cos(al) ** 2 + a_ / b_ * np.sin(al) ** 2)
    np.testing.assert_allclose(raw.phase_velocity_hz, expected, rtol=0.02)
    norm = limit_cycle(x, y, fps=fps)
    np.testing.assert_allclose(norm.phase_velocity_hz, 17.3, rtol=1e-3)


def test_mode_pairs_collapse_after_rotation_and_mirror():
    from flagella.analysis.modes import align_mode_pairs

    x = np.linspace(0, 0.8, 40)
    base = np.stack([np.cos(2 * np.pi * x), np.sin(2 * np.pi * x)], axis=1)
    pairs, xs = [base], [x]
    for ang, mirror, lam in ((0.7, False, 1.1), (2.0, True, 0.9)):
        q = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
        if mirror:
            q = q @ np.diag([1, -1])
        xi = x * lam  # a cell sampled over a different range of s/λ
        pairs.append(np.stack([np.cos(2 * np.pi * xi), np.sin(2 * np.pi * xi)], 1) @ q)
        xs.append(xi)
    grid, al = align_mode_pairs(pairs, xs)
    for a in al[1:]:
        np.testing.assert_allclose(a, al[0], atol=1e-3)
