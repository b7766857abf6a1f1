"""Streaming video readers: data, metadata and errors, checked against files written by
independent writers (tifffile, PyAV, Pillow)."""

from __future__ import annotations

import sys
import tracemalloc

import numpy as np
import pytest
import tifffile

from flagella.errors import InputError
from flagella.io.video import (
    ArraySource,
    FFmpegSource,
    ImageFolderSource,
    TiffSource,
    is_video_path,
    natural_sort_key,
    open_video,
)


def _stack(t=7, h=30, w=44, dtype=np.uint16, seed=0):
    rng = np.random.default_rng(seed)
    return rng.integers(0, np.iinfo(dtype).max, (t, h, w), dtype=dtype)


def test_imagej_tiff_data_and_metadata(tmp_path):
    a = _stack()
    p = tmp_path / "ij.tif"
    tifffile.imwrite(p, a, imagej=True, resolution=(1 / 0.34, 1 / 0.34),
                     metadata={"axes": "TYX", "unit": "um", "finterval": 0.002})
    with open_video(p) as v:
        assert isinstance(v, TiffSource)
        assert (v.n_frames, v.shape, v.dtype) == (7, (30, 44), np.dtype(np.uint16))
        assert v.pixel_size_um == pytest.approx(0.34, rel=1e-6)
        assert v.fps == pytest.approx(500.0)
        np.testing.assert_array_equal(v.read(3), a[3])
        np.testing.assert_array_equal(v.read_range(2, 5), a[2:5])
        chunks = list(v.iter_chunks(3))
        assert [len(c) for c in chunks] == [3, 3, 1]
        np.testing.assert_array_equal(np.concatenate(chunks), a)
        np.testing.assert_array_equal(np.stack(list(v)), a)
        np.testing.assert_array_equal(np.concatenate(list(v.iter_chunks(2, start=3, stop=6))),
                                      a[3:6])


def test_ome_tiff_metadata_and_units(tmp_path):
    a = _stack(t=4)
    p = tmp_path / "x.ome.tif"
    tifffile.imwrite(p, a, ome=True, metadata={
        "axes": "TYX", "PhysicalSizeX": 340.0, "PhysicalSizeXUnit": "nm",
        "PhysicalSizeY": 340.0, "PhysicalSizeYUnit": "nm", "TimeIncrement": 2.0,
        "TimeIncrementUnit": "ms"})
    with open_video(p) as v:
        assert v.pixel_size_um == pytest.approx(0.34)
        assert v.fps == pytest.approx(500.0)
        np.testing.assert_array_equal(v.read_range(0, 4), a)


def test_compressed_big_endian_and_rgb_tiffs(tmp_path):
    a = _stack(t=5)
    p = tmp_path / "z.tif"
    tifffile.imwrite(p, a, compression="zlib")
    with open_video(p) as v:
        np.testing.assert_array_equal(v.read_range(0, 5), a)
        assert v.pixel_size_um is None and v.fps is None
    p = tmp_path / "be.tif"
    tifffile.imwrite(p, a.astype(">u2"), byteorder=">")
    with open_video(p) as v:
        np.testing.assert_array_equal(v.read(4), a[4])
        assert v.dtype.byteorder in ("=", "|")
    rgb = np.stack([a.astype(np.uint8)] * 3, axis=-1)
    p = tmp_path / "rgb.tif"
    tifffile.imwrite(p, rgb, photometric="rgb")
    with open_video(p) as v:
        assert v.shape == (30, 44)
        np.testing.assert_array_equal(v.read(1), rgb[1, ..., 0])


def test_plain_tiff_resolution_in_centimetres(tmp_path):
    p = tmp_path / "cm.tif"
    # 2.5e4 pixels per cm = 0.4 µm per pixel
    tifffile.imwrite(p, _stack(t=2), resolution=(25000, 25000), resolutionunit="CENTIMETER")
    with open_video(p) as v:
        assert v.pixel_size_um == pytest.approx(0.4)
    p = tmp_path / "dpi.tif"  # 72 dpi is a desktop default, not a microscope: ignored
    tifffile.imwrite(p, _stack(t=2), resolution=(72, 72), resolutionunit="INCH")
    with open_video(p) as v:
        assert v.pixel_size_um is None


def test_truncated_and_corrupt_tiff(tmp_path):
    a = _stack(t=10)
    p = tmp_path / "t.tif"
    tifffile.imwrite(p, a)
    data = p.read_bytes()
    cut = tmp_path / "cut.tif"
    cut.write_bytes(data[: len(data) - 3 * a[0].nbytes])
    with pytest.raises(InputError, match=r"cut\.tif.*(truncated|frame)"):
        open_video(cut)
    bad = tmp_path / "bad.tif"
    bad.write_bytes(b"this is not a tiff file" * 10)
    with pytest.raises(InputError, match=r"bad\.tif: not a readable TIFF"):
        open_video(bad)
    empty = tmp_path / "empty.tif"
    empty.write_bytes(b"")
    with pytest.raises(InputError, match="empty"):
        open_video(empty)
    with pytest.raises(InputError, match="no such file"):
        open_video(tmp_path / "missing.tif")
    with pytest.raises(InputError, match="unknown recording type"):
        open_video(p.with_suffix(".xyz").write_bytes(b"1") and p.with_suffix(".xyz"))


def test_streaming_memory_is_bounded(tmp_path):
    a = _stack(t=200, h=128, w=128)
    p = tmp_path / "long.tif"
    tifffile.imwrite(p, a)
    with open_video(p) as v:
        tracemalloc.start()
        total = 0
        for chunk in v.iter_chunks(8):
            total += int(chunk[:, 0, 0].sum())
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    assert total == int(a[:, 0, 0].sum())
    assert peak < 4 * 8 * a[0].nbytes  # a few chunks, never the whole file (200 frames)


def _write_video(path, frames, codec, pix_fmt, rate=500):
    import av

    with av.open(str(path), "w") as c:
        s = c.add_stream(codec, rate=rate)
        s.height, s.width = frames.shape[1:]
        s.pix_fmt = pix_fmt
        fmt = "gray16le" if frames.dtype == np.uint16 else "gray"
        for fr in frames:
            vf = __import__("av").VideoFrame.from_ndarray(fr, format=fmt)
            for pkt in s.encode(vf):
                c.mux(pkt)
        for pkt in s.encode():
            c.mux(pkt)


def test_ffv1_lossless_16_bit(tmp_path):
    a = _stack(t=6, h=32, w=48)
    p = tmp_path / "v.mkv"
    _write_video(p, a, "ffv1", "gray16le")
    with open_video(p) as v:
        assert isinstance(v, FFmpegSource)
        assert v.n_frames == 6 and v.shape == (32, 48) and v.dtype == np.uint16
        assert v.fps == pytest.approx(500.0)
        assert v.pixel_size_um is None
        np.testing.assert_array_equal(v.read_range(0, 6), a)
        np.testing.assert_array_equal(v.read(1), a[1])  # backwards: re-decodes
        np.testing.assert_array_equal(v.read(5), a[5])


def test_mjpeg_avi_8_bit(tmp_path):
    yy, xx = np.mgrid[0:48, 0:64]
    a = np.stack([((xx + 4 * t) % 64 * 4).astype(np.uint8) for t in range(5)])
    p = tmp_path / "v.avi"
    _write_video(p, a, "mjpeg", "yuvj420p", rate=100)
    with open_video(p) as v:
        assert v.n_frames == 5 and v.dtype == np.uint8 and v.fps == pytest.approx(100.0)
        got = v.read_range(0, 5).astype(float)
    assert np.abs(got - a).mean() < 8  # lossy codec


def test_unsupported_codec_and_truncated_video(tmp_path):
    a = np.full((4, 48, 64), 100, np.uint8)
    p = tmp_path / "ok.avi"
    _write_video(p, a, "mjpeg", "yuvj420p")
    data = p.read_bytes()
    assert b"MJPG" in data
    bad = tmp_path / "codec.avi"
    bad.write_bytes(data.replace(b"MJPG", b"QQQQ"))
    with pytest.raises(InputError, match=r"codec\.avi: unsupported codec"):
        open_video(bad)
    cut = tmp_path / "cut.avi"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match=r"cut\.avi"):
        src = open_video(cut)
        list(src)


def test_image_folder_natural_order_and_errors(tmp_path):
    from PIL import Image

    d = tmp_path / "frames"
    d.mkdir()
    a = _stack(t=12, dtype=np.uint8)
    for i, fr in enumerate(a):
        Image.fromarray(fr).save(d / f"img{i}.png")  # img2 must come before img10
    (d / "notes.txt").write_text("ignored")
    with open_video(d) as v:
        assert isinstance(v, ImageFolderSource)
        assert v.n_frames == 12 and v.fps is None
        np.testing.assert_array_equal(v.read_range(0, 12), a)
    Image.fromarray(np.zeros((10, 10), np.uint8)).save(d / "img12.png")
    with open_video(d) as v, pytest.raises(InputError, match=r"img12\.png: frame 12"):
        v.read(12)
    empty = tmp_path / "none"
    empty.mkdir()
    with pytest.raises(InputError, match="no images"):
        open_video(empty)
    assert sorted(["f10", "f2", "f1"], key=natural_sort_key) == ["f1", "f2", "f10"]


def test_tiff_folder_reads_pixel_size(tmp_path):
    d = tmp_path / "tifs"
    d.mkdir()
    for i in range(3):
        tifffile.imwrite(d / f"t_{i:03d}.tif", _stack(t=1)[0], imagej=True,
                         resolution=(1 / 0.5, 1 / 0.5), metadata={"unit": "um"})
    with open_video(d) as v:
        assert v.n_frames == 3 and v.pixel_size_um == pytest.approx(0.5)


def test_nd2_without_package_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "nd2", None)  # import nd2 -> ImportError
    p = tmp_path / "x.nd2"
    p.write_bytes(b"\0" * 64)
    with pytest.raises(InputError, match=r"x\.nd2.*pip install nd2"):
        open_video(p)


def test_is_video_path(tmp_path):
    for name in ("a.tif", "b.TIFF", "c.ome.tif", "d.avi", "e.mp4", "f.nd2", "g.mkv"):
        assert is_video_path(tmp_path / name)
    for name in ("a.csv", "b.xyz", "c.npy", "d.nc"):
        assert not is_video_path(tmp_path / name)
    d = tmp_path / "imgs"
    d.mkdir()
    assert not is_video_path(d)
    (d / "1.png").write_bytes(b"")
    assert is_video_path(d)


def test_array_source_checks():
    src = ArraySource(_stack(t=3), fps=10.0)
    assert len(src) == 3 and src.fps == 10.0
    with pytest.raises(InputError, match="frame 3 does not exist"):
        src.read(3)
    with pytest.raises(InputError, match=r"shape \(T, H, W\)"):
        ArraySource(np.zeros((2, 3, 4, 5)))
