"""Nonlocal hydrodynamics against exact results (issue 15).

Truths that do not come from the code under test: Stokes' drag and torque of a sphere,
Faxén's and Brenner's wall corrections, Blake's singular image system (written in his own
compact form) and its no-slip condition, the closed-form line integral of the regularised
Stokeslet, the exact drag of a prolate spheroid, slender-body asymptotics of a rod.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flagella.theory.head import (
    HeadParams,
    brenner_perpendicular,
    ellipsoid_resistance,
    faxen_parallel,
    head_rotational_drag,
    sphere_resistance_stokeslets,
)
from flagella.theory.slender_body import (
    cylinder_drag,
    gray_hancock,
    prolate_spheroid_drag,
    viscosity_from_xi_par,
)
from flagella.theory.stokeslets import (
    DEFAULT_HYDRO,
    HydroParams,
    filament_dissipation,
    hat_mass_matrix,
    line_mobility_matrix,
    regularized_stokeslet,
)
from flagella.theory.wall import blake_tensor, regularized_blakelet

MU = 1.0


def _order(errs, hs):
    return np.diff(np.log(np.abs(errs))) / np.diff(np.log(hs))


@pytest.fixture(scope="module")
def sphere_free():
    return {e: sphere_resistance_stokeslets(radius_um=1.0, mu=MU, epsilon_um=e, n_force=300,
                                            n_quad=8000) for e in (0.02, 0.01)}


def test_sphere_free_space_translation_rotation(sphere_free):
    """6πμaU and 8πμa³Ω: error O(ε) (measured order ~1), within 1 % after ε → 0 (Richardson)."""
    r1, r2 = sphere_free[0.02], sphere_free[0.01]
    for k, exact in ((0, 6 * math.pi), (2, 6 * math.pi), (3, 8 * math.pi), (5, 8 * math.pi)):
        e1, e2 = r1[k, k] / exact - 1, r2[k, k] / exact - 1
        assert 0.7 < math.log(e1 / e2, 2) < 1.3  # first order in ε
        assert abs(2 * r2[k, k] - r1[k, k]) / exact - 1 < 0.01
        assert abs(2 * r2[k, k] - r1[k, k] - exact) / exact < 0.01
    assert abs(r2[0, 0] / (6 * math.pi) - 1) < 0.01  # translation within 1 % already
    off = r2 - np.diag(np.diag(r2))
    assert np.abs(off).max() < 0.02 * r2[0, 0]  # no spurious coupling (isotropy)


@pytest.mark.parametrize("h", [2.0, 3.0])
def test_sphere_near_wall_faxen_brenner(h):
    """Wall corrections at h = 2, 3 radii: parallel (Faxén), perpendicular (Brenner), 2 %."""
    rs = [sphere_resistance_stokeslets(radius_um=1.0, mu=MU, epsilon_um=e, n_force=300,
                                       n_quad=8000, centre_um=(0, 0, h), wall=True)
          for e in (0.02, 0.01)]
    ext = 2 * rs[1] - rs[0]
    assert abs(ext[0, 0] / (6 * math.pi) / faxen_parallel(1.0, h) - 1) < 0.02
    assert abs(ext[1, 1] / (6 * math.pi) / faxen_parallel(1.0, h) - 1) < 0.02
    assert abs(ext[2, 2] / (6 * math.pi) / brenner_perpendicular(1.0, h) - 1) < 0.02


def test_brenner_and_faxen_far_field():
    """Brenner's exact series tends to the method of reflections 1/(1 − 9x/8 + x³/2),
    x = a/h (Lorentz), and both factors to 1 + (9/8, 9/16) x."""
    for h in (20.0, 50.0):
        x = 1 / h
        assert brenner_perpendicular(1.0, h) == pytest.approx(1 / (1 - 9 * x / 8 + x**3 / 2),
                                                              rel=x**4)
        assert faxen_parallel(1.0, h) == pytest.approx(1 + 9 / 16 * x, rel=x**2)


def test_regularized_blakelet_tends_to_blake_at_second_order():
    y = np.array([0.3, -0.2, 1.5])
    pts = [np.array([2.0, 1.0, 1.5]), np.array([-1.0, 0.5, 0.7]), np.array([0.5, 3.0, 4.0])]
    for x in pts:
        exact = blake_tensor(x, y, mu=MU)
        eps = np.array([0.2, 0.1, 0.05])
        errs = [np.abs(regularized_blakelet(x, y, epsilon_um=e, mu=MU) - exact).max()
                for e in eps]
        assert np.all(np.abs(_order(errs, eps) - 2) < 0.15)
        assert errs[-1] < 5e-3 * np.abs(exact).max()


def test_blake_no_slip_and_free_space_limit():
    """Blake's tensor vanishes on the wall; the regularised one too (any ε); far above the
    wall both are the free-space Stokeslet."""
    y = np.array([0.0, 0.0, 1.2])
    for x in (np.array([1.0, 0.3, 0.0]), np.array([-2.0, 4.0, 0.0])):
        assert np.abs(blake_tensor(x, y, mu=MU)).max() < 1e-14
        assert np.abs(regularized_blakelet(x, y, epsilon_um=0.3, mu=MU)).max() < 1e-14
    y = np.array([0.0, 0.0, 1e4])
    x = y + np.array([1.0, 0.5, -0.2])
    s = regularized_stokeslet(x, y, epsilon_um=0.1, mu=MU)
    assert np.allclose(regularized_blakelet(x, y, epsilon_um=0.1, mu=MU), s, rtol=1e-3,
                       atol=1e-3 * np.abs(s).max())


def test_line_quadrature_against_closed_form():
    """Constant density on a straight line: the velocity at its midpoint is
    f[(2 asinh(ℓ/ε) + 2ℓ/√(ℓ²+ε²)) I + (2 asinh(ℓ/ε) − 2ℓ/√(ℓ²+ε²)) t̂t̂]/(8πμ)."""
    ell, eps = 5.0, 0.33
    P = 25  # node spacing 0.42 µm > ε: the quadrature resolves ε, not the nodes
    x = np.zeros((P, 3))
    x[:, 0] = np.linspace(-ell, ell, P)
    a, b = 2 * math.asinh(ell / eps), 2 * ell / math.hypot(ell, eps)
    for c_res, tol in ((4.0, 1e-3), (16.0, 2e-7), (32.0, 1e-10)):  # default, finer
        A = line_mobility_matrix(x, epsilon_um=eps, mu=MU, wall=False, c_res=c_res)
        f = np.tile([1.0, 1.0, 0.0], P)
        u = (A @ f).reshape(P, 3)[P // 2]
        assert u[0] == pytest.approx((2 * a) / (8 * math.pi), rel=tol)
        assert u[1] == pytest.approx((a + b) / (8 * math.pi), rel=tol)


def test_epsilon_matches_slender_body_theory():
    """ε = a√e: at the midpoint of a long line the regularised and the Keller–Rubinow
    local velocities agree in both directions (to O(ε²/ℓ²))."""
    a = 0.2
    ell = 20.0
    eps = DEFAULT_HYDRO.replace(radius_um=a).epsilon
    A = 2 * math.asinh(ell / eps)
    B = 2 * ell / math.hypot(ell, eps)
    L = 2 * math.log(2 * ell / a)
    assert (A + B) == pytest.approx(L + 1, abs=(eps / ell) ** 2)  # normal
    assert 2 * A == pytest.approx(2 * L - 2, abs=(eps / ell) ** 2)  # tangential


def test_rod_drag_anisotropy_tends_to_two_logarithmically():
    """F⊥/F∥ of a straight regularised rod → 2 as 2 − 2/(ln(L/a) + ln 2 − 1/2): the
    slender-body drag of a cylinder within 1.2 % at L/a ≥ 1000 (measured 1.1 %; the
    leading-order slender-body formula itself errs by O(1/ln²(L/a)) ≈ 2 % there), and the
    scaled gap → 1."""
    gaps = []
    for la in (100.0, 1000.0, 10000.0):
        a = 1.0 / la
        P = 401
        x = np.zeros((P, 3))
        x[:, 0] = np.linspace(0.0, 1.0, P)
        A = line_mobility_matrix(x, epsilon_um=a * math.exp(0.5), mu=MU, wall=False)
        W = hat_mass_matrix(x)
        F = []
        for comp in (0, 1):
            U = np.zeros((P, 3))
            U[:, comp] = 1.0
            F.append((W @ np.linalg.solve(A, U.ravel()).reshape(P, 3)[:, comp]).sum())
        sbt = cylinder_drag(radius_um=a, length_um=1.0, mu=MU)
        if la >= 1000:
            assert F[0] / sbt[0] == pytest.approx(1, abs=0.012)
            assert F[1] / sbt[1] == pytest.approx(1, abs=0.012)
        ratio = F[1] / F[0]
        assert 1.5 < ratio < 2
        gaps.append((2 - ratio) * (math.log(la) + math.log(2) - 0.5) / 2)
    d = np.abs(np.array(gaps) - 1)
    assert d[-1] < 0.01 and d[0] > d[1] > d[2]


def test_filament_rotational_drag_converges_in_n():
    """A straight filament (L = 20 µm, ε = 0.33 µm) turning about its end: while the node
    spacing Δ ≥ ε the drag converges at order > 2 in 1/N; below (Δ = 0.125 µm = 0.4 ε)
    collocation of a first-kind equation with a smooth kernel stops converging, and the
    drag drifts by < 1 % (measured +0.33 %): a floor, documented in docs/hydrodynamics.md."""
    hyd = HydroParams(radius_um=0.2)
    L = 20.0
    vals = []
    for P in (21, 41, 81, 161):
        r = np.column_stack([np.linspace(0, L, P), np.zeros(P)])
        Z = filament_dissipation(r, mode="stokeslet", hydro=hyd)
        u = np.column_stack([-r[:, 1], r[:, 0]]).ravel()
        vals.append(u @ Z @ u)
    d = np.abs(np.diff(vals[:3]))
    assert math.log(d[0] / d[1], 2) > 2
    assert abs(vals[3] / vals[2] - 1) < 0.01
    # RFT-like size: between ξ⊥ L³/3 of Gray–Hancock at λ = L and of λ = 10 L
    lo = gray_hancock(radius_um=0.2, wavelength_um=10 * L, mu=hyd.mu)[1] * L**3 / 3
    hi = gray_hancock(radius_um=0.2, wavelength_um=L / 10, mu=hyd.mu)[1] * L**3 / 3
    assert lo < vals[2] < hi


def test_filament_quadrature_converges():
    """The adaptive quadrature (points per √(d² + ε²)) is converged at the default: the
    drag of a curved filament moves by < 1e-3 from c_res = 4 to 16 (ε < node spacing)."""
    s = np.linspace(0, 30.0, 71)
    r = np.column_stack([s, 3 * np.sin(2 * np.pi * s / 25)])
    u = np.column_stack([-r[:, 1], r[:, 0]]).ravel()
    d = [u @ filament_dissipation(r, mode=m, hydro=HydroParams(c_res=c)) @ u
         for m in ("stokeslet", "wall") for c in (4.0, 16.0)]
    assert d[1] == pytest.approx(d[0], rel=1e-3)
    assert d[3] == pytest.approx(d[2], rel=1e-3)
    assert d[2] > d[0]  # the wall adds drag


def test_ellipsoid_resistance_exact_limits():
    """Sphere: 6πμa, 8πμa³; prolate spheroid: Chwang & Wu's closed form (independent)."""
    tr, rot = ellipsoid_resistance((1.3, 1.3, 1.3), mu=MU)
    assert np.allclose(tr, 6 * math.pi * 1.3, rtol=1e-12)
    assert np.allclose(rot, 8 * math.pi * 1.3**3, rtol=1e-12)
    tr, _ = ellipsoid_resistance((5.0, 1.0, 1.0), mu=MU)
    par, perp = prolate_spheroid_drag(semi_major_um=5.0, semi_minor_um=1.0, mu=MU)
    assert tr[0] == pytest.approx(par, rel=1e-10)
    assert tr[1] == pytest.approx(perp, rel=1e-10)
    hd = head_rotational_drag(HeadParams(semi_axes_um=(1.0, 1.0, 1.0), offset_um=2.0), mu=MU)
    assert hd == pytest.approx(8 * math.pi + 4 * 6 * math.pi, rel=1e-12)


def test_default_viscosity_is_the_gray_hancock_one():
    """The default μ makes Gray–Hancock's ξ∥ the project's 0.69 fN·s/µm² (a = 0.2 µm,
    λ = 26.65 µm), and SBT's ratio for a real flagellum is below the bull-sperm 1.81."""
    mu = viscosity_from_xi_par(xi_par_nNs_per_um2=6.9e-7, radius_um=0.2, wavelength_um=26.65)
    assert DEFAULT_HYDRO.mu == pytest.approx(mu, rel=1e-3)
    xp, xn = gray_hancock(radius_um=0.2, wavelength_um=26.65, mu=DEFAULT_HYDRO.mu)
    assert xp == pytest.approx(6.9e-7, rel=1e-3)
    assert 1.5 < xn / xp < 1.81
