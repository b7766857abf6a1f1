"""Property tests of the readers: random bytes and random well-formed-but-wrong arrays are
either read into a valid Recording or refused with an InputError, never another exception
(derandomised, bounded numbers of examples)."""

from __future__ import annotations

import io
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from flagella.errors import InputError
from flagella.io.midlines import read_recording
from flagella.io.recording import Recording

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])
SUFFIXES = [".csv", ".xyz", ".npy", ".npz", ".nc"]


def _read(data: bytes, suffix: str):
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / f"f{suffix}"
        p.write_bytes(data)
        try:
            rec = read_recording(p, fps=500)
        except InputError as exc:
            assert p.name in str(exc) or "fps" in str(exc)
            return None
    _check_valid(rec)
    return rec


def _check_valid(rec: Recording) -> None:
    """What every Recording promises (the reader's contract), from first principles."""
    assert rec.fps is None or (np.isfinite(rec.fps) and rec.fps > 0)
    if rec.midlines_um is not None:
        m = rec.midlines_um
        assert m.dtype == float and m.ndim == 3 and m.shape[2] == 2
        assert not np.isinf(m).any() and (np.abs(np.nan_to_num(m)) <= 1e6).all()
    else:
        c = rec.curvature_per_um
        assert c.dtype == float and c.ndim == 2 and np.isfinite(c).all()
    if rec.head_um is not None:
        assert rec.head_um.shape == (rec.n_frames, 2)
    if rec.tether_um is not None:
        assert rec.tether_um.shape == (2,)


@SETTINGS
@given(data=st.binary(max_size=600), suffix=st.sampled_from(SUFFIXES))
def test_random_bytes_are_read_or_refused(data, suffix):
    _read(data, suffix)


_CSV_CELL = st.one_of(st.integers(-3, 12).map(str), st.floats(allow_nan=True).map(repr),
                      st.sampled_from(["", "nan", "inf", "-inf", "1e30", "1e400", "x", "1e9",
                                       "0.5", " 3 "]))


@SETTINGS
@given(rows=st.lists(st.lists(_CSV_CELL, min_size=3, max_size=6), min_size=0, max_size=12),
       header=st.sampled_from(["frame,point,x_um,y_um", "frame,point,x_um,y_um,fps",
                               "frame,point,x_um,y_um,head_x_um,head_y_um", "a,b,c"]),
       comment=st.sampled_from(["", "# fps=500\n", "# fps=abc\n", "# fps=0\n"]))
def test_csv_like_text_is_read_or_refused(rows, header, comment):
    text = comment + header + "\n" + "".join(",".join(r) + "\n" for r in rows)
    rec = _read(text.encode(), ".csv")
    if rec is not None:  # every value read is one of the file's rows
        assert rec.n_frames <= 13


@SETTINGS
@given(counts=st.lists(st.integers(-5, 6), min_size=1, max_size=4),
       coords=st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32), min_size=1,
                       max_size=30))
def test_xyz_like_text_is_read_or_refused(counts, coords):
    lines, k = [], 0
    for n in counts:
        lines += [str(n), "comment"]
        for _ in range(max(n, 0)):
            x, y = coords[k % len(coords)], coords[(k + 1) % len(coords)]
            k += 2
            lines.append(f"p {x!r} {y!r} 0")
    _read(("\n".join(lines) + "\n").encode(), ".xyz")


_DTYPES = st.sampled_from([np.float64, np.float32, np.int16, np.complex128, np.bool_, "U3",
                           np.uint8])


@SETTINGS
@given(arr=hnp.arrays(dtype=_DTYPES, shape=hnp.array_shapes(min_dims=0, max_dims=4,
                                                                 max_side=6)))
def test_wrong_arrays_in_npy_are_read_or_refused(arr):
    buf = io.BytesIO()
    np.save(buf, arr)
    rec = _read(buf.getvalue(), ".npy")
    if rec is not None:
        assert arr.dtype.kind in "fiu" and arr.ndim in (2, 3)


@SETTINGS
@given(mid=hnp.arrays(np.float64, hnp.array_shapes(min_dims=1, max_dims=3, max_side=5)),
       fps=st.one_of(st.none(), st.floats(allow_nan=True), st.just("fast"),
                     st.lists(st.floats(0, 1e3), max_size=3)),
       head=st.one_of(st.none(), hnp.arrays(np.float64, hnp.array_shapes(max_dims=2,
                                                                          max_side=5))),
       tether=st.one_of(st.none(), hnp.arrays(np.float64, hnp.array_shapes(max_dims=2,
                                                                            max_side=3))))
def test_wrong_npz_contents_are_read_or_refused(mid, fps, head, tether):
    parts = {"midlines_um": mid}
    for k, v in (("fps", fps), ("head_um", head), ("tether_um", tether)):
        if v is not None:
            parts[k] = np.asarray(v)
    buf = io.BytesIO()
    np.savez(buf, **parts)
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "f.npz"
        p.write_bytes(buf.getvalue())
        try:
            rec = read_recording(p)
        except InputError:
            return
    _check_valid(rec)


_TIFF_HEAD = [b"", b"II*\x00", b"MM\x00*", b"II*\x00\x08\x00\x00\x00"]


@settings(max_examples=40, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(head=st.sampled_from(_TIFF_HEAD), data=st.binary(max_size=400),
       suffix=st.sampled_from([".tif", ".avi", ".png"]))
def test_random_bytes_as_a_video_are_opened_or_refused(head, data, suffix):
    """A damaged recording is an InputError naming it, or a source whose frames read or fail
    with an InputError."""
    from flagella.io.video import open_video

    with tempfile.TemporaryDirectory() as d:
        if suffix == ".png":  # a folder of images
            p = Path(d) / "frames"
            p.mkdir()
            (p / "000.png").write_bytes(head + data)
            (p / "001.png").write_bytes(data + head)
        else:
            p = Path(d) / f"v{suffix}"
            p.write_bytes(head + data)
        try:
            with open_video(p) as src:
                for i in range(min(len(src), 3)):
                    frame = src.read(i)
                    assert frame.ndim == 2
        except InputError as exc:
            assert p.name in str(exc)
