"""Files a tracking run leaves behind (all written atomically).

``midlines.csv``
    The project's midline CSV (``frame,point,x_um,y_um,head_x_um,head_y_um``), read back
    by :func:`flagella.io.midlines.read_recording`.
``tracking.nc``
    xarray Dataset (h5netcdf): ``midline_um (frame, point, xy)``, ``head_um (frame, xy)``,
    ``tether_um (xy)``, the per-frame quality columns; units in ``attrs``, the coordinate
    frame in the attributes ``y_axis``, ``coordinates`` and ``signs``.
``quality.csv``
    One row per frame: ``frame, tracked, reason, tracked_length_um, threshold, ...``.
``tracking_summary.json``
    What was tracked (source, frames, fps, pixel size, tether) and the coordinate frame of
    every file here (``y_axis``, ``coordinates``, ``signs``, one line per column).
``tracking_contact_sheet.png``, ``tracking_overlay.gif``
    The quality-control images (:mod:`flagella.tracking.figures`), drawn in a second
    process while the files above are written (:mod:`flagella.tracking.figure_process`).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from flagella.io.atomic import write_bytes, write_json, write_text
from flagella.io.midlines import write_midline_csv
from flagella.io.netcdf import write_netcdf
from flagella.tracking.coordinates import coordinates_text, signs_text
from flagella.tracking.figure_process import FigureProcess
from flagella.tracking.figures import contact_sheet_figure

__all__ = ["contact_sheet_figure", "write_tracking_outputs", "tracking_dataset",
           "tracking_summary", "write_tracking_netcdf"]


def _dataset_parts(result):
    """What ``tracking.nc`` holds, once: ``(data_vars, coords, attrs)`` with each variable
    as xarray's ``(dims, values, attrs)`` tuple."""
    rec = result.recording
    q = result.quality
    n_t, n_p, _ = rec.midlines_um.shape
    fps = float(rec.fps)
    y_axis = str(rec.meta.get("y_axis", "up"))
    data_vars = {
        "midline_um": (("frame", "point", "xy"), rec.midlines_um,
                       {"units": "um", "long_name": "midline, neck (point 0) to tip"}),
        "head_um": (("frame", "xy"), rec.head_um, {"units": "um",
                                                   "long_name": "head centre"}),
        "tether_um": (("xy",), _tether(rec),
                      {"units": "um", "long_name": "tether point",
                       "method": rec.meta.get("tether_method", "")}),
        "tracked": (("frame",), q["tracked"].to_numpy().astype(np.int8),
                    {"long_name": "1 if the frame was tracked"}),
        "reason": (("frame",), q["reason"].astype(str).to_numpy().astype(object),
                   {"long_name": "why a frame was not tracked"}),
        "tracked_length_um": (("frame",), q["tracked_length_um"].to_numpy(float),
                              {"units": "um"}),
        "threshold": (("frame",), q["threshold"].to_numpy(float),
                      {"units": "camera counts above background"}),
        "snr": (("frame",), q["snr"].to_numpy(float),
                {"long_name": "median ridge brightness / noise sigma"}),
    }
    coords = {
        "frame": (("frame",), np.arange(n_t), {}),
        "time_s": (("frame",), np.arange(n_t) / fps, {"units": "s"}),
        "point": (("point",), np.arange(n_p), {}),
        "xy": (("xy",), np.array(["x", "y"], dtype=object), {}),
    }
    attrs = {
        "fps": fps,
        "pixel_size_um": float(rec.meta.get("pixel_size_um", np.nan)),
        "n_tracked": int(rec.meta.get("n_tracked", 0)),
        "source": str(rec.source),
        "y_axis": y_axis,
        "coordinates": str(rec.meta.get("coordinates", coordinates_text(y_axis))),
        "signs": str(rec.meta.get("signs", signs_text(y_axis))),
        "image_height_px": int(rec.meta.get("image_shape", (0, 0))[0]),
        "image_width_px": int(rec.meta.get("image_shape", (0, 0))[1]),
        "software": "flagella.tracking",
        "free_swimmer": int(bool(rec.meta.get("free_swimmer", False))),
        "track_end_frame": int(_end_frame(rec)),
        "track_end_reason": str(rec.meta.get("track_end_reason", "")),
    }
    return data_vars, coords, attrs


def _tether(rec) -> np.ndarray:
    """The tether point (2,) µm; NaN for a free swimmer, which has none."""
    return (np.full(2, np.nan) if rec.tether_um is None
            else np.asarray(rec.tether_um, dtype=float))


def _end_frame(rec) -> int:
    """The frame a free swimmer's track ended at (−1: it did not end)."""
    end = rec.meta.get("track_end_frame")
    return -1 if end is None else int(end)


def tracking_dataset(result):
    """The tracking result as an :class:`xarray.Dataset` (dims frame, point, xy): what
    ``tracking.nc`` holds."""
    import xarray as xr

    data_vars, coords, attrs = _dataset_parts(result)
    return xr.Dataset(data_vars, coords=coords, attrs=attrs)


def write_tracking_netcdf(result, path: str | os.PathLike) -> Path:
    """Write :func:`tracking_dataset` as NetCDF-4 (atomically) through
    :func:`flagella.io.netcdf.write_netcdf`: the file ``tracking_dataset(result).to_netcdf(
    path, engine="h5netcdf")`` writes, without importing xarray (and the dask it loads),
    which took longer than the tracking of a short recording."""
    return write_netcdf(path, *_dataset_parts(result))


def tracking_summary(result, files: dict[str, Path] | None = None) -> dict:
    """What ``tracking_summary.json`` holds: the run in numbers and the coordinate frame.

    Parameters
    ----------
    result : TrackingResult
    files : dict of str to Path, optional
        The files written beside it (names only are recorded).

    Returns
    -------
    dict
        ``source, n_frames, n_tracked, fps, pixel_size_um, image_shape_px, invert, y_axis,
        coordinates, signs, tether_um, tether_method, mean_tracked_length_um, free_swimmer,
        track_end`` (a free swimmer's: ``{frame, reason}`` where its track ended, e.g. it
        left the field of view; None otherwise), ``columns, files``.
    """
    rec = result.recording
    q = result.quality
    y_axis = str(rec.meta.get("y_axis", "up"))
    lengths = q.loc[q["tracked"], "tracked_length_um"]
    frame = f"in um; {coordinates_text(y_axis)}"
    return {
        "source": str(rec.source),
        "n_frames": int(rec.n_frames),
        "n_tracked": int(result.n_tracked),
        "fps": float(rec.fps),
        "pixel_size_um": float(rec.meta.get("pixel_size_um", np.nan)),
        "image_shape_px": [int(v) for v in rec.meta.get("image_shape", ())],
        "invert": bool(rec.meta.get("invert", False)),
        "y_axis": y_axis,
        "coordinates": coordinates_text(y_axis),
        "signs": signs_text(y_axis),
        "tether_um": ([float(v) for v in _tether(rec)] if np.isfinite(_tether(rec)).all()
                      else None),
        "tether_method": str(rec.meta.get("tether_method", "")),
        "mean_tracked_length_um": float(lengths.mean()) if len(lengths) else None,
        "free_swimmer": bool(rec.meta.get("free_swimmer", False)),
        "track_end": (None if rec.meta.get("track_end_frame") is None else
                      {"frame": int(rec.meta["track_end_frame"]),
                       "reason": str(rec.meta.get("track_end_reason", ""))}),
        "columns": {
            "midlines.csv frame, point": "frame index (0 first), point index (0 at the neck)",
            "midlines.csv x_um, y_um": f"midline point, {frame}",
            "midlines.csv head_x_um, head_y_um": "head centre, same frame",
            "quality.csv head_x_um, head_y_um": "head centre, same frame",
            "tracking.nc midline_um, head_um, tether_um": "same frame (xy = x, y)",
        },
        "files": sorted(Path(v).name for v in (files or {}).values()),
    }


def write_tracking_outputs(result, out_dir: str | os.PathLike, *,
                           figure_process=None) -> dict[str, Path]:
    """Write every tracking output into ``out_dir`` (created if needed).

    Parameters
    ----------
    result : TrackingResult
    out_dir : path-like
    figure_process : flagella.tracking.figure_process.FigureProcess, optional
        A drawing process started earlier (:func:`~flagella.tracking.figure_process.
        start_figure_process`, before tracking, as ``flagella track`` does); default: one
        is started here. The contact sheet and the GIF are drawn there while the data
        files are written here.

    Returns
    -------
    dict of str to Path
        Keys ``midlines``, ``netcdf``, ``quality``, ``summary``, ``contact_sheet``,
        ``overlay``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "midlines": out / "midlines.csv",
        "netcdf": out / "tracking.nc",
        "quality": out / "quality.csv",
        "summary": out / "tracking_summary.json",
        "contact_sheet": out / "tracking_contact_sheet.png",
        "overlay": out / "tracking_overlay.gif",
    }
    if not result.snapshots:
        paths.pop("contact_sheet")
        paths.pop("overlay")
    if getattr(result, "drawing", None) is not None:
        _write_with_drawn(result, paths)
    else:
        _write_with_drawing(result, paths, figure_process)
    write_json(paths["summary"], tracking_summary(result, paths))
    return paths


def _write_data_files(result, paths: dict) -> None:
    rec = result.recording
    write_midline_csv(paths["midlines"], rec.midlines_um, fps=rec.fps, head_um=rec.head_um)
    write_tracking_netcdf(result, paths["netcdf"])
    write_text(paths["quality"], result.quality.to_csv(index=False, float_format="%.6g"))


def _write_with_drawn(result, paths: dict) -> None:
    """The data files, then the contact sheet and GIF the result's drawing process has
    drawn into memory meanwhile (:func:`~flagella.tracking.tracker.draw_after_tracking`);
    the process is ended."""
    proc, result.drawing = result.drawing, None
    try:
        _write_data_files(result, paths)
        png, gif = proc.drawn_images()
    except BaseException:
        proc.abort()
        raise
    proc.close()
    write_bytes(paths["contact_sheet"], png)
    write_bytes(paths["overlay"], gif)


def _write_with_drawing(result, paths: dict, figure_process) -> None:
    """The data files here while ``figure_process`` (or one started now) draws the
    contact sheet and this process then the GIF."""
    own = None
    figures = None
    if result.snapshots:
        figures = figure_process
        if figures is None:
            figures = own = FigureProcess()
        figures.draw(result, paths["contact_sheet"], paths["overlay"])
    try:
        _write_data_files(result, paths)
    finally:
        try:
            if figures is not None:
                figures.wait()
        finally:
            if own is not None:
                own.close()
