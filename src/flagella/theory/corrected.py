"""Corrected closed forms, derived again from the models the paper states.

Every function here is the leading-order (cubic in the amplitudes) limit of the exact
RFT of :mod:`flagella.theory.rft` for the same kinematics, verified against it at
decreasing amplitude (ratio − 1 ∝ amplitude², see ``tests/theory`` and
``docs/theory.md``). The printed counterparts are in :mod:`flagella.theory.closed_forms`.

Small-amplitude graph (eqs. 2, S1–S3): y = y1 sin(kx − ω0 t) + y2 sin(kx − 2ω0 t + φ),
points moving vertically, torque about the origin. Small-curvature beat (eqs. S9–S11,
second harmonic at 2ω0): C = C0 + C1 cos(ks − ω0 t) + C2 cos(ks − 2ω0 t + φ), head
clamped at the origin along +x, torque about the head.

Conventions: ω0 = 2π·beat_hz, k = 2π/λ, q = kL; torques in nN·µm (fluid on flagellum,
counter-clockwise positive); Ω = 3T/(ξ⊥L³) (eq. S7 with its sign fixed), returned in Hz.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from flagella.errors import ParameterError
from flagella.theory.drag import DEFAULT_DRAG, Drag
from flagella.theory.rft import _finite, _positive

__all__ = [
    "mean_force_density_small_amplitude",
    "torque_small_amplitude",
    "rotation_small_amplitude_hz",
    "torque_small_amplitude_lambda_eq_L",
    "rotation_small_amplitude_lambda_eq_L_hz",
    "propulsive_force_density_small_amplitude",
    "trajectory_curvature_per_um",
    "trajectory_curvature_small_amplitude",
    "trajectory_curvature_small_amplitude_lambda_eq_L",
    "small_curvature_coefficients",
    "torque_small_curvature",
    "rotation_small_curvature_hz",
    "torque_small_curvature_lambda_eq_L",
    "rotation_small_curvature_lambda_eq_L_hz",
    "torque_mean_curvature",
]

TWO_PI = 2.0 * np.pi
Measure = Literal["arclength", "projected"]
Part = Literal["total", "isotropic", "anisotropic"]


def _c_measure(drag: Drag, measure: Measure) -> float:
    """Coefficient of ⟨∂t y (∂x y)²⟩ in the mean f_y per unit x.

    Per unit length f_y = −ξ⊥ ẏ + (ξ⊥ − ξ∥) ẏ y_x² + O(ε⁵) (S4). On the true arclength
    ds = (1 + y_x²/2 + …) dx the isotropic term adds −(ξ⊥/2) ẏ y_x², which does not
    average out: the coefficient is (ξ⊥ − ξ∥) − ξ⊥/2. Over dx it is (ξ⊥ − ξ∥).
    """
    if measure == "arclength":
        return drag.delta_xi - 0.5 * drag.xi_perp
    if measure == "projected":
        return drag.delta_xi
    raise ParameterError(f"measure must be 'arclength' or 'projected', got {measure!r}")


# ------------------------------------------------------------------ small amplitude
def mean_force_density_small_amplitude(
    x_um, *, y1_um: float, y2_um: float, phi_rad: float, wavelength_um: float,
    beat_hz: float, drag: Drag = DEFAULT_DRAG, measure: Measure = "arclength",
):
    """Period-averaged f_y per unit x (eq. 3 corrected).

    ⟨f_y⟩(x) = −ω0 k² c y1² y2 cos(kx − φ), with c = ξ⊥ − ξ∥ − ξ⊥/2 (force per length
    acting on the true arclength, default) or c = ξ⊥ − ξ∥ (integrated over dx, the
    paper's bookkeeping; eq. 3 as printed has the opposite sign).

    Parameters
    ----------
    x_um : float or ndarray, µm
    y1_um, y2_um : float, µm
    phi_rad : float, rad
    wavelength_um : float, µm
    beat_hz : float, Hz
    drag : Drag
    measure : {"arclength", "projected"}

    Returns
    -------
    float or ndarray, nN/µm
    """
    k = TWO_PI / _positive("wavelength_um", wavelength_um)
    w = TWO_PI * _positive("beat_hz", beat_hz)
    c = _c_measure(drag, measure)
    return -w * k**2 * c * y1_um**2 * y2_um * np.cos(k * np.asarray(x_um, dtype=float) - phi_rad)


def torque_small_amplitude(
    *, y1_um: float, y2_um: float, phi_rad: float, wavelength_um: float, length_um: float,
    beat_hz: float, drag: Drag = DEFAULT_DRAG, measure: Measure = "arclength",
    terms: Literal["full", "x_fy"] = "full",
) -> float:
    """Mean torque about the origin of the small-amplitude beat (eq. S5 corrected).

    T = −c ω0 y1² y2 [q sin(q − φ) + cos(q − φ) − cos φ]
        + ((ξ⊥ − ξ∥)/2) ω0 y1² y2 [cos φ − cos(q − φ)]      (q = kL)

    The first line is ∫ x ⟨f_y⟩ dx with c from :func:`mean_force_density_small_amplitude`;
    the second is −∫ ⟨y f_x⟩ dx, which S5 omits (``terms="x_fy"`` drops it). With
    ``measure="projected", terms="x_fy"`` this is S5 as printed.

    Returns
    -------
    float, nN·µm
    """
    k = TWO_PI / _positive("wavelength_um", wavelength_um)
    q = k * _positive("length_um", length_um)
    w = TWO_PI * _positive("beat_hz", beat_hz)
    phi = _finite("phi_rad", phi_rad)
    amp = w * y1_um**2 * y2_um
    c = _c_measure(drag, measure)
    t = -c * amp * (q * np.sin(q - phi) + np.cos(q - phi) - np.cos(phi))
    if terms == "full":
        t += 0.5 * drag.delta_xi * amp * (np.cos(phi) - np.cos(q - phi))
    elif terms != "x_fy":
        raise ParameterError(f"terms must be 'full' or 'x_fy', got {terms!r}")
    return float(t)


def rotation_small_amplitude_hz(
    *, y1_um: float, y2_um: float, phi_rad: float, wavelength_um: float, length_um: float,
    beat_hz: float, drag: Drag = DEFAULT_DRAG, measure: Measure = "arclength",
    terms: Literal["full", "x_fy"] = "full",
) -> float:
    """Ω = 3T/(ξ⊥L³) of :func:`torque_small_amplitude`, in Hz (S8 corrected, general kL)."""
    t = torque_small_amplitude(y1_um=y1_um, y2_um=y2_um, phi_rad=phi_rad,
                               wavelength_um=wavelength_um, length_um=length_um,
                               beat_hz=beat_hz, drag=drag, measure=measure, terms=terms)
    return 3.0 * t / (drag.xi_perp * length_um**3) / TWO_PI


def torque_small_amplitude_lambda_eq_L(
    *, y1_um: float, y2_um: float, phi_rad: float, beat_hz: float, drag: Drag = DEFAULT_DRAG,
    measure: Measure = "arclength",
) -> float:
    """S6 corrected: at λ = L, T = 2π c ω0 y1² y2 sin φ (the y f_x term vanishes there).

    c = (ξ⊥ − ξ∥) − ξ⊥/2 = ξ⊥/2 − ξ∥ for ``measure="arclength"`` (negative for
    ξ⊥/ξ∥ < 2: the sign of S6 flips), c = ξ⊥ − ξ∥ for ``"projected"`` (S6 as printed).

    Returns
    -------
    float, nN·µm
    """
    w = TWO_PI * _positive("beat_hz", beat_hz)
    return float(TWO_PI * _c_measure(drag, measure) * w * y1_um**2 * y2_um * np.sin(phi_rad))


def rotation_small_amplitude_lambda_eq_L_hz(
    *, y1_um: float, y2_um: float, phi_rad: float, length_um: float, beat_hz: float,
    drag: Drag = DEFAULT_DRAG, measure: Measure = "arclength",
) -> float:
    """S8 corrected: Ω/ω0 = (c/ξ⊥)(6π/L³) y1² y2 sin φ; returned as Ω in Hz."""
    f0 = _positive("beat_hz", beat_hz)
    length = _positive("length_um", length_um)
    return float(f0 * _c_measure(drag, measure) / drag.xi_perp * 6.0 * np.pi / length**3
                 * y1_um**2 * y2_um * np.sin(phi_rad))


def propulsive_force_density_small_amplitude(
    *, y1_um: float, y2_um: float, wavelength_um: float, beat_hz: float, drag: Drag = DEFAULT_DRAG,
) -> float:
    """Mean x-force per unit x on the flagellum (S16's f_x with its sign).

    ⟨f_x⟩ = −(ω0 k/2)(ξ⊥ − ξ∥)(y1² + 2 y2²), independent of x (fluid on flagellum; the
    minus sign: thrust towards the head for a wave running to +x).

    Returns
    -------
    float, nN/µm
    """
    k = TWO_PI / _positive("wavelength_um", wavelength_um)
    w = TWO_PI * _positive("beat_hz", beat_hz)
    return float(-0.5 * w * k * drag.delta_xi * (y1_um**2 + 2.0 * y2_um**2))


def trajectory_curvature_per_um(rotation_hz: float, propulsive_force_density_nN_per_um: float,
                                drag: Drag = DEFAULT_DRAG) -> float:
    """Trajectory curvature of S16: 2π/C = v·(2π/Ω) with v = |f_x|/ξ⊥.

    C_traj = ξ⊥ Ω / |f_x|, Ω in rad/s (= 2π·rotation_hz), signed like Ω
    (counter-clockwise turning positive).

    Returns
    -------
    float, 1/µm
    """
    fx = abs(float(propulsive_force_density_nN_per_um))
    if fx == 0:
        return float("nan")
    return float(drag.xi_perp * TWO_PI * rotation_hz / fx)


def trajectory_curvature_small_amplitude(
    *, y1_um: float, y2_um: float, phi_rad: float, wavelength_um: float, length_um: float,
    beat_hz: float, drag: Drag = DEFAULT_DRAG, measure: Measure = "arclength",
    terms: Literal["full", "x_fy"] = "full",
) -> float:
    """S16 with the corrected Ω (:func:`rotation_small_amplitude_hz`) and f_x, 1/µm."""
    om = rotation_small_amplitude_hz(y1_um=y1_um, y2_um=y2_um, phi_rad=phi_rad,
                                     wavelength_um=wavelength_um, length_um=length_um,
                                     beat_hz=beat_hz, drag=drag, measure=measure, terms=terms)
    fx = propulsive_force_density_small_amplitude(y1_um=y1_um, y2_um=y2_um,
                                                  wavelength_um=wavelength_um,
                                                  beat_hz=beat_hz, drag=drag)
    return trajectory_curvature_per_um(om, fx, drag)


def trajectory_curvature_small_amplitude_lambda_eq_L(
    *, y1_um: float, y2_um: float, phi_rad: float, length_um: float, drag: Drag = DEFAULT_DRAG,
    measure: Measure = "arclength",
) -> float:
    """S16 corrected at λ = L: C_traj = 6 (c/(ξ⊥ − ξ∥)) y2 sin φ / (L² (1 + 2 (y2/y1)²)).

    With ``measure="projected"`` (c = ξ⊥ − ξ∥) this is the printed expression times the
    6/L² it lacks.

    Returns
    -------
    float, 1/µm
    """
    length = _positive("length_um", length_um)
    y1 = _finite("y1_um", y1_um)
    if y1 == 0:
        return float("nan")
    ratio = _c_measure(drag, measure) / drag.delta_xi
    return float(6.0 * ratio * y2_um * np.sin(phi_rad)
                 / (length**2 * (1.0 + 2.0 * (y2_um / y1) ** 2)))


# ------------------------------------------------------------------ small curvature
# Taylor coefficients (in q, from q^0) of the functions below, for q < 1 where the closed
# forms lose digits to cancellation. Generated with sympy from the same expressions.
_SER_ISO21_COS = (0.0, -0.000992063492063492, 0.0, 0.00019290123456790122, 0.0,
                  -1.3002044252044253e-05, 0.0, 4.946185501741058e-07, 0.0,
                  -1.2535995505572225e-08, 0.0, 2.3034269284852852e-10, 0.0,
                  -3.2325757361243452e-12)
_SER_ISO21_SIN = (0.0, 0.0, -0.0005208333333333333, 0.0, 5.4563492063492063e-05, 0.0,
                  -2.6868386243386245e-06, 0.0, 8.231407040930851e-08, 0.0,
                  -1.7623366767712006e-09, 0.0, 2.81511214877617e-11, 0.0)
_SER_ANI21_COS = (0.0, -0.005456349206349206, 0.0, 0.001408179012345679, 0.0,
                  -0.00011976160413660414, 0.0, 5.51852982408538e-06, 0.0,
                  -1.6450387440797495e-07, 0.0, 3.478022843321046e-09, 0.0,
                  -5.522259817636086e-11)
_SER_ANI21_SIN = (0.0, 0.0, -0.003298611111111111, 0.0, 0.0004497354497354497, 0.0,
                  -2.7350639329805995e-05, 0.0, 9.99101941562259e-07, 0.0,
                  -2.4866138922438527e-08, 0.0, 4.5296699838146047e-10, 0.0)
_SER_ISO0 = (0.0, -0.000992063492063492, 0.0, 3.8580246913580246e-05, 0.0,
             -6.764069264069264e-07, 0.0, 7.06597928820151e-09, 0.0, -4.970656425682881e-11,
             0.0, 2.5303115289109685e-13, 0.0, -9.782555943482952e-16)
_SER_ANI0 = (0.0, -0.005456349206349206, 0.0, 0.00028935185185185184, 0.0,
             -6.425865800865801e-06, 0.0, 8.125876181431736e-08, 0.0, -6.710386174671889e-10,
             0.0, 3.921982869812002e-12, 0.0, -1.7119472901095167e-14)
_Q_SERIES = 1.0


def _closed(q: float) -> tuple[float, ...]:
    s1, c1, s2, c2 = np.sin(q), np.cos(q), np.sin(2 * q), np.cos(2 * q)
    q2, q3, q6 = q * q, q**3, q**6
    a_iso = (8 * q3 - 60 * q + 6 * q * c2 + 24 * q * c1 - 21 * s2 + 72 * s1) / (48 * q6)
    b_iso = (-18 * q2 + 6 * q * s2 + 24 * q * s1 + 27 + 21 * c2 - 48 * c1) / (48 * q6)
    a_ani = (8 * q3 - 12 * q2 * s2 - 12 * q2 * s1 + 102 * q - 48 * q * c2 + 96 * q * c1
             + 45 * s2 - 240 * s1) / (48 * q6)
    b_ani = (-6 * q2 + 12 * q2 * c2 + 12 * q2 * c1 - 48 * q * s2 + 60 * q * s1 - 99
             - 45 * c2 + 144 * c1) / (48 * q6)
    g_iso = (-q3 - 3 * q2 * s1 - 18 * q * c1 - 12 * q + 30 * s1) / (6 * q6)
    g_ani = (-2 * q3 * c1 - q3 + 11 * q2 * s1 + 26 * q * c1 + 4 * q - 30 * s1) / (4 * q6)
    return a_iso, b_iso, a_ani, b_ani, g_iso, g_ani


def _series(q: float) -> tuple[float, ...]:
    def ev(c: tuple[float, ...]) -> float:
        return float(np.polynomial.polynomial.polyval(q, c))

    return (ev(_SER_ISO21_COS), ev(_SER_ISO21_SIN), ev(_SER_ANI21_COS), ev(_SER_ANI21_SIN),
            ev(_SER_ISO0), ev(_SER_ANI0))


def small_curvature_coefficients(q: float) -> dict[str, float]:
    """Dimensionless coefficients of the third-order small-curvature torque.

    With q = kL and ω0 = 2π·beat_hz the mean torque about the clamped head is::

        T = ω0 L⁶ C1² C2 [ξ⊥ (a_iso cos φ + b_iso sin φ) + (ξ⊥−ξ∥)(a_ani cos φ + b_ani sin φ)]
          + ω0 L⁶ C0 (C1² + 2 C2²) [ξ⊥ g_iso + (ξ⊥ − ξ∥) g_ani]

    "iso" is the torque of the isotropic force −ξ⊥ v (omitted by S13), "ani" that of
    (ξ⊥ − ξ∥)(v·t̂)t̂. With s = sin, c = cos::

        48 q⁶ a_iso = 8q³ − 60q + 6q c(2q) + 24q c(q) − 21 s(2q) + 72 s(q)
        48 q⁶ b_iso = −18q² + 6q s(2q) + 24q s(q) + 27 + 21 c(2q) − 48 c(q)
        48 q⁶ a_ani = 8q³ − 12q² s(2q) − 12q² s(q) + 102q − 48q c(2q) + 96q c(q)
                      + 45 s(2q) − 240 s(q)
        48 q⁶ b_ani = −6q² + 12q² c(2q) + 12q² c(q) − 48q s(2q) + 60q s(q) − 99
                      − 45 c(2q) + 144 c(q)
         6 q⁶ g_iso = −q³ − 3q² s(q) − 18q c(q) − 12q + 30 s(q)
         4 q⁶ g_ani = −2q³ c(q) − q³ + 11q² s(q) + 26q c(q) + 4q − 30 s(q)

    (derived with sympy from the expansion of eqs. S10–S12 to third order; Taylor series
    are used for q < 1).

    Parameters
    ----------
    q : float
        kL = 2πL/λ, > 0.

    Returns
    -------
    dict
        Keys ``a_iso, b_iso, a_ani, b_ani, g_iso, g_ani`` (dimensionless).
    """
    q = _positive("q = kL", q)
    vals = _series(q) if q < _Q_SERIES else _closed(q)
    return dict(zip(("a_iso", "b_iso", "a_ani", "b_ani", "g_iso", "g_ani"),
                    (float(v) for v in vals), strict=True))


def torque_small_curvature(
    *, c1_per_um: float, c2_per_um: float, phi_rad: float, wavelength_um: float,
    length_um: float, beat_hz: float, c0_per_um: float = 0.0, drag: Drag = DEFAULT_DRAG,
    part: Part = "total",
) -> float:
    """Mean torque of the clamped small-curvature beat to third order (S13 + S15 corrected).

    See :func:`small_curvature_coefficients` for the expression. Unlike S13 it keeps the
    isotropic drag −ξ⊥ v, whose torque −ξ⊥ ∫⟨r × ∂t r⟩ ds does not average out (its
    force does), and it includes the C0 C2² term that S15 leaves out.

    Parameters
    ----------
    c1_per_um, c2_per_um, c0_per_um : float, 1/µm
    phi_rad : float, rad
    wavelength_um, length_um : float, µm
    beat_hz : float, Hz
    drag : Drag
    part : {"total", "isotropic", "anisotropic"}
        Return one part only (the isotropic and anisotropic parts add to the total).

    Returns
    -------
    float, nN·µm
    """
    lam = _positive("wavelength_um", wavelength_um)
    length = _positive("length_um", length_um)
    w = TWO_PI * _positive("beat_hz", beat_hz)
    c1, c2, c0 = (_finite(n, v) for n, v in (("c1_per_um", c1_per_um),
                                             ("c2_per_um", c2_per_um),
                                             ("c0_per_um", c0_per_um)))
    phi = _finite("phi_rad", phi_rad)
    g = small_curvature_coefficients(TWO_PI * length / lam)
    cp, sp_ = np.cos(phi), np.sin(phi)
    iso = drag.xi_perp * (c1**2 * c2 * (g["a_iso"] * cp + g["b_iso"] * sp_)
                          + c0 * (c1**2 + 2 * c2**2) * g["g_iso"])
    ani = drag.delta_xi * (c1**2 * c2 * (g["a_ani"] * cp + g["b_ani"] * sp_)
                           + c0 * (c1**2 + 2 * c2**2) * g["g_ani"])
    scale = w * length**6
    if part == "total":
        return float(scale * (iso + ani))
    if part == "isotropic":
        return float(scale * iso)
    if part == "anisotropic":
        return float(scale * ani)
    raise ParameterError(f"part must be 'total', 'isotropic' or 'anisotropic', got {part!r}")


def torque_mean_curvature(
    *, c0_per_um: float, c1_per_um: float, wavelength_um: float, length_um: float,
    beat_hz: float, c2_per_um: float = 0.0, drag: Drag = DEFAULT_DRAG,
) -> float:
    """S15 corrected, general kL: the part of the torque linear in C0.

    T0 = ω0 L⁶ C0 (C1² + 2 C2²) [ξ⊥ g_iso(q) + (ξ⊥ − ξ∥) g_ani(q)]; at q = 2π
    T0 = ω0 C0 (C1² + 2C2²) [−ξ⊥ (q³ + 30q)/6 + (ξ⊥ − ξ∥)(30q − 3q³)/4] / k⁶.

    Returns
    -------
    float, nN·µm
    """
    return torque_small_curvature(c1_per_um=c1_per_um, c2_per_um=c2_per_um, phi_rad=0.0,
                                  wavelength_um=wavelength_um, length_um=length_um,
                                  beat_hz=beat_hz, c0_per_um=c0_per_um, drag=drag) - \
        torque_small_curvature(c1_per_um=c1_per_um, c2_per_um=c2_per_um, phi_rad=0.0,
                               wavelength_um=wavelength_um, length_um=length_um,
                               beat_hz=beat_hz, c0_per_um=0.0, drag=drag)


def rotation_small_curvature_hz(
    *, c1_per_um: float, c2_per_um: float, phi_rad: float, wavelength_um: float,
    length_um: float, beat_hz: float, c0_per_um: float = 0.0, drag: Drag = DEFAULT_DRAG,
) -> float:
    """Ω = 3T/(ξ⊥L³) of :func:`torque_small_curvature`, Hz (eq. 4 corrected, general λ)."""
    t = torque_small_curvature(c1_per_um=c1_per_um, c2_per_um=c2_per_um, phi_rad=phi_rad,
                               wavelength_um=wavelength_um, length_um=length_um,
                               beat_hz=beat_hz, c0_per_um=c0_per_um, drag=drag)
    return 3.0 * t / (drag.xi_perp * length_um**3) / TWO_PI


def torque_small_curvature_lambda_eq_L(
    *, c1_per_um: float, c2_per_um: float, phi_rad: float, length_um: float, beat_hz: float,
    c0_per_um: float = 0.0, drag: Drag = DEFAULT_DRAG,
) -> float:
    """S14 (and S15) corrected: the third-order torque at λ = L (q = 2π, k = 2π/L).

    T = ω0 C1² C2 /(48 k⁶) {[ξ⊥(8q³ − 30q) + (ξ⊥−ξ∥)(8q³ + 150q)] cos φ − 18 q² ξ∥ sin φ}
      + ω0 C0 (C1² + 2C2²)/k⁶ [−ξ⊥ (q³ + 30q)/6 + (ξ⊥ − ξ∥)(30q − 3q³)/4]

    Returns
    -------
    float, nN·µm
    """
    length = _positive("length_um", length_um)
    w = TWO_PI * _positive("beat_hz", beat_hz)
    q = TWO_PI
    k6 = (TWO_PI / length) ** 6
    xp, dx, xa = drag.xi_perp, drag.delta_xi, drag.xi_par
    t21 = ((xp * (8 * q**3 - 30 * q) + dx * (8 * q**3 + 150 * q)) * np.cos(phi_rad)
           - 18 * q**2 * xa * np.sin(phi_rad)) / 48.0
    t0 = -xp * (q**3 + 30 * q) / 6.0 + dx * (30 * q - 3 * q**3) / 4.0
    return float(w / k6 * (c1_per_um**2 * c2_per_um * t21
                           + c0_per_um * (c1_per_um**2 + 2 * c2_per_um**2) * t0))


def rotation_small_curvature_lambda_eq_L_hz(
    *, c1_per_um: float, c2_per_um: float, phi_rad: float, length_um: float, beat_hz: float,
    c0_per_um: float = 0.0, drag: Drag = DEFAULT_DRAG,
) -> float:
    """Eq. 4 corrected (λ = L), Ω in Hz. With ζ = (ξ⊥ − ξ∥)/ξ⊥ and q = 2π::

        Ω/ω0 = L³ C1² C2 /(16 q⁶) {[(8q³ − 30q) + ζ(8q³ + 150q)] cos φ − 18q²(1 − ζ) sin φ}
             + 3 L³ C0 (C1² + 2C2²)/q⁶ [−(q³ + 30q)/6 + ζ (30q − 3q³)/4]
    """
    t = torque_small_curvature_lambda_eq_L(c1_per_um=c1_per_um, c2_per_um=c2_per_um,
                                           phi_rad=phi_rad, length_um=length_um,
                                           beat_hz=beat_hz, c0_per_um=c0_per_um, drag=drag)
    return 3.0 * t / (drag.xi_perp * length_um**3) / TWO_PI
