"""Camera and microscope files built byte by byte to their published layouts, for the tests
of :mod:`flagella.io.formats` (where the reading library has no writer).

Each builder follows a public description of the format, written out here field by field,
never the reading library's own structure definitions:

* Phantom CINE: Vision Research, "The CINE File Format" (SDK release 640): CINEFILEHEADER
  (44 bytes), BITMAPINFOHEADER (40 bytes), SETUP, the 64-bit image offsets, and per image an
  annotation (AnnotationSize first; 8 = empty), ImageSize and the pixels, rows bottom-up.
  SETUP offsets of the fields written (bytes from the SETUP's start, as summed from the
  document's structure listing with 1-byte packing): FrameRate16 0, Mark "ST" 140, Length
  142, ImWidth 737, ImHeight 739, FrameRate 768, CFA 808, RealBPP 896. Cross-check: the
  MultimediaWiki "Phantom Cine" page finds the "ST" mark at file offset 0xE0 = 44 + 40 + 140.
* Zeiss CZI: the ZISRAW container (ZISRAW File Format Design Specification 1.2.2 as laid out
  in the libCZI documentation): 32-byte segment headers (id, allocated and used size),
  ZISRAWFILE (version at byte 32, the GUIDs at 48 and 64, as ExifTool's ZISRAW tag table
  lists), ZISRAWSUBBLOCK with its DV directory entry, ZISRAWDIRECTORY, ZISRAWMETADATA (XML),
  and a ZISRAWATTACH "TimeStamps" (CZTIMS: size, count, float64 seconds) with its
  ZISRAWATTDIR.
* Leica LIF: the container Bio-Formats' LIFReader documents (and readlif follows): blocks
  starting 0x70, a 4-byte length, 0x2A; the header block's XML (UTF-16LE, length in
  characters); memory blocks with a 64-bit size (LIF version 2), 0x2A, the block id (UTF-16LE)
  and the pixels. Dimension lengths in metres and seconds over NumberOfElements - 1 steps.
* Photron MRAW, 12 bits: pyMRAW writes only 8 and 16 bits; the 12-bit packing (two pixels
  in three bytes, most significant bits first) and the text CIH are written here.
"""

from __future__ import annotations

import struct
import uuid
from pathlib import Path

import numpy as np

CINE_SETUP_SIZE = 12432  # the release-640+ SETUP (what pycine reads), zero-padded here
_SETUP = {"FrameRate16": (0, "<H"), "Mark": (140, "<2s"), "Length": (142, "<H"),
          "ImWidth": (737, "<H"), "ImHeight": (739, "<H"), "FrameRate": (768, "<I"),
          "CFA": (808, "<I"), "RealBPP": (896, "<I")}


def write_cine(path: Path, frames: np.ndarray, *, fps: int, real_bpp: int,
               pels_per_metre: int = 50_000, annotation: bytes = b"") -> Path:
    """A grey CINE of ``frames`` (T, H, W) uint8 or uint16, stored bottom-up."""
    frames = np.asarray(frames)
    t, h, w = frames.shape
    bits = 8 * frames.dtype.itemsize
    off_setup = 44 + 40
    off_offsets = off_setup + CINE_SETUP_SIZE
    first_image = off_offsets + 8 * t
    image_bytes = h * w * frames.dtype.itemsize
    per_image = 8 + len(annotation) + image_bytes
    offsets = [first_image + i * per_image for i in range(t)]
    cfh = struct.pack("<2sHHHiIiIIII8s", b"CI", 44, 0, 1, 0, t, 0, t, 44, off_setup,
                      off_offsets, b"\0" * 8)
    bih = struct.pack("<IiiHHIIiiII", 40, w, h, 1, bits, 0, image_bytes, pels_per_metre,
                      pels_per_metre, 0, 0)
    setup = bytearray(CINE_SETUP_SIZE)
    for name, value in (("FrameRate16", min(fps, 65535)), ("Mark", b"ST"),
                        ("Length", CINE_SETUP_SIZE), ("ImWidth", w), ("ImHeight", h),
                        ("FrameRate", fps), ("CFA", 0), ("RealBPP", real_bpp)):
        off, fmt = _SETUP[name]
        struct.pack_into(fmt, setup, off, value)
    with open(path, "wb") as fh:
        fh.write(cfh + bih + bytes(setup) + struct.pack(f"<{t}q", *offsets))
        for fr in frames:
            fh.write(struct.pack("<I", 8 + len(annotation)) + annotation)
            fh.write(struct.pack("<I", image_bytes))
            fh.write(np.ascontiguousarray(fr[::-1]).astype(fr.dtype.newbyteorder("<"))
                     .tobytes())
    return Path(path)


# ----------------------------------------------------------------------------------- CZI
def _segment(sid: str, body: bytes) -> bytes:
    allocated = -(-len(body) // 32) * 32
    return (struct.pack("<16sqq", sid.encode(), allocated, len(body))
            + body + b"\0" * (allocated - len(body)))


def _dv_entry(pixel_type: int, file_position: int, dims: list[tuple[str, int, int]]) -> bytes:
    head = struct.pack("<2siqiiB5si", b"DV", pixel_type, file_position, 0, 0, 0, b"\0" * 5,
                       len(dims))
    return head + b"".join(struct.pack("<4siifi", d.encode(), start, size, 0.0, size)
                           for d, start, size in dims)


def _a1_entry(file_position: int, content_type: str, name: str) -> bytes:
    return struct.pack("<2s10sqi16s8s80s", b"A1", b"\0" * 10, file_position, 0,
                       uuid.uuid4().bytes, content_type.encode(), name.encode())


def czi_metadata_xml(*, pixel_size_um: float | None, size_t: int | None) -> str:
    """The ImageDocument fragment a CZI carries: Scaling (metres) and the image's SizeT."""
    scaling = "" if pixel_size_um is None else (
        "<Scaling><Items>"
        f'<Distance Id="X"><Value>{pixel_size_um * 1e-6!r}</Value></Distance>'
        f'<Distance Id="Y"><Value>{pixel_size_um * 1e-6!r}</Value></Distance>'
        "</Items></Scaling>")
    size = "" if size_t is None else f"<Information><Image><SizeT>{size_t}</SizeT>" \
                                     "</Image></Information>"
    return f"<ImageDocument><Metadata>{size}{scaling}</Metadata></ImageDocument>"


def write_czi(path: Path, frames: np.ndarray, *, pixel_size_um: float | None,
              timestamps_s: np.ndarray | None, size_t: int | None = None,
              planes: list[tuple[int, int]] | None = None) -> Path:
    """An uncompressed Gray16 (or Gray8) CZI of ``frames`` (k, H, W): plane ``i`` at
    ``planes[i]`` = (T, C) (default: a time series of one channel, T = i, C = 0)."""
    frames = np.asarray(frames)
    t, h, w = frames.shape
    planes = planes or [(i, 0) for i in range(t)]
    pixel_type = {1: 0, 2: 1}[frames.dtype.itemsize]  # Gray8, Gray16
    out = bytearray(b"\0" * (32 + 512))  # file header segment, written last
    entries = []
    for i, fr in enumerate(frames):
        pos = len(out)
        dims = [("X", 0, w), ("Y", 0, h), ("T", planes[i][0], 1), ("C", planes[i][1], 1)]
        entry = _dv_entry(pixel_type, pos, dims)
        data = np.ascontiguousarray(fr).astype(fr.dtype.newbyteorder("<")).tobytes()
        body = struct.pack("<iiq", 0, 0, len(data)) + entry
        body += b"\0" * max(240 - len(entry), 0) + data  # the fixed part fills 256 bytes
        out += _segment("ZISRAWSUBBLOCK", body)
        entries.append(entry)
    att_pos = None
    if timestamps_s is not None:
        ts = np.asarray(timestamps_s, dtype="<f8")
        data = struct.pack("<ii", 8 + ts.nbytes, ts.size) + ts.tobytes()
        att_pos = len(out)
        body = (struct.pack("<i12s", len(data), b"\0" * 12)
                + _a1_entry(att_pos, "CZTIMS", "TimeStamps") + b"\0" * 112 + data)
        out += _segment("ZISRAWATTACH", body)
    xml = czi_metadata_xml(pixel_size_um=pixel_size_um, size_t=size_t).encode()
    meta_pos = len(out)
    out += _segment("ZISRAWMETADATA", struct.pack("<ii", len(xml), 0) + b"\0" * 248 + xml)
    dir_pos = len(out)
    out += _segment("ZISRAWDIRECTORY",
                    struct.pack("<i", len(entries)) + b"\0" * 124 + b"".join(entries))
    attdir_pos = 0
    if att_pos is not None:
        attdir_pos = len(out)
        out += _segment("ZISRAWATTDIR", struct.pack("<i", 1) + b"\0" * 252
                        + _a1_entry(att_pos, "CZTIMS", "TimeStamps"))
    guid = uuid.uuid4().bytes
    header = struct.pack("<iiii16s16siqqiq", 1, 0, 0, 0, guid, guid, 0, dir_pos, meta_pos, 0,
                         attdir_pos)
    out[:32 + 512] = _segment("ZISRAWFILE", header + b"\0" * (512 - len(header)))
    Path(path).write_bytes(bytes(out))
    return Path(path)


# ----------------------------------------------------------------------------------- LIF
def lif_xml(*, name: str, shape: tuple[int, int, int], bits: int, pixel_size_um: float,
            fps: float | None, block_id: str, block_size: int) -> str:
    """The LMSDataContainerHeader of one time-series image (X, Y, T; one channel)."""
    t, h, w = shape
    nbytes = 1 if bits <= 8 else 2
    dims = [(1, w, (w - 1) * pixel_size_um * 1e-6, "m", nbytes),
            (2, h, (h - 1) * pixel_size_um * 1e-6, "m", nbytes * w)]
    if t > 1:
        dims.append((4, t, (t - 1) / fps if fps else 0.0, "s", nbytes * w * h))
    dim_xml = "".join(
        f'<DimensionDescription DimID="{d}" NumberOfElements="{n}" Origin="0" '
        f'Length="{length!r}" Unit="{unit}" BitInc="0" BytesInc="{inc}"/>'
        for d, n, length, unit, inc in dims)
    return (
        '<LMSDataContainerHeader Version="2"><Element Name="project.lif" Visibility="1">'
        '<Data><Experiment/></Data><Memory Size="0" MemoryBlockID="MemBlock_0"/><Children>'
        f'<Element Name="{name}" Visibility="1"><Data><Image><ImageDescription><Channels>'
        f'<ChannelDescription DataType="0" ChannelTag="0" Resolution="{bits}" Min="0" '
        f'Max="{2 ** bits - 1}" Unit="" LUTName="Gray" IsLUTInverted="0" BytesInc="0" '
        'BitInc="0"/></Channels>'
        f"<Dimensions>{dim_xml}</Dimensions></ImageDescription></Image></Data>"
        f'<Memory Size="{block_size}" MemoryBlockID="{block_id}"/><Children/></Element>'
        "</Children></Element></LMSDataContainerHeader>")


def _lif_block(payload: bytes, block_id: str) -> bytes:
    ident = block_id.encode("utf-16-le")
    head = struct.pack("<II", 0x70, 0) + b"\x2a" + struct.pack("<Q", len(payload))
    return head + b"\x2a" + struct.pack("<I", len(block_id)) + ident + payload


def write_lif(path: Path, frames: np.ndarray, *, pixel_size_um: float, fps: float | None,
              bits: int, name: str = "cell") -> Path:
    """A LIF project holding one X-Y-T image of ``frames`` (T, H, W) uint8 or uint16."""
    frames = np.asarray(frames)
    data = np.ascontiguousarray(frames).astype(frames.dtype.newbyteorder("<")).tobytes()
    xml = lif_xml(name=name, shape=frames.shape, bits=bits, pixel_size_um=pixel_size_um,
                  fps=fps, block_id="MemBlock_1", block_size=len(data))
    text = xml.encode("utf-16-le")
    header = (struct.pack("<II", 0x70, len(text) + 5) + b"\x2a"
              + struct.pack("<I", len(xml)) + text)
    Path(path).write_bytes(header + _lif_block(data, "MemBlock_1"))
    return Path(path)


# ----------------------------------------------------------------------------- MRAW 12 bit
def pack_12bit(frames: np.ndarray) -> bytes:
    """Two 12-bit pixels in three bytes, most significant bits first."""
    v = np.asarray(frames, dtype=np.uint16).ravel()
    assert v.size % 2 == 0 and v.max() < 4096
    a, b = v[0::2], v[1::2]
    out = np.empty((a.size, 3), dtype=np.uint8)
    out[:, 0] = a >> 4
    out[:, 1] = ((a & 0xF) << 4) | (b >> 8)
    out[:, 2] = b & 0xFF
    return out.tobytes()


def write_mraw_12bit(cih: Path, frames: np.ndarray, *, fps: int) -> Path:
    """A 12-bit packed MRAW and its text CIH (the header fields PFV writes)."""
    t, h, w = np.asarray(frames).shape
    cih.with_suffix(".mraw").write_bytes(pack_12bit(frames))
    cih.write_text("#Camera Information Header\n"
                   f"Record Rate(fps) : {fps}\nShutter Speed(s) : 1/{fps}\n"
                   f"Total Frame : {t}\nOriginal Total Frame : {t}\nStart Frame : 0\n"
                   f"Image Width : {w}\nImage Height : {h}\nColor Type : Mono\n"
                   "Color Bit : 12\nFile Format : MRaw\nEffectiveBit Depth : 12\n"
                   "EffectiveBit Side : Lower\nCamera Type : FASTCAM test\n\n")
    return cih
