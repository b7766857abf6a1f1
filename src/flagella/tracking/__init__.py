"""From microscopy recordings to head, tether point and sub-pixel midlines.

Pipeline (each step a function of its own module):

* :mod:`~flagella.tracking.background` — background, flat field, noise level;
* :mod:`~flagella.tracking.threshold` — the paper's threshold search and the adaptive one;
* :mod:`~flagella.tracking.skeleton` — skeleton and its longest path (head → tip);
* :mod:`~flagella.tracking.head` — head ellipse and tether point;
* :mod:`~flagella.tracking.refine` — sub-pixel ridge fits and the smoothing spline;
  :mod:`~flagella.tracking.refine_compiled` — the same refinement in one compiled call;
* :mod:`~flagella.tracking.frame` — one frame, with checks and flags;
* :mod:`~flagella.tracking.tracker` — :func:`track_video`, :func:`track_frames`;
* :mod:`~flagella.tracking.outputs` — :func:`write_tracking_outputs`.
"""

from __future__ import annotations

import importlib

# imported when first used (PEP 562): a process that only writes or draws the outputs
# (:mod:`~flagella.tracking.figure_process`) does not load the tracker and numba
_WHERE = {
    "Background": "background", "estimate_background": "background",
    "FrameResult": "frame", "FrameTracker": "frame",
    "HeadEllipse": "head", "estimate_tether": "head", "fit_head": "head",
    "write_tracking_outputs": "outputs",
    "TrackingParams": "params",
    "refine_midline": "refine_compiled", "ridge_offsets": "refine",
    "longest_path": "skeleton", "skeleton": "skeleton",
    "hysteresis_mask": "threshold", "threshold_search": "threshold",
    "TrackingResult": "tracker", "track_frames": "tracker", "track_video": "tracker",
    "preload_while_tracking": "tracker", "draw_after_tracking": "tracker",
}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name in _WHERE:
        return getattr(importlib.import_module(f"flagella.tracking.{_WHERE[name]}"), name)
    raise AttributeError(f"module 'flagella.tracking' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
