"""Streaming readers of microscopy recordings with one interface, :class:`VideoSource`.

Formats
-------
TIFF (multi-page, ImageJ hyperstack, OME-TIFF, BigTIFF)
    tifffile. Uncompressed contiguous data (the usual case for camera output, including
    ImageJ files larger than 4 GB) is read with positioned reads into a small buffer, so
    memory stays bounded however long the file (a ``numpy.memmap`` would be as fast but
    counts every touched page in the resident set); other layouts are read page by page.
    Pixel size from OME ``PhysicalSizeX`` or the TIFF resolution tags with the ImageJ
    ``unit`` (or ResolutionUnit centimetre/inch); frame rate from ImageJ ``finterval``/
    ``fps`` or OME ``TimeIncrement``/``DeltaT``.
AVI, MP4, MOV, MKV and other FFmpeg formats
    PyAV, decoded sequentially (random access re-decodes from the start: fine for the
    forward passes the tracker makes). Frame rate from the stream; no pixel size.
Folders of numbered images (PNG, TIFF, JPEG, BMP)
    Natural sort of the file names (``img2`` before ``img10``); pixel size from the first
    TIFF's tags when present; no frame rate.
ND2 (Nikon)
    The optional ``nd2`` package (``pip install nd2``), imported only when needed.
Photron MRAW (.cih/.cihx + .mraw), Phantom CINE, Zeiss CZI, Leica LIF
    :mod:`flagella.io.formats`, each through an optional package (``flagella[mraw]``,
    ``[cine]``, ``[czi]``, ``[lif]``), seen here as a :class:`FormatSource`.

Frames are 2-D arrays (H, W) of the file's integer (or float) type; colour frames are
converted to grey by averaging the channels. Every failure to read is an
:class:`~flagella.errors.InputError` naming the file and, where it applies, the frame.
"""

from __future__ import annotations

import logging
import os
import re
import xml.etree.ElementTree as ET
from abc import ABC, abstractmethod
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from flagella.errors import InputError
from flagella.io import formats as _formats

__all__ = [
    "VIDEO_SUFFIXES",
    "IMAGE_SUFFIXES",
    "VideoSource",
    "ArraySource",
    "TiffSource",
    "FFmpegSource",
    "ImageFolderSource",
    "ND2Source",
    "FormatSource",
    "open_video",
    "is_video_path",
    "natural_sort_key",
]

#: Suffixes of single-file recordings :func:`open_video` understands.
TIFF_SUFFIXES = (".tif", ".tiff", ".btf", ".tf8")
FFMPEG_SUFFIXES = (".avi", ".mp4", ".mov", ".mkv", ".m4v", ".wmv", ".mpg", ".mpeg", ".webm",
                   ".ogv", ".flv", ".mj2", ".mts", ".gif")
VIDEO_SUFFIXES = TIFF_SUFFIXES + FFMPEG_SUFFIXES + (".nd2",) + _formats.SUFFIXES
#: Suffixes of single images in a folder recording.
IMAGE_SUFFIXES = (".png", ".tif", ".tiff", ".jpg", ".jpeg", ".bmp")

_UNIT_UM = {
    "um": 1.0, "µm": 1.0, "μm": 1.0, "micron": 1.0, "microns": 1.0, "micrometer": 1.0,
    "micrometre": 1.0, "\\u00b5m": 1.0, "nm": 1e-3, "nanometer": 1e-3, "mm": 1e3,
    "millimeter": 1e3, "cm": 1e4, "m": 1e6, "meter": 1e6,
}
#: Reads of at least this many bytes of an uncompressed TIFF are mapped, not copied.
_MAP_BYTES = 4 << 20

_UNIT_S = {"s": 1.0, "sec": 1.0, "second": 1.0, "seconds": 1.0, "ms": 1e-3, "msec": 1e-3,
           "µs": 1e-6, "us": 1e-6, "μs": 1e-6, "min": 60.0, "h": 3600.0}


def natural_sort_key(name: str) -> list:
    """Sort key that orders embedded numbers by value: ``f2.png`` < ``f10.png``."""
    return [int(tok) if tok.isdigit() else tok.lower() for tok in re.split(r"(\d+)", name)]


def _to_gray(a: np.ndarray) -> np.ndarray:
    """Average colour channels (last axis of size 3 or 4) into one, keeping the dtype."""
    if a.ndim >= 3 and a.shape[-1] in (3, 4):
        g = a[..., :3].mean(axis=-1)
        if np.issubdtype(a.dtype, np.integer):
            g = np.rint(g).astype(a.dtype)
        return g
    return a


class VideoSource(ABC):
    """A recording that is read frame by frame, never all at once.

    Attributes
    ----------
    path : Path or None
        The file or folder (None for in-memory arrays).
    n_frames : int
        Number of frames T.
    shape : (int, int)
        Frame shape (H, W) in pixels.
    dtype : numpy.dtype
        Pixel type of the frames.
    fps : float or None
        Frame rate (Hz) from the metadata, None when the file does not carry it.
    pixel_size_um : float or None
        µm per pixel from the metadata, None when the file does not carry it.
    """

    path: Path | None = None
    n_frames: int = 0
    shape: tuple[int, int] = (0, 0)
    dtype: np.dtype = np.dtype(np.uint16)
    fps: float | None = None
    pixel_size_um: float | None = None

    @abstractmethod
    def read(self, i: int) -> np.ndarray:
        """Frame ``i`` as an array of shape (H, W)."""

    def read_range(self, start: int, stop: int) -> np.ndarray:
        """Frames ``start..stop-1`` as an array of shape (stop - start, H, W)."""
        start, stop = self._check_range(start, stop)
        out = np.empty((stop - start, *self.shape), dtype=self.dtype)
        for k, i in enumerate(range(start, stop)):
            out[k] = self.read(i)
        return out

    def iter_chunks(self, n: int, *, start: int = 0, stop: int | None = None
                    ) -> Iterator[np.ndarray]:
        """Yield consecutive chunks of at most ``n`` frames, arrays of shape (k, H, W).

        ``start``/``stop`` restrict the frames read (chunk ``j`` starts at frame
        ``start + j * n``).
        """
        if n < 1:
            raise InputError(f"{self.name}: chunk size must be >= 1, got {n}")
        start, stop = self._check_range(start, self.n_frames if stop is None else stop)
        for a in range(start, stop, n):
            yield self.read_range(a, min(stop, a + n))

    def __iter__(self) -> Iterator[np.ndarray]:
        for chunk in self.iter_chunks(64):
            yield from chunk

    def __len__(self) -> int:
        return self.n_frames

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release file handles (sources without handles do nothing)."""

    def reopen(self) -> VideoSource:
        """A fresh, independent source on the same data (for worker processes)."""
        if self.path is None:
            return self
        return open_video(self.path)

    def __enter__(self) -> VideoSource:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def name(self) -> str:
        """The file name for messages."""
        return str(self.path) if self.path is not None else "<array>"

    def _check_index(self, i: int) -> int:
        i = int(i)
        if not 0 <= i < self.n_frames:
            raise InputError(
                f"{self.name}: frame {i} does not exist (the recording has {self.n_frames} "
                "frames, numbered from 0)"
            )
        return i

    def _check_range(self, start: int, stop: int) -> tuple[int, int]:
        start, stop = int(start), int(stop)
        if not 0 <= start <= stop <= self.n_frames:
            raise InputError(
                f"{self.name}: frame range {start}..{stop} is outside 0..{self.n_frames}"
            )
        return start, stop

    def __repr__(self) -> str:
        return (f"{type(self).__name__}({self.name!r}, n_frames={self.n_frames}, "
                f"shape={self.shape}, dtype={self.dtype}, fps={self.fps}, "
                f"pixel_size_um={self.pixel_size_um})")


class ArraySource(VideoSource):
    """An in-memory stack (T, H, W) seen as a :class:`VideoSource`.

    Parameters
    ----------
    frames : ndarray, shape (T, H, W)
    fps : float, optional
        Frame rate (Hz).
    pixel_size_um : float, optional
        µm per pixel.
    """

    def __init__(self, frames: np.ndarray, *, fps: float | None = None,
                 pixel_size_um: float | None = None, name: str = "<array>") -> None:
        a = np.asarray(frames)
        if a.ndim == 2:
            a = a[None]
        if a.ndim != 3:
            raise InputError(f"{name}: frames must have shape (T, H, W), got {a.shape}")
        if not (np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)):
            raise InputError(f"{name}: frames must be integer or float images, got {a.dtype}")
        self._a = a
        self._name = name
        self.n_frames = a.shape[0]
        self.shape = (a.shape[1], a.shape[2])
        self.dtype = a.dtype
        self.fps = fps
        self.pixel_size_um = pixel_size_um

    @property
    def name(self) -> str:
        return self._name

    def read(self, i: int) -> np.ndarray:
        return self._a[self._check_index(i)]

    def read_range(self, start: int, stop: int) -> np.ndarray:
        start, stop = self._check_range(start, stop)
        return self._a[start:stop]


# --------------------------------------------------------------------------- TIFF
def _ome_metadata(xml: str) -> tuple[float | None, float | None]:
    """(pixel size µm, fps) from an OME-XML string."""
    try:
        root = ET.fromstring(xml)
    except ET.ParseError:
        return None, None
    pix = next((el for el in root.iter() if el.tag.endswith("}Pixels") or el.tag == "Pixels"),
               None)
    if pix is None:
        return None, None
    size = None
    if pix.get("PhysicalSizeX"):
        unit = pix.get("PhysicalSizeXUnit", "µm")
        scale = _UNIT_UM.get(unit.strip().lower(), _UNIT_UM.get(unit.strip()))
        if scale is not None:
            size = float(pix.get("PhysicalSizeX")) * scale
    fps = None
    if pix.get("TimeIncrement"):
        unit = pix.get("TimeIncrementUnit", "s")
        scale = _UNIT_S.get(unit.strip().lower(), _UNIT_S.get(unit.strip()))
        dt = float(pix.get("TimeIncrement")) * (scale or 1.0)
        fps = 1.0 / dt if dt > 0 else None
    if fps is None:
        planes = [el for el in pix if el.tag.endswith("Plane") and el.get("DeltaT")]
        if len(planes) >= 2:
            unit = planes[0].get("DeltaTUnit", "s")
            scale = _UNIT_S.get(unit.strip().lower(), 1.0)
            dts = np.diff([float(p.get("DeltaT")) * scale for p in planes])
            dt = float(np.median(dts))
            fps = 1.0 / dt if dt > 0 else None
    return (size if size and size > 0 else None), fps


def _tiff_resolution_um(page, ij_unit: str | None) -> float | None:
    """Pixel size from the XResolution tag (pixels per unit) and the unit."""
    tag = page.tags.get("XResolution")
    if tag is None:
        return None
    num, den = tag.value if isinstance(tag.value, tuple) else (tag.value, 1)
    if not num or not den:
        return None
    per_pixel = float(den) / float(num)  # units per pixel
    if ij_unit:
        scale = _UNIT_UM.get(ij_unit.strip().lower(), _UNIT_UM.get(ij_unit.strip()))
        if scale is None:
            return None
        return per_pixel * scale
    unit_tag = page.tags.get("ResolutionUnit")
    unit = int(unit_tag.value) if unit_tag is not None else 2
    if unit == 3:  # centimetre
        return per_pixel * 1e4
    if unit == 2:  # inch: accept only microscope-like sizes (72 dpi defaults are not)
        size = per_pixel * 25400.0
        return size if size <= 50.0 else None
    return None


class TiffSource(VideoSource):
    """Multi-page, ImageJ or OME TIFF; see the module notes."""

    def __init__(self, path: str | os.PathLike) -> None:
        import tifffile

        self.path = Path(path)
        quiet = logging.getLogger("tifffile")  # a damaged file is our InputError, not a log
        level = quiet.level
        quiet.setLevel(logging.CRITICAL)
        try:
            self._tif = tifffile.TiffFile(self.path)
            series = self._tif.series[0]
            axes = series.axes
            shape = tuple(series.shape)
            dtype = np.dtype(series.dtype)
        except Exception as exc:  # tifffile raises many types on corrupt input
            raise InputError(
                f"{self.path}: not a readable TIFF file ({type(exc).__name__}: {exc})"
            ) from None
        finally:
            quiet.setLevel(level)
        self._series = series
        self._rgb = axes.endswith("S") and shape[-1] in (3, 4)
        core = 3 if self._rgb else 2
        if len(shape) < core or not axes[-core:].replace("S", "").endswith("YX"):
            raise InputError(f"{self.path}: TIFF axes {axes!r} {shape} do not end with Y, X")
        lead_axes, lead = axes[:-core], shape[:-core]
        for ax, n in zip(lead_axes, lead, strict=True):
            if ax == "C" and n > 1:
                raise InputError(
                    f"{self.path}: the TIFF holds {n} channels (axes {axes!r}); save the "
                    "channel with the cell as its own file"
                )
        self.n_frames = int(np.prod(lead)) if lead else 1
        self.shape = (int(shape[-core]), int(shape[-core + 1]))
        self.dtype = dtype.newbyteorder("=") if dtype.byteorder not in ("=", "|") else dtype
        # the bytes on disk follow the file's byte order (tifffile reports native dtypes)
        self._file_dtype = (dtype.newbyteorder(self._tif.byteorder) if dtype.itemsize > 1
                            else dtype)
        if self.n_frames == 0 or 0 in self.shape:
            raise InputError(f"{self.path}: the TIFF holds no image data (shape {shape})")
        self._check_not_truncated()
        self._frame_shape = tuple(shape[-core:])
        self._frame_bytes = int(np.prod(self._frame_shape)) * dtype.itemsize
        offset = getattr(series, "dataoffset", None)
        self._offset = None
        if offset is not None and self._tif.pages[0].compression == 1:
            self._offset = int(offset)
            size = os.path.getsize(self.path)
            need = self._offset + self.n_frames * self._frame_bytes
            if need > size:
                complete = max((size - self._offset) // self._frame_bytes, 0)
                raise InputError(
                    f"{self.path}: truncated file: frame {complete} of {self.n_frames} is "
                    f"incomplete ({size} bytes on disk, {need} needed); re-export or copy the "
                    "recording again"
                )
            self._fd = os.open(self.path, os.O_RDONLY)
        self.fps = None
        self.pixel_size_um = None
        self._read_metadata()

    def _check_not_truncated(self) -> None:
        """A file cut short (copy interrupted) is an InputError saying so, not a recording of
        fewer (or empty) frames that tracking would misread."""
        size = os.path.getsize(self.path)
        try:
            ij = self._tif.imagej_metadata or {}
            announced = int(ij.get("images") or 0)
        except (TypeError, ValueError, AttributeError):  # pragma: no cover - odd metadata
            announced = 0
        if announced > self.n_frames:
            raise InputError(
                f"{self.path}: truncated file: its ImageJ header announces {announced} frames, "
                f"only {self.n_frames} can be read ({size} bytes on disk); re-export or copy "
                "the recording again")
        try:
            page = self._tif.pages[0]
            ends = [int(o) + int(c) for o, c in zip(page.dataoffsets, page.databytecounts,
                                                    strict=False)]
        except (AttributeError, TypeError, IndexError, ValueError):  # pragma: no cover
            return
        if ends and max(ends) > size:
            raise InputError(
                f"{self.path}: truncated file: frame 0's data end at byte {max(ends)}, the file "
                f"has {size} bytes; re-export or copy the recording again")

    def _read_metadata(self) -> None:
        tif = self._tif
        page = tif.pages[0]
        if tif.is_ome and tif.ome_metadata:
            self.pixel_size_um, self.fps = _ome_metadata(tif.ome_metadata)
        ij = tif.imagej_metadata if tif.is_imagej else None
        if ij:
            if self.fps is None:
                fint = ij.get("finterval")
                scale = _UNIT_S.get(str(ij.get("tunit", "s")).strip().lower(), 1.0)
                if fint:
                    self.fps = 1.0 / (float(fint) * scale)
                elif ij.get("fps"):
                    self.fps = float(ij["fps"])
            if self.pixel_size_um is None:
                self.pixel_size_um = _tiff_resolution_um(page, str(ij.get("unit", "")) or None)
        elif self.pixel_size_um is None:
            self.pixel_size_um = _tiff_resolution_um(page, None)
        if self.fps is not None and not (np.isfinite(self.fps) and self.fps > 0):
            self.fps = None

    def _decode(self, buf: bytes | np.ndarray, k: int) -> np.ndarray:
        a = np.frombuffer(buf, dtype=self._file_dtype).reshape((k, *self._frame_shape))
        if self._file_dtype != self.dtype:
            a = a.astype(self.dtype)
        return _to_gray(a) if self._rgb else a

    def read(self, i: int) -> np.ndarray:
        return self.read_range(self._check_index(i), i + 1)[0]

    def read_range(self, start: int, stop: int) -> np.ndarray:
        start, stop = self._check_range(start, stop)
        k = stop - start
        if self._offset is not None:
            nbytes = k * self._frame_bytes
            if nbytes >= _MAP_BYTES:
                return self._decode(self._map(start, nbytes), k)
            buf = np.empty(nbytes, dtype=np.uint8)
            got = os.preadv(self._fd, [buf], self._offset + start * self._frame_bytes)
            if got != nbytes:
                bad = start + got // self._frame_bytes
                raise InputError(f"{self.path}: frame {bad} cannot be read (file truncated?)")
            return self._decode(buf, k)
        out = np.empty((k, *self.shape), dtype=self.dtype)
        for j, i in enumerate(range(start, stop)):
            try:
                a = self._series.pages[i].asarray() if len(self._series.pages) > i else \
                    self._tif.asarray(key=i, series=0)
            except Exception as exc:
                raise InputError(
                    f"{self.path}: frame {i} cannot be decoded ({type(exc).__name__}: {exc})"
                ) from None
            a = np.asarray(a)
            if self._rgb:
                a = _to_gray(a)
            if a.shape != self.shape:
                raise InputError(
                    f"{self.path}: frame {i} has shape {a.shape}, expected {self.shape}"
                )
            out[j] = a
        return out

    def _map(self, start: int, nbytes: int) -> np.ndarray:
        """The bytes of frames ``start…`` mapped from the file (copy-on-write): no copy
        from the page cache, and the mapping goes with the last array that uses it, so
        memory stays bounded by the chunks alive however long the file."""
        import mmap

        begin = self._offset + start * self._frame_bytes
        base = begin - begin % mmap.ALLOCATIONGRANULARITY
        try:
            m = mmap.mmap(self._fd, begin - base + nbytes, offset=base,
                          access=mmap.ACCESS_COPY)
        except (OSError, ValueError) as exc:
            raise InputError(f"{self.path}: frames from {start} cannot be read ({exc})") \
                from None
        return np.frombuffer(m, dtype=np.uint8, count=nbytes, offset=begin - base)

    def close(self) -> None:
        if getattr(self, "_fd", None) is not None:
            os.close(self._fd)
            self._fd = None
        if getattr(self, "_tif", None) is not None:
            self._tif.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - never raise from a destructor
            pass


# --------------------------------------------------------------------------- FFmpeg
class FFmpegSource(VideoSource):
    """AVI/MP4/... through PyAV, decoded sequentially."""

    def __init__(self, path: str | os.PathLike) -> None:
        import av

        self.path = Path(path)
        self._av = av
        container = self._open()
        try:
            stream = container.streams.video[0]
            rate = stream.average_rate or stream.guessed_rate
            self.fps = float(rate) if rate else None
            n = int(stream.frames or 0)
            first = next(self._decode_iter(container, 0), None)
            if first is None:
                raise InputError(f"{self.path}: the video holds no decodable frame (frame 0)")
            self.shape = first.shape
            self.dtype = first.dtype
            if n <= 0:
                n = self._count_packets()
            self.n_frames = n
        finally:
            container.close()
        self.pixel_size_um = None
        self._container = None
        self._gen = None
        self._cursor = 0

    def _open(self):
        av = self._av
        try:
            container = av.open(str(self.path))
        except av.error.FFmpegError as exc:
            raise InputError(f"{self.path}: not a readable video file ({exc})") from None
        if not container.streams.video:
            container.close()
            raise InputError(f"{self.path}: the file has no video stream")
        ctx = container.streams.video[0].codec_context
        if ctx is None or not getattr(ctx, "name", None) or ctx.name == "none":
            container.close()
            raise InputError(
                f"{self.path}: unsupported codec (FFmpeg has no decoder for this video stream); "
                "convert the recording to TIFF or a common codec (FFV1, H.264, MJPEG)"
            )
        return container

    def _decode_iter(self, container, start_index: int):
        av = self._av
        stream = container.streams.video[0]
        i = start_index
        try:
            for frame in container.decode(stream):
                comps = frame.format.components
                deep = bool(comps) and max(c.bits for c in comps) > 8
                yield frame.to_ndarray(format="gray16le" if deep else "gray")
                i += 1
        except av.error.FFmpegError as exc:
            name = getattr(stream.codec_context, "name", "?")
            raise InputError(
                f"{self.path}: frame {i} cannot be decoded (codec {name!r}: {exc}); the file "
                "may be corrupt or truncated, or the codec unsupported"
            ) from None

    def _count_packets(self) -> int:
        container = self._open()
        try:
            stream = container.streams.video[0]
            return sum(1 for pkt in container.demux(stream) if pkt.size)
        except self._av.error.FFmpegError as exc:
            raise InputError(f"{self.path}: cannot read the video's packets ({exc})") from None
        finally:
            container.close()

    def _rewind(self) -> None:
        if self._container is not None:
            self._container.close()
        self._container = self._open()
        self._gen = self._decode_iter(self._container, 0)
        self._cursor = 0

    def read(self, i: int) -> np.ndarray:
        i = self._check_index(i)
        if self._gen is None or i < self._cursor:
            self._rewind()
        frame = None
        while self._cursor <= i:
            frame = next(self._gen, None)
            if frame is None:
                raise InputError(
                    f"{self.path}: truncated video: frame {self._cursor} of {self.n_frames} "
                    "could not be read"
                )
            self._cursor += 1
        if frame.shape != self.shape:
            raise InputError(f"{self.path}: frame {i} has shape {frame.shape}, expected "
                             f"{self.shape}")
        return frame

    def close(self) -> None:
        if self._container is not None:
            self._container.close()
            self._container = None
            self._gen = None


# --------------------------------------------------------------------------- folders
class ImageFolderSource(VideoSource):
    """A folder of numbered single images, in natural sort order."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        files = [f for f in self.path.iterdir()
                 if f.is_file() and f.suffix.lower() in IMAGE_SUFFIXES and not
                 f.name.startswith(".")]
        if not files:
            raise InputError(
                f"{self.path}: the folder holds no images ({', '.join(IMAGE_SUFFIXES)})"
            )
        files.sort(key=lambda f: natural_sort_key(f.name))
        self.files = files
        first = self._load(0)
        self.shape = first.shape
        self.dtype = first.dtype
        self.n_frames = len(files)
        self.fps = None
        self.pixel_size_um = None
        if files[0].suffix.lower() in (".tif", ".tiff"):
            try:
                src = TiffSource(files[0])
                self.pixel_size_um = src.pixel_size_um
                self.fps = None
                src.close()
            except InputError:
                pass

    def _load(self, i: int) -> np.ndarray:
        f = self.files[i]
        try:
            if f.suffix.lower() in (".tif", ".tiff"):
                import tifffile

                a = tifffile.imread(f, key=0)
            else:
                from PIL import Image

                with Image.open(f) as im:
                    a = np.asarray(im)
        except Exception as exc:
            raise InputError(
                f"{f}: frame {i} of folder {self.path} cannot be read "
                f"({type(exc).__name__}: {exc})"
            ) from None
        a = _to_gray(np.asarray(a))
        if a.ndim != 2:
            raise InputError(f"{f}: frame {i} is not a 2-D image (shape {a.shape})")
        return a

    def read(self, i: int) -> np.ndarray:
        i = self._check_index(i)
        a = self._load(i)
        if a.shape != self.shape:
            raise InputError(
                f"{self.files[i]}: frame {i} has shape {a.shape}, but frame 0 "
                f"({self.files[0].name}) has {self.shape}; all images must have one size"
            )
        return a.astype(self.dtype, copy=False)


# --------------------------------------------------------------------------- ND2
class ND2Source(VideoSource):
    """Nikon ND2 through the optional ``nd2`` package."""

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        try:
            import nd2
        except ImportError:
            raise InputError(
                f"{self.path}: reading ND2 files needs the optional package 'nd2' "
                "(pip install nd2, or pip install 'flagella[nd2]'); or export the recording "
                "as TIFF"
            ) from None
        try:
            self._f = nd2.ND2File(self.path)
            sizes = dict(self._f.sizes)
        except Exception as exc:
            raise InputError(f"{self.path}: not a readable ND2 file ({exc})") from None
        if sizes.get("C", 1) > 1:
            raise InputError(f"{self.path}: the ND2 holds {sizes['C']} channels; export one")
        self.shape = (int(sizes["Y"]), int(sizes["X"]))
        self.n_frames = int(np.prod([v for k, v in sizes.items() if k not in "YXCS"]) or 1)
        self.dtype = np.dtype(self._f.dtype)
        try:
            self.pixel_size_um = float(self._f.voxel_size().x) or None
        except Exception:  # noqa: BLE001 - metadata is optional
            self.pixel_size_um = None
        self.fps = None
        try:
            for loop in self._f.experiment or []:
                period = getattr(getattr(loop, "parameters", None), "periodMs", None)
                if period:
                    self.fps = 1000.0 / float(period)
                    break
        except Exception:  # noqa: BLE001 - metadata is optional
            self.fps = None

    def read(self, i: int) -> np.ndarray:
        i = self._check_index(i)
        try:
            a = np.asarray(self._f.read_frame(i))
        except Exception as exc:
            raise InputError(f"{self.path}: frame {i} cannot be read ({exc})") from None
        return _to_gray(np.squeeze(a))

    def close(self) -> None:
        if getattr(self, "_f", None) is not None:
            self._f.close()


# --------------------------------------------------------------------------- camera files
class FormatSource(VideoSource):
    """A recording read by :mod:`flagella.io.formats` (MRAW, CINE, CZI, LIF), in grey.

    Besides the :class:`VideoSource` attributes: ``bit_depth`` (significant bits per pixel,
    int or None) and ``metadata`` (dict: what else the file says).
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self._reader = _formats.open_reader(path)
        r = self._reader
        self.path, self.n_frames, self.shape, self.dtype = r.path, r.n_frames, r.shape, r.dtype
        self.fps, self.pixel_size_um = r.fps, r.pixel_size_um
        self.bit_depth, self.metadata = r.bit_depth, dict(r.metadata)

    def read(self, i: int) -> np.ndarray:
        i = self._check_index(i)
        return self.read_range(i, i + 1)[0]

    def read_range(self, start: int, stop: int) -> np.ndarray:
        start, stop = self._check_range(start, stop)
        return _to_gray(self._reader.read_range(start, stop))

    def close(self) -> None:
        if getattr(self, "_reader", None) is not None:
            self._reader.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - never raise from a destructor
            pass


# --------------------------------------------------------------------------- entry points
def _lower_suffix(path: Path) -> str:
    return path.suffix.lower()


def is_video_path(path: str | os.PathLike) -> bool:
    """True when ``path`` looks like a recording :func:`open_video` reads.

    A file with a video suffix (:data:`VIDEO_SUFFIXES`) or a folder holding images
    (:data:`IMAGE_SUFFIXES`). Only names are checked (and a folder's listing), never contents.
    """
    p = Path(path)
    if p.is_dir():
        try:
            return any(f.suffix.lower() in IMAGE_SUFFIXES for f in p.iterdir() if f.is_file())
        except OSError:
            return False
    suffix = _lower_suffix(p)
    return suffix in VIDEO_SUFFIXES and (suffix not in _formats.SUFFIXES
                                         or _formats.is_recording(p))


def open_video(path: str | os.PathLike) -> VideoSource:
    """Open a recording for streaming reads.

    Parameters
    ----------
    path : path-like
        A TIFF/OME-TIFF, an FFmpeg-readable video, an ND2 file, a camera or microscope
        file of :mod:`flagella.io.formats` (MRAW, CINE, CZI, LIF) or a folder of images.

    Returns
    -------
    VideoSource

    Raises
    ------
    InputError
        Missing file, unknown type, unreadable or truncated data, empty folder.
    """
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: no such file or folder")
    if p.is_dir():
        return ImageFolderSource(p)
    suffix = _lower_suffix(p)
    if p.stat().st_size == 0:
        raise InputError(f"{p}: the file is empty (0 bytes)")
    if suffix in TIFF_SUFFIXES:
        return TiffSource(p)
    if suffix in FFMPEG_SUFFIXES:
        return FFmpegSource(p)
    if suffix == ".nd2":
        return ND2Source(p)
    if suffix in _formats.SUFFIXES:
        return FormatSource(p)
    raise InputError(
        f"{p}: unknown recording type {suffix!r}; expected TIFF, an FFmpeg video "
        f"({', '.join(FFMPEG_SUFFIXES)}), ND2, Photron MRAW (.cih/.cihx), Phantom CINE, "
        "Zeiss CZI, Leica LIF or a folder of images"
    )
