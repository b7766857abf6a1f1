"""Symbolic derivation of the third-order small-curvature torque (needs sympy).

Run ``python -m flagella.theory._derive_small_curvature`` (with sympy installed; it is
not a dependency of flagella) to reproduce the coefficients used in
:func:`flagella.theory.corrected.small_curvature_coefficients`.

Expansion (eqs. S9–S12, head clamped, ψ = δψ1 with ψ1 = ∫0^s C ds')::

    x = s − δ² X2/2,  y = δ Y1 − δ³ Y3/6,  X2 = ∫0^s ψ1²,  Y1 = ∫0^s ψ1
    isotropic:   ⟨r × (−ξ⊥ v)⟩        = −ξ⊥ δ³ ⟨Y1 ∂t X2⟩
    anisotropic: ⟨r × Δξ (v·t̂) t̂⟩    =  Δξ δ³ ⟨(ψ1 ∂t Y1 − ∂t X2/2)(s ψ1 − Y1)⟩

Time averages are taken exactly on Fourier series in θ = ω0 t, then integrated over s.
"""

from __future__ import annotations


def derive(series_order: int = 14) -> dict:  # pragma: no cover - needs sympy
    """Return the coefficient expressions (and their Taylor series in q = kL)."""
    import sympy as sp

    s, u, length, k, w, q = sp.symbols("s u L k omega q", positive=True)
    c0, c1, c2, phi = sp.symbols("C0 C1 C2 phi", real=True)
    i = sp.I

    def e(m, var):
        return sp.exp(i * m * k * var)

    p, pi_ = sp.exp(i * phi), sp.exp(-i * phi)
    psi = {0: c0 * s, -1: (c1 / k) * (e(1, s) - 1) / (2 * i),
           1: (c1 / k) * (1 - e(-1, s)) / (2 * i),
           -2: (c2 / k) * p * (e(1, s) - 1) / (2 * i),
           2: (c2 / k) * pi_ * (1 - e(-1, s)) / (2 * i)}

    def mul(a, b):
        out: dict = {}
        for n1, v1 in a.items():
            for n2, v2 in b.items():
                out[n1 + n2] = out.get(n1 + n2, 0) + v1 * v2
        return out

    def add(a, b, cb=1):
        out = dict(a)
        for n, v in b.items():
            out[n] = out.get(n, 0) + cb * v
        return out

    def dt(a):
        return {n: i * n * w * v for n, v in a.items()}

    def cum(a):
        return {n: sp.integrate(sp.expand(v).subs(s, u), (u, 0, s)) for n, v in a.items()}

    def avg(a, b):
        return sum(v * b[-n] for n, v in a.items() if -n in b)

    y1, x2 = cum(psi), cum(mul(psi, psi))
    iso = -avg(y1, dt(x2))
    ani = avg(add(mul(psi, dt(y1)), dt(x2), -sp.Rational(1, 2)),
              add({n: s * v for n, v in psi.items()}, y1, -1))
    result = {}
    for name, dens in (("iso", iso), ("ani", ani)):
        tot = sp.integrate(sp.expand(dens), (s, 0, length))
        tot = sp.expand(sp.expand(tot.subs(length, q / k)).rewrite(sp.cos))
        poly = sp.Poly(tot, c0, c1, c2)
        for mon, coef in zip(poly.monoms(), poly.coeffs(), strict=True):
            g = sp.simplify(sp.trigsimp(coef * k**6 / w / q**6))  # T = ω L⁶ ξ g(q, φ) C…
            result[(name, mon)] = (g, sp.series(g, q, 0, series_order).removeO())
    return result


if __name__ == "__main__":  # pragma: no cover
    for key, (g, ser) in derive().items():
        print(key, "g(q) =", g)
        print("    series:", ser)
