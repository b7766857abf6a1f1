"""The torque balance on the tracked shapes, computed once, and how much it depends on what
the tracking and the drag law leave open (issue 25, item 6).

Ω(t) = T[v_body]/D of resistive-force theory on the resampled midlines
(:func:`flagella.theory.balance.torque_balance_midlines`, every frame but the first and
last) is averaged over the recording's whole beats with the weights of the measured
rotation (:mod:`~flagella.analysis.beat_windows`): the one number
``predicted_rotation_hz.balance_midlines`` that every other block refers to, and the same
weights make its ratio to the measured rotation exact. Beside it (``summary.json``
``balance_on_tracked_shapes``):

- ``drag_ratio``: the balance for ξ⊥/ξ∥ from 1.5 to 2.5 (ξ∥ held; the paper's 1.81 is one
  measured value for bull sperm): T and D are linear in ξ⊥ and ξ∥, so each ratio is a
  recombination of the same two sums;
- ``with_untracked_base_hz``: the tether → first tracked point (head and midpiece, not
  tracked) added as a straight rod on the body axis: it does not move in the body frame, so
  it adds only ξ⊥ a³/3 to the rotational drag D (a the median distance);
- ``all_tracked_points_hz``: the balance of every frame over all of its own tracked points
  (resampled every Δs up to its own length, not only over the length tracked in 95 % of the
  frames): a point's velocity takes the centred difference of the highest order (up to
  that of the torque balance) whose frames all have it, and a point no centred difference
  reaches leaves the integral of that frame, in T and D alike. It answers what dropping the
  points that are not tracked in nearly every frame costs; filling them in time instead
  would put made-up velocities into the balance.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flagella.analysis.beat_windows import BeatWindows, window_means
from flagella.theory.balance import body_frame_kinematics, torque_parts
from flagella.theory.drag import Drag

__all__ = ["DRAG_RATIOS", "ShapeBalance", "shape_balance"]

#: ξ⊥/ξ∥ of the sensitivity (the paper's 1.81 among them).
DRAG_RATIOS = (1.5, 1.81, 2.0, 2.5)
#: Coverage of the longer arclength of the sensitivity to the dropped points.
HALF_COVERAGE = 0.5


@dataclass(frozen=True)
class ShapeBalance:
    """The torque balance on the tracked shapes: Ω(t), its one mean, its sensitivities.

    Attributes
    ----------
    omega_t_hz : ndarray, shape (T,)
        Instantaneous Ω(t), Hz (NaN in the first and the last frame).
    mean_hz : float or None
        Its mean over the whole beats of the measured rotation, with the same weights.
    sensitivity : dict
        ``drag_ratio`` ({ratio: Hz}), ``with_untracked_base_hz``, ``base_length_um``,
        ``tracked_in_half_the_frames_hz`` and ``half_the_frames_length_um`` (None when the
        analysed range already reaches it).
    """

    omega_t_hz: np.ndarray
    mean_hz: float | None
    sensitivity: dict = field(default_factory=dict)

    def to_dict(self, measured_hz: float | None) -> dict:
        """The ``summary.json`` ``balance_on_tracked_shapes`` block."""
        ratio = (self.mean_hz / measured_hz if self.mean_hz is not None and measured_hz
                 else None)
        return {"rotation_hz": self.mean_hz, "measured_rotation_hz": measured_hz,
                "ratio_to_measured": ratio, **self.sensitivity,
                "definition": "instantaneous RFT torque balance on the resampled tracked "
                              "shapes, averaged over the whole beats of the measured "
                              "rotation with its weights (the same frames)"}


def _omega(parts: tuple, drag: Drag, extra_drag: float = 0.0) -> np.ndarray:
    (tp, tl), (dp, dl) = parts
    xp, xl = drag.xi_perp_nNs_per_um2, drag.xi_par_nNs_per_um2
    return (xp * tp + xl * tl) / (-(xp * dp + xl * dl) + extra_drag) / (2 * np.pi)


def _terms(points_um: np.ndarray, tether_um: np.ndarray, fps: float):
    """(T⊥, T∥), (D⊥, D∥) per frame 1 … T − 2, and the median arm, µm."""
    rb, v, tan, w, _, _ = body_frame_kinematics(points_um, fps=fps, tether_um=tether_um)
    sl = slice(1, rb.shape[0] - 1)
    rb, v, tan, w = rb[sl], v[sl], tan[sl], w[sl]
    u = np.stack([-rb[..., 1], rb[..., 0]], axis=-1)
    arm = float(np.median(np.linalg.norm(rb[:, 0], axis=1)))
    return (torque_parts(rb, tan, v, w), torque_parts(rb, tan, u, w)), arm


def _mean(window: BeatWindows | None, om_inner: np.ndarray) -> float | None:
    if window is None:
        return None
    full = np.concatenate([[np.nan], om_inner, [np.nan]])
    return float(window_means(window, full)[0])


def shape_balance(points_um: np.ndarray, *, tether_um: np.ndarray, fps: float, drag: Drag,
                  window: BeatWindows | None, resampled_um: np.ndarray | None = None,
                  ds_um: float = 0.9, analysed_length_um: float | None = None
                  ) -> ShapeBalance:
    """The balance on ``points_um`` (T, N, 2) µm about ``tether_um``, its mean over
    ``window`` and its sensitivities (module docstring); ``resampled_um`` (every frame
    resampled every ``ds_um`` over all of its own tracked length, NaN beyond:
    ``Kymograph.resampled_um``) for the one to the dropped points."""
    parts, arm = _terms(points_um, tether_um, fps)
    om = _omega(parts, drag)
    full = np.concatenate([[np.nan], om, [np.nan]])
    sens: dict = {"drag_ratio": {f"{r:g}": _mean(window, _omega(parts, Drag(
        xi_par_nNs_per_um2=drag.xi_par_nNs_per_um2, ratio=r))) for r in DRAG_RATIOS}}
    rod = drag.xi_perp_nNs_per_um2 * arm ** 3 / 3.0 if arm >= 1.0 else 0.0
    sens["with_untracked_base_hz"] = _mean(window, _omega(parts, drag, rod)) if rod else None
    sens["base_length_um"] = arm
    sens.update(_all_points(resampled_um, tether_um, fps, drag, window, ds_um,
                            analysed_length_um))
    return ShapeBalance(omega_t_hz=full, mean_hz=_mean(window, om), sensitivity=sens)


def _all_points(pts, tether_um, fps, drag, window, ds_um, analysed_um) -> dict:
    """The balance of every frame over all of its tracked points (module docstring)."""
    from flagella.theory.balance import EDGE_FRAMES, central_difference_weights

    out = {"all_tracked_points_hz": None, "all_tracked_points_longest_um": None}
    if pts is None or analysed_um is None:
        return out
    counts = np.isfinite(pts[..., 0]).sum(axis=1)
    longest = float((counts.max() - 1) * ds_um) if counts.max() > 0 else 0.0
    if longest <= analysed_um + 0.5 * ds_um:
        return out
    r = pts - np.asarray(tether_um, dtype=float)
    arm = r[:, 0]
    if np.nanmedian(np.linalg.norm(arm, axis=1)) < 1.0:
        arm = r[:, 1] - r[:, 0]
    ang = np.unwrap(np.nan_to_num(np.arctan2(arm[:, 1], arm[:, 0])))
    c, sn = np.cos(-ang)[:, None], np.sin(-ang)[:, None]
    rb = np.stack([c * r[..., 0] - sn * r[..., 1], sn * r[..., 0] + c * r[..., 1]], axis=-1)
    n_t = rb.shape[0]
    v = np.full_like(rb, np.nan)
    for h in range(EDGE_FRAMES, 0, -1):  # the highest order whose frames all have the point
        acc = np.zeros_like(rb[h:n_t - h])
        for k, cw in enumerate(central_difference_weights(h), start=1):
            acc += cw * (rb[h + k:n_t - h + k] - rb[h - k:n_t - h - k])
        take = np.isnan(v[h:n_t - h]) & np.isfinite(acc)
        v[h:n_t - h][take] = acc[take] * fps
    tan = np.gradient(rb, axis=1)
    ends = np.isnan(tan[..., 0]) & np.isfinite(rb[..., 0])  # a frame's last tracked point
    back = np.concatenate([np.zeros_like(rb[:, :1]), np.diff(rb, axis=1)], axis=1)
    tan[ends] = back[ends]
    tan /= np.linalg.norm(tan, axis=-1, keepdims=True)
    ok = np.isfinite(v[..., 0]) & np.isfinite(tan[..., 0])
    seg = np.linalg.norm(np.diff(rb, axis=1), axis=-1)
    both = ok[:, 1:] & ok[:, :-1]
    seg = np.where(both, seg, 0.0)
    w = np.zeros(ok.shape)
    w[:, :-1] += seg / 2
    w[:, 1:] += seg / 2
    rb, v, tan = (np.where(ok[..., None], x, 0.0) for x in (rb, v, tan))
    u = np.stack([-rb[..., 1], rb[..., 0]], axis=-1)
    parts = (torque_parts(rb, tan, v, w), torque_parts(rb, tan, u, w))
    with np.errstate(invalid="ignore", divide="ignore"):
        om = _omega(parts, drag)
    om[~np.isfinite(om)] = np.nan
    out["all_tracked_points_hz"] = _mean(window, om[1:-1])
    out["all_tracked_points_longest_um"] = longest
    return out
