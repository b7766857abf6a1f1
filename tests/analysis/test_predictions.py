"""Theory predictions from an analysed recording: the measured harmonics, fed to exact
resistive-force theory, must give the rotation of a cell built to turn that way."""

import numpy as np
import pytest

from flagella.analysis.pipeline import analyze
from flagella.synthetic import SyntheticBeat, synthetic_recording
from flagella.theory import rft_small_curvature


@pytest.mark.parametrize("phi", [1.0, 2.5, -2.0])
def test_predicted_rotation_matches_a_cell_turning_as_rft_says(phi):
    # L = 39.6 µm = 44 point spacings, so the sampled flagellum is the one of the theory
    par = dict(c1_per_um=0.1, c2_per_um=0.03, phi_rad=phi, wavelength_um=45.0,
               length_um=39.6, beat_hz=19.7)
    omega = rft_small_curvature(**par).rotation_hz
    beat = SyntheticBeat(beat_hz=19.7, c1_per_um=0.1, c2_per_um=0.03, phi_rad=phi,
                         c0_per_um=0.0, wavelength_um=45.0, length_um=39.6,
                         rotation_hz=omega)
    # Ω is sensitive: dΩ/dφ ≈ 1 Hz/rad and dΩ/dC0 ≈ −80 Hz·µm here, so keep noise low
    syn = synthetic_recording(beat, duration_s=6, noise_um=0.005, seed=7)
    res = analyze(syn.recording)
    pred = res.summary["predicted_rotation_hz"]
    assert res.summary["rotation_hz"]["mean"] == pytest.approx(omega, abs=3e-3)
    assert pred["exact"] == pytest.approx(omega, rel=0.05, abs=0.01)
    assert set(pred) == {"eq4", "corrected", "exact", "balance", "balance_median",
                         "balance_harmonics", "balance_k2", "exact_midlines",
                         "balance_midlines"}
    # an eq. S9 beat (one wavenumber, constant amplitudes): the closed forms apply
    assert res.summary["predicted_rotation_not_applicable"] == {}
    # on the midlines themselves the tether sits 5 µm behind the flagellum (the head), so
    # the same beat turns the cell more slowly than about the flagellum's base; sign and
    # order of magnitude agree
    assert np.sign(pred["exact_midlines"]) == np.sign(omega)
    assert 0.2 < pred["exact_midlines"] / omega < 1.2
    assert np.isfinite(pred["eq4"]) and np.isfinite(pred["corrected"])


def test_simulated_filament_rotation_is_predicted_by_the_recommended_balance():
    """The converged filament (amplitude growing along s, C1 ~ 0.36 /µm: far from eq. S9's
    two constant harmonics) turns at its simulated Ω; the recommended prediction (torque
    balance on the shapes) must find it, and the harmonic model's disagreement is said."""
    from flagella.io.recording import Recording
    from flagella.simulation import FilamentParams, simulate

    sim = simulate(FilamentParams(), duration_s=6.0, fps=500)
    truth = sim.observables.rotation_hz
    mid = sim.beads_um[250:]  # transient dropped
    res = analyze(Recording(fps=500, midlines_um=mid, tether_um=np.zeros(2)))
    # midlines that start at the tether: the rotation is measured from the points >= 1 µm out
    assert res.summary["rotation_hz"]["mean"] == pytest.approx(truth, rel=0.1)
    rec = res.summary["predicted_rotation_recommended"]
    assert rec["estimate"] == "balance_midlines"
    assert rec["rotation_hz"] == pytest.approx(truth, rel=0.2)
    # C1 grows along s: eq. S9's single-point forms do not apply, and say why
    na = res.summary["predicted_rotation_not_applicable"]
    for key in ("eq4", "corrected", "exact", "balance", "balance_median"):
        assert res.summary["predicted_rotation_hz"][key] is None
        assert "not constant along s" in na[key]
