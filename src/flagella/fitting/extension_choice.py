"""The model extensions (static moment, junction angle, amplitude ramps, mean shape)
chosen at the optimum by the information criterion (:mod:`~flagella.fitting.selection`):
every combination predicted from the Jacobian, the best one fitted and kept when its AIC is
lower."""

from __future__ import annotations

import time

from flagella.errors import AnalysisError
from flagella.fitting import selection
from flagella.fitting.evaluate import ModelRunner, evaluate_model
from flagella.fitting.problem import FitProblem
from flagella.fitting.stages import jacobian_at, optimise

__all__ = ['choose_extensions']


def choose_extensions(su: FitProblem, values, p_all, obj, *, client, bar_for, say,
                      max_evaluations, extensions):
    """AIC over the base model and every combination of ``extensions`` (see
    :mod:`~flagella.fitting.selection`). Returns the kept values, parameters, the final
    evaluation, its whitened residual and Jacobian, and the fit.json entry."""
    t0 = time.perf_counter()
    ext_params = [p for c in extensions for p in selection.extension_parameters((c,))]
    say("model selection: Jacobian at the optimum and of " + ", ".join(extensions or ["—"]))
    run = ModelRunner(su.spec, client, bar_for("selection", len(p_all) + len(ext_params)))
    final = evaluate_model(su.to_params(values), su.spec, with_shapes=True)
    if "error" in final:
        raise AnalysisError(f"the fitted model cannot be simulated: {final['error']}")
    r0 = obj(final)
    jac, _ = jacobian_at(su, run, obj, p_all, values, r0)
    entry = {"criterion": selection.CRITERION, "candidates": [], "chosen": [],
             "evaluations": run.count}
    if not extensions or "rotation" not in obj.comps:
        entry["note"] = "no extension offered" if not extensions else \
            "extensions are chosen only against a measured rotation"
        return values, p_all, final, r0, jac, entry
    vals_ext = {**values, **{p.name: 0.0 for p in ext_params}}
    jac_e, _ = jacobian_at(su, run, obj, ext_params, vals_ext, r0)
    cols = {p.name: jac_e[:, j] for j, p in enumerate(ext_params)}
    chi2_base = float(r0 @ r0)
    rows = []
    for combo in selection.candidates({c: None for c in extensions}):
        k = len(p_all) + len(selection.extension_parameters(combo))
        x2 = chi2_base if not combo else selection.predicted_chi2(r0, jac, cols, combo)
        rows.append({"extensions": list(combo), "k": k, "chi2_predicted": x2,
                     "aic_predicted": selection.aic(x2, k)})
    best = min(rows, key=lambda r: r["aic_predicted"])
    rows[0].update({"chi2": chi2_base, "aic": selection.aic(chi2_base, rows[0]["k"])})
    out = (values, p_all, final, r0, jac)
    if best["extensions"]:
        combo = tuple(best["extensions"])
        say(f"model selection: fitting the model with {', '.join(combo)}")
        plist = p_all + selection.extension_parameters(combo)
        run2 = ModelRunner(su.spec, client, bar_for("extended", max_evaluations))
        res = optimise(run2, obj, plist, vals_ext, su.to_params, max_evaluations)
        vals2 = {**values, **{p.name: p.from_z(zj) for p, zj in zip(plist, res.z, strict=True)}}
        fin2 = evaluate_model(su.to_params(vals2), su.spec, with_shapes=True)
        r2 = obj(fin2) if "error" not in fin2 else None
        if r2 is not None:
            x2 = float(r2 @ r2)
            best.update({"chi2": x2, "aic": selection.aic(x2, best["k"]),
                         "evaluations": res.evaluations})
            if best["aic"] < rows[0]["aic"]:
                jac2, _ = jacobian_at(su, run2, obj, plist, vals2, r2)
                out = (vals2, plist, fin2, r2, jac2)
                entry["chosen"] = list(combo)
        entry["evaluations"] += run2.count
    entry["candidates"] = rows
    entry["wall_time_s"] = time.perf_counter() - t0
    entry["statement"] = (
        "chosen: " + (", ".join(entry["chosen"]) if entry["chosen"] else "the base model")
        + f" (AIC {rows[0]['aic']:.1f} for the base"
        + (f", {best['aic']:.1f} achieved with {', '.join(best['extensions'])}"
           if "aic" in best and best["extensions"] else "") + ")")
    return (*out, entry)
