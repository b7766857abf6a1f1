"""Leica LIF projects (LAS X), ``.lif``: the time series of one image in the project.

Read through the optional package readlif (``pip install 'flagella[lif]'``): its parser of
the LIF container (an XML header in UTF-16, then memory blocks) and its frame reader. A
project often holds several images: the one that is a time series (T > 1) is read when
there is exactly one, else the images are listed and one is asked for (export it).

Pixel size from the X dimension's ``Length`` (metres, over ``NumberOfElements - 1``
intervals); frame rate from the T dimension's (seconds), both as readlif computes them; bit
depth from the channel's ``Resolution``. Several channels, Z planes or tiles are refused.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from flagella.errors import InputError
from flagella.io.formats._base import FrameReader, import_optional

__all__ = ["LeicaReader"]


class LeicaReader(FrameReader):
    """The time series in a Leica ``.lif`` project."""

    format_name = "Leica LIF"

    def __init__(self, path: str | os.PathLike) -> None:
        super().__init__()
        self.path = Path(path)
        reader = import_optional("readlif.reader", package="readlif", extra="lif",
                                 path=self.path, what=self.format_name)
        # readlif reads frames through the handle it was given (given a name, it opens the
        # file for every frame and never closes it)
        self._fh = open(self.path, "rb")  # closed by close()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # readlif warns on a truncated file
                images = list(reader.LifFile(self._fh).get_iter_image())
            self._img = self._choose(images)
            self._set_geometry(self._img)
        except UserWarning as exc:
            self.close()
            raise InputError(f"{self.path}: truncated file ({exc}); re-export or copy the "
                             "recording again") from None
        except InputError:
            self.close()
            raise
        except Exception as exc:  # noqa: BLE001 - readlif raises ValueError, KeyError, ...
            self.close()
            raise InputError(f"{self.path}: not a readable LIF file "
                             f"({type(exc).__name__}: {exc})") from None

    def _choose(self, images):
        if not images:
            raise InputError(f"{self.path}: the LIF project holds no image")
        series = [im for im in images if int(im.dims.t) > 1]
        if len(images) == 1 or len(series) == 1:
            return images[0] if len(images) == 1 else series[0]
        listing = "; ".join(f"{im.name!r} ({int(im.dims.t)} frames)" for im in images)
        raise InputError(
            f"{self.path}: the LIF project holds {len(images)} images ({listing}) and "
            f"{len(series) or 'none'} of them {'is a' if len(series) == 1 else 'are'} time "
            "series; export the one to analyse (LAS X: File > Export, TIFF)")

    def _set_geometry(self, img) -> None:
        d = img.dims
        for n, what in ((img.channels, "channels"), (d.z, "Z planes"), (d.m, "tiles")):
            if int(n) > 1:
                raise InputError(f"{self.path}: image {img.name!r} holds {int(n)} {what}; "
                                 "export the time series of one channel as its own file")
        if tuple(img.display_dims) != (1, 2):
            raise InputError(f"{self.path}: image {img.name!r} is not a series of X-Y frames "
                             f"(dimensions {img.display_dims}); export it as TIFF")
        self.n_frames, self.shape = int(d.t), (int(d.y), int(d.x))
        self.bit_depth = int(img.bit_depth[0])
        self.dtype = np.dtype(np.uint8 if self.bit_depth <= 8 else np.uint16)
        offset, length = img.offsets
        need = self.n_frames * self.shape[0] * self.shape[1] * self.dtype.itemsize
        size = os.path.getsize(self.path)
        if length < need or offset + need > size:
            raise InputError(
                f"{self.path}: truncated file: image {img.name!r} needs {need} bytes of "
                f"pixels, {max(min(length, size - offset), 0)} are stored; re-export or "
                "copy the recording again")
        sx, st = img.scale_n.get(1), img.scale_n.get(4)
        self.pixel_size_um = 1.0 / sx if sx and np.isfinite(sx) and sx > 0 else None
        self.fps = float(st) if st and np.isfinite(st) and st > 0 else None
        self.metadata = {"format": self.format_name, "image": img.name,
                         "bit_depth": self.bit_depth}

    def read_range(self, start: int, stop: int) -> np.ndarray:
        out = np.empty((stop - start, *self.shape), dtype=self.dtype)
        for k, t in enumerate(range(start, stop)):
            try:
                out[k] = np.asarray(self._img.get_frame(z=0, t=t, c=0))
            except Exception as exc:  # noqa: BLE001 - PIL/readlif errors of any kind
                raise InputError(f"{self.path}: frame {t} cannot be read "
                                 f"({type(exc).__name__}: {exc})") from None
        return out

    def close(self) -> None:
        if getattr(self, "_fh", None) is not None:
            self._fh.close()
            self._fh = None
