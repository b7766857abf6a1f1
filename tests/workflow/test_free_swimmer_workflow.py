"""``flagella analyze`` on 3D and free-swimming recordings: the summary's blocks with the
key names scripts rely on, the CLI, and the two shared real cells."""

from __future__ import annotations

import json

import numpy as np
import pytest
from tests._data import data_dir

import flagella
from flagella.cli.main import main
from flagella.io.spermq import write_spermq_tables
from flagella.synthetic.free_swimming import FreeSwimmer, free_swimmer

REAL = data_dir() / "free_swimming_3d"
FREE_KEYS = ("vcl_um_per_s", "vap_um_per_s", "vsl_um_per_s", "lin", "str", "wob", "alh_um",
             "bcf_hz", "path_curvature_per_um", "path_curvature_ci95_per_um")
THREE_D_KEYS = ("rolling_hz", "rolling_note", "beat_plane_tilt_deg", "out_of_plane_rms_um",
                "torsion_median_per_um")


def test_cli_on_spermq_tables_writes_both_blocks(tmp_path, capsys):
    cell = FreeSwimmer(rolling_hz=6.0, tilt_deg=25.0, path_radius_um=100.0, wobble_um=1.0)
    syn = free_swimmer(cell, duration_s=1.2, noise_um=0.01, noise_z_um=0.03,
                       point_spacing_um=0.55, tip_missing_max_points=3, seed=31)
    xyz = syn.recording.positions_3d_um + [40.0, 60.0, 20.0]
    write_spermq_tables(tmp_path / "cell", "rec", xyz, syn.s_um, decimal_comma=True)
    assert main(["analyze", str(tmp_path / "cell"), "--fps", "500", "--out",
                 str(tmp_path / "o"), "--quiet", "--no-report"]) == 0
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert all(k in s["free_swimming"] for k in FREE_KEYS)
    assert all(k in s["three_d"] for k in THREE_D_KEYS)
    assert s["beat_frequency_hz"] == pytest.approx(cell.beat.beat_hz, rel=0.005)
    assert s["three_d"]["rolling_hz"] == pytest.approx(6.0, abs=0.05)
    assert s["free_swimming"]["path_curvature_per_um"] == pytest.approx(0.01, rel=0.1)
    assert not any(w.startswith("the tether point cannot") for w in s["warnings"])


def test_report_of_a_3d_free_swimmer_has_its_section(tmp_path):
    syn = free_swimmer(FreeSwimmer(rolling_hz=4.0, tilt_deg=30.0, path_radius_um=-150.0),
                       duration_s=1.0, seed=32)
    a = flagella.analyze(syn.recording)
    a.save(tmp_path / "o")
    page = (tmp_path / "o" / "report.html").read_text()
    assert "Free swimming" in page and "VCL" in page and "rolling" in page.lower()
    for stem in ("free_path", "free_flagellum_3d", "free_beat_plane", "free_kymographs"):
        assert (tmp_path / "o" / "figures" / f"{stem}.png").exists()


@pytest.mark.skipif(not REAL.exists(), reason="shared data (../shared/data) not present")
@pytest.mark.parametrize("name,beat_hz,rolls", [("human_SpermQ-MF_0.5s", 19.2, True),
                                                ("sea_urchin_SpermQ-MF_first_second", 55.7,
                                                 False)])
def test_the_shared_3d_cells(name, beat_hz, rolls):
    """Against the separate numpy-only estimates of scripts/independent_free_swimming_checks
    (its spectral lines, moving-average path, circle fit): the beat in the rolling frame,
    the rolling rate and the CASA velocities."""
    import importlib.util

    from tests._data import REPO

    spec = importlib.util.spec_from_file_location(
        "indep", REPO / "scripts" / "independent_free_swimming_checks.py")
    indep = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(indep)
    a = flagella.analyze(REAL / name, fps=500, window_frames=100, hop_frames=20)
    e = indep.estimates("human" if rolls else "sea urchin", a.result.reference_s0_um)
    s, fs, td = a.summary, a.free_swimming, a.three_d
    assert s["beat_frequency_hz"] == pytest.approx(beat_hz, abs=0.5)
    assert s["beat_frequency_hz"] == pytest.approx(e["beat_hz"], rel=0.01)
    for k, ke in (("vcl_um_per_s", "vcl"), ("vap_um_per_s", "vap"), ("vsl_um_per_s", "vsl")):
        assert fs[k] == pytest.approx(e[ke], rel=0.05)
    if rolls:  # x-y lines at f ± f_roll: 28.9 and 9.5 Hz for a 19.2-Hz beat
        assert td["rolling_hz"] == pytest.approx(e["rolling_hz"], abs=0.5)
        assert td["rolling_hz"] < -8.5
    else:
        assert abs(td["rolling_hz"]) < 0.5 and td["beat_plane_tilt_deg"] < 20
        assert fs["path_curvature_per_um"] == pytest.approx(e["path_curvature"], rel=0.05)
        assert np.sign(fs["body_turning_rate_hz"]) == np.sign(fs["path_curvature_per_um"])
