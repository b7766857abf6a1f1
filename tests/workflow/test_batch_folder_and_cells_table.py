"""A folder as the input of a batch (sorted, non-recursive unless --recursive), and the
merged table of every cell's numbers with its warnings (cells.csv, cells.xlsx)."""

import json

import pandas as pd
import pytest

from flagella.cli.main import main
from flagella.io.midlines import write_midline_csv
from flagella.synthetic import SyntheticBeat, synthetic_recording


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("cells")
    (d / "sub").mkdir()
    for path, c2 in ((d / "cellB.csv", 0.02), (d / "cellA.csv", 0.03),
                     (d / "sub" / "cellC.csv", 0.025)):
        syn = synthetic_recording(SyntheticBeat(rotation_hz=-0.2, c2_per_um=c2),
                                  duration_s=2, noise_um=0.01)
        write_midline_csv(path, syn.recording.midlines_um, fps=500, head_um=syn.head_um)
    (d / "notes.txt").write_text("not an input\n")
    (d / "broken.csv").write_text("frame,point\n0,0\n")
    return d


def test_a_folder_is_a_batch_of_its_inputs_then_recursive(folder, tmp_path, capsys):
    out = tmp_path / "pop"
    opts = ["--out", str(out), "--tether", "0,0", "--workers", "1", "--no-report",
            "--no-theory", "--quiet"]
    assert main(["analyze", str(folder), *opts]) == 2  # broken.csv is a failed row
    table = pd.read_csv(out / "population.csv")
    # sorted, no sub/ (named on the console); notes.txt is read as XYZ text and fails (issue
    # 24: every file found is a row, none dropped without a word)
    assert list(table["recording"]) == ["broken", "cellA", "cellB", "notes"]
    assert list(table["status"]) == ["failed", "ok", "ok", "failed"]
    # the merged table: one row per recording, flattened keys with their units, warnings
    cells = pd.read_csv(out / "cells.csv")
    assert list(cells["recording"]) == ["broken", "cellA", "cellB", "notes"]
    for col in ("input", "status", "error", "n_warnings", "warnings", "fundamental_hz",
                "second_harmonic.amplitude_per_um", "second_harmonic.ci95_per_um.low",
                "rotation_hz.mean", "correlation.R"):
        assert col in cells.columns, col
    assert "missing column" in cells.loc[0, "error"]
    for i, name in ((1, "cellA"), (2, "cellB")):
        s = json.loads((out / name / "summary.json").read_text())
        assert cells.loc[i, "fundamental_hz"] == pytest.approx(s["fundamental_hz"], rel=1e-5)
        assert cells.loc[i, "second_harmonic.amplitude_per_um"] == pytest.approx(
            s["second_harmonic"]["amplitude_per_um"], rel=1e-5)
        assert cells.loc[i, "n_warnings"] == len(s["warnings"])
    # the synthetic truths: C2 0.03 (cellA) and 0.02 (cellB)
    assert cells.loc[1, "second_harmonic.amplitude_per_um"] == pytest.approx(0.03, rel=0.1)
    assert cells.loc[2, "second_harmonic.amplitude_per_um"] == pytest.approx(0.02, rel=0.1)
    xlsx = pd.read_excel(out / "cells.xlsx", sheet_name="cells")
    assert list(xlsx.columns) == list(cells.columns) and len(xlsx) == 4
    assert xlsx["fundamental_hz"].iloc[1:3].tolist() == pytest.approx(
        cells["fundamental_hz"].iloc[1:3].tolist(), rel=1e-5)
    capsys.readouterr()
    # --recursive adds sub/cellC.csv; the finished cells are kept (same input and options)
    assert main(["analyze", str(folder), "--recursive", *opts[:-1]]) == 2
    err = capsys.readouterr().err
    assert "cellA: finished in an earlier run, kept" in err and "cellC" in err
    cells = pd.read_csv(out / "cells.csv")
    assert list(cells["recording"]) == ["broken", "cellA", "cellB", "notes", "cellC"]


def test_an_empty_folder_is_a_clear_error(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "picture.svg").write_text("x")
    assert main(["analyze", str(tmp_path / "empty"), "--out", str(tmp_path / "o")]) == 2
    assert "without any recognised input" in capsys.readouterr().err


def test_output_names_one_rule_for_analyze_and_fit():
    from flagella.workflow.naming import output_names

    assert output_names(["a/cell.csv", "b/cell.csv", "S4/curvature.npy", "S6/curvature.npy",
                         "x/midlines.csv"]) == ["cell", "cell_2", "S4", "S6", "x"]
