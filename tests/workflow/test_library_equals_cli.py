"""The public API's results, saved, are the files the command line writes for the same input.

Each test runs the command (``flagella.cli.main.main``) and the library (``import
flagella``) on the same input and compares the two folders: the same files, JSON and CSV
byte for byte, ``results.nc`` by ``xarray.testing.assert_identical``.
"""

import json
from pathlib import Path

import numpy as np
import pytest

import flagella
from flagella.cli.main import main
from flagella.io.midlines import write_midline_csv
from flagella.synthetic import SyntheticBeat, synthetic_recording

REAL = "human_tethered/Skeletonexpnt002Cell1_first_half/trajectory.xyz"



def files_of(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()}


def assert_same_outputs(a: Path, b: Path, *, json_ignore: dict | None = None) -> set[str]:
    """Every file of ``a`` is in ``b`` and vice versa, byte-identical except ``.nc`` files
    (``xarray.testing.assert_identical``) and the keys ``json_ignore[name]`` of JSON files
    (dotted paths of quantities that differ between two runs, such as a wall time).
    Returns the names."""
    import xarray as xr

    fa, fb = files_of(a), files_of(b)
    assert fa == fb, (sorted(fa - fb), sorted(fb - fa))
    for name in sorted(fa):
        pa, pb = a / name, b / name
        if name.endswith(".nc"):
            with xr.open_dataset(pa) as da, xr.open_dataset(pb) as db:
                xr.testing.assert_identical(da.load(), db.load())
        elif json_ignore and name in json_ignore:
            ja, jb = json.loads(pa.read_text()), json.loads(pb.read_text())
            for dotted in json_ignore[name]:  # "stage1.wall_time_s": a nested key
                *parents, k = dotted.split(".")
                da, db = ja, jb
                for p in parents:
                    da, db = da[p], db[p]
                assert k in da and k in db, dotted
                da.pop(k), db.pop(k)
            assert ja == jb, name
        else:
            assert pa.read_bytes() == pb.read_bytes(), name
    return fa


@pytest.fixture(scope="module")
def cell_csv(tmp_path_factory):
    beat = SyntheticBeat(rotation_hz=-0.21, c2_per_um=0.025)
    syn = synthetic_recording(beat, duration_s=3, noise_um=0.01, tip_missing_max_points=2)
    d = tmp_path_factory.mktemp("in")
    return write_midline_csv(d / "cell.csv", syn.recording.midlines_um, fps=500,
                             head_um=syn.head_um)


def test_analyze_library_saves_what_the_cli_writes(cell_csv, tmp_path):
    cli, lib = tmp_path / "cli", tmp_path / "lib"
    assert main(["analyze", str(cell_csv), "--out", str(cli), "--tether", "0,0",
                 "--s0-um", "15", "25", "--quiet"]) == 0
    a = flagella.analyze(flagella.read(cell_csv), tether_um=(0, 0), s0_um=(15, 25))
    a.save(lib)
    names = assert_same_outputs(cli, lib)
    assert {"summary.json", "timeseries.csv", "results.nc", "report.html"} <= names
    # the summary the CLI adds (checks, theory) is the library's too
    s = json.loads((cli / "summary.json").read_text())
    assert "checks" in s and "predicted_rotation_hz" in s
    assert a.summary["checks"] == s["checks"]
    # typed headline numbers are the summary's, against the synthetic truth
    assert a.fundamental_hz == s["fundamental_hz"] == pytest.approx(19.7, rel=5e-3)
    assert a.rotation_hz == pytest.approx(-0.21, abs=5e-3)
    assert a.second_harmonic_amplitude_per_um == pytest.approx(0.025, rel=0.05)
    # conversions: labelled dims with units, and the per-window table
    ds = a.to_dataset()
    assert ds["curvature"].dims == ("frame", "s")
    assert ds["curvature"].attrs["units"] in ("1/um", "1/µm")
    df = a.to_dataframe()
    assert list(df.columns[:2]) == ["time_s", "fundamental_hz"] and len(df) > 3
    # predict_rotation(a) is the analysis' own recommendation, the others beside it
    p = flagella.predict_rotation(a)
    pred = s["predicted_rotation_hz"]
    rec = s["predicted_rotation_recommended"]
    assert p.rotation_hz == rec["rotation_hz"] == pred[rec["estimate"]]
    assert p.table["rotation_hz_exact"] == pred["exact"]
    # with a keyword it is the analysis' two-harmonic beat, the keyword overriding it
    q = flagella.predict_rotation(a, beat_hz=s["beat_frequency_hz"])
    assert q.rotation_hz == pytest.approx(pred["balance_median"], rel=1e-9)


def test_analyze_a_path_directly_is_the_same_as_read_then_analyze(cell_csv, tmp_path):
    a = flagella.analyze(cell_csv, tether_um=(0, 0), frames=(0, 1000), theory=False)
    b = flagella.analyze(flagella.read(cell_csv, frames="0:1000"), tether_um=(0, 0),
                         theory=False)
    a.save(tmp_path / "a", report=False)
    b.save(tmp_path / "b", report=False)
    assert_same_outputs(tmp_path / "a", tmp_path / "b")
    assert a.summary["n_frames"] == 1000


@pytest.mark.data
def test_analyze_the_real_cell_library_equals_cli(shared_data, tmp_path):
    path = shared_data / REAL
    if not path.is_file():
        pytest.skip(f"{path} not found")
    cli, lib = tmp_path / "cli", tmp_path / "lib"
    assert main(["analyze", str(path), "--fps", "500", "--out", str(cli), "--no-report",
                 "--quiet"]) == 0
    a = flagella.analyze(flagella.read(path, fps=500))
    a.save(lib, report=False)
    assert_same_outputs(cli, lib)
    # an estimate written here, not by the analysis: the angle of the first tracked point
    # about the tether (the origin), averaged over the first and the last beat (1/19.2 s),
    # over the time between the two beats' centres (the data README's −0.21 Hz is end to
    # end, frame to frame, and keeps the beat's wobble of the end frames)
    m = flagella.read(path, fps=500).midlines_um
    ang = np.unwrap(np.arctan2(m[:, 0, 1], m[:, 0, 0]))
    beat = int(round(500 / 19.2))
    ref = (ang[-beat:].mean() - ang[:beat].mean()) / (2 * np.pi * (len(ang) - beat) / 500)
    assert a.rotation_hz == pytest.approx(ref, abs=0.005)


def test_simulate_library_saves_what_the_cli_writes(tmp_path):
    cli, lib = tmp_path / "cli", tmp_path / "lib"
    opts = ["--duration-s", "0.3", "--fps", "250", "--set", "T2=0.2"]
    assert main(["simulate", *opts, "--out", str(cli), "--quiet"]) == 0
    sim = flagella.simulate(T2=0.2, duration_s=0.3, fps=250)
    sim.save(lib)
    # the integration's wall time is the one number that differs between two runs
    names = assert_same_outputs(cli, lib, json_ignore={"summary.json": ["wall_time_s"]})
    assert {"summary.json", "midlines.csv", "power.csv", "params.toml"} <= names
    s = json.loads((cli / "summary.json").read_text())
    assert sim.rotation_hz == s["rotation_hz"]
    ds = sim.to_dataset()
    assert ds["position_um"].dims == ("time", "node", "xy")
    assert ds["position_um"].attrs["units"] == "µm"
    # the node positions at frame times 0, 1/fps, ...: the tether stays at the origin
    assert np.allclose(ds["time_s"].values[:3], [0, 1 / 250, 2 / 250])
    assert sim.to_dataframe().columns[0] == "s_um"


def test_predict_rotation_saves_what_theory_output_writes(tmp_path):
    args = dict(c1=0.15, c2=0.03, phi=1.0, wavelength_um=40.0, length_um=50.0, beat_hz=20.0)
    cli_file = tmp_path / "cli" / "theory.json"
    assert main(["theory", "--c1", "0.15", "--c2", "0.03", "--phi", "1.0", "--wavelength-um",
                 "40", "--length-um", "50", "--beat-hz", "20", "--output", str(cli_file)]) == 0
    p = flagella.predict_rotation(c1_per_um=args["c1"], c2_per_um=args["c2"],
                                  phi_rad=args["phi"], wavelength_um=args["wavelength_um"],
                                  length_um=args["length_um"], beat_hz=args["beat_hz"])
    lib_file = p.save(tmp_path / "lib")
    assert lib_file.read_bytes() == cli_file.read_bytes()
    assert p.rotation_hz == json.loads(cli_file.read_text())["rotation_hz_balance"]
    assert p.to_dataset()["rotation_hz_balance"].attrs["units"] == "Hz"


@pytest.mark.slow  # two fits, about a minute on 2 cores
def test_fit_library_saves_what_the_cli_writes(tmp_path):
    # the smallest settings of the fit tests (3 evaluations per stage, 0.5-s runs)
    from flagella.fitting import crop_from_arclength

    truth = flagella.simulate(duration_s=1.3)
    mid = crop_from_arclength(truth.result.beads_um[50:450], 6.0, ds_um=0.9)
    path = write_midline_csv(tmp_path / "cell.csv", mid, fps=500, head_um=np.zeros((400, 2)))
    cli, lib = tmp_path / "cli", tmp_path / "lib"
    assert main(["fit", str(path), "--out", str(cli), "--tether", "0,0", "--max-evaluations",
                 "3", "--duration-s", "0.5", "--workers", "1", "--quiet",
                 "--no-extensions", "--no-time-resolved"]) == 0
    f = flagella.fit(flagella.read(path), tether_um=(0, 0), max_evaluations=3, duration_s=0.5,
                   extensions=(), time_resolved=False)
    f.save(lib)
    # the wall times of the stages are the only numbers that differ between two runs
    wall = ["stage1.wall_time_s", "stage1.total_wall_time_s", "stage2.wall_time_s"]
    names = assert_same_outputs(cli, lib, json_ignore={"fit.json": wall})
    assert {"fit.json", "fit_params.toml", "fit_report.html", "analysis/summary.json"} <= names
    d = json.loads((cli / "fit.json").read_text())
    assert f.kappa == d["params"]["kappa"]
    assert set(f.to_dataframe()["parameter"]) == {k for k, v in d["intervals"].items()
                                                  if isinstance(v, dict)}
