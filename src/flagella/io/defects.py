"""Tracking defects of real 3D (and 2D) midline tables: detect each, handle it, say so.

:func:`clean_midlines` takes midlines whose columns sit at known arclengths from the head
end (a SpermQ / SpermQ-MF table, ``s_um``) and handles, in this order:

0. **Repeated head point**: leading columns that repeat the first point exactly (the
   plug-in pads some frames so) are dropped and the frame shifted back, so that its next
   point sits one column from the head; repeated points further along are untracked.
1. **Isolated distal fragments**: the points after a gap longer than ``FRAGMENT_GAP_UM``
   are dropped when the fragment is shorter than ``FRAGMENT_MIN_UM`` or when the chord
   across the gap is longer than the gap's arclength (impossible for an inextensible
   flagellum); so is everything distal to a dropped fragment.
2. **Registration of each frame's first point** against its neighbouring frames: a frame
   whose first column is really a mid-flagellum point (the proximal part was lost) lies
   ``a`` µm along its neighbours' midlines; it is shifted ``a`` µm distally (its proximal
   columns become NaN). A frame with a **spurious segment before the head** has its
   neighbours' head ``b`` µm along its own midline; its first ``b`` µm are dropped and it is
   shifted back. The shift is the whole-column offset that best overlays the frame on its
   neighbours interpolated to its time (median distance); a frame that no offset overlays
   within ``MATCH_TOL_UM`` is blanked. Shifts are whole columns (±h/2).
3. **Depth placeholders** (at the registered arclengths): z exactly 0 in a frame whose
   other depths are far from 0 (the plug-in writes 0 where the depth failed): NaN.
4. **Unreliable depth near the head and the tip**: the roughness of z along s (median
   |z(s−h) − 2z(s) + z(s+h)| per 2.5-µm bin) is compared with that of the middle of the
   flagellum; bins at either end rougher than ``ROUGH_FACTOR`` times it are untrusted,
   and so is everything outside ``z_trusted_um`` (the source's own range, ~5–45/50 µm): z
   there is set to NaN (x, y are kept).

Units: µm. Arrays: ``xyz`` (T, N, 2 or 3), NaN where untracked, head first.
"""

from __future__ import annotations

import numpy as np

from flagella.errors import InputError

__all__ = ["clean_midlines", "arclength_along", "FRAGMENT_GAP_UM", "FRAGMENT_MIN_UM",
           "ROUGH_FACTOR", "SHIFT_MIN_UM", "SPURIOUS_MIN_UM", "MATCH_TOL_UM"]

#: A gap (µm of arclength without tracked points) after which a fragment may be isolated.
FRAGMENT_GAP_UM = 2.0
#: A fragment after such a gap shorter than this (µm) is dropped.
FRAGMENT_MIN_UM = 3.0
#: Depth bins rougher than this many times the middle of the flagellum are untrusted.
ROUGH_FACTOR = 2.0
#: A first point lying more than this far (µm) along the neighbours' midlines: proximal
#: part lost.
SHIFT_MIN_UM = 4.0
#: The neighbours' head lying more than this far (µm) along a frame's midline: a spurious
#: segment before the head.
SPURIOUS_MIN_UM = 1.0
#: Largest distance (µm) of a point from a neighbouring midline still counted as on it.
MATCH_TOL_UM = 3.0
#: A frame's first point off the head track by more than this (µm) is checked.
_CANDIDATE_UM = 1.5


def arclength_along(points: np.ndarray, curves: np.ndarray, s_cols: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Arclength (µm) along each curve of the nearest point to ``points``, and the distance.

    Parameters
    ----------
    points : ndarray, shape (K, D), µm
    curves : ndarray, shape (K, N, D), µm
        NaN for untracked columns (skipped; the chord joins the tracked ones).
    s_cols : ndarray, shape (N,), µm
        Arclength of each column.

    Returns
    -------
    s_um, dist_um : ndarray, shape (K,)
        NaN where a curve has fewer than 2 tracked points. The projection may fall before
        the first point, on the extension of the first segment (negative s).
    """
    k = len(points)
    s_out, d_out = np.full(k, np.nan), np.full(k, np.nan)
    for i in range(k):
        ok = np.isfinite(curves[i]).all(axis=1)
        if ok.sum() < 2 or not np.isfinite(points[i]).all():
            continue
        c, sc = curves[i][ok], s_cols[ok]
        a, b = c[:-1], c[1:]
        ab = b - a
        ll = (ab**2).sum(axis=1)
        w = ((points[i] - a) * ab).sum(axis=1) / np.where(ll > 0, ll, 1.0)
        w[1:] = np.clip(w[1:], 0.0, 1.0)
        w[0] = min(w[0], 1.0)  # the first segment extends before the head
        proj = a + w[:, None] * ab
        dist = np.linalg.norm(points[i] - proj, axis=1)
        j = int(np.argmin(dist))
        s_out[i] = sc[j] + w[j] * (sc[j + 1] - sc[j])
        d_out[i] = dist[j]
    return s_out, d_out


def _depth_placeholders(xyz: np.ndarray) -> int:
    import warnings

    z = xyz[..., 2]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # frames without any depth
        med = np.nanmedian(np.where(z == 0, np.nan, z), axis=1, keepdims=True)
    bad = (z == 0) & (np.abs(np.nan_to_num(med, nan=0.0)) > 3.0)
    z[bad] = np.nan
    return int(bad.sum())


def _trusted_depth(xyz: np.ndarray, s: np.ndarray, lo_hi: tuple[float, float]) -> dict:
    """Detect the rough ends of z(s), set z outside the trusted range to NaN."""
    lo, hi = float(lo_hi[0]), float(lo_hi[1])
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise InputError(f"z_trusted_um must be (low, high) µm with low < high, got {lo_hi}")
    z = xyz[..., 2]
    d2 = np.abs(z[:, :-2] - 2 * z[:, 1:-1] + z[:, 2:])
    sm = s[1:-1]
    edges = np.arange(0.0, s[-1] + 2.5, 2.5)
    rough = np.full(len(edges), np.nan)
    for i, e in enumerate(edges):
        m = (sm >= e) & (sm < e + 2.5)
        if m.any() and np.isfinite(d2[:, m]).sum() >= 20:
            rough[i] = np.nanmedian(d2[:, m])
    mid = (edges >= max(lo, 10.0)) & (edges + 2.5 <= min(hi, 40.0)) & np.isfinite(rough)
    ref = float(np.median(rough[mid])) if mid.any() else float("nan")
    det_lo, det_hi = lo, hi
    if np.isfinite(ref) and ref > 0:
        bad = ~(rough <= ROUGH_FACTOR * ref)
        i = 0
        while i < len(edges) and (bad[i] or edges[i] < lo) and edges[i] < 20.0:
            i += 1
        det_lo = max(lo, float(edges[i]) if i < len(edges) else lo)
        j = len(edges) - 1
        while j > i and (bad[j] or edges[j] + 2.5 > hi) and edges[j] > 25.0:
            j -= 1
        det_hi = min(hi, float(edges[j] + 2.5))
    outside = (s < det_lo) | (s > det_hi)
    n = int(np.isfinite(z[:, outside]).sum())
    z[:, outside] = np.nan
    return {"z_trusted_um": [det_lo, det_hi], "z_trusted_given_um": [lo, hi],
            "z_roughness_per_bin_um": {f"{e:g}": (None if not np.isfinite(r) else float(r))
                                       for e, r in zip(edges, rough, strict=True)},
            "z_roughness_middle_um": None if not np.isfinite(ref) else ref,
            "z_values_untrusted": n}


def _repeats(xyz: np.ndarray) -> tuple[list[int], int]:
    """Drop a repeated head point (shift back) and repeated interior points, in place."""
    xy = xyz[..., :2]
    same = np.all(xy[:, 1:] == xy[:, :-1], axis=2)
    frames = []
    for t in np.flatnonzero(same[:, 0]):
        k = int(np.argmin(same[t])) if not same[t].all() else same.shape[1]
        row = xyz[t].copy()
        xyz[t] = np.nan
        xyz[t, : xyz.shape[1] - k] = row[k:]
        frames.append(int(t))
    same = np.all(xyz[:, 1:, :2] == xyz[:, :-1, :2], axis=2)
    xyz[:, 1:][same] = np.nan
    return frames, int(same.sum())


def _fragments(xyz: np.ndarray, s: np.ndarray) -> tuple[list[int], int]:
    ok = np.isfinite(xyz[..., :2]).all(axis=-1)
    frames, removed = [], 0
    for t in np.flatnonzero(ok.sum(axis=1) >= 2):
        idx = np.flatnonzero(ok[t])
        gaps = np.flatnonzero(np.diff(idx) > 1)
        for g in gaps:
            a, b = idx[g], idx[g + 1]
            arc = s[b] - s[a]
            if s[b - 1] - s[a + 1] + (s[1] - s[0]) < FRAGMENT_GAP_UM:
                continue
            after = idx[g + 1:]
            run = after[: int(np.argmax(np.r_[np.diff(after) > 1, True])) + 1]
            frag_len = s[run[-1]] - s[run[0]]
            chord = float(np.linalg.norm(xyz[t, b, :2] - xyz[t, a, :2]))
            if frag_len < FRAGMENT_MIN_UM or chord > 1.2 * arc:
                removed += int(ok[t, b:].sum())
                xyz[t, b:] = np.nan
                frames.append(int(t))
                break
    return frames, removed


def _head_track_deviation(first: np.ndarray) -> np.ndarray:
    """Distance (µm) of each frame's first point (x, y) from a robust track of the others
    (a 9-frame running median, frames far off it left out and interpolated; 3 passes)."""
    t = np.arange(len(first))
    good = np.isfinite(first).all(axis=1)
    dev = np.full(len(first), np.nan)
    off = ~good
    for _ in range(3):
        use = good & ~off
        if use.sum() < 5:
            break
        ref = np.stack([np.interp(t, t[use], first[use, i]) for i in range(first.shape[1])],
                       axis=1)
        pad = np.pad(ref, ((4, 4), (0, 0)), mode="edge")
        med = np.median(np.lib.stride_tricks.sliding_window_view(pad, 9, axis=0), axis=-1)
        dev = np.linalg.norm(first - med, axis=1)
        off = good & ~(dev <= SHIFT_MIN_UM)
    return dev


def _neighbours(t: int, bad: set, n_t: int, ok_frame: np.ndarray) -> list[int]:
    out = []
    for step in (-1, 1):
        u = t + step
        while 0 <= u < n_t and (u in bad or not ok_frame[u]):
            u += step
        if 0 <= u < n_t and abs(u - t) <= 10:
            out.append(u)
    return out


def _reference(xy: np.ndarray, t: int, nb: list[int]) -> np.ndarray:
    """The neighbours' midlines interpolated in time to frame t, column by column."""
    if len(nb) == 1:
        return xy[nb[0]]
    (u, v) = nb
    w = (t - u) / (v - u)
    ref = (1 - w) * xy[u] + w * xy[v]
    one = np.isfinite(xy[u]).all(axis=1) ^ np.isfinite(xy[v]).all(axis=1)
    ref[one] = np.where(np.isfinite(xy[u][one]), xy[u][one], xy[v][one])
    return ref


def _best_shift(cur: np.ndarray, ref: np.ndarray, max_shift: int) -> tuple[int, float, float]:
    """Column shift k minimising the median distance |cur[j] − ref[j + k]| (µm).

    Returns ``(k, cost at k, cost at 0)``; cost NaN where fewer than 8 columns overlap.
    """
    n = len(cur)
    costs = np.full(2 * max_shift + 1, np.nan)
    for i, k in enumerate(range(-max_shift, max_shift + 1)):
        a, b = (cur[max(0, -k): n - max(0, k)], ref[max(0, k): n - max(0, -k)])
        d = np.linalg.norm(a - b, axis=1)
        d = d[np.isfinite(d)]
        if len(d) >= 8:
            costs[i] = np.median(d)
    if not np.isfinite(costs).any():
        return 0, float("nan"), float("nan")
    i = int(np.nanargmin(costs))
    return i - max_shift, float(costs[i]), float(costs[max_shift])


def _register(xyz: np.ndarray, s: np.ndarray) -> dict:
    """Find and undo the shifts of frames' first points (proximal loss, spurious segment)."""
    xy = xyz[..., :2]
    ok = np.isfinite(xy).all(axis=-1)
    ok_frame = ok.sum(axis=1) >= 10
    first_idx = np.argmax(ok, axis=1)
    first = xy[np.arange(len(xy)), first_idx]
    first[~ok_frame] = np.nan
    dev = _head_track_deviation(first)
    cand = [int(t) for t in np.flatnonzero(ok_frame & ~(dev <= _CANDIDATE_UM))]
    h = float(s[1] - s[0])
    bad = {t for t in cand if dev[t] > SHIFT_MIN_UM}
    for _ in range(2):  # the second pass leaves out the neighbours the first found bad
        lost, spur, blank = {}, {}, []
        for t in cand:
            nb = _neighbours(t, bad - {t}, len(xy), ok_frame)
            if not nb:
                continue
            k, cost, _ = _best_shift(xy[t], _reference(xy, t, nb), len(s) // 2)
            if not (cost <= MATCH_TOL_UM):
                blank.append(t)
            elif k * h >= SHIFT_MIN_UM:
                lost[t] = k * h
            elif -k * h >= SPURIOUS_MIN_UM:
                spur[t] = -k * h
        bad = {t for t in cand if dev[t] > SHIFT_MIN_UM} | set(lost) | set(spur) | set(blank)
    for t, a in lost.items():
        k = int(round(a / h))
        row = xyz[t].copy()
        xyz[t] = np.nan
        xyz[t, k:] = row[: len(s) - k]
    for t, b in spur.items():
        k = int(round(b / h))
        row = xyz[t].copy()
        xyz[t] = np.nan
        xyz[t, : len(s) - k] = row[k:]
    for t in blank:
        xyz[t] = np.nan
    return {"proximal_lost": {"frames": sorted(lost), "shift_um": [round(lost[t], 2)
                                                                  for t in sorted(lost)]},
            "spurious_head_segment": {"frames": sorted(spur),
                                      "length_um": [round(spur[t], 2) for t in sorted(spur)]},
            "unregistered_frames": sorted(blank), "checked_frames": len(cand)}


def clean_midlines(xyz: np.ndarray, s_um: np.ndarray, *,
                   z_trusted_um: tuple[float, float] | None = (5.0, 50.0)
                   ) -> tuple[np.ndarray, dict]:
    """Detect and handle the tracking defects of a midline table (see module docstring).

    Parameters
    ----------
    xyz : ndarray, shape (T, N, 2) or (T, N, 3), µm
        Midlines with their columns at ``s_um``; NaN where untracked.
    s_um : ndarray, shape (N,), µm
        Arclength of each column from the head end, evenly spaced.
    z_trusted_um : (float, float) or None, µm
        Arclength range where the depth z may be trusted (3D only); None: 2D input.

    Returns
    -------
    cleaned : ndarray, same shape
    report : dict
        What was found and done (frames, counts, ``actions``: sentences for a report).
    """
    out = np.array(xyz, dtype=float, copy=True)
    s = np.asarray(s_um, dtype=float)
    if out.ndim != 3 or out.shape[2] not in (2, 3) or out.shape[1] != len(s):
        raise InputError(f"midlines for cleaning must have shape (T, N = {len(s)}, 2 or 3), "
                         f"got {out.shape}")
    h = np.diff(s)
    if len(s) < 3 or np.ptp(h) > max(2e-3, 0.01 * float(np.mean(h))):
        raise InputError("the column arclengths must be evenly spaced (a SpermQ table's "
                         f"are); got spacings {h.min():.4g}–{h.max():.4g} µm")
    rep: dict = {}
    actions = []
    rep_frames, rep_points = _repeats(out)
    rep["repeated_head_point"] = {"frames": rep_frames, "interior_repeats": rep_points}
    if rep_frames or rep_points:
        actions.append(f"{len(rep_frames)} frames whose first point is repeated in the next "
                       f"column(s) shifted back to it; {rep_points} repeated points further "
                       "along set to untracked")
    frames, removed = _fragments(out, s)
    rep["distal_fragments"] = {"frames": frames, "points_removed": removed}
    if frames:
        actions.append(f"{len(frames)} frames: an isolated distal fragment after a gap of "
                       f">= {FRAGMENT_GAP_UM:g} µm dropped ({removed} points)")
    reg = _register(out, s)
    rep.update(reg)
    if reg["proximal_lost"]["frames"]:
        f = reg["proximal_lost"]["frames"]
        actions.append(f"{len(f)} frames whose proximal part was lost (the first column a "
                       "mid-flagellum point, "
                       f"{min(reg['proximal_lost']['shift_um']):.0f}–"
                       f"{max(reg['proximal_lost']['shift_um']):.0f} µm along the "
                       "neighbouring frames) re-registered at their arclength")
    if reg["spurious_head_segment"]["frames"]:
        f = reg["spurious_head_segment"]["frames"]
        actions.append(f"{len(f)} frames with a spurious segment before the head "
                       f"({min(reg['spurious_head_segment']['length_um']):.1f}–"
                       f"{max(reg['spurious_head_segment']['length_um']):.1f} µm) trimmed")
    if reg["unregistered_frames"]:
        actions.append(f"{len(reg['unregistered_frames'])} frames that match neither "
                       "neighbour blanked (filled in time later)")
    if out.shape[2] == 3 and z_trusted_um is not None:  # at the registered arclengths
        n0 = _depth_placeholders(out)
        rep["z_placeholder_zeros"] = n0
        if n0:
            actions.append(f"{n0} depths written as exactly 0 in frames whose depth is far "
                           "from 0 (the plug-in's placeholder) set to untracked")
        rep.update(_trusted_depth(out, s, z_trusted_um))
        lo, hi = rep["z_trusted_um"]
        actions.append(f"depth z trusted from {lo:g} to {hi:g} µm of arclength (z rougher "
                       f"than {ROUGH_FACTOR:g}x the middle of the flagellum, or outside the "
                       f"given {z_trusted_um[0]:g}–{z_trusted_um[1]:g} µm, is set to NaN; "
                       "x, y kept)")
    rep["actions"] = actions
    return out, rep
