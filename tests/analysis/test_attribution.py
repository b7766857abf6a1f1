"""Rotation by phase-locked band, steering over time, s0-free predictions (issue 14).

Truths: :func:`flagella.synthetic.waveforms.phase_locked_cell` builds each band's shapes
from its own closed-form terms and balances them directly (no band decomposition, no beat
phase estimate); the real cell's balance on its raw shapes.
"""

from __future__ import annotations

import numpy as np
import pytest

from flagella.analysis.attribution import omega_of_angles, shapes_from_angle
from flagella.analysis.beat_windows import window_means
from flagella.analysis.params import AnalysisParams
from flagella.analysis.pipeline import analyze
from flagella.io.recording import Recording
from flagella.synthetic.waveforms import phase_locked_cell
from flagella.theory.balance import torque_balance_midlines

SETS = ("0", "1", "2", "0,1", "0,2", "1,2", "0,1,2", "all")


def _c2(t):
    return 0.05 * (1 + 0.5 * np.sin(2 * np.pi * t / 3.0))


def _psi2(t):
    return 2.5 + 0.4 * np.cos(2 * np.pi * t / 3.0)


@pytest.fixture(scope="session")
def modulated_cell():
    """k2 = 2k, a junction angle and mean curvature, C2 and ψ2 modulated, beat slowing
    19.5 → 16.5 Hz, tracking noise 0.02 µm; analysed once (Ω smoothed over 0.3 s)."""
    cell = phase_locked_cell(duration_s=3.0, c1_per_um=0.12, c0_per_um=-0.01,
                             junction_rad=0.15, c2_per_um=_c2, psi2_rad=_psi2,
                             f_start_hz=19.5, f_end_hz=16.5, wavelength1_um=44.0,
                             wavelength2_um=22.0, length_um=36.5, noise_um=0.02, seed=2)
    return cell, analyze(cell.recording, AnalysisParams(rotation_sigma_s=0.3))


@pytest.fixture(scope="session")
def slow_only_cell():
    """C2 = 0: a junction angle and mean curvature turn it with the first harmonic."""
    cell = phase_locked_cell(duration_s=2.0, c1_per_um=0.12, c0_per_um=-0.01,
                             junction_rad=0.15, c2_per_um=0.0, length_um=36.5,
                             noise_um=0.02, seed=3)
    return cell, analyze(cell.recording)


def test_compiled_balance_equals_the_reference():
    rng = np.random.default_rng(0)
    t = np.arange(200) / 500.0
    s = np.arange(30) * 0.9
    psi = (0.1 + 0.6 * np.sin(0.14 * s[None, :] - 2 * np.pi * 18 * t[:, None])
           + 0.01 * rng.normal(size=(200, 30)))
    seg = 0.9 + 0.01 * rng.random(30)
    ref = torque_balance_midlines(shapes_from_angle(psi, seg, 7.0), fps=500.0,
                                  all_frames=True).omega_t_hz
    np.testing.assert_allclose(omega_of_angles(psi, seg, 7.0, fps=500.0), ref, rtol=1e-10,
                               atol=1e-12)


def test_attribution_recovers_the_bands_of_a_modulated_cell(modulated_cell):
    cell, res = modulated_cell
    a = res.rotation_by_harmonic
    for key in SETS:  # the truth averaged with the weights of the measured rotation
        truth = float(window_means(a.window, cell.omega_by_bands_t_hz[key])[0])
        assert a.rotation_hz[key] == pytest.approx(truth, abs=0.01 + 0.08 * abs(truth)), key
    # every band together gives the one balance on the tracked shapes (same frames, weights)
    balance = res.summary["predicted_rotation_hz"]["balance_midlines"]
    assert a.rotation_hz["all"] == pytest.approx(balance, rel=0.02)
    # both asymmetries turn it the same way; the slow part more (truth 0.137 vs 0.106 Hz)
    assert 0.5 < a.slow_share < 0.7
    # the sentence names the larger part first and says no band turns it alone
    words = res.summary["summary_sentence"]
    assert words.index("the slow part") < words.index("the second harmonic")
    assert "no band turns it alone" in words and "first harmonic turns" not in words
    vs = a.variance_share
    assert vs["1"] > 0.5 and vs["2"] > vs["3"] and vs["residual"] < 0.1


def test_beat_rate_and_steering_of_a_modulated_cell(modulated_cell):
    cell, res = modulated_cell
    s = res.summary
    assert s["beat_frequency_hz"] == pytest.approx(cell.beat_frequency_hz, abs=0.05)
    lo, hi = s["beat_frequency_ci95_hz"]
    assert lo < cell.beat_frequency_hz < hi
    # Ω(t) of the balance on the tracked shapes per steering window against the cell's own
    # Ω(t) (the balance on its generated, noise-free shapes) with the same weights
    st = res.steering
    truth = window_means(st.windows, cell.omega_t_hz)
    bal = st.drivers["balance_shapes"] * st.windows.beat_hz
    assert np.max(np.abs(bal - truth)) < 0.01
    assert np.max(np.abs(st.rotation_hz - truth)) < 0.01  # the measured Ω(t) too
    assert np.ptp(truth) > 0.05  # the modulation shows in Ω(t)
    assert st.stats["balance_shapes"].r > 0.9


def test_a_cell_without_second_harmonic_turns_by_its_slow_part(slow_only_cell):
    cell, res = slow_only_cell
    a = res.rotation_by_harmonic
    assert abs(a.rotation_hz["1,2"]) < 0.01
    assert a.rotation_hz["0,1"] == pytest.approx(a.rotation_hz["all"], abs=0.01)
    truth = float(window_means(a.window, cell.omega_by_bands_t_hz["0,1"])[0])
    assert a.rotation_hz["0,1"] == pytest.approx(truth, abs=0.01 + 0.08 * abs(truth))
    assert a.slow_share is None or a.slow_share > 0.9
    assert not res.summary["second_harmonic"]["resolved"]


@pytest.fixture(scope="session")
def real_cell_analyses(real_cell_recording):
    """The real cell at the two s0 of the issue, with positions and as a kymograph only."""
    out = {}
    for ref in (10.8, 25.0):
        p = AnalysisParams(s0_um=(ref,), reference_s0_um=ref)
        res = analyze(real_cell_recording, p)
        kymo = Recording(fps=500.0, curvature_per_um=res.kymograph.curvature_per_um,
                         curvature_ds_um=float(np.diff(res.kymograph.s_um)[0]))
        out[ref] = (res, analyze(kymo, p))
    return out


def test_real_cell_rotation_by_harmonic(real_cell_analyses):
    res, _ = real_cell_analyses[25.0]
    rbh = res.summary["rotation_by_harmonic"]
    assert set(rbh["rotation_hz"]) == set(SETS) | {"0,1,2,3"}
    balance = res.summary["predicted_rotation_hz"]["balance_midlines"]
    assert rbh["rotation_hz"]["all"] == pytest.approx(balance, rel=0.02)
    assert rbh["highest_band"] == int(500 / res.summary["beat_frequency_hz"] // 2)
    for single in ("0", "1", "2"):  # a band alone is (nearly) mirror-symmetric
        assert abs(rbh["rotation_hz"][single]) < 0.1 * abs(rbh["rotation_hz"]["all"])
    assert res.summary["summary_sentence"]


def test_real_cell_second_harmonic_is_not_called_noise(real_cell_analyses):
    res, _ = real_cell_analyses[25.0]
    sh = res.summary["second_harmonic"]
    assert sh["over_noise_floor"] > 10 and sh["resolved"]
    assert not any("noise floor" in w for w in res.summary["warnings"])


@pytest.mark.parametrize("which", [0, 1])  # 0: with positions, 1: kymograph only
def test_recommended_prediction_does_not_depend_on_s0(real_cell_analyses, which):
    a = real_cell_analyses[10.8][which].summary
    b = real_cell_analyses[25.0][which].summary
    ra, rb = a["predicted_rotation_recommended"], b["predicted_rotation_recommended"]
    assert ra["estimate"] == rb["estimate"]
    assert np.sign(ra["rotation_hz"]) == np.sign(rb["rotation_hz"]) == -1
    assert ra["rotation_hz"] == pytest.approx(rb["rotation_hz"], rel=0.02)
    # eq. S9's single-point forms assume k2 = k: not applicable here, with the reason
    assert a["predicted_rotation_hz"]["eq4"] is None
    assert "wavelength" in a["predicted_rotation_not_applicable"]["eq4"]
