"""Freely swimming cells with known truth, for the tracker: the simulator's free swimmer.

:func:`simulate_free_swimmer` runs the active filament of :mod:`flagella.simulation`
without its tether (``flagella simulate --free``: the force- and torque-free cell of the
paper's Fig. 4e, its head a drag on the first node) and returns its midlines, neck first,
with a head centre ``head_offset_um`` behind the first node along the first segment (as
:func:`flagella.synthetic.synthetic_recording` places a tethered cell's head), so that
:mod:`flagella.synthetic.microscope` draws it as it draws a tethered cell.
:meth:`FreeSwimmer.placed` turns, moves and delays a cell (a second cell that crosses the
first is the same swimmer, turned and moved); :meth:`FreeSwimmer.in_field` says in which
frames all of it is inside a camera's field, the truth of when its track must end.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from flagella.errors import ParameterError

__all__ = ["FreeSwimmer", "simulate_free_swimmer"]


@dataclass(frozen=True)
class FreeSwimmer:
    """A free swimmer's truth.

    Attributes
    ----------
    time_s : ndarray, shape (T,), s
    midlines_um : ndarray, shape (T, N, 2), µm
        The filament's nodes, neck (the first node) first; NaN rows: the cell is absent.
    head_um : ndarray, shape (T, 2), µm
        Head centres (NaN: absent).
    fps : float, Hz
    length_um : float
        Flagellar length.
    head_semi_major_um : float
        The head's half-length the renderer draws (its ``head_axes_um[0]``), for
        :meth:`in_field`.
    """

    time_s: np.ndarray
    midlines_um: np.ndarray
    head_um: np.ndarray
    fps: float
    length_um: float
    head_semi_major_um: float = 2.25

    @property
    def n_frames(self) -> int:
        """Frames T."""
        return int(self.midlines_um.shape[0])

    def placed(self, *, rotate_rad: float = 0.0, shift_um=(0.0, 0.0),
               delay_frames: int = 0) -> FreeSwimmer:
        """The cell turned by ``rotate_rad`` (counter-clockwise, about the origin), then
        moved by ``shift_um``, then delayed by ``delay_frames`` (absent — NaN — in the
        first frames, its last frames dropped; negative: its first frames dropped)."""
        c, s = np.cos(rotate_rad), np.sin(rotate_rad)
        rot = np.array([[c, -s], [s, c]])
        shift = np.asarray(shift_um, dtype=float)
        mid = self.midlines_um @ rot.T + shift
        head = self.head_um @ rot.T + shift
        d = int(delay_frames)
        if d:
            mid = np.roll(mid, d, axis=0)
            head = np.roll(head, d, axis=0)
            if d > 0:
                mid[:d] = np.nan
                head[:d] = np.nan
            else:
                mid[d:] = np.nan
                head[d:] = np.nan
        return replace(self, midlines_um=mid, head_um=head)

    def in_field(self, *, shape: tuple[int, int], pixel_size_um: float,
                 origin_um=(0.0, 0.0), margin_um: float = 0.0) -> np.ndarray:
        """Frames (T,) bool in which the whole cell — every midline node and the head's
        extent (its centre ± ``head_semi_major_um``) — lies inside the camera's field by
        ``margin_um``: pixel centres span ``origin_um`` to ``origin_um + (W − 1, H − 1) ·
        pixel_size_um`` (:mod:`flagella.synthetic.microscope`'s geometry, either
        ``y_axis``)."""
        h, w = shape
        lo = np.asarray(origin_um, dtype=float) + margin_um
        hi = np.asarray(origin_um, dtype=float) + pixel_size_um * np.array([w - 1, h - 1])
        hi = hi - margin_um
        pts = np.concatenate([self.midlines_um, self.head_um[:, None, :]], axis=1)
        inside = ((pts >= lo) & (pts <= hi)).all(axis=2)
        head_in = ((self.head_um - self.head_semi_major_um >= lo)
                   & (self.head_um + self.head_semi_major_um <= hi)).all(axis=1)
        present = np.isfinite(self.head_um).all(axis=1)
        return present & inside.all(axis=1) & head_in


def simulate_free_swimmer(params=None, *, duration_s: float, fps: float = 500.0,
                          transient_s: float = 0.1, head_offset_um: float = 2.5,
                          options=None) -> FreeSwimmer:
    """The simulator's free swimmer as a recording's truth.

    Parameters
    ----------
    params : FilamentParams, optional
        Default: the paper's Fig. 4a cell (41 µm, 30 Hz; it swims ~70 µm/s on a path of
        curvature ~ −0.009 1/µm).
    duration_s : float, s
        Frames kept, after the ``transient_s`` that are simulated and dropped (the beat
        builds up from a straight filament).
    fps : float, Hz
    head_offset_um : float, µm
        Head centre behind the first node.
    options : SimOptions, optional

    Returns
    -------
    FreeSwimmer
        Starting at the origin's neighbourhood (the simulator's frame: the cell starts
        straight along +x from the origin and swims toward −x).
    """
    from flagella.simulation import preset, simulate

    if not (duration_s > 0 and fps > 0 and transient_s >= 0 and head_offset_um > 0):
        raise ParameterError(
            "simulate_free_swimmer: duration_s, fps and head_offset_um must be > 0 and "
            f"transient_s >= 0, got {duration_s}, {fps}, {head_offset_um}, {transient_s}")
    params = params or preset("fig4a")
    res = simulate(params, duration_s=transient_s + duration_s, fps=fps, free=True,
                   options=options)
    skip = int(round(transient_s * fps))
    n = int(round(duration_s * fps))
    beads = np.asarray(res.beads_um, dtype=float)[skip:skip + n]
    t0 = beads[:, 1] - beads[:, 0]
    t0 /= np.hypot(t0[:, 0], t0[:, 1])[:, None]
    head = beads[:, 0] - head_offset_um * t0
    return FreeSwimmer(time_s=np.arange(len(beads)) / fps, midlines_um=beads, head_um=head,
                       fps=float(fps), length_um=float(params.length_um))
