"""Symmetries of the beat: mirror image, Ω linear in T2/T1 and sinusoidal in ψ, no rotation
for a pure first harmonic (and where the tiny residual comes from)."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from flagella.simulation.params import FilamentParams, SimOptions
from flagella.simulation.run import simulate

P = FilamentParams()
PAPER = SimOptions(discretisation="paper")  # these tests are of the bead model


@cache
def obs(T2: float, psi: float, duration: float = 0.4):
    return simulate(P.replace(T2=T2, psi=psi), duration_s=duration, options=PAPER).observables


def test_mirrored_beat_is_the_mirror_image_and_turns_the_other_way():
    a = simulate(P, duration_s=0.2, options=PAPER)
    b = simulate(P.mirrored(), duration_s=0.2, options=PAPER)
    np.testing.assert_allclose(b.beads_um[..., 0], a.beads_um[..., 0], atol=1e-9)
    np.testing.assert_allclose(b.beads_um[..., 1], -a.beads_um[..., 1], atol=1e-9)
    oa, ob = a.observables, b.observables
    assert oa.rotation_hz > 0
    assert ob.rotation_hz == pytest.approx(-oa.rotation_hz, rel=1e-8)
    assert ob.mean_curvature_per_um == pytest.approx(-oa.mean_curvature_per_um, rel=1e-6)


def test_reversing_the_second_harmonic_reverses_the_rotation():
    """(T1, T2) → (T1, −T2) is the mirror image shifted by half a beat: Ω → −Ω."""
    a, b = obs(P.T2, P.psi), obs(-P.T2, P.psi)
    assert b.rotation_hz == pytest.approx(-a.rotation_hz, rel=1e-4)


def test_rotation_is_linear_in_the_torque_ratio():
    ts = np.array([0.05, 0.1, 0.15, 0.2])
    om = np.array([obs(t * P.T1, P.psi).rotation_hz for t in ts])
    slope = np.sum(om * ts) / np.sum(ts * ts)  # line through the origin
    assert np.abs(om - slope * ts).max() < 0.02 * np.abs(om).max()  # measured 1.2 %
    assert abs(obs(0.0, P.psi).rotation_hz) < 1e-5 * abs(om).max()


def test_rotation_is_sinusoidal_in_the_phase():
    psis = np.linspace(0, 2 * np.pi, 8, endpoint=False)
    om = np.array([obs(P.T2, p).rotation_hz for p in psis])
    a = np.column_stack([np.ones_like(psis), np.sin(psis), np.cos(psis)])
    coef, *_ = np.linalg.lstsq(a, om, rcond=None)
    amp = np.hypot(coef[1], coef[2])
    assert abs(coef[0]) < 1e-4 * amp  # no offset (measured 1e-6)
    assert np.abs(om - a @ coef).max() < 0.04 * amp  # measured 2 % (third harmonic in ψ)


def test_pure_first_harmonic_does_not_turn_the_cell():
    """T2 = 0: the residual rotation is a Newton-truncation artefact, not a broken symmetry.

    A run and a run started from its mirror image half a beat later (the symmetry partner
    of its state) drift by ±1e-8 Hz at the default Newton tolerance; with a tight tolerance
    both are zero to round-off."""
    p0 = P.replace(T2=0.0)
    fps = 600.0  # half a period (1/60 s) is 10 frames
    for tol, bound in ((1e-5, 1e-7), (1e-8, 1e-13)):
        opts = SimOptions(discretisation="paper", transient_beats=20, newton_tol_um=tol)
        a = simulate(p0, duration_s=2.0, fps=fps, options=opts)
        k = int(round(40.5 / P.beat_hz * fps))
        mirror = a.beads_um[k] * np.array([1.0, -1.0])
        b = simulate(p0, duration_s=2.0, fps=fps, initial_um=mirror,
                     options=opts.replace(ramp_beats=0.0))
        wa, wb = a.observables.rotation_hz, b.observables.rotation_hz
        assert abs(wa) < bound and abs(wb) < bound, (tol, wa, wb)
    # the same with the inertial reference integrator (no Newton iteration at all)
    ref = simulate(p0, duration_s=1.0, options=PAPER.replace(integrator="reference",
                                                            transient_beats=20))
    assert abs(ref.observables.rotation_hz) < 1e-12
