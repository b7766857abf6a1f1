"""3D midlines in the project's formats: CSV with z_um, XYZ with z, .npy/.npz (T, N, 3)."""

from __future__ import annotations

import numpy as np
import pytest

from flagella.errors import InputError
from flagella.io.midlines import read_recording, write_midline_csv
from flagella.io.recording import Recording
from flagella.synthetic.free_swimming import FreeSwimmer, free_swimmer
from flagella.workflow.inputs import read, trim_frames


@pytest.fixture(scope="module")
def cell():
    syn = free_swimmer(FreeSwimmer(tilt_deg=30.0), duration_s=0.05, tip_missing_max_points=4,
                       seed=4)
    xyz = syn.recording.positions_3d_um.copy() + [0.0, 0.0, 10.0]
    xyz[3, 7, 2] = np.nan  # a depth not measured where x, y are
    return xyz


def test_csv_with_a_depth_column_round_trips(tmp_path, cell):
    p = write_midline_csv(tmp_path / "m.csv", cell[..., :2], fps=500, z_um=cell[..., 2])
    rec = read(p)
    assert rec.has_z and rec.fps == 500
    assert np.allclose(rec.positions_3d_um, cell, atol=1e-6, equal_nan=True)
    assert np.isnan(rec.z_um[3, 7]) and np.isfinite(rec.midlines_um[3, 7]).all()


def test_csv_bad_depth_names_the_row(tmp_path):
    (tmp_path / "m.csv").write_text("frame,point,x_um,y_um,z_um\n0,0,1,2,3\n0,1,1,3,abc\n")
    with pytest.raises(InputError, match="row 3.*z_um"):
        read(tmp_path / "m.csv")


def test_xyz_with_depth_is_3d_and_with_zero_depth_is_2d(tmp_path, cell):
    lines = []
    for t in range(cell.shape[0]):
        lines += [str(cell.shape[1]), "frame"]
        for j, (x, y, z) in enumerate(np.nan_to_num(cell[t, :, :3])):
            lines.append(f"p{j} {x:.6f} {y:.6f} {z:.6f}")
    (tmp_path / "a.xyz").write_text("\n".join(lines) + "\n")
    rec = read_recording(tmp_path / "a.xyz")
    tracked = np.isfinite(cell[..., :2]).all(axis=2)
    assert rec.has_z
    assert np.allclose(rec.z_um[tracked & np.isfinite(cell[..., 2])],
                       cell[..., 2][tracked & np.isfinite(cell[..., 2])], atol=1e-5)
    flat = [ln if not ln.startswith("p") else " ".join(ln.split()[:3] + ["0.0"])
            for ln in lines]
    (tmp_path / "b.xyz").write_text("\n".join(flat) + "\n")
    assert not read_recording(tmp_path / "b.xyz").has_z


def test_numpy_three_columns_and_npz_depth(tmp_path, cell):
    np.save(tmp_path / "a.npy", cell)
    rec = read(tmp_path / "a.npy")
    assert rec.has_z and rec.midlines_um.shape == cell.shape[:2] + (2,)
    np.savez(tmp_path / "b.npz", midlines_um=cell[..., :2], z_um=cell[..., 2], fps=500.0)
    rec2 = read(tmp_path / "b.npz")
    assert np.allclose(rec2.positions_3d_um, cell, equal_nan=True) and rec2.fps == 500
    np.savez(tmp_path / "c.npz", midlines_um=cell, z_um=cell[..., 2])
    with pytest.raises(InputError, match="depth once"):
        read(tmp_path / "c.npz")
    np.savez(tmp_path / "d.npz", curvature_per_um=np.ones((5, 4)), z_um=np.ones((5, 4)))
    with pytest.raises(InputError, match="needs midlines"):
        read(tmp_path / "d.npz")


def test_recording_checks_the_depth_and_trims_it_with_the_frames(cell):
    with pytest.raises(InputError, match="shape"):
        Recording(fps=500, midlines_um=cell[..., :2], z_um=cell[:, :-1, 2])
    with pytest.raises(InputError, match="depth z infinite"):
        Recording(fps=500, midlines_um=cell[..., :2], z_um=np.full(cell.shape[:2], np.inf))
    with pytest.raises(InputError, match="real numbers"):
        Recording(fps=500, midlines_um=cell[..., :2], z_um=cell[..., 2].astype(complex))
    rec = Recording(fps=500, midlines_um=cell[..., :2], z_um=cell[..., 2])
    cut = trim_frames(rec, (5, 15))
    assert cut.z_um.shape == (10, cell.shape[1])
    assert np.array_equal(cut.z_um, cell[5:15, :, 2], equal_nan=True)
    assert Recording(fps=500, midlines_um=cell[..., :2]).positions_3d_um is None
