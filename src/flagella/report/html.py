"""The analysis report: one HTML page with the summary and the paper's figures as PNGs."""

from __future__ import annotations

import html
import os
import re
from pathlib import Path

from flagella.io.atomic import write_text

__all__ = ["write_report", "write_population_report", "start_figures"]

_CSS = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;
color:#222}
h1{font-size:1.5em} h2{font-size:1.15em;margin-top:1.8em}
table{border-collapse:collapse} td,th{padding:2px 10px;border-bottom:1px solid #ddd;
text-align:left;vertical-align:top} th{width:34%;font-weight:600}
figure{margin:1.2em 0} img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.9em;color:#555} .warn{color:#a60}
"""


def _fmt(v) -> str:
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.4g}"
    return html.escape(str(v))


def _source_label(source: str) -> str:
    """The input's folder and file name, so that identically named inputs (e.g. many
    ``curvature.npy``) get distinguishable titles."""
    p = Path(str(source))
    return f"{p.parent.name}/{p.name}" if p.parent.name else p.name


#: Tracking quality-control files, with what each shows.
_QC_FILES = {
    "tracking/tracking_contact_sheet.png": "contact sheet: tracked midlines drawn over frames "
                                           "across the recording",
    "tracking/tracking_overlay.gif": "animation of the tracked midline over the video",
    "tracking/quality.csv": "per-frame table: tracked or not, why, tracked length, threshold",
    "tracking/midlines.csv": "the tracked midlines",
}


def _tracking_links(out: Path) -> list[str]:
    """Relative links to the tracking QC files beside the report, when present.

    The report may be written in a staging folder (``.NAME.staging-*`` beside the final
    folder NAME, see ``io/outputs.py``); the tracking files are then in the final folder.
    """
    roots = _final_roots(out)
    return [f for f in _QC_FILES if any((r / f).exists() for r in roots)]


def _final_roots(out: Path) -> list[Path]:
    """``out`` and, when it is a staging folder (``.NAME.staging-*``), the final NAME."""
    roots = [out]
    m = re.match(r"^\.(.+)\.staging-", out.name)
    if m:
        roots.append(out.parent / m.group(1))
    return roots


def _fit_link(out: Path) -> str | None:
    """``../fit_report.html`` when this report is the analysis of a ``flagella fit`` run
    (written into the fit's ``analysis/`` folder), else None."""
    return "../fit_report.html" if any(
        (r.parent / "fit_report.html").exists() for r in _final_roots(out)) else None


def _ci(v) -> str:
    """`` [low, high]`` (95 % interval) or nothing."""
    if not v or any(x is None for x in v):
        return ""
    return f" [{v[0]:.4g}, {v[1]:.4g}]"


#: Words for the predicted rotations of ``summary["predicted_rotation_hz"]``.
PREDICTION_WORDS = {
    "eq4": "closed form of eq. 4 as printed",
    "corrected": "closed form, corrected (straight rod, eq. S7)",
    "exact": "exact resistive-force theory of the two harmonics, straight rod (eq. S7)",
    "balance": "torque balance of the two harmonics, window by window",
    "balance_median": "torque balance of the median harmonics at the mean phase",
    "exact_midlines": "exact resistive-force theory of the tracked shapes, straight rod",
    "balance_midlines": "torque balance of the tracked shapes",
    "balance_harmonics": "torque balance of the slow part and the first two harmonics, "
                         "each with its own wavelength (bands locked to the beat phase)",
    "balance_k2": "torque balance of the two harmonics at one s0 with the measured second "
                  "wavenumber (depends on s0: for comparison only)",
}

#: Words for the summary's ``unavailable`` keys.
_UNAVAILABLE_WORDS = {"rotation_hz": "the rotation about the tether",
                      "correlation": "its correlation with the second harmonic",
                      "power": "the dissipated power", "tether_um": "the tether point"}


def _r_value(cor: dict) -> str:
    """R (eq. 6) with what it means on this recording."""
    r, rc = cor.get("R"), cor.get("R_centred")
    txt = f"{_fmt(r)}{_ci(cor.get('R_ci95'))}"
    if r is None:
        return "unavailable"
    if rc is not None and (rc < 0 or r - rc > 0.5):
        return (txt + f" — not a correlation on this recording: a constant rotation gives "
                f"{_fmt(cor.get('R_constant_rotation'))}")
    return txt + f" (a constant rotation gives {_fmt(cor.get('R_constant_rotation'))})"


def _cell(v) -> str:
    """A table cell: numbers formatted, words (a verdict) in words."""
    if isinstance(v, str):
        return html.escape(v.replace("_", " "))
    return _fmt(v)


def _significance(cor: dict) -> str:
    if cor.get("p_value") is None:
        return "not testable: R is not defined for this rotation"
    return (f"p = {cor['p_value']:.3g} ({cor.get('n_surrogates')} surrogate second-harmonic "
            f"series that keep its autocorrelation and mean; 95 % of them reach R ≤ "
            f"{_fmt(cor.get('R_surrogate_95'))})")


def _rows(summary: dict) -> list[tuple[str, str]]:
    s = summary
    sh = s.get("second_harmonic") or {}
    rot = s.get("rotation_hz") or {}
    cor = s.get("correlation") or {}
    pv = s.get("phase_velocity_hz") or {}
    pw = s.get("power") or {}
    br = s.get("beat_range_hz") or {}
    beat = f"{s['fundamental_hz']:.3f} Hz{_ci(s.get('fundamental_ci95_hz'))}"
    if br.get("in_range") is False:
        beat += (f" — outside the species' range {br['range'][0]:g}–{br['range'][1]:g} Hz: "
                 "check the frame rate")
    rows = [
        ("source", s.get("source")),
        ("frames / frame rate / duration", f"{s['n_frames']} / {s['fps']:g} Hz / "
                                           f"{s['duration_s']:.2f} s"),
        ("analysed arclength", f"{s['tracked_length_um']:.1f} µm"),
        ("beat rate (mean rate of the beat phase)",
         f"{_fmt(s.get('beat_frequency_hz'))} Hz{_ci(s.get('beat_frequency_ci95_hz'))}"),
        ("spectral peak of the curvature ω0", beat),
        ("wavelength λ (fundamental, from k)", f"{_fmt(s.get('wavelength_um'))} µm"),
        ("wavelength of each harmonic (phase slope along s)",
         f"first {_fmt(s.get('first_harmonic_wavelength_um'))} µm"
         f"{_ci(s.get('first_harmonic_wavelength_ci95_um'))}, second "
         f"{_fmt(sh.get('wavelength_um'))} µm{_ci(sh.get('wavelength_ci95_um'))}"),
        ("C1 (first harmonic)", f"{s['first_harmonic_amplitude_per_um']:.4f} 1/µm"
                                f"{_ci(s.get('first_harmonic_ci95_per_um'))}"),
        (f"C2 (second harmonic, s0 = {_fmt(sh.get('s0_um'))} µm)",
         f"{_fmt(sh.get('amplitude_per_um'))} 1/µm{_ci(sh.get('ci95_per_um'))}; noise floor "
         f"{_fmt(sh.get('noise_floor_per_um'))} 1/µm"
         + ("" if sh.get("resolved", True) else " — not distinguishable from noise")),
        ("φ (second-harmonic phase)",
         f"{_fmt(sh.get('phase_rad'))} rad{_ci(sh.get('phase_ci95_rad'))}"),
        ("harmonics measured on", {"smoothed": "the curvature smoothed along s",
                                   "raw": "the raw curvature",
                                   "modes": "the reconstruction from the significant modes"}
         .get(sh.get("estimator"), _fmt(sh.get("estimator")))),
        ("mean curvature C0", f"{s['mean_curvature_per_um']:.4g} 1/µm"
                              f"{_ci(s.get('mean_curvature_ci95_per_um'))}"),
        ("|C0|/|C2|", _fmt(s.get("c0_over_c2"))),
        ("curvature RMS", f"{s['curvature_rms_per_um']:.4f} 1/µm"),
    ]
    if rot:
        rows.append(("mean rotation Ω over whole beats (recommended)",
                     f"{_fmt(rot.get('mean'))} Hz{_ci(rot.get('ci95'))} over "
                     f"{rot.get('n_beats', '—')} beats" if rot.get("n_beats") else
                     f"{_fmt(rot.get('mean'))} Hz{_ci(rot.get('ci95'))}"))
        rows.append(("rotation: straight-line fit of the angle / s.d. of the 1-s-smoothed Ω(t)",
                     f"{_fmt(rot.get('line_fit_hz'))} Hz / {_fmt(rot.get('smoothed_sd_hz'))} Hz"))
    else:
        rows.append(("rotation Ω", "not measured"))
    if cor:
        rows += [
            ("centred correlation of Ω/ω0 with C2 sin(φ + φ0)",
             f"{_fmt(cor.get('R_centred'))}{_ci(cor.get('R_centred_ci95'))}"),
            ("R of eq. 6 (cosine similarity, φ0 maximising it)",
             f"{_r_value(cor)}; φ0 = {_fmt(cor.get('phi0_rad'))} rad"),
            ("significance of R against chance", _significance(cor)),
        ]
    rows += [
        ("significant modes / variance of modes 1–2",
         f"{s['modes']['n_significant']} / "
         f"{100 * sum(s['modes']['variance_fraction'][:2]):.1f} %"),
        ("phase velocity ω(α) min–max", f"{_fmt(pv.get('min'))}–{_fmt(pv.get('max'))} Hz"
         if pv else "—"),
    ]
    if pw:
        rows.append(("dissipated power", f"{_fmt(pw.get('dissipated_fw'))} fW"))
    if s.get("summary_sentence"):
        rows.append(("which asymmetry turns the cell", s["summary_sentence"]))
    st = s.get("steering") or {}
    if st:
        rows.append(("what steers the cell over time", st["summary"]))
    if s.get("intervals"):
        rows.append(("[low, high]", s["intervals"]))
    pred = s.get("predicted_rotation_hz")
    if pred:
        rec = s.get("predicted_rotation_recommended") or {}
        if rec.get("rotation_hz") is not None:
            rows.append(("predicted Ω, recommended",
                         f"{_fmt(rec['rotation_hz'])} Hz: "
                         f"{PREDICTION_WORDS.get(rec.get('estimate'), rec.get('estimate'))}"
                         f" ({rec.get('why')})"))
        for k, v in pred.items():
            if v is not None and k != rec.get("estimate"):
                rows.append((f"predicted Ω: {PREDICTION_WORDS.get(k, k)}", f"{_fmt(v)} Hz"))
        na = s.get("predicted_rotation_not_applicable") or {}
        if na:
            why = "; ".join(sorted(set(na.values()))) if isinstance(na, dict) else str(na)
            names = ", ".join(PREDICTION_WORDS.get(k, k) for k in na) if isinstance(
                na, dict) else ""
            rows.append(("predictions that do not apply here",
                         f"{names}: {why}" if names else why))
    return [(k, html.escape(v) if isinstance(v, str) else _fmt(v)) for k, v in rows]


def _methods(s: dict) -> list[str]:
    """Paragraphs that say which estimate is recommended and why, in a methods style."""
    out = []
    rot = s.get("rotation_hz") or {}
    if rot.get("n_beats"):
        line = rot.get("line_fit_hz")
        txt = (f"<b>Rotation.</b> The mean rotation velocity Ω = {rot['mean']:.4g} Hz "
               f"(95 % interval {rot['ci95'][0]:.4g} to {rot['ci95'][1]:.4g} Hz; "
               "counter-clockwise positive) is the net angle the cell turned over "
               f"{rot['n_beats']} whole beats ({rot['window_s'][1] - rot['window_s'][0]:.2f} s)"
               " divided by their duration, the angle averaged over the first and the last "
               "beat so that the beat's wobble cancels. It is the time average of Ω(t), the "
               "quantity a simulation or the torque balance predicts, and so the one to "
               "compare with them.")
        if line is not None:
            txt += (f" A straight-line fit of the angle gives {line:.3g} Hz; it weights the "
                    "middle of the recording, so it differs when the rotation is not uniform"
                    + (" — as here, where it lies outside the interval." if not rot.get(
                        "uniform", True) else "; here it agrees within the interval."))
        out.append(txt)
    cor = s.get("correlation") or {}
    if cor.get("R") is not None:
        r, rc = cor["R"], cor.get("R_centred")
        txt = ("<b>Rotation and second harmonic.</b> The paper's R (eq. 6) is a cosine "
               "similarity of Ω/ω0 with C2 sin(φ + φ0), not centred on the means, with φ0 "
               "chosen to maximise it: on a short recording the mean rotation and the mean "
               f"second-harmonic intensity alone make it large (a constant rotation gives "
               f"R = {_fmt(cor.get('R_constant_rotation'))} here). ")
        if rc is not None:
            txt += (f"The centred (Pearson) correlation of the same series is {rc:.2f}"
                    f"{_ci(cor.get('R_centred_ci95'))}, against R = {r:.2f}. ")
        if cor.get("p_value") is None:
            txt += "Whether R exceeds chance cannot be tested: R is not defined here. "
        else:
            txt += (f"Second-harmonic series with random Fourier phases (their "
                    f"autocorrelation and mean kept), φ0 maximised again for each, reach "
                    f"R ≤ {cor['R_surrogate_95']:.2f} in 95 % of cases; the observed R has "
                    f"p = {cor['p_value']:.3g}"
                    + (" (significant)." if cor.get("significant") else " (not significant). "))
        if rc is not None and (rc < 0 or r - rc > 0.5):
            txt += " On this recording R does not measure a co-variation and should not be "
            txt += "reported as a correlation."
        out.append(txt)
    rec = s.get("predicted_rotation_recommended") or {}
    if rec.get("rotation_hz") is not None:
        out.append(f"<b>Predicted rotation.</b> The recommended prediction, "
                   f"{rec['rotation_hz']:.3g} Hz, is the "
                   f"{PREDICTION_WORDS.get(rec.get('estimate'), rec.get('estimate'))}: "
                   f"{html.escape(str(rec.get('why')))}. The closed forms assume small "
                   "curvature and a straight rod and are shown for comparison only.")
    br = s.get("beat_range_hz") or {}
    if br.get("in_range") is False:
        out.append(f"<b>Beat frequency.</b> The fundamental {s['fundamental_hz']:.3g} Hz "
                   f"lies outside {br['range'][0]:g}–{br['range'][1]:g} Hz, the range of "
                   "the species: check the frame rate before using any frequency or "
                   "rotation of this report.")
    return [f"<p>{t}</p>" for t in out]


def _draw_figure(context, k: int) -> list[str] | None:
    """Figure ``k`` of :data:`~flagella.report.figures.FIGURES` drawn and saved:
    ``[file, ..., caption]`` (paths relative to the report), None when it does not apply.
    ``context``: ``(result, out_dir, figure_format)``."""
    import matplotlib.pyplot as plt

    from flagella.report.figures import FIGURES, save_figure

    result, out, figure_format = context
    stem, caption, func = FIGURES[k]
    fig = func(result)
    if fig is None:
        return None
    try:
        paths = save_figure(fig, out / "figures" / stem, figure_format=figure_format)
    finally:
        plt.close(fig)
    return [p.relative_to(out).as_posix() for p in paths] + [caption]


#: The report's slowest figures, slowest first (0.15–0.22 CPU-s each on the benchmark's
#: 2,000 frames, best of three), drawn first; the page shows every figure in
#: :data:`~flagella.report.figures.FIGURES`' order. Drawn slowest first, the two processes
#: that share them end within a small figure (~0.1 s) of each other rather than one
#: waiting for the other's last large one.
_SLOWEST_FIRST = ("rotation_by_harmonic", "steering", "kymograph", "modes",
                  "second_harmonic_time", "limit_cycle", "harmonics_along_s", "rotation",
                  "correlation", "spectrogram", "theory")


def draw_order() -> list[int]:
    """The indices of :data:`~flagella.report.figures.FIGURES` in the order they are
    drawn: the slowest first, then the others in their order."""
    from flagella.report.figures import FIGURES

    stems = [f[0] for f in FIGURES]
    first = [stems.index(s) for s in _SLOWEST_FIRST if s in stems]
    return first + [k for k in range(len(stems)) if k not in first]


def _draw_nth(context, n: int):
    """The ``n``-th figure to draw (:func:`draw_order`): :func:`_draw_figure`."""
    return _draw_figure(context, draw_order()[n])


def start_figures(result, out_dir: str | os.PathLike, *, figure_format: str = "png"):
    """Start drawing the report's figures into ``out_dir/figures/`` in a second process
    (:class:`~flagella.tracking.figure_process.FigureProcess`, forked once matplotlib is
    loaded here, so that it has it), which draws one figure after another while this
    process writes other files; :func:`write_report` given it (``figures=``) then draws
    the figures left here, so that the two processes end together. Close it (``with``)."""
    import matplotlib.pyplot  # noqa: F401 - loaded before the fork: the child has it

    from flagella.report.figures import FIGURES
    from flagella.tracking.figure_process import FigureProcess

    out = Path(out_dir)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    # forked with the batch: the result is inherited, not sent through the pipe
    return FigureProcess.drawing_batch(_draw_nth, len(FIGURES), (result, out, figure_format))


def _finish_figures(proc, context) -> dict:
    """This process's share of the batch :func:`start_figures` started, then every
    figure's ``[file, ..., caption]`` (None where it does not apply) by its index in
    :data:`~flagella.report.figures.FIGURES`."""
    mine = {}
    try:
        for n in proc.take():
            mine[n] = _draw_nth(context, n)
    except BaseException:
        proc.abort()
        raise
    order = draw_order()
    return {order[n]: v for n, v in proc.finish_batch(mine).items()}


def write_report(result, out_dir: str | os.PathLike, *, title: str | None = None,
                 figure_format: str = "png", figures=None) -> Path:
    """Draw every figure into ``out_dir/figures/`` and write ``out_dir/report.html``.

    Each file is written atomically; the page refers to the PNGs by relative path.
    ``figure_format`` "svg" or "pdf" also writes each figure as a vector file with panel
    letters (``figures/<name>.svg``), linked under its PNG. The figures are drawn by this
    process and a second one, each taking the next figure until none is left (about half
    the time on two cores); ``figures``: that second process, started earlier with
    :func:`start_figures` (it has drawn meanwhile; the caller closes it), else one is
    started here.

    Returns
    -------
    Path of report.html.
    """
    from flagella.report.figures import FIGURES

    out = Path(out_dir)
    proc = figures if figures is not None else start_figures(result, out,
                                                             figure_format=figure_format)
    try:
        drawn = _finish_figures(proc, (result, out, figure_format))
    finally:
        if figures is None:
            proc.close()
    items = [drawn[k] for k in range(len(FIGURES)) if drawn.get(k) is not None]
    s = result.summary
    title = title or f"flagella analysis — {_source_label(s.get('source', ''))}"
    warn = "".join(f"<li class='warn'>{html.escape(w)}</li>" for w in s.get("warnings", []))
    unav = ", ".join(_UNAVAILABLE_WORDS.get(u, u) for u in dict.fromkeys(
        s.get("unavailable", [])))
    body = [f"<h1>{html.escape(title)}</h1>",
            "<p>Units: µm, s; curvature 1/µm (counter-clockwise positive); frequencies Hz. "
            "Paper: Saggiorato, Alvarez et al., <i>Human sperm steer with second harmonics of "
            "the flagellar beat</i>.</p>",
            "<h2>Summary</h2>", *_methods(s), "<table>",
            *[f"<tr><th>{html.escape(k)}</th><td>{v}</td></tr>" for k, v in _rows(s)],
            "</table>"]
    if warn:
        body.append(f"<h2>Warnings</h2><ul>{warn}</ul>")
    if unav:
        body.append(f"<p>Not measured on this input: {html.escape(unav)}.</p>")
    qc = _tracking_links(out)
    if qc:
        body.append("<h2>Tracking quality control</h2><ul>" + "".join(
            f"<li><a href='{html.escape(h)}'>{html.escape(h)}</a>: {_QC_FILES[h]}</li>"
            for h in qc) + "</ul>")
        if "tracking/tracking_contact_sheet.png" in qc:
            body.append("<figure><img src='tracking/tracking_contact_sheet.png' alt='tracking "
                        "contact sheet'><figcaption>Tracking contact sheet: check that the "
                        "midline follows the flagellum before reading any number above."
                        "</figcaption></figure>")
    fit = _fit_link(out)
    if fit:
        body.append(f"<p>The model fitted to this recording: <a href='{fit}'>fit report</a> "
                    "(Suppl. Fig. 6, fitted parameters with intervals, conflicts, rotation "
                    "budget).</p>")
    body.append("<h2>Figures</h2>")
    for *srcs, cap in items:
        vec = "".join(f" <a href='{v}'>{v.rsplit('.', 1)[-1].upper()}</a>" for v in srcs[1:])
        body.append(f"<figure><img src='{srcs[0]}' alt='{html.escape(cap)}'>"
                    f"<figcaption>{html.escape(cap)}{vec}</figcaption></figure>")
    from flagella.report.figures_free import free_swimming_section  # issue 22

    body += free_swimming_section(result, out, figure_format=figure_format)
    page = ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>"
            f"{html.escape(title)}</title><style>{_CSS}</style></head><body>"
            + "\n".join(body) + "</body></html>\n")
    return write_text(out / "report.html", page)


def write_population_report(table, summary: dict, out_dir: str | os.PathLike) -> Path:
    """``out_dir/report.html`` for several recordings: population statistics, one row per
    recording (linked to its own report when there is one), and the population figures.

    Parameters
    ----------
    table : pandas.DataFrame
        The population table (``population.csv``).
    summary : dict
        Mean ± s.d. per column (``population.json``).
    out_dir : path
    """
    from flagella.analysis.population import label_of

    out = Path(out_dir)
    cols = [c for c in ("beat_frequency_hz", "wavelength_um", "c1_per_um", "c2_per_um",
                        "c2_ci95_low_per_um", "c2_ci95_high_per_um", "c2_wavelength_um",
                        "phi_rad", "c0_over_c2", "rotation_hz", "R", "R_ci95_low",
                        "R_ci95_high", "steering_driver") if c in table.columns]
    col_words = {"c2_ci95_low_per_um": "C2, 95 % interval low (1/µm)",
                 "c2_ci95_high_per_um": "C2, 95 % interval high (1/µm)",
                 "R_ci95_low": "R, 95 % interval low", "R_ci95_high": "R, 95 % interval high"}

    def stat(c: str) -> str:
        v = summary[c]
        if v.get("circular"):
            if v["n"] < 2:
                return f"{_fmt(v['mean'])} rad (one recording: no spread)"
            return (f"circular mean {_fmt(v['mean'])} rad, circular s.d. {_fmt(v['std'])} rad, "
                    f"mean resultant length {_fmt(v.get('resultant_length'))} "
                    f"(n = {v['n']})")
        left = (f"; {v['n_left_out']} recordings whose R is not a correlation left out"
                if v.get("n_left_out") else "")
        if v.get("std") is None:
            return f"{_fmt(v['mean'])} (one recording: no spread{left})"
        return f"{_fmt(v['mean'])} ± {_fmt(v['std'])} (n = {v['n']}{left})"

    stats = "".join(f"<tr><th>{html.escape(label_of(c))}</th><td>{stat(c)}</td></tr>"
                    for c in cols if c in summary and "ci95" not in c
                    and "mean" in summary[c])
    if summary.get("steering"):
        stats += ("<tr><th>what steers it over time</th><td>"
                  + html.escape(", ".join(f"{d.replace('_', ' ')}: {n}"
                                          for d, n in summary["steering"].items()))
                  + "</td></tr>")
    cav = "".join(f"<li class='warn'>{html.escape(c)}</li>"
                  for c in summary.get("caveats", []))
    head = "".join(f"<th>{html.escape(col_words.get(c) or label_of(c))}</th>"
                   for c in ["recording", "status", *cols])
    rows = []
    for _, r in table.iterrows():
        name = str(r["recording"])
        link = (f"<a href='{html.escape(name)}/report.html'>{html.escape(name)}</a>"
                if (out / name / "report.html").exists() else html.escape(name))
        status = "ok" if r["status"] == "ok" else f"failed: {html.escape(str(r['error']))}"
        cells = "".join(f"<td>{_cell(r[c]) if r['status'] == 'ok' else ''}</td>" for c in cols)
        rows.append(f"<tr><td>{link}</td><td>{status}</td>{cells}</tr>")
    figs = "".join(
        f"<figure><img src='{f}' alt='{f}'><figcaption>{cap}</figcaption></figure>"
        for f, cap in (("population.png", "Distributions over the recordings (Fig. 3b, "
                        "Suppl. Fig. 5; before/after the stimulus, Fig. 3e–g)."),
                       ("population_modes.png", "Shape modes of every cell against s/λ, "
                        "rotated and mirrored onto one reference (Fig. 2a)."))
        if (out / f).exists())
    page = ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>flagella population"
            f"</title><style>{_CSS}</style></head><body>"
            f"<h1>flagella population — {summary['n_ok']} of {summary['n_recordings']} "
            "recordings analysed</h1>"
            "<p>Units: µm, s; curvature 1/µm; frequencies Hz. Mean ± s.d. over the "
            "recordings that succeeded (circular statistics for the phase φ; no spread "
            "from one recording); R only over the recordings where it is a correlation; "
            "the interval bounds of each recording are in its row, not averaged.</p>"
            + (f"<h2>Caveats</h2><ul>{cav}</ul>" if cav else "")
            + f"<h2>Population</h2><table>{stats}</table>"
            f"<h2>Recordings</h2><table><tr>{head}</tr>{''.join(rows)}</table>"
            f"<h2>Figures</h2>{figs}</body></html>\n")
    return write_text(out / "report.html", page)
