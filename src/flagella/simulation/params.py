"""Parameters of the active elastic filament and of a simulation run.

Two frozen dataclasses, both validated in ``__post_init__``:

* :class:`FilamentParams`: the physics (paper's Fig. 4a values as defaults). The field names
  are the names used everywhere: the Python API, ``--set name=value`` on the command line
  and the keys of a TOML configuration file.
* :class:`SimOptions`: how to integrate (which stepper, its resolution, what to measure).

Presets (``PRESETS``) collect the parameter sets of the paper's figures.

A TOML configuration holds :class:`FilamentParams` keys at the top level and, optionally,
an ``[options]`` table with :class:`SimOptions` keys::

    preset = "fig4a"        # optional: start from a preset
    T2 = 0.195              # nN µm
    psi = 1.0               # rad

    [options]
    integrator = "reference"
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any, Literal

import numpy as np

from flagella.errors import ParameterError

__all__ = [
    "FilamentParams",
    "SimOptions",
    "PRESETS",
    "preset",
    "load_config",
    "parse_set",
    "apply_overrides",
    "params_to_toml",
]

Integrator = Literal["fast", "reference"]
Discretisation = Literal["converged", "paper"]
#: FilamentParams fields that may be None (absent from TOML)
_OPTIONAL_PARAMS = ("head_drag_nNs_per_um", "second_harmonic_wavelength_um")
#: FilamentParams fields of the active-moment profile beyond eq. 5 (converged model only)
PROFILE_EXTENSIONS = ("T0", "junction_angle_rad", "T1_ramp", "T2_ramp")
Stepper = Literal["bdf2", "ros2"]
Backend = Literal["numba", "numpy"]
Hydrodynamics = Literal["rft", "stokeslet", "wall"]


def _finite(owner: str, name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(f"{owner}.{name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ParameterError(f"{owner}.{name} must be finite, got {value!r}")
    return v


@dataclass(frozen=True)
class FilamentParams:
    """Physical parameters of the tethered (or free) active filament.

    Defaults are the paper's Fig. 4a simulation (caption) and Supplementary Notes
    "Sperm model and simulations".

    Parameters
    ----------
    kappa : float, nN·µm²
        Bending rigidity κ (Fig. 4a: 1.9).
    T1 : float, nN·µm
        Amplitude of the first-harmonic active bending torque (eq. 5; Fig. 4a: 0.65).
    T2 : float, nN·µm
        Amplitude of the second-harmonic torque (Fig. 4a: 0.15 T1 = 0.0975).
    psi : float, rad
        Phase ψ of the second harmonic in eq. (5), ``+ψ`` as printed in the main text (eq. S17
        prints ``−ψ``; we follow eq. 5). Fig. 4a: 2.26.
    beat_hz : float, Hz
        Fundamental beat frequency f0, ω0 = 2π f0 (Fig. 4a: "ω0 = 30 Hz" read as f0 = 30 Hz).
    length_um : float, µm
        Filament length L, head (tether) to tip (Fig. 4a: 41).
    wavelength_over_length : float
        λ/L, with k = 2π/λ (Fig. 4a: 0.65).
    inactive_um : float, µm
        Length of the passive head/midpiece part at the tethered end (7.2).
    bond_um : float, µm
        Target bond length b (1.8). The number of bonds is ``round(L / b)`` and the actual
        rest length ``L / n_bonds`` so that the filament has exactly length L.
    bond_stiffness : float, nN/µm
        Harmonic bond stiffness k (10).
    drag_ratio : float
        ξ⊥/ξ∥ (1.81).
    xi_par : float, fN·s/µm²
        Tangential drag per length ξ∥ (0.69 fN·s/µm² = 6.9e-7 nN·s/µm²; converted inside).
        A bead carries drag ξ·b.
    bead_mass_pg : float, pg
        Bead mass used by the inertial reference integrator only (11 pg).
    tether_stiffness : float, nN/µm
        Stiffness of the harmonic potential holding bead 0 at the tether point (10, equal to
        the bond stiffness: stiff against the active forces, ~0.4 nN, and no new time scale
        for the inertial integrator). Unused for a free swimmer.
    head_drag_ratio : float
        Extra isotropic drag on bead 0 (the head), in units of a bead's perpendicular drag
        ξ⊥·b (10: a Stokes sphere of radius ≈ 1.6 µm in a medium whose viscosity is the one
        implied by ξ∥; see docs/simulation.md). Matters only for free swimming.
    psi_rate : float, rad/s
        Drift of the phase, ψ(t) = psi + psi_rate·t (0; Fig. 4e/Movie 2 steer with it).
    head_drag_nNs_per_um : float or None, nN·s/µm
        Isotropic drag of the head, a physical parameter independent of the resolution.
        None (default): the converged model uses ``head_drag_ratio·ξ⊥·1.8 µm`` (2.25e-5 for
        Fig. 4a, the paper's head); the paper discretisation keeps its
        ``head_drag_ratio·ξ⊥·b`` (which shrinks with b). A value is used as is by both.
    second_harmonic_wavelength_um : float or None, µm
        Wavelength 2π/k2 of the second harmonic, T2 sin(k2 s − 2ω0 t + ψ). None (default):
        the fundamental's wavelength (eq. 5 as printed).
    T0 : float, nN·µm
        Static active moment over the active part (s > ``inactive_um``), the slow part of
        the beat: alone it bends the filament to the intrinsic curvature T0/κ (1/µm).
        0 (default): eq. 5 as printed. Converged model only.
    junction_angle_rad : float, rad
        Intrinsic angle between the inactive head/midpiece and the active flagellum: a
        preferred kink at s = ``inactive_um`` (the joint moment κ·angle/Δ at the joint
        nearest it; the angle it imposes is resolution independent). 0 (default): none.
        Converged model only.
    T1_ramp, T2_ramp : float
        Linear ramps of the torque amplitudes along the active part: T_n(s) = T_n·(1 +
        ramp·(2 (s − s_a)/(L − s_a) − 1)), s_a = ``inactive_um``, so T_n is the mean over the
        active part and the amplitude grows from T_n(1 − ramp) at the junction to T_n(1 +
        ramp) at the tip; |ramp| <= 1. 0 (default): constant amplitudes (eq. 5). Converged
        model only.
    static_curvature_per_um : tuple of (float, float) or None
        An intrinsic-curvature profile along the filament: points (s µm from the tethered
        end, curvature 1/µm), increasing in s, linearly interpolated and 0 outside them; it
        adds the static joint moments κ·scale·c(s) over the active part (on top of ``T0``).
        The fit takes it from a recording's mean curvature C0(s) (a cell's mean shape may be
        an S-bend that a uniform T0 cannot make). None (default): none. Converged model only.
    static_curvature_scale : float
        Factor on ``static_curvature_per_um`` (1).
    """

    kappa: float = 1.9
    T1: float = 0.65
    T2: float = 0.0975
    psi: float = 2.26
    beat_hz: float = 30.0
    length_um: float = 41.0
    wavelength_over_length: float = 0.65
    inactive_um: float = 7.2
    bond_um: float = 1.8
    bond_stiffness: float = 10.0
    drag_ratio: float = 1.81
    xi_par: float = 0.69
    bead_mass_pg: float = 11.0
    tether_stiffness: float = 10.0
    head_drag_ratio: float = 10.0
    psi_rate: float = 0.0
    head_drag_nNs_per_um: float | None = None
    second_harmonic_wavelength_um: float | None = None
    T0: float = 0.0
    junction_angle_rad: float = 0.0
    T1_ramp: float = 0.0
    T2_ramp: float = 0.0
    static_curvature_per_um: tuple[tuple[float, float], ...] | None = None
    static_curvature_scale: float = 1.0

    def __post_init__(self) -> None:
        owner = "FilamentParams"
        object.__setattr__(self, "static_curvature_per_um",
                           _profile_points(owner, self.static_curvature_per_um))
        for f in fields(self):
            if f.name == "static_curvature_per_um":
                continue
            if f.name in _OPTIONAL_PARAMS and getattr(self, f.name) is None:
                continue
            object.__setattr__(self, f.name, _finite(owner, f.name, getattr(self, f.name)))
        positive = {
            "kappa": "bending rigidity (nN µm²)",
            "beat_hz": "beat frequency (Hz)",
            "length_um": "filament length (µm)",
            "wavelength_over_length": "wavelength λ/L",
            "bond_um": "bond length (µm)",
            "bond_stiffness": "bond stiffness (nN/µm)",
            "drag_ratio": "drag anisotropy ξ⊥/ξ∥",
            "xi_par": "tangential drag ξ∥ (fN s/µm²)",
            "bead_mass_pg": "bead mass (pg)",
            "tether_stiffness": "tether stiffness (nN/µm)",
        }
        for name, what in positive.items():
            v = getattr(self, name)
            if v <= 0:
                raise ParameterError(
                    f"{owner}.{name} ({what}) must be > 0, got {v}; use a positive value"
                )
        if self.inactive_um < 0:
            raise ParameterError(f"{owner}.inactive_um must be >= 0, got {self.inactive_um}")
        if self.inactive_um >= self.length_um:
            raise ParameterError(
                f"{owner}.inactive_um={self.inactive_um} µm reaches beyond the filament "
                f"(length_um={self.length_um} µm); the inactive head/midpiece must be shorter "
                "than the filament"
            )
        if self.head_drag_nNs_per_um is not None and self.head_drag_nNs_per_um < 0:
            raise ParameterError(
                f"{owner}.head_drag_nNs_per_um must be >= 0 (nN·s/µm), got "
                f"{self.head_drag_nNs_per_um}")
        if (self.second_harmonic_wavelength_um is not None
                and self.second_harmonic_wavelength_um <= 0):
            raise ParameterError(
                f"{owner}.second_harmonic_wavelength_um must be > 0 (µm) or None, got "
                f"{self.second_harmonic_wavelength_um}")
        for name in ("T1_ramp", "T2_ramp"):
            if abs(getattr(self, name)) > 1:
                raise ParameterError(
                    f"{owner}.{name} must lie in [-1, 1] (the amplitude at the junction and "
                    f"at the tip stays >= 0), got {getattr(self, name)}")
        if self.head_drag_ratio < 0:
            raise ParameterError(
                f"{owner}.head_drag_ratio must be >= 0, got {self.head_drag_ratio}"
            )
        if self.n_bonds < 2:
            raise ParameterError(
                f"{owner}: length_um={self.length_um} with bond_um={self.bond_um} gives "
                f"{self.n_bonds} bond(s); at least 2 are needed (a bending joint). Use a "
                "shorter bond_um or a longer filament"
            )

    # ----------------------------------------------------------------- derived quantities
    @property
    def n_bonds(self) -> int:
        """Number of bonds, ``round(L / b)`` (at least 1)."""
        return max(1, int(round(self.length_um / self.bond_um)))

    @property
    def n_beads(self) -> int:
        """Number of beads N = n_bonds + 1 (24 for the defaults)."""
        return self.n_bonds + 1

    @property
    def rest_bond_um(self) -> float:
        """Actual rest bond length L / n_bonds in µm (1.783 for the defaults)."""
        return self.length_um / self.n_bonds

    @property
    def wavelength_um(self) -> float:
        """λ in µm."""
        return self.wavelength_over_length * self.length_um

    @property
    def xi_par_nN(self) -> float:
        """ξ∥ in nN·s/µm² (the input ``xi_par`` is in fN·s/µm²)."""
        return self.xi_par * 1e-6

    @property
    def xi_perp_nN(self) -> float:
        """ξ⊥ = drag_ratio·ξ∥ in nN·s/µm²."""
        return self.drag_ratio * self.xi_par_nN

    @property
    def bead_mass(self) -> float:
        """Bead mass in nN·s²/µm (1 pg = 1e-12 nN·s²/µm)."""
        return self.bead_mass_pg * 1e-12

    @property
    def period_s(self) -> float:
        """Beat period 1/f0 in s."""
        return 1.0 / self.beat_hz

    @property
    def torque_ratio(self) -> float:
        """T* = T2/T1 (NaN when T1 = 0)."""
        return self.T2 / self.T1 if self.T1 != 0 else math.nan

    def replace(self, **changes: Any) -> FilamentParams:
        """Return a validated copy with some fields changed."""
        return replace(self, **changes)

    def mirrored(self) -> FilamentParams:
        """The mirror-image beat (y → −y): both torque amplitudes change sign."""
        return replace(self, T1=-self.T1, T2=-self.T2)

    @property
    def has_profile_extensions(self) -> bool:
        """True when a static moment, a junction angle, an amplitude ramp or a static
        curvature profile is set (the converged model's active-moment profile; the paper's
        bead chain has none)."""
        return (any(getattr(self, n) != 0.0 for n in PROFILE_EXTENSIONS)
                or self.has_static_curvature)

    @property
    def has_static_curvature(self) -> bool:
        """True when ``static_curvature_per_um`` is set with a non-zero scale."""
        return bool(self.static_curvature_per_um) and self.static_curvature_scale != 0.0

    def to_dict(self) -> dict[str, float | None]:
        """Plain dict of the fields (for JSON/TOML; the optional ones may be None)."""
        return asdict(self)


@dataclass(frozen=True)
class SimOptions:
    """How a simulation is integrated and measured.

    Parameters
    ----------
    discretisation : {"converged", "paper"}
        ``"converged"`` (default): the inextensible filament in tangent-angle coordinates
        (:mod:`flagella.simulation.converged`), resolution chosen for Ω and ⟨C⟩ within 1 %
        of the continuum limit. ``"paper"``: the Supplementary Notes' bead chain (b = 1.8 µm,
        bonds 10 nN/µm), exactly as before; ``integrator``, ``fast_stepper``, the Newton
        and reference-step options apply to it only.
    n_segments : int or None
        Converged model: number of segments (None: automatic, or ``round(L/bond_um)`` when
        ``bond_um`` differs from 1.8; see :func:`flagella.simulation.converged.n_segments_for`).
    error_estimate : bool
        Converged model: also run a companion with half the segments and report the
        Richardson estimate of the discretisation error in the summary (True).
    integrator : {"fast", "reference"}
        ``"fast"``: overdamped (massless) limit, ROS2 linearly implicit (W-method) step with
        the banded analytic Jacobian of the elastic forces. ``"reference"``: the paper's
        scheme, adaptive-step velocity-Verlet with bead mass ``bead_mass_pg``.
    backend : {"numba", "numpy"}
        Compiled kernels, or the plain NumPy transcription that defines the answer.
    fast_stepper : {"bdf2", "ros2"}
        Fast integrator's step: ``"bdf2"`` (default) fully implicit BDF2 solved by simplified
        Newton; ``"ros2"`` the linearly implicit ROS2 W-method (needs ~10× more steps for the
        same accuracy here, see docs/simulation.md).
    steps_per_beat : int or None
        Fixed steps per beat period. None (default): 200 for the paper's fast integrator,
        120 for the converged model's SBDF4 (see :meth:`steps_for`).
    newton_tol_um : float, µm
        BDF2: Newton converged when the residual, in displacement units, is below this.
    newton_max : int
        BDF2: Newton iterations allowed per step.
    max_step_s : float or None, s
        Reference integrator: largest step. ``None``: 0.9 × the velocity-Verlet stability
        limit 2/ω_max of the bead-spring chain (ω_max from the Hessian at rest).
    displacement_tol_um : float, µm
        Reference integrator: adaptive step so that no bead moves more than this per step.
    transient_beats : int
        Beats discarded before observables are averaged (3).
    ramp_beats : float
        The active torques are switched on smoothly over this many beats (1; must not exceed
        ``transient_beats``). A sudden switch-on from the straight start makes the tip snap
        to its preferred angle within microseconds.
    samples_per_beat : int
        Uniform samples per beat used for mean curvature and free-swimming paths (64).
    max_strain : float
        A bond stretched or compressed by more than this fraction stops the run with a
        :class:`~flagella.errors.SimulationError` (0.5).
    hydrodynamics : {"rft", "stokeslet", "wall"}
        Converged model's drag: resistive-force theory (default, as before), regularised
        Stokeslets in free space, or with a no-slip wall ``height_um`` below the beat plane
        (:mod:`flagella.simulation.nonlocal_run`, docs/hydrodynamics.md).
    height_um : float, µm
        Height of the beat plane above the wall for ``hydrodynamics="wall"`` (2.0).
    filament_radius_um : float, µm
        Flagellar radius a of the nonlocal drag (0.2; regularisation ε = a·e^{1/2}).
    """

    discretisation: Discretisation = "converged"
    n_segments: int | None = None
    error_estimate: bool = True
    integrator: Integrator = "fast"
    backend: Backend = "numba"
    fast_stepper: Stepper = "bdf2"
    steps_per_beat: int | None = None
    newton_tol_um: float = 1e-5
    newton_max: int = 8
    max_step_s: float | None = None
    displacement_tol_um: float = 0.005
    transient_beats: int = 3
    ramp_beats: float = 1.0
    samples_per_beat: int = 64
    max_strain: float = 0.5
    hydrodynamics: Hydrodynamics = "rft"
    height_um: float = 2.0
    filament_radius_um: float = 0.2

    def __post_init__(self) -> None:
        owner = "SimOptions"
        if self.hydrodynamics not in ("rft", "stokeslet", "wall"):
            raise ParameterError(
                f"{owner}.hydrodynamics must be 'rft', 'stokeslet' or 'wall', got "
                f"{self.hydrodynamics!r}")
        if self.hydrodynamics != "rft" and self.discretisation != "converged":
            raise ParameterError(
                f"{owner}: hydrodynamics={self.hydrodynamics!r} needs the converged model "
                "(discretisation='converged'); the paper's bead chain has RFT drag only")
        for name in ("height_um", "filament_radius_um"):
            v = _finite(owner, name, getattr(self, name))
            if v <= 0:
                raise ParameterError(f"{owner}.{name} must be > 0 (µm), got {v}")
            object.__setattr__(self, name, v)
        if self.hydrodynamics == "wall" and self.height_um <= 2 * self.filament_radius_um:
            raise ParameterError(
                f"{owner}.height_um={self.height_um} µm: the beat plane must lie more than a "
                f"flagellar diameter ({2 * self.filament_radius_um} µm) above the wall")
        if self.discretisation not in ("converged", "paper"):
            raise ParameterError(
                f"{owner}.discretisation must be 'converged' or 'paper', got "
                f"{self.discretisation!r}")
        if self.n_segments is not None:
            v = self.n_segments
            if isinstance(v, bool) or not isinstance(v, int | float) or v != int(v) or v < 2:
                raise ParameterError(
                    f"{owner}.n_segments must be an integer >= 2 or None, got {v!r}")
            object.__setattr__(self, "n_segments", int(v))
        if not isinstance(self.error_estimate, bool):
            raise ParameterError(
                f"{owner}.error_estimate must be true or false, got {self.error_estimate!r}")
        if self.integrator not in ("fast", "reference"):
            raise ParameterError(
                f"{owner}.integrator must be 'fast' or 'reference', got {self.integrator!r}"
            )
        if self.integrator == "reference" and self.discretisation == "converged":
            raise ParameterError(
                f"{owner}: integrator='reference' (velocity-Verlet with bead mass) belongs to "
                "the paper's bead chain; add discretisation='paper' (--discretisation paper), "
                "the converged model has its own step"
            )
        if self.fast_stepper not in ("bdf2", "ros2"):
            raise ParameterError(
                f"{owner}.fast_stepper must be 'bdf2' or 'ros2', got {self.fast_stepper!r}"
            )
        if self.backend not in ("numba", "numpy"):
            raise ParameterError(
                f"{owner}.backend must be 'numba' or 'numpy', got {self.backend!r}"
            )
        for name, lo in (("steps_per_beat", 20), ("samples_per_beat", 4), ("transient_beats", 0),
                         ("newton_max", 1)):
            v = getattr(self, name)
            if name == "steps_per_beat" and v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, int | float) or v != int(v):
                raise ParameterError(f"{owner}.{name} must be an integer, got {v!r}")
            object.__setattr__(self, name, int(v))
            if int(v) < lo:
                extra = (
                    "; fewer steps per beat make the linearly implicit step inaccurate and "
                    "let bonds overstretch (the step would be unreliable)"
                    if name == "steps_per_beat" else ""
                )
                raise ParameterError(f"{owner}.{name} must be >= {lo}, got {v}{extra}")
        if self.max_step_s is not None:
            v = _finite(owner, "max_step_s", self.max_step_s)
            if v <= 0:
                raise ParameterError(f"{owner}.max_step_s must be > 0, got {v}")
            object.__setattr__(self, "max_step_s", v)
        ramp = _finite(owner, "ramp_beats", self.ramp_beats)
        if ramp < 0 or ramp > self.transient_beats:
            raise ParameterError(
                f"{owner}.ramp_beats={ramp} must lie in [0, transient_beats="
                f"{self.transient_beats}] so that the averaged beats are fully driven"
            )
        object.__setattr__(self, "ramp_beats", ramp)
        for name in ("displacement_tol_um", "max_strain", "newton_tol_um"):
            v = _finite(owner, name, getattr(self, name))
            if v <= 0:
                raise ParameterError(f"{owner}.{name} must be > 0, got {v}")
            object.__setattr__(self, name, v)

    def steps_for(self, discretisation: str) -> int:
        """Steps per beat used by ``discretisation`` ("paper": 200, "converged": 120 unless
        ``steps_per_beat`` is given)."""
        if self.steps_per_beat is not None:
            return int(self.steps_per_beat)
        return DEFAULT_STEPS_PER_BEAT[discretisation]

    def replace(self, **changes: Any) -> SimOptions:
        """Return a validated copy with some fields changed."""
        return replace(self, **changes)


#: default steps per beat of each discretisation (docs/simulation.md, "Converged model")
DEFAULT_STEPS_PER_BEAT = {"paper": 200, "converged": 120}

_T1_4A = 0.65
_T1_S7 = 1.38

#: Parameter sets of the paper's figures (values as changes to :class:`FilamentParams`).
PRESETS: dict[str, dict[str, float]] = {
    # Fig. 4a caption
    "fig4a": dict(kappa=1.9, T1=_T1_4A, T2=0.15 * _T1_4A, psi=2.26, beat_hz=30.0,
                  length_um=41.0, wavelength_over_length=0.65),
    # Fig. 4b: the same cell with a stronger second harmonic, T2 = 0.3 T1
    "fig4b": dict(kappa=1.9, T1=_T1_4A, T2=0.3 * _T1_4A, psi=2.26, beat_hz=30.0,
                  length_um=41.0, wavelength_over_length=0.65),
    # Suppl. Fig. 7 caption (T2 and psi are swept; T* = 0.15, psi = pi/2 as a single point)
    "suppfig7": dict(kappa=2.3, T1=_T1_S7, T2=0.15 * _T1_S7, psi=math.pi / 2, beat_hz=28.0,
                     length_um=41.0, wavelength_over_length=0.6),
}


def preset(name: str) -> FilamentParams:
    """The :class:`FilamentParams` of a named preset (see ``PRESETS``)."""
    if name not in PRESETS:
        raise ParameterError(
            f"unknown preset {name!r}; choose one of {', '.join(sorted(PRESETS))}"
        )
    return FilamentParams(**PRESETS[name])


def _profile_points(owner: str, pts) -> tuple[tuple[float, float], ...] | None:
    """``static_curvature_per_um`` as a tuple of finite (s, c) pairs, s increasing."""
    if pts is None:
        return None
    try:
        arr = np.asarray(pts, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{owner}.static_curvature_per_um must be (s µm, curvature "
                             f"1/µm) pairs, got {pts!r}") from None
    if arr.ndim != 2 or arr.shape[1] != 2 or len(arr) < 2:
        raise ParameterError(f"{owner}.static_curvature_per_um must be two or more (s µm, "
                             f"curvature 1/µm) pairs, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(np.diff(arr[:, 0]) <= 0):
        raise ParameterError(f"{owner}.static_curvature_per_um: the points must be finite "
                             "with s increasing")
    return tuple((float(s), float(c)) for s, c in arr)


_PARAM_NAMES = tuple(f.name for f in fields(FilamentParams))
_OPTION_NAMES = tuple(f.name for f in fields(SimOptions))


#: FilamentParams fields that are lists of (s µm, value) points (TOML arrays of pairs).
_PROFILE_PARAMS = ("static_curvature_per_um",)
#: Integer-valued fields (``--set`` refuses a fraction).
_INTEGER_FIELDS = ("steps_per_beat", "samples_per_beat", "transient_beats", "newton_max",
                   "n_segments")
#: ``--set`` examples of fields whose default is None.
_EXAMPLES = {"max_step_s": "1e-05", "n_segments": "40", "steps_per_beat": "120",
             "head_drag_nNs_per_um": "0.05", "second_harmonic_wavelength_um": "40",
             "static_curvature_per_um": "[[0, 0.02], [40, 0]]"}


def set_example(name: str) -> str:
    """A ``NAME=VALUE`` that ``--set`` accepts for ``name`` (its default, or a typical value
    where the default is None): the example the refusals show."""
    if name in _EXAMPLES:
        return f"{name}={_EXAMPLES[name]}"
    default = getattr(FilamentParams() if name in _PARAM_NAMES else SimOptions(), name)
    if isinstance(default, bool):
        return f"{name}={str(default).lower()}"
    return f"{name}={default}"


def _coerce_profile(name: str, text: str) -> Any:
    """A profile from ``--set``: a TOML array of [s, value] pairs, as in a config file."""
    t = text.strip()
    if t.lower() in ("none", "null"):
        return None
    try:
        value = tomllib.loads(f"v = {t}")["v"]
    except tomllib.TOMLDecodeError:
        value = None
    if not isinstance(value, list):
        raise ParameterError(
            f"--set {name}={text!r}: {name} needs (s µm, curvature 1/µm) points as a TOML "
            f"array, as in a config file, e.g. --set '{set_example(name)}' (quote it for "
            "the shell)")
    return value


def _coerce(name: str, text: str, target: type | None) -> Any:
    t = text.strip()
    if name in ("integrator", "backend", "fast_stepper", "discretisation", "hydrodynamics"):
        return t.strip("'\"")
    if name in _PROFILE_PARAMS:
        return _coerce_profile(name, text)
    if t.lower() in ("none", "null") and name in ("max_step_s", "n_segments", "steps_per_beat",
                                                   *_OPTIONAL_PARAMS):
        return None
    if name == "error_estimate":
        if t.lower() in ("true", "1", "yes"):
            return True
        if t.lower() in ("false", "0", "no"):
            return False
        raise ParameterError(f"--set {name}={text!r}: {name} needs true or false (e.g. "
                             f"{name}=false)")
    kind = "an integer" if name in _INTEGER_FIELDS else "a number"
    try:
        v = float(t)
    except ValueError:
        raise ParameterError(
            f"--set {name}={text!r}: {name} needs {kind} (e.g. {set_example(name)})"
        ) from None
    if name in _INTEGER_FIELDS:
        if not math.isfinite(v) or v != int(v):
            raise ParameterError(f"--set {name}={text!r}: {name} needs an integer (e.g. "
                                 f"{set_example(name)})")
        return int(v)
    return v


def parse_set(items: list[str] | None) -> dict[str, Any]:
    """Parse ``["name=value", ...]`` from ``--set`` into a dict.

    Names are :class:`FilamentParams` or :class:`SimOptions` fields; anything else is a
    :class:`~flagella.errors.ParameterError` listing the valid names.
    """
    out: dict[str, Any] = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ParameterError(f"--set {item!r}: expected name=value (e.g. T2=0.1)")
        if name not in _PARAM_NAMES and name not in _OPTION_NAMES:
            raise ParameterError(
                f"--set {item!r}: unknown parameter {name!r}; valid names are "
                f"{', '.join(_PARAM_NAMES)} and options {', '.join(_OPTION_NAMES)}"
            )
        out[name] = _coerce(name, value, None)
    return out


def apply_overrides(
    params: FilamentParams, options: SimOptions, overrides: dict[str, Any]
) -> tuple[FilamentParams, SimOptions]:
    """Split ``overrides`` into parameter and option changes and apply them (validated)."""
    p = {k: v for k, v in overrides.items() if k in _PARAM_NAMES}
    o = {k: v for k, v in overrides.items() if k in _OPTION_NAMES}
    unknown = set(overrides) - set(p) - set(o)
    if unknown:
        raise ParameterError(
            f"unknown parameter(s) {', '.join(sorted(unknown))}; valid names are "
            f"{', '.join(_PARAM_NAMES)} and options {', '.join(_OPTION_NAMES)}"
        )
    return replace(params, **p), replace(options, **o)


def load_config(
    path: str | os.PathLike, *, params: FilamentParams | None = None,
    options: SimOptions | None = None,
) -> tuple[FilamentParams, SimOptions]:
    """Read a TOML configuration (see module docstring) on top of ``params``/``options``.

    Raises
    ------
    ParameterError
        Unknown keys (named, with the valid ones), wrong types, values out of range.
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ParameterError(f"config file {path}: no such file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ParameterError(f"config file {path}: not valid TOML ({exc})") from None
    base = params
    if "preset" in data:
        base = preset(str(data.pop("preset")))
    base = base or FilamentParams()
    opts = options or SimOptions()
    table = data.pop("options", {})
    if not isinstance(table, dict):
        raise ParameterError(f"config file {path}: 'options' must be a table ([options])")
    unknown = [k for k in data if k not in _PARAM_NAMES]
    unknown += [f"options.{k}" for k in table if k not in _OPTION_NAMES]
    if unknown:
        raise ParameterError(
            f"config file {path}: unknown key(s) {', '.join(unknown)}; valid top-level keys "
            f"are preset, {', '.join(_PARAM_NAMES)}; valid [options] keys are "
            f"{', '.join(_OPTION_NAMES)}"
        )
    try:
        return replace(base, **data), replace(opts, **table)
    except ParameterError as exc:
        raise ParameterError(f"config file {path}: {exc}") from None


def params_to_toml(params: FilamentParams, options: SimOptions | None = None) -> str:
    """TOML text that :func:`load_config` reads back to the same values."""
    lines = [f"{k} = {[list(map(float, pt)) for pt in v]!r}" if isinstance(v, tuple)
             else f"{k} = {float(v)!r}" for k, v in params.to_dict().items() if v is not None]
    if options is not None:
        lines.append("\n[options]")
        for k, v in asdict(options).items():
            if v is None:
                continue
            if isinstance(v, bool):
                lines.append(f"{k} = {'true' if v else 'false'}")
            else:
                lines.append(f"{k} = {v!r}" if not isinstance(v, str) else f'{k} = "{v}"')
    return "\n".join(lines) + "\n"
