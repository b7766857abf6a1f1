"""``flagella.track``: a video in, midlines and quality control out (``flagella track``)."""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path

__all__ = ["Tracking", "track", "TRACK_FILES", "read_tracking_params"]

#: Files ``track`` writes into its folder (an earlier run's that are not rewritten go).
TRACK_FILES = ("midlines.csv", "tracking.nc", "quality.csv", "tracking_contact_sheet.png",
               "tracking_overlay.gif", "tracking_summary.json", "tracking.json", "summary.json")


@dataclass(frozen=True)
class Tracking:
    """The tracking of one recording.

    Attributes
    ----------
    result : flagella.tracking.TrackingResult
        ``recording`` (midlines (T, N, 2) µm, head (T, 2) µm, tether (2,) µm, fps Hz),
        ``quality`` (one row per frame), parameters, background, snapshots.
    """

    result: object

    @property
    def recording(self):
        """The tracked :class:`~flagella.io.recording.Recording` (input of
        :func:`flagella.analyze`)."""
        return self.result.recording

    @property
    def n_tracked(self) -> int:
        """Frames tracked."""
        return self.result.n_tracked

    @property
    def n_frames(self) -> int:
        """Frames in the recording."""
        return int(self.result.recording.n_frames)

    @property
    def tether_um(self):
        """Tether point (x, y), µm, in the run's coordinate frame (``y_axis``)."""
        return self.result.recording.tether_um

    @property
    def y_axis(self) -> str:
        """``"up"`` (signs as seen on the screen) or ``"down"`` (the image array's frame)."""
        return self.result.y_axis

    def to_dataset(self):
        """Midlines, head and tether as an :class:`xarray.Dataset` (``tracking.nc``)."""
        from flagella.tracking.outputs import tracking_dataset

        return tracking_dataset(self.result)

    def to_dataframe(self):
        """The per-frame quality table (``quality.csv``): tracked or not, why, tracked
        length µm, threshold, head position µm, ..."""
        return self.result.quality.copy()

    def save(self, out_dir: str | os.PathLike, *, figure_process=None) -> dict:
        """Write exactly what ``flagella track VIDEO --out out_dir`` writes (staged; an
        earlier run's other files removed). Returns name → Path. ``figure_process``: a
        drawing process started before tracking
        (:func:`flagella.tracking.figure_process.start_figure_process`)."""
        from flagella.io.outputs import staged_output_dir
        from flagella.tracking import write_tracking_outputs

        out = Path(out_dir)
        with staged_output_dir(out, replaces=TRACK_FILES) as stage:
            paths = write_tracking_outputs(self.result, stage,
                                           figure_process=figure_process)
        return {k: out / p.relative_to(stage) for k, p in paths.items()}


def track(video: str | os.PathLike, *, pixel_size_um: float | None = None,
          fps: float | None = None, invert: bool = False, head_side: str | None = None,
          tether_um: tuple[float, float] | None = None, threshold: str | None = None,
          workers: int | None = None, y_axis: str = "up", params=None,
          progress: bool = False, free_swimmer: bool = False,
          start_um: tuple[float, float] | None = None) -> Tracking:
    """Track the flagellum and head of a tethered (or free-swimming) cell through a
    recording.

    Parameters
    ----------
    video : path-like
        Multi-page or OME TIFF, AVI/MP4 (FFmpeg), a folder of numbered images, ND2.
    pixel_size_um : float, optional
        µm per pixel (default: the file's metadata; missing is an error).
    fps : float, optional
        Frame rate, Hz (default: the file's metadata).
    invert : bool
        A dark cell on a bright background (phase contrast); default dark-field.
    head_side : {"left", "right", "top", "bottom"}, optional
        Side of the image the head is on, when the head end is ambiguous.
    tether_um : (float, float), optional
        Tether point, µm, in the ``y_axis`` frame (default: least squares).
    threshold : {"adaptive", "search"}, optional
        Binarisation (default adaptive; ``search``: the paper's).
    workers : int, optional
        Worker processes (default: one per core, at most 4; the midlines do not depend
        on it).
    y_axis : {"up", "down"}
        y up the displayed image (signs as on the screen) or the image array's frame.
    params : TrackingParams, optional
        Every tracking parameter (the options above override it).
    progress : bool
        A tqdm bar on stderr.
    free_swimmer : bool
        The cell swims freely: followed across the field, its track ends where it leaves
        it (the reason recorded), frames where another cell touches it flagged, no tether
        (``TrackingParams.free_swimmer``).
    start_um : (float, float), optional
        Free swimmer: follow the cell nearest this point (x, y) µm in the first frame.

    Returns
    -------
    Tracking
    """
    from flagella.errors import InputError
    from flagella.tracking import TrackingParams, track_video

    if not Path(video).exists():
        raise InputError(f"{video}: no such file or folder")
    params = params or TrackingParams()
    changes = {}
    if tether_um is not None:
        changes["tether_um"] = tuple(tether_um)
    if threshold:
        changes["threshold_method"] = threshold
    if workers:
        changes["n_workers"] = workers
    if free_swimmer:
        changes["free_swimmer"] = True
    if start_um is not None:
        changes["start_um"] = tuple(start_um)
    if changes:
        params = replace(params, **changes)
    return Tracking(track_video(video, pixel_size_um=pixel_size_um, fps=fps, invert=invert,
                                head_side=head_side, params=params, progress=progress,
                                y_axis=y_axis))


def read_tracking_params(path: str | os.PathLike):
    """TrackingParams from a TOML file, as ``flagella track --params`` reads it (top level or a
    ``[tracking]`` table); a missing, unreadable or invalid file is an InputError."""
    import tomllib

    from flagella.errors import InputError
    from flagella.tracking import TrackingParams

    p = Path(path)
    if not p.is_file():
        raise InputError(f"--params {p}: " + ("is a folder, not a TOML file" if p.is_dir()
                                              else "no such file"))
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"--params {p}: not valid TOML ({exc})") from None
    table = data.get("tracking", data)
    if not isinstance(table, dict):
        raise InputError(f"--params {p}: 'tracking' must be a table ([tracking])")
    try:
        return TrackingParams.from_dict(table)
    except (TypeError, ValueError, KeyError) as exc:
        raise InputError(f"--params {p}: {exc}") from None
