"""Corrections of a tracking, and their saving as a new tracking folder (no Qt needed).

:class:`TrackingEdit` holds a tracking (midlines, head, tether, per-frame quality) and the
recording it came from, and changes it the ways the Correct widget offers: move the tether,
replace a frame's midline by a drawn or moved line (optionally refined to sub-pixel
precision on the frame's ridge with the tracker's own :func:`~flagella.tracking.refine_midline`),
exclude frames, and re-track a range of frames from a corrected frame with the tracker's
:class:`~flagella.tracking.FrameTracker`. :meth:`TrackingEdit.save` writes the files of
``flagella track`` (which ``flagella analyze FOLDER/tracking.nc`` reads) with every
correction recorded in ``tracking_summary.json`` (``corrections``) and per frame in
``quality.csv`` (column ``correction``: ``by hand``, ``re-tracked``, ``excluded`` or empty).

Coordinates: µm in the tracking's own frame (``y_axis``); drawn lines come in display
(row, column) pixels, converted with :mod:`flagella.tracking.coordinates`.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from flagella.errors import InputError
from flagella.napari._layers import TrackView, display_to_um
from flagella.tracking.coordinates import coordinates_text, pixel_to_um, signs_text, um_to_pixel
from flagella.tracking.params import TrackingParams

__all__ = ["TrackingEdit", "find_video"]

_SHEET_FRAMES = 12
_GIF_FRAMES = 50


def find_video(source: str, folder: Path | None = None) -> Path | None:
    """The recording a tracking names (``tracking_summary.json``'s ``source``): as given
    (absolute or from the working folder), else beside or above the tracking folder."""
    if not source or source.startswith("<"):
        return None
    p = Path(source)
    cands = [p]
    if folder is not None and not p.is_absolute():
        cands += [folder / p, folder.parent / p, folder / p.name, folder.parent / p.name]
    for c in cands:
        if c.exists():
            return c
    return None


@dataclass
class TrackingEdit:
    """A tracking being corrected.

    Attributes
    ----------
    midlines_um : ndarray, shape (T, N, 2), µm
    head_um : ndarray, shape (T, 2), µm
    tether_um : ndarray, shape (2,), µm
    quality : pandas.DataFrame
        ``quality.csv``'s rows (one per frame), with a ``correction`` column.
    fps : float
        Hz.
    pixel_size_um : float
    image_shape : (int, int)
        (H, W) px.
    y_axis : {"up", "down"}
    invert : bool
    source : str
        The recording's path as the tracking names it.
    params : TrackingParams
        Used for refinement and re-tracking (a tracking folder does not store its
        parameters: the defaults unless given).
    frame0 : int
        Frame of the recording that is frame 0 here (a tracked range).
    tether_method : str
    corrections : list of dict
        What was changed, in order: ``{"frame": t, "how": "by hand" | "re-tracked" |
        "excluded", ...}`` and ``{"tether_um": [x, y], "how": "by hand", "from": [...]}``.
    origin : str
        The tracking folder this edit started from ("" for a fresh tracking).
    """

    midlines_um: np.ndarray
    head_um: np.ndarray
    tether_um: np.ndarray
    quality: pd.DataFrame
    fps: float
    pixel_size_um: float
    image_shape: tuple[int, int]
    y_axis: str = "up"
    invert: bool = False
    source: str = ""
    params: TrackingParams = field(default_factory=TrackingParams)
    frame0: int = 0
    tether_method: str = ""
    corrections: list = field(default_factory=list)
    origin: str = ""
    video: object = field(default=None, repr=False)
    _bg: object = field(default=None, repr=False)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_result(cls, result, *, video=None, frame0: int = 0) -> TrackingEdit:
        """From a :class:`~flagella.tracking.TrackingResult` (the Track widget's)."""
        rec = result.recording
        q = result.quality.copy()
        q["correction"] = ""
        return cls(midlines_um=np.array(rec.midlines_um, float),
                   head_um=np.array(rec.head_um, float),
                   tether_um=np.array(rec.tether_um, float), quality=q, fps=float(rec.fps),
                   pixel_size_um=float(rec.meta["pixel_size_um"]),
                   image_shape=tuple(int(v) for v in rec.meta["image_shape"]),
                   y_axis=str(rec.meta.get("y_axis", "up")),
                   invert=bool(rec.meta.get("invert", False)), source=str(rec.source),
                   params=result.params, frame0=int(frame0),
                   tether_method=str(rec.meta.get("tether_method", "")), video=video,
                   _bg=result.background)

    @classmethod
    def from_folder(cls, folder: str | os.PathLike, *, video=None,
                    params: TrackingParams | None = None) -> TrackingEdit:
        """Read a tracking folder (``tracking.nc``, ``quality.csv``,
        ``tracking_summary.json``); ``video`` (path or VideoSource) overrides the recording
        the summary names. A missing recording is allowed (no refinement or re-tracking)."""
        import xarray as xr

        folder = Path(folder)
        if folder.is_file():
            folder = folder.parent
        nc = folder / "tracking.nc"
        if not nc.is_file():
            raise InputError(f"{folder}: not a tracking folder (no tracking.nc)")
        with xr.open_dataset(nc, engine="h5netcdf") as ds:
            ds = ds.load()
        summ_path = folder / "tracking_summary.json"
        summary = json.loads(summ_path.read_text(encoding="utf-8")) if summ_path.is_file() \
            else {}
        qpath = folder / "quality.csv"
        n_t = ds.sizes["frame"]
        if qpath.is_file():
            q = pd.read_csv(qpath, keep_default_na=False, na_values=[""])
            q["tracked"] = q["tracked"].astype(str).str.lower().isin(("true", "1"))
            q["reason"] = q["reason"].astype(object).fillna("").astype(str)
        else:
            q = pd.DataFrame({"frame": np.arange(n_t), "tracked": ds["tracked"].values > 0,
                              "reason": ds["reason"].values.astype(str)})
        q["correction"] = (q["correction"].astype(object).fillna("").astype(str)
                           if "correction" in q else "")
        a = ds.attrs
        source = str(summary.get("source", a.get("source", "")))
        edit = cls(midlines_um=ds["midline_um"].values.astype(float),
                   head_um=ds["head_um"].values.astype(float),
                   tether_um=ds["tether_um"].values.astype(float), quality=q,
                   fps=float(a["fps"]), pixel_size_um=float(a["pixel_size_um"]),
                   image_shape=(int(a["image_height_px"]), int(a["image_width_px"])),
                   y_axis=str(a.get("y_axis", "up")), invert=bool(summary.get("invert", False)),
                   source=source, params=params or TrackingParams(),
                   frame0=int(summary.get("first_frame_of_source", 0)),
                   tether_method=str(summary.get("tether_method",
                                                 ds["tether_um"].attrs.get("method", ""))),
                   corrections=list(summary.get("corrections", {}).get("changes", [])),
                   origin=str(folder))
        if video is None:
            found = find_video(source, folder)
            video = str(found) if found is not None else None
        if video is not None:
            edit.attach_video(video)
        return edit

    def attach_video(self, video) -> None:
        """Use ``video`` (a path or an open VideoSource) as the tracked recording."""
        from flagella.napari._api import open_recording

        src = open_recording(video) if isinstance(video, str | os.PathLike) else video
        if tuple(src.shape) != tuple(self.image_shape):
            raise InputError(f"{src.name}: frames are {src.shape} px, the tracking's "
                             f"{self.image_shape}: not the tracked recording")
        if src.n_frames < self.frame0 + self.n_frames:
            raise InputError(f"{src.name}: {src.n_frames} frames, the tracking needs "
                             f"{self.frame0 + self.n_frames}")
        self.video = src
        self._bg = None

    # ------------------------------------------------------------------ views
    @property
    def n_frames(self) -> int:
        return int(self.midlines_um.shape[0])

    def view(self) -> TrackView:
        """What the layers are drawn from (frames numbered as in the recording)."""
        status, reason = TrackView.status_from_quality(self.quality, self.n_frames)
        mid, head = self.midlines_um, self.head_um
        if self.frame0:
            pad = np.full((self.frame0, *mid.shape[1:]), np.nan)
            mid = np.concatenate([pad, mid])
            head = np.concatenate([np.full((self.frame0, 2), np.nan), head])
            status = ["not tracked"] * self.frame0 + status
            reason = ["outside the tracked range"] * self.frame0 + reason
        return TrackView(midlines_um=mid, head_um=head, tether_um=self.tether_um,
                         pixel_size_um=self.pixel_size_um, height_px=self.image_shape[0],
                         y_axis=self.y_axis, status=status, reason=reason)

    def _px(self, xy_um: np.ndarray) -> np.ndarray:
        return um_to_pixel(xy_um, pixel_size_um=self.pixel_size_um,
                           height_px=self.image_shape[0], y_axis=self.y_axis)

    def _um(self, xy_px: np.ndarray) -> np.ndarray:
        return pixel_to_um(xy_px, pixel_size_um=self.pixel_size_um,
                           height_px=self.image_shape[0], y_axis=self.y_axis)

    def _frame(self, t: int) -> int:
        t = int(t)
        if not 0 <= t < self.n_frames:
            raise InputError(f"frame {t + self.frame0} is outside the tracking (frames "
                             f"{self.frame0}..{self.frame0 + self.n_frames - 1})")
        return t

    def _need_video(self, what: str):
        if self.video is None:
            raise InputError(f"{what} needs the recording: {self.source or 'unknown'} was "
                             "not found; open it and choose it in the widget")
        return self.video

    def neck_radius_px(self) -> float:
        """Distance from the head centre to the first midline point, px (median over the
        tracked frames): the tracker's neck circle, where every midline starts."""
        d = np.hypot(*(self.midlines_um[:, 0] - self.head_um).T) / self.pixel_size_um
        d = d[np.isfinite(d)]
        if not len(d):
            return 2.55 / self.pixel_size_um  # the default head semi-major + 0.3 µm
        return float(np.median(d))

    def background(self):
        """The tracker's background model of the recording (computed once, as
        :func:`~flagella.tracking.track_video` does)."""
        if self._bg is None:
            from flagella.tracking import estimate_background
            from flagella.tracking.background import sample_indices

            src = self._need_video("refinement")
            p = self.params
            shape = src.shape
            k_bg = min(p.background_frames, max(8, int(3e7 / (shape[0] * shape[1]))))
            idx = sample_indices(self.n_frames, k_bg) + self.frame0
            samples = np.stack([src.read(int(i)) for i in idx])
            self._bg = estimate_background(samples, pixel_size_um=self.pixel_size_um,
                                           invert=self.invert, flat_field=p.flat_field,
                                           smooth_sigma_um=p.smooth_sigma_um,
                                           threshold_sigma=p.threshold_low_sigma,
                                           name=src.name)
        return self._bg

    # ------------------------------------------------------------------ corrections
    def move_tether(self, xy_um) -> None:
        """Set the tether point (x, y) µm (in the tracking's frame)."""
        xy = np.asarray(xy_um, float).reshape(2)
        if not np.isfinite(xy).all():
            raise InputError(f"tether ({xy[0]}, {xy[1]}) µm is not a finite point")
        self.corrections.append({"tether_um": xy.tolist(), "how": "by hand",
                                 "from": np.asarray(self.tether_um, float).tolist()})
        self.tether_um = xy
        self.tether_method = "moved by hand (napari plugin)"

    def move_tether_display(self, rc) -> None:
        """:meth:`move_tether` from a display point (row, column) px."""
        self.move_tether(display_to_um(np.asarray(rc, float)[-2:], self.view()))

    def set_midline(self, frame: int, rc_px, *, refine: bool = True) -> np.ndarray:
        """Replace the midline of ``frame`` (recording's numbering) by a drawn line.

        Parameters
        ----------
        frame : int
        rc_px : array, shape (K, 2), px
            The line as drawn on the image, display (row, column), head end first
            (K ≥ 2).
        refine : bool
            Fit it to the flagellum's ridge in that frame with the tracker's sub-pixel
            refinement (spline, ridge fits, tip walk; needs the recording). False: keep
            the line as drawn (points every ``output_spacing_um``).

        Returns
        -------
        ndarray, shape (M, 2), µm
            The frame's new midline.
        """
        t = self._frame(frame - self.frame0)
        rc = np.asarray(rc_px, float)[:, -2:]
        if len(rc) < 2 or not np.isfinite(rc).all():
            raise InputError(f"frame {frame}: a midline needs at least 2 finite points")
        path = _densify(rc[:, ::-1], 1.0)  # (column, row), 1 px apart
        p = self.params
        px = 1.0 / self.pixel_size_um
        snr = np.nan
        if refine:
            from flagella.tracking import refine_midline

            src = self._need_video("refinement")
            bg = self.background()
            g = bg.smoothed_foreground(src.read(t + self.frame0), 0, 0)
            head = self._px(self.head_um[t]) if np.isfinite(self.head_um[t]).all() else None
            neck = self.neck_radius_px()
            if head is None:
                d = path[min(3, len(path) - 1)] - path[0]
                head = path[0] - neck * d / max(np.hypot(*d), 1e-12)
            ref = refine_midline(g, path, head_xy=head, neck_radius_px=neck,
                                 knot_spacing_px=p.knot_spacing_um * px,
                                 halfwidth_px=max(p.ridge_halfwidth_um * px, 1.5),
                                 noise_sigma=bg.noise_sigma,
                                 spacing_px=p.output_spacing_um * px,
                                 extend_tip=p.extend_tip, tip_snr=p.tip_snr)
            if ref is None:
                raise InputError(f"frame {frame}: the drawn line is too short past the neck "
                                 "to refine; draw it from the head to the tip")
            pts = ref.points_xy
            snr = float(np.median(ref.amplitude) / bg.noise_sigma)
            how = {"refined": True}
        else:
            pts = _densify(path, p.output_spacing_um * px)
            how = {"refined": False}
            if not np.isfinite(self.head_um[t]).all():
                head = pts[0] - self.neck_radius_px() * (pts[1] - pts[0]) / max(
                    np.hypot(*(pts[1] - pts[0])), 1e-12)
                self.head_um[t] = self._um(head)
        if refine and not np.isfinite(self.head_um[t]).all():
            self.head_um[t] = self._um(head)
        mid = self._um(pts)
        self._put(t, mid, correction="by hand", snr=snr)
        self.corrections.append({"frame": int(frame), "how": "by hand", **how})
        return mid

    def exclude(self, frames) -> None:
        """Mark frames (recording's numbering) as excluded: no midline, not tracked."""
        for f in sorted({int(f) for f in np.atleast_1d(frames)}):
            t = self._frame(f - self.frame0)
            self.midlines_um[t] = np.nan
            q = self.quality
            q.loc[t, ["tracked", "reason", "correction", "n_points"]] = [
                False, "excluded by hand", "excluded", 0]
            self.corrections.append({"frame": f, "how": "excluded"})

    def retrack(self, start: int, stop: int) -> int:
        """Track frames ``start+1 .. stop-1`` again, starting from frame ``start``'s
        (corrected) head and midline; returns the number of frames tracked.

        The tracker (:class:`~flagella.tracking.FrameTracker`, this edit's ``params``)
        searches each frame near the previous one, so a corrected frame leads it back
        onto the cell.
        """
        from flagella.tracking import FrameTracker

        t0 = self._frame(start - self.frame0)
        t1 = self._frame(stop - 1 - self.frame0) + 1
        if not (np.isfinite(self.midlines_um[t0]).all(axis=1).any()
                and np.isfinite(self.head_um[t0]).all()):
            raise InputError(f"frame {start}: re-tracking starts from a frame with a midline "
                             "and a head; correct it first")
        src = self._need_video("re-tracking")
        bg = self.background()
        tracker = FrameTracker(bg, self.params, self.pixel_size_um, src.shape,
                               neck_radius_px=self.neck_radius_px())
        m = self.midlines_um[t0]
        mid = self._px(m[np.isfinite(m).all(axis=1)])
        hc = self._px(self.head_um[t0])
        lo = np.floor(np.minimum(mid.min(axis=0), hc)).astype(int)
        hi = np.ceil(np.maximum(mid.max(axis=0), hc)).astype(int) + 1
        tracker.prev_head = hc
        tracker.prev_bbox = (int(lo[1]), int(hi[1]), int(lo[0]), int(hi[0]))
        n_ok = 0
        for t in range(t0 + 1, t1):
            r = tracker.track(src.read(t + self.frame0), t)
            if r.tracked:
                self.head_um[t] = self._um(r.head_px)
                self._put(t, self._um(r.midline_px), correction="re-tracked", snr=r.snr,
                          threshold=r.threshold, length_px=r.length_px)
                n_ok += 1
            else:
                self.midlines_um[t] = np.nan
                self.quality.loc[t, ["tracked", "reason", "correction", "n_points"]] = [
                    False, r.reason, "re-tracked", 0]
        self.corrections.append({"frames": [int(start) + 1, int(stop) - 1], "how": "re-tracked",
                                 "from_frame": int(start), "n_tracked": n_ok})
        return n_ok

    def _put(self, t: int, mid_um: np.ndarray, *, correction: str, snr: float = np.nan,
             threshold: float | None = None, length_px: float | None = None) -> None:
        n = len(mid_um)
        if n > self.midlines_um.shape[1]:
            extra = np.full((self.n_frames, n - self.midlines_um.shape[1], 2), np.nan)
            self.midlines_um = np.concatenate([self.midlines_um, extra], axis=1)
        self.midlines_um[t] = np.nan
        self.midlines_um[t, :n] = mid_um
        length = (float(np.hypot(*np.diff(mid_um, axis=0).T).sum()) if length_px is None
                  else length_px * self.pixel_size_um)
        q = self.quality
        q.loc[t, ["tracked", "reason", "correction", "tracked_length_um", "n_points"]] = [
            True, "", correction, length, n]
        if "head_x_um" in q:
            q.loc[t, ["head_x_um", "head_y_um"]] = self.head_um[t]
        if "snr" in q:
            q.loc[t, "snr"] = snr
        if threshold is not None and "threshold" in q:
            q.loc[t, "threshold"] = threshold

    # ------------------------------------------------------------------ saving
    def to_result(self):
        """This edit as a :class:`~flagella.tracking.TrackingResult` (for the writers)."""
        from flagella.io.recording import Recording
        from flagella.tracking import TrackingResult

        q = self.quality.copy()
        q["tracked"] = q["tracked"].astype(bool)
        n_tracked = int(q["tracked"].sum())
        meta = {"pixel_size_um": self.pixel_size_um, "n_tracked": n_tracked,
                "n_frames": self.n_frames, "image_shape": tuple(self.image_shape),
                "invert": self.invert, "tether_method": self.tether_method,
                "params": self.params.to_dict(), "source": self.source,
                "y_axis": self.y_axis, "coordinates": coordinates_text(self.y_axis),
                "signs": signs_text(self.y_axis)}
        rec = Recording(fps=self.fps, midlines_um=self.midlines_um.copy(),
                        head_um=self.head_um.copy(), tether_um=np.asarray(self.tether_um),
                        source=self.source, meta=meta)
        snaps = {}
        if self.video is not None:
            n = self.n_frames
            keep = set(np.linspace(0, n - 1, min(n, _SHEET_FRAMES)).round().astype(int))
            keep |= set(range(min(n, _GIF_FRAMES)))
            snaps = {int(t): np.array(self.video.read(int(t) + self.frame0)) for t in keep}
        return TrackingResult(recording=rec, quality=q, params=self.params,
                              background=self._bg, snapshots=snaps, source_name=self.source)

    def corrections_record(self) -> dict:
        """``tracking_summary.json``'s ``corrections``: every change, and the frames by how
        they were made."""
        by = {k: sorted(int(f) + self.frame0 for f in np.flatnonzero(
            self.quality["correction"].astype(str).to_numpy() == k))
            for k in ("by hand", "re-tracked", "excluded")}
        return {"from": self.origin, "changes": list(self.corrections),
                "frames_by_hand": by["by hand"], "frames_re_tracked": by["re-tracked"],
                "frames_excluded": by["excluded"],
                "tether_moved": any("tether_um" in c for c in self.corrections),
                "params": self.params.to_dict(), "software": "flagella napari plugin"}

    def save(self, out_dir: str | os.PathLike) -> dict[str, Path]:
        """Write a new tracking folder (the files of ``flagella track``) with the
        corrections recorded; returns the written paths by key."""
        from flagella.napari._api import write_tracking

        extra = {"corrections": self.corrections_record()}
        if self.frame0:
            extra["first_frame_of_source"] = int(self.frame0)
        return write_tracking(self.to_result(), out_dir, summary_extra=extra)


def _densify(xy: np.ndarray, step: float) -> np.ndarray:
    """Points every ``step`` along the polyline ``xy`` (K, 2) (its ends kept)."""
    seg = np.hypot(*np.diff(xy, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    keep = np.concatenate([[True], seg > 1e-9])
    xy, s = xy[keep], s[keep]
    if s[-1] <= 0:
        return xy[:1]
    u = np.append(np.arange(0.0, s[-1], step), s[-1])
    return np.column_stack([np.interp(u, s, xy[:, 0]), np.interp(u, s, xy[:, 1])])
