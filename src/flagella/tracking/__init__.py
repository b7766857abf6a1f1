"""From microscopy recordings to head, tether point and sub-pixel midlines.

Pipeline (each step a function of its own module):

* :mod:`~flagella.tracking.background` — background, flat field, noise level;
* :mod:`~flagella.tracking.threshold` — the paper's threshold search and the adaptive one;
* :mod:`~flagella.tracking.skeleton` — skeleton and its longest path (head → tip);
* :mod:`~flagella.tracking.head` — head ellipse and tether point;
* :mod:`~flagella.tracking.refine` — sub-pixel ridge fits and the smoothing spline;
* :mod:`~flagella.tracking.frame` — one frame, with checks and flags;
* :mod:`~flagella.tracking.tracker` — :func:`track_video`, :func:`track_frames`;
* :mod:`~flagella.tracking.outputs` — :func:`write_tracking_outputs`.
"""

from flagella.tracking.background import Background, estimate_background
from flagella.tracking.frame import FrameResult, FrameTracker
from flagella.tracking.head import HeadEllipse, estimate_tether, fit_head
from flagella.tracking.outputs import write_tracking_outputs
from flagella.tracking.params import TrackingParams
from flagella.tracking.refine import refine_midline, ridge_offsets
from flagella.tracking.skeleton import longest_path, skeleton
from flagella.tracking.threshold import hysteresis_mask, threshold_search
from flagella.tracking.tracker import TrackingResult, track_frames, track_video

__all__ = [
    "Background",
    "FrameResult",
    "FrameTracker",
    "HeadEllipse",
    "TrackingParams",
    "TrackingResult",
    "estimate_background",
    "estimate_tether",
    "fit_head",
    "hysteresis_mask",
    "longest_path",
    "refine_midline",
    "ridge_offsets",
    "skeleton",
    "threshold_search",
    "track_frames",
    "track_video",
    "write_tracking_outputs",
]
