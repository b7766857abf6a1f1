"""Rows of numbers as CSV text, formatted in blocks with NumPy (the bytes ``'%d'`` and
``'%.6f'`` give, many times faster than formatting each value in Python).

:func:`format_rows` writes each field into a fixed-width character matrix (one column of
characters at a time, column-major), right-aligned and padded with NUL bytes, then drops
the padding (:meth:`bytes.translate`): every step is a vectorised operation over the
block's rows.

``'%.6f'`` is correctly rounded (Python rounds the exact binary value, half to even). The
vectorised path rounds ``|x| · 10⁶`` computed in float64 with :func:`numpy.rint`; that is
the correct rounding whenever the product lies below 10¹² (its rounding error is then
below 2.5 · 10⁻⁴) and its fraction is more than 10⁻³ away from one half. The other values
— near a tie, beyond 10⁶ in magnitude, NaN or infinite — are formatted by Python itself
(about one value in 500), so the text is the same byte for byte as ``'%.6f' % x``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["format_rows", "INT", "FIXED6"]

#: Field kinds: an integer (``'%d'``) or a float with six decimals (``'%.6f'``).
INT = "int"
FIXED6 = "fixed6"

_ZERO = ord("0")
_SCALE = 1e6  # six decimals
_SAFE_PRODUCT = 1e12  # |x| · 10⁶ below this: float64 rounding error < 2.5e-4
_TIE_MARGIN = 1e-3


def _digits(mat: np.ndarray, right: int, v: np.ndarray, n_digits: np.ndarray,
            width: int) -> None:
    """Write the decimal digits of the non-negative int64 ``v`` into ``mat``, its last
    digit in column ``right - 1``; ``n_digits`` (per row) digits, at most ``width``
    (columns of rows with fewer digits stay NUL)."""
    q = v.astype(np.int32) if width <= 9 else v.copy()
    low = int(n_digits.min(initial=width))
    for j in range(width):
        d = q % 10
        d += _ZERO
        if j < low:
            mat[:, right - 1 - j] = d
        else:
            mat[:, right - 1 - j] = np.where(j < n_digits, d, 0)
        q //= 10


def _count_digits(v: np.ndarray) -> np.ndarray:
    """Decimal digits of each non-negative int64 (at least 1)."""
    n = np.ones(v.shape, np.int64)
    p = 10
    while True:
        more = v >= p
        if not more.any():
            return n
        n += more
        if p > 10**17:
            return n
        p *= 10


def _int_field(v: np.ndarray, nan_empty: bool) -> np.ndarray:
    """``'%d' % v`` of integer-valued numbers as a right-aligned NUL-padded matrix."""
    v = np.asarray(v)
    if v.dtype.kind == "f":
        odd = ~np.isfinite(v)
        if odd.any():
            return _python_field(v, "%d", nan_empty)
        v = v.astype(np.int64)  # '%d' of a float truncates toward zero, as astype does
    v = v.astype(np.int64)
    neg = v < 0
    a = np.abs(v)
    nd = _count_digits(a)
    width = int(nd.max(initial=1)) + int(neg.any())
    mat = np.zeros((len(v), width), np.uint8, order="F")
    _digits(mat, width, a, nd, int(nd.max(initial=1)))
    if neg.any():
        rows = np.flatnonzero(neg)
        mat[rows, width - 1 - nd[rows]] = ord("-")
    return mat


def _fixed6_field(x: np.ndarray, nan_empty: bool) -> np.ndarray:
    """``'%.6f' % x`` as a right-aligned NUL-padded matrix (see the module's note)."""
    x = np.asarray(x, dtype=np.float64)
    neg = np.signbit(x)
    with np.errstate(invalid="ignore", over="ignore"):
        p = np.abs(x) * _SCALE
        frac = p - np.floor(p)
        safe = (p < _SAFE_PRODUCT) & (np.abs(frac - 0.5) > _TIE_MARGIN)  # NaN: False
    n = np.rint(np.where(safe, p, 0.0)).astype(np.int64)
    ip, fp = np.divmod(n, 1_000_000)
    nd = _count_digits(ip)
    width = 1 + int(nd.max(initial=1)) + 1 + 6
    odd = np.flatnonzero(~safe)
    texts = [b"" if nan_empty and np.isnan(x[i]) else (b"%.6f" % x[i]) for i in odd]
    width = max([width, *map(len, texts)])
    mat = np.zeros((len(x), width), np.uint8, order="F")
    _digits(mat, width, fp, np.full(len(x), 6), 6)
    mat[:, width - 7] = ord(".")
    _digits(mat, width - 7, ip, nd, int(nd.max(initial=1)))
    rows = np.flatnonzero(neg & safe)
    mat[rows, width - 8 - nd[rows]] = ord("-")
    for i, t in zip(odd, texts, strict=True):
        mat[i] = 0
        if t:
            mat[i, width - len(t):] = np.frombuffer(t, np.uint8)
    return mat


def _python_field(v: np.ndarray, fmt: str, nan_empty: bool) -> np.ndarray:
    """Any field formatted value by value in Python (the rare odd case)."""
    texts = [b"" if nan_empty and np.isnan(float(x)) else (fmt % x).encode("ascii")
             for x in np.asarray(v).tolist()]
    width = max(map(len, texts), default=1) or 1
    mat = np.zeros((len(texts), width), np.uint8)
    for i, t in enumerate(texts):
        if t:
            mat[i, width - len(t):] = np.frombuffer(t, np.uint8)
    return mat


def format_rows(columns: list, *, nan_empty: bool = False) -> bytes:
    """CSV lines (comma-separated, each ended by ``\\n``) of equally long columns.

    Parameters
    ----------
    columns : list of (kind, values)
        ``kind`` is :data:`INT` (``'%d'``), :data:`FIXED6` (``'%.6f'``) or a ``bytes``
        constant written on every row (then ``values`` is ignored: give None).
    nan_empty : bool
        A NaN is an empty field (else ``nan``, as ``'%.6f' % nan`` writes it).

    Returns
    -------
    bytes
        ASCII text: the same as ``','.join(fmt % v ...) + '\\n'`` of every row.
    """
    n = next((len(v) for k, v in columns if not isinstance(k, bytes)), 0)
    if n == 0:
        return b""
    parts = []
    for i, (kind, values) in enumerate(columns):
        if i:
            parts.append(np.full((n, 1), ord(","), np.uint8))
        if isinstance(kind, bytes):
            if kind:
                parts.append(np.broadcast_to(np.frombuffer(kind, np.uint8), (n, len(kind))))
        elif kind == INT:
            parts.append(_int_field(values, nan_empty))
        elif kind == FIXED6:
            parts.append(_fixed6_field(values, nan_empty))
        else:  # pragma: no cover - programming error
            raise ValueError(f"unknown field kind {kind!r}")
    parts.append(np.full((n, 1), ord("\n"), np.uint8))
    # the padding dropped by bytes.translate (C, several times faster than a mask)
    return np.concatenate(parts, axis=1).tobytes().translate(None, b"\0")
