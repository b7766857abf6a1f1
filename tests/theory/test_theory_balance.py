"""The instantaneous torque balance against the active-filament simulation (which solves
the full elastic + viscous force balance) and against symmetry."""

import numpy as np
import pytest

from flagella.simulation import FilamentParams, simulate
from flagella.theory import torque_balance_midlines, torque_balance_small_curvature

WAVE = dict(c1_per_um=0.1, c2_per_um=0.03, wavelength_um=45.0, length_um=40.0, beat_hz=20.0)


@pytest.mark.parametrize(("T2", "psi"), [(0.1, 0.0), (0.1, 2.26), (0.1, 4.0), (0.2, 1.57)])
def test_balance_on_simulated_shapes_predicts_the_simulated_rotation(T2, psi):
    fps = 3000
    sim = simulate(FilamentParams(T2=T2, psi=psi), duration_s=1.2, fps=fps)
    beads = sim.beads_um[int(0.2 * fps):]  # whole beats after the start-up
    # averaged over whole beats: Ω(t) wobbles by ~12 Hz about a mean of ~0.1–0.3 Hz
    bal = torque_balance_midlines(beads, fps=fps, quadrature="lumped",
                                  beat_hz=sim.params.beat_hz)
    om = sim.observables.rotation_hz
    assert np.sign(bal.rotation_hz) == np.sign(om)
    assert bal.rotation_hz == pytest.approx(om, rel=0.05)
    # eq. S7's straight-rod balance of the mean torque, on the very same kinematics, is
    # not a usable estimate here (it is off by more than 50 %, often in sign)
    assert abs(bal.rotation_rod_hz - om) > 0.5 * abs(om)


@pytest.mark.parametrize("psi", [2.26, 5.4])
def test_balance_at_the_users_frame_rate_predicts_the_simulated_rotation(psi, tmp_path):
    """``flagella simulate`` writes midlines at 500 frames/s: a 30-Hz beat has 16.7 frames
    per beat. On them, after the start from a straight filament, the balance averaged with
    the weights of the measured rotation over the same whole beats is the filament's own
    rotation within 2 %: the 4th-order centred velocity left +8.5 % (measured), the
    12th-order one (EDGE_FRAMES = 6) −1 %."""
    from flagella.analysis.beat_windows import (
        linear_phase,
        whole_recording,
        window_means,
        window_rates_hz,
    )
    from flagella.io.midlines import read_midline_csv
    from flagella.workflow.simulation import Simulation

    fps = 500
    Simulation(simulate(FilamentParams(psi=psi), duration_s=1.0, fps=fps)).save(
        tmp_path, figures=False)
    mids = read_midline_csv(tmp_path / "midlines.csv").midlines_um[int(0.2 * fps):]
    win = whole_recording(linear_phase(len(mids), fps=fps, beat_hz=30.0), fps=fps,
                          first_frame=1, last_frame=len(mids) - 2)
    bal = torque_balance_midlines(mids, fps=fps, all_frames=True)
    om = np.full(len(mids), np.nan)
    om[bal.frames] = bal.omega_t_hz
    first = mids[:, 1] - mids[:, 0]  # the body axis of a filament that starts at its pivot
    measured = window_rates_hz(win, np.unwrap(np.arctan2(first[:, 1], first[:, 0])))[0]
    assert window_means(win, om)[0] == pytest.approx(measured, rel=0.02)


def test_single_harmonic_does_not_turn_and_mirror_flips_the_sign():
    zero = torque_balance_small_curvature(phi_rad=1.0, **{**WAVE, "c2_per_um": 0.0})
    assert abs(zero.rotation_hz) < 1e-12
    a = torque_balance_small_curvature(phi_rad=1.0, c0_per_um=0.002, **WAVE)
    # y → −y: every curvature changes sign, i.e. C1 → −C1 (a half-period shift), C2 → −C2
    b = torque_balance_small_curvature(phi_rad=1.0, c0_per_um=-0.002,
                                       **{**WAVE, "c2_per_um": -0.03, "c1_per_um": -0.1})
    assert b.rotation_hz == pytest.approx(-a.rotation_hz, rel=1e-9)


def test_spectral_convergence_in_arclength_and_time():
    fine = torque_balance_small_curvature(phi_rad=1.0, n_space=96, n_time=256, **WAVE)
    for ns, nt in ((32, 64), (48, 96)):
        r = torque_balance_small_curvature(phi_rad=1.0, n_space=ns, n_time=nt, **WAVE)
        assert r.rotation_hz == pytest.approx(fine.rotation_hz, rel=1e-8)


def test_small_amplitude_limit_differs_from_the_rod_balance_at_the_same_order():
    # both scale as ε³, but their ratio tends to a constant that is not 1: the O(ε) wobble
    # of the torque correlates with the O(ε²) wobble of the rotational drag
    ratios = []
    for eps in (0.005, 0.0025, 0.00125):
        w = {**WAVE, "c1_per_um": 0.1 * eps / 0.02, "c2_per_um": 0.03 * eps / 0.02}
        r = torque_balance_small_curvature(phi_rad=1.0, **w)
        ratios.append(r.rotation_hz / r.rotation_rod_hz)
    d1, d2 = ratios[0] - ratios[1], ratios[1] - ratios[2]
    assert d1 / d2 == pytest.approx(4.0, rel=0.05)  # converges at second order ...
    limit = ratios[2] - d2 / 3  # Richardson
    assert abs(limit - 1) > 0.5  # ... to a ratio far from 1 (≈ 0.28 here)


# --- a cell whose rotation is, by construction, the torque balance of its own shape -----


def _drifting_beat(**kw):
    from flagella.synthetic.balanced import BalancedBeat

    return BalancedBeat(c2_per_um=lambda t: 0.03 * (1 + 0.5 * np.sin(2 * np.pi * t / 9.0)),
                        phi_rad=lambda t: 0.3 + 0.8 * np.sin(2 * np.pi * t / 13.0),
                        c0_per_um=lambda t: 0.0015 * np.cos(2 * np.pi * t / 17.0), **kw)


def test_small_curvature_balance_with_a_head_matches_a_torque_free_rendered_cell():
    # two independent computations of the same physics: spectral quadrature over one period
    # (theory) and a fine trapezoid rule frame by frame on the rendered cell (synthetic)
    from flagella.synthetic.balanced import BalancedBeat, balanced_recording

    for head in (0.0, 5.0):
        beat = BalancedBeat(beat_hz=20.0, c2_per_um=0.03, phi_rad=0.3, head_offset_um=head)
        syn = balanced_recording(beat, duration_s=1.0, fps=500.0)  # 20 whole beats
        bal = torque_balance_small_curvature(c1_per_um=0.1, c2_per_um=0.03, phi_rad=0.3,
                                             wavelength_um=45.0, length_um=40.0,
                                             beat_hz=20.0, head_offset_um=head)
        assert bal.rotation_hz == pytest.approx(syn.mean_rotation_hz, rel=1e-4)


def test_predicted_rotation_of_a_torque_free_cell_is_unbiased():
    # issue 10's balance bias: the harmonics of the median C2 at the mean φ over-predicted
    # the demo cell's rotation by 30 % (⟨C2 sin φ⟩ ≠ C2 sin⟨φ⟩ when φ wanders), and the
    # second-order time derivative of the midlines by 17 %
    from flagella.analysis.pipeline import analyze
    from flagella.synthetic.balanced import balanced_recording

    syn = balanced_recording(_drifting_beat(), duration_s=12.0, noise_um=0.02,
                             tip_missing_max_points=3, seed=1)
    pred = analyze(syn.recording).summary["predicted_rotation_hz"]
    truth = syn.mean_rotation_hz
    assert pred["balance"] == pytest.approx(truth, rel=0.04)
    assert pred["balance_midlines"] == pytest.approx(truth, rel=0.08)
    assert abs(pred["balance_median"] / truth - 1) > 0.2  # the former estimate


def test_harmonic_series_equals_the_balance_of_each_window():
    """The windows balanced together equal the mean of each window's own balance."""
    from flagella.theory.balance import (
        torque_balance_harmonic_series,
        torque_balance_small_curvature,
    )

    rng = np.random.default_rng(1)
    k = 5
    c1, c2 = 0.1 + 0.01 * rng.random(k), 0.03 * rng.random(k)
    phi, c0, f = rng.uniform(-3, 3, k), 0.003 * rng.normal(size=k), 18 + 2 * rng.random(k)
    for kw in ({}, {"wavelength2_um": 22.0, "head_offset_um": 5.0,
                    "head_rot_drag_nN_um_s": 1e-4}):
        got = torque_balance_harmonic_series(c1_per_um=c1, c2_per_um=c2, phi_rad=phi,
                                             c0_per_um=c0, beat_hz=f, wavelength_um=44.0,
                                             length_um=38.0, **kw)
        ref = np.mean([torque_balance_small_curvature(
            c1_per_um=a, c2_per_um=b, phi_rad=p, c0_per_um=z, beat_hz=ff, wavelength_um=44.0,
            length_um=38.0, n_space=32, n_time=64, **kw).rotation_hz
            for a, b, p, z, ff in zip(c1, c2, phi, c0, f, strict=True)])
        assert got == pytest.approx(ref, rel=1e-10, abs=1e-14)


def test_predict_rotation_with_its_own_k2_is_the_balance_of_that_beat():
    """With k2 given, predict_rotation is the balance of C2 cos(k2 s − 2ω0 t + φ) and no
    longer reports eq. S9's k2 = k forms; with k2 = k it equals the default."""
    from flagella.theory import predict_rotation

    kw = dict(c1_per_um=0.1, c2_per_um=0.03, phi_rad=1.0, wavelength_um=44.0, length_um=38.0,
              beat_hz=18.0)
    same = predict_rotation(**kw, wavelength2_um=44.0)
    assert same["balance"] == pytest.approx(predict_rotation(**kw)["balance"], rel=1e-9)
    own = predict_rotation(**kw, wavelength2_um=22.0)
    ref = torque_balance_small_curvature(**kw, wavelength2_um=22.0).rotation_hz
    assert own["balance"] == pytest.approx(ref, rel=1e-12)
    assert np.isnan(own["eq4"]) and np.isnan(own["exact"])
