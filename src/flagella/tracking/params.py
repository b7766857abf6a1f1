"""Tracking parameters: one frozen, validated dataclass with documented defaults."""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from flagella.errors import ParameterError

__all__ = ["TrackingParams", "ThresholdMethod", "HeadSide"]

ThresholdMethod = Literal["adaptive", "search"]
HeadSide = Literal["left", "right", "top", "bottom"]


@dataclass(frozen=True)
class TrackingParams:
    """How frames become midlines. Lengths are in µm (converted to pixels inside).

    Parameters
    ----------
    threshold_method : {"adaptive", "search"}
        ``"adaptive"`` (default): hysteresis thresholds at ``threshold_low_sigma`` and
        ``threshold_high_sigma`` times the measured noise of the smoothed foreground (a
        fixed false-alarm rate). ``"search"``: the paper's procedure (Methods, "Sperm
        motility"): lower the threshold step by step until the cell reaches the expected
        area and coarse flagellar length.
    threshold_low_sigma, threshold_high_sigma : float
        Hysteresis thresholds in units of the noise σ (3 and 6).
    smooth_sigma_um : float
        Gaussian pre-smoothing (matched to the PSF), µm (0.3).
    expected_length_um, expected_area_um2 : float, optional
        Targets of the ``"search"`` method; default: measured by the adaptive method on the
        first frames.
    search_step : float
        Factor by which the ``"search"`` threshold is lowered each step (0.85).
    min_length_um : float
        Shorter flagella are not tracked ("no flagellum") (10 µm).
    head_margin_um : float
        The head is where the cell mask is wider than the flagellum's (median) half-width
        by more than this (0.5 µm; a human head is ~2.8 µm wide, the flagellum < 1 µm).
    neck_radius_um : float, optional
        Distance from the head centre at which the midline starts. Default: the head's
        fitted semi-major axis (median of the first frames) + 0.3 µm.
    ridge_halfwidth_um : float
        Half-length of the intensity profiles across the flagellum (1.0 µm).
    knot_spacing_um : float
        Knot spacing of the smoothing spline of the midline (2.5 µm; a 45 µm wave keeps
        > 99.9 % of its curvature amplitude).
    output_spacing_um : float
        Arclength spacing of the output midline points (0.45 µm).
    extend_tip : bool
        Follow the ridge past the thresholded tip to where the line's brightness falls to
        half of its value just before (True).
    tip_snr : float
        A ridge point beyond the thresholded tip must exceed this many noise σ (2.5).
    roi_margin_um : float
        Margin around the previous frame's cell that the next frame searches (6 µm; a
        tip moves < 3 µm per 2 ms frame; a cell that outgrows the region is searched again
        in the whole frame).
    background_frames : int
        Frames sampled (evenly) for the background estimate (64).
    flat_field : bool
        Divide by the normalised background (dark-field scatter ∝ illumination) (True).
    min_tracked_fraction : float
        Below this fraction of tracked frames the recording is rejected (0.9).
    min_length_fraction : float
        Frames whose tracked length is below this fraction of the median are flagged
        ("short") and not used (0.8).
    max_head_jump_um : float
        Head displacement between consecutive tracked frames beyond which a frame is flagged
        (3 µm; a tethered head moves < 0.5 µm per 2 ms frame).
    max_turn_deg : float
        Largest allowed change of tangent angle between output points (crossings and
        spurs make kinks) (45°).
    saturation_fraction : float
        Frames with more than this fraction of saturated cell pixels are flagged (0.2).
    tether_um : (float, float), optional
        The tether point if known; default: least squares over frames (see
        :func:`flagella.tracking.head.estimate_tether`).
    free_swimmer : bool
        The cell swims freely (False: tethered). The track follows its head across the
        field (the previous head picks the cell in every frame, however long ago it was
        last tracked), a frame whose cell touches another object (area beyond
        ``crossing_area_ratio`` times the recent median) is flagged, the track ends where
        the cell leaves the field of view (the reason and frame recorded; the frames after
        are no failures), and no tether is estimated. Tracked in one process.
    start_um : (float, float), optional
        Free swimmer: the cell to follow, the one nearest this point (x, y) µm (in the
        ``y_axis`` frame) in the first frame; default: the one cell in the field (two large
        objects are refused).
    crossing_area_ratio : float
        Free swimmer: a cell's mask larger than this times the median of the last tracked
        frames' touches another object (1.5; a whole second cell doubles it).
    chunk_frames : int
        Frames read per chunk (64: 32 MB of 512×512 16-bit frames).
    n_workers : int, optional
        Worker processes. None (default): one per core this process may use, at most 4
        (1 inside a daemonic worker process, which cannot start its own); 1: in this
        process. The result does not depend on it (each worker's segment starts from the
        state the frames before it leave, see :mod:`flagella.tracking.tracker`). A free
        swimmer is tracked in one process.
    """

    threshold_method: ThresholdMethod = "adaptive"
    threshold_low_sigma: float = 3.0
    threshold_high_sigma: float = 6.0
    smooth_sigma_um: float = 0.3
    expected_length_um: float | None = None
    expected_area_um2: float | None = None
    search_step: float = 0.85
    min_length_um: float = 10.0
    head_margin_um: float = 0.5
    neck_radius_um: float | None = None
    ridge_halfwidth_um: float = 1.0
    knot_spacing_um: float = 2.5
    output_spacing_um: float = 0.45
    extend_tip: bool = True
    tip_snr: float = 2.5
    roi_margin_um: float = 6.0
    background_frames: int = 64
    flat_field: bool = True
    min_tracked_fraction: float = 0.9
    min_length_fraction: float = 0.8
    max_head_jump_um: float = 3.0
    max_turn_deg: float = 45.0
    saturation_fraction: float = 0.2
    tether_um: tuple[float, float] | None = None
    free_swimmer: bool = False
    start_um: tuple[float, float] | None = None
    crossing_area_ratio: float = 1.5
    chunk_frames: int = 64
    n_workers: int | None = None

    def __post_init__(self) -> None:
        if self.threshold_method not in ("adaptive", "search"):
            raise ParameterError(
                f"TrackingParams.threshold_method must be 'adaptive' or 'search', got "
                f"{self.threshold_method!r}"
            )
        positive = ("threshold_low_sigma", "threshold_high_sigma", "smooth_sigma_um",
                    "min_length_um", "head_margin_um", "ridge_halfwidth_um", "knot_spacing_um",
                    "output_spacing_um", "tip_snr", "roi_margin_um", "max_head_jump_um",
                    "max_turn_deg")
        for name in positive:
            v = getattr(self, name)
            if not (isinstance(v, int | float) and np.isfinite(v) and v > 0):
                raise ParameterError(f"TrackingParams.{name} must be a number > 0, got {v!r}")
        if self.threshold_high_sigma < self.threshold_low_sigma:
            raise ParameterError(
                "TrackingParams.threshold_high_sigma must be >= threshold_low_sigma, got "
                f"{self.threshold_high_sigma} < {self.threshold_low_sigma}"
            )
        for name in ("expected_length_um", "expected_area_um2", "neck_radius_um"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise ParameterError(f"TrackingParams.{name} must be > 0 or None, got {v!r}")
        if not 0 < self.search_step < 1:
            raise ParameterError(
                f"TrackingParams.search_step must be in (0, 1), got {self.search_step}"
            )
        for name in ("min_tracked_fraction", "min_length_fraction", "saturation_fraction"):
            v = getattr(self, name)
            if not 0 <= v <= 1:
                raise ParameterError(f"TrackingParams.{name} must be in [0, 1], got {v}")
        if self.output_spacing_um > 1.0:
            raise ParameterError(
                "TrackingParams.output_spacing_um must be <= 1 µm (the analysis resamples at "
                f"0.9 µm), got {self.output_spacing_um}"
            )
        for name in ("background_frames", "chunk_frames", "n_workers"):
            v = getattr(self, name)
            if v is None and name == "n_workers":
                continue
            if not (isinstance(v, int | np.integer) and v >= 1):
                raise ParameterError(f"TrackingParams.{name} must be an integer >= 1, got {v!r}")
        for name in ("tether_um", "start_um"):
            v = getattr(self, name)
            if v is None:
                continue
            try:
                t = tuple(float(x) for x in v)
            except (TypeError, ValueError):
                t = ()
            if len(t) != 2 or not np.isfinite(t).all():
                raise ParameterError(f"TrackingParams.{name} must be (x, y) in µm, got {v!r}")
            object.__setattr__(self, name, t)
        if not isinstance(self.free_swimmer, bool | np.bool_):
            raise ParameterError(
                f"TrackingParams.free_swimmer must be true or false, got {self.free_swimmer!r}")
        if self.start_um is not None and not self.free_swimmer:
            raise ParameterError("TrackingParams.start_um picks the free swimmer to follow; "
                                 "it needs free_swimmer=True")
        if not (np.isfinite(self.crossing_area_ratio) and self.crossing_area_ratio > 1):
            raise ParameterError("TrackingParams.crossing_area_ratio must be > 1, got "
                                 f"{self.crossing_area_ratio!r}")

    def resolved_workers(self) -> int:
        """The worker processes ``n_workers`` asks for (None: see ``n_workers``)."""
        if self.n_workers is not None:
            return int(self.n_workers)
        import multiprocessing as mp

        if mp.current_process().daemon:
            return 1
        try:
            cores = len(os.sched_getaffinity(0))
        except (AttributeError, OSError):  # pragma: no cover - not Linux
            cores = os.cpu_count() or 1
        return max(1, min(cores, 4))

    def to_dict(self) -> dict:
        """Plain dict of all fields (for metadata and TOML)."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> TrackingParams:
        """Build from a dict; unknown keys are a :class:`ParameterError`."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ParameterError(
                f"TrackingParams: unknown parameter(s) {', '.join(unknown)}; known: "
                f"{', '.join(sorted(names))}"
            )
        return cls(**d)

    @classmethod
    def from_toml(cls, path: str | os.PathLike) -> TrackingParams:
        """Read a TOML file (top level or a ``[tracking]`` table)."""
        import tomllib

        with open(path, "rb") as fh:
            d = tomllib.load(fh)
        return cls.from_dict(d.get("tracking", d))

    def to_toml(self, path: str | os.PathLike) -> Path:
        """Write the parameters as a ``[tracking]`` TOML table (atomically)."""
        from flagella.io.atomic import write_text

        lines = ["[tracking]"]
        for k, v in self.to_dict().items():
            if v is None:
                continue
            if isinstance(v, bool):
                lines.append(f"{k} = {'true' if v else 'false'}")
            elif isinstance(v, str):
                lines.append(f'{k} = "{v}"')
            elif isinstance(v, tuple | list):
                lines.append(f"{k} = [{', '.join(repr(float(x)) for x in v)}]")
            else:
                lines.append(f"{k} = {v!r}")
        return write_text(path, "\n".join(lines) + "\n")
