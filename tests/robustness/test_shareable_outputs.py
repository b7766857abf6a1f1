"""Outputs that others can use: the local cluster needs no fixed port (8787 held by another
process), written files honour the umask, midline CSVs open with pandas' defaults."""

from __future__ import annotations

import contextlib
import os
import socket
import stat

import numpy as np
import pytest

from flagella.cli.main import main
from flagella.io.midlines import read_recording, write_midline_csv
from flagella.synthetic import SyntheticBeat, synthetic_recording


@pytest.fixture
def port_8787_held():
    """Hold TCP port 8787 (the Dask dashboard's default) as a notebook would."""
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        s.bind(("", 8787))
        s.listen(1)
    except OSError:  # already held by another process: just as good for the test
        pass
    yield
    s.close()


@pytest.fixture(scope="module")
def two_inputs(tmp_path_factory):
    d = tmp_path_factory.mktemp("in")
    out = []
    for name, rot, f0 in (("a", -0.2, 19.7), ("b", 0.2, 23.1)):
        syn = synthetic_recording(SyntheticBeat(rotation_hz=rot, beat_hz=f0), duration_s=1.2,
                                  noise_um=0.01)
        out.append(write_midline_csv(d / f"{name}.csv", syn.recording.midlines_um, fps=500,
                                     head_um=syn.head_um))
    return tuple(out)


def test_a_batch_and_a_sweep_run_while_port_8787_is_held(port_8787_held, two_inputs,
                                                          tmp_path, capsys):
    from flagella.simulation.sweep import run_sweep

    rc = main(["analyze", *map(str, two_inputs), "--out", str(tmp_path / "pop"), "--quiet",
               "--no-theory", "--no-report", "--workers", "2"])
    assert rc == 0, capsys.readouterr().err
    t = run_sweep("fig4d", tmp_path / "sw", points=2, beats=5, n_workers=1, progress=False,
                  figure=False)
    assert t["complete"].all()
    # the synthetic truth: Ω = -0.2 Hz and +0.2 Hz
    import pandas as pd

    pop = pd.read_csv(tmp_path / "pop" / "population.csv").set_index("recording")
    assert pop.loc["a", "rotation_hz"] == pytest.approx(-0.2, abs=0.02)
    assert pop.loc["b", "rotation_hz"] == pytest.approx(0.2, abs=0.02)
    assert pop.loc["b", "fundamental_hz"] == pytest.approx(23.1, rel=0.01)


@contextlib.contextmanager
def _umask(mask: int):
    old = os.umask(mask)
    try:
        yield
    finally:
        os.umask(old)


def _modes(root):
    return {p.relative_to(root).as_posix(): stat.S_IMODE(p.stat().st_mode)
            for p in root.rglob("*")}


@pytest.mark.parametrize("mask,file_mode,dir_mode", [(0o022, 0o644, 0o755),
                                                     (0o027, 0o640, 0o750)])
def test_every_written_file_honours_the_umask(mask, file_mode, dir_mode, two_inputs,
                                              tmp_path, capsys):
    with _umask(mask):
        assert main(["analyze", str(two_inputs[0]), "--out", str(tmp_path / "a"), "--quiet",
                     "--no-theory"]) == 0
        assert main(["simulate", "--duration-s", "0.4", "--out", str(tmp_path / "s"),
                     "--no-progress", "--set", "transient_beats=2"]) == 0
    capsys.readouterr()
    modes = _modes(tmp_path)
    assert "a/report.html" in modes and "s/midlines.csv" in modes and "s/beat.png" in modes
    for name, mode in modes.items():
        want = dir_mode if (tmp_path / name).is_dir() else file_mode
        assert mode == want, f"{name}: {oct(mode)} under umask {oct(mask)}"


def test_midline_csv_opens_with_pandas_defaults_and_carries_its_frame_rate(tmp_path):
    import pandas as pd

    syn = synthetic_recording(SyntheticBeat(), duration_s=0.1)
    p = write_midline_csv(tmp_path / "m.csv", syn.recording.midlines_um, fps=312.5,
                          head_um=syn.head_um)
    df = pd.read_csv(p)  # defaults: no comment handling
    assert list(df.columns[:4]) == ["frame", "point", "x_um", "y_um"]
    assert (df["fps"] == 312.5).all()
    m = syn.recording.midlines_um
    row = df[(df["frame"] == 7) & (df["point"] == 3)].iloc[0]
    assert row["x_um"] == pytest.approx(m[7, 3, 0], abs=1e-6)
    assert read_recording(p).fps == 312.5


def test_the_old_fps_comment_is_still_read(tmp_path):
    p = tmp_path / "old.csv"
    p.write_text("# fps=250\nframe,point,x_um,y_um\n0,0,0,0\n0,1,0.9,0\n1,0,0,0\n1,1,0.9,0.1\n")
    rec = read_recording(p)
    assert rec.fps == 250
    np.testing.assert_allclose(rec.midlines_um[1, 1], [0.9, 0.1])
