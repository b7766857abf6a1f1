"""The fast path of the nonlocal filament (issue 15) against slow, readable references.

Truths: the general 3-D line quadrature (``_hydro_kernels.line_mobility``, 3 × 3 point
kernels) for the in-plane kernel ``line_mobility_plane``; the dense transcription
M = sym(Jᵀ (W ⊗ I₂) A⁻¹ J) with an explicit Jacobian, a Kronecker mass matrix and a dense
solve (``nonlocal_run._dissipation_reference``), and the public
``filament_dissipation`` (an inverse of the mobility), for the structured products and
the in-place LAPACK factorisation of ``nonlocal_run._Drag``; a whole run with the drag
replaced by that dense reference for the integrator's Ω and ⟨C⟩.
"""

from __future__ import annotations

import numpy as np
import pytest

from flagella.simulation import FilamentParams, SimOptions, simulate
from flagella.simulation import nonlocal_run as NL
from flagella.simulation.converged import build_angle_model
from flagella.theory import _hydro_kernels as K
from flagella.theory.stokeslets import _GW, _GX, filament_dissipation, line_mobility_matrix

P = FilamentParams()
MODES = ("stokeslet", "wall")


def _polygon(n=40, seed=3):
    rng = np.random.default_rng(seed)
    th = np.cumsum(rng.normal(scale=0.5, size=n))
    seg = 0.45 * np.column_stack([np.cos(th), np.sin(th)])
    return np.vstack([[0.0, 0.0], np.cumsum(seg, axis=0)])


@pytest.mark.parametrize("wall", [False, True])
def test_plane_kernel_is_the_general_quadrature(wall):
    x2 = _polygon()
    h, eps = 1.3, 0.33
    x3 = np.column_stack([x2, np.full(len(x2), h)])
    ref = np.empty((2 * len(x2), 2 * len(x2)))
    K.line_mobility(x3, eps, wall, _GX, _GW, 1, K.N_GAUSS_MAX, 4.0, 2, ref)
    fast = np.empty_like(ref)
    K.line_mobility_plane(x2, h, eps, wall, _GX, _GW, 1, K.N_GAUSS_MAX, 4.0, fast)
    assert np.abs(fast - ref).max() <= 1e-14 * np.abs(ref).max()
    assert np.allclose(line_mobility_matrix(x3, epsilon_um=eps, mu=2.0, wall=wall,
                                            in_plane=True),
                       ref / (8 * np.pi * 2.0), rtol=0, atol=1e-14 * np.abs(ref).max())


def test_point_kernels_are_the_3x3_block():
    g = np.zeros((3, 3))
    for dx, dy in [(0.0, 0.0), (0.3, -1.2), (-4.0, 2.5)]:
        K.blakelet_3x3(dx, dy, 1.7, 0.0, 0.0, 1.7, 0.4, g)
        b = K.blakelet_plane_2x2(dx, dy, 1.7, 0.4)
        assert np.allclose(b, (g[0, 0], g[0, 1], g[1, 1]), rtol=1e-14, atol=0)
        K.stokeslet_3x3(dx, dy, 0.0, 0.4, g)
        assert np.allclose(K.stokeslet_plane_2x2(dx, dy, 0.4), (g[0, 0], g[0, 1], g[1, 1]),
                           rtol=1e-14, atol=0)


def test_non_planar_nodes_keep_the_general_quadrature():
    x2 = _polygon(12)
    x3 = np.column_stack([x2, 1.0 + 0.1 * np.arange(len(x2))])
    ref = np.empty((2 * len(x2), 2 * len(x2)))
    K.line_mobility(x3, 0.33, True, _GX, _GW, 1, K.N_GAUSS_MAX, 4.0, 2, ref)
    got = line_mobility_matrix(x3, epsilon_um=0.33, mu=1.0, wall=True, in_plane=True)
    assert np.array_equal(got, ref / (8 * np.pi))


def _state(free, nseg=24):
    model = build_angle_model(P, free=free, nseg=nseg)
    q = 0.6 * np.sin(np.linspace(0.0, 5.0, model.nq)) + 0.2
    if free:
        q[:2] = (1.5, -0.7)
    return model, q


@pytest.mark.parametrize("free", [False, True])
@pytest.mark.parametrize("mode", MODES)
def test_drag_matches_the_dense_reference(free, mode):
    model, q = _state(free)
    hydro = NL.hydro_for(P, SimOptions(hydrodynamics=mode, height_um=1.5))
    drag = NL._Drag(model, q, mode=mode, hydro=hydro)
    ref = NL._dissipation_reference(model, q, mode=mode, hydro=hydro)
    scale = np.abs(ref).max()
    assert np.abs(drag.M - ref).max() <= 1e-12 * scale
    assert np.array_equal(drag.M, drag.M.T)
    # the public Galerkin dissipation Z (2P, 2P), another code path: M = JᵀZJ, forces Z V
    J = NL._jacobian(model, q)
    Z = filament_dissipation(drag.x, mode=mode, hydro=hydro)
    M2 = J.T @ Z @ J
    if free:
        M2[0, 0] += model.a[NL.A.A_HEAD]
        M2[1, 1] += model.a[NL.A.A_HEAD]
    assert np.abs(drag.M - M2).max() <= 1e-10 * scale
    qd = np.cos(np.arange(model.nq))
    assert np.allclose(drag.velocities(qd), J @ qd, rtol=0, atol=1e-13)
    f_ref = (Z @ (J @ qd)).reshape(-1, 2)
    assert np.abs(drag.nodal_forces(qd) - f_ref).max() <= 1e-10 * np.abs(f_ref).max()


class _DenseDrag:
    """The drag of the code before issue 15's speed-up, written densely (the reference)."""

    def __init__(self, model, q, *, mode, hydro):
        self.x = NL._nodes(model, q)
        self.J = NL._jacobian(model, q)
        self.M = NL._dissipation_reference(model, q, mode=mode, hydro=hydro)
        self.Z = filament_dissipation(self.x, mode=mode, hydro=hydro)

    def velocities(self, qd):
        return self.J @ qd

    def nodal_forces(self, qd, V=None):
        return (self.Z @ (self.J @ qd)).reshape(-1, 2)


@pytest.mark.parametrize("mode", MODES)
def test_run_matches_a_run_on_the_dense_reference(mode, monkeypatch):
    opt = SimOptions(n_segments=16, error_estimate=False, hydrodynamics=mode)
    fast = simulate(P, duration_s=4 / P.beat_hz, options=opt).observables
    monkeypatch.setattr(NL, "_Drag", _DenseDrag)
    slow = simulate(P, duration_s=4 / P.beat_hz, options=opt).observables
    assert fast.rotation_hz == pytest.approx(slow.rotation_hz, rel=1e-9)
    assert fast.mean_curvature_per_um == pytest.approx(slow.mean_curvature_per_um, rel=1e-9)
    assert fast.energy_balance_rel == pytest.approx(slow.energy_balance_rel, abs=1e-9)
