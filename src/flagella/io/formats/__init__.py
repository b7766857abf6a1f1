"""Readers of high-speed camera and microscope files, each through an optional package.

==============  =========================  ===========  =====================================
Suffix          Recording                  Extra        From the file's metadata
==============  =========================  ===========  =====================================
.cih .cihx      Photron MRAW (+ .mraw)     ``mraw``     frame rate, bit depth
.cine           Phantom CINE               ``cine``     frame rate, bit depth
.czi            Zeiss CZI                  ``czi``      pixel size, frame rate (TimeStamps)
.lif            Leica LIF                  ``lif``      pixel size, frame rate, bit depth
==============  =========================  ===========  =====================================

What a file lacks (no camera file knows the objective, so MRAW and CINE have no pixel size)
is asked for by name (``--pixel-size-um``, ``--fps``) when tracking starts. A missing
package is an :class:`~flagella.errors.InputError` naming the extra to install
(``pip install 'flagella[mraw]'``). :class:`flagella.io.video.FormatSource` wraps these
readers as :class:`~flagella.io.video.VideoSource`\\ s; nothing here imports that module.
"""

from __future__ import annotations

import os
from pathlib import Path

from flagella.io.formats._base import FrameReader
from flagella.io.formats.leica import LeicaReader
from flagella.io.formats.phantom import PhantomReader
from flagella.io.formats.photron import PhotronReader, header_of
from flagella.io.formats.zeiss import ZeissReader

__all__ = ["FrameReader", "READERS", "SUFFIXES", "is_recording", "open_reader"]

#: Reader of each suffix (lower case).
READERS: dict[str, type[FrameReader]] = {
    ".cih": PhotronReader, ".cihx": PhotronReader, ".mraw": PhotronReader,
    ".cine": PhantomReader, ".czi": ZeissReader, ".lif": LeicaReader,
}
#: Suffixes of the recordings read here.
SUFFIXES = tuple(READERS)


def is_recording(path: str | os.PathLike) -> bool:
    """True when ``path`` names a recording read here, by its name only.

    A Photron pair is one recording: its header (``.cih``/``.cihx``) counts, and so does a
    ``.mraw`` without one beside it (opening it then says the header is missing), so a
    folder of pairs lists each recording once.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".mraw":
        return header_of(p) is None
    return suffix in READERS


def open_reader(path: str | os.PathLike) -> FrameReader:
    """The reader of ``path`` (a suffix of :data:`SUFFIXES`)."""
    p = Path(path)
    return READERS[p.suffix.lower()](p)

