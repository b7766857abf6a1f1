"""Readers and writers of tracked-midline files.

Formats
-------
Midline CSV
    One row per tracked point with columns ``frame,point,x_um,y_um`` (point 0 at the head
    end). A frame may lack points; extra columns are ignored. Optional columns
    ``head_x_um,head_y_um`` give the head/tether position per frame. A comment line
    ``# fps=500`` at the top carries the frame rate.
XYZ text
    For each frame: a line with the point count, a comment line, then one ``name x y z``
    line per point in µm. All-zero rows are points not tracked in that frame. The tether
    point is the origin.
NumPy ``.npy`` / ``.npz``
    Midlines of shape (frames, points, 2) in µm with NaN for untracked points, or a
    curvature kymograph of shape (frames, points) in 1/µm. An ``.npz`` may hold
    ``midlines_um`` or ``curvature_per_um`` plus optional ``fps``, ``head_um``, ``tether_um``.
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

__all__ = ["read_recording", "read_midline_csv", "read_xyz", "read_numpy", "write_midline_csv"]

_REQUIRED = ("frame", "point", "x_um", "y_um")


def read_recording(path: str | os.PathLike, *, fps: float | None = None) -> Recording:
    """Read any supported midline or kymograph file into a :class:`Recording`.

    Parameters
    ----------
    path : path-like
        ``.csv``, ``.xyz``/``.txt``, ``.npy``, ``.npz`` or a results file ``.nc``/``.h5``.
    fps : float, optional
        Frame rate (Hz); overrides what the file carries.

    Raises
    ------
    InputError
        When the file does not exist, cannot be parsed, or holds invalid values.
    """
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file")
    if path.is_dir():
        raise InputError(f"{path}: is a folder; give a midline file or a video")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        rec = read_midline_csv(path)
    elif suffix in (".xyz", ".txt"):
        rec = read_xyz(path)
    elif suffix in (".npy", ".npz"):
        rec = read_numpy(path)
    elif suffix in (".nc", ".h5", ".hdf5"):
        from flagella.io.results import read_results_recording

        rec = read_results_recording(path)
    else:
        raise InputError(
            f"{path}: unknown file type {suffix!r}; expected .csv, .xyz, .npy, .npz, .nc or .h5"
        )
    return rec.with_fps(fps)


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
    """Read a midline CSV (``frame,point,x_um,y_um[,head_x_um,head_y_um]``).

    Returns
    -------
    Recording
        With ``midlines_um`` of shape (T, N, 2), T = max frame + 1, N = max point + 1.
    """
    import pandas as pd

    path = Path(path)
    try:
        df = pd.read_csv(path, comment="#")
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a readable CSV file ({exc})") from None
    df.columns = [str(c).strip() for c in df.columns]
    missing = [c for c in _REQUIRED if c not in df.columns]
    if missing:
        raise InputError(
            f"{path}: missing column(s) {', '.join(missing)}; a midline CSV needs the columns "
            f"{','.join(_REQUIRED)} (found: {','.join(df.columns)})"
        )
    if len(df) == 0:
        raise InputError(f"{path}: no rows")
    for col in _REQUIRED:
        vals = pd.to_numeric(df[col], errors="coerce")
        bad = vals.isna() | ~np.isfinite(vals.to_numpy(dtype=float, na_value=np.nan))
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            frame = df["frame"].iloc[row]
            raise InputError(
                f"{path}: row {row + 2} (frame {frame}): column {col!r} is not a finite number "
                f"({df[col].iloc[row]!r}); remove the row or fix the value"
            )
        df[col] = vals
    frame = df["frame"].to_numpy()
    point = df["point"].to_numpy()
    if (frame < 0).any() or (point < 0).any() or (frame % 1).any() or (point % 1).any():
        raise InputError(f"{path}: 'frame' and 'point' must be non-negative integers")
    frame = frame.astype(np.int64)
    point = point.astype(np.int64)
    n_t, n_p = int(frame.max()) + 1, int(point.max()) + 1
    mid = np.full((n_t, n_p, 2), np.nan)
    mid[frame, point, 0] = df["x_um"].to_numpy(dtype=float)
    mid[frame, point, 1] = df["y_um"].to_numpy(dtype=float)
    head = None
    if "head_x_um" in df.columns and "head_y_um" in df.columns:
        head = np.full((n_t, 2), np.nan)
        hx = pd.to_numeric(df["head_x_um"], errors="coerce").to_numpy(dtype=float)
        hy = pd.to_numeric(df["head_y_um"], errors="coerce").to_numpy(dtype=float)
        head[frame, 0] = hx
        head[frame, 1] = hy
    return Recording(fps=_read_fps_comment(path), midlines_um=mid, head_um=head, source=str(path))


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
        except ValueError:
            raise InputError(
                f"{path}: line {i + 1} (frame {len(frames)}): expected the point count, "
                f"got {lines[i][:40]!r}"
            ) from None
        if i + 2 + n > len(lines):
            raise InputError(
                f"{path}: truncated in frame {len(frames)}: expected {n} point lines after "
                f"line {i + 2}, file ends at line {len(lines)}"
            )
        block = lines[i + 2 : i + 2 + n]
        pts = np.empty((n, 2))
        for j, row in enumerate(block):
            parts = row.split()
            try:
                pts[j] = float(parts[1]), float(parts[2])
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
    mid = np.full((len(frames), n_p, 2), np.nan)
    for t, f in enumerate(frames):
        mid[t, : len(f)] = f
    if not np.isfinite(mid).all(axis=2).any():
        raise InputError(f"{path}: every point is untracked (all-zero rows)")
    return Recording(fps=None, midlines_um=mid, tether_um=np.zeros(2), source=str(path))


def read_numpy(path: str | os.PathLike) -> Recording:
    """Read midlines (T, N, 2) or a curvature kymograph (T, N) from ``.npy``/``.npz``."""
    path = Path(path)
    try:
        obj = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise InputError(f"{path}: not a readable NumPy file ({exc})") from None
    fps = head = tether = None
    if isinstance(obj, np.lib.npyio.NpzFile):
        with obj:
            keys = set(obj.files)
            get = {k: obj[k] for k in keys}
        fps = float(get["fps"]) if "fps" in get else None
        head = get.get("head_um")
        tether = get.get("tether_um")
        if "midlines_um" in get:
            arr = get["midlines_um"]
        elif "curvature_per_um" in get:
            arr = get["curvature_per_um"]
        elif len(keys) == 1:
            arr = get[next(iter(keys))]
        else:
            raise InputError(
                f"{path}: .npz must hold 'midlines_um' or 'curvature_per_um' (found {sorted(keys)})"
            )
    else:
        arr = obj
    if not np.issubdtype(arr.dtype, np.number):
        raise InputError(f"{path}: array has non-numeric dtype {arr.dtype}")
    arr = np.asarray(arr, dtype=float)
    if arr.ndim == 3 and arr.shape[2] == 2:
        return Recording(fps=fps, midlines_um=arr, head_um=head, tether_um=tether, source=str(path))
    if arr.ndim == 2:
        return Recording(fps=fps, curvature_per_um=arr, source=str(path))
    raise InputError(
        f"{path}: array of shape {arr.shape} is neither midlines (frames, points, 2) nor a "
        "curvature kymograph (frames, points)"
    )


def write_midline_csv(
    path: str | os.PathLike,
    midlines_um: np.ndarray,
    *,
    fps: float | None = None,
    head_um: np.ndarray | None = None,
) -> Path:
    """Write midlines in the midline CSV format (atomically).

    Parameters
    ----------
    path : path-like
        Output file.
    midlines_um : ndarray, shape (T, N, 2), µm
        NaN points are left out.
    fps : float, optional
        Written as a ``# fps=...`` comment so that the file carries its frame rate.
    head_um : ndarray, shape (T, 2), µm, optional
        Written as ``head_x_um,head_y_um`` on every row of the frame.
    """
    m = np.asarray(midlines_um, dtype=float)
    t_idx, p_idx = np.nonzero(np.isfinite(m).all(axis=2))
    cols = [t_idx, p_idx, m[t_idx, p_idx, 0], m[t_idx, p_idx, 1]]
    header = "frame,point,x_um,y_um"
    fmt = ["%d", "%d", "%.6f", "%.6f"]
    if head_um is not None:
        h = np.asarray(head_um, dtype=float)
        cols += [h[t_idx, 0], h[t_idx, 1]]
        header += ",head_x_um,head_y_um"
        fmt += ["%.6f", "%.6f"]
    table = np.column_stack(cols) if len(t_idx) else np.empty((0, len(cols)))
    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        if fps is not None:
            fh.write(f"# fps={float(fps):.10g}\n")
        fh.write(header + "\n")
        np.savetxt(fh, table, fmt=fmt, delimiter=",")
    return path
