"""The paper's closed-form results, exactly as printed (misprints included).

Each function evaluates one printed equation of the main text (eqs. 3, 4) or of the
Supplementary Notes (S4–S8, S13–S16) so that it can be compared with the exact
calculation of :mod:`flagella.theory.rft`; the corrected expressions are in
:mod:`flagella.theory.corrected` and every difference is listed in ``docs/theory.md``.
Only the misprints that make a formula unusable are repaired here, and only where
the function says so: the beat convention of the project (second harmonic at 2ω0, the
corrected S9) is used throughout.

Conventions: ω0 = 2π·beat_hz (angular, as in the paper's formulas), k = 2π/λ,
amplitudes y1, y2 in µm, curvatures in 1/µm, drag in nN·s/µm², torque in nN·µm
(fluid on flagellum, counter-clockwise positive), rotation velocities returned in Hz.
"""

from __future__ import annotations

import numpy as np

from flagella.theory.drag import DEFAULT_DRAG, Drag
from flagella.theory.rft import _finite, _positive

__all__ = [
    "eq3_mean_force_density",
    "s4_force_density",
    "s5_torque",
    "s6_torque",
    "s7_rod_torque",
    "s8_rotation_hz",
    "s13_torque",
    "s14_torque",
    "eq4_rotation_hz",
    "s15_torque",
    "s16_propulsive_force_density",
    "s16_trajectory_curvature",
]

TWO_PI = 2.0 * np.pi


def eq3_mean_force_density(x_um, *, y1_um: float, y2_um: float, phi_rad: float,
                           wavelength_um: float, beat_hz: float, drag: Drag = DEFAULT_DRAG):
    """Period-averaged perpendicular force density, eq. 3 as printed.

    f_y(x) = ω0 k² (ξ⊥ − ξ∥) y1² y2 cos(kx − φ).

    Parameters
    ----------
    x_um : float or ndarray, µm
    y1_um, y2_um : float, µm
    phi_rad : float, rad
    wavelength_um : float, µm
    beat_hz : float, Hz
    drag : Drag

    Returns
    -------
    float or ndarray, nN/µm

    Notes
    -----
    The printed sign is wrong: the period average of S4 is −ω0 k² (ξ⊥ − ξ∥) y1² y2
    cos(kx − φ) (S5 is the integral of the negative sign). See
    :func:`flagella.theory.corrected.mean_force_density_small_amplitude`.
    """
    k = TWO_PI / _positive("wavelength_um", wavelength_um)
    w = TWO_PI * _positive("beat_hz", beat_hz)
    return (w * k**2 * drag.delta_xi * y1_um**2 * y2_um
            * np.cos(k * np.asarray(x_um, dtype=float) - phi_rad))


def s4_force_density(dy_dt_um_per_s, dy_dx, drag: Drag = DEFAULT_DRAG):
    """Instantaneous RFT force per unit length of a small-amplitude graph, eq. S4.

    f_x = (ξ⊥ − ξ∥) ∂t y ∂x y + O(ε⁴),  f_y = −ξ⊥ ∂t y + (ξ⊥ − ξ∥) ∂t y (∂x y)² + O(ε⁵).

    Parameters
    ----------
    dy_dt_um_per_s : float or ndarray, µm/s
        ∂t y.
    dy_dx : float or ndarray, dimensionless
        ∂x y.
    drag : Drag

    Returns
    -------
    (f_x, f_y) : tuple of float or ndarray, nN/µm
        Force per unit length of flagellum (for the velocity v = (0, ∂t y)).
    """
    yt = np.asarray(dy_dt_um_per_s, dtype=float)
    yx = np.asarray(dy_dx, dtype=float)
    fx = drag.delta_xi * yt * yx
    fy = -drag.xi_perp * yt + drag.delta_xi * yt * yx**2
    return fx, fy


def s5_torque(*, y1_um: float, y2_um: float, phi_rad: float, wavelength_um: float,
              length_um: float, beat_hz: float, drag: Drag = DEFAULT_DRAG) -> float:
    """Mean torque of the small-amplitude beat, eq. S5 as printed (ε = 1).

    T_a = −ω0 y1² y2 (ξ⊥ − ξ∥) [kL sin(kL − φ) + cos(kL − φ) − cos φ].

    Returns
    -------
    float, nN·µm

    Notes
    -----
    This is ∫0^L x ⟨f_y⟩ dx with the leading term of S4 integrated over dx. It is the
    exact small-amplitude limit of that bookkeeping, but not of the RFT torque of the
    same kinematics: the force per unit length acts on ds = √(1 + y_x²) dx, and the torque
    is x f_y − y f_x; both omissions are of the same order (see
    :func:`flagella.theory.corrected.torque_small_amplitude`).
    """
    k = TWO_PI / _positive("wavelength_um", wavelength_um)
    q = k * _positive("length_um", length_um)
    w = TWO_PI * _positive("beat_hz", beat_hz)
    phi = _finite("phi_rad", phi_rad)
    return float(-w * y1_um**2 * y2_um * drag.delta_xi
                 * (q * np.sin(q - phi) + np.cos(q - phi) - np.cos(phi)))


def s6_torque(*, y1_um: float, y2_um: float, phi_rad: float, beat_hz: float,
              drag: Drag = DEFAULT_DRAG) -> float:
    """Eq. S6 as printed: the λ → L limit of S5, T_a ≈ 2π ω0 y1² y2 sin φ (ξ⊥ − ξ∥).

    Returns
    -------
    float, nN·µm
    """
    w = TWO_PI * _positive("beat_hz", beat_hz)
    return float(TWO_PI * w * y1_um**2 * y2_um * np.sin(phi_rad) * drag.delta_xi)


def s7_rod_torque(rotation_hz: float, length_um: float, drag: Drag = DEFAULT_DRAG) -> float:
    """Viscous torque on a straight rod turning about its end, eq. S7 as printed.

    T_v = −∫0^L ξ⊥ x (Ω x) dx, printed as "= +ξ⊥ Ω L³/3" (Ω = 2π·rotation_hz, rad/s).

    Returns
    -------
    float, nN·µm

    Notes
    -----
    The printed right-hand side has the wrong sign: the integral is −ξ⊥ Ω L³/3 (the
    fluid resists the rotation). S8 and the step Ω = 3T_a/(ξ⊥L³) use the correct sign.
    """
    return float(drag.xi_perp * TWO_PI * rotation_hz * _positive("length_um", length_um) ** 3
                 / 3.0)


def s8_rotation_hz(*, y1_um: float, y2_um: float, phi_rad: float, length_um: float,
                   beat_hz: float, drag: Drag = DEFAULT_DRAG) -> float:
    """Eq. S8 as printed: Ω/ω0 = ζ (6π/L³) y1² y2 sin φ.

    Returns
    -------
    float
        Ω in Hz (Ω/ω0 is a ratio, so Ω_Hz = beat_hz · Ω/ω0), counter-clockwise positive.
    """
    f0 = _positive("beat_hz", beat_hz)
    length = _positive("length_um", length_um)
    return float(f0 * drag.zeta * 6.0 * np.pi / length**3 * y1_um**2 * y2_um
                 * np.sin(phi_rad))


def s13_torque(*, c1_per_um: float, c2_per_um: float, phi_rad: float, wavelength_um: float,
               length_um: float, beat_hz: float, drag: Drag = DEFAULT_DRAG) -> float:
    """Small-curvature torque, eq. S13 as printed (δ = 1).

    T_a = ξ⊥ ζ ω0 C2 C1² /(8k⁶) [(2k²L² + 6) sin(kL − φ) − kL cos(kL − φ) + 6 sin φ].

    Returns
    -------
    float, nN·µm

    Notes
    -----
    Does not agree with the exact RFT of the clamped small-curvature beat, not even in
    the limit C → 0: it drops the isotropic part −ξ⊥ r × v (same order) and its
    anisotropic part differs too. See :func:`flagella.theory.corrected.torque_small_curvature`.
    """
    k = TWO_PI / _positive("wavelength_um", wavelength_um)
    q = k * _positive("length_um", length_um)
    w = TWO_PI * _positive("beat_hz", beat_hz)
    phi = _finite("phi_rad", phi_rad)
    return float(drag.xi_perp * drag.zeta * w * c2_per_um * c1_per_um**2 / (8.0 * k**6)
                 * ((2.0 * q**2 + 6.0) * np.sin(q - phi) - q * np.cos(q - phi)
                    + 6.0 * np.sin(phi)))


def s14_torque(*, c1_per_um: float, c2_per_um: float, phi_rad: float, length_um: float,
               beat_hz: float, drag: Drag = DEFAULT_DRAG) -> float:
    """Eq. S14 as printed: S13 at λ = L (k = 2π/L).

    T_a ≈ −ξ⊥ ζ ω0 C2 C1² π (4π sin φ + cos φ)/(4k⁶).

    Returns
    -------
    float, nN·µm
    """
    k = TWO_PI / _positive("length_um", length_um)
    w = TWO_PI * _positive("beat_hz", beat_hz)
    return float(-drag.xi_perp * drag.zeta * w * c2_per_um * c1_per_um**2 * np.pi
                 * (4.0 * np.pi * np.sin(phi_rad) + np.cos(phi_rad)) / (4.0 * k**6))


def eq4_rotation_hz(*, c1_per_um: float, c2_per_um: float, phi_rad: float, length_um: float,
                    beat_hz: float, drag: Drag = DEFAULT_DRAG) -> float:
    """Eq. 4 as printed: Ω = −ω0 3L³/(4(2π)⁴) ζ C1² C2 sin φ (λ → L, cos φ term dropped).

    Returns
    -------
    float
        Ω in Hz (= beat_hz times the printed right-hand side over ω0), counter-clockwise
        positive.
    """
    f0 = _positive("beat_hz", beat_hz)
    length = _positive("length_um", length_um)
    return float(-f0 * 3.0 * length**3 / (4.0 * TWO_PI**4) * drag.zeta
                 * c1_per_um**2 * c2_per_um * np.sin(phi_rad))


def s15_torque(*, c0_per_um: float, c1_per_um: float, length_um: float, beat_hz: float,
               drag: Drag = DEFAULT_DRAG) -> float:
    """Mean-curvature torque, eq. S15 as printed (λ → L, k = 2π/L).

    T_a ≈ ξ⊥ ζ ω0 C0 C1² π (π² − 3)/(3k⁶).

    Returns
    -------
    float, nN·µm
    """
    k = TWO_PI / _positive("length_um", length_um)
    w = TWO_PI * _positive("beat_hz", beat_hz)
    return float(drag.xi_perp * drag.zeta * w * c0_per_um * c1_per_um**2 * np.pi
                 * (np.pi**2 - 3.0) / (3.0 * k**6))


def s16_propulsive_force_density(*, y1_um: float, y2_um: float, wavelength_um: float,
                                 beat_hz: float, drag: Drag = DEFAULT_DRAG) -> float:
    """Mean propulsive force density of S16 as printed: f_x = (ω0 k/2)(ξ⊥ − ξ∥)(y1² + 2y2²).

    Returns
    -------
    float, nN/µm

    Notes
    -----
    The printed value is the magnitude: the fluid force on the flagellum points along −x
    (towards the head; the wave runs along +x), ⟨f_x⟩ = −(ω0 k/2)(ξ⊥ − ξ∥)(y1² + 2y2²).
    """
    k = TWO_PI / _positive("wavelength_um", wavelength_um)
    w = TWO_PI * _positive("beat_hz", beat_hz)
    return float(0.5 * w * k * drag.delta_xi * (y1_um**2 + 2.0 * y2_um**2))


def s16_trajectory_curvature(*, y1_um: float, y2_um: float, phi_rad: float) -> float:
    """Trajectory curvature of S16 as printed (λ → L): C_traj ≈ y2 sin φ / (1 + 2(y2/y1)²).

    Returns
    -------
    float, µm (sic)

    Notes
    -----
    Dimensionally wrong as printed (a length, not an inverse length): inserting S8 and
    f_x into 2π/C_traj = (f_x/ξ⊥)(2π/Ω) gives 6 y2 sin φ / (L² (1 + 2(y2/y1)²)); see
    :func:`flagella.theory.corrected.trajectory_curvature_small_amplitude`.
    """
    y1 = _finite("y1_um", y1_um)
    if y1 == 0:
        return float("nan")
    return float(y2_um * np.sin(phi_rad) / (1.0 + 2.0 * (y2_um / y1) ** 2))
