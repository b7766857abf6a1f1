"""The fit against truths it did not generate (issue 10, "Must show"), its intervals over
several seeds, and the command's options (batch and resume: test_fit_batch.py)."""

import json
import re

import numpy as np
import pytest

from flagella.analysis.pipeline import analyze
from flagella.fitting import crop_from_arclength, fit_model
from flagella.io.recording import Recording
from flagella.simulation.params import FilamentParams
from flagella.simulation.run import simulate
from flagella.synthetic.balanced import balanced_recording, own_k2_beat


@pytest.fixture(scope="module")
def torque_free_cell():
    """A prescribed two-harmonic beat, not the filament model: its second harmonic has a
    wavelength of its own (30 vs 45 µm), its φ wanders, and the cell turns exactly as the
    instantaneous torque balance of its shape says (synthetic/balanced.py); and its analysis."""
    syn = balanced_recording(own_k2_beat(), duration_s=4.0, noise_um=0.02, tip_missing_max_points=2,
                             seed=3)
    return syn, analyze(syn.recording)


@pytest.fixture(scope="module")
def torque_free_fit(torque_free_cell):
    """The default fit of the torque-free cell (k2 is fitted by default since issue 14)."""
    return fit_model(torque_free_cell[1], max_evaluations=60, time_resolved=False)


@pytest.mark.slow
def test_fit_reproduces_the_rotation_of_a_torque_free_cell_with_its_own_k2(torque_free_cell,
                                                                          torque_free_fit):
    syn, exp = torque_free_cell
    fit = torque_free_fit
    a = fit.achieved
    assert a["rotation_hz"] == pytest.approx(syn.mean_rotation_hz, rel=0.15)
    assert a["mode_distance"] < 0.1
    d = fit.to_dict()
    assert {"intervals", "conflicts", "rotation_budget"} <= set(d)
    for k in ("kappa", "T1", "T2_over_T1", "psi", "wavelength_over_length", "tip_um"):
        iv = d["intervals"][k]
        assert iv["low"] <= iv["value"] <= iv["high"]
    assert d["rotation_budget"]["statement"]
    json.dumps(d, allow_nan=True)  # serialisable


@pytest.mark.slow
def test_fitting_k2_recovers_the_second_harmonic_wavelength_and_the_rotation(
        torque_free_cell, torque_free_fit):
    # the same torque-free cell (λ2 = 30 µm, λ = 45 µm): the model's second-harmonic
    # wavelength is fitted by default, the truth's λ2 must lie in its 95 % interval and the
    # rotation must come back closer than with k2 = k (measured before: 1.3 % vs 9.5 %)
    syn, _ = torque_free_cell
    fit = torque_free_fit
    assert "second_harmonic_wavelength_um" in fit.stage2["parameters"]
    iv = fit.intervals["second_harmonic_wavelength_um"]
    assert iv["low"] <= 30.0 <= iv["high"]
    assert iv["high"] - iv["low"] < 6.0  # determined, not a flat direction
    assert fit.achieved["rotation_hz"] == pytest.approx(syn.mean_rotation_hz, rel=0.05)
    assert fit.achieved["mode_distance"] < 0.1


TRUTH = FilamentParams(kappa=2.4, T1=0.8, T2=0.16, psi=1.2, beat_hz=24.0, length_um=44.3,
                       wavelength_over_length=0.7)


@pytest.fixture(scope="module")
def truth_run():
    return simulate(TRUTH, duration_s=2.1, fps=500)


@pytest.mark.slow
def test_identifiable_combination_lies_within_its_interval_over_seeds(truth_run):
    # stage 1 on recordings of the model with known parameters: independent tracking noise
    # per seed, started 25 % off in κ and T1; what the waveform determines is a combination
    # of κ and T1, which must come back inside its 95 % interval for every seed
    inside = []
    for seed in (1, 2, 3):
        mid = crop_from_arclength(truth_run.beads_um[50:], 6.0, ds_um=0.9)
        mid = mid + np.random.default_rng(seed).normal(0, 0.03, mid.shape)
        exp = analyze(Recording(fps=500, midlines_um=mid, tether_um=np.zeros(2)))
        base = TRUTH.replace(kappa=1.25 * TRUTH.kappa, T1=0.8 * TRUTH.T1)
        fit = fit_model(exp, base=base, start_um=6.0, fit_rotation=False, max_evaluations=45,
                        n_boot=100, extensions=(), time_resolved=False)
        pair = [p for p in fit.identifiability if set(p["pair"]) == {"kappa", "T1"}]
        if pair:
            p = pair[0]
            ea, eb = (float(x.split("^")[1]) for x in
                      p["determined_combination"].split(" · "))
            truth = TRUTH.kappa**ea * TRUTH.T1**eb
            inside.append(p["low"] <= truth <= p["high"])
        else:
            iv = fit.intervals
            inside.append(iv["kappa"]["low"] <= TRUTH.kappa <= iv["kappa"]["high"]
                          and iv["T1"]["low"] <= TRUTH.T1 <= iv["T1"]["high"])
        assert fit.params.T1 / fit.params.kappa == pytest.approx(TRUTH.T1 / TRUTH.kappa,
                                                                  rel=0.15)
    assert all(inside), inside


def _main(argv):
    from flagella.cli.main import main

    return main(argv)


@pytest.mark.parametrize(("flag", "value"), [("--max-evaluations", "0"),
                                             ("--start-um", "-10"),
                                             ("--duration-s", "0"),
                                             ("--max-tip-um", "nan"),
                                             ("--workers", "0")])
def test_fit_refuses_bad_options_naming_them(tmp_path, capsys, flag, value):
    code = _main(["fit", str(tmp_path / "none.csv"), "--out", str(tmp_path / "o"), flag,
                  value])
    assert code == 2
    assert flag in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_every_fit_option_is_documented_with_its_default():
    from flagella.cli.main import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    fit = sub.choices["fit"]
    text = fit.format_help()
    for act in fit._actions:
        if act.option_strings and act.dest != "help":
            assert act.help, act.option_strings
    for opt, default in (("--max-evaluations", "150"), ("--duration-s", "1.0"),
                         ("--max-tip-um", "3.0"), ("--kymograph-ds-um", "0.9"),
                         ("--modes", "2")):
        entry = re.search(rf"\n\s+{opt}\b(.*?)(?=\n\s+-|\Z)", text, re.S).group(1)
        assert f"(default: {default})" in " ".join(entry.split())


def test_a_rotation_the_waveform_cannot_give_is_reported_as_a_conflict():
    # a prescribed beat turned six times faster than its torque balance allows: no
    # parameter set reproduces both, and fit.json must say so, with what Ω would need
    from flagella.synthetic import SyntheticBeat, synthetic_recording

    beat = SyntheticBeat(beat_hz=20.0, c1_per_um=0.15, c2_per_um=0.03, phi_rad=1.0,
                         c0_per_um=0.0, wavelength_um=45.0, length_um=40.0, rotation_hz=-1.2)
    exp = analyze(synthetic_recording(beat, duration_s=2.0, noise_um=0.01, seed=2).recording)
    fit = fit_model(exp, max_evaluations=25, n_boot=50, extensions=(), time_resolved=False)
    assert abs(fit.achieved["rotation_hz"] - (-1.2)) > 0.1
    c = [c for c in fit.conflicts if c["kind"] == "rotation vs waveform"]
    assert c and "needs C2/C1" in c[0]["message"]
    assert c[0]["rotation_measured_hz"] == pytest.approx(-1.2, abs=0.05)
    assert any("is not reached" in w for w in fit.warnings)
