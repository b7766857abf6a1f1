"""The junction angle as a target of the fit (issue 14).

Before it was a target, the fit's ``junction_angle_rad`` was constrained only through Ω (the
kymograph does not see the head axis): on the shared real cell the fitted Ω moved from −0.25
to −0.14 Hz when the rotation target moved by 2 % (junction 0.54 rad), and with a looser Ω
tolerance the junction went to its bound of 1.2 rad and Ω to −0.29 Hz.
"""

import numpy as np
import pytest

from _data import data_dir
from flagella.analysis.attribution import junction_series_rad

REAL_CELL = data_dir() / "human_tethered/Skeletonexpnt002Cell1_first_half/trajectory.xyz"


def _bent_midlines(junction_rad: float, arm_um: float, n_frames: int = 5) -> np.ndarray:
    """Straight flagella whose first segment makes ``junction_rad`` with the head axis
    (tether → first point), the head axis turned by a different angle in every frame."""
    out = []
    for t in range(n_frames):
        axis = 0.4 * t - 0.7
        p0 = arm_um * np.array([np.cos(axis), np.sin(axis)])
        d = np.array([np.cos(axis + junction_rad), np.sin(axis + junction_rad)])
        out.append(p0 + np.arange(30)[:, None] * 0.9 * d)
    return np.array(out)


@pytest.mark.parametrize("junction_rad", [-0.5, 0.0, 0.15, 1.0])
def test_junction_series_is_the_angle_of_the_first_segment_to_the_head_axis(junction_rad):
    mid = _bent_midlines(junction_rad, arm_um=8.0) + np.array([3.0, -2.0])
    j = junction_series_rad(mid, np.array([3.0, -2.0]))
    assert j is not None and j.shape == (5,)
    np.testing.assert_allclose(j, junction_rad, atol=1e-12)


def test_no_junction_without_positions_or_a_head_axis():
    assert junction_series_rad(None, np.zeros(2)) is None
    assert junction_series_rad(_bent_midlines(0.3, 8.0), None) is None
    # the first point at the tether (a simulated filament from s = 0): no head axis
    assert junction_series_rad(_bent_midlines(0.3, 0.5), np.zeros(2)) is None


@pytest.mark.slow
@pytest.mark.data
def test_real_cell_fit_meets_its_rotation_and_modes_with_the_junction_in_range():
    # the must-show of issue 14 on the shared real cell: the fitted Ω within 25 % of the
    # measured one and within 15 % of the torque balance on the measured shapes, mode
    # distance <= 0.12, and no shape parameter at a bound. Measured on 2026-12-17 with the
    # "mean shape" extension (chosen by AIC): Ω −0.230 Hz against −0.2456 measured and
    # −0.2034 on the shapes, mode distance 0.087; without that extension the model cannot
    # make the cell's static S-bend (C0 +0.018 /µm at 13.5 µm, −0.037 at 20.7 µm), missed
    # C0(s) by 10.9 s.d. and turned at −0.241 Hz, 19 % above the balance on the shapes.
    if not REAL_CELL.is_file():
        pytest.skip(f"the shared real cell is not at {REAL_CELL}")
    import flagella

    fit = flagella.fit(flagella.read(REAL_CELL, fps=500.0), time_resolved=False)
    meas = fit.analysis.summary["rotation_hz"]["mean"]
    r = fit.result
    assert r.achieved["rotation_hz"] == pytest.approx(meas, rel=0.25)
    shapes = fit.analysis.summary["predicted_rotation_hz"]["balance_midlines"]
    assert r.achieved["rotation_hz"] == pytest.approx(shapes, rel=0.15)
    assert r.achieved["mode_distance"] <= 0.12
    assert r.targets["junction_rad"] is not None
    assert "junction_angle_rad" not in r.intervals["at_bound"]
    assert r.achieved["junction_rad"] == pytest.approx(r.targets["junction_rad"], abs=0.15)
