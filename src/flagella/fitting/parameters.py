"""The fitted parameters: one list entry per parameter.

Each :class:`FitParameter` says how a number the optimiser moves maps onto
:class:`~flagella.simulation.params.FilamentParams`, its bounds, its finite-difference
step and its stage (1: the waveform shape against the modes and C1; 2: adds the second
harmonic and the rotation). :data:`DEFAULT_PARAMETERS` is what ``flagella fit`` fits;
:data:`OPTIONAL_PARAMETERS` are switched on by name (``fit_model(also=...)``, ``flagella
fit --also NAME``).

The second harmonic's own wavelength (:data:`K2_NAME`) is fitted by default whenever the
recording's φ(s) is measured (issue 14); the model extensions of :data:`EXTENSIONS` (static
moment, junction angle, amplitude ramps) are chosen by an information criterion
(:mod:`~flagella.fitting.selection`), never by hand.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from flagella.errors import ParameterError

__all__ = ["FitParameter", "DEFAULT_NAMES", "OPTIONAL_PARAMETERS", "ALL_PARAMETERS",
           "EXTENSIONS", "K2_NAME", "select_parameters", "apply_values"]


@dataclass(frozen=True)
class FitParameter:
    """One fitted parameter.

    Attributes
    ----------
    name : str
        Key in fit.json (a FilamentParams field, or ``tip_um``, ``T1_over_kappa``,
        ``T2_over_T1``).
    unit : str
    log : bool
        Optimised in log (positive parameters spanning decades).
    lower, upper : float
        Bounds in natural units.
    step : float
        Finite-difference step in optimiser units (log or natural).
    stage : int
        1 or 2.
    periodic : bool
        An angle (reported modulo 2π, not bounded).
    """

    name: str
    unit: str
    log: bool
    lower: float
    upper: float
    step: float
    stage: int
    periodic: bool = False
    description: str = ""

    def to_z(self, value: float) -> float:
        """Natural units → optimiser units."""
        return math.log(value) if self.log else float(value)

    def from_z(self, z: float) -> float:
        """Optimiser units → natural units."""
        return math.exp(z) if self.log else float(z)

    def z_bounds(self) -> tuple[float, float]:
        """Bounds in optimiser units (±inf for an angle)."""
        if self.periodic:
            return -math.inf, math.inf
        return self.to_z(self.lower), self.to_z(self.upper)


ALL_PARAMETERS: dict[str, FitParameter] = {p.name: p for p in (
    FitParameter("kappa", "nN·µm²", True, 0.05, 50.0, 0.05, 1, description="bending rigidity κ"),
    FitParameter("T1_over_kappa", "1/µm", True, 0.005, 5.0, 0.05, 1,
                 description="T1/κ, the curvature the active torque imposes (the data fix "
                             "it far better than T1 or κ alone; T1 is reported from it)"),
    FitParameter("wavelength_over_length", "1", False, 0.3, 2.0, 0.02, 1,
                 description="λ/L of the torque wave"),
    FitParameter("tip_um", "µm", False, 0.0, 3.0, 0.2, 1,
                 description="filament length beyond the tracked tip"),
    FitParameter("inactive_um", "µm", False, 1.0, 15.0, 0.3, 1,
                 description="passive head/midpiece length"),
    FitParameter("T2_over_T1", "1", False, 0.0, 1.5, 0.02, 2,
                 description="second-harmonic torque T2/T1"),
    FitParameter("psi", "rad", False, -math.inf, math.inf, 0.1, 2, periodic=True,
                 description="second-harmonic phase ψ"),
    FitParameter("head_drag_ratio", "1", True, 0.1, 100.0, 0.2, 2,
                 description="extra drag of the head bead (free swimming only)"),
    FitParameter("second_harmonic_wavelength_um", "µm", True, 5.0, 500.0, 0.05, 2,
                 description="wavelength 2π/k2 of the second-harmonic torque (issue 9)"),
    FitParameter("T0_over_kappa", "1/µm", False, -0.2, 0.2, 0.002, 2,
                 description="static active moment over κ: the intrinsic curvature of the "
                             "slow part (T0 is reported from it)"),
    FitParameter("junction_angle_rad", "rad", False, -1.2, 1.2, 0.02, 2,
                 description="intrinsic angle between head/midpiece and flagellum"),
    FitParameter("T1_ramp", "1", False, -0.95, 0.95, 0.05, 2,
                 description="linear ramp of T1(s) along the active part (T1 its mean)"),
    FitParameter("T2_ramp", "1", False, -0.95, 0.95, 0.05, 2,
                 description="linear ramp of T2(s) along the active part (T2 its mean)"),
    FitParameter("static_curvature_scale", "1", False, -1.0, 2.0, 0.05, 2,
                 description="factor on the intrinsic-curvature profile taken from the "
                             "recording's mean curvature C0(s) (the cell's mean shape)"),
)}

#: The model extensions the information criterion chooses among (fit.json
#: ``model_selection``): name → the parameters it adds.
EXTENSIONS: dict[str, tuple[str, ...]] = {
    "static torque": ("T0_over_kappa",),
    "junction angle": ("junction_angle_rad",),
    "amplitude ramps": ("T1_ramp", "T2_ramp"),
    "mean shape": ("static_curvature_scale",),
}

#: Fitted by default whenever the recording's φ(s) is measured (C2 above its noise at
#: three or more arclengths): the second harmonic's own wavelength.
K2_NAME = "second_harmonic_wavelength_um"

#: Fitted by default, in this order.
DEFAULT_NAMES: tuple[str, ...] = ("kappa", "T1_over_kappa", "wavelength_over_length", "tip_um",
                                  "inactive_um", "T2_over_T1", "psi")

#: Switched on by name (the extensions are also chosen by the information criterion).
OPTIONAL_PARAMETERS: dict[str, FitParameter] = {
    k: v for k, v in ALL_PARAMETERS.items() if k not in DEFAULT_NAMES}


def select_parameters(also=(), *, max_tip_um: float = 3.0,
                      fit_rotation: bool = True) -> list[FitParameter]:
    """The default parameters plus ``also`` (names of :data:`OPTIONAL_PARAMETERS`).

    Raises
    ------
    ParameterError
        An unknown name, or a parameter the simulation's FilamentParams does not have yet.
    """
    from flagella.simulation.params import FilamentParams

    have = {f.name for f in fields(FilamentParams)} | {"tip_um", "T2_over_T1",
                                                        "T1_over_kappa", "T0_over_kappa"}
    out = []
    for name in (*DEFAULT_NAMES, *also):
        if name not in ALL_PARAMETERS:
            raise ParameterError(f"--also {name}: not a fit parameter; choose from "
                                 f"{', '.join(OPTIONAL_PARAMETERS)}")
        if name not in have:
            raise ParameterError(f"--also {name}: this simulation has no FilamentParams field "
                                 f"{name!r} yet")
        p = ALL_PARAMETERS[name]
        if name == "tip_um":
            p = FitParameter(p.name, p.unit, p.log, p.lower, max(max_tip_um, 1e-6), p.step,
                             p.stage, description=p.description)
        if p not in out and (fit_rotation or p.stage == 1 or name in also
                             or name in ("T2_over_T1", "psi")):
            out.append(p)
    return out


def apply_values(base, values: dict, *, length0_um: float):
    """FilamentParams with the fitted ``values`` (natural units) applied.

    ``tip_um`` sets ``length_um = length0_um + tip_um``; ``T1_over_kappa`` sets T1 (after
    κ), then ``T2_over_T1`` sets T2 and ``T0_over_kappa`` T0; ψ is taken modulo 2π.
    """
    kw = {}
    for k, v in values.items():
        if k == "tip_um":
            kw["length_um"] = length0_um + v
        elif k in ("T2_over_T1", "T1_over_kappa", "T0_over_kappa"):
            continue
        elif k == "psi":
            kw["psi"] = float(v % (2 * math.pi))
        else:
            kw[k] = float(v)
    p = base.replace(**kw)
    if "T1_over_kappa" in values:
        p = p.replace(T1=float(values["T1_over_kappa"]) * p.kappa)
    if "T2_over_T1" in values:
        p = p.replace(T2=float(values["T2_over_T1"]) * p.T1)
    if "T0_over_kappa" in values:
        p = p.replace(T0=float(values["T0_over_kappa"]) * p.kappa)
    return p
