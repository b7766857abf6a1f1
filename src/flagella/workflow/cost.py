"""What a run would cost or could not do, refused before any work (analysis, simulation)."""

from __future__ import annotations

import math

from flagella.errors import ParameterError

__all__ = ["MAX_RESAMPLED_POINTS", "MAX_BEATS", "MAX_FRAMES", "MAX_BEAD_STEPS",
           "check_analysis_cost", "check_arclengths", "tracked_length_bound_um",
           "check_simulation_cost"]

#: Most arclength points per frame the resampling may make (tracking gives about 50).
MAX_RESAMPLED_POINTS = 5000
#: Largest simulation accepted: simulated beats, and frames written to midlines.csv.
MAX_BEATS = 100_000
MAX_FRAMES = 1_000_000
#: Largest integration cost accepted: time steps × nodes (about an hour of computing).
MAX_BEAD_STEPS = 2e9


def _frame_lengths_um(midlines_um):
    """Tracked length of each frame, µm (T,): the polyline from the first point to the last
    point tracked without a gap."""
    import numpy as np

    seg = np.linalg.norm(np.diff(midlines_um, axis=1), axis=2)
    ok = np.isfinite(seg)
    run = np.cumprod(ok, axis=1).astype(bool)  # segments before the first gap
    return np.where(run, np.where(ok, seg, 0.0), 0.0).sum(axis=1)


def tracked_length_bound_um(rec) -> float:
    """An upper bound, µm, on the arclength the analysis can use, known right after reading.

    The analysis keeps the arclength tracked in >= 95 % of frames (``docs/architecture.md``,
    "Missing data"), so at least 95 % of frames are tracked that far: the 5 % quantile of
    the frames' tracked lengths bounds it (5 % and one ``ds`` are added for the spline's
    length over the chords'). A kymograph: its columns × their spacing.
    """
    import numpy as np

    if rec.has_positions:
        lengths = _frame_lengths_um(rec.midlines_um)
        return float(1.05 * np.quantile(lengths, 0.05))
    return float(rec.curvature_per_um.shape[1] * rec.curvature_ds_um)


def check_arclengths(rec, *, s0_um=None, reference_s0_um=None, ds_um: float = 0.9) -> None:
    """Refuse, right after reading and before the analysis, ``s0_um`` / ``reference_s0_um``
    (µm) beyond :func:`tracked_length_bound_um`. Values just inside the bound that the
    analysis then cannot use are refused after it
    (:func:`flagella.analysis.checks.check_result`)."""
    bound = tracked_length_bound_um(rec) + ds_um
    shown = bound - ds_um
    for flag, vals in (("--s0-um", s0_um), ("--reference-s0-um", reference_s0_um)):
        if vals is None:
            continue
        for v in (vals if isinstance(vals, list | tuple) else [vals]):
            if float(v) > bound:
                raise ParameterError(
                    f"{flag} {v:g}: beyond the tracked flagellum of {rec.source} (at most "
                    f"{shown:.1f} µm from the first tracked point is tracked in 95 % of its "
                    "frames); choose values within it")


def check_analysis_cost(rec, params, *, sigma_given: bool = True) -> None:
    """Refuse, before the analysis, what the options would make too big for this recording.

    Memory of the arclength resampling (frames × tracked length / ``ds_um`` points, a few
    arrays of them) and a rotation smoothing (``rotation_sigma_s``) longer than the
    recording (its kernel would be larger than the data), when given (``sigma_given``).
    """
    import numpy as np

    from flagella.io.validate import check_allocation

    n_t = rec.n_frames
    if rec.has_positions:
        m = rec.midlines_um
        seg = np.linalg.norm(np.diff(m, axis=1), axis=2)
        length = float(np.nanmax(np.where(np.isfinite(seg), seg, 0.0).sum(axis=1), initial=0.0))
        n_pts = length / params.ds_um + 3
        if n_pts > MAX_RESAMPLED_POINTS:
            raise ParameterError(
                f"--ds-um {params.ds_um:g}: {n_pts:.3g} resampled points per frame along the "
                f"{length:.1f} µm flagellum of {rec.source}, more than the "
                f"{MAX_RESAMPLED_POINTS} allowed; use a coarser step (0.9 µm, the paper's)")
        check_allocation(n_t * n_pts * 2 * 8 * 8, what=(
            f"--ds-um {params.ds_um:g}: {n_t} frames × {n_pts:.3g} resampled points (a "
            f"{length:.1f} µm flagellum)"), error=ParameterError)
    if sigma_given and rec.fps is not None and params.rotation_sigma_s * rec.fps > n_t:
        raise ParameterError(
            f"--rotation-sigma-s {params.rotation_sigma_s:g} s is longer than the recording "
            f"({n_t / rec.fps:.3g} s of {rec.source}); use a smoothing shorter than the data")


def check_simulation_cost(params, duration_s: float, fps: float, options=None) -> None:
    """Refuse (before any allocation) a simulation too long or too large to finish or write.

    Cost: beats = duration × beat_hz and beats × steps per beat × nodes (time; nodes: the
    converged model's segments + 1 or the bead chain's beads); frames = duration × fps + 1,
    each frame holding the nodes (memory) and one midlines.csv row per point (disk, about
    60 bytes a row); beats × samples_per_beat averaging samples of the beads (memory).
    """
    from flagella.io.validate import check_allocation

    for flag, v in (("--duration-s", duration_s), ("--fps", fps)):
        if not (math.isfinite(v) and v > 0):
            raise ParameterError(f"{flag} must be a finite number > 0, got {v!r}")
    beats = duration_s * params.beat_hz
    if beats > MAX_BEATS:
        raise ParameterError(
            f"--duration-s {duration_s:g}: {beats:.3g} beats at beat_hz={params.beat_hz:g}, "
            f"more than the {MAX_BEATS} allowed (hours of computing); simulate less")
    frames = duration_s * fps + 1
    if frames > MAX_FRAMES:
        raise ParameterError(
            f"--duration-s {duration_s:g} at --fps {fps:g} is {frames:.3g} frames, more than "
            f"the {MAX_FRAMES} allowed (midlines.csv alone would be about "
            f"{frames * params.length_um / 0.9 * 60 / 2**30:.3g} GiB); lower --fps or "
            "--duration-s")
    nodes = params.n_beads
    if options is not None:
        mode = options.discretisation
        if mode == "converged":
            from flagella.simulation.converged import n_segments_for

            nodes = n_segments_for(params, options) + 1
        steps = options.steps_for(mode)
        work = beats * steps * nodes
        if (mode == "converged" or options.integrator == "fast") and work > MAX_BEAD_STEPS:
            raise ParameterError(
                f"{beats:.3g} beats × {steps} steps per beat × {nodes} nodes "
                f"({mode} discretisation) = {work:.3g} node-steps, more than the "
                f"{MAX_BEAD_STEPS:.3g} allowed (hours of computing); lower --duration-s, "
                "steps_per_beat or the resolution (bond_um, n_segments)")
        check_allocation(beats * options.samples_per_beat * nodes * 2 * 8 * 2,
                         what=f"samples_per_beat={options.samples_per_beat} over {beats:.3g} "
                         f"beats × {nodes} nodes", error=ParameterError)
    check_allocation(frames * nodes * 2 * 8 * 4, what=(
        f"--duration-s {duration_s:g} at --fps {fps:g}: {frames:.3g} frames × "
        f"{nodes} nodes"), error=ParameterError)
