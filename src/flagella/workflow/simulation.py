"""``flagella.simulate``: the active elastic filament, and the files ``flagella simulate``
writes."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Simulation", "simulate", "run", "simulation_inputs", "check_settings_apply",
           "SIM_FILES"]

#: Files of a run (an earlier run's are removed before a new one starts in the folder).
SIM_FILES = ("summary.json", "midlines.csv", "beads.npz", "power.csv", "path.csv",
             "params.toml", "beat.png", "power.png", "kymograph.png", "trajectory.png")


@dataclass(frozen=True)
class Simulation:
    """One simulation of the active filament.

    Attributes
    ----------
    result : flagella.simulation.SimulationResult
        Node positions ``beads_um`` (T, N, 2) µm at ``time_s`` (T,) s, the observables, the
        model, the run's statistics.
    """

    result: object

    @property
    def summary(self) -> dict:
        """The dict of ``summary.json`` before the file list: rotation, curvature, powers,
        discretisation and its error estimate, wall time, parameters."""
        return self.result.summary()

    @property
    def complete(self) -> bool:
        """False when the integration failed part-way (``error`` says why)."""
        return bool(self.result.complete)

    @property
    def params(self):
        """The :class:`~flagella.simulation.params.FilamentParams` simulated."""
        return self.result.params

    @property
    def rotation_hz(self) -> float:
        """Mean rotation velocity Ω over the averaging window, Hz (counter-clockwise +)."""
        return float(self.summary["rotation_hz"])

    @property
    def mean_curvature_per_um(self) -> float:
        """Mean curvature ⟨C⟩ over the window, 1/µm."""
        return float(self.summary["mean_curvature_per_um"])

    @property
    def beat_frequency_hz(self) -> float:
        """Beat frequency measured on the filament, Hz."""
        return float(self.summary["beat_frequency_hz"])

    @property
    def power_generated_fw(self) -> float:
        """Generated (active) power P_g, fW."""
        return float(self.summary["power_generated_fw"])

    @property
    def power_dissipated_fw(self) -> float:
        """Dissipated power P_d, fW."""
        return float(self.summary["power_dissipated_fw"])

    @property
    def averaging_window_s(self) -> tuple[float, float] | None:
        """The stretch (s) the means are taken over (after the start-up from a straight
        filament); None when the run failed before it ended."""
        w = self.summary.get("averaging_window_s")
        return None if w is None else (float(w[0]), float(w[1]))

    def to_dataset(self):
        """Node positions as an :class:`xarray.Dataset`: ``position_um`` (time, node, xy)
        µm with coordinates ``time_s`` (s) and ``s_um`` (arclength of each node, µm)."""
        import numpy as np
        import xarray as xr

        r = self.result
        return xr.Dataset(
            {"position_um": (("time", "node", "xy"), np.asarray(r.beads_um),
                             {"units": "µm", "long_name": "node position"})},
            coords={"time_s": ("time", np.asarray(r.time_s), {"units": "s"}),
                    "s_um": ("node", np.asarray(r.model.s_um), {"units": "µm"}),
                    "xy": ("xy", ["x", "y"])},
            attrs={"fps_hz": float(r.fps), "free": int(bool(r.free)),
                   "discretisation": str(r.options.discretisation),
                   "tether_um": np.asarray(r.anchor_um, dtype=float)})

    def to_dataframe(self):
        """The profiles along the filament of ``power.csv`` (P_d, P_g fW/µm; ⟨C⟩, C1, C2
        1/µm against ``s_um``) as a :class:`pandas.DataFrame` (None for a failed run)."""
        import tempfile

        import pandas as pd

        from flagella.simulation.output import _write_power_csv

        if self.result.observables is None:
            return None
        with tempfile.TemporaryDirectory() as d:  # the one writer of power.csv's columns
            return pd.read_csv(_write_power_csv(Path(d) / "power.csv", self.result),
                               comment="#")

    def save(self, out_dir: str | os.PathLike, *, figures: bool = True) -> dict:
        """Write exactly what ``flagella simulate --out out_dir`` writes (an earlier run's
        files removed first): ``summary.json``, ``midlines.csv``, ``beads.npz``,
        ``power.csv``, ``params.toml`` (``path.csv`` for a free swimmer) and the figures
        (unless ``figures`` is False, as ``--no-figures``). Returns name → Path."""
        from flagella.io.outputs import remove_previous
        from flagella.simulation.output import write_outputs

        remove_previous(out_dir, SIM_FILES)
        return write_outputs(self.result, Path(out_dir), figures=figures)


def simulation_inputs(*, preset: str | None = None, config: str | os.PathLike | None = None,
                      sets: Sequence[str] | Mapping = (), discretisation: str | None = None,
                      integrator: str | None = None, hydrodynamics: str | None = None,
                      params=None, options=None):
    """(FilamentParams, SimOptions) in the order of ``flagella simulate``: ``params`` or
    ``preset`` (default the paper's Fig. 4a), then a TOML ``config``, ``discretisation``,
    ``integrator``, ``hydrodynamics``, then ``sets`` (``"name=value"`` strings or a name →
    value mapping)."""
    from flagella.simulation.params import (
        FilamentParams,
        SimOptions,
        apply_overrides,
        load_config,
        parse_set,
    )
    from flagella.simulation.params import preset as preset_params

    if params is None:
        params = preset_params(preset) if preset else FilamentParams()
    options = options or SimOptions()
    if config is not None:
        params, options = load_config(config, params=params, options=options)
    if discretisation:
        options = options.replace(discretisation=discretisation)
    if integrator:
        options = options.replace(integrator=integrator)
    if hydrodynamics:
        options = options.replace(hydrodynamics=hydrodynamics)
    changes = dict(sets) if isinstance(sets, Mapping) else parse_set(list(sets))
    params, options = apply_overrides(params, options, changes)
    check_settings_apply(params, options)
    return params, options


#: Settings one model reads and the other ignores: (names of FilamentParams, of SimOptions,
#: the model that reads them, whether it is the run's, what to add to use them).
def _scopes(options) -> tuple:
    paper = options.discretisation == "paper"
    return (
        (("bond_stiffness", "bead_mass_pg", "tether_stiffness"),
         ("fast_stepper", "newton_tol_um", "newton_max", "max_step_s", "displacement_tol_um",
          "max_strain"),
         "the paper's bead chain", paper, "--discretisation paper"),
        (("T0", "junction_angle_rad", "T1_ramp", "T2_ramp", "static_curvature_per_um",
          "static_curvature_scale"), ("n_segments", "error_estimate"),
         "the converged model", not paper, "--discretisation converged"),
        ((), ("height_um",), "the wall hydrodynamics", options.hydrodynamics == "wall",
         "--hydrodynamics wall"),
        ((), ("filament_radius_um",), "the nonlocal hydrodynamics (stokeslet or wall)",
         options.hydrodynamics != "rft", "--hydrodynamics stokeslet or wall"),
    )


def check_settings_apply(params, options) -> None:
    """Refuse a parameter or option set away from its default that the chosen model does not
    read (it would be ignored silently): a bead mass for the converged model, a junction
    angle or an intrinsic-curvature profile for the paper's bead chain, ``height_um``
    without the wall. Named are only the settings that were changed.

    Raises
    ------
    ParameterError
    """
    from flagella.errors import ParameterError
    from flagella.simulation.params import FilamentParams, SimOptions

    p0, o0 = FilamentParams(), SimOptions()
    for pnames, onames, model, used, fix in _scopes(options):
        if used:
            continue
        set_ = [(n, getattr(params, n)) for n in pnames if getattr(params, n) != getattr(p0, n)]
        set_ += [(n, getattr(options, n)) for n in onames
                 if getattr(options, n) != getattr(o0, n)]
        if set_:
            shown = ", ".join(f"{n} = {v!r}" for n, v in set_)
            run = ("the paper's bead chain" if options.discretisation == "paper"
                   else f"the converged model with {options.hydrodynamics} drag")
            raise ParameterError(
                f"{shown}: read by {model} only, and this run is {run}; add {fix}, or leave "
                f"{'it' if len(set_) == 1 else 'them'} out (ignored, "
                f"{'it' if len(set_) == 1 else 'they'} would change nothing)")


def run(params, options, *, duration_s: float = 1.0, fps: float = 500.0, free: bool = False,
        progress: bool = False, marker_dir: str | os.PathLike | None = None) -> Simulation:
    """Check the cost, then run; a failed integration is returned (``complete`` False).

    ``marker_dir``: an output folder that holds a ``summary.json`` saying "running" while
    the run lasts ("interrupted" after Ctrl-C/SIGTERM, "failed" with the error after any
    other exception), an earlier run's files removed.
    """
    from flagella.io.outputs import remove_previous
    from flagella.simulation.chunks import time_grids
    from flagella.simulation.output import write_running_marker
    from flagella.simulation.run import run_simulation
    from flagella.workflow.cost import check_simulation_cost

    check_settings_apply(params, options)
    check_simulation_cost(params, duration_s, fps, options)
    time_grids(params, options, duration_s, fps)  # validate before writing
    if marker_dir is not None:
        remove_previous(marker_dir, SIM_FILES)  # never an earlier run's files beside a marker
    try:
        if marker_dir is not None:
            write_running_marker(marker_dir, {"params": params.to_dict(),
                                              "duration_s": duration_s, "free": bool(free)})
        result = run_simulation(params, duration_s=duration_s, fps=fps, free=free,
                                options=options, progress=progress)
    except KeyboardInterrupt:
        if marker_dir is not None:
            write_running_marker(marker_dir, {"status": "interrupted",
                                              "params": params.to_dict()})
        raise
    except Exception as exc:  # never a marker saying "running" after the run has ended
        if marker_dir is not None:
            write_running_marker(marker_dir, {"status": "failed",
                                              "error": f"{exc.__class__.__name__}: {exc}",
                                              "params": params.to_dict()})
        raise
    return Simulation(result)


def simulate(params=None, *, duration_s: float = 1.0, fps: float = 500.0, free: bool = False,
             options=None, preset: str | None = None, progress: bool = False,
             **changes) -> Simulation:
    """Simulate the tethered (or free) active filament (eq. 5, Fig. 4).

    Parameters
    ----------
    params : FilamentParams, optional
        Physics (default: ``preset``, else the paper's Fig. 4a).
    duration_s : float
        Simulated time, s (the start-up beats are not averaged; at most 100 000 beats).
    fps : float
        Frame rate of the recorded midlines, Hz.
    free : bool
        A free swimmer instead of a tethered cell.
    options : SimOptions, optional
        Discretisation, integrator, steps (default: the converged model).
    preset : str, optional
        ``"fig4a"``, ``"fig4b"`` or ``"suppfig7"`` when ``params`` is not given.
    progress : bool
        A tqdm bar on stderr.
    **changes
        Parameters or options by name, as ``--set name=value`` (e.g. ``T2=0.2``,
        ``discretisation="paper"``).

    Returns
    -------
    Simulation

    Raises
    ------
    ParameterError
        A run too long or too large (checked before any work), inconsistent settings.
    SimulationError
        The integration failed; ``exc.result`` holds the partial :class:`Simulation`.
    """
    from flagella.errors import SimulationError

    p, o = simulation_inputs(params=params, options=options, preset=preset, sets=changes)
    sim = run(p, o, duration_s=duration_s, fps=fps, free=free, progress=progress)
    if not sim.complete:
        err = SimulationError(sim.result.error)
        err.result = sim  # type: ignore[attr-defined]
        raise err
    return sim
