"""Run a simulation: the entry point of both discretisations.

:func:`simulate` integrates the filament from a straight start, records the bead positions at
the user's frame rate, samples the averaging window uniformly and returns a
:class:`~flagella.simulation.result.SimulationResult`. The converged model runs in
:mod:`flagella.simulation.converged_run`; the paper's bead chain (three integrators: the
overdamped BDF2 and ROS2 steppers of :mod:`~flagella.simulation.fast` and the velocity-Verlet
reference of :mod:`~flagella.simulation.reference`) here. Both integrate in chunks with
:func:`flagella.simulation.chunks.run_chunks`.
"""

from __future__ import annotations

import math
import time
from itertools import pairwise

import numpy as np

from flagella.errors import ParameterError, SimulationError
from flagella.simulation import _kernels as K
from flagella.simulation.chunks import Chunk, output_plan, run_chunks, time_grids
from flagella.simulation.converged_run import run_converged
from flagella.simulation.fast import BDF2History, run_fast
from flagella.simulation.model import (
    Model,
    build_model,
    elastic_energy,
    straight_state,
    turning_angles,
)
from flagella.simulation.observables import compute_observables
from flagella.simulation.params import PROFILE_EXTENSIONS, FilamentParams, SimOptions
from flagella.simulation.reference import run_reference, stable_step
from flagella.simulation.result import SimulationResult

__all__ = ["SimulationResult", "simulate", "run_simulation", "time_grids"]


_WARM: set[tuple[str, str]] = set()


def _warm_up(integrator: str) -> None:
    """Compile (or load from cache) the numba kernels once, outside the timed region."""
    key = ("numba", integrator)
    if key in _WARM:
        return
    prm = FilamentParams(length_um=5.4, inactive_um=1.0)
    model = build_model(prm)
    x = straight_state(model)
    acc = np.zeros((4, model.n))
    out = np.empty((1, model.n, 2))
    if integrator == "fast":
        for stepper in ("bdf2", "ros2"):
            run_fast(model, x.copy(), 0, 2, 1e-4, np.array([2e-4]), out, acc,
                     accumulate=True, max_strain=0.5, stepper=stepper)
    else:
        v = np.zeros_like(x)
        run_reference(model, x, v, 0.0, 2e-6, np.array([2e-6]), out, acc, h_max=1e-6,
                      displacement_tol_um=1.0, accumulate=True, max_strain=0.5)
    _WARM.add(key)


def simulate(
    params: FilamentParams | None = None,
    *,
    duration_s: float = 1.0,
    fps: float = 500.0,
    free: bool = False,
    options: SimOptions | None = None,
    progress: bool = False,
    initial_um: np.ndarray | None = None,
) -> SimulationResult:
    """Simulate the tethered (or free) active filament.

    Parameters
    ----------
    params : FilamentParams, optional
        Physics (default: the paper's Fig. 4a).
    duration_s : float, s
        Simulated time (the first ``options.transient_beats`` beats are not averaged).
    fps : float, Hz
        Frame rate of the recorded bead positions (500, as the paper's camera).
    free : bool
        Free swimmer instead of a tethered cell.
    options : SimOptions, optional
    progress : bool
        Show a tqdm progress bar on stderr.
    initial_um : ndarray, shape (N, 2), µm, optional
        Initial bead positions (default: straight along +x from the tether at the origin).

    Returns
    -------
    SimulationResult

    Raises
    ------
    ParameterError
        Inconsistent run settings (too short, unstable step, bad initial shape).
    SimulationError
        The integration blew up (NaN, bond strain beyond ``options.max_strain``); the
        message gives the time; the exception's ``result`` attribute holds the partial
        :class:`SimulationResult` (``complete`` False).
    """
    res = run_simulation(params, duration_s=duration_s, fps=fps, free=free, options=options,
                         progress=progress, initial_um=initial_um)
    if not res.complete:
        err = SimulationError(res.error)
        err.result = res  # type: ignore[attr-defined]
        raise err
    return res


def run_simulation(
    params: FilamentParams | None = None,
    *,
    duration_s: float = 1.0,
    fps: float = 500.0,
    free: bool = False,
    options: SimOptions | None = None,
    progress: bool = False,
    initial_um: np.ndarray | None = None,
    record_frames: bool = True,
) -> SimulationResult:
    """Like :func:`simulate` but returns a failed run (``complete`` False) instead of raising.

    ``record_frames=False`` skips the frame output (sweeps need only the observables).
    """
    params = params or FilamentParams()
    options = options or SimOptions()
    if options.discretisation == "converged":
        return run_converged(params, duration_s=duration_s, fps=fps, free=free,
                             options=options, progress=progress, initial_um=initial_um,
                             record_frames=record_frames)
    if params.has_profile_extensions:
        set_ = [n for n in PROFILE_EXTENSIONS if getattr(params, n) != 0.0]
        set_ += ["static_curvature_per_um"] if params.has_static_curvature else []
        raise ParameterError(f"{', '.join(set_)} exist{'s' if len(set_) == 1 else ''} in the "
                             "converged model only; use discretisation='converged'")
    model = build_model(params, free=free, ramp_s=options.ramp_beats / params.beat_hz)
    frames, window, n_beats, samples = time_grids(params, options, duration_s, fps)
    if not record_frames:
        frames = frames[:1]
    f0 = params.beat_hz
    x = _initial_beads(model, initial_um)
    v = np.zeros_like(x)
    h_max = None
    if options.integrator == "reference":
        h_max = stable_step(model, options.max_step_s)
    if options.backend == "numba":
        _warm_up(options.integrator)

    beads = np.full((len(frames), model.n, 2), np.nan)
    beads[0] = x
    samp = np.full((len(samples), model.n, 2), np.nan)
    if samples[0] == 0.0:
        samp[0] = x
    t_end = float(frames[-1]) if record_frames else window[1]
    t_end = max(t_end, window[1])
    chunks = _bead_chunks(params, options, window, n_beats, t_end)
    acc = np.zeros((4, model.n))
    newton = np.zeros(3)
    advance = _bead_stepper(model, options, x, v, acc, newton, h_max)
    wall0 = time.perf_counter()
    done = run_chunks(chunks, output_plan(frames, samples), beads=beads, samples=samp,
                      advance=advance, energy=lambda: _energy(model, x, v, options.integrator),
                      progress=progress, desc=f"simulate ({options.integrator})",
                      total_beats=round(t_end * f0, 3))
    wall = time.perf_counter() - wall0
    failed = done.status != K.STATUS_OK

    res = SimulationResult(
        params=params, options=options, free=free, model=model, time_s=frames,
        beads_um=beads, fps=float(fps), wall_time_s=wall, n_steps=done.steps,
        simulated_beats=(done.t_fail_s if failed else t_end) * f0,
    )
    seen = np.concatenate([beads[np.isfinite(beads).all(axis=(1, 2))],
                           samp[np.isfinite(samp).all(axis=(1, 2))], x[None]])
    theta_max = float(np.abs(turning_angles(seen)).max())
    res.extras["max_turning_angle_rad"] = theta_max
    fold_note = _fold_note(params, model, theta_max)
    if fold_note:
        res.warnings.append(fold_note.strip())
    res.extras["newton_iterations"] = float(newton[0])
    res.extras["w_factorizations"] = float(newton[1])
    res.extras["substepped_steps"] = float(newton[2])
    if failed:
        res.complete = False
        res.error = _failure_message(params, options, done.status, done.t_fail_s, h_max,
                                     fold_note)
        return res
    res.observables = compute_observables(
        model, samples_t=samples, samples_x=samp, samples_per_beat=options.samples_per_beat,
        acc=acc, window=window, n_beats=n_beats,
        energy_change=done.energy_end - done.energy_start,
    )
    return res


def _initial_beads(model: Model, initial_um) -> np.ndarray:
    """The starting bead positions (N, 2) µm: straight, or ``initial_um`` checked."""
    x = straight_state(model) if initial_um is None else np.array(initial_um, dtype=float)
    if x.shape != (model.n, 2) or not np.isfinite(x).all():
        raise ParameterError(
            f"initial_um must be finite with shape ({model.n}, 2) for these parameters, "
            f"got {np.shape(initial_um)}"
        )
    return x


def _bead_chunks(params: FilamentParams, options: SimOptions, window, n_beats: int,
                 t_end: float) -> list[Chunk]:
    """Chunk boundaries of a bead-chain run: every beat, the window start/end, the run end.

    The fixed-step ``fast`` integrator's boundaries are whole steps of
    ``1 / (beat_hz · steps_per_beat)`` s; the adaptive reference's are times.
    """
    f0 = params.beat_hz
    period = 1.0 / f0

    def chunk(c0, c1, i0=0, i1=0):
        return Chunk(t0_s=c0, t1_s=c1, beats=round((c1 - c0) * f0, 6),
                     inside=window[0] - 1e-12 <= c0 and c1 <= window[1] + 1e-12,
                     starts_window=abs(c0 - window[0]) < 1e-12 * t_end + 1e-15,
                     ends_window=abs(c1 - window[1]) < 1e-12 * t_end + 1e-15, i0=i0, i1=i1)

    if options.integrator == "fast":
        spb = options.steps_for("paper")
        h = period / spb
        n_total = int(round(t_end / h))
        if n_total * h < t_end - 1e-12:
            n_total += 1
        bounds_i = sorted({0, n_total, *range(0, n_total, spb),
                           options.transient_beats * spb,
                           (options.transient_beats + n_beats) * spb})
        bounds_i = [b for b in bounds_i if b <= n_total]
        return [chunk(i0 * h, i1 * h, i0, i1) for i0, i1 in pairwise(bounds_i)
                if i1 * h > i0 * h]
    nb = int(math.ceil(t_end * f0 - 1e-9))
    bounds = sorted({0.0, t_end, window[0], window[1], *(k * period for k in range(nb))})
    bounds = [b for b in bounds if b <= t_end + 1e-15]
    return [chunk(c0, c1) for c0, c1 in pairwise(bounds) if c1 > c0]


def _bead_stepper(model: Model, options: SimOptions, x, v, acc, newton, h_max):
    """The ``advance`` function of :func:`~flagella.simulation.chunks.run_chunks` for the
    bead chain: it moves ``x`` (and ``v``) in place and accumulates power into ``acc``."""
    history = BDF2History(model.n)
    h = (1.0 / model.params.beat_hz) / options.steps_for("paper")  # as in _bead_chunks

    def advance(ch: Chunk, t_out, x_out):
        if options.integrator == "fast":
            status, t_reached, _ = run_fast(
                model, x, ch.i0, ch.i1 - ch.i0, h, t_out, x_out, acc, accumulate=ch.inside,
                max_strain=options.max_strain, backend=options.backend,
                stepper=options.fast_stepper, history=history,
                newton_tol_um=options.newton_tol_um, newton_max=options.newton_max,
                stats=newton)
            return status, t_reached, ch.i1 - ch.i0
        return run_reference(
            model, x, v, ch.t0_s, ch.t1_s, t_out, x_out, acc, h_max=h_max,
            displacement_tol_um=options.displacement_tol_um, accumulate=ch.inside,
            max_strain=options.max_strain, backend=options.backend)

    return advance


def _fold_note(params: FilamentParams, model: Model, theta_max: float) -> str:
    """The warning for a chain whose joints fold (empty when they do not)."""
    t_max = abs(params.T1) + abs(params.T2)
    m_max = params.kappa / model.b0
    if not (theta_max > np.pi / 2 or t_max > m_max):
        return ""
    return (
        f" Joint angles reached {theta_max:.2f} rad; the discrete bending potential "
        f"(κ/b)(1 − cos θ) resists a joint moment of at most κ/b = {m_max:.3g} nN·µm "
        f"(at θ = π/2), and an active moment of up to |T1| + |T2| = {t_max:.3g} nN·µm "
        + ("exceeds it and folds the chain" if t_max > m_max else "folds the chain")
        + "; this is outside the model's continuum range (lower T1/T2 or raise kappa)."
    )


def _failure_message(params: FilamentParams, options: SimOptions, status: int, t_fail: float,
                     h_max, fold_note: str) -> str:
    """What a bead-chain run that blew up at ``t_fail`` (s) tells its user."""
    f0 = params.beat_hz
    what = {
        K.STATUS_STRAIN: f"a bond strained beyond max_strain={options.max_strain:g}",
        K.STATUS_NAN: "non-finite positions (NaN) or a singular implicit system",
        K.STATUS_NEWTON: f"Newton did not converge in newton_max={options.newton_max} "
                         "iterations",
    }.get(status, f"status {status}")
    return (
        f"simulation blew up at t = {t_fail:.6g} s (beat {t_fail * f0:.2f}): {what}. "
        f"Reduce the torques (T1={params.T1}, T2={params.T2}), stiffen the bonds "
        f"(bond_stiffness={params.bond_stiffness}) or refine the step "
        + (f"(steps_per_beat={options.steps_for('paper')})"
           if options.integrator == "fast"
           else f"(max_step_s={h_max:.3g})") + "." + fold_note
    )


def _energy(model: Model, x: np.ndarray, v: np.ndarray, integrator: str) -> float:
    e = elastic_energy(model, x)
    if integrator == "reference":
        e += 0.5 * model.mass * float(np.sum(v * v))
    return e
