"""A free swimmer's head path, CASA quantities and path curvature against synthetic cells
whose path is prescribed (a circle or a helix of known radius, a lateral wobble of known
amplitude at the beat frequency)."""

from __future__ import annotations

import numpy as np
import pytest

import flagella
from flagella.analysis.casa import casa
from flagella.analysis.path import beat_averaged_path, mean_path_curvature
from flagella.synthetic.free_swimming import FreeSwimmer, free_swimmer

KEYS = {"vcl_um_per_s", "vap_um_per_s", "vsl_um_per_s", "lin", "str", "wob", "alh_um",
        "bcf_hz", "path_curvature_per_um", "path_curvature_ci95_per_um"}
THREE_D_KEYS = {"rolling_hz", "rolling_note", "beat_plane_tilt_deg", "out_of_plane_rms_um",
                "torsion_median_per_um"}


def _continuum_vcl(v, w, f, duration):
    """Mean speed of x = v t, y = w sin(2π f t) by fine quadrature (not frame sampling)."""
    t = np.linspace(0, duration, 200_001)
    return float(np.mean(np.hypot(v, 2 * np.pi * f * w * np.cos(2 * np.pi * f * t))))


def test_casa_of_a_straight_path_with_a_wobble():
    v, w, f = 60.0, 1.5, 19.3
    t = np.arange(1000) / 500.0
    head = np.stack([v * t, w * np.sin(2 * np.pi * f * t)], axis=1)
    phase = 2 * np.pi * f * t
    avg = beat_averaged_path(head, fps=500.0, phase_rad=phase)
    c = casa(head, avg, fps=500.0, phase_rad=phase)
    assert c["vap_um_per_s"] == pytest.approx(v, rel=1e-3)
    assert c["vsl_um_per_s"] == pytest.approx(v, rel=0.01)
    assert c["vcl_um_per_s"] == pytest.approx(_continuum_vcl(v, w, f, 2.0), rel=0.003)
    assert c["alh_um"] == pytest.approx(2 * w, rel=0.01)
    assert c["bcf_hz"] == pytest.approx(2 * f, rel=0.02)
    assert c["lin"] == pytest.approx(c["vsl_um_per_s"] / c["vcl_um_per_s"])
    assert c["str"] == pytest.approx(1.0, abs=0.01)
    assert c["wob"] == pytest.approx(v / c["vcl_um_per_s"], rel=1e-3)


def test_beat_average_removes_every_harmonic_of_a_modulated_beat():
    t = np.arange(2000) / 500.0
    f = 20 + 2 * np.sin(2 * np.pi * 0.3 * t)  # a frequency-modulated beat
    phase = 2 * np.pi * np.cumsum(f) / 500.0
    head = np.stack([50 * t + np.sin(phase) + 0.4 * np.cos(2 * phase), 0 * t], axis=1)
    avg = beat_averaged_path(head, fps=500.0, phase_rad=phase)
    ok = np.isfinite(avg[:, 0])
    assert np.max(np.abs(avg[ok, 0] - 50 * t[ok])) < 0.05  # µm, against ±1.4 µm wobble


@pytest.mark.parametrize("radius", [80.0, -200.0])
def test_path_curvature_of_a_circle_with_its_interval(radius):
    cell = FreeSwimmer(path_radius_um=radius, wobble_um=1.5, tilt_deg=15.0)
    syn = free_swimmer(cell, duration_s=2.0, noise_um=0.02, noise_z_um=0.05, seed=21)
    a = flagella.analyze(syn.recording)
    fs = a.free_swimming
    assert KEYS <= set(fs) and THREE_D_KEYS <= set(a.three_d)
    assert fs["path_curvature_per_um"] == pytest.approx(1 / radius, rel=0.05)
    lo, hi = fs["path_curvature_ci95_per_um"]
    assert lo <= 1 / radius <= hi
    assert fs["vap_um_per_s"] == pytest.approx(cell.speed_um_per_s, rel=0.02)
    assert fs["alh_um"] == pytest.approx(syn.truth["alh_um"], rel=0.1)
    assert fs["body_turning_rate_hz"] == pytest.approx(
        cell.speed_um_per_s / radius / (2 * np.pi), rel=0.1)
    st = a.result.free_swimming.steering
    k = len(st["time_s"])
    assert k == len(a.result.spectrograms[a.result.reference_s0_um].time_s)
    assert all(len(st[n]) == k for n in ("path_curvature_per_um", "c0_per_um", "c2_per_um",
                                         "second_harmonic_phase_rad"))
    assert np.nanmedian(st["path_curvature_per_um"]) == pytest.approx(1 / radius, rel=0.1)


def test_helical_path_curvature_and_torsion():
    cell = FreeSwimmer(path_radius_um=30.0, climb_um_per_s=30.0, speed_um_per_s=60.0)
    syn = free_swimmer(cell, duration_s=2.0, seed=22)
    fs = flagella.analyze(syn.recording).free_swimming
    assert fs["path_curvature_3d_median_per_um"] == pytest.approx(
        syn.truth["path_curvature_3d_per_um"], rel=0.05)
    assert fs["path_torsion_median_per_um"] == pytest.approx(
        syn.truth["path_torsion_per_um"], rel=0.1)


def test_a_2d_free_swimmer_gets_the_block_but_no_three_d():
    cell = FreeSwimmer(path_radius_um=-120.0, wobble_um=1.0)
    syn = free_swimmer(cell, duration_s=2.0, three_d=False, seed=23)
    a = flagella.analyze(syn.recording, free_swimmer=True)
    assert a.three_d is None and KEYS <= set(a.free_swimming)
    assert a.free_swimming["path_curvature_per_um"] == pytest.approx(-1 / 120.0, rel=0.05)
    assert a.summary["beat_frequency_hz"] == pytest.approx(cell.beat.beat_hz, rel=0.003)
    from flagella.synthetic import synthetic_recording

    tethered = flagella.analyze(synthetic_recording().recording)
    assert tethered.free_swimming is None and tethered.three_d is None


def test_mean_path_curvature_needs_three_blocks_for_an_interval():
    t = np.arange(300) / 500.0
    p = np.stack([np.cos(t), np.sin(t)], axis=1) * 100
    out = mean_path_curvature(p, 2 * np.pi * 20 * t, block_beats=4)
    assert out["path_curvature_per_um"] == pytest.approx(0.01, rel=1e-3)
    assert out["path_curvature_ci95_per_um"] is None and out["n_blocks"] == 2


def test_a_mean_curvature_swims_the_circle_of_the_models_own_balance():
    """A planar travelling wave with a mean curvature C0 (the simulator's free swimmer with a
    static moment T0, no second harmonic) swims on a circle set by its own force and torque
    balance: the analysis of its tracked shapes recovers that circle, its speed, turning
    rate and C0 (the simulator's own path curvature samples one point per beat; the
    analysis uses the beat-averaged path of every frame)."""
    from flagella.io.recording import Recording
    from flagella.simulation import simulate
    from flagella.simulation.params import FilamentParams

    sim = simulate(FilamentParams(T2=0.0, T0=0.05), duration_s=2.2, fps=500, free=True)
    truth = sim.summary()
    rec = Recording(fps=500, midlines_um=sim.beads_um[250:], source="<simulated free cell>")
    a = flagella.analyze(rec, free_swimmer=True)
    fs = a.free_swimming
    assert truth["path_curvature_per_um"] < -0.05  # a tight clockwise circle
    assert fs["path_curvature_per_um"] == pytest.approx(truth["path_curvature_per_um"],
                                                        rel=0.01)
    assert fs["vap_um_per_s"] == pytest.approx(truth["speed_um_per_s"], rel=0.01)
    assert fs["body_turning_rate_hz"] == pytest.approx(truth["rotation_hz"], rel=0.01)
    assert a.summary["mean_curvature_flagellum_per_um"] == pytest.approx(
        truth["mean_curvature_per_um"], rel=0.02)
