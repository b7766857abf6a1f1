"""Photron MRAW/CIH, Phantom CINE, Zeiss CZI and Leica LIF (:mod:`flagella.io.formats`).

Truth: files written by the format's own writer where one exists (pyMRAW's ``save_mraw``;
Zeiss's libCZI through pylibCZIrw) and otherwise built byte by byte to the published layout
(``camera_files.py`` says which description each follows), from known pixels and known
metadata. Each test checks frame count, shape, bit depth, frame rate and pixel size against
what was written, and every frame against the pixels written.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from camera_files import write_cine, write_czi, write_lif, write_mraw_12bit

from flagella.errors import InputError
from flagella.io.video import FormatSource, is_video_path, open_video


def _need(module: str, extra: str):
    return pytest.importorskip(module, reason=f"needs the [{extra}] extra "
                                              f"(pip install 'flagella[{extra}]')")


def _frames(t=7, h=20, w=30, high=4096, dtype=np.uint16, seed=0):
    return np.random.default_rng(seed).integers(0, high, size=(t, h, w)).astype(dtype)


def _check(src, frames, *, fps, pixel_size_um, bit_depth):
    assert isinstance(src, FormatSource)
    assert src.n_frames == len(frames) and src.shape == frames.shape[1:]
    assert src.dtype == frames.dtype and src.bit_depth == bit_depth
    assert src.fps == (pytest.approx(fps) if fps else None)
    assert src.pixel_size_um == (pytest.approx(pixel_size_um) if pixel_size_um else None)
    np.testing.assert_array_equal(src.read_range(0, len(frames)), frames)
    np.testing.assert_array_equal(src.read(len(frames) - 1), frames[-1])
    chunks = list(src.iter_chunks(3))
    np.testing.assert_array_equal(np.concatenate(chunks), frames)


# ----------------------------------------------------------------------------- Photron
@pytest.mark.parametrize("bits", [8, 16])
def test_mraw_written_by_pymraw(tmp_path, bits):
    pymraw = _need("pyMRAW", "mraw")
    frames = _frames(high=2 ** bits if bits == 8 else 4096,
                     dtype=np.uint8 if bits == 8 else np.uint16)
    pymraw.save_mraw(frames, str(tmp_path / "rec.cih"), bit_depth=bits,
                     info_dict={"Record Rate(fps)": 12500})
    for name in ("rec.cih", "rec.mraw"):  # the header or the data file: one recording
        with open_video(tmp_path / name) as src:
            # pyMRAW records 12 effective bits for 16-bit data, all 8 for 8-bit data
            _check(src, frames, fps=12500, pixel_size_um=None, bit_depth=bits if bits == 8
                   else 12)
            assert src.path.name == "rec.cih"


def test_mraw_12bit_packed(tmp_path):
    _need("pyMRAW", "mraw")
    frames = _frames(t=5, h=16, w=24)
    write_mraw_12bit(tmp_path / "fast.cih", frames, fps=20000)
    with open_video(tmp_path / "fast.cih") as src:
        _check(src, frames, fps=20000, pixel_size_um=None, bit_depth=12)
        assert src.metadata["camera"] == "FASTCAM test"


def test_a_photron_pair_is_one_recording(tmp_path):
    from flagella.workflow.inputs import expand_inputs

    _need("pyMRAW", "mraw")
    write_mraw_12bit(tmp_path / "a.cih", _frames(t=2, h=4, w=4), fps=1000)
    (tmp_path / "lone.mraw").write_bytes(b"\0" * 32)
    assert is_video_path(tmp_path / "a.cih") and not is_video_path(tmp_path / "a.mraw")
    assert is_video_path(tmp_path / "lone.mraw")  # said to be a recording, then refused:
    with pytest.raises(InputError, match=r"lone\.mraw.*header \(\.cih or \.cihx"):
        open_video(tmp_path / "lone.mraw")
    assert [Path(p).name for p in expand_inputs([tmp_path])] == ["a.cih", "lone.mraw"]


def test_truncated_mraw_is_refused(tmp_path):
    _need("pyMRAW", "mraw")
    write_mraw_12bit(tmp_path / "cut.cih", _frames(t=4, h=8, w=8), fps=1000)
    data = tmp_path / "cut.mraw"
    data.write_bytes(data.read_bytes()[:-10])
    with pytest.raises(InputError, match=r"cut\.mraw: truncated file: frame 3 of 4"):
        open_video(tmp_path / "cut.cih")


# ----------------------------------------------------------------------------- Phantom
@pytest.mark.parametrize(("dtype", "real_bpp", "annotation"),
                         [(np.uint16, 12, b""), (np.uint8, 8, b"stamp\0\0\0")])
def test_cine_built_to_the_published_layout(tmp_path, dtype, real_bpp, annotation):
    _need("pycine", "cine")
    frames = _frames(high=2 ** real_bpp, dtype=dtype)
    write_cine(tmp_path / "rec.cine", frames, fps=4000, real_bpp=real_bpp,
               annotation=annotation)
    with open_video(tmp_path / "rec.cine") as src:
        _check(src, frames, fps=4000, pixel_size_um=None, bit_depth=real_bpp)
        # the sensor's pitch (1 / 50 000 px per metre = 20 µm) is kept, not taken as the
        # pixel size in the sample plane (the objective's magnification is unknown)
        assert src.metadata["sensor_pixel_pitch_um"] == pytest.approx(20.0)


def test_truncated_cine_is_refused(tmp_path):
    _need("pycine", "cine")
    p = write_cine(tmp_path / "cut.cine", _frames(), fps=1000, real_bpp=12)
    p.write_bytes(p.read_bytes()[:-100])
    with pytest.raises(InputError, match=r"cut\.cine: truncated file: frame 6 of 7"):
        open_video(p)


def test_packed_cine_is_refused_with_a_way_out(tmp_path):
    _need("pycine", "cine")
    p = write_cine(tmp_path / "packed.cine", _frames(), fps=1000, real_bpp=12)
    raw = bytearray(p.read_bytes())
    raw[44 + 16:44 + 20] = (256).to_bytes(4, "little")  # biCompression: packed 10-bit
    p.write_bytes(bytes(raw))
    with pytest.raises(InputError, match=r"packed\.cine: packed CINE pixels.*uncompressed"):
        open_video(p)


# ----------------------------------------------------------------------------- Zeiss
def test_czi_built_to_the_published_layout(tmp_path):
    _need("czifile", "czi")
    frames = _frames()
    stamps = 100.0 + np.arange(len(frames)) / 800.0  # 800 frames/s
    write_czi(tmp_path / "rec.czi", frames, pixel_size_um=0.1725, timestamps_s=stamps,
              size_t=len(frames))
    with open_video(tmp_path / "rec.czi") as src:
        _check(src, frames, fps=800.0, pixel_size_um=0.1725, bit_depth=16)


def test_czi_written_by_libczi(tmp_path):
    _need("czifile", "czi")
    pyczi = pytest.importorskip("pylibCZIrw.czi", reason="needs pylibCZIrw (Zeiss's libCZI "
                                                         "writer; pip install pylibCZIrw)")
    frames = _frames()
    with pyczi.create_czi(str(tmp_path / "zen.czi"), exist_ok=True) as w:
        for t, fr in enumerate(frames):
            w.write(fr[..., None], plane={"T": t, "C": 0, "Z": 0})
        # libCZI stores the value as the metadata's Distance/Value, which the CZI schema
        # reads in metres (pylibCZIrw's docstring says µm; ZEN writes metres)
        w.write_metadata(document_name="cell", scale_x=0.25e-6, scale_y=0.25e-6)
    with open_video(tmp_path / "zen.czi") as src:
        # libCZI writes no TimeStamps attachment: no frame rate, asked for at tracking
        _check(src, frames, fps=None, pixel_size_um=0.25, bit_depth=16)


def test_czi_with_two_channels_is_refused(tmp_path):
    _need("czifile", "czi")
    p = write_czi(tmp_path / "two.czi", _frames(t=2), pixel_size_um=0.2, timestamps_s=None,
                  planes=[(0, 0), (0, 1)])
    with pytest.raises(InputError, match=r"two\.czi: the CZI holds 2 channels"):
        open_video(p)


def test_truncated_czi_is_refused(tmp_path):
    _need("czifile", "czi")
    p = write_czi(tmp_path / "cut.czi", _frames(), pixel_size_um=0.2, timestamps_s=None,
                  size_t=7)
    p.write_bytes(p.read_bytes()[:-400])  # the directory (written last) is lost
    with pytest.raises(InputError, match=r"cut\.czi: truncated"):
        open_video(p)


# ----------------------------------------------------------------------------- Leica
@pytest.mark.parametrize(("dtype", "bits"), [(np.uint16, 12), (np.uint8, 8)])
def test_lif_built_to_the_published_layout(tmp_path, dtype, bits):
    _need("readlif", "lif")
    frames = _frames(high=2 ** bits, dtype=dtype)
    write_lif(tmp_path / "rec.lif", frames, pixel_size_um=0.129, fps=250.0, bits=bits)
    with open_video(tmp_path / "rec.lif") as src:
        _check(src, frames, fps=250.0, pixel_size_um=0.129, bit_depth=bits)
        assert src.metadata["image"] == "cell"


def test_truncated_lif_is_refused(tmp_path):
    _need("readlif", "lif")
    p = write_lif(tmp_path / "cut.lif", _frames(), pixel_size_um=0.2, fps=100.0, bits=12)
    p.write_bytes(p.read_bytes()[:-1000])
    with pytest.raises(InputError, match=r"cut\.lif: truncated"):
        open_video(p)


# ----------------------------------------------------------------------------- extras
@pytest.mark.parametrize(("suffix", "module", "extra"),
                         [(".cih", "pyMRAW", "mraw"), (".cine", "pycine", "cine"),
                          (".czi", "czifile", "czi"), (".lif", "readlif", "lif")])
def test_a_missing_extra_names_itself(tmp_path, monkeypatch, suffix, module, extra):
    p = tmp_path / f"rec{suffix}"
    p.write_bytes(b"x" * 64)
    if suffix == ".cih":
        (tmp_path / "rec.mraw").write_bytes(b"\0" * 64)
    for name in [m for m in sys.modules if m == module or m.startswith(module + ".")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, module, None)  # import MODULE -> ImportError
    with pytest.raises(InputError) as err:
        open_video(p)
    msg = str(err.value)
    assert str(p) in msg and f"pip install 'flagella[{extra}]'" in msg
