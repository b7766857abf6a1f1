"""``flagella.read``, ``flagella track`` and ``flagella analyze`` open every camera and
microscope format (:mod:`flagella.io.formats`) as they open a TIFF.

Truth: one rendered recording of a beating cell (:mod:`flagella.synthetic.microscope`),
12-bit pixels, written in each format with the frame rate (and, where the format has one,
the pixel size) in its metadata. Same pixels in, so the tracking must be identical to the
tracking of the array itself; the metadata the command used must be the one written; what
a format lacks is asked for by the option's name.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from camera_files import write_cine, write_czi, write_lif, write_mraw_12bit

from flagella.cli.main import main

FPS, PIXEL_UM, SHAPE, N = 500, 0.5, (128, 128), 300
#: suffix → (module of its extra, extra, whether the file carries the pixel size)
FORMATS = {"cih": ("pyMRAW", "mraw", False), "cine": ("pycine", "cine", False),
           "czi": ("czifile", "czi", True), "lif": ("readlif", "lif", True)}


@pytest.fixture(scope="module")
def cell(tmp_path_factory):
    from flagella.io.video import ArraySource
    from flagella.synthetic import SyntheticBeat, synthetic_recording
    from flagella.synthetic.microscope import default_origin_um, render_frames
    from flagella.tracking import track_video

    syn = synthetic_recording(SyntheticBeat(length_um=25.0, wavelength_um=30.0,
                                            rotation_hz=0.5),
                              duration_s=N / FPS, fps=FPS, point_spacing_um=0.3, seed=5)
    origin = default_origin_um(syn.midlines_true_um, syn.head_um, SHAPE,
                               pixel_size_um=PIXEL_UM)
    frames = render_frames(syn.midlines_true_um, syn.head_um, shape=SHAPE,
                           pixel_size_um=PIXEL_UM, origin_um=origin, seed=6) >> 4  # 12 bit
    truth = track_video(ArraySource(frames, fps=FPS, pixel_size_um=PIXEL_UM),
                        progress=False).recording.midlines_um
    return frames, truth, tmp_path_factory.mktemp("formats")


def _write(kind: str, frames, folder):
    module, extra, _ = FORMATS[kind]
    pytest.importorskip(module, reason=f"needs the [{extra}] extra "
                                       f"(pip install 'flagella[{extra}]')")
    p = folder / f"cell.{kind}"
    if p.exists():
        return p
    if kind == "cih":
        write_mraw_12bit(p, frames, fps=FPS)
    elif kind == "cine":
        write_cine(p, frames, fps=FPS, real_bpp=12)
    elif kind == "czi":
        write_czi(p, frames, pixel_size_um=PIXEL_UM, timestamps_s=np.arange(len(frames)) / FPS,
                  size_t=len(frames))
    else:
        write_lif(p, frames, pixel_size_um=PIXEL_UM, fps=float(FPS), bits=12)
    return p


@pytest.mark.parametrize("kind", list(FORMATS))
def test_flagella_read_tracks_each_format_as_the_pixels(cell, kind):
    import flagella

    frames, truth, folder = cell
    p = _write(kind, frames, folder)
    has_size = FORMATS[kind][2]
    rec = flagella.read(p, pixel_size_um=None if has_size else PIXEL_UM)
    assert rec.fps == pytest.approx(FPS, rel=1e-9)  # from the file (CZI: time stamps)
    np.testing.assert_array_equal(rec.midlines_um, truth)


def test_a_photron_pair_is_read_by_either_file(cell):
    import flagella

    frames, truth, folder = cell
    _write("cih", frames, folder)
    rec = flagella.read(folder / "cell.mraw", pixel_size_um=PIXEL_UM)
    assert rec.fps == FPS
    np.testing.assert_array_equal(rec.midlines_um, truth)


@pytest.mark.parametrize("kind", list(FORMATS))
def test_flagella_track_uses_the_files_metadata(cell, kind, tmp_path, capsys):
    import xarray as xr

    frames, truth, folder = cell
    p = _write(kind, frames, folder)
    has_size = FORMATS[kind][2]
    if not has_size:  # refused before any work, naming the file and the option
        assert main(["track", str(p), "--out", str(tmp_path / "no"), "--quiet"]) == 2
        err = capsys.readouterr().err
        assert p.name in err and "--pixel-size-um" in err and "Traceback" not in err
        assert not (tmp_path / "no" / "tracking.nc").exists()
    extra = [] if has_size else ["--pixel-size-um", str(PIXEL_UM)]
    assert main(["track", str(p), "--out", str(tmp_path / "t"), "--quiet", *extra]) == 0
    with xr.open_dataset(tmp_path / "t" / "tracking.nc", engine="h5netcdf") as ds:
        assert float(ds.attrs["fps"]) == pytest.approx(FPS, rel=1e-9)
        assert float(ds.attrs["pixel_size_um"]) == PIXEL_UM
        np.testing.assert_array_equal(ds["midline_um"].values, truth)


def test_czi_without_timestamps_asks_for_the_frame_rate(cell, tmp_path, capsys):
    frames, _, _ = cell
    pytest.importorskip("czifile", reason="needs the [czi] extra (pip install "
                                          "'flagella[czi]')")
    p = write_czi(tmp_path / "nostamps.czi", frames[:20], pixel_size_um=PIXEL_UM,
                  timestamps_s=None)
    assert main(["track", str(p), "--out", str(tmp_path / "t"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "nostamps.czi" in err and "--fps" in err and "Traceback" not in err


@pytest.mark.slow
@pytest.mark.parametrize("kind", list(FORMATS))
def test_flagella_analyze_each_format(cell, kind, tmp_path):
    frames, _, folder = cell
    p = _write(kind, frames, folder)
    extra = [] if FORMATS[kind][2] else ["--pixel-size-um", str(PIXEL_UM)]
    out = tmp_path / "a"
    assert main(["analyze", str(p), "--out", str(out), "--no-report", "--quiet",
                 "--rotation-sigma-s", "0.2", *extra]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["fps"] == pytest.approx(FPS, rel=1e-9) and s["n_frames"] == N
    assert (out / "tracking" / "tracking.nc").exists()
