"""The recommended rotation prediction against the simulator's own rotation, over a grid
(issue 25): each run is written by ``Simulation.save`` (``flagella simulate``) and its
``midlines.csv`` analysed by ``flagella.analyze`` as a user would.

The truth is the filament's rotation, which the simulator computes from its full elastic
and viscous force balance (not from the analysis' torque balance on sampled shapes):

- frames from 0.2 s (after the start from a straight filament): within 10 % (or 0.005 Hz)
  of the simulator's Ω, with its sign;
- every frame (the start kept): within 10 % (or 0.005 Hz) of the rotation measured on the
  same frames, which the start-up moves by up to 20 % (``paper, 1 s``: 0.077 Hz against
  the steady 0.065 Hz).
"""

from __future__ import annotations

import pytest

import flagella

pytestmark = pytest.mark.slow

GRID = [
    ("paper", {}, 1.0), ("paper", {}, 2.0), ("paper", {}, 5.0),
    # ψ over a full turn, through both sign changes of Ω
    *[(f"psi={p}", {"psi": p}, 1.0) for p in (0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 5.4)],
    ("psi=5.4", {"psi": 5.4}, 2.0),
    ("T2=0", {"T2": 0.0}, 1.0),
    ("static moment", {"T0": 0.01}, 1.0),
    ("k2=2k", {"second_harmonic_wavelength_um": 0.5 * 0.65 * 41.0}, 1.0),
]


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= max(0.1 * abs(b), 0.005)


@pytest.mark.parametrize(("name", "sets", "duration_s"), GRID,
                         ids=[f"{g[0]}-{g[2]:g}s" for g in GRID])
def test_recommended_prediction_gives_the_simulators_rotation(name, sets, duration_s,
                                                              tmp_path):
    sim = flagella.simulate(duration_s=duration_s, **sets)
    sim.save(tmp_path, figures=False)
    path = tmp_path / "midlines.csv"
    n = int(round(duration_s * 500)) + 1
    steady_analysis = flagella.analyze(path, frames=(100, n))
    steady = steady_analysis.summary
    rec = steady["predicted_rotation_recommended"]
    assert rec["estimate"] == "balance_midlines"
    om = sim.rotation_hz
    assert _close(rec["rotation_hz"], om), (rec, om)
    if abs(om) > 0.005:
        assert rec["rotation_hz"] * om > 0  # its sign
    whole = flagella.analyze(path).summary
    measured = whole["rotation_hz"]["mean"]
    assert _close(whole["predicted_rotation_recommended"]["rotation_hz"], measured)
    # predict_rotation of the analysis is the analysis' own recommendation
    assert flagella.predict_rotation(steady_analysis).rotation_hz == rec["rotation_hz"]
