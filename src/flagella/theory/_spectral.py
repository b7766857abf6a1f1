"""Spectral quadrature, integration and differentiation used by the exact RFT.

Arclength (or x) is sampled on Chebyshev–Lobatto points of ``[0, L]``, where the
cumulative integral and the derivative of a smooth function are spectrally accurate
(Clenshaw–Curtis quadrature is the last row of the integration matrix). Time is
sampled uniformly over one beat period, where the trapezoid rule (the plain mean) and
FFT differentiation are spectrally accurate for periodic integrands.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.polynomial import chebyshev as _cheb

__all__ = ["cheb_grid", "periodic_grid", "periodic_derivative"]


@lru_cache(maxsize=32)
def _cheb_matrices(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nodes on [-1, 1] (ascending), cumulative-integral and derivative matrices."""
    x = -np.cos(np.pi * np.arange(n) / (n - 1))
    vander = _cheb.chebvander(x, n - 1)  # (n, n): values of T_0..T_{n-1} at x
    inv = np.linalg.inv(vander)  # values -> Chebyshev coefficients
    eye = np.eye(n)
    integ = np.stack([_cheb.chebval(x, _cheb.chebint(eye[m], lbnd=-1.0)) for m in range(n)],
                     axis=1)
    deriv = np.stack([_cheb.chebval(x, _cheb.chebder(eye[m])) for m in range(n)], axis=1)
    q = integ @ inv
    d = deriv @ inv
    for a in (x, q, d):
        a.setflags(write=False)
    return x, q, d


def cheb_grid(length_um: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Chebyshev–Lobatto grid on ``[0, length_um]``.

    Parameters
    ----------
    length_um : float
        Interval length L, µm.
    n : int
        Number of nodes (>= 3), both ends included.

    Returns
    -------
    s : ndarray, shape (n,), µm
        Nodes, ascending, ``s[0] = 0`` and ``s[-1] = L``.
    weights : ndarray, shape (n,), µm
        Clenshaw–Curtis weights: ``weights @ f(s) ≈ ∫0^L f ds``.
    cumint : ndarray, shape (n, n), µm
        ``(cumint @ f(s))[j] ≈ ∫0^{s_j} f ds'``.
    deriv : ndarray, shape (n, n), 1/µm
        ``(deriv @ f(s))[j] ≈ f'(s_j)``.
    """
    x, q, d = _cheb_matrices(int(n))
    half = 0.5 * float(length_um)
    s = half * (x + 1.0)
    s[0], s[-1] = 0.0, float(length_um)
    cumint = half * q
    return s, cumint[-1].copy(), cumint, d / half


def periodic_grid(period_s: float, n: int) -> np.ndarray:
    """``n`` equally spaced times over one period ``[0, period_s)``, shape (n,), s."""
    return np.arange(int(n)) * (float(period_s) / int(n))


def periodic_derivative(values: np.ndarray, period_s: float, *, axis: int = 0) -> np.ndarray:
    """Time derivative of samples of a periodic function by FFT (spectral accuracy).

    Parameters
    ----------
    values : ndarray, shape (..., T, ...)
        Samples on :func:`periodic_grid` along ``axis``.
    period_s : float
        The period, s.

    Returns
    -------
    ndarray, same shape, units of ``values`` per second.
    """
    n = values.shape[axis]
    spec = np.fft.rfft(values, axis=axis)
    freq = np.fft.rfftfreq(n, d=period_s / n)  # Hz
    factor = 2j * np.pi * freq
    if n % 2 == 0:
        factor[-1] = 0.0  # the Nyquist mode has no well-defined derivative
    shape = [1] * values.ndim
    shape[axis] = -1
    return np.fft.irfft(spec * factor.reshape(shape), n=n, axis=axis)
