"""Recordings in, midlines out: :func:`track_video` and :func:`track_frames`.

The recording is streamed in chunks (never loaded whole): a background model from frames
sampled across it, a short initialisation on the first frames (neck radius; the targets
of the paper's threshold search), then every frame through :class:`FrameTracker`,
optionally in worker processes over contiguous segments. A last pass flags frames much
shorter than the median, estimates the tether point and checks that enough frames were
tracked.

Coordinates (:mod:`flagella.tracking.coordinates`): x = column · pixel size and, by default
(``y_axis="up"``), y = (H − 1 − row) · pixel size, up the displayed image, so that rotation
and curvature have the signs seen on the screen (counter-clockwise positive);
``y_axis="down"`` keeps the image array's own frame (y = row · pixel size). Head, tether,
midlines and the quality table's head columns are all in the chosen frame.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field

import numpy as np

from flagella.errors import InputError, ParameterError, TrackingError
from flagella.io.names import display_name
from flagella.io.recording import Recording
from flagella.io.video import ArraySource, FFmpegSource, VideoSource, open_video
from flagella.tracking.background import Background, estimate_background, sample_indices
from flagella.tracking.coordinates import (
    check_y_axis,
    coordinates_text,
    direction_to_um,
    pixel_to_um,
    signs_text,
    um_to_pixel,
)
from flagella.tracking.frame import FrameResult, FrameTracker
from flagella.tracking.head import estimate_tether
from flagella.tracking.params import TrackingParams
from flagella.tracking.processes import fork_is_safe

__all__ = ["TrackingResult", "track_video", "track_frames"]

_INIT_FRAMES = 24
_SHEET_FRAMES = 12
_GIF_FRAMES = 50
# frames a worker tracks before its segment, to start it in the state a single pass has
_WARM_FRAMES = 4


@dataclass
class TrackingResult:
    """What tracking a recording produced.

    Attributes
    ----------
    recording : Recording
        ``midlines_um`` (T, N, 2) µm, neck first, NaN-padded (and NaN for untracked frames);
        ``head_um`` (T, 2); ``tether_um`` (2,); ``fps``; ``meta`` with ``pixel_size_um``,
        ``n_tracked``, ``n_frames``, ``image_shape``, ``invert``, ``params``, ``y_axis``,
        ``coordinates`` and ``signs`` (what the frame is, what positive Ω and curvature
        mean on the screen).
    quality : pandas.DataFrame
        One row per frame: ``frame, tracked, reason, tracked_length_um, threshold`` and
        ``head_x_um, head_y_um, n_points, snr, tip_extension_um``.
    params : TrackingParams
    background : Background
        The background model (camera units).
    snapshots : dict of int to ndarray, shape (H, W)
        Raw frames kept for the QC images (a few spread over the recording + the first
        ~50).
    source_name : str
        The recording's name as given (its path), used in messages.
    drawing : FigureProcess or None
        The process drawing the contact sheet and the overlay GIF into memory since the
        tracking ended (where the caller asked for it: :func:`draw_after_tracking`, as
        ``flagella analyze VIDEO`` does); :func:`~flagella.tracking.outputs.
        write_tracking_outputs` writes what it drew and ends it.
    """

    recording: Recording
    quality: pandas.DataFrame  # noqa: F821 - imported where it is built (_assemble)
    params: TrackingParams
    background: Background
    snapshots: dict = field(default_factory=dict, repr=False)
    source_name: str = "<array>"
    drawing: object | None = field(default=None, repr=False, compare=False)

    @property
    def n_tracked(self) -> int:
        """Number of tracked frames."""
        return int(self.quality["tracked"].sum())

    @property
    def y_axis(self) -> str:
        """``"up"`` or ``"down"``: the direction of the y coordinate on the displayed image."""
        return str(self.recording.meta.get("y_axis", "up"))

    def summary(self) -> str:
        """One line: frames tracked, mean tracked length, the coordinate frame."""
        q = self.quality
        lengths = q.loc[q["tracked"], "tracked_length_um"]
        mean_len = float(lengths.mean()) if len(lengths) else float("nan")
        frame = ("y up the image: signs as seen on the screen" if self.y_axis == "up" else
                 "y down the image (array frame): signs mirrored on the screen")
        return (f"{self.source_name}: tracked {self.n_tracked}/{len(q)} frames "
                f"({100 * self.n_tracked / max(len(q), 1):.1f} %), mean tracked length "
                f"{mean_len:.1f} µm; {frame}")


def _prefetch(chunks):
    """Iterate ``chunks`` with the next chunk read in a thread meanwhile (reads release the
    GIL, so I/O overlaps with tracking; two chunks are in memory at a time)."""
    from concurrent.futures import ThreadPoolExecutor

    it = iter(chunks)
    with ThreadPoolExecutor(max_workers=1) as ex:
        fut = ex.submit(next, it, None)
        while True:
            chunk = fut.result()
            if chunk is None:
                return
            fut = ex.submit(next, it, None)
            yield chunk


# --------------------------------------------------------------------------- workers
_FORK_SOURCE: VideoSource | None = None


def _open_spec(spec) -> VideoSource:
    if spec[0] == "path":
        return open_video(spec[1])
    if _FORK_SOURCE is None:  # pragma: no cover - defensive
        raise TrackingError("worker has no source")
    return _FORK_SOURCE


def _track_segment(spec, start, stop, bg, params, p, shape, head_side, neck_px, exp_area,
                   exp_len, axes_px, keep):
    """Track frames ``start..stop-1``: first the ``_WARM_FRAMES`` before ``start`` (results
    discarded), so that the tracker's state at ``start`` — the previous head and box —
    is the one the frames before leave, as in one pass over the recording."""
    src = _open_spec(spec)
    try:
        tracker = FrameTracker(bg, params, p, shape, head_side=head_side,
                               neck_radius_px=neck_px, expected_area_px=exp_area,
                               expected_length_px=exp_len, head_axes_px=axes_px)
        out, snaps = [], {}
        i = max(0, start - _WARM_FRAMES)
        for chunk in _prefetch(src.iter_chunks(params.chunk_frames, start=i, stop=stop)):
            for fr in chunk:
                res = tracker.track(fr, i)
                if i >= start:
                    out.append(res)
                    if i in keep:
                        snaps[i] = np.array(fr)
                i += 1
        return start, out, snaps
    finally:
        if spec[0] == "path":
            src.close()


# --------------------------------------------------------------------------- driver
def _resolve(source: VideoSource, pixel_size_um, fps):
    p = pixel_size_um if pixel_size_um is not None else source.pixel_size_um
    f = fps if fps is not None else source.fps
    if p is None:
        raise InputError(
            f"{source.name}: the pixel size is unknown (no OME PhysicalSizeX or TIFF "
            "resolution in the file); give it with --pixel-size-um (the paper's set-up: 0.34)"
        )
    if f is None:
        raise InputError(
            f"{source.name}: the frame rate is unknown (not in the file's metadata); give it "
            "with --fps (the paper recorded at 500 frames/s)"
        )
    if not (np.isfinite(p) and p > 0):
        raise ParameterError(f"{source.name}: pixel_size_um must be > 0, got {p}")
    if not (np.isfinite(f) and f > 0):
        raise ParameterError(f"{source.name}: fps must be > 0, got {f}")
    return float(p), float(f)


def _progress_bar(total: int, enabled: bool, name: str):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=f"tracking {display_name(name)}", unit="frame",
                file=sys.stderr, leave=False)


def track_video(
    path_or_source: str | os.PathLike | VideoSource,
    *,
    pixel_size_um: float | None = None,
    fps: float | None = None,
    invert: bool = False,
    head_side: str | None = None,
    params: TrackingParams | None = None,
    progress: bool = True,
    y_axis: str = "up",
) -> TrackingResult:
    """Track a tethered cell through a recording.

    Parameters
    ----------
    path_or_source : path-like or VideoSource
        A recording :func:`flagella.io.video.open_video` reads, or an open source.
    pixel_size_um : float, optional
        µm per pixel; overrides the file's metadata (required when it has none).
    fps : float, optional
        Frames per second; overrides the file's metadata (required when it has none).
    invert : bool
        Dark cell on a bright background (phase contrast) instead of dark-field.
    head_side : {"left", "right", "top", "bottom"}, optional
        Side of the image the head is on, to pick the head end when it is ambiguous.
    params : TrackingParams, optional
    progress : bool
        Show a progress bar on stderr.
    y_axis : {"up", "down"}, default "up"
        Direction of the y coordinate on the displayed image (row 0 at the top). "up":
        y = (H − 1 − row) · pixel size, so rotation and curvature come out as seen on the
        screen (counter-clockwise positive); "down": y = row · pixel size, the image
        array's frame (mirrored on the screen). ``params.tether_um`` is read in this frame.

    Returns
    -------
    TrackingResult

    Raises
    ------
    InputError
        Unreadable recording, or pixel size / frame rate unknown.
    TrackingError
        Fewer than ``params.min_tracked_fraction`` of the frames could be tracked; the
        message lists the reasons and the first frame of each.
    """
    params = params or TrackingParams()
    check_y_axis(y_axis)
    if head_side is not None and head_side not in ("left", "right", "top", "bottom"):
        raise ParameterError(
            f"head_side must be one of left, right, top, bottom or None, got {head_side!r}"
        )
    own = not isinstance(path_or_source, VideoSource)
    source = None
    try:
        source = open_video(path_or_source) if own else path_or_source
        return _track(source, pixel_size_um, fps, invert, head_side, params, progress, y_axis)
    except BaseException:
        _discard_drawing()  # a drawing process asked for is not left waiting
        raise
    finally:
        if own and source is not None:
            source.close()


def track_frames(
    frames_uint: np.ndarray,
    *,
    pixel_size_um: float,
    fps: float,
    invert: bool = False,
    head_side: str | None = None,
    params: TrackingParams | None = None,
    progress: bool = False,
    y_axis: str = "up",
) -> TrackingResult:
    """:func:`track_video` for an in-memory stack of frames.

    Parameters
    ----------
    frames_uint : ndarray, shape (T, H, W)
        Raw frames (integer or float).
    pixel_size_um : float
        µm per pixel.
    fps : float
        Frames per second.

    Other parameters are those of :func:`track_video`.
    """
    src = ArraySource(frames_uint, fps=fps, pixel_size_um=pixel_size_um)
    return track_video(src, pixel_size_um=pixel_size_um, fps=fps, invert=invert,
                       head_side=head_side, params=params, progress=progress, y_axis=y_axis)


def _preload(names=()):
    """In a thread: numba's set-up (:func:`~flagella.tracking.background.warm_kernels`),
    needed first, while this thread reads and sorts the sampled frames (NumPy, without
    the GIL), then ``names`` imported. Returns the thread (joined before worker processes
    are forked: a fork while a thread imports may copy its locks held). With worker
    processes, what the end of tracking imports (:data:`_AT_THE_END`) is left to the
    workers' time instead: imported here, beside the background model, it held the GIL
    the model's Python needs and started the workers 0.19 s later (median of 8 runs)."""
    from flagella.tracking.background import warm_kernels

    def run():
        try:
            warm_kernels()
        except Exception:  # noqa: BLE001 - loaded (and reported) again where used
            pass
        _import_quietly(names)

    return _started_thread(run, "flagella-preload")


#: What the end of tracking imports (the quality table, the netCDF writer): imported
#: while the workers track, or by :func:`_preload` where one process tracks.
_AT_THE_END = ("pandas", "h5netcdf")


def _import_quietly(names) -> None:
    """Import ``names`` (a failure is left to the caller's own import, which reports it)."""
    import importlib

    for name in names:
        try:
            importlib.import_module(name)
        except Exception:  # noqa: BLE001 - imported (and reported) again where used
            pass


def _started_thread(target, name: str):
    """A started daemon thread running ``target``."""
    import threading

    thread = threading.Thread(target=target, name=name, daemon=True)
    thread.start()
    return thread


#: Modules to import while the frames are tracked in worker processes (what the caller
#: needs next): see :func:`preload_while_tracking`.
_WHILE_TRACKING: list[str] = []


def preload_while_tracking(*modules: str) -> None:
    """Import ``modules`` in a thread of this process while the next recording's frames
    are tracked in worker processes (this process only waits for them then), so that
    what the caller needs after the tracking — ``flagella analyze VIDEO``'s analysis and
    report, 1.5 s of imports — is loaded meanwhile, not after. Only with worker processes
    (one process tracking has no idle time); the names are forgotten after that tracking.
    The thread starts once the workers are forked and is joined before the tracking
    returns (no process is forked while it imports)."""
    _WHILE_TRACKING.extend(m for m in modules if m not in _WHILE_TRACKING)


def _import_in_thread(names: list[str]):
    """A started thread importing ``names`` (failures left to the caller's own import)."""
    return _started_thread(lambda: _import_quietly(names), "flagella-preload-next")


def _workers(source, params) -> int:
    """The processes that track ``source``: 1 where the frames run through one tracker (a
    free swimmer's identity runs through them in order; a recording shorter than two
    chunks; in-memory frames where forking is unsafe), else ``params``' workers."""
    if params.free_swimmer or source.n_frames < 2 * params.chunk_frames:
        return 1
    workers = params.resolved_workers()
    if (params.n_workers is None and workers > 1 and not fork_is_safe()
            and (source.path is None or isinstance(source, ArraySource))):
        return 1  # in-memory frames reach workers only by fork
    return workers


def _track(source, pixel_size_um, fps, invert, head_side, params, progress, y_axis):
    workers = _workers(source, params)
    # what the end of tracking imports: while the workers track, or (one process: no
    # workers' time) in the start-up's thread
    preload = _preload(() if workers > 1 else _AT_THE_END)
    then = [*_WHILE_TRACKING, *(m for m in _AT_THE_END if m not in _WHILE_TRACKING)]
    _WHILE_TRACKING.clear()
    p, f = _resolve(source, pixel_size_um, fps)
    n = source.n_frames
    if n < 1:
        raise InputError(f"{source.name}: the recording has no frames")
    shape = source.shape
    name = source.name
    # background from frames sampled across the recording (read in increasing order)
    # at most ~30 M sampled pixels (64 frames of 512×512; fewer for larger frames)
    k_bg = min(params.background_frames, max(8, int(3e7 / (shape[0] * shape[1]))))
    idx = sample_indices(n, k_bg)
    if isinstance(source, FFmpegSource):
        want = set(idx.tolist())
        samples = []
        for i, fr in enumerate(source):
            if i in want:
                samples.append(np.array(fr))
            if i >= idx[-1]:
                break
        samples = np.stack(samples)
    else:
        samples = np.stack([source.read(int(i)) for i in idx])
    bg = estimate_background(samples, pixel_size_um=p, invert=invert,
                             flat_field=params.flat_field,
                             smooth_sigma_um=params.smooth_sigma_um,
                             threshold_sigma=params.threshold_low_sigma, name=name,
                             n_threads=params.resolved_workers())
    del samples

    # initialisation: neck radius and (for the paper's search) the expected size
    start_px = None
    if params.start_um is not None:
        start_px = tuple(um_to_pixel(np.asarray(params.start_um), pixel_size_um=p,
                                     height_px=shape[0], y_axis=y_axis))
    n_init = min(n, _INIT_FRAMES)
    init = FrameTracker(bg, TrackingParams(**{**params.to_dict(),
                                              "threshold_method": "adaptive"}),
                        p, shape, head_side=head_side, start_px=start_px)
    first = source.read_range(0, n_init)
    init_res = [init.track(fr, i) for i, fr in enumerate(first)]
    del first
    good = [r for r in init_res if r.tracked]
    if params.neck_radius_um is not None:
        neck_px = params.neck_radius_um / p
    elif good:
        neck_px = float(np.median([r.head.semi_major_px for r in good])) + 0.3 / p
    else:
        neck_px = None
    axes_px = None
    if good:
        axes_px = (float(np.median([r.head.semi_major_px for r in good])),
                   float(np.median([r.head.semi_minor_px for r in good])))
    exp_area = exp_len = None
    if params.threshold_method == "search":
        exp_area = params.expected_area_um2 / p**2 if params.expected_area_um2 else None
        exp_len = params.expected_length_um / p if params.expected_length_um else None
        # targets: 90 % of what the adaptive threshold finds on the first frames (the
        # skeleton of the mask is shorter than the refined midline)
        if good and exp_len is None:
            exp_len = 0.9 * float(np.median([r.length_px for r in good]))
        if good and exp_area is None:
            exp_area = 0.9 * float(np.median([r.area_px for r in good]))

    keep = set(np.linspace(0, n - 1, min(n, _SHEET_FRAMES)).round().astype(int).tolist())
    keep |= set(range(min(n, _GIF_FRAMES)))
    results: list[FrameResult] = []
    snaps: dict[int, np.ndarray] = {}
    bar = _progress_bar(n, progress, name)
    try:
        if workers <= 1:
            tracker = FrameTracker(bg, params, p, shape, head_side=head_side,
                                   neck_radius_px=neck_px, expected_area_px=exp_area,
                                   expected_length_px=exp_len, head_axes_px=axes_px,
                                   start_px=start_px)
            i = 0
            for chunk in _prefetch(source.iter_chunks(params.chunk_frames)):
                for fr in chunk:
                    results.append(tracker.track(fr, i))
                    if i in keep:
                        snaps[i] = np.array(fr)
                    i += 1
                if bar is not None:
                    bar.update(len(chunk))
        else:
            preload.join()
            results, snaps = _track_parallel(source, bg, params, p, shape, head_side, neck_px,
                                             exp_area, exp_len, axes_px, keep, workers, bar,
                                             then)
    finally:
        if bar is not None:
            bar.close()
    preload.join()  # its imports done before the drawing process is forked
    result = _assemble(results, snaps, source, bg, params, p, f, invert, shape, neck_px,
                       y_axis)
    _hand_over_figures(result)
    return result


#: The drawing process the next tracking hands its figures to: see
#: :func:`draw_after_tracking`.
_DRAW_AFTER: list = []


def draw_after_tracking(figure_process=None) -> None:
    """Have the next recording tracked hand its contact sheet and overlay GIF to a
    drawing process as soon as its result is assembled: they are drawn into memory there
    while the caller goes on (``flagella analyze VIDEO`` analyses the recording meanwhile,
    on the other core), and :func:`~flagella.tracking.outputs.write_tracking_outputs`
    writes them. ``figure_process``: a started
    :class:`~flagella.tracking.figure_process.FigureProcess`; default: one forked when
    the tracking ends (it inherits what this process has imported by then, matplotlib
    included where the report was preloaded). The result's ``drawing`` holds the process;
    a tracking that fails ends it."""
    _discard_drawing()
    _DRAW_AFTER.append(figure_process)


def _discard_drawing() -> None:
    while _DRAW_AFTER:
        proc = _DRAW_AFTER.pop()
        if proc is not None:
            proc.close()


def _hand_over_figures(result) -> None:
    """``result``'s figures to the drawing process :func:`draw_after_tracking` asked for
    (forked now where none was given); ``result.drawing`` holds it."""
    if not _DRAW_AFTER:
        return
    proc = _DRAW_AFTER.pop()
    if not result.snapshots:  # nothing to draw
        if proc is not None:
            proc.close()
        return
    if proc is None:  # forked now, with the result: the fork inherits what it draws
        from flagella.tracking.figure_process import FigureProcess

        result.drawing = FigureProcess.drawing_images(result)
    elif proc.draw_in_memory(result):
        result.drawing = proc
    else:
        proc.close()


def _track_parallel(source, bg, params, p, shape, head_side, neck_px, exp_area, exp_len,
                    axes_px, keep, workers, bar, then=()):
    global _FORK_SOURCE
    n = source.n_frames
    methods = mp.get_all_start_methods()
    if source.path is None or isinstance(source, ArraySource):
        if "fork" not in methods:  # pragma: no cover - platform dependent
            raise ParameterError("n_workers > 1 for in-memory frames needs the 'fork' start "
                                 "method; use n_workers=1")
        spec = ("fork",)
        _FORK_SOURCE = source
    else:
        spec = ("path", str(source.path))
    if isinstance(source, FFmpegSource):  # a decoder seeks from a key frame: few segments
        seg = max(params.chunk_frames, int(np.ceil(n / workers)))
        bounds = [(a, min(n, a + seg)) for a in range(0, n, seg)]
    else:
        bounds = segment_bounds(n, workers, min_frames=params.chunk_frames)
    ctx = mp.get_context("fork" if spec[0] == "fork" or fork_is_safe() else "spawn")
    parts: dict[int, list[FrameResult]] = {}
    snaps: dict[int, np.ndarray] = {}
    # the QC frames: read here afterwards where the source reads any frame cheaply (a
    # mapped file, an array), not pickled back from the workers (25 MB for the GIF's 50)
    reread = not isinstance(source, FFmpegSource)
    sent_keep = frozenset() if reread else keep
    after = None
    try:
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            futs = [pool.submit(_track_segment, spec, a, b, bg, params, p, shape, head_side,
                                neck_px, exp_area, exp_len, axes_px, sent_keep)
                    for a, b in bounds]
            # the workers are forked (at the first submit): this process only waits now
            if then and ctx.get_start_method() == "fork":
                after = _import_in_thread(list(then))
            for fut in as_completed(futs):
                start, out, sn = fut.result()
                parts[start] = out
                snaps.update(sn)
                if bar is not None:
                    bar.update(len(out))
    finally:
        _FORK_SOURCE = None
        if after is not None:
            after.join()
    results = [r for a in sorted(parts) for r in parts[a]]
    if reread:
        snaps = {i: np.array(source.read(i)) for i in sorted(keep)}
    return results, snaps


def segment_bounds(n_frames: int, workers: int, *, min_frames: int) -> list[tuple[int, int]]:
    """Contiguous segments ``(start, stop)`` covering ``0..n_frames-1``, in order, each a
    ``1/(2·workers)`` share of the frames left (at least ``min_frames``; a shorter rest
    joins the segment before it): the first are long, the last short, so that the workers,
    which take them in order, finish at about the same time (guided scheduling)."""
    bounds: list[tuple[int, int]] = []
    a = 0
    while a < n_frames:
        size = max(int(min_frames), int(np.ceil((n_frames - a) / (2 * workers))))
        b = min(n_frames, a + size)
        if n_frames - b < min_frames:
            b = n_frames
        bounds.append((a, b))
        a = b
    return bounds


def _reason_summary(results: list[FrameResult]) -> str:
    by: dict[str, list[int]] = {}
    for r in results:
        if not r.tracked:
            key = r.reason.split(" (")[0]
            by.setdefault(key, []).append(r.index)
    parts = [f"{k}: {len(v)} frames (first: frame {v[0]})"
             for k, v in sorted(by.items(), key=lambda kv: -len(kv[1]))]
    return "; ".join(parts)


def _assemble(results, snaps, source, bg, params, p, f, invert, shape, neck_px, y_axis):
    n = len(results)
    name = source.name
    lengths = np.array([r.length_px * p if r.tracked else np.nan for r in results])
    if np.isfinite(lengths).any():
        med = float(np.nanmedian(lengths))
        for r, length in zip(results, lengths, strict=True):
            if r.tracked and length < params.min_length_fraction * med:
                r.tracked = False
                r.reason = (f"short ({length:.1f} µm < {params.min_length_fraction:g} × "
                            f"median {med:.1f} µm)")
    tracked = np.array([r.tracked for r in results])
    n_tracked = int(tracked.sum())
    # a free swimmer's track may end (it left the field): the frames before count, but
    # not those where another cell touched it (flagged "crossing": no image tells the two
    # flagella apart there)
    end = next((r for r in results if r.track_end), None)
    n_in = end.index if end is not None else n
    if params.free_swimmer:
        n_in -= sum(1 for r in results[:n_in] if r.reason.startswith("crossing"))
    if n_tracked < params.min_tracked_fraction * n_in or n_tracked == 0:
        within = (f" of the {n_in} before the track's end, crossings left out"
                  if params.free_swimmer else "")
        raise TrackingError(
            f"{name}: only {n_tracked} of {n} frames{within} could be tracked "
            f"({100 * n_tracked / max(n_in, 1):.1f} %, at least "
            f"{100 * params.min_tracked_fraction:.0f} % needed). {_reason_summary(results)}"
        )
    n_pts = max(len(r.midline_px) for r in results if r.tracked)
    mid = np.full((n, n_pts, 2), np.nan)
    head = np.full((n, 2), np.nan)
    axis = np.full((n, 2), np.nan)
    to_um = {"pixel_size_um": p, "height_px": int(shape[0]), "y_axis": y_axis}
    for r in results:
        if r.tracked:
            m = pixel_to_um(r.midline_px, **to_um)
            mid[r.index, : len(m)] = m
            head[r.index] = pixel_to_um(r.head_px, **to_um)
            axis[r.index] = direction_to_um(r.axis, y_axis=y_axis)
    if params.free_swimmer:
        tether = None  # a free swimmer has none (the files say NaN)
        tether_method = "none (free swimmer)"
    elif params.tether_um is not None:
        tether = np.asarray(params.tether_um, float)
        tether_method = "given"
    else:
        # when the rotation is too small to identify it, the tether is taken as far behind
        # the head centre as the midline starts in front of it
        offset = (neck_px if neck_px is not None else
                  np.median([r.head.semi_major_px for r in results if r.tracked])) * p
        tether, _ = estimate_tether(head, axis, default_offset_um=float(offset))
        tether_method = "least squares (head centres and axes)"
    import pandas as pd  # imported meanwhile (_AT_THE_END)

    q = pd.DataFrame({
        "frame": np.arange(n),
        "tracked": tracked,
        "reason": [r.reason for r in results],
        "tracked_length_um": [r.length_px * p if r.midline_px is not None else np.nan
                              for r in results],
        "threshold": [r.threshold for r in results],
        "head_x_um": head[:, 0],
        "head_y_um": head[:, 1],
        "n_points": [len(r.midline_px) if r.tracked else 0 for r in results],
        "snr": [r.snr for r in results],
        "tip_extension_um": [r.tip_extension_px * p for r in results],
    })
    meta = {
        "pixel_size_um": p,
        "n_tracked": n_tracked,
        "n_frames": n,
        "image_shape": tuple(int(s) for s in shape),
        "invert": bool(invert),
        "tether_method": tether_method,
        "noise_sigma": float(bg.noise_sigma),
        "params": params.to_dict(),
        "source": name,
        "y_axis": y_axis,
        "coordinates": coordinates_text(y_axis),
        "signs": signs_text(y_axis),
        "free_swimmer": bool(params.free_swimmer),
        "track_end_frame": None if end is None else int(end.index),
        "track_end_reason": "" if end is None else end.reason.split("track ends: ")[-1],
    }
    rec = Recording(fps=f, midlines_um=mid, head_um=head, tether_um=tether, source=name,
                    meta=meta)
    return TrackingResult(recording=rec, quality=q, params=params, background=bg,
                          snapshots=snaps, source_name=name)
