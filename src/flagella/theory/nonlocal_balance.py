"""Torque balance of a tethered cell with nonlocal drag, for prescribed shapes.

The instantaneous balance of :mod:`flagella.theory.balance` with the drag of each frame's
shape computed by regularised Stokeslets (:mod:`flagella.theory.stokeslets`), in free space
("stokeslet") or with the no-slip wall below the beat plane ("wall",
:mod:`flagella.theory.wall`), and RFT ("rft") as the local limit, which *is* today's balance
(the same function is called). In the body frame the lab velocity is v_body + Ω ẑ × r; the
fluid's torque about the tether is linear in it, so

    Ω(t) = T[v_body](t) / (D(t) + D_head),   T[U] = −Σ_i r_i × (Z U)_i,  D = −T[ẑ × r],

with Z the Galerkin dissipation matrix of the frame's polygon (nodal forces Z U) and D_head
the head's rotational drag about the pivot (:mod:`flagella.theory.head`; its flow on the
flagellum is left out). The nonlocal drag sees the whole shape at once, so the points must
be the flagellum's (a polygon from the first point to the tip).

Units: µm, s, nN; Ω in Hz, counter-clockwise positive.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from flagella.errors import ParameterError
from flagella.theory.balance import (
    EDGE_FRAMES,
    BalanceResult,
    body_frame_kinematics,
    torque_balance_body_frame,
    whole_beat_mean,
)
from flagella.theory.drag import DEFAULT_DRAG, Drag
from flagella.theory.head import HeadParams, head_rotational_drag
from flagella.theory.stokeslets import (
    DEFAULT_HYDRO,
    HYDRODYNAMICS,
    HydroParams,
    filament_dissipation,
)

__all__ = ["torque_balance_nonlocal", "torque_balance_midlines_nonlocal", "frame_torques"]


def frame_torques(r_um: np.ndarray, v_um_s: np.ndarray, *, mode: str,
                  hydro: HydroParams = DEFAULT_HYDRO) -> tuple[float, float]:
    """(T[v], D) of one frame: fluid torque of the body-frame motion (nN·µm), rotational drag
    of the shape about the origin (nN·µm·s); r, v shape (P, 2)."""
    Z = filament_dissipation(r_um, mode=mode, hydro=hydro)
    u = np.column_stack([-r_um[:, 1], r_um[:, 0]])

    def torque(vel):
        f = (Z @ vel.ravel()).reshape(-1, 2)  # nodal force on the fluid
        return -float(np.sum(r_um[:, 0] * f[:, 1] - r_um[:, 1] * f[:, 0]))

    return torque(v_um_s), -torque(u)


def torque_balance_nonlocal(
    r_um: np.ndarray, v_um_s: np.ndarray, *, mode: str = "stokeslet",
    hydro: HydroParams = DEFAULT_HYDRO, head: HeadParams | None = None,
    drag: Drag = DEFAULT_DRAG, tan: np.ndarray | None = None,
    weights_um: np.ndarray | None = None, length_um: float | None = None,
) -> BalanceResult:
    """Instantaneous balance of a body-frame kinematics with the drag model ``mode``.

    Parameters
    ----------
    r_um, v_um_s : ndarray, shape (T, P, 2)
        Positions about the tether in the body frame (µm) and their velocities (µm/s),
        sampled over whole beats (the mean is over all T frames).
    mode : {"rft", "stokeslet", "wall"}
        Local RFT with ``drag`` (needs ``tan`` and ``weights_um``: the balance of
        :func:`~flagella.theory.balance.torque_balance_body_frame`), free-space regularised
        Stokeslets, or with the wall ``hydro.height_um`` below the beat plane.
    head : HeadParams, optional
        A rigid head at the pivot (None: drag-free, as today's balance). Its drag uses
        ``hydro.mu`` in every mode.

    Returns
    -------
    BalanceResult
        ``rotation_rod_hz`` is ⟨T⟩ over the rotational drag of the straight filament of the
        same model (RFT: ξ⊥L³/3).
    """
    if mode not in HYDRODYNAMICS:
        raise ParameterError(f"mode must be one of {', '.join(HYDRODYNAMICS)}, got {mode!r}")
    r = np.asarray(r_um, dtype=float)
    v = np.asarray(v_um_s, dtype=float)
    if r.ndim != 3 or r.shape != v.shape or r.shape[2] != 2 or r.shape[1] < 2:
        raise ParameterError(f"r_um and v_um_s must have the same shape (T, P, 2), got "
                             f"{r.shape} and {v.shape}")
    dh = 0.0 if head is None else head_rotational_drag(head, mu=hydro.mu)
    if length_um is None:
        length_um = float(np.median(np.linalg.norm(np.diff(r, axis=1), axis=2).sum(axis=1)))
    if mode == "rft":
        if tan is None or weights_um is None:
            raise ParameterError("mode 'rft' needs tan and weights_um")
        return torque_balance_body_frame(r, v, tan, weights_um, length_um=length_um,
                                         drag=drag, head_rot_drag_nN_um_s=dh)
    tq = np.empty(len(r))
    dr = np.empty(len(r))
    for i in range(len(r)):
        tq[i], dr[i] = frame_torques(r[i], v[i], mode=mode, hydro=hydro)
    dr += dh
    rod = np.column_stack([np.linspace(0.0, length_um, r.shape[1]), np.zeros(r.shape[1])])
    d_rod = frame_torques(rod, np.zeros_like(rod), mode=mode, hydro=hydro)[1]
    om = tq / dr
    return BalanceResult(rotation_hz=float(np.mean(om) / (2 * np.pi)),
                         rotation_rod_hz=float(np.mean(tq) / d_rod / (2 * np.pi)),
                         omega_t_hz=om / (2 * np.pi), torque_nN_um=tq, rot_drag_nN_um_s=dr)


def torque_balance_midlines_nonlocal(
    midlines_um: np.ndarray, *, fps: float, tether_um=(0.0, 0.0), mode: str = "stokeslet",
    hydro: HydroParams = DEFAULT_HYDRO, head: HeadParams | None = None,
    drag: Drag = DEFAULT_DRAG, beat_hz: float | None = None, min_arm_um: float = 1.0,
    phase_rad: np.ndarray | None = None,
) -> BalanceResult:
    """The balance on sampled lab-frame midlines (T, N, 2) µm about ``tether_um``.

    The body frame, velocities and averaging window are those of
    :func:`~flagella.theory.balance.torque_balance_midlines` (the same code), so
    ``mode="rft"`` with ``head=None`` returns exactly its result. A head of
    ``HeadParams(offset_um=…)`` sits at that distance from the tether along the body axis.
    ``phase_rad`` (T,), the beat phase: ``rotation_hz`` is then the mean over its exact whole
    beats (:func:`~flagella.theory.balance.whole_beat_mean`), as there.
    """
    rb, v, tan, w, length, sl = body_frame_kinematics(
        midlines_um, fps=fps, tether_um=tether_um, min_arm_um=min_arm_um, beat_hz=beat_hz)
    if phase_rad is not None:
        sl = slice(EDGE_FRAMES, rb.shape[0] - EDGE_FRAMES)
    res = torque_balance_nonlocal(rb[sl], v[sl], mode=mode, hydro=hydro, head=head,
                                  drag=drag, tan=tan[sl], weights_um=w[sl], length_um=length)
    res = replace(res, frames=np.arange(rb.shape[0])[sl])
    if phase_rad is None:
        return res
    th = np.maximum.accumulate(np.asarray(phase_rad, dtype=float)[sl])
    th = th + 1e-9 * np.arange(len(th))  # strictly increasing, as the analysis passes it
    return replace(res, rotation_hz=whole_beat_mean(res.omega_t_hz, th))
