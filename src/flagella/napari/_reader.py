"""The reader contribution: recordings (lazy) and flagella's outputs as layers."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from flagella.errors import FlagellaError, InputError
from flagella.io.video import is_video_path

__all__ = ["get_reader", "read_tracking", "read_video", "read_3d", "three_d_layers"]


def get_reader(path):
    """napari's reader hook: a function reading ``path``, or None when it is not ours.

    Ours: a recording ``flagella track`` reads (TIFF, FFmpeg formats, ND2, Photron MRAW,
    Phantom CINE, Zeiss CZI, Leica LIF, a folder of images), a tracking folder (holding
    ``tracking.nc``) or its ``tracking.nc``, a midline CSV or XYZ file, and an analysis
    ``results.nc``.
    """
    if isinstance(path, list | tuple):
        if len(path) != 1:
            return None
        path = path[0]
    p = Path(path)
    if _is_spermq(p):  # issue 22: SpermQ / SpermQ-MF tables (3D)
        return read_3d
    if p.is_dir():
        if (p / "tracking.nc").is_file():
            return read_tracking
        return read_video if is_video_path(p) else None
    suffix = p.suffix.lower()
    if suffix in (".nc", ".h5"):
        return read_tracking if p.name == "tracking.nc" or _is_tracking_nc(p) \
            else _read_results
    if suffix == ".csv":
        return read_tracking if (p.parent / "tracking.nc").is_file() else _read_midlines
    if suffix == ".xyz":
        return _read_midlines
    if suffix == ".mraw":  # a Photron pair, dropped by its data file (its header is listed)
        return read_video
    if is_video_path(p):
        return read_video
    return None


def _is_tracking_nc(p: Path) -> bool:
    try:
        import h5py

        with h5py.File(p, "r") as f:
            return "midline_um" in f and "tether_um" in f
    except (OSError, ValueError):
        return False


def _check_tracking_nc(path: Path) -> None:
    """An InputError naming the file when a tracking's ``tracking.nc`` cannot be read
    (truncated, not HDF5, lacking the midlines), instead of the HDF5 library's message."""
    import h5py

    nc = path / "tracking.nc" if path.is_dir() else path.parent / "tracking.nc"
    if not nc.is_file():
        return  # TrackingEdit says it is not a tracking folder
    try:
        with h5py.File(nc, "r") as f:
            missing = [k for k in ("midline_um", "head_um", "tether_um") if k not in f]
    except (OSError, ValueError) as exc:
        reason = "truncated (copy or write cut short)" if "truncated" in str(exc) \
            else "not a readable HDF5/netCDF file"
        raise InputError(f"{nc}: the tracking cannot be read: the file is {reason} "
                         f"({exc}); track the recording again (flagella track)") from None
    if missing:
        raise InputError(f"{nc}: not a flagella tracking (it lacks {', '.join(missing)}); "
                         "open the folder flagella track wrote")


def _contrast(frame: np.ndarray) -> list[float]:
    lo, hi = np.percentile(frame[::2, ::2], [0.5, 99.9])
    return [float(lo), float(hi if hi > lo else lo + 1)]


def video_layer(source, *, name: str | None = None) -> tuple:
    """The recording as a lazy image layer (time, row, column)."""
    from flagella.napari._lazy import lazy_frames

    data = lazy_frames(source)
    meta = {"flagella": "video", "path": str(source.path) if source.path else "",
            "fps": source.fps, "pixel_size_um": source.pixel_size_um, "source": source}
    return (data, {"name": name or (source.path.name if source.path else "recording"),
                   "contrast_limits": _contrast(source.read(0)), "metadata": meta,
                   "colormap": "gray"}, "image")


def read_video(path) -> list[tuple]:
    """A recording as one lazy image layer (nothing but its first frame is read)."""
    from flagella.napari._api import open_recording

    path = path[0] if isinstance(path, list | tuple) else path
    try:
        return [video_layer(open_recording(path))]
    except FlagellaError as exc:
        raise OSError(str(exc)) from None


def read_tracking(path) -> list[tuple]:
    """A tracking folder: its recording (when found) and the tracking layers."""
    from flagella.napari._edit import TrackingEdit
    from flagella.napari._layers import tracking_layers

    path = Path(path[0] if isinstance(path, list | tuple) else path)
    try:
        _check_tracking_nc(path)
        edit = TrackingEdit.from_folder(path)
    except FlagellaError as exc:
        raise OSError(str(exc)) from None
    except (OSError, ValueError, KeyError) as exc:  # a damaged summary or quality table
        raise OSError(str(InputError(
            f"{path}: the tracking cannot be read ({type(exc).__name__}: {exc}); track the "
            "recording again (flagella track)"))) from None
    folder = path if path.is_dir() else path.parent
    out = []
    if edit.video is not None:
        out.append(video_layer(edit.video))
    layers = tracking_layers(edit.view(), name=folder.name)
    for _, kw, _ in layers:
        kw["metadata"] = {**kw["metadata"], "tracking_dir": str(folder)}
    if layers:
        layers[0][1]["metadata"]["edit"] = edit
    return out + layers


def _recording_layers(rec, name: str) -> list[tuple]:
    from flagella.napari._layers import TrackView, tracking_layers

    if rec.midlines_um is None:
        return [(rec.curvature_per_um, {"name": f"{name} kymograph (1/µm)",
                                        "colormap": "coolwarm"}, "image")]
    view = TrackView(midlines_um=rec.midlines_um, head_um=rec.head_um,
                     tether_um=rec.tether_um)
    return tracking_layers(view, name=name)


def _read_midlines(path) -> list[tuple]:
    """A midline file alone (no pixel size): the layers in µm, y up the screen."""
    from flagella.io.midlines import read_recording

    path = Path(path[0] if isinstance(path, list | tuple) else path)
    try:
        rec = read_recording(path)
        if rec.has_z:  # issue 22: 3D midlines
            return three_d_layers(rec, name=path.stem)
        return _recording_layers(rec, path.stem)
    except FlagellaError as exc:
        raise OSError(str(exc)) from None


_read_results = _read_midlines


# --- 3D recordings (issue 22) ---------------------------------------------------------
def _is_spermq(p: Path) -> bool:
    from flagella.io.spermq import is_spermq_path

    return is_spermq_path(p)


def three_d_layers(rec, *, name: str = "") -> list[tuple]:
    """napari layer data of a 3D recording, on the time axis: the midline of each frame as
    a path and the head as points, both (frame, z, −y, x) µm (y up the screen, as the 2D
    layers without a pixel size), so napari's 3D view shows the flagellum in depth.

    Returns
    -------
    list of (data, kwargs, layer_type)
        ``midline 3D`` (shapes, one path per frame with at least two tracked points; z
        NaN where not trusted is drawn at the frame's median depth) and ``head 3D``.
    """
    pre = f"{name} " if name else ""
    p = rec.positions_3d_um
    paths, frames, heads = [], [], []
    for t in range(p.shape[0]):
        ok = np.isfinite(p[t, :, :2]).all(axis=1)
        if ok.sum() < 2:
            continue
        q = p[t, ok].copy()
        zt = q[:, 2]
        fill = float(np.nanmedian(zt)) if np.isfinite(zt).any() else 0.0
        q[~np.isfinite(zt), 2] = fill
        paths.append(np.column_stack([np.full(len(q), float(t)), q[:, 2], -q[:, 1], q[:, 0]]))
        frames.append(t)
        heads.append(paths[-1][0])
    meta = {"flagella": "midline 3D", "source": rec.source}
    out = [(paths, {"name": f"{pre}midline 3D", "shape_type": "path", "edge_width": 0.4,
                    "edge_color": "lime", "metadata": meta}, "shapes")]
    if heads:
        out.append((np.array(heads), {"name": f"{pre}head 3D", "size": 2,
                                      "face_color": "cyan", "border_color": "cyan",
                                      "metadata": {"flagella": "head 3D"}}, "points"))
    return out


def read_3d(path) -> list[tuple]:
    """A 3D recording (SpermQ-MF tables, or any midline file with a depth) as 3D layers."""
    from flagella.io.midlines import read_recording

    path = Path(path[0] if isinstance(path, list | tuple) else path)
    try:
        rec = read_recording(path)
    except FlagellaError as exc:
        raise OSError(str(exc)) from None
    name = Path(rec.source).name
    return three_d_layers(rec, name=name) if rec.has_z else _recording_layers(rec, name)
