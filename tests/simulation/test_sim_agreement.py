"""The fast (overdamped BDF2) and reference (velocity-Verlet, 11 pg beads) integrators agree:
tip trajectory within 0.05 µm over two beats, rotation velocity and mean curvature within 1 %.
The remaining difference is the beads' inertia: it halves when the mass halves."""

from __future__ import annotations

from functools import cache

import numpy as np

from flagella.simulation.params import FilamentParams, SimOptions
from flagella.simulation.run import simulate

P = FilamentParams()  # Fig. 4a
DURATION = 0.4  # 12 beats: 3 transient + 9 averaged
TWO_BEATS = int(round(2 / P.beat_hz * 500)) + 1  # frames at 500 fps


@cache
def run(integrator: str, mass_pg: float = 11.0, steps_per_beat: int = 200):
    opts = SimOptions(discretisation="paper", integrator=integrator, steps_per_beat=steps_per_beat)
    if steps_per_beat > 200:
        opts = opts.replace(newton_tol_um=1e-8, newton_max=30)
    return simulate(P.replace(bead_mass_pg=mass_pg), duration_s=DURATION, options=opts)


def test_fast_and_reference_agree_as_required():
    fast, ref = run("fast"), run("reference")
    tip = np.abs(fast.beads_um[:TWO_BEATS, -1] - ref.beads_um[:TWO_BEATS, -1]).max()
    assert tip < 0.05  # µm (measured 0.006)
    of, orf = fast.observables, ref.observables
    assert abs(of.rotation_hz / orf.rotation_hz - 1) < 0.01  # measured 0.5 %
    assert abs(of.mean_curvature_per_um / orf.mean_curvature_per_um - 1) < 0.01  # 0.4 %
    # and they measured the same beat
    assert abs(of.beat_frequency_hz - P.beat_hz) < 1e-3 * P.beat_hz
    assert abs(orf.beat_frequency_hz - P.beat_hz) < 1e-3 * P.beat_hz


def test_the_remaining_difference_is_the_bead_inertia():
    """Reference minus the converged overdamped solution scales with the bead mass."""
    fine = run("fast", steps_per_beat=1600)
    c0 = fine.observables.mean_curvature_per_um
    dc, dtip = [], []
    for m in (11.0, 5.5):
        ref = run("reference", mass_pg=m)
        dc.append(ref.observables.mean_curvature_per_um / c0 - 1)
        dtip.append(np.abs(ref.beads_um[:TWO_BEATS, -1] - fine.beads_um[:TWO_BEATS, -1]).max())
    assert 1.7 < dc[0] / dc[1] < 2.3, dc  # measured −6.3e-3, −3.2e-3
    assert 1.7 < dtip[0] / dtip[1] < 2.3, dtip  # measured 6.9 nm, 3.4 nm
    ref = run("reference")
    assert abs(ref.observables.rotation_hz / fine.observables.rotation_hz - 1) < 1e-3
