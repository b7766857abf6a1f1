"""Fit the active-filament model to a recording: beat *and* rotation, with intervals.

Supplementary Notes, "Sperm model and simulations": "the flagellar length, frequency, and
wavelength are derived directly from the flagellar waveform. Subsequently, the bending
stiffness κ and the torque T1 are adjusted to minimize the r.m.s. between the experimental
and simulated principal modes. A second fit adjusts T2 and ψ to the rotation velocity."

Decisions (docs/fitting.md)
---------------------------
* **Targets** (:mod:`~flagella.fitting.targets`, the same estimator on recording and
  model): the first ``n_modes`` principal modes on the tracked range, C1(s), C2(s)/C1(s)
  and φ(s) at six arclengths, and the mean rotation Ω.
* **Weights**: residuals are whitened by the targets' covariance, measured by a block
  bootstrap over 1-s blocks of the recording, plus a model tolerance (floors: mode entries
  0.01, C1 2 %, C2/C1 0.02, φ 0.1 rad, Ω max(0.02 Hz, 5 %)), so χ² counts standard
  deviations.
* **Stage 1**: κ, T1, λ/L, the untracked tip, the inactive length (and optional list
  entries of stage 1)
  against the modes and C1(s). **Stage 2**, warm-started from stage 1 and from a
  four-run scan of ψ (Ω is sinusoidal in ψ, Fig. 4d): all parameters against every target
  including C2/C1(s), φ(s) and Ω. Both by Levenberg–Marquardt whose Jacobian and trial
  steps are batches of independent runs (:mod:`~flagella.fitting.optimize`), in parallel
  on Dask when a client is given.
* **Intervals**: 95 % = ±1.96 s.d. of the linearised (Gauss–Newton) covariance at the
  optimum, (JᵀJ)⁻¹ of the whitened Jacobian, scaled by χ²/dof when above 1 — i.e. the
  bootstrap over time blocks of the targets propagated to the parameters (delta method).
  Log-parameters get multiplicative intervals.
* **Identifiability**: pairs with |correlation| ≥ 0.9 are reported as determined only
  together, with the combination (a power-law product for log-parameters) that *is*
  determined and its interval.
* **Conflicts**: a target missed by more than 2 s.d. (r.m.s. over its components) is a
  conflict; for Ω the fit also says, by a constrained linear step checked with one run,
  which waveform targets Ω would need changed and by how much.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import cholesky, solve_triangular

from flagella.analysis.pipeline import AnalysisResult
from flagella.errors import AnalysisError, ParameterError
from flagella.fitting.evaluate import EvalSpec, evaluate_model
from flagella.fitting.optimize import jacobian, levenberg_marquardt
from flagella.fitting.parameters import FitParameter, apply_values, select_parameters
from flagella.fitting.targets import (
    WaveformTargets,
    align_modes,
    bootstrap_deviations,
    mode_distance_n,
    waveform_targets,
)

__all__ = ["FitResult", "fit_model", "mode_distance", "modes_on_range"]

#: Model tolerance added to the bootstrap variance (see the module docstring).
FLOORS = {"mode": 0.01, "mode3": 0.02, "c1": 0.02, "r21": 0.02, "phi": 0.1,
          "rotation_hz": 0.02, "rotation_rel": 0.05}
#: Correlation of the tolerance between the arclengths of one profile.
PROFILE_FLOOR_CORRELATION = 0.5
#: |correlation| from which two parameters count as determined only together.
PAIR_CORRELATION = 0.9


def modes_on_range(kymograph: np.ndarray, s_um: np.ndarray, lo: float, hi: float):
    """First two principal modes of the kymograph columns with lo ≤ s ≤ hi (µm)."""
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
    a = modes_a[keep, :2] / np.linalg.norm(modes_a[keep, :2], axis=0)
    b = align_modes(a, s_a[keep], modes_b[:, :2], s_b)
    return mode_distance_n(a, b, 2)


@dataclass
class FitResult:
    """Fitted filament parameters, how well they reproduce the recording, and how sure.

    Attributes
    ----------
    params : FilamentParams
        The fitted model.
    start_um : float
        Arclength of the first tracked point from the tether, µm.
    targets, achieved : dict
        Measured and fitted-model values: ``rotation_hz``, ``mode_distance`` (achieved),
        ``c1_per_um``, ``c2_over_c1``, ``phi_rad`` at the reference s0, the profiles.
    values : dict
        Fitted parameters in natural units (``tip_um``, ``T2_over_T1`` included).
    intervals : dict
        name → {"value", "low", "high", "unit", "sd_z", "log"}; and ``method``.
    identifiability : list of dict
        Pairs determined only together.
    conflicts : list of dict
        Targets the model cannot meet together, with by how much.
    rotation_budget : dict
        Torque balance on measured vs simulated shapes; which part carries the residual.
    stage1, stage2 : dict
    final : dict
        The evaluation of the fitted model (modes, profiles, midlines).
    warnings : list of str
    """

    params: object
    start_um: float
    targets: dict
    achieved: dict
    values: dict
    intervals: dict
    identifiability: list
    conflicts: list
    rotation_budget: dict
    stage1: dict
    stage2: dict
    final: dict = field(repr=False)
    measured: WaveformTargets = field(repr=False)
    warnings: list = field(default_factory=list)

    def to_dict(self) -> dict:
        """JSON-ready summary (fit.json)."""
        return {"params": self.params.to_dict(), "start_um": self.start_um,
                "values": self.values, "targets": self.targets, "achieved": self.achieved,
                "intervals": self.intervals, "identifiability": self.identifiability,
                "conflicts": self.conflicts, "rotation_budget": self.rotation_budget,
                "stage1": self.stage1, "stage2": self.stage2, "warnings": self.warnings}


def _start_um(exp: AnalysisResult, start_um: float | None) -> float:
    if start_um is not None:
        if not (math.isfinite(start_um) and start_um >= 0):
            raise ParameterError(f"--start-um must be a finite arclength >= 0 µm, got "
                                 f"{start_um}")
        return float(start_um)
    if exp.tether_um is not None and exp.kymograph.points_um is not None:
        d = np.linalg.norm(exp.kymograph.points_um[:, 0] - exp.tether_um, axis=1)
        return float(np.median(d))
    return 7.2  # head + midpiece of the paper's model


class _Runner:
    """Maps lists of FilamentParams to evaluations, on Dask when a client is given."""

    def __init__(self, spec: EvalSpec, client=None, bar=None):
        self.spec, self.client, self.bar, self.count = spec, client, bar, 0

    def __call__(self, params_list: list) -> list[dict]:
        self.count += len(params_list)
        if self.client is None:
            out = []
            for p in params_list:
                out.append(evaluate_model(p, self.spec))
                if self.bar is not None:
                    self.bar.update(1)
            return out
        from dask.distributed import as_completed

        futs = self.client.map(evaluate_model, params_list, spec=self.spec, pure=False)
        for _ in as_completed(futs):
            if self.bar is not None:
                self.bar.update(1)
        return self.client.gather(futs)


def _wrap(a):
    return np.angle(np.exp(1j * np.asarray(a)))


class _Objective:
    """Whitened residuals of a model evaluation against the measured targets."""

    def __init__(self, m: WaveformTargets, boot: dict, rotation_hz: float | None,
                 comps: tuple[str, ...]):
        self.m, self.rot, self.comps = m, rotation_hz, comps
        n_m = m.modes.shape[1]
        n_s = m.modes.shape[0]
        samples, self.sizes = [], {}
        p = len(m.s_profile_um)
        rho = PROFILE_FLOOR_CORRELATION
        prof = rho * np.ones((p, p)) + (1 - rho) * np.eye(p)
        blocks = []
        for c in comps:
            if c == "modes":
                f = np.concatenate([np.full(n_s, FLOORS["mode"] if j < 2 else FLOORS["mode3"])
                                    for j in range(n_m)])
                blocks.append(np.diag(f**2))
            elif c == "rotation":
                f = max(FLOORS["rotation_hz"], FLOORS["rotation_rel"] * abs(rotation_hz))
                blocks.append(np.array([[f**2]]))
            else:
                f = FLOORS[c]
                blocks.append(f**2 * prof)
            samples.append(boot[c])
            self.sizes[c] = blocks[-1].shape[0]
        dim = sum(self.sizes.values())
        floor_cov = np.zeros((dim, dim))
        i = 0
        for b in blocks:
            floor_cov[i:i + len(b), i:i + len(b)] = b
            i += len(b)
        x = np.concatenate(samples, axis=1)
        boot_cov = np.cov(x, rowvar=False) if len(x) > 2 else np.zeros((dim, dim))
        self.cov = boot_cov + floor_cov
        self.chol = cholesky(self.cov, lower=True)

    def raw(self, e: dict) -> dict | None:
        """Unwhitened residual parts of an evaluation (None if it failed)."""
        if "error" in e:
            return None
        m = self.m
        out = {}
        if "modes" in self.comps:
            out["modes"] = (align_modes(m.modes, m.s_um, e["modes"], e["s_um"])
                            - m.modes).ravel()
        if "c1" in self.comps:
            out["c1"] = e["c1"] / m.c1_per_um - 1
        if "r21" in self.comps:
            out["r21"] = e["c2"] / e["c1"] - m.c2_over_c1
        if "phi" in self.comps:
            out["phi"] = _wrap(e["phi"] - m.phi_rad)
        if "rotation" in self.comps:
            out["rotation"] = np.array([e["rotation_hz"] - self.rot])
        return out

    def __call__(self, e: dict) -> np.ndarray | None:
        parts = self.raw(e)
        if parts is None:
            return None
        r = np.concatenate([parts[c] for c in self.comps])
        if not np.all(np.isfinite(r)):
            return None
        return solve_triangular(self.chol, r, lower=True)

    def chi2_by_target(self, e: dict) -> dict:
        """χ² per target with the other targets' correlations ignored, and its size."""
        parts = self.raw(e)
        out = {}
        i = 0
        for c in self.comps:
            n = self.sizes[c]
            sub = self.cov[i:i + n, i:i + n]
            v = parts[c]
            out[c] = (float(v @ np.linalg.solve(sub, v)), n)
            i += n
        return out


def _psi_scan(run, base, t2_ratio: float, tgt_rot: float | None, m: WaveformTargets,
              iref: int) -> tuple[float, float, dict]:
    """ψ and T2/T1 from four runs at ψ = 0, π/2, π, 3π/2 (Ω = T2(a sin ψ + b cos ψ) + c,
    C2/C1 ∝ T2/T1, φ ≈ ψ + const)."""
    psis = np.array([0.0, 0.5, 1.0, 1.5]) * np.pi
    evs = run([base.replace(T2=t2_ratio * base.T1, psi=float(p)) for p in psis])
    ok = [i for i, e in enumerate(evs) if "error" not in e]
    if len(ok) < 3:
        return float(base.psi), t2_ratio, {"scan": "failed"}
    om = np.array([evs[i]["rotation_hz"] for i in ok])
    ps = psis[ok]
    design = np.column_stack([np.sin(ps), np.cos(ps), np.ones(len(ps))])
    (ca, cb, cc), *_ = np.linalg.lstsq(design, om, rcond=None)
    r21 = np.mean([evs[i]["c2"][iref] / evs[i]["c1"][iref] for i in ok])
    ratio = float(np.clip(t2_ratio * m.c2_over_c1[iref] / max(r21, 1e-6), 0.0, 1.5))
    off = float(np.angle(np.mean(np.exp(1j * (np.array([evs[i]["phi"][iref] for i in ok])
                                              - ps)))))
    grid = np.linspace(0, 2 * np.pi, 73)[:-1]
    scale = ratio / t2_ratio if t2_ratio else 1.0
    om_g = scale * (ca * np.sin(grid) + cb * np.cos(grid)) + cc
    cost = _wrap(grid + off - m.phi_rad[iref]) ** 2 / FLOORS["phi"] ** 2
    if tgt_rot is not None:
        f = max(FLOORS["rotation_hz"], FLOORS["rotation_rel"] * abs(tgt_rot))
        cost = cost + (om_g - tgt_rot) ** 2 / f**2
    psi = float(grid[int(np.argmin(cost))])
    return psi, ratio, {"a_hz": float(ca), "b_hz": float(cb), "c_hz": float(cc),
                        "r21_at_scan": float(r21), "phi_offset_rad": off,
                        "t2_over_t1_scan": t2_ratio}


_T1 = FitParameter("T1", "nN·µm", True, 1e-4, 100.0, 0.05, 1,
                   description="first-harmonic active torque (= κ · T1/κ)")


def _reported(params: list[FitParameter], z: np.ndarray, cov: np.ndarray):
    """Add T1 (log T1 = log κ + log T1/κ) to the optimiser's parameters and covariance."""
    names = [p.name for p in params]
    if "T1_over_kappa" not in names or "kappa" not in names:
        return params, z, cov
    i, j = names.index("kappa"), names.index("T1_over_kappa")
    row = np.zeros(len(z))
    row[i] = row[j] = 1.0
    a = np.vstack([np.eye(len(z)), row])
    return [*params, _T1], a @ z, a @ cov @ a.T


def _covariance(jac: np.ndarray, chi2: float, dof: int) -> np.ndarray:
    """(JᵀJ)⁻¹ of the whitened Jacobian, scaled by χ²/dof when above 1."""
    scale = max(1.0, chi2 / max(dof, 1))
    try:
        return np.linalg.pinv(jac.T @ jac) * scale
    except np.linalg.LinAlgError:
        return np.full((jac.shape[1], jac.shape[1]), np.inf)


def _intervals(params: list[FitParameter], z: np.ndarray, cov: np.ndarray) -> dict:
    sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    out = {}
    for j, p in enumerate(params):
        lo_z, hi_z = z[j] - 1.96 * sd[j], z[j] + 1.96 * sd[j]
        val = p.from_z(z[j])
        if p.periodic:
            val = val % (2 * math.pi)
            lo, hi = val - 1.96 * sd[j], val + 1.96 * sd[j]
        else:
            lo = p.from_z(max(lo_z, p.z_bounds()[0])) if p.log else max(lo_z, p.lower)
            hi = p.from_z(min(hi_z, p.z_bounds()[1])) if p.log else min(hi_z, p.upper)
        unconstrained = not np.isfinite(sd[j]) or sd[j] > 5 * max(abs(p.step) * 20, 1.0)
        out[p.name] = {"value": float(val), "low": float(lo), "high": float(hi),
                       "unit": p.unit, "sd_optimiser_units": float(sd[j]),
                       "log": p.log, "at_bound": bool(not p.periodic and (
                           abs(z[j] - p.z_bounds()[0]) < 1e-9
                           or abs(z[j] - p.z_bounds()[1]) < 1e-9)),
                       "unconstrained": bool(unconstrained)}
    return out


def _pairs(params: list[FitParameter], z: np.ndarray, cov: np.ndarray) -> list[dict]:
    sd = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
    corr = cov / np.outer(sd, sd)
    out = []
    for i in range(len(params)):
        for j in range(i + 1, len(params)):
            rho = float(corr[i, j])
            if not abs(rho) >= PAIR_CORRELATION or "T1_over_kappa" in (params[i].name,
                                                                         params[j].name):
                continue  # T1/κ is the optimiser's coordinate; pairs are of physical ones
            sub = cov[np.ix_([i, j], [i, j])]
            w, v = np.linalg.eigh(sub)
            d = v[:, 0] / np.max(np.abs(v[:, 0]))
            pi, pj = params[i], params[j]
            val_z = float(d @ z[[i, j]])
            sd_c = float(math.sqrt(max(w[0], 0)) / np.max(np.abs(v[:, 0])))
            if pi.log and pj.log:
                name = f"{pi.name}^{d[0]:.2f} · {pj.name}^{d[1]:.2f}"
                value, lo, hi = (math.exp(val_z), math.exp(val_z - 1.96 * sd_c),
                                 math.exp(val_z + 1.96 * sd_c))
            else:
                fi = f"log {pi.name}" if pi.log else pi.name
                fj = f"log {pj.name}" if pj.log else pj.name
                name = f"{d[0]:.2f} {fi} {'+' if d[1] >= 0 else '−'} {abs(d[1]):.2f} {fj}"
                value, lo, hi = val_z, val_z - 1.96 * sd_c, val_z + 1.96 * sd_c
            out.append({"pair": [pi.name, pj.name], "correlation": rho,
                        "determined_combination": name, "value": value, "low": lo,
                        "high": hi, "note": f"{pi.name} and {pj.name} are only determined "
                        f"together (correlation {rho:+.2f}); their intervals alone are "
                        "wide along the other direction"})
    return out


def fit_model(
    exp: AnalysisResult,
    *,
    base=None,
    start_um: float | None = None,
    duration_s: float = 1.0,
    fit_rotation: bool = True,
    max_evaluations: int = 150,
    max_tip_um: float = 3.0,
    also: tuple[str, ...] = (),
    n_modes: int = 2,
    n_boot: int = 200,
    client=None,
    options=None,
    progress: Callable[[str], None] | None = None,
    progress_bars: bool = False,
) -> FitResult:
    """Fit the filament model to the modes, harmonic profiles and rotation of a recording.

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
        Run stage 2 (T2, ψ against C2/C1(s), φ(s) and, when measured, Ω).
    max_evaluations : int
        Simulations allowed per stage (>= 1).
    max_tip_um : float
        The filament may extend up to this much beyond the tracked tip, µm.
    also : tuple of str
        Optional parameters to fit as well (:data:`~flagella.fitting.parameters.
        OPTIONAL_PARAMETERS`).
    n_modes : int
        Principal modes compared (2 or 3; the third is often shaped by tracking noise,
        which the simulation does not have).
    n_boot : int
        Bootstrap draws for the target covariance.
    client : dask.distributed.Client, optional
        Run the model evaluations on it (default: in this process).
    options : SimOptions, optional
        Simulation options (default: the simulation's default model).
    progress : callable, optional
        Called with a short message per stage.
    progress_bars : bool
        A tqdm bar per stage on stderr.
    """
    from flagella.simulation.params import FilamentParams

    if isinstance(max_evaluations, bool) or int(max_evaluations) != max_evaluations \
            or max_evaluations < 1:
        raise ParameterError(f"--max-evaluations must be a positive integer, got "
                             f"{max_evaluations!r}")
    for name, v in (("--duration-s", duration_s), ("--max-tip-um", max_tip_um)):
        if not math.isfinite(v) or v < 0 or (name == "--duration-s" and v <= 0):
            raise ParameterError(f"{name} must be a finite number "
                                 f"{'> 0' if name == '--duration-s' else '>= 0'}, got {v}")
    if n_modes not in (2, 3):
        raise ParameterError(f"n_modes must be 2 or 3, got {n_modes}")
    say = progress or (lambda m: None)
    t_start = time.perf_counter()
    warnings: list[str] = []
    fps = float(exp.recording.fps)
    kymo = exp.kymograph
    p_an = exp.params
    m = waveform_targets(kymo.curvature_per_um, kymo.s_um, fps=fps, n_modes=n_modes,
                         window_frames=p_an.window_frames, hop_frames=p_an.hop_frames,
                         source=exp.recording.source)
    iref = int(np.argmin(np.abs(m.s_profile_um - exp.reference_s0_um)))
    rot_t = exp.rotation_hz
    rot = float(np.mean(rot_t)) if rot_t is not None else None
    boot = bootstrap_deviations(m, rotation_hz_t=rot_t, n_boot=n_boot)
    start = _start_um(exp, start_um)
    length_tracked = float(exp.summary["flagellum_length_um"])
    length0 = start + length_tracked
    base = base or FilamentParams()
    inactive = min(base.inactive_um, 0.5 * length0)
    t2_ratio = base.T2 / base.T1 if base.T1 else 0.15
    p0 = base.replace(beat_hz=m.beat_hz, length_um=length0, inactive_um=inactive,
                      wavelength_over_length=min(max(m.wavelength_um / length0, 0.3), 2.0))
    params = select_parameters(also, max_tip_um=max_tip_um, fit_rotation=fit_rotation)
    if not fit_rotation:
        params = [p for p in params if p.stage == 1]
    n_frames = min(int(round(duration_s * fps)), kymo.curvature_per_um.shape[0])
    spec = EvalSpec(start_um=start, duration_s=duration_s, fps=fps, ds_um=p_an.ds_um,
                    s_range_um=(float(m.s_um[0]), float(m.s_um[-1])),
                    s_profile_um=tuple(float(x) for x in m.s_profile_um), n_modes=n_modes,
                    window_frames=min(p_an.window_frames, max(16, n_frames // 2)),
                    hop_frames=p_an.hop_frames, options=options)

    values = {p.name: _initial(p, p0, max_tip_um, t2_ratio) for p in params}

    def to_params(vals: dict):
        return apply_values(p0, vals, length0_um=length0)

    def bar_for(desc: str, total: int):
        if not progress_bars:
            return None
        from tqdm import tqdm

        return tqdm(total=total, desc=desc, unit="run", leave=True, dynamic_ncols=True)

    # --- stage 1: the waveform's shape ------------------------------------------------------
    say("start: amplitude and wavelength matched by rescaling T1 and λ/L")
    values, start_info = _rescaled_start(_Runner(spec, client), m, values, to_params)
    p1 = [p for p in params if p.stage == 1]
    names1 = ", ".join(p.name for p in p1)
    say(f"stage 1: {names1} against the modes and C1(s)")
    bar = bar_for("stage 1", max_evaluations)
    run = _Runner(spec, client, bar)
    obj1 = _Objective(m, boot, rot, ("modes", "c1"))
    t0 = time.perf_counter()
    res1 = _optimise(run, obj1, p1, values, to_params, max_evaluations)
    for p, zj in zip(p1, res1.z, strict=True):
        values[p.name] = p.from_z(zj)
    if bar is not None:
        bar.close()
    stage1 = {"parameters": [p.name for p in p1], "start": start_info, "chi2": res1.cost,
              "evaluations": res1.evaluations, "iterations": res1.iterations,
              "chi2_history": res1.history, "wall_time_s": time.perf_counter() - t0}

    # --- stage 2: the second harmonic and the rotation ------------------------------------
    stage2: dict = {}
    comps = ("modes", "c1")
    p_all = list(p1)
    if fit_rotation:
        p2 = [p for p in params if p.stage == 2]
        comps = ("modes", "c1", "r21", "phi") + (("rotation",) if rot is not None else ())
        say("stage 2: all parameters against the modes, C1(s), C2/C1(s), φ(s)"
            + (" and Ω" if rot is not None else " (no rotation measured)"))
        bar = bar_for("stage 2", max_evaluations + 4)
        run = _Runner(spec, client, bar)
        t0 = time.perf_counter()
        psi, ratio, scan = _psi_scan(run, to_params(values), t2_ratio, rot, m, iref)
        values["psi"], values["T2_over_T1"] = psi, ratio
        p_all = p1 + p2
        obj2 = _Objective(m, boot, rot, comps)
        res2 = _optimise(run, obj2, p_all, values, to_params, max_evaluations)
        for p, zj in zip(p_all, res2.z, strict=True):
            values[p.name] = p.from_z(zj)
        if bar is not None:
            bar.close()
        stage2 = {"parameters": [p.name for p in p_all], "psi_scan": scan,
                  "chi2": res2.cost, "evaluations": res2.evaluations + 4,
                  "iterations": res2.iterations, "chi2_history": res2.history,
                  "wall_time_s": time.perf_counter() - t0}
        obj = obj2
    else:
        obj = obj1
    values["psi"] = values.get("psi", p0.psi) % (2 * math.pi)
    final_p = to_params(values)

    # --- uncertainty, identifiability --------------------------------------------------------
    say("intervals: Jacobian at the optimum")
    run = _Runner(spec, client, bar_for("intervals", len(p_all)))
    z = np.array([p.to_z(values[p.name]) for p in p_all])
    final = evaluate_model(final_p, spec, with_shapes=True)
    if "error" in final:
        raise AnalysisError(f"the fitted model cannot be simulated: {final['error']}")
    r_fin = obj(final)
    lo = np.array([p.z_bounds()[0] for p in p_all])
    hi = np.array([p.z_bounds()[1] for p in p_all])
    steps = np.array([p.step for p in p_all])
    jac, _ = jacobian(lambda zs: [obj(e) for e in run(
        [to_params({**values, **{p.name: p.from_z(v) for p, v in zip(p_all, zz, strict=True)}})
         for zz in zs])], z, r_fin, steps, lo, hi)
    if run.bar is not None:
        run.bar.close()
    chi2 = float(r_fin @ r_fin)
    dof = len(r_fin) - len(p_all)
    p_rep, z_rep, cov = _reported(p_all, z, _covariance(jac, chi2, dof))
    intervals = _intervals(p_rep, z_rep, cov)
    intervals["method"] = (
        "95 %: ±1.96 s.d. of the linearised covariance (JᵀJ)⁻¹ of the whitened residuals "
        "at the optimum (targets' covariance from a block bootstrap over "
        f"{boot['info']['block_s']:g}-s blocks, {boot['info']['n_boot']} draws, plus the "
        "model tolerance), scaled by χ²/dof = "
        f"{chi2 / max(dof, 1):.2f} when above 1; log-parameters multiplicative")
    pairs = _pairs(p_rep, z_rep, cov)

    # --- what was reached, what conflicts ---------------------------------------------------
    al = align_modes(m.modes, m.s_um, final["modes"], final["s_um"])
    targets = {
        "beat_hz": m.beat_hz, "wavelength_um": m.wavelength_um,
        "flagellum_length_um": length_tracked, "s0_um": float(m.s_profile_um[iref]),
        "c1_per_um": float(m.c1_per_um[iref]), "c2_over_c1": float(m.c2_over_c1[iref]),
        "phi_rad": float(m.phi_rad[iref]), "rotation_hz": rot,
        "profile": m.summary(),
        "profile_sd": {"c1_per_um": (np.std(boot["c1"], axis=0) * m.c1_per_um).tolist(),
                       "c2_over_c1": np.std(boot["r21"], axis=0).tolist(),
                       "phi_rad": np.sqrt(np.mean(boot["phi"] ** 2, axis=0)).tolist()},
        "scatter": {"sd_rotation_hz": (float(np.std(boot["rotation"]))
                                       if "rotation" in boot else None),
                    **boot["info"]},
    }
    achieved = {
        "beat_hz": final["beat_hz"], "wavelength_um": final["wavelength_um"],
        "c1_per_um": float(final["c1"][iref]),
        "c2_over_c1": float(final["c2"][iref] / final["c1"][iref]),
        "phi_rad": float(final["phi"][iref]), "rotation_hz": final["rotation_hz"],
        "mode_distance": mode_distance_n(m.modes, al, 2),
        "mode_distance_3": mode_distance_n(m.modes, al, n_modes),
        "chi2": chi2, "dof": dof,
        "profile": {"s_um": m.s_profile_um.tolist(), "c1_per_um": final["c1"].tolist(),
                    "c2_per_um": final["c2"].tolist(),
                    "c2_over_c1": (final["c2"] / final["c1"]).tolist(),
                    "phi_rad": final["phi"].tolist(),
                    "phi_slope_per_um": final["phi_slope_per_um"]},
    }
    conflicts = _conflicts(obj, final, m, iref, rot, jac, r_fin, p_all, values, to_params,
                           spec, z)
    budget = _rotation_budget(exp, m, final, rot, iref, start)
    for c in conflicts:
        warnings.append(c["message"])
    for name, iv in intervals.items():
        if isinstance(iv, dict) and iv.get("at_bound"):
            warnings.append(f"{name} ended at its bound ({iv['value']:.3g} {iv['unit']}); "
                            "the data push it beyond the model's range")
    total = time.perf_counter() - t_start
    stage1["total_wall_time_s"] = total
    return FitResult(params=final_p, start_um=start, targets=targets, achieved=achieved,
                     values={k: float(v) for k, v in values.items()}, intervals=intervals,
                     identifiability=pairs, conflicts=conflicts, rotation_budget=budget,
                     stage1=stage1, stage2=stage2, final=final, measured=m,
                     warnings=warnings)


def _rescaled_start(run, m: WaveformTargets, values: dict, to_params, n_iter: int = 3):
    """A few fixed-point steps before the optimiser: C1 grows with T1/κ and the measured
    wavelength with λ/L, so T1/κ ← T1/κ·C1/C1_model and λ/L ← λ/L·λ/λ_model (medians along
    s). Without them the optimiser can stall in a small-amplitude minimum."""
    vals = dict(values)
    hist = []
    for _ in range(n_iter):
        e = run([to_params(vals)])[0]
        if "error" in e:
            break
        f_amp = float(np.median(m.c1_per_um) / np.median(e["c1"]))
        f_lam = float(m.wavelength_um / e["wavelength_um"])
        hist.append({"T1_over_kappa": vals["T1_over_kappa"], "wavelength_over_length":
                     vals.get("wavelength_over_length"), "c1_ratio": f_amp,
                     "wavelength_ratio": f_lam})
        vals["T1_over_kappa"] = float(np.clip(vals["T1_over_kappa"] * f_amp, 0.005, 5.0))
        if "wavelength_over_length" in vals:
            vals["wavelength_over_length"] = float(np.clip(
                vals["wavelength_over_length"] * f_lam, 0.3, 2.0))
        if abs(f_amp - 1) < 0.03 and abs(f_lam - 1) < 0.03:
            break
    return vals, hist


def _initial(p: FitParameter, p0, max_tip_um: float, t2_ratio: float) -> float:
    if p.name == "tip_um":
        return 0.5 * max_tip_um
    if p.name == "T2_over_T1":
        return t2_ratio
    if p.name == "T1_over_kappa":
        return float(p0.T1 / p0.kappa)
    if p.name == "second_harmonic_wavelength_um":
        v = getattr(p0, p.name, None)
        return float(v) if v else float(p0.wavelength_over_length * p0.length_um)
    return float(getattr(p0, p.name))


def _optimise(run, obj, plist, values, to_params, max_evaluations):
    def batch(zs):
        ps = [to_params({**values, **{p.name: p.from_z(v) for p, v in
                                      zip(plist, zz, strict=True)}}) for zz in zs]
        return [obj(e) for e in run(ps)]

    z0 = np.array([p.to_z(values[p.name]) for p in plist])
    return levenberg_marquardt(
        batch, z0, steps=np.array([p.step for p in plist]),
        lower=np.array([p.z_bounds()[0] for p in plist]),
        upper=np.array([p.z_bounds()[1] for p in plist]), max_evaluations=max_evaluations)


_LABEL = {"modes": "the principal modes", "c1": "C1(s)", "r21": "C2/C1(s)", "phi": "φ(s)",
          "rotation": "the rotation Ω"}


def _conflicts(obj, final, m, iref, rot, jac, r_fin, p_all, values, to_params, spec, z):
    out = []
    chi = obj.chi2_by_target(final)
    for c, (x2, n) in chi.items():
        rms = math.sqrt(x2 / max(n, 1))
        if rms > 2.0:
            out.append({"targets": [c], "kind": "misfit", "rms_sd": rms,
                        "message": f"{_LABEL[c]} missed by {rms:.1f} s.d. (r.m.s.)"})
    if rot is None or "rotation" not in obj.comps:
        return out
    om = final["rotation_hz"]
    f = math.sqrt(obj.cov[-1, -1])
    if abs(om - rot) <= 2 * f:
        return out
    # smallest whitened change of the waveform residuals that brings Ω to the measurement:
    # minimise |J_w Δz + r_w|² over the waveform rows subject to the Ω row reaching 0
    jw, rw = jac[:-1], r_fin[:-1]
    jo = jac[-1]
    ro = r_fin[-1]
    a = jw.T @ jw + 1e-9 * np.eye(len(z))
    kkt = np.block([[a, jo[:, None]], [jo[None, :], np.zeros((1, 1))]])
    rhs = np.concatenate([-jw.T @ rw, [-ro]])
    try:
        dz = np.linalg.lstsq(kkt, rhs, rcond=None)[0][:-1]
    except np.linalg.LinAlgError:
        return out
    zc = np.clip(z + dz, [p.z_bounds()[0] for p in p_all], [p.z_bounds()[1] for p in p_all])
    vals = {**values, **{p.name: p.from_z(v) for p, v in zip(p_all, zc, strict=True)}}
    try:
        e = evaluate_model(to_params(vals), spec)
    except ParameterError as exc:  # the step leaves the model's valid range
        e = {"error": str(exc)}
    entry = {"targets": ["rotation"], "kind": "rotation vs waveform",
             "rotation_measured_hz": rot, "rotation_fitted_hz": om,
             "rotation_sd_hz": f}
    if "error" not in e:
        ch = obj.chi2_by_target(e)
        worse = {c: ch[c][0] - chi[c][0] for c in ch if c != "rotation"}
        culprits = sorted(worse, key=lambda c: -worse[c])
        r21_need = float(e["c2"][iref] / e["c1"][iref])
        al = align_modes(m.modes, m.s_um, e["modes"], e["s_um"])
        entry.update({
            "targets": ["rotation"] + [c for c in culprits if worse[c] > 4.0][:2],
            "with_rotation_enforced": {
                "rotation_hz": e["rotation_hz"], "c2_over_c1": r21_need,
                "phi_rad": float(e["phi"][iref]), "mode_distance":
                mode_distance_n(m.modes, al, 2), "c1_per_um": float(e["c1"][iref]),
                "chi2_increase": worse,
                "values": {k: float(v) for k, v in vals.items()}},
        })
        msg = (f"Ω = {rot:.3f} Hz is not reached (model {om:.3f} ± {f:.3f} Hz): a model "
               f"turning at {e['rotation_hz']:.3f} Hz needs C2/C1 = {r21_need:.2f} and "
               f"φ = {float(e['phi'][iref]):.2f} rad at s = {m.s_profile_um[iref]:.1f} µm, "
               f"mode distance {entry['with_rotation_enforced']['mode_distance']:.3f}; the "
               f"waveform gives C2/C1 = {m.c2_over_c1[iref]:.2f}, φ = "
               f"{m.phi_rad[iref]:.2f} rad")
        if culprits and worse[culprits[0]] > 4.0:
            msg += "; it conflicts most with " + " and ".join(
                _LABEL[c] for c in culprits[:2] if worse[c] > 4.0)
    else:
        msg = (f"Ω = {rot:.3f} Hz is not reached (model {om:.3f} Hz) and the step towards "
               f"it fails ({e['error']})")
    entry["message"] = msg
    out.append(entry)
    return out


def _rotation_budget(exp, m, final, rot, iref, start):
    """Which part of the waveform carries the rotation the model misses.

    The torque balance (theory/balance.py) is evaluated on the measured and on the
    simulated tracked shapes, and on the two-harmonic waveform rebuilt from the measured
    harmonics at the reference s0, replacing one measured component at a time (C1, C2,
    φ, C0) by the fitted model's: the change says how much of the gap that component
    carries. A φ that drifts along s (dφ/ds ≠ 0) says the second harmonic has a
    wavenumber of its own, k2 = k + dφ/ds, which the two-harmonic model with k2 = k lacks.
    """
    from flagella.theory import torque_balance_small_curvature

    pred = exp.summary.get("predicted_rotation_hz") or {}
    meas_shapes = pred.get("balance_midlines")
    if meas_shapes is None and exp.kymograph.points_um is not None \
            and exp.tether_um is not None:
        from flagella.theory import torque_balance_midlines

        meas_shapes = torque_balance_midlines(exp.kymograph.points_um, fps=exp.recording.fps,
                                              tether_um=exp.tether_um,
                                              beat_hz=m.beat_hz).rotation_hz
    comp_m = {"c1": float(m.c1_per_um[iref]), "c2": float(m.c2_per_um[iref]),
              "phi": float(m.phi_rad[iref]), "c0": float(m.c0_per_um)}
    comp_s = {"c1": float(final["c1"][iref]), "c2": float(final["c2"][iref]),
              "phi": float(final["phi"][iref]), "c0": float(final["c0_per_um"])}
    length = float(m.s_um[-1] - m.s_um[0])

    def bal(c):
        return torque_balance_small_curvature(
            c1_per_um=c["c1"], c2_per_um=c["c2"], phi_rad=c["phi"], c0_per_um=c["c0"],
            wavelength_um=m.wavelength_um, length_um=length, beat_hz=m.beat_hz,
            head_offset_um=start).rotation_hz

    om_m, om_s = bal(comp_m), bal(comp_s)
    by = {k: om_m - bal({**comp_m, k: comp_s[k]}) for k in comp_m}
    carried = max(by, key=lambda k: abs(by[k])) if by else None
    k2 = m.wavenumber_per_um + m.phi_slope_per_um
    out = {
        "measured_rotation_hz": rot,
        "fitted_rotation_hz": final["rotation_hz"],
        "balance_on_measured_shapes_hz": meas_shapes,
        "balance_on_simulated_shapes_hz": final.get("balance_hz"),
        "balance_of_measured_harmonics_hz": om_m,
        "balance_of_fitted_harmonics_hz": om_s,
        "lost_by_taking_the_model_component_hz": by,
        "carried_by": carried,
        "phi_slope_measured_rad_per_um": m.phi_slope_per_um,
        "phi_slope_fitted_rad_per_um": final["phi_slope_per_um"],
        "k2_estimate_per_um": float(k2), "k_per_um": m.wavenumber_per_um,
    }
    if meas_shapes is not None and final.get("balance_hz") is not None:
        gap = meas_shapes - final["balance_hz"]
        out["shape_gap_hz"] = gap
        out["statement"] = (
            f"torque balance: measured shapes {meas_shapes:.3f} Hz, simulated shapes "
            f"{final['balance_hz']:.3f} Hz (gap {gap:+.3f} Hz); of the rebuilt waveform, "
            f"{_COMP[carried]} carries most of it ({by[carried]:+.3f} Hz when replaced by "
            f"the model's); dφ/ds measured {m.phi_slope_per_um:+.3f}, model "
            f"{final['phi_slope_per_um']:+.3f} rad/µm")
    else:
        out["statement"] = (
            f"harmonic balance: measured {om_m:.3f} Hz, fitted {om_s:.3f} Hz; {_COMP[carried]} "
            f"carries most of the difference ({by[carried]:+.3f} Hz)")
    return out


_COMP = {"c1": "C1", "c2": "the second-harmonic amplitude C2", "phi": "the phase φ",
         "c0": "the mean curvature C0", None: "no component"}
