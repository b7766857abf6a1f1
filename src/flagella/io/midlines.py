"""Readers and writers of tracked-midline files.

Formats
-------
Midline CSV
    One row per tracked point with columns ``frame,point,x_um,y_um`` (point 0 at the head
    end). A frame may lack points; extra columns are ignored. Optional columns
    ``head_x_um,head_y_um`` give the head/tether position per frame. The frame rate is an
    ``fps`` column (Hz, the same on every row), so that the file opens with
    ``pandas.read_csv`` defaults; the older form, a comment line ``# fps=500`` at the top, is
    still read. A (frame, point) pair given twice must have the same coordinates. A
    ``z_um`` column (the depth along the optical axis) makes it a 3D recording
    (``Recording.z_um``); an empty z cell is a depth not measured.
XYZ text
    For each frame: a line with the point count, a comment line, then one ``name x y z``
    line per point in µm. All-zero rows are points not tracked in that frame. The tether
    point is the origin. A file whose tracked points all have z = 0 is 2D; any other z
    makes it a 3D recording (``Recording.z_um``).
SpermQ / SpermQ-MF tables
    ``…_coordX.txt``, ``…_coordY.txt`` (, ``…_coordZ.txt``), or their folder: see
    :mod:`flagella.io.spermq`.

Every size read from a file (frame and point indices, point counts, array shapes) is checked
against :func:`flagella.io.validate.memory_limit_bytes` before anything is allocated, and
coordinates beyond ±``COORDINATE_LIMIT_UM`` are refused.
NumPy ``.npy`` / ``.npz``
    Midlines of shape (frames, points, 2) in µm with NaN for untracked points, 3D midlines
    of shape (frames, points, 3) (x, y, z), or a curvature kymograph of shape (frames,
    points) in 1/µm. An ``.npz`` may hold ``midlines_um`` ((T, N, 2) or (T, N, 3)) or
    ``curvature_per_um`` plus optional ``fps``, ``head_um``, ``tether_um`` and ``z_um``
    (T, N).
Results file (``.nc``/``.h5``)
    The project's own results, see :mod:`flagella.io.results`.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from flagella.errors import InputError
from flagella.io.atomic import atomic_path
from flagella.io.recording import Recording
from flagella.io.validate import COORDINATE_LIMIT_UM, check_allocation

__all__ = ["read_recording", "read_midline_csv", "read_xyz", "read_numpy", "write_midline_csv"]

_REQUIRED = ("frame", "point", "x_um", "y_um")
#: A frame × point grid larger than this (bytes) and this many times the rows is refused.
_SPARSE_BYTES = 64 * 2**20
_SPARSE_FACTOR = 1000


def read_recording(path: str | os.PathLike, *, fps: float | None = None) -> Recording:
    """Read any supported midline or kymograph file into a :class:`Recording`.

    Parameters
    ----------
    path : path-like
        ``.csv``, ``.xyz``/``.txt``, ``.npy``, ``.npz``, a results file ``.nc``/``.h5``, or
        a SpermQ table (``…_coordX.txt`` etc.) or the folder of one.
    fps : float, optional
        Frame rate (Hz); overrides what the file carries.

    Raises
    ------
    InputError
        When the file does not exist, cannot be parsed, or holds invalid values.
    """
    from flagella.io.spermq import is_spermq_path, read_spermq

    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if is_spermq_path(path):
        return read_spermq(path, fps=fps)
    if path.is_dir():
        raise InputError(f"{path}: is a folder; give a midline file, a folder of SpermQ "
                         "coordinate tables (…_coordX.txt, …_coordY.txt, …_coordZ.txt) or "
                         "a video")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        rec = read_midline_csv(path)
    elif suffix in (".xyz", ".txt"):
        rec = read_xyz(path)
    elif suffix in (".npy", ".npz"):
        rec = read_numpy(path)
    elif suffix in (".nc", ".h5", ".hdf5"):
        rec = _read_results_file(path)
    else:
        raise InputError(
            f"{path}: unknown file type {suffix!r}; expected .csv, .xyz, .npy, .npz, .nc or .h5"
        )
    return rec.with_fps(fps)


def _read_results_file(path: Path) -> Recording:
    """The recording in a results file; a damaged or foreign file is an InputError."""
    import warnings

    from flagella.errors import FlagellaError
    from flagella.io.results import read_results_recording

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # xarray on foreign HDF5 files
            return read_results_recording(path)
    except FlagellaError:
        raise
    except (KeyError, OSError, ValueError, TypeError, IndexError, AttributeError,
            RuntimeError, MemoryError) as exc:
        raise InputError(f"{path}: not a readable flagella results file "
                         f"({exc.__class__.__name__}: {exc})") from None


def _read_fps_comment(path: Path) -> float | None:
    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            if not line.startswith("#"):
                break
            body = line[1:].strip()
            for part in body.replace(";", ",").split(","):
                key, _, val = part.partition("=")
                if key.strip().lower() == "fps" and val.strip():
                    try:
                        return float(val)
                    except ValueError:
                        raise InputError(
                            f"{path}: cannot read fps from comment line {line.strip()!r}"
                        ) from None
    return None


def read_midline_csv(path: str | os.PathLike) -> Recording:
    """Read a midline CSV (``frame,point,x_um,y_um[,z_um][,head_x_um,head_y_um]``).

    Returns
    -------
    Recording
        With ``midlines_um`` of shape (T, N, 2), T = max frame + 1, N = max point + 1, and
        ``z_um`` (T, N) when the file has a ``z_um`` column.
    """
    import pandas as pd

    path = Path(path)
    try:
        df = pd.read_csv(path, comment="#", low_memory=False)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError,
            ValueError, OverflowError) as exc:
        raise InputError(f"{path}: not a readable CSV file ({exc})") from None
    df.columns = [str(c).strip() for c in df.columns]
    missing = [c for c in _REQUIRED if c not in df.columns]
    if missing:
        shown = ", ".join(df.columns[:5]) + (f", ... ({len(df.columns)} columns in all)"
                                             if len(df.columns) > 5 else "")
        raise InputError(
            f"{path}: missing column(s) {', '.join(missing)}; a midline CSV needs the columns "
            f"{','.join(_REQUIRED)} (optional: head_x_um,head_y_um,fps), one row per point "
            f"and frame (found: {shown})"
        )
    if len(df) == 0:
        raise InputError(f"{path}: no rows")
    numeric = {}
    for col in _REQUIRED:
        vals = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float, na_value=np.nan)
        bad = ~np.isfinite(vals)
        if col in ("x_um", "y_um"):
            bad |= np.abs(np.nan_to_num(vals)) > COORDINATE_LIMIT_UM
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            frame = df["frame"].iloc[row]
            what = ("is not a finite number" if not np.isfinite(vals[row]) else
                    f"is beyond ±{COORDINATE_LIMIT_UM:g} µm")
            raise InputError(
                f"{path}: row {row + 2} (frame {frame}): column {col!r} {what} "
                f"({df[col].iloc[row]!r}); remove the row or fix the value"
            )
        numeric[col] = vals
    frame, point = numeric["frame"], numeric["point"]
    for name, v in (("frame", frame), ("point", point)):
        bad = (v < 0) | (v % 1 != 0)
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise InputError(f"{path}: row {row + 2}: 'frame' and 'point' must be "
                             f"non-negative integers, got {name} {v[row]:g}")
    n_t, n_p = float(frame.max()) + 1, float(point.max()) + 1
    what = (f"{path}: frame indices up to {frame.max():.0f} × point indices up to "
            f"{point.max():.0f} (an array of {n_t:.3g} × {n_p:.3g} × 2)")
    check_allocation(n_t * n_p * 2 * 8, what=what)
    if n_t * n_p * 16 > _SPARSE_BYTES and n_t * n_p > _SPARSE_FACTOR * len(df):
        raise InputError(f"{what} would need {n_t * n_p * 16 / 2**20:.0f} MiB of memory for "
                         f"only {len(df)} rows: indices far beyond the data (a typo?)")
    frame = frame.astype(np.int64)
    point = point.astype(np.int64)
    n_t, n_p = int(n_t), int(n_p)
    x, y = numeric["x_um"], numeric["y_um"]
    z = _csv_depth(path, df, frame) if "z_um" in df.columns else None
    key = frame * n_p + point
    order = np.argsort(key, kind="stable")
    ks = key[order]
    dup = np.flatnonzero(ks[1:] == ks[:-1])
    if len(dup):
        a, b = order[dup], order[dup + 1]
        differ = (x[a] != x[b]) | (y[a] != y[b])
        if z is not None:
            differ |= ~((z[a] == z[b]) | (np.isnan(z[a]) & np.isnan(z[b])))
        if differ.any():
            i = int(np.flatnonzero(differ)[0])
            ra, rb = sorted((int(a[i]), int(b[i])))
            raise InputError(
                f"{path}: frame {frame[ra]}, point {point[ra]} is given twice with different "
                f"coordinates (rows {ra + 2} and {rb + 2}); keep one of them")
    mid = np.full((n_t, n_p, 2), np.nan)
    mid[frame, point, 0] = x
    mid[frame, point, 1] = y
    head = None
    if "head_x_um" in df.columns and "head_y_um" in df.columns:
        head = np.full((n_t, 2), np.nan)
        hx = pd.to_numeric(df["head_x_um"], errors="coerce").to_numpy(dtype=float)
        hy = pd.to_numeric(df["head_y_um"], errors="coerce").to_numpy(dtype=float)
        big = np.abs(np.nan_to_num(np.r_[hx, hy], posinf=np.inf, neginf=np.inf))
        if (big > COORDINATE_LIMIT_UM).any():
            row = int(np.flatnonzero(big > COORDINATE_LIMIT_UM)[0] % len(hx))
            raise InputError(f"{path}: row {row + 2} (frame {frame[row]}): head position is "
                             f"infinite or beyond ±{COORDINATE_LIMIT_UM:g} µm")
        head[frame, 0] = hx
        head[frame, 1] = hy
    z_um = None
    if z is not None:
        z_um = np.full((n_t, n_p), np.nan)
        z_um[frame, point] = z
    return Recording(fps=_csv_fps(path, df), midlines_um=mid, head_um=head, z_um=z_um,
                     source=str(path))


def _csv_depth(path: Path, df, frame: np.ndarray) -> np.ndarray:
    """The ``z_um`` column (µm); an empty cell is NaN, anything else must be a number."""
    import pandas as pd

    raw = df["z_um"]
    vals = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float, na_value=np.nan)
    bad = (np.isnan(vals) & raw.notna().to_numpy()
           & (raw.astype(str).str.strip() != "").to_numpy())
    bad |= np.isinf(vals) | (np.abs(np.nan_to_num(vals)) > COORDINATE_LIMIT_UM)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise InputError(f"{path}: row {row + 2} (frame {frame[row]}): column 'z_um' must be "
                         f"a depth in µm (or empty), got {raw.iloc[row]!r}")
    return vals


def _csv_fps(path: Path, df) -> float | None:
    """Frame rate from the ``fps`` column (same on every row) or the old ``# fps=`` line."""
    import pandas as pd

    if "fps" in df.columns:
        v = pd.to_numeric(df["fps"], errors="coerce").to_numpy(dtype=float)
        if not np.isfinite(v).all() or (v <= 0).any():
            row = int(np.flatnonzero(~(np.isfinite(v) & (v > 0)))[0])
            raise InputError(f"{path}: row {row + 2}: column 'fps' must be a positive frame "
                             f"rate in Hz, got {df['fps'].iloc[row]!r}")
        if (v != v[0]).any():
            row = int(np.flatnonzero(v != v[0])[0])
            raise InputError(f"{path}: row {row + 2}: column 'fps' changes ({v[0]:g} Hz, "
                             f"then {v[row]:g} Hz); one recording has one frame rate")
        return float(v[0])
    return _read_fps_comment(path)


def read_xyz(path: str | os.PathLike) -> Recording:
    """Read an XYZ trajectory (tether point at the origin, all-zero rows untracked)."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file") from None
    frames: list[np.ndarray] = []
    i = 0
    while i < len(lines):
        if not lines[i].strip():
            i += 1
            continue
        try:
            n = int(lines[i].split()[0])
            if n < 0:
                raise ValueError
        except ValueError:
            raise InputError(
                f"{path}: line {i + 1} (frame {len(frames)}): expected the point count "
                f"(an integer >= 0), got {lines[i][:40]!r}"
            ) from None
        if i + 2 + n > len(lines):
            raise InputError(
                f"{path}: truncated in frame {len(frames)}: expected {n} point lines after "
                f"line {i + 2}, file ends at line {len(lines)}"
            )
        block = lines[i + 2 : i + 2 + n]
        pts = np.empty((n, 3))
        for j, row in enumerate(block):
            parts = row.split()
            try:
                pts[j] = (float(parts[1]), float(parts[2]),
                          float(parts[3]) if len(parts) > 3 else 0.0)
                if not (np.abs(pts[j]) <= COORDINATE_LIMIT_UM).all():
                    raise InputError(
                        f"{path}: line {i + 3 + j} (frame {len(frames)}, point {j}): "
                        f"coordinate not finite or beyond ±{COORDINATE_LIMIT_UM:g} µm "
                        f"({row[:60]!r})")
            except (ValueError, IndexError):
                raise InputError(
                    f"{path}: line {i + 3 + j} (frame {len(frames)}, point {j}): expected "
                    f"'name x y z', got {row[:60]!r}"
                ) from None
        zero = (pts == 0).all(axis=1)
        pts[zero] = np.nan
        frames.append(pts)
        i += 2 + n
    if not frames:
        raise InputError(f"{path}: no frames found")
    n_p = max(len(f) for f in frames)
    check_allocation(len(frames) * n_p * 3 * 8,
                     what=f"{path}: {len(frames)} frames × {n_p} points")
    mid = np.full((len(frames), n_p, 3), np.nan)
    for t, f in enumerate(frames):
        mid[t, : len(f)] = f
    if not np.isfinite(mid).all(axis=2).any():
        raise InputError(f"{path}: every point is untracked (all-zero rows)")
    z = mid[..., 2]
    z_um = z if np.nan_to_num(z, nan=0.0).any() else None  # all z = 0: a 2D file
    return Recording(fps=None, midlines_um=np.ascontiguousarray(mid[..., :2]),
                     tether_um=np.zeros(2), z_um=z_um, source=str(path))


def read_numpy(path: str | os.PathLike) -> Recording:
    """Read midlines (T, N, 2) or a curvature kymograph (T, N) from ``.npy``/``.npz``."""
    import zipfile

    path = Path(path)
    if path.suffix.lower() == ".npy":
        _check_npy_header(path)
    get: dict | None = None
    try:
        with open(path, "rb") as fh:
            obj = np.load(fh, allow_pickle=False)
            if isinstance(obj, np.lib.npyio.NpzFile):
                get = {}
                with obj:
                    for k in obj.files:
                        try:
                            get[k] = obj[k]
                        except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError,
                                RuntimeError, MemoryError) as exc:
                            raise InputError(
                                f"{path}: array {k!r} cannot be read ({exc}); object arrays "
                                "(pickles) are never loaded") from None
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, MemoryError) as exc:
        raise InputError(f"{path}: not a readable NumPy file ({exc})") from None
    fps = head = tether = z_um = None
    if get is not None:
        keys = set(get)
        if "fps" in get:
            fps = _scalar(get["fps"], path=path, name="fps")
        head = _optional_xy(get.get("head_um"), path=path, name="head_um")
        tether = _optional_xy(get.get("tether_um"), path=path, name="tether_um")
        z_um = _optional_xy(get.get("z_um"), path=path, name="z_um")
        if "midlines_um" in get:
            arr, name = get["midlines_um"], "midlines_um"
        elif "curvature_per_um" in get:
            arr, name = get["curvature_per_um"], "curvature_per_um"
        elif len(keys) == 1:
            name = next(iter(keys))
            arr = get[name]
        else:
            raise InputError(
                f"{path}: .npz must hold 'midlines_um' or 'curvature_per_um' (found {sorted(keys)})"
            )
    else:
        arr, name = obj, "array"
    arr = _real_array(arr, path=path, name=name)
    if arr.ndim == 3 and arr.shape[2] == 3:
        if z_um is not None:
            raise InputError(f"{path}: {name!r} holds x, y, z (shape {arr.shape}) and a "
                             "'z_um' is given too; give the depth once")
        if not (np.abs(np.nan_to_num(arr, nan=0.0)) <= COORDINATE_LIMIT_UM).all():
            raise InputError(f"{path}: {name!r} holds infinite values or values beyond "
                             f"±{COORDINATE_LIMIT_UM:g} µm")
        z_um, arr = arr[..., 2].copy(), np.ascontiguousarray(arr[..., :2])
        z_um[~np.isfinite(arr).all(axis=2)] = np.nan
    if z_um is not None and not (arr.ndim == 3 and arr.shape[2] == 2):
        raise InputError(f"{path}: 'z_um' (depth) needs midlines (frames, points, 2) to go "
                         f"with it, got {name!r} of shape {arr.shape}")
    if arr.ndim == 3 and arr.shape[2] == 2:
        if head is not None and head.shape != (arr.shape[0], 2):
            raise InputError(f"{path}: 'head_um' must have shape (frames, 2) = "
                             f"({arr.shape[0]}, 2), got {head.shape}")
        if tether is not None and tether.shape != (2,):
            raise InputError(f"{path}: 'tether_um' must have shape (2,), got {tether.shape}")
        return Recording(fps=fps, midlines_um=arr, head_um=head, tether_um=tether,
                         z_um=z_um, source=str(path))
    if arr.ndim == 2:
        return Recording(fps=fps, curvature_per_um=arr, source=str(path))
    raise InputError(
        f"{path}: array of shape {arr.shape} is neither midlines (frames, points, 2), 3D "
        "midlines (frames, points, 3) nor a curvature kymograph (frames, points)"
    )


def _check_npy_header(path: Path) -> None:
    """Refuse a ``.npy`` whose header promises more than memory or the file holds."""
    try:
        with open(path, "rb") as fh:
            version = np.lib.format.read_magic(fh)
            if version == (1, 0):
                shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
            elif version == (2, 0):
                shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
            else:
                return  # let np.load say what is wrong
            offset = fh.tell()
    except (ValueError, OSError, EOFError, SyntaxError, TypeError) as exc:
        raise InputError(f"{path}: not a readable NumPy file ({exc})") from None
    n = float(np.prod([float(d) for d in shape])) if len(shape) else 1.0
    nbytes = n * max(dtype.itemsize, 1)
    check_allocation(nbytes * (8 / max(dtype.itemsize, 1)) if dtype.kind in "iuf" else nbytes,
                     what=f"{path}: an array of shape {tuple(shape)}")
    size = path.stat().st_size - offset
    if dtype.kind != "O" and nbytes > size:
        raise InputError(f"{path}: truncated: the header promises an array of shape "
                         f"{tuple(shape)} ({nbytes:.0f} bytes) but the file holds {size} bytes")


def _real_array(arr, *, path: Path, name: str) -> np.ndarray:
    """``arr`` as float64 if it is a real numeric array, else InputError naming it."""
    arr = np.asarray(arr)
    if np.iscomplexobj(arr):
        raise InputError(f"{path}: {name!r} is complex ({arr.dtype}); midlines and curvature "
                         "are real: give the real part explicitly if that is what you mean")
    if arr.dtype == bool or not np.issubdtype(arr.dtype, np.number):
        raise InputError(f"{path}: {name!r} has non-numeric dtype {arr.dtype}")
    return np.asarray(arr, dtype=float)


def _scalar(v, *, path: Path, name: str) -> float:
    v = np.asarray(v)
    if v.size != 1 or v.ndim > 1:
        raise InputError(f"{path}: {name!r} must be one number, got an array of shape {v.shape}")
    if np.iscomplexobj(v) or v.dtype == bool or not np.issubdtype(v.dtype, np.number):
        raise InputError(f"{path}: {name!r} must be a real number, got {v.reshape(-1)[0]!r} "
                         f"({v.dtype})")
    return float(v.reshape(-1)[0])


def _optional_xy(v, *, path: Path, name: str) -> np.ndarray | None:
    if v is None:
        return None
    v = _real_array(v, path=path, name=name)
    if not (np.abs(np.nan_to_num(v, nan=0.0)) <= COORDINATE_LIMIT_UM).all():
        raise InputError(f"{path}: {name!r} holds infinite values or values beyond "
                         f"±{COORDINATE_LIMIT_UM:g} µm")
    return v


def write_midline_csv(
    path: str | os.PathLike,
    midlines_um: np.ndarray,
    *,
    fps: float | None = None,
    head_um: np.ndarray | None = None,
    z_um: np.ndarray | None = None,
) -> Path:
    """Write midlines in the midline CSV format (atomically), streamed in blocks of frames.

    The text is what ``np.savetxt`` wrote with the formats ``%d`` (frame, point), ``%.6f``
    (coordinates, µm) and ``%.10g`` (fps), byte for byte, formatted with NumPy in blocks
    (:func:`flagella.io.csv_rows.format_rows`): memory beyond the midlines does not grow
    with the recording's length.

    Parameters
    ----------
    path : path-like
        Output file.
    midlines_um : ndarray, shape (T, N, 2), µm
        NaN points are left out.
    fps : float, optional
        Written as an ``fps`` column (Hz, every row) so that the file carries its frame rate
        and still opens with ``pandas.read_csv`` defaults.
    head_um : ndarray, shape (T, 2), µm, optional
        Written as ``head_x_um,head_y_um`` on every row of the frame.
    z_um : ndarray, shape (T, N), µm, optional
        The depth of each point, written as a ``z_um`` column (empty where NaN; with it
        every NaN number is an empty cell).
    """
    from flagella.io.csv_rows import FIXED6, INT, format_rows

    m = np.asarray(midlines_um, dtype=float)
    header = "frame,point,x_um,y_um"
    z = h = None
    if z_um is not None:
        z = np.asarray(z_um, dtype=float)
        if z.shape != m.shape[:2]:
            raise InputError(f"z_um must have shape {m.shape[:2]} like the midlines, got "
                             f"{z.shape}")
        header += ",z_um"
    if head_um is not None:
        h = np.asarray(head_um, dtype=float)
        header += ",head_x_um,head_y_um"
    fps_text = None
    if fps is not None:
        header += ",fps"
        fps_text = (b"" if z is not None and np.isnan(float(fps))
                    else b"%.10g" % float(fps))
    path = Path(path)
    step = max(1, _CSV_BLOCK_ROWS // max(m.shape[1], 1))  # frames per block
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write(header + "\n")
        for a in range(0, m.shape[0], step):
            mb = m[a:a + step]
            t_idx, p_idx = np.nonzero(np.isfinite(mb).all(axis=2))
            cols = [(INT, t_idx + a), (INT, p_idx), (FIXED6, mb[t_idx, p_idx, 0]),
                    (FIXED6, mb[t_idx, p_idx, 1])]
            if z is not None:
                cols.append((FIXED6, z[a + t_idx, p_idx]))
            if h is not None:
                cols += [(FIXED6, h[a + t_idx, 0]), (FIXED6, h[a + t_idx, 1])]
            if fps_text is not None:
                cols.append((fps_text, None))
            fh.write(format_rows(cols, nan_empty=z is not None).decode("ascii"))
    return path


#: Rows of the midline CSV formatted at a time (a few MB of text).
_CSV_BLOCK_ROWS = 32768
