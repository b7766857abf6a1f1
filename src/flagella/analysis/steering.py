"""Steering over time: which change of the beat turns the cell? (issue 25)

The paper asks how a cell steers; its answer on average (which part of the beat turns the
cell) is :mod:`~flagella.analysis.attribution`. This module answers it over time: over
consecutive windows of whole beats (:mod:`~flagella.analysis.beat_windows`, about 0.25 s
each, shorter down to 3 beats until 12 windows fit) it compares the measured rotation per
beat, y_k = Ω_k / f_k, with candidate drivers averaged with the same weights:

- ``mean_curvature``: the flagellum-mean curvature C0(t), 1/µm;
- ``junction_angle``: the angle of the first tracked segment to the head axis, rad
  (positions and a tether);
- ``second_harmonic_amplitude``: C2(t), the r.m.s. over s of the second harmonic's
  amplitude (per beat, phase-locked), 1/µm;
- ``second_harmonic_intensity``: the paper's C2 sin(φ + φ0) at the reference arclength,
  φ0 fitted (then cross-validated between the halves of the recording);
- ``balance_slow``, ``balance_second``: the torque balance's rotation per beat of the
  shapes rebuilt from the bands {0, 1} and {1, 2} (the slow part, the second harmonic, each
  with the first harmonic);
- ``balance_shapes``: the torque balance's rotation per beat of the tracked shapes.

Each gets the statistics of :mod:`~flagella.analysis.steering_stats` (correlation and its
interval, surrogate p-value, partial correlation given the other primary drivers,
out-of-sample R²), and :func:`~flagella.analysis.steering_stats.verdict` names the driver.
The measured Ω(t) here is the one time-resolved rotation of the package: the report, the
summary (``steering.rotation_hz``) and the time-resolved fit all use it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.special import chdtrc  # chi-squared survival, as scipy.stats.chi2.sf

from flagella.analysis.beat_windows import (
    BeatWindows,
    beat_edges,
    beat_windows,
    steering_beats,
    window_means,
    window_noise_gain,
    window_rates,
    window_rates_hz,
)
from flagella.analysis.steering_stats import (
    PRIMARY,
    driver_stats,
    verdict,
)
from flagella.errors import AnalysisError

__all__ = ["DRIVER_LABELS", "Steering", "angle_jitter_rad", "steering_over_time"]

#: Words for each driver (report rows, figure legends).
DRIVER_LABELS = {
    "mean_curvature": "mean curvature C0(t)",
    "junction_angle": "junction angle",
    "second_harmonic_amplitude": "second-harmonic amplitude C2(t)",
    "second_harmonic_intensity": "second-harmonic intensity C2 sin(φ + φ0)",
    "balance_slow": "balance of the slow part with the first harmonic",
    "balance_second": "balance of the second harmonic with the first",
    "balance_shapes": "balance on the tracked shapes",
}
#: Largest median standard error of Ω_k (Hz) for which an Ω(t) that does not change
#: beyond its noise is called "none" rather than "undetermined": a modulation of 0.025 Hz,
#: a twentieth of the 0–0.5 Hz over which the paper's cells' Ω(t) varies, is then 2.5 s.e.
NONE_MAX_SE_HZ = 0.01
#: Placements of the windows (their first beats moved by j/PLACEMENTS of a window): the
#: verdict must not follow where the windows fall, an arbitrary choice.
PLACEMENTS = 3


@dataclass(frozen=True)
class Steering:
    """Steering over time of one recording (module docstring).

    Attributes
    ----------
    windows : BeatWindows
    rotation_hz, rotation_se_hz : ndarray, shape (K,)
        The measured Ω_k (Hz, counter-clockwise positive) and its standard error (the
        angle's jitter through the window's weights).
    response : ndarray, shape (K,)
        Ω_k / f_k, turns per beat.
    drivers : dict of str -> ndarray (K,)
        Each driver per window (complex for the intensity: C2 e^{iφ}).
    stats : dict of str -> DriverStats
    driver, reason : str
        The verdict.
    response_varies : bool or None
        Ω_k/f_k changes beyond its noise (χ² p < 0.05).
    chi2_p : float or None
    """

    windows: BeatWindows
    rotation_hz: np.ndarray
    rotation_se_hz: np.ndarray
    response: np.ndarray
    drivers: dict
    stats: dict
    driver: str
    reason: str
    response_varies: bool | None
    chi2_p: float | None
    notes: list = field(default_factory=list)
    placements: list = field(default_factory=list)
    response_name: str = "rotation_per_beat"

    @property
    def sentence(self) -> str:
        """The verdict in words, with its reason."""
        w = self.windows
        n = int(w.last_beat[0] - w.first_beat[0])
        head = {"mean_curvature": "Over time, the mean curvature (the slow part) steers it",
                "junction_angle": "Over time, the junction angle steers it",
                "second_harmonic": "Over time, the second harmonic steers it",
                "none": "Nothing steers it over time",
                "undetermined": "What steers it over time is not determined"}[self.driver]
        return (f"{head} ({w.n_windows} windows of {n} beats, "
                f"{float(np.median(w.duration_s)):.2f} s each): {self.reason}")

    def fitted_hz(self, name: str) -> np.ndarray:
        """The driver's least-squares fit to the response, as Ω (Hz) per window (a rotation
        per beat times the beat rate; for a path-curvature response, its fit in 1/µm)."""
        if self.response_name != "rotation_per_beat":
            return self.stats[name].fitted
        return self.stats[name].fitted * self.windows.beat_hz

    def to_dict(self) -> dict:
        """The ``summary.json`` ``steering`` block."""
        w = self.windows
        return {
            "driver": self.driver, "reason": self.reason, "summary": self.sentence,
            "n_windows": w.n_windows,
            "beats_per_window": int(w.last_beat[0] - w.first_beat[0]),
            "window_s": float(np.median(w.duration_s)),
            "time_s": w.time_s.tolist(), "rotation_hz": self.rotation_hz.tolist(),
            "rotation_se_hz": self.rotation_se_hz.tolist(),
            "rotation_sd_hz": float(np.std(self.rotation_hz)),
            "beat_hz": w.beat_hz.tolist(),
            "response": {"name": self.response_name, "values": _values(self.response)},
            "response_varies": self.response_varies, "response_varies_p_value": self.chi2_p,
            "drivers": {k: {"label": DRIVER_LABELS[k], **s.to_dict(),
                            "values": _values(self.drivers[k])}
                        for k, s in self.stats.items()},
            "notes": list(self.notes),
            "placements": [dict(p) for p in self.placements],
            "definition": (
                "windows of whole beats (beat phase), the same weights for every series; "
                "response: measured rotation per beat Omega_k/f_k (tethered) or the "
                "beat-averaged path's curvature (free swimmer); per driver: correlation of "
                "its least-squares fit with a Fisher-z interval on the independent windows, "
                "p-value against phase-randomised surrogates (fit redone), partial "
                "correlation given the other primary drivers, out-of-sample R^2 (fitted on "
                "one half, tested on the other, both ways)"),
        }


def _values(x: np.ndarray) -> list:
    """Per window: a number, [real, imaginary] of a complex driver, or [level, rate]."""
    x = np.asarray(x)
    if np.iscomplexobj(x):
        x = np.column_stack([x.real, x.imag])
    if x.ndim == 2:
        return [None if not np.all(np.isfinite(v)) else [float(u) for u in v] for v in x]
    return [None if not np.isfinite(v) else float(v) for v in x]


def angle_jitter_rad(angle_rad: np.ndarray, phase_rad: np.ndarray) -> float:
    """Standard deviation of the angle's jitter, rad.

    One beat apart (θ advanced by 2π, at the fractional frame where it is) the wobble locked
    to the beat cancels: d(t) = α(t') − α(t) = Ω P + j(t') − j(t). Its slow part (the
    rotation, which may change) is removed by a running mean over one beat; what is left
    has variance 2 var(j) (j taken white; the running mean of n frames removes 1/n of it).
    """
    a = np.asarray(angle_rad, dtype=float)
    th = np.maximum.accumulate(np.asarray(phase_rad, dtype=float))
    th = th + 1e-9 * np.arange(len(th))
    idx = np.arange(len(a), dtype=float)
    ok = th + 2 * np.pi <= th[-1]
    if ok.sum() < 8:
        return 0.0
    t2 = np.interp(th[ok] + 2 * np.pi, th, idx)
    d = np.interp(t2, idx, a) - a[ok]
    n = max(3, int(round(float(np.median(t2 - idx[ok])))))
    slow = np.convolve(d, np.ones(n) / n, mode="same")
    hp = (d - slow)[n:-n] if len(d) > 2 * n + 4 else d - d.mean()
    return float(np.sqrt(np.var(hp) / (2 * (1 - 1 / n))))


def _windows(phase_rad: np.ndarray, fps: float, beat_hz: float, shift_beats: int = 0
             ) -> BeatWindows | None:
    """The steering windows (:func:`~flagella.analysis.beat_windows.steering_beats`), their
    first beats moved ``shift_beats`` later (as many as still fit)."""
    n_t = len(phase_rad)
    lo, hi = 1, n_t - 2  # the frames the balances' Ω(t) reach
    n_b = len(beat_edges(phase_rad, first_frame=lo, last_frame=hi)) - 1
    plan = steering_beats(n_b, beat_hz=beat_hz)
    if plan is None:
        return None
    first, n = plan
    first = first + shift_beats
    first = first[first + n <= n_b - 1]
    if len(first) == 0:
        return None
    return beat_windows(phase_rad, fps=fps, first_beats=first, n_beats=n, first_frame=lo,
                        last_frame=hi)


def _placement_spread_hz(w: BeatWindows, phase_rad: np.ndarray, angle_rad: np.ndarray,
                         om: np.ndarray) -> np.ndarray:
    """Per window, the s.d. of Ω_k over beat boundaries moved by ¼, ½, ¾ of a beat (the
    windows moved with them, as many as fit): what the placement of the windows, an
    arbitrary choice, does to Ω_k (a wobble not locked to the beat, errors of the phase)."""
    fps = w.fps
    n = int(w.last_beat[0] - w.first_beat[0])
    lo, hi = 1, len(phase_rad) - 2
    runs = [om]
    for off in (0.25, 0.5, 0.75):
        b = len(beat_edges(phase_rad, first_frame=lo, last_frame=hi, offset_beats=off)) - 1
        first = w.first_beat[w.first_beat + n <= b - 1]
        if len(first) == 0:
            continue
        ws = beat_windows(phase_rad, fps=fps, first_beats=first, n_beats=n, first_frame=lo,
                          last_frame=hi, offset_beats=off)
        r = np.full(len(om), np.nan)
        r[: len(first)] = window_rates_hz(ws, angle_rad)
        runs.append(r)
    return np.nanstd(np.stack(runs), axis=0)


def _intensity(bands: np.ndarray, windows: BeatWindows, j_ref: int, k_per_um: float,
               s_ref_um: float) -> tuple[np.ndarray, np.ndarray]:
    """Per window: z = C2 e^{iφ} at the reference column (φ in the paper's convention,
    φ = 2 arg a1 − arg a2 + k s0) and the r.m.s. over s of |a2|, from per-beat bands
    (B, 3, M); beats weighted as the frames are (½ for the two boundary beats)."""
    a1, a2 = bands[:, 1, :], bands[:, 2, :]
    q = a2[:, j_ref] * np.conj(a1[:, j_ref]) ** 2 / np.maximum(np.abs(a1[:, j_ref]) ** 2,
                                                                  1e-300)
    amp2 = np.mean(np.abs(a2) ** 2, axis=1)
    z, amp = [], []
    for j, last in zip(windows.first_beat, windows.last_beat, strict=True):
        u = np.ones(last - j + 1)
        u[[0, -1]] = 0.5
        u /= u.sum()
        z.append(np.conj(np.dot(u, q[j:last + 1])) * np.exp(1j * k_per_um * s_ref_um))
        amp.append(np.sqrt(np.dot(u, amp2[j:last + 1])))
    return np.array(z), np.array(amp)


def steering_over_time(
    *,
    curvature_per_um: np.ndarray,
    s_um: np.ndarray,
    phase_rad: np.ndarray,
    fps: float,
    beat_hz: float,
    reference_column: int,
    k_per_um: float,
    angle_rad: np.ndarray,
    harmonic_curvature_per_um: np.ndarray | None = None,
    junction_rad: np.ndarray | None = None,
    balance_omega_hz: dict | None = None,
    path_um: np.ndarray | None = None,
    seed: int = 0,
) -> Steering | None:
    """Steering over time (module docstring); None when fewer than one window fits.

    Parameters
    ----------
    curvature_per_um : ndarray, shape (T, M), 1/µm
    s_um : ndarray, shape (M,), µm
    phase_rad : ndarray, shape (T,)
        Beat phase, rad.
    fps, beat_hz : float
        Frame rate and mean beat rate, Hz.
    reference_column : int
        Column of the reference arclength (the paper's intensity).
    k_per_um : float
        The fundamental's wavenumber, rad/µm (φ's convention).
    angle_rad : ndarray, shape (T,)
        The measured rotation angle α(t), rad.
    harmonic_curvature_per_um : ndarray, shape (T, M), optional
        The curvature the harmonics are measured on (the analysis' smoothed curvature, see
        :mod:`flagella.analysis.harmonics`); default ``curvature_per_um``.
    junction_rad : ndarray, shape (T,), optional
    balance_omega_hz : dict of str -> ndarray (T,), optional
        Ω(t) (Hz, NaN where undefined) of the balances: ``balance_shapes``,
        ``balance_slow``, ``balance_second``.
    path_um : ndarray, shape (T, 2 or 3), optional
        A free swimmer's beat-averaged head path, µm: the response is then its curvature
        per window (1/µm) and ``angle_rad`` the body axis' angle in the lab.
    seed : int
        Of the surrogates.
    """
    from flagella.analysis.attribution import per_beat_bands

    c = np.asarray(curvature_per_um, dtype=float)
    lo, hi = 1, c.shape[0] - 2
    try:
        ch = c if harmonic_curvature_per_um is None else np.asarray(harmonic_curvature_per_um)
        bands = per_beat_bands(ch[lo:hi + 1], np.asarray(phase_rad)[lo:hi + 1], n_max=2)
    except AnalysisError:
        return None
    inp = _Inputs(c0_t=c.mean(axis=1), junction=junction_rad,
                  balances=dict(balance_omega_hz or {}), bands=bands,
                  angle=np.asarray(angle_rad, dtype=float),
                  phase=np.asarray(phase_rad, dtype=float), fps=float(fps),
                  ref=int(reference_column), k=float(k_per_um),
                  s_ref=float(s_um[reference_column]),
                  path=None if path_um is None else np.asarray(path_um, dtype=float))
    w0 = _windows(inp.phase, fps, beat_hz)
    if w0 is None:
        return None
    n = int(w0.last_beat[0] - w0.first_beat[0])
    shifts = sorted({int(round(j * n / PLACEMENTS)) for j in range(PLACEMENTS)})
    runs = [_placement(inp, w0, seed)]
    for sh in shifts[1:]:
        w = _windows(inp.phase, fps, beat_hz, shift_beats=sh)
        if w is not None:
            runs.append(_placement(inp, w, seed))
    first = runs[0]
    found = [r.driver for r in runs]
    placements = [{"shift_beats": sh, "n_windows": r.windows.n_windows, "driver": r.driver,
                   "reason": r.reason} for sh, r in zip(shifts, runs, strict=False)]
    if len(set(found)) > 1:
        return replace(first, driver="undetermined", placements=placements,
                       reason=("the verdict depends on where the windows fall (windows moved "
                               "by " + ", ".join(f"{p['shift_beats']} beats: "
                                                 f"{p['driver'].replace('_', ' ')}"
                                                 for p in placements)
                               + "): the recording does not decide it"))
    return replace(first, placements=placements)


@dataclass(frozen=True)
class _Inputs:
    """What every placement of the windows reads (frames of the recording)."""

    c0_t: np.ndarray
    junction: np.ndarray | None
    balances: dict
    bands: np.ndarray
    angle: np.ndarray
    phase: np.ndarray
    fps: float
    ref: int
    k: float
    s_ref: float
    path: np.ndarray | None = None


def _path_curvature(w: BeatWindows, path_um: np.ndarray, turn_se_hz: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Curvature of the beat-averaged path per window, 1/µm (signed in its x-y frame): the
    window's mean turning rate of the path's heading over its mean speed, and its standard
    error from the body's turning rate's."""
    p = np.asarray(path_um, dtype=float)[:, :2]
    v = np.gradient(p, axis=0) * w.fps
    heading = np.full(len(p), np.nan)
    ok = np.isfinite(v).all(axis=1)
    heading[ok] = np.unwrap(np.arctan2(v[ok, 1], v[ok, 0]))
    speed = window_means(w, np.hypot(v[:, 0], v[:, 1]))
    return (2 * np.pi * window_rates_hz(w, heading) / speed,
            2 * np.pi * turn_se_hz / speed)


def _placement(inp: _Inputs, w: BeatWindows, seed: int) -> Steering:
    """The statistics and the verdict on one set of windows."""
    om = window_rates_hz(w, inp.angle)
    se = np.hypot(window_noise_gain(w) * angle_jitter_rad(inp.angle, inp.phase),
                  _placement_spread_hz(w, inp.phase, inp.angle, om))
    if inp.path is None:
        y, se_y, word = om / w.beat_hz, se / w.beat_hz, "the rotation"
    else:
        (y, se_y), word = _path_curvature(w, inp.path, se), "the path curvature"
    z, amp = _intensity(inp.bands, w, inp.ref, inp.k, inp.s_ref)
    # the slow shape turns the cell also while it changes (a torque-free cell counter-
    # rotates as its flagellum bends): its drivers are its level and its rate of change
    drivers = {"mean_curvature": np.column_stack([window_means(w, inp.c0_t),
                                                  window_rates(w, inp.c0_t)]),
               "second_harmonic_amplitude": amp, "second_harmonic_intensity": z}
    if inp.junction is not None:
        drivers["junction_angle"] = np.column_stack([window_means(w, inp.junction),
                                                     window_rates(w, inp.junction)])
    for key, series in inp.balances.items():
        drivers[key] = window_means(w, series) / w.beat_hz
    stats = {}
    for i, (key, x) in enumerate(drivers.items()):
        others = {k: v for k, v in drivers.items() if k in PRIMARY and k != key
                  and PRIMARY[k] != PRIMARY.get(key)}
        stats[key] = driver_stats(y, x, others=others, seed=seed + i)
    varies, p_chi2 = _varies(y, se_y)
    ok = bool(np.median(se) <= NONE_MAX_SE_HZ)
    v = verdict(stats, n_windows=int(np.isfinite(y).sum()), response_varies=varies,
                response_noise_ok=ok, labels=DRIVER_LABELS, response_word=word)
    return Steering(windows=w, rotation_hz=om, rotation_se_hz=se, response=y,
                    drivers=drivers, stats=stats, driver=v.driver, reason=v.reason,
                    response_varies=varies, chi2_p=p_chi2,
                    response_name=("rotation_per_beat" if inp.path is None
                                   else "path_curvature_per_um"))


def _varies(y: np.ndarray, se: np.ndarray) -> tuple[bool | None, float | None]:
    """χ² of y about its mean against its standard errors: (p < 0.05, p)."""
    ok = np.isfinite(y) & np.isfinite(se) & (se > 0)
    if ok.sum() < 3:
        return None, None
    x2 = float(np.sum(((y[ok] - y[ok].mean()) / se[ok]) ** 2))
    p = float(chdtrc(ok.sum() - 1, x2))
    return bool(p < 0.05), p

