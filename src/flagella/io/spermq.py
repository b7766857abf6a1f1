"""Reader of SpermQ / SpermQ-MF coordinate tables (``…_coordX.txt``, ``…_coordY.txt``,
``…_coordZ.txt``).

The ImageJ plug-ins SpermQ (2D) and SpermQ-MF (3D, multifocal imaging; Hansen et al.,
doi 10.1101/2020.05.16.099390) write one tab-separated table per axis:

* line 1: a title (``time<TAB>arc length (micron)``);
* line 2: an empty cell, then the arclength of each column from the head end, µm;
* then one line per frame: the frame index, then one coordinate (µm) per column; an empty
  cell (or a row that ends early) is a point not tracked in that frame;
* after an empty line, the plug-in's credit lines (in Latin-1: the byte 0xA9).

The number format is the recording machine's: decimal commas (``0,550``) or points. Any one
of the three files, or the folder holding them, names the recording; without a ``coordZ``
table it is a 2D recording. The frame rate is not in the files (give ``fps``).

The real files hold tracking defects (frames whose proximal part was lost, a spurious
segment before the head, isolated distal fragments, unreliable depth near the head):
:func:`read_spermq` handles them with :func:`flagella.io.defects.clean_midlines` unless
``clean=False`` and records what it did in ``Recording.meta["defects"]``.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from flagella.errors import InputError
from flagella.io.recording import Recording
from flagella.io.validate import COORDINATE_LIMIT_UM, check_allocation

__all__ = ["read_spermq", "spermq_files", "is_spermq_path", "parse_spermq_table",
           "write_spermq_tables"]

_NAME = re.compile(r"^(?P<stem>.*)_coord(?P<axis>[XYZ])\.txt$", re.IGNORECASE)


def _sets_in(folder: Path) -> dict[str, dict[str, Path]]:
    sets: dict[str, dict[str, Path]] = {}
    for f in sorted(folder.iterdir()):
        m = _NAME.match(f.name)
        if m and f.is_file():
            sets.setdefault(m["stem"], {})[m["axis"].upper()] = f
    return sets


def is_spermq_path(path: str | os.PathLike) -> bool:
    """True for a ``…_coordX/Y/Z.txt`` file or a folder holding exactly one such set."""
    p = Path(path)
    if p.is_file():
        return bool(_NAME.match(p.name))
    if p.is_dir():
        try:
            return len(_sets_in(p)) == 1
        except OSError:
            return False
    return False


def spermq_files(path: str | os.PathLike) -> dict[str, Path]:
    """The tables of one recording: ``{"X": path, "Y": path[, "Z": path]}``.

    Raises
    ------
    InputError
        No set, several sets in a folder, or the X or Y table missing.
    """
    p = Path(path)
    if not p.exists():
        raise InputError(f"{p}: no such file or folder")
    if p.is_dir():
        sets = _sets_in(p)
        if not sets:
            raise InputError(f"{p}: no SpermQ coordinate tables (…_coordX.txt, …_coordY.txt"
                             ", …_coordZ.txt) in this folder")
        if len(sets) > 1:
            names = ", ".join(f"{s}_coordX.txt" for s in sorted(sets)[:4])
            raise InputError(f"{p}: holds {len(sets)} SpermQ recordings ({names}"
                             f"{', ...' if len(sets) > 4 else ''}); name one of their files")
        stem, found = next(iter(sets.items()))
        folder = p
    else:
        m = _NAME.match(p.name)
        if not m:
            raise InputError(f"{p}: not a SpermQ coordinate table (expected a name ending in "
                             "_coordX.txt, _coordY.txt or _coordZ.txt)")
        stem, folder = m["stem"], p.parent
        found = _sets_in(folder).get(stem, {})
    missing = [a for a in "XY" if a not in found]
    if missing:
        raise InputError(f"{folder / stem}: the SpermQ table(s) "
                         f"{', '.join(f'{stem}_coord{a}.txt' for a in missing)} are missing "
                         "beside the others; x and y are both needed (z is optional)")
    return dict(found)


def _decode(path: Path) -> str:
    raw = path.read_bytes()
    if b"\x00" in raw[:4096]:
        raise InputError(f"{path}: a binary file, not a SpermQ coordinate table (text)")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")  # the plug-in's credit lines carry 0xA9 in Latin-1


def _number(cell: str, *, comma: bool, path: Path, line: int, col: int) -> float:
    c = cell.strip()
    if not c:
        return np.nan
    try:
        v = float(c.replace(",", ".") if comma else c)
    except ValueError:
        raise InputError(f"{path}: line {line}, column {col + 1}: expected a number in µm or "
                         f"an empty cell, got {c[:30]!r}") from None
    if not abs(v) <= COORDINATE_LIMIT_UM:
        raise InputError(f"{path}: line {line}, column {col + 1}: {c[:30]!r} is not finite "
                         f"or beyond ±{COORDINATE_LIMIT_UM:g} µm")
    return v


def _decimal_comma(cells: list[str], path: Path) -> bool:
    """True when the table writes decimal commas (judged on the arclength header)."""
    vals = [c.strip() for c in cells if c.strip()]
    commas = sum("," in c for c in vals)
    points = sum("." in c for c in vals)
    if commas and points:
        raise InputError(f"{path}: line 2 mixes decimal commas and points "
                         f"({vals[0]!r} ... ); one table uses one number format")
    return commas > 0


def _is_frame_index(cell: str) -> bool:
    return cell.strip().isdigit()


def parse_spermq_table(path: str | os.PathLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One axis table: ``(frames, s_um, values)``.

    Returns
    -------
    frames : ndarray of int, shape (T,)
        The frame indices as written (strictly increasing).
    s_um : ndarray, shape (N,), µm
        Arclength of each column from the head end.
    values : ndarray, shape (T, N), µm
        NaN for an empty cell or a row that ends early.
    """
    path = Path(path)
    lines = _decode(path).replace("\r\n", "\n").replace("\r", "\n").split("\n")
    if len(lines) < 3 or not lines[0].strip():
        raise InputError(f"{path}: not a SpermQ coordinate table: expected a title line, the "
                         "arclength line and one line per frame")
    head = lines[1].split("\t")
    if head[0].strip() or len(head) < 2:
        raise InputError(f"{path}: line 2 must be an empty cell then the arclength (µm) of "
                         f"each column, tab-separated; got {lines[1][:60]!r}")
    comma = _decimal_comma(head[1:], path)
    while len(head) > 1 and not head[-1].strip():
        head.pop()
    s = np.array([_number(c, comma=comma, path=path, line=2, col=j + 1)
                  for j, c in enumerate(head[1:])])
    if not np.isfinite(s).all() or len(s) < 2 or np.any(np.diff(s) <= 0):
        raise InputError(f"{path}: line 2: the column arclengths must be numbers increasing "
                         f"from the head end (got {len(s)} columns starting "
                         f"{', '.join(c.strip() for c in head[1:4])})")
    rows, frames = [], []
    end = len(lines)
    for i in range(2, len(lines)):
        cells = lines[i].split("\t")
        if not _is_frame_index(cells[0]):
            end = i
            break
        if len(cells) - 1 > len(s) and any(c.strip() for c in cells[len(s) + 1:]):
            raise InputError(f"{path}: line {i + 1} (frame {cells[0].strip()}) has "
                             f"{len(cells) - 1} values, but line 2 names {len(s)} columns")
        frames.append(int(cells[0]))
        rows.append(cells[1:len(s) + 1])
    for j in range(end, len(lines)):  # after the table: only the plug-in's text
        cells = lines[j].split("\t")
        if _is_frame_index(cells[0]) and len(cells) > 1:
            raise InputError(f"{path}: line {j + 1} looks like a frame row after the end of "
                             f"the table (line {end + 1} is not a frame row: "
                             f"{lines[end][:40]!r}); remove the stray line or the gap")
    if not rows:
        raise InputError(f"{path}: no frame rows after the arclength line")
    fr = np.asarray(frames)
    if np.any(np.diff(fr) <= 0):
        k = int(np.flatnonzero(np.diff(fr) <= 0)[0]) + 1
        raise InputError(f"{path}: frame indices must increase; frame {fr[k]} follows "
                         f"{fr[k - 1]} (line {k + 3})")
    check_allocation(len(rows) * len(s) * 8 * 4, what=f"{path}: {len(rows)} frames × "
                     f"{len(s)} points")
    vals = np.full((len(rows), len(s)), np.nan)
    for t, cells in enumerate(rows):
        for j, c in enumerate(cells):
            if c.strip():
                vals[t, j] = _number(c, comma=comma, path=path, line=t + 3, col=j + 1)
    return fr, s, vals


def _assemble(tables: dict[str, tuple], files: dict[str, Path]) -> tuple:
    """Check the axes agree; (frames, s, xyz (T, N, 3 or 2), n_mismatched)."""
    fx, sx, _ = tables["X"]
    for a, (f, s, _v) in tables.items():
        if len(s) != len(sx) or not np.allclose(s, sx, atol=1e-6):
            raise InputError(f"{files[a]}: its arclength columns differ from those of "
                             f"{files['X'].name} ({len(s)} against {len(sx)} columns); the "
                             "tables are not of the same recording")
        if len(f) != len(fx) or np.any(f != fx):
            raise InputError(f"{files[a]}: its frames ({len(f)}, {f[0]}–{f[-1]}) differ from "
                             f"those of {files['X'].name} ({len(fx)}, {fx[0]}–{fx[-1]})")
    axes = [tables[a][2] for a in ("X", "Y", "Z") if a in tables]
    xyz = np.stack(axes, axis=-1)
    xy_ok = np.isfinite(xyz[..., :2]).all(axis=-1)
    mismatch = int((np.isfinite(xyz[..., :2]).any(axis=-1) & ~xy_ok).sum())
    xyz[~xy_ok] = np.nan
    if xyz.shape[-1] == 3:
        z_missing = xy_ok & ~np.isfinite(xyz[..., 2])
        mismatch += int(z_missing.sum())
    # frames missing from the index (a gap in the numbering) become untracked frames
    n_t = int(fx[-1] - fx[0] + 1)
    check_allocation(n_t * len(sx) * 3 * 8, what=f"{files['X']}: frames {fx[0]}–{fx[-1]}")
    full = np.full((n_t, len(sx), xyz.shape[-1]), np.nan)
    full[fx - fx[0]] = xyz
    return fx, sx, full, mismatch


def read_spermq(path: str | os.PathLike, *, fps: float | None = None, clean: bool = True,
                z_trusted_um: tuple[float, float] = (5.0, 50.0)) -> Recording:
    """Read a SpermQ / SpermQ-MF recording (any one of its tables, or its folder).

    Parameters
    ----------
    path : path-like
        ``…_coordX.txt``, ``…_coordY.txt``, ``…_coordZ.txt`` or the folder holding them.
    fps : float, optional
        Frame rate, Hz (the tables do not carry it).
    clean : bool
        Detect and handle the tracking defects of real files
        (:func:`flagella.io.defects.clean_midlines`); the report is
        ``meta["defects"]``. False: the tables as written.
    z_trusted_um : (float, float), µm
        Arclength range over which the depth z is trusted (SpermQ-MF's calibration: ~5 to
        ~45–50 µm); z outside it is set to NaN when ``clean``.

    Returns
    -------
    Recording
        ``midlines_um`` (T, N, 2) and, with a ``coordZ`` table, ``z_um`` (T, N); columns
        at the arclengths ``meta["point_s_um"]`` (µm from the head end), so a frame whose
        proximal part was lost starts with NaN columns. ``meta["frame_index"]`` holds the
        frame numbers as written (frame 0 of the Recording is the first of them).
    """
    from flagella.io.defects import clean_midlines

    files = spermq_files(path)
    tables = {a: parse_spermq_table(f) for a, f in files.items()}
    frames, s, xyz, mismatch = _assemble(tables, files)
    name = str(files["X"].parent / files["X"].name.rsplit("_coord", 1)[0])
    if not np.isfinite(xyz[..., :2]).all(axis=-1).any():
        raise InputError(f"{name}: no point is tracked in any frame (every cell is empty)")
    meta = {"format": "SpermQ-MF" if "Z" in files else "SpermQ",
            "files": [str(files[a]) for a in sorted(files)],
            "point_s_um": s.tolist(), "frame_index": [int(frames[0]), int(frames[-1])],
            "axis_mismatched_points": mismatch}
    if clean:
        xyz, report = clean_midlines(xyz, s, z_trusted_um=z_trusted_um if "Z" in files
                                     else None)
        report["axis_mismatched_points"] = mismatch
        meta["defects"] = report
    z = xyz[..., 2] if xyz.shape[-1] == 3 else None
    return Recording(fps=fps, midlines_um=np.ascontiguousarray(xyz[..., :2]), z_um=z,
                     source=name, meta=meta)


_CREDITS = ("Datafile was generated by 'SpermQ-MF', (\u00a9 2013-2020: Jan N Hansen & Jan F "
            "Jikeli)", "Plug-in version:\tv0.3.0")


def write_spermq_tables(folder: str | os.PathLike, stem: str, xyz: np.ndarray,
                        s_um: np.ndarray, *, decimal_comma: bool = False,
                        credits: bool = True) -> dict[str, Path]:
    """Write midlines as SpermQ-MF tables (one per axis), as the plug-in does.

    Trailing untracked points end a row early, other untracked points are empty cells;
    ``decimal_comma`` writes ``0,550``; ``credits`` appends the plug-in's lines in Latin-1.
    Each file is written atomically.

    Parameters
    ----------
    xyz : ndarray, shape (T, N, 2) or (T, N, 3), µm
    s_um : ndarray, shape (N,), µm
    """
    from flagella.io.atomic import atomic_path

    a = np.asarray(xyz, dtype=float)
    folder = Path(folder)

    def num(v: float) -> str:
        t = f"{v:.6f}" if np.isfinite(v) else ""
        return t.replace(".", ",") if decimal_comma else t

    out = {}
    for i, axis in enumerate("XYZ"[: a.shape[2]]):
        lines = ["time\tarc length (micron)", "\t" + "\t".join(
            (f"{v:.3f}".replace(".", ",") if decimal_comma else f"{v:.3f}") for v in s_um)]
        for t in range(a.shape[0]):
            vals = [num(v) for v in a[t, :, i]]
            while vals and not vals[-1]:
                vals.pop()
            lines.append("\t".join([str(t), *vals]))
        if credits:
            lines += ["", *_CREDITS]
        path = folder / f"{stem}_coord{axis}.txt"
        with atomic_path(path) as tmp:
            Path(tmp).write_bytes(("\n".join(lines) + "\n").encode("latin-1"))
        out[axis] = path
    return out
