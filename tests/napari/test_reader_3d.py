"""The reader's 3D layers (issue 22): SpermQ-MF tables and midline files with a depth open
as paths and points on the time axis with z, at the written positions."""

from __future__ import annotations

import numpy as np

from flagella.io.midlines import write_midline_csv
from flagella.io.spermq import write_spermq_tables
from flagella.napari._reader import get_reader, read_3d
from flagella.synthetic.free_swimming import FreeSwimmer, free_swimmer


def _cell():
    syn = free_swimmer(FreeSwimmer(tilt_deg=40.0, rolling_hz=5.0), duration_s=0.05,
                       tip_missing_max_points=3, seed=5)
    return syn.recording.positions_3d_um + [10.0, 20.0, 30.0], syn.s_um


def test_spermq_tables_open_as_3d_layers_at_their_positions(tmp_path):
    xyz, s = _cell()
    files = write_spermq_tables(tmp_path, "c", xyz, s)
    for target in (files["Z"], tmp_path):
        reader = get_reader(str(target))
        assert reader is read_3d
        layers = reader(str(target))
        (paths, kw, kind), (heads, _, kind2) = layers
        assert kind == "shapes" and kind2 == "points" and kw["shape_type"] == "path"
        assert len(paths) == xyz.shape[0]
        for t, p in enumerate(paths):
            ok = np.isfinite(xyz[t]).all(axis=1)
            deep = s[ok] >= 5.0  # the reader trusts the depth from 5 µm (SpermQ-MF's range)
            assert np.allclose(p[:, 0], t)
            assert np.allclose(p[:, 2:], np.column_stack([-xyz[t, ok, 1], xyz[t, ok, 0]]),
                               atol=1e-5)
            assert np.allclose(p[deep, 1], xyz[t, ok, 2][deep], atol=1e-5)
        assert np.allclose(heads[:, 2:], np.column_stack([-xyz[:, 0, 1], xyz[:, 0, 0]]),
                           atol=1e-5)


def test_a_csv_with_depth_opens_in_3d_and_one_without_in_2d(tmp_path):
    xyz, _ = _cell()
    p3 = write_midline_csv(tmp_path / "a.csv", xyz[..., :2], z_um=xyz[..., 2], fps=500)
    layers = get_reader(str(p3))(str(p3))
    assert layers[0][1]["name"].endswith("midline 3D") and layers[0][0][0].shape[1] == 4
    p2 = write_midline_csv(tmp_path / "b.csv", xyz[..., :2], fps=500)
    layers2 = get_reader(str(p2))(str(p2))
    assert "3D" not in layers2[0][1]["name"]
