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
