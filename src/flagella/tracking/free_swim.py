"""What links a free swimmer's frames in :class:`~flagella.tracking.frame.FrameTracker`.

A tethered cell stays where it is: a frame that fails is followed by a search of the whole
frame, and whatever cell is found there is the cell. A free swimmer moves, another cell
may cross it, and it may leave the field, so with ``TrackingParams(free_swimmer=True)``
the tracker keeps the cell's identity instead:

* the previous head picks the cell in every frame, however long ago it was tracked (the
  distance allowed grows by 1 µm per frame since: a head moves < 0.6 µm per 2 ms frame);
* a mask larger than ``crossing_area_ratio`` times the median of the last
  :data:`AREA_FRAMES` tracked frames holds another object (a crossing cell merges whole
  into the cell's mask, doubling it): the frame is flagged ("crossing"), not tracked —
  where two flagella overlap neither midline can be told from the image alone — and the
  identity kept, so that the track resumes on this cell when they part;
* a frame's cell whose body axis turned by more than :data:`MAX_TURN_DEG` (+
  :data:`TURN_PER_FRAME_DEG` per frame since it was tracked) is another cell that crossed
  this one's place: the next object near the last head is tried, else the frame flagged;
* a cell whose mask reaches the image's edge while its last head was within
  :attr:`SwimState.edge_px` of it has left the field: the track ends there, and every
  later frame is "after the end", not a failure (:data:`END_PREFIX`);
* a cell not found for :data:`MAX_LOST_FRAMES` frames in a row (crossings not counted)
  ends the track too.
"""

from __future__ import annotations

from collections import deque

import numpy as np

__all__ = ["AREA_FRAMES", "END_PREFIX", "MAX_LOST_FRAMES", "MAX_TURN_DEG",
           "TURN_PER_FRAME_DEG", "SwimState"]

#: Tracked frames whose mask areas make the reference of the crossing test.
AREA_FRAMES = 25
#: Consecutive frames without the cell after which its track ends ("lost").
MAX_LOST_FRAMES = 100
#: How the frames after a track's end begin their reason.
END_PREFIX = "after the end of the track"
#: Largest turn of the body axis between consecutive tracked frames of one cell, degrees.
MAX_TURN_DEG = 45.0
#: More turn allowed per frame since the cell was last tracked, degrees.
TURN_PER_FRAME_DEG = 5.0


class SwimState:
    """The free swimmer's state across frames.

    Parameters
    ----------
    crossing_area_ratio : float
        Mask area beyond which another object touches the cell, × the recent median.
    shape : (int, int)
        Frame shape (H, W), px.
    edge_px : float
        A head this close to the image's edge (px) leaves the field when its mask reaches
        the edge (the head's half-length + 3 µm: the mask reaches the edge before the
        head's centre does).
    step_px : float
        Extra distance (px) the head may have moved per frame since it was last tracked.
    """

    def __init__(self, *, crossing_area_ratio: float, shape: tuple[int, int], edge_px: float,
                 step_px: float) -> None:
        self.ratio = float(crossing_area_ratio)
        self.shape = (int(shape[0]), int(shape[1]))
        self.edge_px = float(edge_px)
        self.step_px = float(step_px)
        self.areas: deque[int] = deque(maxlen=AREA_FRAMES)
        self.axis: np.ndarray | None = None  # the last tracked body axis (unit, px frame)
        self.missing = 0  # frames in a row without the cell (crossings not counted)
        self.end_frame: int | None = None
        self.end_reason = ""

    @property
    def ended(self) -> bool:
        """True once the track has ended."""
        return self.end_frame is not None

    def after_end(self) -> str:
        """The reason of every frame after the end."""
        return f"{END_PREFIX} at frame {self.end_frame} ({self.end_reason})"

    def end(self, index: int, reason: str) -> str:
        """End the track at frame ``index``; returns the frame's reason."""
        self.end_frame = int(index)
        self.end_reason = reason
        return f"track ends: {reason}"

    def near_edge(self, head_px: np.ndarray | None) -> bool:
        """True when ``head_px`` (x, y) lies within :attr:`edge_px` of the image's edge."""
        if head_px is None:
            return False
        h, w = self.shape
        x, y = float(head_px[0]), float(head_px[1])
        return min(x, y, w - 1 - x, h - 1 - y) <= self.edge_px

    def crossing(self, area_px: int) -> str:
        """Why a mask of ``area_px`` pixels holds another object ("" when it does not)."""
        if len(self.areas) < 5:
            return ""
        ref = float(np.median(self.areas))
        if area_px > self.ratio * ref:
            return (f"crossing (the mask is {area_px} px, the cell's is {ref:.0f}: another "
                    "object touches it)")
        return ""

    def other_cell(self, axis: np.ndarray | None, fails: int) -> str:
        """Why a frame's cell is not this one ("" when it may be): its body axis turned by
        more than :data:`MAX_TURN_DEG` (+ :data:`TURN_PER_FRAME_DEG` per frame since this
        cell was tracked) from the last tracked axis — a head wobbles by ±30° within a
        beat, another cell crossing this one's place swims another way."""
        if axis is None or self.axis is None:
            return ""
        cos = float(np.clip(np.dot(axis, self.axis), -1.0, 1.0))
        turn = float(np.degrees(np.arccos(cos)))
        limit = min(MAX_TURN_DEG + TURN_PER_FRAME_DEG * fails, 150.0)
        if turn > limit:
            return (f"not the cell (its body axis turned {turn:.0f}° since the last tracked "
                    f"frame, > {limit:.0f}°: another cell?)")
        return ""

    def allowance_px(self, fails: int) -> float:
        """Extra distance the head may have moved after ``fails`` frames without it."""
        return fails * self.step_px

