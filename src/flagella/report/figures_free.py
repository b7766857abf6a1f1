"""Figures and the report section of a free swimmer and a 3D cell (issue 22).

:func:`free_swimming_section` draws the figures of ``AnalysisResult.free_swimming`` and
``AnalysisResult.three_d`` into the report's ``figures/`` folder and returns the HTML of
the section (the CASA table, the 3D numbers, the figures); the report calls it once.
"""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

__all__ = ["free_swimming_section", "fig_free_path", "fig_free_flagellum_3d",
           "fig_free_beat_plane", "fig_free_kymographs", "FREE_FIGURES"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def fig_free_path(res):
    """The head's track and its beat-averaged path, coloured by time (x-y)."""
    fs = res.free_swimming
    if fs is None:
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    h, p, t = fs.head_um, fs.average_path_um, fs.time_s
    ax.plot(h[:, 0], h[:, 1], color="0.75", lw=0.6, label="head (curvilinear path)")
    ok = np.isfinite(p).all(axis=1)
    sc = ax.scatter(p[ok, 0], p[ok, 1], c=t[ok], s=4, cmap="viridis",
                    label="beat-averaged path")
    ax.plot(*h[0, :2], "o", color="k", ms=4)
    fig.colorbar(sc, ax=ax, label="time (s)")
    c = fs.summary.get("path_curvature_per_um")
    ax.set_title("path" + ("" if c is None else f": curvature {c:+.4f} 1/µm"), fontsize=9)
    ax.set_xlabel("x (µm)")
    ax.set_ylabel("y (µm)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig


def _beat_frames(res, n_beats: float = 2.0, per_beat: int = 6) -> np.ndarray:
    fps = float(res.recording.fps)
    f = res.summary.get("beat_frequency_hz") or res.fundamental_hz
    n = res.kymograph.curvature_per_um.shape[0]
    start = n // 3
    stop = min(n - 1, start + int(round(n_beats * fps / f)))
    return np.unique(np.linspace(start, stop, int(n_beats * per_beat) + 1).astype(int))


def fig_free_flagellum_3d(res):
    """The flagellum in 3D over two beats (lab frame)."""
    g = res.three_d
    if g is None:
        return None
    plt = _plt()
    fig = plt.figure(figsize=(6, 4.5))
    ax = fig.add_subplot(projection="3d")
    frames = _beat_frames(res)
    cmap = plt.get_cmap("plasma")
    for i, t in enumerate(frames):
        q = g.points_um[t]
        ok = np.isfinite(q).all(axis=1)
        ax.plot(q[ok, 0], q[ok, 1], q[ok, 2], color=cmap(i / max(1, len(frames) - 1)), lw=1)
    ax.set_xlabel("x (µm)")
    ax.set_ylabel("y (µm)")
    ax.set_zlabel("z (µm)")
    ax.set_title("flagellum over two beats (colour: time)", fontsize=9)
    fig.tight_layout()
    return fig


def fig_free_beat_plane(res):
    """Beat-plane tilt and rolling angle over time, and the beat in its own plane."""
    g, fs = res.three_d, res.free_swimming
    if g is None:
        return None
    plt = _plt()
    fps = float(res.recording.fps)
    t = np.arange(len(g.tilt_deg)) / fps
    fig, axs = plt.subplots(1, 3, figsize=(11, 3.4))
    axs[0].plot(t, g.tilt_deg, lw=0.8)
    axs[0].set_ylabel("tilt against the focal plane (°)")
    axs[0].set_xlabel("time (s)")
    axs[1].plot(t, np.degrees(g.roll_angle_rad), lw=0.8, color="C1")
    td = res.summary.get("three_d") or {}
    r = td.get("rolling_hz")
    axs[1].set_title("rolling " + (f"{r:+.2f} Hz" if r is not None else "not resolvable"),
                     fontsize=9)
    axs[1].set_ylabel("roll angle ρ (°)")
    axs[1].set_xlabel("time (s)")
    wave = g.plane_um if fs is None else fs.head_frame_um
    for i, k in enumerate(_beat_frames(res, 1.0, 8)):
        axs[2].plot(wave[k, :, 0], wave[k, :, 1], color=plt.get_cmap("viridis")(i / 8), lw=1)
    axs[2].set_aspect("equal", adjustable="datalim")
    axs[2].set_title("one beat in its plane (head frame)", fontsize=9)
    axs[2].set_xlabel("µm")
    fig.tight_layout()
    return fig


def fig_free_kymographs(res):
    """3D curvature and torsion kymographs."""
    g = res.three_d
    if g is None:
        return None
    plt = _plt()
    sc = g.space
    fps = float(res.recording.fps)
    n = sc.curvature_per_um.shape[0]
    fig, axs = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
    ext = [sc.s_curvature_um[0], sc.s_curvature_um[-1], n / fps, 0]
    im = axs[0].imshow(sc.curvature_per_um, aspect="auto", extent=ext, cmap="magma",
                       interpolation="nearest")
    fig.colorbar(im, ax=axs[0], label="κ (1/µm)")
    tau = sc.torsion_per_um
    lim = float(np.nanpercentile(np.abs(tau), 95)) if np.isfinite(tau).any() else 1.0
    ext = [sc.s_torsion_um[0], sc.s_torsion_um[-1], n / fps, 0]
    im = axs[1].imshow(tau, aspect="auto", extent=ext, cmap="RdBu_r", vmin=-lim, vmax=lim,
                       interpolation="nearest")
    fig.colorbar(im, ax=axs[1], label="τ (1/µm)")
    axs[0].set_ylabel("time (s)")
    for ax, name in zip(axs, ("curvature", "torsion"), strict=True):
        ax.set_xlabel("s (µm)")
        ax.set_title(f"3D {name} (windows of {sc.window_um:.1f} µm)", fontsize=9)
    fig.tight_layout()
    return fig


#: (file stem, caption, function) of the section's figures.
FREE_FIGURES = [
    ("free_path", "The head's curvilinear path (grey) and its beat-averaged path coloured "
                  "by time (x-y).", fig_free_path),
    ("free_flagellum_3d", "The flagellum in 3D over two beats.", fig_free_flagellum_3d),
    ("free_beat_plane", "The beat plane: its tilt against the focal plane, the rolling angle "
                        "about the swimming direction, and one beat in its own plane.",
     fig_free_beat_plane),
    ("free_kymographs", "3D curvature and torsion along the flagellum over time.",
     fig_free_kymographs),
]

_CASA_ROWS = [("VCL", "vcl_um_per_s", "µm/s"), ("VAP", "vap_um_per_s", "µm/s"),
              ("VSL", "vsl_um_per_s", "µm/s"), ("LIN", "lin", ""), ("STR", "str", ""),
              ("WOB", "wob", ""), ("ALH", "alh_um", "µm"), ("BCF", "bcf_hz", "Hz"),
              ("path curvature", "path_curvature_per_um", "1/µm"),
              ("body turning rate", "body_turning_rate_hz", "Hz")]
_3D_ROWS = [("rolling", "rolling_hz", "Hz"), ("beat-plane tilt", "beat_plane_tilt_deg", "°"),
            ("out-of-plane r.m.s.", "out_of_plane_rms_um", "µm"),
            ("torsion (median)", "torsion_median_per_um", "1/µm")]


def _fmt(v) -> str:
    if v is None:
        return "—"
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return f"{v:.4g}" if isinstance(v, float) else html.escape(str(v))


def _table(block: dict, rows) -> str:
    cells = "".join(f"<tr><th>{html.escape(n)}</th><td>{_fmt(block.get(k))} {u}</td></tr>"
                    for n, k, u in rows)
    return f"<table>{cells}</table>"


def free_swimming_section(result, out_dir, *, figure_format: str = "png") -> list[str]:
    """The report's free-swimming / 3D section (empty for a tethered 2D cell)."""
    from flagella.report.figures import save_figure

    s = result.summary
    fsb, tdb = s.get("free_swimming"), s.get("three_d")
    if fsb is None and tdb is None:
        return []
    plt = _plt()
    out = Path(out_dir)
    body = ["<h2>Free swimming and 3D</h2>"]
    if fsb is not None:
        body += ["<p>CASA quantities of the head (WHO laboratory manual, 6th ed., 2021; "
                 "x-y projection; VAP along the beat-averaged path):</p>",
                 _table(fsb, _CASA_ROWS)]
        ci = fsb.get("path_curvature_ci95_per_um")
        if ci:
            body.append(f"<p>Path curvature 95 % interval: {_fmt(ci)} 1/µm.</p>")
        th = fsb.get("theory")
        if th:
            body.append("<p>Resistive-force theory of the tracked shapes (free, with the "
                        "head): speed " + _fmt(th.get("predicted_speed_um_per_s"))
                        + " µm/s (measured " + _fmt(th.get("measured_speed_um_per_s"))
                        + "), turning " + _fmt(th.get("predicted_turning_rate_hz"))
                        + " Hz (measured " + _fmt(th.get("measured_turning_rate_hz"))
                        + "); S16 path curvature " + _fmt(th.get("s16_path_curvature_per_um"))
                        + " 1/µm.</p>")
    if tdb is not None:
        body.append(_table(tdb, _3D_ROWS))
        if tdb.get("rolling_note"):
            body.append(f"<p>Rolling: {html.escape(tdb['rolling_note'])}.</p>")
    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    for stem, caption, func in FREE_FIGURES:
        fig = func(result)
        if fig is None:
            continue
        paths = save_figure(fig, figdir / stem, figure_format=figure_format)
        plt.close(fig)
        rel = [p.relative_to(out).as_posix() for p in paths]
        body.append(f"<figure><img src='{rel[0]}' alt='{html.escape(caption)}'><figcaption>"
                    f"{html.escape(caption)}</figcaption></figure>")
    return body
