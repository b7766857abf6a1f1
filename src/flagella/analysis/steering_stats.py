"""The statistics of steering over time: does a driver follow the response? (issue 25)

Given a response y_k (the rotation per beat of a tethered cell, or the path curvature of a
free swimmer) and candidate drivers x_k over K windows (:mod:`~flagella.analysis.beat_windows`),
each driver is a design of one column (a scalar series) or two (a complex series z = C2 e^{iφ},
whose fit a + b Re z + c Im z is A C2 sin(φ + φ0) with φ0 fitted). For each driver:

- ``r``: the correlation of y with the driver's least-squares fit (signed by the slope for
  one column; the multiple correlation, ≥ 0, for two), with a Fisher-z interval on the
  number of independent windows n_eff = K (1 − ρ_y ρ_x)/(1 + ρ_y ρ_x) (Bartlett; ρ the
  lag-one autocorrelations, n_eff in [3, K]);
- ``p_value``: the fraction of surrogate drivers that fit y as well (R² at least the
  observed), the surrogates keeping the driver's autocorrelation (Fourier phase
  randomisation of the series; a complex series keeps its complex spectrum's moduli), the
  fit redone for each (so φ0 is re-fitted: a free phase is not a free correlation);
- ``partial_r``: the correlation of y with the driver after both are regressed on the
  other primary drivers (:data:`PRIMARY`), with its own surrogate p-value (``partial_p``);
- ``r2_out_of_sample``: fitted on one half of the windows, R² on the other half (about
  that half's own mean, so a level that moves between the halves is not credited), both
  ways and averaged: a φ0 that moves between the halves predicts nothing;
- ``q2_blocked``: the cross-validated R² of four contiguous blocks of windows, each
  predicted by the fit to the other three (the prediction errors pooled over the total
  variance): out of sample like the halves, but without asking a fit to extrapolate to a
  range of the driver that half of the recording never reached (a phase that drifts by
  1.5 rad over the recording). A driver *explains* the response when it is significant
  against the surrogates and ``q2_blocked`` > 0.

The verdict (:func:`verdict`) names which of the primary drivers steers, ``none`` or
``undetermined``, with the reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["ALPHA", "BALANCE_CLASS", "DriverStats", "MIN_WINDOWS", "PRIMARY", "SteeringVerdict",
           "driver_stats", "phase_surrogates", "verdict"]

#: The measured drivers a verdict chooses among: key -> verdict name. The second harmonic
#: is named when its amplitude or its intensity C2 sin(φ + φ0) explains the response.
PRIMARY = {"mean_curvature": "mean_curvature", "junction_angle": "junction_angle",
           "second_harmonic_intensity": "second_harmonic",
           "second_harmonic_amplitude": "second_harmonic"}
#: The band balances and what they stand for: the balance of the bands {1, 2} for the
#: second harmonic, of {0, 1} for the slow part (the mean shape: its curvature along s and
#: the junction angle together, which it cannot tell apart).
BALANCE_CLASS = {"balance_second": "second_harmonic", "balance_slow": "slow part"}
#: Fewest windows with a response and every primary driver for a verdict.
MIN_WINDOWS = 6
#: Significance level of the surrogate tests.
ALPHA = 0.05
#: Surrogates per test.
N_SURROGATES = 199


@dataclass(frozen=True)
class DriverStats:
    """How one driver follows the response over the windows (module docstring)."""

    r: float | None
    ci95: list | None
    p_value: float | None
    partial_r: float | None
    partial_p: float | None
    partial_given: list
    r2_out_of_sample: float | None
    r2_halves: list
    n_windows: int
    n_independent: float
    fitted: np.ndarray = field(repr=False)
    phi0_rad: float | None = None
    phi0_halves_rad: list | None = None
    level_slope: float | None = None
    q2_blocked: float | None = None

    @property
    def explains(self) -> bool:
        """Significant against the surrogates and predictive out of sample (blocked
        cross-validation)."""
        return (self.p_value is not None and self.p_value < ALPHA
                and self.q2_blocked is not None and self.q2_blocked > 0)

    def to_dict(self) -> dict:
        return {"r": self.r, "r_ci95": self.ci95, "p_value": self.p_value,
                "partial_r": self.partial_r, "partial_p_value": self.partial_p,
                "partial_given": list(self.partial_given),
                "r2_out_of_sample": self.r2_out_of_sample,
                "r2_out_of_sample_halves": list(self.r2_halves),
                "q2_blocked": self.q2_blocked,
                "n_windows": self.n_windows, "n_independent": self.n_independent,
                "phi0_rad": self.phi0_rad, "phi0_halves_rad": self.phi0_halves_rad,
                "level_slope": self.level_slope,
                "explains": self.explains}


def _design(x: np.ndarray) -> np.ndarray:
    """Columns of a driver: (K,) real -> (K, 1); (K,) complex -> (K, 2) Re, Im; (K, q) as
    it is (e.g. a level and its rate of change)."""
    x = np.asarray(x)
    if np.iscomplexobj(x):
        return np.column_stack([x.real, x.imag])
    return x.reshape(len(x), -1).astype(float)


def _fit(y: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least squares y ≈ [1, cols] β: (β, fitted)."""
    a = np.column_stack([np.ones(len(y)), cols])
    beta = np.linalg.lstsq(a, y, rcond=None)[0]
    return beta, a @ beta


def _r2(y: np.ndarray, fitted: np.ndarray) -> float:
    ss = float(np.sum((y - y.mean()) ** 2))
    return 1.0 - float(np.sum((y - fitted) ** 2)) / ss if ss > 0 else 0.0


def _lag1(x: np.ndarray) -> float:
    x = np.asarray(x, dtype=float) - np.mean(x)
    d = float(np.dot(x, x))
    return float(np.dot(x[1:], x[:-1]) / d) if d > 0 and len(x) > 2 else 0.0


def _n_eff(y: np.ndarray, fitted: np.ndarray) -> float:
    k = len(y)
    rho = _lag1(y) * _lag1(fitted)
    return float(np.clip(k * (1 - rho) / (1 + rho), 3.0, k))


def _fisher_ci(r: float, n_eff: float) -> list | None:
    if n_eff <= 3:
        return None
    z, h = math.atanh(float(np.clip(r, -0.999999, 0.999999))), 1.96 / math.sqrt(n_eff - 3)
    return [math.tanh(z - h), math.tanh(z + h)]


def phase_surrogates(cols: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` surrogates of a design (K, q) that keep each column's power spectrum (so its
    autocorrelation), the columns' cross-spectra and means: the same random Fourier phases
    for every column (Hermitian symmetry kept). Shape (n, K, q)."""
    x = np.asarray(cols, dtype=float)
    k = x.shape[0]
    mean = x.mean(axis=0)
    spec = np.fft.rfft(x - mean, axis=0)  # (F, q)
    ph = np.exp(2j * np.pi * rng.random((n, spec.shape[0])))
    ph[:, 0] = 1.0
    if k % 2 == 0:
        ph[:, -1] = np.sign(np.cos(2 * np.pi * rng.random(n)))  # the Nyquist term stays real
    return np.fft.irfft(spec[None, :, :] * ph[:, :, None], n=k, axis=1) + mean


def _batch_r2(y: np.ndarray, cols: np.ndarray, *, intercept: bool = True) -> np.ndarray:
    """R² of y on each design of ``cols`` (N, K, q) at once (with an intercept)."""
    n, k, _ = cols.shape
    a = np.concatenate([np.ones((n, k, 1)), cols], axis=2) if intercept else cols
    ata = np.einsum("nki,nkj->nij", a, a)
    aty = np.einsum("nki,k->ni", a, y)
    beta = np.linalg.solve(ata + 1e-300 * np.eye(a.shape[2]), aty[..., None])[..., 0]
    fitted = np.einsum("nki,ni->nk", a, beta)
    yc = y - y.mean() if intercept else y
    ss = float(np.sum(yc ** 2))
    if ss <= 0:
        return np.zeros(n)
    return 1.0 - np.sum((y[None, :] - fitted) ** 2, axis=1) / ss


def _residual(v: np.ndarray, others: np.ndarray | None) -> np.ndarray:
    if others is None or others.shape[1] == 0:
        return v - v.mean(axis=0)
    a = np.column_stack([np.ones(len(v)), others])
    return v - a @ np.linalg.lstsq(a, v, rcond=None)[0]


def _partial_r2(y_res: np.ndarray, cols: np.ndarray, others: np.ndarray | None) -> float:
    x_res = _residual(cols, others)
    beta = np.linalg.lstsq(x_res, y_res, rcond=None)[0]
    return _r2(y_res, x_res @ beta)


def _halves(y: np.ndarray, cols: np.ndarray, is_phase: bool) -> tuple[list, list]:
    """Out-of-sample R² fitted on one half and tested on the other (both ways), and the
    fitted coefficients' φ0 for a two-column driver."""
    k = len(y)
    h = k // 2
    parts = [(slice(0, h), slice(h, k)), (slice(h, k), slice(0, h))]
    r2, phis = [], []
    for tr, te in parts:
        beta, _ = _fit(y[tr], cols[tr])
        pred = np.column_stack([np.ones(te.stop - te.start), cols[te]]) @ beta
        yt = y[te]
        ss = float(np.sum((yt - yt.mean()) ** 2))
        r2.append(1.0 - float(np.sum((yt - pred) ** 2)) / ss if ss > 0 else None)
        if is_phase:
            phis.append(float(_phi0(beta)))
    return r2, phis


def _blocked_q2(y: np.ndarray, cols: np.ndarray, folds: int = 4) -> float | None:
    """Cross-validated R² over ``folds`` contiguous blocks (module docstring)."""
    k = len(y)
    edges = np.linspace(0, k, folds + 1).round().astype(int)
    press = 0.0
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        train = np.r_[0:a, b:k]
        if len(train) < cols.shape[1] + 2 or b <= a:
            return None
        beta, _ = _fit(y[train], cols[train])
        pred = np.column_stack([np.ones(b - a), cols[a:b]]) @ beta
        press += float(np.sum((y[a:b] - pred) ** 2))
    ss = float(np.sum((y - y.mean()) ** 2))
    return 1.0 - press / ss if ss > 0 else None


def _phi0(beta: np.ndarray) -> float:
    """φ0 of a + b C2 cos φ + c C2 sin φ = a + A C2 sin(φ + φ0), A ≥ 0: b = A sin φ0,
    c = A cos φ0."""
    return float(np.arctan2(beta[1], beta[2]))


def driver_stats(y: np.ndarray, x: np.ndarray, *, others: dict | None = None,
                 n_surrogates: int = N_SURROGATES, seed: int = 0) -> DriverStats:
    """The statistics of one driver (module docstring) on the windows where all are finite.

    Parameters
    ----------
    y : ndarray, shape (K,)
        The response.
    x : ndarray, shape (K,), real or complex
        The driver.
    others : dict of str -> ndarray (K,), optional
        The other primary drivers, for the partial correlation.
    n_surrogates : int
    seed : int
    """
    y = np.asarray(y, dtype=float)
    is_phase = np.iscomplexobj(np.asarray(x))
    x = _design(x)
    others = {k: _design(v) for k, v in (others or {}).items()}
    ok = np.isfinite(y) & np.all(np.isfinite(x), axis=1)
    for v in others.values():
        ok &= np.all(np.isfinite(v), axis=1)
    k = int(ok.sum())
    empty = DriverStats(r=None, ci95=None, p_value=None, partial_r=None, partial_p=None,
                        partial_given=sorted(others), r2_out_of_sample=None, r2_halves=[],
                        n_windows=k, n_independent=0.0, fitted=np.full(len(y), np.nan))
    cols = x[ok]
    yk = y[ok]
    if k < 4 or np.std(yk) == 0 or np.any(np.std(cols, axis=0) == 0):
        return empty
    beta, fitted = _fit(yk, cols)
    r2 = _r2(yk, fitted)
    r = math.sqrt(max(r2, 0.0)) * (float(np.sign(beta[1])) if cols.shape[1] == 1 else 1.0)
    n_eff = _n_eff(yk, fitted)
    rng = np.random.default_rng(seed)
    sur = phase_surrogates(cols, n_surrogates, rng)
    r2_s = _batch_r2(yk, sur)
    p = float((1 + np.sum(r2_s >= r2 - 1e-12)) / (1 + n_surrogates))
    oth = np.column_stack([v[ok] for v in others.values()]) if others else None
    pr = pp = None
    if oth is not None and k - 1 - oth.shape[1] - cols.shape[1] >= 4:
        y_res = _residual(yk, oth)
        pr2 = _partial_r2(y_res, cols, oth)
        x_res = _residual(cols, oth)
        b = np.linalg.lstsq(x_res, y_res, rcond=None)[0]
        pr = math.sqrt(max(pr2, 0.0)) * (float(np.sign(b[0])) if cols.shape[1] == 1 else 1.0)
        a = np.column_stack([np.ones(k), oth])
        proj = np.eye(k) - a @ np.linalg.pinv(a)
        pr2_s = _batch_r2(y_res, np.einsum("ij,njq->niq", proj, sur), intercept=False)
        pp = float((1 + np.sum(pr2_s >= pr2 - 1e-12)) / (1 + n_surrogates))
    r2h, phis = _halves(yk, cols, is_phase) if k >= 6 else ([], [])
    oos = (float(np.mean(r2h)) if r2h and all(v is not None for v in r2h) else None)
    full = np.full(len(y), np.nan)
    full[ok] = fitted
    return DriverStats(
        r=r, ci95=_fisher_ci(r, n_eff), p_value=p, partial_r=pr, partial_p=pp,
        partial_given=sorted(others), r2_out_of_sample=oos,
        r2_halves=[None if v is None else float(v) for v in r2h], n_windows=k,
        n_independent=n_eff, fitted=full,
        phi0_rad=_phi0(beta) if is_phase else None, level_slope=float(beta[1]),
        q2_blocked=_blocked_q2(yk, cols) if k >= 8 else None,
        phi0_halves_rad=phis or None)


@dataclass(frozen=True)
class SteeringVerdict:
    """``driver`` ∈ {mean_curvature, junction_angle, second_harmonic, none, undetermined}."""

    driver: str
    reason: str


def verdict(stats: dict, *, n_windows: int, response_varies: bool | None,
            response_noise_ok: bool, response_word: str = "the rotation",
            labels: dict | None = None) -> SteeringVerdict:
    """Which driver steers: ``mean_curvature``, ``junction_angle``, ``second_harmonic``,
    ``none`` or ``undetermined``, with the reason.

    1. Fewer than :data:`MIN_WINDOWS` windows: undetermined.
    2. A response that does not change beyond its noise: none (undetermined when that
       noise would hide a modulation, ``response_noise_ok`` false, or with fewer than
       2 × MIN_WINDOWS windows, too short to have seen one).
    3. The classes of the :data:`PRIMARY` drivers that explain it (significant against the
       surrogates and predictive out of sample): one class is the verdict; several, the one
       that stays significant given the others (partial correlation); else the one whose
       band balance alone follows the response (the torque balance of the bands {1, 2} for
       the second harmonic, of {0, 1} for the one slow class among them); else
       undetermined.
    4. No primary driver explains it, but one band balance of :data:`BALANCE_CLASS` does and
       the other does not: the second harmonic when it is the {1, 2} balance; undetermined
       when it is the slow part's (its curvature and the junction angle together).
    5. Otherwise none when the response changes and there are 2 × MIN_WINDOWS windows (it
       changes but follows nothing), else undetermined.

    Parameters
    ----------
    stats : dict of str -> DriverStats
    n_windows : int
        Windows with a finite response.
    response_varies : bool or None
        Whether the response varies over the windows beyond its measurement noise
        (χ² test); None when its noise is unknown.
    response_noise_ok : bool
        Whether the response's noise is small enough that a steering modulation would be
        seen (see the caller).
    labels : dict of str -> str, optional
        Words for the drivers in the reason.
    """
    labels = labels or {}
    prim = {k: s for k, s in stats.items() if k in PRIMARY and s.r is not None}
    if n_windows < MIN_WINDOWS or not prim:
        return SteeringVerdict("undetermined",
                               f"only {n_windows} windows of whole beats (a verdict needs "
                               f">= {MIN_WINDOWS})")
    if response_varies is False:
        if response_noise_ok and n_windows >= 2 * MIN_WINDOWS:
            return SteeringVerdict("none", f"{response_word} does not change over the "
                                           "recording beyond its measurement noise: nothing "
                                           "steers it over time")
        why = ("that noise would hide a steering modulation" if not response_noise_ok else
               f"{n_windows} windows are too few to have seen one (>= {2 * MIN_WINDOWS})")
        return SteeringVerdict("undetermined", f"{response_word} does not change beyond its "
                                               f"noise, but {why}")
    explaining = {k: s for k, s in prim.items() if s.explains}
    classes = sorted({PRIMARY[k] for k in explaining})
    if len(classes) == 1:
        return SteeringVerdict(classes[0], _why(classes[0], explaining, labels))
    if len(classes) > 1:
        keep = [c for c in classes
                if any(PRIMARY[k] == c and s.partial_p is not None and s.partial_p < ALPHA
                       for k, s in explaining.items())]
        if len(keep) == 1:
            return SteeringVerdict(keep[0], _why(keep[0], explaining, labels)
                                   + "; it stays significant given the others, they do not "
                                     "given it")
        by_balance = _balance_arbiter(stats, classes)
        if by_balance is not None:
            return SteeringVerdict(by_balance, _why(by_balance, explaining, labels)
                                   + "; " + " and ".join(c.replace("_", " ") for c in classes)
                                   + " move together, and of the torque balances only that of "
                                   + ("the second harmonic" if by_balance == "second_harmonic"
                                      else "the slow part") + " follows it")
        names = " and ".join(c.replace("_", " ") for c in classes)
        return SteeringVerdict("undetermined", f"{names} both follow {response_word} and "
                                               "neither adds to the other (partial "
                                               "correlations): they move together")
    bal = {k: s for k, s in stats.items() if k in BALANCE_CLASS and s.r is not None}
    bal_ex = [k for k, s in bal.items() if s.explains]
    if len(bal_ex) == 1 and len(bal) == 2:
        k = bal_ex[0]
        words = _why(k, {k: bal[k]}, labels, classes_of={k: k})
        if BALANCE_CLASS[k] == "second_harmonic":
            return SteeringVerdict("second_harmonic", words + ", and the slow part's does not "
                                                           "(no single measured driver does)")
        return SteeringVerdict("undetermined", words + ": the slow part (mean shape) steers, "
                                                       "but neither its mean curvature nor "
                                                       "the junction angle alone follows "
                                                       f"{response_word}")
    if response_varies and n_windows >= 2 * MIN_WINDOWS:
        return SteeringVerdict("none", f"{response_word} changes over time but follows "
                                       "none of the drivers (surrogate test and "
                                       "out-of-sample prediction)")
    return SteeringVerdict("undetermined", "no driver is significant against the "
                                           "surrogates and predicts out of sample: the "
                                           "recording is too short or noisy to tell")


def _balance_arbiter(stats: dict, classes: list) -> str | None:
    """When measured drivers of several classes move together: the class whose band
    balance explains the response while the other balance does not (the physics decides
    what the correlations cannot), or None."""
    bal = {k: s for k, s in stats.items() if k in BALANCE_CLASS and s.r is not None}
    if len(bal) != 2:
        return None
    ex = [BALANCE_CLASS[k] for k, s in bal.items() if s.explains]
    if len(ex) != 1:
        return None
    if ex[0] == "second_harmonic":
        return "second_harmonic" if "second_harmonic" in classes else None
    slow = [c for c in classes if c in ("mean_curvature", "junction_angle")]
    return slow[0] if len(slow) == 1 else None


def _why(name: str, explaining: dict, labels: dict, classes_of: dict | None = None) -> str:
    cls = classes_of or PRIMARY
    k, s = max(((k, s) for k, s in explaining.items() if cls[k] == name),
               key=lambda ks: ks[1].q2_blocked)
    word = labels.get(k, k.replace("_", " "))
    halves = ("" if s.r2_out_of_sample is None
              else f", fitted on one half R² = {s.r2_out_of_sample:.2f} on the other")
    return (f"the {word} follows it: r = {s.r:+.2f}, p = {s.p_value:.3f} against "
            f"surrogates, cross-validated R² = {s.q2_blocked:.2f}{halves}")
