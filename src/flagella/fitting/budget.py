"""What the fitted model misses and why: conflicts between targets and the rotation budget.

* :func:`conflicts`: every target missed by more than 2 s.d. (r.m.s. over its components);
  for Ω, the smallest whitened change of the waveform residuals that brings Ω to the
  measurement (a linear step, checked by one run) says what the rotation needs.
* :func:`rotation_budget`: the torque balance (:mod:`flagella.theory.balance`) on the
  measured and the simulated shapes, and on the two-harmonic waveform rebuilt from the
  measured profiles with the data's own k2 and φ referenced to the first tracked point
  (s = 0), one component at a time replaced by the model's.
"""

from __future__ import annotations

import math

import numpy as np

from flagella.errors import ParameterError
from flagella.fitting.evaluate import evaluate_model
from flagella.fitting.targets import align_modes, mode_distance_n

__all__ = ["conflicts", "rotation_budget"]

_LABEL = {"modes": "the principal modes", "c1": "C1(s)", "r21": "C2/C1(s)", "phi": "φ(s)",
          "c0": "the mean curvature C0(s)", "rotation": "the rotation Ω",
          "junction": "the junction angle (first tracked segment against the head axis)"}


def conflicts(obj, final, m, iref, rot, jac, r_fin, p_all, values, to_params, spec, z):
    """Targets missed by more than 2 s.d.; for Ω, what a constrained step says it needs."""
    out = []
    chi = obj.chi2_by_target(final)
    for c, (x2, n) in chi.items():
        rms = math.sqrt(x2 / max(n, 1))
        if rms > 2.0:
            out.append({"targets": [c], "kind": "misfit", "rms_sd": rms,
                        "message": f"{_LABEL[c]} missed by {rms:.1f} s.d. (r.m.s.)"})
    if rot is None or "rotation" not in obj.comps:
        return out
    om = final["rotation_hz"]
    f = math.sqrt(obj.cov[-1, -1])
    if abs(om - rot) <= 2 * f:
        return out
    # smallest whitened change of the waveform residuals that brings Ω to the measurement:
    # minimise |J_w Δz + r_w|² over the waveform rows subject to the Ω row reaching 0
    jw, rw = jac[:-1], r_fin[:-1]
    jo = jac[-1]
    ro = r_fin[-1]
    a = jw.T @ jw + 1e-9 * np.eye(len(z))
    kkt = np.block([[a, jo[:, None]], [jo[None, :], np.zeros((1, 1))]])
    rhs = np.concatenate([-jw.T @ rw, [-ro]])
    try:
        dz = np.linalg.lstsq(kkt, rhs, rcond=None)[0][:-1]
    except np.linalg.LinAlgError:
        return out
    zc = np.clip(z + dz, [p.z_bounds()[0] for p in p_all], [p.z_bounds()[1] for p in p_all])
    vals = {**values, **{p.name: p.from_z(v) for p, v in zip(p_all, zc, strict=True)}}
    try:
        e = evaluate_model(to_params(vals), spec)
    except ParameterError as exc:  # the step leaves the model's valid range
        e = {"error": str(exc)}
    entry = {"targets": ["rotation"], "kind": "rotation vs waveform",
             "rotation_measured_hz": rot, "rotation_fitted_hz": om,
             "rotation_sd_hz": f}
    if "error" not in e:
        ch = obj.chi2_by_target(e)
        worse = {c: ch[c][0] - chi[c][0] for c in ch if c != "rotation"}
        culprits = sorted(worse, key=lambda c: -worse[c])
        r21_need = float(e["c2"][iref] / e["c1"][iref])
        al = align_modes(m.modes, m.s_um, e["modes"], e["s_um"])
        entry.update({
            "targets": ["rotation"] + [c for c in culprits if worse[c] > 4.0][:2],
            "with_rotation_enforced": {
                "rotation_hz": e["rotation_hz"], "c2_over_c1": r21_need,
                "phi_rad": float(e["phi"][iref]), "mode_distance":
                mode_distance_n(m.modes, al, 2), "c1_per_um": float(e["c1"][iref]),
                "chi2_increase": worse,
                "values": {k: float(v) for k, v in vals.items()}},
        })
        msg = (f"Ω = {rot:.3f} Hz is not reached (model {om:.3f} ± {f:.3f} Hz): a model "
               f"turning at {e['rotation_hz']:.3f} Hz needs C2/C1 = {r21_need:.2f} and "
               f"φ = {float(e['phi'][iref]):.2f} rad at s = {m.s_profile_um[iref]:.1f} µm, "
               f"mode distance {entry['with_rotation_enforced']['mode_distance']:.3f}; the "
               f"waveform gives C2/C1 = {m.c2_over_c1[iref]:.2f}, φ = "
               f"{m.phi_rad[iref]:.2f} rad")
        if culprits and worse[culprits[0]] > 4.0:
            msg += "; it conflicts most with " + " and ".join(
                _LABEL[c] for c in culprits[:2] if worse[c] > 4.0)
    else:
        msg = (f"Ω = {rot:.3f} Hz is not reached (model {om:.3f} Hz) and the step towards "
               f"it fails ({e['error']})")
    entry["message"] = msg
    out.append(entry)
    return out


def _harmonic_components(c1, c2, phase, s_um, k_per_um) -> dict:
    """C1, C2 (profile means, 1/µm), φ0 at s = 0 and λ2 of a measured or simulated profile:
    the local phase 2θ1 − θ2 = φ0 + (k2 − 2k) s fitted by a C2²-weighted line."""
    ph = np.unwrap(np.asarray(phase, dtype=float))
    w = np.sqrt(np.maximum(np.asarray(c2, dtype=float), 1e-12) ** 2)
    slope, icpt = np.polyfit(np.asarray(s_um, dtype=float), ph, 1, w=w)
    k2 = 2 * k_per_um + slope
    return {"c1": float(np.mean(c1)), "c2": float(np.mean(c2)),
            "phi": float(np.angle(np.exp(1j * icpt))),
            "lambda2": float(2 * np.pi / k2) if k2 > 1e-3 else None}


def rotation_budget(exp, m, final, rot, start, beat_hz):
    """Which part of the waveform carries the rotation the model misses.

    The torque balance is evaluated on the measured and on the simulated tracked shapes,
    and on the two-harmonic waveform C1 cos(ks − ωt) + C2 cos(k2 s − 2ωt + φ0) rebuilt from
    the measured profiles (C1, C2 their means along s, k2 and φ0 from the local phase's
    line along s: the data's own k2, φ at the first tracked point, so no arbitrary s0),
    replacing one measured component at a time (C1, C2, φ0, λ2, C0) by the fitted model's:
    the change says how much of the gap that component carries. ``beat_hz``: the beat
    rate the model runs at, Hz.
    """
    from flagella.theory import torque_balance_small_curvature

    pred = exp.summary.get("predicted_rotation_hz") or {}
    meas_shapes = pred.get("balance_midlines")
    if meas_shapes is None and exp.kymograph.points_um is not None \
            and exp.tether_um is not None:
        from flagella.theory import torque_balance_midlines

        meas_shapes = torque_balance_midlines(exp.kymograph.points_um, fps=exp.recording.fps,
                                              tether_um=exp.tether_um,
                                              beat_hz=beat_hz).rotation_hz
    k = m.wavenumber_per_um
    comp_m = {**_harmonic_components(m.c1_per_um, m.c2_per_um, m.local_phase_rad,
                                     m.s_profile_um, k), "c0": float(m.c0_per_um)}
    comp_s = {**_harmonic_components(final["c1"], final["c2"], final["phase"],
                                     m.s_profile_um, k), "c0": float(final["c0_per_um"])}
    length = float(m.s_um[-1] - m.s_um[0])

    def bal(c):
        return torque_balance_small_curvature(
            c1_per_um=c["c1"], c2_per_um=c["c2"], phi_rad=c["phi"], c0_per_um=c["c0"],
            wavelength_um=m.wavelength_um, length_um=length, beat_hz=beat_hz,
            head_offset_um=start, wavelength2_um=c["lambda2"]).rotation_hz

    om_m, om_s = bal(comp_m), bal(comp_s)
    by = {kk: om_m - bal({**comp_m, kk: comp_s[kk]}) for kk in comp_m}
    carried = max(by, key=lambda kk: abs(by[kk])) if by else None
    out = {
        "measured_rotation_hz": rot,
        "fitted_rotation_hz": final["rotation_hz"],
        "balance_on_measured_shapes_hz": meas_shapes,
        "balance_on_simulated_shapes_hz": final.get("balance_hz"),
        "balance_of_measured_harmonics_hz": om_m,
        "balance_of_fitted_harmonics_hz": om_s,
        "harmonics_measured": comp_m, "harmonics_fitted": comp_s,
        "harmonics_method": "two-harmonic small-curvature balance with each profile's own "
                            "k2 and φ at the first tracked point (local-phase line along s)",
        "lost_by_taking_the_model_component_hz": by,
        "carried_by": carried,
        "phi_slope_measured_rad_per_um": m.phi_slope_per_um,
        "phi_slope_fitted_rad_per_um": final["phi_slope_per_um"],
        "k2_estimate_per_um": float(m.wavenumber2_per_um), "k_per_um": k,
        "beat_hz": beat_hz,
    }
    if meas_shapes is not None and final.get("balance_hz") is not None:
        gap = meas_shapes - final["balance_hz"]
        out["shape_gap_hz"] = gap
        out["statement"] = (
            f"torque balance: measured shapes {meas_shapes:.3f} Hz, simulated shapes "
            f"{final['balance_hz']:.3f} Hz (gap {gap:+.3f} Hz); of the rebuilt waveform, "
            f"{_COMP[carried]} carries most of it ({by[carried]:+.3f} Hz when replaced by "
            f"the model's); λ2 measured {_um(comp_m['lambda2'])}, model "
            f"{_um(comp_s['lambda2'])}")
    else:
        out["statement"] = (
            f"harmonic balance: measured {om_m:.3f} Hz, fitted {om_s:.3f} Hz; {_COMP[carried]} "
            f"carries most of the difference ({by[carried]:+.3f} Hz)")
    return out


def _um(v):
    return "undetermined" if v is None else f"{v:.1f} µm"


_COMP = {"c1": "C1", "c2": "the second-harmonic amplitude C2", "phi": "the phase φ0",
         "lambda2": "the second harmonic's wavelength", "c0": "the mean curvature C0",
         None: "no component"}
