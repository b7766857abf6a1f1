"""The default fit on a truth it does not assume (issue 14): a filament simulated with a
second harmonic of wavenumber 2k, a static active moment T0 and a phase ψ(t) drifting at
0.5 rad/s, tracked from 6 µm with 0.02 µm noise and analysed like a recording.

One fit (k2 free, extensions by AIC, time-resolved) must

* recover Ω within 10 %, and κ, T1/κ, λ/L, λ2, T2/T1, the inactive length within stated
  tolerances (measured: κ +3 %, the others within 2 %, Ω −6 %);
* find the slow part: AIC chooses the static moment (measured: AIC 22.6 against 118 for the
  base and 50 for a junction angle, the C0(s) target tells them apart), and T0/κ = 0.01 /µm
  lies in its interval (measured 0.0104 [0.0079, 0.0130]);
* follow ψ(t): the fitted ψ(t) drifts at the true rate, and the model's Ω(t) correlates with
  the measured Ω(t) over the analysis' windows of whole beats (measured r = 0.89 [0.67,
  0.96] over 14 windows of 5 beats; 0.93 [0.65, 0.99] on the overlapping 0.5-s spectrogram
  windows the fit used before issue 25), whose measured Ω(t) is the filament's own within
  0.002 Hz (r = 0.9998); with T2, ψ frozen it does not (measured r = 0.37);
* and the analysis' steering over time names the second harmonic (its phase drifts).
"""

import numpy as np
import pytest

from flagella.analysis.pipeline import analyze
from flagella.fitting import crop_from_arclength, fit_model
from flagella.io.recording import Recording
from flagella.simulation.params import FilamentParams
from flagella.simulation.run import simulate

TRUTH = FilamentParams(kappa=2.0, T1=0.5, T2=0.1, psi=1.0, psi_rate=0.5, beat_hz=20.0,
                       length_um=44.0, wavelength_over_length=0.9,
                       second_harmonic_wavelength_um=19.8, T0=0.02)


@pytest.fixture(scope="module")
def analysed():
    sim = simulate(TRUTH, duration_s=3.1, fps=500)
    mid = crop_from_arclength(sim.beads_um[50:], 6.0, ds_um=0.9)
    mid = mid + np.random.default_rng(1).normal(0, 0.02, mid.shape)
    return sim, analyze(Recording(fps=500, midlines_um=mid, tether_um=np.zeros(2)))


@pytest.fixture(scope="module")
def fitted(analysed):
    sim, exp = analysed
    return sim.observables.rotation_hz, fit_model(exp, max_evaluations=60, n_boot=100)


@pytest.mark.slow
def test_the_default_fit_recovers_rotation_and_parameters_of_an_own_k2_cell(fitted):
    om_true, fit = fitted
    assert fit.achieved["rotation_hz"] == pytest.approx(om_true, rel=0.10)
    assert fit.achieved["mode_distance"] < 0.05
    v = fit.values
    assert v["kappa"] == pytest.approx(TRUTH.kappa, rel=0.10)
    assert v["T1_over_kappa"] == pytest.approx(TRUTH.T1 / TRUTH.kappa, rel=0.05)
    assert v["wavelength_over_length"] * fit.params.length_um == pytest.approx(
        TRUTH.wavelength_um, rel=0.05)
    iv = fit.intervals["second_harmonic_wavelength_um"]
    assert iv["value"] == pytest.approx(19.8, rel=0.05) and iv["high"] - iv["low"] < 3.0
    assert v["T2_over_T1"] == pytest.approx(0.2, rel=0.10)
    assert v["inactive_um"] == pytest.approx(TRUTH.inactive_um, abs=0.5)
    assert not fit.intervals["at_bound"]


@pytest.mark.slow
def test_aic_finds_the_slow_part_and_reports_every_candidate(fitted):
    _, fit = fitted
    sel = fit.model_selection
    from flagella.fitting.parameters import EXTENSIONS

    # the base model and every combination of the extensions (four: 16 candidates)
    assert len(sel["candidates"]) == 2 ** len(EXTENSIONS) and "AIC" in sel["criterion"]
    assert "static torque" in sel["chosen"]
    iv = fit.intervals["T0_over_kappa"]
    assert iv["low"] <= TRUTH.T0 / TRUTH.kappa <= iv["high"]
    base = sel["candidates"][0]
    chosen = next(c for c in sel["candidates"] if c["extensions"] == sel["chosen"])
    assert chosen["aic"] < base["aic"] - 10


@pytest.mark.slow
def test_the_time_resolved_fit_follows_the_drifting_phase_and_the_rotation(fitted):
    _, fit = fitted
    tr = fit.time_resolved
    t, psi = np.array(tr["time_s"]), np.unwrap(tr["psi_rad"])
    assert np.polyfit(t, psi, 1)[0] == pytest.approx(TRUTH.psi_rate, rel=0.15)
    np.testing.assert_allclose(tr["T2_over_T1"], 0.2, rtol=0.1)
    c = tr["correlation_model_vs_measured"]
    assert c["r"] > 0.85 and c["ci95"][0] > 0
    assert tr["rms_model_minus_measured_hz"] < tr["rms_unmodulated_minus_measured_hz"]


@pytest.mark.slow
def test_steering_over_time_names_the_drifting_second_harmonic(analysed, fitted):
    """ψ drifts by 1.5 rad over the recording and nothing else changes: the filament's own
    rotation, simulated, follows its second-harmonic intensity."""
    _, exp = analysed
    st = exp.steering
    assert st.driver == "second_harmonic", st.reason
    assert "intensity" in st.reason
    # one measured Ω(t): the time-resolved fit compares with exactly the analysis' series
    _, fit = fitted
    np.testing.assert_array_equal(fit.time_resolved["rotation_measured_hz"], st.rotation_hz)
