"""Readers and writers of midline files, against arrays with known content."""

import numpy as np
import pytest

from flagella.errors import InputError
from flagella.io.midlines import read_recording, write_midline_csv
from flagella.synthetic import synthetic_recording


def test_csv_round_trip_keeps_nan_head_and_fps(tmp_path):
    syn = synthetic_recording(duration_s=0.1, tip_missing_max_points=3, seed=2)
    m = syn.recording.midlines_um
    path = write_midline_csv(tmp_path / "m.csv", m, fps=500, head_um=syn.head_um)
    rec = read_recording(path)
    assert rec.fps == 500
    np.testing.assert_allclose(rec.midlines_um, m, atol=1e-6, equal_nan=True)
    np.testing.assert_allclose(rec.head_um, syn.head_um, atol=1e-6)


def test_csv_ignores_extra_columns_and_accepts_missing_points(tmp_path):
    p = tmp_path / "m.csv"
    p.write_text("frame,point,x_um,y_um,quality\n0,0,0,0,1\n0,2,2,0,1\n1,0,0,1,1\n")
    rec = read_recording(p, fps=100)
    assert rec.midlines_um.shape == (2, 3, 2)
    assert np.isnan(rec.midlines_um[0, 1]).all() and np.isnan(rec.midlines_um[1, 2]).all()


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("frame,point,x,y\n0,0,1,2\n", "missing column"),
        ("frame,point,x_um,y_um\n0,0,1,2\n1,0,nan,2\n", r"row 3 \(frame 1\).*x_um"),
        ("frame,point,x_um,y_um\n0,0,1,inf\n", "y_um"),
        ("frame,point,x_um,y_um\n", "no rows"),
        ("frame,point,x_um,y_um\n0,-1,1,2\n", "non-negative integers"),
    ],
)
def test_csv_errors_name_the_problem(tmp_path, text, match):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(InputError, match=match):
        read_recording(p)


def test_xyz_zero_rows_are_untracked_and_tether_is_origin(tmp_path):
    p = tmp_path / "t.xyz"
    p.write_text("3\nframe 0\np0 1 2 0\np1 2 2 0\np2 0 0 0\n3\nframe 1\np0 1 3 0\np1 2 3 0\n"
                 "p2 3 3 0\n")
    rec = read_recording(p, fps=500)
    assert rec.midlines_um.shape == (2, 3, 2)
    assert np.isnan(rec.midlines_um[0, 2]).all()
    np.testing.assert_array_equal(rec.midlines_um[1, 2], [3, 3])
    np.testing.assert_array_equal(rec.tether_um, [0, 0])


def test_truncated_xyz_names_the_frame(tmp_path):
    p = tmp_path / "t.xyz"
    p.write_text("3\nframe 0\np0 1 2 0\np1 2 2 0\np2 0 0 0\n3\nframe 1\np0 1 3 0\n")
    with pytest.raises(InputError, match="truncated in frame 1"):
        read_recording(p)


def test_numpy_midlines_and_kymographs(tmp_path):
    m = np.random.default_rng(0).normal(size=(5, 4, 2))
    np.save(tmp_path / "m.npy", m)
    np.save(tmp_path / "k.npy", m[..., 0])
    assert read_recording(tmp_path / "m.npy").has_positions
    k = read_recording(tmp_path / "k.npy")
    assert not k.has_positions and k.curvature_per_um.shape == (5, 4)
    np.savez(tmp_path / "z.npz", midlines_um=m, fps=250.0)
    assert read_recording(tmp_path / "z.npz").fps == 250.0
    bad = m[..., 0].copy()
    bad[3, 1] = np.nan
    np.save(tmp_path / "bad.npy", bad)
    with pytest.raises(InputError, match="frame 3"):
        read_recording(tmp_path / "bad.npy")


def test_unreadable_and_unknown_files(tmp_path):
    (tmp_path / "x.npy").write_bytes(b"not numpy")
    with pytest.raises(InputError, match="not a readable NumPy"):
        read_recording(tmp_path / "x.npy")
    (tmp_path / "x.doc").write_text("?")
    with pytest.raises(InputError, match="unknown file type"):
        read_recording(tmp_path / "x.doc")
    with pytest.raises(InputError, match="no such file"):
        read_recording(tmp_path / "missing.csv")


def test_results_file_round_trip_reruns_the_same_analysis(tmp_path):
    from flagella.analysis.pipeline import analyze
    from flagella.io.results import read_results, write_results

    syn = synthetic_recording(duration_s=2, noise_um=0.01)
    res = analyze(syn.recording)
    path = write_results(tmp_path / "r.nc", res)
    ds = read_results(path)
    assert ds["curvature"].attrs["units"] == "1/um"
    assert ds["curvature"].dims == ("frame", "s")
    again = analyze(read_recording(path))
    assert again.summary["fundamental_hz"] == pytest.approx(res.summary["fundamental_hz"],
                                                           rel=1e-12)
