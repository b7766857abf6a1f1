"""Free swimming in 2D: speed, path curvature, straight swimming for a pure first harmonic,
and steering by the second-harmonic phase ψ (Fig. 4e)."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from flagella.simulation.params import FilamentParams, SimOptions
from flagella.simulation.run import simulate

P = FilamentParams()
PAPER = SimOptions(discretisation="paper")  # these tests are of the bead model


@cache
def swim(T2: float = P.T2, psi: float = P.psi, duration: float = 0.6, psi_rate: float = 0.0):
    return simulate(P.replace(T2=T2, psi=psi, psi_rate=psi_rate), duration_s=duration,
                    free=True, options=PAPER).observables


def test_free_swimmer_swims_on_a_circle_consistent_with_its_turning_rate():
    o = swim()
    assert 20 < o.speed_um_per_s < 200  # measured 64 µm/s
    assert o.path_curvature_per_um != 0
    # kinematics of steady circular swimming: path curvature = 2π Ω_body / v
    assert o.path_curvature_per_um == pytest.approx(
        2 * np.pi * o.rotation_hz / o.speed_um_per_s, rel=0.02)


def test_pure_first_harmonic_swims_straight():
    o0, o = swim(T2=0.0, duration=1.0), swim()
    # residuals ~1e-9 relative: what is left of the start-up ramp's transient (the ramp is
    # not symmetric under the half-beat shift), measured 2e-16 after 10 discarded beats
    assert abs(o0.path_curvature_per_um) < 1e-6 * abs(o.path_curvature_per_um)
    assert abs(o0.rotation_hz) < 1e-6 * abs(o.rotation_hz)
    assert o0.speed_um_per_s > 20


def test_mirrored_and_phase_flipped_beats_curve_the_other_way():
    o = swim()
    om = simulate(P.mirrored(), duration_s=0.6, free=True, options=PAPER).observables
    assert om.path_curvature_per_um == pytest.approx(-o.path_curvature_per_um, rel=1e-8)
    assert om.speed_um_per_s == pytest.approx(o.speed_um_per_s, rel=1e-10)
    # ψ → ψ + π is the mirror image half a beat later
    assert swim(psi=P.psi + np.pi).path_curvature_per_um == pytest.approx(
        -o.path_curvature_per_um, rel=1e-3)


def test_a_drifting_phase_steers_the_cell():
    """With ψ(t) drifting once round in 3 s, the local path curvature follows the curve
    κ(ψ) measured at constant ψ; over a full ψ cycle the cell turns back (net ≈ 0)."""
    psis = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    k_const = np.array([swim(psi=p).path_curvature_per_um for p in psis])
    a = np.column_stack([np.ones(8), np.sin(psis), np.cos(psis)])
    c_const, *_ = np.linalg.lstsq(a, k_const, rcond=None)
    rate = 2 * np.pi / 3.0
    r = simulate(P.replace(psi=0.0, psi_rate=rate), duration_s=3.2, free=True, options=PAPER)
    o = r.observables
    d = np.diff(o.path_um, axis=0)
    turn = np.diff(np.unwrap(np.arctan2(d[:, 1], d[:, 0]))) / np.linalg.norm(d[1:], axis=1)
    psi_mid = (rate * o.path_time_s[1:-1]) % (2 * np.pi)
    b = np.column_stack([np.ones_like(psi_mid), np.sin(psi_mid), np.cos(psi_mid)])
    c_drift, *_ = np.linalg.lstsq(b, turn, rcond=None)
    amp_const, amp_drift = np.hypot(*c_const[1:]), np.hypot(*c_drift[1:])
    assert turn.min() < -0.5 * amp_const and turn.max() > 0.5 * amp_const  # turns both ways
    assert amp_drift == pytest.approx(amp_const, rel=0.2)  # measured 0.0211 vs 0.0190 1/µm
    assert abs(c_drift[0]) < 0.01 * amp_drift
    assert o.speed_um_per_s > 20
