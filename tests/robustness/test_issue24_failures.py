"""Failures found by trying the tool as a user would (issue 24, section 2), one class each.

The rule behind every case: every input either gives its result or a one-paragraph refusal
naming it, before work where that can be known; nothing a user asked for is dropped
silently; nothing half-done claims to be done. Each test reproduces the failure the issue
names through the command line or the library, and then a neighbour of the same class.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import flagella
from flagella.cli.main import main
from flagella.errors import ParameterError


# ------------------------------------------------------------------------ frames= entry points
@pytest.mark.parametrize("frames, words", [
    ((900, 100), "the stop frame must be after the first"),
    ((600, 600), "the stop frame must be after the first"),
    ((1.5, 600), "whole frame number"),
    ((0, 600.5), "whole frame number"),
    ((-5, 600), "frame numbers are >= 0"),
    (("a", 600), "whole frame number"),
    ((True, 600), "whole frame number"),
    ((1, 2, 3), "expected a pair"),
    (7, "expected a pair"),
])
def test_every_frames_entry_refuses_a_range_that_is_not_one(small_cell_csv, small_synthetic,
                                                            frames, words):
    """``flagella.read(path, frames=(900, 100))`` returned an empty recording and
    ``frames=(1.5, 600)`` raised NumPy's TypeError; every ``frames=`` (read, analyze of a
    path and of a Recording, fit) now raises ParameterError naming the range."""
    rec = small_synthetic.recording
    calls = [lambda: flagella.read(small_cell_csv, frames=frames),
             lambda: flagella.analyze(small_cell_csv, frames=frames),
             lambda: flagella.analyze(rec, frames=frames),
             lambda: flagella.fit(rec, frames=frames, max_evaluations=1)]
    for call in calls:
        with pytest.raises(ParameterError, match=words):
            call()


def test_whole_float_frames_are_frame_numbers(small_cell_csv):
    """(100.0, 400.0) is frames 100 to 399, as (100, 400)."""
    a = flagella.read(small_cell_csv, frames=(100.0, 400.0))
    b = flagella.read(small_cell_csv, frames=(100, 400))
    assert a.n_frames == b.n_frames == 300
    assert a.meta["frames"] == [100, 400]


# ------------------------------------------------------------------------------ helpers


def _err(capsys) -> str:
    return capsys.readouterr().err


def _refused(capsys, argv, *words) -> str:
    """``argv`` ends with exit 2 and a one-paragraph message holding every word."""
    rc = main([str(a) for a in argv])
    err = _err(capsys)
    assert rc == 2, err
    assert "Traceback" not in err
    for w in words:
        assert w in err, (w, err)
    return err


@pytest.fixture(scope="module")
def kymo_npy(tmp_path_factory) -> Path:
    """A curvature kymograph (frames, points) 1/µm: a 20-Hz travelling wave, 1.2 s at 500
    frames/s (no positions)."""
    d = tmp_path_factory.mktemp("kymo")
    t = np.arange(600) / 500
    s = np.arange(30) * 0.9
    np.save(d / "kymo.npy", 0.1 * np.cos(2 * np.pi * 20 * t[:, None] - s[None, :] / 7))
    return d / "kymo.npy"


# ------------------------------------------- a missing optional writer at the end of a batch
def test_a_batch_without_openpyxl_keeps_everything_else_and_says_what_to_install(
        small_cell_csv, tmp_path, capsys, monkeypatch):
    """The .xlsx writer missing used to crash the batch at its end with a traceback and lose
    the population figure and report; now cells.xlsx alone is left out, and the console
    says so before the work and at the end, naming the package to install."""
    folder = tmp_path / "in"
    folder.mkdir()
    for name in ("a.csv", "b.csv"):
        shutil.copy(small_cell_csv, folder / name)
    monkeypatch.setitem(sys.modules, "openpyxl", None)  # as if it were not installed
    out = tmp_path / "out"
    rc = main(["analyze", str(folder), "--out", str(out), "--workers", "1", "--no-report"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "Traceback" not in cap.err
    assert cap.err.count("pip install openpyxl") == 2  # before the work, and at its end
    for f in ("population.csv", "population.json", "population.png", "report.html",
              "cells.csv", "a/summary.json", "b/summary.json"):
        assert (out / f).is_file(), f
    assert not (out / "cells.xlsx").exists()
    assert "cells.xlsx" not in cap.out  # not claimed


def test_a_missing_package_anywhere_is_a_message_naming_it(monkeypatch, capsys, tmp_path):
    """Any command that meets a missing package ends with exit 2 and 'pip install NAME',
    never a traceback."""
    import flagella.cli.theory as theory

    def needs_it(args):
        import flagella_not_installed_package  # noqa: F401

    monkeypatch.setattr(theory, "run", needs_it)
    parser_func = main.__globals__["build_parser"]
    monkeypatch.setitem(main.__globals__, "build_parser", lambda: _with_func(parser_func(),
                                                                             needs_it))
    rc = main(["theory", "--c1", "0.1", "--c2", "0.01", "--phi", "1", "--wavelength-um", "40",
               "--length-um", "40", "--beat-hz", "20"])
    err = _err(capsys)
    assert rc == 2 and "pip install flagella_not_installed_package" in err
    assert "Traceback" not in err


def _with_func(parser, func):
    parser._commands["theory"].set_defaults(func=func)
    return parser


# ------------------------------------------------------- every input of a folder is a row
def test_a_folder_batch_makes_every_input_found_a_row(small_cell_csv, tmp_path, capsys):
    """Files the batch cannot read used to be dropped without a word (a .mat, a broken link,
    even .txt XYZ files the reader accepts); now each is a row, failed with its reason, and
    sub-folders not searched are named on the console."""
    folder = tmp_path / "in"
    (folder / "old").mkdir(parents=True)
    shutil.copy(small_cell_csv, folder / "cell1.csv")
    shutil.copy(small_cell_csv, folder / "cell2.csv")
    (folder / "cell1.json").write_text("{}")  # a companion of cell1.csv: not a row
    (folder / "data.mat").write_bytes(b"MATLAB 5.0 MAT-file")
    (folder / "notes.txt").write_text("not an XYZ file\n")
    (folder / ".DS_Store").write_bytes(b"\0")  # hidden: not a row
    os.symlink(folder / "moved_away.csv", folder / "gone.csv")  # a broken link
    out = tmp_path / "out"
    rc = main(["analyze", str(folder), "--out", str(out), "--workers", "1", "--no-report",
               "--quiet"])
    err = _err(capsys)
    assert rc == 2  # some inputs failed
    table = pd.read_csv(out / "population.csv")
    rows = dict(zip(table["recording"], table["status"], strict=True))
    assert rows == {"cell1": "ok", "cell2": "ok", "data": "failed", "gone": "failed",
                    "notes": "failed"}, table["error"].tolist()
    errors = dict(zip(table["recording"], table["error"].fillna(""), strict=True))
    assert "not a kind of file flagella reads" in errors["data"]
    assert "no such file" in errors["gone"]
    assert "notes.txt" in errors["notes"]
    assert "1 sub-folder(s) not searched (old)" in err and "--recursive" in err
    assert "3 of 5 recordings failed" in err


def test_a_recursive_batch_leaves_out_its_own_output_folder(small_cell_csv, tmp_path, capsys):
    """--out inside the input folder: the second run does not analyse the first run's
    outputs (timeseries.csv, results.nc) as recordings."""
    folder = tmp_path / "in"
    folder.mkdir()
    shutil.copy(small_cell_csv, folder / "cell.csv")
    argv = ["analyze", str(folder), "--out", str(folder / "results"), "--workers", "1",
            "--no-report", "--quiet", "--recursive"]
    assert main(argv) == 0
    assert main(argv) == 0, _err(capsys)
    assert list(pd.read_csv(folder / "results" / "population.csv")["recording"]) == ["cell"]


# ------------------------------------------------- fit on a folder behaves like analyze
def test_fit_on_a_folder_finishes_the_others_and_writes_a_failed_row(small_cell_csv, tmp_path,
                                                                     capsys):
    """``flagella fit FOLDER`` used to stop at the first bad member; as ``analyze`` (and as
    the README says) it now finishes the others, writes a failed row and exits with 2."""
    folder = tmp_path / "in"
    folder.mkdir()
    (folder / "a_broken.csv").write_text("frame,point,x_um\n0,0,oops\n")  # sorted first
    shutil.copy(small_cell_csv, folder / "cell.csv")
    out = tmp_path / "out"
    rc = main(["fit", str(folder), "--out", str(out), "--max-evaluations", "1",
               "--duration-s", "0.2", "--no-extensions", "--no-time-resolved",
               "--no-rotation", "--workers", "1", "--quiet"])
    err = _err(capsys)
    assert rc == 2, err
    assert "Traceback" not in err
    table = pd.read_csv(out / "population.csv")
    assert list(table["name"]) == ["a_broken", "cell"]
    assert list(table["status"]) == ["failed", "ok"]
    assert "a_broken.csv" in table["error"][0]
    assert (out / "cell" / "fit.json").is_file() and not (out / "a_broken").exists()
    assert "1 of 2 recordings failed" in err
    assert (out / "population.png").is_file()


# --------------------------------------------- an option without its companion: never ignored
@pytest.mark.parametrize("case", [
    # the example: plain RFT ran and no height was recorded
    (["fit", "{csv}", "--height-um", "5"], ["--height-um 5", "--hydrodynamics wall"]),
    (["fit", "{csv}", "--height-um", "5", "--hydrodynamics", "stokeslet"],
     ["--height-um 5", "stokeslet"]),
    (["fit", "{csv}", "--also", "head_drag_ratio", "--no-rotation"],
     ["--also head_drag_ratio", "--no-rotation"]),
    (["fit", "{csv}", "--pixel-size-um", "0.3"], ["--pixel-size-um", "no input is one"]),
    (["analyze", "{csv}", "--pixel-size-um", "0.3"], ["--pixel-size-um", "no input is one"]),
    (["analyze", "{csv}", "--invert", "--y-axis", "down"], ["--invert and --y-axis"]),
    (["analyze", "{csv}", "--figure-format", "svg", "--no-report"],
     ["--figure-format svg", "--no-report"]),
    (["analyze", "{csv}", "--kymograph-ds-um", "0.5"],
     ["--kymograph-ds-um 0.5", "kymographs only", "cell.csv"]),
    (["analyze", "{kymo}", "--tether", "0,0"], ["--tether", "kymograph", "kymo.npy"]),
    (["demo", "--from-midlines", "--keep-video"], ["--keep-video", "--from-midlines"]),
    (["simulate", "--set", "bead_mass_pg=3"], ["bead_mass_pg = 3.0", "--discretisation paper"]),
    (["simulate", "--set", "height_um=5"], ["height_um = 5.0", "--hydrodynamics wall"]),
    (["simulate", "--set", "n_segments=40", "--discretisation", "paper"],
     ["n_segments = 40", "--discretisation converged"]),
    (["sweep", "fig4c", "--set", "filament_radius_um=0.3", "--points", "2", "--beats", "5"],
     ["filament_radius_um = 0.3", "stokeslet or wall"]),
], ids=lambda c: " ".join(c[0][:4]))
def test_an_option_without_its_companion_is_refused(case, small_cell_csv, kymo_npy, tmp_path,
                                                    capsys):
    """Before any work, naming the option and what it needs; nothing is left behind."""
    argv, words = case
    out = tmp_path / "out"
    argv = [a.format(csv=small_cell_csv, kymo=kymo_npy) for a in argv] + ["--out", str(out)]
    _refused(capsys, argv, *words)
    assert not out.exists()


@pytest.mark.parametrize("argv, words", [
    (["analyze", "{csv}", "--workers", "2"], "--workers 2 is not used: one input"),
    (["analyze", "{csv}", "--recursive"], "--recursive is not used"),
    (["fit", "{csv}", "--force"], "--force is not needed"),
])
def test_an_option_that_changes_only_how_the_work_runs_is_warned(argv, words, small_cell_csv,
                                                                 tmp_path, capsys,
                                                                 monkeypatch):
    """Options about how the work runs (not what it gives) are warned about on the console,
    and the work is done."""
    import flagella.cli.analyze as analyze_cli
    import flagella.cli.fit as fit_cli

    monkeypatch.setattr(analyze_cli, "options_of", _stop)  # after every check, before work
    monkeypatch.setattr(fit_cli, "fit_options", _stop)
    with pytest.raises(_Stopped):
        main([a.format(csv=small_cell_csv) for a in argv] + ["--out", str(tmp_path / "o")])
    assert f"warning: {words}" in _err(capsys)


class _Stopped(Exception):
    pass


def _stop(args):
    raise _Stopped


def test_the_library_refuses_an_option_of_another_kind_of_input(small_cell_csv, kymo_npy):
    with pytest.raises(ParameterError, match="pixel_size_um applies to a video"):
        flagella.read(small_cell_csv, pixel_size_um=0.3)
    with pytest.raises(ParameterError, match="y_axis applies to a video"):
        flagella.analyze(small_cell_csv, y_axis="down")
    with pytest.raises(ParameterError, match="a tether point"):
        flagella.analyze(flagella.read(kymo_npy), tether_um=(0, 0))
    with pytest.raises(ParameterError, match="bead_mass_pg = 3.0: read by the paper's bead"):
        flagella.simulate(bead_mass_pg=3.0, duration_s=0.2)


def test_a_fit_records_the_drag_of_its_model():
    """fit.json's ``model`` says which drag the fitted model had (and the wall's height)."""
    from flagella.fitting.outputs import model_record
    from flagella.simulation.params import SimOptions

    assert model_record(None) == {"discretisation": "converged", "hydrodynamics": "rft"}
    wall = model_record(SimOptions(hydrodynamics="wall", height_um=5.0))
    assert wall["hydrodynamics"] == "wall" and wall["height_um"] == 5.0


# ------------------------------------------------ --set of a profile, and refusals after start
def test_set_takes_a_profile_as_toml_does(tmp_path):
    """``--set static_curvature_per_um=[[0, 0.01], [40, 0.02]]`` was refused ("needs a
    number"); it now gives the parameters the same TOML line of a config file gives."""
    from flagella.simulation.params import load_config
    from flagella.workflow.simulation import simulation_inputs

    line = "static_curvature_per_um = [[0, 0.01], [40, 0.02]]"
    (tmp_path / "p.toml").write_text(line + "\n")
    from_toml, _ = load_config(tmp_path / "p.toml")
    from_set, _ = simulation_inputs(sets=[line.replace(" = ", "=")])
    assert from_set.static_curvature_per_um == from_toml.static_curvature_per_um \
        == ((0.0, 0.01), (40.0, 0.02))
    none, _ = simulation_inputs(sets=["static_curvature_per_um=none"])
    assert none.static_curvature_per_um is None


def test_every_example_a_set_refusal_shows_is_accepted():
    """The refusal of a bad value shows an example (``static_curvature_per_um=0.5`` used to
    be the example and was itself refused); for every name, that example is accepted."""
    import re

    from flagella.simulation.params import (
        FilamentParams,
        SimOptions,
        apply_overrides,
        parse_set,
    )

    names = [*FilamentParams().to_dict(), *(f for f in SimOptions.__dataclass_fields__)]
    skip = {"integrator", "backend", "fast_stepper", "discretisation", "hydrodynamics"}
    for name in (n for n in names if n not in skip):
        bad = "true" if name != "error_estimate" else "maybe"
        with pytest.raises(ParameterError) as exc:
            parse_set([f"{name}=[{bad}"])
        example = re.search(r"e\.g\. (?:--set )?'?([^)']+)", str(exc.value)).group(1)
        apply_overrides(FilamentParams(), SimOptions(), parse_set([example]))  # accepted


def test_the_help_examples_of_set_work(capsys):
    """Each ``--set`` example in ``flagella simulate --help`` is accepted."""
    import re

    from flagella.workflow.simulation import simulation_inputs

    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    found = re.findall(r"e\.g\. --set (?:'([^']+)'|(\w+=[^\s;,')]+))", text)
    examples = [a or b for a, b in found]
    assert len(examples) == 2 and any("static_curvature_per_um" in e for e in examples), text
    for ex in examples:
        simulation_inputs(sets=[ex])


def test_a_refusal_after_the_start_names_only_what_was_set(tmp_path, capsys):
    """A profile with --discretisation paper used to be refused after the run had started,
    naming T0, junction_angle_rad, T1_ramp and T2_ramp (none of them set) and leaving
    summary.json saying "running"; now it is refused before, naming the profile only."""
    (tmp_path / "p.toml").write_text("static_curvature_per_um = [[0, 0.01], [40, 0.02]]\n")
    out = tmp_path / "sim"
    err = _refused(capsys, ["simulate", "--config", tmp_path / "p.toml", "--discretisation",
                            "paper", "--duration-s", "0.2", "--out", out],
                   "static_curvature_per_um", "--discretisation converged")
    for other in ("T0", "junction_angle_rad", "T1_ramp", "T2_ramp"):
        assert other not in err
    assert not out.exists()


def test_a_run_that_fails_after_its_start_never_says_running(tmp_path, capsys, monkeypatch):
    """Any error after the marker was written (not only Ctrl-C) leaves summary.json saying
    "failed" with the error, never "running"."""
    import flagella.simulation.run as run_module
    from flagella.errors import SimulationError

    def broken(*a, **k):
        raise SimulationError("the integrator met a wall at t = 0.01 s")

    monkeypatch.setattr(run_module, "run_simulation", broken)
    out = tmp_path / "sim"
    _refused(capsys, ["simulate", "--duration-s", "0.2", "--out", out, "--quiet"],
             "met a wall")
    marker = json.loads((out / "summary.json").read_text())
    assert marker["status"] == "failed" and "met a wall" in marker["error"]
    assert marker["complete"] is False


# -------------------------------------------------------- frame rates given and frame rates found
def test_fps_beside_a_file_that_says_another_is_warned_on_the_console(small_cell_csv,
                                                                      tmp_path, capsys):
    """``--fps 1000`` for a CSV whose fps column says 500 used to win silently. Decision: it
    still wins (a camera's metadata can be wrong, and the user typed it), and the console
    and summary.json say both rates and the factor every frequency is scaled by."""
    out = tmp_path / "o"
    assert main(["analyze", str(small_cell_csv), "--fps", "1000", "--out", str(out),
                 "--no-report", "--quiet"]) == 0
    err = _err(capsys)
    want = "--fps 1000 Hz overrides the frame rate of"
    assert want in err and "which says 500 Hz" in err and "2×" in err
    summary = json.loads((out / "summary.json").read_text())
    assert any(want in w for w in summary["warnings"])
    # the given rate is used: the beat of the 500-frames/s file doubles
    base = flagella.analyze(small_cell_csv).summary["fundamental_hz"]
    assert summary["fundamental_hz"] == pytest.approx(2 * base, rel=1e-3)


def test_the_same_fps_as_the_file_says_nothing(small_cell_csv, tmp_path, capsys):
    assert main(["analyze", str(small_cell_csv), "--fps", "500", "--out", str(tmp_path / "o"),
                 "--no-report", "--quiet"]) == 0
    assert "overrides the frame rate" not in _err(capsys)


def test_a_frame_rate_far_too_high_is_flagged_on_the_console(small_synthetic, tmp_path,
                                                             capsys):
    """The beat outside the species' range (a frame rate k times too high) used to be
    written into summary.json only; the console now says it too."""
    from flagella.io.midlines import write_midline_csv

    csv = write_midline_csv(tmp_path / "nofps.csv", small_synthetic.recording.midlines_um,
                            head_um=small_synthetic.head_um)  # no fps column
    out = tmp_path / "o"
    assert main(["analyze", str(csv), "--fps", "2000", "--out", str(out), "--no-report",
                 "--quiet"]) == 0
    err = _err(capsys)
    assert "lies outside the range of the species" in err and "--fps 2000" in err


@pytest.mark.data
def test_the_real_cell_at_ten_times_its_frame_rate_is_flagged_on_the_console(shared_data,
                                                                            tmp_path, capsys):
    xyz = shared_data / "human_tethered" / "Skeletonexpnt002Cell1_first_half" / "trajectory.xyz"
    if not xyz.is_file():
        pytest.skip(f"{xyz} not found")
    assert main(["analyze", str(xyz), "--fps", "5000", "--out", str(tmp_path / "o"),
                 "--no-report", "--quiet"]) == 0
    err = _err(capsys)
    assert "lies outside the range of the species" in err and "--fps 5000" in err


def test_a_video_whose_metadata_says_another_rate_is_warned_by_track(tmp_path, capsys,
                                                                    monkeypatch):
    """``track --fps`` overrides the video's own frame rate (documented) and now says so."""
    import flagella.workflow.tracking as tracking
    from flagella.synthetic.microscope import write_tiff

    video = write_tiff(tmp_path / "v.tif", np.zeros((4, 16, 16), np.uint16),
                       pixel_size_um=0.34, fps=500.0)
    monkeypatch.setattr(tracking, "track", lambda *a, **k: _stop(None))
    with pytest.raises(_Stopped):
        main(["track", str(video), "--fps", "5000", "--pixel-size-um", "0.34", "--out",
              str(tmp_path / "o")])
    err = _err(capsys)
    assert "--fps 5000 Hz overrides the frame rate of" in err and "500 Hz" in err
    assert "pixel size" not in err  # the same pixel size: nothing to say


def test_a_mixed_batch_gives_a_video_option_to_its_videos_only(tmp_path):
    """--pixel-size-um in a folder of videos and CSVs applies to the videos; the CSVs are
    analysed without it (each read would refuse it), and their resume key is theirs."""
    from flagella.workflow.batch import options_for

    opts = {"pixel_size_um": 0.34, "invert": True, "y_axis": "down", "flip_sign": True,
            "kymograph_ds_um": 0.5, "fps": 500.0}
    assert options_for(tmp_path / "cell.tif", opts) == opts
    csv = options_for(tmp_path / "cell.csv", opts)
    assert csv == {"pixel_size_um": None, "invert": False, "y_axis": "up", "flip_sign": False,
                   "kymograph_ds_um": None, "fps": 500.0}
    npy = options_for(tmp_path / "kymo.npy", opts)  # may be a kymograph: its options stay
    assert npy["flip_sign"] is True and npy["kymograph_ds_um"] == 0.5
    assert npy["pixel_size_um"] is None
