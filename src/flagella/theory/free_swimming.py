"""Resistive-force theory of a free swimmer: its velocity and rotation from its shapes.

A free cell feels no net force and no net torque at any instant (Stokes flow). In the
cell's own frame (origin at the head–flagellum junction, axes fixed to the head), the beat
is prescribed: every flagellar element has body-frame position r(s, t) and velocity
v(s, t). The frame itself moves with velocity U and angular velocity Ω (both in body
coordinates), so an element's velocity through the fluid is U + Ω × r + v. With the
resistive force of eq. S2 on every element,

    f = −Ξ(t̂) (U + Ω × r + v),    Ξ = ξ∥ t̂t̂ᵀ + ξ⊥ (I − t̂t̂ᵀ),

and a rigid head of translational resistance R_t and rotational resistance R_r centred at
r_h (:mod:`flagella.theory.head`, Jeffery's exact ellipsoid), the force and torque balance

    ∫ f ds + F_h = 0,    ∫ r × f ds + r_h × F_h − R_r Ω = 0,   F_h = −R_t (U + Ω × r_h),

is a linear 6 × 6 system for (U, Ω) at each instant (:func:`swimming_velocity`), solved
for all frames at once. A planar beat gives U in the plane and Ω normal to it, and the
same system with z = 0 is the 2D swimmer. :func:`integrate_motion` carries the body frame
through the lab, from which the path and its curvature follow.

The relation to a tethered cell (S16): a tethered cell turns at Ω_t about its tether; the
paper assumes the free cell turns at the same rate about the same centre, so its path has
curvature C = Ω_t/v with v its speed. The exact free-swimming balance here needs no such
assumption; ``tests/theory/test_free_swimming_theory.py`` tests S16 on the simulator.

Units: µm, s, nN; ξ in nN·s/µm², R_t in nN·s/µm, R_r in nN·µm·s; Ω in rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flagella.errors import InputError, ParameterError
from flagella.theory.drag import DEFAULT_DRAG, Drag
from flagella.theory.head import HeadParams, ellipsoid_resistance

__all__ = ["SwimmingVelocity", "swimming_velocity", "integrate_motion", "head_resistance",
           "body_kinematics", "cross_matrix", "rotation_matrix"]


@dataclass(frozen=True)
class SwimmingVelocity:
    """The instantaneous free-swimming motion of the body frame.

    Attributes
    ----------
    velocity_um_per_s : ndarray, shape (T, 3)
        U, the body frame's velocity in body coordinates, µm/s.
    angular_velocity_rad_per_s : ndarray, shape (T, 3)
        Ω in body coordinates, rad/s.
    """

    velocity_um_per_s: np.ndarray
    angular_velocity_rad_per_s: np.ndarray


def cross_matrix(r: np.ndarray) -> np.ndarray:
    """[r]× with [r]× a = r × a; shape (..., 3) → (..., 3, 3)."""
    r = np.asarray(r, float)
    m = np.zeros(r.shape + (3,))
    m[..., 0, 1], m[..., 0, 2] = -r[..., 2], r[..., 1]
    m[..., 1, 0], m[..., 1, 2] = r[..., 2], -r[..., 0]
    m[..., 2, 0], m[..., 2, 1] = -r[..., 1], r[..., 0]
    return m


def head_resistance(head: HeadParams | None, *, mu_nNs_per_um2: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(R_t (3, 3) nN·s/µm, R_r (3, 3) nN·µm·s, centre r_h (3,) µm) of an ellipsoidal head
    with its long axis on −x, centred ``head.offset_um`` before the junction; zeros for
    None (a drag-free head)."""
    if head is None:
        return np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(3)
    if not (np.isfinite(mu_nNs_per_um2) and mu_nNs_per_um2 > 0):
        raise ParameterError(f"the viscosity must be > 0 nN·s/µm², got {mu_nNs_per_um2}")
    trans, rot = ellipsoid_resistance(head.semi_axes_um, mu=mu_nNs_per_um2)
    return np.diag(trans), np.diag(rot), np.array([-head.offset_um, 0.0, 0.0])


def swimming_velocity(r_um: np.ndarray, v_um_per_s: np.ndarray, tangent: np.ndarray,
                      weights_um: np.ndarray, *, drag: Drag = DEFAULT_DRAG,
                      head: HeadParams | None = None, mu_nNs_per_um2: float = 5.6e-7,
                      head_matrices: tuple | None = None) -> SwimmingVelocity:
    """Force- and torque-free (U, Ω) of the body frame at every instant.

    Parameters
    ----------
    r_um, v_um_per_s, tangent : ndarray, shape (T, M, 2) or (T, M, 3)
        Body-frame positions (µm), body-frame velocities (µm/s) and unit tangents; 2D
        arrays are the plane z = 0.
    weights_um : ndarray, shape (M,) or (T, M), µm
        Quadrature weights along the flagellum.
    drag : Drag
        ξ∥, ξ⊥ of the flagellum.
    head : HeadParams, optional
        A rigid head (None: none).
    mu_nNs_per_um2 : float
        Viscosity for the head's resistance, nN·s/µm² (5.6e-7: the 0.56 mPa·s for which
        Gray–Hancock's ξ∥ is the paper's, :data:`flagella.theory.stokeslets.DEFAULT_HYDRO`).
    head_matrices : (R_t (3, 3), R_r (3, 3), r_h (3,)), optional
        The head's resistance given directly (overrides ``head``; e.g. the simulator's
        isotropic point drag, ``(ζ I, 0, 0)``).
    """
    r, v, t = (np.asarray(a, float) for a in (r_um, v_um_per_s, tangent))
    if r.shape != v.shape or r.shape != t.shape or r.ndim != 3 or r.shape[2] not in (2, 3):
        raise InputError(f"positions, velocities and tangents must share a shape (T, M, 2 or "
                         f"3), got {r.shape}, {v.shape}, {t.shape}")
    if r.shape[2] == 2:
        hm = (head_resistance(head, mu_nNs_per_um2=mu_nNs_per_um2) if head_matrices is None
              else tuple(np.asarray(a, float) for a in head_matrices))
        return _planar(r, v, t, weights_um, drag, hm)
    if r.shape[2] == 2:
        r, v, t = (np.concatenate([a, np.zeros(a.shape[:2] + (1,))], axis=2) for a in (r, v, t))
    if not (np.isfinite(r).all() and np.isfinite(v).all() and np.isfinite(t).all()):
        raise InputError("the shapes for the free-swimming balance must have no NaN")
    w = np.broadcast_to(np.asarray(weights_um, float), r.shape[:2])
    tt = t[..., :, None] * t[..., None, :]
    xi = drag.xi_par * tt + drag.xi_perp * (np.eye(3) - tt)  # (T, M, 3, 3)
    x = cross_matrix(r)
    xix = xi @ x
    xxi = x @ xi
    wk = w[..., None, None]
    m = np.zeros((r.shape[0], 6, 6))
    m[:, :3, :3] = (wk * xi).sum(axis=1)
    m[:, :3, 3:] = -(wk * xix).sum(axis=1)
    m[:, 3:, :3] = (wk * xxi).sum(axis=1)
    m[:, 3:, 3:] = -(wk * (x @ xix)).sum(axis=1)
    rt, rr, rh = (head_resistance(head, mu_nNs_per_um2=mu_nNs_per_um2)
                  if head_matrices is None else (np.asarray(a, float) for a in head_matrices))
    xh = cross_matrix(rh)
    m[:, :3, :3] += rt
    m[:, :3, 3:] += -rt @ xh
    m[:, 3:, :3] += xh @ rt
    m[:, 3:, 3:] += -xh @ rt @ xh + rr
    xv = (xi @ v[..., None])[..., 0]
    b = np.concatenate([-(w[..., None] * xv).sum(axis=1),
                        -(w[..., None] * np.cross(r, xv)).sum(axis=1)], axis=1)
    sol = np.linalg.solve(m, b[..., None])[..., 0]
    return SwimmingVelocity(velocity_um_per_s=sol[:, :3], angular_velocity_rad_per_s=sol[:, 3:])


def _planar(r, v, t, weights_um, drag: Drag, head_matrices) -> SwimmingVelocity:
    """The balance of a planar beat: (Ux, Uy, Ωz) from a 3 × 3 system per frame, assembled
    with sums over the elements (no 3 × 3 products per element); the head's in-plane
    resistance added (its out-of-plane parts do not couple to a planar motion)."""
    if not (np.isfinite(r).all() and np.isfinite(v).all() and np.isfinite(t).all()):
        raise InputError("the shapes for the free-swimming balance must have no NaN")
    w = np.broadcast_to(np.asarray(weights_um, float), r.shape[:2])
    tx, ty = t[..., 0], t[..., 1]
    dx = drag.xi_par - drag.xi_perp
    a = drag.xi_perp + dx * tx * tx  # Ξ = [[a, c], [c, b]]
    b = drag.xi_perp + dx * ty * ty
    c = dx * tx * ty
    x, y = r[..., 0], r[..., 1]
    # the velocity of an element through the fluid: U + Ω ẑ × r + v, ẑ × r = (−y, x)
    kx, ky = -a * y + c * x, -c * y + b * x  # Ξ (ẑ × r)
    m = np.empty((r.shape[0], 3, 3))
    m[:, 0, 0], m[:, 0, 1], m[:, 1, 1] = (w * a).sum(1), (w * c).sum(1), (w * b).sum(1)
    m[:, 1, 0] = m[:, 0, 1]
    m[:, 0, 2], m[:, 1, 2] = (w * kx).sum(1), (w * ky).sum(1)
    m[:, 2, 0] = (w * (x * c - y * a)).sum(1)  # r × Ξ e_x
    m[:, 2, 1] = (w * (x * b - y * c)).sum(1)
    m[:, 2, 2] = (w * (x * ky - y * kx)).sum(1)
    rt, rr, rh = head_matrices
    rt2, (xh, yh) = rt[:2, :2], rh[:2]
    kh = rt2 @ np.array([-yh, xh])  # R_t (ẑ × r_h)
    m[:, :2, :2] += rt2
    m[:, :2, 2] += kh
    m[:, 2, :2] += xh * rt2[1] - yh * rt2[0]
    m[:, 2, 2] += xh * kh[1] - yh * kh[0] + rr[2, 2]
    fx, fy = a * v[..., 0] + c * v[..., 1], c * v[..., 0] + b * v[..., 1]
    rhs = -np.stack([(w * fx).sum(1), (w * fy).sum(1), (w * (x * fy - y * fx)).sum(1)], 1)
    sol = np.linalg.solve(m, rhs[..., None])[..., 0]
    z = np.zeros(len(sol))
    return SwimmingVelocity(np.stack([sol[:, 0], sol[:, 1], z], 1),
                            np.stack([z, z, sol[:, 2]], 1))


def rotation_matrix(omega_dt: np.ndarray) -> np.ndarray:
    """exp([ω dt]×) (Rodrigues), shape (..., 3) → (..., 3, 3)."""
    w = np.asarray(omega_dt, float)
    th = np.linalg.norm(w, axis=-1)[..., None, None]
    k = cross_matrix(w)
    with np.errstate(invalid="ignore", divide="ignore"):
        a = np.where(th > 1e-12, np.sin(th) / th, 1.0 - th**2 / 6)
        b = np.where(th > 1e-12, (1 - np.cos(th)) / th**2, 0.5 - th**2 / 24)
    return np.eye(3) + a * k + b * (k @ k)


def integrate_motion(sv: SwimmingVelocity, fps: float, *,
                     orientation0: np.ndarray | None = None,
                     position0_um: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Lab position (T, 3) µm and orientation (T, 3, 3) (columns: the body axes) of the body
    frame, integrated from (U, Ω) with the midpoint rule on the rotation group."""
    u, om = sv.velocity_um_per_s, sv.angular_velocity_rad_per_s
    n = len(u)
    dt = 1.0 / float(fps)
    if orientation0 is None and not np.any(om[:, :2]) and not np.any(u[:, 2]):
        return _integrate_planar(u, om[:, 2], dt, position0_um)
    rot = np.empty((n, 3, 3))
    pos = np.empty((n, 3))
    rot[0] = np.eye(3) if orientation0 is None else orientation0
    pos[0] = 0.0 if position0_um is None else position0_um
    for k in range(n - 1):
        half = rot[k] @ rotation_matrix(0.25 * (om[k] + om[k + 1]) * dt)
        rot[k + 1] = rot[k] @ rotation_matrix(0.5 * (om[k] + om[k + 1]) * dt)
        pos[k + 1] = pos[k] + half @ (0.5 * (u[k] + u[k + 1])) * dt
    return pos, rot


def _integrate_planar(u, om_z, dt, position0_um) -> tuple[np.ndarray, np.ndarray]:
    """The same midpoint rule for a planar motion, vectorised (the angle is a sum)."""
    theta = np.concatenate([[0.0], np.cumsum(0.5 * (om_z[1:] + om_z[:-1]) * dt)])
    half = theta[:-1] + 0.25 * (om_z[:-1] + om_z[1:]) * dt
    um = 0.5 * (u[1:] + u[:-1])
    c, s = np.cos(half), np.sin(half)
    step = np.stack([c * um[:, 0] - s * um[:, 1], s * um[:, 0] + c * um[:, 1]], 1) * dt
    pos = np.zeros((len(u), 3))
    pos[1:, :2] = np.cumsum(step, axis=0)
    if position0_um is not None:
        pos += np.asarray(position0_um, float)
    rot = np.zeros((len(u), 3, 3))
    rot[:, 0, 0], rot[:, 0, 1] = np.cos(theta), -np.sin(theta)
    rot[:, 1, 0], rot[:, 1, 1] = np.sin(theta), np.cos(theta)
    rot[:, 2, 2] = 1.0
    return pos, rot


def body_kinematics(r_body_um: np.ndarray, fps: float) -> tuple[np.ndarray, ...]:
    """Velocities (fourth-order central differences in time; second order at the two frames
    at each end), unit tangents (central differences along s) and trapezoid weights of
    body-frame shapes (T, M, D) sampled evenly in time.

    Returns
    -------
    v : ndarray, shape (T, M, D), µm/s
    tangent : ndarray, shape (T, M, D)
    weights : ndarray, shape (T, M), µm
    """
    r = np.asarray(r_body_um, float)
    if r.ndim != 3 or r.shape[0] < 5 or r.shape[1] < 3 or not np.isfinite(r).all():
        raise InputError(f"body-frame shapes must be finite, shape (T >= 5, M >= 3, D), got "
                         f"{r.shape}")
    v = np.gradient(r, 1.0 / fps, axis=0, edge_order=2)
    v[2:-2] = (8.0 * (r[3:-1] - r[1:-3]) - (r[4:] - r[:-4])) * (fps / 12.0)
    tan = np.gradient(r, axis=1)
    tan /= np.linalg.norm(tan, axis=2, keepdims=True)
    seg = np.linalg.norm(np.diff(r, axis=1), axis=2)
    w = np.zeros(r.shape[:2])
    w[:, :-1] += seg / 2
    w[:, 1:] += seg / 2
    return v, tan, w
