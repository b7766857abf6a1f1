"""Generated and dissipated power balance: P_g = P_d + dE/dt, which averages to zero over a
steady state (eqs. S18, S19)."""

from __future__ import annotations

from functools import cache

import numpy as np

from flagella.simulation.params import FilamentParams, SimOptions
from flagella.simulation.run import simulate

P = FilamentParams(T2=0.3 * 0.65)  # Fig. 4b: a strong second harmonic


@cache
def run(integrator="fast", steps_per_beat=200, free=False):
    return simulate(P, duration_s=0.4, free=free,
                    options=SimOptions(discretisation="paper", integrator=integrator,
                                       steps_per_beat=steps_per_beat))


def test_fast_integrator_power_balance_within_two_percent_and_converging():
    bal = [abs(run(steps_per_beat=s).observables.energy_balance_rel) for s in (200, 400)]
    assert bal[0] < 0.02  # measured 0.3 %
    # the residual is the discretisation error: at least second order (measured ratio 6,
    # tending to 4 at finer steps)
    assert bal[0] / bal[1] > 3.5


def test_reference_integrator_power_balance():
    o = run("reference").observables
    assert abs(o.energy_balance_rel) < 1e-6


def test_free_swimmer_power_balance():
    assert abs(run(free=True).observables.energy_balance_rel) < 0.02


def test_power_profiles_are_consistent():
    r = run()
    o, b0 = r.observables, r.model.b0
    # profiles integrate to the totals
    np.testing.assert_allclose(o.p_generated.sum() * b0, o.power_generated_fw, rtol=1e-12)
    np.testing.assert_allclose(o.p_dissipated.sum() * b0, o.power_dissipated_fw, rtol=1e-12)
    # dissipation is positive and splits into normal + tangential parts
    assert np.all(o.p_dissipated >= 0)
    np.testing.assert_allclose(o.p_dissipated_normal + o.p_dissipated_tangential,
                               o.p_dissipated, rtol=1e-10, atol=1e-15)
    # no torque, no generated power, on joints whose whole interval [s − b/2, s + b/2] lies
    # in the inactive head/midpiece, and at the ends
    assert np.all(o.p_generated[o.s_bead_um + b0 / 2 <= P.inactive_um] == 0)
    assert o.p_generated[-1] == 0
    # the generated power is positive overall (the motors drive the beat)
    assert o.power_generated_fw > 0
