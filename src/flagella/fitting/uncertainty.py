"""Intervals and identifiability of a fit: the linearised covariance at the optimum.

95 % = ±1.96 s.d. of (JᵀJ)⁻¹ of the whitened Jacobian, scaled by χ²/dof when above 1 (the
targets' block-bootstrap scatter propagated to the parameters, delta method);
log-parameters get multiplicative intervals; pairs with |correlation| ≥
:data:`PAIR_CORRELATION` are reported with the combination that *is* determined.
"""

from __future__ import annotations

import math

import numpy as np

from flagella.fitting.parameters import FitParameter

__all__ = ["PAIR_CORRELATION", "covariance", "intervals", "pairs", "reported"]

#: |correlation| from which two parameters count as determined only together.
PAIR_CORRELATION = 0.9

_T1 = FitParameter("T1", "nN·µm", True, 1e-4, 100.0, 0.05, 1,
                   description="first-harmonic active torque (= κ · T1/κ)")


_T0 = FitParameter("T0", "nN·µm", False, -100.0, 100.0, 0.01, 2,
                   description="static active moment (= κ · T0/κ)")


def reported(params: list[FitParameter], z: np.ndarray, cov: np.ndarray):
    """Add T1 (log T1 = log κ + log T1/κ) and T0 (= κ·T0/κ, delta method) to the
    optimiser's parameters and covariance."""
    names = [p.name for p in params]
    if "kappa" not in names:
        return params, z, cov
    i = names.index("kappa")
    rows, extra, zs = [], [], []
    if "T1_over_kappa" in names:
        row = np.zeros(len(z))
        row[i] = row[names.index("T1_over_kappa")] = 1.0
        rows.append(row)
        extra.append(_T1)
        zs.append(float(row @ z))
    if "T0_over_kappa" in names:
        j = names.index("T0_over_kappa")
        kappa, ratio = math.exp(z[i]), float(z[j])
        row = np.zeros(len(z))
        row[i], row[j] = kappa * ratio, kappa  # ∂T0/∂log κ, ∂T0/∂(T0/κ)
        rows.append(row)
        extra.append(_T0)
        zs.append(kappa * ratio)
    if not rows:
        return params, z, cov
    a = np.vstack([np.eye(len(z)), *rows])
    return [*params, *extra], np.concatenate([z, zs]), a @ cov @ a.T


def covariance(jac: np.ndarray, chi2: float, dof: int) -> np.ndarray:
    """(JᵀJ)⁻¹ of the whitened Jacobian, scaled by χ²/dof when above 1."""
    scale = max(1.0, chi2 / max(dof, 1))
    try:
        return np.linalg.pinv(jac.T @ jac) * scale
    except np.linalg.LinAlgError:
        return np.full((jac.shape[1], jac.shape[1]), np.inf)


def intervals(params: list[FitParameter], z: np.ndarray, cov: np.ndarray) -> dict:
    sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    out = {}
    for j, p in enumerate(params):
        lo_z, hi_z = z[j] - 1.96 * sd[j], z[j] + 1.96 * sd[j]
        val = p.from_z(z[j])
        if p.periodic:
            val = val % (2 * math.pi)
            lo, hi = val - 1.96 * sd[j], val + 1.96 * sd[j]
        else:
            lo = p.from_z(max(lo_z, p.z_bounds()[0])) if p.log else max(lo_z, p.lower)
            hi = p.from_z(min(hi_z, p.z_bounds()[1])) if p.log else min(hi_z, p.upper)
        unconstrained = not np.isfinite(sd[j]) or sd[j] > 5 * max(abs(p.step) * 20, 1.0)
        zb = p.z_bounds()
        cut = [] if p.periodic else [side for side, hit in (("low", lo_z <= zb[0]),
                                                              ("high", hi_z >= zb[1])) if hit]
        out[p.name] = {"value": float(val), "low": float(lo), "high": float(hi),
                       "unit": p.unit, "sd_optimiser_units": float(sd[j]),
                       "log": p.log, "at_bound": bool(not p.periodic and (
                           abs(z[j] - zb[0]) < 1e-9 or abs(z[j] - zb[1]) < 1e-9)),
                       "interval_cut_at_bound": cut,
                       "unconstrained": bool(unconstrained)}
    return out


def pairs(params: list[FitParameter], z: np.ndarray, cov: np.ndarray) -> list[dict]:
    sd = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
    corr = cov / np.outer(sd, sd)
    out = []
    for i in range(len(params)):
        for j in range(i + 1, len(params)):
            rho = float(corr[i, j])
            if not abs(rho) >= PAIR_CORRELATION or "T1_over_kappa" in (params[i].name,
                                                                         params[j].name):
                continue  # T1/κ is the optimiser's coordinate; pairs are of physical ones
            sub = cov[np.ix_([i, j], [i, j])]
            w, v = np.linalg.eigh(sub)
            d = v[:, 0] / np.max(np.abs(v[:, 0]))
            pi, pj = params[i], params[j]
            val_z = float(d @ z[[i, j]])
            sd_c = float(math.sqrt(max(w[0], 0)) / np.max(np.abs(v[:, 0])))
            if pi.log and pj.log:
                name = f"{pi.name}^{d[0]:.2f} · {pj.name}^{d[1]:.2f}"
                value, lo, hi = (math.exp(val_z), math.exp(val_z - 1.96 * sd_c),
                                 math.exp(val_z + 1.96 * sd_c))
            else:
                fi = f"log {pi.name}" if pi.log else pi.name
                fj = f"log {pj.name}" if pj.log else pj.name
                name = f"{d[0]:.2f} {fi} {'+' if d[1] >= 0 else '−'} {abs(d[1]):.2f} {fj}"
                value, lo, hi = val_z, val_z - 1.96 * sd_c, val_z + 1.96 * sd_c
            out.append({"pair": [pi.name, pj.name], "correlation": rho,
                        "determined_combination": name, "value": value, "low": lo,
                        "high": hi, "note": f"{pi.name} and {pj.name} are only determined "
                        f"together (correlation {rho:+.2f}); their intervals alone are "
                        "wide along the other direction"})
    return out
