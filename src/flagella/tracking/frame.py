"""Tracking of one frame: threshold, cell, skeleton, head, sub-pixel midline, checks.

:class:`FrameTracker` keeps the state that links frames (the previous cell's box, which
bounds the next frame's region of interest, and the previous head, which picks the cell
and orients the midline). Every frame gives a :class:`FrameResult`; a frame that cannot be
tracked has ``tracked=False`` and a ``reason`` instead of raising.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from flagella.tracking.background import Background
from flagella.tracking.free_swim import MAX_LOST_FRAMES, SwimState
from flagella.tracking.head import HeadEllipse, distance_transform, fit_head
from flagella.tracking.params import TrackingParams
from flagella.tracking.refine import _chord, _median
from flagella.tracking.refine_compiled import refine_midline
from flagella.tracking.skeleton import fill_small_holes, longest_path, path_length, skeleton
from flagella.tracking.threshold import label_regions, threshold_search

__all__ = ["FrameResult", "FrameTracker"]


@numba.njit(cache=True, nogil=True)
def _turns_deg(mid):  # pragma: no cover - compiled
    """Change of direction (degrees, 0..180) at each interior point of a polyline."""
    n = mid.shape[0]
    out = np.zeros(max(n - 2, 0))
    for i in range(1, n - 1):
        ax = mid[i, 0] - mid[i - 1, 0]
        ay = mid[i, 1] - mid[i - 1, 1]
        bx = mid[i + 1, 0] - mid[i, 0]
        by = mid[i + 1, 1] - mid[i, 1]
        out[i - 1] = np.degrees(abs(np.arctan2(ax * by - ay * bx, ax * bx + ay * by)))
    return out


@numba.njit(cache=True, nogil=True)
def _subsample_nb(frame, sat):  # pragma: no cover - compiled
    """Over every 4th pixel of every 4th row: (pixels >= sat, pixels, all equal)."""
    h, w = frame.shape
    n_sat = 0
    n = 0
    first = frame[0, 0]
    flat = True
    for r in range(0, h, 4):
        for c in range(0, w, 4):
            v = frame[r, c]
            if v >= sat:
                n_sat += 1
            if v != first:
                flat = False
            n += 1
    return n_sat, n, flat


def _subsample_stats(frame: np.ndarray, sat: float) -> tuple[int, int, bool]:
    """Saturated pixels, pixels and constancy of ``frame[::4, ::4]`` in one pass (the
    frame checks; NaN frames through NumPy)."""
    if np.issubdtype(frame.dtype, np.floating):
        sub = frame[::4, ::4]
        return (int(np.count_nonzero(sub >= sat)), int(sub.size),
                bool(sub.max() == sub.min()))
    return _subsample_nb(frame, sat)


@dataclass
class FrameResult:
    """The outcome of tracking one frame (frame pixel coordinates, x = column, y = row).

    Attributes
    ----------
    index : int
        Frame number.
    tracked : bool
    reason : str
        Why the frame was not tracked ("" when it was).
    midline_px : ndarray, shape (M, 2), or None
        Neck → tip points, px.
    head_px : ndarray, shape (2,), or None
        Head centre, px.
    axis : ndarray, shape (2,), or None
        Unit vector from the head centre to the first midline point.
    head : HeadEllipse or None
    length_px : float
        Tracked arclength, px.
    threshold : float
        Binarisation threshold used (foreground units, i.e. camera units above background).
    snr : float
        Median ridge brightness / noise σ.
    tip_extension_px : float
        How far the tip walk went past the thresholded mask, px.
    area_px : int
        Pixels of the cell's mask.
    bbox : (int, int, int, int) or None
        The cell's box (row0, row1, col0, col1) in the frame, which bounds the next
        frame's region of interest.
    track_end : bool
        A free swimmer's track ends at this frame (see :mod:`flagella.tracking.free_swim`).
    """

    index: int
    tracked: bool
    reason: str = ""
    midline_px: np.ndarray | None = None
    head_px: np.ndarray | None = None
    axis: np.ndarray | None = None
    head: HeadEllipse | None = None
    length_px: float = float("nan")
    threshold: float = float("nan")
    snr: float = float("nan")
    tip_extension_px: float = 0.0
    area_px: int = 0
    bbox: tuple[int, int, int, int] | None = None
    track_end: bool = False


class FrameTracker:
    """Track frames one after the other.

    Parameters
    ----------
    background : Background
    params : TrackingParams
    pixel_size_um : float
    frame_shape : (int, int)
    head_side : {"left", "right", "top", "bottom"}, optional
        Side of the image the head is on, used when a frame is tracked without a previous
        head (the first, or after a loss) to pick the head end.
    neck_radius_px : float, optional
        Fixed neck radius; None: per frame from the fitted head (used while initialising).
    expected_area_px, expected_length_px : float, optional
        Targets of the paper's threshold search.
    head_axes_px : (float, float), optional
        Known head semi-axes (median of the first frames); None: fitted per frame.
    start_px : (float, float), optional
        Free swimmer: the first frame's cell is the one nearest this (x, y) px.
    """

    def __init__(self, background: Background, params: TrackingParams, pixel_size_um: float,
                 frame_shape: tuple[int, int], *, head_side: str | None = None,
                 neck_radius_px: float | None = None, expected_area_px: float | None = None,
                 expected_length_px: float | None = None,
                 head_axes_px: tuple[float, float] | None = None,
                 start_px: tuple[float, float] | None = None) -> None:
        self.bg = background
        self.params = params
        self.p = float(pixel_size_um)
        self.shape = (int(frame_shape[0]), int(frame_shape[1]))
        self.head_side = head_side
        self.neck_radius_px = neck_radius_px
        self.expected_area_px = expected_area_px
        self.expected_length_px = expected_length_px
        self.head_axes_px = head_axes_px
        px = 1.0 / self.p
        self.margin_px = int(np.ceil(params.roi_margin_um * px))
        self.min_length_px = params.min_length_um * px
        # a component must be at least this large to be a cell (a 5 µm stub, 2 px wide)
        self.min_area_px = max(10, int(2 * 5.0 * px))
        self.head_margin = max(params.head_margin_um * px, 1.0)
        # noise pinholes in the mask are filled; a real loop encloses more than 1 µm²
        self.min_hole_px = max(3, int(round(1.0 * px * px)))
        self.blur_px = float(np.hypot(background.smooth_sigma_px, 0.3 * px))
        self.knot_px = params.knot_spacing_um * px
        self.halfwidth_px = max(params.ridge_halfwidth_um * px, 1.5)
        self.spacing_px = params.output_spacing_um * px
        self.jump_px = params.max_head_jump_um * px
        self.prev_bbox: tuple[int, int, int, int] | None = None
        self.prev_head: np.ndarray | None = None
        self.fails = 0
        self._box: np.ndarray | None = None  # the selected component's box (_select)
        self._comp = 0  # its label
        self._exclude = 0  # a label _select passes over (a free swimmer's second try)
        self.swim: SwimState | None = None
        if params.free_swimmer:
            half = head_axes_px[0] if head_axes_px is not None else 2.25 * px
            self.swim = SwimState(crossing_area_ratio=params.crossing_area_ratio,
                                  shape=self.shape, edge_px=half + 3.0 * px, step_px=px)
            if start_px is not None:
                self.prev_head = np.asarray(start_px, dtype=float)
        # the head's jump is measured from a tracked head, not from the given start point
        self._from_start = self.prev_head is not None

    # ------------------------------------------------------------------ helpers
    def reset(self) -> None:
        """Forget the previous frame (the next frame is searched in full)."""
        self.prev_bbox = None
        self.prev_head = None
        self.fails = 0

    def _roi(self) -> tuple[int, int, int, int]:
        h, w = self.shape
        if self.prev_bbox is None:
            return 0, h, 0, w
        r0, r1, c0, c1 = self.prev_bbox
        m = self.margin_px
        return max(r0 - m, 0), min(r1 + m, h), max(c0 - m, 0), min(c1 + m, w)

    def _side_point(self, path_xy: np.ndarray) -> np.ndarray:
        """The path end lying most toward ``head_side``."""
        e = path_xy[[0, -1]]
        key = {"left": e[:, 0], "right": -e[:, 0], "top": e[:, 1], "bottom": -e[:, 1]}
        return e[int(np.argmin(key[self.head_side]))]

    # ------------------------------------------------------------------ main
    def track(self, frame: np.ndarray, index: int) -> FrameResult:
        """Track one frame (shape (H, W)); updates the state when it succeeds."""
        swim = self.swim
        if swim is not None and swim.ended:
            return FrameResult(index, False, swim.after_end())
        if frame.shape != self.shape:
            return FrameResult(index, False, f"frame shape {frame.shape} != {self.shape}")
        n_sat, n_sub, flat = _subsample_stats(frame, float(self.bg.saturation_level))
        if n_sat > 0.5 * n_sub:
            return self._after(FrameResult(index, False, "saturated frame"))
        if flat and frame.max() == frame.min():
            return self._after(FrameResult(index, False, "empty frame (constant)"))
        roi = self._roi()
        res = self._track_roi(frame, roi, index)
        full = (0, self.shape[0], 0, self.shape[1])
        if res.reason == "_roi" and roi != full:
            self.prev_bbox = None
            roi = full
            res = self._track_roi(frame, full, index)
        if swim is not None and res.reason.startswith(("not the cell", "head jump")):
            # another cell at the free swimmer's last place: try the next object near it
            self._exclude = self._comp
            again = self._track_roi(frame, roi, index)
            self._exclude = 0
            if again.tracked or not again.reason.startswith("cell lost"):
                res = again
        if res.reason == "_roi":
            res.reason = "flagellum leaves the frame"
            res.tracked = False
            if swim is not None and swim.near_edge(self.prev_head):
                res.reason = swim.end(index, "the cell left the field of view")
                res.track_end = True
        elif (swim is not None and res.reason.startswith("cell lost")
              and swim.near_edge(self.prev_head)):
            res.reason = swim.end(index, "the cell left the field of view")
            res.track_end = True
        return self._after(res)

    def _after(self, res: FrameResult) -> FrameResult:
        if res.tracked:
            self.fails = 0
            self._from_start = False
            self.prev_head = res.head_px
            self.prev_bbox = res.bbox
            if self.swim is not None:
                self.swim.areas.append(res.area_px)
                self.swim.axis = res.axis
                self.swim.missing = 0
        else:
            self.fails += 1
            if self.swim is not None:
                # a free swimmer keeps its identity: its last head still picks the cell;
                # frames where another cell touches it are not "not found"
                swim = self.swim
                swim.missing = 0 if res.reason.startswith("crossing") else swim.missing + 1
                if swim.missing >= MAX_LOST_FRAMES and not swim.ended:
                    res.reason += "; " + swim.end(
                        res.index, f"lost (not found for {MAX_LOST_FRAMES} frames)")
                    res.track_end = True
            elif self.fails >= 3:
                self.reset()
        return res

    def _select(self, g: np.ndarray, r0: int, c0: int):
        """Label the thresholded region and choose the cell component."""
        prm = self.params
        sigma = self.bg.noise_sigma
        seed = None
        self._box = None
        if self.prev_head is not None:
            seed = (int(round(self.prev_head[1])) - r0, int(round(self.prev_head[0])) - c0)
        if prm.threshold_method == "search":
            thr, lab, comp, n = threshold_search(
                g, expected_area_px=self.expected_area_px,
                expected_length_px=self.expected_length_px,
                floor=prm.threshold_low_sigma * sigma, step=prm.search_step,
                seed_rc=seed, min_area_px=self.min_area_px,
            )
            if comp == 0:
                return thr, lab, 0, "no cell found (threshold search)"
            return thr, lab, comp, ""
        low = prm.threshold_low_sigma * sigma
        high = prm.threshold_high_sigma * sigma
        lab, n, sizes, maxv, boxes = label_regions(g > low, g)
        if n == 0:
            return low, lab, 0, "no cell found (nothing above threshold)"
        idx = np.arange(1, n + 1)
        cand = idx[(sizes[1:] >= self.min_area_px) & (maxv[1:] >= high)
                   & (idx != self._exclude)]
        if len(cand) == 0:
            return low, lab, 0, "no cell found (no bright object large enough)"
        comp = 0
        if seed is not None:
            r, c = seed
            if 0 <= r < lab.shape[0] and 0 <= c < lab.shape[1] and lab[r, c] in cand:
                comp = int(lab[r, c])
            else:
                # nearest candidate by bounding box distance
                best = np.inf
                for i in cand:
                    b = boxes[i]
                    dr = max(b[0] - r, 0, r - b[1] + 1)
                    dc = max(b[2] - c, 0, c - b[3] + 1)
                    d = np.hypot(dr, dc)
                    if d < best:
                        best, comp = d, int(i)
                allowed = self.jump_px + self.margin_px
                if self.swim is not None:
                    allowed += self.swim.allowance_px(self.fails)
                if best > allowed:
                    comp = 0
                    return low, lab, 0, "cell lost (no object near the previous head)"
        else:
            order = cand[np.argsort(sizes[cand])[::-1]]
            comp = int(order[0])
            if len(order) > 1 and sizes[order[1]] >= 0.5 * sizes[order[0]]:
                b = boxes[int(order[1])]
                extent = np.hypot(b[1] - b[0], b[3] - b[2])
                if extent >= self.min_length_px:
                    return low, lab, 0, (
                        f"two cells (objects of {sizes[order[0]]} and {sizes[order[1]]} px); "
                        "crop the recording to one cell"
                    )
        self._box = boxes[comp]
        self._comp = comp
        return low, lab, comp, ""

    def _track_roi(self, frame: np.ndarray, roi, index: int) -> FrameResult:
        r0, r1, c0, c1 = roi
        raw = frame[r0:r1, c0:c1]
        g = self.bg.smoothed_foreground(raw, r0, c0)
        thr, lab, comp, why = self._select(g, r0, c0)
        if comp == 0:
            return FrameResult(index, False, why, threshold=float(thr))
        if self._box is not None:
            b = self._box
            sl = (slice(int(b[0]), int(b[1])), slice(int(b[2]), int(b[3])))
        else:
            from scipy import ndimage as ndi  # not on the common path: imported when used

            sl = ndi.find_objects(lab, max_label=comp)[comp - 1]
        sr, sc = sl[0].start, sl[1].start
        cmask = lab[sl] == comp
        area = int(cmask.sum())
        if self.swim is not None:
            why = self.swim.crossing(area)
            if why:  # another object touches the free swimmer: flagged, identity kept
                return FrameResult(index, False, why, threshold=float(thr), area_px=area)
        hh, ww = g.shape
        if sl[0].start == 0 or sl[1].start == 0 or sl[0].stop == hh or sl[1].stop == ww:
            return FrameResult(index, False, "_roi", threshold=float(thr))
        res = FrameResult(index, False, "", threshold=float(thr), area_px=area)
        sat_frac = np.count_nonzero(raw[sl][cmask] >= self.bg.saturation_level) / cmask.sum()
        if sat_frac > self.params.saturation_fraction:
            res.reason = f"saturated cell ({100 * sat_frac:.0f} % of its pixels)"
            return res
        cmask, n_holes = fill_small_holes(cmask, max_area_px=self.min_hole_px)
        if n_holes > 0:
            res.reason = "loop (the flagellum crosses itself or touches the head)"
            return res
        path = longest_path(skeleton(cmask))
        plen = path_length(path) if len(path) >= 4 else 0.0
        if plen < self.min_length_px:
            res.reason = (f"no flagellum (skeleton {plen * self.p:.1f} µm < "
                          f"{self.params.min_length_um} µm)")
            return res
        # path in region (g) coordinates, (x, y)
        path_xy = np.stack([path[:, 1] + sc, path[:, 0] + sr], axis=1).astype(np.float64)
        near = None
        if self.prev_head is not None:
            near = self.prev_head
        elif self.head_side is not None:
            near = self._side_point(path_xy) + (c0, r0)
        # orientation: toward the previous head (or the head side), else the wider end
        dt = distance_transform(cmask)
        dtp = dt[path[:, 0], path[:, 1]]
        hw = _median(dtp)
        if near is not None:
            ref = near - (c0, r0)
            flip = np.hypot(*(path_xy[-1] - ref)) < np.hypot(*(path_xy[0] - ref))
        else:
            k = max(3, min(len(path) // 4, int(4.0 / self.p)))
            flip = dtp[-k:].max() > dtp[:k].max()
        if flip:
            path_xy = path_xy[::-1]
        cum = _chord(path_xy)
        front = path_xy[min(int(np.searchsorted(cum, 4.0 / self.p)), len(cum) - 1)] + (c0, r0)
        head = fit_head(g[sl], cmask, flagellum_halfwidth_px=hw, margin_px=self.head_margin,
                        blur_sigma_px=self.blur_px,
                        near_xy_px=near if near is not None else path_xy[0] + (c0, r0),
                        r0=r0 + sr, c0=c0 + sc, dt=dt, front_xy_px=front,
                        semi_axes_px=self.head_axes_px)
        if head is None:
            res.reason = "no head (nothing wider than the flagellum)"
            return res
        hc = head.centre
        hc_roi = hc - (c0, r0)
        d0 = np.hypot(*(path_xy[0] - hc_roi))
        d1 = np.hypot(*(path_xy[-1] - hc_roi))
        if d1 < d0:
            path_xy = path_xy[::-1]
        neck = (self.neck_radius_px if self.neck_radius_px is not None
                else head.semi_major_px + 0.3 / self.p)
        ref = refine_midline(
            g, path_xy, head_xy=hc_roi, neck_radius_px=neck, knot_spacing_px=self.knot_px,
            halfwidth_px=self.halfwidth_px, noise_sigma=self.bg.noise_sigma,
            spacing_px=self.spacing_px, extend_tip=self.params.extend_tip,
            tip_snr=self.params.tip_snr, end_cap_px=max(2.0, hw + 1.0),
        )
        res.head = head
        res.head_px = hc
        if ref is None:
            res.reason = "midline refinement failed (too short past the neck)"
            return res
        mid = ref.points_xy + (c0, r0)
        res.midline_px = mid
        res.length_px = ref.length_px
        res.tip_extension_px = ref.tip_extended_px
        res.snr = _median(ref.amplitude) / self.bg.noise_sigma
        ax = mid[0] - hc
        res.axis = ax / max(np.hypot(*ax), 1e-12)
        if len(mid) >= 3:
            turns = _turns_deg(np.ascontiguousarray(mid))
            bad = np.flatnonzero(turns > self.params.max_turn_deg)
            tip_zone = len(mid) - 1 - int(np.ceil(1.0 / self.params.output_spacing_um))
            if len(bad) and bad[0] >= tip_zone:
                # a hook in the last micrometre is a tip artefact: cut it off
                mid = mid[: bad[0] + 1]
                res.midline_px = mid
                res.length_px = float(np.hypot(*np.diff(mid, axis=0).T).sum())
            elif len(bad):
                res.reason = (f"kink ({turns.max():.0f}° between neighbouring points: crossing "
                              "or spur)")
                return res
        if self.swim is not None:
            why = self.swim.other_cell(res.axis, self.fails)
            if why:
                res.reason = why
                return res
        jump = self.jump_px + (self.swim.allowance_px(self.fails) if self.swim else 0.0)
        if (self.prev_head is not None and not self._from_start
                and np.hypot(*(hc - self.prev_head)) > jump):
            res.reason = (f"head jump ({np.hypot(*(hc - self.prev_head)) * self.p:.1f} µm "
                          "from the previous frame)")
            return res
        # the next frame's region: this cell's box (frame coordinates) and the tip
        lo = np.floor(mid.min(axis=0)).astype(int)
        hi = np.ceil(mid.max(axis=0)).astype(int)
        br0 = min(r0 + sl[0].start, lo[1], int(hc[1]))
        br1 = max(r0 + sl[0].stop, hi[1] + 1, int(hc[1]) + 1)
        bc0 = min(c0 + sl[1].start, lo[0], int(hc[0]))
        bc1 = max(c0 + sl[1].stop, hi[0] + 1, int(hc[0]) + 1)
        res.bbox = (br0, br1, bc0, bc1)
        res.tracked = True
        return res
