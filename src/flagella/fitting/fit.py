"""Model parameters fitted to a recording (Supplementary Notes, "Sperm model and
simulations": "the flagellar length, frequency, and wavelength are derived directly from
the flagellar waveform. Subsequently, the bending stiffness κ and the torque T1 are
adjusted to minimize the r.m.s. between the experimental and simulated principal modes.
A second fit adjusts T2 and ψ to the rotation velocity.").

Decisions
---------
* Stage 1 fits κ, T1, λ/L (the torque wave's wavelength need not equal the measured
  curvature wavelength, which only starts it) and the length beyond the tracked tip (up to
  ``max_tip_um``: the modes depend strongly on where the free end is, and a tracker loses
  the faint end piece) by Nelder–Mead on log κ, log T1, λ/L, ΔL. The
  objective is the relative r.m.s. distance of the first two modes after the best rotation
  or mirror within their plane (as the paper aligns modes of different cells), plus the
  squared relative error of the first-harmonic amplitude C1: normalised modes alone hardly
  depend on T1, the amplitude does.
* Stage 2 uses that Ω is linear in T2 and sinusoidal in ψ (Fig. 4c,d; Suppl. Fig. 7), and
  that C2/C1 grows with T2/T1: four simulations at ψ = 0, π/2, π, 3π/2 give
  Ω = T2 (a sin ψ + b cos ψ) + c and C2/C1 = g T2/T1. T2 is set by the measured C2/C1 and
  ψ by the measured Ω (of the two roots, the one whose φ is closer to the measured φ);
  one final simulation checks the result.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from flagella.analysis.pipeline import AnalysisResult
from flagella.errors import AnalysisError, ParameterError, SimulationError
from flagella.fitting.simulated import analyse_simulation

__all__ = ["FitResult", "fit_model", "mode_distance", "modes_on_range"]


def modes_on_range(kymograph: np.ndarray, s_um: np.ndarray, lo: float, hi: float):
    """First two principal modes of the kymograph columns with lo ≤ s ≤ hi.

    Principal modes depend on the arclength range they are computed over, so a simulated
    flagellum is compared over exactly the range the recording tracked.
    """
    keep = (s_um >= lo - 1e-9) & (s_um <= hi + 1e-9)
    c = kymograph[:, keep]
    _, vec = np.linalg.eigh(c.T @ c / len(c))
    return vec[:, ::-1][:, :2], s_um[keep]


def mode_distance(
    modes_a: np.ndarray, s_a: np.ndarray, modes_b: np.ndarray, s_b: np.ndarray
) -> float:
    """Relative r.m.s. distance of two mode pairs after the best rotation/mirror.

    Parameters
    ----------
    modes_a, modes_b : ndarray, shape (M_a, 2), (M_b, 2)
        Γ1, Γ2 sampled at ``s_a``, ``s_b`` (µm, same origin); ``modes_b`` is interpolated
        onto ``s_a`` where the two overlap.
    """
    lo, hi = max(s_a[0], s_b[0]), min(s_a[-1], s_b[-1])
    keep = (s_a >= lo - 1e-9) & (s_a <= hi + 1e-9)
    if keep.sum() < 4:
        raise AnalysisError("the experimental and simulated flagella share < 4 points")
    a = modes_a[keep]
    b = np.stack([np.interp(s_a[keep], s_b, modes_b[:, k]) for k in range(2)], axis=1)
    a = a / np.linalg.norm(a)
    b = b / np.linalg.norm(b)
    u, _, vt = np.linalg.svd(b.T @ a)
    b = b @ (u @ vt)
    return float(np.linalg.norm(b - a) / np.linalg.norm(a))


@dataclass
class FitResult:
    """Fitted filament parameters and how well they reproduce the recording.

    Attributes
    ----------
    params : FilamentParams
        Fitted κ, T1, λ/L, T2, ψ (and the fixed beat_hz, length_um, drag).
    start_um : float
        Arclength of the first tracked point from the tether, µm.
    targets : dict
        Measured values the fit aimed at.
    achieved : dict
        The same quantities in the final simulation.
    stage1 : dict
        Objective, mode distance, evaluations, wall time.
    stage2 : dict
        Coefficients a, b, c (Hz per nN·µm), g, and the chosen root.
    final_analysis : AnalysisResult
        Analysis of the final simulation.
    warnings : list of str
    """

    params: object
    start_um: float
    targets: dict
    achieved: dict
    stage1: dict
    stage2: dict
    final_analysis: AnalysisResult = field(repr=False)
    warnings: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """JSON-ready summary (fit.json)."""
        return {"params": self.params.to_dict(), "start_um": self.start_um,
                "targets": self.targets, "achieved": self.achieved, "stage1": self.stage1,
                "stage2": self.stage2, "warnings": self.warnings}


def _targets(exp: AnalysisResult) -> dict:
    s = exp.summary
    t = {
        "beat_hz": s["fundamental_hz"],
        "wavelength_um": s["wavelength_um"],
        "flagellum_length_um": s["flagellum_length_um"],
        "c1_per_um": s["first_harmonic_amplitude_per_um"],
        "c2_over_c1": s["second_harmonic"]["amplitude_per_um"]
        / s["first_harmonic_amplitude_per_um"],
        "phi_rad": s["second_harmonic"]["phase_rad"],
        "s0_um": exp.reference_s0_um,
        "rotation_hz": (s["rotation_hz"] or {}).get("mean"),
    }
    if not t["wavelength_um"]:
        raise AnalysisError("the recording has no measurable wavelength; cannot fit")
    return t


def _start_um(exp: AnalysisResult, start_um: float | None) -> float:
    if start_um is not None:
        return float(start_um)
    if exp.tether_um is not None and exp.kymograph.points_um is not None:
        d = np.linalg.norm(exp.kymograph.points_um[:, 0] - exp.tether_um, axis=1)
        return float(np.median(d))
    return 7.2  # head + midpiece of the paper's model


def fit_model(
    exp: AnalysisResult,
    *,
    base=None,
    start_um: float | None = None,
    duration_s: float = 1.0,
    fit_rotation: bool = True,
    max_evaluations: int = 150,
    max_tip_um: float = 3.0,
    progress: Callable[[str], None] | None = None,
) -> FitResult:
    """Fit κ, T1, λ/L to the modes and C1, then T2, ψ to C2/C1 and Ω.

    Parameters
    ----------
    exp : AnalysisResult
        Analysis of the recording.
    base : FilamentParams, optional
        Starting point and fixed parameters (drag, bonds); default the paper's Fig. 4a.
    start_um : float, optional
        Arclength from the tether to the first tracked point, µm (default: measured from
        the tether and the midlines; 7.2 µm for kymographs).
    duration_s : float
        Simulated time per evaluation, s (after a 0.1-s start-up).
    fit_rotation : bool
        Run stage 2 (needs a measured rotation).
    max_evaluations : int
        Simulations allowed in stage 1.
    max_tip_um : float
        The filament may extend up to this much beyond the tracked tip, µm (tracking loses
        the faint end piece; the fit finds how much).
    progress : callable, optional
        Called with a short message per stage.
    """
    from flagella.simulation.params import FilamentParams

    say = progress or (lambda m: None)
    tgt = _targets(exp)
    start = _start_um(exp, start_um)
    base = base or FilamentParams()
    length = start + tgt["flagellum_length_um"]
    if start >= length or not math.isfinite(length):
        raise ParameterError(f"start_um={start} is not inside the flagellum")
    inactive = min(base.inactive_um, 0.5 * length)
    ratio = base.T2 / base.T1 if base.T1 else 0.15
    p0 = base.replace(beat_hz=tgt["beat_hz"], length_um=length, inactive_um=inactive,
                      wavelength_over_length=min(max(tgt["wavelength_um"] / length, 0.3), 2.0))
    fps = exp.recording.fps
    g_exp = exp.modes.modes[:, :2]
    s_exp = exp.kymograph.s_um
    warnings: list[str] = []

    def run(p):
        return analyse_simulation(p, start_um=start, duration_s=duration_s, fps=fps,
                                  analysis=exp.params)

    def sim_modes(a: AnalysisResult):
        return modes_on_range(a.kymograph.curvature_per_um, a.kymograph.s_um, s_exp[0],
                              s_exp[-1])

    def c1_at(a: AnalysisResult) -> float:
        sp = a.spectrograms[min(a.spectrograms, key=lambda s0: abs(s0 - tgt["s0_um"]))]
        return float(np.median(sp.c1))

    n_eval = [0]

    def params_of(z: np.ndarray):
        kappa, t1, lam, ext = math.exp(z[0]), math.exp(z[1]), float(z[2]), float(z[3])
        return p0.replace(kappa=kappa, T1=t1, T2=ratio * t1, wavelength_over_length=lam,
                          length_um=length + ext)

    def objective(z: np.ndarray) -> float:
        n_eval[0] += 1
        if not (0.3 <= z[2] <= 2.0 and 0.0 <= z[3] <= max_tip_um):
            return 1e3 + abs(z[2]) + abs(z[3])
        try:
            p = params_of(z)
            a, _ = run(p)
            d = mode_distance(g_exp, s_exp, *sim_modes(a))
            return d**2 + (c1_at(a) / tgt["c1_per_um"] - 1) ** 2
        except (SimulationError, AnalysisError, ParameterError):
            return 1e3

    say("stage 1: κ, T1, λ/L against the modes and C1")
    t0 = time.perf_counter()
    z0 = np.array([math.log(p0.kappa), math.log(p0.T1), p0.wavelength_over_length,
                   0.5 * max_tip_um])
    simplex = z0 + np.array([[0, 0, 0, 0], [0.4, 0, 0, 0], [0, 0.4, 0, 0], [0, 0, 0.1, 0],
                             [0, 0, 0, 0.4 * max_tip_um]])
    opt = minimize(objective, z0, method="Nelder-Mead",
                   options={"maxfev": max_evaluations, "xatol": 1e-3, "fatol": 1e-5,
                            "initial_simplex": simplex})
    p1 = params_of(opt.x)
    t1 = p1.T1
    a1, _ = run(p1)
    stage1 = {"objective": float(opt.fun), "evaluations": n_eval[0],
              "mode_distance": mode_distance(g_exp, s_exp, *sim_modes(a1)),
              "wall_time_s": time.perf_counter() - t0}

    stage2: dict = {}
    final_p = p1
    if fit_rotation and tgt["rotation_hz"] is not None:
        say("stage 2: T2, ψ against C2/C1 and Ω")
        t2ref = ratio * t1 if ratio else 0.15 * t1
        psis = np.array([0.0, 0.5 * np.pi, np.pi, 1.5 * np.pi])
        om, r21, ph = [], [], []
        for psi in psis:
            a, sim = run(p1.replace(T2=t2ref, psi=float(psi)))
            om.append(sim.observables.rotation_hz)
            sp = a.spectrograms[a.reference_s0_um]
            r21.append(float(np.median(sp.c2) / np.median(sp.c1)))
            ph.append(a.summary["second_harmonic"]["phase_rad"])
        om = np.array(om)
        design = np.column_stack([t2ref * np.sin(psis), t2ref * np.cos(psis), np.ones(4)])
        (ca, cb, cc), *_ = np.linalg.lstsq(design, om, rcond=None)
        g = float(np.mean(r21)) / (t2ref / t1)
        t2 = tgt["c2_over_c1"] / g * t1
        amp = math.hypot(ca, cb)
        delta = math.atan2(cb, ca)
        x = (tgt["rotation_hz"] - cc) / (t2 * amp) if amp > 0 else float("nan")
        if not abs(x) <= 1:
            warnings.append(
                f"the measured rotation {tgt['rotation_hz']:.3f} Hz is beyond what T2 = "
                f"{t2:.3f} nN·µm can give (|Ω| ≤ {abs(t2 * amp) + abs(cc):.3f} Hz); ψ set to "
                "the extreme")
            x = float(np.clip(x, -1, 1))
        roots = [math.asin(x) - delta, math.pi - math.asin(x) - delta]
        cands = []
        for psi in roots:
            p = p1.replace(T2=t2, psi=float(np.mod(psi, 2 * np.pi)))
            a, sim = run(p)
            dphi = abs(np.angle(np.exp(1j * (a.summary["second_harmonic"]["phase_rad"]
                                             - tgt["phi_rad"]))))
            cands.append((dphi, p, a, sim))
        cands.sort(key=lambda c: c[0])
        _, final_p, _, _ = cands[0]
        stage2 = {"a_hz_per_nNum": float(ca), "b_hz_per_nNum": float(cb), "c_hz": float(cc),
                  "g": g, "psi_roots_rad": [float(np.mod(r, 2 * np.pi)) for r in roots],
                  "phase_error_of_roots_rad": [float(c[0]) for c in cands]}
    say("final simulation")
    af, simf = run(final_p)
    sf = af.summary
    achieved = {
        "beat_hz": sf["fundamental_hz"], "wavelength_um": sf["wavelength_um"],
        "c1_per_um": c1_at(af),
        "c2_over_c1": sf["second_harmonic"]["amplitude_per_um"]
        / sf["first_harmonic_amplitude_per_um"],
        "phi_rad": sf["second_harmonic"]["phase_rad"],
        "rotation_hz": simf.observables.rotation_hz,
        "mode_distance": mode_distance(g_exp, s_exp, *sim_modes(af)),
    }
    return FitResult(params=final_p, start_um=start, targets=tgt, achieved=achieved,
                     stage1=stage1, stage2=stage2, final_analysis=af, warnings=warnings)
