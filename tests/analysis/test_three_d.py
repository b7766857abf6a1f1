"""The 3D waveform against synthetic cells with a known beat, rolling and tilt: the beat in
its own (rolling) plane, what the x-y projection does instead, and the plane itself."""

from __future__ import annotations

import numpy as np
import pytest

import flagella
from flagella.analysis.pipeline import analyze as in_plane
from flagella.errors import InputError
from flagella.io.recording import Recording
from flagella.synthetic.free_swimming import FreeSwimmer, free_swimmer

F_ROLL, TILT = 9.5, 20.0


@pytest.fixture(scope="module")
def rolling():
    """A human-like cell: 19.3-Hz beat rolling at 9.5 Hz (the issue's case), tracked with
    noise and missing distal points."""
    syn = free_swimmer(FreeSwimmer(rolling_hz=F_ROLL, tilt_deg=TILT, path_radius_um=150.0),
                       duration_s=2.0, noise_um=0.02, noise_z_um=0.06,
                       tip_missing_max_points=4, seed=11)
    return syn, flagella.analyze(syn.recording)


def test_rolling_rate_and_beat_in_the_rolling_frame(rolling):
    syn, a = rolling
    b = syn.cell.beat
    td, s = a.three_d, a.summary
    assert td["rolling_hz"] == pytest.approx(F_ROLL, abs=0.03)
    lo, hi = td["rolling_ci95_hz"]
    assert lo <= F_ROLL <= hi and hi - lo < 0.2
    assert s["beat_frequency_hz"] == pytest.approx(b.beat_hz, rel=0.003)
    assert s["first_harmonic_amplitude_per_um"] == pytest.approx(b.c1_per_um, rel=0.03)
    assert s["second_harmonic"]["amplitude_per_um"] == pytest.approx(b.c2_per_um, rel=0.12)
    assert s["second_harmonic"]["phase_rad"] == pytest.approx(b.phi_rad, abs=0.1)
    assert s["wavelength_um"] == pytest.approx(b.wavelength_um, rel=0.03)


def test_the_x_y_projection_shows_f_plus_and_minus_the_roll_not_f(rolling):
    syn, _ = rolling
    r = in_plane(Recording(fps=500, midlines_um=syn.recording.midlines_um), predictions=False)
    f, psd = r.spectra["freq_hz"], r.spectra["psd"][:, -1]
    near = lambda f0: psd[np.abs(f - f0) <= 0.75].max()  # noqa: E731
    f0 = syn.cell.beat.beat_hz
    assert near(f0 + F_ROLL) > 10 * near(f0) and near(f0 - F_ROLL) > 10 * near(f0)


def test_opposite_rolling_has_the_opposite_sign():
    syn = free_swimmer(FreeSwimmer(rolling_hz=-4.0, tilt_deg=40.0), duration_s=1.0, seed=12)
    a = flagella.analyze(syn.recording)
    assert a.three_d["rolling_hz"] == pytest.approx(-4.0, abs=0.03)


@pytest.mark.parametrize("tilt", [30.0, 70.0])
def test_a_tilted_beat_seen_from_above_loses_c1_but_not_in_its_plane(tilt):
    cell = FreeSwimmer(tilt_deg=tilt)
    syn = free_swimmer(cell, duration_s=1.5)
    a = flagella.analyze(syn.recording)
    b = cell.beat
    assert a.three_d["beat_plane_tilt_deg"] == pytest.approx(tilt, abs=0.5)
    assert a.three_d["rolling_hz"] == pytest.approx(0.0, abs=0.02)
    assert a.first_harmonic_amplitude_per_um == pytest.approx(b.c1_per_um, rel=0.01)
    assert a.second_harmonic_amplitude_per_um == pytest.approx(b.c2_per_um, rel=0.03)
    xy = in_plane(Recording(fps=500, midlines_um=syn.recording.midlines_um),
                  predictions=False).summary
    # the projection shortens the lateral excursions: C1 seen from above is smaller
    # (measured: 0.94 of it at 30°, 0.45 at 70°), C2 less so
    c1_xy = xy["first_harmonic_amplitude_per_um"] / b.c1_per_um
    assert c1_xy < (0.96 if tilt == 30 else 0.5)


def test_a_non_planar_beat_has_an_out_of_plane_amplitude():
    syn = free_swimmer(FreeSwimmer(out_of_plane_um=3.0), duration_s=1.0)
    a = flagella.analyze(syn.recording)
    true_rms = float(np.sqrt(np.mean(syn.body_um[..., 2] ** 2)))
    # against the plane of best fit of each beat, so at most the true r.m.s.
    assert 0.7 * true_rms < a.three_d["out_of_plane_rms_um"] <= true_rms
    planar = flagella.analyze(free_swimmer(FreeSwimmer(tilt_deg=20.0),
                                           duration_s=1.0).recording)
    assert planar.three_d["out_of_plane_rms_um"] < 0.01


def test_a_helical_beat_has_torsion_and_no_rolling_plane():
    from flagella.analysis.path import whole_beats  # noqa: F401
    from flagella.analysis.three_d import rolling_rate, three_d_geometry

    syn = free_swimmer(FreeSwimmer(helix_radius_um=2.0, helix_pitch_um=15.0), duration_s=0.5)
    g = three_d_geometry(syn.recording)
    phase = 2 * np.pi * syn.cell.beat.beat_hz * syn.time_s
    roll = rolling_rate(g, phase, 500.0)
    assert roll["rolling_hz"] is None and "no plane" in roll["rolling_note"]
    from flagella.analysis.space_curve import torsion_summary

    assert torsion_summary(g.space)["torsion_median_per_um"] == pytest.approx(
        syn.truth["helix_torsion_per_um"], rel=0.05)


def test_not_3d_or_too_little_depth_is_refused():
    from flagella.analysis.three_d import three_d_geometry

    syn = free_swimmer(duration_s=0.1, three_d=False)
    with pytest.raises(InputError, match="not a 3D"):
        three_d_geometry(syn.recording)
    rec = free_swimmer(duration_s=0.1).recording
    z = rec.z_um.copy()
    z[:, 12:] = np.nan  # depth over 5.5 µm only
    with pytest.raises(InputError, match="trusted over"):
        three_d_geometry(Recording(fps=500, midlines_um=rec.midlines_um, z_um=z,
                                   meta=rec.meta))
