"""From midlines to a gap-free curvature kymograph over the arclength tracked in
(nearly) all frames (Methods, "Flagellar curvature"; Suppl. Fig. 1)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flagella.analysis.curvature import curvature_three_point
from flagella.analysis.resample import (
    resample_at_arclengths,
    resample_midlines,
    tracked_lengths,
)
from flagella.errors import InputError

__all__ = ["Kymograph", "kymograph_from_midlines", "fill_gaps_in_time"]

#: The tip of the analysed range is kept as a last, shorter segment when it lies more than
#: this fraction of Δs beyond the last multiple of Δs.
TIP_MIN_FRACTION = 0.05
#: The tip is placed on a grid of this step (µm) from the polygon's length tracked in
#: ``min_coverage`` of the frames (a spline is longer than its polygon by its chord deficit,
#: < 0.1 µm on a flagellum), so that it is resampled in the same pass as the rest.
TIP_STEP_UM = 0.005
TIP_CANDIDATES = 40


@dataclass(frozen=True)
class Kymograph:
    """A curvature kymograph and how it was obtained.

    Attributes
    ----------
    curvature_per_um : ndarray, shape (T, M)
        C(s, t), 1/µm, positive for counter-clockwise bends; no NaN.
    s_um : ndarray, shape (M,)
        Arclength from the first tracked point, µm.
    points_um : ndarray, shape (T, M + 2 [+ 1], 2) or None
        Resampled midlines over the analysed range (gaps filled), µm: every Δs, then the
        tip of the analysed range (the arclength tracked in ``min_coverage`` of the
        frames) when it lies beyond the last multiple of Δs (a shorter last segment: the
        torque balance and the dissipated power weigh the distal part most, and dropping
        up to Δs of it there cost 19 % of the balance's rotation on a simulated filament).
    points_s_um : ndarray, shape (M + 2 [+ 1],) or None
    lengths_um : ndarray, shape (T,) or None
        Tracked length of each frame.
    tracked_length_um : float
        Length of the analysed range (the last point of ``points_um``), µm.
    filled_fraction : float
        Fraction of kymograph values that were filled in by interpolation in time.
    empty_frames : ndarray of int
        Frames without any tracked point.
    warnings : list of str
    resampled_um : ndarray, shape (T, M', 2) or None
        Every frame resampled every Δs over all of its own tracked length (NaN beyond it and
        in frames without points; not filled): what the analysed range leaves out.
    """

    curvature_per_um: np.ndarray
    s_um: np.ndarray
    points_um: np.ndarray | None = None
    points_s_um: np.ndarray | None = None
    lengths_um: np.ndarray | None = None
    tracked_length_um: float = float("nan")
    filled_fraction: float = 0.0
    empty_frames: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    warnings: list = field(default_factory=list)
    resampled_um: np.ndarray | None = field(default=None, repr=False)


def fill_gaps_in_time(values: np.ndarray) -> tuple[np.ndarray, int]:
    """Fill NaN along axis 0 by linear interpolation (nearest value beyond the ends).

    Parameters
    ----------
    values : ndarray, shape (T, ...)

    Returns
    -------
    filled : ndarray, same shape
    n_filled : int
    """
    v = np.array(values, dtype=float, copy=True)
    flat = v.reshape(v.shape[0], -1)
    bad = ~np.isfinite(flat)
    n = int(bad.sum())
    if n:
        t = np.arange(flat.shape[0])
        for j in np.flatnonzero(bad.any(axis=0)):
            ok = ~bad[:, j]
            if ok.any():
                flat[bad[:, j], j] = np.interp(t[bad[:, j]], t[ok], flat[ok, j])
    return flat.reshape(v.shape), n


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    d = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True))


def kymograph_from_midlines(
    midlines_um: np.ndarray,
    *,
    ds_um: float = 0.9,
    min_coverage: float = 0.95,
    max_gap_frames: int = 10,
    max_empty_fraction: float = 0.05,
    source: str = "<midlines>",
) -> Kymograph:
    """Resample, pick the arclength range tracked in ≥ ``min_coverage`` of frames, fill
    the rest by interpolation in time, and compute the curvature.

    Raises
    ------
    InputError
        When too many frames (or too long a run of frames) have no tracked point, or the
        commonly tracked range is too short for a curvature (fewer than 3 points).
    """
    # the tip candidates (module constants) ride along in the one resampling pass
    poly = tracked_lengths(midlines_um)
    ok = np.isfinite(poly)
    guess = (float(np.sort(poly[ok])[int(np.floor((1 - min_coverage) * ok.sum()))])
             if ok.any() else 0.0)
    candidates = guess - TIP_MIN_FRACTION * ds_um + np.arange(TIP_CANDIDATES) * TIP_STEP_UM
    pts, s, lengths, tip_pts = resample_midlines(midlines_um, ds_um=ds_um,
                                                 extra_s_um=candidates)
    resampled = pts
    n_t = pts.shape[0]
    empty = ~np.isfinite(lengths)
    warnings: list[str] = []
    if empty.all():
        raise InputError(f"{source}: no frame has any tracked point")
    if empty.any():
        runs = _runs(empty)
        longest = max(b - a for a, b in runs)
        frac = empty.mean()
        where = ", ".join(f"{a}" if b - a == 1 else f"{a}-{b - 1}" for a, b in runs[:5])
        if longest > max_gap_frames or frac > max_empty_fraction:
            raise InputError(
                f"{source}: {int(empty.sum())} of {n_t} frames have no tracked point "
                f"(frames {where}{', ...' if len(runs) > 5 else ''}; longest run {longest} "
                f"frames). At most {max_gap_frames} frames in a row and "
                f"{max_empty_fraction:.0%} in all are filled in; trim the recording to the "
                "tracked part or re-track it"
            )
        warnings.append(
            f"{int(empty.sum())} frames without tracked points (frames {where}) were filled "
            "by interpolation in time"
        )
    n_pts = np.isfinite(pts[..., 0]).sum(axis=1)  # per frame
    counts = np.sort(n_pts[~empty])
    q = int(np.floor((1 - min_coverage) * len(counts)))
    m = int(counts[min(q, len(counts) - 1)])
    if m < 3:
        raise InputError(
            f"{source}: the arclength tracked in {min_coverage:.0%} of the frames is "
            f"{max(m - 1, 0) * ds_um:.1f} µm, too short for a curvature (>= 3 points, "
            f"{2 * ds_um:.1f} µm); check the tracking or lower min_coverage"
        )
    pts = pts[:, :m]
    s_pts = s[:m]
    ends = np.sort(lengths[~empty])
    # the arclength tracked in min_coverage of the frames, less a twentieth of Δs, so that
    # frames whose length differs from it by the curve's measurement alone keep their tip
    tip = float(ends[min(q, len(ends) - 1)]) - TIP_MIN_FRACTION * ds_um
    if tip - s[m - 1] > TIP_MIN_FRACTION * ds_um:
        j = int(np.argmin(np.abs(candidates - tip)))
        if abs(candidates[j] - tip) <= TIP_STEP_UM:
            tip, extra = float(candidates[j]), tip_pts[:, j:j + 1]
        else:  # the spline's length is far from the polygon's: a pass of its own
            extra = resample_at_arclengths(midlines_um, np.array([tip]))
        pts = np.concatenate([pts, extra], axis=1)
        s_pts = np.append(s_pts, tip)
    short = (np.isnan(pts[:, -1, 0])) & ~empty
    if short.any():
        warnings.append(
            f"{int(short.sum())} frames ({short.mean():.1%}) tracked shorter than the analysed "
            f"{s_pts[-1]:.1f} µm; their missing tips were filled by interpolation in time"
        )
    pts, n_fill = fill_gaps_in_time(pts)
    curv = curvature_three_point(pts[:, :m])
    return Kymograph(
        curvature_per_um=curv, s_um=s[1 : m - 1], points_um=pts, points_s_um=s_pts,
        lengths_um=lengths, tracked_length_um=float(s_pts[-1]),
        filled_fraction=n_fill / (2 * pts.shape[0] * pts.shape[1]),
        empty_frames=np.flatnonzero(empty), warnings=warnings, resampled_um=resampled,
    )
