"""The tracking's quality-control images: the contact sheet and the overlay GIF.

``tracking_contact_sheet.png``
    Twelve frames spread over the recording with midline, head and tether drawn, a legend
    and a scale bar (a round length in µm, about a fifth of the panel's width); only each
    panel's crop is drawn.
``tracking_overlay.gif``
    The first frames (up to 50) with the midline drawn, played at 50 frames/s (10× slow
    motion for a 500 frames/s recording: GIF cannot show 2 ms frames), one fixed palette.

Both read a :class:`~flagella.tracking.tracker.TrackingResult` or the lighter
:class:`~flagella.tracking.figure_process.FigureInput` (``recording``, ``quality``'s
``tracked`` and ``reason``, ``snapshots``, ``summary()``); they are drawn in a second
process (:mod:`~flagella.tracking.figure_process`) while the data files are written.
"""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np

from flagella.io.atomic import atomic_path
from flagella.tracking.coordinates import um_to_pixel

__all__ = ["contact_sheet_figure", "sheet_frames", "sheet_axes"]


def _crop(points_px: np.ndarray, *, pad: int, shape: tuple[int, int]):
    """Rows r0:r1 and columns c0:c1 of an (H, W) frame holding ``points_px`` ((M, 2) as
    (column, row) px) with ``pad`` px around them; the whole frame when there are none."""
    h, w = shape
    if not len(points_px):
        return 0, h, 0, w
    c0 = int(max(np.floor(points_px[:, 0].min()) - pad, 0))
    c1 = int(min(np.ceil(points_px[:, 0].max()) + pad, w))
    r0 = int(max(np.floor(points_px[:, 1].min()) - pad, 0))
    r1 = int(min(np.ceil(points_px[:, 1].max()) + pad, h))
    return r0, r1, c0, c1

def _display(frame: np.ndarray, invert: bool, *, crop=None) -> np.ndarray:
    """Frame scaled to [0, 1] for display (square-root stretch: the flagellum is much
    dimmer than the head); the levels are the whole frame's, the result only the
    ``crop`` (r0, r1, c0, c1) when given."""
    f = frame.astype(np.float32)
    if invert:
        f = -f
    lo, hi = np.percentile(f[::2, ::2], [1, 99.9])
    if crop is not None:
        f = f[crop[0]:crop[1], crop[2]:crop[3]]
    return np.sqrt(np.clip((f - lo) / max(hi - lo, 1e-9), 0, 1))


def _to_px(result):
    """µm (the result's frame) → (column, row) of the frames."""
    rec = result.recording
    kw = {"pixel_size_um": float(rec.meta["pixel_size_um"]),
          "height_px": int(next(iter(result.snapshots.values())).shape[0]),
          "y_axis": str(rec.meta.get("y_axis", "up"))}
    return lambda xy: um_to_pixel(xy, **kw)


def sheet_frames(n_frames: int, snapshots) -> list[int]:
    """The frames the contact sheet shows: up to twelve spread over the recording, of those
    kept as ``snapshots`` (else the first twelve kept)."""
    want = np.unique(np.linspace(0, n_frames - 1, min(n_frames, 12)).round().astype(int))
    return [int(t) for t in want if int(t) in snapshots] or sorted(snapshots)[:12]


def _scale_bar_um(width_um: float) -> float:
    """A round bar length about a fifth of the panel width, µm."""
    for v in (50.0, 20.0, 10.0, 5.0, 2.0, 1.0):
        if v <= 0.3 * width_um:
            return v
    return 0.5


def sheet_axes(n_panels: int):
    """The contact sheet's empty figure and panels for ``n_panels`` frames (up to four a
    row): ``(figure, [axes, ...])``. Made ahead of the drawing where the panel count is
    known (:mod:`~flagella.tracking.figure_process` makes the 12-panel one while the
    recording is tracked): the drawing is the same either way."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    n = max(int(n_panels), 1)
    cols = min(4, n)
    rows = int(np.ceil(n / cols))
    fig = Figure(figsize=(3.2 * cols, 3.0 * rows + 0.5), dpi=100)
    FigureCanvasAgg(fig)
    return fig, [fig.add_subplot(rows, cols, k + 1) for k in range(n)]


def contact_sheet_figure(result, *, prepared=None):
    """The QC contact sheet as a :class:`matplotlib.figure.Figure`.

    Up to twelve frames spread over the recording, shown as displayed (row 0 at the top),
    with the tracked midline, the head centre and the tether point drawn, a legend naming
    them and a scale bar (a round length in µm) in every panel. ``prepared``: an unused
    :func:`sheet_axes` of the right panel count, drawn into (else one is made here).
    """
    from matplotlib import patheffects
    from matplotlib.lines import Line2D

    outline = [patheffects.withStroke(linewidth=3.5, foreground="black")]
    rec = result.recording
    p = float(rec.meta["pixel_size_um"])
    invert = bool(rec.meta.get("invert", False))
    to_px = _to_px(result)
    idx = sheet_frames(rec.n_frames, result.snapshots)
    h, w = result.snapshots[idx[0]].shape
    r0, r1, c0, c1 = _crop(to_px(rec.midlines_um[np.isfinite(rec.midlines_um).all(axis=2)]),
                           pad=15, shape=(h, w))
    bar_um = _scale_bar_um((c1 - c0) * p)
    n = max(len(idx), 1)
    rows = int(np.ceil(n / min(4, n)))
    fig, axes = (prepared if prepared is not None and len(prepared[1]) == len(idx)
                 else sheet_axes(len(idx)))
    tether_px = (to_px(rec.tether_um) if rec.tether_um is not None
                 and np.isfinite(rec.tether_um).all() else None)
    for ax, t in zip(axes, idx, strict=False):
        # only the panel's crop is drawn, placed at its frame pixel coordinates
        ax.imshow(_display(result.snapshots[t], invert, crop=(r0, r1, c0, c1)), cmap="gray",
                  vmin=0, vmax=1, interpolation="nearest",
                  extent=(c0 - 0.5, c1 - 0.5, r1 - 0.5, r0 - 0.5))
        ax.set_xlim(c0 - 0.5, c1 - 0.5)
        ax.set_ylim(r1 - 0.5, r0 - 0.5)
        m = rec.midlines_um[t]
        ok = np.isfinite(m).all(axis=1)
        if ok.any():
            mp = to_px(m[ok])
            hp = to_px(rec.head_um[t])
            ax.plot(mp[:, 0], mp[:, 1], "-", color="tab:red", lw=0.8)
            ax.plot(hp[0], hp[1], "o", ms=3, color="tab:cyan")
        if tether_px is not None:
            ax.plot(tether_px[0], tether_px[1], "x", ms=5, color="gold")
        # scale bar, bottom left, with a dark outline so it shows on any background
        x0 = c0 + 0.06 * (c1 - c0)
        y0 = r1 - 0.08 * (r1 - r0)
        ax.plot([x0, x0 + bar_um / p], [y0, y0], "-", color="white", lw=2.5,
                solid_capstyle="butt", label=f"_scale bar {bar_um:g} um",
                path_effects=outline)
        ax.text(x0 + 0.5 * bar_um / p, y0 - 0.03 * (r1 - r0), f"{bar_um:g} µm",
                color="white", fontsize=6, ha="center", va="bottom", path_effects=outline)
        tracked = bool(np.asarray(result.quality["tracked"])[t])
        reason = str(np.asarray(result.quality["reason"])[t])
        label = f"frame {t}" + ("" if tracked else f": {reason[:28]}")
        ax.set_title(label, fontsize=7)
        ax.set_xticks([])
        ax.set_yticks([])
    handles = [Line2D([], [], color="tab:red", lw=1.2, label="tracked midline (neck → tip)"),
               Line2D([], [], color="tab:cyan", marker="o", ls="", ms=4, label="head centre"),
               Line2D([], [], color="gold", marker="x", ls="", ms=6,
                      label=f"tether point ({rec.meta.get('tether_method', 'estimated')})")]
    frame = ("y up the image: signs as seen here" if rec.meta.get("y_axis", "up") == "up"
             else "y down the image: signs mirrored")
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=7, frameon=False,
               title=f"image as displayed (row 0 at the top); {frame}", title_fontsize=7)
    fig.suptitle(result.summary(), fontsize=8)
    # fixed margins (what tight_layout found for these panels, without its extra draw)
    top = 1.0 - 0.55 / (3.0 * rows + 0.5)
    bottom = 0.75 / (3.0 * rows + 0.5)
    fig.subplots_adjust(left=0.01, right=0.99, bottom=bottom, top=top, wspace=0.04,
                        hspace=0.12)
    return fig


@contextmanager
def _output(path):
    """``path`` itself when it is a binary stream (``io.BytesIO``: drawn into memory),
    else a temporary file moved onto it when complete."""
    if hasattr(path, "write"):
        yield path
    else:
        with atomic_path(path) as tmp:
            yield tmp


def _contact_sheet(result, path, *, prepared=None) -> None:
    """The contact sheet written into ``path`` (a file, or a binary stream)."""
    fig = contact_sheet_figure(result, prepared=prepared)
    with _output(path) as out:
        # zlib level 1: the noisy frames hardly compress, level 6 took 5x as long
        fig.savefig(out, format="png", pil_kwargs={"compress_level": 1})


_GREYS = 254  # grey levels of the overlay GIF's palette (then red and cyan)


def _overlay_gif(result, path) -> None:
    """The overlay GIF written into ``path`` (a file, or a binary stream)."""
    from PIL import Image, ImageDraw

    rec = result.recording
    invert = bool(rec.meta.get("invert", False))  # dark cells are shown bright
    to_px = _to_px(result)
    idx = sorted(result.snapshots)[:50]
    idx = [t for t in idx if t < 50] or sorted(result.snapshots)[:1]
    h, w = result.snapshots[idx[0]].shape
    pts = [to_px(rec.midlines_um[t][np.isfinite(rec.midlines_um[t]).all(axis=1)])
           for t in idx]
    pts = [q for q in pts if len(q)]
    r0, r1, c0, c1 = _crop(np.concatenate(pts) if pts else np.empty((0, 2)), pad=20,
                           shape=(h, w))
    scale = max(1, int(np.ceil(240 / max(r1 - r0, c1 - c0, 1))))
    scale = min(scale, 4)
    # one fixed palette (grey ramp, then the midline's red and the head's cyan): no
    # per-frame colour quantisation
    palette = [v for g in np.linspace(0, 255, _GREYS).round().astype(int) for v in (g, g, g)]
    palette += [255, 40, 40, 0, 220, 255]
    images = []
    for t in idx:
        grey = _display(result.snapshots[t][r0:r1, c0:c1], invert)
        im = Image.fromarray(np.rint(grey * (_GREYS - 1)).astype(np.uint8), mode="P")
        im.putpalette(palette)
        if scale > 1:
            im = im.resize((im.width * scale, im.height * scale), Image.NEAREST)
        draw = ImageDraw.Draw(im)
        m = rec.midlines_um[t]
        ok = np.isfinite(m).all(axis=1)
        if ok.sum() >= 2:
            xy = [((x - c0 + 0.5) * scale, (y - r0 + 0.5) * scale)
                  for x, y in to_px(m[ok])]
            draw.line(xy, fill=_GREYS, width=1)
            hx, hy = to_px(rec.head_um[t])
            hx, hy = (hx - c0 + 0.5) * scale, (hy - r0 + 0.5) * scale
            draw.ellipse([hx - 2, hy - 2, hx + 2, hy + 2], outline=_GREYS + 1)
        images.append(im)
    with _output(path) as out:
        images[0].save(out, format="GIF", save_all=True, append_images=images[1:],
                       duration=20, loop=0, optimize=False)
