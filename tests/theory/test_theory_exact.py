"""The exact RFT against hand-checkable truths: rigid rod, symmetries, convergence."""

from __future__ import annotations

import numpy as np
import pytest

from flagella.errors import ParameterError
from flagella.theory import (
    Drag,
    rft_curvature,
    rft_force,
    rft_graph,
    rft_midlines,
    rft_small_amplitude,
    rft_small_curvature,
    rod_rotation_hz,
    small_curvature_tangent_angle,
)
from flagella.theory._spectral import cheb_grid, periodic_derivative, periodic_grid

BEAT = dict(c1_per_um=0.1, c2_per_um=0.03, phi_rad=1.0, wavelength_um=45.0, length_um=40.0,
            beat_hz=20.0)
DRAG = Drag()


def test_spectral_cumulative_integral_and_derivative():
    s, w, q, d = cheb_grid(3.0, 32)
    f = np.exp(np.sin(s))
    np.testing.assert_allclose(q @ np.cos(s), np.sin(s), rtol=0, atol=1e-13)
    np.testing.assert_allclose(d @ f, np.cos(s) * f, rtol=0, atol=1e-11)
    assert w @ s**2 == pytest.approx(9.0, rel=1e-13)
    t = periodic_grid(0.05, 32)
    g = np.sin(2 * np.pi * 20 * t) ** 3
    dg = 3 * np.sin(2 * np.pi * 20 * t) ** 2 * np.cos(2 * np.pi * 20 * t) * 2 * np.pi * 20
    np.testing.assert_allclose(periodic_derivative(g, 0.05), dg, rtol=0, atol=1e-9)


def test_force_law_is_eq_s2():
    t = np.array([np.cos(0.3), np.sin(0.3)])
    n = np.array([-t[1], t[0]])
    np.testing.assert_allclose(rft_force(2.0 * t, t, DRAG), -DRAG.xi_par * 2.0 * t, rtol=1e-14)
    np.testing.assert_allclose(rft_force(3.0 * n, t, DRAG), -DRAG.xi_perp * 3.0 * n, rtol=1e-14)


def rotating_rod(length_um: float, omega_hz: float, n_frames: int = 16, n_points: int = 2001):
    """One revolution of a straight rod turning about its end at the origin."""
    t = np.arange(n_frames) / (n_frames * abs(omega_hz))
    s = np.linspace(0.0, length_um, n_points)
    ang = 2 * np.pi * omega_hz * t
    return np.stack([np.cos(ang)[:, None] * s, np.sin(ang)[:, None] * s], axis=-1), t


@pytest.mark.parametrize("omega_hz", [0.5, -2.0])
def test_rigid_rod_turning_about_its_end(omega_hz):
    length = 40.0
    rod, _ = rotating_rod(length, omega_hz)
    fps = 16 * abs(omega_hz)
    res = rft_midlines(rod, fps=fps, periodic=True)
    w = 2 * np.pi * omega_hz
    # torque of the fluid on the rod: −ξ⊥ Ω L³/3 (eq. S7 with its sign fixed)
    expected = -DRAG.xi_perp * w * length**3 / 3
    # trapezoid in s: relative error (Δs/L)²/2 = 1.25e-7
    assert res.torque_nN_um == pytest.approx(expected, rel=1e-6)
    assert res.dissipated_power_fW == pytest.approx(DRAG.xi_perp * w**2 * length**3 / 3,
                                                    rel=1e-6)
    np.testing.assert_allclose(res.force_nN, 0.0, atol=1e-12 * abs(expected) / length)
    # the balance returns the rod's own rotation, with the opposite sign
    assert res.rotation_hz == pytest.approx(-omega_hz, rel=1e-6)
    assert rod_rotation_hz(expected, length, DRAG) == pytest.approx(-omega_hz, rel=1e-12)


def test_single_harmonic_has_no_mean_torque():
    ref = rft_small_curvature(**BEAT)
    one = rft_small_curvature(**{**BEAT, "c2_per_um": 0.0})
    scale = abs(ref.torque_isotropic_nN_um) + abs(ref.torque_anisotropic_nN_um)
    assert abs(one.torque_nN_um) < 1e-12 * scale
    assert abs(one.force_nN[1]) < 1e-12 * abs(one.force_nN[0])
    g = rft_small_amplitude(y1_um=5.0, y2_um=0.0, phi_rad=1.0, wavelength_um=45.0,
                            length_um=40.0, beat_hz=20.0)
    g2 = rft_small_amplitude(y1_um=5.0, y2_um=1.5, phi_rad=1.0, wavelength_um=45.0,
                             length_um=40.0, beat_hz=20.0)
    assert abs(g.torque_nN_um) < 1e-12 * abs(g2.torque_isotropic_nN_um)


@pytest.mark.parametrize("c0", [0.0, 0.004])
@pytest.mark.parametrize("phi", [0.3, 1.0, 2.5])
def test_mirror_image_flips_the_torque(phi, c0):
    """y → −y is C → −C, and equivalently (half-period shift) φ → φ + π with C0 → −C0."""
    kw = {**BEAT, "phi_rad": phi, "c0_per_um": c0}
    base = rft_small_curvature(**kw)
    mirrored = rft_small_curvature(**{**kw, "c1_per_um": -0.1, "c2_per_um": -0.03,
                                      "c0_per_um": -c0})
    shifted = rft_small_curvature(**{**kw, "phi_rad": phi + np.pi, "c0_per_um": -c0})
    assert mirrored.torque_nN_um == pytest.approx(-base.torque_nN_um, rel=1e-11)
    assert shifted.torque_nN_um == pytest.approx(-base.torque_nN_um, rel=1e-9)
    assert mirrored.force_nN[0] == pytest.approx(base.force_nN[0], rel=1e-11)


def test_phi_to_minus_phi_is_not_a_mirror():
    """The exact torque has a large cos φ part, so φ → −φ does not flip it."""
    a = rft_small_curvature(**BEAT).torque_nN_um
    b = rft_small_curvature(**{**BEAT, "phi_rad": -1.0}).torque_nN_um
    assert abs(a + b) > 0.5 * abs(a)


def test_graph_mirror_flips_the_torque():
    kw = dict(phi_rad=0.7, wavelength_um=30.0, length_um=40.0, beat_hz=20.0)
    a = rft_small_amplitude(y1_um=4.0, y2_um=1.0, **kw)
    b = rft_small_amplitude(y1_um=-4.0, y2_um=-1.0, **kw)
    assert b.torque_nN_um == pytest.approx(-a.torque_nN_um, rel=1e-11)


def test_spectral_convergence_in_arclength_and_time():
    ref = rft_small_curvature(**BEAT, n_space=128, n_time=128).torque_nN_um
    err_s = [abs(rft_small_curvature(**BEAT, n_space=n, n_time=128).torque_nN_um / ref - 1)
             for n in (8, 12, 16, 20)]
    err_t = [abs(rft_small_curvature(**BEAT, n_space=128, n_time=n).torque_nN_um / ref - 1)
             for n in (8, 12, 16, 20)]
    for err in (err_s, err_t):
        # exponential convergence: every 4 more nodes gain a factor > 4 at least, and the
        # gain grows (an algebraic rate n^-p would give shrinking gains 1.5^p, 1.33^p, ...)
        gains = [err[i] / err[i + 1] for i in range(3)]
        assert min(gains) > 4.0
        assert gains[2] > gains[0]
        assert err[3] < 1e-6
    default = rft_small_curvature(**BEAT).torque_nN_um
    default = rft_small_curvature(**BEAT).torque_nN_um
    assert default == pytest.approx(ref, rel=1e-10)


def brute_force_torque(c1, c2, phi, lam, length, f0, drag, n_s=4001, n_t=200):
    """Independent reference: cumulative trapezoid in s, central differences in t."""
    k, w = 2 * np.pi / lam, 2 * np.pi * f0
    s = np.linspace(0.0, length, n_s)
    t = np.arange(n_t) / (n_t * f0)

    def shape(tt):
        tt = tt[:, None]
        c = c1 * np.cos(k * s - w * tt) + c2 * np.cos(k * s - 2 * w * tt + phi)
        ds = np.diff(s)
        psi = np.concatenate([np.zeros((len(tt), 1)),
                              np.cumsum(0.5 * (c[:, 1:] + c[:, :-1]) * ds, axis=1)], axis=1)
        x = np.concatenate([np.zeros((len(tt), 1)), np.cumsum(
            0.5 * (np.cos(psi[:, 1:]) + np.cos(psi[:, :-1])) * ds, axis=1)], axis=1)
        y = np.concatenate([np.zeros((len(tt), 1)), np.cumsum(
            0.5 * (np.sin(psi[:, 1:]) + np.sin(psi[:, :-1])) * ds, axis=1)], axis=1)
        return x, y, psi

    h = 1e-6
    x, y, psi = shape(t)
    xp, yp, _ = shape(t + h)
    xm, ym, _ = shape(t - h)
    vx, vy = (xp - xm) / (2 * h), (yp - ym) / (2 * h)
    tx, ty = np.cos(psi), np.sin(psi)
    vt = vx * tx + vy * ty
    fx = -drag.xi_perp * vx + drag.delta_xi * vt * tx
    fy = -drag.xi_perp * vy + drag.delta_xi * vt * ty
    tq = np.mean(x * fy - y * fx, axis=0)
    return float(np.sum(0.5 * (tq[1:] + tq[:-1]) * np.diff(s)))


def test_exact_matches_an_independent_brute_force_calculation():
    brute = brute_force_torque(0.1, 0.03, 1.0, 45.0, 40.0, 20.0, DRAG)
    exact = rft_small_curvature(**BEAT).torque_nN_um
    assert exact == pytest.approx(brute, rel=1e-5)  # brute force is O(Δs²) accurate


def test_curvature_callable_equals_closed_form_angle():
    k, w = 2 * np.pi / 45.0, 2 * np.pi * 20.0

    def curv(s, t):
        return 0.004 + 0.1 * np.cos(k * s - w * t) + 0.03 * np.cos(k * s - 2 * w * t + 1.0)

    a = rft_curvature(curv, length_um=40.0, beat_hz=20.0)
    b = rft_small_curvature(**BEAT, c0_per_um=0.004)

    def ang(s, t):
        return small_curvature_tangent_angle(s, t, c1_per_um=0.1, c2_per_um=0.03, phi_rad=1.0,
                                             wavelength_um=45.0, beat_hz=20.0, c0_per_um=0.004)

    c = rft_curvature(tangent_angle=ang, length_um=40.0, beat_hz=20.0)
    assert a.torque_nN_um == pytest.approx(b.torque_nN_um, rel=1e-10)
    assert c.torque_nN_um == pytest.approx(b.torque_nN_um, rel=1e-12)
    np.testing.assert_allclose(a.mean_force_density_nN_per_um,
                               b.mean_force_density_nN_per_um, rtol=0,
                               atol=1e-10 * np.abs(b.mean_force_density_nN_per_um).max())


def test_parts_add_up_and_force_density_integrates_to_force():
    r = rft_small_curvature(**BEAT, c0_per_um=0.004)
    assert r.torque_isotropic_nN_um + r.torque_anisotropic_nN_um == pytest.approx(
        r.torque_nN_um, rel=1e-14)
    np.testing.assert_allclose(r.weights_um @ r.mean_force_density_nN_per_um, r.force_nN,
                               rtol=1e-14)
    # the isotropic force −ξ⊥ ∂t r averages out exactly, its torque does not: with
    # isotropic drag (ξ⊥ = ξ∥) the mean force vanishes but the mean torque is finite
    iso = rft_small_curvature(**BEAT, drag=Drag(ratio=1.0))
    np.testing.assert_allclose(iso.force_nN, 0.0, atol=1e-12 * abs(r.force_nN[0]))
    assert abs(iso.torque_nN_um) > 0.01 * abs(r.torque_nN_um)
    assert iso.torque_anisotropic_nN_um == 0.0


def test_graph_measure_projected_vs_arclength():
    kw = dict(y1_um=5.0, y2_um=1.5, phi_rad=0.7, wavelength_um=40.0, length_um=40.0,
              beat_hz=20.0)
    a = rft_small_amplitude(**kw)
    p = rft_small_amplitude(**kw, measure="projected")
    assert a.torque_nN_um != pytest.approx(p.torque_nN_um, rel=0.1)


@pytest.mark.parametrize("bad", [
    dict(length_um=0.0), dict(length_um=float("nan")), dict(beat_hz=-1.0),
    dict(wavelength_um=0.0), dict(c1_per_um=float("inf")), dict(n_space=2),
    dict(n_time=4), dict(drag="paper"),
])
def test_bad_parameters_raise_parameter_error(bad):
    with pytest.raises(ParameterError):
        rft_small_curvature(**{**BEAT, **bad})


def test_non_periodic_waveform_is_refused():
    with pytest.raises(ParameterError, match="periodic"):
        rft_graph(lambda x, t: np.sin(x) * t, length_um=10.0, beat_hz=20.0)
    with pytest.raises(ParameterError, match="s = 0"):
        rft_curvature(tangent_angle=lambda s, t: 0.1 + 0 * s * t, length_um=10.0, beat_hz=5.0)
    with pytest.raises(ParameterError, match="exactly one"):
        rft_curvature(length_um=10.0, beat_hz=5.0)
