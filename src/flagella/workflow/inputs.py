"""Reading any input ``flagella analyze`` accepts, trimming it, and folders of inputs."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from dataclasses import replace
from pathlib import Path

from flagella.errors import InputError, ParameterError

__all__ = ["RECOGNISED_SUFFIXES", "expand_inputs", "parse_frames", "trim_frames", "load", "read",
           "is_video"]

#: Suffixes of the midline / kymograph / results files a folder of inputs is searched for
#: (besides videos, :func:`flagella.io.video.is_video_path`).
RECOGNISED_SUFFIXES = (".csv", ".xyz", ".npy", ".npz", ".nc")


def is_video(path: str | os.PathLike) -> bool:
    """True when ``path`` is a recording to track (a video file or a folder of images)."""
    from flagella.io.video import is_video_path

    return is_video_path(path)


def _recognised(p: Path) -> bool:
    return p.is_file() and (p.suffix.lower() in RECOGNISED_SUFFIXES or is_video(p))


def expand_inputs(inputs: Iterable[str | os.PathLike], *, recursive: bool = False) -> list[str]:
    """Replace each folder that is not itself a recording by the inputs inside it.

    A folder of images is a video and stays one input. Any other folder gives every file of
    a recognised kind (:data:`RECOGNISED_SUFFIXES`, videos) directly inside it, sorted by
    path; with ``recursive`` also those in its sub-folders (and image folders among them).
    Files are kept as given. A folder with nothing recognised is an :class:`InputError`.
    """
    out: list[str] = []
    for item in inputs:
        p = Path(item)
        if not p.is_dir() or is_video(p):
            out.append(str(item))
            continue
        found = sorted(f for f in (p.rglob("*") if recursive else p.iterdir())
                       if _recognised(f) or (recursive and f.is_dir() and is_video(f)))
        if not found:
            hint = "" if recursive else " (pass --recursive to search its sub-folders)"
            raise InputError(f"{p}: a folder without any recognised input (midline CSV, XYZ, "
                             f".npy/.npz, results .nc or video){hint}")
        out.extend(str(f) for f in found)
    return out


def parse_frames(text: str | None, *,
                 flag: str = "--frames") -> tuple[int | None, int | None] | None:
    """``"A:B"`` → ``(A, B)`` (either side may be empty), or None for None.

    Frames are numbered as in the file (the first is 0), half-open: ``100:600`` keeps frames
    100 to 599.
    """
    if text is None:
        return None
    parts = str(text).split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        a, b = (int(v) if v.strip() else None for v in parts)
    except ValueError:
        raise ParameterError(f"{flag} expects 'A:B' (first frame, stop frame; integers, "
                             f"either may be empty), got {text!r}") from None
    if (a is not None and a < 0) or (b is not None and b < 0):
        raise ParameterError(f"{flag} {text}: frame numbers are >= 0 (as in the file)")
    if a is not None and b is not None and b <= a:
        raise ParameterError(f"{flag} {text}: the stop frame must be after the first "
                             "(half-open: A:B keeps frames A to B-1)")
    return a, b


def trim_frames(rec, frames: tuple[int | None, int | None] | None):
    """The recording's frames ``A`` to ``B - 1`` (half-open, numbered as in the file).

    Parameters
    ----------
    rec : Recording
    frames : (int or None, int or None) or None
        None keeps every frame.

    Raises
    ------
    ParameterError
        A range that starts beyond the recording or keeps no frame.
    """
    if frames is None:
        return rec
    n = rec.n_frames
    a, b = frames
    a = 0 if a is None else a
    b = n if b is None else b
    if a >= n or b > n:
        raise ParameterError(f"--frames {frames[0] or ''}:{frames[1] or ''}: {rec.source} has "
                             f"{n} frames (0 to {n - 1}); choose a range within them")
    sl = slice(a, b)
    changes = {"meta": {**rec.meta, "frames": [a, b]}}
    for name in ("midlines_um", "curvature_per_um", "head_um"):
        v = getattr(rec, name)
        if v is not None:
            changes[name] = v[sl]
    return replace(rec, **changes)


def load(path: str | os.PathLike, *, fps: float | None = None,
         pixel_size_um: float | None = None, invert: bool = False, y_axis: str = "up",
         flip_sign: bool = False, kymograph_ds_um: float | None = 0.9,
         frames: tuple[int | None, int | None] | None = None,
         progress: Callable[[str], None] | None = None, progress_bars: bool = False,
         free_swimmer: bool = False):
    """Read (or track) one input: ``(Recording, TrackingResult or None)``.

    See :func:`read` for the parameters; ``progress_bars`` draws tracking's tqdm bar;
    ``free_swimmer``: a video is tracked as a free swimmer (``TrackingParams``).
    """
    from flagella.io.midlines import read_recording

    say = progress or (lambda msg: None)
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file or folder")
    tracking = None
    if is_video(path):
        from flagella.tracking import TrackingParams, track_video

        say(f"tracking {path}")
        tracking = track_video(path, pixel_size_um=pixel_size_um, fps=fps, invert=invert,
                               progress=progress_bars, y_axis=y_axis,
                               params=TrackingParams(free_swimmer=bool(free_swimmer)))
        rec = tracking.recording
        end = rec.meta.get("track_end_frame")
        if end is not None and frames is None:
            frames = (0, int(end))  # a free swimmer's frames after its track ended: none
    else:
        rec = read_recording(path, fps=fps)
    if rec.curvature_per_um is not None and not rec.has_positions:
        c = -rec.curvature_per_um if flip_sign else rec.curvature_per_um
        rec = replace(rec, curvature_per_um=c,
                      curvature_ds_um=0.9 if kymograph_ds_um is None else kymograph_ds_um)
    elif flip_sign:
        raise InputError(f"{path}: --flip-sign applies to curvature kymographs only")
    return trim_frames(rec, frames), tracking


def read(path: str | os.PathLike, fps: float | None = None, *,
         pixel_size_um: float | None = None, invert: bool = False, y_axis: str = "up",
         flip_sign: bool = False, kymograph_ds_um: float = 0.9,
         frames: tuple[int | None, int | None] | str | None = None,
         progress: Callable[[str], None] | None = None):
    """Read any input ``flagella analyze`` accepts into a :class:`~flagella.io.recording.Recording`.

    Parameters
    ----------
    path : path-like
        A midline CSV, an XYZ file, a ``.npy``/``.npz`` of midlines (frames, points, 2) µm or
        of a curvature kymograph (frames, points) 1/µm, a ``results.nc`` of an earlier
        analysis, or a video (TIFF stack, AVI/MP4, folder of images, ND2), which is tracked
        first exactly as ``flagella analyze VIDEO`` does (use :func:`flagella.track` to keep
        the tracking's quality control).
    fps : float, optional
        Frame rate, frames/s (Hz), when the file does not carry it (overrides a video's).
    pixel_size_um : float, optional
        Video only: µm per pixel when the metadata lacks it.
    invert : bool
        Video only: a dark flagellum on a bright background (phase contrast).
    y_axis : {"up", "down"}
        Video only: the coordinate frame (``docs/tracking.md``).
    flip_sign : bool
        Negate a kymograph's curvature (sources whose sign convention is opposite to ours,
        counter-clockwise positive).
    kymograph_ds_um : float
        Arclength spacing of a kymograph's columns, µm.
    frames : (int, int) or "A:B", optional
        Keep frames ``A`` to ``B - 1`` only (numbered as in the file, half-open; either end
        may be None).
    progress : callable, optional
        Called with a short message before each step.

    Returns
    -------
    Recording

    Raises
    ------
    InputError, ParameterError
        A file that cannot be read, a frame range outside the recording.
    """
    if isinstance(frames, str):
        frames = parse_frames(frames)
    rec, _ = load(path, fps=fps, pixel_size_um=pixel_size_um, invert=invert, y_axis=y_axis,
                  flip_sign=flip_sign, kymograph_ds_um=kymograph_ds_um, frames=frames,
                  progress=progress)
    return rec
