"""What a reader of a camera or microscope file gives :class:`flagella.io.video.FormatSource`.

A reader knows one file format; it never imports :mod:`flagella.io.video` (that module
imports this package to dispatch, so the dependency runs one way only). Frames come back as
the file stores them, (k, H, W) grey or (k, H, W, 3) colour; the source makes them grey.
"""

from __future__ import annotations

import importlib
import os
from pathlib import Path

import numpy as np

from flagella.errors import InputError

__all__ = ["FrameReader", "import_optional", "check_frames_fit"]


class FrameReader:
    """One recording in a camera or microscope file, read frame range by frame range.

    Attributes
    ----------
    path : Path
        The file the recording is read from (for a Photron pair, its ``.cih``/``.cihx``).
    n_frames : int
        Number of frames T.
    shape : (int, int)
        Frame shape (H, W) in pixels.
    dtype : numpy.dtype
        Pixel type of the frames as stored.
    fps : float or None
        Frame rate (Hz) from the file's metadata; None when the file does not carry it.
    pixel_size_um : float or None
        µm per pixel in the sample plane from the file's metadata; None when it has none.
    bit_depth : int or None
        Significant bits per pixel (e.g. 12 for a 12-bit sensor stored in 16-bit words).
    metadata : dict
        What else the file says (camera, sensor pixel pitch, ...), for messages and records.
    """

    format_name = "recording"
    path: Path
    n_frames: int = 0
    shape: tuple[int, int] = (0, 0)
    dtype: np.dtype = np.dtype(np.uint16)
    fps: float | None = None
    pixel_size_um: float | None = None
    bit_depth: int | None = None

    def __init__(self) -> None:
        self.metadata: dict = {}

    def read_range(self, start: int, stop: int) -> np.ndarray:  # pragma: no cover - abstract
        """Frames ``start..stop-1``: shape (k, H, W), or (k, H, W, 3) for colour."""
        raise NotImplementedError

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release file handles."""


def import_optional(module: str, *, package: str, extra: str, path: Path, what: str):
    """Import the optional package a format needs, or an InputError that names the extra.

    Parameters
    ----------
    module : str
        The module to import (e.g. ``"pyMRAW"``).
    package : str
        Its name on PyPI.
    extra : str
        The flagella extra that installs it (``pip install 'flagella[EXTRA]'``).
    path : Path
        The file being opened, for the message.
    what : str
        The format in words ("Photron MRAW").
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise InputError(
            f"{path}: reading {what} files needs the optional package '{package}' "
            f"(pip install 'flagella[{extra}]'); or export the recording as TIFF "
            f"({type(exc).__name__}: {exc})") from None


def check_frames_fit(path: Path, *, data_offset: int, frame_bytes: int, n_frames: int) -> None:
    """An InputError when a file is too short for the frames its header announces."""
    size = os.path.getsize(path)
    need = data_offset + n_frames * frame_bytes
    if need > size:
        complete = max((size - data_offset) // frame_bytes, 0) if frame_bytes else 0
        raise InputError(
            f"{path}: truncated file: frame {complete} of {n_frames} is incomplete ({size} "
            f"bytes on disk, {need} needed); re-export or copy the recording again")

