"""Resistive-force theory of a free swimmer against exact cases, the simulator's free
swimmer, and the paper's S16 tested on the simulator."""

from __future__ import annotations

import numpy as np
import pytest

from flagella.theory.drag import Drag
from flagella.theory.free_swimming import (
    body_kinematics,
    integrate_motion,
    rotation_matrix,
    swimming_velocity,
)
from flagella.theory.head import HeadParams


def _shape(dim: int, m: int = 60):
    s = np.linspace(0, 40, m)
    r = np.stack([s, 4 * np.sin(2 * np.pi * s / 30), 1.5 * np.cos(s / 7)], axis=-1)[None]
    tan = np.gradient(r, axis=1)
    tan /= np.linalg.norm(tan, axis=-1, keepdims=True)
    w = np.gradient(s)[None]
    return r[..., :dim], tan[..., :dim], w


@pytest.mark.parametrize("dim", [2, 3])
def test_a_rigid_motion_disguised_as_a_beat_is_undone_exactly(dim):
    """Body-frame velocities v = −(U0 + Ω0 × r) leave every element at rest in the fluid
    when the frame moves with (U0, Ω0): that must be the force- and torque-free answer."""
    r, tan, w = _shape(dim)
    u0 = np.array([3.0, -2.0, 0.5])
    om0 = np.array([0.2, -0.1, 0.7])
    if dim == 2:
        u0[2], om0[:2] = 0.0, 0.0
    r3 = np.concatenate([r, np.zeros(r.shape[:2] + (3 - dim,))], axis=-1)
    v = -(u0 + np.cross(om0, r3))[..., :dim]
    sv = swimming_velocity(r, v, tan, w)
    assert np.allclose(sv.velocity_um_per_s[0], u0, atol=1e-9)
    assert np.allclose(sv.angular_velocity_rad_per_s[0], om0, atol=1e-11)


@pytest.mark.parametrize("n_waves,tol", [(10, 0.008), (40, 5e-4)])
def test_long_sawtooth_swims_at_gray_and_hancock_speed(n_waves, tol):
    """A filament whose every element makes ±θ with the axis, its wave travelling at c: in
    RFT the swimming speed is c Δξ sin²θ / (ξ∥ cos²θ + ξ⊥ sin²θ), exactly for an infinite
    filament (the ends' share falls as 1/N²)."""
    d, th, c, lam = Drag(), np.radians(30), 100.0, 10.0
    length, m = n_waves * lam, n_waves * 200
    x = np.linspace(0, length, m + 1)
    xm = 0.5 * (x[1:] + x[:-1])
    slope = np.where((xm / lam) % 1.0 < 0.5, np.tan(th), -np.tan(th))
    y = np.concatenate([[0], np.cumsum(slope * np.diff(x))])
    r = np.stack([xm - length / 2, 0.5 * (y[1:] + y[:-1])], -1)[None]
    tan = np.stack([np.full(m, np.cos(th)), np.sign(slope) * np.sin(th)], -1)[None]
    v = np.stack([np.zeros(m), -c * slope], -1)[None]  # material moves across the axis only
    sv = swimming_velocity(r, v, tan, (np.diff(x) / np.cos(th))[None], drag=d)
    exact = -c * d.delta_xi * np.sin(th) ** 2 / (d.xi_par * np.cos(th) ** 2
                                                  + d.xi_perp * np.sin(th) ** 2)
    assert sv.velocity_um_per_s[0, 0] == pytest.approx(exact, rel=tol)


def test_a_head_adds_drag_but_no_thrust():
    """A beat that is a rigid rotation about the head centre: with the head there, the frame
    turns less (the head resists) but the answer for a still beat is still rest."""
    r, tan, w = _shape(3)
    head = HeadParams(offset_um=2.25)
    still = swimming_velocity(r, np.zeros_like(r), tan, w, head=head)
    assert np.allclose(still.velocity_um_per_s, 0) and np.allclose(
        still.angular_velocity_rad_per_s, 0)
    v = -np.cross([0, 0, 1.0], r)  # the flagellum turned clockwise in the body frame
    free = swimming_velocity(r, v, tan, w).angular_velocity_rad_per_s[0, 2]
    held = swimming_velocity(r, v, tan, w, head=head).angular_velocity_rad_per_s[0, 2]
    assert free == pytest.approx(1.0, abs=1e-9)  # no head: the frame turns it back exactly
    assert 0 < held < free


def test_integrated_motion_of_a_steady_turn_is_a_circle():
    """U along x and Ω about z constant: the frame runs on a circle of radius U/Ω."""
    from flagella.theory.free_swimming import SwimmingVelocity

    n, fps = 2001, 500.0
    sv = SwimmingVelocity(np.tile([50.0, 0, 0], (n, 1)), np.tile([0, 0, 0.5], (n, 1)))
    pos, rot = integrate_motion(sv, fps)
    assert np.allclose(np.linalg.norm(pos[:, :2] - [0, 100.0], axis=1), 100.0, atol=1e-6)
    assert np.allclose(rot[-1], rotation_matrix(np.array([0, 0, 0.5 * (n - 1) / fps])),
                       atol=1e-9)


@pytest.fixture(scope="module")
def simulated_free():
    from flagella.simulation import simulate
    from flagella.simulation.params import FilamentParams

    prm = FilamentParams()
    fps = 5000.0
    sim = simulate(prm, duration_s=0.45, fps=fps, free=True)
    return prm, fps, sim.beads_um[int(0.2 * fps):]


def test_rft_free_swimming_reproduces_the_simulators_free_swimmer(simulated_free):
    """The simulator solves the full force balance of a free filament with the same RFT drag
    and an isotropic point drag on its head: the free-swimming balance of its shapes must
    give its motion at every instant."""
    from flagella.simulation.converged import head_drag

    prm, fps, b = simulated_free
    d = b[:, 1] - b[:, 0]
    ang = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    c, s = np.cos(-ang)[:, None], np.sin(-ang)[:, None]
    rel = b - b[:, :1]
    rb = np.stack([c * rel[..., 0] - s * rel[..., 1], s * rel[..., 0] + c * rel[..., 1]], -1)
    v, tan, w = body_kinematics(rb, fps)
    drag = Drag(xi_par_nNs_per_um2=prm.xi_par * 1e-6, ratio=prm.drag_ratio)
    zh = head_drag(prm)
    sv = swimming_velocity(rb, v, tan, w, drag=drag,
                           head_matrices=(zh * np.eye(3), np.zeros((3, 3)), np.zeros(3)))
    sl = slice(5, -5)
    om_meas = np.gradient(ang) * fps
    om = sv.angular_velocity_rad_per_s[:, 2]
    assert np.std(om[sl] - om_meas[sl]) < 1e-3 * np.std(om_meas[sl])
    vh = np.gradient(b[:, 0], axis=0) * fps
    u = np.stack([c[:, 0] * vh[:, 0] - s[:, 0] * vh[:, 1],
                  s[:, 0] * vh[:, 0] + c[:, 0] * vh[:, 1]], -1)
    err = np.sqrt(np.mean((sv.velocity_um_per_s[sl, :2] - u[sl]) ** 2))
    assert err < 0.005 * np.sqrt(np.mean(u[sl] ** 2))


@pytest.mark.slow
def test_s16_against_the_simulator():
    """S16 says a free cell's path has curvature 2πΩ_t/v, Ω_t the rotation of the same cell
    tethered. On the simulator (Fig. 4a's cell at four ψ), the free path's curvature and
    the tethered rotation are both sinusoidal in ψ (the paper's steering by ψ), and the free
    cell's path curvature is exactly its own turning rate over its speed, but S16 misses its
    phase by ~0.8 rad and overestimates its amplitude ~1.4× (measured; docs/free_swimming.md):
    the free cell does not turn as it would tethered."""
    from flagella.simulation import simulate
    from flagella.simulation.params import FilamentParams

    psis = np.array([0.0, np.pi / 2, np.pi, 3 * np.pi / 2])
    c_path, c_s16 = [], []
    for psi in psis:
        p = FilamentParams(psi=float(psi))
        f = simulate(p, duration_s=1.5, fps=500, free=True).summary()
        t = simulate(p, duration_s=1.5, fps=500, free=False).summary()
        v = f["speed_um_per_s"]
        assert f["path_curvature_per_um"] == pytest.approx(
            2 * np.pi * f["rotation_hz"] / v, rel=0.02)  # a circle: C = Ω/v
        c_path.append(f["path_curvature_per_um"])
        c_s16.append(2 * np.pi * t["rotation_hz"] / v)
    basis = np.stack([np.sin(psis), np.cos(psis), np.ones_like(psis)], axis=1)
    (a1, b1, _), res1, *_ = np.linalg.lstsq(basis[:3], np.array(c_path)[:3], rcond=None)
    (a2, b2, _), *_ = np.linalg.lstsq(basis[:3], np.array(c_s16)[:3], rcond=None)
    # sinusoidal in ψ: the fourth ψ is predicted by the fit of the other three
    assert np.array(c_path)[3] == pytest.approx(basis[3] @ np.linalg.lstsq(
        basis[:3], np.array(c_path)[:3], rcond=None)[0], abs=0.1 * np.hypot(a1, b1))
    shift = np.angle(np.exp(1j * (np.arctan2(b1, a1) - np.arctan2(b2, a2))))
    ratio = np.hypot(a2, b2) / np.hypot(a1, b1)
    assert 0.5 < abs(shift) < 1.2
    assert 1.1 < ratio < 1.8
