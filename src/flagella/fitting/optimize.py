"""Levenberg–Marquardt on whitened residuals with batches of model evaluations.

Each iteration evaluates the finite-difference Jacobian (one model run per parameter) and
three damped steps as *batches*, so that on Dask they run in parallel; a batch function
maps a list of parameter vectors to a list of residual vectors (None for a failed run).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["LMResult", "levenberg_marquardt", "jacobian"]


@dataclass
class LMResult:
    """Result of :func:`levenberg_marquardt`.

    Attributes
    ----------
    z : ndarray, shape (n,)
        Optimum, optimiser units.
    residual : ndarray, shape (m,)
        Whitened residual at ``z``.
    cost : float
        ``residual @ residual`` (χ²).
    jacobian : ndarray, shape (m, n) or None
        Finite-difference Jacobian at the last accepted point before ``z`` (or at ``z``).
    evaluations : int
    iterations : int
    history : list of float
        χ² after each iteration.
    stopped : str
        Why it stopped: ``converged`` (the relative gain of an iteration fell below
        ``rtol``), ``no_improvement`` (the damping grew beyond any useful step),
        ``max_iterations``, ``evaluation_budget`` (the next iteration would exceed
        ``max_evaluations``: the optimum may lie further) or ``not_finite`` (the start).
    """

    z: np.ndarray
    residual: np.ndarray
    cost: float
    jacobian: np.ndarray | None
    evaluations: int
    iterations: int
    history: list
    stopped: str = "converged"


def _cost(r) -> float:
    return float(r @ r) if r is not None and np.all(np.isfinite(r)) else np.inf


def jacobian(batch: Callable, z: np.ndarray, r: np.ndarray, steps: np.ndarray,
             lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, int]:
    """Forward (backward at an upper bound) differences; failed columns are zero."""
    n = len(z)
    pts, hs = [], []
    for j in range(n):
        h = steps[j] if z[j] + steps[j] <= hi[j] else -steps[j]
        zz = z.copy()
        zz[j] += h
        pts.append(zz)
        hs.append(h)
    rs = batch(pts)
    jac = np.zeros((len(r), n))
    for j, (rj, h) in enumerate(zip(rs, hs, strict=True)):
        if rj is not None and np.all(np.isfinite(rj)):
            jac[:, j] = (rj - r) / h
    return jac, n


def levenberg_marquardt(
    batch: Callable[[list], list],
    z0: np.ndarray,
    *,
    steps: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    max_evaluations: int = 150,
    max_iterations: int = 30,
    r0: np.ndarray | None = None,
    rtol: float = 1e-3,
) -> LMResult:
    """Minimise ``|r(z)|²`` within bounds.

    Parameters
    ----------
    batch : callable
        ``batch(list of z) -> list of residual vectors or None``.
    z0 : ndarray, shape (n,)
    steps : ndarray, shape (n,)
        Finite-difference steps.
    lower, upper : ndarray, shape (n,)
        Bounds (±inf allowed).
    max_evaluations : int
        Model runs allowed (an iteration costs n + 3).
    rtol : float
        Stop when an accepted step lowers χ² by less than this fraction.
    """
    z = np.clip(np.asarray(z0, dtype=float), lower, upper)
    n = len(z)
    evals = 0
    if r0 is None:
        r0 = batch([z])[0]
        evals += 1
    r = r0
    cost = _cost(r)
    if not np.isfinite(cost):
        return LMResult(z, r, cost, None, evals, 0, [cost], "not_finite")
    lam = 1e-2
    hist = [cost]
    jac = None
    it = 0
    stopped = "max_iterations"
    while True:
        if it >= max_iterations:
            break
        if evals + n + 3 > max_evaluations:
            stopped = "evaluation_budget"
            break
        it += 1
        jac, k = jacobian(batch, z, r, steps, lower, upper)
        evals += k
        g = jac.T @ r
        h = jac.T @ jac
        d = np.diag(h).copy()
        d[d <= 0] = 1e-12
        lams = [lam / 10, lam, lam * 10]
        cands = []
        for lm in lams:
            try:
                dz = -np.linalg.solve(h + lm * np.diag(d) + 1e-12 * np.eye(n), g)
            except np.linalg.LinAlgError:
                dz = -g / (d * (1 + lm))
            # bounded steps: at most a few finite-difference steps × 20 per iteration
            dz = np.clip(dz, -20 * steps, 20 * steps)
            cands.append(np.clip(z + dz, lower, upper))
        rs = batch(cands)
        evals += len(cands)
        costs = [_cost(x) for x in rs]
        best = int(np.argmin(costs))
        if costs[best] < cost:
            gain = (cost - costs[best]) / cost
            z, r, cost = cands[best], rs[best], costs[best]
            lam = max(lams[best] / 3, 1e-6)
            hist.append(cost)
            if gain < rtol:
                stopped = "converged"
                break
        else:
            lam *= 100
            hist.append(cost)
            if lam > 1e6:
                stopped = "no_improvement"
                break
    return LMResult(z, r, cost, jac, evals, it, hist, stopped)
