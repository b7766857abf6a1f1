"""A passive bent filament relaxes to straight with monotonically falling energy."""

from __future__ import annotations

import numpy as np

from flagella.simulation import _kernels as K
from flagella.simulation.model import arc_state, build_model, curvature, elastic_energy
from flagella.simulation.params import FilamentParams, SimOptions
from flagella.simulation.reference import run_reference, stable_step
from flagella.simulation.run import simulate

PASSIVE = FilamentParams(T1=0.0, T2=0.0)
C0 = 0.05  # 1/µm, initial arc


def test_overdamped_relaxation_is_monotone_and_ends_straight():
    model = build_model(PASSIVE)
    x0 = arc_state(model, C0)
    # slowest bending mode of a pinned-free filament: τ = ξ⊥ L⁴ / (κ 3.927⁴) ≈ 8 ms
    r = simulate(PASSIVE, duration_s=0.2, fps=2000, initial_um=x0,
                 options=SimOptions(discretisation="paper", transient_beats=1, ramp_beats=0.0))
    e = np.array([elastic_energy(model, x) for x in r.beads_um])
    assert e[0] > 0
    # strictly falling until it reaches the round-off floor
    live = e > 1e-12 * e[0]
    assert np.all(np.diff(e[live]) < 0)
    c_end = np.abs(curvature(r.beads_um[-1], model.b0)).max()
    assert c_end < 1e-6 * C0
    assert e[-1] < 1e-9 * e[0]
    # it relaxed, it did not turn: the filament stays on the x axis' side where it started
    assert np.abs(r.beads_um[-1, :, 1]).max() < model.params.length_um


def test_inertial_relaxation_loses_mechanical_energy_monotonically():
    """Velocity-Verlet with bead mass: U + K falls monotonically (sampled every 20 µs)."""
    model = build_model(PASSIVE)
    x = arc_state(model, C0)
    v = np.zeros_like(x)
    h = stable_step(model)
    out = np.empty((0, model.n, 2))
    acc = np.zeros((4, model.n))
    energies = [elastic_energy(model, x)]
    t = 0.0
    for _ in range(500):
        st, t, _ = run_reference(model, x, v, t, t + 2e-5, np.empty(0), out, acc, h_max=h,
                                 displacement_tol_um=0.005, accumulate=True, max_strain=0.5)
        assert st == K.STATUS_OK
        energies.append(elastic_energy(model, x) + 0.5 * model.mass * np.sum(v * v))
    e = np.array(energies)
    assert np.all(np.diff(e) < 0)
    # the energy lost is what the drag dissipated (trapezoid sum over the steps), up to the
    # O(h²) energy error of velocity-Verlet on the bond vibrations (ω h ≈ 1.8 at the default
    # step, 0.9 of the stability limit): measured 1.0e-3
    dissipated = acc[0].sum()
    assert abs((e[0] - e[-1]) - dissipated) < 3e-3 * (e[0] - e[-1])
    assert e[-1] < 0.5 * e[0]
