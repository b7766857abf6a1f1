"""Synthetic data with known ground truth: prescribed beats (and rendered microscope frames)."""

from flagella.synthetic.waveforms import (
    SyntheticBeat,
    SyntheticRecording,
    curvature_wave,
    shapes_from_curvature,
    synthetic_recording,
)

__all__ = [
    "SyntheticBeat",
    "SyntheticRecording",
    "curvature_wave",
    "shapes_from_curvature",
    "synthetic_recording",
]
from flagella.synthetic.microscope import (  # noqa: E402, F401  (renderer, see its module)
    default_origin_um,
    iter_render_frames,
    render_frames,
    write_tiff,
)
