"""SpermQ / SpermQ-MF coordinate tables: the format's traps, bad input, and the real files."""

from __future__ import annotations

import numpy as np
import pytest
from tests._data import data_dir

from flagella.errors import InputError
from flagella.io.midlines import read_recording
from flagella.io.spermq import parse_spermq_table, read_spermq, write_spermq_tables
from flagella.synthetic.free_swimming import free_swimmer
from flagella.workflow.inputs import expand_inputs, read

REAL = data_dir() / "free_swimming_3d"


def _cell(tmp_path, **kw):
    syn = free_swimmer(duration_s=0.1, tip_missing_max_points=6, seed=3)
    xyz = syn.recording.positions_3d_um.copy()
    xyz[5, 10] = np.nan  # an empty cell inside a row
    files = write_spermq_tables(tmp_path, "cell", xyz, syn.s_um, **kw)
    return syn, xyz, files


@pytest.mark.parametrize("comma", [False, True])
def test_tables_read_back_with_decimal_commas_latin1_credits_and_empty_cells(tmp_path, comma):
    syn, xyz, files = _cell(tmp_path, decimal_comma=comma)
    assert b"\xa9" in files["X"].read_bytes()  # Latin-1 credit line, as the plug-in writes
    for name in ("X", "Y", "Z"):  # any one of the tables names the recording
        rec = read_spermq(files[name], fps=500, clean=False)
        got = rec.positions_3d_um
        assert got.shape == xyz.shape
        assert np.array_equal(np.isnan(got), np.isnan(xyz))
        assert np.nanmax(np.abs(got - xyz)) < 1e-6  # written with 6 decimals
        assert rec.meta["point_s_um"] == pytest.approx(syn.s_um, abs=1e-3)
    folder = read_recording(tmp_path, fps=500)  # the folder names it too
    assert folder.has_z and folder.fps == 500


def test_a_table_without_z_is_2d_and_folders_count_a_set_once(tmp_path):
    syn = free_swimmer(duration_s=0.05)
    write_spermq_tables(tmp_path / "a", "c", syn.recording.positions_3d_um[..., :2], syn.s_um)
    (tmp_path / "a" / "other.csv").write_text("x")
    rec = read(tmp_path / "a" / "c_coordY.txt", fps=500)
    assert not rec.has_z and rec.midlines_um.shape[2] == 2
    assert expand_inputs([tmp_path / "a"]) == [str(tmp_path / "a")]  # one recording
    write_spermq_tables(tmp_path / "b", "c", syn.recording.positions_3d_um, syn.s_um)
    found = expand_inputs([tmp_path], recursive=True)
    assert sum(f.endswith("_coordX.txt") for f in found) == 2
    assert not any(f.endswith(("_coordY.txt", "_coordZ.txt")) for f in found)


def _write(path, text):
    path.write_bytes(text.encode("latin-1"))
    return path


BAD = {
    "missing Y": (None, "coordY.txt"),
    "mixed separators": ("time\tarc\n\t0.0\t0,5\t1.0\n0\t1\t2\t3\n", "mixes decimal"),
    "not a number": ("time\tarc\n\t0.0\t0.5\n0\t1.0\tabc\n", "line 3, column 3"),
    "row too long": ("time\tarc\n\t0.0\t0.5\n0\t1\t2\t3\n", "has 3 values"),
    "frames go back": ("time\tarc\n\t0.0\t0.5\n1\t1\t2\n0\t1\t2\n", "must increase"),
    "stray row": ("time\tarc\n\t0.0\t0.5\n0\t1\t2\n\ncredits\n5\t1\t2\n", "after the end"),
    "arclength header": ("time\tarc\nx\t0.0\t0.5\n0\t1\t2\n", "line 2"),
    "no rows": ("time\tarc\n\t0.0\t0.5\n", "no frame rows"),
    "binary": ("\x00\x01\x02", "binary"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_tables_are_refused_with_the_file_and_line(tmp_path, case):
    text, words = BAD[case]
    if text is None:
        _write(tmp_path / "c_coordX.txt", "time\tarc\n\t0.0\t0.5\n0\t1\t2\n")
        target = tmp_path / "c_coordX.txt"
    else:
        target = _write(tmp_path / "c_coordX.txt", text)
        _write(tmp_path / "c_coordY.txt", text)
    with pytest.raises(InputError, match=words):
        read_spermq(target)


def test_tables_of_different_recordings_are_refused(tmp_path):
    _write(tmp_path / "c_coordX.txt", "time\tarc\n\t0.0\t0.5\n0\t1\t2\n1\t1\t2\n")
    _write(tmp_path / "c_coordY.txt", "time\tarc\n\t0.0\t0.5\n0\t1\t2\n")
    with pytest.raises(InputError, match="frames"):
        read_spermq(tmp_path)
    _write(tmp_path / "d_coordX.txt", "time\tarc\n\t0.0\t0.5\n0\t1\t2\n")
    with pytest.raises(InputError, match="2 SpermQ recordings"):
        read_spermq(tmp_path)


def test_parse_keeps_rows_that_end_early_as_untracked_tips(tmp_path):
    p = _write(tmp_path / "c_coordX.txt",
               "time\tarc length (micron)\n\t0,000\t0,550\t1,100\n0\t1,5\t2,5\n1\t1\t\t3\n")
    frames, s, v = parse_spermq_table(p)
    assert frames.tolist() == [0, 1] and s == pytest.approx([0, 0.55, 1.1])
    assert np.array_equal(np.isnan(v), [[False, False, True], [False, True, False]])


@pytest.mark.skipif(not REAL.exists(), reason="shared data (../shared/data) not present")
@pytest.mark.parametrize("name,frames,points", [("human_SpermQ-MF_0.5s", 250, 137),
                                                ("sea_urchin_SpermQ-MF_first_second", 500,
                                                 179)])
def test_real_tables_read_and_their_defects_are_reported(name, frames, points):
    rec = read(REAL / name, fps=500)
    assert rec.positions_3d_um.shape == (frames, points, 3)
    d = rec.meta["defects"]
    assert d["actions"]  # each real file has defects, and the report says what was done
    raw = read_spermq(REAL / name, fps=500, clean=False)
    tracked = np.isfinite(raw.midlines_um).all(axis=2).sum(axis=1)
    assert 60 <= np.median(tracked) <= 160  # ~78 and ~149 per frame (data README)
    if name.startswith("human"):
        # decimal commas, Latin-1 credits; z = 0 placeholders (in the distal fragments,
        # dropped with them); z near the head rougher than in the middle (the README:
        # trusted from ~5 µm)
        assert (raw.z_um == 0).sum() >= 1 and not (rec.z_um == 0).any()
        assert d["z_trusted_um"][0] >= 5.0
        assert np.isnan(rec.z_um[:, np.asarray(rec.meta["point_s_um"]) < 5]).all()
        assert d["distal_fragments"]["frames"]  # e.g. frame 84: 1 point after 25 µm
        assert 84 in d["distal_fragments"]["frames"]
    else:
        # the sea urchin's frames whose first column is a mid-flagellum point (the first
        # point 13-35 µm off the head's track) are re-registered, not read as a jump
        assert len(d["proximal_lost"]["frames"]) >= 10
        assert min(d["proximal_lost"]["shift_um"]) >= 4.0
        first = np.isfinite(rec.midlines_um).all(axis=2)
        for t in d["proximal_lost"]["frames"]:
            assert not first[t, 0]  # its proximal columns are now untracked
