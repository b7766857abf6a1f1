"""Reading any input ``flagella analyze`` accepts, trimming it, and folders of inputs."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from dataclasses import replace
from pathlib import Path

from flagella.errors import InputError, ParameterError

__all__ = ["RECOGNISED_SUFFIXES", "expand_inputs", "parse_frames", "check_frames", "trim_frames",
           "load", "read", "is_video", "metadata_conflicts", "video_metadata"]

#: Suffixes of the midline / kymograph / results files :func:`load` reads (besides videos,
#: :func:`flagella.io.video.is_video_path`); the reader's own list
#: (:func:`flagella.io.midlines.read_recording`).
RECOGNISED_SUFFIXES = (".csv", ".xyz", ".txt", ".npy", ".npz", ".nc", ".h5", ".hdf5")
#: Files an operating system leaves in folders (never a user's input).
_SYSTEM_FILES = {"thumbs.db", "desktop.ini", "icon\r"}


def is_video(path: str | os.PathLike) -> bool:
    """True when ``path`` is a recording to track (a video file or a folder of images)."""
    from flagella.io.video import is_video_path

    return is_video_path(path)


def _camera_file(p: Path) -> bool:
    """A camera file given by name that folder listings skip (a Photron ``.mraw``, listed by
    its ``.cih`` header): still a recording to track."""
    from flagella.io.formats import SUFFIXES

    return p.is_file() and p.suffix.lower() in SUFFIXES


def _recognised(p: Path) -> bool:
    """A file of a recognised kind; of a SpermQ set (…_coordX/Y/Z.txt) only the X table, so
    that the set counts once (its Y and Z tables are its companions)."""
    from flagella.io.spermq import is_spermq_path

    if is_spermq_path(p) and not p.is_dir():
        return p.name.lower().endswith("_coordx.txt")
    return p.suffix.lower() in RECOGNISED_SUFFIXES or is_video(p)


def _hidden(rel: Path) -> bool:
    return any(part.startswith(".") for part in rel.parts)


def _companions(found: list[Path]) -> set[Path]:
    """Files of a kind flagella does not read that share their folder and stem with one it
    reads: parts of that recording (Photron's .mraw beside its .cih, a metadata sidecar)."""
    from flagella.io.spermq import is_spermq_path

    stems = {(f.parent, f.stem.lower()) for f in found if _recognised(f)}
    sets = {(f.parent, f.name.lower()[: -len("_coordx.txt")]) for f in found
            if is_spermq_path(f) and f.name.lower().endswith("_coordx.txt")}
    return {f for f in found if not _recognised(f) and not f.is_dir()
            and ((f.parent, f.stem.lower()) in stems
                 or (is_spermq_path(f) and (f.parent, f.name.lower()[:-len("_coordy.txt")])
                     in sets))}


def _folder_entries(p: Path, *, recursive: bool, exclude: set[Path]):
    """(entries, sub-folders not searched) of the folder ``p``: every visible file, with
    ``recursive`` also image folders and the files below (not those inside an image folder
    or an excluded folder)."""
    found, skipped, inside = [], [], []
    for f in sorted(p.rglob("*") if recursive else p.iterdir()):
        rel = f.relative_to(p)
        if _hidden(rel) or f.name.lower() in _SYSTEM_FILES:
            continue
        if any(f == d or d in f.parents for d in (*exclude, *inside)):
            continue
        if f.is_dir():
            if recursive and is_video(f):
                found.append(f)
                inside.append(f)
            elif not recursive:
                skipped.append(f)
            continue
        found.append(f)
    comp = _companions(found)
    return [f for f in found if f not in comp], skipped


def expand_inputs(inputs: Iterable[str | os.PathLike], *, recursive: bool = False,
                  exclude: Iterable[str | os.PathLike] = (),
                  note: Callable[[str], None] | None = None) -> list[str]:
    """Replace each folder that is not itself a recording by the inputs inside it.

    A folder of images is a video and stays one input, and so does a folder holding one
    SpermQ recording (its ``…_coordX/Y/Z.txt`` tables). Any other folder gives every visible
    file directly inside it, sorted by path, so that each becomes a row of the batch, read
    or failed (a file of a kind flagella does not read fails with a message naming it);
    with ``recursive`` also the files in its sub-folders (an image folder among them is one
    input). Left out: hidden files and folders (names starting with "."), files an operating
    system leaves (``Thumbs.db``), files of an unread kind that share their stem with a
    recording beside them (its companions: Photron's ``.mraw`` beside the ``.cih``, the Y and
    Z tables of a SpermQ set beside its X table), and the folders in ``exclude`` (a batch's
    output folder inside its input folder). Sub-folders not searched (without
    ``recursive``) are told through ``note``. Files are kept as given.

    Raises
    ------
    InputError
        A folder with nothing in it to analyse.
    """
    from flagella.io.spermq import is_spermq_path

    out: list[str] = []
    ex = {Path(e).absolute() for e in exclude}
    say = note or (lambda msg: None)
    for item in inputs:
        p = Path(item)
        if not p.is_dir() or is_video(p) or is_spermq_path(p):
            out.append(str(item))
            continue
        found, skipped = _folder_entries(p.absolute(), recursive=recursive, exclude=ex)
        found = [p / f.relative_to(p.absolute()) for f in found]
        if skipped:
            names = ", ".join(f.name for f in skipped[:5]) + (" ..." if len(skipped) > 5 else "")
            say(f"{p}: {len(skipped)} sub-folder(s) not searched ({names}); pass --recursive "
                "to analyse the recordings inside them")
        if not any(_recognised(f) for f in found):
            hint = "" if recursive else " (pass --recursive to search its sub-folders)"
            raise InputError(f"{p}: a folder without any recognised input (midline CSV, XYZ, "
                             f".npy/.npz, SpermQ tables, results .nc/.h5 or video){hint}")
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
    return check_frames((a, b), flag=flag, shown=str(text))


def _frame_number(v, *, what: str, flag: str, shown: str) -> int | None:
    """One end of a frame range: None, or an integer >= 0 (a float only when whole)."""
    import numbers

    if v is None:
        return None
    whole = (isinstance(v, numbers.Integral) and not isinstance(v, bool)) or (
        isinstance(v, numbers.Real) and not isinstance(v, bool) and float(v).is_integer())
    if not whole:
        raise ParameterError(f"{flag} {shown}: the {what} frame must be a whole frame number "
                             f"(an integer >= 0, numbered as in the file), got {v!r}")
    if int(v) < 0:
        raise ParameterError(f"{flag} {shown}: frame numbers are >= 0 (numbered as in the "
                             f"file, from 0), got {int(v)} as the {what} frame")
    return int(v)


def check_frames(frames, *, flag: str = "frames",
                 shown: str | None = None) -> tuple[int | None, int | None] | None:
    """A frame range as every ``frames=`` option takes it, checked: ``(A, B)`` or None.

    Parameters
    ----------
    frames : None, "A:B", or a pair (A, B)
        Frames ``A`` to ``B - 1`` (numbered as in the file, from 0; half-open); either end may
        be None (or empty in the string).
    flag : str
        The option's name in the messages (``--frames`` on the command line).

    Raises
    ------
    ParameterError
        Not a pair, an end that is not a whole number >= 0, a stop frame not after the first.
    """
    if frames is None:
        return None
    if isinstance(frames, str):
        return parse_frames(frames, flag=flag)
    try:
        a, b = frames
    except (TypeError, ValueError):
        raise ParameterError(f"{flag} {frames!r}: expected a pair (first frame, stop frame) "
                             "of integers, or 'A:B'") from None
    shown = shown or f"({a!r}, {b!r})"
    a = _frame_number(a, what="first", flag=flag, shown=shown)
    b = _frame_number(b, what="stop", flag=flag, shown=shown)
    if a is not None and b is not None and b <= a:
        raise ParameterError(f"{flag} {shown}: the stop frame must be after the first "
                             f"(half-open: frames {a}:{b} would keep frames {a} to {b - 1}, "
                             "none)")
    return a, b


def trim_frames(rec, frames: tuple[int | None, int | None] | str | None):
    """The recording's frames ``A`` to ``B - 1`` (half-open, numbered as in the file).

    Parameters
    ----------
    rec : Recording
    frames : (int or None, int or None), "A:B" or None
        None keeps every frame (checked by :func:`check_frames`).

    Raises
    ------
    ParameterError
        A range that is not one (:func:`check_frames`), that starts beyond the recording or
        keeps no frame.
    """
    frames = check_frames(frames)
    if frames is None:
        return rec
    n = rec.n_frames
    a, b = frames
    a = 0 if a is None else a
    b = n if b is None else b
    if a >= n or b > n:
        shown = f"{'' if frames[0] is None else frames[0]}:{'' if frames[1] is None else frames[1]}"
        raise ParameterError(f"frames {shown}: {rec.source} has {n} frames (0 to {n - 1}); "
                             "choose a range within them")
    sl = slice(a, b)
    changes = {"meta": {**rec.meta, "frames": [a, b]}}
    for name in ("midlines_um", "curvature_per_um", "head_um", "z_um"):
        v = getattr(rec, name)
        if v is not None:
            changes[name] = v[sl]
    return replace(rec, **changes)


#: Relative difference between a given frame rate / pixel size and the file's own beyond
#: which the two disagree (a rounding in the file's metadata stays below it).
_METADATA_RTOL = 1e-3


def metadata_conflicts(path: str | os.PathLike, *, fps: float | None = None,
                       pixel_size_um: float | None = None, file_fps: float | None = None,
                       file_pixel_size_um: float | None = None) -> list[str]:
    """Warnings for a frame rate / pixel size given beside a file that carries another one.

    The given value is used (it may correct a camera's wrong metadata), so that the user who
    typed it gets what they asked; the warning says both values, so that a slip of the
    finger does not pass silently. ``file_*``: the file's own values (None: not carried).
    """
    out = []
    for what, unit, flag, given, own in (("frame rate", "Hz", "--fps", fps, file_fps),
                                         ("pixel size", "µm", "--pixel-size-um",
                                          pixel_size_um, file_pixel_size_um)):
        if given is None or own is None or not own > 0:
            continue
        if abs(float(given) - float(own)) > _METADATA_RTOL * abs(float(own)):
            out.append(f"{flag} {float(given):g} {unit} overrides the {what} of {path}, which "
                       f"says {float(own):g} {unit} (the given value is used: every frequency "
                       f"and rotation scales by the ratio, {float(given) / float(own):.3g}×); "
                       f"leave {flag} out to use the file's")
    return out


def video_metadata(path: str | os.PathLike) -> tuple[float | None, float | None]:
    """(fps, pixel_size_um) of a video's metadata (None where absent or unreadable)."""
    from flagella.errors import FlagellaError
    from flagella.io.video import open_video

    try:
        with open_video(path) as src:
            return src.fps, src.pixel_size_um
    except (FlagellaError, OSError):  # the tracking says what is wrong with the file
        return None, None


def _check_video_only(path: Path, *, pixel_size_um, invert, y_axis) -> None:
    given = [flag for flag, v in (("pixel_size_um", pixel_size_um), ("invert", invert),
                                  ("y_axis", None if y_axis in (None, "up") else y_axis))
             if v not in (None, False)]
    if given:
        raise ParameterError(f"{path}: {', '.join(given)} appl{'ies' if len(given) == 1 else 'y'}"
                             " to a video (tracked first), and this file is not one (its "
                             "midlines or curvature are already in µm); leave it out")


def load(path: str | os.PathLike, *, fps: float | None = None,
         pixel_size_um: float | None = None, invert: bool = False, y_axis: str = "up",
         flip_sign: bool = False, kymograph_ds_um: float | None = None,
         frames: tuple[int | None, int | None] | None = None,
         progress: Callable[[str], None] | None = None, progress_bars: bool = False,
         free_swimmer: bool = False):
    """Read (or track) one input: ``(Recording, TrackingResult or None)``.

    See :func:`read` for the parameters; ``progress_bars`` draws tracking's tqdm bar;
    ``free_swimmer``: a video is tracked as a free swimmer (``TrackingParams``). The
    recording's ``meta["warnings"]`` lists what the caller should be told (a frame rate given
    beside a file that says another).
    """
    from flagella.io.midlines import read_recording

    say = progress or (lambda msg: None)
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file or folder")
    frames = check_frames(frames)
    tracking = None
    if is_video(path) or _camera_file(path):
        from flagella.tracking import TrackingParams, track_video

        own_fps, own_px = video_metadata(path)
        notes = metadata_conflicts(path, fps=fps, pixel_size_um=pixel_size_um,
                                   file_fps=own_fps, file_pixel_size_um=own_px)
        say(f"tracking {path}")
        tracking = track_video(path, pixel_size_um=pixel_size_um, fps=fps, invert=invert,
                               progress=progress_bars, y_axis=y_axis,
                               params=TrackingParams(free_swimmer=bool(free_swimmer)))
        rec = tracking.recording
        end = rec.meta.get("track_end_frame")
        if end is not None and frames is None:
            frames = (0, int(end))  # a free swimmer's frames after its track ended: none
    else:
        from flagella.io.spermq import is_spermq_path

        if path.is_file() and not (_recognised(path) or is_spermq_path(path)):
            from flagella.io.video import VIDEO_SUFFIXES

            raise InputError(
                f"{path}: not a kind of file flagella reads (suffix "
                f"{path.suffix.lower() or 'none'!r}); it reads midline CSV (.csv), XYZ text "
                "(.xyz, .txt), arrays (.npy, .npz), results (.nc, .h5) and videos "
                f"({', '.join(VIDEO_SUFFIXES)}, a folder of images)")
        _check_video_only(path, pixel_size_um=pixel_size_um, invert=invert, y_axis=y_axis)
        rec = read_recording(path)
        notes = metadata_conflicts(path, fps=fps, file_fps=rec.fps)
        rec = rec.with_fps(fps)
    if rec.curvature_per_um is not None and not rec.has_positions:
        c = -rec.curvature_per_um if flip_sign else rec.curvature_per_um
        rec = replace(rec, curvature_per_um=c,
                      curvature_ds_um=0.9 if kymograph_ds_um is None else kymograph_ds_um)
    elif flip_sign or kymograph_ds_um is not None:
        flag = "--flip-sign" if flip_sign else f"--kymograph-ds-um {kymograph_ds_um:g}"
        raise InputError(f"{path}: {flag} applies to curvature kymographs only, and this file "
                         "holds midlines (positions); leave it out")
    if notes:
        rec = replace(rec, meta={**rec.meta, "warnings": [*rec.meta.get("warnings", []),
                                                          *notes]})
    return trim_frames(rec, frames), tracking


def read(path: str | os.PathLike, fps: float | None = None, *,
         pixel_size_um: float | None = None, invert: bool = False, y_axis: str = "up",
         flip_sign: bool = False, kymograph_ds_um: float | None = None,
         frames: tuple[int | None, int | None] | str | None = None,
         progress: Callable[[str], None] | None = None):
    """Read any input ``flagella analyze`` accepts into a :class:`~flagella.io.recording.Recording`.

    Parameters
    ----------
    path : path-like
        A midline CSV (with a ``z_um`` column: 3D), an XYZ file, a ``.npy``/``.npz`` of
        midlines (frames, points, 2) or (frames, points, 3) µm or of a curvature kymograph
        (frames, points) 1/µm, SpermQ / SpermQ-MF coordinate tables (any one of
        ``…_coordX.txt``, ``…_coordY.txt``, ``…_coordZ.txt`` or their folder; tracking
        defects handled, see ``Recording.meta["defects"]``), a ``results.nc`` of an earlier
        analysis, or a video (TIFF stack, AVI/MP4, folder of images, ND2), which is tracked
        first exactly as ``flagella analyze VIDEO`` does (use :func:`flagella.track` to keep
        the tracking's quality control).
    fps : float, optional
        Frame rate, frames/s (Hz), when the file does not carry it. Given beside a file that
        carries another, it is used and ``meta["warnings"]`` says both (``flagella
        analyze`` prints it).
    pixel_size_um : float, optional
        Video only (refused for other files): µm per pixel when the metadata lacks it.
    invert : bool
        Video only: a dark flagellum on a bright background (phase contrast).
    y_axis : {"up", "down"}
        Video only: the coordinate frame (``docs/tracking.md``); "down" is refused for
        other files.
    flip_sign : bool
        Negate a kymograph's curvature (sources whose sign convention is opposite to ours,
        counter-clockwise positive).
    kymograph_ds_um : float, optional
        Arclength spacing of a kymograph's columns, µm (default 0.9); refused for midlines.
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
        A file that cannot be read, a frame range that is not one or lies outside the
        recording, an option of another kind of input (a video's for a CSV, a kymograph's
        for midlines).
    """
    rec, _ = load(path, fps=fps, pixel_size_um=pixel_size_um, invert=invert, y_axis=y_axis,
                  flip_sign=flip_sign, kymograph_ds_um=kymograph_ds_um, frames=frames,
                  progress=progress)
    return rec
