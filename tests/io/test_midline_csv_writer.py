"""The streamed midline CSV writer against ``np.savetxt`` (the writer it replaced): the
same bytes, the same array read back, memory that does not grow with the recording."""

import numpy as np
import pytest

from flagella.io.csv_rows import FIXED6, INT, format_rows
from flagella.io.midlines import read_recording, write_midline_csv


def _reference_csv(path, m, *, fps=None, head_um=None, z_um=None):
    """The writer as it was (one table of every row, then ``np.savetxt``)."""
    t_idx, p_idx = np.nonzero(np.isfinite(m).all(axis=2))
    cols = [t_idx, p_idx, m[t_idx, p_idx, 0], m[t_idx, p_idx, 1]]
    header = "frame,point,x_um,y_um"
    fmt = ["%d", "%d", "%.6f", "%.6f"]
    if z_um is not None:
        cols.append(z_um[t_idx, p_idx])
        header += ",z_um"
        fmt.append("%.6f")
    if head_um is not None:
        cols += [head_um[t_idx, 0], head_um[t_idx, 1]]
        header += ",head_x_um,head_y_um"
        fmt += ["%.6f", "%.6f"]
    if fps is not None:
        cols.append(np.full(len(t_idx), float(fps)))
        header += ",fps"
        fmt.append("%.10g")
    table = np.column_stack(cols) if len(t_idx) else np.empty((0, len(cols)))
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(header + "\n")
        if z_um is None:
            np.savetxt(fh, table, fmt=fmt, delimiter=",")
        else:
            for row in table:
                fh.write(",".join("" if np.isnan(v) else f % v
                                  for f, v in zip(fmt, row, strict=True)) + "\n")


def _awkward_values(rng, n):
    """Values where fixed-point formatting goes wrong if done carelessly: ties and near
    ties at the sixth decimal, negative values rounding to zero, -0.0, large and tiny
    magnitudes, binary fractions."""
    base = rng.normal(0, 60, n)
    k = rng.integers(-10**9, 10**9, n)
    ties = (k + 0.5) / 1e6  # decimal ties (binary values just above or below)
    near = (k + 0.5 + rng.choice([-1e-4, 1e-4, -2e-3, 2e-3], n)) / 1e6
    special = np.array([0.0, -0.0, -1e-9, 1e-9, -4.9e-7, 5e-7, 4.999999e-7, 0.125, -0.375,
                        2.5e-6, 999999.9999995, -999999.9999995, 123456.0000005, 1e6, -1e6,
                        3e7, 1e-300, 0.1, 0.7, 1 / 3])
    vals = np.concatenate([base, ties, near, k / 1e6, special])
    return rng.permutation(vals)[:n] if len(vals) > n else vals


@pytest.mark.parametrize("with_z", [False, True])
def test_the_same_bytes_as_savetxt(tmp_path, with_z):
    rng = np.random.default_rng(7)
    n_t, n_p = 700, 23
    m = _awkward_values(rng, n_t * n_p * 2)[: n_t * n_p * 2].reshape(n_t, n_p, 2)
    m[rng.random((n_t, n_p)) < 0.2] = np.nan  # missing points
    m[5] = np.nan  # an untracked frame
    m[7, :, 0] = np.nan  # a half-missing point counts as missing
    head = rng.normal(40, 30, (n_t, 2))
    head[3] = np.nan  # a head not measured on a tracked frame: 'nan' (empty with z)
    head[9, 1] = -0.0
    z = rng.normal(0, 2, (n_t, n_p)) if with_z else None
    if with_z:
        z[rng.random((n_t, n_p)) < 0.3] = np.nan  # depth not measured: empty cell
    for kw in ({}, {"fps": 500}, {"fps": 312.5, "head_um": head},
               {"fps": 1 / 3, "head_um": head}):
        ref, new = tmp_path / "ref.csv", tmp_path / "new.csv"
        _reference_csv(ref, m, z_um=z, **kw)
        write_midline_csv(new, m, z_um=z, **kw)
        assert new.read_bytes() == ref.read_bytes(), kw


def test_blocks_do_not_change_the_text(tmp_path, monkeypatch):
    """Many small blocks (every frame boundary a block boundary) give the same file."""
    import flagella.io.midlines as mod

    rng = np.random.default_rng(3)
    m = rng.normal(0, 50, (97, 11, 2))
    m[rng.random((97, 11)) < 0.3] = np.nan
    one = write_midline_csv(tmp_path / "one.csv", m, fps=500).read_bytes()
    monkeypatch.setattr(mod, "_CSV_BLOCK_ROWS", 5)
    assert write_midline_csv(tmp_path / "many.csv", m, fps=500).read_bytes() == one


def test_read_back_gives_the_same_array(tmp_path):
    from flagella.synthetic import synthetic_recording

    syn = synthetic_recording(duration_s=0.2, tip_missing_max_points=3, seed=2)
    m = syn.recording.midlines_um
    new = write_midline_csv(tmp_path / "new.csv", m, fps=500, head_um=syn.head_um)
    _reference_csv(tmp_path / "ref.csv", m, fps=500, head_um=syn.head_um)
    a, b = read_recording(new), read_recording(tmp_path / "ref.csv")
    assert new.read_text().splitlines()[0] == "frame,point,x_um,y_um,head_x_um,head_y_um,fps"
    np.testing.assert_array_equal(a.midlines_um, b.midlines_um)
    np.testing.assert_array_equal(a.head_um, b.head_um)
    assert a.fps == b.fps == 500
    np.testing.assert_allclose(a.midlines_um, m, atol=5e-7, equal_nan=True)


def test_empty_midlines_write_the_header_only(tmp_path):
    m = np.full((4, 3, 2), np.nan)
    p = write_midline_csv(tmp_path / "e.csv", m, fps=500)
    _reference_csv(tmp_path / "r.csv", m, fps=500)
    assert p.read_bytes() == (tmp_path / "r.csv").read_bytes() == b"frame,point,x_um,y_um,fps\n"


def test_format_rows_integers_and_constants():
    v = np.array([0, 7, -3, 10, 99, 100, 123456789012, -1000])
    text = format_rows([(INT, v), (b"x", None), (FIXED6, v / 8)]).decode()
    assert text == "".join(f"{a:d},x,{a / 8:.6f}\n" for a in v.tolist())


def test_memory_does_not_grow_with_the_recording(tmp_path):
    """The writer's peak allocation (tracemalloc) beyond the midlines is the same for
    5,000 and 50,000 frames (np.savetxt's table grew by ~10 KB per frame)."""
    import tracemalloc

    peaks = []
    for n_t in (5000, 50000):
        m = np.random.default_rng(0).normal(0, 50, (n_t, 40, 2))
        tracemalloc.start()
        write_midline_csv(tmp_path / f"m{n_t}.csv", m, fps=500, head_um=m[:, 0])
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    assert peaks[1] < 1.5 * peaks[0]
    assert peaks[1] < 64 * 2**20  # the 50,000 frames' table alone would be 100 MB
