"""Principal shape modes of the curvature (eq. 1; Methods, "Principal-component analysis";
Fig. 2a–c; Suppl. Figs. 1, 2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ShapeModes", "shape_modes", "random_eigenvalues", "align_mode_pairs"]


@dataclass(frozen=True)
class ShapeModes:
    """Eigenmodes of the (non-standardised) curvature covariance M(s, s') = ⟨C(s,t) C(s',t)⟩_t.

    Attributes
    ----------
    eigenvalues : ndarray, shape (M,), (1/µm)²
        σ_n, sorted in decreasing order.
    modes : ndarray, shape (M, M)
        ``modes[:, n]`` is Γ_n(s), normalised so that Σ_s Γ_n(s)² = 1 (dimensionless);
        its sign makes the component of largest magnitude positive.
    amplitudes : ndarray, shape (T, M), 1/µm
        χ_n(t) = Σ_s C(s,t) Γ_n(s) (the discrete form of ∫ C Γ_n ds with unit-norm Γ).
    variance_fraction : ndarray, shape (M,)
        σ_n / Σ σ.
    noise_mean, noise_std : ndarray, shape (M,), (1/µm)²
        Mean and standard deviation of the rank-ordered eigenvalues of random curvature of
        the same variance and shape (Suppl. Fig. 2).
    n_significant : int
        Number of leading modes whose eigenvalue exceeds ``noise_mean + z·noise_std``.
    """

    eigenvalues: np.ndarray
    modes: np.ndarray
    amplitudes: np.ndarray
    variance_fraction: np.ndarray
    noise_mean: np.ndarray
    noise_std: np.ndarray
    n_significant: int

    def reconstruct(self, n_modes: int | None = None) -> np.ndarray:
        """C(s,t) rebuilt from the first ``n_modes`` modes (default: the significant ones).

        Returns
        -------
        ndarray, shape (T, M), 1/µm
        """
        n = self.n_significant if n_modes is None else int(n_modes)
        n = max(n, 1)
        return self.amplitudes[:, :n] @ self.modes[:, :n].T


def random_eigenvalues(
    n_frames: int, n_points: int, variance: float, *, n_realisations: int = 10, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Rank-ordered covariance eigenvalues of white noise C_ran = η σ (Methods).

    Returns
    -------
    mean, std : ndarray, shape (n_points,)
    """
    rng = np.random.default_rng(seed)
    ev = np.empty((n_realisations, n_points))
    sigma = np.sqrt(variance)
    for r in range(n_realisations):
        x = rng.standard_normal((n_frames, n_points)) * sigma
        ev[r] = np.linalg.eigvalsh(x.T @ x / n_frames)[::-1]
    return ev.mean(axis=0), ev.std(axis=0, ddof=1) if n_realisations > 1 else np.zeros(n_points)


def shape_modes(
    kymograph: np.ndarray,
    *,
    n_realisations: int = 10,
    significance_sigmas: float = 3.0,
    seed: int = 0,
) -> ShapeModes:
    """Principal-component analysis of a curvature kymograph.

    Parameters
    ----------
    kymograph : ndarray, shape (T, M), 1/µm
        Curvature, no NaN.
    n_realisations : int
        Realisations of random curvature for the significance test.
    significance_sigmas : float
        z of the test: mode n is significant when σ_n > mean_n + z std_n of the random
        eigenvalue of the same rank; the count stops at the first mode that is not.
    seed : int
        Seed of the random curvature.
    """
    c = np.asarray(kymograph, dtype=float)
    n_t, n_m = c.shape
    cov = c.T @ c / n_t
    ev, vec = np.linalg.eigh(cov)
    ev, vec = ev[::-1], vec[:, ::-1]
    ev = np.clip(ev, 0.0, None)
    flip = np.sign(vec[np.argmax(np.abs(vec), axis=0), np.arange(n_m)])
    vec = vec * np.where(flip == 0, 1.0, flip)
    amps = c @ vec
    total = ev.sum()
    frac = ev / total if total > 0 else np.zeros_like(ev)
    variance = float(np.mean(c**2))
    nm, ns = random_eigenvalues(n_t, n_m, variance, n_realisations=n_realisations, seed=seed)
    sig = ev > nm + significance_sigmas * ns
    n_sig = int(np.argmin(sig)) if not sig.all() else n_m
    return ShapeModes(
        eigenvalues=ev, modes=vec, amplitudes=amps, variance_fraction=frac,
        noise_mean=nm, noise_std=ns, n_significant=n_sig,
    )


def align_mode_pairs(
    pairs: list[np.ndarray], x: list[np.ndarray], *, n_grid: int = 100
) -> tuple[np.ndarray, np.ndarray]:
    """Rotate and mirror each cell's first two modes onto a reference pair (Fig. 2a).

    Arclength is measured in wavelengths (x = s/λ); each pair is interpolated onto a common
    grid over the range all cells share and transformed by the orthogonal 2×2 matrix
    (rotation, or rotation and mirror) that best matches the first cell's pair (orthogonal
    Procrustes: Q = U Vᵀ from the SVD of Gᵀ G_ref).

    Parameters
    ----------
    pairs : list of ndarray, shape (M_i, 2)
        Γ1, Γ2 of each cell.
    x : list of ndarray, shape (M_i,)
        s/λ of each cell's samples.
    n_grid : int
        Points of the common grid.

    Returns
    -------
    grid : ndarray, shape (n_grid,)
        Common s/λ.
    aligned : ndarray, shape (n_cells, n_grid, 2)
        Aligned modes on the grid (each pair scaled to a mean unit norm per mode).
    """
    lo = max(float(np.min(xi)) for xi in x)
    hi = min(float(np.max(xi)) for xi in x)
    if not hi > lo:
        raise ValueError("the cells share no range of s/λ")
    grid = np.linspace(lo, hi, n_grid)
    g = np.stack([np.stack([np.interp(grid, xi, p[:, k]) for k in range(2)], axis=1)
                  for p, xi in zip(pairs, x, strict=True)])
    g /= np.linalg.norm(g, axis=(1, 2), keepdims=True) / np.sqrt(2)  # a rotation keeps this
    ref = g[0]
    out = np.empty_like(g)
    for i, gi in enumerate(g):
        u, _, vt = np.linalg.svd(gi.T @ ref)
        out[i] = gi @ (u @ vt)
    return grid, out
