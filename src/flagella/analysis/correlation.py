"""Correlation of rotation velocity with second-harmonic intensity (eq. 6; Fig. 3a–c;
Suppl. Fig. 4).

Eq. 6 as printed has ⟨(C2² sin²(φ+φ0))²⟩ under the root, which is not dimensionally
consistent with the numerator and does not bound R by 1: a misprint. We implement the
normalised (cosine-similarity) form the text describes, centred on zero as the Methods
say ("centred around C2 sin(φ+φ0) = 0 and Ω/ω0 = 0")::

    R(φ0) = ⟨a b⟩ / sqrt(⟨a²⟩ ⟨b²⟩),  a = Ω/ω0,  b = C2 sin(φ + φ0)

and φ0 maximises R.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

__all__ = ["Correlation", "cosine_similarity", "second_harmonic_correlation", "max_correlation",
           "constant_rotation_R", "surrogate_significance", "bootstrap_correlation_ci",
           "correlation_assessment"]


def cosine_similarity(a: np.ndarray, b: np.ndarray) -> float:
    """⟨a b⟩ / sqrt(⟨a²⟩⟨b²⟩) (NaN pairs dropped; NaN when a or b vanishes)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    den = np.sqrt(np.mean(a**2) * np.mean(b**2)) if len(a) else 0.0
    return float(np.mean(a * b) / den) if den > 0 else float("nan")


@dataclass(frozen=True)
class Correlation:
    """Result of :func:`second_harmonic_correlation`.

    Attributes
    ----------
    R : float
        Maximal correlation.
    phi0_rad : float
        Phase offset that maximises R, in [0, 2π).
    curve_phi0_rad, curve_R : ndarray
        R as a function of φ0.
    """

    R: float
    phi0_rad: float
    curve_phi0_rad: np.ndarray
    curve_R: np.ndarray


def second_harmonic_correlation(
    rotation_over_beat: np.ndarray, c2: np.ndarray, phi_rad: np.ndarray, *, n_grid: int = 720
) -> Correlation:
    """Maximise R(Ω/ω0, C2 sin(φ + φ0)) over the constant offset φ0.

    Parameters
    ----------
    rotation_over_beat : ndarray, shape (K,)
        Ω/ω0 per spectrogram window (dimensionless; both in Hz).
    c2 : ndarray, shape (K,), 1/µm
    phi_rad : ndarray, shape (K,)
    n_grid : int
        Grid of φ0 before a bounded refinement.
    """
    a = np.asarray(rotation_over_beat, dtype=float)
    s = np.asarray(c2) * np.sin(phi_rad)
    k = np.asarray(c2) * np.cos(phi_rad)
    grid = np.linspace(0, 2 * np.pi, n_grid, endpoint=False)

    def r_of(p0: float) -> float:
        return cosine_similarity(a, s * np.cos(p0) + k * np.sin(p0))

    curve = _cosine_curve(a, s, k, grid)
    if not np.isfinite(curve).any():
        return Correlation(float("nan"), float("nan"), grid, curve)
    i = int(np.nanargmax(curve))
    step = grid[1] - grid[0]
    res = minimize_scalar(lambda p: -r_of(p), bounds=(grid[i] - step, grid[i] + step),
                          method="bounded", options={"xatol": 1e-6})
    p0 = float(np.mod(res.x, 2 * np.pi))
    return Correlation(R=r_of(p0), phi0_rad=p0, curve_phi0_rad=grid, curve_R=curve)


def _cosine_curve(a: np.ndarray, s: np.ndarray, k: np.ndarray,
                  grid: np.ndarray) -> np.ndarray:
    """:func:`cosine_similarity` of ``a`` with ``s cos φ0 + k sin φ0`` at every φ0 of
    ``grid`` at once (the same pairs dropped at every φ0: those where a, s or k is NaN)."""
    ok = np.isfinite(a) & np.isfinite(s) & np.isfinite(k)
    a, s, k = a[ok], s[ok], k[ok]
    if not len(a):
        return np.full(len(grid), np.nan)
    b = s[:, None] * np.cos(grid) + k[:, None] * np.sin(grid)
    den = np.sqrt(np.mean(a**2) * np.mean(b**2, axis=0))
    num = np.mean(a[:, None] * b, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / den, np.nan)


def _quadratic_max(g: np.ndarray, q: np.ndarray, a2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """max over φ0 of (g·v)/sqrt(a2 · vᵀQv), v = (cos φ0, sin φ0): sqrt(gᵀQ⁻¹g/a2) and φ0.

    Cauchy–Schwarz in the metric Q: the maximum over all directions v is reached at
    v ∝ Q⁻¹g (the maximiser is the same for every positive scale of v).
    """
    qi = np.linalg.pinv(q)
    v = g @ qi.T
    r2 = np.einsum("...i,...i->...", g, v)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.sqrt(np.maximum(r2, 0.0) / a2)
    return r, np.mod(np.arctan2(v[..., 1], v[..., 0]), 2 * np.pi)


def max_correlation(a: np.ndarray, c2: np.ndarray, phi_rad: np.ndarray, *,
                    centred: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """R maximised over φ0 in closed form, for one or many rotation series at once.

    Parameters
    ----------
    a : ndarray, shape (K,) or (n, K)
        Ω/ω0 per window (several series: one per row, e.g. surrogates).
    c2 : ndarray, shape (K,), 1/µm
    phi_rad : ndarray, shape (K,)
    centred : bool
        Subtract the means first (Pearson correlation instead of cosine similarity).

    Returns
    -------
    R, phi0_rad : ndarray, shape () or (n,)
        The maximal R and the φ0 ∈ [0, 2π) that reaches it (the grid search of
        :func:`second_harmonic_correlation` finds the same, to its resolution).
    """
    a = np.atleast_2d(np.asarray(a, dtype=float))
    x = np.stack([np.asarray(c2) * np.sin(phi_rad), np.asarray(c2) * np.cos(phi_rad)], axis=1)
    if centred:
        a = a - a.mean(axis=1, keepdims=True)
        x = x - x.mean(axis=0, keepdims=True)
    k = x.shape[0]
    q = x.T @ x / k
    g = a @ x / k
    r, p0 = _quadratic_max(g, q, np.mean(a**2, axis=1))
    return (r[0], p0[0]) if r.shape[0] == 1 else (r, p0)


def constant_rotation_R(c2: np.ndarray, phi_rad: np.ndarray) -> float:
    """The R that a constant rotation reaches against C2 sin(φ + φ0), φ0 maximised.

    With a = const, R = ⟨b⟩/√⟨b²⟩: only the mean second-harmonic intensity matters. An
    R close to this value says nothing about a co-variation of rotation and C2.
    """
    return float(max_correlation(np.ones(len(np.asarray(c2))), c2, phi_rad)[0])


#: Surrogates for the p-value of R.
N_SURROGATES = 499


def surrogate_significance(a: np.ndarray, c2: np.ndarray, phi_rad: np.ndarray, *,
                           r_observed: float, n_surrogates: int = N_SURROGATES,
                           seed: int = 0, centred: bool = False) -> dict:
    """How often chance alone reaches the observed R: the surrogates of the steering
    statistics (:func:`~flagella.analysis.steering_stats.phase_surrogates`), φ0 re-maximised.

    The second harmonic per window, (C2 sin φ, C2 cos φ), is given random Fourier phases
    (the same for both: each keeps its spectrum, so its autocorrelation, the two their
    cross-spectrum, and both their means); the rotation series is kept. For each surrogate
    φ0 is maximised again, as for the data, so the surrogates have the same freedom.
    One-sided p = (1 + #{R_surrogate ≥ R}) / (1 + n). Because the means are kept, a
    cosine similarity set by the mean rotation and the mean intensity is reached by the
    surrogates too and is not significant.

    Returns
    -------
    dict
        ``p_value`` and ``R_surrogate_95`` (95th percentile of the surrogate R), None when
        R is not defined (``reason`` says why); ``n_surrogates``.
    """
    from flagella.analysis.steering_stats import phase_surrogates

    a = np.asarray(a, dtype=float)
    out = {"n_surrogates": int(n_surrogates), "p_value": None, "R_surrogate_95": None,
           "reason": None}
    c2 = np.asarray(c2, dtype=float)
    phi = np.asarray(phi_rad, dtype=float)
    if len(a) < 4 or not np.isfinite(r_observed):
        out["reason"] = "R is not defined for the rotation series (constant zero rotation?)"
        return out
    x = np.column_stack([c2 * np.cos(phi), c2 * np.sin(phi)])
    sur = phase_surrogates(x, n_surrogates, np.random.default_rng(seed))  # (n, K, 2)
    # max_correlation for every surrogate at once: x = (C2 sin φ, C2 cos φ) per window
    xs = np.stack([sur[..., 1], sur[..., 0]], axis=2)
    aa = a - a.mean() if centred else a
    if centred:
        xs = xs - xs.mean(axis=1, keepdims=True)
    k = len(aa)
    q = np.einsum("nki,nkj->nij", xs, xs) / k
    g = np.einsum("k,nki->ni", aa, xs) / k
    qi = np.linalg.pinv(q)
    r2 = np.einsum("ni,nij,nj->n", g, qi, g)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = np.sqrt(np.maximum(r2, 0.0) / np.mean(aa ** 2))
    r = r[np.isfinite(r)]
    out["p_value"] = float((1 + np.sum(r >= r_observed - 1e-12)) / (1 + len(r)))
    out["R_surrogate_95"] = float(np.percentile(r, 95))
    return out


def bootstrap_correlation_ci(a: np.ndarray, b: np.ndarray, *, block: int, n_boot: int,
                             seed: int, level: float) -> dict:
    """Circular moving-block bootstrap intervals of R (cosine) and of the centred R.

    φ0 is held (b = C2 sin(φ + φ0) fixed). Blocks of ``block`` windows, wrapping from the
    last window to the first so that every window is drawn equally often; the interval is
    the bias-corrected percentile interval
    (:func:`~flagella.analysis.harmonics.bootstrap_interval`), which contains the
    estimate. Fewer than 4 blocks in the series give no interval (None).
    """
    from flagella.analysis.harmonics import bootstrap_interval

    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    k = len(a)
    if k < 4 * block:
        return {"R": None, "R_centred": None}
    rng = np.random.default_rng(seed)
    n_blocks = -(-k // block)
    first = rng.integers(0, k, size=(n_boot, n_blocks))
    idx = ((first[:, :, None] + np.arange(block)) % k).reshape(n_boot, -1)[:, :k]
    out = {}
    for name, centre in (("R", False), ("R_centred", True)):
        x, y = a[idx], b[idx]
        x0, y0 = a, b
        if centre:
            x, y = x - x.mean(axis=1, keepdims=True), y - y.mean(axis=1, keepdims=True)
            x0, y0 = a - a.mean(), b - b.mean()
        with np.errstate(invalid="ignore", divide="ignore"):
            r = np.mean(x * y, axis=1) / np.sqrt(np.mean(x**2, axis=1) * np.mean(y**2, axis=1))
        ci = bootstrap_interval(cosine_similarity(x0, y0), r, level=level)
        out[name] = None if ci is None else [ci[0], ci[1]]
    return out


def correlation_assessment(a: np.ndarray, c2: np.ndarray, phi_rad: np.ndarray, *,
                           r: float, phi0_rad: float, hop_s: float, window_s: float,
                           sigma_s: float, n_boot: int = 200, seed: int = 0,
                           level: float = 0.95) -> tuple[dict, list[str]]:
    """Everything a reader needs to judge R: the centred correlation, intervals of both,
    the R of a constant rotation, the surrogate significance, and warnings.

    Parameters
    ----------
    a : ndarray, shape (K,)
        Ω/ω0 per spectrogram window.
    c2, phi_rad : ndarray, shape (K,)
        Second-harmonic amplitude (1/µm) and phase per window.
    r, phi0_rad : float
        The maximal R and its φ0.
    hop_s, window_s : float
        Step and length of the spectrogram windows, s.
    sigma_s : float
        Smoothing of the rotation angle, s: the bootstrap's blocks span 2√π σ plus one
        window (the smoothed Ω decorrelates over ~2σ; a window spans ``window_s``).

    Returns
    -------
    summary : dict
        Keys for ``summary["correlation"]``.
    warnings : list of str
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(c2) * np.sin(np.asarray(phi_rad) + phi0_rad)
    span_s = 2 * np.sqrt(np.pi) * sigma_s + window_s
    block = int(np.ceil(span_s / hop_s))
    ci = bootstrap_correlation_ci(a, b, block=block, n_boot=n_boot, seed=seed, level=level)
    flat = any(np.std(x) <= 1e-4 * (np.sqrt(np.mean(x**2)) + 1e-300) for x in (a, b))
    rc = float("nan") if flat else cosine_similarity(a - a.mean(), b - b.mean())
    sig = surrogate_significance(a, c2, phi_rad, r_observed=r, seed=seed)
    r_const = constant_rotation_R(c2, phi_rad)
    out = {
        "R_ci95": ci["R"],
        "R_centred": _finite(rc),
        "R_centred_ci95": ci["R_centred"],
        "R_constant_rotation": _finite(r_const),
        "p_value": sig["p_value"],
        "R_surrogate_95": sig["R_surrogate_95"],
        "n_surrogates": sig["n_surrogates"],
        "significance": (
            "second-harmonic series with random Fourier phases (spectra, cross-spectrum and "
            "means kept, as the surrogates of steering over time), phi0 re-maximised for "
            "each; one-sided"),
    }
    out["significant"] = (None if sig["p_value"] is None
                          else bool(sig["p_value"] < 1 - level))
    warnings = []
    if sig["p_value"] is None:
        warnings.append(f"the significance of R cannot be tested: {sig['reason']}")
    elif not out["significant"]:
        warnings.append(
            f"R = {r:.2f} is not significant: second-harmonic series with random Fourier "
            f"phases, which keep no relation to the rotation, reach R >= {r:.2f} with p = "
            f"{sig['p_value']:.2f} (their 95th percentile is {sig['R_surrogate_95']:.2f})")
    if np.isfinite(r) and np.isfinite(r_const) and r <= r_const + 0.01:
        warnings.append(
            f"R = {r:.3f} is no higher than the R a constant rotation reaches against the same "
            f"second harmonic ({r_const:.3f}): it does not show that the rotation follows the "
            "second-harmonic intensity")
    if np.isfinite(rc) and np.isfinite(r) and (rc < 0 or r - rc > 0.5):
        warnings.append(
            f"R = {r:.2f} (cosine similarity, eq. 6) and the centred correlation "
            f"{rc:.2f} disagree: R is set by the mean rotation and the mean second-harmonic "
            f"intensity (a constant rotation would give R = {r_const:.2f}), not by their "
            "co-variation over time; do not read R as a correlation here")
    return out, warnings


def _finite(x) -> float | None:
    x = float(x)
    return x if np.isfinite(x) else None
