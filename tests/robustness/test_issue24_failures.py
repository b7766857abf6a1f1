"""Failures found by trying the tool as a user would (issue 24, section 2), one class each.

The rule behind every case: every input either gives its result or a one-paragraph refusal
naming it, before work where that can be known; nothing a user asked for is dropped
silently; nothing half-done claims to be done. Each test reproduces the failure the issue
names through the command line or the library, and then a neighbour of the same class.
"""

from __future__ import annotations

import pytest

import flagella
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
import json  # noqa: E402
import os  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from flagella.cli.main import main  # noqa: E402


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
