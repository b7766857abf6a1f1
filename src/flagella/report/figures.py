"""Figures of the paper, drawn from a user's own analysis (PNG, matplotlib Agg).

Each function takes an :class:`~flagella.analysis.pipeline.AnalysisResult` and returns a
matplotlib Figure, or None when the data it needs are unavailable (e.g. no positions).
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import contextmanager

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["FIGURES", "FIGURE_FORMATS", "VECTOR_TEXT", "add_panel_letters", "save_figure"]

#: Figure file formats: PNG for the report page; SVG and PDF (vector, with panel letters)
#: for a paper.
FIGURE_FORMATS = ("png", "svg", "pdf")


def add_panel_letters(fig) -> None:
    """Bold lower-case letters a, b, c, ... at the top-left corner of each panel (axes that
    are not colour bars), in reading order."""
    axes = [ax for ax in fig.axes if ax.get_label() != "<colorbar>" and ax.get_visible()
            and ax.axison]
    axes.sort(key=lambda ax: (-round(ax.get_position().y1, 2), ax.get_position().x0))
    for i, ax in enumerate(axes[:26]):
        ax.text(-0.08, 1.04, chr(ord("a") + i), transform=ax.transAxes, fontsize=12,
                fontweight="bold", va="bottom", ha="right")


def save_figure(fig, stem_path, *, figure_format: str = "png", dpi: int = 100) -> list:
    """Write ``fig`` as ``stem_path.png`` and, for ``figure_format`` "svg" or "pdf", also as
    that vector file with panel letters; each written atomically.

    Returns
    -------
    list of Path
        The PNG (always: the report page shows it) and the vector file, if any.
    """
    from pathlib import Path

    from flagella.errors import ParameterError
    from flagella.io.atomic import atomic_path

    fmt = str(figure_format).lower()
    if fmt not in FIGURE_FORMATS:
        raise ParameterError(f"figure format must be one of {', '.join(FIGURE_FORMATS)}, "
                             f"got {figure_format!r}")
    stem = Path(stem_path)
    png = stem.with_suffix(".png")
    with atomic_path(png) as tmp, _laid_out_once(fig, dpi):
        # zlib level 1: the same pixels, encoded in a third of the time (files ~8 % larger)
        fig.savefig(tmp, dpi=dpi, format="png", pil_kwargs={"compress_level": 1})
    paths = [png]
    if fmt != "png":
        add_panel_letters(fig)
        vec = stem.with_suffix(f".{fmt}")
        with atomic_path(vec) as tmp, plt.rc_context(VECTOR_TEXT):
            fig.savefig(tmp, format=fmt)
        paths.append(vec)
    return paths


@contextmanager
def _laid_out_once(fig, dpi: float):
    """``fig`` laid out by its layout engine (constrained layout) at ``dpi``, then saved
    with the engine off. ``savefig`` with an engine draws the figure twice (once without
    output, to lay it out, then for the file): this draws it once, to the same pixels,
    in ~10 % less time. The engine is restored afterwards (a vector file saved next, with
    panel letters, is laid out again)."""
    engine = fig.get_layout_engine()
    if engine is None or not fig.axes:
        yield
        return
    own_dpi = fig.dpi
    fig.dpi = dpi  # as savefig sets it while it draws
    try:
        engine.execute(fig)
    finally:
        fig.dpi = own_dpi
    fig.set_layout_engine(None)  # None: savefig then draws once ("none" keeps a placeholder)
    try:
        yield
    finally:
        fig.set_layout_engine(engine)


#: Settings that keep the text of SVG and PDF files as text (editable in a drawing program,
#: searchable), not as outlines: SVG ``<text>`` elements, PDF TrueType (Type 42) fonts.
VECTOR_TEXT = {"svg.fonttype": "none", "pdf.fonttype": 42, "ps.fonttype": 42}


def _few_ticks(axis, n: int = 5) -> None:
    """At most about ``n`` major ticks on ``axis`` (long tick labels such as −0.035 do not
    run into each other)."""
    from matplotlib.ticker import MaxNLocator

    axis.set_major_locator(MaxNLocator(nbins=n))


def _legend_below(ax, *, gap_in: float | None = None, **kw):
    """The axes' legend under it, outside the data: ``gap_in`` inches below the panel
    (room for its tick labels and axis label, in a figure of :func:`_fixed_margins`),
    else 22 % of the panel's height (constrained layout makes room)."""
    y = -0.22
    if gap_in is not None:
        y = -gap_in / (ax.get_position().height * ax.figure.get_size_inches()[1])
    return ax.legend(loc="upper center", bbox_to_anchor=(0.5, y), fontsize=7,
                     frameon=False, **kw)


def _legend_right(ax, **kw):
    """The axes' legend to its right, outside the data (the figure keeps a margin for
    it: ``_fixed_margins(fig, right=...)``)."""
    return ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), frameon=False,
                     borderaxespad=0.2, **kw)


def _legend_above(ax, **kw):
    """The axes' legend over it, outside the data (in place of a title)."""
    return ax.legend(loc="lower left", bbox_to_anchor=(0, 1.0), fontsize=7, frameon=False,
                     borderaxespad=0.2, **kw)


def _fixed_margins(fig, *, left: float = 0.85, right: float = 0.2, bottom: float = 0.6,
                   top: float = 0.35, wspace: float = 0.0, hspace: float = 0.0) -> None:
    """Margins and the gaps between panels in inches, in place of constrained layout: the
    layout measured every tick label twice per figure, half of a figure's drawing time
    (issue 23). Every report figure but the stimulus comparison is laid out so; where a
    margin holds words whose width follows the data (the theory figure's labels),
    :func:`_text_width_in` measures them. Defaults fit one panel with tick labels and an
    axis label on the left and at the bottom and a title on top; ``wspace``/``hspace``:
    the gaps between the columns / rows of the figure's grid of panels.
    ``tests/report/test_figures_journal.py`` checks the figures drawn this way for clipped
    and overlapping text and for legends over the data, on the demo and on the real cell.
    Call it before adding colour bars (which take their room from the panels as placed
    here)."""
    w, h = fig.get_size_inches()
    nrows, ncols = fig.axes[0].get_subplotspec().get_gridspec().get_geometry()
    aw = (w - left - right - (ncols - 1) * wspace) / ncols  # a panel's mean width
    ah = (h - bottom - top - (nrows - 1) * hspace) / nrows
    fig.subplots_adjust(left=left / w, right=1 - right / w, bottom=bottom / h,
                        top=1 - top / h, wspace=wspace / aw, hspace=hspace / ah)


_BLUE, _RED, _GREEN, _GREY = "#1f77b4", "#d62728", "#2ca02c", "#7f7f7f"


def _text_width_in(fig, texts, *, fontsize: float) -> float:
    """The widest of ``texts`` (one line each) in inches, at ``fontsize`` points in the
    default font, measured by ``fig``'s renderer (its text metrics are then cached for the
    drawing): margins for tick labels that are words, whose width follows the data."""
    from matplotlib.font_manager import FontProperties

    r = fig.canvas.get_renderer()
    fp = FontProperties(size=fontsize)
    return max(r.get_text_width_height_descent(t, fp, ismath=False)[0]
               for t in texts) / fig.dpi


def _segment(res, seconds: float) -> slice:
    n = min(res.kymograph.curvature_per_um.shape[0], int(round(seconds * res.recording.fps)))
    return slice(0, max(n, 2))


def fig_kymograph(res):
    """Fig. 1c and Suppl. Fig. 1: curvature kymograph, raw and rebuilt from modes."""
    seg = _segment(res, 0.5)
    c = res.kymograph.curvature_per_um[seg]
    rec = res.modes.reconstruct()[seg]
    t = res.time_s[seg]
    s = res.kymograph.s_um
    lim = np.percentile(np.abs(c), 99) or 1.0
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), sharey=True)
    _fixed_margins(fig, bottom=0.85, wspace=0.25, right=0.95)
    for ax, data, title in ((axes[0], c, "Curvature C(s,t) (Fig. 1c, Suppl. 1a)"),
                            (axes[1], rec, f"Rebuilt from {max(res.modes.n_significant, 1)} "
                                           "significant modes (Suppl. 1b)")):
        im = ax.imshow(data.T, aspect="auto", origin="lower", cmap="RdBu_r", vmin=-lim,
                       vmax=lim, extent=[t[0], t[-1], s[0], s[-1]])
        ax.set_xlabel("time (s)")
        ax.set_title(title, fontsize=10)
        for s0 in res.spectrograms:
            ax.axhline(res.spectrograms[s0].s0_um, color="k", lw=0.6, ls="--",
                       label=_S0_LINES)
    axes[0].set_ylabel("arclength s (µm)")
    fig.colorbar(im, ax=axes, label="curvature (1/µm)", fraction=0.03, pad=0.015)
    fig.legend(handles=axes[0].get_lines()[:1], loc="lower left", fontsize=7,
               frameon=False, bbox_to_anchor=(0.0, 0.0))
    return fig


_S0_LINES = "dashed: the arclengths s0 of the spectra and spectrograms"


def fig_curvature_traces(res):
    """Fig. 1d: curvature at the spectrogram arclengths over 0.5 s."""
    seg = _segment(res, 0.5)
    fig, ax = plt.subplots(figsize=(7, 3))
    _fixed_margins(fig, right=1.45)
    for col, s0 in zip((_BLUE, _RED, _GREEN, _GREY), res.spectrograms, strict=False):
        j = int(np.argmin(np.abs(res.kymograph.s_um - s0)))
        ax.plot(res.time_s[seg], res.kymograph.curvature_per_um[seg, j], color=col,
                label=f"s = {res.kymograph.s_um[j]:.1f} µm")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("curvature (1/µm)")
    ax.set_title("Curvature at fixed arclength (Fig. 1d)", fontsize=10)
    _legend_right(ax, fontsize=8)
    return fig


def fig_spectra(res):
    """Fig. 1e: power spectra of the curvature with ω0 and its harmonics marked."""
    fig, ax = plt.subplots(figsize=(7, 3.3))
    _fixed_margins(fig, bottom=0.95)
    f, psd = res.spectra["freq_hz"], res.spectra["psd"]
    for i, (col, s0) in enumerate(zip((_BLUE, _RED, _GREEN), res.spectra["s0_um"],
                                      strict=False)):
        ax.semilogy(f, psd[:, i], color=col, lw=0.8, label=f"s = {s0:.1f} µm")
    f0 = res.fundamental_hz
    for n in (1, 2, 3):
        ax.axvline(n * f0, color=_GREY, lw=0.6, ls=":",
                   label="ω0/2π and its harmonics 2ω0, 3ω0")
    ax.set_xlim(0, min(f[-1], 4.5 * f0))
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("PSD ((1/µm)²/Hz)")
    beat = getattr(res, "beat", None)
    rate = (f"; beat rate {beat.beat_frequency_hz:.2f} Hz" if beat is not None else "")
    ax.set_title(f"Power spectrum (Fig. 1e): spectral peak {f0:.2f} Hz{rate}", fontsize=10)
    fig.legend(*_unique_entries(ax), loc="lower center", ncol=3, fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 0.0))
    return fig


def _unique_entries(ax) -> tuple[list, list]:
    """The axes' legend handles and labels, one per label (lines that share a label share
    a key)."""
    handles, labels = ax.get_legend_handles_labels()
    first = dict(zip(labels, handles, strict=True))
    return list(first.values()), list(first)


def fig_spectrogram(res):
    """Suppl. Fig. 3: spectrogram at the reference arclength, with the rotation below."""
    sp = res.spectrograms[res.reference_s0_um]
    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True,
                             gridspec_kw={"height_ratios": [2, 1]})
    # on the right the colour bar of the upper panel (both panels keep one width), at the
    # foot the legend of its lines
    _fixed_margins(fig, left=1.0, right=1.2, bottom=0.8, top=0.35, hspace=0.2)
    fmax = min(sp.freq_hz[-1], 4.5 * res.fundamental_hz)
    keep = sp.freq_hz <= fmax
    im = axes[0].imshow(np.log10(sp.power[:, keep].T + 1e-6), aspect="auto", origin="lower",
                        extent=[sp.time_s[0], sp.time_s[-1], 0, sp.freq_hz[keep][-1]],
                        cmap="magma", vmin=-4, vmax=0)
    w, _ = fig.get_size_inches()
    box = axes[0].get_position()
    cax = fig.add_axes((box.x1 + 0.15 / w, box.y0, 0.15 / w, box.height))
    fig.colorbar(im, cax=cax, label="log10 power (normalised)")
    # cyan: seen on the dark background and on the bright bands alike
    axes[0].plot(sp.time_s, sp.fundamental_hz, color="c", lw=0.8,
                 label="fundamental ω0/2π of each window")
    axes[0].plot(sp.time_s, 2 * sp.fundamental_hz, color="c", lw=0.8, ls="--",
                 label="second harmonic 2ω0/2π")
    axes[0].set_ylabel("frequency (Hz)")
    axes[0].set_title(f"Spectrogram at s0 = {sp.s0_um:.1f} µm (Suppl. Fig. 3; log power, "
                      "normalised)", fontsize=10)
    if res.rotation_at_windows_hz is not None:
        axes[1].plot(sp.time_s, res.rotation_at_windows_hz, color=_BLUE)
        axes[1].set_ylabel("Ω (Hz)")
    else:
        axes[1].plot(sp.time_s, sp.c2, color=_RED)
        axes[1].set_ylabel("C2 (1/µm)")
    axes[1].set_xlabel("time (s)")
    fig.legend(handles=axes[0].get_lines(), loc="lower center", fontsize=7,
               frameon=False, ncol=2)
    return fig


def fig_modes(res):
    """Fig. 2a and Suppl. Fig. 2: shape modes and their significance against noise."""
    m = res.modes
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    _fixed_margins(fig, bottom=1.05, wspace=1.0, right=0.5)
    s = res.kymograph.s_um
    # a mode holding < 0.1 % of the variance is noise (e.g. beyond the rank of the data)
    drawn = [n for n in range(min(3, m.modes.shape[1])) if m.variance_fraction[n] >= 1e-3]
    for n, col in zip(drawn, (_BLUE, _RED, _GREEN), strict=False):
        axes[0].plot(s, m.modes[:, n], color=col,
                     label=f"Γ{n + 1} ({100 * m.variance_fraction[n]:.1f} %)")
    axes[0].set_xlabel("arclength s (µm)")
    axes[0].set_ylabel("Γn(s)")
    _legend_below(axes[0], gap_in=0.5, ncol=3)
    axes[0].set_title("Principal shape modes (Fig. 2a)", fontsize=10)
    rank = np.arange(1, len(m.eigenvalues) + 1)
    axes[1].semilogy(rank, m.eigenvalues, "ko-", ms=3, label="data")
    axes[1].errorbar(rank, m.noise_mean, yerr=m.noise_std, color=_RED, fmt="s-", ms=3,
                     label="random curvature, same variance")
    axes[1].axvline(m.n_significant + 0.5, color=_GREY, ls=":",
                    label="last significant mode (above the noise)")
    axes[1].set_xlabel("mode rank n")
    axes[1].set_ylabel("eigenvalue σn ((1/µm)²)")
    axes[1].set_title(f"{m.n_significant} significant modes (Suppl. Fig. 2)", fontsize=10)
    _legend_below(axes[1], gap_in=0.5, ncol=2)
    return fig


def fig_mode_amplitudes(res):
    """Fig. 2b: mode amplitudes χ1(t), χ2(t) over a few beats."""
    seg = _segment(res, 0.25)
    fig, ax = plt.subplots(figsize=(7, 3))
    _fixed_margins(fig)
    a = res.modes.amplitudes
    ax.plot(res.time_s[seg], a[seg, 0], color=_BLUE, label="χ1")
    if a.shape[1] > 1:
        ax.plot(res.time_s[seg], a[seg, 1], color=_RED, label="χ2")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("mode amplitude (1/µm)")
    ax.set_title("Mode amplitudes (Fig. 2b)", fontsize=10)
    ax.legend(fontsize=8)
    return fig


def fig_limit_cycle(res):
    """Fig. 2d,e: limit-cycle histogram P(χ1, χ2) and phase velocity ω(α)."""
    lc = res.limit_cycle
    if lc is None:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    _fixed_margins(fig, wspace=1.9, right=0.15)
    e = lc.chi1_edges
    im = axes[0].imshow(lc.hist.T, origin="lower", extent=[e[0], e[-1], e[0], e[-1]],
                        cmap="viridis")
    fig.colorbar(im, ax=axes[0], label="probability density (µm²)")
    axes[0].set_xlabel("χ1 (1/µm)")
    axes[0].set_ylabel("χ2 (1/µm)")
    axes[0].set_title("P(χ1, χ2) (Fig. 2d)", fontsize=10)
    axes[1].plot(lc.bin_centres_rad, lc.phase_velocity_hz, color="k")
    axes[1].fill_between(lc.bin_centres_rad, lc.phase_velocity_hz - lc.phase_velocity_std_hz,
                         lc.phase_velocity_hz + lc.phase_velocity_std_hz, color=_GREY,
                         alpha=0.3, label="± s.d.")
    axes[1].set_xlabel("phase α (rad)")
    axes[1].set_ylabel("ω(α) = ⟨∂t α | α⟩ / 2π (Hz)")
    axes[1].set_title("Phase velocity (Fig. 2e)", fontsize=10)
    axes[1].legend(fontsize=8)
    return fig


def _visible_band(y: np.ndarray, half_width, *, shown_range: float) -> bool:
    """True when a band of ``half_width`` about ``y`` is wide enough to be seen beside its
    line on an axis spanning ``shown_range``: wider than 2 % of the axis (a few pixels, more
    than a line's width on a panel 2 inches high)."""
    hw = np.broadcast_to(np.asarray(half_width, dtype=float), np.shape(y))
    return bool(np.nanmedian(2 * hw) > 0.02 * max(shown_range, 1e-300))


def fig_rotation(res):
    """Fig. 1b and Fig. 3a: Ω(t), and Ω/ω0 with C2 sin(φ_eff) and C0.

    Every band drawn has a legend entry; a band too thin to be seen is not drawn, and the
    line's entry says so (an entry for a band nobody can see would match nothing drawn)."""
    if res.rotation_hz is None:
        return None
    sp = res.spectrograms[res.reference_s0_um]
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.6))
    _fixed_margins(fig, bottom=1.0, hspace=1.45, right=0.15)
    rot = res.summary.get("rotation_hz") or {}
    band = 1.96 * res.rotation_se_hz if res.rotation_se_hz else None
    lo_hi = [np.nanmin(res.rotation_hz), np.nanmax(res.rotation_hz), 0.0]
    if rot.get("n_beats"):
        lo_hi += [rot["ci95"][0], rot["ci95"][1]]
    shown = float(np.ptp(lo_hi))
    thin = band is not None and not _visible_band(res.rotation_hz, band, shown_range=shown)
    axes[0].plot(res.time_s, res.rotation_hz, color=_BLUE,
                 label="Ω(t)" + (" (its 95 % band is thinner than the line)" if thin else ""))
    if band is not None and not thin:
        axes[0].fill_between(res.time_s, res.rotation_hz - band, res.rotation_hz + band,
                             color=_BLUE, alpha=0.25, lw=0, label="95 % band of Ω(t)")
    if rot.get("n_beats"):
        w0, w1 = rot["window_s"]
        lo, hi = rot["ci95"]
        axes[0].plot([w0, w1], [rot["mean"]] * 2, color="k", ls="--", lw=1,
                     label=f"mean over {rot['n_beats']} whole beats: {rot['mean']:.3g} Hz "
                           f"[{lo:.3g}, {hi:.3g}]")
        if _visible_band(np.array([rot["mean"]]), 0.5 * (hi - lo), shown_range=shown):
            axes[0].fill_between([w0, w1], lo, hi, color="k", alpha=0.1, lw=0,
                                 label="95 % interval of the mean")
    _legend_below(axes[0], gap_in=0.5, ncol=2)
    axes[0].axhline(0, color=_GREY, lw=0.5)
    axes[0].set_xlabel("time (s)")
    axes[0].set_ylabel("Ω (Hz, CCW +)")
    axes[0].set_title("Rotation velocity about the tether (Fig. 1b)", fontsize=10)
    phi0 = res.correlation.phi0_rad if res.correlation else 0.0
    a = res.rotation_at_windows_hz / sp.fundamental_hz
    b = sp.c2 * np.sin(sp.phase_rad + phi0)

    def norm(x):
        d = np.sqrt(np.mean(np.asarray(x) ** 2))
        return x / d if d > 0 else x

    axes[1].plot(sp.time_s, norm(a), color=_BLUE, label="Ω/ω0")
    axes[1].plot(sp.time_s, norm(b), color=_RED, label="C2 sin(φ + φ0)")
    axes[1].plot(sp.time_s, norm(sp.c0), color=_GREEN, label="C0")
    axes[1].axhline(0, color=_GREY, lw=0.5)
    cor = res.summary.get("correlation") or {}
    rc = cor.get("R_centred")
    axes[1].set_title("Rotation and second-harmonic intensity (Fig. 3a): centred correlation "
                      + (f"{rc:.2f}" if rc is not None else "—")
                      + f", φ0 = {phi0:.2f} rad", fontsize=10)
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("normalised (by RMS)")
    _legend_below(axes[1], gap_in=0.5, ncol=3)
    return fig


def fig_correlation(res):
    """Suppl. Fig. 4: Ω/ω0 against C2 sin(φ + φ0) at each s0, and R(φ0)."""
    if res.correlation is None:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    _fixed_margins(fig, left=1.0, right=0.15, bottom=1.1, top=0.5, wspace=1.0)
    phi0 = res.correlation.phi0_rad
    for col, (s0, sp) in zip((_BLUE, _RED, _GREEN), res.spectrograms.items(), strict=False):
        om = np.interp(sp.time_s, res.time_s, res.rotation_hz) / sp.fundamental_hz
        r = res.correlation.R if s0 == res.reference_s0_um else res.correlation_other[s0]
        axes[0].plot(sp.c2 * np.sin(sp.phase_rad + phi0), om, ".", ms=3, color=col,
                     label=f"s0 = {sp.s0_um:.1f} µm: R = {r:.2f}")
    axes[0].set_xlabel("C2 sin(φ + φ0) (1/µm)")
    axes[0].set_ylabel("Ω/ω0")
    _few_ticks(axes[0].xaxis)
    _few_ticks(axes[0].yaxis)
    _legend_below(axes[0], gap_in=0.5, ncol=2)
    cor = res.summary.get("correlation") or {}
    rc = cor.get("R_centred")
    axes[0].set_title("R (eq. 6) at two arclengths, φ0 from the reference (Suppl. Fig. 4)"
                      + (f"\ncentred correlation at the reference: {rc:.2f}"
                         if rc is not None else ""), fontsize=9)
    axes[1].plot(res.correlation.curve_phi0_rad, res.correlation.curve_R, color="k",
                 label="R(φ0), data")
    axes[1].axvline(phi0, color=_RED, ls=":", label=f"chosen φ0 = {phi0:.2f} rad")
    r95, p = cor.get("R_surrogate_95"), cor.get("p_value")
    if r95 is not None:
        axes[1].axhline(r95, color=_GREY, ls="--",
                        label=f"95 % of shifted-Ω surrogates (p = {p:.2g})")
        note = "significant" if cor.get("significant") else "not significant"
    else:
        note = "significance not testable:\nrecording too short for shifted surrogates"
    if cor.get("R_constant_rotation") is not None:  # a point at φ0: never under the 95 % line
        axes[1].plot([phi0], [cor["R_constant_rotation"]], "D", color=_BLUE, ms=5,
                     label=f"a constant rotation, at φ0: R = {cor['R_constant_rotation']:.2f}")
    _legend_below(axes[1], gap_in=0.5, ncol=2)
    axes[1].set_xlabel("φ0 (rad)")
    axes[1].set_ylabel("R(φ0)")
    axes[1].set_title(f"Choice of φ0: R = {res.correlation.R:.2f}, {note}", fontsize=9)
    return fig


def fig_c0_ratio(res):
    """Suppl. Fig. 5: distribution of |C0|/|C2| over the spectrogram windows."""
    sp = res.spectrograms[res.reference_s0_um]
    ratio = np.abs(sp.c0) / sp.c2
    fig, ax = plt.subplots(figsize=(6, 3))
    _fixed_margins(fig)
    ax.hist(ratio, bins=30, density=True, color=_GREY)
    ax.axvline(np.median(ratio), color=_RED, label=f"median {np.median(ratio):.2f}")
    ax.set_xlabel("|C0| / |C2|")
    ax.set_ylabel("probability density")
    ax.set_title("Mean curvature vs second harmonic (Suppl. Fig. 5)", fontsize=10)
    ax.legend(fontsize=8)
    return fig


def fig_power(res):
    """Fig. 4f (experimental part), Suppl. Figs. 8, 9: dissipated power along s."""
    pw = res.power
    if pw is None:
        return None
    fig, ax = plt.subplots(figsize=(7, 3.2))
    _fixed_margins(fig)
    ax.plot(pw.s_um, pw.total_fw_per_um, color=_BLUE, label=r"total $P_\mathrm{d}$")
    ax.plot(pw.s_um, pw.normal_fw_per_um, color=_GREEN, ls="--", label="normal velocity")
    ax.plot(pw.s_um, pw.tangential_fw_per_um, color=_RED, ls="--", label="tangential velocity")
    ax.plot(pw.s_um, pw.fit_p0_fw_per_um + pw.fit_p1_fw_per_um2 * pw.s_um, color="k", lw=0.8,
            label=f"fit {pw.fit_p0_fw_per_um:.2f} + {pw.fit_p1_fw_per_um2:.3f}·s (eq. S20)")
    ax.set_xlabel("arclength s (µm)")
    ax.set_ylabel(r"$P_\mathrm{d}$ (fW/µm)")
    ax.set_title("Dissipated power per length (Suppl. Figs. 8, 9)", fontsize=10)
    ax.legend(fontsize=8)
    return fig


def fig_snapshots(res):
    """Fig. 1a / 3d: stroboscopic view of the tracked midlines and the tether."""
    if not res.recording.has_positions:
        return None
    pts = res.kymograph.points_um
    fps = res.recording.fps
    step = max(1, int(round(0.004 * fps)))
    n = min(len(pts), int(round(1.0 / max(res.fundamental_hz, 1e-3) * fps)) + 1)
    fig, ax = plt.subplots(figsize=(5, 5))
    _fixed_margins(fig)
    for i, t in enumerate(range(0, n, step)):
        ax.plot(pts[t, :, 0], pts[t, :, 1], color=plt.cm.viridis(i / max(n // step, 1)),
                lw=1)
    if res.tether_um is not None:
        ax.plot(*res.tether_um, "k+", ms=12, mew=2, label="tether")
        ax.legend(fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (µm)")
    ax.set_ylabel("y (µm)")
    ax.set_title(f"One beat, every {1000 * step / fps:.0f} ms (Fig. 3d style)", fontsize=10)
    return fig


def fig_stimulus(res):
    """Fig. 3c,d: one beat before and after the stimulus, and the before/after means."""
    st = res.stimulus
    if st is None:
        return None
    fps = res.recording.fps
    n_beat = int(round(fps / max(res.fundamental_hz, 1e-3))) + 1
    step = max(1, int(round(0.004 * fps)))
    pts = res.kymograph.points_um
    qs = [q for q in ("beat_frequency_hz", "rotation_hz", "second_harmonic_intensity_per_um",
                      "mean_curvature_per_um") if q in st.before]
    ncol = (2 if pts is not None else 0) + 1
    fig, axes = plt.subplots(1, ncol, figsize=(4 * ncol, 3.6), constrained_layout=True)
    axes = np.atleast_1d(axes)
    if pts is not None:
        t_s = int(round(st.stimulus_time_s * fps))
        for ax, (a, title) in zip(axes[:2], ((max(0, t_s - n_beat), "before"),
                                             (min(len(pts) - n_beat, t_s), "after")),
                                  strict=True):
            for i, t in enumerate(range(a, a + n_beat, step)):
                ax.plot(pts[t, :, 0], pts[t, :, 1], lw=0.8,
                        color=plt.cm.viridis(i * step / n_beat))
            ax.set_aspect("equal")
            ax.set_title(f"one beat {title} the stimulus (Fig. 3d)", fontsize=9)
            ax.set_xlabel("x (µm)")
    ax = axes[-1]
    y = np.arange(len(qs))[::-1]
    b = [st.before[q]["mean"] for q in qs]
    a = [st.after[q]["mean"] for q in qs]
    scale = np.array([max(abs(u), abs(v)) or 1.0 for u, v in zip(b, a, strict=True)])
    ax.barh(y + 0.2, np.array(b) / scale, 0.4, label="before", color=_GREY)
    ax.barh(y - 0.2, np.array(a) / scale, 0.4, label="after", color=_RED)
    ax.set_yticks(y, [_STIMULUS_LABELS.get(q, q) for q in qs], fontsize=8)
    ax.set_xlabel("mean, scaled to the larger of the two")
    ax.set_title(f"{st.window_s:g} s before/after t = {st.stimulus_time_s:g} s (Fig. 3e–g)",
                 fontsize=9)
    _legend_below(ax, ncol=2)
    if pts is not None:
        axes[0].set_ylabel("y (µm)")
    return fig


#: The quantities compared before and after a stimulus, in words.
_STIMULUS_LABELS = {"beat_frequency_hz": "beat rate", "rotation_hz": "rotation Ω",
                    "second_harmonic_intensity_per_um": "second harmonic\nC2 sin(φ + φ0)",
                    "mean_curvature_per_um": "mean curvature C0"}


_PRED_LABELS = {
    "eq4": "closed form, eq. 4 as printed",
    "corrected": "closed form, corrected (rod, S7)",
    "exact": "exact RFT of the harmonics, rod (S7)",
    "balance": "torque balance of the harmonics (windows)",
    "balance_median": "torque balance of the median harmonics",
    "exact_midlines": "exact RFT of the tracked shapes, rod (S7)",
    "balance_midlines": "torque balance of the tracked shapes",
    "balance_harmonics": "torque balance of the slow part and two harmonics (phase-locked)",
    "balance_k2": "torque balance of the harmonics at one s0, measured k2",
}


def _axis_limit(values: list[float]) -> float:
    """Half-width of a symmetric axis that shows the bulk of ``values``: an outlier (more
    than 4× the median magnitude) is drawn off-scale instead of squashing the rest."""
    mags = np.abs(np.asarray([v for v in values if v is not None and np.isfinite(v)]))
    if not len(mags):
        return 1.0
    typical = float(np.median(mags)) or float(mags.max()) or 1.0
    inside = mags[mags <= 4 * typical]
    return 1.25 * float(inside.max() if len(inside) else typical)


def fig_theory(res):
    """Measured rotation (with its interval) beside the resistive-force predictions.

    The recommended prediction is green, the others grey; a prediction far outside the
    others (a closed form beyond its small-curvature assumption) is drawn to the edge of
    the axis with an arrow and its value, not to scale. Predictions that are not
    available are left out.
    """
    pred = res.summary.get("predicted_rotation_hz")
    if not pred or res.rotation_hz is None:
        return None
    rot = res.summary["rotation_hz"]
    rec = (res.summary.get("predicted_rotation_recommended") or {}).get("estimate")
    keys = [k for k, v in pred.items() if v is not None and np.isfinite(v)]
    labels = ["measured (whole beats)"] + [_PRED_LABELS.get(k, k)
                                           + (" — recommended" if k == rec else "")
                                           for k in keys]
    values = [rot["mean"]] + [pred[k] for k in keys]
    colours = [_BLUE] + [_GREEN if k == rec else _GREY for k in keys]
    lim = _axis_limit(values)
    fig, ax = plt.subplots(figsize=(7.5, 0.45 * len(labels) + 1.4))
    # the labels' own width on the left (up to 4.8 in: the longest prediction recommended)
    # on top the title and (vector files) the panel letter, 4 % of the panel above it
    _fixed_margins(fig, left=_text_width_in(fig, labels, fontsize=8) + 0.2, right=0.2,
                   bottom=0.55, top=0.5)
    y = np.arange(len(labels))[::-1]
    shown = np.clip(values, -lim, lim)
    ax.barh(y, shown, color=colours)
    for yi, v, sv in zip(y, values, shown, strict=True):
        if v != sv:  # off scale
            ax.annotate(f"{v:.3g} Hz, off scale", xy=(sv, yi),
                        xytext=(sv - np.sign(v) * 0.55 * lim, yi), ha="center", va="center",
                        fontsize=7, color="w", arrowprops={"arrowstyle": "->", "color": "w"})
    lo, hi = rot.get("ci95") or (None, None)
    if lo is not None:
        ax.errorbar([rot["mean"]], [y[0]], xerr=[[rot["mean"] - lo], [hi - rot["mean"]]],
                    fmt="none", color="k", capsize=3, lw=1)
    # each side of zero only as wide as the bars on it need
    ax.set_xlim(-lim if np.min(shown) < -0.05 * lim else -0.15 * lim,
                lim if np.max(shown) > 0.05 * lim else 0.15 * lim)
    ax.set_yticks(y, labels, fontsize=8)
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlabel("Ω (Hz, counter-clockwise +)")
    ax.set_title("Rotation: measured (95 % interval) and predicted", fontsize=10)
    return fig


def fig_second_harmonic_time(res):
    """C2(t) and φ(t) per window with 95 % bands (noise), and Ω(t) with its band."""
    sp = res.spectrograms[res.reference_s0_um]
    n = 3 if res.rotation_hz is not None else 2
    fig, axes = plt.subplots(n, 1, figsize=(8, 2.2 * n), sharex=True)
    # room above the first panel and between the panels for the legends over them
    _fixed_margins(fig, left=1.0, right=0.15, bottom=0.55, top=0.6, hspace=0.4)
    sh = res.summary["second_harmonic"]
    lo, hi = sh["ci95_per_um"]
    shown = float(np.ptp([np.nanmin(sp.c2), np.nanmax(sp.c2), lo, hi,
                          sh["noise_floor_per_um"]]))
    # a band thinner than the line is not drawn; the line's entry says so (as fig_rotation)
    thin = sp.c2_se is not None and not _visible_band(sp.c2, 1.96 * sp.c2_se,
                                                      shown_range=shown)
    axes[0].plot(sp.time_s, sp.c2, color=_RED, lw=1, label="C2 per window" + (
        " (its 95 % band is thinner than the line)" if thin else ""))
    if sp.c2_se is not None and not thin:
        axes[0].fill_between(sp.time_s, np.maximum(sp.c2 - 1.96 * sp.c2_se, 0),
                             sp.c2 + 1.96 * sp.c2_se, color=_RED, alpha=0.25, lw=0,
                             label="95 % band per window")
    axes[0].axhline(sh["amplitude_per_um"], color="k", lw=0.8, label="recording C2")
    axes[0].axhspan(lo, hi, color="k", alpha=0.1, label="its 95 % interval")
    axes[0].axhline(sh["noise_floor_per_um"], color=_GREY, ls=":", label="noise floor")
    axes[0].set_ylabel("C2 (1/µm)")
    _legend_above(axes[0], ncol=4)
    fig.suptitle(f"Second harmonic at s0 = {sp.s0_um:.1f} µm per window "
                 f"(measured on: {sh['estimator']})", fontsize=10)
    axes[1].plot(sp.time_s, sp.phase_rad, ".", ms=3, color=_RED)
    if sp.phase_se_rad is not None:
        se = np.minimum(sp.phase_se_rad, np.pi)
        axes[1].errorbar(sp.time_s, sp.phase_rad, yerr=1.96 * se, fmt="none", color=_RED,
                         alpha=0.3, lw=0.6)
    axes[1].set_ylim(-np.pi, np.pi)
    axes[1].set_ylabel("φ (rad)")
    if n == 3:
        b = 1.96 * res.rotation_se_hz if res.rotation_se_hz else None
        thin = b is not None and not _visible_band(res.rotation_hz, b,
                                                   shown_range=np.ptp(res.rotation_hz))
        axes[2].plot(res.time_s, res.rotation_hz, color=_BLUE, label="Ω(t)" + (
            " (its 95 % band is thinner than the line)" if thin else ""))
        if b is not None and not thin:
            axes[2].fill_between(res.time_s, res.rotation_hz - b, res.rotation_hz + b,
                                 color=_BLUE, alpha=0.25, lw=0, label="95 % band of Ω(t)")
        axes[2].set_ylabel("Ω (Hz)")
        _legend_above(axes[2], ncol=2)
    axes[-1].set_xlabel("time (s)")
    return fig


def fig_harmonics_along_s(res):
    """C1(s), C2(s) with 95 % intervals and noise floor; φ(s); each harmonic's wavelength."""
    pr = res.profile
    if pr is None:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    _fixed_margins(fig, left=0.75, right=0.15, bottom=1.1, top=0.5, wspace=0.8)
    s = pr.s_um
    for y, ci, col, lab in ((pr.c1_per_um, pr.c1_ci95_per_um, _BLUE, "C1"),
                            (pr.c2_per_um, pr.c2_ci95_per_um, _RED, "C2")):
        axes[0].plot(s, y, color=col, label=lab)
        axes[0].fill_between(s, ci[:, 0], ci[:, 1], color=col, alpha=0.25, lw=0,
                             label=f"{lab}, 95 % interval")
    axes[0].plot(s, pr.noise_floor_per_um, color=_GREY, ls=":", label="noise floor (C2)")
    axes[0].set_xlabel("s (µm)")
    axes[0].set_ylabel("amplitude (1/µm)")
    _legend_below(axes[0], gap_in=0.5, ncol=3)

    def lam(v, ci):
        if v is None:
            return "—"
        return f"{v:.1f} µm" + (f" [{ci[0]:.1f}, {ci[1]:.1f}]" if ci else "")

    axes[0].set_title(f"Harmonics along s\nλ1 = {lam(pr.wavelength1_um, pr.wavelength1_ci95_um)}"
                      f", λ2 = {lam(pr.wavelength2_um, pr.wavelength2_ci95_um)}", fontsize=9)
    ok = pr.c2_resolved
    axes[1].plot(s[ok], pr.phi_rad[ok], "o", ms=3, color=_RED, label="C2 resolved")
    axes[1].plot(s[~ok], pr.phi_rad[~ok], "o", ms=3, mfc="none", color=_GREY,
                 label="C2 not resolved")
    hw = 0.5 * (pr.phi_ci95_rad[:, 1] - pr.phi_ci95_rad[:, 0])
    axes[1].errorbar(s, pr.phi_rad, yerr=hw, fmt="none", color=_RED, alpha=0.4, lw=0.7)
    axes[1].set_ylim(-np.pi, np.pi)
    axes[1].set_xlabel("s (µm)")
    axes[1].set_ylabel("φ(s) = local phase + k1·s (rad)")
    axes[1].set_title("Second-harmonic phase along s (eq. 5's single k: constant φ)",
                      fontsize=9)
    _legend_below(axes[1], gap_in=0.5, ncol=2)
    return fig


def fig_estimator_stability(res):
    """C2 at s0 against the number of modes of the reconstruction, raw and smoothed.

    The raw and the smoothed estimates are points of a panel of their own, beside the
    curve against the modes: as levels across it they lay on its points (and on each other
    when they agree) and could not be seen."""
    st = res.stability
    if not st:
        return None
    fig, (ax, side) = plt.subplots(1, 2, figsize=(7.5, 3.6), sharey=True,
                                   gridspec_kw={"width_ratios": [4, 1]})
    _fixed_margins(fig, left=0.85, right=0.15, bottom=1.1, top=0.35, wspace=0.2)
    ax.plot(st["n_modes"], st["c2_modes_per_um"], "o-", color=_RED, ms=4,
            label="from the first n modes")
    n_sig = res.modes.n_significant
    ax.axvline(max(res.params.min_reconstruction_modes, n_sig), color=_GREY, lw=0.6,
               ls="--", label="the paper's choice: max(3, significant modes)")
    ax.axhline(st["noise_floor_raw_per_um"], color=_GREY, ls=":", label="noise floor (raw)")
    ax.set_xlabel("modes in the reconstruction")
    ax.set_ylabel("noise-corrected C2 (1/µm)")
    ax.set_title(f"Stability of C2 at s0 = {res.reference_s0_um:g} µm against the estimator",
                 fontsize=10)
    _legend_below(ax, gap_in=0.5, ncol=2)
    side.plot([0], [st["c2_raw_per_um"]], "s", color="k", ms=6)
    side.plot([1], [st["c2_smoothed_per_um"]], "o", color=_BLUE, ms=6)
    side.set_xlim(-0.6, 1.6)
    side.set_xticks([0, 1], ["raw", "smoothed\n(default)"], fontsize=8)
    side.set_title("whole curvature", fontsize=9)
    return fig


def fig_rotation_by_harmonic(res):
    """Which part of the beat turns the cell: the torque balance on shapes rebuilt from
    beat-phase-locked bands (with intervals) beside the balance on the tracked shapes, the
    curvature variance of each band, and the split of the rotation per stretch of the
    recording (slow part and second harmonic, each with the first harmonic)."""
    a = getattr(res, "rotation_by_harmonic", None)
    if a is None:
        return None
    segs = a.segments
    n = 3 if segs else 2
    fig, axes = plt.subplots(1, n, figsize=(4.2 * n, 3.6))
    # the legends under the panels: inside, "best" could still sit on a bar
    _fixed_margins(fig, left=1.0, right=0.15, bottom=0.95, top=0.35, wspace=1.0)
    keys = list(a.rotation_hz)
    vals = np.array([a.rotation_hz[k] for k in keys])
    err = np.array([[v - (a.ci95_hz[k] or [v, v])[0], (a.ci95_hz[k] or [v, v])[1] - v]
                    for k, v in zip(keys, vals, strict=True)]).T
    ax = axes[0]
    y = np.arange(len(keys))[::-1]
    ax.barh(y, vals, xerr=err, color=[_RED if v < 0 else _BLUE for v in vals], alpha=0.8,
            error_kw={"lw": 0.8})
    bal = (res.predictions.rotation_hz.get("balance_midlines")
           if getattr(res, "predictions", None) is not None else None)
    if bal is not None:
        ax.axvline(bal, color="k", ls="--", lw=0.8,
                   label=f"balance on the tracked shapes {bal:+.3f} Hz")
        _legend_below(ax, gap_in=0.5)
    ax.axvline(0, color="k", lw=0.5)
    ax.set_yticks(y, [f"bands {k}" for k in keys], fontsize=8)
    ax.set_xlabel("Ω of the rebuilt shapes (Hz, CCW +)")
    ax.set_title("rotation by harmonic", fontsize=9)
    ax = axes[1]
    vs = a.variance_share
    ax.bar(list(vs), [100 * v for v in vs.values()], color=_GREY)
    ax.set_ylabel("curvature variance (%)")
    ax.set_xlabel("band (n × beat phase)")
    ax.set_title("variance of each band", fontsize=9)
    if segs:
        ax = axes[2]
        x = np.arange(len(segs))
        slow = [g["rotation_hz"]["0,1"] for g in segs]
        second = [g["rotation_hz"]["1,2"] for g in segs]
        ax.bar(x - 0.2, slow, width=0.4, color=_GREEN, label="slow part with the first")
        ax.bar(x + 0.2, second, width=0.4, color=_RED,
               label="second harmonic with the first")
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xticks(x, [f"{g['start_s']:.1f}–{g['end_s']:.1f} s" for g in segs], fontsize=8)
        ax.set_ylabel("Ω of the rebuilt shapes (Hz)")
        ax.set_title("the split over the recording", fontsize=9)
        _legend_below(ax, gap_in=0.5)  # one column: two wide entries fit the panel
    return fig


def fig_steering(res):
    """Steering over time: the measured Ω per window of whole beats (with its standard
    error) and each driver scaled by its least-squares fit, the verdict in the title."""
    st = getattr(res, "steering", None)
    if st is None:
        return None
    from flagella.analysis.steering import DRIVER_LABELS

    t = st.windows.time_s
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 5.6), sharex=True)
    # the legends right of the panels: the drivers' names and r, p in a fixed format
    _fixed_margins(fig, left=0.85, right=3.75, bottom=0.55, top=0.35, hspace=0.25)
    a1.errorbar(t, st.rotation_hz, yerr=1.96 * st.rotation_se_hz, color="k", marker="o",
                ms=3, lw=1, capsize=2, label="measured Ω (95 % band)")
    colours = {"mean_curvature": _GREEN, "junction_angle": "#9467bd",
               "second_harmonic_amplitude": _RED, "second_harmonic_intensity": "#ff7f0e"}
    for name, col in colours.items():
        s = st.stats.get(name)
        if s is None or s.r is None:
            continue
        a1.plot(t, st.fitted_hz(name), color=col, lw=1.2,
                label=f"{DRIVER_LABELS[name]} (r = {s.r:+.2f}, p = {s.p_value:.2f})")
    a1.set_ylabel("Ω (Hz, CCW +)")
    a1.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    a1.set_title(f"steering over time: {st.driver.replace('_', ' ')}", fontsize=10)
    for name, col in (("balance_shapes", "k"), ("balance_slow", _GREEN),
                      ("balance_second", _RED)):
        x = st.drivers.get(name)
        if x is None:
            continue
        a2.plot(t, x * st.windows.beat_hz, color=col, lw=1.2, ls="--" if col != "k" else "-",
                label=DRIVER_LABELS[name])
    a2.plot(t, st.rotation_hz, color="k", marker="o", ms=3, lw=0, label="measured Ω")
    a2.set_xlabel("time (s)")
    a2.set_ylabel("Ω (Hz, CCW +)")
    a2.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig


#: (file stem, caption, function) in report order.
FIGURES: list[tuple[str, str, Callable]] = [
    ("snapshots", "Tracked midlines over one beat with the tether point.", fig_snapshots),
    ("rotation", "Rotation velocity Ω(t) (Fig. 1b) and its correlation with the "
                 "second-harmonic intensity and mean curvature (Fig. 3a).", fig_rotation),
    ("kymograph", "Curvature kymograph (Fig. 1c) and its reconstruction from the "
                  "significant modes (Suppl. Fig. 1).", fig_kymograph),
    ("curvature_traces", "Curvature at two arclengths (Fig. 1d).", fig_curvature_traces),
    ("spectra", "Power spectra of the curvature (Fig. 1e).", fig_spectra),
    ("spectrogram", "Sliding spectrogram and rotation (Suppl. Fig. 3).", fig_spectrogram),
    ("modes", "Principal shape modes and their significance (Fig. 2a, Suppl. Fig. 2).",
     fig_modes),
    ("mode_amplitudes", "Mode amplitudes χ1, χ2 (Fig. 2b).", fig_mode_amplitudes),
    ("limit_cycle", "Limit cycle P(χ1, χ2) and phase velocity ω(α) (Fig. 2d,e).",
     fig_limit_cycle),
    ("correlation", "Ω/ω0 against C2 sin(φ + φ0) at two arclengths (Suppl. Fig. 4), and "
                    "R(φ0) with the R that chance (shifted rotation series) and a constant "
                    "rotation reach.",
     fig_correlation),
    ("c0_ratio", "|C0|/|C2| (Suppl. Fig. 5).", fig_c0_ratio),
    ("second_harmonic_time", "C2(t) and φ(t) per window with 95 % bands from the noise, the "
                             "recording's C2 with its interval and noise floor, and Ω(t) with "
                             "its band.", fig_second_harmonic_time),
    ("harmonics_along_s", "C1(s), C2(s) with 95 % intervals, φ(s), and each harmonic's "
                          "wavelength from its phase slope along s.",
     fig_harmonics_along_s),
    ("estimator_stability", "C2 against the number of modes of the reconstruction, the raw "
                            "and the smoothed curvature (noise-corrected).",
     fig_estimator_stability),
    ("power", "Dissipated power along the flagellum (Suppl. Figs. 8, 9).", fig_power),
    ("theory", "Measured mean rotation (whole beats, 95 % interval) and the "
               "resistive-force predictions; green: the recommended prediction.", fig_theory),
    ("rotation_by_harmonic", "Which part of the beat turns the cell: the torque balance on "
                             "shapes rebuilt from bands locked to the beat phase (band n at n "
                             "times the phase; band 0 the slow part with the junction angle) "
                             "beside the balance on the tracked shapes, the curvature variance "
                             "of each band, and the split of the rotation over the recording.",
     fig_rotation_by_harmonic),
    ("steering", "Steering over time: the measured rotation per window of whole beats and "
                 "each candidate driver scaled by its fit (top); the torque balances of the "
                 "tracked shapes, of the slow part and of the second harmonic (bottom).",
     fig_steering),
    ("stimulus", "Before and after the stimulus (Fig. 3c–g).", fig_stimulus),
]
