"""The active-moment profile beyond eq. 5 (issue 14): static moment T0, junction angle,
amplitude ramps, against independent truths.

* T0 alone (no waves): at rest the filament takes the intrinsic curvature T0/κ on the
  active part and stays straight on the inactive one (statics: κθ' = m);
* a junction angle alone: a straight filament with one kink of that angle at the junction;
* the ramped joint averages equal a numerical quadrature of the ramped eq.-5 moment;
* with the four fields at 0 the model's arrays are exactly those of eq. 5 (bit for bit).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from flagella.errors import ParameterError
from flagella.simulation.converged import build_angle_model
from flagella.simulation.params import FilamentParams, SimOptions
from flagella.simulation.run import simulate

OPTS = SimOptions(n_segments=60, error_estimate=False)


def _rest_shape(p: FilamentParams) -> np.ndarray:
    """Node positions (N+1, 2) after 1.5 s (≫ the slowest relaxation time, ~0.2 s)."""
    return simulate(p, duration_s=1.5, fps=20, options=OPTS).beads_um[-1]


def _turning(x: np.ndarray) -> np.ndarray:
    r = np.diff(x, axis=0)
    return np.diff(np.unwrap(np.arctan2(r[:, 1], r[:, 0])))  # angle change per joint


def test_a_static_moment_alone_bends_the_active_part_to_T0_over_kappa():
    p = FilamentParams(T1=0.0, T2=0.0, T0=0.04, kappa=2.0, length_um=40.0, inactive_um=8.0)
    x = _rest_shape(p)
    d = p.length_um / 60
    curv = _turning(x) / d  # at joints 1..N-1, s = j d
    s = np.arange(1, 60) * d
    active = (s > p.inactive_um + d) & (s < p.length_um - d)
    passive = s < p.inactive_um - d
    assert np.median(curv[active]) == pytest.approx(p.T0 / p.kappa, rel=0.01)
    assert np.max(np.abs(curv[passive])) < 0.02 * p.T0 / p.kappa


def test_a_junction_angle_alone_is_one_kink_of_that_angle():
    p = FilamentParams(T1=0.0, T2=0.0, junction_angle_rad=0.3, length_um=40.0,
                       inactive_um=8.0)
    turn = _turning(_rest_shape(p))
    j = int(np.argmax(np.abs(turn)))
    assert (j + 1) * p.length_um / 60 == pytest.approx(p.inactive_um, abs=p.length_um / 60)
    assert turn[j] == pytest.approx(0.3, rel=0.01)
    assert np.sum(np.abs(np.delete(turn, j))) < 0.01


def test_a_static_curvature_profile_alone_is_the_rest_shape_on_the_active_part():
    # an S-bend c(s) = 0.03 sin(2π (s − 8)/20) 1/µm at scale 0.8: at rest κθ' = κ·0.8·c(s)
    # on the active part (statics), so the turning per joint is 0.8·c(s)·Δ there
    s_pts = np.linspace(0.0, 40.0, 81)
    c_pts = 0.03 * np.sin(2 * np.pi * (s_pts - 8.0) / 20.0)
    p = FilamentParams(T1=0.0, T2=0.0, length_um=40.0, inactive_um=8.0,
                       static_curvature_per_um=tuple(zip(s_pts, c_pts, strict=True)),
                       static_curvature_scale=0.8)
    assert p.has_profile_extensions
    assert not p.replace(static_curvature_scale=0.0).has_profile_extensions
    curv = _turning(_rest_shape(p)) / (p.length_um / 60)
    s = np.arange(1, 60) * p.length_um / 60
    active = (s > p.inactive_um + 1.0) & (s < p.length_um - 1.0)
    want = 0.8 * 0.03 * np.sin(2 * np.pi * (s - 8.0) / 20.0)
    assert np.max(np.abs(curv[active] - want[active])) < 0.02 * 0.8 * 0.03
    assert np.max(np.abs(curv[s < p.inactive_um - 1.0])) < 0.02 * 0.8 * 0.03
    with pytest.raises(ParameterError, match="s increasing"):
        FilamentParams(static_curvature_per_um=((2.0, 0.1), (1.0, 0.1)))


@pytest.mark.parametrize("ramp", [0.5, -0.8])
def test_ramped_joint_averages_equal_a_quadrature_of_the_ramped_moment(ramp):
    p = FilamentParams(T1_ramp=ramp, T2_ramp=-ramp / 2, second_harmonic_wavelength_um=17.0)
    model = build_angle_model(p, free=False, nseg=23)
    d, sa, L = model.delta, p.inactive_um, p.length_um
    k1, k2 = 2 * np.pi / p.wavelength_um, 2 * np.pi / 17.0

    def avg(fn, j, r):
        lo, hi = max(j * d - d / 2, sa), min(j * d + d / 2, L)
        if hi <= lo or j in (0, 23):
            return 0.0
        return quad(lambda s: (1 + r * (2 * (s - sa) / (L - sa) - 1)) * fn(s), lo, hi)[0] / d

    for arr, fn, r in ((model.s1, lambda s: np.sin(k1 * s), ramp),
                       (model.c1, lambda s: np.cos(k1 * s), ramp),
                       (model.s2, lambda s: np.sin(k2 * s), -ramp / 2),
                       (model.c2, lambda s: np.cos(k2 * s), -ramp / 2)):
        ref = np.array([avg(fn, j, r) for j in range(24)])
        np.testing.assert_allclose(arr, ref, atol=1e-12)


def test_unset_extensions_leave_the_model_bit_identical():
    from flagella.simulation import _angle_kernels as A

    p = FilamentParams()
    zero = p.replace(T0=0.0, junction_angle_rad=0.0, T1_ramp=0.0, T2_ramp=0.0)
    a, b = (build_angle_model(q, free=False, nseg=41) for q in (p, zero))
    assert len(a.a) == A.N_A
    for name in ("a", "s1", "c1", "s2", "c2"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert not p.has_profile_extensions and p.replace(T0=0.1).has_profile_extensions


def test_the_paper_chain_refuses_the_extensions_and_ramps_are_bounded():
    with pytest.raises(ParameterError, match="converged model only"):
        simulate(FilamentParams(T0=0.1), duration_s=0.1,
                 options=SimOptions(discretisation="paper"))
    with pytest.raises(ParameterError, match="T1_ramp"):
        FilamentParams(T1_ramp=1.5)
