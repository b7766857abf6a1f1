"""Photron MRAW recordings (FASTCAM): a ``.cih``/``.cihx`` header beside a ``.mraw`` file.

Read through the optional package pyMRAW (``pip install 'flagella[mraw]'``): its header
parser (``get_cih``, for both the text ``.cih`` and the XML ``.cihx``), its checks of the
header, its memory-mapped 8- and 16-bit reader and its 12-bit unpacker (two pixels in three
bytes, most significant bits first), applied here one frame range at a time so that memory
stays bounded however long the recording. Frame rate from ``Record Rate(fps)``; bit depth
from ``EffectiveBit Depth``. A CIH carries no pixel size: ``--pixel-size-um`` gives it.
Pixel values are the camera's, unscaled.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from flagella.errors import InputError
from flagella.io.formats._base import FrameReader, check_frames_fit, import_optional

__all__ = ["HEADER_SUFFIXES", "PhotronReader", "header_of"]

HEADER_SUFFIXES = (".cih", ".cihx")


def header_of(path: Path) -> Path | None:
    """The ``.cih``/``.cihx`` header of a ``.mraw`` (or the header itself), None if absent."""
    if path.suffix.lower() in HEADER_SUFFIXES:
        return path
    for suffix in HEADER_SUFFIXES:
        for cand in (path.with_suffix(suffix), path.with_suffix(suffix.upper())):
            if cand.is_file():
                return cand
    return None


def _mraw_of(header: Path) -> Path | None:
    for cand in (header.with_suffix(".mraw"), header.with_suffix(".MRAW")):
        if cand.is_file():
            return cand
    return None


class PhotronReader(FrameReader):
    """A Photron MRAW recording; ``path`` is its ``.cih``, ``.cihx`` or ``.mraw``."""

    format_name = "Photron MRAW"

    def __init__(self, path: str | os.PathLike) -> None:
        super().__init__()
        given = Path(path)
        header = header_of(given)
        if header is None:
            raise InputError(
                f"{given}: a Photron .mraw needs its header (.cih or .cihx, same name, same "
                "folder), which holds the frame size and bit depth; copy it beside the .mraw")
        mraw = _mraw_of(header)
        if mraw is None:
            raise InputError(f"{header}: the Photron header has no .mraw beside it "
                             f"(expected {header.with_suffix('.mraw').name})")
        self.path, self._mraw = header, mraw
        self._pymraw = import_optional("pyMRAW", package="pyMRAW", extra="mraw", path=header,
                                       what=self.format_name)
        cih = self._read_header()
        self._set_geometry(cih)
        self._mm = None

    def _read_header(self) -> dict:
        try:
            with warnings.catch_warnings():  # pyMRAW warns for any depth but 12 bits
                warnings.simplefilter("ignore")
                cih = self._pymraw.get_cih(str(self.path))
                self._pymraw.check_exceptions(cih)
        except Exception as exc:  # noqa: BLE001 - pyMRAW raises bare Exception/KeyError
            raise InputError(f"{self.path}: not a readable Photron header "
                             f"({type(exc).__name__}: {exc})") from None
        if str(cih.get("File Format", "")).lower() != "mraw":
            raise InputError(f"{self.path}: the header describes a {cih.get('File Format')!r} "
                             "recording; only MRAW image data is read (or export a TIFF)")
        return cih

    def _set_geometry(self, cih: dict) -> None:
        try:
            n, h, w = (int(cih[k]) for k in ("Total Frame", "Image Height", "Image Width"))
            bits = int(cih["Color Bit"])
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"{self.path}: the Photron header lacks {exc} (frame count, "
                             "image size and Color Bit are needed)") from None
        if str(cih.get("Color Type", "Mono")).strip().lower() not in ("mono", ""):
            raise InputError(f"{self.path}: a colour MRAW ({cih.get('Color Type')}); export "
                             "the recording as grey TIFF")
        if n < 1 or h < 1 or w < 1:
            raise InputError(f"{self.path}: the header announces {n} frames of {w}×{h} pixels")
        self.n_frames, self.shape, self._bits = n, (h, w), bits
        self.dtype = np.dtype(np.uint8 if bits == 8 else np.uint16)
        self._frame_bytes = h * w * bits // 8
        check_frames_fit(self._mraw, data_offset=0, frame_bytes=self._frame_bytes,
                         n_frames=n)
        rate = cih.get("Record Rate(fps)")
        self.fps = float(rate) if isinstance(rate, int | float) and rate > 0 else None
        depth = cih.get("EffectiveBit Depth")
        self.bit_depth = int(depth) if isinstance(depth, int) and 0 < depth <= bits else bits
        self.metadata = {"camera": cih.get("Camera Type"), "format": self.format_name,
                         "mraw": str(self._mraw), "bit_depth": self.bit_depth,
                         "effective_bit_side": cih.get("EffectiveBit Side")}

    def read_range(self, start: int, stop: int) -> np.ndarray:
        if self._bits == 12:
            return self._read_12bit(start, stop)
        if self._mm is None:
            self._mm = self._pymraw.load_images(str(self._mraw), self.shape[0], self.shape[1],
                                                self.n_frames, self._bits, roll_axis=False)
        return np.array(self._mm[start:stop])

    def _read_12bit(self, start: int, stop: int) -> np.ndarray:
        k = stop - start
        buf = np.empty(k * self._frame_bytes, dtype=np.uint8)
        with open(self._mraw, "rb") as fh:
            got = os.preadv(fh.fileno(), [buf], start * self._frame_bytes)
        if got != buf.size:
            raise InputError(f"{self._mraw}: frame {start + got // self._frame_bytes} cannot "
                             "be read (file truncated?)")
        return self._pymraw.nb_read_uint12(buf).reshape(k, *self.shape)

    def close(self) -> None:
        self._mm = None  # the memmap closes with its last reference
