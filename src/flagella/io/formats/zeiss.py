"""Zeiss CZI recordings (ZEN), ``.czi``: a time series of one channel, one scene.

Read through the optional package czifile (``pip install 'flagella[czi]'``): its ZISRAW
segment parser, subblock directory and subblock decoder (uncompressed, LZW, JPEG, JPEG XR
through imagecodecs), one subblock per frame, so memory stays bounded. The ``czi`` extra
pins czifile's 2019 interface (< 2026): czifile 2026 rewrote its API and needs Python 3.12.

Pixel size from the metadata's ``Scaling/Items/Distance[@Id='X']/Value`` (metres); frame
rate from the median spacing of the ``TimeStamps`` attachment (seconds since the start),
which ZEN writes with every time series; without it the frame rate is asked for (``--fps``).
Several channels, scenes, Z planes or mosaic tiles are refused with a way out.
"""

from __future__ import annotations

import os
import struct
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from flagella.errors import InputError
from flagella.io.formats._base import FrameReader, import_optional

__all__ = ["ZeissReader", "czi_pixel_size_um"]

_FRAME_AXES = ("Y", "X", "0")  # czifile's sample axis is "0"


def czi_pixel_size_um(xml: str | None) -> float | None:
    """µm per pixel from CZI metadata XML (``Distance Id="X"``, in metres), or None."""
    if not xml:
        return None
    try:
        root = ET.fromstring(xml)
    except ET.ParseError:
        return None
    for dist in root.iter("Distance"):
        if dist.get("Id") == "X":
            value = dist.findtext("Value")
            try:
                metres = float(value) if value is not None else None
            except ValueError:
                return None
            return metres * 1e6 if metres and metres > 0 and np.isfinite(metres) else None
    return None


def _size_t(xml: str | None) -> int | None:
    """The frame count the metadata announces (``Information/Image/SizeT``), or None."""
    try:
        node = ET.fromstring(xml).find(".//Information/Image/SizeT") if xml else None
        return int(node.text) if node is not None and node.text else None
    except (ET.ParseError, ValueError):
        return None


class ZeissReader(FrameReader):
    """A Zeiss ``.czi`` time series (one channel, scene and plane)."""

    format_name = "Zeiss CZI"

    def __init__(self, path: str | os.PathLike) -> None:
        super().__init__()
        self.path = Path(path)
        czifile = import_optional("czifile", package="czifile", extra="czi", path=self.path,
                                  what=self.format_name)
        if hasattr(czifile, "CziImage"):  # the 2026 rewrite
            raise InputError(
                f"{self.path}: czifile {getattr(czifile, '__version__', '')} has the 2026 "
                "interface, which flagella does not use yet; pip install 'czifile<2026' "
                "(or pip install 'flagella[czi]')")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                self._czi = None
                self._czi = czifile.CziFile(str(self.path))
                self._check_positions()
                entries = list(self._czi.filtered_subblock_directory)
                axes, start, shape = self._czi.axes, self._czi.start, self._czi.shape
                xml = self._czi.metadata()
        except InputError:
            self.close()
            raise
        except Exception as exc:  # noqa: BLE001 - czifile raises many types on bad input
            self.close()
            raise InputError(f"{self.path}: not a readable CZI file, or truncated "
                             f"({type(exc).__name__}: {exc})") from None
        try:
            self._check_complete(entries)
            self._index_frames(entries, axes, start, shape)
            announced = _size_t(xml)
            if announced is not None and announced > self.n_frames:
                raise InputError(
                    f"{self.path}: truncated or incomplete file: its metadata announces "
                    f"{announced} frames (SizeT), only {self.n_frames} are stored; re-export "
                    "or copy the recording again")
            self.pixel_size_um = czi_pixel_size_um(xml)
            self.fps = self._frame_rate()
        except BaseException:
            self.close()
            raise
        self.metadata = {"format": self.format_name, "axes": axes, "shape": list(shape)}

    def _check_positions(self) -> None:
        """ZEN writes the subblock directory and the metadata after the pixels: a file cut
        short loses them (their positions are in the file header)."""
        hdr = self._czi.header
        self._check_segments([("the subblock directory", hdr.directory_position),
                              ("the metadata", hdr.metadata_position)])

    def _check_complete(self, entries) -> None:
        """The last subblock (and so every one) must end inside the file."""
        last = max(entries, key=lambda e: e.file_position, default=None)
        if last is not None:
            self._check_segments([("the last frame", last.file_position)])

    def _check_segments(self, segments: list[tuple[str, int]]) -> None:
        """Each (what, position) segment's header and allocated bytes lie in the file."""
        size = os.path.getsize(self.path)
        with open(self.path, "rb") as fh:
            for what, pos in segments:
                fh.seek(pos or 0)
                head = fh.read(32) if pos else b""
                end = pos + 32 + struct.unpack("<16sqq", head)[1] if len(head) == 32 else None
                if end is None or end > size:
                    raise InputError(
                        f"{self.path}: truncated file: {what} is missing or cut short "
                        f"({size} bytes on disk); re-export or copy the recording again")

    def _index_frames(self, entries, axes: str, start, shape) -> None:
        sizes = dict(zip(axes, shape, strict=True))
        for ax, n in sizes.items():
            if ax not in _FRAME_AXES + ("T",) and n > 1:
                what = {"C": "channels", "Z": "Z planes", "S": "scenes", "M": "mosaic tiles",
                        "H": "phases", "I": "illuminations", "R": "rotations",
                        "V": "views", "B": "blocks"}.get(ax, f"{ax} positions")
                raise InputError(
                    f"{self.path}: the CZI holds {n} {what} (axes {axes!r}, shape "
                    f"{tuple(shape)}); export the time series of one channel as its own CZI "
                    "or TIFF")
        h, w = int(sizes["Y"]), int(sizes["X"])
        t_axis = axes.index("T") if "T" in axes else None
        self._by_t: dict[int, object] = {}
        for e in entries:
            if tuple(e.shape[axes.index("Y"):axes.index("X") + 1]) != (h, w):
                raise InputError(f"{self.path}: the frames are stored as tiles (a mosaic); "
                                 "export the stitched time series as TIFF")
            t = int(e.start[t_axis] - start[t_axis]) if t_axis is not None else 0
            self._by_t[t] = e
        self.n_frames = int(sizes.get("T", 1))
        missing = sorted(set(range(self.n_frames)) - set(self._by_t))
        if missing:
            raise InputError(f"{self.path}: frame {missing[0]} of {self.n_frames} has no "
                             "image data in the file (truncated or incomplete recording)")
        self.shape = (h, w)
        first = np.dtype(entries[0].dtype)
        self._samples = int(np.prod(first.shape)) if first.shape else 1
        self.dtype = np.dtype(first.base).newbyteorder("=")
        self.bit_depth = self.dtype.itemsize * 8
        self._sample_axis = len(axes) - 1

    def _frame_rate(self) -> float | None:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                for att in self._czi.attachments():
                    if att.attachment_entry.name == "TimeStamps":
                        stamps = np.asarray(att.data(), dtype=float)
                        break
                else:
                    return None
        except Exception:  # noqa: BLE001 - the attachment is optional metadata
            return None
        if stamps.size < 2:
            return None
        dt = float(np.median(np.diff(stamps)))
        return 1.0 / dt if np.isfinite(dt) and dt > 0 else None

    def _frame(self, i: int) -> np.ndarray:
        try:
            a = np.asarray(self._by_t[i].data_segment().data())
        except Exception as exc:  # noqa: BLE001 - decoder errors of any kind
            raise InputError(f"{self.path}: frame {i} cannot be decoded "
                             f"({type(exc).__name__}: {exc})") from None
        a = a.reshape(*self.shape, self._samples).astype(self.dtype, copy=False)
        return a[..., 0] if self._samples == 1 else a[..., :3]

    def read_range(self, start: int, stop: int) -> np.ndarray:
        return np.stack([self._frame(i) for i in range(start, stop)])

    def close(self) -> None:
        if getattr(self, "_czi", None) is not None:
            self._czi.close()
            self._czi = None
