"""Phantom CINE recordings (Vision Research high-speed cameras), ``.cine``.

Layout (Vision Research, "The CINE File Format", SDK release 640): a CINEFILEHEADER, a
BITMAPINFOHEADER, the camera SETUP, an array of 64-bit offsets, one per image, and at each
offset an annotation (its size first, 8 when empty), the image size and the pixels: rows
bottom-up when ``biHeight`` is positive (the BMP convention), 8 or 16 bits per grey pixel,
24 or 48 per colour pixel (BGR). The headers are read with the optional package pycine
(``pip install 'flagella[cine]'``), the pixels here, one frame range at a time.

Frame rate from the SETUP's ``FrameRate``; bit depth from ``RealBPP``. A CINE carries the
sensor's pixel pitch (``biXPelsPerMeter``, recorded in ``metadata``) but not the objective's
magnification, so the pixel size in the sample plane is asked for (``--pixel-size-um``).
Pixel values are the stored ones (no black/white-level rescaling). Packed (10/12-bit) and
raw colour-filter (Bayer) images are refused with a way out.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path

import numpy as np

from flagella.errors import InputError
from flagella.io.formats._base import FrameReader, import_optional

__all__ = ["PhantomReader"]

_CINE_TYPE = 0x4943  # "CI", little-endian


class PhantomReader(FrameReader):
    """A Phantom ``.cine`` recording."""

    format_name = "Phantom CINE"

    def __init__(self, path: str | os.PathLike) -> None:
        super().__init__()
        self.path = Path(path)
        pycine_file = import_optional("pycine.file", package="pycine", extra="cine",
                                      path=self.path, what=self.format_name)
        try:
            header = pycine_file.read_header(str(self.path))
        except (OSError, ValueError, struct.error) as exc:
            raise InputError(f"{self.path}: not a readable CINE file, or truncated "
                             f"({type(exc).__name__}: {exc})") from None
        cfh, bih, setup = header["cinefileheader"], header["bitmapinfoheader"], header["setup"]
        if cfh.Type != _CINE_TYPE:
            raise InputError(f"{self.path}: not a CINE file (it does not start with 'CI')")
        self._set_pixels(bih, setup)
        self._offsets = [int(o) for o in header["pImage"]]
        self.n_frames = len(self._offsets)
        if self.n_frames < 1:
            raise InputError(f"{self.path}: the CINE holds no image")
        rate = int(setup.FrameRate) or int(setup.FrameRate16)
        self.fps = float(rate) if rate > 0 else None
        self.bit_depth = int(setup.RealBPP) or self._bits
        ppm = int(bih.biXPelsPerMeter)
        self.metadata = {"format": self.format_name, "bit_depth": self.bit_depth,
                         "first_image_number": int(cfh.FirstImageNo),
                         "sensor_pixel_pitch_um": 1e6 / ppm if ppm > 0 else None}
        self._fd = os.open(self.path, os.O_RDONLY)
        try:
            self._check_last_frame()
        except BaseException:
            self.close()
            raise

    def _set_pixels(self, bih, setup) -> None:
        if int(bih.biCompression) != 0:
            raise InputError(
                f"{self.path}: packed CINE pixels (biCompression {bih.biCompression}); save "
                "the cine uncompressed (16-bit) in Phantom Camera Control, or export a TIFF")
        w, h, bits = int(bih.biWidth), int(bih.biHeight), int(bih.biBitCount)
        if bits not in (8, 16, 24, 48):
            raise InputError(f"{self.path}: {bits} bits per pixel; 8, 16 (grey) or 24, 48 "
                             "(colour) expected")
        if bits in (8, 16) and int(setup.CFA) & 0xFF:
            raise InputError(f"{self.path}: raw colour-sensor (Bayer) frames; export the "
                             "recording as grey TIFF, or as colour-interpolated cine")
        self._bottom_up = h > 0
        self._bits, self._samples = bits, 3 if bits in (24, 48) else 1
        self.shape = (abs(h), w)
        self._file_dtype = np.dtype("<u1" if bits in (8, 24) else "<u2")
        self.dtype = self._file_dtype.newbyteorder("=")
        self._row_bytes = w * bits // 8
        self._frame_bytes = self._row_bytes * abs(h)

    def _pixels_at(self, i: int) -> tuple[int, int]:
        """(offset of frame i's pixels, their row stride in bytes)."""
        head = os.pread(self._fd, 4, self._offsets[i])
        if len(head) < 4:
            raise InputError(f"{self.path}: frame {i} cannot be read (file truncated: its "
                             f"offset {self._offsets[i]} is past the end)")
        annotation = struct.unpack("<I", head)[0]
        size = os.pread(self._fd, 4, self._offsets[i] + annotation - 4)
        image_size = struct.unpack("<I", size)[0] if len(size) == 4 else 0
        h = self.shape[0]
        stride = image_size // h if image_size >= self._frame_bytes and image_size % h == 0 \
            else self._row_bytes
        return self._offsets[i] + annotation, stride

    def _check_last_frame(self) -> None:
        start, stride = self._pixels_at(self.n_frames - 1)
        need = start + stride * self.shape[0]
        size = os.path.getsize(self.path)
        if need > size:
            raise InputError(
                f"{self.path}: truncated file: frame {self.n_frames - 1} of {self.n_frames} is "
                f"incomplete ({size} bytes on disk, {need} needed); re-export or copy the "
                "recording again")

    def _frame(self, i: int) -> np.ndarray:
        start, stride = self._pixels_at(i)
        h, w = self.shape
        raw = os.pread(self._fd, stride * h, start)
        if len(raw) != stride * h:
            raise InputError(f"{self.path}: frame {i} cannot be read (file truncated?)")
        rows = np.frombuffer(raw, dtype=np.uint8).reshape(h, stride)[:, :self._row_bytes]
        a = np.ascontiguousarray(rows).view(self._file_dtype).reshape(h, w, self._samples)
        if self._bottom_up:
            a = a[::-1]
        return a[..., 0] if self._samples == 1 else a

    def read_range(self, start: int, stop: int) -> np.ndarray:
        shape = (stop - start, *self.shape) + ((3,) if self._samples == 3 else ())
        out = np.empty(shape, dtype=self.dtype)
        for k, i in enumerate(range(start, stop)):
            out[k] = self._frame(i)
        return out

    def close(self) -> None:
        if getattr(self, "_fd", None) is not None:
            os.close(self._fd)
            self._fd = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - never raise from a destructor
            pass
