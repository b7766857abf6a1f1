"""Writing a fit (fit.json, fit_params.toml, figures, fit_report.html) and a population.

Every folder is staged and moved in only when complete (:mod:`flagella.io.outputs`);
``fit.json`` lists the files of its folder, so a batch that was killed knows which
recordings are finished (:func:`is_complete`).
"""

from __future__ import annotations

import html
import json
import math
from pathlib import Path

__all__ = ["write_fit_outputs", "is_complete", "population_row", "write_population",
           "model_record"]


def model_record(options=None) -> dict:
    """The fitted model's discretisation and drag as ``fit.json`` records them (``model``):
    ``hydrodynamics`` and, with the wall, ``height_um`` (µm)."""
    from flagella.simulation.params import SimOptions

    o = options or SimOptions()
    rec = {"discretisation": o.discretisation, "hydrodynamics": o.hydrodynamics}
    if o.hydrodynamics == "wall":
        rec["height_um"] = float(o.height_um)
    if o.hydrodynamics != "rft":
        rec["filament_radius_um"] = float(o.filament_radius_um)
    return rec


def is_complete(folder: Path) -> bool:
    """True when ``folder/fit.json`` exists and every file it lists is there."""
    f = Path(folder) / "fit.json"
    if not f.is_file():
        return False
    try:
        files = json.loads(f.read_text()).get("files", [])
    except (OSError, ValueError):
        return False
    return all((Path(folder) / n).is_file() for n in files)


def _fmt(v, nd=3):
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.{nd}g}" if math.isfinite(v) else "–"
    return html.escape(str(v))


#: The targets of the report's table, in words, with their units (key of fit.json).
_TARGET_WORDS = (("beat_hz", "beat frequency (Hz)"), ("wavelength_um", "wavelength λ (µm)"),
                 ("c1_per_um", "first-harmonic amplitude C1 (1/µm)"),
                 ("c2_over_c1", "second harmonic relative to the first, C2/C1"),
                 ("phi_rad", "second-harmonic phase φ (rad)"),
                 ("rotation_hz", "rotation velocity Ω (Hz, counter-clockwise +)"))


def _drag_words(model: dict | None) -> str:
    h = (model or {}).get("hydrodynamics", "rft")
    words = {"rft": "resistive-force theory", "stokeslet": "regularised Stokeslets (free "
             "space)", "wall": "regularised Stokeslets above a no-slip wall"}.get(h, h)
    if h == "wall":
        words += f", beat plane {model['height_um']:g} µm above it"
    return words


def _report_html(d: dict, figures: list[tuple[str, str]]) -> str:
    """fit_report.html: every quantity and parameter in words with its unit (fit.json keeps
    the keys)."""
    from flagella.fitting.figures import _combination, _pretty

    t, a = d["targets"], d["achieved"]
    rows = "".join(
        f"<tr><td>{html.escape(words)}</td><td>{_fmt(t.get(k))}</td><td>{_fmt(a.get(k))}"
        f"</td></tr>" for k, words in _TARGET_WORDS)
    rows += ("<tr><td>distance between the principal modes of recording and model</td>"
             f"<td>0</td><td>{_fmt(a['mode_distance'])}</td></tr>")
    iv = "".join(
        f"<tr><td>{html.escape(_pretty(k))}</td><td>{_fmt(v['value'])}</td><td>"
        f"[{_fmt(v['low'])}, {_fmt(v['high'])}]</td><td>"
        f"{html.escape('' if v['unit'] in ('1', '') else v['unit'])}</td></tr>"
        for k, v in d["intervals"].items() if isinstance(v, dict))
    pairs = "".join(
        f"<li>{html.escape(_pretty(p['pair'][0]))} and {html.escape(_pretty(p['pair'][1]))} "
        f"are determined only together (correlation {p['correlation']:+.2f}); their "
        f"intervals alone are wide along the other direction: <b>"
        f"{html.escape(_combination(p))}</b></li>"
        for p in d["identifiability"]) or "<li>none</li>"
    conf = "".join(f"<li>{html.escape(c['message'])}</li>" for c in d["conflicts"]) \
        or "<li>none: every target is met within 2 s.d.</li>"
    figs = "".join(f'<figure><img src="{f}" style="max-width:100%"><figcaption>'
                   f"{html.escape(c)}</figcaption></figure>" for f, c in figures)
    budget = html.escape(d["rotation_budget"].get("statement", ""))
    sel = d.get("model_selection") or {}
    sel_rows = "".join(
        f"<tr><td>{html.escape(', '.join(c['extensions']) or 'base')}</td><td>{c['k']}</td>"
        f"<td>{_fmt(c['aic_predicted'], 5)}</td><td>{_fmt(c.get('aic'), 5)}</td></tr>"
        for c in sel.get("candidates", []))
    tr = html.escape((d.get("time_resolved") or {}).get("statement", "not run"))
    return f"""<!doctype html><html><head><meta charset="utf-8"><title>Fit report</title>
<style>body{{font-family:sans-serif;max-width:960px;margin:auto}}td,th{{padding:2px 8px}}
table{{border-collapse:collapse}}tr:nth-child(even){{background:#f4f4f4}}</style></head><body>
<h1>Fit of the active-filament model</h1>
<p>Source: <code>{html.escape(str(d.get('source', '')))}</code> (its analysis:
<a href="analysis/report.html">analysis/report.html</a>); parameters in
<code>fit_params.toml</code> (<code>flagella simulate --config fit_params.toml</code>).
Drag of the fitted model: {html.escape(_drag_words(d.get('model')))}.</p>
<h2>Targets and what the fitted model reaches</h2>
<table><tr><th>quantity</th><th>recording</th><th>model</th></tr>{rows}</table>
<h2>Fitted parameters (95 % intervals)</h2>
<p>{html.escape(d['intervals'].get('method', ''))}</p>
<table><tr><th>parameter</th><th>value</th><th>95 %</th><th>unit</th></tr>{iv}</table>
<h2>Determined only together</h2><ul>{pairs}</ul>
<h2>Conflicts</h2><ul>{conf}</ul>
<h2>Rotation budget</h2><p>{budget}</p>
<h2>Model selection</h2><p>{html.escape(sel.get('criterion', ''))};
{html.escape(sel.get('statement', sel.get('note', '')))}</p>
<table><tr><th>extensions</th><th>k</th><th>AIC predicted</th><th>AIC achieved</th></tr>
{sel_rows}</table>
<h2>Time-resolved fit</h2><p>{tr}</p>
{figs}
</body></html>
"""


def write_fit_outputs(exp, fit, out: str | Path, *, model_options=None) -> dict:
    """Write one fit into ``out`` (staged); returns the fit.json dict.

    ``model_options``: the SimOptions of the fitted model (recorded as ``model``)."""
    import matplotlib.pyplot as plt

    from flagella.fitting.figures import FIT_FIGURES
    from flagella.fitting.timeresolved import fig_time_resolved
    from flagella.io.atomic import atomic_path, write_json, write_text
    from flagella.io.outputs import staged_output_dir
    from flagella.report.outputs import write_analysis_outputs
    from flagella.simulation.params import params_to_toml

    out = Path(out)
    d = fit.to_dict()
    d["source"] = exp.recording.source
    d["model"] = model_record(model_options)
    written: list[tuple[str, str]] = []
    with staged_output_dir(out) as st:
        extra = [("fit_time_resolved", "Time-resolved fit: the model's Ω(t) with T2(t), ψ(t) "
                  "fitted per window, and with them frozen, against the measured Ω(t)",
                  fig_time_resolved)]
        for stem, caption, fn in (*FIT_FIGURES, *extra):
            fig = fn(exp, fit)
            if fig is None:
                continue
            with atomic_path(st / f"{stem}.png") as tmp:
                fig.savefig(tmp, dpi=100)
            plt.close(fig)
            written.append((f"{stem}.png", caption))
        write_text(st / "fit_params.toml", params_to_toml(fit.params))
        write_text(st / "fit_report.html", _report_html(d, written))
        # the recording's own analysis (summary, results, report.html linking back here)
        write_analysis_outputs(exp, st / "analysis")
        d["files"] = [f for f, _ in written] + ["fit_params.toml", "fit_report.html",
                                                "analysis/report.html", "fit.json"]
        write_json(st / "fit.json", d)
    return d


def population_row(name: str, d: dict) -> dict:
    """One line of the population table from a fit.json dict."""
    iv = d["intervals"]
    row = {"name": name, "source": d.get("source")}
    for k in ("kappa", "T1", "T2_over_T1", "psi", "wavelength_over_length", "tip_um"):
        if k in iv:
            row[k] = iv[k]["value"]
            row[f"{k}_low"] = iv[k]["low"]
            row[f"{k}_high"] = iv[k]["high"]
    if "psi" in iv and d["targets"].get("phi_rad") is not None:
        dpsi = math.remainder(iv["psi"]["value"] - d["targets"]["phi_rad"], 2 * math.pi)
        half = 0.5 * (iv["psi"]["high"] - iv["psi"]["low"])
        row.update({"psi_minus_phi": dpsi, "psi_minus_phi_low": dpsi - half,
                    "psi_minus_phi_high": dpsi + half})
    a, t = d["achieved"], d["targets"]
    row.update({"mode_distance": a["mode_distance"], "c1_per_um": t["c1_per_um"],
                "c1_model_per_um": a["c1_per_um"], "c2_over_c1": t["c2_over_c1"],
                "c2_over_c1_model": a["c2_over_c1"], "rotation_hz": t.get("rotation_hz"),
                "rotation_model_hz": a["rotation_hz"],
                "pairs": "; ".join(p["determined_combination"] for p in d["identifiability"]),
                "conflicts": len(d["conflicts"])})
    return row


def write_population(rows: list[dict], out: str | Path) -> dict:
    """population.csv, population.json and population.png in ``out``."""
    import matplotlib.pyplot as plt
    import pandas as pd

    from flagella.fitting.figures import fig_population
    from flagella.io.atomic import atomic_path, write_json, write_text

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    df = pd.DataFrame(rows)
    write_text(out / "population.csv", df.to_csv(index=False))
    write_json(out / "population.json", {"cells": rows})
    fig = fig_population(rows)
    with atomic_path(out / "population.png") as tmp:
        fig.savefig(tmp, dpi=100)
    plt.close(fig)
    return {"csv": out / "population.csv", "figure": out / "population.png"}
