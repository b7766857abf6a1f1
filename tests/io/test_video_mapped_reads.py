"""Uncompressed TIFF chunks are mapped from the file, not copied: the same frames."""

from __future__ import annotations

import gc

import numpy as np
import tifffile

import flagella.io.video as video


def test_mapped_chunks_equal_positioned_reads(tmp_path, monkeypatch):
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 65535, (23, 37, 41)).astype(np.uint16)
    path = tmp_path / "stack.tif"
    tifffile.imwrite(path, frames, imagej=True, metadata={"axes": "TYX"})
    src = video.open_video(path)
    monkeypatch.setattr(video, "_MAP_BYTES", 1 << 40)  # positioned reads only
    copied = [src.read_range(a, b) for a, b in ((0, 23), (5, 9), (22, 23))]
    monkeypatch.setattr(video, "_MAP_BYTES", 1)  # every read mapped (odd offsets too)
    for (a, b), ref in zip(((0, 23), (5, 9), (22, 23)), copied, strict=True):
        got = src.read_range(a, b)
        np.testing.assert_array_equal(got, ref)
        np.testing.assert_array_equal(got, frames[a:b])
        got[0, 0, 0] ^= 1  # writable, and a private copy: the file is not changed
    np.testing.assert_array_equal(src.read_range(0, 23), frames)
    chunks = list(src.iter_chunks(4))
    np.testing.assert_array_equal(np.concatenate(chunks), frames)
    del chunks, got
    gc.collect()
    src.close()
    np.testing.assert_array_equal(tifffile.imread(path), frames)
