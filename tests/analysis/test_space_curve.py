"""Curvature and torsion of 3D midlines from local osculating planes, against a helix
(κ = R/(R² + c²), τ = c/(R² + c²) exactly) and a planar beat (τ = 0, κ = |C(s, t)|), with
and without tracking noise."""

from __future__ import annotations

import numpy as np
import pytest

from flagella.analysis.space_curve import noise_per_axis, space_curve, torsion_summary
from flagella.errors import ParameterError
from flagella.synthetic.free_swimming import FreeSwimmer, free_swimmer
from flagella.synthetic.waveforms import curvature_wave

HELIX = FreeSwimmer(helix_radius_um=2.0, helix_pitch_um=15.0)


@pytest.mark.parametrize("noise,tol_tau,tol_kappa", [(0.0, 0.03, 0.06), (0.05, 0.04, 0.07),
                                                     (0.1, 0.04, 0.09)])
def test_helix_torsion_and_curvature(noise, tol_tau, tol_kappa):
    syn = free_swimmer(HELIX, duration_s=0.2, noise_um=noise, noise_z_um=noise,
                       point_spacing_um=0.5, seed=7)
    ts = torsion_summary(space_curve(syn.recording.positions_3d_um, syn.s_um))
    tau, kap = syn.truth["helix_torsion_per_um"], syn.truth["helix_curvature_per_um"]
    assert ts["torsion_median_per_um"] == pytest.approx(tau, rel=tol_tau)
    assert ts["curvature_3d_median_per_um"] == pytest.approx(kap, rel=tol_kappa)


def test_mirror_helix_has_negative_torsion():
    syn = free_swimmer(HELIX, duration_s=0.1, point_spacing_um=0.5)
    p = syn.recording.positions_3d_um * [1.0, 1.0, -1.0]  # a mirror image: left-handed
    ts = torsion_summary(space_curve(p, syn.s_um))
    assert ts["torsion_median_per_um"] == pytest.approx(-syn.truth["helix_torsion_per_um"],
                                                        rel=0.03)


@pytest.mark.parametrize("noise", [0.0, 0.05, 0.1])
def test_planar_beat_has_no_torsion_and_its_curvature(noise):
    cell = FreeSwimmer(tilt_deg=35.0)
    syn = free_swimmer(cell, duration_s=0.3, noise_um=noise, noise_z_um=noise,
                       point_spacing_um=0.5, seed=8)
    sc = space_curve(syn.recording.positions_3d_um, syn.s_um)
    ts = torsion_summary(sc)
    assert abs(ts["torsion_median_per_um"]) < (0.002 if noise == 0 else 0.02)
    c = np.abs(curvature_wave(sc.s_curvature_um, syn.time_s, cell.beat))
    err = sc.curvature_per_um - c
    assert abs(np.mean(err)) < 0.02  # the noise's share is removed from λ2
    assert np.sqrt(np.mean(err**2)) < (0.005 if noise == 0 else 0.5 * noise)


def test_noise_per_axis_recovers_anisotropic_noise():
    syn = free_swimmer(FreeSwimmer(tilt_deg=20.0), duration_s=0.3, noise_um=0.05,
                       noise_z_um=0.2, point_spacing_um=0.5, seed=9)
    sig = noise_per_axis(syn.recording.positions_3d_um)
    assert sig == pytest.approx([0.05, 0.05, 0.2], rel=0.1)


def test_too_short_or_gappy_curves_are_refused():
    with pytest.raises(ParameterError, match="at least"):
        space_curve(np.zeros((2, 6, 3)), np.arange(6) * 0.5, window_um=4.0)
    p = np.zeros((2, 40, 3))
    p[0, 3] = np.nan
    with pytest.raises(ParameterError, match="no NaN"):
        space_curve(p, np.arange(40) * 0.5)
