"""Exact resistive-force theory (RFT) of a prescribed planar beat over one period.

No small-amplitude or small-curvature approximation is made: the fluid force per unit
length on every element is eq. S2 with the true tangent and the true velocity,

    f = −ξ∥ (v·t̂) t̂ − ξ⊥ (v − (v·t̂) t̂) = −ξ⊥ v + (ξ⊥ − ξ∥)(v·t̂) t̂,

and its period average, its total and its torque about the tether are computed by
spectrally accurate quadrature: Chebyshev–Lobatto nodes with Clenshaw–Curtis weights
along the flagellum, the trapezoid rule over one full period in time, the tangent angle
and the positions by the spectral cumulative integral, velocities by FFT in time.

Two waveform descriptions are supported:

* :func:`rft_curvature` / :func:`rft_small_curvature`: curvature C(s, t) of an
  inextensible flagellum of length L clamped at the origin along +x (eqs. S9–S11):
  ψ(s,t) = ∫0^s C ds', r(s,t) = ∫0^s (cos ψ, sin ψ) ds', v = ∂t r.
* :func:`rft_graph` / :func:`rft_small_amplitude`: a graph r(x, t) = (x, y(x, t)),
  0 ≤ x ≤ L, whose points move vertically, v = (0, ∂t y) (the kinematics of eqs. S1–S3).

The rotation velocity balances the mean torque against a straight rod of length L that
turns about its end (eq. S7 with its sign fixed): the fluid torque on the rod is
−ξ⊥ Ω L³/3, so Ω = 3 T / (ξ⊥ L³) (rad/s) and the reported ``rotation_hz`` is Ω/2π.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from flagella.errors import ParameterError
from flagella.theory._spectral import cheb_grid, periodic_derivative, periodic_grid
from flagella.theory.drag import DEFAULT_DRAG, Drag

__all__ = [
    "RFTResult",
    "rft_force",
    "rft_curvature",
    "rft_small_curvature",
    "rft_graph",
    "rft_small_amplitude",
    "rod_rotation_hz",
    "small_curvature_tangent_angle",
]

#: Default grid: 64 Chebyshev nodes along the flagellum, 64 times per period. Gives
#: better than 1e-9 relative accuracy for the paper's waveforms (see docs/theory.md).
N_SPACE = 64
N_TIME = 64

FieldFunction = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class RFTResult:
    """Period-averaged RFT forces on a beating flagellum (fluid acting on flagellum).

    Attributes
    ----------
    coord_um : ndarray, shape (M,), µm
        Quadrature nodes: arclength s (curvature waveforms, midlines) or x (graphs).
    weights_um : ndarray, shape (M,), µm
        Quadrature weights in ``coord_um``.
    mean_force_density_nN_per_um : ndarray, shape (M, 2), nN/µm
        Period-averaged fluid force per unit of ``coord_um`` (x, y components); for a graph
        with ``measure="arclength"`` this includes ds/dx. ``weights_um @ density`` is
        ``force_nN``.
    force_nN : ndarray, shape (2,), nN
        Mean total fluid force.
    torque_nN_um : float
        Mean fluid torque about the tether, nN·µm, counter-clockwise positive.
    torque_isotropic_nN_um, torque_anisotropic_nN_um : float
        The parts of ``torque_nN_um`` from −ξ⊥ v and from (ξ⊥ − ξ∥)(v·t̂)t̂.
    torque_x_fy_nN_um : float
        The part ∫ x f_y alone (what eq. S5 keeps), nN·µm.
    dissipated_power_fW : float
        Mean power the flagellum delivers to the fluid, −∫⟨f·v⟩, fW (= nN·µm/s).
    length_um : float
        Rod length L used in the torque balance, µm.
    rod_drag_nNs_um : float
        Rotational drag ξ⊥ ((a + L)³ − a³)/3 of that rod about the tether (a = distance of
        the rod's first end from the tether, 0 unless given), nN·s·µm.
    rotation_hz : float
        Ω = torque / rod_drag / 2π, Hz, counter-clockwise positive.
    n_time, n_space : int
        Grid sizes used.
    drag : Drag
    """

    coord_um: np.ndarray
    weights_um: np.ndarray
    mean_force_density_nN_per_um: np.ndarray
    force_nN: np.ndarray
    torque_nN_um: float
    torque_isotropic_nN_um: float
    torque_anisotropic_nN_um: float
    torque_x_fy_nN_um: float
    dissipated_power_fW: float
    length_um: float
    rod_drag_nNs_um: float
    rotation_hz: float
    n_time: int
    n_space: int
    drag: Drag = field(default_factory=Drag)

    def as_dict(self) -> dict:
        """Scalars as a plain dict (JSON-ready)."""
        return {
            "torque_nN_um": self.torque_nN_um,
            "torque_isotropic_nN_um": self.torque_isotropic_nN_um,
            "torque_anisotropic_nN_um": self.torque_anisotropic_nN_um,
            "torque_x_fy_nN_um": self.torque_x_fy_nN_um,
            "force_x_nN": float(self.force_nN[0]),
            "force_y_nN": float(self.force_nN[1]),
            "dissipated_power_fW": self.dissipated_power_fW,
            "length_um": self.length_um,
            "rotation_hz": self.rotation_hz,
            "n_time": self.n_time,
            "n_space": self.n_space,
        }


# ----------------------------------------------------------------------------- helpers
def _positive(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise ParameterError(f"{name} must be finite and > 0, got {value!r}")
    return v


def _finite(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be finite, got {value!r}")
    return v


def _grid_size(name: str, n: int, minimum: int) -> int:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < minimum:
        raise ParameterError(f"{name} must be an integer >= {minimum}, got {n!r}")
    return int(n)


def _drag(drag: Drag) -> Drag:
    if not isinstance(drag, Drag):
        raise ParameterError(f"drag must be a flagella.theory.Drag, got {type(drag).__name__}")
    return drag


def rod_rotation_hz(torque_nN_um: float, length_um: float, drag: Drag = DEFAULT_DRAG, *,
                    offset_um: float = 0.0) -> float:
    """Rotation velocity from torque balance with a straight rod turning about the tether.

    The fluid torque on a straight rod occupying distances a..a+L from the tether and
    turning with angular velocity Ω (rad/s) is −ξ⊥ Ω ((a+L)³ − a³)/3 (eq. S7 for a = 0,
    sign fixed). Balancing the active torque T gives Ω = 3T / (ξ⊥ ((a+L)³ − a³)).

    Parameters
    ----------
    torque_nN_um : float
        Mean fluid torque on the beating flagellum, nN·µm, counter-clockwise positive.
    length_um : float
        Rod length L, µm.
    drag : Drag
    offset_um : float
        Distance a from the tether to the rod's first end, µm (default 0).

    Returns
    -------
    float
        Ω in Hz (revolutions per second), counter-clockwise positive.
    """
    length = _positive("length_um", length_um)
    a = _finite("offset_um", offset_um)
    if a < 0:
        raise ParameterError(f"offset_um must be >= 0, got {offset_um!r}")
    rod = drag.xi_perp * ((a + length) ** 3 - a**3) / 3.0
    return float(torque_nN_um) / rod / (2.0 * np.pi)


def rft_force(velocity_um_per_s: np.ndarray, tangent: np.ndarray, drag: Drag = DEFAULT_DRAG,
              ) -> np.ndarray:
    """Resistive force per unit length, eq. S2 (= S12 with its sign fixed).

    f = −ξ∥ (v·t̂) t̂ − ξ⊥ (v − (v·t̂) t̂) = −ξ⊥ (1 − ζ t̂t̂ᵀ) v.

    Parameters
    ----------
    velocity_um_per_s : ndarray, shape (..., 2), µm/s
        Velocity v of the element.
    tangent : ndarray, shape (..., 2)
        Unit tangent t̂.
    drag : Drag

    Returns
    -------
    ndarray, shape (..., 2), nN/µm
        Force of the fluid on the element, per unit length.
    """
    v = np.asarray(velocity_um_per_s, dtype=float)
    t = np.asarray(tangent, dtype=float)
    vt = np.sum(v * t, axis=-1, keepdims=True)
    return -drag.xi_perp * v + drag.delta_xi * vt * t


def _aggregate(
    *,
    coord: np.ndarray,
    weights: np.ndarray,
    jac: np.ndarray | float,
    r: np.ndarray,
    v: np.ndarray,
    tan: np.ndarray,
    drag: Drag,
    length_um: float,
    offset_um: float = 0.0,
    time_weights: np.ndarray | None = None,
) -> RFTResult:
    """Period averages on a grid.

    r, v, tan : (T, M, 2) positions relative to the tether, velocities, unit tangents.
    jac : (T, M) or scalar, length element per unit coordinate (ds/dcoord).
    The time average is the plain mean over the T samples (trapezoid rule for periodic
    samples) or, for midlines, the weighted sum with ``time_weights`` (T,), summing to 1.
    """
    vt = np.einsum("tmi,tmi->tm", v, tan)
    f_iso = -drag.xi_perp * v
    f_aniso = drag.delta_xi * vt[..., None] * tan
    f = f_iso + f_aniso
    jac = np.broadcast_to(np.asarray(jac, dtype=float), vt.shape)

    tw = (np.full(vt.shape[0], 1.0 / vt.shape[0]) if time_weights is None
          else np.asarray(time_weights, dtype=float))

    def tmean(g: np.ndarray) -> np.ndarray:
        return np.tensordot(tw, g, axes=(0, 0))

    def mean_int(g: np.ndarray) -> float:  # g: (T, M)
        return float(weights @ tmean(g * jac))

    def cross(a: np.ndarray) -> np.ndarray:
        return r[..., 0] * a[..., 1] - r[..., 1] * a[..., 0]

    density = tmean(f * jac[..., None])
    t_iso = mean_int(cross(f_iso))
    t_aniso = mean_int(cross(f_aniso))
    t_xfy = mean_int(r[..., 0] * f[..., 1])
    power = -mean_int(np.einsum("tmi,tmi->tm", f, v))
    torque = t_iso + t_aniso
    a = float(offset_um)
    rod = drag.xi_perp * ((a + length_um) ** 3 - a**3) / 3.0
    return RFTResult(
        coord_um=coord,
        weights_um=weights,
        mean_force_density_nN_per_um=density,
        force_nN=weights @ density,
        torque_nN_um=torque,
        torque_isotropic_nN_um=t_iso,
        torque_anisotropic_nN_um=t_aniso,
        torque_x_fy_nN_um=t_xfy,
        dissipated_power_fW=power,
        length_um=float(length_um),
        rod_drag_nNs_um=rod,
        rotation_hz=torque / rod / (2.0 * np.pi),
        n_time=int(r.shape[0]),
        n_space=int(r.shape[1]),
        drag=drag,
    )


def _evaluate(fn: FieldFunction, name: str, coord: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Call ``fn(coord[None, :], t[:, None])`` and check it returns finite (T, M) values."""
    shape = (t.size, coord.size)
    try:
        out = np.asarray(fn(coord[None, :], t[:, None]), dtype=float)
        out = np.broadcast_to(out, shape)
    except ValueError as exc:
        raise ParameterError(
            f"{name} must accept arrays (coord of shape (1, M), t of shape (T, 1)) and "
            f"broadcast to (T, M) = {shape}: {exc}"
        ) from None
    if not np.all(np.isfinite(out)):
        raise ParameterError(f"{name} returned non-finite values on the grid")
    return out


def _check_periodic(fn: FieldFunction, name: str, coord: np.ndarray, period: float) -> None:
    a = _evaluate(fn, name, coord, np.array([0.0, 0.37 * period]))
    b = _evaluate(fn, name, coord, np.array([period, 1.37 * period]))
    scale = max(float(np.max(np.abs(a))), 1e-300)
    if float(np.max(np.abs(a - b))) > 1e-8 * scale:
        raise ParameterError(
            f"{name} is not periodic with the beat period 1/beat_hz = {period:g} s; "
            "the exact RFT averages over one period of a periodic waveform"
        )


# ------------------------------------------------------------- curvature-parametrised
def small_curvature_tangent_angle(
    s_um: np.ndarray, t_s: np.ndarray, *, c1_per_um: float, c2_per_um: float, phi_rad: float,
    wavelength_um: float, beat_hz: float, c0_per_um: float = 0.0,
) -> np.ndarray:
    """Tangent angle ψ(s,t) = ∫0^s C ds' of the two-harmonic beat, head clamped (ψ(0)=0).

    C(s,t) = C0 + C1 cos(ks − ω0 t) + C2 cos(ks − 2ω0 t + φ) (eq. S9, second harmonic at
    2ω0), ω0 = 2π·beat_hz, k = 2π/λ; integrated in closed form.

    Parameters
    ----------
    s_um, t_s : ndarray, broadcastable, µm and s

    Returns
    -------
    ndarray, rad, the broadcast shape
    """
    w = 2.0 * np.pi * beat_hz
    k = 2.0 * np.pi / wavelength_um
    s = np.asarray(s_um, dtype=float)
    t = np.asarray(t_s, dtype=float)
    a1 = (np.sin(k * s - w * t) + np.sin(w * t)) / k
    a2 = (np.sin(k * s - 2.0 * w * t + phi_rad) - np.sin(phi_rad - 2.0 * w * t)) / k
    return c0_per_um * s + c1_per_um * a1 + c2_per_um * a2


def _rft_from_angle(psi: np.ndarray, s: np.ndarray, weights: np.ndarray, cumint: np.ndarray,
                    period: float, length: float, drag: Drag) -> RFTResult:
    tan = np.stack([np.cos(psi), np.sin(psi)], axis=-1)  # (T, M, 2)
    r = np.einsum("jm,tmi->tji", cumint, tan)
    v = periodic_derivative(r, period, axis=0)
    return _aggregate(coord=s, weights=weights, jac=1.0, r=r, v=v, tan=tan, drag=drag,
                      length_um=length)


def rft_curvature(
    curvature: FieldFunction | None = None,
    *,
    length_um: float,
    beat_hz: float,
    drag: Drag = DEFAULT_DRAG,
    n_space: int = N_SPACE,
    n_time: int = N_TIME,
    tangent_angle: FieldFunction | None = None,
) -> RFTResult:
    """Exact RFT of a head-clamped flagellum given by its curvature C(s, t).

    Parameters
    ----------
    curvature : callable ``C(s_um, t_s) -> ndarray``, 1/µm
        Called once with ``s`` of shape (1, M) and ``t`` of shape (T, 1); must broadcast to
        (T, M) and be periodic in t with period 1/beat_hz. Counter-clockwise bends positive.
    length_um : float
        Flagellar length L, µm.
    beat_hz : float
        Beat frequency f0 (the waveform's period is 1/f0), Hz.
    drag : Drag
    n_space, n_time : int
        Chebyshev nodes along s, samples per period.
    tangent_angle : callable ``ψ(s_um, t_s) -> ndarray``, rad, optional
        Give ψ(s, t) = ∫0^s C ds' directly instead of ``curvature`` (must have ψ(0, t) = 0).

    Returns
    -------
    RFTResult
        Torque about the clamped head (the origin); ``coord_um`` is arclength.

    Notes
    -----
    Eqs. S10–S11 with ψ0 = 0 and r0 = 0: the head stays at the origin pointing along +x,
    ψ = ∫0^s C ds' (spectral cumulative integral), r = ∫0^s (cos ψ, sin ψ) ds', v = ∂t r
    (FFT in time). The exact geometry is used; in particular the mean direction of the
    flagellum is not x when C0 ≠ 0 or when the clamp tilts the beat.
    """
    length = _positive("length_um", length_um)
    f0 = _positive("beat_hz", beat_hz)
    drag = _drag(drag)
    n_space = _grid_size("n_space", n_space, 5)
    n_time = _grid_size("n_time", n_time, 8)
    if (curvature is None) == (tangent_angle is None):
        raise ParameterError("give exactly one of curvature= or tangent_angle=")
    period = 1.0 / f0
    s, weights, cumint, _ = cheb_grid(length, n_space)
    t = periodic_grid(period, n_time)
    if tangent_angle is not None:
        _check_periodic(tangent_angle, "tangent_angle", s, period)
        psi = _evaluate(tangent_angle, "tangent_angle", s, t)
        if np.max(np.abs(psi[:, 0])) > 1e-9:
            raise ParameterError("tangent_angle must vanish at s = 0 (head clamped along +x)")
    else:
        _check_periodic(curvature, "curvature", s, period)
        c = _evaluate(curvature, "curvature", s, t)
        psi = c @ cumint.T
    return _rft_from_angle(psi, s, weights, cumint, period, length, drag)


def rft_small_curvature(
    *,
    c1_per_um: float,
    c2_per_um: float,
    phi_rad: float,
    wavelength_um: float,
    length_um: float,
    beat_hz: float,
    c0_per_um: float = 0.0,
    drag: Drag = DEFAULT_DRAG,
    n_space: int = N_SPACE,
    n_time: int = N_TIME,
) -> RFTResult:
    """Exact RFT of the two-harmonic curvature wave with the head clamped.

    C(s,t) = C0 + C1 cos(ks − ω0 t) + C2 cos(ks − 2ω0 t + φ) (eq. S9 with the second
    harmonic at 2ω0), ω0 = 2π·beat_hz, k = 2π/λ; ψ is integrated in closed form
    (:func:`small_curvature_tangent_angle`), the rest as in :func:`rft_curvature`.

    Parameters
    ----------
    c1_per_um, c2_per_um, c0_per_um : float, 1/µm
        Curvature amplitudes of the first and second harmonic and mean curvature.
    phi_rad : float, rad
        Second-harmonic phase φ.
    wavelength_um, length_um : float, µm
        λ and L.
    beat_hz : float, Hz
        Fundamental beat frequency f0.

    Returns
    -------
    RFTResult
    """
    c1 = _finite("c1_per_um", c1_per_um)
    c2 = _finite("c2_per_um", c2_per_um)
    c0 = _finite("c0_per_um", c0_per_um)
    phi = _finite("phi_rad", phi_rad)
    lam = _positive("wavelength_um", wavelength_um)
    length = _positive("length_um", length_um)
    f0 = _positive("beat_hz", beat_hz)
    drag = _drag(drag)
    n_space = _grid_size("n_space", n_space, 5)
    n_time = _grid_size("n_time", n_time, 8)
    period = 1.0 / f0
    s, weights, cumint, _ = cheb_grid(length, n_space)
    t = periodic_grid(period, n_time)
    psi = small_curvature_tangent_angle(
        s[None, :], t[:, None], c1_per_um=c1, c2_per_um=c2, phi_rad=phi, wavelength_um=lam,
        beat_hz=f0, c0_per_um=c0,
    )
    return _rft_from_angle(psi, s, weights, cumint, period, length, drag)


# ------------------------------------------------------------------------------ graphs
def rft_graph(
    y: FieldFunction,
    *,
    length_um: float,
    beat_hz: float,
    drag: Drag = DEFAULT_DRAG,
    n_space: int = N_SPACE,
    n_time: int = N_TIME,
    measure: Literal["arclength", "projected"] = "arclength",
    tether_um: tuple[float, float] = (0.0, 0.0),
) -> RFTResult:
    """Exact RFT of a waveform given as a graph y(x, t) over 0 ≤ x ≤ L.

    Parameters
    ----------
    y : callable ``y(x_um, t_s) -> ndarray``, µm
        Called with x of shape (1, M) and t of shape (T, 1); periodic in t with 1/beat_hz.
    length_um : float
        Extent L of the graph along x, µm (also the rod length of the torque balance, as
        in eq. S7).
    beat_hz : float, Hz
    drag : Drag
    n_space, n_time : int
        Chebyshev nodes along x, samples per period.
    measure : {"arclength", "projected"}
        Integrate the force per unit length over the true arclength ds = √(1 + y_x²) dx
        (exact, default) or over dx (what eqs. S5 and 3 do).
    tether_um : (float, float)
        Point about which the torque is taken, µm (default the origin).

    Returns
    -------
    RFTResult
        ``coord_um`` is x; the force density is per unit x.

    Notes
    -----
    The kinematics are those of eqs. S1–S3: the point at abscissa x moves vertically,
    v = (0, ∂t y), with tangent t̂ = (1, ∂x y)/√(1 + (∂x y)²). ∂x y is taken with the
    Chebyshev differentiation matrix, ∂t y by FFT.
    """
    length = _positive("length_um", length_um)
    f0 = _positive("beat_hz", beat_hz)
    drag = _drag(drag)
    n_space = _grid_size("n_space", n_space, 5)
    n_time = _grid_size("n_time", n_time, 8)
    if measure not in ("arclength", "projected"):
        raise ParameterError(f"measure must be 'arclength' or 'projected', got {measure!r}")
    tx, ty = (_finite("tether_um", c) for c in tether_um)
    period = 1.0 / f0
    x, weights, _, deriv = cheb_grid(length, n_space)
    t = periodic_grid(period, n_time)
    _check_periodic(y, "y", x, period)
    yy = _evaluate(y, "y", x, t)
    yx = yy @ deriv.T
    yt = periodic_derivative(yy, period, axis=0)
    norm = np.sqrt(1.0 + yx * yx)
    tan = np.stack([1.0 / norm, yx / norm], axis=-1)
    v = np.stack([np.zeros_like(yt), yt], axis=-1)
    r = np.stack([np.broadcast_to(x - tx, yy.shape), yy - ty], axis=-1)
    jac = norm if measure == "arclength" else 1.0
    return _aggregate(coord=x, weights=weights, jac=jac, r=r, v=v, tan=tan, drag=drag,
                      length_um=length)


def rft_small_amplitude(
    *,
    y1_um: float,
    y2_um: float,
    phi_rad: float,
    wavelength_um: float,
    length_um: float,
    beat_hz: float,
    drag: Drag = DEFAULT_DRAG,
    n_space: int = N_SPACE,
    n_time: int = N_TIME,
    measure: Literal["arclength", "projected"] = "arclength",
) -> RFTResult:
    """Exact RFT of the two-harmonic graph y = y1 sin(kx − ω0 t) + y2 sin(kx − 2ω0 t + φ).

    Eq. 2 / S1 (ε = 1) with ω0 = 2π·beat_hz, k = 2π/λ, evaluated exactly by
    :func:`rft_graph` (torque about the origin).

    Parameters
    ----------
    y1_um, y2_um : float, µm
        Amplitudes of the first and second harmonic.
    phi_rad : float, rad
    wavelength_um, length_um : float, µm
    beat_hz : float, Hz
    measure : {"arclength", "projected"}
        See :func:`rft_graph`.

    Returns
    -------
    RFTResult
    """
    y1 = _finite("y1_um", y1_um)
    y2 = _finite("y2_um", y2_um)
    phi = _finite("phi_rad", phi_rad)
    k = 2.0 * np.pi / _positive("wavelength_um", wavelength_um)
    w = 2.0 * np.pi * _positive("beat_hz", beat_hz)

    def y(x: np.ndarray, t: np.ndarray) -> np.ndarray:
        return y1 * np.sin(k * x - w * t) + y2 * np.sin(k * x - 2.0 * w * t + phi)

    return rft_graph(y, length_um=length_um, beat_hz=beat_hz, drag=drag, n_space=n_space,
                     n_time=n_time, measure=measure)
