"""Reference integrator: the paper's adaptive-step velocity-Verlet with bead mass.

Supplementary Notes: "it is useful to assign a small mass (11 pg) to each bead for a stable
integration of the equations of motion [...] integrated with an adaptive time-step
Velocity-Verlet method". Each bead obeys ``m ẍ = F(x, t) − Γ(x) ẋ``. One step:

    v½      = v_n + h/2m (F(x_n, t_n) − Γ(x_n) v_n)
    x_{n+1} = x_n + h v½
    (I + h/2m Γ(x_{n+1})) v_{n+1} = v½ + h/2m F(x_{n+1}, t_{n+1})

The drag in the second half-kick is implicit (a 2 × 2 solve per bead), so that the pair of
half-kicks is the trapezoidal rule for the damping (A-stable) and the scheme is second order.
The step adapts, ``h = min(h_max, displacement_tol / max|v|)``; ``h_max`` defaults to 0.9 ×
the stability limit ``2/ω_max`` of the bead-spring chain (ω_max from the stiffness matrix at
rest, :func:`flagella.simulation.model.max_frequency`). With the paper's values the
stability limit (≈ 1 µs) is what binds.

:func:`vv_step` is the NumPy transcription; :func:`run_reference` runs it or the compiled
kernel :func:`flagella.simulation._kernels.vv_run`.
"""

from __future__ import annotations

import numpy as np

from flagella.errors import ParameterError
from flagella.simulation import _kernels as K
from flagella.simulation.fast import _hermite, _power_numpy
from flagella.simulation.model import Model, drag_apply, forces, max_frequency, tangents

__all__ = ["vv_step", "run_reference", "stable_step", "SAFETY"]

#: fraction of the stability limit 2/ω_max used as the default largest step
SAFETY = 0.9


def stable_step(model: Model, max_step_s: float | None = None) -> float:
    """Largest velocity-Verlet step (s): ``max_step_s`` checked, or 0.9 × 2/ω_max.

    ω_max is the chain's highest frequency at rest; during a beat the tension adds a
    geometric stiffness of order tension/b (< 1 % of the bond term 4k), hence the margin.

    Raises
    ------
    ParameterError
        When ``max_step_s`` exceeds the stability limit 2/ω_max.
    """
    limit = 2.0 / max_frequency(model)
    if max_step_s is None:
        return SAFETY * limit
    if max_step_s >= limit:
        prm = model.params
        raise ParameterError(
            f"max_step_s={max_step_s:.3g} s would be unstable: the velocity-Verlet limit is "
            f"2/ω_max = {limit:.3g} s for bead_mass_pg={prm.bead_mass_pg}, bond_stiffness="
            f"{prm.bond_stiffness}, tether_stiffness={prm.tether_stiffness}; use max_step_s <= "
            f"{SAFETY * limit:.3g} (or leave it unset)"
        )
    return float(max_step_s)


def vv_step(model: Model, x: np.ndarray, v: np.ndarray, t: float, h: float,
            f: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One velocity-Verlet step; returns (x_{n+1}, v_{n+1}, F(x_{n+1}, t + h))."""
    m = model.mass
    if f is None:
        f, _, _ = forces(model, x, t)
    vh = v + 0.5 * h / m * (f - drag_apply(model, tangents(x), v))
    xn = x + h * vh
    fn, _, _ = forces(model, xn, t + h)
    tg = tangents(xn)
    rhs = vh + 0.5 * h / m * fn
    bm = 0.5 * h / m
    ap = 1.0 / (1.0 + bm * model.zeta_perp)
    at = 1.0 / (1.0 + bm * model.zeta_par)
    rt = np.einsum("ij,ij->i", tg, rhs)
    vn = ap[:, None] * rhs + ((at - ap) * rt)[:, None] * tg
    return xn, vn, fn


def _vv_run_numpy(model, x, v, t0, t_end, h_max, disp_tol, t_out, x_out, acc, accumulate,
                  max_strain):
    t = t0
    f, T, smax = forces(model, x, t)
    if not smax <= max_strain:
        return (K.STATUS_STRAIN if np.isfinite(smax) else K.STATUS_NAN), t, 0
    jo, nst, wpend = 0, 0, 0.0
    span = t_end - t0
    while t < t_end - 1e-12 * span:
        vmax = float(np.sqrt(np.max(np.einsum("ij,ij->i", v, v))))
        h = h_max if vmax * h_max <= disp_tol else disp_tol / vmax
        if t + h >= t_end - 1e-9 * h:
            h = t_end - t
        if accumulate:
            _power_numpy(model, x, v, T, wpend + 0.5 * h, acc)
            wpend = 0.5 * h
        x0, v0 = x.copy(), v.copy()
        xn, vn, f = vv_step(model, x, v, t, h, f)
        x[:], v[:] = xn, vn
        tn = t + h
        _, T, smax = forces(model, x, tn)
        if not smax <= max_strain:
            return (K.STATUS_STRAIN if np.isfinite(smax) else K.STATUS_NAN), tn, nst
        j1 = jo
        while j1 < len(t_out) and t_out[j1] <= tn + 1e-9 * h:
            j1 += 1
        if j1 > jo:
            x_out[jo:j1] = _hermite(x0, v0, x, v, t, h, t_out[jo:j1])
            jo = j1
        t = tn
        nst += 1
    if accumulate:
        _power_numpy(model, x, v, T, wpend, acc)
    return K.STATUS_OK, t, nst


def run_reference(
    model: Model, x: np.ndarray, v: np.ndarray, t0: float, t_end: float, t_out: np.ndarray,
    x_out: np.ndarray, acc: np.ndarray, *, h_max: float, displacement_tol_um: float,
    accumulate: bool, max_strain: float, backend: str = "numba",
) -> tuple[int, float, int]:
    """Advance ``x``, ``v`` (N, 2; µm, µm/s) in place from ``t0`` to ``t_end`` (s).

    Outputs at ``t_out`` (sorted, in (t0, t_end]) go to ``x_out`` (K, N, 2); power integrals
    to ``acc`` (4, N) when ``accumulate``. Returns (status, time reached, steps taken); status
    as in :func:`flagella.simulation.fast.run_fast`.
    """
    if backend == "numpy":
        return _vv_run_numpy(model, x, v, t0, t_end, h_max, displacement_tol_um, t_out, x_out,
                             acc, accumulate, max_strain)
    st, t, nst = K.vv_run(
        x, v, t0, t_end, h_max, displacement_tol_um, model.p, model.zeta_par, model.zeta_perp,
        model.t1, model.t2, model.sin_table, model.cos_table, t_out, x_out, acc, accumulate,
        max_strain,
    )
    return int(st), float(t), int(nst)
