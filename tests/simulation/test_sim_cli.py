"""``flagella simulate``: outputs, the midline file ``flagella analyze`` reads, bad input."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from flagella.cli.main import main
from flagella.io.midlines import read_recording
from flagella.simulation.params import FilamentParams, load_config

SUMMARY_KEYS = {"rotation_hz", "mean_curvature_per_um", "beat_frequency_hz",
                "power_generated_fw", "power_dissipated_fw", "integrator", "wall_time_s",
                "simulated_beats", "complete"}


def _summary(out):
    return json.loads((out / "summary.json").read_text(encoding="utf-8"))


def test_simulate_writes_every_output(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["simulate", "--out", str(out), "--duration-s", "0.2", "--no-progress",
               "--set", "T2=0.13"])
    assert rc == 0
    assert "Ω =" in capsys.readouterr().out
    for name in ("summary.json", "midlines.csv", "power.csv", "beads.npz", "params.toml",
                 "beat.png", "power.png", "kymograph.png"):
        assert (out / name).stat().st_size > 0, name
    s = _summary(out)
    assert SUMMARY_KEYS <= set(s) and s["complete"] is True
    assert s["integrator"] == "fast" and s["simulated_beats"] == pytest.approx(6.0)
    assert s["params"]["T2"] == 0.13
    # the midline file is a recording: 500 fps, head = tether, points 0.9 µm apart
    rec = read_recording(out / "midlines.csv")
    # 0.9 µm apart from 0.9 µm, and the tip of the 41-µm filament (issue 25)
    assert rec.fps == 500.0 and rec.midlines_um.shape == (101, 46, 2)
    np.testing.assert_allclose(rec.head_um, 0.0, atol=1e-12)
    steps = np.linalg.norm(np.diff(rec.midlines_um[0], axis=0), axis=1)
    np.testing.assert_allclose(steps[:-1], 0.9, rtol=1e-6)
    assert 0.045 < steps[-1] < 0.9  # the last, shorter segment ends at the tip
    np.testing.assert_allclose(rec.midlines_um[0, 0], [0.9, 0.0], atol=1e-12)
    # params.toml reproduces the run's parameters
    p, o = load_config(out / "params.toml")
    assert p == FilamentParams(T2=0.13)
    power = pd.read_csv(out / "power.csv", comment="#")
    assert power["P_g_fW_per_um"].sum() * s["bond_rest_um"] == pytest.approx(
        s["power_generated_fw"], rel=1e-6)


def test_free_swimming_and_reference_outputs(tmp_path):
    out = tmp_path / "free"
    assert main(["simulate", "--out", str(out), "--duration-s", "0.3", "--free",
                 "--no-progress", "--fps", "250"]) == 0
    s = _summary(out)
    assert s["free"] and s["speed_um_per_s"] > 20 and s["fps"] == 250
    assert (out / "trajectory.png").exists() and (out / "path.csv").exists()
    out2 = tmp_path / "ref"
    assert main(["simulate", "--out", str(out2), "--duration-s", "0.14", "--no-figures",
                 "--no-progress", "--discretisation", "paper", "--integrator",
                 "reference"]) == 0
    assert _summary(out2)["integrator"] == "reference"


@pytest.mark.parametrize(
    "argv, text",
    [
        (["--set", "kappa=-1"], "kappa"),
        (["--set", "T3=1"], "T3"),
        (["--set", "inactive_um=50"], "inactive_um"),
        (["--set", "wavelength_over_length=0"], "wavelength_over_length"),
        (["--preset", "fig9"], "fig9"),
        (["--duration-s", "0.05"], "duration_s"),
        (["--integrator", "reference"], "discretisation"),
        (["--set", "discretisation=beads"], "discretisation"),
        (["--discretisation", "paper", "--integrator", "reference", "--set",
          "max_step_s=1e-5"], "unstable"),
    ],
)
def test_bad_parameters_exit_2_with_a_message(tmp_path, capsys, argv, text):
    rc = main(["simulate", "--out", str(tmp_path / "x"), "--no-progress", *argv])
    assert rc == 2
    assert text in capsys.readouterr().err


def test_unknown_config_key_exits_2(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text("kappa = 2.0\nbeat = 20\n", encoding="utf-8")
    assert main(["simulate", "--config", str(cfg), "--out", str(tmp_path / "x")]) == 2
    assert "beat" in capsys.readouterr().err


def test_blow_up_is_reported_and_partial_output_kept(tmp_path, capsys):
    out = tmp_path / "boom"
    rc = main(["simulate", "--out", str(out), "--duration-s", "0.5", "--no-progress",
               "--no-figures", "--discretisation", "paper", "--set", "bond_stiffness=0.02",
               "--set", "T1=3"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "blew up at t =" in err and "complete: false" in err
    s = _summary(out)
    assert s["complete"] is False and "blew up" in s["error"]
    rec = read_recording(out / "midlines.csv")
    assert 1 <= rec.n_frames < 251  # the frames before the failure
    assert np.isfinite(rec.midlines_um).all()


def test_analyze_reads_a_simulation_like_a_recording(tmp_path):
    pipeline = pytest.importorskip("flagella.analysis.pipeline")
    rotation = pytest.importorskip("flagella.analysis.rotation")
    out = tmp_path / "sim"
    assert main(["simulate", "--out", str(out), "--duration-s", "2", "--no-figures",
                 "--no-progress"]) == 0
    rec = read_recording(out / "midlines.csv")
    res = pipeline.analyze(rec, tether_um=(0.0, 0.0))
    assert res.summary["fundamental_hz"] == pytest.approx(30.0, rel=1e-3)
    # the analysis' rotation angle (tether -> first point), over the simulation's averaging
    # window (beats 3..60 = frames 50..1000), turns at the simulated Ω
    alpha = rotation.rotation_angle(rec.midlines_um, np.zeros(2))
    omega = (alpha[1000] - alpha[50]) / (2 * np.pi * (1000 - 50) / 500.0)
    assert omega == pytest.approx(_summary(out)["rotation_hz"], rel=1e-3)
