"""predict_rotation and the ``flagella theory`` command."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from flagella.cli.main import main
from flagella.errors import ParameterError
from flagella.theory import Drag, predict_rotation, rft_small_curvature
from flagella.theory import closed_forms as cf

PAR = dict(c1_per_um=0.1, c2_per_um=0.03, phi_rad=1.0, wavelength_um=45.0, length_um=40.0,
           beat_hz=20.0)


def test_predict_rotation_values():
    out = predict_rotation(**PAR, c0_per_um=0.002)
    assert set(out) == {"eq4", "corrected", "exact", "balance"}
    assert out["exact"] == pytest.approx(
        rft_small_curvature(**PAR, c0_per_um=0.002).rotation_hz, rel=1e-12)
    kw = {k: v for k, v in PAR.items() if k != "wavelength_um"}
    assert out["eq4"] == pytest.approx(cf.eq4_rotation_hz(**kw), rel=1e-12)
    # Ω = 3T/(ξ⊥L³): doubling ξ∥ at fixed ratio leaves Ω unchanged (drag cancels)
    d2 = predict_rotation(**PAR, c0_per_um=0.002, drag=Drag(xi_par_nNs_per_um2=1.38e-6))
    for key in out:
        assert d2[key] == pytest.approx(out[key], rel=1e-10)


def test_predict_rotation_corrected_tends_to_exact():
    errs = []
    for e in (0.04, 0.02):
        small = {**PAR, "c1_per_um": 0.1 * e, "c2_per_um": 0.03 * e}
        out = predict_rotation(**small, c0_per_um=0.004 * e)
        errs.append(out["corrected"] / out["exact"] - 1)
    assert abs(errs[1]) < 1e-3
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.05)


def test_predict_rotation_linear_in_the_beat_frequency():
    a = predict_rotation(**PAR)
    b = predict_rotation(**{**PAR, "beat_hz": 30.0})
    for key in a:
        assert b[key] == pytest.approx(1.5 * a[key], rel=1e-10)


@pytest.mark.parametrize("bad", [dict(length_um=0.0), dict(wavelength_um=-1.0),
                                 dict(beat_hz=float("nan")), dict(c2_per_um=float("nan"))])
def test_predict_rotation_bad_values(bad):
    with pytest.raises(ParameterError):
        predict_rotation(**{**PAR, **bad})


ARGS = ["theory", "--c1", "0.1", "--c2", "0.03", "--phi", "1.0", "--wavelength-um", "45",
        "--length-um", "40", "--beat-hz", "20"]


def test_cli_json(capsys):
    assert main([*ARGS, "--c0", "0.002", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("torque_exact_nN_um", "torque_closed_form_nN_um", "rotation_hz_exact",
                "rotation_hz_closed_form", "torque_corrected_nN_um", "rotation_hz_corrected",
                "rotation_hz_eq4"):
        assert math.isfinite(out[key])
    ref = predict_rotation(**PAR, c0_per_um=0.002)
    assert out["rotation_hz_exact"] == pytest.approx(ref["exact"], rel=1e-12)
    assert out["rotation_hz_corrected"] == pytest.approx(ref["corrected"], rel=1e-12)
    assert out["rotation_hz_eq4"] == pytest.approx(ref["eq4"], rel=1e-12)
    # torques and rotation velocities are tied by Ω = 3T/(ξ⊥L³)
    to_hz = 3 / (Drag().xi_perp * 40.0**3) / (2 * np.pi)
    assert out["rotation_hz_exact"] == pytest.approx(out["torque_exact_nN_um"] * to_hz, rel=1e-12)


def test_cli_drag_flags_convert_fN(capsys):
    assert main([*ARGS, "--xi-par", "1.38", "--drag-ratio", "2.0", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["xi_par_nNs_per_um2"] == pytest.approx(1.38e-6, rel=1e-12)
    ref = rft_small_curvature(**PAR, drag=Drag(1.38e-6, 2.0))
    assert out["torque_exact_nN_um"] == pytest.approx(ref.torque_nN_um, rel=1e-12)


def test_cli_table_and_output_file(capsys, tmp_path):
    path = tmp_path / "theory.json"
    assert main([*ARGS, "--output", str(path)]) == 0
    text = capsys.readouterr().out
    assert "rotation_hz_exact" in text and "Hz" in text and "nN·µm" in text
    saved = json.loads(path.read_text())
    assert saved["length_um"] == 40.0
    assert saved["recommended"] == {"rotation": "rotation_hz_balance",
                                    "torque": "torque_exact_nN_um"}


def test_cli_table_says_which_estimate_to_trust(capsys):
    assert main(ARGS) == 0
    lines = capsys.readouterr().out.splitlines()
    marked = [ln for ln in lines if "<- recommended" in ln]
    assert len(marked) == 2
    omega_line = next(ln for ln in marked if "recommended Ω" in ln)
    torque_line = next(ln for ln in marked if "recommended torque" in ln)
    # the instantaneous torque balance (confirmed by the filament simulation,
    # test_theory_balance.py) and the exact RFT torque
    assert omega_line.split()[0] == "rotation_hz_balance"
    assert float(omega_line.split()[1]) == pytest.approx(predict_rotation(**PAR)["balance"],
                                                         rel=1e-5)
    assert torque_line.split()[0] == "torque_exact_nN_um"
    assert float(torque_line.split()[1]) == pytest.approx(
        rft_small_curvature(**PAR).torque_nN_um, rel=1e-5)
    why = " ".join(lines[lines.index(next(ln for ln in lines
                                          if ln.startswith("Recommended:"))):])
    assert "straight rod" in why and "simulation" in why


def test_cli_echoes_the_drag_in_the_unit_it_takes(capsys):
    assert main([*ARGS, "--xi-par", "1.38"]) == 0
    text = capsys.readouterr().out
    row = next(ln for ln in text.splitlines() if ln.strip().startswith("xi_par"))
    assert row.split()[:3] == ["xi_par_fNs_per_um2", "1.38", "fN·s/µm²"]
    assert "nN·s/µm²" not in text
    assert main([*ARGS, "--xi-par", "1.38", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["xi_par_fNs_per_um2"] == pytest.approx(1.38, rel=1e-12)
    assert out["xi_par_nNs_per_um2"] == pytest.approx(1.38e-6, rel=1e-12)


def test_cli_help_is_plain_text_and_names_the_recommended_estimate(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["theory", "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert "``" not in text and ":func:" not in text and ":mod:" not in text
    assert "Recommended" in text and "rotation_hz_balance" in text
    assert "fN·s/µm²" in text


@pytest.mark.parametrize("flag,value", [("--length-um", "0"), ("--wavelength-um", "-3"),
                                        ("--beat-hz", "nan"), ("--c1", "nan"),
                                        ("--drag-ratio", "0"), ("--xi-par", "-1")])
def test_cli_bad_values_exit_2_naming_the_flag(capsys, flag, value):
    args = list(ARGS)
    if flag in args:
        args[args.index(flag) + 1] = value
    else:
        args += [flag, value]
    assert main(args) == 2
    assert flag in capsys.readouterr().err


def test_cli_missing_flag_exits_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(ARGS[:-2])
    assert exc.value.code == 2
