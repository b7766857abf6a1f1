"""What a journal asks of a figure, checked on a drawn matplotlib Figure (issue 24, section 3).

:func:`figure_problems` draws the figure with the Agg renderer and lists, in words:

* texts that overlap (tick labels, axis labels, titles, legends, annotations, colour bars;
  tick labels outside the view, which are not drawn, are left out);
* texts cut by the figure's edge (not for figures saved with ``bbox_inches="tight"``,
  which grows the page to hold them);
* raw summary keys or other words with underscores (``c1_per_um``, ``junction_angle_rad``,
  ``lambda2``) where a reader expects words; mathtext (``$P_d$``) is set as sub- and
  superscripts and is not counted;
* a legend placed over the data of its axes (a data line passing under its box);
* a line hidden under another (two lines of one axes drawn on the same pixels);
* an unexplained mark: a dashed or dotted line, or a shaded band, with no legend entry in
  its axes, and a legend entry whose band or line is not drawn.

The checks are geometric and generic: any figure function (those there are now, and those
added later) is checked the same way.
"""

from __future__ import annotations

import re

import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.legend import Legend
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle
from matplotlib.path import Path as MplPath
from matplotlib.text import Text
from matplotlib.transforms import Bbox

#: Words that are summary keys, not words (the issue names these).
RAW_KEYS = ("c1_per_um", "phi_rad", "junction_angle_rad", "lambda2", "c2_over_c1",
            "rotation_hz", "beat_hz", "mode_distance", "T2_over_T1", "tip_um")
_SNAKE = re.compile(r"\w+_\w+")  # any letters (φ_local too) joined by an underscore
_MATH = re.compile(r"\$[^$]*\$")


def _drawn_tick_labels(fig) -> tuple[set[int], set[int]]:
    """(ids of the axis texts drawn, ids of every axis text: tick labels, axis labels, offset
    texts) of every axes; an axes drawn without its axes (``axis("off")``) draws none."""
    drawn, every = set(), set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for t in [*axis.majorTicks, *axis.minorTicks]:
                every.update({id(t.label1), id(t.label2)})
            every.update({id(axis.label), id(axis.offsetText)})
            if not ax.axison or not axis.get_visible():
                continue
            drawn.update({id(axis.label), id(axis.offsetText)})
            for t in axis._update_ticks():  # the ticks inside the view, as draw() takes them
                for lab in (t.label1, t.label2):
                    if lab.get_visible():
                        drawn.add(id(lab))
    return drawn, every


def visible_texts(fig) -> list[Text]:
    """Every text the figure shows (after a draw)."""
    drawn, every = _drawn_tick_labels(fig)
    out = []
    for t in fig.findobj(Text):
        if not t.get_visible() or not t.get_text().strip():
            continue
        if id(t) in every and id(t) not in drawn:
            continue
        if (t.get_alpha() is not None and t.get_alpha() == 0) or not _parents_visible(t):
            continue
        out.append(t)
    return out


def _parents_visible(t: Text) -> bool:
    ax = t.axes
    if ax is not None and not ax.get_visible():
        return False
    leg = _legend_of(t)
    return leg is None or leg.get_visible()


def _legend_of(t: Text):
    fig = t.get_figure()
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is not None and (t in leg.get_texts() or t is leg.get_title()):
            return leg
    for leg in fig.legends:
        if t in leg.get_texts() or t is leg.get_title():
            return leg
    return None


def _describe(t: Text) -> str:
    return repr(t.get_text()[:60])


def _overlaps(texts, renderer) -> list[str]:
    boxes = [(t, t.get_window_extent(renderer)) for t in texts]
    out = []
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            (a, ba), (b, bb) = boxes[i], boxes[j]
            w = min(ba.x1, bb.x1) - max(ba.x0, bb.x0)
            h = min(ba.y1, bb.y1) - max(ba.y0, bb.y0)
            if w > 1.0 and h > 1.0:
                out.append(f"text {_describe(a)} overlaps {_describe(b)}")
    return out


def _clipped(texts, fig, renderer) -> list[str]:
    fb = fig.bbox
    out = []
    for t in texts:
        b = t.get_window_extent(renderer)
        if b.x0 < fb.x0 - 1 or b.y0 < fb.y0 - 1 or b.x1 > fb.x1 + 1 or b.y1 > fb.y1 + 1:
            out.append(f"text {_describe(t)} is cut by the figure's edge")
    return out


def _not_words(texts, identifiers) -> list[str]:
    out = []
    for t in texts:
        s = t.get_text()
        if s in identifiers:
            continue
        plain = _MATH.sub("", s)
        for w in _SNAKE.findall(plain):
            out.append(f"text {_describe(t)} shows the raw name {w!r}")
        for k in RAW_KEYS:
            if re.search(rf"\b{re.escape(k)}\b", plain) and "_" not in k:
                out.append(f"text {_describe(t)} shows the raw name {k!r}")
    return out


def _data_lines(ax) -> list[Line2D]:
    """Lines of data (in data coordinates, with more than one point)."""
    out = []
    for ln in ax.get_lines():
        if not ln.get_visible() or ln.get_transform() != ax.transData:
            continue
        if np.size(ln.get_xdata(orig=False)) > 1:
            out.append(ln)
    return out


def _display_xy(ln) -> np.ndarray:
    xy = ln.get_xydata()
    xy = np.asarray(xy, dtype=float)
    xy = xy[np.isfinite(xy).all(axis=1)]
    return ln.get_transform().transform(xy) if len(xy) else xy


def _legend_over_data(ax) -> list[str]:
    leg = ax.get_legend()
    if leg is None or not leg.get_visible():
        return []
    box = leg.get_window_extent()
    ab = ax.get_window_extent()
    inside = Bbox.intersection(box, ab)
    if inside is None:  # outside the axes: it covers nothing of them
        return []
    box = Bbox.from_extents(box.x0 + 1, box.y0 + 1, box.x1 - 1, box.y1 - 1)
    out = []
    for ln in _data_lines(ax):
        xy = _display_xy(ln)
        if len(xy) < 2:
            continue
        if ln.get_linestyle() not in ("None", "", " "):  # a line: any segment under the box
            hit = MplPath(xy).intersects_bbox(box, filled=False)
        else:  # markers only: any marker under the box
            hit = bool(((xy[:, 0] > box.x0) & (xy[:, 0] < box.x1) & (xy[:, 1] > box.y0)
                        & (xy[:, 1] < box.y1)).any())
        if hit:
            out.append(f"the legend of {_axes_name(ax)} covers the data line "
                       f"{ln.get_label()!r}")
    return out


def _axes_name(ax) -> str:
    return repr(ax.get_title() or ax.get_ylabel() or "an axes")


def _is_level(ln) -> bool:
    """A reference level: a straight horizontal or vertical line (axhline, axvline, or a
    constant drawn as a line)."""
    xy = _display_xy(ln)
    return len(xy) >= 2 and (np.ptp(xy[:, 0]) < 0.5 or np.ptp(xy[:, 1]) < 0.5)


def _hidden_lines(ax) -> list[str]:
    """A reference level drawn (for most of its length) on the pixels of another line: a
    reader cannot see it. Data lines that agree (a model on its data) are not counted."""
    lines = [ln for ln in ax.get_lines() if ln.get_visible() and len(_display_xy(ln)) >= 2]
    out = []
    pts = {id(ln): _sample(_display_xy(ln)) for ln in lines}
    for a in (ln for ln in lines if _is_level(ln)):
        for b in lines:
            if a is b or _same_look(a, b):
                continue
            pa, pb = pts[id(a)], pts[id(b)]
            if len(pb) < 2 or _extent(pa) <= 5:
                continue
            tol = 0.5 * (b.get_linewidth() + (b.get_markersize() if b.get_marker()
                                              not in (None, "None", "", " ") else 0))
            tol = max(tol * ax.get_figure().dpi / 72.0, 1.5)
            if _share_within(pa, pb, tol) >= 0.6:
                out.append(f"in {_axes_name(ax)} the line {a.get_label()!r} is hidden under "
                           f"{b.get_label()!r}")
    return out


def _same_look(a, b) -> bool:
    return (a.get_color() == b.get_color() and a.get_linestyle() == b.get_linestyle()
            and a.get_marker() == b.get_marker())


def _sample(xy: np.ndarray, n: int = 200) -> np.ndarray:
    if len(xy) < 2:
        return xy
    seg = np.r_[0, np.cumsum(np.hypot(*np.diff(xy, axis=0).T))]
    if seg[-1] == 0:
        return xy[:1]
    s = np.linspace(0, seg[-1], n)
    return np.column_stack([np.interp(s, seg, xy[:, 0]), np.interp(s, seg, xy[:, 1])])


def _extent(xy) -> float:
    return float(np.max(np.ptp(xy, axis=0)))


def _share_within(pa, pb, tol) -> float:
    """The share of the points of ``pa`` within ``tol`` px of the polyline ``pb``."""
    a0, a1 = pb[:-1], pb[1:]
    d = a1 - a0
    L2 = np.maximum((d ** 2).sum(axis=1), 1e-12)
    t = np.clip(((pa[:, None, :] - a0[None]) * d[None]).sum(axis=2) / L2[None], 0, 1)
    proj = a0[None] + t[..., None] * d[None]
    dist = np.sqrt(((pa[:, None, :] - proj) ** 2).sum(axis=2)).min(axis=1)
    return float((dist <= tol).mean())


def _legend_labels(ax) -> set[str]:
    legs = [ax.get_legend()] + [leg for leg in ax.get_figure().legends]
    return {t.get_text() for leg in legs if leg is not None for t in leg.get_texts()}


def _unexplained(ax) -> list[str]:
    """Dashed/dotted lines and shaded bands with no legend entry; legend entries with none."""
    labels = _legend_labels_of(ax)
    out = []
    for ln in ax.get_lines():
        if not ln.get_visible():
            continue
        style = ln.get_linestyle()
        if style in ("--", ":", "-.") and ln.get_label() not in labels:
            out.append(f"in {_axes_name(ax)} a {style!r} line has no legend entry")
    for c in ax.collections:
        if isinstance(c, PolyCollection) and c.get_visible() and c.get_label() not in labels \
                and not c.get_label().startswith("_errorbar") and _is_band(c):
            out.append(f"in {_axes_name(ax)} a shaded band has no legend entry")
    for p in ax.patches:  # axhspan / axvspan
        if isinstance(p, Rectangle) and p.get_visible() and p.get_alpha() is not None \
                and p.get_alpha() < 1 and p.get_label() not in labels \
                and not _is_bar(ax, p):
            out.append(f"in {_axes_name(ax)} a shaded span has no legend entry")
    leg = ax.get_legend()
    if leg is not None:
        drawn = {a.get_label() for tw in _twins(ax)
                 for a in [*tw.get_lines(), *tw.collections, *tw.patches, *tw.containers]
                 if not hasattr(a, "get_visible") or a.get_visible()}
        for t in leg.get_texts():
            if t.get_text() not in drawn:
                out.append(f"the legend entry {t.get_text()!r} of {_axes_name(ax)} matches "
                           "nothing drawn")
    return out


def _twins(ax) -> list:
    """``ax`` and the axes drawn in its place (``twinx``/``twiny``)."""
    pos = ax.get_position().bounds
    return [a for a in ax.get_figure().axes
            if np.allclose(a.get_position().bounds, pos, atol=1e-6)]


def _legend_labels_of(ax) -> set[str]:
    """The legend texts that explain the artists of ``ax``: its own legend, its twins', the
    figure's."""
    return set().union(*(_legend_labels(a) for a in _twins(ax)))


def _is_band(c) -> bool:
    """A fill with some area on the screen (not a degenerate, invisible one)."""
    paths = c.get_paths()
    if not paths:
        return False
    ext = c.get_window_extent()
    return ext.width > 1 and ext.height > 1


def _is_bar(ax, p) -> bool:
    return any(p in cont for cont in ax.containers)


def _invisible_legend_bands(ax) -> list[str]:
    """A legend entry of a band that is too thin to be seen beside its line (under about a
    line's width, 2.5 px, almost everywhere)."""
    leg = ax.get_legend()
    if leg is None:
        return []
    labels = {t.get_text() for t in leg.get_texts()}
    out = []
    for c in ax.collections:
        if isinstance(c, PolyCollection) and c.get_label() in labels:
            verts = [p.vertices for p in c.get_paths()]
            if not verts:
                continue
            xy = c.get_transform().transform(np.concatenate(verts))
            # a fill_between band: its height on the screen, column by column
            xs = np.round(xy[:, 0])
            heights = [np.ptp(xy[xs == x, 1]) for x in np.unique(xs)]
            if heights and np.percentile(heights, 90) < 2.5:  # under a line's width
                out.append(f"the legend entry {c.get_label()!r} of {_axes_name(ax)} is a "
                           "band too thin to be seen")
    return out


def figure_problems(fig, *, tight: bool = False, identifiers=(), check_marks: bool = True
                    ) -> list[str]:
    """Every problem of ``fig`` a journal's reader would see (empty: none).

    ``tight``: the figure is saved with ``bbox_inches="tight"`` (texts beyond the edge are
    kept); ``identifiers``: texts that are names from the data (file names), not words.
    """
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    texts = visible_texts(fig)
    probs = _overlaps(texts, renderer)
    if not tight:
        probs += _clipped(texts, fig, renderer)
    probs += _not_words(texts, set(identifiers))
    for ax in fig.axes:
        if not ax.get_visible() or not ax.axison:
            continue
        probs += _legend_over_data(ax)
        probs += _hidden_lines(ax)
        probs += _invisible_legend_bands(ax)
        if check_marks:
            probs += _unexplained(ax)
    return sorted(set(probs))


def has_legend(ax) -> bool:
    return isinstance(ax.get_legend(), Legend)
