"""Every closed form against the exact RFT as the amplitude goes to zero.

For a formula that is the correct leading-order result, ratio − 1 must vanish like
amplitude² (observed order ≈ 2 from a log–log fit). A printed formula that fails is
shown to fail, and its corrected form (flagella.theory.corrected) is tested the same way.
"""

from __future__ import annotations

import numpy as np
import pytest

from flagella.theory import Drag, rft_force, rft_small_amplitude, rft_small_curvature
from flagella.theory import closed_forms as cf
from flagella.theory import corrected as cr

DRAG = Drag()
EPS = np.array([0.08, 0.04, 0.02])
F0 = 20.0
L = 40.0


def observed_order(eps, err):
    err = np.abs(np.asarray(err, dtype=float))
    return float(np.polyfit(np.log(eps), np.log(err), 1)[0])


def assert_converges(ratios, *, target=1.0, order=2.0, tol_order=0.15, tol_last=2e-2):
    dev = np.asarray(ratios) - target
    assert abs(dev[-1]) < tol_last, f"ratio does not tend to {target}: {ratios}"
    assert observed_order(EPS, dev) == pytest.approx(order, abs=tol_order), ratios


def profile_ratio(weights, exact, closed):
    """Least-squares factor a in exact ≈ a·closed over the flagellum."""
    return float(np.sum(weights * exact * closed) / np.sum(weights * closed * closed))


# ------------------------------------------------------------------ small amplitude
def graph(eps, *, lam, phi, measure="arclength"):
    return rft_small_amplitude(y1_um=5.0 * eps, y2_um=1.5 * eps, phi_rad=phi,
                               wavelength_um=lam, length_um=L, beat_hz=F0, measure=measure)


def amp(eps, lam, phi):
    return dict(y1_um=5.0 * eps, y2_um=1.5 * eps, phi_rad=phi, wavelength_um=lam,
                beat_hz=F0, drag=DRAG)


@pytest.mark.parametrize("lam,phi", [(30.0, 0.3), (45.0, 2.0)])
def test_eq3_printed_has_the_wrong_sign(lam, phi):
    ratios = []
    for e in EPS:
        r = graph(e, lam=lam, phi=phi, measure="projected")
        closed = cf.eq3_mean_force_density(r.coord_um, **amp(e, lam, phi))
        ratios.append(profile_ratio(r.weights_um, r.mean_force_density_nN_per_um[:, 1], closed))
    assert_converges(ratios, target=-1.0)


@pytest.mark.parametrize("measure", ["arclength", "projected"])
@pytest.mark.parametrize("lam,phi", [(30.0, 0.3), (45.0, 2.0)])
def test_eq3_corrected(lam, phi, measure):
    ratios = []
    for e in EPS:
        r = graph(e, lam=lam, phi=phi, measure=measure)
        closed = cr.mean_force_density_small_amplitude(r.coord_um, **amp(e, lam, phi),
                                                       measure=measure)
        exact = r.mean_force_density_nN_per_um[:, 1]
        ratios.append(profile_ratio(r.weights_um, exact, closed))
        # the profile is the cosine of eq. 3 (not only its projection)
        resid = exact - ratios[-1] * closed
        assert np.max(np.abs(resid)) < 0.05 * np.max(np.abs(closed))
    assert_converges(ratios)


def test_s4_instantaneous_forces_pointwise():
    rng = np.random.default_rng(7)
    x, t = rng.uniform(0, L, 200), rng.uniform(0, 1 / F0, 200)
    k, w = 2 * np.pi / 45.0, 2 * np.pi * F0
    ex, ey = [], []
    for e in EPS:
        a, b = 5.0 * e, 1.5 * e
        yt = -w * (a * np.cos(k * x - w * t) + 2 * b * np.cos(k * x - 2 * w * t + 1.0))
        yx = k * (a * np.cos(k * x - w * t) + b * np.cos(k * x - 2 * w * t + 1.0))
        norm = np.sqrt(1 + yx**2)
        tan = np.stack([1 / norm, yx / norm], axis=-1)
        v = np.stack([0 * yt, yt], axis=-1)
        f = rft_force(v, tan, DRAG)
        fx, fy = cf.s4_force_density(yt, yx, DRAG)
        ex.append(np.max(np.abs(f[:, 0] - fx)))
        ey.append(np.max(np.abs(f[:, 1] - fy)))
    assert observed_order(EPS, ex) == pytest.approx(4.0, abs=0.1)  # O(ε⁴) as printed
    assert observed_order(EPS, ey) == pytest.approx(5.0, abs=0.1)  # O(ε⁵) as printed


@pytest.mark.parametrize("lam,phi", [(30.0, 0.3), (40.0, 1.2), (45.0, 2.0), (60.0, 4.0)])
def test_s5_printed_is_the_limit_of_its_own_bookkeeping(lam, phi):
    """S5 = ∫ x⟨f_y⟩ dx over dx: exact in that bookkeeping, order 2."""
    ratios = [graph(e, lam=lam, phi=phi, measure="projected").torque_x_fy_nN_um
              / cf.s5_torque(**amp(e, lam, phi), length_um=L) for e in EPS]
    assert_converges(ratios)


@pytest.mark.parametrize("lam,phi", [(30.0, 0.3), (40.0, 1.2), (45.0, 2.0)])
def test_s5_printed_misses_terms_of_the_same_order(lam, phi):
    """Against the RFT torque of the same kinematics (ds measure, full r × f) it fails."""
    r = graph(EPS[-1], lam=lam, phi=phi).torque_nN_um / cf.s5_torque(
        **amp(EPS[-1], lam, phi), length_um=L)
    assert abs(r - 1) > 0.5


@pytest.mark.parametrize("measure", ["arclength", "projected"])
@pytest.mark.parametrize("terms", ["full", "x_fy"])
@pytest.mark.parametrize("lam,phi", [(30.0, 0.3), (45.0, 2.0), (60.0, 4.0)])
def test_s5_corrected(lam, phi, measure, terms):
    ratios = []
    for e in EPS:
        r = graph(e, lam=lam, phi=phi, measure=measure)
        exact = r.torque_nN_um if terms == "full" else r.torque_x_fy_nN_um
        ratios.append(exact / cr.torque_small_amplitude(**amp(e, lam, phi), length_um=L,
                                                        measure=measure, terms=terms))
    assert_converges(ratios)


@pytest.mark.parametrize("phi", [0.3, 2.0])
def test_s6_and_s8_printed_at_lambda_equal_L(phi):
    kw = lambda e: dict(y1_um=5.0 * e, y2_um=1.5 * e, phi_rad=phi, beat_hz=F0, drag=DRAG)  # noqa: E731
    t_ratio, w_ratio = [], []
    for e in EPS:
        r = graph(e, lam=L, phi=phi, measure="projected")
        t_ratio.append(r.torque_x_fy_nN_um / cf.s6_torque(**kw(e)))
        om = 3 * r.torque_x_fy_nN_um / (DRAG.xi_perp * L**3) / (2 * np.pi)
        w_ratio.append(om / cf.s8_rotation_hz(**kw(e), length_um=L))
    assert_converges(t_ratio)
    assert_converges(w_ratio)
    # S6 is a λ → L statement only
    r = graph(EPS[-1], lam=45.0, phi=phi, measure="projected")
    assert abs(r.torque_x_fy_nN_um / cf.s6_torque(**kw(EPS[-1])) - 1) > 0.05


@pytest.mark.parametrize("measure", ["arclength", "projected"])
@pytest.mark.parametrize("phi", [0.3, 2.0])
def test_s6_and_s8_corrected(phi, measure):
    kw = lambda e: dict(y1_um=5.0 * e, y2_um=1.5 * e, phi_rad=phi, beat_hz=F0, drag=DRAG,  # noqa: E731
                        measure=measure)
    t_ratio, w_ratio = [], []
    for e in EPS:
        r = graph(e, lam=L, phi=phi, measure=measure)
        t_ratio.append(r.torque_nN_um / cr.torque_small_amplitude_lambda_eq_L(**kw(e)))
        w_ratio.append(r.rotation_hz / cr.rotation_small_amplitude_lambda_eq_L_hz(
            **kw(e), length_um=L))
    assert_converges(t_ratio)
    assert_converges(w_ratio)


def test_s6_sign_flips_for_the_arclength_measure():
    """With ξ⊥/ξ∥ = 1.81 < 2 the true-arclength torque has the opposite sign of S6."""
    r = graph(EPS[-1], lam=L, phi=1.0)
    assert np.sign(r.torque_nN_um) == -np.sign(cf.s6_torque(
        y1_um=5.0 * EPS[-1], y2_um=1.5 * EPS[-1], phi_rad=1.0, beat_hz=F0))


def test_s7_printed_sign_is_wrong():
    rot = 0.4
    printed = cf.s7_rod_torque(rot, L, DRAG)
    true = -DRAG.xi_perp * 2 * np.pi * rot * L**3 / 3  # checked by the rotating-rod test
    assert printed == pytest.approx(-true, rel=1e-14)


@pytest.mark.parametrize("lam,phi", [(30.0, 0.3), (45.0, 2.0)])
def test_s16_propulsive_force(lam, phi):
    printed, corrected = [], []
    for e in EPS:
        r = graph(e, lam=lam, phi=phi)
        fx = r.force_nN[0] / L  # mean density per unit x (uniform along x)
        kw = dict(y1_um=5.0 * e, y2_um=1.5 * e, wavelength_um=lam, beat_hz=F0, drag=DRAG)
        printed.append(fx / cf.s16_propulsive_force_density(**kw))
        corrected.append(fx / cr.propulsive_force_density_small_amplitude(**kw))
    assert_converges(printed, target=-1.0)  # printed as a magnitude
    assert_converges(corrected)


@pytest.mark.parametrize("measure", ["arclength", "projected"])
@pytest.mark.parametrize("lam,phi", [(40.0, 0.3), (45.0, 2.0)])
def test_s16_trajectory_curvature(lam, phi, measure):
    ratios = []
    for e in EPS:
        r = graph(e, lam=lam, phi=phi, measure=measure)
        exact = DRAG.xi_perp * 2 * np.pi * r.rotation_hz / abs(r.force_nN[0] / L)
        ratios.append(exact / cr.trajectory_curvature_small_amplitude(
            **amp(e, lam, phi), length_um=L, measure=measure))
    assert_converges(ratios)
    if lam == L:
        e = EPS[-1]
        lim = cr.trajectory_curvature_small_amplitude_lambda_eq_L(
            y1_um=5.0 * e, y2_um=1.5 * e, phi_rad=phi, length_um=L, measure=measure)
        gen = cr.trajectory_curvature_small_amplitude(**amp(e, lam, phi), length_um=L,
                                                      measure=measure)
        assert lim == pytest.approx(gen, rel=1e-12)


def test_s16_printed_trajectory_curvature_lacks_6_over_L2():
    kw = dict(y1_um=5.0, y2_um=1.5, phi_rad=0.8)
    printed = cf.s16_trajectory_curvature(**kw)
    fixed = cr.trajectory_curvature_small_amplitude_lambda_eq_L(**kw, length_um=L,
                                                                measure="projected")
    assert fixed == pytest.approx(6.0 / L**2 * printed, rel=1e-14)


# ------------------------------------------------------------------ small curvature
def curv(eps, *, lam, phi, c0=0.0, c1=0.1, c2=0.03):
    return dict(c1_per_um=c1 * eps, c2_per_um=c2 * eps, phi_rad=phi, wavelength_um=lam,
                length_um=L, beat_hz=F0, c0_per_um=c0 * eps)


@pytest.mark.parametrize("lam,phi", [(30.0, 0.3), (40.0, 1.0), (45.0, 2.5), (60.0, 0.0)])
def test_s13_printed_disagrees_with_the_exact_limit(lam, phi):
    kw = curv(EPS[-1], lam=lam, phi=phi)
    kw.pop("c0_per_um")
    r = rft_small_curvature(**kw)
    s13 = cf.s13_torque(**kw)
    assert abs(r.torque_nN_um / s13 - 1) > 0.5
    assert abs(r.torque_anisotropic_nN_um / s13 - 1) > 0.5  # not even the part it keeps


@pytest.mark.parametrize("c0", [0.0, 0.004])
@pytest.mark.parametrize("lam,phi", [(30.0, 0.3), (40.0, 1.0), (45.0, 2.5), (60.0, 0.0),
                                     (400.0, 1.0), (15.0, 4.0)])
def test_s13_corrected(lam, phi, c0):
    tot, iso, ani = [], [], []
    for e in EPS:
        kw = curv(e, lam=lam, phi=phi, c0=c0)
        r = rft_small_curvature(**kw)
        tot.append(r.torque_nN_um / cr.torque_small_curvature(**kw))
        iso.append(r.torque_isotropic_nN_um / cr.torque_small_curvature(**kw, part="isotropic"))
        ani.append(r.torque_anisotropic_nN_um
                   / cr.torque_small_curvature(**kw, part="anisotropic"))
        om = cr.rotation_small_curvature_hz(**kw)
        assert r.rotation_hz / om == pytest.approx(tot[-1], rel=1e-12)
    for ratios in (tot, iso, ani):
        assert_converges(ratios)


@pytest.mark.parametrize("phi", [0.0, 1.0, 2.5])
def test_s14_printed_is_s13_at_lambda_equal_L(phi):
    kw = dict(c1_per_um=0.1, c2_per_um=0.03, phi_rad=phi, length_um=L, beat_hz=F0)
    assert cf.s14_torque(**kw) == pytest.approx(cf.s13_torque(**kw, wavelength_um=L),
                                                rel=1e-12)


@pytest.mark.parametrize("c0", [0.0, 0.004])
@pytest.mark.parametrize("phi", [0.0, 1.0, 2.5])
def test_s14_and_eq4_corrected(phi, c0):
    t_ratio, w_ratio = [], []
    for e in EPS:
        kw = curv(e, lam=L, phi=phi, c0=c0)
        r = rft_small_curvature(**kw)
        kw.pop("wavelength_um")
        t_ratio.append(r.torque_nN_um / cr.torque_small_curvature_lambda_eq_L(**kw))
        w_ratio.append(r.rotation_hz / cr.rotation_small_curvature_lambda_eq_L_hz(**kw))
        assert cr.torque_small_curvature_lambda_eq_L(**kw) == pytest.approx(
            cr.torque_small_curvature(**kw, wavelength_um=L), rel=1e-12)
    assert_converges(t_ratio)
    assert_converges(w_ratio)


@pytest.mark.parametrize("phi", [0.3, 1.0, 2.5])
def test_eq4_printed(phi):
    kw = dict(c1_per_um=0.1, c2_per_um=0.03, phi_rad=phi, length_um=L, beat_hz=F0)
    # eq. 4 = Ω = 3 T/(ξ⊥L³) of S14 without its cos φ term
    k6 = (2 * np.pi / L) ** 6
    cos_term = -DRAG.xi_perp * DRAG.zeta * 2 * np.pi * F0 * 0.03 * 0.1**2 * np.pi * np.cos(
        phi) / (4 * k6)
    s14_sin = cf.s14_torque(**kw) - cos_term
    assert cf.eq4_rotation_hz(**kw) == pytest.approx(
        3 * s14_sin / (DRAG.xi_perp * L**3) / (2 * np.pi), rel=1e-12)
    # ... and is not the small-amplitude limit of the exact RFT
    e = EPS[-1]
    kw_e = curv(e, lam=L, phi=phi)
    r = rft_small_curvature(**kw_e)
    kw_e.pop("wavelength_um"), kw_e.pop("c0_per_um")
    assert abs(r.rotation_hz / cf.eq4_rotation_hz(**kw_e) - 1) > 0.5


@pytest.mark.parametrize("lam", [40.0, 45.0, 30.0])
def test_s15_mean_curvature_torque(lam):
    printed, corrected = [], []
    for e in EPS:
        kw = curv(e, lam=lam, phi=0.0, c0=0.004, c2=0.0)
        r_plus = rft_small_curvature(**kw).torque_nN_um
        r_minus = rft_small_curvature(**{**kw, "c0_per_um": -kw["c0_per_um"]}).torque_nN_um
        odd = 0.5 * (r_plus - r_minus)  # the part odd in C0
        corrected.append(odd / cr.torque_mean_curvature(
            c0_per_um=kw["c0_per_um"], c1_per_um=kw["c1_per_um"], wavelength_um=lam,
            length_um=L, beat_hz=F0))
        printed.append(odd / cf.s15_torque(c0_per_um=kw["c0_per_um"],
                                           c1_per_um=kw["c1_per_um"], length_um=L,
                                           beat_hz=F0))
    assert_converges(corrected)
    assert abs(printed[-1] - 1) > 0.5


def test_mean_curvature_times_second_harmonic_squared():
    """C0 C2² contributes with twice the coefficient of C0 C1² (absent from S15)."""
    ratios = []
    for e in EPS:
        kw = curv(e, lam=45.0, phi=0.0, c0=0.004, c1=0.0, c2=0.1)
        ratios.append(rft_small_curvature(**kw).torque_nN_um / cr.torque_small_curvature(**kw))
    assert_converges(ratios)
    g = cr.small_curvature_coefficients(2 * np.pi * L / 45.0)
    a = cr.torque_mean_curvature(c0_per_um=1e-3, c1_per_um=0.0, c2_per_um=1e-2,
                                 wavelength_um=45.0, length_um=L, beat_hz=F0)
    b = cr.torque_mean_curvature(c0_per_um=1e-3, c1_per_um=1e-2, wavelength_um=45.0,
                                 length_um=L, beat_hz=F0)
    assert a == pytest.approx(2 * b, rel=1e-12)
    assert g["g_iso"] < 0


def test_small_q_series_matches_closed_form_and_exact():
    from flagella.theory.corrected import _closed, _series

    for q in (0.6, 0.999, 1.001):
        np.testing.assert_allclose(_series(q), _closed(q), rtol=1e-8)
    ratios = [rft_small_curvature(**curv(e, lam=20 * L, phi=1.0)).torque_nN_um
              / cr.torque_small_curvature(**curv(e, lam=20 * L, phi=1.0)) for e in EPS]
    assert_converges(ratios)
