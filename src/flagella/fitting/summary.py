"""A finished fit put into words and numbers: the intervals and identifiable pairs, the
targets beside what the model reached, the conflicts, the rotation budget and the
warnings where the fit stops short (:class:`~flagella.fitting.result.FitResult`)."""

from __future__ import annotations

import numpy as np

from flagella.fitting.budget import conflicts as find_conflicts
from flagella.fitting.budget import rotation_budget
from flagella.fitting.objective import rotation_tolerance_hz
from flagella.fitting.problem import FitProblem
from flagella.fitting.result import FitResult
from flagella.fitting.targets import align_modes, mode_distance_n
from flagella.fitting.uncertainty import covariance, intervals, pairs, reported

__all__ = ['assemble_result', 'intervals_and_pairs', 'stop_warnings', 'targets_and_achieved']


def intervals_and_pairs(su: FitProblem, p_all, values, r_fin, jac) -> tuple[dict, list, int, float]:
    """Intervals (and parameters ending at a bound) and identifiable pairs."""
    chi2 = float(r_fin @ r_fin)
    dof = len(r_fin) - len(p_all)
    z = np.array([p.to_z(values[p.name]) for p in p_all])
    p_rep, z_rep, cov = reported(p_all, z, covariance(jac, chi2, dof))
    iv = intervals(p_rep, z_rep, cov)
    iv["method"] = (
        "95 %: ±1.96 s.d. of the linearised covariance (JᵀJ)⁻¹ of the whitened residuals "
        "at the optimum (targets' covariance from a block bootstrap over "
        f"{su.boot['info']['block_s']:g}-s blocks, {su.boot['info']['n_boot']} draws, plus "
        "the model tolerance), scaled by χ²/dof = "
        f"{chi2 / max(dof, 1):.2f} when above 1; log-parameters multiplicative")
    iv["at_bound"] = [k for k, v in iv.items() if isinstance(v, dict) and v.get("at_bound")]
    return iv, pairs(p_rep, z_rep, cov), dof, chi2


def targets_and_achieved(su: FitProblem, final, chi2, dof) -> tuple[dict, dict]:
    m, iref, boot = su.m, su.iref, su.boot
    al = align_modes(m.modes, m.s_um, final["modes"], final["s_um"])
    phi0, k2 = m.phase_line()
    targets = {
        "beat_hz": su.beat["beat_hz"], "beat": {k: v for k, v in su.beat.items()
                                                 if k != "frequency_hz"},
        "fundamental_hz": m.beat_hz, "wavelength_um": m.wavelength_um,
        "second_harmonic_wavelength_um": float(2 * np.pi / k2) if k2 > 1e-3 else None,
        "phi_at_first_point_rad": phi0, "phase_measured": su.phase_measured,
        "flagellum_length_um": su.length_tracked, "s0_um": float(m.s_profile_um[iref]),
        "c1_per_um": float(m.c1_per_um[iref]), "c2_over_c1": float(m.c2_over_c1[iref]),
        "phi_rad": float(m.phi_rad[iref]), "rotation_hz": su.rot,
        "junction_rad": su.junction_rad,
        "rotation_tolerance_hz": None if su.rot is None else rotation_tolerance_hz(su.rot),
        "profile": m.summary(),
        "profile_sd": {"c1_per_um": (np.std(boot["c1"], axis=0) * m.c1_per_um).tolist(),
                       "c2_over_c1": np.std(boot["r21"], axis=0).tolist(),
                       "phi_rad": np.sqrt(np.mean(boot["phi"] ** 2, axis=0)).tolist()},
        "scatter": {"sd_rotation_hz": (float(np.std(boot["rotation"]))
                                       if "rotation" in boot else None), **boot["info"]},
    }
    achieved = {
        "beat_hz": final["beat_hz"], "wavelength_um": final["wavelength_um"],
        "c1_per_um": float(final["c1"][iref]),
        "c2_over_c1": float(final["c2"][iref] / final["c1"][iref]),
        "phi_rad": float(final["phi"][iref]), "rotation_hz": final["rotation_hz"],
        "junction_rad": final.get("junction_rad"),
        "mode_distance": mode_distance_n(m.modes, al, 2),
        "mode_distance_3": mode_distance_n(m.modes, al, su.n_modes),
        "chi2": chi2, "dof": dof,
        "profile": {"s_um": m.s_profile_um.tolist(), "c1_per_um": final["c1"].tolist(),
                    "c2_per_um": final["c2"].tolist(),
                    "c2_over_c1": (final["c2"] / final["c1"]).tolist(),
                    "phi_rad": final["phi"].tolist(),
                    "local_phase_rad": final["phase"].tolist(),
                    "phi_slope_per_um": final["phi_slope_per_um"]},
    }
    return targets, achieved


def stop_warnings(su: FitProblem, iv: dict, achieved: dict, stage1: dict, stage2: dict
                  ) -> list[str]:
    """Where the fit stops short: a parameter or its interval at its search bound, an
    evaluation budget used up, the rotation outside its tolerance."""
    out = []
    for name in iv["at_bound"]:
        v = iv[name]
        out.append(f"{name} ended at its bound ({v['value']:.3g} {v['unit']}); "
                   "the data push it beyond the model's range")
    for name, v in iv.items():
        if isinstance(v, dict) and v.get("interval_cut_at_bound") and not v.get("at_bound"):
            sides = " and ".join(v["interval_cut_at_bound"])
            out.append(f"the 95 % interval of {name} reaches the search bound at its {sides} "
                       f"end ([{v['low']:.3g}, {v['high']:.3g}] {v['unit']}): the data do not "
                       "bound it there")
    for label, st in (("stage 1", stage1), ("stage 2", stage2)):
        if st.get("stopped") == "evaluation_budget":
            out.append(f"{label} stopped at its evaluation budget ({st['evaluations']} model "
                       f"runs of max_evaluations={st['max_evaluations']}) before converging: "
                       "the optimum may lie further; raise --max-evaluations")
    rot, got = su.rot, achieved.get("rotation_hz")
    if rot is not None and got is not None:
        tol = rotation_tolerance_hz(rot)
        sd = (su.boot.get("rotation") if isinstance(su.boot, dict) else None)
        scatter = float(np.std(sd)) if sd is not None and len(sd) else 0.0
        allowed = 2 * float(np.hypot(tol, scatter))
        if abs(got - rot) > allowed:
            out.append(f"the fitted rotation ({got:+.3f} Hz) is outside the tolerance of the "
                       f"measured one ({rot:+.3f} Hz ± {allowed:.3f} Hz, twice the model "
                       "tolerance and the scatter over time): the model does not reach the "
                       "cell's rotation with these parameters")
    return out


def assemble_result(exp, su: FitProblem, values, p_all, obj, final, r_fin, jac, iv, prs, dof, chi2,
                    stage1, stage2, sel) -> FitResult:
    """Targets and what was reached, conflicts, the rotation budget, warnings."""
    targets, achieved = targets_and_achieved(su, final, chi2, dof)
    z = np.array([p.to_z(values[p.name]) for p in p_all])
    confl = find_conflicts(obj, final, su.m, su.iref, su.rot, jac, r_fin, p_all, values,
                           su.to_params, su.spec, z)
    budget = rotation_budget(exp, su.m, final, su.rot, su.start, su.beat["beat_hz"])
    warnings = [c["message"] for c in confl]
    warnings += stop_warnings(su, iv, achieved, stage1, stage2)
    return FitResult(params=su.to_params(values), start_um=su.start, targets=targets,
                     achieved=achieved, values={k: float(v) for k, v in values.items()},
                     intervals=iv, identifiability=prs, conflicts=confl,
                     rotation_budget=budget, stage1=stage1, stage2=stage2, final=final,
                     measured=su.m, warnings=warnings, model_selection=sel)
