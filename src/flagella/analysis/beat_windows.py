"""Windows of whole beats: the one time grid of the rotation and of steering (issue 25).

A beat is one turn of the beat phase θ(t) (:func:`~flagella.analysis.beat.beat_phase`),
θ ∈ [2π(m + o), 2π(m + 1 + o)) for integer m (``o`` an offset in beats, 0 by default), cut
at the fractional frames where θ crosses its boundaries. A *window* is a run of whole
beats j … j + n. Every quantity averaged over a window — the measured rotation, the torque
balance's rotation, the mean curvature, the junction angle — is averaged with the same
weight w(t), so that two of them can be compared number for number:

    x̄ = ∫ w x dt / ∫ w dt,     w(t) = G_{j+n}(t) − G_j(t),

G_m(t) the fraction of beat m that lies after t (1 before beat m, falling linearly to 0
over it, 0 after). With x = dα/dt this is exactly (ᾱ_{j+n} − ᾱ_j)/(t̄_{j+n} − t̄_j), the
difference of the beat-mean angles over the time between the beats' centres: the wobble of
the angle at the beat frequency, ~100 times the rotation, cancels over each whole beat
whatever the beat's frequency modulation, which a window of fixed length does not do.

The mean over a whole recording is the window from its first to its last whole beat; the
windows of steering over time are consecutive runs of n beats that share their boundary
beats (:func:`steering_beats`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flagella.errors import AnalysisError

__all__ = ["BeatWindows", "beat_edges", "beat_windows", "linear_phase", "steering_beats",
           "whole_recording", "window_means", "window_rates", "window_rates_hz",
           "window_noise_gain"]

#: Shortest window of steering over time, in beats: C1, C2 and φ need whole beats, and the
#: measured rotation over fewer beats is dominated by the angle's jitter.
MIN_BEATS_PER_WINDOW = 3
#: Windows wanted for the statistics of steering over time; fewer (longer windows) only
#: when the recording is long: see :func:`steering_beats`.
TARGET_WINDOWS = 12
#: The duration a steering window aims at (s): Ω(t) of the paper's cells varies over
#: seconds, and 0.25 s (5 beats of a 20-Hz beat) resolves it while averaging the jitter.
TARGET_WINDOW_S = 0.25


@dataclass(frozen=True)
class BeatWindows:
    """Windows of whole beats and their weights.

    Attributes
    ----------
    weights : ndarray, shape (K, T)
        w_k(t) per frame (0 outside the window, 1 inside, linear over the boundary beats).
    first_beat, last_beat : ndarray of int, shape (K,)
        Beats j and j + n of each window (indices into ``edges_frames``' beats).
    edges_frames : ndarray, shape (B + 1,)
        Fractional frames where θ crosses the boundaries of its whole beats.
    time_s : ndarray, shape (K,)
        Weighted centre of each window, s.
    duration_s : ndarray, shape (K,)
        ∫ w dt = t̄_{j+n} − t̄_j, s.
    beat_hz : ndarray, shape (K,)
        The window's beat rate, n / duration, Hz.
    fps : float
    """

    weights: np.ndarray
    first_beat: np.ndarray
    last_beat: np.ndarray
    edges_frames: np.ndarray
    time_s: np.ndarray
    duration_s: np.ndarray
    beat_hz: np.ndarray
    fps: float

    @property
    def n_windows(self) -> int:
        return int(self.weights.shape[0])

    @property
    def span_s(self) -> np.ndarray:
        """(K, 2): the start of the first and the end of the last beat of each window, s."""
        e = self.edges_frames
        return np.stack([e[self.first_beat], e[self.last_beat + 1]], axis=1) / self.fps


def linear_phase(n_frames: int, *, fps: float, beat_hz: float) -> np.ndarray:
    """θ(t) = 2π f t of a steady beat: the phase to use when none was measured, rad."""
    return 2 * np.pi * float(beat_hz) * np.arange(n_frames) / float(fps)


def beat_edges(phase_rad: np.ndarray, *, first_frame: int = 0, last_frame: int | None = None,
               offset_beats: float = 0.0) -> np.ndarray:
    """Fractional frames where θ crosses 2π(m + ``offset_beats``) within the frames.

    Parameters
    ----------
    phase_rad : ndarray, shape (T,)
        Beat phase, rad (made non-decreasing by a running maximum).
    first_frame, last_frame : int
        The frames the beats must lie in (default: all).

    Returns
    -------
    ndarray, shape (B + 1,)
        The boundaries of the B whole beats inside the frames (B may be 0).
    """
    th = np.maximum.accumulate(np.asarray(phase_rad, dtype=float))
    th = th + 1e-9 * np.arange(len(th))
    hi = len(th) - 1 if last_frame is None else int(last_frame)
    lo = int(first_frame)
    if hi - lo < 2:
        return np.zeros(0)
    t_lo, t_hi = th[lo], th[hi]
    m0 = int(np.ceil(t_lo / (2 * np.pi) - offset_beats - 1e-12))
    m1 = int(np.floor(t_hi / (2 * np.pi) - offset_beats + 1e-12))
    if m1 <= m0:
        return np.zeros(0)
    levels = 2 * np.pi * (np.arange(m0, m1 + 1) + offset_beats)
    idx = np.arange(len(th), dtype=float)
    return np.interp(levels, th[lo:hi + 1], idx[lo:hi + 1])


def _ramps(edges: np.ndarray, m: np.ndarray, t: np.ndarray) -> np.ndarray:
    """G_m(t) for each beat m (K,) at frames t (1, T): 1 before beat m, linear to 0 over
    it, 0 after; shape (K, T)."""
    a, b = edges[m][:, None], edges[m + 1][:, None]
    return np.clip((b - t) / (b - a), 0.0, 1.0)


def beat_windows(phase_rad: np.ndarray, *, fps: float, first_beats: np.ndarray,
                 n_beats: int | np.ndarray, first_frame: int = 0,
                 last_frame: int | None = None, offset_beats: float = 0.0) -> BeatWindows:
    """Windows from beat ``first_beats[k]`` to ``first_beats[k] + n_beats`` (module docstring).

    Raises
    ------
    AnalysisError
        When a window needs beats the frames do not hold.
    """
    n_t = len(phase_rad)
    edges = beat_edges(phase_rad, first_frame=first_frame, last_frame=last_frame,
                       offset_beats=offset_beats)
    b_total = len(edges) - 1
    j = np.asarray(first_beats, dtype=int)
    last = j + np.broadcast_to(np.asarray(n_beats, dtype=int), j.shape)
    if len(j) == 0 or j.min() < 0 or last.max() > b_total - 1 or np.any(last <= j):
        raise AnalysisError(f"the windows need beats 0 … {int(last.max()) if len(j) else 0} "
                            f"but the frames hold {b_total} whole beats")
    t = np.arange(n_t, dtype=float)[None, :]
    w = _ramps(edges, last, t) - _ramps(edges, j, t)
    centre = 0.5 * (edges[:-1] + edges[1:])
    dur = (centre[last] - centre[j]) / fps
    t_c = (w * t).sum(axis=1) / w.sum(axis=1) / fps
    return BeatWindows(weights=w, first_beat=j, last_beat=last, edges_frames=edges,
                       time_s=t_c, duration_s=dur, beat_hz=(last - j) / dur, fps=float(fps))


def whole_recording(phase_rad: np.ndarray, *, fps: float, first_frame: int = 0,
                    last_frame: int | None = None, offset_beats: float = 0.0
                    ) -> BeatWindows | None:
    """The one window from the first to the last whole beat of the frames (the mean of the
    rotation, of the torque balance and of the band balances); None with fewer than two
    whole beats."""
    n_b = len(beat_edges(phase_rad, first_frame=first_frame, last_frame=last_frame,
                         offset_beats=offset_beats)) - 1
    if n_b < 2:
        return None
    return beat_windows(phase_rad, fps=fps, first_beats=np.array([0]), n_beats=n_b - 1,
                        first_frame=first_frame, last_frame=last_frame,
                        offset_beats=offset_beats)


def steering_beats(n_beats_total: int, *, beat_hz: float) -> tuple[np.ndarray, int] | None:
    """First beats and length (beats) of consecutive steering windows, or None.

    The window aims at :data:`TARGET_WINDOW_S` (at least :data:`MIN_BEATS_PER_WINDOW`
    beats) and is shortened, down to the minimum, until :data:`TARGET_WINDOWS` windows
    fit; consecutive windows share their boundary beat. None when not even one window of
    the minimum fits.
    """
    n = max(MIN_BEATS_PER_WINDOW, int(round(TARGET_WINDOW_S * beat_hz)))
    while n > MIN_BEATS_PER_WINDOW and (n_beats_total - 1) // n < TARGET_WINDOWS:
        n -= 1
    k = (n_beats_total - 1) // n
    if k < 1:
        return None
    return np.arange(k) * n, n


def window_means(windows: BeatWindows, x: np.ndarray) -> np.ndarray:
    """∫ w_k x dt / ∫ w_k dt for every window, x of shape (T, …); NaN where a weighted
    frame of x is NaN."""
    x = np.asarray(x, dtype=float)
    w = windows.weights
    flat = x.reshape(x.shape[0], -1)
    bad = ~np.isfinite(flat)
    out = (w @ np.where(bad, 0.0, flat)) / w.sum(axis=1)[:, None]
    out[(w > 0) @ bad > 0] = np.nan
    return out.reshape((w.shape[0],) + x.shape[1:])


def window_rates(windows: BeatWindows, x: np.ndarray) -> np.ndarray:
    """Mean rate of change of x(t) over each window, per second: ∫ w dx/dt / ∫ w.

    Summation by parts on the frames, −Σ x_f (w_{f+1} − w_{f−1}) / 2 · fps: the difference of
    the beat means of x over the window's boundary beats over the time between their centres.
    """
    x = np.asarray(x, dtype=float)
    return window_means(windows, np.gradient(x, axis=0) * windows.fps)


def window_rates_hz(windows: BeatWindows, angle_rad: np.ndarray) -> np.ndarray:
    """Mean rotation rate of an angle α(t) (rad) over each window, Hz (turns per second):
    :func:`window_rates` / 2π."""
    return window_rates(windows, angle_rad) / (2 * np.pi)


def window_noise_gain(windows: BeatWindows) -> np.ndarray:
    """Standard deviation of :func:`window_rates_hz` per unit white jitter of the angle
    (Hz per rad): fps/(2π) · √Σ_f ((w_{f+1} − w_{f−1})/2)² / Σ w."""
    w = windows.weights
    dw = np.zeros_like(w)
    dw[:, 1:-1] = 0.5 * (w[:, 2:] - w[:, :-2])
    return windows.fps / (2 * np.pi) * np.sqrt((dw ** 2).sum(axis=1)) / w.sum(axis=1)
