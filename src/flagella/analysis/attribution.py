"""Which part of the beat turns the cell: the torque balance on beat-phase-locked bands
(issue 14, item 3).

The tangent angle ψ(s, t) of the flagellum, measured from the body axis (tether → first
point), is written at every s as a Fourier series in the beat phase θ(t)
(:func:`~flagella.analysis.beat.beat_phase`) with coefficients that change from beat to
beat::

    ψ(s, t) = Σ_n  a_n(s, t) e^{i n θ(t)} + c.c.,      band n = the component at n·θ,

band 0 being the slow part: the mean shape (mean curvature and the mean angle between the
body axis and the first tangent, "junction angle") and its slow drift. Per whole beat m
ψ is interpolated onto a uniform grid of θ (64 points per beat) and every window of one
period, starting every 1/4 beat, is Fourier-transformed (exactly orthogonal bands within the
window); the coefficients are placed at the window's centre and interpolated linearly in θ
between centres. Shapes are rebuilt from chosen
bands (positions integrated from the first point, kept at its median distance from the
tether on the body axis) and the instantaneous torque balance of resistive-force theory
(:func:`~flagella.theory.balance.torque_balance_midlines`) gives their rotation, averaged
over the frames between the first and the last beat centre.

``"all"`` is every band the frame rate resolves (n ≤ ⌊frames per beat / 2⌋); it must
reproduce the balance on the tracked shapes themselves (the difference is the part of the
beat not locked to its phase). A band alone is symmetric (band 1 alone gives ≈ 0): the
first harmonic turns the cell only together with an asymmetry, the slow part ("0,1") or
the second harmonic ("1,2").

The variance share of band n is its mean square over the one-period windows of the
curvature kymograph (Parseval), over the total about the grand mean; "4+" holds bands 4 to
half the frames per beat (white tracking noise lies mostly there).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np

from flagella.errors import AnalysisError
from flagella.theory.balance import EDGE_FRAMES, stencil_table, torque_balance_midlines
from flagella.theory.drag import DEFAULT_DRAG, Drag

__all__ = ["BAND_SETS", "BandDecomposition", "RotationByHarmonic", "band_decomposition",
           "balance_of_curvature_bands", "junction_series_rad", "omega_of_angles",
           "per_beat_bands", "rotation_by_harmonic", "shapes_from_angle", "tangent_angles"]

#: The band combinations of ``summary.json`` ``rotation_by_harmonic``.
BAND_SETS = ("0", "1", "2", "0,1", "0,2", "1,2", "0,1,2", "0,1,2,3", "all")

MIN_ARM_UM = 1.0  # as torque_balance_midlines(min_arm_um)
_STEPS = 4  # one-period windows per beat (their step sets the time resolution)
_GRID = 64  # θ samples per beat for the per-beat Fourier transform


@dataclass(frozen=True)
class BandDecomposition:
    """Per-frame contribution of phase-locked bands of a field f(t, s).

    Attributes
    ----------
    bands : ndarray, shape (len(keep), T', M)
        Band n's real contribution Re(a_n e^{inθ}) (one-sided a_n; band 0: a_0) for the
        kept bands n, on the frames ``frames``.
    total : ndarray, shape (T', M)
        The sum of every band 0 … n_max.
    frames : ndarray of int, shape (T',)
        Every frame (the coefficients are held before the first and after the last
        window centre, half a beat at each end).
    n_beats : int
        Whole beats used.
    """

    bands: np.ndarray
    total: np.ndarray
    frames: np.ndarray
    n_beats: int


def band_decomposition(field_ts: np.ndarray, phase_rad: np.ndarray, *, n_max: int,
                       keep: tuple[int, ...] = (0, 1, 2, 3)) -> BandDecomposition:
    """Decompose f(t, s) into bands 0 … ``n_max`` of the beat phase, one period at a time.

    Parameters
    ----------
    field_ts : ndarray, shape (T, M)
        The field (tangent angle, rad, or curvature, 1/µm) at every frame and arclength.
    phase_rad : ndarray, shape (T,)
        Increasing beat phase θ(t), rad.
    n_max : int
        Highest band (< 32, the phase grid's Nyquist band).
    keep : tuple of int
        Bands returned one by one (each ≤ ``n_max``).

    Raises
    ------
    AnalysisError
        Fewer than three whole beats, or a phase that does not increase.
    """
    f = np.asarray(field_ts, dtype=float)
    th = np.asarray(phase_rad, dtype=float)
    if np.any(np.diff(th) <= 0):
        raise AnalysisError("the beat phase does not increase monotonically: no phase-locked "
                            "bands")
    fg, grid, n_beats = _phase_grid(f, th)
    step = _GRID // _STEPS
    win = _windows(fg)
    n = np.arange(n_max + 1)
    start = grid[::step][: win.shape[1]]
    coef = np.fft.rfft(win, axis=2)[:, :, : n_max + 1] / _GRID  # (M, n_w, n+1)
    coef[:, :, 1:] *= 2.0  # one-sided: band n = Re(a_n e^{inθ})
    coef = coef.transpose(1, 2, 0) * np.exp(-1j * n[None, :, None] * start[:, None, None])
    centres = start + np.pi
    frames = np.arange(len(th))  # every frame: coefficients held beyond the first/last centre
    # coefficients at each frame: linear in phase between window centres (held beyond)
    pos = np.clip(np.interp(th[frames], centres, np.arange(len(centres))), 0,
                  len(centres) - 1)
    lo = np.minimum(pos.astype(int), len(centres) - 2)
    keep_arr = np.asarray(keep, dtype=np.int64)
    total = np.zeros((len(frames), f.shape[1]))
    bands = np.zeros((len(keep_arr), len(frames), f.shape[1]))
    _rebuild_kernel(np.ascontiguousarray(coef.real), np.ascontiguousarray(coef.imag),
                    lo.astype(np.int64), pos - lo,
                    np.ascontiguousarray(th[frames]), keep_arr, total, bands)
    return BandDecomposition(bands=bands, total=total, frames=frames, n_beats=n_beats)


def _phase_grid(f: np.ndarray, th: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """f (T, M) on _GRID points per whole beat of θ: a cubic spline in time through the
    frames, at the fractional frames where θ takes the grid's values. (Linear
    interpolation put a comb of bands above what the frame rate resolves, so that the
    bands it resolves did not add up to the tracked shapes: 10 % short in the rotation of
    a 30-Hz beat at 500 frames/s.)"""
    from scipy.interpolate import CubicSpline

    m0, m1 = int(np.ceil(th[0] / (2 * np.pi))), int(np.floor(th[-1] / (2 * np.pi)))
    n_beats = m1 - m0
    if n_beats < 3:
        raise AnalysisError(f"only {n_beats} whole beats: the band decomposition needs >= 3")
    grid = 2 * np.pi * (m0 + np.arange(n_beats * _GRID + 1) / _GRID)
    frames = np.interp(grid, th, np.arange(len(th), dtype=float))
    return CubicSpline(np.arange(len(th)), f, axis=0)(frames), grid, n_beats


def per_beat_bands(field_ts: np.ndarray, phase_rad: np.ndarray, *, n_max: int = 2
                   ) -> np.ndarray:
    """Fourier coefficients of a field over each whole beat of θ, band n = Re(a_n e^{inθ}).

    The beats are those of :func:`~flagella.analysis.beat_windows.beat_edges` on the same
    frames (θ from 2πm to 2π(m + 1)); the field is interpolated onto 64 points per beat.

    Parameters
    ----------
    field_ts : ndarray, shape (T, M)
    phase_rad : ndarray, shape (T,)
        Increasing beat phase, rad.
    n_max : int

    Returns
    -------
    ndarray, complex, shape (B, n_max + 1, M)
        a_n(s) per beat (one-sided for n ≥ 1; a_0 the beat mean).
    """
    fg, _, _ = _phase_grid(np.asarray(field_ts, dtype=float), _monotone(phase_rad))
    coef = np.fft.rfft(_windows(fg, 1), axis=2)[:, :, : n_max + 1] / _GRID  # (M, B, n+1)
    coef[:, :, 1:] *= 2.0
    return coef.transpose(1, 2, 0)


def junction_series_rad(points_um: np.ndarray | None,
                        tether_um: np.ndarray | None) -> np.ndarray | None:
    """Angle of the first tracked segment to the head axis (tether → first point), rad, per
    frame; None without positions or when the first point lies within :data:`MIN_ARM_UM`
    of the tether (no head axis).

    Its mean is the slow part's junction angle, which the model's ``junction_angle_rad``
    and static moment shape; the rotation about the tether depends on it, the kymograph
    does not.

    Parameters
    ----------
    points_um : ndarray, shape (T, N, 2), µm
        Resampled midline points (no NaN), head first.
    tether_um : ndarray, shape (2,), µm
    """
    if points_um is None or tether_um is None:
        return None
    pts = np.asarray(points_um, dtype=float)
    if pts.ndim != 3 or pts.shape[1] < 2 or not np.all(np.isfinite(pts)):
        return None
    psi, _, arm = tangent_angles(pts, np.asarray(tether_um, dtype=float))
    return psi[:, 0] if arm >= MIN_ARM_UM else None


def _windows(fg: np.ndarray, steps: int = _STEPS) -> np.ndarray:
    """One-period windows, ``steps`` per beat, contiguous in θ: (M, n_w, _GRID)."""
    return np.lib.stride_tricks.sliding_window_view(np.ascontiguousarray(fg.T), _GRID,
                                                    axis=1)[:, :: _GRID // steps]


def tangent_angles(points_um: np.ndarray, tether_um: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Segment angles relative to the body axis, the segment lengths and the head arm.

    Parameters
    ----------
    points_um : ndarray, shape (T, N, 2), µm
        Midline points (lab frame, head first, no NaN).
    tether_um : ndarray, shape (2,), µm

    Returns
    -------
    psi_rad : ndarray, shape (T, N − 1)
        Angle of segment j to the body axis (tether → first point), unwrapped, rad.
    seg_um : ndarray, shape (N − 1,)
        Median length of each segment, µm.
    arm_um : float
        Median distance of the first point from the tether, µm.
    """
    r = np.asarray(points_um, dtype=float) - np.asarray(tether_um, dtype=float)
    d = np.diff(r, axis=1)
    arm = float(np.median(np.linalg.norm(r[:, 0], axis=1)))
    # the body axis: tether → first point (as the torque balance), or the first segment
    # when the midline starts at the tether (a simulated filament)
    axis = r[:, 0] if arm >= MIN_ARM_UM else d[:, 0]
    u = axis[:, 0] - 1j * axis[:, 1]  # conj of the body axis: rotates it onto +x
    ang = np.unwrap(np.angle((d[..., 0] + 1j * d[..., 1]) * u[:, None]), axis=1)
    ang += (np.unwrap(ang[:, 0]) - ang[:, 0])[:, None]  # continuity in time
    return ang, np.median(np.linalg.norm(d, axis=2), axis=0), arm


def shapes_from_angle(psi_rad: np.ndarray, seg_um: np.ndarray, arm_um: float) -> np.ndarray:
    """Body-frame midlines from segment angles: first point at (arm, 0), tether at 0.

    Parameters
    ----------
    psi_rad : ndarray, shape (T, N − 1), rad
    seg_um : ndarray, shape (N − 1,), µm
    arm_um : float, µm

    Returns
    -------
    ndarray, shape (T, N, 2), µm
    """
    dx = np.cos(psi_rad) * seg_um
    dy = np.sin(psi_rad) * seg_um
    z = np.zeros((psi_rad.shape[0], 1))
    x = arm_um + np.concatenate([z, np.cumsum(dx, axis=1)], axis=1)
    y = np.concatenate([z, np.cumsum(dy, axis=1)], axis=1)
    return np.stack([x, y], axis=2)


@numba.njit(cache=True)
def _omega_kernel(psi, seg, arm, fps, xi_par, xi_perp, cw, out):  # pragma: no cover
    """Ω(t) (rad/s) of body-frame shapes from segment angles: the arithmetic of
    torque_balance_midlines(all_frames=True) (its centred velocities, weights ``cw`` of
    :func:`~flagella.theory.balance.stencil_table` per frame, np.gradient tangents,
    trapezoid weights) on r_0 = (arm, 0), r_{j+1} = r_j + seg_j (cos ψ_j, sin ψ_j);
    out[t − 1] for frames 1 … T − 2."""
    n_t, k = psi.shape
    n = k + 1
    rx = np.empty((n_t, n))
    ry = np.empty((n_t, n))
    for t in range(n_t):
        x = arm
        y = 0.0
        rx[t, 0] = x
        ry[t, 0] = y
        for j in range(k):
            x += seg[j] * np.cos(psi[t, j])
            y += seg[j] * np.sin(psi[t, j])
            rx[t, j + 1] = x
            ry[t, j + 1] = y
    w = np.empty(n)
    w[0] = 0.5 * seg[0]
    w[n - 1] = 0.5 * seg[k - 1]
    for j in range(1, n - 1):
        w[j] = 0.5 * (seg[j - 1] + seg[j])
    p = cw.shape[1]
    for t in range(1, n_t - 1):
        torque = 0.0
        drag = 0.0
        for j in range(n):
            jl = j - 1 if j > 0 else 0
            jh = j + 1 if j < n - 1 else n - 1
            tx = rx[t, jh] - rx[t, jl]
            ty = ry[t, jh] - ry[t, jl]
            nrm = np.hypot(tx, ty)
            tx /= nrm
            ty /= nrm
            vx = 0.0
            vy = 0.0
            for q in range(p):
                c = cw[t, q]
                if c != 0.0:
                    vx += c * (rx[t + q + 1, j] - rx[t - q - 1, j])
                    vy += c * (ry[t + q + 1, j] - ry[t - q - 1, j])
            vx *= fps
            vy *= fps
            px = rx[t, j]
            py = ry[t, j]
            vt = vx * tx + vy * ty
            fx = -xi_par * vt * tx - xi_perp * (vx - vt * tx)
            fy = -xi_par * vt * ty - xi_perp * (vy - vt * ty)
            torque += w[j] * (px * fy - py * fx)
            ut = -py * tx + px * ty
            gx = -xi_par * ut * tx - xi_perp * (-py - ut * tx)
            gy = -xi_par * ut * ty - xi_perp * (px - ut * ty)
            drag -= w[j] * (px * gy - py * gx)
        out[t - 1] = torque / drag


@numba.njit(cache=True)
def _rebuild_kernel(cr, ci, lo, wt, th, keep, total, bands):  # pragma: no cover - compiled
    """total[t, m] = Σ_n Re(a_n e^{inθ_t}), bands[k, t, m] the kept n; a_n = cr + i ci
    (n_w, n, M) interpolated linearly between windows lo[t] and lo[t] + 1 (weight wt[t])."""
    n_f = th.shape[0]
    n_b = cr.shape[1]
    m_cols = cr.shape[2]
    for t in range(n_f):
        a = lo[t]
        w1 = wt[t]
        w0 = 1.0 - w1
        for n in range(n_b):
            er = np.cos(n * th[t])
            ei = np.sin(n * th[t])
            for m in range(m_cols):
                total[t, m] += ((w0 * cr[a, n, m] + w1 * cr[a + 1, n, m]) * er
                                - (w0 * ci[a, n, m] + w1 * ci[a + 1, n, m]) * ei)
        for q in range(keep.shape[0]):
            n = keep[q]
            er = np.cos(n * th[t])
            ei = np.sin(n * th[t])
            for m in range(m_cols):
                bands[q, t, m] = ((w0 * cr[a, n, m] + w1 * cr[a + 1, n, m]) * er
                                  - (w0 * ci[a, n, m] + w1 * ci[a + 1, n, m]) * ei)


def omega_of_angles(psi_rad: np.ndarray, seg_um: np.ndarray, arm_um: float, *, fps: float,
                    drag: Drag = DEFAULT_DRAG) -> np.ndarray:
    """Instantaneous Ω(t) (Hz) of the shapes :func:`shapes_from_angle` builds (compiled).

    Equal to ``torque_balance_midlines(shapes_from_angle(psi, seg, arm), fps=fps,
    drag=drag, all_frames=True).omega_t_hz`` (its reference,
    ``tests/analysis/test_attribution.py``) for an arm ≥ 1 µm, without building the
    shapes; frames 1 … T − 2.

    Parameters
    ----------
    psi_rad : ndarray, shape (T, N − 1), rad
    seg_um : ndarray, shape (N − 1,), µm
    arm_um : float, µm
    fps : float, Hz
    drag : Drag
    """
    psi = np.ascontiguousarray(psi_rad, dtype=np.float64)
    out = np.empty(psi.shape[0] - 2)
    _omega_kernel(psi, np.ascontiguousarray(seg_um, dtype=np.float64), float(arm_um),
                  float(fps), float(drag.xi_par_nNs_per_um2), float(drag.xi_perp_nNs_per_um2),
                  stencil_table(psi.shape[0], EDGE_FRAMES), out)
    return out / (2 * np.pi)


@dataclass(frozen=True)
class RotationByHarmonic:
    """The rotation of shapes rebuilt from phase-locked bands.

    Attributes
    ----------
    rotation_hz : dict of str -> float
        Torque-balance rotation of each band set of :data:`BAND_SETS`, Hz, CCW positive,
        averaged over the recording's whole beats with the weights of the measured rotation
        (``window``, :mod:`~flagella.analysis.beat_windows`).
    ci95_hz : dict of str -> list of float
        95 % interval of each (Student-t over blocks of whole beats; it includes the slow
        modulation of the beat).
    variance_share : dict of str -> float
        Curvature variance of bands "0" … "3", "4+" (4 to the highest band the frame rate
        resolves, ⌊frames per beat / 2⌋; white tracking noise lies mostly here) and
        "residual" (higher bands of the phase grid: the linear interpolation between
        frames), fractions of the total about the grand mean (Parseval over whole beats).
    slow_share, second_share : float or None
        Ω{0,1} / (Ω{0,1} + Ω{1,2}) and Ω{1,2} / (…): what the slow asymmetry and the second
        harmonic each contribute with the first harmonic; None when the two have opposite
        signs or vanish.
    n_beats : int
    n_max : int
        Highest band in "all": the highest the frame rate resolves.
    omega_t_hz : dict of str -> ndarray
        Instantaneous Ω(t) (Hz, every frame, NaN where the velocity stencil does not reach)
        of "0,1", "1,2", "0,1,2" and "all".
    window : BeatWindows
        The whole beats averaged over.
    sentence : str
        Which asymmetry turns this cell, in words.
    segments : list of dict
        The same split over consecutive stretches of the recording (:func:`segments_of`).
    """

    rotation_hz: dict
    ci95_hz: dict
    variance_share: dict
    slow_share: float | None
    second_share: float | None
    n_beats: int
    n_max: int
    sentence: str
    window: object = field(repr=False, default=None)
    omega_t_hz: dict = field(repr=False, default_factory=dict)
    segments: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """The ``summary.json`` entry."""
        return {
            "rotation_hz": dict(self.rotation_hz), "ci95_hz": dict(self.ci95_hz),
            "variance_share": dict(self.variance_share),
            "slow_share": self.slow_share, "second_harmonic_share": self.second_share,
            "n_beats": self.n_beats, "highest_band": self.n_max, "summary": self.sentence,
            "segments": [dict(g) for g in self.segments],
            "balance_on_tracked_shapes": "predicted_rotation_hz.balance_midlines (the same "
                                         "frames and weights as every band set here)",
            "definition": "torque balance (RFT) on shapes rebuilt from the bands of the "
                          "tangent angle locked to the beat phase (band n at n x phase; "
                          "band 0 the slow part with the junction angle); 'all' = every "
                          "band the frame rate resolves",
        }


def _per_beat(om: np.ndarray, th: np.ndarray) -> np.ndarray:
    """Mean of Ω(t) over each whole period, θ from 2π(m + ½) to 2π(m + 3/2).

    ``om`` and ``th`` on the same frames. The integral of Ω is the trapezoid rule, cut at
    the fractional frames where θ crosses the period boundaries (linear in between), so that
    the beat-frequency wobble of Ω(t), ~100 times its mean, averages out over each period
    (a sum over whole frames leaves up to half a frame of it per period).
    """
    idx = np.arange(len(th), dtype=float)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (om[1:] + om[:-1]))])
    first = int(np.ceil(th[0] / (2 * np.pi) - 0.5))
    last = int(np.floor(th[-1] / (2 * np.pi) - 0.5))
    if last - first < 1:
        return np.array([float(np.mean(om))])
    cross = np.interp(2 * np.pi * (np.arange(first, last + 1) + 0.5), th, idx)
    ic = np.interp(cross, idx, integral)
    return np.diff(ic) / np.diff(cross)


def _mean_ci(per_beat: np.ndarray, level: float = 0.95, centre: float | None = None
             ) -> tuple[float, list | None]:
    """Mean over beats and a Student-t interval over blocks of 4 beats (≥ 3 blocks), else
    over single beats; the interval about ``centre`` when given."""
    from scipy.special import stdtrit  # Student's t quantile

    mean = float(np.mean(per_beat)) if centre is None else float(centre)
    block = 4 if len(per_beat) >= 12 else 1
    nb = len(per_beat) // block
    if nb < 3:
        return mean, None
    means = per_beat[: nb * block].reshape(nb, block).mean(axis=1)
    h = float(stdtrit(nb - 1, 0.5 + level / 2) * np.std(means, ddof=1) / np.sqrt(nb))
    return mean, [mean - h, mean + h]


def _sets(n_max: int) -> dict[str, list[int]]:
    """Band indices (into the kept bands 0–3) of each set; "all" is the total."""
    out = {key: [int(b) for b in key.split(",")] for key in BAND_SETS if key != "all"}
    out["all"] = []
    return out


#: A band alone turns the cell when its balance is at least this fraction of "all".
ALONE_FRACTION = 0.1
#: Fewest beats of a segment of :func:`segments_of`.
SEGMENT_BEATS = 12
#: Difference of the slow share between two segments above which they are named as
#: different regimes.
REGIME_SHARE_CHANGE = 0.3


def _shares(rot: dict) -> tuple[float | None, float | None]:
    a, b = rot["0,1"], rot["1,2"]
    if a is None or b is None or not np.isfinite(a * b) or a * b <= 0:
        return None, None
    return a / (a + b), b / (a + b)


def _split_words(rot: dict, slow: float | None, second: float | None) -> str:
    a, b = rot["0,1"], rot["1,2"]
    if slow is None:
        return (f"the second harmonic with the first gives {b:+.3f} Hz and the slow part "
                f"(mean curvature and junction angle) with the first {a:+.3f} Hz, in "
                "opposite directions")
    parts = [(second, f"the second harmonic with the first gives {b:+.3f} Hz "
                      f"({100 * second:.0f} %)"),
             (slow, f"the slow part (mean curvature and junction angle) with the first "
                    f"{a:+.3f} Hz ({100 * slow:.0f} %)")]
    parts.sort(key=lambda p: -p[0])
    return f"{parts[0][1]}, {parts[1][1]}"


def _alone_words(rot: dict) -> str:
    c = rot["all"]
    alone = [n for n in ("0", "1", "2") if abs(rot[n]) >= ALONE_FRACTION * abs(c)]
    if not alone:
        big = max(abs(rot[n]) for n in ("0", "1", "2"))
        return f"no band turns it alone (each at most {big:.2g} Hz)"
    return "; ".join(f"band {n} alone gives {rot[n]:+.3f} Hz" for n in alone)


def _sentence(rot: dict, slow: float | None, second: float | None,
              segments: list | None = None) -> str:
    """The summary's sentence: the split of the rotation, by regime when it changes.

    It never says a band turns the cell unless that band alone does (:data:`ALONE_FRACTION`
    of the rotation): the first harmonic alone is mirror-symmetric and turns nothing.
    """
    head = f"This cell turns at {rot['all']:+.3f} Hz by the balance on its beat-locked shapes"
    regimes = _regimes(segments or [])
    if regimes:
        per = [f"in {g['start_s']:.1f}–{g['end_s']:.1f} s "
               + _split_words(g["rotation_hz"], g["slow_share"], g["second_harmonic_share"])
               for g in segments]
        return (f"{head}; the split changes over the recording: " + "; ".join(per)
                + f"; {_alone_words(rot)}")
    return f"{head}: {_split_words(rot, slow, second)}; {_alone_words(rot)}"


def _regimes(segments: list) -> bool:
    """Whether the segments' split differs (slow shares apart by REGIME_SHARE_CHANGE, or of
    different kinds: one of one sign, one of opposite signs)."""
    shares = [g["slow_share"] for g in segments]
    if len(shares) < 2:
        return False
    if any(v is None for v in shares):
        return not all(v is None for v in shares)
    return max(shares) - min(shares) > REGIME_SHARE_CHANGE


def segments_of(n_beats: int) -> list[tuple[int, int]]:
    """Consecutive stretches of at least SEGMENT_BEATS beats (at most 4): (first beat,
    beats) each; empty when fewer than two fit."""
    n_seg = min(4, n_beats // SEGMENT_BEATS)
    if n_seg < 2:
        return []
    edges = np.linspace(0, n_beats - 1, n_seg + 1).round().astype(int)
    return [(int(a), int(b - a)) for a, b in zip(edges[:-1], edges[1:], strict=True)]


def _segment_entries(om_t: dict, phase_rad, window, fps: float) -> list:
    from flagella.analysis.beat_windows import beat_windows, window_means

    out = []
    lo = int(np.floor(window.edges_frames[0]))
    hi = int(np.ceil(window.edges_frames[-1]))
    for first, n in segments_of(len(window.edges_frames) - 1):
        w = beat_windows(phase_rad, fps=fps, first_beats=np.array([first]), n_beats=n,
                         first_frame=lo, last_frame=hi)
        rot = {k: float(window_means(w, v)[0]) for k, v in om_t.items()}
        slow, second = _shares(rot)
        out.append({"start_s": float(w.span_s[0, 0]), "end_s": float(w.span_s[0, 1]),
                    "n_beats": n, "rotation_hz": rot, "slow_share": slow,
                    "second_harmonic_share": second})
    return out


def _band_omega(psi_b, seg, arm, fps, drag) -> np.ndarray:
    """Ω(t) (Hz) of the shapes of segment angles ψ on every frame (NaN at the first and
    the last)."""
    if arm >= MIN_ARM_UM:
        om = omega_of_angles(psi_b, seg, arm, fps=fps, drag=drag)
    else:  # the body axis is the first segment: the reference path
        om = torque_balance_midlines(shapes_from_angle(psi_b, seg, arm), fps=fps,
                                     drag=drag, all_frames=True).omega_t_hz
    full = np.full(psi_b.shape[0], np.nan)
    full[1:-1] = om
    return full


def rotation_by_harmonic(
    points_um: np.ndarray,
    curvature_per_um: np.ndarray,
    phase_rad: np.ndarray,
    *,
    fps: float,
    tether_um: np.ndarray,
    window,
    drag: Drag = DEFAULT_DRAG,
    level: float = 0.95,
) -> RotationByHarmonic:
    """Torque balance on shapes rebuilt from the phase-locked bands of the tangent angle.

    Parameters
    ----------
    points_um : ndarray, shape (T, N, 2), µm
        Tracked midline points (lab frame, head first, no NaN).
    curvature_per_um : ndarray, shape (T, M), 1/µm
        The curvature kymograph (for the variance shares).
    phase_rad : ndarray, shape (T,)
        Beat phase θ(t), rad (increasing).
    fps : float
        Frame rate, Hz.
    tether_um : ndarray, shape (2,), µm
    window : BeatWindows
        The recording's whole beats, the window of the measured rotation
        (:func:`~flagella.analysis.beat_windows.whole_recording`): every band set is
        averaged with its weights, so that "all" is comparable number for number with the
        balance on the tracked shapes and with the measured rotation.
    drag : Drag
    level : float
        Confidence level of the intervals.

    Raises
    ------
    AnalysisError
        Fewer than three whole beats, or a phase that does not increase.
    """
    from flagella.analysis.beat_windows import window_means

    th = _monotone(phase_rad)
    per_beat = 2 * np.pi * (len(th) - 1) / (th[-1] - th[0])  # frames per beat
    n_max = int(np.clip(per_beat // 2, 3, _GRID // 2 - 1))
    psi, seg, arm = tangent_angles(points_um, tether_um)
    dec = band_decomposition(psi, th, n_max=n_max)
    valid = slice(1, len(th) - 1)
    rot, ci, om_t = {}, {}, {}
    for key, bands in _sets(n_max).items():
        psi_b = dec.total if key == "all" else dec.bands[bands].sum(axis=0)
        om = _band_omega(psi_b, seg, arm, fps, drag)
        rot[key] = float(window_means(window, om)[0])
        _, ci[key] = _mean_ci(_per_beat(om[valid], th[valid]), level, centre=rot[key])
        if key in ("0,1", "1,2", "0,1,2", "all"):
            om_t[key] = om
    share = _variance_shares(curvature_per_um, th, n_max)
    slow, second = _shares(rot)
    segments = _segment_entries(om_t, th, window, fps)
    return RotationByHarmonic(
        rotation_hz=rot, ci95_hz=ci, variance_share=share,
        slow_share=slow, second_share=second, n_beats=len(window.edges_frames) - 1,
        n_max=n_max, sentence=_sentence(rot, slow, second, segments), window=window,
        omega_t_hz=om_t, segments=segments)


def _monotone(phase_rad: np.ndarray) -> np.ndarray:
    """The phase made strictly increasing by a running maximum plus a tiny ramp."""
    th = np.maximum.accumulate(np.asarray(phase_rad, dtype=float))
    return th + 1e-9 * np.arange(len(th))


def _variance_shares(c: np.ndarray, th: np.ndarray, n_res: int) -> dict:
    """Curvature variance of each band, fractions of the total about the grand mean.

    Parseval over the whole beats (each beat's mean square is Σ_n of its band powers),
    averaged over the beats: no rebuild needed.
    """
    fg, _, _ = _phase_grid(np.asarray(c, dtype=float), th)
    win = _windows(fg, 1)  # the whole beats, (M, n_beats, _GRID)
    mean = float(win.mean())
    coef = np.fft.rfft(win - mean, axis=2) / _GRID
    pw = np.abs(coef) ** 2
    pw[:, :, 1:] *= 2.0
    pw[:, :, -1] /= 2.0  # the Nyquist band is real
    band = pw.mean(axis=(0, 1))  # mean square of each band
    total = float(np.mean((win - mean) ** 2))
    out = {str(n): float(band[n] / total) for n in range(4)}
    out["4+"] = float(band[4 : n_res + 1].sum() / total)
    out["residual"] = float(band[n_res + 1 :].sum() / total)
    return out


def balance_of_curvature_bands(
    curvature_per_um: np.ndarray,
    s_um: np.ndarray,
    phase_rad: np.ndarray,
    *,
    fps: float,
    bands: tuple[int, ...] = (0, 1, 2),
    head_offset_um: float = 0.0,
    drag: Drag = DEFAULT_DRAG,
) -> float:
    """Torque-balance rotation (Hz) of shapes rebuilt from phase-locked bands of a
    curvature kymograph (no positions: the flagellum clamped along the body axis at its
    first point, ``head_offset_um`` from the tether; no junction angle).

    The tangent angle ψ(s) = ∫ C ds from the first column (trapezoid, segment midpoints)
    is decomposed as in :func:`rotation_by_harmonic`; the mean of Ω(t) over the whole
    beats (:func:`~flagella.analysis.beat_windows.whole_recording`).

    Parameters
    ----------
    curvature_per_um : ndarray, shape (T, M), 1/µm
    s_um : ndarray, shape (M,), µm
    phase_rad : ndarray, shape (T,)
        Beat phase, rad.
    fps : float, Hz
    bands : tuple of int
        Bands among 0–3.
    head_offset_um : float, µm
    drag : Drag
    """
    c = np.asarray(curvature_per_um, dtype=float)
    s = np.asarray(s_um, dtype=float)
    ds = np.diff(s)
    # angle of segment j (between columns j and j+1) from the first column's tangent
    mid = 0.5 * (c[:, 1:] + c[:, :-1]) * ds
    psi = np.concatenate([np.zeros((c.shape[0], 1)), np.cumsum(mid, axis=1)[:, :-1]], axis=1)
    psi = psi + 0.5 * mid
    th = _monotone(phase_rad)
    dec = band_decomposition(psi, th, n_max=max(bands), keep=tuple(bands))
    from flagella.analysis.beat_windows import whole_recording, window_means

    om = _band_omega(dec.bands.sum(axis=0), ds, float(head_offset_um), fps, drag)
    win = whole_recording(th, fps=fps, first_frame=1, last_frame=len(th) - 2)
    if win is None:
        raise AnalysisError("fewer than two whole beats: no balance of the bands")
    return float(window_means(win, om)[0])
