"""Dissipated power against a rigid rotating rod; stimulus comparison against a step."""

import numpy as np
import pytest

from flagella.analysis.pipeline import analyze
from flagella.analysis.power import dissipated_power
from flagella.synthetic import SyntheticBeat, synthetic_recording


def test_rigid_rod_rotating_about_its_end_dissipates_xi_perp_omega2_s2():
    fps, omega, n = 500.0, 2 * np.pi * 0.5, 1000
    s = np.arange(0, 40.01, 0.9)
    ang = omega * np.arange(n) / fps
    pts = s[None, :, None] * np.stack([np.cos(ang), np.sin(ang)], axis=1)[:, None, :]
    xi_par, xi_perp = 6.9e-7, 6.9e-7 * 1.81
    p = dissipated_power(pts, s, fps=fps, xi_par=xi_par, xi_perp=xi_perp)
    np.testing.assert_allclose(p.total_fw_per_um, xi_perp * (omega * s) ** 2, rtol=1e-4)
    # one-sided time differences at the two end frames leave a tiny radial velocity
    np.testing.assert_allclose(p.tangential_fw_per_um, 0.0, atol=1e-6 * p.total_fw_per_um.max())
    assert p.total_fw == pytest.approx(xi_perp * omega**2 * s[-1] ** 3 / 3, rel=1e-3)


def test_stimulus_comparison_sees_a_step_in_the_second_harmonic():
    beat = SyntheticBeat(c2_per_um=lambda t: np.where(t < 5, 0.02, 0.04), rotation_hz=0.1)
    syn = synthetic_recording(beat, duration_s=10, seed=0)
    res = analyze(syn.recording, stimulus_time_s=5.0)
    st = res.stimulus
    # windows are 0.5 s long; those centred 0.25–0.5 s from the step see only one side
    assert st.after["second_harmonic_intensity_per_um"]["mean"] != pytest.approx(
        st.before["second_harmonic_intensity_per_um"]["mean"], rel=0.3)
    assert res.summary["stimulus"]["before"]["beat_frequency_hz"]["mean"] == pytest.approx(
        19.7, rel=0.01)


def test_stimulus_figure_is_drawn_only_with_a_stimulus():
    from flagella.report.figures import fig_stimulus

    beat = SyntheticBeat(c2_per_um=lambda t: np.where(t < 1.5, 0.02, 0.04), rotation_hz=0.1)
    syn = synthetic_recording(beat, duration_s=3, seed=0)
    assert fig_stimulus(analyze(syn.recording)) is None
    res = analyze(syn.recording, stimulus_time_s=1.5)
    fig = fig_stimulus(res)
    before, after, means = fig.axes
    # one beat of midlines before and one after t = 1.5 s, in µm
    pts = res.kymograph.points_um
    n_beat = int(round(500 / res.fundamental_hz)) + 1
    for ax, first in ((before, 750 - n_beat), (after, 750)):
        lines = ax.get_lines()
        assert len(lines) == len(range(0, n_beat, 2))  # every 0.004 s = 2 frames
        np.testing.assert_array_equal(lines[0].get_xdata(), pts[first, :, 0])
        assert ax.get_xlabel() == "x (µm)"
    # the bars are the before/after means, each pair scaled by its larger value
    st = res.stimulus
    qs = [t.get_text() for t in means.get_yticklabels()]  # horizontal bars
    assert qs[:2] == ["beat rate", "rotation Ω"]
    b = np.array([p.get_width() for p in means.containers[0]])
    a = np.array([p.get_width() for p in means.containers[1]])
    c2b = st.before["second_harmonic_intensity_per_um"]["mean"]
    c2a = st.after["second_harmonic_intensity_per_um"]["mean"]
    assert b[2] == pytest.approx(c2b / max(abs(c2b), abs(c2a)))
    assert a[2] == pytest.approx(c2a / max(abs(c2b), abs(c2a)))
    assert abs(a[2]) == pytest.approx(1.0) and abs(b[2]) < 0.7  # C2 doubled at 1.5 s
    assert [t.get_text() for t in means.get_legend().get_texts()] == ["before", "after"]
