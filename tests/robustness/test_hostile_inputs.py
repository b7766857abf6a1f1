"""A catalogue of hostile inputs and options against every sub-command.

Every case must end with exit code 2, a one-paragraph message on stderr that names the file,
frame or option at fault, no Python traceback, and nothing left behind (no new file or folder,
hidden staging folders and temporary files included). Cases run in-process through
``flagella.cli.main.main`` on small inputs written into ``tmp_path``.

Classes (issue 11): sizes taken from files or options without a bound, output paths, values
not validated, wrong input that used to be accepted silently, misleading messages.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest

from flagella.cli.main import main
from flagella.io.midlines import write_midline_csv
from flagella.synthetic import SyntheticBeat, synthetic_recording

REFUSED = "tcp://127.0.0.1:1"  # nothing listens on port 1: the connection is refused at once


# ------------------------------------------------------------------------------ fixtures
@pytest.fixture(autouse=True)
def _work_in_tmp_path(tmp_path, monkeypatch):
    """Run every case in its tmp_path, so that a file written into the working folder (an
    empty --out, say) counts as left behind."""
    monkeypatch.chdir(tmp_path)


@pytest.fixture(scope="module")
def good(tmp_path_factory, small_synthetic, small_cell_csv):
    """Small valid inputs shared by the option cases (outside each case's tmp_path)."""
    d = tmp_path_factory.mktemp("good")
    syn, csv = small_synthetic, small_cell_csv
    kymo = d / "kymo.npy"
    t = np.arange(600) / 500
    s = np.arange(30) * 0.9
    np.save(kymo, 0.1 * np.cos(2 * np.pi * 20 * t[:, None] - s[None, :] / 7))
    (d / "params.toml").write_text("[tracking]\n")
    (d / "afile").write_text("x")
    return {"csv": csv, "kymo": kymo, "dir": d, "syn": syn, "file": d / "afile"}


def _snapshot(root: Path) -> set[str]:
    return {p.relative_to(root).as_posix() for p in root.rglob("*")}


def run_case(tmp_path, capsys, argv: list[str], must_name: list[str]) -> str:
    """Run ``argv``; check exit 2, the message, no traceback, nothing new under tmp_path."""
    before = _snapshot(tmp_path)
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:  # a usage error found by argparse
        rc = exc.code
    cap = capsys.readouterr()
    err = cap.err
    assert rc == 2, f"exit {rc}, stderr: {err[-2000:]}\nstdout: {cap.out[-500:]}"
    assert "Traceback" not in err, err
    assert "error:" in err, err
    low = err.lower()
    for word in must_name:
        assert str(word).lower() in low, f"{word!r} not named in: {err}"
    after = _snapshot(tmp_path)
    assert after == before, f"left behind: {sorted(after - before)}"
    return err


# ------------------------------------------------------------------- midline CSV files
HEAD = "frame,point,x_um,y_um\n"


def _rows(n_t=3, n_p=3):
    return "".join(f"{t},{i},{i * 0.9:.2f},{0.1 * t:.2f}\n" for t in range(n_t)
                   for i in range(n_p))


CSV_CASES = {
    "missing-columns": ("frame,point,x\n0,0,1\n", ["missing column"]),
    "header-only": (HEAD, ["no rows"]),
    "empty-file": ("", ["not a readable csv"]),
    "x-nan": (HEAD + "0,0,nan,1\n0,1,1,1\n", ["row 2", "x_um"]),
    "x-text": (HEAD + "0,0,abc,1\n0,1,1,1\n", ["row 2", "x_um"]),
    "y-inf": (HEAD + "0,0,1,inf\n0,1,1,1\n", ["row 2", "y_um"]),
    "x-1e30": (HEAD + "0,0,1e30,1\n0,1,1,1\n", ["row 2", "x_um", "beyond"]),
    "y-neg-1e300": (HEAD + "0,0,1,-1e300\n0,1,1,1\n", ["row 2", "y_um"]),
    "x-1e400-overflows": (HEAD + "0,0,1e400,1\n0,1,1,1\n", ["row 2", "x_um"]),
    "frame-1e9": (HEAD + "0,0,1,1\n1000000000,1,2,2\n", ["frame indices", "memory"]),
    "frame-1e15": (HEAD + "0,0,1,1\n1000000000000000,1,2,2\n", ["frame indices", "memory"]),
    "point-1e7": (HEAD + "0,0,1,1\n0,10000000,2,2\n", ["point indices", "memory"]),
    "frame-and-point-1e5": (HEAD + "0,0,1,1\n100000,100000,2,2\n", ["memory"]),
    "frame-1e300": (HEAD + "0,0,1,1\n1e300,1,2,2\n", ["memory"]),
    "frame-negative": (HEAD + "-1,0,1,1\n0,1,1,1\n", ["row 2", "non-negative"]),
    "point-negative": (HEAD + "0,-1,1,1\n0,1,1,1\n", ["row 2", "non-negative"]),
    "frame-fraction": (HEAD + "0.5,0,1,1\n0,1,1,1\n", ["row 2", "integers"]),
    "point-fraction": (HEAD + "0,1.5,1,1\n0,1,1,1\n", ["row 2", "integers"]),
    "frame-text": (HEAD + "a,0,1,1\n0,1,1,1\n", ["row 2", "frame"]),
    "frame-nan": (HEAD + "nan,0,1,1\n", ["row 2", "frame"]),
    "duplicate-point-differs": (HEAD + _rows() + "1,1,5.0,5.0\n", ["frame 1", "point 1",
                                                                  "twice"]),
    "duplicate-frame-differs": (HEAD + _rows() + "".join(
        f"2,{i},{i * 0.7:.2f},3\n" for i in range(3)), ["frame 2", "twice"]),
    "fps-column-negative": ("frame,point,x_um,y_um,fps\n0,0,1,1,-5\n0,1,2,1,-5\n",
                            ["fps", "row 2"]),
    "fps-column-changes": ("frame,point,x_um,y_um,fps\n0,0,1,1,500\n0,1,2,1,250\n",
                           ["fps", "row 3"]),
    "fps-column-text": ("frame,point,x_um,y_um,fps\n0,0,1,1,fast\n0,1,2,1,fast\n", ["fps"]),
    "fps-comment-text": ("# fps=fast\n" + HEAD + _rows(), ["fps"]),
    "fps-comment-zero": ("# fps=0\n" + HEAD + _rows(), ["fps"]),
    "fps-comment-nan": ("# fps=nan\n" + HEAD + _rows(), ["fps"]),
    "fps-comment-inf": ("# fps=inf\n" + HEAD + _rows(), ["fps"]),
    "no-fps-at-all": (HEAD + _rows(), ["frame rate"]),
    "head-1e30": ("frame,point,x_um,y_um,head_x_um,head_y_um\n0,0,1,1,1e30,0\n"
                  "0,1,2,1,1e30,0\n", ["head", "row 2"]),
    "ragged-rows": (HEAD + "0,0,1\n0,1,1,1,1,1,1\n", ["bad.csv"]),
}


@pytest.mark.parametrize("case", sorted(CSV_CASES))
def test_midline_csv(case, tmp_path, capsys):
    text, words = CSV_CASES[case]
    p = tmp_path / "bad.csv"
    p.write_text(text)
    run_case(tmp_path, capsys, ["analyze", p, "--out", tmp_path / "out", "--quiet"],
             ["bad.csv", *words])


@pytest.mark.parametrize("case", ["binary", "utf16", "nul-bytes"])
def test_midline_csv_not_text(case, tmp_path, capsys):
    p = tmp_path / "bad.csv"
    data = {"binary": bytes(range(256)) * 4, "utf16": HEAD.encode("utf-16"),
            "nul-bytes": b"\x00" * 100}[case]
    p.write_bytes(data)
    run_case(tmp_path, capsys, ["analyze", p, "--out", tmp_path / "out", "--quiet"],
             ["bad.csv"])


# --------------------------------------------------------------------------- XYZ files
def _xyz_frame(n=3, x=1.0):
    return f"{n}\ncomment\n" + "".join(f"p{i} {x + i} {i} 0\n" for i in range(n))


XYZ_CASES = {
    "negative-count": ("-3\ncomment\n" + "p 1 1 0\n" * 3, ["line 1", "point count"]),
    "huge-count": ("1000000000\ncomment\np 1 1 0\n", ["truncated", "frame 0"]),
    "count-text": ("three\ncomment\np 1 1 0\n", ["line 1", "point count"]),
    "count-float": ("2.5\ncomment\np 1 1 0\np 2 2 0\n", ["line 1", "point count"]),
    "truncated-second-frame": (_xyz_frame() + "3\ncomment\np 1 1 0\n", ["truncated",
                                                                      "frame 1"]),
    "coordinate-text": ("2\nc\np0 a 1 0\np1 1 1 0\n", ["line 3", "frame 0", "point 0"]),
    "coordinate-missing": ("2\nc\np0 1\np1 1 1 0\n", ["line 3", "point 0"]),
    "coordinate-1e30": ("2\nc\np0 1e30 1 0\np1 1 1 0\n", ["line 3", "beyond"]),
    "coordinate-inf": ("2\nc\np0 inf 1 0\np1 1 1 0\n", ["line 3", "frame 0"]),
    "coordinate-nan": ("2\nc\np0 nan 1 0\np1 1 1 0\n", ["line 3", "frame 0"]),
    "all-zero": ("2\nc\np0 0 0 0\np1 0 0 0\n", ["untracked"]),
    "empty": ("\n\n", ["no frames"]),
}


@pytest.mark.parametrize("case", sorted(XYZ_CASES))
def test_xyz(case, tmp_path, capsys):
    text, words = XYZ_CASES[case]
    p = tmp_path / "bad.xyz"
    p.write_text(text)
    run_case(tmp_path, capsys, ["analyze", p, "--out", tmp_path / "out", "--quiet",
                                "--fps", "500"], ["bad.xyz", *words])


def test_xyz_binary(tmp_path, capsys):
    p = tmp_path / "bad.xyz"
    p.write_bytes(b"\xff\xfe\x00\x81" * 50)
    run_case(tmp_path, capsys, ["analyze", p, "--out", tmp_path / "out", "--quiet"],
             ["bad.xyz", "text"])


# ------------------------------------------------------------------------ NumPy files
def _npz_bytes(**arrays) -> bytes:
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _mid(t=20, n=10):
    m = np.zeros((t, n, 2))
    m[..., 0] = np.arange(n) * 0.9
    m[..., 1] = np.sin(np.arange(t))[:, None] * np.arange(n) * 0.05
    return m


def _npy_with_header(shape, payload=b"\x00" * 64) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": "<f8", "fortran_order": False, "shape": shape})
    return buf.getvalue() + payload


def _object_npy() -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.array([{"a": 1}, None], dtype=object), allow_pickle=True)
    return buf.getvalue()


def _object_npz() -> bytes:
    buf = io.BytesIO()
    np.savez(buf, midlines_um=np.array([{"a": 1}], dtype=object))
    return buf.getvalue()


def _kymo(t=600, n=30, scale=1.0):
    tt = np.arange(t) / 500
    return scale * 0.1 * np.cos(2 * np.pi * 20 * tt[:, None] - np.arange(n)[None, :] / 7)


NPY_CASES = {  # name -> (suffix, bytes or array factory, words)
    "object-npy": (".npy", _object_npy, ["not a readable numpy"]),
    "object-npz": (".npz", _object_npz, ["midlines_um", "cannot be read"]),
    "complex-npy": (".npy", lambda: _mid().astype(complex) + 1j, ["complex"]),
    "complex-kymograph": (".npy", lambda: _kymo() * (1 + 1j), ["complex"]),
    "string-npy": (".npy", lambda: np.array(["a", "b"]), ["non-numeric"]),
    "bool-npy": (".npy", lambda: np.ones((10, 10), bool), ["non-numeric"]),
    "1d-npy": (".npy", lambda: np.arange(10.0), ["shape (10,)"]),
    "4d-npy": (".npy", lambda: np.zeros((2, 2, 2, 2)), ["shape (2, 2, 2, 2)"]),
    "midlines-xyz3": (".npy", lambda: np.zeros((5, 4, 3, 1)), ["shape"]),
    "inf-midlines": (".npy", lambda: np.where(np.arange(2)[None, None, :] == 0,
                                              np.inf, _mid()), ["frame 0", "infinite"]),
    "1e30-midlines": (".npy", lambda: _mid() * 1e30 + 1e30, ["frame 0", "beyond"]),
    "constant-kymograph": (".npy", lambda: np.full((600, 30), 0.1), ["does not change",
                                                                    "no beat"]),
    "zero-kymograph": (".npy", lambda: np.zeros((600, 30)), ["no beat"]),
    # one column: refused when read, before any analysis (it failed after the theory step)
    "one-column-kymograph": (".npy", lambda: _kymo(n=1), ["at least 2 columns", "(600, 1)"]),
    "kymograph-x1e30": (".npy", lambda: _kymo(scale=1e30), ["frame 0", "1/µm"]),
    "kymograph-nan": (".npy", lambda: np.where(np.arange(600)[:, None] == 7, np.nan,
                                               _kymo()), ["frame 7"]),
    "npy-huge-header": (".npy", lambda: _npy_with_header((10**9, 10**6)), ["memory"]),
    "npy-header-overflows": (".npy", lambda: _npy_with_header((2**40, 2**40, 2)),
                             ["memory"]),
    "npy-truncated": (".npy", lambda: _npy_with_header((600, 30)), ["truncated"]),
    "npy-garbage": (".npy", lambda: b"not numpy at all" * 10, ["not a readable numpy"]),
    "npy-empty": (".npy", lambda: b"", ["not a readable numpy"]),
    "npz-garbage": (".npz", lambda: b"PK\x03\x04garbage" * 10, ["not a readable numpy"]),
    "npz-fps-array": (".npz", lambda: _npz_bytes(midlines_um=_mid(), fps=np.array([1, 2])),
                      ["fps", "shape (2,)"]),
    "npz-fps-string": (".npz", lambda: _npz_bytes(midlines_um=_mid(), fps=np.array("fast")),
                       ["fps", "real number"]),
    "npz-fps-complex": (".npz", lambda: _npz_bytes(midlines_um=_mid(), fps=np.array(1j)),
                        ["fps"]),
    "npz-fps-negative": (".npz", lambda: _npz_bytes(midlines_um=_mid(), fps=-500.0),
                         ["fps"]),
    "npz-head-wrong-shape": (".npz", lambda: _npz_bytes(midlines_um=_mid(), fps=500.0,
                                                        head_um=np.zeros((3, 2))),
                             ["head_um", "shape"]),
    "npz-head-1d": (".npz", lambda: _npz_bytes(midlines_um=_mid(), fps=500.0,
                                               head_um=np.zeros(20)), ["head_um", "shape"]),
    "npz-tether-wrong-shape": (".npz", lambda: _npz_bytes(midlines_um=_mid(), fps=500.0,
                                                          tether_um=np.zeros(3)),
                               ["tether_um", "shape"]),
    "npz-tether-string": (".npz", lambda: _npz_bytes(midlines_um=_mid(), fps=500.0,
                                                     tether_um=np.array(["a", "b"])),
                          ["tether_um"]),
    "npz-tether-inf": (".npz", lambda: _npz_bytes(midlines_um=_mid(), fps=500.0,
                                                  tether_um=np.array([np.inf, 0])),
                       ["tether_um"]),
    "npz-no-known-key": (".npz", lambda: _npz_bytes(a=_mid(), b=_mid()), ["midlines_um"]),
    "npz-complex-kymograph": (".npz", lambda: _npz_bytes(curvature_per_um=_kymo() * 1j,
                                                         fps=500.0), ["complex"]),
}


@pytest.mark.parametrize("case", sorted(NPY_CASES))
def test_numpy_files(case, tmp_path, capsys):
    suffix, make, words = NPY_CASES[case]
    p = tmp_path / f"bad{suffix}"
    obj = make()
    if isinstance(obj, bytes):
        p.write_bytes(obj)
    else:
        np.save(p, obj)
    run_case(tmp_path, capsys, ["analyze", p, "--out", tmp_path / "out", "--quiet",
                                "--fps", "500"], [p.name, *words])


# ----------------------------------------------------------------- results files (.nc)
def _hdf5_without_flagella_vars(p: Path) -> None:
    import h5py

    with h5py.File(p, "w") as f:
        f["x"] = np.arange(3)


NC_CASES = {
    "random-bytes": lambda p: p.write_bytes(np.random.default_rng(0).bytes(4096)),
    "text": lambda p: p.write_text("hello"),
    "empty": lambda p: p.write_bytes(b""),
    "hdf5-foreign": _hdf5_without_flagella_vars,
    "hdf5-magic-then-garbage": lambda p: p.write_bytes(b"\x89HDF\r\n\x1a\n" + b"\x00" * 600),
}


@pytest.mark.parametrize("case", sorted(NC_CASES))
def test_results_files(case, tmp_path, capsys):
    p = tmp_path / "results.nc"
    NC_CASES[case](p)
    run_case(tmp_path, capsys, ["analyze", p, "--out", tmp_path / "out", "--quiet"],
             ["results.nc"])


def test_truncated_results_file(good, tmp_path_factory, tmp_path, capsys):
    d = tmp_path_factory.mktemp("nc")
    assert main(["analyze", str(good["csv"]), "--out", str(d), "--quiet", "--no-report",
                 "--no-theory"]) == 0
    capsys.readouterr()
    data = (d / "results.nc").read_bytes()
    p = tmp_path / "results.nc"
    p.write_bytes(data[: len(data) // 3])
    run_case(tmp_path, capsys, ["analyze", p, "--out", tmp_path / "out", "--quiet"],
             ["results.nc"])


# ----------------------------------------------------------------- other input classes
def test_unknown_suffix(tmp_path, capsys):
    p = tmp_path / "cell.doc"
    p.write_text("x")
    run_case(tmp_path, capsys, ["analyze", p, "--out", tmp_path / "o"], ["cell.doc",
                                                                          "unknown"])


def test_missing_input(tmp_path, capsys):
    run_case(tmp_path, capsys, ["analyze", tmp_path / "nope.csv", "--out", tmp_path / "o"],
             ["nope.csv", "no such file"])


def test_folder_without_images(tmp_path, capsys):
    (tmp_path / "folder").mkdir()
    run_case(tmp_path, capsys, ["analyze", tmp_path / "folder", "--out", tmp_path / "o"],
             ["folder"])


@pytest.fixture(scope="module")
def tiff_bytes():
    """A small ImageJ TIFF (20 frames) written by the package's own microscope."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tracking"))
    from tracking_truth import FPS, PIXEL_UM, make_movie

    from flagella.synthetic.microscope import write_tiff

    movie = make_movie(0.04, seed=3)
    buf = Path(__import__("tempfile").mkdtemp()) / "m.tif"
    write_tiff(buf, movie.frames, pixel_size_um=PIXEL_UM, fps=FPS)
    data = buf.read_bytes()
    buf.unlink()
    buf.parent.rmdir()
    return data


VIDEO_CASES = {
    "tiff-truncated-2/3": (".tif", lambda b: b[: len(b) * 2 // 3], ["truncated"]),
    "tiff-truncated-1/10": (".tif", lambda b: b[: len(b) // 10], ["truncated"]),
    "tiff-header-only": (".tif", lambda b: b[:8], ["cell.tif"]),
    "tiff-garbage": (".tif", lambda b: b"II*\x00" + b"\xff" * 100, ["not a readable tiff"]),
    "tiff-empty": (".tif", lambda b: b"", ["cell.tif"]),
    "avi-garbage": (".avi", lambda b: b"RIFF" + b"\x00" * 200, ["cell.avi"]),
    "mp4-empty": (".mp4", lambda b: b"", ["cell.mp4"]),
}


@pytest.mark.parametrize("command", ["analyze", "track"])
@pytest.mark.parametrize("case", sorted(VIDEO_CASES))
def test_videos(case, command, tiff_bytes, tmp_path, capsys):
    suffix, cut, words = VIDEO_CASES[case]
    p = tmp_path / f"cell{suffix}"
    p.write_bytes(cut(tiff_bytes))
    run_case(tmp_path, capsys, [command, p, "--out", tmp_path / "o", "--quiet"], words)


# -------------------------------------------------- wrong input that was accepted silently
def _random_chains(t=1000, n=45, seed=1):
    """Every frame an independent random-walk chain: no beat at all."""
    rng = np.random.default_rng(seed)
    ang = np.cumsum(rng.normal(0, 0.3, (t, n)), axis=1)
    steps = 0.9 * np.stack([np.cos(ang), np.sin(ang)], axis=-1)
    first = rng.normal(0, 0.1, (t, 1, 2))  # tracking jitter of the first point
    return np.concatenate([first, first + np.cumsum(steps, axis=1)], axis=1) + [5, 0]


def _slow_walk(t=1000, seed=2):
    """A midline whose shape drifts as a smooth random walk in time: no beat."""
    rng = np.random.default_rng(seed)
    base = synthetic_recording(SyntheticBeat(), duration_s=0.01).recording.midlines_um[0]
    knots = np.cumsum(rng.normal(0, 0.05, (t, 6, 2)), axis=0)
    x, xs = np.linspace(0, 1, base.shape[0]), np.linspace(0, 1, 6)
    walk = np.stack([np.stack([np.interp(x, xs, knots[i, :, d]) for d in range(2)], -1)
                     for i in range(t)])
    walk[:, 0] = 0
    return base + walk


def _frozen(t=1000):
    base = synthetic_recording(SyntheticBeat(), duration_s=0.01).recording.midlines_um[0]
    return np.repeat(base[None], t, axis=0)


def _free_swimmer():
    """A beating cell whose whole body travels around a 60 µm circle (not tethered)."""
    syn = synthetic_recording(SyntheticBeat(rotation_hz=0.0), duration_s=1.2)
    m = syn.recording.midlines_um
    t = np.arange(m.shape[0]) / 500
    path = 60 * np.stack([np.cos(2 * np.pi * 0.4 * t), np.sin(2 * np.pi * 0.4 * t)], -1)
    return m + path[:, None, :], syn.head_um + path


SILENT_CASES = {
    "random-chains": (lambda: (_random_chains(), None), [], ["not a beat"]),
    "slow-random-walk": (lambda: (_slow_walk(), None), [], ["beat"]),
    "frozen-cell": (lambda: (_frozen(), None), [], ["do not change", "no beat"]),
    "free-swimmer": (_free_swimmer, [], ["not a tethered cell", "--free-swimmer"]),
    "s0-beyond": (None, ["--s0-um", "15", "500"], ["--s0-um", "500", "beyond"]),
    "reference-s0-beyond": (None, ["--reference-s0-um", "80"], ["--reference-s0-um",
                                                                "80"]),
    "s0-all-beyond": (None, ["--s0-um", "300", "400"], ["--s0-um", "beyond"]),
}


@pytest.mark.parametrize("case", sorted(SILENT_CASES))
def test_wrong_input_no_longer_accepted(case, good, tmp_path, capsys):
    make, extra, words = SILENT_CASES[case]
    if make is None:
        p = good["csv"]
    else:
        m, head = make()
        p = write_midline_csv(tmp_path / "bad.csv", m, fps=500, head_um=head)
    run_case(tmp_path, capsys, ["analyze", p, "--out", tmp_path / "o", "--quiet",
                                "--no-theory", *extra], words)


def test_free_swimmer_is_analysed_on_request_and_says_so(tmp_path, capsys):
    m, head = _free_swimmer()
    p = write_midline_csv(tmp_path / "free.csv", m, fps=500, head_um=head)
    assert main(["analyze", str(p), "--out", str(tmp_path / "o"), "--quiet", "--no-report",
                 "--no-theory", "--free-swimmer"]) == 0
    assert "NOT A TETHERED CELL" in capsys.readouterr().err
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["checks"]["tethered"] is False
    assert s["checks"]["first_point_to_tether_um"] > 40  # the 60 µm circle, not a neck
    assert any("NOT A TETHERED CELL" in w for w in s["warnings"])


# --------------------------------------------------------------------- analyze options
def _out_cases(good):
    return {
        "out-empty": (["--out", ""], ["--out", "empty"]),
        "out-is-file": (["--out", good["file"]], ["--out", "existing file"]),
        "out-under-file": (["--out", good["file"] / "sub"], ["--out", "under"]),
        "out-deep-under-file": (["--out", good["file"] / "a" / "b"], ["--out", "under"]),
        "out-unwritable": (["--out", "/sys/flagella-out"], ["--out", "cannot write"]),
        "out-in-proc": (["--out", "/proc/self/flagella"], ["--out", "cannot write"]),
    }


OUT_NAMES = ["out-empty", "out-is-file", "out-under-file", "out-deep-under-file",
             "out-unwritable", "out-in-proc"]

ANALYZE_OPTIONS = {
    "kymograph-ds-0": (["--kymograph-ds-um", "0"], ["--kymograph-ds-um"]),
    "kymograph-ds-neg": (["--kymograph-ds-um", "-0.9"], ["--kymograph-ds-um"]),
    "kymograph-ds-nan": (["--kymograph-ds-um", "nan"], ["--kymograph-ds-um"]),
    "tether-nan": (["--tether", "nan,nan"], ["--tether"]),
    "tether-inf": (["--tether", "inf,0"], ["--tether"]),
    "tether-one-number": (["--tether", "1"], ["--tether"]),
    "tether-three-numbers": (["--tether", "1,2,3"], ["--tether"]),
    "tether-text": (["--tether", "a,b"], ["--tether"]),
    "fps-zero": (["--fps", "0"], ["--fps"]),
    "fps-negative": (["--fps", "-500"], ["--fps"]),
    "fps-nan": (["--fps", "nan"], ["--fps"]),
    "fps-inf": (["--fps", "inf"], ["--fps"]),
    "ds-zero": (["--ds-um", "0"], ["--ds-um"]),
    "ds-1e-6-unbounded-memory": (["--ds-um", "1e-6"], ["--ds-um"]),
    "ds-1e-3-too-many-points": (["--ds-um", "1e-3"], ["--ds-um", "points"]),
    "ds-1e9": (["--ds-um", "1e9"], ["--ds-um"]),
    "kymograph-ds-1e-300": (["--kymograph-ds-um", "1e-300"], ["--kymograph-ds-um"]),
    "rotation-sigma-1e9": (["--rotation-sigma-s", "1e9"], ["--rotation-sigma-s"]),
    "window-1e11": (["--window-frames", "100000000000"], ["window"]),
    "stimulus-beyond": (["--stimulus-s", "1e9"], ["stimulus"]),
    "ds-nan": (["--ds-um", "nan"], ["--ds-um"]),
    "window-zero": (["--window-frames", "0"], ["--window-frames"]),
    "window-negative": (["--window-frames", "-250"], ["--window-frames"]),
    "hop-zero": (["--hop-frames", "0"], ["--hop-frames"]),
    "rotation-sigma-zero": (["--rotation-sigma-s", "0"], ["--rotation-sigma-s"]),
    "rotation-sigma-inf": (["--rotation-sigma-s", "inf"], ["--rotation-sigma-s"]),
    "pixel-size-zero": (["--pixel-size-um", "0"], ["--pixel-size-um"]),
    "stimulus-nan": (["--stimulus-s", "nan"], ["--stimulus-s"]),
    "s0-negative": (["--s0-um", "-5"], ["--s0-um"]),
    "s0-nan": (["--s0-um", "nan"], ["--s0-um"]),
    "reference-s0-inf": (["--reference-s0-um", "inf"], ["--reference-s0-um"]),
    "workers-minus-one": (["--workers", "-1"], ["--workers"]),
    "workers-zero": (["--workers", "0"], ["--workers"]),
    "flip-sign-on-midlines": (["--flip-sign"], ["--flip-sign"]),
    "beat-range-one-number": (["--beat-range-hz", "10"], ["--beat-range-hz", "LO,HI"]),
    "beat-range-reversed": (["--beat-range-hz", "40,10"], ["--beat-range-hz", "LO < HI"]),
    "beat-range-nan": (["--beat-range-hz", "nan,40"], ["--beat-range-hz"]),
    "beat-range-zero": (["--beat-range-hz", "0,40"], ["--beat-range-hz"]),
    "beat-range-words": (["--beat-range-hz", "low,high"], ["--beat-range-hz"]),
}


@pytest.mark.parametrize("case", OUT_NAMES)
def test_analyze_output_folder(case, good, tmp_path, capsys):
    argv, words = _out_cases(good)[case]
    run_case(tmp_path, capsys, ["analyze", good["csv"], "--quiet", *argv], words)


@pytest.mark.parametrize("case", sorted(ANALYZE_OPTIONS))
def test_analyze_options(case, good, tmp_path, capsys):
    argv, words = ANALYZE_OPTIONS[case]
    run_case(tmp_path, capsys, ["analyze", good["csv"], "--out", tmp_path / "o", "--quiet",
                                *argv], words)


@pytest.mark.parametrize("case", ["kymograph-ds-0", "kymograph-ds-nan", "fps-zero",
                                  "kymograph-ds-1e-300"])
def test_analyze_kymograph_options(case, good, tmp_path, capsys):
    argv, words = ANALYZE_OPTIONS[case]
    run_case(tmp_path, capsys, ["analyze", good["kymo"], "--out", tmp_path / "o", "--quiet",
                                "--fps", "500", *argv], words)


BATCH_OPTIONS = {
    "workers-minus-one": (["--workers", "-1"], ["--workers"]),
    "workers-zero": (["--workers", "0"], ["--workers"]),
    "scheduler-refused": (["--scheduler", REFUSED], ["--scheduler", "127.0.0.1:1"]),
    "scheduler-malformed": (["--scheduler", "not an address"], ["--scheduler"]),
    "scheduler-http": (["--scheduler", "http://127.0.0.1:1"], ["--scheduler"]),
    "scheduler-no-port": (["--scheduler", "tcp://127.0.0.1"], ["--scheduler"]),
    "out-is-file": None,
    "out-under-file": None,
}


@pytest.mark.parametrize("case", sorted(BATCH_OPTIONS))
def test_analyze_batch_options(case, good, tmp_path, capsys):
    spec = BATCH_OPTIONS[case]
    argv, words = spec if spec is not None else _out_cases(good)[case]
    if spec is not None:
        argv = ["--out", tmp_path / "o", *argv]
    run_case(tmp_path, capsys, ["analyze", good["csv"], good["kymo"], "--fps", "500",
                                "--quiet", *argv], words)


# ------------------------------------------------------------------------------ track
def _track_options(good):
    d = good["dir"]
    (d / "bad.toml").write_text("this is = = not toml")
    (d / "unknown.toml").write_text("[tracking]\nno_such_parameter = 3\n")
    (d / "wrongtype.toml").write_text("tracking = 3\n")
    return {
        "params-missing": (["--params", d / "nope.toml"], ["--params", "no such file"]),
        "params-folder": (["--params", d], ["--params", "folder"]),
        "params-bad-toml": (["--params", d / "bad.toml"], ["--params", "toml"]),
        "params-unknown-key": (["--params", d / "unknown.toml"], ["no_such_parameter"]),
        "params-not-a-table": (["--params", d / "wrongtype.toml"], ["--params"]),
        "workers-minus-one": (["--workers", "-1"], ["--workers"]),
        "workers-zero": (["--workers", "0"], ["--workers"]),
        "pixel-size-zero": (["--pixel-size-um", "0"], ["--pixel-size-um"]),
        "pixel-size-nan": (["--pixel-size-um", "nan"], ["--pixel-size-um"]),
        "fps-negative": (["--fps", "-1"], ["--fps"]),
        "tether-nan": (["--tether", "nan,nan"], ["--tether"]),
    }


TRACK_NAMES = ["params-missing", "params-folder", "params-bad-toml", "params-unknown-key",
               "params-not-a-table", "workers-minus-one", "workers-zero", "pixel-size-zero",
               "pixel-size-nan", "fps-negative", "tether-nan"]


@pytest.mark.parametrize("case", TRACK_NAMES)
def test_track_options(case, good, tiff_bytes, tmp_path_factory, tmp_path, capsys):
    video = tmp_path_factory.mktemp("v") / "cell.tif"
    video.write_bytes(tiff_bytes)
    argv, words = _track_options(good)[case]
    run_case(tmp_path, capsys, ["track", video, "--out", tmp_path / "o", "--quiet", *argv],
             words)


@pytest.mark.parametrize("case", OUT_NAMES)
def test_track_output_folder(case, good, tiff_bytes, tmp_path_factory, tmp_path, capsys):
    video = tmp_path_factory.mktemp("v") / "cell.tif"
    video.write_bytes(tiff_bytes)
    argv, words = _out_cases(good)[case]
    run_case(tmp_path, capsys, ["track", video, "--quiet", *argv], words)


def test_track_missing_video(tmp_path, capsys):
    run_case(tmp_path, capsys, ["track", tmp_path / "none.tif", "--out", tmp_path / "o"],
             ["none.tif"])


# --------------------------------------------------------------------------- simulate
SIMULATE_OPTIONS = {
    "duration-1e9": (["--duration-s", "1e9"], ["--duration-s", "beats"]),
    "duration-1e300": (["--duration-s", "1e300"], ["--duration-s"]),
    "duration-negative": (["--duration-s", "-1"], ["--duration-s"]),
    "duration-zero": (["--duration-s", "0"], ["--duration-s"]),
    "duration-nan": (["--duration-s", "nan"], ["--duration-s"]),
    "duration-inf": (["--duration-s", "inf"], ["--duration-s"]),
    "fps-1e7": (["--fps", "1e7"], ["--fps", "frames"]),
    "fps-1e300": (["--fps", "1e300"], ["--fps"]),
    "fps-zero": (["--fps", "0"], ["--fps"]),
    "fps-negative": (["--fps", "-500"], ["--fps"]),
    "fps-nan": (["--fps", "nan"], ["--fps"]),
    "long-at-high-fps": (["--duration-s", "3000", "--fps", "5000"], ["frames"]),
    "set-unknown": (["--set", "T9=1"], ["T9"]),
    "steps-per-beat-1e9": (["--set", "steps_per_beat=1000000000"], ["steps_per_beat"]),
    "samples-per-beat-1e9": (["--set", "samples_per_beat=1000000000"], ["samples_per_beat"]),
    "bond-1e-6": (["--set", "bond_um=1e-6"], ["bond_um"]),
    "set-no-equals": (["--set", "T2"], ["T2"]),
    "set-text": (["--set", "T2=abc"], ["T2"]),
    "preset-unknown": (["--preset", "fig99"], ["fig99"]),
}


@pytest.mark.parametrize("case", sorted(SIMULATE_OPTIONS))
def test_simulate_options(case, tmp_path, capsys):
    argv, words = SIMULATE_OPTIONS[case]
    run_case(tmp_path, capsys, ["simulate", "--out", tmp_path / "o", "--no-progress",
                                "--no-figures", *argv], words)


@pytest.mark.parametrize("case", ["folder", "missing", "bad-toml", "unknown-key", "binary"])
def test_simulate_config(case, tmp_path_factory, tmp_path, capsys):
    d = tmp_path_factory.mktemp("cfg")
    cfg = {"folder": d, "missing": d / "nope.toml", "bad-toml": d / "bad.toml",
           "unknown-key": d / "unknown.toml", "binary": d / "binary.toml"}[case]
    (d / "bad.toml").write_text("T2 = = 3")
    (d / "unknown.toml").write_text("no_such = 3\n")
    (d / "binary.toml").write_bytes(b"\xff\xfe\x00garbage")
    run_case(tmp_path, capsys, ["simulate", "--out", tmp_path / "o", "--config", cfg,
                                "--no-progress"], [Path(cfg).name])


@pytest.mark.parametrize("case", OUT_NAMES)
def test_simulate_output_folder(case, good, tmp_path, capsys):
    argv, words = _out_cases(good)[case]
    run_case(tmp_path, capsys, ["simulate", "--no-progress", "--no-figures", *argv], words)


# ------------------------------------------------------------------------------ sweep
SWEEP_OPTIONS = {
    "suppfig7-points-100000": (["suppfig7", "--points", "100000"], ["--points"]),
    "fig4c-points-1e6": (["fig4c", "--points", "1000000"], ["--points"]),
    "fig4d-points-one": (["fig4d", "--points", "1"], ["--points"]),
    "fig4d-points-zero": (["fig4d", "--points", "0"], ["--points"]),
    "fig4d-points-negative": (["fig4d", "--points", "-3"], ["--points"]),
    "suppfig7-points-times-beats": (["suppfig7", "--points", "300", "--beats", "30"],
                                    ["--points", "beats"]),
    "beats-huge": (["fig4d", "--beats", "100000000"], ["--beats"]),
    "beats-zero": (["fig4d", "--beats", "0"], ["--beats"]),
    "beats-negative": (["fig4d", "--beats", "-5"], ["--beats"]),
    "beats-too-few": (["fig4d", "--beats", "2"], ["beats"]),
    "workers-minus-one": (["fig4d", "--workers", "-1"], ["--workers"]),
    "workers-zero": (["fig4d", "--workers", "0"], ["--workers"]),
    "scheduler-refused": (["fig4d", "--scheduler", REFUSED], ["--scheduler"]),
    "scheduler-malformed": (["fig4d", "--scheduler", "::::"], ["--scheduler"]),
    "scheduler-unknown-scheme": (["fig4d", "--scheduler", "ftp://127.0.0.1:1"],
                                 ["--scheduler"]),
    "set-unknown": (["fig4d", "--set", "T9=1"], ["T9"]),
    "steps-per-beat-1e9": (["fig4d", "--set", "steps_per_beat=1000000000"],
                           ["steps_per_beat"]),
    "bond-1e-6": (["fig4d", "--set", "bond_um=1e-6"], ["bond_um"]),
}


@pytest.mark.parametrize("case", sorted(SWEEP_OPTIONS))
def test_sweep_options(case, tmp_path, capsys):
    argv, words = SWEEP_OPTIONS[case]
    run_case(tmp_path, capsys, ["sweep", *argv, "--out", tmp_path / "o", "--no-progress"],
             words)


@pytest.mark.parametrize("case", OUT_NAMES)
def test_sweep_output_folder(case, good, tmp_path, capsys):
    argv, words = _out_cases(good)[case]
    run_case(tmp_path, capsys, ["sweep", "fig4d", "--points", "2", "--beats", "5",
                                "--no-progress", *argv], words)


# -------------------------------------------------------------------------------- fit
@pytest.mark.slow
@pytest.mark.parametrize("case", OUT_NAMES)
def test_fit_output_folder(case, good, tmp_path, capsys):
    argv, words = _out_cases(good)[case]
    run_case(tmp_path, capsys, ["fit", good["csv"], "--quiet", *argv], words)


FIT_INPUTS = {
    "missing": (lambda d: d / "nope.csv", ["nope.csv", "no such file"]),
    "garbage-csv": (lambda d: (d / "bad.csv").write_text("garbage\n") and d / "bad.csv",
                    ["bad.csv", "missing column"]),
    "frame-1e9": (lambda d: (d / "bad.csv").write_text(HEAD + "0,0,1,1\n1000000000,1,2,2\n")
                  and d / "bad.csv", ["bad.csv", "memory"]),
    "complex-npy": (lambda d: np.save(d / "bad.npy", _mid() * 1j) or d / "bad.npy",
                    ["bad.npy", "complex"]),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(FIT_INPUTS))
def test_fit_inputs(case, tmp_path, capsys):
    make, words = FIT_INPUTS[case]
    p = make(tmp_path)
    run_case(tmp_path, capsys, ["fit", p, "--out", tmp_path / "o", "--quiet", "--fps", "500"],
             words)


@pytest.mark.parametrize("argv,words", [
    (["--kymograph-ds-um", "0"], ["--kymograph-ds-um"]),
    (["--kymograph-ds-um", "nan"], ["--kymograph-ds-um"]),
    (["--tether", "nan,nan"], ["--tether"]),
])
@pytest.mark.slow
def test_fit_options(argv, words, good, tmp_path, capsys):
    run_case(tmp_path, capsys, ["fit", good["kymo"], "--fps", "500", "--out", tmp_path / "o",
                                "--quiet", *argv], words)


# ----------------------------------------------------------------------------- theory
THEORY = ["--c1", "0.1", "--c2", "0.03", "--phi", "1", "--wavelength-um", "45",
          "--length-um", "40", "--beat-hz", "20"]


def _theory(**change):
    argv = list(THEORY)
    for k, v in change.items():
        flag = "--" + k.replace("_", "-")
        if flag in argv:
            argv[argv.index(flag) + 1] = v
        else:
            argv += [flag, v]
    return argv


THEORY_CASES = {
    "c1-c2-overflow": (_theory(c1="1e300", c2="1e300"), ["--c1", "--c2"]),
    "wavelength-underflow": (_theory(wavelength_um="1e-300"), ["--wavelength-um"]),
    "length-beat-overflow": (_theory(length_um="1e300", beat_hz="1e300"), ["--length-um"]),
    "phi-nan": (_theory(phi="nan"), ["--phi"]),
    "xi-inf": (_theory(xi_par="inf"), ["--xi-par"]),
    "beat-zero": (_theory(beat_hz="0"), ["--beat-hz"]),
    "length-negative": (_theory(length_um="-40"), ["--length-um"]),
    "drag-ratio-zero": (_theory(drag_ratio="0"), ["--drag-ratio"]),
    "output-unwritable": (_theory() + ["--output", "/sys/flagella-theory.json"],
                          ["/sys/flagella-theory.json"]),
}


@pytest.mark.parametrize("case", sorted(THEORY_CASES))
def test_theory(case, tmp_path, capsys):
    argv, words = THEORY_CASES[case]
    run_case(tmp_path, capsys, ["theory", *argv], words)


def test_theory_output_under_a_file(good, tmp_path, capsys):
    run_case(tmp_path, capsys, ["theory", *THEORY, "--output", good["file"] / "t.json"],
             ["afile"])


# ------------------------------------------------------------------------------- demo
@pytest.mark.parametrize("case", ["duration-negative", "duration-zero", "duration-nan",
                                  "duration-huge", "out-is-file",
                                  "out-under-file", "out-unwritable"])
def test_demo(case, good, tmp_path, capsys):
    argv = {"duration-negative": ["--duration-s", "-1", "--out", tmp_path / "d"],
            "duration-zero": ["--duration-s", "0", "--out", tmp_path / "d"],
            "duration-nan": ["--duration-s", "nan", "--out", tmp_path / "d"],
            "duration-huge": ["--duration-s", "1e9", "--out", tmp_path / "d"],
            "out-is-file": ["--out", good["file"]],
            "out-under-file": ["--out", good["file"] / "d"],
            "out-unwritable": ["--out", "/sys/flagella-demo"]}[case]
    words = {"duration-negative": ["duration"], "duration-zero": ["duration"],
             "duration-nan": ["--duration-s"], "duration-huge": ["--duration-s"],
             "out-is-file": ["afile"], "out-under-file": ["afile"],
             "out-unwritable": ["/sys/flagella-demo"]}[case]
    run_case(tmp_path, capsys, ["demo", "--from-midlines", "--quiet", *argv], words)


# ------------------------------------------------------------------------ the catalogue
def test_the_catalogue_is_large(request):
    """At least 150 hostile cases across every sub-command (issue 11)."""
    items = [i for i in request.session.items if i.module.__name__ == __name__
             and i.originalname not in ("test_the_catalogue_is_large",
                                        "test_free_swimmer_is_analysed_on_request_and_says_so")]
    if len(items) < 150:  # running a subset (-k): nothing to check
        pytest.skip(f"only {len(items)} cases selected")
    if "not slow" in (request.config.getoption("-m") or ""):  # the fit's cases are slow
        pytest.skip("the slow cases are deselected")
    commands = {"analyze", "track", "simulate", "sweep", "fit", "theory", "demo"}
    covered = {c for c in commands if any(c in i.name for i in items)}
    assert covered == commands
    assert len(items) >= 150
